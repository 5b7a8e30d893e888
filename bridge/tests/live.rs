//! A loopback test with a tiny UDP peer playing the server side: the init handshake,
//! the switch to the per-client reply port, the synch-mode think/done exchange,
//! compression and reconnect after a "restart".

use std::time::Duration;

use bridge::connection::{ConnectOptions, Connection};
use bridge::{PlayerCommand, ServerMessage};
use tokio::net::UdpSocket;

fn opts() -> ConnectOptions {
    ConnectOptions {
        init_retry: Duration::from_millis(100),
        init_attempts: 30,
        recv_timeout: Duration::from_secs(3),
    }
}

async fn recv_text(sock: &UdpSocket) -> (Vec<u8>, std::net::SocketAddr) {
    let mut buf = vec![0u8; 8192];
    let (n, from) = tokio::time::timeout(Duration::from_secs(3), sock.recv_from(&mut buf))
        .await
        .expect("peer timed out")
        .unwrap();
    let mut v = buf[..n].to_vec();
    if v.first() == Some(&0x78) {
        v = bridge::compress::inflate(&v).unwrap();
    }
    assert_eq!(v.last(), Some(&0), "client datagrams are NUL-terminated");
    v.pop();
    (v, from)
}

async fn send_text(sock: &UdpSocket, to: std::net::SocketAddr, text: &str) {
    let mut d = text.as_bytes().to_vec();
    d.push(0);
    sock.send_to(&d, to).await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn handshake_reply_port_think_done_and_reconnect() {
    // The well-known port and a separate per-client reply port, as rcssserver uses.
    let well_known = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let server_addr = well_known.local_addr().unwrap();
    let reply = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let reply_addr = reply.local_addr().unwrap();

    let peer = tokio::spawn(async move {
        let (init, client) = recv_text(&well_known).await;
        assert_eq!(init, b"(init Alpha (version 19))");
        // Answer from the reply port, not the well-known one.
        send_text(&reply, client, "(init l 7 before_kick_off)").await;
        send_text(&reply, client, "(think)").await;
        // The client must now talk to the reply port.
        let (cmds, from) = recv_text(&reply).await;
        assert_eq!(from, client);
        assert_eq!(cmds, b"(move -10 0)(turn 30)");
        let (done, _) = recv_text(&reply).await;
        assert_eq!(done, b"(done)");
        // Compression on: the ok reply is plain, later datagrams are zlib.
        let (c, _) = recv_text(&reply).await;
        assert_eq!(c, b"(compression 6)");
        send_text(&reply, client, "(ok compression 6)").await;
        let z = bridge::compress::deflate(b"(sense_body 1 (view_mode high normal) (stamina 8000 1 130600) (speed 0 0) (head_angle 0) (kick 0) (dash 0) (turn 0) (say 0) (turn_neck 0) (catch 0) (move 0) (change_view 0) (change_focus 0) (arm (movable 0) (expires 0) (target 0 0) (count 0)) (focus (target none) (count 0)) (tackle (expires 0) (count 0)) (collision none) (foul (charged 0) (card none)) (focus_point 0 0))\0", 6);
        reply.send_to(&z, client).await.unwrap();
        let (d, _) = recv_text(&reply).await; // arrives compressed, inflated by recv_text
        assert_eq!(d, b"(dash 100)");
        // A stranger's datagram must be ignored by the client.
        let stranger = UdpSocket::bind("127.0.0.1:0").await.unwrap();
        send_text(&stranger, client, "(think)").await;
        tokio::time::sleep(Duration::from_millis(50)).await;
        send_text(&reply, client, "(hear 2 referee play_on)").await;
        let (bye, _) = recv_text(&reply).await;
        assert_eq!(bye, b"(bye)");
        (well_known, reply_addr)
    });

    let (mut conn, init) = Connection::player(server_addr, "Alpha", 19, false, opts())
        .await
        .unwrap();
    assert_eq!(init.unum, Some(7));
    assert_eq!(
        conn.peer(),
        reply_addr,
        "switched to the per-client reply port"
    );
    let msgs = conn
        .recv_until(|m| matches!(m, ServerMessage::Think))
        .await
        .unwrap();
    assert_eq!(msgs.last(), Some(&ServerMessage::Think));
    conn.send_player(&[
        PlayerCommand::Move { x: -10.0, y: 0.0 },
        PlayerCommand::Turn { moment: 30.0 },
    ])
    .await
    .unwrap();
    conn.done().await.unwrap();
    conn.send_player(&[PlayerCommand::Compression(6)])
        .await
        .unwrap();
    assert!(matches!(conn.recv().await.unwrap(), ServerMessage::Ok(_)));
    match conn.recv().await.unwrap() {
        ServerMessage::SenseBody(sb) => assert_eq!(sb.time, 1),
        other => panic!("expected sense_body, got {other:?}"),
    }
    conn.send_player(&[PlayerCommand::Dash {
        power: 100.0,
        dir: None,
    }])
    .await
    .unwrap();
    // The stranger's (think) is skipped; the referee message is what we get.
    match conn.recv().await.unwrap() {
        ServerMessage::Hear { time: 2, .. } => {}
        other => panic!("expected the referee's hear, got {other:?}"),
    }
    conn.bye().await.unwrap();
    let (well_known, _) = peer.await.unwrap();

    // The "restarted" player reconnects through the well-known port.
    let server_addr = well_known.local_addr().unwrap();
    let peer2 = tokio::spawn(async move {
        let reply = UdpSocket::bind("127.0.0.1:0").await.unwrap();
        let (msg, client) = recv_text(&well_known).await;
        assert_eq!(msg, b"(reconnect Alpha 7)");
        send_text(&reply, client, "(reconnect l play_on)").await;
        reply.local_addr().unwrap()
    });
    let (conn, init) = Connection::reconnect_player(server_addr, "Alpha", 7, opts())
        .await
        .unwrap();
    let reply_addr = peer2.await.unwrap();
    assert_eq!(conn.peer(), reply_addr);
    assert_eq!(init.play_mode, bridge::PlayMode::PlayOn);
}

#[tokio::test]
async fn init_times_out_when_nobody_answers() {
    let silent = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let addr = silent.local_addr().unwrap();
    let o = ConnectOptions {
        init_retry: Duration::from_millis(30),
        init_attempts: 3,
        recv_timeout: Duration::from_millis(100),
    };
    let err = Connection::player(addr, "Alpha", 19, false, o)
        .await
        .err()
        .expect("must time out");
    assert!(
        matches!(err, bridge::connection::ConnectionError::Timeout { .. }),
        "{err}"
    );
}

#[tokio::test]
async fn refused_init_is_a_typed_error() {
    let server = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let addr = server.local_addr().unwrap();
    let peer = tokio::spawn(async move {
        let (_, client) = recv_text(&server).await;
        send_text(&server, client, "(error no_more_team_or_player_or_goalie)").await;
    });
    let err = Connection::player(addr, "Alpha", 19, true, opts())
        .await
        .err()
        .expect("refused");
    peer.await.unwrap();
    match err {
        bridge::connection::ConnectionError::Refused(code) => {
            assert_eq!(code, "no_more_team_or_player_or_goalie")
        }
        other => panic!("{other}"),
    }
}
