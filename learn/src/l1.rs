//! L1, ball interception (Stone and Veloso, *Layered Learning*, Table 3).
//!
//! - F1 = {BallDist_t, BallAng_t, BallDist_t-1}: the ball's distance and its angle
//!   relative to the defender's body now, and its distance 250 ms (2.5 cycles) earlier,
//!   all from the defender's own world state. [`dist_250ms_ago`] interpolates the
//!   distances of the cycles 2 and 3 ago.
//! - O1 = {TurnAng}: the angle, relative to the ball's direction, to turn to before
//!   dashing (degrees, positive as rcssserver's angles: towards +y, clockwise on the
//!   monitor).
//! - T1: a stationary forward shoots at the goal; the defender in front of it acts
//!   randomly (turns to a random TurnAng, then dashes at full power) and the trials it
//!   stopped are the examples ([`Interception::training_set`]). Trials are labelled
//!   save, goal or miss by what the server reports ([`Judge`]).
//! - M1: a 3-4-1 sigmoid net ([`crate::mlp`]).
//! - h1: TurnAng from F1; the player's learned interception.
//!
//! The scenario's geometry ([`ScenarioParams`], [`Shot::sample`]) and the judging are
//! pure and seeded here; the command line runs them through the trainer port.

use serde::{Deserialize, Serialize};

use crate::dataset::{Column, Value};
use crate::layer::Layer;
use crate::rng::Rng;
use crate::stats::Proportion;

/// The shipped h1 (`learn/models/interception.json`; the README says the command that
/// made it), compiled in so `player --interception learned` needs no file.
pub const SHIPPED_MODEL: &str = include_str!("../models/interception.json");
pub const SHIPPED_MODEL_PATH: &str = "learn/models/interception.json";

/// The paper's Table 3: training examples and the save % (misses left out).
pub const PAPER_TABLE3: [(u32, f64); 8] = [
    (100, 63.0),
    (200, 80.0),
    (300, 86.0),
    (400, 86.0),
    (500, 89.0),
    (750, 91.0),
    (1000, 89.0),
    (4773, 90.0),
];

/// The layer.
#[derive(Debug, Clone, Copy)]
pub struct Interception;

/// F1's values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Features {
    /// Metres.
    pub ball_dist: f64,
    /// Degrees, relative to the body, (-180, 180].
    pub ball_ang: f64,
    /// The distance 250 ms earlier, metres.
    pub ball_dist_prev: f64,
}

impl Features {
    pub fn to_array(&self) -> [f64; 3] {
        [self.ball_dist, self.ball_ang, self.ball_dist_prev]
    }
}

/// BallDist 250 ms ago from the distances 2 and 3 cycles ago: the 100 ms cycle puts
/// 250 ms half way between them (the paper's server saw every 150 ms and its agents
/// kept the distance a fixed time back; ours see every cycle).
pub fn dist_250ms_ago(two_ago: f64, three_ago: f64) -> f64 {
    0.5 * (two_ago + three_ago)
}

/// A trial's label.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    /// The defender got the ball within its kickable area.
    Save,
    /// The referee gave the shooter's side a goal.
    Goal,
    /// Wide of the goal (the ball left the field, or stopped, without a save or goal).
    Miss,
}

impl Outcome {
    pub fn as_str(&self) -> &'static str {
        match self {
            Outcome::Save => "save",
            Outcome::Goal => "goal",
            Outcome::Miss => "miss",
        }
    }
    pub fn parse(s: &str) -> Option<Outcome> {
        match s {
            "save" => Some(Outcome::Save),
            "goal" => Some(Outcome::Goal),
            "miss" => Some(Outcome::Miss),
            _ => None,
        }
    }
}

/// What the defender does in a trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Behaviour {
    /// T1's: a random TurnAng, then full-power dashes.
    Random,
    /// h1's TurnAng, then full-power dashes.
    Learned,
    /// The analytic interception (re-planned every cycle).
    Analytic,
}

