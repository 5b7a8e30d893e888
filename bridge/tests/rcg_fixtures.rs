//! The `.rcg` codec against rcssserver 19's own game logs: every line of
//! `goalie.rcg`, `short_game.rcg.gz` and the physics `*.rcg.txt` files decodes and
//! re-encodes byte for byte; truncated and corrupt logs report the line and keep what
//! came before.

use std::path::PathBuf;

use bridge::rcg::{self, RcgErrorKind, Record};
use bridge::types::{PlayMode, Side};

fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/fixtures")
}

fn read(rel: &str) -> Vec<u8> {
    let p = fixtures().join(rel);
    std::fs::read(&p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()))
}

fn gunzip(bytes: &[u8]) -> Vec<u8> {
    use std::io::Read;
    let mut out = Vec::new();
    flate2::read::GzDecoder::new(bytes)
        .read_to_end(&mut out)
        .unwrap();
    out
}

/// Every line decodes, and encodes back to the same bytes.
fn round_trip(name: &str, text: &[u8]) -> Vec<Record> {
    let parsed = rcg::decode(text);
    assert!(
        parsed.errors.is_empty(),
        "{name}: {:?}",
        parsed.errors.first()
    );
    let lines: Vec<&[u8]> = text
        .split(|&b| b == b'\n')
        .filter(|l| !l.is_empty())
        .collect();
    assert_eq!(
        parsed.records.len(),
        lines.len(),
        "{name}: one record per line"
    );
    for (i, (r, line)) in parsed.records.iter().zip(&lines).enumerate() {
        let mut out = Vec::new();
        r.encode(&mut out);
        assert_eq!(
            String::from_utf8_lossy(&out),
            String::from_utf8_lossy(line),
            "{name}: line {} re-encodes differently",
            i + 1
        );
    }
    assert_eq!(rcg::encode(&parsed.records), text, "{name}: whole file");
    parsed.records
}

#[test]
fn goalie_rcg_round_trips_byte_for_byte() {
    let recs = round_trip("goalie.rcg", &read("rcssserver/goalie.rcg"));
    assert_eq!(recs[0], Record::Header(6));
    let kinds: Vec<&str> = recs.iter().map(Record::kind).collect();
    assert_eq!(kinds[1..3], ["server_param", "player_param"]);
    assert_eq!(kinds.iter().filter(|k| **k == "player_type").count(), 18);
    assert_eq!(kinds.iter().filter(|k| **k == "show").count(), 67);
    // The goal at 58 and the result line.
    assert!(recs.contains(&Record::PlayMode {
        time: 58,
        mode: PlayMode::AfterGoalR
    }));
    let Some(Record::Msg { time, board, text }) =
        recs.iter().find(|r| matches!(r, Record::Msg { .. }))
    else {
        panic!("no msg line");
    };
    assert_eq!((*time, *board), (58, rcg::MSG_BOARD));
    assert!(text.ends_with("Alpha_0-vs-Beta_1)"), "{text}");
    // Typed show contents: the goalie of the left team at (-50, 0), state 0x9.
    let Some(Record::Show(s)) = recs.iter().find(|r| r.kind() == "show") else {
        panic!()
    };
    assert_eq!(s.time, 1);
    assert_eq!(s.players.len(), 22);
    let g = &s.players[0];
    assert_eq!(
        (g.side, g.unum, g.state, g.x, g.y),
        (Side::Left, 1, 0x9, -50.0, 0.0)
    );
    assert!(g.goalie() && g.enabled());
    assert!(!s.players[1].enabled());
    assert_eq!(g.view_width, 120.0);
    assert_eq!(g.focus_point, Some((0.0, 0.0)));
    let st = g.stamina.unwrap();
    assert_eq!((st.stamina, st.capacity), (8000.0, Some(130600.0)));
    assert_eq!(g.counts.len(), 12);
    // The typed parameters are the ones that were in force.
    let Record::ServerParam(sp) = &recs[1] else {
        panic!()
    };
    assert!(sp.unknown.is_empty());
    assert!(sp.params.coach_w_referee);
    assert_eq!(sp.params.game_log_version, 6);
}

#[test]
fn short_game_gz_round_trips_and_decodes_compressed() {
    let gz = read("rcssserver/short_game.rcg.gz");
    let text = gunzip(&gz);
    let recs = round_trip("short_game.rcg", &text);
    let from_gz = rcg::decode_file_bytes(&gz);
    assert!(from_gz.errors.is_empty());
    assert_eq!(from_gz.records, recs);
    let frames = rcg::frames(&recs);
    assert_eq!(frames.len(), 249);
    let last = frames.last().unwrap();
    assert_eq!(last.play_mode, PlayMode::TimeOver);
    assert_eq!((last.team.score_l, last.team.score_r), (1, 0));
    assert_eq!(last.team.left.as_deref(), Some("Alpha"));
    assert!(last.msgs.iter().any(|m| m.starts_with("(result ")));
    let goal = frames
        .iter()
        .position(|f| f.play_mode == PlayMode::AfterGoalL)
        .unwrap();
    assert_eq!(frames[goal].show.time, 63);
    assert_eq!(frames[goal].team.score_l, 1);
}

