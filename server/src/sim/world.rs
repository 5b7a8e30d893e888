//! The world: everything rcssserver's `Stadium` holds, as one plain struct the caller
//! owns, and the stadium-level operations (joining, ball placement, play-mode changes,
//! kick-off, half time, substitutions, cards).

use bridge::PlayerType;
use bridge::params::PlayerTypeTraits;
use bridge::server_msg::{Code, ServerMessage};
use bridge::types::{PlayMode, RefereeMsg, Side};
use rand_chacha::rand_core::Rng;
use serde::{Deserialize, Serialize};

use super::geom::{RArea, Vec2};
use super::object::{Arm, Ball, Card, Object, Player, PlayerId, state};
use super::params::{
    GOAL_DEPTH, GOAL_POST_RADIUS, MAX_PLAYER, PITCH_LENGTH, PITCH_MARGIN, PITCH_WIDTH, Params,
};
use super::referee::RefereeState;
use super::rng::drand;
use super::{Event, hetero};

/// One team (rcssserver `Team`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Team {
    pub side: Side,
    /// The name, once a player joined.
    pub name: Option<String>,
    /// Players that joined (rcssserver `Team::size()`); slots `0..size` of the side.
    pub size: usize,
    /// Goals.
    pub point: u32,
    pub pen_taken: u32,
    pub pen_point: u32,
    pub pen_won: bool,
    /// Substitutions after the first kick-off.
    pub subs_count: i32,
    /// Players per type; index 0 is "not substituted" (rcssserver's type -1).
    pub(crate) ptype_count: Vec<i32>,
    pub(crate) ptype_used_count: Vec<i32>,
    /// `prand_factor_l/r` with `team_actuator_noise`, else 1.
    pub prand_factor: f64,
    /// `kick_rand_factor_l/r` with `team_actuator_noise`, else 1.
    pub kick_rand_factor: f64,
}

impl Team {
    fn new(side: Side, params: &Params, n_types: usize) -> Team {
        let sp = &params.server;
        let (prand, krand) = if sp.team_actuator_noise {
            match side {
                Side::Left => (sp.prand_factor_l, sp.kick_rand_factor_l),
                Side::Right => (sp.prand_factor_r, sp.kick_rand_factor_r),
            }
        } else {
            (1.0, 1.0)
        };
        Team {
            side,
            name: None,
            size: 0,
            point: 0,
            pen_taken: 0,
            pen_point: 0,
            pen_won: false,
            subs_count: 0,
            ptype_count: vec![0; n_types + 1],
            ptype_used_count: vec![0; n_types + 1],
            prand_factor: prand,
            kick_rand_factor: krand,
        }
    }

    /// Whether a player of this team has connected (rcssserver `Team::enabled`).
    pub fn enabled(&self) -> bool {
        self.name.is_some()
    }

    /// `Team::ptypeCount(type)`; `-1` is "not substituted".
    pub fn ptype_count(&self, type_id: i32) -> i32 {
        usize::try_from(type_id + 1)
            .ok()
            .and_then(|i| self.ptype_count.get(i).copied())
            .unwrap_or(0)
    }

    /// `Team::ptypeUsedCount(type)`.
    pub fn ptype_used_count(&self, type_id: i32) -> i32 {
        usize::try_from(type_id + 1)
            .ok()
            .and_then(|i| self.ptype_used_count.get(i).copied())
            .unwrap_or(0)
    }

    fn add_count(v: &mut [i32], type_id: i32, d: i32) {
        if let Some(c) = usize::try_from(type_id + 1).ok().and_then(|i| v.get_mut(i)) {
            *c += d;
        }
    }
}

/// The wind (rcssserver `Weather`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Weather {
    pub wind_vector: Vec2,
    pub wind_rand: f64,
}

/// Auto-mode timers (rcssserver `Stadium::checkAutoMode`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct AutoMode {
    pub kick_off_wait: i32,
    pub connect_wait: i32,
    pub game_over_wait: i32,
    pub game_over: bool,
}

