//! The formation-switch rule: the run-time cue every agent evaluates on its own.
//!
//! A rule is a list of cases; each names a formation and a condition on the goal
//! difference (ours minus theirs) and the cycles remaining. Because every agent computes
//! the same pure function of two numbers both can read off the referee, the team switches
//! formation together even when no message gets through.
//!
//! **Precedence.** Validation rejects any two cases that can both apply, so at most one case
//! applies to any situation and the order of cases does not matter. When no case applies,
//! the base formation stands: the agreement's `initial_formation`, unless the coach has
//! since published a formation switch at a sync point, which replaces the base until the
//! next one. [`SwitchRule::evaluate`] returns `None` for "no case applies"; the agreement's
//! [`crate::Agreement::evaluate_switch_rule`] fills in the initial formation.

use serde::{Deserialize, Serialize};

use crate::error::{FieldPath, Findings, Problem};

/// A condition on the goal difference, bounds inclusive: `{ at_most = -1 }` is "losing by 1
/// or more", `{ at_least = 2 }` is "winning by 2 or more". Either bound may be absent.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalDifference {
    /// Lowest goal difference that applies.
    #[serde(default)]
    pub at_least: Option<i32>,
    /// Highest goal difference that applies.
    #[serde(default)]
    pub at_most: Option<i32>,
}

/// A condition on the cycles remaining in regulation time: `{ below = 1000 }` is "under
/// 1000 cycles left". `at_least` is inclusive and `below` exclusive, so that adjacent
/// windows (`below = 1000` and `at_least = 1000`) read naturally and do not overlap.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CyclesRemaining {
    /// Lowest count that applies.
    #[serde(default)]
    pub at_least: Option<u32>,
    /// Counts below this apply.
    #[serde(default)]
    pub below: Option<u32>,
}

/// One case of the rule.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchCase {
    /// The formation to play when the case applies.
    pub formation: String,
    /// The goal-difference condition; absent means any.
    #[serde(default)]
    pub goal_difference: Option<GoalDifference>,
    /// The time condition; absent means any.
    #[serde(default)]
    pub cycles_remaining: Option<CyclesRemaining>,
}

/// The whole rule. An empty rule never switches.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchRule {
    /// The cases; at most one applies to any situation.
    #[serde(default)]
    pub cases: Vec<SwitchCase>,
}

/// An inclusive integer interval; `None` bounds are unbounded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Interval {
    lo: Option<i64>,
    hi: Option<i64>,
}

impl Interval {
    fn contains(self, v: i64) -> bool {
        self.lo.is_none_or(|lo| v >= lo) && self.hi.is_none_or(|hi| v <= hi)
    }

    fn is_empty(self) -> bool {
        matches!((self.lo, self.hi), (Some(lo), Some(hi)) if lo > hi)
    }

    fn intersect(self, other: Interval) -> Interval {
        let lo = match (self.lo, other.lo) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        };
        let hi = match (self.hi, other.hi) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        Interval { lo, hi }
    }

    /// A member, preferring the one nearest `near`.
    fn witness(self, near: i64) -> i64 {
        let v = self.lo.map_or(near, |lo| near.max(lo));
        self.hi.map_or(v, |hi| v.min(hi))
    }
}

impl SwitchCase {
    fn goals(&self) -> Interval {
        let g = self.goal_difference.unwrap_or_default();
        Interval {
            lo: g.at_least.map(i64::from),
            hi: g.at_most.map(i64::from),
        }
    }

    fn cycles(&self) -> Interval {
        let c = self.cycles_remaining.unwrap_or_default();
        // Cycles are never negative, and `below` is exclusive.
        Interval {
            lo: Some(c.at_least.map_or(0, i64::from)),
            hi: c.below.map(|b| i64::from(b) - 1),
        }
    }

    /// Whether the case applies.
    pub fn applies(&self, cycles_remaining: u32, goal_difference: i32) -> bool {
        self.goals().contains(i64::from(goal_difference))
            && self.cycles().contains(i64::from(cycles_remaining))
    }

    fn is_unconditional(&self) -> bool {
        let g = self.goal_difference.unwrap_or_default();
        let c = self.cycles_remaining.unwrap_or_default();
        g.at_least.is_none() && g.at_most.is_none() && c.at_least.is_none() && c.below.is_none()
    }
}

