//! The belief types: self, ball, other players, with explicit ages.

use bridge::body::Collision;
use bridge::params::PlayerTypeTraits;
use bridge::types::{Side, ViewWidth};

use super::geom::Vec2;
use super::sensor::Team;

/// A value and how many ticks ago it was observed (0 = this tick).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seen<T> {
    pub value: T,
    pub age: u32,
}

impl<T> Seen<T> {
    pub fn now(value: T) -> Seen<T> {
        Seen { value, age: 0 }
    }
}

/// The command counters of `sense_body`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CommandCounters {
    pub kick: u32,
    pub dash: u32,
    pub turn: u32,
    pub say: u32,
    pub turn_neck: u32,
    pub catch: u32,
    pub r#move: u32,
    pub change_view: u32,
    pub tackle: u32,
}

/// What the player believes about itself.
#[derive(Debug, Clone, PartialEq)]
pub struct SelfState {
    pub side: Option<Side>,
    pub unum: Option<u8>,
    pub goalie: bool,
    /// Position, absolute frame.
    pub pos: Vec2,
    /// Ticks since the position was last fixed by a see; `None`: never.
    pub pos_age: Option<u32>,
    /// 1-sigma radius of the position error (m).
    pub pos_error: f64,
    /// Velocity (m/cycle), from `sense_body` (speed and its direction relative to the
    /// head).
    pub vel: Vec2,
    /// Body direction (degrees, global).
    pub body: f64,
    /// Ticks since the body direction was fixed by a see; `None`: never.
    pub body_age: Option<u32>,
    /// 1-sigma body direction error (degrees).
    pub body_error: f64,
    /// Neck angle relative to the body (degrees).
    pub neck: f64,
    pub stamina: f64,
    pub effort: f64,
    /// Estimated with rcssserver's model (`sense_body` does not report it).
    pub recovery: f64,
    pub capacity: f64,
    pub type_id: i32,
    pub ptype: PlayerTypeTraits,
    pub view_width: ViewWidth,
    /// Cycles between two sees in the current view width (synch_see: 1/2/3).
    pub see_interval: u32,
    /// Half of the view cone (degrees).
    pub view_half_angle: f64,
    /// The ball is within the kickable area (by the current beliefs).
    pub kickable: bool,
    /// Goalie, play_on, the ball within the catchable length and the catch angles.
    pub catchable: bool,
    pub tackle_expires: u32,
    /// Cycles before the goalie may catch again (`catch_ban_cycle` after a catch
    /// attempt).
    pub catch_ban: u32,
    /// Goalie moves made since the last catch (at most `goalie_max_moves`).
    pub goalie_moves: u32,
    pub arm_movable: u32,
    pub counters: CommandCounters,
    pub collision: Collision,
}

impl SelfState {
    /// The head direction (body + neck), degrees.
    pub fn head(&self) -> f64 {
        super::geom::norm_deg(self.body + self.neck)
    }

    /// `player_size + ball_size + kickable_margin` for my type.
    pub fn kickable_area(&self, params: &super::params::Params) -> f64 {
        params.kickable_area(&self.ptype)
    }
}

/// Where the ball belief comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BallSource {
    Seen,
    Predicted,
    Heard,
}

/// What the player believes about the ball.
#[derive(Debug, Clone, PartialEq)]
pub struct BallState {
    pub pos: Seen<Vec2>,
    pub vel: Option<Seen<Vec2>>,
    /// `(dist, dir)` relative to the head, if seen this tick.
    pub rel: Option<(f64, f64)>,
    pub source: BallSource,
    /// Distance from me, with the current beliefs.
    pub dist: f64,
    /// 1-sigma position error (m).
    pub pos_error: f64,
    /// 1-sigma velocity error (m/cycle).
    pub vel_error: f64,
    /// The team that touched it last, when seen (a kicking player next to it, or our
    /// own kick).
    pub last_touch: Option<Team>,
    /// Whether the last touch was my own kick.
    pub last_touch_me: bool,
}

impl BallState {
    /// A ball just seen at `pos` with velocity `vel` (scenarios).
    pub fn new(pos: Vec2, vel: Vec2) -> BallState {
        BallState {
            pos: Seen::now(pos),
            vel: Some(Seen::now(vel)),
            rel: None,
            source: BallSource::Seen,
            dist: 0.0,
            pos_error: 0.05,
            vel_error: 0.01,
            last_touch: None,
            last_touch_me: false,
        }
    }

    /// `0.97^age`: 1 when seen now.
    pub fn confidence(&self) -> f64 {
        0.97f64.powi(self.pos.age.min(1000) as i32)
    }

    /// The velocity, or zero if unknown.
    pub fn vel_or_zero(&self) -> Vec2 {
        self.vel.map_or(Vec2::zeros(), |v| v.value)
    }
}

/// Another player, as the player believes it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayerState {
    pub team: Option<Team>,
    pub unum: Option<u8>,
    pub goalie: bool,
    pub pos: Seen<Vec2>,
    pub vel: Option<Seen<Vec2>>,
    /// Body direction, degrees global.
    pub body: Option<Seen<f64>>,
    /// Neck relative to the body, degrees.
    pub neck: Option<Seen<f64>>,
    /// Known for teammates; `None` for opponents after a type change.
    pub type_id: Option<i32>,
    pub kicking: bool,
    pub tackling: bool,
    /// The arm's direction (global degrees), if it points.
    pub pointing: Option<f64>,
    /// 1-sigma position error (m).
    pub pos_error: f64,
    /// Seen (in any form) in the last see.
    pub(crate) seen_in_last: bool,
}

impl PlayerState {
    /// A player just seen at `pos` (scenarios).
    pub fn new(team: Option<Team>, unum: Option<u8>, pos: Vec2) -> PlayerState {
        PlayerState {
            team,
            unum,
            goalie: false,
            pos: Seen::now(pos),
            vel: None,
            body: None,
            neck: None,
            type_id: Some(0),
            kicking: false,
            tackling: false,
            pointing: None,
            pos_error: 0.1,
            seen_in_last: false,
        }
    }

    /// With a known velocity and body direction.
    pub fn moving(mut self, vel: Vec2, body: f64) -> PlayerState {
        self.vel = Some(Seen::now(vel));
        self.body = Some(Seen::now(body));
        self
    }

    /// As a goalie.
    pub fn as_goalie(mut self) -> PlayerState {
        self.goalie = true;
        self
    }

    /// `0.95^age`: 1 when seen now.
    pub fn confidence(&self) -> f64 {
        0.95f64.powi(self.pos.age.min(1000) as i32)
    }

    pub fn is_teammate(&self) -> bool {
        self.team == Some(Team::Ours)
    }

    pub fn is_opponent(&self) -> bool {
        self.team == Some(Team::Theirs)
    }

    /// The velocity, or zero if unknown.
    pub fn vel_or_zero(&self) -> Vec2 {
        self.vel.map_or(Vec2::zeros(), |v| v.value)
    }
}