/// Why a client could not join.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum JoinError {
    /// Both sides are taken by other team names.
    #[error("no_more_team")]
    NoMoreTeam,
    /// The team is full, or already has a goalie.
    #[error("no_more_player_or_goalie_or_illegal_client_version")]
    NoMorePlayerOrGoalie,
    /// The name is a `fixed_teamname_*` of the other side.
    #[error("conflict_with_fixed_teamname")]
    ConflictWithFixedTeamName,
    /// Reconnect: the player was sent off.
    #[error("red_carded_player")]
    RedCardedPlayer,
    /// Reconnect: no such team or player.
    #[error("no_such_team_or_player")]
    NoSuchTeamOrPlayer,
}

impl JoinError {
    /// The rcssserver error code (`(error CODE)`).
    pub fn code(&self) -> Code {
        Code::new(&self.to_string())
    }

    /// The reply rcssserver sends.
    pub fn reply(&self) -> ServerMessage {
        ServerMessage::Error(self.code())
    }
}

/// Where the ball is (rcssserver `BallPosInfo`, for the trainer's `check_ball`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BallPosInfo {
    InField,
    GoalL,
    GoalR,
    OutOfField,
}

impl BallPosInfo {
    pub fn as_str(self) -> &'static str {
        match self {
            BallPosInfo::InField => "in_field",
            BallPosInfo::GoalL => "goal_l",
            BallPosInfo::GoalR => "goal_r",
            BallPosInfo::OutOfField => "out_of_field",
        }
    }
}

/// The whole simulation state. `Clone` is a snapshot: a clone driven with the same calls
/// and a clone of the RNG continues identically.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    pub(crate) params: std::sync::Arc<Params>,
    pub(crate) player_types: Vec<PlayerType>,
    pub(crate) ball: Ball,
    pub(crate) players: Vec<Player>,
    pub(crate) teams: [Team; 2],
    pub(crate) play_mode: PlayMode,
    pub(crate) time: u32,
    pub(crate) stoppage_time: u32,
    pub(crate) ball_catcher: Option<PlayerId>,
    /// `M_kick_off_side`; `None` is rcssserver's NEUTRAL.
    pub(crate) kick_off_side: Option<Side>,
    pub(crate) last_playon_start: u32,
    pub(crate) weather: Weather,
    pub(crate) referee: RefereeState,
    pub(crate) auto: AutoMode,
    /// Players that ever connected, in connection order (`M_movable_objects` minus the
    /// ball; `M_remote_players` counts the currently connected ones).
    pub(crate) movable: Vec<PlayerId>,
    pub(crate) events: Vec<Event>,
    /// The last step's `resetState` has not run yet (see [`World::reset_state`]).
    pub(crate) state_reset_pending: bool,
}

pub(crate) fn side_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

impl World {
    /// A new world in `before_kick_off` (rcssserver `Stadium::init` and
    /// `createObjects`). The heterogeneous player types are drawn from
    /// `player::random_seed`; when it is negative a seed is drawn from `rng` and stored
    /// in the parameters (as rcssserver stores its random device's seed).
    pub fn new<R: Rng + ?Sized>(mut params: Params, rng: &mut R) -> World {
        if params.player.random_seed < 0 {
            params.player.random_seed = (rng.next_u32() >> 1) as i32;
        }
        let player_types =
            hetero::generate(&params.server, &params.player, params.player.random_seed);
        let n_types = player_types.len();
        let sp = params.server.clone();
        let weather = if sp.wind_none {
            Weather::default()
        } else if sp.wind_random {
            let r = drand(rng, 0.0, 100.0);
            let a = drand(rng, -std::f64::consts::PI, std::f64::consts::PI);
            Weather {
                wind_vector: Vec2::polar(r, a),
                wind_rand: drand(rng, 0.0, 0.5),
            }
        } else {
            Weather {
                wind_vector: Vec2::polar(sp.wind_force, super::geom::deg2rad(sp.wind_dir)),
                wind_rand: sp.wind_rand,
            }
        };
        let ball = Ball {
            obj: Object {
                size: sp.ball_size,
                decay: sp.ball_decay,
                randp: sp.ball_rand,
                weight: sp.ball_weight,
                max_speed: sp.ball_speed_max,
                max_accel: sp.ball_accel_max,
                ..Object::default()
            },
        };
        let arm = Arm::new(
            u32::try_from(sp.point_to_ban).unwrap_or(0),
            u32::try_from(sp.point_to_duration).unwrap_or(0),
        );
        let mut players = Vec::with_capacity(2 * MAX_PLAYER);
        for side in [Side::Left, Side::Right] {
            for unum in 1..=MAX_PLAYER as u8 {
                players.push(Player::new(side, unum, player_types[0].traits.clone(), arm));
            }
        }
        let teams = [
            Team::new(Side::Left, &params, n_types),
            Team::new(Side::Right, &params, n_types),
        ];
        let auto = AutoMode {
            kick_off_wait: sp.kick_off_wait.max(0),
            connect_wait: sp.connect_wait.max(0),
            game_over_wait: sp.game_over_wait,
            game_over: false,
        };
        let mut world = World {
            params: std::sync::Arc::new(params),
            player_types,
            ball,
            players,
            teams,
            play_mode: PlayMode::BeforeKickOff,
            time: 0,
            stoppage_time: 0,
            ball_catcher: None,
            kick_off_side: Some(Side::Left),
            last_playon_start: 0,
            weather,
            referee: RefereeState::default(),
            auto,
            movable: Vec::new(),
            events: Vec::new(),
            state_reset_pending: false,
        };
        for i in 0..world.players.len() {
            world.set_player_type(PlayerId(i as u8), 0);
            world.recover_all(PlayerId(i as u8));
        }
        world.teams[0].point = u32::try_from(world.params.server.start_goal_l).unwrap_or(0);
        world.teams[1].point = u32::try_from(world.params.server.start_goal_r).unwrap_or(0);
        world.change_play_mode(PlayMode::BeforeKickOff);
        // The initial before_kick_off is not an announcement anybody hears.
        world.events.clear();
        world
    }

