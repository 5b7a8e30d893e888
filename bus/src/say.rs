//! Team messages and the say codec: every in-play message in at most 10 characters.
//!
//! On a real rcssserver the only player-to-player channel is `(say "...")`, at most
//! `say_msg_size` = 10 characters, heard by teammates within `audio_cut_dist`. So every
//! in-play [`TeamMessage`] has a say encoding that fits: a one-character kind tag, then
//! the message's fields packed in mixed radix into one integer, written in base 71,
//! least significant digit first, in as few digits as needed (at most 9).
//!
//! The alphabet is the characters rcssserver accepts in a say message, from
//! `Player::parseCommand` in rcssserver's `src/player.cpp`:
//! `sscanf( buf, " \"%[-0-9a-zA-Z ().+*/?<>_]\" ) %n ", ... )`, less the space and the
//! parentheses, which would be ambiguous in the unquoted form `(say text)` and in the
//! `(hear ...)` message a listener parses. That leaves `0-9 a-z A-Z . + * / ? < > _ -`:
//! 71 characters, so 9 digits carry 71^9 > 2^55 values.
//!
//! Quantization: positions in 0.1 m over the field plus its surroundings (x in ±57.5 m,
//! y in ±39 m: the 105 x 68 m pitch of rcssserver's `PITCH_LENGTH` and `PITCH_WIDTH`, with
//! 5 m margins), ball velocity in 0.01 m/s within ±3 m/s (`ball_speed_max` = 3), and
//! cycles modulo [`CYCLE_MOD`]. Values outside the ranges are clamped; non-finite ones
//! are an error.

use config::comms::MessageKind;
use serde::{Deserialize, Serialize};

use crate::error::SayError;
use crate::keys::Unum;
use crate::shaping::SAY_MSG_SIZE;

/// The say alphabet, in digit order (see the module doc for its source).
pub const ALPHABET: &[u8; 71] =
    b"0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.+*/?<>_-";

const BASE: u64 = ALPHABET.len() as u64;

/// Cycles are sent modulo this; [`SayCodec::decode_at`] restores them from the cycle a
/// message was heard in (102.4 s of game time is far more than any message lives).
pub const CYCLE_MOD: u32 = 1024;

const X_HALF: f32 = 57.5;
const Y_HALF: f32 = 39.0;
const POS_STEP: f32 = 0.1;
const X_STEPS: u64 = 1151; // 0..=1150: -57.5..=57.5 by 0.1
const Y_STEPS: u64 = 781; // 0..=780: -39.0..=39.0 by 0.1
const V_MAX: f32 = 3.0;
const V_STEP: f32 = 0.01;
const V_STEPS: u64 = 601; // -3.00..=3.00 by 0.01
/// Formation positions a role switch can name (0..32).
pub const MAX_POSITIONS: u8 = 32;

/// What a player intends to do, told to teammates (CMUnited's "I'm going to the ball").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Intent {
    /// Going for the ball; others should not.
    GoToBall,
    /// Moving to support the ball holder.
    Support,
    /// Staying at the home position.
    HoldPosition,
    /// Dribbling towards the target.
    Dribble,
    /// Shooting at the target.
    Shoot,
    /// Clearing the ball away.
    Clear,
    /// Asking for a pass at the target.
    WantPass,
    /// Marking an opponent near the target.
    Marking,
}

impl Intent {
    const ALL: [Intent; 8] = [
        Intent::GoToBall,
        Intent::Support,
        Intent::HoldPosition,
        Intent::Dribble,
        Intent::Shoot,
        Intent::Clear,
        Intent::WantPass,
        Intent::Marking,
    ];
}

