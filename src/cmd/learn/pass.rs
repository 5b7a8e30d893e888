//! L2's training and test scenario through the trainer port: a passer, its teammates
//! (the candidate receivers), the opponents and the trainer, each its own rcssserver
//! client over UDP, in synch mode, on the plumbing of L1's scenario
//! ([`super::scenario`]: the same server start, think rounds and parameter hash).
//!
//! Per trial the trainer moves the ball to the passer's feet, the passer (facing +x,
//! wide view) and everyone else (facing the ball) to their places, `recover`s them and
//! sets `play_on`. After `settle_cycles` the passer reads its own world state, a
//! chooser picks the receiver among its teammates (random, h2, or the analytic
//! `best_pass`), F2 of that pass is recorded, and the passer kicks at the receiver as
//! it believes it placed. Then the receivers and the opponents intercept, each from
//! its own world state: with h1 (the paper's set-up: one heading chosen once it has
//! seen the ball coming, then run) or with the analytic interception, re-planned every
//! cycle (for comparison). [`learn::l2::PassJudge`] labels the trial from the trainer's
//! `see_global` and the referee, and the next trial starts in the same cycle.

use std::time::Duration;

use agents::skills::intercept::Intercept;
use agents::skills::learned::{H1, RunHeading, f1, heading_for};
use agents::skills::pass_eval::{PASS_POWER, analytic_choice, learned_choice, pass_view};
use agents::skills::{NeckControl, Outcome as SkillOutcome, Skill};
use agents::world::geom::{dir_deg, norm_deg};
use agents::world::{Commands, Vec2, WorldConfig, WorldState};
use anyhow::{Context, Result, anyhow, bail};
use bridge::coach::{MoveObject, TrainerMove};
use bridge::connection::{ConnectOptions, Connection, ConnectionError};
use bridge::see::GlobalObject;
use bridge::types::{PlayMode, RefereeMsg, Side, ViewWidth};
use bridge::{PlayerCommand, ServerMessage, TrainerCommand};
use indicatif::ProgressBar;
use learn::l2::{
    Chooser, Mode, N_FEATURES, PassJudge, PassObservation, PassParams, PassSetup, PassTrial, f2,
};
use std::sync::Arc;

use super::scenario::{Target, VERSION, note_params, until_think};

pub const PASSERS: &str = "Passer";
pub const OPPONENTS: &str = "Opponent";

/// The ball counts as moving once it is this much further from where it lay (metres).
const MOVING_MARGIN: f64 = 0.5;

/// How the receivers and the opponents intercept.
#[derive(Clone)]
pub enum Interceptor {
    /// h1 (the paper's).
    Learned(H1),
    /// The analytic interception.
    Analytic,
}

/// Who picks the receiver.
#[derive(Clone)]
pub enum PassChooser {
    Random,
    Tree(Arc<learn::l2::H2>),
    Analytic,
}

impl PassChooser {
    pub fn kind(&self) -> Chooser {
        match self {
            PassChooser::Random => Chooser::Random,
            PassChooser::Tree(_) => Chooser::Tree,
            PassChooser::Analytic => Chooser::Analytic,
        }
    }
}

/// The embedded server's parameters: L1's (synch mode, the referee with the trainer,
/// long halves) without offside: the trainer places receivers anywhere, and an offside
/// call would end a pass the scenario means to judge.
pub fn embedded_params() -> bridge::params::ServerParams {
    bridge::params::ServerParams {
        use_offside: false,
        ..super::scenario::embedded_params()
    }
}

/// One player client and its world state.
struct Client {
    conn: Connection,
    world: WorldState,
    unum: u8,
    /// Within a trial: the ball's distance at rest, cycles seen moving, the heading.
    rest_dist: Option<f64>,
    moving_seen: u32,
    heading: Option<f64>,
}