    // ---------------------------------------------------------------- reading state

    pub fn params(&self) -> &Params {
        &self.params
    }
    /// The heterogeneous player types, type 0 first (`player_type` messages).
    pub fn player_types(&self) -> &[PlayerType] {
        &self.player_types
    }
    pub fn ball(&self) -> &Ball {
        &self.ball
    }
    /// All 22 slots (left 1..11, right 1..11); check [`Player::enabled`].
    pub fn players(&self) -> &[Player] {
        &self.players
    }
    pub fn player(&self, id: PlayerId) -> Option<&Player> {
        self.players.get(id.index())
    }
    /// Direct access to a player's state (tests, tools). The core's rules are not
    /// re-checked for what is written here.
    pub fn player_mut(&mut self, id: PlayerId) -> Option<&mut Player> {
        self.players.get_mut(id.index())
    }
    /// Direct access to the ball's state (tests, tools).
    pub fn ball_mut(&mut self) -> &mut Ball {
        &mut self.ball
    }
    /// The slot of a side's player (rcssserver `Stadium::getPlayer`).
    pub fn find_player(&self, side: Side, unum: u8) -> Option<PlayerId> {
        if !(1..=MAX_PLAYER as u8).contains(&unum) {
            return None;
        }
        Some(PlayerId((side_index(side) * MAX_PLAYER) as u8 + unum - 1))
    }
    /// The traits of a player's current type.
    pub fn player_type(&self, id: PlayerId) -> Option<&PlayerTypeTraits> {
        self.player(id).map(|p| &p.ptype)
    }
    pub fn team(&self, side: Side) -> &Team {
        &self.teams[side_index(side)]
    }
    pub fn team_name(&self, side: Side) -> Option<&str> {
        self.teams[side_index(side)].name.as_deref()
    }
    pub fn score(&self, side: Side) -> u32 {
        self.teams[side_index(side)].point
    }
    pub fn time(&self) -> u32 {
        self.time
    }
    pub fn stoppage_time(&self) -> u32 {
        self.stoppage_time
    }
    pub fn play_mode(&self) -> PlayMode {
        self.play_mode
    }
    pub fn ball_catcher(&self) -> Option<PlayerId> {
        self.ball_catcher
    }
    /// The side that kicks off / takes the set piece; `None` for a drop ball.
    pub fn kick_off_side(&self) -> Option<Side> {
        self.kick_off_side
    }
    pub fn weather(&self) -> Weather {
        self.weather
    }
    pub fn auto_mode(&self) -> AutoMode {
        self.auto
    }
    /// Number of connected players (rcssserver `M_remote_players.size()`).
    pub fn connected_players(&self) -> usize {
        self.players.iter().filter(|p| p.enabled).count()
    }
    /// Take the queued events, in order.
    pub fn drain_events(&mut self) -> Vec<Event> {
        std::mem::take(&mut self.events)
    }