impl Behaviour {
    pub fn as_str(&self) -> &'static str {
        match self {
            Behaviour::Random => "random",
            Behaviour::Learned => "learned",
            Behaviour::Analytic => "analytic",
        }
    }
    pub fn parse(s: &str) -> Option<Behaviour> {
        match s {
            "random" => Some(Behaviour::Random),
            "learned" => Some(Behaviour::Learned),
            "analytic" => Some(Behaviour::Analytic),
            _ => None,
        }
    }
}

/// The scenario's bounds (absolute frame, metres and degrees; the defended goal is the
/// left one, at x = -52.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioParams {
    /// Shooter's distance from the goal centre.
    pub shooter_dist: (f64, f64),
    /// Shooter's angle off the goal's axis (0 = straight in front).
    pub shooter_angle: (f64, f64),
    /// Where on the goal line the shot is aimed (y); the posts are at +-7.01, so part
    /// of the shots are wide.
    pub aim_y: (f64, f64),
    /// Kick power (rcssserver `kick`, 0..max_power): with kick_power_rate 0.027 the
    /// ball leaves at 0.027 * power m/cycle.
    pub power: (f64, f64),
    /// The defender's distance in front of the goal line, on the line from the goal
    /// centre to the shooter.
    pub defender_depth: (f64, f64),
    /// The random TurnAng is uniform in [-this, this] (T1's random behaviour).
    pub random_turn: f64,
    /// Cycles between the reset and the kick (the defender localizes and sees the ball
    /// at rest).
    pub settle_cycles: u32,
    /// A trial still undecided this many cycles after the kick is a miss.
    pub max_cycles: u32,
    /// The defender decides after seeing the ball coming for this many cycles (F1's
    /// BallAng then shows the shot's direction: it faced the ball at rest).
    pub decide_after: u32,
}

impl Default for ScenarioParams {
    fn default() -> Self {
        ScenarioParams {
            shooter_dist: (20.0, 28.0),
            shooter_angle: (-30.0, 30.0),
            aim_y: (-9.0, 9.0),
            power: (75.0, 100.0),
            defender_depth: (4.0, 8.0),
            random_turn: 90.0,
            settle_cycles: 4,
            max_cycles: 40,
            decide_after: 2,
        }
    }
}

impl ScenarioParams {
    /// Checks the bounds before a run: every range finite and in order, the kick power
    /// within rcssserver's `[0, 100]`, the shooter beyond the defender, the counts
    /// sensible. The error names the field.
    pub fn check(&self) -> Result<(), String> {
        let range = |name: &str, (lo, hi): (f64, f64), min: f64, max: f64| {
            if !(lo.is_finite() && hi.is_finite()) || lo > hi || lo < min || hi > max {
                Err(format!(
                    "{name}: [{lo}, {hi}] (must be an ordered range within [{min}, {max}])"
                ))
            } else {
                Ok(())
            }
        };
        range("shooter_dist", self.shooter_dist, 1.0, 60.0)?;
        range("shooter_angle", self.shooter_angle, -80.0, 80.0)?;
        range("aim_y", self.aim_y, -34.0, 34.0)?;
        range("power", self.power, 0.0, 100.0)?;
        range("defender_depth", self.defender_depth, 0.0, 50.0)?;
        range("random_turn", (0.0, self.random_turn), 0.0, 180.0)?;
        if self.shooter_dist.0 < self.defender_depth.1 + 2.0 {
            return Err(format!(
                "shooter_dist: from {} m, not 2 m beyond the defender (defender_depth up to {} m)",
                self.shooter_dist.0, self.defender_depth.1
            ));
        }
        if self.settle_cycles < 2 {
            return Err(format!(
                "settle_cycles: {} (at least 2)",
                self.settle_cycles
            ));
        }
        if !(5..=1000).contains(&self.max_cycles) {
            return Err(format!("max_cycles: {} (5 to 1000)", self.max_cycles));
        }
        if !(1..=20).contains(&self.decide_after) {
            return Err(format!("decide_after: {} (1 to 20)", self.decide_after));
        }
        Ok(())
    }
}

/// The goal line and the goal's half width (rcssserver `goal_width` 14.02).
pub const GOAL_X: f64 = -52.5;
pub const GOAL_HALF_WIDTH: f64 = 7.01;

