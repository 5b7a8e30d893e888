//! `match --fault SPEC`: faults injected on purpose, on the server's time line.
//!
//! A spec is a comma-separated list:
//! - `kill:l7@1500`: SIGKILL the left team's player 7 at cycle 1500 (`r` for the right
//!   team); the supervisor restarts it with `(reconnect ...)`.
//! - `kill:coach-l@3000`: SIGKILL the left team's coach; it is restarted and takes its
//!   online-coach slot back.
//! - `cut-bus:l@2000-2300`: the left team's bus router goes away at 2000 and comes back
//!   on the same endpoint at 2300; the players and the coach reconnect by themselves.
//! - `flood@1000-1200`: UDP garbage at the server's three ports from a local socket,
//!   10,000 datagrams a second (`flood:N@A-B` for N a second).
//!
//! After the result line the match prints one `FAULT ...` line per fault.

use std::fmt;

/// Which team.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TeamSide {
    Left,
    Right,
}

impl TeamSide {
    fn parse(s: &str) -> Option<TeamSide> {
        match s {
            "l" => Some(TeamSide::Left),
            "r" => Some(TeamSide::Right),
            _ => None,
        }
    }
    pub fn letter(self) -> char {
        match self {
            TeamSide::Left => 'l',
            TeamSide::Right => 'r',
        }
    }
}

/// What a fault does.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FaultKind {
    KillPlayer { side: TeamSide, unum: u8 },
    KillCoach { side: TeamSide },
    CutBus { side: TeamSide, until: u32 },
    Flood { per_second: u32, until: u32 },
}

/// One fault and when.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Fault {
    pub kind: FaultKind,
    /// The cycle it starts at.
    pub at: u32,
}

/// A spec item that does not parse: which one and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("--fault item {index} `{item}`: {why}")]
pub struct FaultSpecError {
    pub index: usize,
    pub item: String,
    pub why: String,
}

/// The default flood rate (the issue's target: 10,000 datagrams a second).
pub const FLOOD_PER_SECOND: u32 = 10_000;

fn cycle(s: &str, what: &str) -> Result<u32, String> {
    s.trim()
        .parse::<u32>()
        .map_err(|_| format!("{what} `{s}` is not a cycle number"))
}

fn range(s: &str) -> Result<(u32, u32), String> {
    let (a, b) = s
        .split_once('-')
        .ok_or_else(|| format!("`{s}` is not a cycle range A-B"))?;
    let (a, b) = (cycle(a, "start")?, cycle(b, "end")?);
    if b <= a {
        return Err(format!("the range {a}-{b} ends before it starts"));
    }
    Ok((a, b))
}

fn parse_one(item: &str) -> Result<Fault, String> {
    let (what, when) = item
        .split_once('@')
        .ok_or_else(|| "no `@CYCLE` (e.g. kill:l7@1500)".to_string())?;
    let (kind, arg) = match what.split_once(':') {
        Some((k, a)) => (k, Some(a)),
        None => (what, None),
    };
    match kind {
        "kill" => {
            let target = arg.ok_or("kill needs a target: kill:l7 or kill:coach-l")?;
            let at = cycle(when, "cycle")?;
            if let Some(side) = target.strip_prefix("coach-") {
                let side = TeamSide::parse(side)
                    .ok_or_else(|| format!("coach side `{side}` is not l or r"))?;
                return Ok(Fault {
                    kind: FaultKind::KillCoach { side },
                    at,
                });
            }
            let (side, unum) = target.split_at_checked(1).unwrap_or(("", ""));
            let side = TeamSide::parse(side).ok_or_else(|| {
                format!("target `{target}` is not l1..l11, r1..r11, coach-l or coach-r")
            })?;
            let unum: u8 = unum
                .parse()
                .ok()
                .filter(|u| (1..=11).contains(u))
                .ok_or_else(|| format!("uniform number `{unum}` is not 1..11"))?;
            Ok(Fault {
                kind: FaultKind::KillPlayer { side, unum },
                at,
            })
        }
        "cut-bus" => {
            let side = arg.ok_or("cut-bus needs a team: cut-bus:l@A-B")?;
            let side =
                TeamSide::parse(side).ok_or_else(|| format!("team `{side}` is not l or r"))?;
            let (at, until) = range(when)?;
            Ok(Fault {
                kind: FaultKind::CutBus { side, until },
                at,
            })
        }
        "flood" => {
            let per_second = match arg {
                None => FLOOD_PER_SECOND,
                Some(n) => n
                    .parse::<u32>()
                    .ok()
                    .filter(|n| (1..=1_000_000).contains(n))
                    .ok_or_else(|| format!("flood rate `{n}` is not 1..1000000 a second"))?,
            };
            let (at, until) = range(when)?;
            Ok(Fault {
                kind: FaultKind::Flood { per_second, until },
                at,
            })
        }
        other => Err(format!("unknown fault `{other}` (kill, cut-bus or flood)")),
    }
}

/// Parses a comma-separated fault list.
pub fn parse(spec: &str) -> Result<Vec<Fault>, FaultSpecError> {
    spec.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .enumerate()
        .map(|(i, item)| {
            parse_one(item).map_err(|why| FaultSpecError {
                index: i + 1,
                item: item.to_string(),
                why,
            })
        })
        .collect()
}

