//! Visual messages: the player's `see` and the coach/trainer's `see_global`/`look`.
//!
//! Player format (rcssserver `visualsenderplayer.cpp`, `serializerplayerstdv*.cpp`):
//! `(see T (NAME DIST DIR [DISTCHG DIRCHG [BODY HEAD]] [POINTDIR] [t|k|f]) ...)` where a
//! far player may lose its unum and then its team (`(p "Beta")`, `(p)`), and objects
//! behind the player but within `visible_distance` get capitalised names (`(F)`, `(G)`,
//! `(B)`, `(P)`) and only distance and direction.

use compact_str::CompactString;
use serde::{Deserialize, Serialize};

use crate::error::{ErrorKind, Warning};
use crate::field::{Landmark, Line};
use crate::lex::{Lexer, Result};
use crate::num::{write_g6, write_int};

/// What a seen object is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ObjectName {
    /// A flag or a goal: `(f c)`, `(g l)`.
    Landmark(Landmark),
    /// A field line: `(l b)`.
    Line(Line),
    Ball,
    /// A player; far away the unum and then the team are left out.
    Player {
        team: Option<CompactString>,
        unum: Option<u8>,
        goalie: bool,
    },
    /// `(F)`: a flag within `visible_distance` but outside the view cone.
    CloseFlag,
    /// `(G)`: a goal seen the same way.
    CloseGoal,
    /// `(B)`
    CloseBall,
    /// `(P)`
    ClosePlayer,
}

/// A player's action markers at the end of its entry: `t` tackling, `k` kicking,
/// `f` foul-charged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ActionFlags {
    pub tackle: bool,
    pub kick: bool,
    pub foul: bool,
}

impl ActionFlags {
    pub fn any(self) -> bool {
        self.tackle || self.kick || self.foul
    }
}

/// One object of a `see`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeenObject {
    pub name: ObjectName,
    /// Distance, quantized (or unquantized after `gaussian_see`). `None` only for the
    /// old low-quality form that gives a direction alone.
    pub dist: Option<f64>,
    /// Direction relative to the head, degrees.
    pub dir: f64,
    /// Distance change and direction change (players, ball, near flags).
    pub change: Option<(f64, f64)>,
    /// Body and head direction relative to the viewer's head (players).
    pub body_head: Option<(f64, f64)>,
    /// Pointing direction of the player's arm, if it points.
    pub point_dir: Option<f64>,
    pub flags: ActionFlags,
}

/// `(see T ...)`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct See {
    pub time: u32,
    pub objects: Vec<SeenObject>,
}

/// Parse an object name; the cursor is just past its opening `(`.
fn parse_name(lx: &mut Lexer<'_>) -> Result<ObjectName> {
    lx.skip_ws();
    let start = lx.pos;
    let head = lx.atom()?;
    let name = match head {
        b"f" | b"g" => {
            // The whole name up to `)` is the landmark key, e.g. `f t r 10`.
            let end = lx.src[start..]
                .iter()
                .position(|&b| b == b')')
                .map(|p| start + p)
                .ok_or_else(|| lx.err(ErrorKind::UnexpectedEnd))?;
            let key = &lx.src[start..end];
            let lm = Landmark::from_name(key)
                .ok_or_else(|| lx.err_at(start, ErrorKind::BadValue("landmark name")))?;
            lx.pos = end;
            ObjectName::Landmark(lm)
        }
        b"l" => {
            let a = lx.atom()?;
            match a {
                [c] => ObjectName::Line(
                    Line::from_letter(*c)
                        .ok_or_else(|| lx.err_at(start, ErrorKind::BadValue("line name")))?,
                ),
                _ => return Err(lx.err_at(start, ErrorKind::BadValue("line name"))),
            }
        }
        b"b" => ObjectName::Ball,
        b"p" => {
            let mut team = None;
            let mut unum = None;
            let mut goalie = false;
            if lx.peek() == Some(b'"') {
                team = Some(crate::error::latin1_compact(lx.quoted()?));
                if lx.peek_number() {
                    unum = Some(lx.int_as::<u8>("unum")?);
                    if lx.peek() != Some(b')') {
                        lx.keyword("goalie")?;
                        goalie = true;
                    }
                }
            }
            ObjectName::Player { team, unum, goalie }
        }
        b"F" => ObjectName::CloseFlag,
        b"G" => ObjectName::CloseGoal,
        b"B" => ObjectName::CloseBall,
        b"P" => ObjectName::ClosePlayer,
        _ => return Err(lx.err_at(start, ErrorKind::BadValue("object name"))),
    };
    lx.close()?;
    Ok(name)
}

