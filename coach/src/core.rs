//! The coach's decisions (sans-io): what to publish at each sync point, pushes and
//! switches from the control channel, and whether this coach is in charge.
//!
//! The runtime feeds [`CoachCore`] the game's events, the players' telemetry and the
//! control requests; the core answers with [`Action`]s for the runtime to carry out and
//! with the outcome of each request. It reads no clock and does no I/O, so every
//! decision is tested here with hand-made events.
//!
//! # At a sync point
//! 1. A pushed agreement that is due (at the next sync point, or at half time) becomes
//!    the current one.
//! 2. The current agreement is published (and served from the queryable), so a player
//!    that missed it gets it now; players adopt a new one only at a kick-off
//!    (`agents::team::internal::LockerRoom`), so the whole team changes at once.
//! 3. The formation: an operator's switch if one waits, else the agreement's time/score
//!    rule when its result changed since the coach last evaluated it. Players evaluate the
//!    same rule at every stoppage, so a lost switch changes nothing; a manual switch stands
//!    until the rule's result changes, as on the players' side.
//!
//! # A restarted coach
//! A coach that joins a game in progress (cycle > 0, nothing restored) does not know
//! which agreement the team holds: it may hold one pushed to the coach that died. It
//! waits for telemetry ([`Authority::Awaiting`]): if most players report the coach's
//! agreement (by hash) it is in charge; if they report another one, the coach defers
//! ([`Authority::Deferring`]) and publishes nothing that would move the team back, until
//! an operator pushes an agreement to it.

use std::sync::Arc;

use bus::messages::SyncAnnouncement;
use config::{Agreement, FormationSwitch, PlayerTelemetry};
use serde::{Deserialize, Serialize};

use crate::control::{ControlOutcome, PushTiming};
use crate::game::{GameEvent, GameSnapshot, GameState};
use crate::sync::{SyncPoint, SyncTracker, Transition};
use crate::tally::AdoptionTally;

/// What the runtime must do.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Announce a sync point's start, change or end on `lockerroom/<team>/sync`.
    Announce(SyncAnnouncement),
    /// Publish this agreement and serve it from the queryable.
    ServeAgreement(Arc<Agreement>),
    /// Publish (or say, in rule-compliant mode) a formation switch.
    Switch(FormationSwitch),
}

/// Whether this coach steers the team.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Authority {
    /// It publishes its agreement and switches.
    InCharge,
    /// A restarted coach waiting to learn from telemetry what the team holds.
    Awaiting,
    /// The team holds another agreement than this coach's; nothing is published until an
    /// operator pushes one.
    Deferring {
        /// The team's agreement version, as reported.
        version: String,
        /// Its hash.
        hash: String,
    },
}

#[derive(Debug, Clone)]
struct Pending {
    agreement: Arc<Agreement>,
    origin: String,
    timing: PushTiming,
    halves_at_push: u32,
}

/// The coach's state between events.
#[derive(Debug, Clone)]
pub struct CoachCore {
    current: Arc<Agreement>,
    origin: String,
    pending: Option<Pending>,
    operator_switch: Option<String>,
    last_rule: Option<String>,
    sync: SyncTracker,
    authority: Authority,
    tally: AdoptionTally,
    last_sync: Option<SyncPoint>,
    publications: u32,
}

/// Everything a restarted coach needs to carry on (written to `--state FILE`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoachSnapshot {
    /// The team.
    pub team: String,
    /// The game, as far as known.
    pub game: Option<GameSnapshot>,
    /// The current agreement, canonical TOML, and where it came from.
    pub current: (String, String),
    /// A pushed agreement not yet published: TOML, origin, timing, half times at push.
    pub pending: Option<(String, String, PushTiming, u32)>,
    /// An operator's switch not yet applied.
    pub operator_switch: Option<String>,
    /// The rule's result the coach last acted on.
    pub last_rule: Option<String>,
}

impl CoachCore {
    /// A coach for `team` on `agreement` (from `origin`). `resumed`: it joins a game
    /// already running with nothing restored, so it waits for telemetry before acting.
    pub fn new(team: &str, agreement: Agreement, origin: &str, resumed: bool) -> Self {
        let mut tally = AdoptionTally::new(team);
        tally.expect(agreement.version());
        CoachCore {
            sync: SyncTracker::new(agreement.protocol().stoppages_are_sync_points),
            current: Arc::new(agreement),
            origin: origin.to_owned(),
            pending: None,
            operator_switch: None,
            last_rule: None,
            authority: if resumed {
                Authority::Awaiting
            } else {
                Authority::InCharge
            },
            tally,
            last_sync: None,
            publications: 0,
        }
    }

