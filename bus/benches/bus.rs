//! Per-message costs: shaping, envelope encode plus decode (HMAC included), say codec.
//!
//! Run with `cargo bench -p lockerroom-bus` (release profile). Targets: shaping <= 2 us
//! and envelope encode plus decode <= 2 us per message.

use bus::envelope::Envelope;
use bus::shaping::{Arriving, Outgoing, Shaper, ShapingConfig};
use bus::{PlayMode, ProfileName, SayCodec, Sender, TeamKey, TeamMessage, TeamName, Unum};
use config::comms::MessageKind;
use divan::Bencher;

fn main() {
    divan::main();
}

fn player(n: u8) -> Sender {
    Sender::Player(Unum::new(n).unwrap())
}

/// One message through both sides of the shaper: send check, receive decisions, and
/// delivery from the latency queue.
#[divan::bench(args = [ProfileName::Full, ProfileName::Rcss, ProfileName::Lossy])]
fn shaping_per_message(bencher: Bencher, profile: ProfileName) {
    let cfg = ShapingConfig::profile(profile).with_seed(1);
    let mut tx = Shaper::<u64>::new(cfg.clone(), player(1));
    let mut rx = Shaper::<u64>::new(cfg, player(2));
    rx.set_position(Some((10.0, 5.0)));
    let mut cycle = 0u32;
    bencher.bench_local(move || {
        cycle = cycle.wrapping_add(1);
        let out = Outgoing {
            kind: MessageKind::Ball,
            cycle,
            play_mode: PlayMode::PlayOn,
            size: 9,
        };
        let sent = tx.handle_send(&out).is_ok();
        let a = Arriving {
            from: player(1),
            kind: MessageKind::Ball,
            cycle,
            play_mode: PlayMode::PlayOn,
            position: Some((0.0, 0.0)),
            message: u64::from(cycle),
        };
        let _ = rx.handle_receive(cycle, a);
        let mut n = 0u32;
        while rx.poll_deliver(cycle).is_some() {
            n += 1;
        }
        divan::black_box((sent, n))
    });
}

fn envelope(payload: usize) -> Envelope {
    Envelope {
        team: TeamName::new("cmu").unwrap(),
        sender: player(9),
        epoch: 1_700_000_000_000,
        seq: 12_345,
        cycle: 2_345,
        play_mode: PlayMode::PlayOn,
        kind: MessageKind::Ball,
        position: Some((-10.5, 3.25)),
        payload: vec![0x5A; payload],
    }
}

/// Seal (bincode encode + HMAC-SHA256) then open (header, HMAC verify, bincode decode).
#[divan::bench(args = [16, 100, 1000])]
fn envelope_encode_decode(bencher: Bencher, payload: usize) {
    let key = TeamKey::from_bytes(b"benchmark-team-key-0001").unwrap();
    let e = envelope(payload);
    bencher.bench_local(|| {
        let bytes = e.seal(&key).unwrap();
        Envelope::open(divan::black_box(&bytes), &key).unwrap()
    });
}

/// Say codec: encode then decode a ball message.
#[divan::bench]
fn say_encode_decode() -> TeamMessage {
    let m = TeamMessage::Ball {
        pos: (-12.3, 20.1),
        vel: (1.2, -0.5),
        cycle: 3000,
    };
    let s = SayCodec::encode(divan::black_box(&m)).unwrap();
    SayCodec::decode(&s).unwrap()
}
