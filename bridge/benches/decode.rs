//! Decode speed of the two messages a player gets most: a full-field v19 `see` (30
//! flags, the ball, 21 players, a line) and a `sense_body`.
//!
//! Run: `cargo bench -p lockerroom-bridge --bench decode`.

use bridge::ServerMessage;
use divan::black_box;

fn main() {
    divan::main();
}

/// A v19 see as rcssserver writes it, built from a real fixture see's flags plus 21
/// players in the forms rcssserver uses (full, with unum, far without unum/team).
fn full_field_see() -> Vec<u8> {
    let flags = "((f c) 10.6 -9 0 0) ((f c t) 40.4 -73) ((f c b) 28.8 67 0 0) ((f r t) 67.4 -40) ((f r b) 59.1 25) \
((f g r b) 56.3 4) ((g r) 56.8 -3) ((f g r t) 57.4 -11) ((f p r b) 43.8 18 0 0) ((f p r c) 40.4 -10 0 0) \
((f p r t) 44.7 -37) ((f t 0) 45.6 -75) ((f t r 10) 48.9 -64) ((f t r 20) 53.5 -56) ((f t r 30) 59.1 -49) \
((f t r 40) 65.4 -43) ((f t r 50) 71.5 -38) ((f b 0) 34 73) ((f b r 10) 38.1 58) ((f b r 20) 43.4 45) \
((f b r 30) 49.9 36) ((f b r 40) 56.8 28) ((f b r 50) 63.4 22) ((f r 0) 61.6 -7) ((f r t 10) 63.4 -16) \
((f r t 20) 66 -24) ((f r t 30) 69.4 -32) ((f r b 10) 61.6 2) ((f r b 20) 62.2 11) ((f r b 30) 64.1 19)";
    let mut s = format!("(see 120 {flags} ((b) 7.4 -12 -0.148 0.3)");
    for u in 1..=10 {
        s.push_str(&format!(
            " ((p \"Alpha\" {u}) {}.{} {} -0.{} 0.{} {} {})",
            5 + u,
            u % 10,
            3 * u - 20,
            u,
            u + 1,
            10 * u,
            5 * u
        ));
    }
    for u in 1..=8 {
        s.push_str(&format!(
            " ((p \"Beta\" {u}{}) {}.{} {} 0 0 {} {})",
            if u == 1 { " goalie" } else { "" },
            20 + u,
            u,
            -(4 * u),
            180 - u,
            170 - u
        ));
    }
    s.push_str(" ((p \"Beta\") 54.6 -9) ((p \"Beta\") 58.1 12) ((p) 62.2 -3)");
    s.push_str(" ((l r) 61.6 -88))");
    s.into_bytes()
}

const SENSE_BODY: &[u8] = b"(sense_body 120 (view_mode high normal) (stamina 7990 1 130510) (speed 0.42 -12) (head_angle 10) (kick 3) (dash 41) (turn 12) (say 2) (turn_neck 3) (catch 0) (move 1) (change_view 3) (change_focus 1) (arm (movable 0) (expires 0) (target 0 0) (count 1)) (focus (target l 3) (count 1)) (tackle (expires 0) (count 0)) (collision none) (foul (charged 0) (card none)) (focus_point 10 20))";

#[divan::bench]
fn see_full_field(bencher: divan::Bencher) {
    let see = full_field_see();
    // Sanity: it is the message the issue describes.
    match ServerMessage::decode(&see).unwrap().message {
        ServerMessage::See(s) => assert_eq!(s.objects.len(), 30 + 1 + 21 + 1),
        _ => unreachable!(),
    }
    bencher.bench(|| ServerMessage::decode(black_box(&see)).unwrap());
}

#[divan::bench]
fn sense_body(bencher: divan::Bencher) {
    bencher.bench(|| ServerMessage::decode(black_box(SENSE_BODY)).unwrap());
}

#[divan::bench]
fn encode_see_full_field(bencher: divan::Bencher) {
    let msg = ServerMessage::decode(&full_field_see()).unwrap().message;
    let mut out = Vec::with_capacity(4096);
    bencher.bench_local(|| {
        out.clear();
        black_box(&msg).encode(&mut out);
        black_box(out.len())
    });
}
