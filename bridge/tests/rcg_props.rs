//! Property tests of the `.rcg` decoder: random bytes and mutated fixture lines never
//! make it panic, and every record it accepts encodes to a line that decodes and
//! encodes to the same bytes (numbers past 6 significant digits are rounded once, as
//! `%g` rounds them).

use bridge::rcg;
use proptest::prelude::*;

fn fixture_lines() -> Vec<Vec<u8>> {
    let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/fixtures/rcssserver/goalie.rcg");
    let text = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    text.split(|&b| b == b'\n')
        .filter(|l| !l.is_empty())
        .map(<[u8]>::to_vec)
        .collect()
}

fn check(line: &[u8]) {
    if let Ok(Some(r)) = rcg::decode_line(line) {
        let mut once = Vec::new();
        r.encode(&mut once);
        let Ok(Some(again)) = rcg::decode_line(&once) else {
            panic!(
                "own encoding does not decode: {}",
                String::from_utf8_lossy(&once)
            );
        };
        let mut twice = Vec::new();
        again.encode(&mut twice);
        assert!(
            once == twice,
            "not a fixed point: {}",
            String::from_utf8_lossy(&once)
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        check(&bytes);
        let _ = rcg::decode(&bytes);
        let _ = rcg::decode_file_bytes(&bytes);
    }

    #[test]
    fn mutated_fixture_lines_never_panic(
        idx in 0usize..1000,
        edits in proptest::collection::vec((any::<usize>(), any::<u8>(), 0u8..3), 1..6),
    ) {
        let lines = fixture_lines();
        let mut line = lines[idx % lines.len()].clone();
        for (pos, byte, op) in edits {
            if line.is_empty() { break; }
            let at = pos % line.len();
            match op {
                // A newline would start another line; the file test below counts on one.
                0 => line[at] = if byte == b'\n' { b' ' } else { byte },
                1 => { line.remove(at); }
                _ => line.truncate(at),
            }
        }
        check(&line);
        let mut file = b"ULG6\n".to_vec();
        file.extend_from_slice(&line);
        let parsed = rcg::decode(&file);
        prop_assert!(parsed.records.len() + parsed.errors.len() >= 1);
        for e in &parsed.errors {
            prop_assert_eq!(e.line, 2);
            prop_assert!(e.byte >= 5 && e.byte <= file.len(), "{}", e);
        }
    }
}
