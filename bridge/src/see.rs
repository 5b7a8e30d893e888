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

/// The byte at `i` as a decimal digit.
#[inline(always)]
fn digit_at(s: &[u8], i: usize) -> Option<u8> {
    let d = s.get(i)?.wrapping_sub(b'0');
    (d < 10).then_some(d)
}

/// A plain decimal number at `s[i..]` (`-12.3`, `7`, `-0`, `.5`, `5.`), ending at a
/// blank or `)`: the forms rcssserver writes in quantized sees. Returns the value and
/// the position of the blank or `)` after it, or `None` for anything else (exponents
/// such as `1e-06`, more than 15 digits, another terminator), which the general parser
/// then reads.
///
/// Exact, i.e. the f64 `str::parse` and strtod give: the at most 15 digits form an
/// integer m < 10^15 < 2^53, so `m as f64` is exact, 10^k (k ≤ 15) is exact, and one
/// IEEE division of two exact values is correctly rounded (Clinger's fast path). The
/// sign is applied last, so `-0` is -0.0.
///
/// (A branch-free SWAR version, all 8 bytes at once, measured slower: its dependency
/// chain is longer than this loop, whose branches predict well enough.)
#[inline(always)]
fn fast_number(s: &[u8], mut i: usize) -> Option<(f64, usize)> {
    let neg = s.get(i) == Some(&b'-');
    i += usize::from(neg);
    let start = i;
    let mut m: u64 = 0;
    while let Some(d) = digit_at(s, i) {
        m = m.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    let mut digits = i - start;
    let mut frac = 0;
    if s.get(i) == Some(&b'.') {
        i += 1;
        let frac_start = i;
        while let Some(d) = digit_at(s, i) {
            m = m.wrapping_mul(10).wrapping_add(u64::from(d));
            i += 1;
        }
        frac = i - frac_start;
        digits += frac;
    }
    if !matches!(s.get(i), Some(b' ' | b')')) || digits == 0 || digits > 15 {
        return None;
    }
    // m < 10^15 < 2^53, so the signed conversion (one instruction) is exact. Integers
    // (most directions) skip the division, the slowest instruction here.
    let mut v = m as i64 as f64;
    if frac > 0 {
        v /= *crate::num::POW10.get(frac)?;
    }
    Some((if neg { -v } else { v }, i))
}

/// Does a number follow: a blank, then a byte that can start one?
#[inline(always)]
fn number_follows(s: &[u8], i: usize) -> bool {
    s.get(i) == Some(&b' ') && matches!(s.get(i + 1), Some(b'0'..=b'9' | b'-' | b'.'))
}

/// `(f ...)` or `(g ...)` whose name starts at `s[at]`: the landmark and the position
/// of the `)` after the name. The name (at most 8 bytes) is loaded as one
/// little-endian word, its end found by a SWAR search for `)` and the word masked to
/// the name, which is exactly [`Landmark::from_name`]'s packed key.
#[inline(always)]
fn landmark_at(s: &[u8], at: usize) -> Option<(Landmark, usize)> {
    const ONES: u64 = 0x0101_0101_0101_0101;
    let w = u64::from_le_bytes(s.get(at..at + 8)?.try_into().ok()?);
    // Bytes equal to `)` become zero; the lowest zero byte is found exactly (the
    // borrow of `x - ONES` can only mark bytes above a true zero).
    let x = w ^ (ONES * u64::from(b')'));
    let z = x.wrapping_sub(ONES) & !x & (ONES << 7);
    let (len, key) = if z == 0 {
        (8, w)
    } else {
        let len = (z.trailing_zeros() / 8) as usize;
        (len, w & ((1u64 << (8 * len)) - 1))
    };
    let lm = Landmark::from_packed(key, len)?;
    Some((lm, at + len))
}

/// The last team name decoded in this message, so that a see's ~20 named players cost
/// one `CompactString` construction per team, not one each (a clone of an inline
/// `CompactString` is a copy).
type TeamCache<'a> = Option<(&'a [u8], CompactString)>;