/// The first `b` in a short slice (names are a few bytes; a plain loop beats memchr's
/// setup cost there).
#[inline(always)]
fn find_byte(b: u8, hay: &[u8]) -> Option<usize> {
    hay.iter().position(|&c| c == b)
}

/// A plain decimal number at `s[*i..]`, ending at a blank or `)`: the form rcssserver
/// writes in quantized sees. `None` for anything else (the caller falls back).
#[inline(always)]
fn fast_number(s: &[u8], i: &mut usize) -> Option<f64> {
    let rest = s.get(*i..)?;
    let (neg, d) = match rest.first() {
        Some(b'-') => (true, &rest[1..]),
        _ => (false, rest),
    };
    let mut m: u64 = 0;
    let mut k = 0;
    while k < d.len() && d[k].is_ascii_digit() {
        m = m.wrapping_mul(10).wrapping_add(u64::from(d[k] - b'0'));
        k += 1;
    }
    let int_len = k;
    let mut frac = 0;
    if k < d.len() && d[k] == b'.' {
        k += 1;
        while k < d.len() && d[k].is_ascii_digit() {
            m = m.wrapping_mul(10).wrapping_add(u64::from(d[k] - b'0'));
            k += 1;
        }
        frac = k - int_len - 1;
    }
    if !matches!(d.get(k), Some(b' ' | b')')) || int_len + frac == 0 || int_len + frac > 15 {
        return None;
    }
    *i += k + usize::from(neg);
    let v = m as f64 / crate::num::POW10[frac];
    Some(if neg { -v } else { v })
}

/// The fast path for one seen object in exactly rcssserver's layout:
/// ` ((NAME) N N ...[ t|k|f])`. Returns `None` (without consuming) for anything else,
/// and the general parser takes over.
#[inline]
fn fast_object(lx: &mut Lexer<'_>) -> Option<SeenObject> {
    let s = lx.src;
    let mut i = lx.pos;
    if s.get(i) == Some(&b' ') {
        i += 1;
    }
    if s.get(i..i + 2)? != b"((" {
        return None;
    }
    i += 2;
    let close = i + find_byte(b')', s.get(i..)?)?;
    let raw = &s[i..close];
    let name = match *raw.first()? {
        b'f' | b'g' => ObjectName::Landmark(Landmark::from_name(raw)?),
        b'l' if raw.len() == 3 && raw[1] == b' ' => ObjectName::Line(Line::from_letter(raw[2])?),
        b'b' if raw.len() == 1 => ObjectName::Ball,
        b'p' => {
            if raw.len() == 1 {
                ObjectName::Player {
                    team: None,
                    unum: None,
                    goalie: false,
                }
            } else {
                // p "Team"[ N[ goalie]]
                if raw.get(1..3)? != b" \"" {
                    return None;
                }
                let q = 3 + find_byte(b'"', &raw[3..])?;
                let team = Some(crate::error::latin1_compact(&raw[3..q]));
                let rest = &raw[q + 1..];
                if rest.is_empty() {
                    ObjectName::Player {
                        team,
                        unum: None,
                        goalie: false,
                    }
                } else {
                    let rest = rest.strip_prefix(b" ")?;
                    let (num, goalie) = match rest.strip_suffix(b" goalie") {
                        Some(n) => (n, true),
                        None => (rest, false),
                    };
                    let unum = u8::try_from(crate::num::parse_i64(num)?).ok()?;
                    ObjectName::Player {
                        team,
                        unum: Some(unum),
                        goalie,
                    }
                }
            }
        }
        b'F' if raw.len() == 1 => ObjectName::CloseFlag,
        b'G' if raw.len() == 1 => ObjectName::CloseGoal,
        b'B' if raw.len() == 1 => ObjectName::CloseBall,
        b'P' if raw.len() == 1 => ObjectName::ClosePlayer,
        _ => return None,
    };
    i = close + 1;
    let mut nums = [0f64; 7];
    let mut n = 0;
    while s.get(i) == Some(&b' ') && matches!(s.get(i + 1), Some(b'0'..=b'9' | b'-')) {
        if n == nums.len() {
            return None;
        }
        i += 1;
        nums[n] = fast_number(s, &mut i)?;
        n += 1;
    }
    let mut flags = ActionFlags::default();
    while s.get(i) == Some(&b' ') {
        match s.get(i + 1..i + 3)? {
            [b't', b')' | b' '] => flags.tackle = true,
            [b'k', b')' | b' '] => flags.kick = true,
            [b'f', b')' | b' '] => flags.foul = true,
            _ => return None,
        }
        i += 2;
    }
    if s.get(i) != Some(&b')') {
        return None;
    }
    let obj = build_object(name, &nums[..n], flags)?;
    lx.pos = i + 1;
    Some(obj)
}

