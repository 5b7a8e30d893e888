//! Set plays: who goes where, and does what, when play restarts.
//!
//! Every restart (kick-off, goal kick, corner kick, kick-in, free kick) has a set play for
//! when it is ours and one for when it is theirs. A set play has set-play roles; each role
//! is filled by a formation position (by number, so one set play serves every formation),
//! and has a location and a behaviour. Positions that fill no role stay at their home point
//! (see [`ResolvedSetPlay::location_for`]).
//!
//! **Locations** are absolute, or relative to the ball (a corner or kick-in happens wherever
//! the ball went out). **Mirroring:** a set play with `mirror_y = true` is written for a
//! ball in the top half of the field (y <= 0, our left when attacking), and when the ball is
//! in the bottom half (y > 0) every location, absolute or relative, and every kick target is
//! mirrored in y, and each role is filled by its `filled_by_mirrored` position (if given)
//! instead of `filled_by`, so that a corner on the right is taken by a right-sided player.

use serde::{Deserialize, Serialize};

use crate::error::{FieldPath, Findings, Problem};
use crate::formation::{Formation, POSITIONS, Unum, is_name};
use crate::pitch::{CLEAR_DISTANCE, PITCH_LENGTH, PITCH_WIDTH, Point};

/// The restarts that have set plays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SetPlayKind {
    /// rcssserver's `kick_off_l` / `kick_off_r`; the ball is at the centre spot.
    KickOff,
    /// `goal_kick_*`; the ball is at a corner of the goal area.
    GoalKick,
    /// `corner_kick_*`.
    CornerKick,
    /// `kick_in_*`; the ball is on a touchline.
    KickIn,
    /// `free_kick_*` (and the fouls and offsides that lead to one).
    FreeKick,
}

impl SetPlayKind {
    /// Every kind, in declaration order.
    pub const ALL: [SetPlayKind; 5] = [
        SetPlayKind::KickOff,
        SetPlayKind::GoalKick,
        SetPlayKind::CornerKick,
        SetPlayKind::KickIn,
        SetPlayKind::FreeKick,
    ];

    /// The name as written in TOML.
    pub fn as_str(self) -> &'static str {
        match self {
            SetPlayKind::KickOff => "kick_off",
            SetPlayKind::GoalKick => "goal_kick",
            SetPlayKind::CornerKick => "corner_kick",
            SetPlayKind::KickIn => "kick_in",
            SetPlayKind::FreeKick => "free_kick",
        }
    }
}

impl std::fmt::Display for SetPlayKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Whose restart it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// We restart play.
    Ours,
    /// They do.
    Theirs,
}

impl Side {
    /// Both sides.
    pub const ALL: [Side; 2] = [Side::Ours, Side::Theirs];

    /// The name as written in TOML.
    pub fn as_str(self) -> &'static str {
        match self {
            Side::Ours => "ours",
            Side::Theirs => "theirs",
        }
    }
}