    /// The agreement in force (what the coach publishes).
    pub fn current(&self) -> &Agreement {
        &self.current
    }

    /// The pushed agreement waiting for its sync point, if any.
    pub fn pending(&self) -> Option<&Agreement> {
        self.pending.as_ref().map(|p| p.agreement.as_ref())
    }

    /// Whether this coach is in charge.
    pub fn authority(&self) -> &Authority {
        &self.authority
    }

    /// The telemetry tally.
    pub fn tally(&self) -> &AdoptionTally {
        &self.tally
    }

    /// The last sync point seen.
    pub fn last_sync(&self) -> Option<SyncPoint> {
        self.last_sync
    }

    /// How many times the coach published an agreement.
    pub fn publications(&self) -> u32 {
        self.publications
    }

    /// Reacts to a game event.
    pub fn handle_game(&mut self, game: &GameState, ev: &GameEvent) -> Vec<Action> {
        let mut out = Vec::new();
        let GameEvent::PlayMode { to, cycle, .. } = ev else {
            return out;
        };
        match self.sync.handle_play_mode(*to, *cycle) {
            Some(t @ (Transition::Begins(p) | Transition::Changes(p))) => {
                out.push(Action::Announce(SyncAnnouncement {
                    begins: true,
                    play_mode: p.kind,
                    cycle: p.cycle,
                }));
                self.last_sync = Some(p);
                self.at_sync_point(game, p, matches!(t, Transition::Begins(_)), &mut out);
            }
            Some(Transition::Ends { mode, cycle }) => {
                out.push(Action::Announce(SyncAnnouncement {
                    begins: false,
                    play_mode: bus::PlayMode::from_rcss(mode.as_str()),
                    cycle,
                }));
            }
            None => {}
        }
        out
    }

    /// `opens`: the sync point begins here (else it goes on in another mode).
    fn at_sync_point(
        &mut self,
        game: &GameState,
        p: SyncPoint,
        opens: bool,
        out: &mut Vec<Action>,
    ) {
        if p.kind == bus::PlayMode::TimeOver {
            return;
        }
        let mut promoted = false;
        if let Some(pend) = &self.pending {
            let due = pend.timing == PushTiming::NextSyncPoint
                || game.halves_over() > pend.halves_at_push;
            if due && let Some(pend) = self.pending.take() {
                tracing::info!(
                    version = pend.agreement.version(),
                    hash = %pend.agreement.hash().short(),
                    origin = pend.origin,
                    cycle = p.cycle,
                    mode = p.mode.as_str(),
                    "publishing the pushed agreement at this sync point; the team adopts it at the next kick-off"
                );
                self.sync.set_stoppages_are_sync_points(
                    pend.agreement.protocol().stoppages_are_sync_points,
                );
                self.tally.expect(pend.agreement.version());
                self.current = pend.agreement;
                self.origin = pend.origin;
                self.authority = Authority::InCharge;
                self.last_rule = None;
                promoted = true;
            }
        }
        self.resolve_authority();
        if self.authority != Authority::InCharge {
            tracing::info!(authority = ?self.authority, cycle = p.cycle, "not in charge: publishing nothing at this sync point");
            return;
        }
        // Once per sync point (its modes follow each other within a few cycles, and a
        // sync point is full communication), and again when a push was promoted here.
        if opens || promoted {
            out.push(Action::ServeAgreement(self.current.clone()));
            self.publications += 1;
        }
        let version = self.current.version().to_owned();
        let wanted = match (game.cycles_remaining(), game.goal_difference()) {
            (Some(left), Some(gd)) => Some(self.current.evaluate_switch_rule(left, gd).to_owned()),
            _ => None,
        };
        // Players give a rule whose result changes precedence over a coach's switch at the
        // same stoppage (`agents::team::behaviours::update_formation`), so the coach does
        // too: the operator's switch then waits for the sync point's next mode (the
        // kick-off after a goal) or the next sync point, and goes out after the rule's.
        let rule_changed = wanted
            .as_deref()
            .is_some_and(|w| self.last_rule.as_deref() != Some(w));
        if let Some(f) = self.operator_switch.take() {
            if self.current.formation(&f).is_none() {
                tracing::warn!(
                    formation = f,
                    version,
                    "the operator's switch names a formation the agreement now in force lacks; dropped"
                );
            } else if rule_changed {
                tracing::info!(
                    formation = f,
                    cycle = p.cycle,
                    "the switch rule's result changed here; the operator's switch follows at the next mode or sync point"
                );
                self.operator_switch = Some(f);
            } else {
                tracing::info!(
                    formation = f,
                    cycle = p.cycle,
                    "applying the operator's formation switch"
                );
                out.push(Action::Switch(FormationSwitch {
                    formation: f,
                    effective_cycle: p.cycle,
                    agreement_version: version,
                }));
                // The switch stands until the rule's result changes.
                if wanted.is_some() {
                    self.last_rule = wanted;
                }
                return;
            }
        }
        match wanted {
            Some(w) if self.last_rule.as_deref() != Some(w.as_str()) => {
                tracing::info!(
                    formation = w,
                    cycles_remaining = game.cycles_remaining(),
                    goal_difference = game.goal_difference(),
                    cycle = p.cycle,
                    "the switch rule names a new formation"
                );
                out.push(Action::Switch(FormationSwitch {
                    formation: w.clone(),
                    effective_cycle: p.cycle,
                    agreement_version: version,
                }));
                self.last_rule = Some(w);
            }
            Some(_) => {}
            None => {
                tracing::debug!("score or time unknown: the switch rule is left to the players")
            }
        }
    }