/// Make `raw` the cached team name (decoding it only if it changed).
#[inline(always)]
fn cache_team<'a>(raw: &'a [u8], cache: &mut TeamCache<'a>) {
    match cache {
        Some((r, _)) if r.len() == raw.len() && r.iter().zip(raw).all(|(a, b)| a == b) => {}
        _ => *cache = Some((raw, crate::error::latin1_compact(raw))),
    }
}

/// A seen object's name as the fast path reads it: small and `Copy`, so that it stays
/// in registers. A player's team is the cached one ([`TeamCache`]); the
/// [`ObjectName`] is built only when the object is stored.
#[derive(Clone, Copy)]
enum Head {
    Landmark(Landmark),
    Line(Line),
    Ball,
    Player {
        team: bool,
        unum: Option<u8>,
        goalie: bool,
    },
    CloseFlag,
    CloseGoal,
    CloseBall,
    ClosePlayer,
}

/// The name of a fast-path object, from `s[i]` just past `((`: the name and the
/// position of its closing `)`.
#[inline(always)]
fn fast_head<'a>(s: &'a [u8], i: usize, cache: &mut TeamCache<'a>) -> Option<(Head, usize)> {
    let single = |head: Head| Some((head, i + 1));
    match *s.get(i)? {
        b'f' | b'g' => landmark_at(s, i).map(|(l, end)| (Head::Landmark(l), end)),
        b'l' if s.get(i + 1) == Some(&b' ') => {
            Some((Head::Line(Line::from_letter(*s.get(i + 2)?)?), i + 3))
        }
        b'b' => single(Head::Ball),
        b'p' => {
            if s.get(i + 1) != Some(&b' ') {
                return single(Head::Player {
                    team: false,
                    unum: None,
                    goalie: false,
                });
            }
            // p "Team"[ N[ goalie]]
            if s.get(i + 2) != Some(&b'"') {
                return None;
            }
            let t = i + 3;
            let q = t + find_byte(b'"', s.get(t..)?)?;
            cache_team(&s[t..q], cache);
            let mut j = q + 1;
            if s.get(j) != Some(&b' ') {
                return Some((
                    Head::Player {
                        team: true,
                        unum: None,
                        goalie: false,
                    },
                    j,
                ));
            }
            j += 1;
            let mut unum: u32 = u32::from(digit_at(s, j)?);
            j += 1;
            // Up to three digits (`007` reads as 7, as the general parser reads it);
            // more, or a value above 255, go to the general parser for its error.
            for _ in 0..2 {
                match digit_at(s, j) {
                    Some(d) => {
                        unum = unum * 10 + u32::from(d);
                        j += 1;
                    }
                    None => break,
                }
            }
            let unum = u8::try_from(unum).ok()?;
            let goalie = s.get(j..j + 7) == Some(b" goalie");
            if goalie {
                j += 7;
            }
            Some((
                Head::Player {
                    team: true,
                    unum: Some(unum),
                    goalie,
                },
                j,
            ))
        }
        b'F' => single(Head::CloseFlag),
        b'G' => single(Head::CloseGoal),
        b'B' => single(Head::CloseBall),
        b'P' => single(Head::ClosePlayer),
        _ => None,
    }
}

/// The fast path for the seen objects from `s[i..]` in exactly rcssserver's layout:
/// ` ((NAME) N N ...[ t|k|f])`, single blanks. Pushes each object and returns the
/// position after the last one; the general parser takes over from there (at the
/// message's `)`, or at an object in any other form, so what is accepted, and every
/// error, is the general parser's: the fast path only gives the same result sooner).
///
/// Written to keep the object's parts in registers and store it once, into the
/// vector: a name returned through an `Option`, values kept in an array and an object
/// built on the stack and then copied were each written with narrow stores and read
/// back with wide loads, which stalls store forwarding (more than a third of the
/// decode time in `perf annotate`).
#[inline(never)]
fn fast_objects<'a>(
    s: &'a [u8],
    mut i: usize,
    cache: &mut TeamCache<'a>,
    out: &mut Vec<SeenObject>,
) -> usize {
    while let Some(end) = fast_object(s, i, cache, out) {
        i = end;
    }
    i
}

