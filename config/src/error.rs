//! Diagnostics: what is wrong with an agreement, where, and why.
//!
//! Validation never stops at the first problem (rust-analyzer's habit): it collects every
//! finding it can, each naming a [`FieldPath`] into the document. The TOML loader then
//! maps paths to line and column through the spans the `toml` parser kept; an agreement
//! that came over the bus has no text, so its diagnostics carry the path alone.

use std::borrow::Cow;
use std::fmt;

use crate::comms::ShapingError;

/// One step of a [`FieldPath`].
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Segment {
    /// A table key, as written in TOML.
    Key(Cow<'static, str>),
    /// An array index, counted from 0.
    Index(usize),
}

/// Where in the document a problem is: `formations[2].positions[0].home`. Indices count from
/// 0, as TOML tools do; messages about a position also give its number (1..11).
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash)]
pub struct FieldPath(Vec<Segment>);

impl FieldPath {
    /// The whole document.
    pub fn root() -> Self {
        FieldPath(Vec::new())
    }

    /// This path followed by table key `k`.
    pub fn key(&self, k: impl Into<Cow<'static, str>>) -> Self {
        let mut v = self.0.clone();
        v.push(Segment::Key(k.into()));
        FieldPath(v)
    }

    /// This path followed by array index `i`.
    pub fn index(&self, i: usize) -> Self {
        let mut v = self.0.clone();
        v.push(Segment::Index(i));
        FieldPath(v)
    }

    /// The steps, outermost first.
    pub fn segments(&self) -> &[Segment] {
        &self.0
    }

    /// Whether this is the whole document.
    pub fn is_root(&self) -> bool {
        self.0.is_empty()
    }

