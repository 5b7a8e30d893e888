//! `sense_body`: the player's own state, sent every cycle.
//!
//! Fields are read by name, so every protocol version parses with one decoder: v15
//! lacks `change_focus` and `focus_point` (both v18+/v19), which are `Option`s here.

use serde::{Deserialize, Serialize};

use crate::error::{ErrorKind, Warning};
use crate::lex::{Lexer, Result};
use crate::num::{write_g6, write_int};
use crate::types::{Side, ViewQuality, ViewWidth};

/// The arm, for `pointto` (`(arm (movable N) (expires N) (target DIST DIR) (count N))`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Arm {
    pub movable: u32,
    pub expires: u32,
    pub target: (f64, f64),
    pub count: u32,
}

/// The attention focus set by `attentionto` (`(focus (target none|l 3) (count N))`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Focus {
    pub target: Option<(Side, u8)>,
    pub count: u32,
}

/// `(tackle (expires N) (count N))`
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Tackle {
    pub expires: u32,
    pub count: u32,
}

/// What the player collided with during the last step (`(collision none)` or a list of
/// `(ball)`, `(player)`, `(post)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Collision {
    pub ball: bool,
    pub player: bool,
    pub post: bool,
}

/// Cards shown by the referee.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Card {
    #[default]
    None,
    Yellow,
    Red,
}

/// `(foul (charged N) (card none|yellow|red))`
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Foul {
    pub charged: u32,
    pub card: Card,
}

/// `(sense_body T ...)`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SenseBody {
    pub time: u32,
    pub view_quality: ViewQuality,
    pub view_width: ViewWidth,
    pub stamina: f64,
    pub effort: f64,
    /// Stamina capacity (v13+).
    pub capacity: f64,
    /// Speed amount (rounded to 0.01) and direction relative to the head (degrees).
    pub speed: (f64, f64),
    pub head_angle: f64,
    pub kick: u32,
    pub dash: u32,
    pub turn: u32,
    pub say: u32,
    pub turn_neck: u32,
    pub catch: u32,
    pub r#move: u32,
    pub change_view: u32,
    /// `change_focus` count (v19).
    pub change_focus: Option<u32>,
    pub arm: Arm,
    pub focus: Focus,
    pub tackle: Tackle,
    pub collision: Collision,
    pub foul: Foul,
    /// Focus point distance and direction (v19).
    pub focus_point: Option<(f64, f64)>,
}

impl Default for SenseBody {
    fn default() -> Self {
        SenseBody {
            time: 0,
            view_quality: ViewQuality::High,
            view_width: ViewWidth::Normal,
            stamina: 8000.0,
            effort: 1.0,
            capacity: 130600.0,
            speed: (0.0, 0.0),
            head_angle: 0.0,
            kick: 0,
            dash: 0,
            turn: 0,
            say: 0,
            turn_neck: 0,
            catch: 0,
            r#move: 0,
            change_view: 0,
            change_focus: None,
            arm: Arm::default(),
            focus: Focus::default(),
            tackle: Tackle::default(),
            collision: Collision::default(),
            foul: Foul::default(),
            focus_point: None,
        }
    }
}

fn counted(lx: &mut Lexer<'_>, key: &'static str) -> Result<u32> {
    lx.open()?;
    lx.keyword(key)?;
    let v = lx.int_as::<u32>(key)?;
    lx.close()?;
    Ok(v)
}

/// The same, for the literal `(key ` as rcssserver writes it, with the generic path as
/// the fallback.
#[inline(always)]
fn counted_lit(lx: &mut Lexer<'_>, lit: &'static [u8], key: &'static str) -> Result<u32> {
    if !lx.eat(lit) {
        return counted(lx, key);
    }
    let v = lx.int_as::<u32>(key)?;
    lx.close()?;
    Ok(v)
}

/// The fields in the order rcssserver writes them: checking the expected one first
/// makes the key lookup one comparison per field instead of a chain.
const FIELD_ORDER: [&[u8]; 19] = [
    b"view_mode",
    b"stamina",
    b"speed",
    b"head_angle",
    b"kick",
    b"dash",
    b"turn",
    b"say",
    b"turn_neck",
    b"catch",
    b"move",
    b"change_view",
    b"change_focus",
    b"arm",
    b"focus",
    b"tackle",
    b"collision",
    b"foul",
    b"focus_point",
];