    fn resolve_authority(&mut self) {
        if self.authority == Authority::InCharge {
            return;
        }
        let Some((hash, _)) = self.tally.majority_hash() else {
            return;
        };
        if hash == self.current.hash().to_string() {
            if self.authority != Authority::InCharge {
                tracing::info!(
                    version = self.current.version(),
                    "the team holds this coach's agreement: in charge"
                );
            }
            self.authority = Authority::InCharge;
        } else {
            let version = self
                .tally
                .latest()
                .find(|t| t.agreement_hash == hash)
                .map(|t| t.agreement_version.clone())
                .unwrap_or_default();
            let next = Authority::Deferring { version, hash };
            if self.authority != next {
                tracing::warn!(
                    team_version = ?next,
                    mine = self.current.version(),
                    "the team holds another agreement than this coach; deferring until one is pushed"
                );
            }
            self.authority = next;
        }
    }

    /// Takes in a player's report.
    pub fn handle_telemetry(&mut self, t: &PlayerTelemetry) {
        self.tally.handle(t);
        if self.authority == Authority::Awaiting
            && self.tally.latest().count() * 2 > crate::tally::TEAM_SIZE
        {
            self.resolve_authority();
        }
    }

    /// A pushed agreement: validated here again (the client did too). Invalid ones are
    /// refused with every diagnostic and change nothing.
    pub fn handle_push(
        &mut self,
        game: &GameState,
        text: &str,
        origin: &str,
        timing: PushTiming,
    ) -> ControlOutcome {
        let a = match Agreement::from_str(text, origin) {
            Ok(a) => a,
            Err(errors) => {
                for d in errors.iter() {
                    let line = d.at.map(|at| at.line);
                    tracing::warn!(
                        file = d.origin,
                        line,
                        field = %d.field,
                        "refused an invalid agreement push, keeping {}: {d}",
                        self.current.version()
                    );
                }
                return ControlOutcome::Refused(errors.to_string());
            }
        };
        if a.hash() == self.current.hash() && self.authority == Authority::InCharge {
            self.pending = None;
            return ControlOutcome::Accepted(format!(
                "{} (sha256:{}) is already the agreement in force",
                a.version(),
                a.hash().short()
            ));
        }
        let timing = match timing {
            PushTiming::HalfTime if game.halves_over() >= 1 => PushTiming::NextSyncPoint,
            t => t,
        };
        let when = match timing {
            PushTiming::NextSyncPoint => "at the next sync point",
            PushTiming::HalfTime => "at half time",
        };
        let msg = format!(
            "{} (sha256:{}) from {origin} will be published {when}; the team adopts it at the kick-off that follows",
            a.version(),
            a.hash().short()
        );
        tracing::info!(
            version = a.version(),
            origin,
            ?timing,
            "accepted an agreement push"
        );
        if let Some(old) = &self.pending {
            tracing::info!(
                replaced = old.agreement.version(),
                "the push replaces one still waiting"
            );
        }
        self.pending = Some(Pending {
            agreement: Arc::new(a),
            origin: origin.to_owned(),
            timing,
            halves_at_push: game.halves_over(),
        });
        ControlOutcome::Accepted(msg)
    }