impl Client {
    async fn connect(
        addr: std::net::SocketAddr,
        team: &str,
        side: Side,
        opts: &ConnectOptions,
    ) -> Result<Client> {
        let (conn, init) = Connection::player(addr, team, VERSION, false, opts.clone())
            .await
            .with_context(|| format!("connecting a {team} player to {addr}"))?;
        if init.side != side {
            bail!(
                "a {team} player got the {} side: the server already has teams (use a fresh server)",
                init.side.as_str()
            );
        }
        let mut world = WorldState::new(WorldConfig {
            team_name: team.into(),
            goalie: false,
        });
        let unum = init.unum.unwrap_or(1);
        world.handle_init(init.side, unum, init.play_mode);
        Ok(Client {
            conn,
            world,
            unum,
            rest_dist: None,
            moving_seen: 0,
            heading: None,
        })
    }

    async fn read(&mut self, who: &str, hash: &mut String) -> Result<()> {
        let world = &mut self.world;
        until_think(&mut self.conn, who, |m| {
            note_params(hash, m);
            world.handle_message(m);
        })
        .await?;
        self.world.update_before_decision();
        Ok(())
    }

    /// A fresh trial: looking straight ahead, narrow view (a see every cycle).
    fn settle(&mut self, cmds: &mut Commands, view: ViewWidth) {
        cmds.set_view(view);
        let neck = self.world.me().neck;
        if neck.abs() > 0.5 {
            let _ = cmds.set_turn_neck(-neck);
        }
        // The ball at rest, as last seen before the kick.
        self.rest_dist = self.world.ball().map(|b| b.dist);
        self.moving_seen = 0;
        self.heading = None;
    }

    /// The interceptor's cycle in flight (L1's defender's, for any direction of the
    /// ball).
    fn intercept(&mut self, how: &Interceptor, decide_after: u32, cmds: &mut Commands) {
        let w = &self.world;
        if self.rest_dist.is_none() {
            self.rest_dist = w.ball().map(|b| b.dist);
        }
        let body = match how {
            Interceptor::Analytic => match Intercept::new().execute(w) {
                SkillOutcome::Act { body, .. } => Some(body),
                SkillOutcome::Unable(_) => match RunHeading::new(heading_for(w, 0.0)).execute(w) {
                    SkillOutcome::Act { body, .. } => Some(body),
                    _ => None,
                },
                SkillOutcome::Done => None,
            },
            Interceptor::Learned(h1) => {
                if self.heading.is_none() {
                    let moved = match (w.ball(), self.rest_dist) {
                        (Some(b), Some(rest)) => (b.dist - rest).abs() > MOVING_MARGIN,
                        _ => false,
                    };
                    if moved {
                        self.moving_seen += 1;
                    }
                    if self.moving_seen >= decide_after.max(1) {
                        let turn = f1(w).map_or(0.0, |f| h1.output(&f.to_array()));
                        self.heading = Some(heading_for(w, turn));
                    }
                }
                self.heading
                    .and_then(|h| match RunHeading::new(h).execute(w) {
                        SkillOutcome::Act { body, .. } => Some(body),
                        _ => None,
                    })
            }
        };
        if let Some(b) = body {
            let _ = cmds.set_body(b);
        }
        if let Err(e) = NeckControl::new().decide(w, cmds).apply(cmds) {
            tracing::debug!(error = %e, "neck command refused");
        }
    }

    async fn send(&mut self, cmds: &Commands) -> Result<()> {
        let list = cmds.to_player_commands();
        if !list.is_empty() {
            self.conn.send_player(&list).await?;
        }
        self.world.commands_sent(cmds);
        Ok(())
    }
}

/// What the trainer last saw.
#[derive(Debug, Clone, Default)]
struct GlobalView {
    ball: (f64, f64),
    ball_vel: (f64, f64),
    /// By uniform number.
    passers: Vec<(u8, (f64, f64))>,
    opponents: Vec<(u8, (f64, f64))>,
}

enum Phase {
    Reset,
    Settle(u32),
    Flight(PassJudge, PassTrial),
}

/// The clients and the embedded server when there is one.
pub struct PassScenario {
    trainer: Connection,
    passer: Client,
    mates: Vec<Client>,
    opps: Vec<Client>,
    server_params_hash: String,
    kickable_area: f64,
    params: PassParams,
    mode: Mode,
    view: Option<GlobalView>,
    embedded: Option<server::net::Server>,
    pub server_label: String,
    pub cycles: u64,
}