/// One shot's set-up: where everyone stands and how the ball is kicked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shot {
    pub shooter: (f64, f64),
    /// The shooter's body direction (degrees): straight at the aim point.
    pub shooter_body: f64,
    /// Where the ball is put (in front of the shooter, inside its kickable area).
    pub ball: (f64, f64),
    pub aim_y: f64,
    pub power: f64,
    pub defender: (f64, f64),
    /// The defender's body direction: facing the ball.
    pub defender_body: f64,
    /// The random TurnAng drawn for this shot (used only by the random behaviour).
    pub random_turn: f64,
}

fn deg_of(dx: f64, dy: f64) -> f64 {
    dy.atan2(dx).to_degrees()
}

impl Shot {
    /// A shot within `p`'s bounds; the ball 0.5 m in front of the shooter (player_size
    /// 0.3 + ball_size 0.085 + a little: a full-strength kick, rcssserver `Player::kick`
    /// loses 25% of the power per kickable_margin of distance).
    pub fn sample(p: &ScenarioParams, rng: &mut Rng) -> Shot {
        let r = rng.uniform(p.shooter_dist.0, p.shooter_dist.1);
        let phi = rng
            .uniform(p.shooter_angle.0, p.shooter_angle.1)
            .to_radians();
        let shooter = (GOAL_X + r * phi.cos(), r * phi.sin());
        let aim_y = rng.uniform(p.aim_y.0, p.aim_y.1);
        let power = rng.uniform(p.power.0, p.power.1);
        let depth = rng.uniform(p.defender_depth.0, p.defender_depth.1);
        let random_turn = rng.uniform(-p.random_turn, p.random_turn);
        let body = deg_of(GOAL_X - shooter.0, aim_y - shooter.1);
        let b = body.to_radians();
        let ball = (shooter.0 + 0.5 * b.cos(), shooter.1 + 0.5 * b.sin());
        let defender = (GOAL_X + depth * phi.cos(), depth * phi.sin());
        let defender_body = deg_of(ball.0 - defender.0, ball.1 - defender.1);
        Shot {
            shooter,
            shooter_body: body,
            ball,
            aim_y,
            power,
            defender,
            defender_body,
            random_turn,
        }
    }

    /// The shot list of a run: shot `i` of stream `stream` is the same whatever else
    /// the run does (test shots stay the same when the training set grows).
    pub fn list(p: &ScenarioParams, seed: u64, stream: u64, n: usize) -> Vec<Shot> {
        let mut rng = Rng::stream(seed, stream);
        (0..n).map(|_| Shot::sample(p, &mut rng)).collect()
    }
}

/// The play mode as far as a trial cares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    PlayOn,
    /// The referee's goal, for the shooter's side (`true`) or the defender's.
    Goal {
        shooter_scored: bool,
    },
    /// Any other mode (the ball out: goal kick, corner, kick-in, ...).
    Stopped,
}

/// What the trainer sees in one cycle (the server's truth: see_global and the referee).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    pub ball: (f64, f64),
    pub ball_vel: (f64, f64),
    pub defender: (f64, f64),
    pub mode: Mode,
}

/// Labels one trial from the cycles after the kick.
#[derive(Debug, Clone)]
pub struct Judge {
    /// The defender's kickable area (player_size + ball_size + kickable_margin).
    pub kickable_area: f64,
    pub max_cycles: u32,
    cycles: u32,
}

/// Why a trial ended as it did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reason {
    Kickable,
    Goal,
    OwnGoal,
    Out,
    Stopped,
    Timeout,
}

impl Reason {
    pub fn as_str(&self) -> &'static str {
        match self {
            Reason::Kickable => "kickable",
            Reason::Goal => "goal",
            Reason::OwnGoal => "own_goal",
            Reason::Out => "out",
            Reason::Stopped => "stopped",
            Reason::Timeout => "timeout",
        }
    }
}

impl Judge {
    pub fn new(kickable_area: f64, max_cycles: u32) -> Judge {
        Judge {
            kickable_area,
            max_cycles,
            cycles: 0,
        }
    }

    /// The cycles observed since the kick.
    pub fn cycles(&self) -> u32 {
        self.cycles
    }

