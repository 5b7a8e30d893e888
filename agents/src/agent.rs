//! The team member agent: world state, internal state and the locker-room agreement,
//! with the per-cycle order of the paper's architecture.
//!
//! Per cycle: percepts update the world state; teammates' messages update the world
//! state and the internal behaviours' inbox; the internal behaviours update the
//! internal state from (world, internal, agreement); the external behaviour chooses the
//! commands from (world, internal) only.

use config::{Agreement, Point};

use crate::skills::learned::{H1, LearnedIntercept, RunHeading, f1};
use crate::skills::{NeckControl, Outcome, Skill};
use crate::team::behaviours::{self, Inbox, Outgoing};
use crate::team::external::{self, Decision};
use crate::team::internal::{InternalState, LockerRoom};
use crate::team::situation::{Phase, SeenPlayer, Situation};
use crate::world::{BodyCommand, ModeKind, Vec2, Who, WorldState};

/// Which ball interception the player runs.
#[derive(Debug, Clone, Default)]
pub enum Interception {
    /// The analytic model ([`crate::skills::Intercept`]), the default.
    #[default]
    Analytic,
    /// L1's h1 ([`crate::skills::learned`]).
    Learned(H1),
}

/// The learned interception's commitment: the heading h1 chose and when.
#[derive(Debug, Clone)]
struct LearnedRun {
    skill: LearnedIntercept,
    heading: Option<(f64, u64)>,
}

/// A committed heading is chosen again after this many ticks (a shot's flight in the
/// training scenario is 5 to 15 cycles).
const LEARNED_RECOMMIT_TICKS: u64 = 15;

/// One agent.
pub struct Agent {
    pub world: WorldState,
    pub internal: InternalState,
    locker: LockerRoom,
    learned: Option<LearnedRun>,
    /// L3's pass selection state (TPOT-RL's learner, the random passer's draws).
    l3: crate::tpot::L3State,
    /// The pass I kicked last tick, for its next kicks: see [`continue_pass`].
    pass_in_progress: Option<PassInProgress>,
    /// The tick of my last dribble kick: see [`follow_dribble`].
    dribble_kick: Option<u64>,
}

/// A pass planned in more than one kick (`skills::KickTo`'s plan), as it was decided.
#[derive(Debug, Clone, Copy)]
struct PassInProgress {
    tick: u64,
    receiver: u8,
    target: Vec2,
    kick: crate::skills::KickTo,
    label: &'static str,
    kicks: u8,
}

impl Agent {
    pub fn new(
        world: WorldState,
        agreement: Agreement,
        unum: u8,
        goalie: bool,
        rigid: bool,
    ) -> Self {
        let locker = LockerRoom::new(agreement);
        let internal = InternalState::new(unum, goalie, &locker, rigid);
        Agent {
            world,
            internal,
            locker,
            learned: None,
            l3: crate::tpot::L3State::new(unum),
            pass_in_progress: None,
            dribble_kick: None,
        }
    }

    /// Use this TPOT-RL learner from now on (the installed one is taken up by `new`).
    pub fn set_tpot_learner(&mut self, l: Option<crate::tpot::SharedLearner>) {
        self.l3 = crate::tpot::L3State::with_learner(self.internal.unum, l);
    }

    /// Use this interception from now on.
    pub fn set_interception(&mut self, i: Interception) {
        self.learned = match i {
            Interception::Analytic => None,
            Interception::Learned(h1) => Some(LearnedRun {
                skill: LearnedIntercept::new(h1),
                heading: None,
            }),
        };
    }

    /// The locker room, for the runtime to hand agreements to (from the coach or a file).
    pub fn locker_mut(&mut self) -> &mut LockerRoom {
        &mut self.locker
    }

    pub fn locker(&self) -> &LockerRoom {
        &self.locker
    }

