//! [`Engine`] over the real simulation core, `server::sim::World` (see
//! `server/src/sim/API.md`): the adapter the server runs on by default.

use bridge::body::{Card as WireCard, Collision, Focus, Foul};
use bridge::params::{PlayerParams, PlayerType, ServerParams};
use bridge::types::{PlayMode, Side};
use bridge::{CoachCommand, PlayerCommand, ServerMessage, TrainerCommand};
use rand_chacha::rand_core::SeedableRng;

use super::engine::{Engine, EngineEvent, PlayerView};
use crate::percept::Vec2;
use crate::percept::body::{BodyState, Counts};
use crate::percept::see::{Body, SeenPlayer};
use crate::sim::{self, Card, Event, Params, ParamsError, SimRng, World};

/// The simulation core and its generator.
#[derive(Debug, Clone)]
pub struct SimEngine {
    world: World,
    rng: SimRng,
    events: Vec<Event>,
}

fn v(p: sim::Vec2) -> Vec2 {
    Vec2::new(p.x, p.y)
}

impl SimEngine {
    /// A new world from the two parameter sets, seeded with `seed`.
    pub fn new(
        server: ServerParams,
        player: PlayerParams,
        seed: u64,
    ) -> Result<SimEngine, ParamsError> {
        let params = Params::new(server, player)?;
        let mut rng = SimRng::seed_from_u64(seed);
        let world = World::new(params, &mut rng);
        Ok(SimEngine {
            world,
            rng,
            events: Vec::new(),
        })
    }

    pub fn world(&self) -> &World {
        &self.world
    }
}

impl Engine for SimEngine {
    fn server_params(&self) -> &ServerParams {
        &self.world.params().server
    }
    fn player_params(&self) -> &PlayerParams {
        &self.world.params().player
    }
    fn player_types(&self) -> &[PlayerType] {
        self.world.player_types()
    }
    fn time(&self) -> u32 {
        self.world.time()
    }
    fn play_mode(&self) -> PlayMode {
        self.world.play_mode()
    }
    fn score(&self) -> (u32, u32) {
        (self.world.score(Side::Left), self.world.score(Side::Right))
    }
    fn team_name(&self, side: Side) -> Option<&str> {
        self.world.team_name(side)
    }

    fn add_player(&mut self, team: &str, version: u32, goalie: bool) -> Result<(Side, u8), String> {
        let id = self
            .world
            .add_player(team, f64::from(version), goalie)
            .map_err(|e| e.to_string())?;
        let p = self
            .world
            .player(id)
            .ok_or_else(|| "no_more_team_or_player_or_goalie".to_string())?;
        Ok((p.side, p.unum))
    }

    fn reconnect_player(&mut self, team: &str, unum: u8) -> Result<(Side, u8), String> {
        let id = self
            .world
            .reconnect_player(team, unum)
            .map_err(|e| e.to_string())?;
        let p = self
            .world
            .player(id)
            .ok_or_else(|| "no_such_team_or_player".to_string())?;
        Ok((p.side, p.unum))
    }

    fn player_version(&self, side: Side, unum: u8) -> Option<u32> {
        let id = self.world.find_player(side, unum)?;
        let v = self.world.player(id)?.version;
        (v.is_finite() && v >= 0.0).then(|| v.floor() as u32)
    }

    fn disconnect_player(&mut self, side: Side, unum: u8) {
        if let Some(id) = self.world.find_player(side, unum) {
            self.world.disconnect_player(id);
        }
    }

    fn player_command(
        &mut self,
        side: Side,
        unum: u8,
        cmd: &PlayerCommand,
    ) -> Option<ServerMessage> {
        let id = self.world.find_player(side, unum)?;
        self.world
            .apply_player_command(id, cmd, &mut self.rng)
            .reply
    }

    fn trainer_command(&mut self, cmd: &TrainerCommand) -> Option<ServerMessage> {
        self.world.apply_trainer_command(cmd)
    }

