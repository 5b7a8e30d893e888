//! Formations: eleven flexible positions and the units they form.
//!
//! A position (the paper's flexible position) is a role name, a home point, a home range and
//! a max range. The player stands at the point of its home range nearest the ball, and may
//! leave the home range for the ball as far as its max range. Home points are where the team
//! stands when the ball is at the centre spot; the player's positioning shifts them.
//!
//! Positions are numbered 1..11 by their order in the file, and position 1 is the goalie.
//! Set plays name positions by these numbers, so that one set play serves every formation;
//! the shipped formations keep the numbers' jobs alike across formations (2 and 5 the
//! outermost defenders, 6 and 9 the wide players, 7 and 8 the central midfield, 10 and 11
//! the most advanced central players).

use serde::{Deserialize, Serialize};

use crate::error::{FieldPath, Findings, Problem};
use crate::pitch::{Area, Point};

/// A position number: 1..=11, 1 is the goalie. It is also the player's uniform number when
/// no role switch has happened.
pub type Unum = u8;

/// The number of positions in a formation.
pub const POSITIONS: usize = 11;

/// How a position reacts to the ball.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BallReaction {
    /// Keep the home point whatever the ball does; go for the ball only when it is inside
    /// the home range. For a sweeper or a holding midfielder.
    Hold,
    /// Stand at the point of the home range nearest the ball; go for the ball only when it
    /// is inside the home range.
    Shift,
    /// As `shift`, and go for the ball whenever it is inside the max range.
    Chase,
}

impl BallReaction {
    /// The name as written in TOML.
    pub fn as_str(self) -> &'static str {
        match self {
            BallReaction::Hold => "hold",
            BallReaction::Shift => "shift",
            BallReaction::Chase => "chase",
        }
    }
}

impl std::fmt::Display for BallReaction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// How a position marks opponents when the other team has the ball.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Marking {
    /// No marking.
    None,
    /// Zonal: mark the opponent inside the home range nearest our goal.
    Zone,
    /// Man-to-man: mark the opponent the unit's captain assigns (a `mark` message).
    Man,
}

impl Marking {
    /// The name as written in TOML.
    pub fn as_str(self) -> &'static str {
        match self {
            Marking::None => "none",
            Marking::Zone => "zone",
            Marking::Man => "man",
        }
    }
}

impl std::fmt::Display for Marking {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One flexible position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Position {
    /// The role name, unique in the formation (e.g. `left_back`); units name members by it.
    pub role: String,
    /// The home point.
    pub home: Point,
    /// Where the player stands, shifting towards the ball.
    pub home_range: Area,
    /// How far the player may go for the ball. Contains the home range.
    pub max_range: Area,
    /// How it reacts to the ball.
    pub ball_reaction: BallReaction,
    /// How it marks.
    pub marking: Marking,
}

/// The kinds of unit: the three lines and the three lanes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UnitKind {
    /// The back line (the goalie is not counted in the formation's name).
    Defenders,
    /// The midfield line.
    Midfielders,
    /// The forward line.
    Forwards,
    /// The left lane (y < 0).
    Left,
    /// The central lane.
    Centre,
    /// The right lane (y > 0).
    Right,
}

impl UnitKind {
    /// The name as written in TOML.
    pub fn as_str(self) -> &'static str {
        match self {
            UnitKind::Defenders => "defenders",
            UnitKind::Midfielders => "midfielders",
            UnitKind::Forwards => "forwards",
            UnitKind::Left => "left",
            UnitKind::Centre => "centre",
            UnitKind::Right => "right",
        }
    }
}

impl std::fmt::Display for UnitKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

fn one() -> u8 {
    1
}

fn default_spacing() -> f64 {
    8.0
}

fn yes() -> bool {
    true
}

/// A unit: positions that coordinate, led by a captain who assigns marking and settles
/// who goes for the ball. A position may belong to several units (a left back is in the
/// defenders and in the left lane).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Unit {
    /// Which unit.
    pub kind: UnitKind,
    /// Members, by role name.
    pub members: Vec<String>,
    /// The captain, a member.
    pub captain: String,
    /// At most this many members go for the ball at once. Default 1.
    #[serde(default = "one")]
    pub max_chasers: u8,
    /// Members keep at least this far apart, in metres. Default 8.
    #[serde(default = "default_spacing")]
    pub min_spacing_m: f64,
    /// When a member leaves its home range for the ball, the nearest other member covers its
    /// home point. Default true.
    #[serde(default = "yes")]
    pub cover: bool,
    /// Members keep level in x with the rearmost of them (a back line that steps up
    /// together, for the offside trap). Default false.
    #[serde(default)]
    pub hold_line: bool,
    /// Members may swap positions with each other during play (the paper's role switching),
    /// telling the others with a `role_switch` message. Default false.
    #[serde(default)]
    pub position_switching: bool,
}