/// Assign the values of a seen object by their count (rcssserver's forms: dir; dist
/// dir; dist dir pointdir (players); dist dir dchg dirchg; + body head (players); +
/// pointdir).
#[inline(always)]
fn build_object(name: ObjectName, nums: &[f64], flags: ActionFlags) -> Option<SeenObject> {
    let is_player = matches!(name, ObjectName::Player { .. });
    let (dist, dir, change, body_head, point_dir) = match (nums.len(), is_player) {
        (1, _) => (None, nums[0], None, None, None),
        (2, _) => (Some(nums[0]), nums[1], None, None, None),
        (3, true) => (Some(nums[0]), nums[1], None, None, Some(nums[2])),
        (4, _) => (Some(nums[0]), nums[1], Some((nums[2], nums[3])), None, None),
        (6, true) => (
            Some(nums[0]),
            nums[1],
            Some((nums[2], nums[3])),
            Some((nums[4], nums[5])),
            None,
        ),
        (7, true) => (
            Some(nums[0]),
            nums[1],
            Some((nums[2], nums[3])),
            Some((nums[4], nums[5])),
            Some(nums[6]),
        ),
        _ => return None,
    };
    Some(SeenObject {
        name,
        dist,
        dir,
        change,
        body_head,
        point_dir,
        flags,
    })
}

fn parse_object(lx: &mut Lexer<'_>, warnings: &mut Vec<Warning>) -> Result<SeenObject> {
    if let Some(o) = fast_object(lx) {
        return Ok(o);
    }
    lx.open()?;
    lx.open()?;
    let name = parse_name(lx)?;
    let mut nums = [0f64; 7];
    let mut n = 0;
    while lx.peek_number() {
        if n == nums.len() {
            return Err(lx.err(ErrorKind::Expected("`)`")));
        }
        nums[n] = lx.f64("see value")?;
        n += 1;
    }
    let mut flags = ActionFlags::default();
    while let Some(a) = lx.try_atom() {
        match a {
            b"t" => flags.tackle = true,
            b"k" => flags.kick = true,
            b"f" => flags.foul = true,
            _ => {
                // Forward compatibility: keep the rest as a warning.
                lx.pos -= a.len();
                lx.skip_unknown_tail(warnings)?;
                break;
            }
        }
    }
    lx.close()?;
    build_object(name, &nums[..n], flags)
        .ok_or_else(|| lx.err(ErrorKind::BadValue("number of values in a seen object")))
}

impl See {
    /// Parse the body after `(see`.
    pub(crate) fn parse_body(lx: &mut Lexer<'_>, warnings: &mut Vec<Warning>) -> Result<See> {
        let time = lx.int_as::<u32>("time")?;
        let mut objects = Vec::with_capacity(64);
        while lx.peek() == Some(b'(') {
            objects.push(parse_object(lx, warnings)?);
        }
        Ok(See { time, objects })
    }

