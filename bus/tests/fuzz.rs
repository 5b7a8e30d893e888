//! Property and fuzz tests: decoders never panic on random or mutated input, and the say
//! codec round-trips within its quantization.

use bus::envelope::{Envelope, SCHEMA_VERSION};
use bus::say::{ALPHABET, CYCLE_MOD, MAX_POSITIONS};
use bus::verify::Verifier;
use bus::{Intent, PlayMode, SayCodec, Sender, TeamKey, TeamMessage, TeamName, Unum};
use config::comms::MessageKind;
use proptest::prelude::*;

fn key() -> TeamKey {
    TeamKey::from_bytes(b"fuzzing-team-key-0123").unwrap()
}

fn sealed(payload_len: usize, seq: u64) -> Vec<u8> {
    Envelope {
        team: TeamName::new("fuzz").unwrap(),
        sender: Sender::Player(Unum::new(4).unwrap()),
        epoch: 99,
        seq,
        cycle: 321,
        play_mode: PlayMode::PlayOn,
        kind: MessageKind::Ball,
        position: Some((1.0, -2.0)),
        payload: vec![0xAB; payload_len],
    }
    .seal(&key())
    .unwrap()
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Truncate(usize),
    Insert(usize, Vec<u8>),
    Overwrite(usize, Vec<u8>),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1..=255u8).prop_map(|(i, b)| Mutation::Flip(i, b)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(i, v)| Mutation::Insert(i, v)),
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(i, v)| Mutation::Overwrite(i, v)),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    let n = bytes.len();
    match m {
        Mutation::Flip(i, b) => bytes[i % n] ^= b,
        Mutation::Truncate(i) => bytes.truncate(i % n),
        Mutation::Insert(i, v) => {
            let at = i % (n + 1);
            bytes.splice(at..at, v.iter().copied());
        }
        Mutation::Overwrite(i, v) => {
            for (k, b) in v.iter().enumerate() {
                let at = (i + k) % n;
                bytes[at] = *b;
            }
        }
    }
}

/// Keeps the header valid so the mutations reach the body decoder.
fn with_header(mut body: Vec<u8>) -> Vec<u8> {
    let mut out = b"LKRM".to_vec();
    out.extend_from_slice(&SCHEMA_VERSION.to_le_bytes());
    out.append(&mut body);
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10_000))]

    #[test]
    fn envelope_decoding_survives_random_bytes(bytes in prop::collection::vec(any::<u8>(), 0..256)) {
        prop_assert!(Envelope::open(&bytes, &key()).is_err());
        let with = with_header(bytes.clone());
        // Unverified decoding parses the body: it must fail cleanly or succeed, never panic.
        let _ = Envelope::decode_unverified(&with);
        prop_assert!(Envelope::open(&with, &key()).is_err());
    }

    #[test]
    fn envelope_decoding_survives_mutations(len in 0usize..200, muts in prop::collection::vec(mutation(), 1..4)) {
        let original = sealed(len, 5);
        let mut bytes = original.clone();
        for m in &muts {
            if bytes.is_empty() { break; }
            apply(&mut bytes, m);
        }
        let opened = Envelope::open(&bytes, &key());
        let _ = Envelope::decode_unverified(&bytes);
        if bytes != original {
            prop_assert!(opened.is_err(), "a mutated envelope was accepted");
        } else {
            prop_assert!(opened.is_ok());
        }
        let mut v = Verifier::new(TeamName::new("fuzz").unwrap(), key(), 100);
        let r = v.verify("lockerroom/fuzz/player/4/ball", &bytes, Some(321));
        prop_assert_eq!(r.is_ok(), bytes == original);
    }

    #[test]
    fn say_decoding_survives_random_text(text in "[ -~éλ]{0,14}") {
        if let Ok(m) = SayCodec::decode(&text) {
            // What decodes is canonical: encoding gives back the same text.
            prop_assert_eq!(SayCodec::encode(&m).unwrap(), text);
        }
    }

    #[test]
    fn say_decoding_survives_alphabet_text(
        tag in prop::sample::select(b"bimprxB0".to_vec()),
        digits in prop::collection::vec(prop::sample::select(ALPHABET.to_vec()), 0..11),
    ) {
        let mut text = String::from(char::from(tag));
        text.extend(digits.iter().map(|&d| char::from(d)));
        if let Ok(m) = SayCodec::decode(&text) {
            prop_assert!(text.len() <= 10);
            prop_assert_eq!(SayCodec::encode(&m).unwrap(), text);
        }
    }
}