    pub(crate) fn from_segments(v: Vec<Segment>) -> Self {
        FieldPath(v)
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str("(document)");
        }
        for (i, s) in self.0.iter().enumerate() {
            match s {
                Segment::Key(k) if i == 0 => write!(f, "{k}")?,
                Segment::Key(k) => write!(f, ".{k}")?,
                Segment::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// A position in a text, both counted from 1; the column counts characters, not bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct LineCol {
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1, in characters.
    pub column: usize,
}

impl LineCol {
    /// The line and column of byte offset `offset` in `text` (clamped to the text's end and
    /// moved back to a character boundary, so that any offset is safe).
    pub fn of_offset(text: &str, offset: usize) -> LineCol {
        let mut offset = offset.min(text.len());
        while !text.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = text[line_start..offset].chars().count() + 1;
        LineCol { line, column }
    }
}

impl fmt::Display for LineCol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

/// What is wrong. Every check of the validator has its own variant, so that callers and
/// tests can match on the kind of problem instead of on message text.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Problem {
    /// The file could not be read.
    #[error("cannot read the file: {0}")]
    Io(String),
    /// The text is not TOML.
    #[error("TOML syntax error: {0}")]
    Syntax(String),
    /// The TOML does not fit the schema: an unknown field (a typo, usually), a missing
    /// field, or a value of the wrong type.
    #[error("{0}")]
    Schema(String),
    /// An agreement received as data (over the bus) did not decode.
    #[error("cannot decode the agreement: {0}")]
    Decode(String),

    /// The version id is empty, too long, or has characters other than letters, digits,
    /// `.`, `_` and `-`.
    #[error("version id {0:?} must be 1 to 64 letters, digits, '.', '_' or '-'")]
    BadVersion(String),
    /// A name (formation, role) is empty or has characters other than lower-case letters,
    /// digits, `_` and `-`.
    #[error("{what} {name:?} must be 1 to 32 lower-case letters, digits, '_' or '-'")]
    BadName {
        /// What kind of name.
        what: &'static str,
        /// The name as written.
        name: String,
    },
    /// A number is NaN or infinite.
    #[error("must be a finite number")]
    NotFinite,

    /// The agreement has no formation.
    #[error("an agreement needs at least one formation")]
    NoFormations,
    /// Two formations share a name.
    #[error("formation {0:?} is defined twice")]
    DuplicateFormation(String),
    /// A formation name is not in defenders-midfielders-forwards notation.
    #[error(
        "formation name {0:?} must be defenders-midfielders-forwards counts such as \"4-4-2\", \
         adding up to 10 (the goalie, position 1, is not counted)"
    )]
    BadFormationName(String),
    /// A formation does not have exactly 11 positions.
    #[error("a formation has 11 positions (position 1 is the goalie), found {0}")]
    PositionCount(usize),
    /// Position 1 is not the goalie, or the goalie is elsewhere.
    #[error(
        "position {unum} has role {role:?}: position 1, and only position 1, is the \"goalie\""
    )]
    GoalieMisplaced {
        /// The position number.
        unum: u8,
        /// Its role.
        role: String,
    },
    /// Two positions of one formation share a role name.
    #[error("role {role:?} is used by position {first} already")]
    DuplicateRole {
        /// The role.
        role: String,
        /// The position that has it first.
        first: u8,
    },
    /// A home point is off the pitch.
    #[error("position {unum}'s home {home} is off the pitch (x in [-52.5, 52.5], y in [-34, 34])")]
    HomeOffPitch {
        /// The position number.
        unum: u8,
        /// The home point.
        home: crate::Point,
    },
    /// A home range or max range is not inside the pitch.
    #[error("{area} reaches off the pitch (x in [-52.5, 52.5], y in [-34, 34])")]
    AreaOffPitch {
        /// The area.
        area: crate::Area,
    },
    /// A rectangle with min >= max, or a circle with radius <= 0.
    #[error("{0}")]
    DegenerateArea(String),
    /// A home point outside its own home range.
    #[error("position {unum}'s home {home} is outside its home range {range}")]
    HomeOutsideHomeRange {
        /// The position number.
        unum: u8,
        /// The home point.
        home: crate::Point,
        /// The home range.
        range: crate::Area,
    },
    /// A home point outside its own max range.
    #[error("position {unum}'s home {home} is outside its max range {range}")]
    HomeOutsideMaxRange {
        /// The position number.
        unum: u8,
        /// The home point.
        home: crate::Point,
        /// The max range.
        range: crate::Area,
    },
    /// A home range that reaches outside the max range.
    #[error("position {unum}'s home range {home_range} is not inside its max range {max_range}")]
    HomeRangeOutsideMaxRange {
        /// The position number.
        unum: u8,
        /// The home range.
        home_range: crate::Area,
        /// The max range.
        max_range: crate::Area,
    },

    /// A unit appears twice in one formation.
    #[error("unit {0} is defined twice in this formation")]
    DuplicateUnit(crate::UnitKind),
    /// A unit with no members.
    #[error("a unit needs at least one member")]
    EmptyUnit,
    /// A unit member that is not a role of the formation.
    #[error("unit member {role:?} is not a role of formation {formation:?}")]
    UnknownMember {
        /// The name as written.
        role: String,
        /// The formation.
        formation: String,
    },
    /// A member listed twice.
    #[error("unit member {0:?} is listed twice")]
    DuplicateMember(String),
    /// A captain who is not a member of the unit.
    #[error("captain {captain:?} is not a member of the {unit} unit")]
    CaptainNotInUnit {
        /// The captain.
        captain: String,
        /// The unit.
        unit: crate::UnitKind,
    },
    /// `max_chasers` is 0 or more than the unit has members.
    #[error("max_chasers {value} must be between 1 and the unit's {members} members")]
    MaxChasers {
        /// As written.
        value: u8,
        /// The number of members.
        members: usize,
    },
    /// `min_spacing_m` is negative or larger than the pitch is wide.
    #[error("min_spacing_m {0} must be between 0 and 68 (the pitch's width)")]
    Spacing(f64),
    /// A defenders, midfielders or forwards unit whose size disagrees with the formation's
    /// name.
    #[error(
        "formation {formation:?} has {expected} {unit} by its name, but the {unit} unit has \
         {found} outfield members"
    )]
    UnitSizeMismatch {
        /// The formation.
        formation: String,
        /// The unit.
        unit: crate::UnitKind,
        /// The count the name gives.
        expected: usize,
        /// The count of members other than the goalie.
        found: usize,
    },

    /// A set play with no roles.
    #[error("a set play needs at least one role")]
    NoSetPlayRoles,
    /// Two roles of one set play share a name.
    #[error("set-play role {0:?} is defined twice")]
    DuplicateSetPlayRole(String),
    /// A set play names a role it does not define.
    #[error("{role:?} is not a role of this set play (its roles: {known})")]
    UnknownSetPlayRole {
        /// The name as written.
        role: String,
        /// The roles the set play has.
        known: String,
    },
    /// A role that passes to itself.
    #[error("role {0:?} passes to itself")]
    PassToSelf(String),
    /// A position number outside 1..=11.
    #[error("position number {0} is not in 1..=11")]
    BadUnum(u32),
    /// One position fills two roles of a set play.
    #[error("position {unum} already fills role {other:?}{mirrored}")]
    FilledTwice {
        /// The position number.
        unum: u8,
        /// The role it fills already.
        other: String,
        /// Empty, or " when the set play is mirrored".
        mirrored: &'static str,
    },
    /// `filled_by_mirrored` in a set play that is not mirrored.
    #[error("filled_by_mirrored is only used when mirror_y = true")]
    MirroredFillWithoutMirror,
    /// One of our set plays in which nobody kicks: play would never restart.
    #[error(
        "in our set play some role must kick (pass_to, shoot or kick_to), or play never restarts"
    )]
    NobodyKicks,
    /// A role in their set play that kicks: only they may touch the ball.
    #[error("in their set play we may not kick the ball: every role must \"hold\"")]
    KickInTheirSetPlay,
    /// A location too close to the ball in their set play.
    #[error(
        "{distance:.2} m from the ball: in their set play we must stay {clear} m away \
         (rcssserver's KICK_OFF_CLEAR_DISTANCE)",
        clear = crate::pitch::CLEAR_DISTANCE
    )]
    TooCloseToBall {
        /// The distance as written.
        distance: f64,
    },
    /// A kick-off location in the opponents' half.
    #[error(
        "{0} is in the opponents' half: before kick-off every player stays in its own half (x <= 0)"
    )]
    KickOffOutsideOwnHalf(crate::Point),
    /// An absolute set-play location off the pitch.
    #[error("{0} is off the pitch")]
    LocationOffPitch(crate::Point),
    /// A ball-relative offset longer than the pitch.
    #[error("offset {0} is longer than the pitch")]
    OffsetTooLarge(crate::Point),

    /// A formation name that no formation has.
    #[error("no formation is named {name:?} (formations: {known})")]
    UnknownFormation {
        /// The name as written.
        name: String,
        /// The formations the agreement has.
        known: String,
    },
    /// A switch-rule condition that can never hold.
    #[error("{0}: this case can never apply")]
    EmptyCondition(String),
    /// A switch-rule case with no condition.
    #[error("this case has no condition, so it applies always; set initial_formation instead")]
    UnconditionalCase,
    /// Two switch-rule cases that can both apply.
    #[error(
        "overlaps another case: both apply when the goal difference is {goal_difference} with {cycles_remaining} cycles remaining"
    )]
    OverlappingCases {
        /// A goal difference at which both apply.
        goal_difference: i64,
        /// A cycles-remaining count at which both apply.
        cycles_remaining: i64,
    },

    /// A shaping-profile parameter out of range.
    #[error("{0}")]
    Shaping(ShapingError),
    /// The play profile does not say which kinds may be sent.
    #[error(
        "the agreement must say which message kinds may be sent during play: set in_play_kinds"
    )]
    InPlayKindsMissing,
    /// `in_play_kinds` in the sync-point profile.
    #[error("in_play_kinds means nothing at sync points, where every kind may be sent")]
    InPlayKindsAtSync,
    /// The silent profile during play with kinds allowed.
    #[error("the silent profile lets nothing through during play, so in_play_kinds must be empty")]
    SilentWithKinds,
    /// A bad bus key.
    #[error(
        "bus key {0:?} must be 1 to 32 ASCII letters, digits, '_' or '-' (one zenoh key chunk, no wildcards)"
    )]
    BadBusKey(String),
    /// A credentials reference that is not one.
    #[error("{0}")]
    BadCredentials(String),
    /// Something that looks like a secret written into the agreement.
    #[error(
        "this looks like an inline secret; an agreement names where the secret is (credentials = {{ env = \"NAME\" }} or {{ file = \"path\" }}), never the secret itself"
    )]
    InlineSecret,
}

