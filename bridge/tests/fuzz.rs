//! Mutation fuzzing in the normal test run: 100,000 cases of mutated real fixture
//! datagrams, plus random bytes, through every decoder. Nothing may panic, and every
//! error must point inside the datagram.

use std::path::PathBuf;
use std::sync::OnceLock;

use bridge::{AnyMessage, ClientKind};
use proptest::prelude::*;

fn corpus() -> &'static Vec<Vec<u8>> {
    static C: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    C.get_or_init(|| {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/fixtures");
        let mut out = Vec::new();
        for dir in ["rcssserver", "rcssserver-physics"] {
            for e in std::fs::read_dir(root.join(dir)).expect("fixtures") {
                let p = e.unwrap().path();
                let n = p.file_name().unwrap().to_string_lossy().to_string();
                if !n.ends_with(".txt") || n.ends_with(".rcg.txt") || n == "README.txt" {
                    continue;
                }
                let text = std::fs::read(&p).unwrap();
                for l in bridge::transcript::parse(&text).unwrap() {
                    out.push(l.payload);
                }
            }
        }
        // Forms real clients produce that the recorded fixtures lack (issue 12): an
        // online coach hearing a goalie's say.
        out.push(br#"(hear 1969 (p "HELIOS_B" 1 goalie) "RkfZO L0(o")"#.to_vec());
        // ... and a goalie's clang versions.
        out.push(br#"(clang (ver (p "LOCKER" 1 goalie) 7 16))"#.to_vec());
        out.sort();
        out.dedup();
        out
    })
}

fn decode_everything(bytes: &[u8]) {
    for kind in [
        ClientKind::Player,
        ClientKind::Trainer,
        ClientKind::OnlineCoach,
    ] {
        for from_server in [true, false] {
            if let Err(e) = AnyMessage::decode(kind, from_server, bytes) {
                assert!(
                    e.offset <= bytes.len(),
                    "offset {} beyond {} bytes",
                    e.offset,
                    bytes.len()
                );
                assert!(!e.to_string().is_empty());
            }
        }
    }
    let _ = bridge::PlayerCommand::decode_prefix(bytes);
    let _ = bridge::compress::inflate(bytes);
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Truncate(usize),
    Duplicate(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let interesting = prop_oneof![
        Just(b'('),
        Just(b')'),
        Just(b'"'),
        Just(b' '),
        Just(0u8),
        Just(b'-'),
        Just(b'.'),
        Just(b'e'),
        Just(b'9'),
        any::<u8>()
    ];
    prop_oneof![
        (any::<usize>(), interesting.clone()).prop_map(|(i, b)| Mutation::Flip(i, b)),
        (any::<usize>(), interesting).prop_map(|(i, b)| Mutation::Insert(i, b)),
        any::<usize>().prop_map(Mutation::Delete),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::Duplicate(a, b)),
    ]
}

fn apply(mut v: Vec<u8>, muts: &[Mutation]) -> Vec<u8> {
    for m in muts {
        let n = v.len().max(1);
        match *m {
            Mutation::Flip(i, b) => {
                if !v.is_empty() {
                    let i = i % v.len();
                    v[i] = b;
                }
            }
            Mutation::Insert(i, b) => v.insert(i % (v.len() + 1), b),
            Mutation::Delete(i) => {
                if !v.is_empty() {
                    v.remove(i % v.len());
                }
            }
            Mutation::Truncate(i) => v.truncate(i % n),
            Mutation::Duplicate(a, b) => {
                if !v.is_empty() {
                    let a = a % v.len();
                    let b = a + (b % (v.len() - a)).min(64);
                    let chunk = v[a..b].to_vec();
                    v.splice(a..a, chunk);
                }
            }
        }
    }
    v
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 100_000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_fixture_datagrams_never_panic(idx in any::<usize>(), muts in proptest::collection::vec(mutation(), 1..6)) {
        let c = corpus();
        let base = c[idx % c.len()].clone();
        let bytes = apply(base, &muts);
        decode_everything(&bytes);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 20_000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        decode_everything(&bytes);
    }

    #[test]
    fn random_sexp_like_text_never_panics(s in "[()\" a-z0-9.e_-]{0,200}") {
        decode_everything(s.as_bytes());
    }
}