    pub fn write(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(b"(see ");
        write_int(out, i64::from(self.time));
        for o in &self.objects {
            out.push(b' ');
            o.write(out);
        }
        out.push(b')');
    }
}

impl ObjectName {
    pub fn write(&self, out: &mut Vec<u8>) {
        out.push(b'(');
        match self {
            ObjectName::Landmark(l) => out.extend_from_slice(l.name().as_bytes()),
            ObjectName::Line(l) => {
                out.extend_from_slice(b"l ");
                out.push(l.letter());
            }
            ObjectName::Ball => out.push(b'b'),
            ObjectName::Player { team, unum, goalie } => {
                out.push(b'p');
                if let Some(t) = team {
                    out.extend_from_slice(b" \"");
                    crate::error::to_latin1(t, out);
                    out.push(b'"');
                    if let Some(u) = unum {
                        out.push(b' ');
                        write_int(out, i64::from(*u));
                        if *goalie {
                            out.extend_from_slice(b" goalie");
                        }
                    }
                }
            }
            ObjectName::CloseFlag => out.push(b'F'),
            ObjectName::CloseGoal => out.push(b'G'),
            ObjectName::CloseBall => out.push(b'B'),
            ObjectName::ClosePlayer => out.push(b'P'),
        }
        out.push(b')');
    }
}

impl SeenObject {
    pub fn write(&self, out: &mut Vec<u8>) {
        out.push(b'(');
        self.name.write(out);
        if let Some(d) = self.dist {
            out.push(b' ');
            write_g6(out, d);
        }
        out.push(b' ');
        write_g6(out, self.dir);
        if let Some((a, b)) = self.change {
            out.push(b' ');
            write_g6(out, a);
            out.push(b' ');
            write_g6(out, b);
        }
        if let Some((a, b)) = self.body_head {
            out.push(b' ');
            write_g6(out, a);
            out.push(b' ');
            write_g6(out, b);
        }
        if let Some(p) = self.point_dir {
            out.push(b' ');
            write_g6(out, p);
        }
        if self.flags.tackle {
            out.extend_from_slice(b" t");
        }
        if self.flags.kick {
            out.extend_from_slice(b" k");
        }
        if self.flags.foul {
            out.extend_from_slice(b" f");
        }
        out.push(b')');
    }
}

/// A player as the coach and trainer see it (`see_global`, `look`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GlobalPlayer {
    pub team: CompactString,
    pub unum: u8,
    pub goalie: bool,
    pub pos: (f64, f64),
    pub vel: (f64, f64),
    /// Body direction, degrees (global).
    pub body: f64,
    /// Neck angle relative to the body, degrees.
    pub neck: f64,
    /// Arm pointing direction (global), if pointing.
    pub point_dir: Option<f64>,
    pub flags: ActionFlags,
}

/// One object of a global view.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum GlobalObject {
    Goal {
        side: crate::types::Side,
        pos: (f64, f64),
    },
    Ball {
        pos: (f64, f64),
        vel: (f64, f64),
    },
    Player(GlobalPlayer),
}

/// `(see_global T ...)` or the body of `(ok look T ...)`: the exact state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeeGlobal {
    pub time: u32,
    pub objects: Vec<GlobalObject>,
}

