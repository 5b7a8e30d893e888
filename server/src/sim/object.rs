//! The movable objects: ball and players (rcssserver `MPObject`, `Ball`, `Player`).

use bridge::command::Leg;
use bridge::params::PlayerTypeTraits;
use bridge::types::{Side, ViewQuality, ViewWidth};
use serde::{Deserialize, Serialize};

use super::geom::Vec2;

/// rcssserver's player state bits (types.h `PlayerState`), as in the game log's
/// `0x...` field.
pub mod state {
    pub const DISABLE: u32 = 0x0000_0000;
    pub const STAND: u32 = 0x0000_0001;
    pub const KICK: u32 = 0x0000_0002;
    pub const KICK_FAULT: u32 = 0x0000_0004;
    pub const GOALIE: u32 = 0x0000_0008;
    pub const CATCH: u32 = 0x0000_0010;
    pub const CATCH_FAULT: u32 = 0x0000_0020;
    pub const BALL_TO_PLAYER: u32 = 0x0000_0040;
    pub const PLAYER_TO_BALL: u32 = 0x0000_0080;
    pub const DISCARD: u32 = 0x0000_0100;
    pub const LOST: u32 = 0x0000_0200;
    pub const BALL_COLLIDE: u32 = 0x0000_0400;
    pub const PLAYER_COLLIDE: u32 = 0x0000_0800;
    pub const TACKLE: u32 = 0x0000_1000;
    pub const TACKLE_FAULT: u32 = 0x0000_2000;
    pub const BACK_PASS: u32 = 0x0000_4000;
    pub const FREE_KICK_FAULT: u32 = 0x0000_8000;
    pub const POST_COLLIDE: u32 = 0x0001_0000;
    pub const FOUL_CHARGED: u32 = 0x0002_0000;
    pub const YELLOW_CARD: u32 = 0x0004_0000;
    pub const RED_CARD: u32 = 0x0008_0000;
    pub const ILLEGAL_DEFENSE: u32 = 0x0010_0000;
}

/// A player slot: rcssserver's index into `Stadium::M_players` (left unum 1..11 are
/// 0..10, right 11..21). Iterations over players follow this order, as rcssserver's do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct PlayerId(pub u8);

impl PlayerId {
    pub fn index(self) -> usize {
        usize::from(self.0)
    }
}

/// What every movable object has (rcssserver `MPObject`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Object {
    pub pos: Vec2,
    pub vel: Vec2,
    pub accel: Vec2,
    /// Radius (`ball_size` / the type's `player_size`).
    pub size: f64,
    /// `ball_decay` / the type's `player_decay`.
    pub decay: f64,
    /// Movement noise factor (`ball_rand` / `player_rand` times the team's
    /// `prand_factor_*` with `team_actuator_noise`).
    pub randp: f64,
    /// `ball_weight` / `player_weight` (for the wind).
    pub weight: f64,
    /// `ball_speed_max` / the type's `player_speed_max`.
    pub max_speed: f64,
    /// `ball_accel_max` / `player_accel_max`.
    pub max_accel: f64,
    // The end-of-step collision resolution (MPObject::collide and friends).
    pub(crate) collision_pos_sum: Vec2,
    pub(crate) collision_count: u32,
    pub(crate) collided: bool,
}

impl Object {
    /// `MPObject::clearCollision`.
    pub(crate) fn clear_collision(&mut self) {
        self.collision_pos_sum = Vec2::ZERO;
        self.collision_count = 0;
    }

    /// `MPObject::collide`.
    pub(crate) fn collide(&mut self, pos: Vec2) {
        self.collision_pos_sum += pos;
        self.collision_count += 1;
        self.collided = true;
    }

    /// `MPObject::moveToCollisionPos`: the mean of the proposed positions.
    pub(crate) fn move_to_collision_pos(&mut self) {
        if self.collision_count > 0 {
            self.pos = self.collision_pos_sum / f64::from(self.collision_count);
        }
        self.collision_pos_sum = Vec2::ZERO;
        self.collision_count = 0;
    }

    /// `MPObject::updateCollisionVel`: objects that collided bounce back at a tenth of
    /// their speed.
    pub(crate) fn update_collision_vel(&mut self) {
        if self.collided {
            self.vel *= -0.1;
            self.collided = false;
        }
    }
}

