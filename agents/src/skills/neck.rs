//! Neck and view control, so the agent keeps seeing the ball; scanning and searching
//! when it is lost.
//!
//! rcssserver: `turn_neck` acts at once and the neck (relative to the body) stays within
//! `[minneckang, maxneckang]` (+-90); the body turn of the same cycle is committed at
//! the step too, so the neck is chosen for the body and position of next cycle. With
//! synch_see (every v18+ player) the view cones are 60 / 120 / 180 degrees (narrow /
//! normal / wide) and a see comes every 1st / 2nd / 3rd cycle.

use bridge::types::ViewWidth;

use crate::world::geom::ClampF;
use crate::world::geom::{Vec2, dir_deg, norm_deg};
use crate::world::motion::{ball_step, kick_accel};
use crate::world::{BodyCommand, Commands, EffectorError, WorldState};

use super::Outcome;

/// This cycle's neck and view commands.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NeckView {
    /// The turn_neck moment (degrees).
    pub turn_neck: Option<f64>,
    /// A view width to change to (only when it differs from the current one).
    pub view: Option<ViewWidth>,
}

impl NeckView {
    /// Put the commands into `cmds`.
    pub fn apply(&self, cmds: &mut Commands) -> Result<(), EffectorError> {
        if let Some(m) = self.turn_neck {
            cmds.set_turn_neck(m)?;
        }
        if let Some(v) = self.view {
            cmds.set_view(v);
        }
        Ok(())
    }
}

/// My body and position next cycle, after this cycle's body command.
fn next_pose(w: &WorldState, cmds: &Commands) -> (Vec2, f64) {
    match cmds.body() {
        Some(b) => {
            let p = w.predict_self_after(b);
            (p.pos, p.body)
        }
        None => {
            let me = w.me();
            (me.pos + me.vel, me.body)
        }
    }
}

/// The ball next cycle, with this cycle's kick if any.
fn next_ball(w: &WorldState, cmds: &Commands) -> Option<Vec2> {
    let b = w.ball()?;
    let sp = &w.params().server;
    let me = w.me();
    let accel = match cmds.body() {
        Some(BodyCommand::Kick { power, dir }) => {
            kick_accel(sp, &me.ptype, b.pos.value - me.pos, me.body, *power, *dir)
        }
        _ => Vec2::zeros(),
    };
    Some(ball_step(sp, b.pos.value, b.vel_or_zero(), accel).0)
}

/// The turn_neck moment that puts the neck at `want` (relative to the next body),
/// within the neck range; `None` if it is there already.
fn neck_to(w: &WorldState, want: f64) -> Option<f64> {
    let sp = &w.params().server;
    let want = want.clampf(sp.minneckang, sp.maxneckang);
    let m = (want - w.me().neck).clampf(sp.minneckmoment, sp.maxneckmoment);
    (m.abs() >= 0.5).then_some(m)
}

/// Keep the ball in view: the neck towards the ball's next position, the view width by
/// the ball's distance and how recently it was seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeckControl {
    /// Narrow view when the ball is closer than this (default 20 m) and was seen
    /// within `narrow_age` ticks.
    pub narrow_dist: f64,
    /// Default 1.
    pub narrow_age: u32,
}

impl Default for NeckControl {
    fn default() -> Self {
        NeckControl::new()
    }
}

impl NeckControl {
    pub fn new() -> NeckControl {
        NeckControl {
            narrow_dist: 20.0,
            narrow_age: 1,
        }
    }

    pub fn decide(&self, w: &WorldState, cmds: &Commands) -> NeckView {
        let Some(ball) = w.ball() else {
            return ScanField::new().decide(w, cmds);
        };
        let (pos, body) = next_pose(w, cmds);
        let bn = next_ball(w, cmds).unwrap_or(ball.pos.value);
        let rel = norm_deg(dir_deg(bn - pos) - body);
        let dist = (bn - pos).norm();
        let me = w.me();
        let width = if ball.pos.age > 3 * me.see_interval.max(1) + 2 {
            // Not seen for a while where we look: widen.
            ViewWidth::Wide
        } else if dist < self.narrow_dist && ball.pos.age <= self.narrow_age {
            ViewWidth::Narrow
        } else {
            ViewWidth::Normal
        };
        // The narrow cone must still hold the ball with the neck at its limit.
        let sp = &w.params().server;
        let half = |v: ViewWidth| match v {
            ViewWidth::Narrow => 30.0,
            ViewWidth::Normal => 60.0,
            ViewWidth::Wide => 90.0,
        } * (sp.visible_angle / 90.0);
        let width = if width == ViewWidth::Narrow
            && rel.abs() > sp.maxneckang + half(ViewWidth::Narrow) - 5.0
        {
            ViewWidth::Normal
        } else {
            width
        };
        NeckView {
            turn_neck: neck_to(w, rel),
            view: (width != me.view_width).then_some(width),
        }
    }
}

/// Sweep the neck over the field (the ball lost, or nothing better to look at): with
/// each new see the neck goes to the next of -90, 0, +90 (relative to the body), in a
/// wide view.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ScanField;

impl ScanField {
    pub fn new() -> ScanField {
        ScanField
    }

    pub fn decide(&self, w: &WorldState, _cmds: &Commands) -> NeckView {
        let me = w.me();
        let sp = &w.params().server;
        let seen_now = me.pos_age == Some(0);
        let want = if seen_now {
            // Move on to the next sector.
            if me.neck < -30.0 {
                0.0
            } else if me.neck < 30.0 {
                sp.maxneckang
            } else {
                sp.minneckang
            }
        } else {
            me.neck
        };
        NeckView {
            turn_neck: neck_to(w, want),
            view: (me.view_width != ViewWidth::Wide).then_some(ViewWidth::Wide),
        }
    }
}

/// Search for a lost ball: turn the body by most of the view cone each time a see came
/// without it, towards where it was last believed first. Done when the ball is known.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SearchBall;

impl SearchBall {
    pub fn new() -> SearchBall {
        SearchBall
    }

    pub fn execute(&self, w: &WorldState) -> Outcome {
        if w.ball().is_some() {
            return Outcome::Done;
        }
        let me = w.me();
        let sp = &w.params().server;
        let sweep = (2.0 * me.view_half_angle * 0.8).min(180.0);
        let sign = match w.ball_lost_at() {
            Some(p) => {
                let r = norm_deg(dir_deg(p - me.pos) - me.head());
                if r >= 0.0 { 1.0 } else { -1.0 }
            }
            None => 1.0,
        };
        let moment =
            crate::world::motion::turn_moment_for(sp, &me.ptype, sign * sweep, me.vel.norm());
        Outcome::act(BodyCommand::Turn { moment })
    }
}