    /// Feeds the observation of one cycle after the kick; `Some` once the trial is
    /// decided. The referee's word comes first (a goal, the ball out), then the
    /// defender's reach, then the ball coming to rest or the time limit.
    pub fn observe(&mut self, o: &Observation) -> Option<(Outcome, Reason)> {
        self.cycles += 1;
        match o.mode {
            Mode::Goal {
                shooter_scored: true,
            } => return Some((Outcome::Goal, Reason::Goal)),
            // Into the shooter's own goal, or any other side's: not on target here.
            Mode::Goal {
                shooter_scored: false,
            } => return Some((Outcome::Miss, Reason::OwnGoal)),
            Mode::Stopped => return Some((Outcome::Miss, Reason::Out)),
            Mode::PlayOn => {}
        }
        let dx = o.ball.0 - o.defender.0;
        let dy = o.ball.1 - o.defender.1;
        if (dx * dx + dy * dy).sqrt() <= self.kickable_area {
            return Some((Outcome::Save, Reason::Kickable));
        }
        let speed = (o.ball_vel.0 * o.ball_vel.0 + o.ball_vel.1 * o.ball_vel.1).sqrt();
        if self.cycles > 2 && speed < 0.05 {
            return Some((Outcome::Miss, Reason::Stopped));
        }
        if self.cycles >= self.max_cycles {
            return Some((Outcome::Miss, Reason::Timeout));
        }
        None
    }
}

/// One trial, as a dataset row.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    pub index: u64,
    pub behaviour: Behaviour,
    pub outcome: Outcome,
    pub reason: String,
    /// Cycles from the kick to the decision.
    pub cycles: u32,
    pub shot: Shot,
    /// F1 at the defender's decision (`None`: it never had them).
    pub features: Option<Features>,
    /// The TurnAng it used (random or h1's; `None` for the analytic one).
    pub turn_ang: Option<f64>,
}

impl Trial {
    /// The dataset's columns.
    pub fn columns() -> Vec<Column> {
        let mut c = vec![
            Column::number("trial"),
            Column::text("behaviour"),
            Column::text("outcome"),
            Column::text("reason"),
            Column::number("cycles"),
        ];
        for n in [
            "shooter_x",
            "shooter_y",
            "aim_y",
            "power",
            "defender_x",
            "defender_y",
        ] {
            c.push(Column::number(n));
        }
        for n in Interception::FEATURES.iter().chain(Interception::OUTPUTS) {
            c.push(Column::number(n));
        }
        c
    }

    pub fn to_row(&self) -> Vec<Value> {
        let opt = |v: Option<f64>| v.map_or(Value::Missing, Value::Num);
        let f = self.features;
        vec![
            Value::Num(self.index as f64),
            Value::Text(self.behaviour.as_str().into()),
            Value::Text(self.outcome.as_str().into()),
            Value::Text(self.reason.clone()),
            Value::Num(f64::from(self.cycles)),
            Value::Num(self.shot.shooter.0),
            Value::Num(self.shot.shooter.1),
            Value::Num(self.shot.aim_y),
            Value::Num(self.shot.power),
            Value::Num(self.shot.defender.0),
            Value::Num(self.shot.defender.1),
            opt(f.map(|f| f.ball_dist)),
            opt(f.map(|f| f.ball_ang)),
            opt(f.map(|f| f.ball_dist_prev)),
            opt(self.turn_ang),
        ]
    }