    /// An operator's formation switch, applied at the next sync point.
    pub fn handle_switch(&mut self, formation: &str) -> ControlOutcome {
        let target = self
            .pending
            .as_ref()
            .map_or(&self.current, |p| &p.agreement);
        if target.formation(formation).is_none() {
            let known: Vec<&str> = target
                .formations()
                .iter()
                .map(|f| f.name.as_str())
                .collect();
            return ControlOutcome::Refused(format!(
                "agreement {} has no formation {formation:?} (it has {})",
                target.version(),
                known.join(", ")
            ));
        }
        if self.authority != Authority::InCharge && self.pending.is_none() {
            return ControlOutcome::Refused(format!(
                "this coach is not in charge ({:?}): push the team's agreement first",
                self.authority
            ));
        }
        self.operator_switch = Some(formation.to_owned());
        tracing::info!(formation, "accepted an operator's formation switch");
        ControlOutcome::Accepted(format!(
            "{formation} will be published at the next sync point"
        ))
    }

    /// A human-readable status.
    pub fn status(&self, game: &GameState) -> String {
        let mut s = String::new();
        let authority = match &self.authority {
            Authority::InCharge => "in charge".to_owned(),
            Authority::Awaiting => "awaiting telemetry".to_owned(),
            Authority::Deferring { version, .. } => format!("deferring (the team holds {version})"),
        };
        s.push_str(&format!("team {} ({authority})\n", game.team()));
        s.push_str(&format!(
            "game cycle {} mode {} score {} halves over {}\n",
            game.cycle().map_or("?".into(), |c| c.to_string()),
            game.play_mode().map_or("?", |m| m.as_str()),
            game.score().map_or("?".into(), |(o, t)| format!("{o}-{t}")),
            game.halves_over()
        ));
        s.push_str(&format!(
            "agreement {} sha256:{} from {}\n",
            self.current.version(),
            self.current.hash().short(),
            self.origin
        ));
        if let Some(p) = &self.pending {
            s.push_str(&format!(
                "pending {} from {} ({:?})\n",
                p.agreement.version(),
                p.origin,
                p.timing
            ));
        }
        if let Some(f) = &self.operator_switch {
            s.push_str(&format!("pending switch {f}\n"));
        }
        if let Some(p) = self.last_sync {
            s.push_str(&format!(
                "last sync point {} at cycle {}\n",
                p.mode.as_str(),
                p.cycle
            ));
        }
        s.push_str(&format!("publications {}\n", self.publications));
        for line in self.tally.lines() {
            s.push_str(&line);
            s.push('\n');
        }
        s
    }

    /// What a restarted coach needs.
    pub fn snapshot(&self, game: &GameState) -> CoachSnapshot {
        CoachSnapshot {
            team: game.team().to_owned(),
            game: game.snapshot(),
            current: (self.current.canonical_toml(), self.origin.clone()),
            pending: self.pending.as_ref().map(|p| {
                (
                    p.agreement.canonical_toml(),
                    p.origin.clone(),
                    p.timing,
                    p.halves_at_push,
                )
            }),
            operator_switch: self.operator_switch.clone(),
            last_rule: self.last_rule.clone(),
        }
    }

