//! L1's training scenario through the trainer port: a shooter, a defender and the
//! trainer, each its own rcssserver client over UDP, in synch mode.
//!
//! Every cycle the three read their percepts up to `(think)`, act, and answer
//! `(done)`, so a run is a deterministic function of the seed on the embedded server.
//! Per trial the trainer moves the ball, the shooter (`Shooter` 1, facing the aim
//! point, the ball at its feet) and the defender (`Defender` 1, facing the ball; on an
//! rcssserver that had them before, the next free numbers),
//! `recover`s everyone and sets `play_on`; after `settle_cycles` the shooter kicks;
//! then [`learn::l1::Judge`] labels the trial from the trainer's `see_global` and the
//! referee (a goal, the ball out, the defender's kickable area), and the next trial
//! starts in the same cycle.
//!
//! The defender is an `agents` world state fed by its own percepts. Once it has seen
//! the ball coming (`decide_after` cycles) it reads F1 from its world state and
//! acts: T1's random TurnAng (then dashes), h1's TurnAng (then dashes), or the analytic
//! interception, re-planned every cycle.

use std::net::SocketAddr;
use std::time::Duration;

use agents::skills::intercept::Intercept;
use agents::skills::learned::{H1, RunHeading, f1, heading_for};
use agents::skills::{NeckControl, Outcome as SkillOutcome, Skill};
use agents::world::{Commands, WorldConfig, WorldState};
use anyhow::{Context, Result, anyhow, bail};
use bridge::coach::{MoveObject, TrainerMove};
use bridge::connection::{ConnectOptions, Connection, ConnectionError};
use bridge::see::GlobalObject;
use bridge::types::{PlayMode, RefereeMsg, Side, ViewWidth};
use bridge::{PlayerCommand, ServerMessage, TrainerCommand};
use indicatif::ProgressBar;
use learn::l1::{Behaviour, Features, Judge, Mode, Observation, ScenarioParams, Shot, Trial};

/// The ball counts as moving once it is this much closer than at rest (metres; the
/// see's distance quantization at 20 m is about 0.2 m).
const MOVING_MARGIN: f64 = 0.5;

pub const DEFENDER: &str = "Defender";
pub const SHOOTER: &str = "Shooter";
pub(crate) const VERSION: u32 = 19;

/// What the defender does.
#[derive(Clone)]
pub enum Policy {
    Random,
    Learned(H1),
    Analytic,
}

impl Policy {
    pub fn behaviour(&self) -> Behaviour {
        match self {
            Policy::Random => Behaviour::Random,
            Policy::Learned(_) => Behaviour::Learned,
            Policy::Analytic => Behaviour::Analytic,
        }
    }
}

/// Where the server is.
#[derive(Debug, Clone, Copy)]
pub enum Target {
    /// The embedded server, started here on free loopback ports, synch mode.
    Embedded { seed: u64 },
    /// Any rcssserver (its player port; the trainer is on `trainer_port`).
    Remote {
        player: SocketAddr,
        trainer_port: u16,
    },
}

/// What the trainer last saw: the ball (position, velocity) and the defender.
#[derive(Debug, Clone, Copy)]
struct GlobalView {
    ball: (f64, f64),
    ball_vel: (f64, f64),
    defender: (f64, f64),
}

/// The three clients, and the embedded server when there is one.
pub struct Scenario {
    trainer: Connection,
    shooter: Connection,
    defender: Connection,
    world: WorldState,
    server_params_hash: String,
    kickable_area: f64,
    params: ScenarioParams,
    /// The play mode the trainer last heard of.
    mode: Mode,
    /// The last global view.
    view: Option<GlobalView>,
    embedded: Option<server::net::Server>,
    /// The uniform numbers the server gave (1 on a fresh server; a reconnection to
    /// an rcssserver gets the next free one).
    defender_unum: u8,
    shooter_unum: u8,
    pub server_label: String,
    pub cycles: u64,
}