impl Problem {
    /// Whether the problem was found by checking the content (as opposed to reading or
    /// parsing it).
    pub fn is_semantic(&self) -> bool {
        !matches!(
            self,
            Problem::Io(_) | Problem::Syntax(_) | Problem::Schema(_) | Problem::Decode(_)
        )
    }
}

/// A problem at a path, as validation finds it (before the path is given a line).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Finding {
    pub path: FieldPath,
    pub problem: Problem,
    pub see_also: Option<FieldPath>,
}

/// Collects findings; validation functions push into it and never return early.
#[derive(Debug, Default)]
pub(crate) struct Findings(pub Vec<Finding>);

impl Findings {
    pub fn push(&mut self, path: FieldPath, problem: Problem) {
        self.0.push(Finding {
            path,
            problem,
            see_also: None,
        });
    }

    pub fn push_related(&mut self, path: FieldPath, problem: Problem, see_also: FieldPath) {
        self.0.push(Finding {
            path,
            problem,
            see_also: Some(see_also),
        });
    }
}

/// Another place a diagnostic refers to (the first definition of a duplicate, the other
/// case of an overlap).
#[derive(Debug, Clone, PartialEq)]
pub struct Related {
    /// The other field.
    pub field: FieldPath,
    /// Its position, when the agreement came from text.
    pub at: Option<LineCol>,
}