    /// A coach from a snapshot, in charge (the snapshot was written by the coach that
    /// was). Agreements in it are validated again; an invalid one is an error.
    pub fn from_snapshot(s: &CoachSnapshot) -> Result<Self, config::AgreementErrors> {
        let a = Agreement::from_str(&s.current.0, &s.current.1)?;
        let mut core = CoachCore::new(&s.team, a, &s.current.1, false);
        if let Some((text, origin, timing, halves)) = &s.pending {
            let p = Agreement::from_str(text, origin)?;
            core.tally.expect(p.version());
            core.pending = Some(Pending {
                agreement: Arc::new(p),
                origin: origin.clone(),
                timing: *timing,
                halves_at_push: *halves,
            });
        }
        core.operator_switch = s.operator_switch.clone();
        core.last_rule = s.last_rule.clone();
        Ok(core)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bridge::ServerMessage;

    fn decode(line: &str) -> ServerMessage {
        ServerMessage::decode(line.as_bytes()).unwrap().message
    }

    /// A game state and a core for a 200-cycle game (half_time = 10 s).
    fn setup(resumed: bool) -> (GameState, CoachCore) {
        let mut game = GameState::new("Alpha");
        let sp = bridge::ServerParams {
            half_time: 10,
            ..Default::default()
        };
        game.handle(&ServerMessage::ServerParam(Box::new(sp)));
        game.handle(&decode("(init l ok)"));
        let core = CoachCore::new("Alpha", Agreement::default_shipped(), "default", resumed);
        (game, core)
    }

    /// Feeds a server message to both and returns the actions.
    fn feed(game: &mut GameState, core: &mut CoachCore, line: &str) -> Vec<Action> {
        let mut out = Vec::new();
        for ev in game.handle(&decode(line)) {
            out.extend(core.handle_game(game, &ev));
        }
        out
    }

    fn attacking_text() -> &'static str {
        config::shipped::shipped_text("attacking").unwrap()
    }

    fn served(actions: &[Action]) -> Vec<String> {
        actions
            .iter()
            .filter_map(|a| match a {
                Action::ServeAgreement(a) => Some(a.version().to_owned()),
                _ => None,
            })
            .collect()
    }

    fn switches(actions: &[Action]) -> Vec<(String, u32, String)> {
        actions
            .iter()
            .filter_map(|a| match a {
                Action::Switch(s) => Some((
                    s.formation.clone(),
                    s.effective_cycle,
                    s.agreement_version.clone(),
                )),
                _ => None,
            })
            .collect()
    }

    fn telemetry(unum: u8, cycle: u32, a: &Agreement) -> PlayerTelemetry {
        PlayerTelemetry {
            unum,
            cycle,
            agreement_version: a.version().to_owned(),
            agreement_hash: a.hash().to_string(),
            agreement_adopted_cycle: 0,
            formation: a.initial_formation().name.clone(),
            formation_adopted_cycle: 0,
            position: unum,
        }
    }

    #[test]
    fn the_agreement_goes_out_at_every_sync_point_and_a_push_waits_for_half_time() {
        let (mut g, mut c) = setup(false);
        let a = feed(&mut g, &mut c, "(see_global 0 ((b) 0 0 0 0))");
        assert!(matches!(
            a[0],
            Action::Announce(SyncAnnouncement {
                begins: true,
                cycle: 0,
                ..
            })
        ));
        assert_eq!(served(&a), vec!["default-v1"]);
        // At cycle 0 the score is 0-0, 200 left: the rule says the initial formation.
        assert_eq!(
            switches(&a),
            vec![("4-4-2".to_owned(), 0, "default-v1".to_owned())]
        );
        feed(&mut g, &mut c, "(hear 0 referee kick_off_l)");
        let a = feed(&mut g, &mut c, "(hear 3 referee play_on)");
        assert_eq!(
            a,
            vec![Action::Announce(SyncAnnouncement {
                begins: false,
                play_mode: bus::PlayMode::PlayOn,
                cycle: 3
            })]
        );
        // Pushed during the first half, for half time.
        let out = c.handle_push(&g, attacking_text(), "attacking.toml", PushTiming::HalfTime);
        assert!(
            matches!(&out, ControlOutcome::Accepted(m) if m.contains("attacking-v1") && m.contains("half time")),
            "{out:?}"
        );
        // A goal is a sync point, but not half time: still the old agreement.
        let a = feed(&mut g, &mut c, "(hear 63 referee goal_l_1)");
        assert_eq!(served(&a), vec!["default-v1"]);
        feed(&mut g, &mut c, "(hear 63 referee kick_off_r)");
        feed(&mut g, &mut c, "(hear 70 referee play_on)");
        // Half time: the push is published; the rule of the new agreement is evaluated.
        let a = feed(&mut g, &mut c, "(hear 100 referee half_time)");
        assert_eq!(served(&a), vec!["attacking-v1"]);
        assert_eq!(c.current().version(), "attacking-v1");
        // attacking: winning by 1 with 100 left (under 300) -> 5-3-2.
        assert_eq!(
            switches(&a),
            vec![("5-3-2".to_owned(), 100, "attacking-v1".to_owned())]
        );
        // Once per sync point: not again in its next mode, nor the switch.
        let a = feed(&mut g, &mut c, "(hear 100 referee before_kick_off)");
        assert!(served(&a).is_empty());
        assert!(switches(&a).is_empty());
        assert!(c.pending().is_none());
    }