/// For clap: one `--fault` value.
pub fn parse_arg(spec: &str) -> Result<Vec<Fault>, String> {
    parse(spec).map_err(|e| e.to_string())
}

/// What became of a fault, for its `FAULT` line.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Outcome {
    /// The cycle it actually fired at (None: the match ended first).
    pub fired_at: Option<u32>,
    /// Kill: the cycle the process was back (connected again).
    pub back_at: Option<u32>,
    /// Flood: datagrams sent.
    pub sent: u64,
    /// Cut: the cycle the bus came back.
    pub restored_at: Option<u32>,
    /// Cut: the players heard on the bus again after the restore (their telemetry),
    /// the cycle the last of them was, and the cycle from which all of them reported
    /// the same formation belief.
    pub rejoined: u8,
    pub rejoined_at: Option<u32>,
    pub beliefs_agree_at: Option<u32>,
}

/// One fault's report line.
pub struct Line<'a>(pub &'a Fault, pub &'a Outcome);

impl fmt::Display for Line<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (fault, o) = (self.0, self.1);
        let opt = |v: Option<u32>| v.map_or("-".to_string(), |v| v.to_string());
        match &fault.kind {
            FaultKind::KillPlayer { side, unum } => write!(
                f,
                "FAULT kind=kill target={}{unum} at={} back_at={} down_cycles={}",
                side.letter(),
                opt(o.fired_at),
                opt(o.back_at),
                down(o)
            ),
            FaultKind::KillCoach { side } => write!(
                f,
                "FAULT kind=kill target=coach-{} at={} back_at={} down_cycles={}",
                side.letter(),
                opt(o.fired_at),
                opt(o.back_at),
                down(o)
            ),
            FaultKind::CutBus { side, until } => write!(
                f,
                "FAULT kind=cut-bus target={} at={} until={until} restored_at={} rejoined={}/11 rejoined_at={} beliefs_agree_at={}",
                side.letter(),
                opt(o.fired_at),
                opt(o.restored_at),
                o.rejoined,
                opt(o.rejoined_at),
                opt(o.beliefs_agree_at)
            ),
            FaultKind::Flood { per_second, until } => write!(
                f,
                "FAULT kind=flood at={} until={until} per_second={per_second} sent={}",
                opt(o.fired_at),
                o.sent
            ),
        }
    }
}

fn down(o: &Outcome) -> String {
    match (o.fired_at, o.back_at) {
        (Some(a), Some(b)) => b.saturating_sub(a).to_string(),
        _ => "-".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_issue_s_example_parses() {
        let v =
            parse("kill:l7@1500,kill:coach-l@3000,cut-bus:l@2000-2300,flood@1000-1200").unwrap();
        assert_eq!(
            v,
            vec![
                Fault {
                    kind: FaultKind::KillPlayer {
                        side: TeamSide::Left,
                        unum: 7
                    },
                    at: 1500
                },
                Fault {
                    kind: FaultKind::KillCoach {
                        side: TeamSide::Left
                    },
                    at: 3000
                },
                Fault {
                    kind: FaultKind::CutBus {
                        side: TeamSide::Left,
                        until: 2300
                    },
                    at: 2000
                },
                Fault {
                    kind: FaultKind::Flood {
                        per_second: FLOOD_PER_SECOND,
                        until: 1200
                    },
                    at: 1000
                },
            ]
        );
        assert_eq!(
            parse("flood:500@1-2").unwrap()[0].kind,
            FaultKind::Flood {
                per_second: 500,
                until: 2
            }
        );
    }

    #[test]
    fn bad_items_say_which_and_why() {
        for (spec, index, why) in [
            ("kill:l12@5", 1, "uniform number `12`"),
            ("kill:l7@5,kill:x3@9", 2, "target `x3`"),
            ("kill:l7", 1, "no `@CYCLE`"),
            ("kill@5", 1, "kill needs a target"),
            ("kill:coach-z@5", 1, "coach side `z`"),
            ("cut-bus:l@300-200", 1, "ends before it starts"),
            ("cut-bus:l@300", 1, "not a cycle range"),
            ("flood:0@1-2", 1, "flood rate `0`"),
            ("flood@a-2", 1, "start `a`"),
            ("melt:l1@5", 1, "unknown fault `melt`"),
        ] {
            let e = parse(spec).unwrap_err();
            assert_eq!(e.index, index, "{spec}: {e}");
            assert!(e.to_string().contains(why), "{spec}: {e}");
        }
    }

    #[test]
    fn lines_read_as_the_issue_shows() {
        let f = &parse("kill:l7@1500").unwrap()[0];
        let o = Outcome {
            fired_at: Some(1500),
            back_at: Some(1507),
            ..Outcome::default()
        };
        assert_eq!(
            Line(f, &o).to_string(),
            "FAULT kind=kill target=l7 at=1500 back_at=1507 down_cycles=7"
        );
        assert_eq!(
            Line(f, &Outcome::default()).to_string(),
            "FAULT kind=kill target=l7 at=- back_at=- down_cycles=-"
        );
    }
}