impl SeeGlobal {
    pub(crate) fn parse_body(lx: &mut Lexer<'_>, warnings: &mut Vec<Warning>) -> Result<SeeGlobal> {
        let time = lx.int_as::<u32>("time")?;
        let mut objects = Vec::with_capacity(26);
        while lx.peek() == Some(b'(') {
            lx.open()?;
            lx.open()?;
            let start = lx.pos;
            let head = lx.atom()?;
            let obj = match head {
                b"g" => {
                    let s = lx.atom()?;
                    let side = crate::types::Side::parse(s)
                        .ok_or_else(|| lx.err_at(start, ErrorKind::BadValue("goal side")))?;
                    lx.close()?;
                    let x = lx.f64("x")?;
                    let y = lx.f64("y")?;
                    GlobalObject::Goal { side, pos: (x, y) }
                }
                b"b" => {
                    lx.close()?;
                    let x = lx.f64("x")?;
                    let y = lx.f64("y")?;
                    let vx = lx.f64("vx")?;
                    let vy = lx.f64("vy")?;
                    GlobalObject::Ball {
                        pos: (x, y),
                        vel: (vx, vy),
                    }
                }
                b"p" => {
                    let team = crate::error::latin1_compact(lx.quoted()?);
                    let unum = lx.int_as::<u8>("unum")?;
                    let goalie = if lx.peek() != Some(b')') {
                        lx.keyword("goalie")?;
                        true
                    } else {
                        false
                    };
                    lx.close()?;
                    let x = lx.f64("x")?;
                    let y = lx.f64("y")?;
                    let vx = lx.f64("vx")?;
                    let vy = lx.f64("vy")?;
                    let body = lx.f64("body")?;
                    let neck = lx.f64("neck")?;
                    let point_dir = if lx.peek_number() {
                        Some(lx.f64("point direction")?)
                    } else {
                        None
                    };
                    let mut flags = ActionFlags::default();
                    while let Some(a) = lx.try_atom() {
                        match a {
                            b"t" => flags.tackle = true,
                            b"k" => flags.kick = true,
                            b"f" => flags.foul = true,
                            _ => {
                                lx.pos -= a.len();
                                lx.skip_unknown_tail(warnings)?;
                                break;
                            }
                        }
                    }
                    GlobalObject::Player(GlobalPlayer {
                        team,
                        unum,
                        goalie,
                        pos: (x, y),
                        vel: (vx, vy),
                        body,
                        neck,
                        point_dir,
                        flags,
                    })
                }
                _ => return Err(lx.err_at(start, ErrorKind::BadValue("global object name"))),
            };
            lx.close()?;
            objects.push(obj);
        }
        Ok(SeeGlobal { time, objects })
    }

    /// Write the objects after the time (shared by `see_global` and `ok look`).
    pub fn write_body(&self, out: &mut Vec<u8>) {
        write_int(out, i64::from(self.time));
        for o in &self.objects {
            out.push(b' ');
            match o {
                GlobalObject::Goal { side, pos } => {
                    out.extend_from_slice(b"((g ");
                    out.extend_from_slice(side.as_str().as_bytes());
                    out.extend_from_slice(b") ");
                    write_g6(out, pos.0);
                    out.push(b' ');
                    write_g6(out, pos.1);
                    out.push(b')');
                }
                GlobalObject::Ball { pos, vel } => {
                    out.extend_from_slice(b"((b) ");
                    for (i, v) in [pos.0, pos.1, vel.0, vel.1].into_iter().enumerate() {
                        if i > 0 {
                            out.push(b' ');
                        }
                        write_g6(out, v);
                    }
                    out.push(b')');
                }
                GlobalObject::Player(p) => {
                    out.extend_from_slice(b"((p \"");
                    crate::error::to_latin1(&p.team, out);
                    out.extend_from_slice(b"\" ");
                    write_int(out, i64::from(p.unum));
                    if p.goalie {
                        out.extend_from_slice(b" goalie");
                    }
                    out.extend_from_slice(b") ");
                    for (i, v) in [p.pos.0, p.pos.1, p.vel.0, p.vel.1, p.body, p.neck]
                        .into_iter()
                        .enumerate()
                    {
                        if i > 0 {
                            out.push(b' ');
                        }
                        write_g6(out, v);
                    }
                    if let Some(pd) = p.point_dir {
                        out.push(b' ');
                        write_g6(out, pd);
                    }
                    if p.flags.tackle {
                        out.extend_from_slice(b" t");
                    }
                    if p.flags.kick {
                        out.extend_from_slice(b" k");
                    }
                    if p.flags.foul {
                        out.extend_from_slice(b" f");
                    }
                    out.push(b')');
                }
            }
        }
    }
}