impl SwitchRule {
    /// The formation the rule calls for, or `None` when no case applies (then the base
    /// formation stands; see the module doc for the precedence).
    pub fn evaluate(&self, cycles_remaining: u32, goal_difference: i32) -> Option<&str> {
        self.cases
            .iter()
            .find(|c| c.applies(cycles_remaining, goal_difference))
            .map(|c| c.formation.as_str())
    }

    /// Checks conditions and overlaps; formation names are checked by the agreement, which
    /// knows the formations.
    pub(crate) fn check(&self, path: &FieldPath, out: &mut Findings) {
        let cases_path = path.key("cases");
        let mut usable = Vec::new();
        for (i, c) in self.cases.iter().enumerate() {
            let cp = cases_path.index(i);
            if c.is_unconditional() {
                out.push(cp, Problem::UnconditionalCase);
                continue;
            }
            if c.goals().is_empty() {
                out.push(
                    cp.key("goal_difference"),
                    Problem::EmptyCondition("at_least is above at_most".into()),
                );
                continue;
            }
            if c.cycles().is_empty() {
                out.push(
                    cp.key("cycles_remaining"),
                    Problem::EmptyCondition("at_least is not below below".into()),
                );
                continue;
            }
            usable.push(i);
        }
        for (n, &i) in usable.iter().enumerate() {
            for &j in &usable[..n] {
                let (a, b) = (&self.cases[i], &self.cases[j]);
                let goals = a.goals().intersect(b.goals());
                let cycles = a.cycles().intersect(b.cycles());
                if !goals.is_empty() && !cycles.is_empty() {
                    out.push_related(
                        cases_path.index(i),
                        Problem::OverlappingCases {
                            goal_difference: goals.witness(0),
                            cycles_remaining: cycles.witness(0),
                        },
                        cases_path.index(j),
                    );
                }
            }
        }
    }
}

impl std::fmt::Display for GoalDifference {
    /// In words: "losing by 1 or more", "winning by 2 or more", "level".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.at_least, self.at_most) {
            (None, None) => f.write_str("any score"),
            (Some(a), Some(b)) if a == b => match a {
                0 => f.write_str("level"),
                a if a > 0 => write!(f, "winning by exactly {a}"),
                a => write!(f, "losing by exactly {}", -i64::from(a)),
            },
            (None, Some(b)) if b < 0 => write!(f, "losing by {} or more", -i64::from(b)),
            (None, Some(0)) => f.write_str("not winning"),
            (None, Some(b)) => write!(f, "goal difference at most {b}"),
            (Some(a), None) if a > 0 => write!(f, "winning by {a} or more"),
            (Some(0), None) => f.write_str("not losing"),
            (Some(a), None) => write!(f, "goal difference at least {a}"),
            (Some(a), Some(b)) => write!(f, "goal difference {a} to {b}"),
        }
    }
}

impl std::fmt::Display for CyclesRemaining {
    /// In words: "under 1000 cycles left", "1000 to 3000 cycles left".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.at_least, self.below) {
            (None, None) => f.write_str("any time"),
            (None, Some(b)) => write!(f, "under {b} cycles left"),
            (Some(a), None) => write!(f, "at least {a} cycles left"),
            (Some(a), Some(b)) => write!(f, "{a} to {b} cycles left"),
        }
    }
}