/// The embedded server's parameters for a scenario: synch mode, the referee kept with
/// the trainer, and halves too long to end during a run.
pub fn embedded_params() -> bridge::params::ServerParams {
    bridge::params::ServerParams {
        synch_mode: true,
        coach_w_referee: true,
        port: 0,
        coach_port: 0,
        olcoach_port: 0,
        // rcssserver's half_time is in seconds: 10^6 s = 10^7 cycles.
        half_time: 1_000_000,
        game_logging: false,
        text_logging: false,
        ..bridge::params::ServerParams::default()
    }
}

pub(crate) async fn until_think(
    conn: &mut Connection,
    who: &str,
    mut f: impl FnMut(&ServerMessage),
) -> Result<()> {
    loop {
        match conn.recv_within(Duration::from_secs(10)).await {
            Ok(ServerMessage::Think) => {
                f(&ServerMessage::Think);
                return Ok(());
            }
            Ok(m) => f(&m),
            Err(ConnectionError::Decode(e)) => {
                tracing::warn!(who, error = %e, "undecodable datagram, skipped")
            }
            Err(ConnectionError::Timeout { .. }) => {
                bail!("{who}: no (think) from the server for 10 s (is it in synch mode?)")
            }
            Err(e) => return Err(anyhow!("{who}: {e}")),
        }
    }
}

/// Keeps the hash of the server_param message (the dataset records which server
/// parameters made it).
pub(crate) fn note_params(hash: &mut String, m: &ServerMessage) {
    if let ServerMessage::ServerParam(_) = m {
        let mut buf = Vec::new();
        m.encode(&mut buf);
        *hash = learn::dataset::sha256_hex(&buf);
    }
}

/// The defender's state within one trial.
#[derive(Debug, Default)]
struct DefenderTrial {
    rest_dist: Option<f64>,
    moving_seen: u32,
    features: Option<Features>,
    turn_ang: Option<f64>,
    heading: Option<f64>,
}

enum Phase {
    Reset,
    Settle(u32),
    Flight(Judge, DefenderTrial),
}

impl Scenario {
    /// Connects the defender (left), the shooter (right) and the trainer.
    pub async fn start(target: Target, params: ScenarioParams) -> Result<Scenario> {
        let (embedded, player, trainer_addr, label) = match target {
            Target::Embedded { seed } => {
                let cfg = server::net::ServerConfig {
                    server: embedded_params(),
                    seed,
                    ..server::net::ServerConfig::default()
                };
                let s = server::net::Server::bind(cfg)
                    .await
                    .context("starting the embedded server")?;
                let (p, t, _) = s.ports();
                let ip = std::net::Ipv4Addr::LOCALHOST;
                (
                    Some(s),
                    SocketAddr::from((ip, p)),
                    SocketAddr::from((ip, t)),
                    "embedded".to_owned(),
                )
            }
            Target::Remote {
                player,
                trainer_port,
            } => (
                None,
                player,
                SocketAddr::new(player.ip(), trainer_port),
                player.to_string(),
            ),
        };
        let opts = ConnectOptions::default();
        let (defender, init) = Connection::player(player, DEFENDER, VERSION, false, opts.clone())
            .await
            .with_context(|| format!("connecting the defender to {player}"))?;
        if init.side != Side::Left {
            bail!(
                "the defender got the {} side: the server already has a left team (use a fresh server)",
                init.side.as_str()
            );
        }
        let (shooter, shooter_init) =
            Connection::player(player, SHOOTER, VERSION, false, opts.clone())
                .await
                .context("connecting the shooter")?;
        let mut trainer = Connection::trainer(trainer_addr, VERSION, opts)
            .await
            .with_context(|| format!("connecting the trainer to {trainer_addr}"))?;
        trainer.send_trainer(&TrainerCommand::Eye(true)).await?;
        trainer.send_trainer(&TrainerCommand::Ear(true)).await?;
        let mut world = WorldState::new(WorldConfig {
            team_name: DEFENDER.into(),
            goalie: false,
        });
        world.handle_init(init.side, init.unum.unwrap_or(1), init.play_mode);
        let mut sc = Scenario {
            trainer,
            shooter,
            defender,
            world,
            server_params_hash: String::new(),
            kickable_area: 0.0,
            params,
            mode: Mode::Stopped,
            view: None,
            embedded,
            defender_unum: init.unum.unwrap_or(1),
            shooter_unum: shooter_init.unum.unwrap_or(1),
            server_label: label,
            cycles: 0,
        };
        sc.sync().await?;
        Ok(sc)
    }