    /// Reads a row written by [`Trial::to_row`] (`line` names it in errors); the shot's
    /// derived fields (bodies, ball spot) are not stored and come back as 0.
    pub fn from_row(row: &[Value], line: usize) -> Result<Trial, String> {
        let cols = Trial::columns();
        if row.len() != cols.len() {
            return Err(format!(
                "line {line}: {} cells, expected {}",
                row.len(),
                cols.len()
            ));
        }
        let num = |i: usize| {
            row[i]
                .num()
                .ok_or_else(|| format!("line {line}: column {}: missing", cols[i].name))
        };
        let opt = |i: usize| row[i].num();
        let text = |i: usize| row[i].text().unwrap_or("");
        let behaviour = Behaviour::parse(text(1)).ok_or_else(|| {
            format!(
                "line {line}: column behaviour: {:?} is not random, learned or analytic",
                text(1)
            )
        })?;
        let outcome = Outcome::parse(text(2)).ok_or_else(|| {
            format!(
                "line {line}: column outcome: {:?} is not save, goal or miss",
                text(2)
            )
        })?;
        let features = match (opt(11), opt(12), opt(13)) {
            (Some(a), Some(b), Some(c)) => Some(Features {
                ball_dist: a,
                ball_ang: b,
                ball_dist_prev: c,
            }),
            (None, None, None) => None,
            _ => return Err(format!("line {line}: F1 is partly missing")),
        };
        let cycles = num(4)?;
        if !(0.0..=1e6).contains(&cycles) {
            return Err(format!("line {line}: column cycles: {cycles}"));
        }
        Ok(Trial {
            index: num(0)? as u64,
            behaviour,
            outcome,
            reason: text(3).to_owned(),
            cycles: cycles as u32,
            shot: Shot {
                shooter: (num(5)?, num(6)?),
                shooter_body: 0.0,
                ball: (0.0, 0.0),
                aim_y: num(7)?,
                power: num(8)?,
                defender: (num(9)?, num(10)?),
                defender_body: 0.0,
                random_turn: opt(14).unwrap_or(0.0),
            },
            features,
            turn_ang: opt(14),
        })
    }
}

impl Layer for Interception {
    const NAME: &'static str = "interception";
    const FEATURES: &'static [&'static str] = &["ball_dist", "ball_ang", "ball_dist_prev"];
    const OUTPUTS: &'static [&'static str] = &["turn_ang"];
    type Example = Trial;

    /// The saves, with their features and the TurnAng that worked (the paper trains on
    /// the defender's successful random actions), each followed by its mirror image.
    ///
    /// The mirror is ours: a save seen from the other side of my body's axis is a
    /// save too, with BallAng and TurnAng negated and the distances the same. The
    /// physics is symmetric under that reflection (rcssserver's noise is uniform about
    /// zero and its quantization rounds to the nearest step), and the goal does not
    /// enter the label (a save is the ball coming kickable). So every save is two
    /// examples of one function; h1 sees each and learns it odd in BallAng. With k
    /// saves it trains on 2k rows.
    fn training_set(examples: &[Trial]) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        for t in examples {
            if let Some((f, a)) = t.example() {
                xs.push(f.to_array().to_vec());
                ys.push(vec![a]);
                xs.push(vec![f.ball_dist, -f.ball_ang, f.ball_dist_prev]);
                ys.push(vec![-a]);
            }
        }
        (xs, ys)
    }

    /// The saves with features: the paper's training examples (each is two rows).
    fn example_count(examples: &[Trial]) -> usize {
        examples.iter().filter(|t| t.is_example()).count()
    }
}

impl Trial {
    /// The features and the TurnAng of a save: one training example.
    pub fn example(&self) -> Option<(Features, f64)> {
        match (self.outcome, self.features, self.turn_ang) {
            (Outcome::Save, Some(f), Some(a)) => Some((f, a)),
            _ => None,
        }
    }

    /// Whether this trial is one training example ([`Trial::example`]).
    pub fn is_example(&self) -> bool {
        self.example().is_some()
    }
}

/// The tally of a set of trials.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tally {
    pub saves: u64,
    pub goals: u64,
    pub misses: u64,
}

impl Tally {
    pub fn of<'a>(trials: impl IntoIterator<Item = &'a Trial>) -> Tally {
        let mut t = Tally::default();
        for x in trials {
            t.add(x.outcome);
        }
        t
    }
    pub fn add(&mut self, o: Outcome) {
        match o {
            Outcome::Save => self.saves += 1,
            Outcome::Goal => self.goals += 1,
            Outcome::Miss => self.misses += 1,
        }
    }
    pub fn total(&self) -> u64 {
        self.saves + self.goals + self.misses
    }
    /// Saves of all shots.
    pub fn saves_pct(&self) -> Proportion {
        Proportion::new(self.saves, self.total())
    }
    /// Goals of all shots.
    pub fn goals_pct(&self) -> Proportion {
        Proportion::new(self.goals, self.total())
    }
    /// The paper's measure: saves / (saves + goals), misses left out.
    pub fn saves_of_on_target(&self) -> Proportion {
        Proportion::new(self.saves, self.saves + self.goals)
    }
}