impl std::fmt::Display for SwitchCase {
    /// "losing by 1 or more with under 1000 cycles left -> 2-4-4".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (&self.goal_difference, &self.cycles_remaining) {
            (Some(g), Some(c)) => write!(f, "{g} with {c}")?,
            (Some(g), None) => write!(f, "{g}")?,
            (None, Some(c)) => write!(f, "{c}")?,
            (None, None) => f.write_str("always")?,
        }
        write!(f, " -> {}", self.formation)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(f: &str, g: (Option<i32>, Option<i32>), c: (Option<u32>, Option<u32>)) -> SwitchCase {
        SwitchCase {
            formation: f.into(),
            goal_difference: Some(GoalDifference {
                at_least: g.0,
                at_most: g.1,
            }),
            cycles_remaining: Some(CyclesRemaining {
                at_least: c.0,
                below: c.1,
            }),
        }
    }

    fn rule() -> SwitchRule {
        SwitchRule {
            cases: vec![
                case("2-4-4", (None, Some(-1)), (None, Some(1000))),
                case("5-3-2", (Some(2), None), (None, Some(1000))),
            ],
        }
    }

    fn findings(r: &SwitchRule) -> Vec<Problem> {
        let mut out = Findings::default();
        r.check(&FieldPath::root().key("switch_rule"), &mut out);
        out.0.into_iter().map(|f| f.problem).collect()
    }

    #[test]
    fn evaluates_the_paper_style_cues() {
        let r = rule();
        assert_eq!(r.evaluate(999, -1), Some("2-4-4"));
        assert_eq!(r.evaluate(0, -5), Some("2-4-4"));
        assert_eq!(r.evaluate(1000, -1), None, "below is exclusive");
        assert_eq!(r.evaluate(500, 0), None);
        assert_eq!(r.evaluate(500, 1), None);
        assert_eq!(r.evaluate(500, 2), Some("5-3-2"));
        assert_eq!(r.evaluate(u32::MAX, i32::MIN), None);
        assert!(findings(&r).is_empty());
    }

    #[test]
    fn cases_read_as_english() {
        let r = rule();
        assert_eq!(
            r.cases[0].to_string(),
            "losing by 1 or more with under 1000 cycles left -> 2-4-4"
        );
        assert_eq!(
            r.cases[1].to_string(),
            "winning by 2 or more with under 1000 cycles left -> 5-3-2"
        );
        let c = case("4-4-2", (Some(0), Some(0)), (Some(300), Some(1000)));
        assert_eq!(c.to_string(), "level with 300 to 1000 cycles left -> 4-4-2");
    }

    #[test]
    fn overlap_is_found_with_a_witness() {
        let mut r = rule();
        r.cases
            .push(case("3-4-3", (None, Some(0)), (Some(500), Some(2000))));
        let problems = findings(&r);
        assert_eq!(
            problems,
            vec![Problem::OverlappingCases {
                goal_difference: -1,
                cycles_remaining: 500
            }]
        );
    }

    #[test]
    fn adjacent_windows_do_not_overlap() {
        let mut r = rule();
        r.cases
            .push(case("3-4-3", (None, Some(-1)), (Some(1000), Some(3000))));
        assert!(findings(&r).is_empty());
        assert_eq!(r.evaluate(1000, -1), Some("3-4-3"));
    }

    #[test]
    fn empty_and_unconditional_cases_are_errors() {
        let r = SwitchRule {
            cases: vec![
                SwitchCase {
                    formation: "4-4-2".into(),
                    goal_difference: None,
                    cycles_remaining: None,
                },
                case("4-4-2", (Some(3), Some(1)), (None, None)),
                case("4-4-2", (None, None), (Some(10), Some(10))),
            ],
        };
        let problems = findings(&r);
        assert_eq!(problems.len(), 3, "{problems:?}");
        assert_eq!(problems[0], Problem::UnconditionalCase);
    }
}

/// A formation switch as the coach publishes it on the bus: the formation, the cycle
/// from which it applies (players switch at that cycle, so the whole team changes at
/// once), and the agreement it belongs to (a switch for another agreement is ignored).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FormationSwitch {
    /// The formation's name, one of the agreement's.
    pub formation: String,
    /// The game cycle it takes effect.
    pub effective_cycle: u32,
    /// The version id of the agreement it belongs to.
    pub agreement_version: String,
}

/// What a player publishes on `telemetry` (the coach and `bus tap` read it): the
/// agreement it adopted and its formation belief.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlayerTelemetry {
    pub unum: u8,
    /// The game cycle of this report.
    pub cycle: u32,
    /// The version id and content hash (hex) of the agreement in force.
    pub agreement_version: String,
    pub agreement_hash: String,
    /// The cycle the player adopted that agreement (0: it started on it). Telemetry is
    /// best-effort (it is dropped under congestion, like all in-play traffic), so the
    /// first report on a new agreement can come a period late; this says when it
    /// really changed.
    pub agreement_adopted_cycle: u32,
    /// The formation belief: the formation and the cycle it was adopted.
    pub formation: String,
    pub formation_adopted_cycle: u32,
    /// The formation position the player holds.
    pub position: u8,
}
