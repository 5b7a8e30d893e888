//! Who adopted which agreement, and when, from the players' telemetry (sans-io).
//!
//! Every player publishes a [`PlayerTelemetry`] on `telemetry/player/<unum>` every 10
//! cycles and at once whenever its agreement or formation changes, so the first report
//! of a version from a player carries the cycle it adopted that version. The match
//! summary prints one line per team and agreement, which other tools parse:
//!
//! ```text
//! ADOPTED team=NAME agreement=VERSION players=K/11 by_cycle=N
//! ```
//!
//! K is how many players were seen on that agreement, N the cycle by which the last of
//! them had adopted it (`none` when K is 0: an agreement the coach published that no
//! player took).
//!
//! Telemetry travels with congestion control "drop" (it must never stall a player), so
//! the report a player sends the cycle it adopts an agreement can be lost in the burst of
//! a sync point. The adoption cycle is then read from the next report: a player resets
//! its formation belief when it adopts an agreement (`formation_adopted_cycle` becomes
//! the adoption cycle), so a first report on a new agreement whose formation was adopted
//! after the player's previous report tells when it changed. The estimate is clamped
//! between the previous report and this one, so it is never earlier than the evidence.

use std::collections::BTreeMap;

use config::PlayerTelemetry;

/// The team size (rcssserver `MAX_PLAYER`).
pub const TEAM_SIZE: usize = 11;

/// One player's latest report.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlayerView {
    /// The latest telemetry.
    pub latest: PlayerTelemetry,
}

#[derive(Debug, Clone, Default, PartialEq, Eq)]
struct VersionRecord {
    /// Unum -> the cycle of the first report on this version.
    first: BTreeMap<u8, u32>,
}

/// The tally of one team.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct AdoptionTally {
    team: String,
    order: Vec<String>,
    versions: BTreeMap<String, VersionRecord>,
    latest: BTreeMap<u8, PlayerTelemetry>,
}

impl AdoptionTally {
    /// An empty tally for `team`.
    pub fn new(team: &str) -> Self {
        AdoptionTally {
            team: team.to_owned(),
            ..AdoptionTally::default()
        }
    }

    /// The team.
    pub fn team(&self) -> &str {
        &self.team
    }

    fn entry(&mut self, version: &str) -> &mut VersionRecord {
        if !self.versions.contains_key(version) {
            self.order.push(version.to_owned());
        }
        self.versions.entry(version.to_owned()).or_default()
    }

    /// Lists `version` even if no player adopts it (an agreement the coach published).
    pub fn expect(&mut self, version: &str) {
        self.entry(version);
    }

    /// Takes in one report. Reports with a unum outside 1..=11 are ignored.
    pub fn handle(&mut self, t: &PlayerTelemetry) {
        if !(1..=TEAM_SIZE as u8).contains(&t.unum) {
            return;
        }
        let adopted = match self.latest.get(&t.unum) {
            Some(prev) if prev.agreement_hash != t.agreement_hash => {
                let lo = prev.cycle.min(t.cycle);
                t.formation_adopted_cycle.clamp(lo, t.cycle)
            }
            _ => t.cycle,
        };
        let rec = self.entry(&t.agreement_version);
        let first = rec.first.entry(t.unum).or_insert(adopted);
        *first = (*first).min(adopted);
        let newer = self
            .latest
            .get(&t.unum)
            .is_none_or(|old| old.cycle <= t.cycle);
        if newer {
            self.latest.insert(t.unum, t.clone());
        }
    }

    /// How many players were seen on `version`, and the cycle by which the last of them
    /// had adopted it.
    pub fn adoption(&self, version: &str) -> (usize, Option<u32>) {
        match self.versions.get(version) {
            Some(r) => (r.first.len(), r.first.values().copied().max()),
            None => (0, None),
        }
    }

    /// The earliest cycle any player reported `version`.
    pub fn first_adoption(&self, version: &str) -> Option<u32> {
        self.versions.get(version)?.first.values().copied().min()
    }

    /// The latest report of each player.
    pub fn latest(&self) -> impl Iterator<Item = &PlayerTelemetry> {
        self.latest.values()
    }

    /// The latest report of player `unum`.
    pub fn player(&self, unum: u8) -> Option<&PlayerTelemetry> {
        self.latest.get(&unum)
    }

    /// The agreement hash most players report now, with how many report it.
    pub fn majority_hash(&self) -> Option<(String, usize)> {
        let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
        for t in self.latest.values() {
            *counts.entry(t.agreement_hash.as_str()).or_default() += 1;
        }
        counts
            .into_iter()
            .max_by_key(|(_, n)| *n)
            .map(|(h, n)| (h.to_owned(), n))
    }

    /// The `ADOPTED` summary lines, in the order the agreements appeared.
    pub fn lines(&self) -> Vec<String> {
        self.order
            .iter()
            .map(|v| {
                let (k, n) = self.adoption(v);
                adopted_line(&self.team, v, k, n)
            })
            .collect()
    }
}

/// `ADOPTED team=NAME agreement=VERSION players=K/11 by_cycle=N`.
pub fn adopted_line(team: &str, version: &str, players: usize, by_cycle: Option<u32>) -> String {
    let n = by_cycle.map_or_else(|| "none".to_owned(), |c| c.to_string());
    format!("ADOPTED team={team} agreement={version} players={players}/{TEAM_SIZE} by_cycle={n}")
}