/// `FIELD_ORDER` as the literal bytes that open each field.
const FIELD_LITS: [&[u8]; 19] = [
    b"(view_mode ",
    b"(stamina ",
    b"(speed ",
    b"(head_angle ",
    b"(kick ",
    b"(dash ",
    b"(turn ",
    b"(say ",
    b"(turn_neck ",
    b"(catch ",
    b"(move ",
    b"(change_view ",
    b"(change_focus ",
    b"(arm ",
    b"(focus ",
    b"(tackle ",
    b"(collision ",
    b"(foul ",
    b"(focus_point ",
];

#[inline]
fn field_index(key: &[u8], expect: usize) -> Option<usize> {
    if FIELD_ORDER.get(expect) == Some(&key) {
        return Some(expect);
    }
    FIELD_ORDER.iter().position(|k| *k == key)
}

impl SenseBody {
    pub(crate) fn parse_body(lx: &mut Lexer<'_>, warnings: &mut Vec<Warning>) -> Result<SenseBody> {
        let mut sb = SenseBody {
            time: lx.int_as::<u32>("time")?,
            ..SenseBody::default()
        };
        let mut expect = 0usize;
        loop {
            // Fast path: the next field is the one rcssserver writes next.
            let start;
            let idx = if expect < FIELD_LITS.len() && lx.eat(FIELD_LITS[expect]) {
                start = lx.pos - FIELD_LITS[expect].len() + 1;
                Some(expect)
            } else if lx.try_open() {
                start = lx.pos;
                let key = lx.atom()?;
                field_index(key, expect)
            } else {
                break;
            };
            if let Some(i) = idx {
                expect = i + 1;
            }
            match idx {
                Some(0) => {
                    let q = lx.atom()?;
                    sb.view_quality = ViewQuality::parse(q)
                        .ok_or_else(|| lx.err_at(start, ErrorKind::BadValue("view quality")))?;
                    let w = lx.atom()?;
                    sb.view_width = ViewWidth::parse(w)
                        .ok_or_else(|| lx.err_at(start, ErrorKind::BadValue("view width")))?;
                }
                Some(1) => {
                    sb.stamina = lx.f64("stamina")?;
                    sb.effort = lx.f64("effort")?;
                    if lx.peek_number() {
                        sb.capacity = lx.f64("capacity")?;
                    }
                }
                Some(2) => sb.speed = (lx.f64("speed")?, lx.f64("speed direction")?),
                Some(3) => sb.head_angle = lx.f64("head_angle")?,
                Some(4) => sb.kick = lx.int_as("kick count")?,
                Some(5) => sb.dash = lx.int_as("dash count")?,
                Some(6) => sb.turn = lx.int_as("turn count")?,
                Some(7) => sb.say = lx.int_as("say count")?,
                Some(8) => sb.turn_neck = lx.int_as("turn_neck count")?,
                Some(9) => sb.catch = lx.int_as("catch count")?,
                Some(10) => sb.r#move = lx.int_as("move count")?,
                Some(11) => sb.change_view = lx.int_as("change_view count")?,
                Some(12) => sb.change_focus = Some(lx.int_as("change_focus count")?),
                Some(13) => {
                    sb.arm.movable = counted_lit(lx, b"(movable ", "movable")?;
                    sb.arm.expires = counted_lit(lx, b"(expires ", "expires")?;
                    lx.open()?;
                    lx.keyword("target")?;
                    sb.arm.target = (
                        lx.f64("arm target distance")?,
                        lx.f64("arm target direction")?,
                    );
                    lx.close()?;
                    sb.arm.count = counted_lit(lx, b"(count ", "count")?;
                }
                Some(14) => {
                    lx.open()?;
                    lx.keyword("target")?;
                    let s = lx.atom()?;
                    sb.focus.target = if s == b"none" {
                        None
                    } else {
                        let side = Side::parse(s)
                            .ok_or_else(|| lx.err_at(start, ErrorKind::BadValue("focus side")))?;
                        Some((side, lx.int_as::<u8>("focus unum")?))
                    };
                    lx.close()?;
                    sb.focus.count = counted_lit(lx, b"(count ", "count")?;
                }
                Some(15) => {
                    sb.tackle.expires = counted_lit(lx, b"(expires ", "expires")?;
                    sb.tackle.count = counted_lit(lx, b"(count ", "count")?;
                }
                Some(16) => {
                    sb.collision = Collision::default();
                    if lx.peek() != Some(b'(') {
                        lx.keyword("none")?;
                    }
                    while lx.try_open() {
                        let s = lx.pos;
                        match lx.atom()? {
                            b"ball" => sb.collision.ball = true,
                            b"player" => sb.collision.player = true,
                            b"post" => sb.collision.post = true,
                            _ => return Err(lx.err_at(s, ErrorKind::BadValue("collision"))),
                        }
                        lx.close()?;
                    }
                }
                Some(17) => {
                    sb.foul.charged = counted_lit(lx, b"(charged ", "charged")?;
                    lx.open()?;
                    lx.keyword("card")?;
                    let s = lx.pos;
                    sb.foul.card = match lx.atom()? {
                        b"none" => Card::None,
                        b"yellow" => Card::Yellow,
                        b"red" => Card::Red,
                        _ => return Err(lx.err_at(s, ErrorKind::BadValue("card"))),
                    };
                    lx.close()?;
                }
                Some(18) => {
                    sb.focus_point = Some((lx.f64("focus distance")?, lx.f64("focus direction")?))
                }
                Some(_) | None => {
                    // An unknown field from a newer server: keep it as a warning.
                    lx.pos = start;
                    let text = lx.rest_of_list()?;
                    warnings.push(Warning {
                        offset: start,
                        text: crate::error::latin1(text),
                    });
                }
            }
            lx.close()?;
        }
        Ok(sb)
    }