/// A formation: eleven positions and their units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Formation {
    /// Defenders-midfielders-forwards, e.g. `4-4-2`.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Positions 1..11 in order; position 1 is the goalie.
    pub positions: Vec<Position>,
    /// The units.
    #[serde(default)]
    pub units: Vec<Unit>,
}

impl Formation {
    /// The position with number `unum` (1..=11).
    pub fn position(&self, unum: Unum) -> Option<&Position> {
        usize::from(unum)
            .checked_sub(1)
            .and_then(|i| self.positions.get(i))
    }

    /// Positions with their numbers.
    pub fn numbered(&self) -> impl Iterator<Item = (Unum, &Position)> {
        (1..=u8::MAX).zip(&self.positions)
    }

    /// The number of the position with role `role`.
    pub fn unum_of(&self, role: &str) -> Option<Unum> {
        self.numbered()
            .find(|(_, p)| p.role == role)
            .map(|(n, _)| n)
    }

    /// The unit of kind `kind`, if the formation has one.
    pub fn unit(&self, kind: UnitKind) -> Option<&Unit> {
        self.units.iter().find(|u| u.kind == kind)
    }

    /// The units position `unum` belongs to.
    pub fn units_containing(&self, unum: Unum) -> impl Iterator<Item = &Unit> {
        let role = self.position(unum).map(|p| p.role.as_str());
        self.units
            .iter()
            .filter(move |u| role.is_some_and(|r| u.members.iter().any(|m| m == r)))
    }

    /// The position number of unit `kind`'s captain.
    pub fn captain_of(&self, kind: UnitKind) -> Option<Unum> {
        self.unit(kind).and_then(|u| self.unum_of(&u.captain))
    }

    /// The position numbers of a unit's members.
    pub fn members_of(&self, kind: UnitKind) -> Vec<Unum> {
        self.unit(kind)
            .map(|u| u.members.iter().filter_map(|m| self.unum_of(m)).collect())
            .unwrap_or_default()
    }

    /// The counts the name gives, `[defenders, midfielders, forwards]`, for a name in the
    /// three-line notation that adds up to ten.
    pub fn line_counts(&self) -> Option<[usize; 3]> {
        parse_formation_name(&self.name)
    }

    pub(crate) fn check(&self, path: &FieldPath, out: &mut Findings) {
        let name_path = path.key("name");
        if !is_name(&self.name) {
            out.push(
                name_path,
                Problem::BadName {
                    what: "formation name",
                    name: self.name.clone(),
                },
            );
        } else if parse_line_notation(&self.name)
            .is_none_or(|v| v.iter().sum::<usize>() != POSITIONS - 1)
        {
            out.push(name_path, Problem::BadFormationName(self.name.clone()));
        }

        let positions_path = path.key("positions");
        if self.positions.len() != POSITIONS {
            out.push(
                positions_path.clone(),
                Problem::PositionCount(self.positions.len()),
            );
        }
        for (unum, p) in self.numbered() {
            let pp = positions_path.index(usize::from(unum) - 1);
            check_position(unum, p, &pp, out);
            if let Some(first) = self
                .numbered()
                .take_while(|(n, _)| *n < unum)
                .find(|(_, q)| q.role == p.role)
            {
                out.push(
                    pp.key("role"),
                    Problem::DuplicateRole {
                        role: p.role.clone(),
                        first: first.0,
                    },
                );
            }
        }

        let units_path = path.key("units");
        for (i, u) in self.units.iter().enumerate() {
            let up = units_path.index(i);
            if let Some(j) = self.units[..i].iter().position(|v| v.kind == u.kind) {
                out.push_related(
                    up.key("kind"),
                    Problem::DuplicateUnit(u.kind),
                    units_path.index(j).key("kind"),
                );
            }
            self.check_unit(u, &up, out);
        }
    }

    fn check_unit(&self, u: &Unit, path: &FieldPath, out: &mut Findings) {
        let members_path = path.key("members");
        if u.members.is_empty() {
            out.push(members_path.clone(), Problem::EmptyUnit);
        }
        for (i, m) in u.members.iter().enumerate() {
            if self.unum_of(m).is_none() {
                out.push(
                    members_path.index(i),
                    Problem::UnknownMember {
                        role: m.clone(),
                        formation: self.name.clone(),
                    },
                );
            } else if u.members[..i].contains(m) {
                out.push(members_path.index(i), Problem::DuplicateMember(m.clone()));
            }
        }
        if !u.members.contains(&u.captain) {
            out.push(
                path.key("captain"),
                Problem::CaptainNotInUnit {
                    captain: u.captain.clone(),
                    unit: u.kind,
                },
            );
        }
        if u.max_chasers == 0 || usize::from(u.max_chasers) > u.members.len().max(1) {
            out.push(
                path.key("max_chasers"),
                Problem::MaxChasers {
                    value: u.max_chasers,
                    members: u.members.len(),
                },
            );
        }
        if !(u.min_spacing_m.is_finite()
            && (0.0..=crate::pitch::PITCH_WIDTH).contains(&u.min_spacing_m))
        {
            out.push(path.key("min_spacing_m"), Problem::Spacing(u.min_spacing_m));
        }
        let line = match u.kind {
            UnitKind::Defenders => Some(0),
            UnitKind::Midfielders => Some(1),
            UnitKind::Forwards => Some(2),
            _ => None,
        };
        if let (Some(line), Some(counts)) = (line, self.line_counts()) {
            let found = u
                .members
                .iter()
                .filter(|m| self.unum_of(m).is_some_and(|n| n != 1))
                .count();
            if found != counts[line] {
                out.push(
                    members_path,
                    Problem::UnitSizeMismatch {
                        formation: self.name.clone(),
                        unit: u.kind,
                        expected: counts[line],
                        found,
                    },
                );
            }
        }
    }
}