    /// rcssserver `Stadium::ballPosInfo` (the trainer's `check_ball`).
    pub fn ball_pos_info(&self) -> BallPosInfo {
        let bs = self.params.server.ball_size;
        let gw = self.params.server.goal_width;
        let g_l = RArea::centered(
            Vec2::new((-PITCH_LENGTH - GOAL_DEPTH) * 0.5 - bs, 0.0),
            Vec2::new(GOAL_DEPTH, gw + GOAL_POST_RADIUS),
        );
        let g_r = RArea::centered(
            Vec2::new((PITCH_LENGTH + GOAL_DEPTH) * 0.5 + bs, 0.0),
            Vec2::new(GOAL_DEPTH, gw + GOAL_POST_RADIUS),
        );
        let pt = RArea::centered(
            Vec2::ZERO,
            Vec2::new(PITCH_LENGTH + bs * 2.0, PITCH_WIDTH + bs * 2.0),
        );
        let b = self.ball.obj.pos;
        if g_l.contains(b) {
            BallPosInfo::GoalL
        } else if g_r.contains(b) {
            BallPosInfo::GoalR
        } else if !pt.contains(b) {
            BallPosInfo::OutOfField
        } else {
            BallPosInfo::InField
        }
    }

    // ---------------------------------------------------------------- clients

    /// A player connects (`Stadium::initPlayer`, `Team::newPlayer`, `Player::init`).
    /// The first team name seen plays left, the second right.
    pub fn add_player(
        &mut self,
        team: &str,
        version: f64,
        goalie: bool,
    ) -> Result<PlayerId, JoinError> {
        let sp = &self.params.server;
        if (!sp.fixed_teamname_l.is_empty() && sp.fixed_teamname_l == team)
            || (!sp.fixed_teamname_r.is_empty() && sp.fixed_teamname_r == team)
        {
            return Err(JoinError::ConflictWithFixedTeamName);
        }
        let side = match (&self.teams[0].name, &self.teams[1].name) {
            (None, _) => Side::Left,
            (Some(l), _) if l == team => Side::Left,
            (_, None) => Side::Right,
            (_, Some(r)) if r == team => Side::Right,
            _ => return Err(JoinError::NoMoreTeam),
        };
        let ti = side_index(side);
        // Team::newPlayer
        if self.teams[ti].size >= MAX_PLAYER {
            self.ensure_team_name(ti, team);
            return Err(JoinError::NoMorePlayerOrGoalie);
        }
        if goalie {
            let base = ti * MAX_PLAYER;
            if (0..self.teams[ti].size).any(|i| self.players[base + i].goalie) {
                self.ensure_team_name(ti, team);
                return Err(JoinError::NoMorePlayerOrGoalie);
            }
        }
        self.ensure_team_name(ti, team);
        let id = PlayerId((ti * MAX_PLAYER + self.teams[ti].size) as u8);
        self.teams[ti].size += 1;
        Team::add_count(&mut self.teams[ti].ptype_count, -1, 1);
        Team::add_count(&mut self.teams[ti].ptype_used_count, -1, 1);
        self.init_player(id, version, goalie);
        if !self.movable.contains(&id) {
            self.movable.push(id);
        }
        Ok(id)
    }

    fn ensure_team_name(&mut self, ti: usize, team: &str) {
        if self.teams[ti].name.is_none() {
            self.teams[ti].name = Some(team.to_string());
        }
    }

    /// `Player::init`.
    fn init_player(&mut self, id: PlayerId, version: f64, goalie: bool) {
        let params = std::sync::Arc::clone(&self.params);
        let sp = &params.server;
        let team = self.teams[side_index(self.players[id.index()].side)].clone();
        let p = &mut self.players[id.index()];
        p.version = version;
        p.goalie = goalie;
        // setEnable
        p.state = state::STAND | if goalie { state::GOALIE } else { 0 };
        p.enabled = true;
        p.goalie_catch_ban = 0;
        p.goalie_moves_since_catch = 0;
        // SideDirection: 0 for the left team, pi for the right. Only the committed
        // angle is set, as in rcssserver: the next step commits `body_next` (0).
        p.body = match p.side {
            Side::Left => 0.0,
            Side::Right => std::f64::consts::PI,
        };
        p.obj.randp = sp.player_rand;
        if sp.team_actuator_noise {
            p.obj.randp *= team.prand_factor;
            p.kick_rand *= team.kick_rand_factor;
        }
        if version >= 18.0 {
            // Player::initObservationMode: v18+ players get synch_see.
            p.synch_see = true;
        }
    }