/// The machine-readable line of one Table 3 row.
pub fn table3_line(examples: u64, t: &Tally, method: Behaviour) -> String {
    format!(
        "TABLE3 examples={examples} saves={:.1}% goals={:.1}% saves_of_on_target={:.1}% method={}",
        t.saves_pct().percent(),
        t.goals_pct().percent(),
        t.saves_of_on_target().percent(),
        method.as_str()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(ball: (f64, f64), vel: (f64, f64), defender: (f64, f64), mode: Mode) -> Observation {
        Observation {
            ball,
            ball_vel: vel,
            defender,
            mode,
        }
    }

    #[test]
    fn a_stopped_shot_is_a_save() {
        let mut j = Judge::new(1.085, 40);
        let d = (-46.0, 0.0);
        assert_eq!(
            j.observe(&obs((-40.0, 0.0), (-2.0, 0.0), d, Mode::PlayOn)),
            None
        );
        assert_eq!(
            j.observe(&obs((-43.0, 0.5), (-1.9, 0.0), d, Mode::PlayOn)),
            None
        );
        assert_eq!(
            j.observe(&obs((-45.2, 0.6), (-1.8, 0.0), d, Mode::PlayOn)),
            Some((Outcome::Save, Reason::Kickable))
        );
    }

    #[test]
    fn a_shot_in_is_a_goal_and_one_wide_a_miss() {
        let d = (-46.0, 0.0);
        let mut j = Judge::new(1.085, 40);
        assert_eq!(
            j.observe(&obs((-44.0, 3.0), (-2.0, 0.3), d, Mode::PlayOn)),
            None
        );
        // The ball went past the defender, 3 m to the side: no save on the way in.
        assert_eq!(
            j.observe(&obs(
                (-52.6, 4.0),
                (-1.8, 0.3),
                d,
                Mode::Goal {
                    shooter_scored: true
                }
            )),
            Some((Outcome::Goal, Reason::Goal))
        );
        let mut j = Judge::new(1.085, 40);
        assert_eq!(
            j.observe(&obs((-52.6, 9.0), (-1.8, 0.3), d, Mode::Stopped)),
            Some((Outcome::Miss, Reason::Out))
        );
        // The referee's goal wins over a ball that happens to be near the defender.
        let mut j = Judge::new(1.085, 40);
        assert_eq!(
            j.observe(&obs(
                (-52.6, 0.0),
                (-1.0, 0.0),
                (-52.0, 0.0),
                Mode::Goal {
                    shooter_scored: true
                }
            )),
            Some((Outcome::Goal, Reason::Goal))
        );
    }

    #[test]
    fn a_ball_at_rest_or_too_long_is_a_miss() {
        let d = (-46.0, 0.0);
        let mut j = Judge::new(1.085, 40);
        for _ in 0..2 {
            assert_eq!(
                j.observe(&obs((-30.0, 0.0), (0.0, 0.0), d, Mode::PlayOn)),
                None
            );
        }
        assert_eq!(
            j.observe(&obs((-30.0, 0.0), (0.01, 0.0), d, Mode::PlayOn)),
            Some((Outcome::Miss, Reason::Stopped))
        );
        let mut j = Judge::new(1.085, 3);
        j.observe(&obs((-30.0, 0.0), (1.0, 0.0), d, Mode::PlayOn));
        j.observe(&obs((-29.0, 0.0), (1.0, 0.0), d, Mode::PlayOn));
        assert_eq!(
            j.observe(&obs((-28.0, 0.0), (1.0, 0.0), d, Mode::PlayOn)),
            Some((Outcome::Miss, Reason::Timeout))
        );
    }

    #[test]
    fn scenario_bounds_are_checked_by_field() {
        assert_eq!(ScenarioParams::default().check(), Ok(()));
        let bad = |p: ScenarioParams, field: &str| {
            let e = p.check().unwrap_err();
            assert!(e.starts_with(field), "{e}");
        };
        bad(
            ScenarioParams {
                power: (50.0, 120.0),
                ..Default::default()
            },
            "power",
        );
        bad(
            ScenarioParams {
                aim_y: (3.0, -3.0),
                ..Default::default()
            },
            "aim_y",
        );
        bad(
            ScenarioParams {
                shooter_dist: (f64::NAN, 20.0),
                ..Default::default()
            },
            "shooter_dist",
        );
        bad(
            ScenarioParams {
                shooter_dist: (6.0, 20.0),
                ..Default::default()
            },
            "shooter_dist",
        );
        bad(
            ScenarioParams {
                decide_after: 0,
                ..Default::default()
            },
            "decide_after",
        );
    }

    #[test]
    fn shots_stay_in_bounds_and_face_each_other() {
        let p = ScenarioParams::default();
        for s in Shot::list(&p, 3, 1, 500) {
            let r = ((s.shooter.0 - GOAL_X).powi(2) + s.shooter.1.powi(2)).sqrt();
            assert!(r >= p.shooter_dist.0 - 1e-9 && r <= p.shooter_dist.1 + 1e-9);
            assert!(s.power >= p.power.0 && s.power <= p.power.1);
            assert!(s.random_turn.abs() <= p.random_turn);
            // The defender faces the ball, between it and the goal.
            let to_ball = deg_of(s.ball.0 - s.defender.0, s.ball.1 - s.defender.1);
            assert!((to_ball - s.defender_body).abs() < 1e-9);
            assert!(s.defender.0 > GOAL_X && s.defender.0 < s.shooter.0);
            // The shooter faces its aim point on the goal line.
            let to_aim = deg_of(GOAL_X - s.shooter.0, s.aim_y - s.shooter.1);
            assert!((to_aim - s.shooter_body).abs() < 1e-9);
        }
        // The same seed and stream, the same shots; another stream, others.
        assert_eq!(Shot::list(&p, 3, 1, 5), Shot::list(&p, 3, 1, 5));
        assert_ne!(Shot::list(&p, 3, 1, 5), Shot::list(&p, 3, 2, 5));
    }

    #[test]
    fn trials_round_trip_as_rows_and_saves_train() {
        let p = ScenarioParams::default();
        let shot = Shot::list(&p, 1, 1, 1)[0];
        let t = Trial {
            index: 4,
            behaviour: Behaviour::Random,
            outcome: Outcome::Save,
            reason: "kickable".into(),
            cycles: 7,
            shot,
            features: Some(Features {
                ball_dist: 12.5,
                ball_ang: -3.0,
                ball_dist_prev: 17.25,
            }),
            turn_ang: Some(shot.random_turn),
        };
        let back = Trial::from_row(&t.to_row(), 2).unwrap();
        assert_eq!(back.features, t.features);
        assert_eq!(back.turn_ang, t.turn_ang);
        assert_eq!(back.shot.shooter, t.shot.shooter);
        assert_eq!(back.outcome, Outcome::Save);
        let goal = Trial {
            outcome: Outcome::Goal,
            ..t.clone()
        };
        let (xs, ys) = Interception::training_set(&[t.clone(), goal]);
        // The save and its mirror image; the goal is left out.
        assert_eq!(xs, vec![vec![12.5, -3.0, 17.25], vec![12.5, 3.0, 17.25]]);
        assert_eq!(ys, vec![vec![shot.random_turn], vec![-shot.random_turn]]);
        let mut row = t.to_row();
        row[2] = Value::Text("maybe".into());
        assert!(
            Trial::from_row(&row, 9)
                .unwrap_err()
                .contains("line 9: column outcome")
        );
    }

    #[test]
    fn table3_line_reads_as_the_issue_says() {
        let t = Tally {
            saves: 90,
            goals: 10,
            misses: 25,
        };
        assert_eq!(
            table3_line(750, &t, Behaviour::Learned),
            "TABLE3 examples=750 saves=72.0% goals=8.0% saves_of_on_target=90.0% method=learned"
        );
        assert_eq!(dist_250ms_ago(10.0, 12.0), 11.0);
    }
}