    pub fn write(&self, out: &mut Vec<u8>) {
        fn n(out: &mut Vec<u8>, key: &str, v: u32) {
            out.extend_from_slice(b" (");
            out.extend_from_slice(key.as_bytes());
            out.push(b' ');
            write_int(out, i64::from(v));
            out.push(b')');
        }
        out.extend_from_slice(b"(sense_body ");
        write_int(out, i64::from(self.time));
        out.extend_from_slice(b" (view_mode ");
        out.extend_from_slice(self.view_quality.as_str().as_bytes());
        out.push(b' ');
        out.extend_from_slice(self.view_width.as_str().as_bytes());
        out.extend_from_slice(b") (stamina ");
        write_g6(out, self.stamina);
        out.push(b' ');
        write_g6(out, self.effort);
        out.push(b' ');
        write_g6(out, self.capacity);
        out.extend_from_slice(b") (speed ");
        write_g6(out, self.speed.0);
        out.push(b' ');
        write_g6(out, self.speed.1);
        out.extend_from_slice(b") (head_angle ");
        write_g6(out, self.head_angle);
        out.push(b')');
        n(out, "kick", self.kick);
        n(out, "dash", self.dash);
        n(out, "turn", self.turn);
        n(out, "say", self.say);
        n(out, "turn_neck", self.turn_neck);
        n(out, "catch", self.catch);
        n(out, "move", self.r#move);
        n(out, "change_view", self.change_view);
        if let Some(c) = self.change_focus {
            n(out, "change_focus", c);
        }
        out.extend_from_slice(b" (arm (movable ");
        write_int(out, i64::from(self.arm.movable));
        out.extend_from_slice(b") (expires ");
        write_int(out, i64::from(self.arm.expires));
        out.extend_from_slice(b") (target ");
        write_g6(out, self.arm.target.0);
        out.push(b' ');
        write_g6(out, self.arm.target.1);
        out.extend_from_slice(b") (count ");
        write_int(out, i64::from(self.arm.count));
        out.extend_from_slice(b")) (focus (target ");
        match self.focus.target {
            None => out.extend_from_slice(b"none"),
            Some((side, unum)) => {
                out.extend_from_slice(side.as_str().as_bytes());
                out.push(b' ');
                write_int(out, i64::from(unum));
            }
        }
        out.extend_from_slice(b") (count ");
        write_int(out, i64::from(self.focus.count));
        out.extend_from_slice(b")) (tackle (expires ");
        write_int(out, i64::from(self.tackle.expires));
        out.extend_from_slice(b") (count ");
        write_int(out, i64::from(self.tackle.count));
        out.extend_from_slice(b")) (collision");
        let c = self.collision;
        if !(c.ball || c.player || c.post) {
            out.extend_from_slice(b" none");
        } else {
            if c.ball {
                out.extend_from_slice(b" (ball)");
            }
            if c.player {
                out.extend_from_slice(b" (player)");
            }
            if c.post {
                out.extend_from_slice(b" (post)");
            }
        }
        out.extend_from_slice(b") (foul (charged ");
        write_int(out, i64::from(self.foul.charged));
        out.extend_from_slice(b") (card ");
        out.extend_from_slice(match self.foul.card {
            Card::None => b"none",
            Card::Yellow => b"yellow",
            Card::Red => b"red",
        });
        out.extend_from_slice(b"))");
        if let Some((d, a)) = self.focus_point {
            out.extend_from_slice(b" (focus_point ");
            write_g6(out, d);
            out.push(b' ');
            write_g6(out, a);
            out.push(b')');
        }
        out.push(b')');
    }
}
