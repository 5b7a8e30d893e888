//! Ball interception: the analytic baseline (a later learned interception, the paper's
//! L1, must match it).
//!
//! The model is [`crate::world::intercept`]: the ball stepped with `ball_decay`, and for
//! each future cycle the player's turns (with inertia) and full-power dashes; the first
//! cycle the ball can be within reach is the interception. This skill turns the plan
//! into this cycle's command: the turn towards the point, or the dash (forwards, or
//! backwards when the model chose it), with the power that lands on the point when it is
//! closer than a full dash.

use crate::world::geom::{Vec2, norm_deg, polar};
use crate::world::intercept::{InterceptConfig, intercept};
use crate::world::motion;
use crate::world::{BodyCommand, WorldState};

use super::body::{StaminaPolicy, dash_power_for_stamina};
use super::{Outcome, Unable};

/// The interception to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intercept {
    /// Safety margin inside the kickable area (default 0.15 m): the noise on the ball
    /// and on my own dashes must not take it out of reach.
    pub margin: f64,
    /// Horizon (default 50 cycles).
    pub max_cycles: u32,
    /// Stamina policy for the dashes (default [`StaminaPolicy::urgent`]).
    pub stamina: Option<StaminaPolicy>,
    /// Goalie: reach the catchable length instead of the kickable area.
    pub catchable: bool,
    /// Allow dashing backwards instead of turning round (default true).
    pub allow_back: bool,
}

/// An interception and this cycle's command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InterceptPlan {
    /// Cycles until the ball is within reach (0: now).
    pub cycles: u32,
    /// Where the ball is then.
    pub point: Vec2,
    /// The ball's velocity then.
    pub ball_vel: Vec2,
    pub turns: u32,
    pub dashes: u32,
    pub back_dash: bool,
    /// This cycle's command (`None` when the ball is within reach now).
    pub first: Option<BodyCommand>,
}

impl Default for Intercept {
    fn default() -> Self {
        Intercept::new()
    }
}

impl Intercept {
    pub fn new() -> Intercept {
        Intercept {
            margin: 0.15,
            max_cycles: 50,
            stamina: None,
            catchable: false,
            allow_back: true,
        }
    }
    pub fn margin(mut self, m: f64) -> Intercept {
        self.margin = m.max(0.0);
        self
    }
    pub fn max_cycles(mut self, n: u32) -> Intercept {
        self.max_cycles = n.clamp(1, 200);
        self
    }
    pub fn stamina(mut self, s: StaminaPolicy) -> Intercept {
        self.stamina = Some(s);
        self
    }
    pub fn catchable(mut self) -> Intercept {
        self.catchable = true;
        self
    }
    pub fn allow_back(mut self, yes: bool) -> Intercept {
        self.allow_back = yes;
        self
    }

    /// The model's settings for me.
    pub fn config(&self, w: &WorldState) -> InterceptConfig {
        let sp = &w.params().server;
        let mut cfg = InterceptConfig::kickable(sp, &w.me().ptype, self.margin);
        cfg.max_cycles = self.max_cycles;
        cfg.allow_back_dash = self.allow_back;
        if self.catchable {
            cfg.reach = (sp.catchable_area_l - self.margin).max(0.1);
        }
        cfg
    }

    /// The earliest interception and this cycle's command; `None` when the ball is
    /// unknown or out of reach within the horizon.
    pub fn plan(&self, w: &WorldState) -> Option<InterceptPlan> {
        let ball = w.ball()?;
        let cfg = self.config(w);
        let sp = &w.params().server;
        let me = w.me();
        let i = intercept(
            sp,
            &w.self_mover(),
            ball.pos.value,
            ball.vel_or_zero(),
            &cfg,
        )?;
        let first = if i.cycles == 0 {
            None
        } else if i.plan.turns > 0 {
            let diff = norm_deg(i.plan.face - me.body);
            Some(BodyCommand::Turn {
                moment: motion::turn_moment_for(sp, &me.ptype, diff, me.vel.norm()),
            })
        } else {
            Some(self.dash_command(w, i.point, i.plan.back, &cfg))
        };
        Some(InterceptPlan {
            cycles: i.cycles,
            point: i.point,
            ball_vel: i.ball_vel,
            turns: i.plan.turns,
            dashes: i.plan.dashes,
            back_dash: i.plan.back,
            first,
        })
    }

    /// The dash towards `point`: full power, or the power that lands within reach of it
    /// when that is less.
    fn dash_command(
        &self,
        w: &WorldState,
        point: Vec2,
        back: bool,
        cfg: &InterceptConfig,
    ) -> BodyCommand {
        let me = w.me();
        let params = w.params();
        let sp = &params.server;
        let dir = if back { 180.0 } else { 0.0 };
        let u = polar(1.0, me.body + dir);
        let next = me.pos + me.vel;
        let rel = point - next;
        let along = rel.dot(&u);
        let perp = (rel - u * along).norm();
        let slack = (cfg.reach * cfg.reach - perp * perp).max(0.0).sqrt() * 0.5;
        let rate = motion::dash_dir_rate(sp, dir);
        let per_power = me.effort * me.ptype.dash_power_rate * rate;
        let land = if per_power > 0.0 {
            ((along - slack).max(0.0)) / per_power
        } else {
            sp.max_dash_power
        };
        let policy = self
            .stamina
            .unwrap_or_else(|| StaminaPolicy::urgent(params));
        let power = dash_power_for_stamina(me, params, land.min(sp.max_dash_power), policy);
        BodyCommand::Dash { power, dir }
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        if w.ball().is_none() {
            return Outcome::Unable(Unable::BallUnknown);
        }
        match self.plan(w) {
            None => Outcome::Unable(Unable::Unreachable),
            Some(p) => match p.first {
                None => Outcome::Done,
                Some(b) if p.cycles == 1 => Outcome::last(b),
                Some(b) => Outcome::act(b),
            },
        }
    }
}
