//! The world state: what the agent believes about the field.
//!
//! Structure (librcsc's, without its globals): [`sensor`] parses a `see` into typed
//! observations; the belief is updated in three steps per cycle: after `sense_body`
//! (a new tick: dead reckoning of self, ball and players by rcssserver's motion model and
//! the commands the server counted), after `see` ([`localize`] fixes the pose, then ball
//! and players are observed) and just before the decision (derived tables). The
//! [`effector::Commands`] sent are recorded so the next tick can predict their effect.
//! See `API.md` next to this file for the calls in order.
//!
//! Module map:
//! - [`geom`]: `Vec2`, angles in degrees, the [`geom::Field`].
//! - [`params`]: server/player parameters and the heterogeneous types.
//! - [`motion`]: rcssserver's dash, turn, kick, ball and stamina models.
//! - [`quantize`]: inverting rcssserver's distance quantization.
//! - [`sensor`]: `see` as typed observations.
//! - [`localize`]: the pose from flags and lines.
//! - [`objects`]: the belief types (self, ball, players) with ages.
//! - [`game`]: play mode, score, halves, from our side.
//! - [`intercept`]: the analytic interception model.
//! - [`effector`]: one cycle's commands, one body command enforced.

pub mod effector;
pub mod game;
pub mod geom;
pub mod intercept;
pub mod localize;
pub mod motion;
pub mod objects;
pub mod params;
pub mod quantize;
pub mod sensor;
mod update;

pub use effector::{BodyCommand, Commands, EffectorError};
pub use game::{GameMode, GameState, ModeKind, Who};
pub use geom::{Field, Vec2};
pub use objects::{BallSource, BallState, CommandCounters, PlayerState, Seen, SelfState};
pub use params::Params;
pub use sensor::Team;

use bridge::server_msg::Heard;
use bridge::types::ViewWidth;

use geom::{dir_deg, norm_deg};
use intercept::{InterceptConfig, Mover};
use sensor::VisualSensor;

/// What the world must be told at construction (what the player sent in `init`).
#[derive(Debug, Clone, PartialEq)]
pub struct WorldConfig {
    /// Our team name, as sent in `(init NAME ...)`.
    pub team_name: String,
    /// Connected with `(goalie)`.
    pub goalie: bool,
}

/// What a teammate said it will do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeardIntent {
    pub intent: bus::say::Intent,
    pub target: Vec2,
    /// The server time it was decided.
    pub cycle: u32,
    /// Ticks since it was heard.
    pub age: u32,
}

/// A pass a teammate said it kicked to me (`TeamMessage::Pass` with my number).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeardPass {
    /// The passer.
    pub from: u8,
    /// Where the ball was sent (absolute).
    pub target: Vec2,
    /// The server time of the kick.
    pub cycle: u32,
    /// Ticks since it was heard.
    pub age: u32,
}

/// One player's interception estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InterceptEntry {
    pub team: Option<Team>,
    pub unum: Option<u8>,
    pub cycles: u32,
    pub point: Vec2,
}

/// Who gets to the ball first (CMUnited's "fastest to the ball"), computed in
/// [`WorldState::update_before_decision`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct InterceptTable {
    /// My cycles (kickable, or catchable for the goalie in play).
    pub self_cycles: Option<u32>,
    pub self_point: Option<Vec2>,
    /// The fastest other teammate: (unum, cycles).
    pub fastest_teammate: Option<(u8, u32)>,
    /// The fastest opponent: (unum if known, cycles).
    pub fastest_opponent: Option<(Option<u8>, u32)>,
    /// Every player with an estimate (not me).
    pub entries: Vec<InterceptEntry>,
}

impl InterceptTable {
    /// No other teammate gets there sooner than me.
    pub fn we_are_fastest(&self) -> bool {
        match (self.self_cycles, self.fastest_teammate) {
            (Some(s), Some((_, t))) => s <= t,
            (Some(_), None) => true,
            (None, _) => false,
        }
    }