fn check_position(unum: Unum, p: &Position, path: &FieldPath, out: &mut Findings) {
    if !is_name(&p.role) {
        out.push(
            path.key("role"),
            Problem::BadName {
                what: "role",
                name: p.role.clone(),
            },
        );
    }
    if (unum == 1) != (p.role == "goalie") {
        out.push(
            path.key("role"),
            Problem::GoalieMisplaced {
                unum,
                role: p.role.clone(),
            },
        );
    }
    let home_ok = p.home.is_finite();
    if !home_ok {
        out.push(path.key("home"), Problem::NotFinite);
    } else if !p.home.on_pitch() {
        out.push(
            path.key("home"),
            Problem::HomeOffPitch { unum, home: p.home },
        );
    }
    let home_range_ok = check_area(&p.home_range, &path.key("home_range"), out);
    let max_range_ok = check_area(&p.max_range, &path.key("max_range"), out);
    if home_ok && home_range_ok && !p.home_range.contains(p.home) {
        out.push(
            path.key("home"),
            Problem::HomeOutsideHomeRange {
                unum,
                home: p.home,
                range: p.home_range,
            },
        );
    }
    if home_ok && max_range_ok && !p.max_range.contains(p.home) {
        out.push(
            path.key("home"),
            Problem::HomeOutsideMaxRange {
                unum,
                home: p.home,
                range: p.max_range,
            },
        );
    }
    if home_range_ok && max_range_ok && !p.max_range.contains_area(&p.home_range) {
        out.push(
            path.key("home_range"),
            Problem::HomeRangeOutsideMaxRange {
                unum,
                home_range: p.home_range,
                max_range: p.max_range,
            },
        );
    }
}

/// Checks an area on its own; true when it is usable for containment tests.
fn check_area(a: &Area, path: &FieldPath, out: &mut Findings) -> bool {
    if !a.is_finite() {
        out.push(path.clone(), Problem::NotFinite);
        return false;
    }
    if let Some(why) = a.shape_problem() {
        out.push(path.clone(), Problem::DegenerateArea(why));
        return false;
    }
    if !Area::Rect(crate::pitch::Rect::PITCH).contains_area(a) {
        out.push(path.clone(), Problem::AreaOffPitch { area: *a });
    }
    true
}

/// Lower-case letters, digits, `_` and `-`, 1 to 32 of them: names that read the same in
/// TOML, on the bus and in logs.
pub(crate) fn is_name(s: &str) -> bool {
    (1..=32).contains(&s.len())
        && s.bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_' || b == b'-')
}

/// `"4-4-2"` -> `[4, 4, 2]`; any number of lines.
fn parse_line_notation(name: &str) -> Option<Vec<usize>> {
    name.split('-')
        .map(|s| {
            if (1..=2).contains(&s.len()) && s.bytes().all(|b| b.is_ascii_digit()) {
                s.parse().ok()
            } else {
                None
            }
        })
        .collect::<Option<Vec<usize>>>()
        .filter(|v| v.len() >= 3)
}

/// `"4-4-2"` -> `[4, 4, 2]` when the name has exactly three lines adding up to ten.
pub(crate) fn parse_formation_name(name: &str) -> Option<[usize; 3]> {
    match parse_line_notation(name)?.as_slice() {
        &[d, m, f] if d + m + f == POSITIONS - 1 => Some([d, m, f]),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formation_names() {
        assert_eq!(parse_formation_name("4-4-2"), Some([4, 4, 2]));
        assert_eq!(parse_formation_name("8-2-0"), Some([8, 2, 0]));
        assert_eq!(parse_formation_name("4-4-3"), None);
        assert_eq!(parse_formation_name("4-2-3-1"), None);
        assert_eq!(parse_line_notation("4-2-3-1"), Some(vec![4, 2, 3, 1]));
        assert_eq!(parse_line_notation("diamond"), None);
        assert_eq!(parse_line_notation("4-4"), None);
    }

    #[test]
    fn names() {
        assert!(is_name("left_back"));
        assert!(is_name("4-4-2"));
        assert!(!is_name(""));
        assert!(!is_name("Left Back"));
        assert!(!is_name(&"a".repeat(33)));
    }
}