    /// Brings the three clients to the same think round. While the later ones were
    /// connecting, the server ran think rounds for the earlier ones (and waited out
    /// their missing `(done)`s), so their sockets hold stale `(think)`s: read
    /// everything there is, then answer once for all. From then on every client reads
    /// exactly one round per cycle (otherwise the defender would act on percepts one
    /// cycle old and answer the wrong round).
    async fn sync(&mut self) -> Result<()> {
        let quiet = Duration::from_millis(60);
        loop {
            match self.defender.recv_within(quiet).await {
                Ok(m) => {
                    note_params(&mut self.server_params_hash, &m);
                    self.world.handle_message(&m);
                }
                Err(ConnectionError::Timeout { .. }) => break,
                Err(ConnectionError::Decode(_)) => {}
                Err(e) => return Err(anyhow!("defender: {e}")),
            }
        }
        for (who, conn) in [
            ("shooter", &mut self.shooter),
            ("trainer", &mut self.trainer),
        ] {
            loop {
                match conn.recv_within(quiet).await {
                    Ok(_) | Err(ConnectionError::Decode(_)) => {}
                    Err(ConnectionError::Timeout { .. }) => break,
                    Err(e) => return Err(anyhow!("{who}: {e}")),
                }
            }
        }
        self.done_all().await
    }

    /// SHA-256 of the server_param message the defender received.
    pub fn server_params_hash(&self) -> &str {
        &self.server_params_hash
    }

    /// Reads one cycle's percepts of all three clients, up to their `(think)`.
    async fn read_cycle(&mut self) -> Result<()> {
        let world = &mut self.world;
        let hash = &mut self.server_params_hash;
        until_think(&mut self.defender, "defender", |m| {
            note_params(hash, m);
            match m {
                ServerMessage::See(s) => tracing::trace!(time = s.time, "defender see"),
                ServerMessage::SenseBody(b) => {
                    tracing::trace!(time = b.time, "defender sense_body")
                }
                ServerMessage::Think => tracing::trace!("defender think"),
                _ => {}
            }
            world.handle_message(m);
        })
        .await?;
        until_think(&mut self.shooter, "shooter", |_| {}).await?;
        let mode = &mut self.mode;
        let view = &mut self.view;
        let defender_unum = self.defender_unum;
        until_think(&mut self.trainer, "trainer", |m| match m {
            ServerMessage::HearRefereeTrainer { msg, .. } => match msg {
                RefereeMsg::Goal { side, .. } => {
                    *mode = Mode::Goal {
                        shooter_scored: *side == Side::Right,
                    }
                }
                RefereeMsg::PlayMode(PlayMode::PlayOn) => *mode = Mode::PlayOn,
                RefereeMsg::PlayMode(PlayMode::AfterGoalR) => {
                    *mode = Mode::Goal {
                        shooter_scored: true,
                    }
                }
                RefereeMsg::PlayMode(PlayMode::AfterGoalL) => {
                    *mode = Mode::Goal {
                        shooter_scored: false,
                    }
                }
                RefereeMsg::PlayMode(_) if !matches!(*mode, Mode::Goal { .. }) => {
                    *mode = Mode::Stopped
                }
                _ => {}
            },
            ServerMessage::SeeGlobal(g) => {
                tracing::trace!(time = g.time, "trainer see_global");
                let mut ball = None;
                let mut def = None;
                for o in &g.objects {
                    match o {
                        GlobalObject::Ball { pos, vel } => ball = Some((*pos, *vel)),
                        GlobalObject::Player(p)
                            if p.team.as_str() == DEFENDER && p.unum == defender_unum =>
                        {
                            def = Some(p.pos)
                        }
                        _ => {}
                    }
                }
                if let (Some((ball, ball_vel)), Some(defender)) = (ball, def) {
                    *view = Some(GlobalView {
                        ball,
                        ball_vel,
                        defender,
                    });
                }
            }
            _ => {}
        })
        .await?;
        self.cycles += 1;
        Ok(())
    }