    /// Our team's best beats their best.
    pub fn our_team_first(&self) -> bool {
        let ours = match (self.self_cycles, self.fastest_teammate) {
            (Some(a), Some((_, b))) => Some(a.min(b)),
            (a, b) => a.or(b.map(|x| x.1)),
        };
        match (ours, self.fastest_opponent) {
            (Some(o), Some((_, t))) => o < t,
            (Some(_), None) => true,
            _ => false,
        }
    }
}

/// My state one cycle ahead, after a body command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelfPrediction {
    pub pos: Vec2,
    pub vel: Vec2,
    pub body: f64,
}

/// What the last cycle's commands are expected to do.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct SentRecord {
    body: Option<BodyCommand>,
    turn_neck: Option<f64>,
    view: Option<ViewWidth>,
    /// My speed when the commands were decided (a turn's inertia uses it).
    speed: f64,
    /// The ball acceleration of the kick, if any.
    kick_accel: Option<Vec2>,
    /// The dash's acceleration and rotation.
    dash_accel: Option<(Vec2, f64)>,
}

/// The world state.
#[derive(Debug, Clone)]
pub struct WorldState {
    params: Params,
    field: Field,
    game: GameState,
    me: SelfState,
    ball: Option<BallState>,
    ball_lost_at: Option<Vec2>,
    players: Vec<PlayerState>,
    intercepts: InterceptTable,
    offside_x: f64,
    tick: u64,
    /// synch_see (every v18+ player gets it at connection, `(ok synch_see)`): the view
    /// cones of 60/120/180 degrees instead of 45/90/180.
    synch_see: bool,
    think_seen: bool,
    think_since_body: bool,
    last_counters: Option<CommandCounters>,
    sent: SentRecord,
    /// The last sense_body's speed and its direction relative to the head.
    sensed_speed: (f64, f64),
    sensor: VisualSensor,
    heard: Vec<Heard>,
    intents: [Option<HeardIntent>; 12],
    pass_for_me: Option<HeardPass>,
    teammate_types: [Option<i32>; 12],
    opponent_types: [Option<i32>; 12],
    last_see_tick: Option<u64>,
    /// Ticks of the last two sees (to tell the see interval).
    see_ticks: [Option<u64>; 2],
    /// The last ball observation: (tick, position).
    last_ball_obs: Option<(u64, Vec2)>,
    /// v19's focus point relative to the head (`sense_body`'s `focus_point`).
    focus_rel: Option<Vec2>,
    /// The believed ball distance at each of the last few decisions: (tick, metres).
    /// The learned interception's F1 reads the distance 250 ms back from it.
    ball_dists: std::collections::VecDeque<(u64, f64)>,
}

/// Decisions of ball distance kept (F1 looks 3 back).
const BALL_DIST_LOG: usize = 8;

impl WorldState {
    pub fn new(config: WorldConfig) -> WorldState {
        let params = Params::default();
        let ptype = params.player_type(0).clone();
        let sp = &params.server;
        let me = SelfState {
            side: None,
            unum: None,
            goalie: config.goalie,
            pos: Vec2::zeros(),
            pos_age: None,
            pos_error: 100.0,
            vel: Vec2::zeros(),
            body: 0.0,
            body_age: None,
            body_error: 180.0,
            neck: 0.0,
            stamina: sp.stamina_max,
            effort: sp.effort_init,
            recovery: sp.recover_init,
            capacity: sp.stamina_capacity,
            type_id: 0,
            ptype,
            view_width: ViewWidth::Normal,
            see_interval: 2,
            view_half_angle: 60.0,
            kickable: false,
            catchable: false,
            tackle_expires: 0,
            catch_ban: 0,
            goalie_moves: 0,
            arm_movable: 0,
            counters: CommandCounters::default(),
            collision: Default::default(),
        };
        let field = Field::new(&params.server);
        let mut w = WorldState {
            params,
            field,
            game: GameState::new(config.team_name),
            me,
            ball: None,
            ball_lost_at: None,
            players: Vec::with_capacity(32),
            intercepts: InterceptTable::default(),
            offside_x: 0.0,
            tick: 0,
            synch_see: false,
            think_seen: false,
            think_since_body: false,
            last_counters: None,
            sent: SentRecord::default(),
            sensed_speed: (0.0, 0.0),
            sensor: VisualSensor::default(),
            heard: Vec::new(),
            intents: [None; 12],
            pass_for_me: None,
            teammate_types: [Some(0); 12],
            opponent_types: [Some(0); 12],
            last_see_tick: None,
            see_ticks: [None; 2],
            last_ball_obs: None,
            focus_rel: None,
            ball_dists: std::collections::VecDeque::with_capacity(BALL_DIST_LOG),
        };
        w.refresh_view();
        w
    }

