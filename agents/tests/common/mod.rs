//! Shared by the integration tests: the recorded rcssserver transcripts and a small
//! deterministic generator. Each test crate uses part of it.
#![allow(dead_code)]

use agents::world::geom::Vec2;
use agents::world::{WorldConfig, WorldState};
use bridge::ServerMessage;
use bridge::transcript::{Direction, parse};
use bridge::types::{PlayMode, Side};

/// The recorded rcssserver 19 transcripts.
pub const FIX: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../shared/fixtures/rcssserver/"
);

/// The server's messages to the client on `port` in the transcript `file`, decoded
/// (lines that do not decode are left out).
pub fn server_messages(file: &str, port: u16) -> Vec<ServerMessage> {
    let text = std::fs::read(format!("{FIX}{file}")).expect("fixture");
    parse(&text)
        .expect("transcript")
        .into_iter()
        .filter(|l| l.direction == Direction::FromServer && l.port == port)
        .filter_map(|l| ServerMessage::decode(&l.payload).ok().map(|d| d.message))
        .collect()
}

/// A small deterministic generator for the randomized scenarios (Knuth's MMIX
/// linear congruential constants).
pub struct Lcg(pub u64);

impl Lcg {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// A world in play_on: me (unum 7, or 1 as the goalie) on `side` at `me`, facing
/// `body`, with nothing else known.
pub fn world(side: Side, goalie: bool, me: Vec2, body: f64) -> WorldState {
    let mut w = WorldState::new(WorldConfig {
        team_name: "Alpha".into(),
        goalie,
    });
    w.set_identity(side, if goalie { 1 } else { 7 });
    let m = w.me_mut();
    m.pos = me;
    m.body = body;
    m.pos_age = Some(0);
    m.body_age = Some(0);
    w.game_mut().set_play_mode(PlayMode::PlayOn, 0);
    w
}