/// One object of [`fast_objects`]: `Some(end)` after pushing it.
#[inline(always)]
fn fast_object<'a>(
    s: &'a [u8],
    mut i: usize,
    cache: &mut TeamCache<'a>,
    out: &mut Vec<SeenObject>,
) -> Option<usize> {
    if s.get(i) == Some(&b' ') {
        i += 1;
    }
    if s.get(i..i + 2)? != b"((" {
        return None;
    }
    let (head, close) = fast_head(s, i + 2, cache)?;
    if s.get(close) != Some(&b')') {
        return None;
    }
    i = close + 1;
    // The values, in locals rather than an array (see above).
    let mut n = 0;
    let [mut v0, mut v1, mut v2, mut v3, mut v4, mut v5, mut v6] = [0f64; 7];
    'values: {
        for v in [
            &mut v0, &mut v1, &mut v2, &mut v3, &mut v4, &mut v5, &mut v6,
        ] {
            if !number_follows(s, i) {
                break 'values;
            }
            let (x, end) = fast_number(s, i + 1)?;
            *v = x;
            i = end;
            n += 1;
        }
        if number_follows(s, i) {
            return None;
        }
    }
    let (mut tackle, mut kick, mut foul) = (false, false, false);
    while s.get(i) == Some(&b' ') {
        match s.get(i + 1..i + 3)? {
            [b't', b')' | b' '] => tackle = true,
            [b'k', b')' | b' '] => kick = true,
            [b'f', b')' | b' '] => foul = true,
            _ => return None,
        }
        i += 2;
    }
    if s.get(i) != Some(&b')') {
        return None;
    }
    let is_player = matches!(head, Head::Player { .. });
    let (dist, dir, change, body_head, point_dir) = match (n, is_player) {
        (1, _) => (None, v0, None, None, None),
        (2, _) => (Some(v0), v1, None, None, None),
        (3, true) => (Some(v0), v1, None, None, Some(v2)),
        (4, _) => (Some(v0), v1, Some((v2, v3)), None, None),
        (6, true) => (Some(v0), v1, Some((v2, v3)), Some((v4, v5)), None),
        (7, true) => (Some(v0), v1, Some((v2, v3)), Some((v4, v5)), Some(v6)),
        _ => return None,
    };
    // The object goes into the vector first and is filled in place (see above).
    out.push(SeenObject {
        name: ObjectName::Ball,
        dist: None,
        dir: 0.0,
        change: None,
        body_head: None,
        point_dir: None,
        flags: ActionFlags::default(),
    });
    let o = out.last_mut()?;
    o.dir = dir;
    o.dist = dist;
    o.change = change;
    o.body_head = body_head;
    o.point_dir = point_dir;
    o.flags.tackle = tackle;
    o.flags.kick = kick;
    o.flags.foul = foul;
    o.name = match head {
        Head::Landmark(l) => ObjectName::Landmark(l),
        Head::Line(l) => ObjectName::Line(l),
        Head::Ball => ObjectName::Ball,
        Head::Player { unum, goalie, .. } => ObjectName::Player {
            team: None,
            unum,
            goalie,
        },
        Head::CloseFlag => ObjectName::CloseFlag,
        Head::CloseGoal => ObjectName::CloseGoal,
        Head::CloseBall => ObjectName::CloseBall,
        Head::ClosePlayer => ObjectName::ClosePlayer,
    };
    if let (Head::Player { team: true, .. }, ObjectName::Player { team, .. }, Some((_, name))) =
        (head, &mut o.name, cache.as_ref())
    {
        *team = Some(name.clone());
    }
    Some(i + 1)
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