impl std::fmt::Display for Side {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Where a set-play role stands: `{ absolute = [x, y] }` or `{ from_ball = [dx, dy] }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Location {
    /// A point on the field.
    Absolute(Point),
    /// An offset from the ball.
    FromBall(Point),
}

impl Location {
    /// The point for a ball at `ball`, mirrored in y if `mirrored`, brought back onto the
    /// pitch if an offset pushed it over a line.
    pub fn resolve(self, ball: Point, mirrored: bool) -> Point {
        let flip = |p: Point| if mirrored { p.mirrored_y() } else { p };
        match self {
            Location::Absolute(p) => flip(p),
            Location::FromBall(d) => {
                let d = flip(d);
                Point::new(ball.x + d.x, ball.y + d.y)
            }
        }
        .clamped_to_pitch()
    }
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Location::Absolute(p) => write!(f, "{p}"),
            Location::FromBall(d) => write!(f, "ball + {d}"),
        }
    }
}

/// What a set-play role does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Behaviour {
    /// Pass to the player in another role of the same set play: `{ pass_to = "role" }`.
    PassTo(String),
    /// Shoot at the opponents' goal: `"shoot"`.
    Shoot,
    /// Kick the ball to a point: `{ kick_to = { absolute = [x, y] } }`.
    KickTo(Location),
    /// Stand at the location and wait: `"hold"`.
    Hold,
}

impl Behaviour {
    /// Whether the role takes the kick.
    pub fn kicks(&self) -> bool {
        !matches!(self, Behaviour::Hold)
    }
}

impl std::fmt::Display for Behaviour {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Behaviour::PassTo(r) => write!(f, "pass to {r}"),
            Behaviour::Shoot => f.write_str("shoot"),
            Behaviour::KickTo(l) => write!(f, "kick to {l}"),
            Behaviour::Hold => f.write_str("hold"),
        }
    }
}

/// One set-play role.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetPlayRole {
    /// The role's name, unique in the set play (`kicker`, `near_post`, ...).
    pub name: String,
    /// The formation position that fills it.
    pub filled_by: Unum,
    /// The position that fills it when the set play is mirrored; `filled_by` if absent.
    #[serde(default)]
    pub filled_by_mirrored: Option<Unum>,
    /// Where it stands.
    pub location: Location,
    /// What it does.
    pub behaviour: Behaviour,
}

impl SetPlayRole {
    /// The position that fills the role, mirrored or not.
    pub fn filler(&self, mirrored: bool) -> Unum {
        match (mirrored, self.filled_by_mirrored) {
            (true, Some(n)) => n,
            _ => self.filled_by,
        }
    }
}

/// One set play.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetPlay {
    /// Written for a ball at y <= 0 and mirrored for y > 0 (see the module doc).
    #[serde(default)]
    pub mirror_y: bool,
    /// The roles.
    pub roles: Vec<SetPlayRole>,
}

/// Our set play and theirs for one kind of restart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetPlayPair {
    /// When we restart.
    pub ours: SetPlay,
    /// When they do.
    pub theirs: SetPlay,
}

/// Every set play. All ten are required, so that a lookup always finds one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetPlays {
    /// Kick-off.
    pub kick_off: SetPlayPair,
    /// Goal kick.
    pub goal_kick: SetPlayPair,
    /// Corner kick.
    pub corner_kick: SetPlayPair,
    /// Kick-in.
    pub kick_in: SetPlayPair,
    /// Free kick.
    pub free_kick: SetPlayPair,
}

impl SetPlays {
    /// The set play for a restart.
    pub fn get(&self, kind: SetPlayKind, side: Side) -> &SetPlay {
        let pair = match kind {
            SetPlayKind::KickOff => &self.kick_off,
            SetPlayKind::GoalKick => &self.goal_kick,
            SetPlayKind::CornerKick => &self.corner_kick,
            SetPlayKind::KickIn => &self.kick_in,
            SetPlayKind::FreeKick => &self.free_kick,
        };
        match side {
            Side::Ours => &pair.ours,
            Side::Theirs => &pair.theirs,
        }
    }

    /// All ten, kinds in declaration order, ours before theirs.
    pub fn iter(&self) -> impl Iterator<Item = (SetPlayKind, Side, &SetPlay)> {
        SetPlayKind::ALL
            .into_iter()
            .flat_map(|k| Side::ALL.into_iter().map(move |s| (k, s)))
            .map(|(k, s)| (k, s, self.get(k, s)))
    }

    pub(crate) fn check(&self, path: &FieldPath, out: &mut Findings) {
        for (kind, side, play) in self.iter() {
            play.check(kind, side, &path.key(kind.as_str()).key(side.as_str()), out);
        }
    }
}

impl SetPlay {
    /// The role with this name.
    pub fn role(&self, name: &str) -> Option<&SetPlayRole> {
        self.roles.iter().find(|r| r.name == name)
    }

    /// The set play resolved for a ball at `ball`: each role's filler, location and
    /// behaviour as points on the field.
    pub fn resolve(&self, kind: SetPlayKind, side: Side, ball: Point) -> ResolvedSetPlay<'_> {
        let mirrored = self.mirror_y && ball.y > 0.0;
        let roles: Vec<ResolvedRole<'_>> = self
            .roles
            .iter()
            .map(|r| ResolvedRole {
                name: &r.name,
                unum: r.filler(mirrored),
                location: r.location.resolve(ball, mirrored),
                behaviour: ResolvedBehaviour::Hold,
            })
            .collect();
        let behaviours: Vec<ResolvedBehaviour<'_>> = self
            .roles
            .iter()
            .map(|r| match &r.behaviour {
                Behaviour::PassTo(to) => match roles.iter().find(|t| t.name == to.as_str()) {
                    Some(t) => ResolvedBehaviour::PassTo {
                        role: t.name,
                        unum: t.unum,
                        target: t.location,
                    },
                    // Validation rules this out; an unknown receiver degrades to waiting.
                    None => ResolvedBehaviour::Hold,
                },
                Behaviour::Shoot => ResolvedBehaviour::Shoot,
                Behaviour::KickTo(l) => ResolvedBehaviour::KickTo(l.resolve(ball, mirrored)),
                Behaviour::Hold => ResolvedBehaviour::Hold,
            })
            .collect();
        let roles = roles
            .into_iter()
            .zip(behaviours)
            .map(|(r, behaviour)| ResolvedRole { behaviour, ..r })
            .collect();
        ResolvedSetPlay {
            kind,
            side,
            ball,
            mirrored,
            roles,
        }
    }

    fn check(&self, kind: SetPlayKind, side: Side, path: &FieldPath, out: &mut Findings) {
        let roles_path = path.key("roles");
        if self.roles.is_empty() {
            out.push(roles_path.clone(), Problem::NoSetPlayRoles);
        }
        let known = self
            .roles
            .iter()
            .map(|r| r.name.as_str())
            .collect::<Vec<_>>()
            .join(", ");
        for (i, r) in self.roles.iter().enumerate() {
            let rp = roles_path.index(i);
            if !is_name(&r.name) {
                out.push(
                    rp.key("name"),
                    Problem::BadName {
                        what: "set-play role",
                        name: r.name.clone(),
                    },
                );
            }
            if let Some(j) = self.roles[..i].iter().position(|q| q.name == r.name) {
                out.push_related(
                    rp.key("name"),
                    Problem::DuplicateSetPlayRole(r.name.clone()),
                    roles_path.index(j).key("name"),
                );
            }
            for (field, unum, mirrored) in [
                ("filled_by", Some(r.filled_by), false),
                ("filled_by_mirrored", r.filled_by_mirrored, true),
            ] {
                let Some(unum) = unum else { continue };
                if !(1..=POSITIONS).contains(&usize::from(unum)) {
                    out.push(rp.key(field), Problem::BadUnum(u32::from(unum)));
                    continue;
                }
                if let Some(other) = self.roles[..i].iter().find(|q| q.filler(mirrored) == unum) {
                    out.push(
                        rp.key(field),
                        Problem::FilledTwice {
                            unum,
                            other: other.name.clone(),
                            mirrored: if mirrored {
                                " when the set play is mirrored"
                            } else {
                                ""
                            },
                        },
                    );
                }
            }
            if r.filled_by_mirrored.is_some() && !self.mirror_y {
                out.push(
                    rp.key("filled_by_mirrored"),
                    Problem::MirroredFillWithoutMirror,
                );
            }
            // When mirrored, a role without its own mirrored filler keeps `filled_by`, which
            // may clash with another role's mirrored filler.
            if r.filled_by_mirrored.is_none()
                && self.mirror_y
                && let Some(other) = self.roles[..i]
                    .iter()
                    .find(|q| q.filled_by_mirrored.is_some() && q.filler(true) == r.filled_by)
            {
                out.push(
                    rp.key("filled_by"),
                    Problem::FilledTwice {
                        unum: r.filled_by,
                        other: other.name.clone(),
                        mirrored: " when the set play is mirrored",
                    },
                );
            }
            check_location(&r.location, kind, side, &rp.key("location"), out);
            match &r.behaviour {
                Behaviour::PassTo(to) if to == &r.name => {
                    out.push(
                        rp.key("behaviour").key("pass_to"),
                        Problem::PassToSelf(to.clone()),
                    );
                }
                Behaviour::PassTo(to) if self.role(to).is_none() => {
                    out.push(
                        rp.key("behaviour").key("pass_to"),
                        Problem::UnknownSetPlayRole {
                            role: to.clone(),
                            known: known.clone(),
                        },
                    );
                }
                Behaviour::KickTo(l) => check_point(l, &rp.key("behaviour").key("kick_to"), out),
                _ => {}
            }
            if side == Side::Theirs && r.behaviour.kicks() {
                out.push(rp.key("behaviour"), Problem::KickInTheirSetPlay);
            }
        }
        if side == Side::Ours
            && !self.roles.is_empty()
            && !self.roles.iter().any(|r| r.behaviour.kicks())
        {
            out.push(roles_path, Problem::NobodyKicks);
        }
    }
}

/// Shape checks of a location, wherever it is used.
fn check_point(l: &Location, path: &FieldPath, out: &mut Findings) {
    match l {
        Location::Absolute(p) => {
            let path = path.key("absolute");
            if !p.is_finite() {
                out.push(path, Problem::NotFinite);
            } else if !p.on_pitch() {
                out.push(path, Problem::LocationOffPitch(*p));
            }
        }
        Location::FromBall(d) => {
            let path = path.key("from_ball");
            if !d.is_finite() {
                out.push(path, Problem::NotFinite);
            } else if d.x.abs() > PITCH_LENGTH || d.y.abs() > PITCH_WIDTH {
                out.push(path, Problem::OffsetTooLarge(*d));
            }
        }
    }
}

/// A role's location: its shape, and the laws of the game for this restart.
fn check_location(
    l: &Location,
    kind: SetPlayKind,
    side: Side,
    path: &FieldPath,
    out: &mut Findings,
) {
    let before = out.0.len();
    check_point(l, path, out);
    if out.0.len() != before {
        return;
    }
    let (field, p) = match *l {
        Location::Absolute(p) => ("absolute", p),
        Location::FromBall(d) => ("from_ball", d),
    };
    let path = path.key(field);
    // At a kick-off the ball is at the centre spot, so an offset is a point too.
    let at_kick_off = kind == SetPlayKind::KickOff;
    if at_kick_off && p.x > 0.0 {
        out.push(path.clone(), Problem::KickOffOutsideOwnHalf(p));
    }
    if side == Side::Theirs {
        let distance = match l {
            Location::FromBall(d) => Some(d.distance(Point::CENTRE)),
            Location::Absolute(p) if at_kick_off => Some(p.distance(Point::CENTRE)),
            Location::Absolute(_) => None,
        };
        if let Some(distance) = distance
            && distance < CLEAR_DISTANCE
        {
            out.push(path, Problem::TooCloseToBall { distance });
        }
    }
}

/// A set play placed on the field for one ball position.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedSetPlay<'a> {
    /// The restart.
    pub kind: SetPlayKind,
    /// Whose it is.
    pub side: Side,
    /// The ball it was resolved for.
    pub ball: Point,
    /// Whether it was mirrored (ball at y > 0 and `mirror_y`).
    pub mirrored: bool,
    /// The roles, in the set play's order.
    pub roles: Vec<ResolvedRole<'a>>,
}

/// One role of a [`ResolvedSetPlay`].
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedRole<'a> {
    /// The set-play role.
    pub name: &'a str,
    /// The position that fills it.
    pub unum: Unum,
    /// Where it stands.
    pub location: Point,
    /// What it does.
    pub behaviour: ResolvedBehaviour<'a>,
}

/// A [`Behaviour`] with its targets as points.
#[derive(Debug, Clone, PartialEq)]
pub enum ResolvedBehaviour<'a> {
    /// Pass to the player filling `role`, standing at `target`.
    PassTo {
        /// The receiving role.
        role: &'a str,
        /// The position that fills it.
        unum: Unum,
        /// Its location.
        target: Point,
    },
    /// Shoot.
    Shoot,
    /// Kick to this point.
    KickTo(Point),
    /// Wait at the location.
    Hold,
}

/// How far inside our half players stand at a kick-off when they are not in the set play.
pub const KICK_OFF_MARGIN: f64 = 0.5;

impl ResolvedSetPlay<'_> {
    /// The role position `unum` fills, if any.
    pub fn role_of(&self, unum: Unum) -> Option<&ResolvedRole<'_>> {
        self.roles.iter().find(|r| r.unum == unum)
    }

    /// Where position `unum` of `formation` stands during this set play: its role's
    /// location if it fills one; else its home point, kept in our half for a kick-off, and
    /// kept out of the ball's clearance circle during theirs (then clamped to the pitch,
    /// which near a corner flag can bring it back inside; rcssserver then moves the player).
    pub fn location_for(&self, unum: Unum, formation: &Formation) -> Option<Point> {
        if let Some(r) = self.role_of(unum) {
            return Some(r.location);
        }
        let mut p = formation.position(unum)?.home;
        if self.kind == SetPlayKind::KickOff {
            p.x = p.x.min(-KICK_OFF_MARGIN);
        }
        if self.side == Side::Theirs {
            let clear = CLEAR_DISTANCE + KICK_OFF_MARGIN;
            let d = p.distance(self.ball);
            if d < clear {
                // Straight back towards our goal when standing on the ball.
                let (ux, uy) = if d > 1e-6 {
                    ((p.x - self.ball.x) / d, (p.y - self.ball.y) / d)
                } else {
                    (-1.0, 0.0)
                };
                p = Point::new(self.ball.x + ux * clear, self.ball.y + uy * clear);
                if self.kind == SetPlayKind::KickOff {
                    p.x = p.x.min(-KICK_OFF_MARGIN);
                }
            }
        }
        Some(p.clamped_to_pitch())
    }
}