    /// Whether the server sends sees synchronously (`synch_see`; set by the
    /// `(ok synch_see)` reply, which v18+ players get at connection). It sets the view
    /// cone and see interval the world assumes; without it the narrower cones are
    /// assumed, which only makes the ghost check and the neck control more careful.
    pub fn set_synch_see(&mut self, on: bool) {
        self.synch_see = on;
        self.refresh_view();
    }

    // ------------------------------------------------- hand-made beliefs (scenarios)

    /// My beliefs, for building scenarios (tests, training set-ups). The normal input
    /// is the `handle_*` calls.
    pub fn me_mut(&mut self) -> &mut SelfState {
        &mut self.me
    }
    /// Set the ball belief (scenarios).
    pub fn set_ball(&mut self, ball: Option<BallState>) {
        self.ball = ball;
    }
    /// The player tracks (scenarios).
    pub fn players_mut(&mut self) -> &mut Vec<PlayerState> {
        &mut self.players
    }
    /// The game state (scenarios).
    pub fn game_mut(&mut self) -> &mut GameState {
        &mut self.game
    }
    /// Parameters (scenarios: e.g. the server_param of a recorded run). Also refreshes
    /// my type's traits and the field.
    pub fn set_params(&mut self, params: Params) {
        self.params = params;
        self.field = Field::new(&self.params.server);
        self.me.ptype = self.params.player_type(self.me.type_id).clone();
        self.refresh_view();
    }
    /// Set side and unum as `init` does (scenarios).
    pub fn set_identity(&mut self, side: bridge::types::Side, unum: u8) {
        self.me.side = Some(side);
        self.me.unum = Some(unum);
        self.game.our_side = Some(side);
    }

    // ------------------------------------------------------------------ queries