    #[test]
    fn a_push_for_the_next_sync_point_goes_out_at_a_goal() {
        let (mut g, mut c) = setup(false);
        feed(&mut g, &mut c, "(see_global 0 ((b) 0 0 0 0))");
        feed(&mut g, &mut c, "(hear 3 referee play_on)");
        c.handle_push(
            &g,
            attacking_text(),
            "attacking.toml",
            PushTiming::NextSyncPoint,
        );
        let a = feed(&mut g, &mut c, "(hear 40 referee goal_r_1)");
        assert_eq!(served(&a), vec!["attacking-v1"]);
    }

    #[test]
    fn an_invalid_push_is_refused_with_file_line_and_field_and_changes_nothing() {
        let (mut g, mut c) = setup(false);
        feed(&mut g, &mut c, "(see_global 0 ((b) 0 0 0 0))");
        let broken = attacking_text().replacen(
            "initial_formation = \"3-4-3\"",
            "initial_formation = \"9-9-9\"",
            1,
        );
        let out = c.handle_push(&g, &broken, "broken.toml", PushTiming::NextSyncPoint);
        let ControlOutcome::Refused(why) = out else {
            panic!("accepted: {out:?}");
        };
        assert!(why.contains("broken.toml:14:"), "{why}");
        assert!(why.contains("initial_formation"), "{why}");
        assert!(c.pending().is_none());
        let out = c.handle_push(&g, "version = ", "garbage.toml", PushTiming::NextSyncPoint);
        assert!(matches!(out, ControlOutcome::Refused(w) if w.contains("garbage.toml:1:")));
        feed(&mut g, &mut c, "(hear 3 referee play_on)");
        let a = feed(&mut g, &mut c, "(hear 40 referee goal_r_1)");
        assert_eq!(served(&a), vec!["default-v1"]);
    }

    #[test]
    fn the_rule_fires_when_its_result_changes_and_operator_switches_stand() {
        let (mut g, mut c) = setup(false);
        feed(&mut g, &mut c, "(see_global 0 ((b) 0 0 0 0))");
        feed(&mut g, &mut c, "(hear 3 referee play_on)");
        // An operator's switch: refused for an unknown formation, else at the next sync point.
        assert!(
            matches!(c.handle_switch("1-1-8"), ControlOutcome::Refused(w) if w.contains("4-4-2"))
        );
        assert!(matches!(
            c.handle_switch("4-3-3"),
            ControlOutcome::Accepted(_)
        ));
        // Half time, 0-0: the rule still says 4-4-2, so the operator's switch goes out.
        let a = feed(&mut g, &mut c, "(hear 100 referee half_time)");
        assert_eq!(
            switches(&a),
            vec![("4-3-3".to_owned(), 100, "default-v1".to_owned())]
        );
        feed(&mut g, &mut c, "(hear 100 referee before_kick_off)");
        feed(&mut g, &mut c, "(hear 100 referee kick_off_r)");
        feed(&mut g, &mut c, "(hear 105 referee play_on)");
        // 1-0 at 150 (50 left): default says 8-2-0 (winning, under 300): the rule's
        // result changed, so it overrides the operator's switch.
        let a = feed(&mut g, &mut c, "(hear 150 referee goal_l_1)");
        assert_eq!(
            switches(&a),
            vec![("8-2-0".to_owned(), 150, "default-v1".to_owned())]
        );
        feed(&mut g, &mut c, "(hear 150 referee kick_off_r)");
        feed(&mut g, &mut c, "(hear 155 referee play_on)");
        // 1-1: back to 4-4-2.
        let a = feed(&mut g, &mut c, "(hear 160 referee goal_r_1)");
        assert_eq!(
            switches(&a),
            vec![("4-4-2".to_owned(), 160, "default-v1".to_owned())]
        );
        // The same result at the next sync point: no switch.
        let a = feed(&mut g, &mut c, "(hear 160 referee kick_off_l)");
        assert!(switches(&a).is_empty());
    }