#[test]
fn physics_logs_round_trip() {
    for name in ["ball_free", "collision", "dash", "kick", "turn"] {
        let text = read(&format!("rcssserver-physics/{name}.rcg.txt"));
        let recs = round_trip(name, &text);
        assert!(
            recs.iter().filter(|r| r.kind() == "show").count() > 50,
            "{name}"
        );
    }
}

#[test]
fn truncated_log_keeps_what_came_before() {
    let text = read("rcssserver/goalie.rcg");
    // Cut in the middle of the 40th line.
    let starts: Vec<usize> = std::iter::once(0)
        .chain(
            text.iter()
                .enumerate()
                .filter(|(_, b)| **b == b'\n')
                .map(|(i, _)| i + 1),
        )
        .collect();
    let cut = starts[39] + 700;
    let parsed = rcg::decode(&text[..cut]);
    assert_eq!(parsed.records.len(), 39);
    assert_eq!(parsed.errors.len(), 1);
    let e = &parsed.errors[0];
    assert_eq!(e.line, 40);
    assert_eq!(e.kind, RcgErrorKind::Truncated);
    assert!(e.byte >= starts[39] && e.byte <= cut, "{e}");
    let msg = e.to_string();
    assert!(msg.starts_with("line 40, byte "), "{msg}");

    // A truncated gzip file: the inflated part decodes, the damage is reported.
    let gz = read("rcssserver/short_game.rcg.gz");
    let parsed = rcg::decode_file_bytes(&gz[..gz.len() / 2]);
    assert!(parsed.records.len() > 20, "{}", parsed.records.len());
    assert!(!parsed.errors.is_empty());
    assert!(rcg::frames(&parsed.records).len() > 5);
}

#[test]
fn corrupt_lines_are_named_and_skipped() {
    let text = String::from_utf8(read("rcssserver/goalie.rcg")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[30] = lines[30].replacen("((b) ", "((b) x", 1);
    lines[31] = "(bogus 1 2 3)".to_string();
    lines[32] = lines[32].replacen("(v h", "(v q", 1);
    let joined = lines.join("\n");
    let parsed = rcg::decode(joined.as_bytes());
    let at: Vec<usize> = parsed.errors.iter().map(|e| e.line).collect();
    assert_eq!(at, [31, 32, 33]);
    assert!(matches!(parsed.errors[0].kind, RcgErrorKind::BadValue(_)));
    assert_eq!(
        parsed.errors[1].kind,
        RcgErrorKind::UnknownKind("bogus".into())
    );
    assert!(parsed.errors[0].snippet.contains('x'));
    assert_eq!(parsed.records.len(), lines.len() - 3);

    // Not a log at all.
    let parsed = rcg::decode(b"hello\n");
    assert_eq!(parsed.errors[0].kind, RcgErrorKind::NoHeader);
    assert_eq!(parsed.errors[0].line, 1);
}

#[test]
fn monitor_show_lines_with_pm_and_tm() {
    let line = b"(show 12 (pm 2) (tm Alpha null 1 0) ((b) 1.5 -2 0 0) ((l 1) 0 0x9 -50 0 0 0 45 0 (v h 120) (fp 0 0) (s 8000 1 1 130600) (f r 3) (c 0 0 0 0 1 0 0 0 0 0 0 0)))";
    let r = rcg::decode_line(line).unwrap().unwrap();
    let Record::Show(s) = &r else { panic!() };
    assert_eq!(
        s.play_mode.and_then(rcg::play_mode_of_number),
        Some(PlayMode::TimeOver)
    );
    let t = s.team.as_ref().unwrap();
    assert_eq!(
        (t.left.as_deref(), t.right.as_deref()),
        (Some("Alpha"), None)
    );
    assert_eq!(s.players[0].focus, Some((Side::Right, 3)));
    let mut out = Vec::new();
    r.encode(&mut out);
    assert_eq!(out, line);
    assert_eq!(rcg::play_mode_number(PlayMode::PlayOn), 3);
    // Quantize, then %g: rcssserver's show-line numbers.
    let mut q = Vec::new();
    bridge::num::write_g6(&mut q, rcg::quantize(-47.631_849, rcg::PREC));
    assert_eq!(q, b"-47.6318");
}