    fn coach_command(&mut self, side: Side, cmd: &CoachCommand) -> Vec<ServerMessage> {
        self.world.apply_coach_command(side, cmd)
    }

    fn step(&mut self) {
        let ev = self.world.step(&mut self.rng);
        self.events.extend(ev);
    }

    fn end_step(&mut self) {
        self.world.reset_state();
    }

    fn drain_events(&mut self, out: &mut Vec<EngineEvent>) {
        self.events.extend(self.world.drain_events());
        out.extend(self.events.drain(..).map(|e| match e {
            Event::Referee { time, msg } => EngineEvent::Referee { time, msg },
            Event::PlayerTypeChanged {
                side,
                unum,
                type_id,
            } => EngineEvent::PlayerTypeChanged {
                side,
                unum,
                type_id,
            },
            Event::PlayerDiscarded { side, unum, .. } => {
                EngineEvent::PlayerDiscarded { side, unum }
            }
            Event::GameOver => EngineEvent::GameOver,
        }));
    }

    fn ball(&self) -> Body {
        let b = self.world.ball();
        Body {
            pos: v(b.pos()),
            vel: v(b.vel()),
        }
    }

    fn players(&self, out: &mut Vec<PlayerView>) {
        out.clear();
        for p in self.world.players().iter().filter(|p| p.enabled) {
            let flags = p.flags();
            let pointing = p.arm.is_pointing();
            let target = pointing.then(|| v(p.arm.dest));
            let c = p.counters;
            out.push(PlayerView {
                seen: SeenPlayer {
                    side: p.side,
                    unum: p.unum,
                    goalie: p.goalie,
                    pos: v(p.pos()),
                    vel: v(p.vel()),
                    body: p.body,
                    neck: p.neck,
                    point_target: target,
                    kicking: flags.kick,
                    tackling: flags.tackle,
                    foul_charged: flags.foul,
                },
                body: BodyState {
                    view_quality: p.view_quality,
                    view_width: p.view_width,
                    stamina: p.stamina,
                    effort: p.effort,
                    recovery: p.recovery,
                    capacity: p.capacity,
                    pos: v(p.pos()),
                    vel: v(p.vel()),
                    body: p.body,
                    neck: p.neck,
                    counts: Counts {
                        kick: c.kick,
                        dash: c.dash,
                        turn: c.turn,
                        say: c.say,
                        turn_neck: c.turn_neck,
                        catch: c.catch,
                        r#move: c.r#move,
                        change_view: c.change_view,
                        change_focus: c.change_focus,
                        pointto: p.arm.count,
                        tackle: c.tackle,
                    },
                    arm_movable: p.arm.cycles_till_movable(),
                    arm_expires: p.arm.cycles_till_expiry(),
                    arm_target: Some(v(p.arm.dest)),
                    focus: Focus {
                        target: p.focus,
                        count: c.attentionto,
                    },
                    tackle_expires: u32::try_from(p.tackle_cycles).unwrap_or(0),
                    collision: Collision {
                        ball: p.sensed_collision.ball,
                        player: p.sensed_collision.player,
                        post: p.sensed_collision.post,
                    },
                    foul: Foul {
                        charged: u32::try_from(p.foul_cycles).unwrap_or(0),
                        card: match p.card {
                            Card::None => WireCard::None,
                            Card::Yellow => WireCard::Yellow,
                            Card::Red => WireCard::Red,
                        },
                    },
                    focus_point: (p.focus_dist, p.focus_dir),
                },
                type_id: p.type_id,
                view_width: p.view_width,
                view_quality: p.view_quality,
                focus_point: v(p.focus_point()),
            });
        }
    }

    fn ball_position_info(&self) -> &'static str {
        self.world.ball_pos_info().as_str()
    }

    fn ball_caught(&self) -> bool {
        self.world.ball_catcher().is_some()
    }

    fn sim_world(&self) -> Option<&World> {
        Some(&self.world)
    }
}