    async fn done_all(&mut self) -> Result<()> {
        self.defender.done().await?;
        self.shooter.done().await?;
        self.trainer.send_trainer(&TrainerCommand::Done).await?;
        Ok(())
    }

    async fn reset(&mut self, shot: &Shot) -> Result<()> {
        let mv = |object: MoveObject, p: (f64, f64), dir: f64| {
            TrainerCommand::Move(TrainerMove {
                object,
                x: p.0,
                y: p.1,
                dir: Some(dir),
                vel: Some((0.0, 0.0)),
            })
        };
        let player = |team: &str, unum: u8| MoveObject::Player {
            team: team.into(),
            unum,
        };
        for c in [
            mv(MoveObject::Ball, shot.ball, 0.0),
            mv(
                player(SHOOTER, self.shooter_unum),
                shot.shooter,
                shot.shooter_body,
            ),
            mv(
                player(DEFENDER, self.defender_unum),
                shot.defender,
                shot.defender_body,
            ),
            TrainerCommand::Recover,
            TrainerCommand::ChangeMode(PlayMode::PlayOn),
        ] {
            self.trainer.send_trainer(&c).await?;
        }
        self.mode = Mode::PlayOn;
        Ok(())
    }

    /// Runs one trial per shot; `first_index` numbers them.
    pub async fn run(
        &mut self,
        shots: &[Shot],
        policy: &Policy,
        first_index: u64,
        progress: &ProgressBar,
    ) -> Result<Vec<Trial>> {
        let mut out = Vec::with_capacity(shots.len());
        let mut phase = Phase::Reset;
        let settle = self.params.settle_cycles.max(2);
        while out.len() < shots.len() {
            self.read_cycle().await?;
            if self.kickable_area == 0.0 {
                self.kickable_area = self.world.params().kickable_area(&self.world.me().ptype);
            }
            self.world.update_before_decision();
            let shot = shots[out.len()];
            let mut cmds = Commands::new();
            phase = match phase {
                Phase::Reset => {
                    self.reset(&shot).await?;
                    Phase::Settle(0)
                }
                Phase::Settle(n) => {
                    // Look straight at the ball at rest, seeing every cycle.
                    cmds.set_view(ViewWidth::Narrow);
                    let neck = self.world.me().neck;
                    if neck.abs() > 0.5 {
                        let _ = cmds.set_turn_neck(-neck);
                    }
                    if n + 1 >= settle {
                        self.shooter
                            .send_player(&[PlayerCommand::Kick {
                                power: shot.power,
                                dir: 0.0,
                            }])
                            .await?;
                        let d = DefenderTrial {
                            rest_dist: self.world.ball().map(|b| b.dist),
                            ..DefenderTrial::default()
                        };
                        Phase::Flight(Judge::new(self.kickable_area, self.params.max_cycles), d)
                    } else {
                        Phase::Settle(n + 1)
                    }
                }
                Phase::Flight(mut judge, mut d) => {
                    let Some(GlobalView {
                        ball,
                        ball_vel,
                        defender,
                    }) = self.view
                    else {
                        bail!("the trainer has no global view (is its eye on?)");
                    };
                    let obs = Observation {
                        ball,
                        ball_vel,
                        defender,
                        mode: self.mode,
                    };
                    match judge.observe(&obs) {
                        Some((outcome, reason)) => {
                            out.push(Trial {
                                index: first_index + out.len() as u64,
                                behaviour: policy.behaviour(),
                                outcome,
                                reason: reason.as_str().into(),
                                cycles: judge.cycles(),
                                shot,
                                features: d.features,
                                turn_ang: d.turn_ang,
                            });
                            progress.inc(1);
                            if out.len() < shots.len() {
                                self.reset(&shots[out.len()]).await?;
                            }
                            Phase::Settle(0)
                        }
                        None => {
                            self.defend(&mut d, &shot, policy, &mut cmds);
                            let w = &self.world;
                            tracing::debug!(
                                cycle = w.time(),
                                true_ball = ?ball,
                                true_me = ?defender,
                                ball = ?w.ball().map(|b| (b.pos.value, b.vel_or_zero(), b.pos.age)),
                                me = ?(w.me().pos, w.me().body),
                                rel = ?w.ball().and_then(|b| b.rel),
                                cmd = ?cmds.body(),
                                "defender"
                            );
                            Phase::Flight(judge, d)
                        }
                    }
                }
            };
            let list = cmds.to_player_commands();
            if !list.is_empty() {
                self.defender.send_player(&list).await?;
            }
            self.world.commands_sent(&cmds);
            self.done_all().await?;
        }
        Ok(out)
    }