fn unum() -> impl Strategy<Value = Unum> {
    (1u8..=11).prop_map(|n| Unum::new(n).unwrap())
}

fn point() -> impl Strategy<Value = (f32, f32)> {
    (-57.5f32..=57.5, -39.0f32..=39.0)
}

fn message() -> impl Strategy<Value = TeamMessage> {
    let intent = prop::sample::select(vec![
        Intent::GoToBall,
        Intent::Support,
        Intent::HoldPosition,
        Intent::Dribble,
        Intent::Shoot,
        Intent::Clear,
        Intent::WantPass,
        Intent::Marking,
    ]);
    prop_oneof![
        (point(), (-3.0f32..=3.0, -3.0f32..=3.0), any::<u32>())
            .prop_map(|(pos, vel, cycle)| TeamMessage::Ball { pos, vel, cycle }),
        (intent, point(), any::<u32>()).prop_map(|(intent, target, cycle)| TeamMessage::Intent {
            intent,
            target,
            cycle
        }),
        (0..MAX_POSITIONS, prop::option::of(unum()), any::<u32>()).prop_map(
            |(position, swap_with, cycle)| TeamMessage::RoleSwitch {
                position,
                swap_with,
                cycle
            }
        ),
        (unum(), unum(), any::<u32>()).prop_map(|(marker, opponent, cycle)| TeamMessage::Mark {
            marker,
            opponent,
            cycle
        }),
        (unum(), point(), any::<u32>()).prop_map(|(receiver, target, cycle)| TeamMessage::Pass {
            receiver,
            target,
            cycle
        }),
    ]
}

fn close(a: (f32, f32), b: (f32, f32), tol: f32) -> bool {
    (a.0 - b.0).abs() <= tol && (a.1 - b.1).abs() <= tol
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10_000))]

    #[test]
    fn say_round_trips_within_quantization(m in message(), heard_after in 0u32..50) {
        let text = SayCodec::encode(&m).unwrap();
        prop_assert!(text.len() <= 10, "{} characters", text.len());
        prop_assert!(text.bytes().all(|b| ALPHABET.contains(&b) || b"bimrp".contains(&b)));
        let d = SayCodec::decode(&text).unwrap();
        prop_assert_eq!(d.kind(), m.kind());
        prop_assert_eq!(d.cycle(), m.cycle() % CYCLE_MOD);
        let heard = m.cycle().saturating_add(heard_after);
        if heard >= CYCLE_MOD {
            prop_assert_eq!(SayCodec::decode_at(&text, heard).unwrap().cycle(), m.cycle());
        }
        // Half a quantization step, plus f32 rounding.
        let (pos_tol, vel_tol) = (0.05 + 1e-4, 0.005 + 1e-4);
        match (m, d) {
            (TeamMessage::Ball { pos, vel, .. }, TeamMessage::Ball { pos: p2, vel: v2, .. }) => {
                prop_assert!(close(pos, p2, pos_tol), "{:?} vs {:?}", pos, p2);
                prop_assert!(close(vel, v2, vel_tol), "{:?} vs {:?}", vel, v2);
            }
            (TeamMessage::Intent { intent, target, .. }, TeamMessage::Intent { intent: i2, target: t2, .. }) => {
                prop_assert_eq!(intent, i2);
                prop_assert!(close(target, t2, pos_tol));
            }
            (TeamMessage::Pass { receiver, target, .. }, TeamMessage::Pass { receiver: r2, target: t2, .. }) => {
                prop_assert_eq!(receiver, r2);
                prop_assert!(close(target, t2, pos_tol));
            }
            (a, b) => prop_assert_eq!(a, b.with_cycle_of(&a)),
        }
    }
}

/// Exact fields compare equal once the cycle is restored.
trait WithCycleOf {
    fn with_cycle_of(self, other: &TeamMessage) -> TeamMessage;
}

impl WithCycleOf for TeamMessage {
    fn with_cycle_of(self, other: &TeamMessage) -> TeamMessage {
        let c = other.cycle();
        match self {
            TeamMessage::RoleSwitch {
                position,
                swap_with,
                ..
            } => TeamMessage::RoleSwitch {
                position,
                swap_with,
                cycle: c,
            },
            TeamMessage::Mark {
                marker, opponent, ..
            } => TeamMessage::Mark {
                marker,
                opponent,
                cycle: c,
            },
            other => other,
        }
    }
}