    pub fn params(&self) -> &Params {
        &self.params
    }
    pub fn field(&self) -> &Field {
        &self.field
    }
    pub fn me(&self) -> &SelfState {
        &self.me
    }
    pub fn ball(&self) -> Option<&BallState> {
        self.ball.as_ref()
    }
    /// Where the ball was last believed to be before it was found missing.
    pub fn ball_lost_at(&self) -> Option<Vec2> {
        self.ball_lost_at
    }
    /// The ball's distance as believed at the decision `ticks` ago (0: this one), if
    /// there was a decision then and the ball was known.
    pub fn ball_dist_ago(&self, ticks: u64) -> Option<f64> {
        let t = self.tick.checked_sub(ticks)?;
        self.ball_dists
            .iter()
            .rev()
            .find(|(k, _)| *k == t)
            .map(|(_, d)| *d)
    }
    /// Records this decision's ball distance (called by `update_before_decision`).
    fn log_ball_dist(&mut self) {
        let Some(d) = self.ball.as_ref().map(|b| b.dist) else {
            return;
        };
        if let Some(last) = self.ball_dists.back_mut()
            && last.0 == self.tick
        {
            last.1 = d;
            return;
        }
        if self.ball_dists.len() == BALL_DIST_LOG {
            self.ball_dists.pop_front();
        }
        self.ball_dists.push_back((self.tick, d));
    }
    pub fn game(&self) -> &GameState {
        &self.game
    }
    /// The server's clock.
    pub fn time(&self) -> u32 {
        self.game.time
    }
    /// Our cycle counter (+1 per cycle).
    pub fn tick(&self) -> u64 {
        self.tick
    }
    /// Every other player believed on the field.
    pub fn players(&self) -> impl Iterator<Item = &PlayerState> {
        self.players.iter()
    }
    pub fn teammates(&self) -> impl Iterator<Item = &PlayerState> {
        self.players.iter().filter(|p| p.team == Some(Team::Ours))
    }
    pub fn opponents(&self) -> impl Iterator<Item = &PlayerState> {
        self.players.iter().filter(|p| p.team == Some(Team::Theirs))
    }
    pub fn teammate(&self, unum: u8) -> Option<&PlayerState> {
        self.teammates().find(|p| p.unum == Some(unum))
    }
    pub fn opponent(&self, unum: u8) -> Option<&PlayerState> {
        self.opponents().find(|p| p.unum == Some(unum))
    }
    pub fn nearest_teammate_to(&self, p: Vec2) -> Option<&PlayerState> {
        nearest(self.teammates(), p)
    }
    pub fn nearest_opponent_to(&self, p: Vec2) -> Option<&PlayerState> {
        nearest(self.opponents(), p)
    }
    pub fn interceptions(&self) -> &InterceptTable {
        &self.intercepts
    }
    /// The x of their offside line (absolute frame).
    pub fn offside_line_x(&self) -> f64 {
        self.offside_x
    }
    /// The x of their offside line in the "we attack +x" frame.
    pub fn offside_line_ours(&self) -> f64 {
        self.offside_x * self.our_sign()
    }
    /// Teammate and opponent says heard this tick.
    pub fn heard_says(&self) -> &[Heard] {
        &self.heard
    }
    /// The last intention heard from teammate `unum`.
    pub fn teammate_intent(&self, unum: u8) -> Option<&HeardIntent> {
        self.intents.get(usize::from(unum))?.as_ref()
    }
    /// The last pass a teammate said it kicked to me, while it may still be on its way.
    pub fn pass_for_me(&self) -> Option<&HeardPass> {
        self.pass_for_me.as_ref()
    }
    /// The type of teammate `unum` (`None` if unknown).
    pub fn teammate_type(&self, unum: u8) -> Option<i32> {
        *self.teammate_types.get(usize::from(unum))?
    }
    /// The type of opponent `unum` (`None` after an unannounced change).
    pub fn opponent_type(&self, unum: u8) -> Option<i32> {
        *self.opponent_types.get(usize::from(unum))?
    }

    /// +1 for the left team, -1 for the right (rcssserver's mirroring sign).
    pub fn our_sign(&self) -> f64 {
        self.me.side.map_or(1.0, |s| s.sign())
    }
    /// Absolute -> "we attack +x".
    pub fn to_ours(&self, p: Vec2) -> Vec2 {
        p * self.our_sign()
    }
    /// "We attack +x" -> absolute.
    pub fn from_ours(&self, p: Vec2) -> Vec2 {
        p * self.our_sign()
    }
    pub fn to_ours_angle(&self, a: f64) -> f64 {
        if self.our_sign() > 0.0 {
            norm_deg(a)
        } else {
            norm_deg(a + 180.0)
        }
    }
    pub fn from_ours_angle(&self, a: f64) -> f64 {
        self.to_ours_angle(a)
    }
    /// Our goal's centre.
    pub fn our_goal(&self) -> Vec2 {
        self.field.goal(-self.our_sign())
    }
    /// Their goal's centre.
    pub fn their_goal(&self) -> Vec2 {
        self.field.goal(self.our_sign())
    }
    pub fn in_our_penalty_area(&self, p: Vec2) -> bool {
        self.field.in_penalty_area(-self.our_sign(), p)
    }
    pub fn in_their_penalty_area(&self, p: Vec2) -> bool {
        self.field.in_penalty_area(self.our_sign(), p)
    }