    /// A player reconnects (`Stadium::reconnectPlayer`).
    pub fn reconnect_player(&mut self, team: &str, unum: u8) -> Result<PlayerId, JoinError> {
        for side in [Side::Left, Side::Right] {
            let ti = side_index(side);
            if self.teams[ti].name.as_deref() != Some(team) {
                continue;
            }
            let Some(id) = self.find_player(side, unum) else {
                continue;
            };
            if self.players[id.index()].has_red_card() {
                return Err(JoinError::RedCardedPlayer);
            }
            let p = &mut self.players[id.index()];
            p.state = state::STAND | if p.goalie { state::GOALIE } else { 0 };
            p.enabled = true;
            if !self.movable.contains(&id) {
                self.movable.push(id);
            }
            return Ok(id);
        }
        Err(JoinError::NoSuchTeamOrPlayer)
    }

    /// A player leaves or times out (`Player::disable`): parked off the field.
    pub fn disconnect_player(&mut self, id: PlayerId) {
        if id.index() >= self.players.len() {
            return;
        }
        if self.players[id.index()].goalie && self.ball_catcher == Some(id) {
            self.ball_catcher = None;
        }
        let p = &mut self.players[id.index()];
        if p.enabled {
            tracing::info!(
                side = p.side.as_str(),
                unum = p.unum,
                "a player disconnected"
            );
        }
        p.enabled = false;
        let cards = p.state & (state::YELLOW_CARD | state::RED_CARD);
        p.state = state::DISABLE | cards;
        p.obj.pos = Player::parking_pos(p.side, p.unum);
        p.obj.vel = Vec2::ZERO;
        p.obj.accel = Vec2::ZERO;
        p.dash_order = None;
    }

    /// `Player::setPlayerType`.
    pub(crate) fn set_player_type(&mut self, id: PlayerId, type_id: i32) {
        let Some(t) = usize::try_from(type_id)
            .ok()
            .and_then(|i| self.player_types.get(i))
        else {
            return;
        };
        let traits = t.traits.clone();
        let sp = &self.params.server;
        let krf = self.teams[side_index(self.players[id.index()].side)].kick_rand_factor;
        let p = &mut self.players[id.index()];
        p.type_id = type_id;
        p.obj.max_speed = traits.player_speed_max;
        p.obj.decay = traits.player_decay;
        p.obj.size = traits.player_size;
        p.obj.weight = sp.player_weight;
        p.obj.max_accel = sp.player_accel_max;
        p.kick_rand = traits.kick_rand;
        if sp.team_actuator_noise {
            p.kick_rand *= krf;
        }
        p.ptype = traits;
    }

    /// `Player::recoverAll`.
    pub(crate) fn recover_all(&mut self, id: PlayerId) {
        let sp = &self.params.server;
        let p = &mut self.players[id.index()];
        p.stamina = sp.stamina_max;
        p.recovery = 1.0;
        p.effort = p.ptype.effort_max;
        p.capacity = sp.stamina_capacity;
        p.consumed_stamina = 0.0;
    }

    /// `Stadium::recoveryPlayers`: the trainer's `(recover)` and every kick-off of
    /// normal time.
    pub fn recover_players(&mut self) {
        for i in 0..self.players.len() {
            if self.players[i].enabled {
                self.recover_all(PlayerId(i as u8));
            }
        }
    }

    /// `Player::substitute`.
    fn substitute_player(&mut self, id: PlayerId, type_id: i32) {
        self.set_player_type(id, type_id);
        self.recover_all(id);
        let p = &mut self.players[id.index()];
        p.state &= state::STAND | state::GOALIE | state::DISCARD;
        p.card_count = 0;
        p.card = Card::None;
        p.substituted = true;
    }