/// An in-play message between teammates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum TeamMessage {
    /// The sender's estimate of the ball.
    Ball {
        /// Position, metres.
        pos: (f32, f32),
        /// Velocity, metres per cycle.
        vel: (f32, f32),
        /// The cycle of the estimate.
        cycle: u32,
    },
    /// What the sender is about to do, and where.
    Intent {
        /// The intention.
        intent: Intent,
        /// Where, metres.
        target: (f32, f32),
        /// The cycle it was decided.
        cycle: u32,
    },
    /// The sender takes formation position `position`, swapping with a teammate if any.
    RoleSwitch {
        /// The formation position index (0..[`MAX_POSITIONS`]).
        position: u8,
        /// The teammate who takes the sender's old position.
        swap_with: Option<Unum>,
        /// The cycle of the switch.
        cycle: u32,
    },
    /// A captain's marking assignment: `marker` marks opponent number `opponent`.
    Mark {
        /// The teammate who marks.
        marker: Unum,
        /// The opponent's uniform number.
        opponent: Unum,
        /// The cycle of the assignment.
        cycle: u32,
    },
    /// The sender passes to `receiver`, aiming at `target`.
    Pass {
        /// The intended receiver.
        receiver: Unum,
        /// Where the ball is kicked to, metres.
        target: (f32, f32),
        /// The cycle of the kick.
        cycle: u32,
    },
}

impl TeamMessage {
    /// The message kind (for shaping and the key).
    pub fn kind(&self) -> MessageKind {
        match self {
            TeamMessage::Ball { .. } => MessageKind::Ball,
            TeamMessage::Intent { .. } => MessageKind::Intent,
            TeamMessage::RoleSwitch { .. } => MessageKind::RoleSwitch,
            TeamMessage::Mark { .. } => MessageKind::Mark,
            TeamMessage::Pass { .. } => MessageKind::Pass,
        }
    }

    /// The cycle the message is about.
    pub fn cycle(&self) -> u32 {
        match *self {
            TeamMessage::Ball { cycle, .. }
            | TeamMessage::Intent { cycle, .. }
            | TeamMessage::RoleSwitch { cycle, .. }
            | TeamMessage::Mark { cycle, .. }
            | TeamMessage::Pass { cycle, .. } => cycle,
        }
    }

    fn with_cycle(mut self, c: u32) -> Self {
        match &mut self {
            TeamMessage::Ball { cycle, .. }
            | TeamMessage::Intent { cycle, .. }
            | TeamMessage::RoleSwitch { cycle, .. }
            | TeamMessage::Mark { cycle, .. }
            | TeamMessage::Pass { cycle, .. } => *cycle = c,
        }
        self
    }
}

/// Mixed-radix packing into one integer, checked: a value must be below its radix.
struct Packer {
    value: u64,
    scale: u64,
}

impl Packer {
    fn new() -> Self {
        Packer { value: 0, scale: 1 }
    }

    fn push(&mut self, v: u64, radix: u64) {
        debug_assert!(v < radix);
        self.value += v * self.scale;
        self.scale *= radix;
    }
}

struct Unpacker(u64);

impl Unpacker {
    fn pop(&mut self, radix: u64) -> u64 {
        let v = self.0 % radix;
        self.0 /= radix;
        v
    }

    fn finish(self) -> Result<(), SayError> {
        if self.0 == 0 {
            Ok(())
        } else {
            Err(SayError::Range)
        }
    }
}

fn quantize(
    v: f32,
    half: f32,
    step: f32,
    steps: u64,
    field: &'static str,
) -> Result<u64, SayError> {
    if !v.is_finite() {
        return Err(SayError::Field(field));
    }
    let q = ((v.clamp(-half, half) + half) / step).round();
    Ok((q as u64).min(steps - 1))
}

fn dequantize(q: u64, half: f32, step: f32) -> f32 {
    q as f32 * step - half
}

fn push_point(p: &mut Packer, pt: (f32, f32), field: &'static str) -> Result<(), SayError> {
    p.push(quantize(pt.0, X_HALF, POS_STEP, X_STEPS, field)?, X_STEPS);
    p.push(quantize(pt.1, Y_HALF, POS_STEP, Y_STEPS, field)?, Y_STEPS);
    Ok(())
}

fn pop_point(u: &mut Unpacker) -> (f32, f32) {
    let x = dequantize(u.pop(X_STEPS), X_HALF, POS_STEP);
    let y = dequantize(u.pop(Y_STEPS), Y_HALF, POS_STEP);
    (x, y)
}