    /// My state next cycle if `cmd` is executed (rcssserver's models, no noise).
    pub fn predict_self_after(&self, cmd: &BodyCommand) -> SelfPrediction {
        let sp = &self.params.server;
        let t = &self.me.ptype;
        let me = &self.me;
        match *cmd {
            BodyCommand::Dash { power, dir } => {
                let e = motion::dash_effect(sp, t, me.effort, me.stamina, power, dir, me.body);
                let (pos, vel) = motion::player_step(sp, t, me.pos, me.vel, e.accel);
                SelfPrediction {
                    pos,
                    vel,
                    body: norm_deg(me.body + e.rotation),
                }
            }
            BodyCommand::Turn { moment } => {
                let (pos, vel) = motion::player_step(sp, t, me.pos, me.vel, Vec2::zeros());
                SelfPrediction {
                    pos,
                    vel,
                    body: norm_deg(me.body + motion::turn_angle(sp, t, moment, me.vel.norm())),
                }
            }
            BodyCommand::Move { x, y } => SelfPrediction {
                pos: self.from_ours(Vec2::new(x, y)),
                vel: Vec2::zeros(),
                body: me.body,
            },
            _ => {
                let (pos, vel) = motion::player_step(sp, t, me.pos, me.vel, Vec2::zeros());
                SelfPrediction {
                    pos,
                    vel,
                    body: me.body,
                }
            }
        }
    }

    /// The ball `n` cycles ahead (no kicks): `(pos, vel)`.
    pub fn ball_future(&self, n: u32) -> Option<(Vec2, Vec2)> {
        let b = self.ball.as_ref()?;
        let (mut p, mut v) = (b.pos.value, b.vel_or_zero());
        for _ in 0..n.min(1000) {
            (p, v) = motion::ball_step(&self.params.server, p, v, Vec2::zeros());
        }
        Some((p, v))
    }

    /// The interception model's view of me.
    pub fn self_mover(&self) -> Mover<'_> {
        Mover {
            pos: self.me.pos,
            vel: self.me.vel,
            body: Some(self.me.body),
            ptype: &self.me.ptype,
            effort: self.me.effort,
            stamina: Some(self.me.stamina),
        }
    }

    /// The interception model's view of another player: its believed state, type 0
    /// when its type is unknown.
    pub fn player_mover<'a>(&'a self, p: &'a PlayerState) -> Mover<'a> {
        let type_id = match (p.team, p.unum) {
            (Some(Team::Ours), Some(u)) => self.teammate_type(u),
            (Some(Team::Theirs), Some(u)) => self.opponent_type(u),
            _ => None,
        }
        .or(p.type_id)
        .unwrap_or(0);
        Mover {
            pos: p.pos.value,
            vel: p
                .vel
                .filter(|v| v.age <= 2)
                .map_or(Vec2::zeros(), |v| v.value),
            body: p.body.filter(|b| b.age <= 2).map(|b| b.value),
            ptype: self.params.player_type(type_id),
            effort: self.params.player_type(type_id).effort_max,
            stamina: None,
        }
    }

    /// The interception settings for me: the kickable area minus `margin`, or, for a
    /// goalie in play inside our penalty area, the catchable length.
    pub fn self_intercept_config(&self, margin: f64) -> InterceptConfig {
        let sp = &self.params.server;
        let mut cfg = InterceptConfig::kickable(sp, &self.me.ptype, margin);
        let in_area = self
            .ball
            .as_ref()
            .is_some_and(|b| self.in_our_penalty_area(b.pos.value));
        if self.me.goalie && self.game.is_play_on() && in_area {
            cfg.reach = cfg.reach.max(self.params.server.catchable_area_l - margin);
        }
        cfg
    }

    /// The direction from me to `p`, relative to my body (degrees).
    pub fn rel_dir_from_body(&self, p: Vec2) -> f64 {
        norm_deg(dir_deg(p - self.me.pos) - self.me.body)
    }
}

fn nearest<'a>(it: impl Iterator<Item = &'a PlayerState>, p: Vec2) -> Option<&'a PlayerState> {
    it.min_by(|a, b| {
        let da = (a.pos.value - p).norm_squared();
        let db = (b.pos.value - p).norm_squared();
        da.total_cmp(&db)
    })
}