    /// Run the internal behaviours, then the external behaviour.
    pub fn decide(&mut self, inbox: Inbox) -> (Decision, Vec<Outgoing>) {
        if let Some(u) = self.world.me().unum {
            self.internal.unum = u;
        }
        let sit = situation(&self.world, &self.internal);
        let outgoing = behaviours::run(&sit, &mut self.internal, &mut self.locker, inbox);
        let mut decision = external::decide(&self.world, &self.internal);
        if let Some(run) = self.learned.as_mut() {
            learned_intercept(&self.world, run, &mut decision);
        }
        if self.locker.current().doc().pass_evaluation == config::PassEvaluation::Learned {
            learned_pass(&self.world, &mut decision);
        }
        // L3: the pass selection replaces the on-ball choice (`crate::tpot`).
        match self.locker.current().doc().pass_selection {
            config::PassSelection::HandCoded => {}
            config::PassSelection::TpotRl => crate::tpot::tpot_cycle(
                &self.world,
                &self.internal,
                shipped_h2(),
                &mut self.l3,
                &mut decision,
            ),
            config::PassSelection::Random => {
                crate::tpot::random_cycle(&self.world, &mut self.l3, &mut decision)
            }
        }
        let now = self.world.tick();
        let kicking = continue_pass(
            &self.world,
            now,
            self.pass_in_progress.take(),
            &mut decision,
        );
        self.pass_in_progress = kicking.or_else(|| {
            let kick = decision.pass_kick?;
            let (receiver, target) = decision.passed_to?;
            Some(PassInProgress {
                tick: now,
                receiver,
                target,
                kick,
                label: decision.label,
                kicks: 1,
            })
        });
        follow_dribble(&self.world, now, self.dribble_kick, &mut decision);
        if decision.label == "dribble"
            && matches!(decision.commands.body(), Some(BodyCommand::Kick { .. }))
        {
            self.dribble_kick = Some(now);
        }
        (decision, outgoing)
    }
}

/// Ticks after a dribble kick that the dribbler goes on after its ball.
const DRIBBLE_FOLLOW_TICKS: u64 = 20;

/// After a dribble kick, the dribbler runs after its own ball until it is kickable
/// again, whoever the interception table says is fastest: the kick put the ball where
/// I get to. Left to the table, a ball pushed 8 m ahead was often nearer a teammate,
/// who held off for the dribbler's announced chase while the dribbler held off for
/// it, and the other team walked in (replays against helios-base). An opponent at the
/// ball, a tackle or a chase already chosen keep the external behaviour's choice.
fn follow_dribble(w: &WorldState, now: u64, last_kick: Option<u64>, d: &mut Decision) {
    let Some(t) = last_kick else { return };
    let Some(ball) = w.ball() else { return };
    if now <= t
        || now - t > DRIBBLE_FOLLOW_TICKS
        || !w.game().is_play_on()
        || w.me().kickable
        || !ball.last_touch_me
        || d.chasing
        || d.label == "tackle"
        || crate::skills::tackle::opponent_controls(w, 0.0)
    {
        return;
    }
    let o = crate::skills::Intercept::new().execute(w);
    if let Outcome::Act { body, .. } = o
        && d.commands.replace_body(body).is_ok()
    {
        d.label = "dribble-follow";
        d.chasing = true;
    }
}

/// The next kick of last tick's pass, when the ball is still at my feet in play: a
/// pass planned in two or three kicks leaves it there after the first. Deciding afresh
/// from the half-kicked ball (it moved, so another choice may score higher) sent it
/// nowhere: in games against helios-base the second decision was often a dribble kick
/// across a ball already rolling at 1 m/s toward the receiver, and the other team
/// picked it up. At most three kicks in all, as `KickTo` plans.
fn continue_pass(
    w: &WorldState,
    now: u64,
    last: Option<PassInProgress>,
    d: &mut Decision,
) -> Option<PassInProgress> {
    let p = last?;
    if p.tick + 1 != now || p.kicks >= 3 || !w.game().is_play_on() || !w.me().kickable {
        return None;
    }
    let Outcome::Act { body, .. } = p.kick.execute(w) else {
        return None;
    };
    d.commands.replace_body(body).ok()?;
    d.label = p.label;
    d.chasing = false;
    d.passed_to = Some((p.receiver, p.target));
    d.pass_kick = Some(p.kick);
    Some(PassInProgress {
        tick: now,
        kicks: p.kicks + 1,
        ..p
    })
}