    /// The defender's cycle in flight.
    fn defend(&self, d: &mut DefenderTrial, shot: &Shot, policy: &Policy, cmds: &mut Commands) {
        let w = &self.world;
        if d.heading.is_none() && d.moving_seen < self.params.decide_after.max(1) {
            let moving = match (w.ball(), d.rest_dist) {
                (Some(b), Some(rest)) => b.dist < rest - MOVING_MARGIN,
                _ => false,
            };
            if moving {
                d.moving_seen += 1;
            }
            if d.moving_seen < self.params.decide_after.max(1) {
                cmds.set_view(ViewWidth::Narrow);
                return;
            }
        }
        if d.features.is_none() && d.heading.is_none() {
            // The decision: F1 from my own world state.
            let f = f1(w);
            d.features = f;
            d.turn_ang = match (policy, f) {
                (Policy::Random, _) => Some(shot.random_turn),
                (Policy::Learned(h1), Some(f)) => Some(h1.output(&f.to_array())),
                (Policy::Learned(_), None) => Some(0.0),
                (Policy::Analytic, _) => None,
            };
            d.heading = Some(d.turn_ang.map_or(0.0, |a| heading_for(w, a)));
        }
        let body = match policy {
            Policy::Analytic => match Intercept::new().execute(w) {
                SkillOutcome::Act { body, .. } => Some(body),
                // Out of reach by the model: run straight at the ball.
                SkillOutcome::Unable(_) => match RunHeading::new(heading_for(w, 0.0)).execute(w) {
                    SkillOutcome::Act { body, .. } => Some(body),
                    _ => None,
                },
                SkillOutcome::Done => None,
            },
            _ => match RunHeading::new(d.heading.unwrap_or(0.0)).execute(w) {
                SkillOutcome::Act { body, .. } => Some(body),
                _ => None,
            },
        };
        if let Some(b) = body {
            let _ = cmds.set_body(b);
        }
        if let Err(e) = NeckControl::new().decide(w, cmds).apply(cmds) {
            tracing::debug!(error = %e, "neck command refused");
        }
    }

    /// Says goodbye and stops the embedded server.
    pub async fn finish(self) {
        let Scenario {
            trainer,
            shooter,
            defender,
            embedded,
            ..
        } = self;
        let _ = defender.bye().await;
        let _ = shooter.bye().await;
        let _ = trainer.bye().await;
        if let Some(s) = embedded {
            let _ = s.stop().await;
        }
    }
}