fn pop_unum(u: &mut Unpacker) -> Result<Unum, SayError> {
    Unum::new(u.pop(11) as u8 + 1).map_err(|_| SayError::Range)
}

const TAGS: [(u8, MessageKind); 5] = [
    (b'b', MessageKind::Ball),
    (b'i', MessageKind::Intent),
    (b'r', MessageKind::RoleSwitch),
    (b'm', MessageKind::Mark),
    (b'p', MessageKind::Pass),
];

fn digit_value(c: u8) -> Option<u64> {
    match c {
        b'0'..=b'9' => Some(u64::from(c - b'0')),
        b'a'..=b'z' => Some(u64::from(c - b'a') + 10),
        b'A'..=b'Z' => Some(u64::from(c - b'A') + 36),
        _ => ALPHABET[62..]
            .iter()
            .position(|&a| a == c)
            .map(|i| i as u64 + 62),
    }
}

/// The say codec (stateless).
pub struct SayCodec;

impl SayCodec {
    /// Encodes `msg` in at most `say_msg_size` (10) characters of the say alphabet.
    pub fn encode(msg: &TeamMessage) -> Result<String, SayError> {
        let mut p = Packer::new();
        let cycle = u64::from(msg.cycle() % CYCLE_MOD);
        match *msg {
            TeamMessage::Ball { pos, vel, .. } => {
                push_point(&mut p, pos, "ball position")?;
                p.push(
                    quantize(vel.0, V_MAX, V_STEP, V_STEPS, "ball velocity")?,
                    V_STEPS,
                );
                p.push(
                    quantize(vel.1, V_MAX, V_STEP, V_STEPS, "ball velocity")?,
                    V_STEPS,
                );
            }
            TeamMessage::Intent { intent, target, .. } => {
                let i = Intent::ALL.iter().position(|x| *x == intent).unwrap_or(0);
                p.push(i as u64, Intent::ALL.len() as u64);
                push_point(&mut p, target, "intent target")?;
            }
            TeamMessage::RoleSwitch {
                position,
                swap_with,
                ..
            } => {
                if position >= MAX_POSITIONS {
                    return Err(SayError::Field("role position"));
                }
                p.push(u64::from(position), u64::from(MAX_POSITIONS));
                p.push(swap_with.map_or(0, |u| u64::from(u.get())), 12);
            }
            TeamMessage::Mark {
                marker, opponent, ..
            } => {
                p.push(u64::from(marker.get() - 1), 11);
                p.push(u64::from(opponent.get() - 1), 11);
            }
            TeamMessage::Pass {
                receiver, target, ..
            } => {
                p.push(u64::from(receiver.get() - 1), 11);
                push_point(&mut p, target, "pass target")?;
            }
        }
        p.push(cycle, u64::from(CYCLE_MOD));
        let tag = TAGS
            .iter()
            .find(|(_, k)| *k == msg.kind())
            .map_or(b'?', |(t, _)| *t);
        let mut out = String::with_capacity(SAY_MSG_SIZE);
        out.push(char::from(tag));
        let mut v = p.value;
        loop {
            out.push(char::from(ALPHABET[(v % BASE) as usize]));
            v /= BASE;
            if v == 0 {
                break;
            }
        }
        debug_assert!(out.len() <= SAY_MSG_SIZE);
        Ok(out)
    }

    /// The length of `msg`'s say encoding, or `None` if it cannot be encoded.
    pub fn encoded_len(msg: &TeamMessage) -> Option<usize> {
        Self::encode(msg).ok().map(|s| s.len())
    }