/// With the learned interception, an interception the external behaviour chose runs
/// h1's heading instead of the analytic plan: h1 picks it when the chase starts (the
/// ball coming at me from more than 2.5 m, as in L1's training: h1 knows nothing of
/// other balls, which keep the analytic plan), and the player turns to it once and
/// runs.
fn learned_intercept(w: &WorldState, run: &mut LearnedRun, d: &mut external::Decision) {
    if d.label != "intercept" {
        run.heading = None;
        return;
    }
    let now = w.tick();
    let stale = run
        .heading
        .is_none_or(|(_, at)| now.saturating_sub(at) > LEARNED_RECOMMIT_TICKS);
    if stale {
        run.heading = f1(w)
            .filter(|f| f.ball_dist > 2.5 && f.ball_dist_prev - f.ball_dist > 0.3)
            .map(|f| {
                let turn = run.skill.turn_ang(&f);
                (crate::skills::learned::heading_for(w, turn), now)
            });
    }
    let Some((heading, _)) = run.heading else {
        return;
    };
    let Outcome::Act { body, .. } = RunHeading::new(heading).execute(w) else {
        return;
    };
    let mut cmds = crate::world::Commands::new();
    let _ = cmds.set_body(body);
    if let Err(e) = NeckControl::new().decide(w, &cmds).apply(&mut cmds) {
        tracing::debug!(error = %e, "neck/view command refused");
    }
    d.commands = cmds;
    d.label = "intercept-learned";
}

/// The shipped h2, loaded and checked once (it is compiled in; a failure is logged and
/// the analytic choice stays).
fn shipped_h2() -> Option<&'static learn::l2::H2> {
    static H2: std::sync::OnceLock<Option<learn::l2::H2>> = std::sync::OnceLock::new();
    H2.get_or_init(|| match learn::l2::H2::shipped() {
        Ok(h) => Some(h),
        Err(e) => {
            tracing::error!(error = %e, "the shipped pass evaluation does not load");
            None
        }
    })
    .as_ref()
}

/// With the learned pass evaluation (`pass_evaluation = "learned"` in the agreement), a
/// pass the external behaviour chose goes to h2's best receiver among the same
/// candidates instead of `best_pass`'s: when to pass stays analytic, whom to pass to is
/// L2's.
fn learned_pass(w: &WorldState, d: &mut external::Decision) {
    if d.label != "pass" {
        return;
    }
    let Some(h2) = shipped_h2() else { return };
    let Some((unum, o2)) = crate::skills::pass_eval::learned_choice(w, h2, None) else {
        return;
    };
    if d.passed_to.is_some_and(|(u, _)| u == unum) {
        d.label = "pass-learned";
        return;
    }
    let o = crate::skills::Pass::to_player(unum).execute(w);
    if let Some(body) = o.body()
        && d.commands.replace_body(body).is_ok()
    {
        let aim = crate::skills::pass::lead_point(w, unum, 1.2)
            .or_else(|| w.teammate(unum).map(|t| t.pos.value));
        tracing::debug!(unum, o2, "learned pass");
        d.passed_to = aim.map(|a| (unum, a));
        d.label = "pass-learned";
    }
}

fn point(v: Vec2) -> Point {
    Point::new(v.x, v.y)
}