/// One problem with an agreement: `origin:line:col: field.path: why`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct Diagnostic {
    /// Where the agreement came from: a file path, or a name given by the caller.
    pub origin: String,
    /// The line and column, when the agreement came from text.
    pub at: Option<LineCol>,
    /// The field.
    pub field: FieldPath,
    /// What is wrong.
    #[source]
    pub problem: Problem,
    /// Another place involved.
    pub see_also: Option<Related>,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.at {
            Some(at) => write!(
                f,
                "{}:{}: {}: {}",
                self.origin, at, self.field, self.problem
            )?,
            None => write!(f, "{}: {}: {}", self.origin, self.field, self.problem)?,
        }
        if let Some(rel) = &self.see_also {
            match rel.at {
                Some(at) => write!(f, " (see {} at line {})", rel.field, at.line)?,
                None => write!(f, " (see {})", rel.field)?,
            }
        }
        Ok(())
    }
}

/// Every problem found in one agreement; never empty. Display prints one diagnostic a line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct AgreementErrors {
    diagnostics: Vec<Diagnostic>,
}

impl AgreementErrors {
    /// `None` when there is nothing to report.
    pub(crate) fn new(mut diagnostics: Vec<Diagnostic>) -> Option<Self> {
        if diagnostics.is_empty() {
            return None;
        }
        // Text order, so that a reader fixes a file top to bottom; a stable sort keeps the
        // order of findings that share a position.
        diagnostics.sort_by_key(|d| d.at);
        Some(AgreementErrors { diagnostics })
    }

    /// A single diagnostic.
    pub(crate) fn one(d: Diagnostic) -> Self {
        AgreementErrors {
            diagnostics: vec![d],
        }
    }

    /// The diagnostics, in text order.
    pub fn diagnostics(&self) -> &[Diagnostic] {
        &self.diagnostics
    }

    /// How many.
    pub fn len(&self) -> usize {
        self.diagnostics.len()
    }

    /// Always false; present because clippy asks for it beside `len`.
    pub fn is_empty(&self) -> bool {
        self.diagnostics.is_empty()
    }

    /// The diagnostics, in text order.
    pub fn iter(&self) -> std::slice::Iter<'_, Diagnostic> {
        self.diagnostics.iter()
    }
}

impl IntoIterator for AgreementErrors {
    type Item = Diagnostic;
    type IntoIter = std::vec::IntoIter<Diagnostic>;
    fn into_iter(self) -> Self::IntoIter {
        self.diagnostics.into_iter()
    }
}

impl<'a> IntoIterator for &'a AgreementErrors {
    type Item = &'a Diagnostic;
    type IntoIter = std::slice::Iter<'a, Diagnostic>;
    fn into_iter(self) -> Self::IntoIter {
        self.diagnostics.iter()
    }
}

impl fmt::Display for AgreementErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.diagnostics.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{d}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_from_one_in_characters() {
        let text = "a = 1\nbé = 2\n";
        assert_eq!(LineCol::of_offset(text, 0), LineCol { line: 1, column: 1 });
        assert_eq!(LineCol::of_offset(text, 6), LineCol { line: 2, column: 1 });
        // 'é' is two bytes; the '=' after "bé " is the 4th character of line 2.
        let eq = text.rfind('=').unwrap_or(0);
        assert_eq!(LineCol::of_offset(text, eq), LineCol { line: 2, column: 4 });
        // Offsets past the end or inside a character are safe.
        assert_eq!(LineCol::of_offset(text, 1000).line, 3);
        assert_eq!(LineCol::of_offset(text, 8).column, 2);
    }

    #[test]
    fn paths_print_like_toml_tools() {
        let p = FieldPath::root().key("formations").index(2).key("home");
        assert_eq!(p.to_string(), "formations[2].home");
        assert_eq!(FieldPath::root().to_string(), "(document)");
    }

    #[test]
    fn diagnostics_print_origin_line_field_and_why() {
        let d = Diagnostic {
            origin: "a.toml".into(),
            at: Some(LineCol { line: 3, column: 5 }),
            field: FieldPath::root().key("version"),
            problem: Problem::BadVersion(String::new()),
            see_also: None,
        };
        assert!(
            d.to_string()
                .starts_with("a.toml:3:5: version: version id \"\""),
            "{d}"
        );
    }
}