/// The ball.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Ball {
    pub obj: Object,
}

impl Ball {
    pub fn pos(&self) -> Vec2 {
        self.obj.pos
    }
    pub fn vel(&self) -> Vec2 {
        self.obj.vel
    }
}

/// What a player collided with (`(collision ...)` of sense_body).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Collisions {
    pub ball: bool,
    pub player: bool,
    pub post: bool,
}

/// Cards shown to a player.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Card {
    #[default]
    None,
    Yellow,
    Red,
}

/// How often each command was executed (the sense_body counters).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Counters {
    pub kick: u32,
    pub dash: u32,
    pub turn: u32,
    pub say: u32,
    pub turn_neck: u32,
    pub catch: u32,
    pub r#move: u32,
    pub change_view: u32,
    pub change_focus: u32,
    pub tackle: u32,
    pub attentionto: u32,
    pub foul: u32,
}

/// The pointing arm (rcssserver arm.h `Arm`, with `point_to_ban` and
/// `point_to_duration`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Arm {
    /// The pointed-at point, global coordinates.
    pub dest: Vec2,
    pub timer: u32,
    /// `point_to_ban`: cycles before the arm may move again.
    pub min_duration: u32,
    /// `point_to_duration`: cycles the arm keeps pointing.
    pub max_duration: u32,
    pub count: u32,
}

impl Arm {
    pub fn new(min_duration: u32, max_duration: u32) -> Arm {
        Arm {
            dest: Vec2::ZERO,
            timer: max_duration,
            min_duration,
            max_duration,
            count: 0,
        }
    }
    pub fn is_movable(&self) -> bool {
        self.timer >= self.min_duration
    }
    pub fn is_pointing(&self) -> bool {
        self.timer < self.max_duration
    }
    /// Cycles until the pointing expires (sense_body `expires`).
    pub fn cycles_till_expiry(&self) -> u32 {
        if self.is_pointing() {
            self.max_duration - self.timer
        } else {
            0
        }
    }
    /// Cycles until the arm is movable (sense_body `movable`).
    pub fn cycles_till_movable(&self) -> u32 {
        if self.is_movable() {
            0
        } else {
            self.min_duration - self.timer
        }
    }
    /// The target relative to `origin`, rotated by `-orientation`, if pointing.
    pub fn rel_dest(&self, origin: Vec2, orientation: f64) -> Option<Vec2> {
        self.is_pointing()
            .then(|| (self.dest - origin).rotated(-orientation))
    }
    pub(crate) fn inc_age(&mut self) {
        self.timer = self.timer.saturating_add(1);
    }
}

/// A dash command waiting for the next step (rcssserver 19's two `Leg`s). A plain
/// `(dash P D)` is both legs with the same power and direction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DashOrder {
    pub left: Leg,
    pub right: Leg,
}

/// One player slot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Player {
    /// Connected and on the field (rcssserver `isEnabled`).
    pub enabled: bool,
    pub side: Side,
    pub unum: u8,
    pub goalie: bool,
    /// The client's protocol version (the tackle model depends on it).
    pub version: f64,
    pub obj: Object,
    /// Body direction, radians, global (`angleBodyCommitted`).
    pub body: f64,
    /// Neck angle relative to the body, radians (`angleNeckCommitted`).
    pub neck: f64,
    /// The body direction set by this cycle's turn, committed at the next step.
    pub(crate) body_next: f64,
    pub(crate) neck_next: f64,
    pub type_id: i32,
    /// Traits of the current type (copied at substitution).
    pub ptype: PlayerTypeTraits,
    /// Changed by a coach or the trainer (rcssserver `substituted()`).
    pub substituted: bool,
    pub stamina: f64,
    pub effort: f64,
    pub recovery: f64,
    pub capacity: f64,
    /// Stamina used since the last recovery (`M_consumed_stamina`, for statistics).
    pub consumed_stamina: f64,
    /// The kick noise factor (type `kick_rand` times `kick_rand_factor_*` with
    /// `team_actuator_noise`).
    pub kick_rand: f64,
    /// rcssserver's state bits (see [`state`]).
    pub state: u32,
    pub card: Card,
    pub card_count: u32,
    pub counters: Counters,
    pub view_width: ViewWidth,
    pub view_quality: ViewQuality,
    pub synch_see: bool,
    pub arm: Arm,
    /// `attentionto` target.
    pub focus: Option<(Side, u8)>,
    /// `change_focus` distance and direction (v19).
    pub focus_dist: f64,
    pub focus_dir: f64,
    /// What the next sense_body reports: the collisions since the previous step.
    pub sensed_collision: Collisions,
    pub(crate) collision_acc: Collisions,
    pub(crate) command_done: bool,
    pub(crate) turn_neck_done: bool,
    pub(crate) dash_order: Option<DashOrder>,
    pub kick_cycles: i32,
    pub dash_cycles: i32,
    pub tackle_cycles: i32,
    pub foul_cycles: i32,
    pub goalie_catch_ban: i32,
    pub goalie_moves_since_catch: i32,
}

