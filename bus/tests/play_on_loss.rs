//! Issue 17: play-on traffic under loss, through a real zenoh router. Agreements and
//! switches are sync-point traffic and skip the shaping; what the loss experiments
//! measure is the team messages of play_on, so this sends those, 2000 of them, one a
//! cycle, and counts what the receiver is given.

mod common;

use std::time::{Duration, Instant};

use bus::{
    BusConfig, BusOptions, PlayMode, SendContext, Sender, ShapingConfig, TeamBus, TeamKey,
    TeamMessage, TeamName, Transport, Unum,
};
use config::comms::{ProfileName, ShapingParams};

const MESSAGES: u32 = 2000;

fn shaping(q: f64) -> ShapingConfig {
    let p = ShapingParams {
        arrival_probability: Some(q),
        ..ShapingParams::named(ProfileName::Full)
    };
    ShapingConfig::from_params(&p)
        .expect("q in [0, 1]")
        .with_seed(17)
}

/// Sends MESSAGES ball reports in play_on from player 9 to player 10 over a router,
/// both shaped with arrival probability `q`; returns (delivered, received).
fn run(q: f64) -> (u64, u64) {
    let rt = common::runtime();
    rt.block_on(async {
        let ep = common::free_endpoint();
        let router = bus::router::start(&ep).await.expect("router");
        let config = BusConfig::client(ep.clone());
        let open = |me: u8| {
            TeamBus::open(
                &config,
                TeamName::new("loss").expect("team"),
                Sender::Player(Unum::new(me).expect("unum")),
                TeamKey::from_bytes(b"play-on-loss-test-team-key-0123").expect("key"),
                BusOptions::new(shaping(q)),
            )
        };
        let mut a = open(9).await.expect("sender");
        let mut b = open(10).await.expect("receiver");
        assert!(
            a.wait_for_subscribers(Duration::from_secs(10))
                .await
                .expect("matching"),
            "the receiver's subscriber never matched"
        );
        let ctx = |cycle| SendContext {
            cycle,
            play_mode: PlayMode::PlayOn,
            position: Some((0.0, 0.0)),
        };
        let mut delivered = 0u64;
        for cycle in 1..=MESSAGES {
            a.set_context(ctx(cycle));
            b.set_context(ctx(cycle));
            let ball = TeamMessage::Ball {
                pos: (1.0, 2.0),
                vel: (0.5, 0.0),
                cycle,
            };
            Transport::publish(&mut a, &ball, &ctx(cycle)).expect("publish");
            delivered += Transport::receive(&mut b, cycle).len() as u64;
            // A cycle's worth of time (a fast synch-mode cycle): the messages travel as
            // in a match, not as one burst that overruns zenoh's send queue.
            tokio::time::sleep(Duration::from_millis(1)).await;
        }
        // Whatever is still in flight.
        let deadline = Instant::now() + Duration::from_secs(5);
        while b.counters().received < u64::from(MESSAGES) && Instant::now() < deadline {
            b.wait_incoming(Duration::from_millis(50)).await;
        }
        delivered += Transport::receive(&mut b, MESSAGES + 10).len() as u64;
        let received = b.counters().received;
        let _ = a.close().await;
        let _ = b.close().await;
        let _ = router.close().await;
        (delivered, received)
    })
}

#[test]
fn half_of_the_play_on_messages_arrive_at_q_one_half() {
    let (delivered, received) = run(0.5);
    // Team messages are best effort on zenoh too (a drop rather than a late message,
    // like a say); on loopback only a few go missing, even on a busy machine. The
    // shaping's share is measured on what reached the receiver.
    assert!(
        received >= u64::from(MESSAGES) * 95 / 100,
        "the transport lost {} of {MESSAGES}",
        u64::from(MESSAGES) - received
    );
    let share = delivered as f64 / received as f64;
    println!(
        "q = 0.5: {delivered} of {received} delivered ({:.1}%)",
        share * 100.0
    );
    assert!(
        (0.45..=0.55).contains(&share),
        "{delivered} of {received} delivered at q = 0.5 ({:.1}%)",
        share * 100.0
    );
}

#[test]
fn nothing_arrives_at_q_zero_and_everything_at_q_one() {
    let (delivered, received) = run(0.0);
    assert_eq!(
        delivered, 0,
        "messages got through at q = 0 (received {received})"
    );
    let (delivered, received) = run(1.0);
    assert!(
        received >= u64::from(MESSAGES) * 95 / 100,
        "received {received}"
    );
    assert_eq!(delivered, received, "the shaping dropped messages at q = 1");
}