    /// Decodes a say text. The cycle comes back modulo [`CYCLE_MOD`]; see
    /// [`SayCodec::decode_at`]. Only canonical encodings (as [`SayCodec::encode`] writes
    /// them) are accepted, so decode and encode are inverse on what decodes.
    pub fn decode(text: &str) -> Result<TeamMessage, SayError> {
        let b = text.as_bytes();
        let n = text.chars().count();
        if !(2..=SAY_MSG_SIZE).contains(&n) || b.len() != n {
            if let Some(c) = text.chars().find(|c| !c.is_ascii()) {
                return Err(SayError::Char(c));
            }
            return Err(SayError::Length(n));
        }
        let kind = TAGS
            .iter()
            .find(|(t, _)| *t == b[0])
            .map(|(_, k)| *k)
            .ok_or(SayError::Tag(char::from(b[0])))?;
        let digits = &b[1..];
        if digits.len() > 1 && digits.last() == Some(&b'0') {
            return Err(SayError::Range); // not minimal: a leading zero digit
        }
        let mut v: u64 = 0;
        for &c in digits.iter().rev() {
            let d = digit_value(c).ok_or(SayError::Char(char::from(c)))?;
            v = v
                .checked_mul(BASE)
                .and_then(|v| v.checked_add(d))
                .ok_or(SayError::Range)?;
        }
        let mut u = Unpacker(v);
        let msg = match kind {
            MessageKind::Ball => {
                let pos = pop_point(&mut u);
                let vx = dequantize(u.pop(V_STEPS), V_MAX, V_STEP);
                let vy = dequantize(u.pop(V_STEPS), V_MAX, V_STEP);
                TeamMessage::Ball {
                    pos,
                    vel: (vx, vy),
                    cycle: 0,
                }
            }
            MessageKind::Intent => {
                let intent = Intent::ALL[u.pop(Intent::ALL.len() as u64) as usize];
                TeamMessage::Intent {
                    intent,
                    target: pop_point(&mut u),
                    cycle: 0,
                }
            }
            MessageKind::RoleSwitch => {
                let position = u.pop(u64::from(MAX_POSITIONS)) as u8;
                let swap_with = match u.pop(12) {
                    0 => None,
                    n => Some(Unum::new(n as u8).map_err(|_| SayError::Range)?),
                };
                TeamMessage::RoleSwitch {
                    position,
                    swap_with,
                    cycle: 0,
                }
            }
            MessageKind::Mark => TeamMessage::Mark {
                marker: pop_unum(&mut u)?,
                opponent: pop_unum(&mut u)?,
                cycle: 0,
            },
            _ => TeamMessage::Pass {
                receiver: pop_unum(&mut u)?,
                target: pop_point(&mut u),
                cycle: 0,
            },
        };
        let cycle = u.pop(u64::from(CYCLE_MOD)) as u32;
        u.finish()?;
        Ok(msg.with_cycle(cycle))
    }