    /// `Stadium::substitute` (`Team::substitute` + `broadcastSubstitution`).
    pub(crate) fn substitute(&mut self, id: PlayerId, type_id: i32) {
        let side = self.players[id.index()].side;
        let ti = side_index(side);
        let old_type = if self.players[id.index()].substituted {
            self.players[id.index()].type_id
        } else {
            -1
        };
        let n = self.player_types.len() as i32;
        if type_id < 0 || type_id >= n || old_type < -1 || old_type >= n {
            return;
        }
        let team_size = self.teams[ti].size;
        let base = ti * MAX_PLAYER;
        if self.teams[ti].ptype_count(old_type) > 0 && id.index() < base + team_size {
            self.substitute_player(id, type_id);
            let t = &mut self.teams[ti];
            Team::add_count(&mut t.ptype_count, old_type, -1);
            Team::add_count(&mut t.ptype_count, type_id, 1);
            if self.time > 0 {
                t.subs_count += 1;
                Team::add_count(&mut t.ptype_used_count, type_id, 1);
            }
        }
        let unum = self.players[id.index()].unum;
        self.events.push(Event::PlayerTypeChanged {
            side,
            unum,
            type_id,
        });
    }

    /// `Team::assignPlayerTypes` for both teams (at the first kick-off).
    fn assign_player_types(&mut self) {
        for ti in 0..2 {
            if !self.teams[ti].enabled() {
                continue;
            }
            let n = self.player_types.len();
            self.teams[ti].ptype_count = vec![0; n + 1];
            self.teams[ti].ptype_used_count = vec![0; n + 1];
            let base = ti * MAX_PLAYER;
            let size = self.teams[ti].size;
            for i in 0..size {
                let p = &self.players[base + i];
                let t = if p.substituted { p.type_id } else { -1 };
                Team::add_count(&mut self.teams[ti].ptype_count, t, 1);
                Team::add_count(&mut self.teams[ti].ptype_used_count, t, 1);
            }
            if self.params.player.allow_mult_default_type
                || (self.params.server.nr_normal_halfs == 0
                    && self.params.server.nr_extra_halfs == 0)
            {
                continue;
            }
            // the goalie first, then the others in unum order
            let mut order: Vec<usize> = Vec::with_capacity(size);
            for i in 0..size {
                if self.players[base + i].goalie {
                    order.insert(0, base + i);
                } else {
                    order.push(base + i);
                }
            }
            let pt_max = self.params.player.pt_max;
            for slot in order {
                let p = &self.players[slot];
                let old_type = if p.substituted { p.type_id } else { -1 };
                if old_type >= 0 && self.teams[ti].ptype_used_count(old_type) <= pt_max {
                    continue;
                }
                for type_id in 0..n as i32 {
                    if self.teams[ti].ptype_used_count(type_id) >= pt_max {
                        continue;
                    }
                    let t = &mut self.teams[ti];
                    Team::add_count(&mut t.ptype_count, type_id, 1);
                    Team::add_count(&mut t.ptype_used_count, type_id, 1);
                    Team::add_count(&mut t.ptype_count, old_type, -1);
                    Team::add_count(&mut t.ptype_used_count, old_type, -1);
                    if self.players[slot].type_id != type_id {
                        let id = PlayerId(slot as u8);
                        self.substitute_player(id, type_id);
                        let (side, unum) = (self.players[slot].side, self.players[slot].unum);
                        self.events.push(Event::PlayerTypeChanged {
                            side,
                            unum,
                            type_id,
                        });
                    }
                    break;
                }
            }
        }
    }

    // ---------------------------------------------------------------- the game

    pub(crate) fn say(&mut self, msg: RefereeMsg) {
        self.events.push(Event::Referee {
            time: self.time,
            msg,
        });
    }

    /// `Stadium::changePlayMode`: the referees hear of it, the kick-off side follows
    /// the set pieces, and everybody hears the new mode (except the after-goal modes,
    /// whose announcement is the `goal_l_N` message).
    pub fn change_play_mode(&mut self, pm: PlayMode) {
        self.play_mode = pm;
        self.referees_play_mode_change(pm);
        use PlayMode::*;
        match pm {
            KickOffL | KickInL | FreeKickL | IndirectFreeKickL | CornerKickL | GoalKickL
            | IllegalDefenseR => self.kick_off_side = Some(Side::Left),
            KickOffR | KickInR | FreeKickR | IndirectFreeKickR | CornerKickR | GoalKickR
            | IllegalDefenseL => self.kick_off_side = Some(Side::Right),
            DropBall => self.kick_off_side = None,
            _ => {}
        }
        if pm == PlayOn {
            self.last_playon_start = self.time;
        }
        if pm != AfterGoalL && pm != AfterGoalR {
            self.say(RefereeMsg::PlayMode(pm));
        }
    }