impl Player {
    /// A disabled slot (rcssserver `Player::Player`): parked at `(-3 unum side, -37)`.
    pub(crate) fn new(side: Side, unum: u8, ptype: PlayerTypeTraits, arm: Arm) -> Player {
        Player {
            enabled: false,
            side,
            unum,
            goalie: false,
            version: 3.0,
            obj: Object {
                pos: Self::parking_pos(side, unum),
                ..Object::default()
            },
            body: 0.0,
            neck: 0.0,
            body_next: 0.0,
            neck_next: 0.0,
            type_id: 0,
            ptype,
            substituted: false,
            stamina: 0.0,
            effort: 0.0,
            recovery: 0.0,
            capacity: 0.0,
            consumed_stamina: 0.0,
            kick_rand: 0.0,
            state: state::DISABLE,
            card: Card::None,
            card_count: 0,
            counters: Counters::default(),
            view_width: ViewWidth::Normal,
            view_quality: ViewQuality::High,
            synch_see: false,
            arm,
            focus: None,
            focus_dist: 0.0,
            focus_dir: 0.0,
            sensed_collision: Collisions::default(),
            collision_acc: Collisions::default(),
            command_done: false,
            turn_neck_done: false,
            dash_order: None,
            kick_cycles: 0,
            dash_cycles: 0,
            tackle_cycles: 0,
            foul_cycles: 0,
            goalie_catch_ban: 0,
            goalie_moves_since_catch: 0,
        }
    }

    /// Where rcssserver parks a player that is not on the field:
    /// `(-unum * 3 * side, -PITCH_WIDTH/2 - 3)` with side +1 left, -1 right.
    pub fn parking_pos(side: Side, unum: u8) -> Vec2 {
        Vec2::new(-(f64::from(unum) * 3.0 * side.sign()), -34.0 - 3.0)
    }

    pub fn pos(&self) -> Vec2 {
        self.obj.pos
    }
    pub fn vel(&self) -> Vec2 {
        self.obj.vel
    }

    /// `Player::kickableArea` for this player's type.
    pub fn kickable_area(&self, ball_size: f64) -> f64 {
        self.ptype.player_size + ball_size + self.ptype.kickable_margin
    }

    /// The `k`/`t`/`f` markers of see and see_global. rcssserver reads them from
    /// the counters, not the state bits (which are gone once the step's show is
    /// written): `t` while `tackle_cycles > 0`, `k` while `kick_cycles >= 0` (the
    /// see after a kick, failed or not), `f` while `foul_cycles > 0`.
    pub fn flags(&self) -> bridge::see::ActionFlags {
        bridge::see::ActionFlags {
            tackle: self.is_tackling(),
            kick: self.kick_cycles >= 0,
            foul: self.foul_cycles > 0,
        }
    }

    pub fn is_tackling(&self) -> bool {
        self.tackle_cycles > 0
    }

    pub fn has_yellow_card(&self) -> bool {
        self.state & state::YELLOW_CARD != 0
    }

    pub fn has_red_card(&self) -> bool {
        self.state & state::RED_CARD != 0
    }

    /// The focus point of v19's `change_focus` (`Player::updateFocusPoint`).
    pub fn focus_point(&self) -> Vec2 {
        let angle = super::geom::normalize_angle(self.body + self.neck + self.focus_dir);
        self.obj.pos + Vec2::polar(self.focus_dist, angle)
    }
}