impl PassScenario {
    pub async fn start(target: Target, params: PassParams) -> Result<PassScenario> {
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
                    std::net::SocketAddr::from((ip, p)),
                    std::net::SocketAddr::from((ip, t)),
                    "embedded".to_owned(),
                )
            }
            Target::Remote {
                player,
                trainer_port,
            } => (
                None,
                player,
                std::net::SocketAddr::new(player.ip(), trainer_port),
                player.to_string(),
            ),
        };
        let opts = ConnectOptions::default();
        let passer = Client::connect(player, PASSERS, Side::Left, &opts).await?;
        let mut mates = Vec::new();
        for _ in 0..params.teammates {
            mates.push(Client::connect(player, PASSERS, Side::Left, &opts).await?);
        }
        let mut opps = Vec::new();
        for _ in 0..params.opponents {
            opps.push(Client::connect(player, OPPONENTS, Side::Right, &opts).await?);
        }
        let mut trainer = Connection::trainer(trainer_addr, VERSION, opts)
            .await
            .with_context(|| format!("connecting the trainer to {trainer_addr}"))?;
        trainer.send_trainer(&TrainerCommand::Eye(true)).await?;
        trainer.send_trainer(&TrainerCommand::Ear(true)).await?;
        let mut sc = PassScenario {
            trainer,
            passer,
            mates,
            opps,
            server_params_hash: String::new(),
            kickable_area: 0.0,
            params,
            mode: Mode::Stopped,
            view: None,
            embedded,
            server_label: label,
            cycles: 0,
        };
        sc.sync().await?;
        Ok(sc)
    }

    /// As L1's: drain what the earlier clients got while the later ones connected,
    /// then answer once for all, so every client reads one round per cycle.
    async fn sync(&mut self) -> Result<()> {
        let quiet = Duration::from_millis(60);
        let hash = &mut self.server_params_hash;
        for c in std::iter::once(&mut self.passer)
            .chain(self.mates.iter_mut())
            .chain(self.opps.iter_mut())
        {
            loop {
                match c.conn.recv_within(quiet).await {
                    Ok(m) => {
                        note_params(hash, &m);
                        c.world.handle_message(&m);
                    }
                    Err(ConnectionError::Timeout { .. }) => break,
                    Err(ConnectionError::Decode(_)) => {}
                    Err(e) => return Err(anyhow!("player: {e}")),
                }
            }
        }
        loop {
            match self.trainer.recv_within(quiet).await {
                Ok(_) | Err(ConnectionError::Decode(_)) => {}
                Err(ConnectionError::Timeout { .. }) => break,
                Err(e) => return Err(anyhow!("trainer: {e}")),
            }
        }
        self.done_all().await
    }

    pub fn server_params_hash(&self) -> &str {
        &self.server_params_hash
    }

    async fn done_all(&mut self) -> Result<()> {
        self.passer.conn.done().await?;
        for c in self.mates.iter_mut().chain(self.opps.iter_mut()) {
            c.conn.done().await?;
        }
        self.trainer.send_trainer(&TrainerCommand::Done).await?;
        Ok(())
    }

    async fn read_cycle(&mut self) -> Result<()> {
        let hash = &mut self.server_params_hash;
        self.passer.read("passer", hash).await?;
        for c in self.mates.iter_mut() {
            c.read("receiver", hash).await?;
        }
        for c in self.opps.iter_mut() {
            c.read("opponent", hash).await?;
        }
        let mode = &mut self.mode;
        let view = &mut self.view;
        until_think(&mut self.trainer, "trainer", |m| match m {
            ServerMessage::HearRefereeTrainer { msg, .. } => match msg {
                RefereeMsg::PlayMode(PlayMode::PlayOn) => *mode = Mode::PlayOn,
                RefereeMsg::PlayMode(_) | RefereeMsg::Goal { .. } => *mode = Mode::Stopped,
                _ => {}
            },
            ServerMessage::SeeGlobal(g) => {
                let mut v = GlobalView::default();
                let mut ball = false;
                for o in &g.objects {
                    match o {
                        GlobalObject::Ball { pos, vel } => {
                            v.ball = *pos;
                            v.ball_vel = *vel;
                            ball = true;
                        }
                        GlobalObject::Player(p) if p.team.as_str() == PASSERS => {
                            v.passers.push((p.unum, p.pos))
                        }
                        GlobalObject::Player(p) if p.team.as_str() == OPPONENTS => {
                            v.opponents.push((p.unum, p.pos))
                        }
                        _ => {}
                    }
                }
                if ball {
                    *view = Some(v);
                }
            }
            _ => {}
        })
        .await?;
        self.cycles += 1;
        Ok(())
    }

    async fn reset(&mut self, s: &PassSetup) -> Result<()> {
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
        let ball = s.ball();
        let facing = |p: (f64, f64)| dir_deg(Vec2::new(ball.0 - p.0, ball.1 - p.1));
        let mut cmds = vec![
            mv(MoveObject::Ball, ball, 0.0),
            mv(player(PASSERS, self.passer.unum), s.passer, 0.0),
        ];
        for (c, p) in self.mates.iter().zip(&s.teammates) {
            cmds.push(mv(player(PASSERS, c.unum), *p, facing(*p)));
        }
        for (c, p) in self.opps.iter().zip(&s.opponents) {
            cmds.push(mv(player(OPPONENTS, c.unum), *p, facing(*p)));
        }
        cmds.push(TrainerCommand::Recover);
        cmds.push(TrainerCommand::ChangeMode(PlayMode::PlayOn));
        for c in &cmds {
            self.trainer.send_trainer(c).await?;
        }
        self.mode = Mode::PlayOn;
        Ok(())
    }

    /// The passer's decision: the receiver (an index into the set-up's teammates),
    /// F2 of that pass, the tree's O2 when there is a tree, and the kick.
    fn decide(
        &self,
        s: &PassSetup,
        chooser: &PassChooser,
        tree: Option<&learn::l2::H2>,
    ) -> (usize, Option<Vec<f64>>, Option<f64>, PlayerCommand) {
        let w = &self.passer.world;
        let unums: Vec<u8> = self.mates.iter().map(|c| c.unum).collect();
        let pick = match chooser {
            PassChooser::Random => Some(unums[s.random_pick]),
            PassChooser::Tree(h2) => learned_choice(w, h2, Some(&unums)).map(|(u, _)| u),
            PassChooser::Analytic => analytic_choice(w, Some(&unums)),
        };
        // Nobody seen to choose from: the random pick (the passer must pass).
        let unum = pick.unwrap_or(unums[s.random_pick]);
        let k = unums
            .iter()
            .position(|&u| u == unum)
            .unwrap_or(s.random_pick);
        let (view, vu) = pass_view(w);
        let features = vu.iter().position(|&u| u == Some(unum)).map(|i| {
            let mut x = [0.0; N_FEATURES];
            f2(&view, i, PASS_POWER, &mut x);
            x.to_vec()
        });
        let o2 = match (tree, &features) {
            (Some(h), Some(x)) => {
                let xs: [f64; N_FEATURES] =
                    x.as_slice().try_into().unwrap_or([f64::NAN; N_FEATURES]);
                let (c, conf) = h.tree().classify_known(&xs);
                Some(learn::l2::o2(c, conf))
            }
            _ => None,
        };
        // Kick at the receiver where I believe it is (the truth only if I never saw it).
        let me = w.me();
        let target = w
            .teammate(unum)
            .map(|t| t.pos.value)
            .unwrap_or_else(|| Vec2::new(s.teammates[k].0, s.teammates[k].1));
        let dir = norm_deg(dir_deg(target - me.pos) - me.body);
        (
            k,
            features,
            o2,
            PlayerCommand::Kick {
                power: self.params.power,
                dir,
            },
        )
    }

    /// Runs one trial per set-up; `first_index` numbers them. `tree`, when given, is
    /// asked for O2 of every chosen pass (Table 4's bins).
    pub async fn run(
        &mut self,
        setups: &[PassSetup],
        chooser: &PassChooser,
        how: &Interceptor,
        first_index: u64,
        progress: &ProgressBar,
    ) -> Result<Vec<PassTrial>> {
        let tree = match chooser {
            PassChooser::Tree(h) => Some(h.clone()),
            _ => None,
        };
        let mut out = Vec::with_capacity(setups.len());
        let mut phase = Phase::Reset;
        let settle = self.params.settle_cycles.max(3);
        let n_clients = 1 + self.mates.len() + self.opps.len();
        while out.len() < setups.len() {
            self.read_cycle().await?;
            if self.kickable_area == 0.0 {
                let w = &self.passer.world;
                self.kickable_area = w.params().kickable_area(&w.me().ptype);
            }
            let s = &setups[out.len()];
            let mut cmds: Vec<Commands> = (0..n_clients).map(|_| Commands::new()).collect();
            phase = match phase {
                Phase::Reset => {
                    let s = s.clone();
                    self.reset(&s).await?;
                    Phase::Settle(0)
                }
                Phase::Settle(n) => {
                    self.passer.settle(&mut cmds[0], ViewWidth::Wide);
                    for (i, c) in self
                        .mates
                        .iter_mut()
                        .chain(self.opps.iter_mut())
                        .enumerate()
                    {
                        c.settle(&mut cmds[i + 1], ViewWidth::Narrow);
                    }
                    if n + 1 >= settle {
                        let (k, features, o2, kick) = self.decide(s, chooser, tree.as_deref());
                        self.passer.conn.send_player(&[kick]).await?;
                        let trial = PassTrial {
                            index: first_index + out.len() as u64,
                            chooser: chooser.kind(),
                            receiver: k,
                            outcome: learn::l2::Outcome::Miss,
                            reason: String::new(),
                            cycles: 0,
                            setup: s.clone(),
                            features,
                            o2,
                        };
                        Phase::Flight(
                            PassJudge::new(self.kickable_area, self.params.max_cycles),
                            trial,
                        )
                    } else {
                        Phase::Settle(n + 1)
                    }
                }
                Phase::Flight(mut judge, mut trial) => {
                    let Some(v) = self.view.clone() else {
                        bail!("the trainer has no global view (is its eye on?)");
                    };
                    let passer_unum = self.passer.unum;
                    let mates: Vec<(f64, f64)> = v
                        .passers
                        .iter()
                        .filter(|(u, _)| *u != passer_unum)
                        .map(|x| x.1)
                        .collect();
                    let opps: Vec<(f64, f64)> = v.opponents.iter().map(|x| x.1).collect();
                    let obs = PassObservation {
                        ball: v.ball,
                        ball_vel: v.ball_vel,
                        teammates: &mates,
                        opponents: &opps,
                        mode: self.mode,
                    };
                    match judge.observe(&obs) {
                        Some((outcome, reason)) => {
                            trial.outcome = outcome;
                            trial.reason = reason.as_str().into();
                            trial.cycles = judge.cycles();
                            out.push(trial);
                            progress.inc(1);
                            if out.len() < setups.len() {
                                let next = setups[out.len()].clone();
                                self.reset(&next).await?;
                            }
                            Phase::Settle(0)
                        }
                        None => {
                            let after = self.params.decide_after;
                            for (i, c) in self
                                .mates
                                .iter_mut()
                                .chain(self.opps.iter_mut())
                                .enumerate()
                            {
                                c.intercept(how, after, &mut cmds[i + 1]);
                            }
                            Phase::Flight(judge, trial)
                        }
                    }
                }
            };
            self.passer.send(&cmds[0]).await?;
            for (i, c) in self
                .mates
                .iter_mut()
                .chain(self.opps.iter_mut())
                .enumerate()
            {
                c.send(&cmds[i + 1]).await?;
            }
            self.done_all().await?;
        }
        Ok(out)
    }

    pub async fn finish(self) {
        let PassScenario {
            trainer,
            passer,
            mates,
            opps,
            embedded,
            ..
        } = self;
        let _ = passer.conn.bye().await;
        for c in mates.into_iter().chain(opps) {
            let _ = c.conn.bye().await;
        }
        let _ = trainer.bye().await;
        if let Some(s) = embedded {
            let _ = s.stop().await;
        }
    }
}