/// A parsed `ADOPTED` line (for tools and tests).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AdoptedLine {
    /// The team.
    pub team: String,
    /// The agreement version.
    pub agreement: String,
    /// K.
    pub players: usize,
    /// N, `None` for `none`.
    pub by_cycle: Option<u32>,
}

/// Parses a line written by [`adopted_line`].
pub fn parse_adopted_line(line: &str) -> Option<AdoptedLine> {
    let rest = line.trim().strip_prefix("ADOPTED ")?;
    let mut fields = rest.split(' ');
    let team = fields.next()?.strip_prefix("team=")?.to_owned();
    let agreement = fields.next()?.strip_prefix("agreement=")?.to_owned();
    let players = fields.next()?.strip_prefix("players=")?;
    let (k, of) = players.split_once('/')?;
    if of != "11" {
        return None;
    }
    let players = k.parse().ok()?;
    let n = fields.next()?.strip_prefix("by_cycle=")?;
    let by_cycle = if n == "none" {
        None
    } else {
        Some(n.parse().ok()?)
    };
    if fields.next().is_some() {
        return None;
    }
    Some(AdoptedLine {
        team,
        agreement,
        players,
        by_cycle,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(unum: u8, cycle: u32, v: &str) -> PlayerTelemetry {
        PlayerTelemetry {
            unum,
            cycle,
            agreement_version: v.to_owned(),
            agreement_hash: format!("hash-{v}"),
            agreement_adopted_cycle: cycle,
            formation: "4-4-2".to_owned(),
            // As a player reports right after adopting: the formation dates from now.
            formation_adopted_cycle: cycle,
            position: unum,
        }
    }

    #[test]
    fn lines_count_players_and_the_last_adoption() {
        let mut tally = AdoptionTally::new("Alpha");
        for u in 1..=11 {
            tally.handle(&t(u, 0, "default-v1"));
        }
        tally.expect("attacking-v1");
        for u in 1..=10 {
            tally.handle(&t(u, 200, "attacking-v1"));
        }
        tally.handle(&t(11, 203, "attacking-v1"));
        // A later report of the same version does not move the adoption cycle.
        tally.handle(&t(11, 250, "attacking-v1"));
        tally.expect("never-v1");
        assert_eq!(
            tally.lines(),
            vec![
                "ADOPTED team=Alpha agreement=default-v1 players=11/11 by_cycle=0",
                "ADOPTED team=Alpha agreement=attacking-v1 players=11/11 by_cycle=203",
                "ADOPTED team=Alpha agreement=never-v1 players=0/11 by_cycle=none",
            ]
        );
        assert_eq!(tally.first_adoption("attacking-v1"), Some(200));
        assert_eq!(
            tally.majority_hash(),
            Some(("hash-attacking-v1".to_owned(), 11))
        );
        assert_eq!(tally.player(11).map(|p| p.cycle), Some(250));
    }

    #[test]
    fn out_of_order_reports_keep_the_earliest_cycle_and_latest_state() {
        let mut tally = AdoptionTally::new("Alpha");
        tally.handle(&t(3, 210, "b"));
        tally.handle(&t(3, 205, "b"));
        tally.handle(&t(0, 1, "b"));
        tally.handle(&t(12, 1, "b"));
        assert_eq!(tally.adoption("b"), (1, Some(205)));
        assert_eq!(tally.player(3).map(|p| p.cycle), Some(210));
    }

    #[test]
    fn a_lost_adoption_report_is_read_from_the_next_one() {
        let mut tally = AdoptionTally::new("Alpha");
        tally.handle(&t(4, 190, "a"));
        // The report of cycle 200 was lost; the next one says the formation (reset at the
        // adoption) dates from 200.
        let mut late = t(4, 210, "b");
        late.formation_adopted_cycle = 200;
        tally.handle(&late);
        assert_eq!(tally.adoption("b"), (1, Some(200)));
        // A formation date before the previous report is no evidence: clamped to it.
        tally.handle(&t(5, 190, "a"));
        let mut odd = t(5, 210, "b");
        odd.formation_adopted_cycle = 3;
        tally.handle(&odd);
        assert_eq!(tally.first_adoption("b"), Some(190));
        // A player's first report ever counts at its own cycle.
        let mut fresh = t(6, 300, "b");
        fresh.formation_adopted_cycle = 0;
        tally.handle(&fresh);
        assert_eq!(tally.adoption("b"), (3, Some(300)));
    }

    #[test]
    fn lines_parse_back() {
        let line = adopted_line("Alpha", "attacking-v1", 11, Some(203));
        assert_eq!(
            parse_adopted_line(&line),
            Some(AdoptedLine {
                team: "Alpha".into(),
                agreement: "attacking-v1".into(),
                players: 11,
                by_cycle: Some(203)
            })
        );
        assert_eq!(
            parse_adopted_line(&adopted_line("B", "x", 0, None)).map(|l| l.by_cycle),
            Some(None)
        );
        assert_eq!(parse_adopted_line("RESULT left=A right=B"), None);
        assert_eq!(
            parse_adopted_line("ADOPTED team=A agreement=x players=3/10 by_cycle=1"),
            None
        );
    }
}