    /// `Stadium::placeBall(side, pos)`: the ball at rest at `pos`.
    pub(crate) fn place_ball_side(&mut self, side: Option<Side>, pos: Vec2) {
        self.ball.obj.pos = pos;
        self.ball.obj.vel = Vec2::ZERO;
        self.ball.obj.accel = Vec2::ZERO;
        self.kick_off_side = side;
    }

    /// `Stadium::placeBall(pm, side, pos)`.
    pub(crate) fn place_ball(&mut self, pm: PlayMode, side: Option<Side>, pos: Vec2) {
        self.place_ball_side(side, pos);
        if super::referee::is_penalty_shoot_out(self.play_mode, None)
            && (pm == PlayMode::PlayOn || pm == PlayMode::DropBall)
        {
            // never play_on in a penalty shoot-out
        } else {
            self.change_play_mode(pm);
        }
    }

    pub(crate) fn clear_ball_catcher(&mut self) {
        self.ball_catcher = None;
    }

    /// `Stadium::kickOff` (the trainer's `(start)`, auto mode, and [`World::kick_off`]):
    /// only at the start of a half. Normal-time kick-offs recover the players; the
    /// first one assigns the player types.
    pub fn kick_off(&mut self) {
        let params = std::sync::Arc::clone(&self.params);
        let sp = &params.server;
        if sp.keepaway {
            self.change_play_mode(PlayMode::PlayOn);
            return;
        }
        let half = i64::from(self.params.half_time_cycles());
        let extra = i64::from(self.params.extra_half_time_cycles());
        let normal_time = half * i64::from(sp.nr_normal_halfs);
        let time = i64::from(self.time);
        if !(half <= 0
            || (time <= normal_time && time % half == 0)
            || (time > normal_time && extra > 0 && (time - normal_time) % extra == 0))
        {
            return;
        }
        let (current, half_time) = if time > normal_time {
            (time - normal_time, extra)
        } else {
            (time, half)
        };
        let recover = sp.nr_normal_halfs >= 0 && time < normal_time;
        if half_time <= 0 || (current / half_time) % 2 == 0 {
            if recover {
                self.recover_players();
            }
            self.place_ball_side(Some(Side::Left), Vec2::ZERO);
            if self.time == 0 {
                self.assign_player_types();
            }
            self.change_play_mode(PlayMode::KickOffL);
        } else {
            if recover {
                self.recover_players();
            }
            self.place_ball_side(Some(Side::Right), Vec2::ZERO);
            self.change_play_mode(PlayMode::KickOffR);
        }
    }

    /// `Stadium::callHalfTime`.
    pub(crate) fn call_half_time(&mut self, kick_off_side: Side, half_time_count: i32) {
        self.ball_catcher = None;
        self.place_ball_side(Some(kick_off_side), Vec2::ZERO);
        self.change_play_mode(PlayMode::BeforeKickOff);
        let normal = self.params.server.nr_normal_halfs;
        let t = if half_time_count < normal {
            i64::from(self.params.half_time_cycles()) * i64::from(half_time_count)
        } else {
            let extra_count = i64::from(half_time_count - normal);
            self.params.normal_time_cycles()
                + i64::from(self.params.extra_half_time_cycles()) * extra_count
        };
        self.time = u32::try_from(t.max(0)).unwrap_or(u32::MAX);
        if half_time_count == normal {
            // only the stamina capacity recovers at the start of the extra halves
            let cap = self.params.server.stamina_capacity;
            for p in self.players.iter_mut().filter(|p| p.enabled) {
                p.capacity = cap;
            }
        }
        self.weather.wind_vector *= -1.0;
    }

    /// `Stadium::score`.
    pub(crate) fn add_goal(&mut self, side: Side) {
        let t = &mut self.teams[side_index(side)];
        if t.enabled() {
            t.point += 1;
        }
    }

