//! Regressions found by running real clients (helios-base) and the real rcssserver 19
//! against lockerroom (issue 12). Each case failed before its fix.

use bridge::server_msg::{Heard, ServerMessage};
use bridge::{AnyMessage, ClientKind};

fn decode_coach(line: &[u8]) -> ServerMessage {
    match AnyMessage::decode(ClientKind::OnlineCoach, true, line) {
        Ok(bridge::Decoded {
            message: AnyMessage::Server(m),
            ..
        }) => m,
        other => panic!("{}: {other:?}", String::from_utf8_lossy(line)),
    }
}

/// An online coach hears a goalie's say with `goalie` after the uniform number
/// (346 decode failures in one real helios-base match).
#[test]
fn a_goalie_heard_by_the_coach_decodes_and_encodes_byte_for_byte() {
    let line = br#"(hear 1969 (p "HELIOS_B" 1 goalie) "RkfZO L0(o")"#;
    let m = decode_coach(line);
    match &m {
        ServerMessage::Hear {
            time: 1969,
            heard:
                Heard::Player {
                    team,
                    unum: 1,
                    goalie: true,
                    msg,
                },
        } => {
            assert_eq!(team.as_str(), "HELIOS_B");
            assert_eq!(msg, "RkfZO L0(o");
        }
        other => panic!("{other:?}"),
    }
    let mut out = Vec::new();
    m.encode(&mut out);
    assert_eq!(out.strip_suffix(b"\0").unwrap_or(&out), &line[..]);

    let plain = br#"(hear 12 (p "HELIOS_B" 7) "xyz")"#;
    let m = decode_coach(plain);
    assert!(matches!(
        m,
        ServerMessage::Hear {
            heard: Heard::Player { goalie: false, .. },
            ..
        }
    ));
    let mut out = Vec::new();
    m.encode(&mut out);
    assert_eq!(out.strip_suffix(b"\0").unwrap_or(&out), &plain[..]);
}

/// rcssserver tells an online coach each player's clang versions with the player's
/// short name, `goalie` included: `(clang (ver (p "LOCKER" 1 goalie) 7 16))` failed to
/// decode once a game against helios-base on rcssserver 19.
#[test]
fn a_goalies_clang_versions_decode_and_encode_byte_for_byte() {
    for (line, want_goalie) in [
        (&br#"(clang (ver (p "LOCKER" 1 goalie) 7 16))"#[..], true),
        (&br#"(clang (ver (p "LOCKER" 4) 7 16))"#[..], false),
    ] {
        let m = decode_coach(line);
        match &m {
            ServerMessage::ClangVersion {
                team,
                goalie,
                min: 7,
                max: 16,
                ..
            } => {
                assert_eq!(team.as_str(), "LOCKER");
                assert_eq!(*goalie, want_goalie);
            }
            other => panic!("{other:?}"),
        }
        let mut out = Vec::new();
        m.encode(&mut out);
        assert_eq!(out.strip_suffix(b"\0").unwrap_or(&out), line);
    }
    let bad = br#"(clang (ver (p "LOCKER" 1 keeper) 7 16))"#;
    let e = AnyMessage::decode(ClientKind::OnlineCoach, true, bad).unwrap_err();
    assert_eq!(e.offset, 26, "{e}");
}

#[test]
fn a_wrong_speaker_marker_is_an_error_that_points_at_it() {
    let line = br#"(hear 12 (p "HELIOS_B" 7 keeper) "xyz")"#;
    let e = AnyMessage::decode(ClientKind::OnlineCoach, true, line).unwrap_err();
    assert_eq!(e.offset, 25, "{e}");
}
