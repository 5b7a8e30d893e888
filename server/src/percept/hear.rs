//! What players hear (rcssserver `audio.cpp`, `AudioSenderPlayerv8`).
//!
//! A player's `say` is delivered in the next cycle, after `sense_body`:
//! - to the speaker itself as `(hear T self "msg")` (it costs no capacity);
//! - to every other player within `audio_cut_dist`, as `(hear T DIR our UNUM "msg")`
//!   or `(hear T DIR opp "msg")`, where DIR is the speaker's direction relative to the
//!   listener's head, while the listener's hear capacity for that team allows it:
//!   capacity starts at `hear_max`, grows by `hear_inc` per cycle up to `hear_max`, and a
//!   heard message costs `hear_decay`. The speaker named by `attentionto` is heard
//!   first; the others of a team follow in speaking order;
//! - `(ear (on|off [TEAM] [partial|complete]))` switches complete hearing (the message)
//!   and partial hearing (only who spoke: `(hear T our UNUM)`, `(hear T opp)`) per
//!   team; both are on by default, and complete wins when both are on
//!   (rcssserver `Player::ear`, `AudioSenderPlayerv8`).
//!
//! Referee, trainer and online-coach messages bypass all of this.

use bridge::server_msg::Heard;
use bridge::types::Side;

use super::geom::{Vec2, normalize_angle, rad2ideg_round};

/// One `say` of the last cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct Said {
    pub side: Side,
    pub unum: u8,
    pub pos: Vec2,
    pub msg: String,
}

/// A listener's audio state, owned by its session.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ear {
    /// Hear capacity for teammates / opponents.
    pub capacity: [i32; 2],
    /// Complete hearing of teammates / opponents.
    pub complete: [bool; 2],
    /// Partial hearing of teammates / opponents.
    pub partial: [bool; 2],
    /// `attentionto`: the teammate or opponent listened to first.
    pub attention: Option<(Side, u8)>,
}

impl Ear {
    pub fn new(hear_max: i32) -> Ear {
        Ear {
            capacity: [hear_max, hear_max],
            complete: [true, true],
            partial: [true, true],
            attention: None,
        }
    }

    /// Once per cycle: capacity += `hear_inc`, at most `hear_max`.
    pub fn regenerate(&mut self, hear_inc: i32, hear_max: i32) {
        for c in &mut self.capacity {
            *c = c.saturating_add(hear_inc).min(hear_max);
        }
    }
}

/// The limits from `server_param`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AudioParams {
    pub audio_cut_dist: f64,
    pub hear_decay: i32,
}

/// The listener as audio needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Listener {
    pub side: Side,
    pub unum: u8,
    pub pos: Vec2,
    /// Global head direction (body + neck), radians.
    pub head: f64,
}

/// Deliver the last cycle's says to one listener; `emit` gets each heard message in
/// order. The capacity in `ear` is charged.
pub fn deliver(
    listener: &Listener,
    ear: &mut Ear,
    said: &[Said],
    params: &AudioParams,
    mut emit: impl FnMut(Heard),
) {
    for s in said {
        if s.side == listener.side && s.unum == listener.unum {
            emit(Heard::SelfSay(s.msg.clone()));
        }
    }
    let audible = |s: &Said| {
        !(s.side == listener.side && s.unum == listener.unum)
            && s.pos.dist(listener.pos) <= params.audio_cut_dist
    };
    for team in 0..2 {
        let team_side = if team == 0 {
            listener.side
        } else {
            listener.side.opposite()
        };
        if !ear.complete[team] && !ear.partial[team] {
            continue;
        }
        let complete = ear.complete[team];
        let focus = ear.attention.filter(|a| a.0 == team_side);
        let focused = said
            .iter()
            .filter(|s| s.side == team_side && audible(s))
            .filter(|s| focus.is_some_and(|f| f.1 == s.unum));
        let rest = said
            .iter()
            .filter(|s| s.side == team_side && audible(s))
            .filter(|s| focus.is_none_or(|f| f.1 != s.unum));
        for s in focused.chain(rest) {
            if ear.capacity[team] < params.hear_decay {
                break;
            }
            ear.capacity[team] -= params.hear_decay;
            let dir = f64::from(rad2ideg_round(normalize_angle(
                s.pos.minus(listener.pos).th() - listener.head,
            )));
            emit(match (team == 0, complete) {
                (true, true) => Heard::Teammate {
                    dir,
                    unum: s.unum,
                    msg: s.msg.clone(),
                },
                (true, false) => Heard::TeammateShort { unum: s.unum },
                (false, true) => Heard::Opponent {
                    dir,
                    msg: s.msg.clone(),
                },
                (false, false) => Heard::OpponentShort,
            });
        }
    }
}

/// CLang message versions, for `(unsupported_clang)`: rcssserver relays an online
/// coach's message to a player only when the player's `(clang (ver MIN MAX))` covers
/// the message's version (freeform, info and advice are version 7; define, meta, rule
/// and del version 8).
pub fn clang_version(kind: &str) -> u32 {
    match kind {
        "define" | "meta" | "rule" | "del" => 8,
        _ => 7,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn said(side: Side, unum: u8, x: f64, msg: &str) -> Said {
        Said {
            side,
            unum,
            pos: Vec2::new(x, 0.0),
            msg: msg.into(),
        }
    }

    #[test]
    fn capacity_attention_and_self() {
        let me = Listener {
            side: Side::Left,
            unum: 2,
            pos: Vec2::ZERO,
            head: 0.0,
        };
        let params = AudioParams {
            audio_cut_dist: 50.0,
            hear_decay: 1,
        };
        let mut ear = Ear::new(1);
        ear.attention = Some((Side::Left, 3));
        let msgs = [
            said(Side::Left, 4, 10.0, "four"),
            said(Side::Left, 3, -10.0, "three"),
            said(Side::Right, 1, 60.0, "far"),
            said(Side::Right, 2, 5.0, "opp"),
            said(Side::Left, 2, 0.0, "me"),
        ];
        let mut got = Vec::new();
        deliver(&me, &mut ear, &msgs, &params, |h| got.push(h));
        assert_eq!(
            got,
            vec![
                Heard::SelfSay("me".into()),
                Heard::Teammate {
                    dir: 180.0,
                    unum: 3,
                    msg: "three".into()
                },
                Heard::Opponent {
                    dir: 0.0,
                    msg: "opp".into()
                },
            ]
        );
        assert_eq!(ear.capacity, [0, 0]);
        got.clear();
        deliver(&me, &mut ear, &msgs[..1], &params, |h| got.push(h));
        assert!(got.is_empty(), "no capacity left");
        ear.regenerate(1, 1);
        ear.complete[0] = false;
        ear.partial[0] = false;
        deliver(&me, &mut ear, &msgs[..1], &params, |h| got.push(h));
        assert!(got.is_empty(), "ear off for teammates");
        ear.partial[0] = true;
        deliver(&me, &mut ear, &msgs[..1], &params, |h| got.push(h));
        assert_eq!(
            got,
            vec![Heard::TeammateShort { unum: 4 }],
            "partial hearing"
        );
    }
}