/// The general parser for one seen object: any blanks, unknown trailing fields (as
/// warnings), every error.
#[inline(never)]
fn parse_object(lx: &mut Lexer<'_>, warnings: &mut Vec<Warning>) -> Result<SeenObject> {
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
        let mut team = None;
        loop {
            lx.pos = fast_objects(lx.src, lx.pos, &mut team, &mut objects);
            if lx.peek() != Some(b'(') {
                break;
            }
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

#[cfg(test)]
mod tests {
    //! The fast path must give exactly what the general parser gives: same objects (to
    //! the bit, so `-0` stays -0.0), same warnings, same errors, same end position.

    use super::*;
    use proptest::prelude::*;

    /// `See::parse_body` without the fast path.
    fn general_body(lx: &mut Lexer<'_>, warnings: &mut Vec<Warning>) -> Result<See> {
        let time = lx.int_as::<u32>("time")?;
        let mut objects = Vec::new();
        while lx.peek() == Some(b'(') {
            objects.push(parse_object(lx, warnings)?);
        }
        Ok(See { time, objects })
    }

    /// Both parsers over the body of `src` (which starts with `(see`), as text that
    /// tells every bit apart (`Debug` prints an f64's shortest round-trip digits and
    /// its sign).
    fn both(src: &[u8]) -> (String, String) {
        let run = |fast: bool| {
            let mut lx = Lexer::new(src);
            lx.pos = 4;
            let mut warnings = Vec::new();
            let r = if fast {
                See::parse_body(&mut lx, &mut warnings)
            } else {
                general_body(&mut lx, &mut warnings)
            };
            format!("{r:?} {warnings:?} at {}", lx.pos)
        };
        (run(true), run(false))
    }

    /// Every `see` of the fixture transcripts, and hand-made ones with every form the
    /// fast path handles or must leave alone.
    fn corpus() -> &'static Vec<Vec<u8>> {
        static C: std::sync::OnceLock<Vec<Vec<u8>>> = std::sync::OnceLock::new();
        C.get_or_init(|| {
            let mut out: Vec<Vec<u8>> = [
                &b"(see 120 ((f c) 10.6 -9 0 0) ((f t r 10) 48.9 -64) ((g r) 56.8 -3) ((l r) 61.6 -88) ((b) 7.4 -12 -0.148 0.3))"[..],
                b"(see 7 ((p \"Alpha\" 1 goalie) 5.1 -17 -0.1 0.2 10 5 45 t k f) ((p \"Beta\" 2) 1 2 3 4 5 6) ((p \"Alpha\" 3) 1 2 3) ((p \"Beta\") 54.6 -9) ((p) 62.2 -3))",
                b"(see 1 ((F) 1 2) ((G) 1 2) ((B) 0.5 3) ((P) 1.5 4) ((f l t) -0 .5) ((b) 5. -0.0))",
                b"(see 2 ((b) 1e-06 2.47417e-25) ((f c) 12345678901234567 -0.0126194) ((f c t) 1.234567890123456 1))",
                b"(see 3 ((p \"A)B\" 4) 1 2) ((p \"Team with spaces\" 9) 1 2) ((p \"\xe9quipe\" 5) 1 2) ((p \"A_very_long_team_name_over_24\" 5) 1 2 0 0 1 2))",
                b"(see 4 ((p \"T\" 007) 1 2) ((p \"T\" 255 goalie) 1 2))",
                b"(see 4 ((p \"T\" 256) 1 2))",
                b"(see 5 ((p \"T\" 1000) 1 2))",
                b"(see 5 ((p \"T\" +3) 1 2) ((p \"T\" -0) 1 2))",
                b"(see 6  ((f c)  1 2) ((f c)\t1 2) ((f c) 1  2) ((b) 1 2 ) ( (b) 1 2))",
                b"(see 8 ((f c) 1 2 (extra 3)) ((b) 1 2 x y))",
                b"(see 8 ((f c) 1 2 3 4 5 6 7 8))",
                b"(see 8 ((p \"A\" 1) 1 2 3 4 5 6 7 8))",
                b"(see 9 ((f t r 100) 1 2))",
                b"(see 10 ((f c) 1 2 3))",
                b"(see 10 ((f c) 1 2 3 4 5 6))",
                b"(see 10 ((b) 1) ((l r) 1) ((p) 1 2 3) ((F) 2))",
                b"(see 10 ((f x) 1 2))",
                b"(see 11 ((f c) +1 2) ((f c) 1 +2))",
                b"(see 11 ((f c) 1 - ))",
                b"(see 11 ((f c) 1 .))",
                b"(see 11 ((f c) 1 2e))",
                b"(see 12 ((b) 1 2",
                b"(see 13 ((f c) 1 2",
                b"(see 13 ((f c",
                b"(see 13 ((p \"Alph",
                b"(see 14 ((b) 1 2 t) ((p \"A\" 1) 1 2 3 4 5 6 t t) ((p \"A\" 1) 1 2 3 4 5 6 f k))",
                b"(see 15 ((l x) 1 2))",
                b"(see 15 ((l) 1 2))",
                b"(see 15 ((l rr) 1 2))",
                b"(see 15 ((p \"A\" 1 keeper) 1 2))",
                b"(see 15 ((p \"A\"x) 1 2))",
                b"(see 16 ((f g r b) 1 2) ((f p l c) 3 4) ((f c b) 5 6)((b) 1 2))",
                b"(see 17)",
                b"(see 18 ((b) 99999999.9999999 -999999999999999) ((b) 1234567.5 0.0000001))",
            ]
            .iter()
            .map(|s| s.to_vec())
            .collect();
            let root =
                std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/fixtures");
            for dir in ["rcssserver", "rcssserver-physics"] {
                let Ok(entries) = std::fs::read_dir(root.join(dir)) else {
                    continue;
                };
                for e in entries {
                    let p = e.unwrap().path();
                    if p.extension().is_none_or(|x| x != "txt") {
                        continue;
                    }
                    let Ok(lines) = crate::transcript::parse(&std::fs::read(&p).unwrap()) else {
                        continue;
                    };
                    out.extend(
                        lines
                            .into_iter()
                            .map(|l| l.payload)
                            .filter(|p| p.starts_with(b"(see ")),
                    );
                }
            }
            out.sort();
            out.dedup();
            out
        })
    }

    #[test]
    fn fast_path_matches_the_general_parser_on_the_corpus() {
        assert!(corpus().len() > 100, "fixture sees missing");
        for src in corpus() {
            let (fast, general) = both(src);
            assert_eq!(fast, general, "{}", String::from_utf8_lossy(src));
        }
    }

    #[test]
    fn fast_path_reads_rcssserver_forms() {
        let src = b"(see 7 ((p \"Alpha\" 1 goalie) 5.1 -17 -0.1 0.2 10 5 45 t k f) ((p \"Beta\") 54.6 -9) ((f t r 10) -0 .5) ((b) 5. 1e-06))";
        let mut lx = Lexer::new(src);
        lx.pos = 4;
        let see = See::parse_body(&mut lx, &mut Vec::new()).unwrap();
        let o = &see.objects;
        assert_eq!(
            o[0].name,
            ObjectName::Player {
                team: Some("Alpha".into()),
                unum: Some(1),
                goalie: true
            }
        );
        assert_eq!(
            (
                o[0].dist,
                o[0].dir,
                o[0].change,
                o[0].body_head,
                o[0].point_dir
            ),
            (
                Some(5.1),
                -17.0,
                Some((-0.1, 0.2)),
                Some((10.0, 5.0)),
                Some(45.0)
            )
        );
        assert!(o[0].flags.tackle && o[0].flags.kick && o[0].flags.foul);
        assert_eq!(
            o[1].name,
            ObjectName::Player {
                team: Some("Beta".into()),
                unum: None,
                goalie: false
            }
        );
        assert_eq!(o[2].name, ObjectName::Landmark(Landmark::FTR10));
        assert!(o[2].dist.unwrap().is_sign_negative() && o[2].dist == Some(0.0));
        assert_eq!(o[2].dir, 0.5);
        assert_eq!((o[3].dist, o[3].dir), (Some(5.0), 1e-6));
    }

    #[test]
    fn fast_numbers_are_exactly_str_parse() {
        let mut cases: Vec<String> = Vec::new();
        for int in [
            "",
            "0",
            "7",
            "10",
            "52",
            "123",
            "99999",
            "123456789012345",
            "1234567890123456",
        ] {
            for frac in [
                "",
                ".",
                ".0",
                ".5",
                ".148",
                ".0126194",
                ".1234567890123",
                ".30000000000000004",
            ] {
                for sign in ["", "-"] {
                    cases.push(format!("{sign}{int}{frac}"));
                }
            }
        }
        for s in &cases {
            for end in [" ", ")"] {
                let text = format!("{s}{end}");
                let fast = fast_number(text.as_bytes(), 0);
                match (fast, s.parse::<f64>()) {
                    (Some((v, at)), Ok(want)) => {
                        assert_eq!(v.to_bits(), want.to_bits(), "{s}");
                        assert_eq!(at, s.len(), "{s}");
                    }
                    (Some(_), Err(_)) => panic!("fast path took {s:?}, str::parse refuses it"),
                    (None, _) => {}
                }
            }
        }
        assert_eq!(fast_number(b"1e-06 ", 0), None);
        assert_eq!(fast_number(b"1234567890123456 ", 0), None);
        assert_eq!(fast_number(b"1.5x", 0), None);
        assert_eq!(fast_number(b"1.5", 0), None);
        assert_eq!(fast_number(b"- ", 0), None);
        assert_eq!(fast_number(b". ", 0), None);
    }

    proptest! {
        #[test]
        fn fast_numbers_are_exactly_str_parse_on_random_decimals(
            s in "-?[0-9]{0,17}(\\.[0-9]{0,17})?",
            end in proptest::sample::select(&[b' ', b')'][..]),
        ) {
            let mut text = s.clone().into_bytes();
            text.push(end);
            if let Some((v, at)) = fast_number(&text, 0) {
                let want: f64 = s.parse().expect("the fast path took what str::parse refuses");
                prop_assert_eq!(v.to_bits(), want.to_bits(), "{}", s);
                prop_assert_eq!(at, s.len());
            }
        }
    }

    #[derive(Debug, Clone)]
    enum Mutation {
        Set(usize, u8),
        Insert(usize, u8),
        Remove(usize),
    }

    /// Bytes that matter to the fast path's decisions.
    const ALPHABET: &[u8] = b"()\" \t.-+0159eptkfgblrcFGBP\xe9";

    fn mutation() -> impl Strategy<Value = Mutation> {
        let byte = proptest::sample::select(ALPHABET);
        prop_oneof![
            (any::<usize>(), byte.clone()).prop_map(|(i, b)| Mutation::Set(i, b)),
            (any::<usize>(), byte).prop_map(|(i, b)| Mutation::Insert(i, b)),
            any::<usize>().prop_map(Mutation::Remove),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]

        #[test]
        fn fast_path_matches_the_general_parser_on_mutations(
            idx in any::<usize>(),
            muts in proptest::collection::vec(mutation(), 1..5),
        ) {
            let mut v = corpus()[idx % corpus().len()].clone();
            for m in muts {
                // Keep `(see` so that both parsers start on the body.
                let n = v.len() - 4;
                match m {
                    Mutation::Set(i, b) if n > 0 => v[4 + i % n] = b,
                    Mutation::Insert(i, b) => v.insert(4 + i % (n + 1), b),
                    Mutation::Remove(i) if n > 0 => {
                        v.remove(4 + i % n);
                    }
                    _ => {}
                }
            }
            let (fast, general) = both(&v);
            prop_assert_eq!(fast, general, "{}", String::from_utf8_lossy(&v));
        }
    }
}