    /// Decodes a text heard in cycle `heard`, restoring the full cycle: the latest cycle
    /// not after `heard` with the sent residue modulo [`CYCLE_MOD`].
    pub fn decode_at(text: &str, heard: u32) -> Result<TeamMessage, SayError> {
        let m = Self::decode(text)?;
        let r = m.cycle();
        let base = heard - heard % CYCLE_MOD;
        let c = if base + r <= heard {
            base + r
        } else {
            base.checked_sub(CYCLE_MOD).map_or(r, |b| b + r)
        };
        Ok(m.with_cycle(c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn u(n: u8) -> Unum {
        Unum::new(n).unwrap()
    }

    #[test]
    fn the_alphabet_is_rcssservers_less_space_and_parens() {
        let expected: Vec<u8> = (b'0'..=b'9')
            .chain(b'a'..=b'z')
            .chain(b'A'..=b'Z')
            .chain(*b".+*/?<>_-")
            .collect();
        assert_eq!(ALPHABET.as_slice(), expected.as_slice());
        for (i, &c) in ALPHABET.iter().enumerate() {
            assert_eq!(digit_value(c), Some(i as u64));
        }
        assert_eq!(digit_value(b' '), None);
        assert_eq!(digit_value(b'('), None);
    }

    #[test]
    fn every_kind_fits_in_ten_characters() {
        // The largest value of each kind must encode in 10 characters.
        let msgs = [
            TeamMessage::Ball {
                pos: (57.5, 39.0),
                vel: (3.0, 3.0),
                cycle: 1023,
            },
            TeamMessage::Intent {
                intent: Intent::Marking,
                target: (57.5, 39.0),
                cycle: 1023,
            },
            TeamMessage::RoleSwitch {
                position: 31,
                swap_with: Some(u(11)),
                cycle: 1023,
            },
            TeamMessage::Mark {
                marker: u(11),
                opponent: u(11),
                cycle: 1023,
            },
            TeamMessage::Pass {
                receiver: u(11),
                target: (57.5, 39.0),
                cycle: 1023,
            },
        ];
        for m in msgs {
            let s = SayCodec::encode(&m).unwrap();
            assert!(s.len() <= 10, "{m:?} -> {s}");
            assert_eq!(SayCodec::decode(&s).unwrap().kind(), m.kind());
        }
    }

    #[test]
    fn ball_round_trip_and_clamping() {
        let m = TeamMessage::Ball {
            pos: (-12.34, 20.06),
            vel: (1.234, -0.5),
            cycle: 3000,
        };
        let s = SayCodec::encode(&m).unwrap();
        let TeamMessage::Ball { pos, vel, cycle } = SayCodec::decode(&s).unwrap() else {
            panic!("not a ball message: {s}");
        };
        assert!((pos.0 + 12.3).abs() < 1e-3 && (pos.1 - 20.1).abs() < 1e-3);
        assert!((vel.0 - 1.23).abs() < 1e-3 && (vel.1 + 0.5).abs() < 1e-3);
        assert_eq!(cycle, 3000 % CYCLE_MOD);
        let far = TeamMessage::Ball {
            pos: (100.0, -100.0),
            vel: (9.0, -9.0),
            cycle: 0,
        };
        let TeamMessage::Ball { pos, vel, .. } =
            SayCodec::decode(&SayCodec::encode(&far).unwrap()).unwrap()
        else {
            panic!()
        };
        assert_eq!(pos, (57.5, -39.0));
        assert!((vel.0 - 3.0).abs() < 1e-4 && (vel.1 + 3.0).abs() < 1e-4);
    }

    #[test]
    fn non_finite_fields_are_refused() {
        let m = TeamMessage::Pass {
            receiver: u(3),
            target: (f32::NAN, 0.0),
            cycle: 1,
        };
        assert_eq!(SayCodec::encode(&m), Err(SayError::Field("pass target")));
        let r = TeamMessage::RoleSwitch {
            position: 40,
            swap_with: None,
            cycle: 1,
        };
        assert!(SayCodec::encode(&r).is_err());
    }

    #[test]
    fn bad_texts_are_errors() {
        assert_eq!(SayCodec::decode(""), Err(SayError::Length(0)));
        assert_eq!(SayCodec::decode("b"), Err(SayError::Length(1)));
        assert_eq!(SayCodec::decode("b0123456789"), Err(SayError::Length(11)));
        assert_eq!(SayCodec::decode("x12"), Err(SayError::Tag('x')));
        assert_eq!(SayCodec::decode("b1 2"), Err(SayError::Char(' ')));
        assert_eq!(SayCodec::decode("bé"), Err(SayError::Char('é')));
        assert_eq!(SayCodec::decode("m10"), Err(SayError::Range));
        assert_eq!(SayCodec::decode("m----"), Err(SayError::Range));
    }

    #[test]
    fn cycles_are_restored_from_the_hearing_cycle() {
        let m = TeamMessage::Mark {
            marker: u(4),
            opponent: u(9),
            cycle: 2047,
        };
        let s = SayCodec::encode(&m).unwrap();
        assert_eq!(SayCodec::decode_at(&s, 2048).unwrap().cycle(), 2047);
        assert_eq!(SayCodec::decode_at(&s, 2047).unwrap().cycle(), 2047);
        let m0 = m.with_cycle(5);
        let s0 = SayCodec::encode(&m0).unwrap();
        assert_eq!(SayCodec::decode_at(&s0, 1030).unwrap().cycle(), 1029);
        assert_eq!(SayCodec::decode_at(&s0, 3).unwrap().cycle(), 5);
    }
}