    /// `Stadium::placePlayersInField`: players outside the pitch plus its margin are
    /// put back on the margin's edge.
    pub(crate) fn place_players_in_field(&mut self) {
        let fld = RArea::centered(
            Vec2::ZERO,
            Vec2::new(
                PITCH_LENGTH + PITCH_MARGIN * 2.0,
                PITCH_WIDTH + PITCH_MARGIN * 2.0,
            ),
        );
        for p in self.players.iter_mut().filter(|p| p.enabled) {
            if !fld.contains(p.obj.pos) {
                p.obj.pos = fld.nearest_edge(p.obj.pos);
            }
        }
    }

    /// `Stadium::setPlayerState`.
    pub(crate) fn add_player_state(&mut self, id: PlayerId, bits: u32) {
        let p = &mut self.players[id.index()];
        if p.enabled {
            p.state |= bits;
        }
    }

    /// `Player::discard`: sent off (red card).
    fn discard(&mut self, id: PlayerId) {
        if self.players[id.index()].state & state::STAND != 0 {
            self.disconnect_player(id);
            let p = &mut self.players[id.index()];
            if p.state & state::DISCARD == 0 {
                p.state |= state::DISCARD;
            } else {
                p.state &= !state::DISCARD;
            }
            let (side, unum) = (self.players[id.index()].side, self.players[id.index()].unum);
            self.events.push(Event::PlayerDiscarded { id, side, unum });
        }
    }

    /// `Stadium::yellowCard`: a second yellow is a red.
    pub(crate) fn yellow_card(&mut self, id: PlayerId) {
        if !self.players[id.index()].enabled {
            return;
        }
        let (side, unum) = (self.players[id.index()].side, self.players[id.index()].unum);
        self.say(RefereeMsg::YellowCard {
            side,
            unum: u32::from(unum),
        });
        if self.players[id.index()].has_yellow_card() {
            self.say(RefereeMsg::RedCard {
                side,
                unum: u32::from(unum),
            });
            self.red_card_player(id);
        } else {
            let p = &mut self.players[id.index()];
            p.state |= state::YELLOW_CARD;
            p.card = Card::Yellow;
            p.card_count += 1;
        }
    }

    /// `Stadium::redCard`.
    pub(crate) fn red_card(&mut self, id: PlayerId) {
        if !self.players[id.index()].enabled {
            return;
        }
        let (side, unum) = (self.players[id.index()].side, self.players[id.index()].unum);
        self.say(RefereeMsg::RedCard {
            side,
            unum: u32::from(unum),
        });
        self.red_card_player(id);
    }

    /// `Player::redCard`.
    fn red_card_player(&mut self, id: PlayerId) {
        self.discard(id);
        let p = &mut self.players[id.index()];
        p.state &= !state::YELLOW_CARD;
        p.state |= state::RED_CARD;
        p.card = Card::Red;
        p.card_count = 2;
    }

    /// `Stadium::punishFoulPlay`.
    pub(crate) fn punish_foul_play(&mut self, id: PlayerId) {
        let p = &mut self.players[id.index()];
        if p.enabled {
            p.counters.foul += 1;
        }
    }

    /// Put the ball somewhere (the trainer's `(move (ball) X Y [DIR VX VY])`,
    /// `Stadium::moveBall`).
    pub(crate) fn move_ball(&mut self, pos: Vec2, vel: Vec2) {
        self.ball.obj.pos = pos;
        self.ball.obj.vel = vel;
        self.ball.obj.accel = Vec2::ZERO;
    }

    /// `Stadium::movePlayer` (the trainer's move): position, optionally the body
    /// direction (radians) and the velocity; the neck stays relative to the body and the
    /// acceleration is kept. Overlaps are resolved right away.
    pub(crate) fn move_player(
        &mut self,
        id: PlayerId,
        pos: Vec2,
        dir: Option<f64>,
        vel: Option<Vec2>,
    ) {
        let p = &mut self.players[id.index()];
        let angle = dir.unwrap_or(p.body);
        p.obj.pos = pos;
        p.body_next = angle;
        p.body = angle;
        if let Some(v) = vel {
            p.obj.vel = v;
        }
        self.collisions();
    }
}
