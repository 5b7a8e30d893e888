//! Issue 17: the bus publishes from a thread of its own (zenoh's puts and declarations
//! block; an agent's loop must not). What the agent hands over must still go out whole
//! and in order, and `flush` and `close` must wait for it: 500 sync-point messages
//! (blocking congestion control) published in one burst, without a pause, arrive all
//! and in the order sent, and the agreement queryable declared on that thread answers.

mod common;

use std::time::{Duration, Instant};

use bus::{
    BusConfig, BusOptions, PlayMode, ProfileName, SendContext, Sender, ShapingConfig, TeamBus,
    TeamKey, TeamName, Unum,
};
use config::comms::MessageKind;

const MESSAGES: u32 = 500;

#[test]
fn a_burst_goes_out_whole_and_in_order_and_the_queryable_answers() {
    let rt = common::runtime();
    rt.block_on(async {
        let ep = common::free_endpoint();
        let router = bus::router::start(&ep).await.expect("router");
        let config = BusConfig::client(ep.clone());
        let key = || TeamKey::from_bytes(b"outbox-test-team-key-0123456789").expect("key");
        let team = || TeamName::new("outbox").expect("team");
        let options = || BusOptions::new(ShapingConfig::profile(ProfileName::Full));
        let mut coach = TeamBus::open(&config, team(), Sender::Coach, key(), options())
            .await
            .expect("coach");
        let mut player = TeamBus::open(
            &config,
            team(),
            Sender::Player(Unum::new(4).expect("unum")),
            key(),
            options(),
        )
        .await
        .expect("player");
        // Before the kick-off: a sync point, where nothing is shaped.
        let sync = SendContext {
            cycle: 0,
            play_mode: PlayMode::BeforeKickOff,
            position: None,
        };
        coach.set_context(sync);
        player.set_context(sync);
        assert!(
            coach
                .wait_for_subscribers(Duration::from_secs(10))
                .await
                .expect("matching"),
            "the player's subscriber never matched"
        );
        for i in 0..MESSAGES {
            coach.publish(MessageKind::Formation, &i).expect("publish");
        }
        coach.flush().await;
        assert_eq!(
            coach.publish_failures(),
            0,
            "no put may fail on a live router"
        );

        let mut got: Vec<u32> = Vec::new();
        let deadline = Instant::now() + Duration::from_secs(10);
        while got.len() < MESSAGES as usize && Instant::now() < deadline {
            player.wait_incoming(Duration::from_millis(100)).await;
            for r in player.receive_control(0) {
                got.push(r.decode::<u32>().expect("a u32 payload"));
            }
        }
        let want: Vec<u32> = (0..MESSAGES).collect();
        assert_eq!(got, want, "every message, in the order published");

        // The queryable is declared on the publishing thread, before the agreement's
        // put: a player asking after `flush` is answered.
        coach
            .serve_agreement(&"agreement-v1".to_string())
            .expect("serve");
        coach.flush().await;
        let reply = player
            .fetch_agreement(Duration::from_secs(5))
            .await
            .expect("query")
            .expect("the coach's queryable answered");
        assert_eq!(reply.decode::<String>().expect("payload"), "agreement-v1");

        coach.close().await.expect("close coach");
        player.close().await.expect("close player");
        router.close().await.expect("close router");
    });
}
