//! Every line of every real rcssserver transcript decodes to a typed message and
//! round-trips (issue: "Fixtures").

use std::path::PathBuf;

use bridge::check::{LineOutcome, check_line};

fn fixture_dirs() -> Vec<PathBuf> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/fixtures");
    vec![root.join("rcssserver"), root.join("rcssserver-physics")]
}

fn transcripts() -> Vec<PathBuf> {
    let mut v = Vec::new();
    for d in fixture_dirs() {
        for e in
            std::fs::read_dir(&d).unwrap_or_else(|e| panic!("fixtures at {}: {e}", d.display()))
        {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            if name.ends_with(".txt") && !name.ends_with(".rcg.txt") && name != "README.txt" {
                v.push(p);
            }
        }
    }
    v.sort();
    v
}

#[test]
fn every_fixture_line_decodes_and_round_trips() {
    let files = transcripts();
    assert!(
        files.len() >= 20,
        "expected the fixture transcripts, found {}",
        files.len()
    );
    let mut total = 0;
    let mut rejected = 0;
    let mut failures = Vec::new();
    for f in &files {
        let text = std::fs::read(f).unwrap();
        let lines = bridge::transcript::parse(&text).unwrap();
        for i in 0..lines.len() {
            total += 1;
            match check_line(&lines, i) {
                LineOutcome::Ok => {}
                LineOutcome::RejectedAsServerDid => rejected += 1,
                LineOutcome::Failed(why) => failures.push(format!(
                    "{}:{}: {why}\n    {}",
                    f.file_name().unwrap().to_string_lossy(),
                    lines[i].line,
                    String::from_utf8_lossy(&lines[i].payload)
                )),
            }
        }
    }
    assert!(total > 19_000, "only {total} lines");
    // The malformed-command phases of the p19/p15 player and trainer scripts.
    assert!(
        rejected >= 30,
        "only {rejected} lines rejected as the server did"
    );
    assert!(
        failures.is_empty(),
        "{} of {total} lines failed:\n{}",
        failures.len(),
        failures[..failures.len().min(40)].join("\n")
    );
}

/// The embedded server writes with this encoder, so server messages must come out
/// byte for byte as rcssserver wrote them.
#[test]
fn server_messages_re_encode_byte_for_byte() {
    let mut total = 0;
    let mut mismatches = Vec::new();
    for f in transcripts() {
        let text = std::fs::read(&f).unwrap();
        let lines = bridge::transcript::parse(&text).unwrap();
        // The protocol version the client asked for, from its init.
        let mut version = 19;
        for l in &lines {
            if l.direction == bridge::transcript::Direction::ToServer
                && l.payload.starts_with(b"(init")
            {
                let s = String::from_utf8_lossy(&l.payload);
                if let Some(v) = s
                    .split("(version ")
                    .nth(1)
                    .and_then(|r| r.split(')').next())
                {
                    version = v.trim().parse::<f64>().map(|v| v as u32).unwrap_or(19);
                }
            }
            if l.direction != bridge::transcript::Direction::FromServer {
                continue;
            }
            total += 1;
            let msg = bridge::ServerMessage::decode(&l.payload).unwrap().message;
            let mut out = Vec::new();
            msg.encode_for(&mut out, version);
            if out != l.payload {
                mismatches.push(format!(
                    "{}:{}:\n  want {}\n  got  {}",
                    f.file_name().unwrap().to_string_lossy(),
                    l.line,
                    String::from_utf8_lossy(&l.payload),
                    String::from_utf8_lossy(&out)
                ));
            }
        }
    }
    assert!(total > 10_000);
    assert!(
        mismatches.is_empty(),
        "{} of {total} differ:\n{}",
        mismatches.len(),
        mismatches[..mismatches.len().min(20)].join("\n")
    );
}