/// Distill the situation (our frame) from the world state.
pub fn situation(w: &WorldState, st: &InternalState) -> Situation {
    let g = w.game();
    let mode = g.mode();
    let us = |who: Option<Who>| who == Some(Who::Us);
    let kind = |k: ModeKind| -> Option<config::SetPlayKind> {
        Some(match k {
            ModeKind::KickOff => config::SetPlayKind::KickOff,
            ModeKind::GoalKick => config::SetPlayKind::GoalKick,
            ModeKind::CornerKick => config::SetPlayKind::CornerKick,
            ModeKind::KickIn => config::SetPlayKind::KickIn,
            ModeKind::FreeKick
            | ModeKind::IndirectFreeKick
            | ModeKind::Offside
            | ModeKind::Foul => config::SetPlayKind::FreeKick,
            _ => return None,
        })
    };
    let phase = match mode.kind {
        ModeKind::PlayOn => Phase::PlayOn,
        ModeKind::BeforeKickOff => Phase::BeforeKickOff,
        ModeKind::AfterGoal => Phase::AfterGoal {
            we_scored: us(mode.who),
        },
        ModeKind::HalfOver => Phase::HalfTime,
        ModeKind::TimeOver => Phase::TimeOver,
        ModeKind::GoalieCatch => {
            if us(mode.who) {
                Phase::OurGoalieHasBall
            } else {
                Phase::TheirGoalieHasBall
            }
        }
        k => match (kind(k), mode.who) {
            // An offside or foul *by* a side gives the free kick to the other side; the
            // world's `who` is the side the restart belongs to.
            (Some(sk), Some(Who::Us)) => Phase::OurSetPiece(sk),
            (Some(sk), Some(Who::Them)) => Phase::TheirSetPiece(sk),
            _ => Phase::Other,
        },
    };
    let half_cycles = w.params().server.half_time_cycles();
    let regulation = half_cycles.saturating_mul(2).max(1);
    let teammates = w
        .teammates()
        .map(|t| SeenPlayer {
            unum: t.unum,
            pos: point(w.to_ours(t.pos.value)),
            confidence: t.confidence(),
        })
        .collect();
    let opponents = w
        .opponents()
        .map(|t| SeenPlayer {
            unum: t.unum,
            pos: point(w.to_ours(t.pos.value)),
            confidence: t.confidence(),
        })
        .collect();
    let table = w.interceptions();
    let fastest_teammate = match (table.self_cycles, table.fastest_teammate) {
        (Some(me), Some((u, c))) if c < me => Some((u, c)),
        (Some(me), _) => w.me().unum.map(|u| (u, me)),
        (None, other) => other,
    };
    Situation {
        cycle: g.time,
        cycles_remaining: regulation.saturating_sub(g.time),
        goal_difference: g.our_score as i32 - g.their_score as i32,
        phase,
        ball: w.ball().map(|b| point(w.to_ours(b.pos.value))),
        my_unum: st.unum,
        me: point(w.to_ours(w.me().pos)),
        teammates,
        opponents,
        fastest_teammate,
        my_ball_cycles: table.self_cycles,
        goalie: st.goalie,
        offside_line: Some(w.offside_line_ours()),
        my_kicks: w.me().counters.kick,
        our_ball: table.our_team_first(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skills::{KickSpeed, KickTo};
    use crate::world::geom::v2;
    use crate::world::{BallState, BodyCommand, WorldConfig};
    use bridge::types::{PlayMode, Side};

    /// Me at the origin facing +x, the ball at my feet, rolling slowly forward.
    fn world() -> WorldState {
        let mut w = WorldState::new(WorldConfig {
            team_name: "Alpha".into(),
            goalie: false,
        });
        w.set_identity(Side::Left, 7);
        let m = w.me_mut();
        m.pos = v2(0.0, 0.0);
        m.body = 0.0;
        m.pos_age = Some(0);
        m.body_age = Some(0);
        w.game_mut().set_play_mode(PlayMode::PlayOn, 0);
        w.set_ball(Some(BallState::new(v2(0.5, 0.2), v2(0.4, 0.0))));
        w.update_before_decision();
        w
    }

    fn pass(tick: u64, kicks: u8) -> PassInProgress {
        PassInProgress {
            tick,
            receiver: 10,
            target: v2(20.0, 5.0),
            kick: KickTo::new(v2(20.0, 5.0), KickSpeed::Arrival(1.2)),
            label: "pass",
            kicks,
        }
    }

    /// The external behaviour's choice of this tick.
    fn chosen(label: &'static str, body: BodyCommand) -> Decision {
        let mut d = Decision {
            label,
            ..Decision::default()
        };
        d.commands.set_body(body).unwrap();
        d
    }

    /// A dribble chosen afresh.
    fn dribble() -> Decision {
        chosen(
            "dribble",
            BodyCommand::Kick {
                power: 20.0,
                dir: -60.0,
            },
        )
    }

    /// The tick after a pass's first kick, with the ball still at my feet, the pass's
    /// plan kicks again (to the same receiver, said again) instead of the fresh
    /// choice; a plan from an older tick, a fourth kick, or a ball out of reach leave
    /// the fresh choice alone.
    #[test]
    fn a_pass_in_two_kicks_gets_its_second_kick() {
        let w = world();
        let mut d = dribble();
        let next = continue_pass(&w, 5, Some(pass(4, 1)), &mut d).expect("the second kick");
        assert_eq!(d.label, "pass");
        assert_eq!(d.passed_to, Some((10, v2(20.0, 5.0))));
        assert_eq!(next.kicks, 2);
        assert_eq!(next.tick, 5);
        let Some(BodyCommand::Kick { dir, .. }) = d.commands.body() else {
            panic!("a kick: {:?}", d.commands.body());
        };
        assert!(
            dir.abs() < 45.0,
            "toward the target, not the dribble's -60: {dir}"
        );

        for (last, why) in [(pass(3, 1), "an older tick"), (pass(4, 3), "a fourth kick")] {
            let mut d = dribble();
            assert!(continue_pass(&w, 5, Some(last), &mut d).is_none(), "{why}");
            assert_eq!(d.label, "dribble", "{why}");
        }
        let mut far = world();
        far.set_ball(Some(BallState::new(v2(3.0, 0.0), v2(1.0, 0.0))));
        far.update_before_decision();
        let mut d = dribble();
        assert!(continue_pass(&far, 5, Some(pass(4, 1)), &mut d).is_none());
        assert_eq!(d.label, "dribble");
    }

    /// After a dribble kick, the dribbler runs after its own ball instead of taking up
    /// its position; not once someone else touched it, nor long after the kick.
    #[test]
    fn a_dribbler_follows_its_own_ball() {
        let ball = |mine: bool| {
            let mut w = world();
            let mut b = BallState::new(v2(5.0, 0.0), v2(0.8, 0.0));
            b.last_touch_me = mine;
            w.set_ball(Some(b));
            w.update_before_decision();
            w
        };
        let position = || {
            chosen(
                "position",
                BodyCommand::Dash {
                    power: 30.0,
                    dir: 180.0,
                },
            )
        };
        let mut d = position();
        follow_dribble(&ball(true), 12, Some(10), &mut d);
        assert_eq!(d.label, "dribble-follow");
        assert!(d.chasing);
        assert!(
            matches!(d.commands.body(), Some(BodyCommand::Dash { dir, .. }) if dir.abs() < 30.0),
            "after the ball: {:?}",
            d.commands.body()
        );
        for (w, now, why) in [
            (ball(false), 12, "touched by someone else"),
            (
                ball(true),
                10 + DRIBBLE_FOLLOW_TICKS + 1,
                "long after the kick",
            ),
        ] {
            let mut d = position();
            follow_dribble(&w, now, Some(10), &mut d);
            assert_eq!(d.label, "position", "{why}");
        }
    }
}