    #[test]
    fn a_rule_change_at_the_same_sync_point_defers_the_operators_switch() {
        let (mut g, mut c) = setup(false);
        feed(&mut g, &mut c, "(see_global 0 ((b) 0 0 0 0))");
        feed(&mut g, &mut c, "(hear 3 referee play_on)");
        assert!(matches!(
            c.handle_switch("4-3-3"),
            ControlOutcome::Accepted(_)
        ));
        // 1-0 at 150: the rule's result changes (8-2-0) and wins, as on the players' side.
        let a = feed(&mut g, &mut c, "(hear 150 referee goal_l_1)");
        assert_eq!(
            switches(&a),
            vec![("8-2-0".to_owned(), 150, "default-v1".to_owned())]
        );
        assert!(c.status(&g).contains("pending switch 4-3-3"));
        // The sync point's next mode, with the rule's result unchanged: the operator's
        // turn; players apply it after the rule's, and it stands.
        let a = feed(&mut g, &mut c, "(hear 150 referee kick_off_r)");
        assert_eq!(
            switches(&a),
            vec![("4-3-3".to_owned(), 150, "default-v1".to_owned())]
        );
        feed(&mut g, &mut c, "(hear 155 referee play_on)");
        let a = feed(&mut g, &mut c, "(hear 170 referee goal_l_2)");
        assert!(switches(&a).is_empty());
    }

    #[test]
    fn a_restarted_coach_defers_to_the_team_until_told() {
        let (mut g, mut c) = setup(true);
        let attacking = Agreement::from_str(attacking_text(), "attacking.toml").unwrap();
        feed(&mut g, &mut c, "(see_global 120 ((b) 0 0 0 0))");
        assert_eq!(c.authority(), &Authority::Awaiting);
        for u in 1..=11 {
            c.handle_telemetry(&telemetry(u, 120, &attacking));
        }
        assert!(
            matches!(c.authority(), Authority::Deferring { version, .. } if version == "attacking-v1")
        );
        feed(&mut g, &mut c, "(hear 125 referee play_on)");
        let a = feed(&mut g, &mut c, "(hear 130 referee goal_l_1)");
        assert!(served(&a).is_empty(), "a deferring coach published {a:?}");
        assert!(matches!(
            c.handle_switch("4-3-3"),
            ControlOutcome::Refused(_)
        ));
        // The team's agreement pushed to it: in charge from the next sync point.
        c.handle_push(
            &g,
            attacking_text(),
            "attacking.toml",
            PushTiming::NextSyncPoint,
        );
        feed(&mut g, &mut c, "(hear 135 referee play_on)");
        let a = feed(&mut g, &mut c, "(hear 150 referee goal_r_1)");
        assert_eq!(served(&a), vec!["attacking-v1"]);
        assert_eq!(c.authority(), &Authority::InCharge);
    }

    #[test]
    fn a_restarted_coach_on_the_teams_agreement_takes_charge() {
        let (mut g, mut c) = setup(true);
        let default = Agreement::default_shipped();
        feed(&mut g, &mut c, "(see_global 120 ((b) 0 0 0 0))");
        for u in 1..=6 {
            c.handle_telemetry(&telemetry(u, 120, &default));
        }
        assert_eq!(c.authority(), &Authority::InCharge);
        feed(&mut g, &mut c, "(hear 125 referee play_on)");
        let a = feed(&mut g, &mut c, "(hear 130 referee goal_l_1)");
        assert_eq!(served(&a), vec!["default-v1"]);
    }

    #[test]
    fn snapshots_restore_pushes_and_switches() {
        let (mut g, mut c) = setup(false);
        feed(&mut g, &mut c, "(see_global 50 ((b) 0 0 0 0))");
        c.handle_push(&g, attacking_text(), "attacking.toml", PushTiming::HalfTime);
        c.handle_switch("4-3-3");
        let s = c.snapshot(&g);
        let json = serde_json::to_string(&s).unwrap();
        let back: CoachSnapshot = serde_json::from_str(&json).unwrap();
        let r = CoachCore::from_snapshot(&back).unwrap();
        assert_eq!(r.current().hash(), c.current().hash());
        assert_eq!(r.pending().map(|a| a.version()), Some("attacking-v1"));
        assert_eq!(r.authority(), &Authority::InCharge);
        assert!(r.status(&g).contains("pending switch 4-3-3"));
        let mut bad = back.clone();
        bad.current.0 = "version = 1".into();
        assert!(CoachCore::from_snapshot(&bad).is_err());
    }
}
