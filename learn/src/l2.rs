//! L2, pass evaluation (Stone and Veloso, *Layered Learning*, Table 4; Stone and
//! Veloso, "Using decision tree confidence factors for multiagent control", 1998).
//!
//! - F2: 174 continuous and ordinal features of a candidate pass, from the passer's own
//!   world state ([`PassView`], [`f2`]): where the passer and the receiver are, the
//!   nearest opponents to the receiver and to the passing lane and the nearest other
//!   teammates (each by seven relative measures), and counts of opponents and
//!   teammates within distances, cones and lanes. The papers' own list is not
//!   recoverable here; this set is designed in its spirit and every feature is named
//!   and described in [`FEATURES`] and [`f2`]. A player not seen is a missing value
//!   (C4.5 handles it by fractional cases).
//! - O2 ∈ [−1, 1]: the tree's predicted class with its leaf confidence: success `+c`,
//!   failure `−c` (c in (0, 1]), miss `0` ([`o2`]).
//! - T2: a passer kicks to one of its teammates, chosen at random, among opponents,
//!   all placed at random in the region of the paper's Figure 1 ([`PassParams`]); the
//!   receivers and the opponents intercept with h1 (L1). A trial is a success when a
//!   teammate gets the ball, a failure when an opponent does, a miss when nobody does
//!   ([`PassJudge`], from what the server reports).
//! - M2: C4.5 with its default parameters ([`crate::c45`]).
//! - h2: the tree; the passer passes to the candidate with the highest O2 and must pass
//!   even when all are predicted failures ([`choose`]).

use serde::{Deserialize, Serialize};

use crate::c45::{Attribute, Case, Table, Tree};
use crate::dataset::{Column, Value};
use crate::rng::Rng;
use crate::stats::Proportion;
use crate::tree_model::{TreeExpect, TreeModel, TreeModelError};

/// The layer's name in datasets and model files.
pub const NAME: &str = "pass";
/// F2's width.
pub const N_FEATURES: usize = 174;
/// O2's classes, in the tree's class order.
pub const CLASSES: [&str; 3] = ["success", "failure", "miss"];

/// The shipped tree (`learn/models/pass.json`; the README says the command that made
/// it), compiled in so the player's learned pass evaluation needs no file.
pub const SHIPPED_MODEL: &str = include_str!("../models/pass.json");
pub const SHIPPED_MODEL_PATH: &str = "learn/models/pass.json";

/// The paper's Table 4: overall, then by the chosen pass's confidence (bin low, high,
/// n, success %, failure %, miss %).
pub const PAPER_OVERALL: (f64, f64, f64) = (65.0, 26.0, 8.0);
pub const PAPER_BINS: [(f64, f64, u32, f64, f64, f64); 3] = [
    (0.8, 0.9, 1050, 79.0, 15.0, 5.0),
    (0.7, 0.8, 3485, 63.0, 29.0, 8.0),
    (0.6, 0.7, 185, 58.0, 31.0, 10.0),
];

/// A trial's label.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    /// A teammate got the ball within its kickable area first.
    Success,
    /// An opponent did.
    Failure,
    /// Nobody did (the ball went out, stopped, or the time ran out).
    Miss,
}

impl Outcome {
    pub fn as_str(&self) -> &'static str {
        CLASSES[self.index()]
    }
    pub fn index(&self) -> usize {
        match self {
            Outcome::Success => 0,
            Outcome::Failure => 1,
            Outcome::Miss => 2,
        }
    }
    pub fn parse(s: &str) -> Option<Outcome> {
        match s {
            "success" => Some(Outcome::Success),
            "failure" => Some(Outcome::Failure),
            "miss" => Some(Outcome::Miss),
            _ => None,
        }
    }
}

/// Who picks the receiver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Chooser {
    /// T2's: a teammate at random.
    Random,
    /// h2: the highest O2.
    Tree,
    /// The player's analytic `best_pass` (the safest by the path margin when it finds
    /// no safe pass: it must pass).
    Analytic,
}

impl Chooser {
    pub fn as_str(&self) -> &'static str {
        match self {
            Chooser::Random => "random",
            Chooser::Tree => "tree",
            Chooser::Analytic => "analytic",
        }
    }
    pub fn parse(s: &str) -> Option<Chooser> {
        match s {
            "random" => Some(Chooser::Random),
            "tree" => Some(Chooser::Tree),
            "analytic" => Some(Chooser::Analytic),
            _ => None,
        }
    }
}

/// The scenario's bounds (the passer's own frame: its team attacks +x; metres,
/// degrees). The region is our reading of the paper's Figure 1: the passer at the
/// edge of a fan it faces, teammates and opponents at random in the fan, within the
/// distance where the passer still sees uniform numbers (rcssserver `unum_far_length`
/// 20 m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PassParams {
    /// The passer's x and y (it faces +x, the ball at its feet).
    pub passer_x: (f64, f64),
    pub passer_y: (f64, f64),
    /// Teammates (the candidate receivers) and opponents.
    pub teammates: u32,
    pub opponents: u32,
    /// Everyone's distance from the passer.
    pub dist: (f64, f64),
    /// Everyone's direction from the passer, off its body.
    pub angle: (f64, f64),
    /// The kick's power (rcssserver `kick`, 0..100).
    pub power: f64,
    /// Cycles from the reset to the kick (the passer sees everyone, wide view).
    pub settle_cycles: u32,
    /// A trial still undecided this many cycles after the kick is a miss.
    pub max_cycles: u32,
    /// The interceptors decide after seeing the ball move for this many cycles.
    pub decide_after: u32,
}

impl Default for PassParams {
    fn default() -> Self {
        PassParams {
            passer_x: (-20.0, -10.0),
            passer_y: (-8.0, 8.0),
            teammates: 3,
            opponents: 6,
            dist: (5.0, 18.0),
            angle: (-40.0, 40.0),
            power: 70.0,
            settle_cycles: 5,
            max_cycles: 40,
            decide_after: 2,
        }
    }
}

impl PassParams {
    /// Checks the bounds before a run; the error names the field.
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
        range("passer_x", self.passer_x, -50.0, 50.0)?;
        range("passer_y", self.passer_y, -30.0, 30.0)?;
        range("dist", self.dist, 2.0, 40.0)?;
        range("angle", self.angle, -90.0, 90.0)?;
        if !(1..=10).contains(&self.teammates) {
            return Err(format!("teammates: {} (1 to 10)", self.teammates));
        }
        if self.opponents > 11 {
            return Err(format!("opponents: {} (0 to 11)", self.opponents));
        }
        if !(self.power.is_finite() && self.power > 0.0 && self.power <= 100.0) {
            return Err(format!("power: {} (0 to 100)", self.power));
        }
        if !(3..=50).contains(&self.settle_cycles) {
            return Err(format!("settle_cycles: {} (3 to 50)", self.settle_cycles));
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

/// One trial's set-up.
#[derive(Debug, Clone, PartialEq)]
pub struct PassSetup {
    pub passer: (f64, f64),
    pub teammates: Vec<(f64, f64)>,
    pub opponents: Vec<(f64, f64)>,
    /// The random chooser's pick (an index into `teammates`).
    pub random_pick: usize,
}

/// The ball's spot in front of the passer (player_size 0.3 + ball_size 0.085 + a
/// little, straight ahead: a full-strength kick).
pub const BALL_AHEAD: f64 = 0.5;

impl PassSetup {
    /// Players at least 2 m apart (a new one is redrawn, up to 50 times).
    pub fn sample(p: &PassParams, rng: &mut Rng) -> PassSetup {
        let passer = (
            rng.uniform(p.passer_x.0, p.passer_x.1),
            rng.uniform(p.passer_y.0, p.passer_y.1),
        );
        let mut placed: Vec<(f64, f64)> = Vec::new();
        let n = (p.teammates + p.opponents) as usize;
        while placed.len() < n {
            let mut spot = (0.0, 0.0);
            for _ in 0..50 {
                let r = rng.uniform(p.dist.0, p.dist.1);
                let a = rng.uniform(p.angle.0, p.angle.1).to_radians();
                spot = (passer.0 + r * a.cos(), passer.1 + r * a.sin());
                if placed.iter().all(|q| dist(*q, spot) >= 2.0) {
                    break;
                }
            }
            placed.push(spot);
        }
        let opponents = placed.split_off(p.teammates as usize);
        let random_pick = rng.below(p.teammates as usize);
        PassSetup {
            passer,
            teammates: placed,
            opponents,
            random_pick,
        }
    }

    pub fn ball(&self) -> (f64, f64) {
        (self.passer.0 + BALL_AHEAD, self.passer.1)
    }

    /// The trial list of a run (stream `stream` of `seed`).
    pub fn list(p: &PassParams, seed: u64, stream: u64, n: usize) -> Vec<PassSetup> {
        let mut rng = Rng::stream(seed, stream);
        (0..n).map(|_| PassSetup::sample(p, &mut rng)).collect()
    }
}

fn dist(a: (f64, f64), b: (f64, f64)) -> f64 {
    ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt()
}

/// The play mode as far as a trial cares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    PlayOn,
    /// Anything else (the ball out, a goal).
    Stopped,
}

/// What the trainer sees in one cycle after the kick.
#[derive(Debug, Clone, PartialEq)]
pub struct PassObservation<'a> {
    pub ball: (f64, f64),
    pub ball_vel: (f64, f64),
    /// The passer's teammates (not the passer) and the opponents.
    pub teammates: &'a [(f64, f64)],
    pub opponents: &'a [(f64, f64)],
    pub mode: Mode,
}

/// Why a trial ended as it did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reason {
    Teammate,
    Opponent,
    Out,
    Stopped,
    Timeout,
}

impl Reason {
    pub fn as_str(&self) -> &'static str {
        match self {
            Reason::Teammate => "teammate",
            Reason::Opponent => "opponent",
            Reason::Out => "out",
            Reason::Stopped => "stopped",
            Reason::Timeout => "timeout",
        }
    }
}

/// Labels a pass from the cycles after the kick.
#[derive(Debug, Clone)]
pub struct PassJudge {
    pub kickable_area: f64,
    pub max_cycles: u32,
    cycles: u32,
}

impl PassJudge {
    pub fn new(kickable_area: f64, max_cycles: u32) -> PassJudge {
        PassJudge {
            kickable_area,
            max_cycles,
            cycles: 0,
        }
    }

    pub fn cycles(&self) -> u32 {
        self.cycles
    }

    /// One cycle's observation; `Some` once decided. The referee first (the ball out),
    /// then whoever has the ball in reach (the nearer side if both do), then the ball
    /// at rest (nobody near it: nobody will get it before the time runs out) or the
    /// time limit.
    pub fn observe(&mut self, o: &PassObservation<'_>) -> Option<(Outcome, Reason)> {
        self.cycles += 1;
        if o.mode == Mode::Stopped {
            return Some((Outcome::Miss, Reason::Out));
        }
        let near = |ps: &[(f64, f64)]| {
            ps.iter()
                .map(|p| dist(*p, o.ball))
                .fold(f64::INFINITY, f64::min)
        };
        let (m, t) = (near(o.teammates), near(o.opponents));
        if m <= self.kickable_area || t <= self.kickable_area {
            return Some(if m <= t {
                (Outcome::Success, Reason::Teammate)
            } else {
                (Outcome::Failure, Reason::Opponent)
            });
        }
        let speed = (o.ball_vel.0.powi(2) + o.ball_vel.1.powi(2)).sqrt();
        if self.cycles > 2 && speed < 0.05 && m.min(t) > 10.0 {
            return Some((Outcome::Miss, Reason::Stopped));
        }
        if self.cycles >= self.max_cycles {
            return Some((Outcome::Miss, Reason::Timeout));
        }
        None
    }
}

/// A player the passer knows of: where (its own team's frame: attacking +x) and how
/// many cycles since it was seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Known {
    pub pos: (f64, f64),
    pub age: f64,
}

/// The passer's view of the field: all F2 is computed from.
#[derive(Debug, Clone, PartialEq)]
pub struct PassView {
    pub passer: (f64, f64),
    /// The passer's body direction (degrees, the same frame).
    pub body: f64,
    pub teammates: Vec<Known>,
    pub opponents: Vec<Known>,
}

/// The seven measures of one player X relative to the pass P→R.
const PER_PLAYER: [&str; 7] = ["dist_r", "dist_p", "ang_p", "ang_r", "along", "lane", "age"];
const RADII: [f64; 8] = [2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0];
const CONES: [f64; 10] = [5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0, 90.0];
const FRONT: [f64; 6] = [10.0, 20.0, 30.0, 45.0, 60.0, 90.0];
const LANES: [f64; 8] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0];
const MATE_CONES: [f64; 4] = [10.0, 20.0, 30.0, 45.0];
const OPP_SLOTS: usize = 5;
const MATE_SLOTS: usize = 3;

/// F2's names, in order (174). Built once: see [`f2`] for each one's meaning.
pub fn feature_names() -> Vec<String> {
    let mut v: Vec<String> = [
        "pass_dist",
        "pass_ang_body",
        "pass_dir",
        "receiver_age",
        "passer_x",
        "passer_y",
        "receiver_x",
        "receiver_y",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for (group, slots) in [
        ("opp_near_r", OPP_SLOTS),
        ("opp_near_lane", OPP_SLOTS),
        ("mate_near_r", MATE_SLOTS),
    ] {
        for k in 1..=slots {
            for m in PER_PLAYER {
                v.push(format!("{group}{k}_{m}"));
            }
        }
    }
    let num = |x: f64| format!("{x}");
    for r in RADII {
        v.push(format!("opp_within_r_{}", num(r)));
    }
    for r in RADII {
        v.push(format!("mate_within_r_{}", num(r)));
    }
    for r in RADII {
        v.push(format!("opp_within_p_{}", num(r)));
    }
    for a in CONES {
        v.push(format!("opp_cone_{}", num(a)));
    }
    for a in CONES {
        v.push(format!("opp_cone_long_{}", num(a)));
    }
    for a in FRONT {
        v.push(format!("opp_front_r_{}", num(a)));
    }
    for w in LANES {
        v.push(format!("opp_lane_{}", num(w)));
    }
    for a in MATE_CONES {
        v.push(format!("mate_cone_{}", num(a)));
    }
    for s in [
        "opp_seen",
        "mate_seen",
        "opp_reach_first",
        "path_margin",
        "min_opp_dist_r",
        "mean_opp_dist_r",
        "min_opp_dist_p",
        "min_opp_abs_ang_p",
        "min_opp_lane",
        "min_mate_dist_r",
        "receiver_rank",
        "clear_left",
        "clear_right",
    ] {
        v.push(s.to_owned());
    }
    v
}

/// One player's seven measures relative to the pass from `p` to `r`:
/// - `dist_r`, `dist_p`: its distance to the receiver and to the passer;
/// - `ang_p`: the signed angle at the passer from the pass line to it (degrees);
/// - `ang_r`: the angle at the receiver between the passer and it (0 = straight
///   between them);
/// - `along`: its projection on the pass as a fraction of the pass (0 at the passer,
///   1 at the receiver);
/// - `lane`: its distance to the pass segment;
/// - `age`: cycles since the passer saw it.
#[derive(Debug, Clone, Copy)]
struct Rel {
    dist_r: f64,
    dist_p: f64,
    ang_p: f64,
    ang_r: f64,
    along: f64,
    lane: f64,
    age: f64,
}

impl Rel {
    fn of(p: (f64, f64), r: (f64, f64), x: &Known) -> Rel {
        let (ux, uy) = (r.0 - p.0, r.1 - p.1);
        let len = (ux * ux + uy * uy).sqrt().max(1e-9);
        let (dx, dy) = (x.pos.0 - p.0, x.pos.1 - p.1);
        let along = (dx * ux + dy * uy) / (len * len);
        let cross = (ux * dy - uy * dx) / len;
        let t = along.clamp(0.0, 1.0);
        let lane = dist((p.0 + t * ux, p.1 + t * uy), x.pos);
        let (rx, ry) = (x.pos.0 - r.0, x.pos.1 - r.1);
        let dist_r = (rx * rx + ry * ry).sqrt();
        let ang_r = if dist_r < 1e-9 {
            0.0
        } else {
            let c = (-(ux * rx + uy * ry) / (len * dist_r)).clamp(-1.0, 1.0);
            c.acos().to_degrees()
        };
        Rel {
            dist_r,
            dist_p: (dx * dx + dy * dy).sqrt(),
            ang_p: cross.atan2(along * len).to_degrees(),
            ang_r,
            along,
            lane,
            age: x.age,
        }
    }

    fn put(&self, out: &mut [f64]) {
        out[..7].copy_from_slice(&[
            self.dist_r,
            self.dist_p,
            self.ang_p,
            self.ang_r,
            self.along,
            self.lane,
            self.age,
        ]);
    }
}

fn norm_deg(a: f64) -> f64 {
    let mut a = a % 360.0;
    if a > 180.0 {
        a -= 360.0;
    } else if a <= -180.0 {
        a += 360.0;
    }
    a
}

/// The ball's travel at the kick's speed: rcssserver `ball_decay` 0.94 and
/// `kick_power_rate` 0.027 (`ball_speed_max` 3), for the analytic-like counts.
const BALL_DECAY: f64 = 0.94;
const KICK_POWER_RATE: f64 = 0.027;
/// An opponent's reach per cycle (`player_speed_max` 1.05, less for the turn) and its
/// kickable area (1.085 m).
const OPP_SPEED: f64 = 1.0;
const KICKABLE: f64 = 1.085;

/// F2 for a pass to `view.teammates[receiver]`, into `out` (174 values; missing ones
/// NaN, for the tree's unknown). No allocation. The features, in order:
/// - the pass (8): its length, its direction off the passer's body and in the field,
///   the receiver's age, the passer's and the receiver's x and y;
/// - the 5 opponents nearest the receiver, the 5 nearest the pass lane, the 3 other
///   teammates nearest the receiver: 7 measures each (see `Rel`), missing when fewer
///   are known;
/// - counts (ordinal): opponents within 2..20 m of the receiver, teammates within
///   2..20 m of it, opponents within 2..20 m of the passer; opponents in the cone from
///   the passer along the pass (half angle 5..90°) no further than the receiver, and
///   no further than 5 m beyond it; opponents in front of the receiver (on the
///   passer's side, within 10..90° of the line back to the passer, nearer than the
///   passer); opponents in the lane (within 1..10 m of the pass segment, between the
///   two); other teammates in the pass cone (10..45°, to 5 m beyond);
/// - the numbers of opponents and teammates known; how many opponents could reach the
///   ball's path before it (kicked at `power`, the ball slowing by 0.94 a cycle; an
///   opponent covers 1 m a cycle after one cycle's reaction and reaches 1.085 m), and
///   the best such margin in cycles (the analytic evaluation's core, as a feature);
/// - summaries: the nearest opponent's distance to the receiver and their mean; the
///   nearest opponent to the passer; the smallest |angle| of an opponent off the pass;
///   the narrowest lane distance; the nearest other teammate to the receiver; the
///   receiver's rank by distance among the teammates (1 = nearest); the clear angle
///   to the left and to the right of the pass (the smallest positive and negative
///   `ang_p` of an opponent no further than 5 m beyond the receiver).
pub fn f2(view: &PassView, receiver: usize, power: f64, out: &mut [f64; N_FEATURES]) {
    let mut lazy = LazyF2::new(view, receiver, power);
    lazy.all();
    *out = lazy.out;
}

/// F2's index layout: where each group of features starts (see [`f2`]).
const AT_OPP_NEAR_R: usize = 8;
const AT_OPP_NEAR_LANE: usize = AT_OPP_NEAR_R + 7 * OPP_SLOTS;
const AT_MATE_NEAR_R: usize = AT_OPP_NEAR_LANE + 7 * OPP_SLOTS;
const AT_COUNTS: usize = AT_MATE_NEAR_R + 7 * MATE_SLOTS;
const N_COUNTS: usize =
    3 * RADII.len() + 2 * CONES.len() + FRONT.len() + LANES.len() + MATE_CONES.len();
const AT_KNOWN: usize = AT_COUNTS + N_COUNTS;
const AT_PATH: usize = AT_KNOWN + 2;
const AT_SUMMARY: usize = AT_PATH + 2;
const _: () = assert!(AT_SUMMARY + 9 == N_FEATURES);

/// The groups F2 is computed by (each at most once per candidate).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Group {
    Pass,
    OppNearR,
    OppNearLane,
    MateNearR,
    /// The counts of opponents (most of the counts).
    OppCounts,
    /// The counts of other teammates (within radii of the receiver, in the cones).
    MateCounts,
    Known,
    Path,
    /// The summaries but the nearest other teammate's distance.
    Summary,
    MateSummary,
}

impl Group {
    const ALL: [Group; 10] = [
        Group::Pass,
        Group::OppNearR,
        Group::OppNearLane,
        Group::MateNearR,
        Group::OppCounts,
        Group::MateCounts,
        Group::Known,
        Group::Path,
        Group::Summary,
        Group::MateSummary,
    ];

    fn of(i: usize) -> Group {
        match i {
            _ if i < AT_OPP_NEAR_R => Group::Pass,
            _ if i < AT_OPP_NEAR_LANE => Group::OppNearR,
            _ if i < AT_MATE_NEAR_R => Group::OppNearLane,
            _ if i < AT_COUNTS => Group::MateNearR,
            _ if i < AT_KNOWN => match i - AT_COUNTS {
                8..16 | 58.. => Group::MateCounts,
                _ => Group::OppCounts,
            },
            _ if i < AT_PATH => Group::Known,
            _ if i < AT_SUMMARY => Group::Path,
            _ if i == AT_SUMMARY + 5 => Group::MateSummary,
            _ => Group::Summary,
        }
    }

    fn bit(self) -> u16 {
        1 << self as u16
    }
}

const NO_REL: Rel = Rel {
    dist_r: 0.0,
    dist_p: 0.0,
    ang_p: 0.0,
    ang_r: 0.0,
    along: 0.0,
    lane: 0.0,
    age: 0.0,
};

/// F2 of one candidate pass, computed a group at a time as the tree's walk asks for
/// its values: a walk tests a dozen or so of the 174, and the costly groups (the
/// relative measures of every player, the ball's path) are only computed when a test
/// reads them. Every value is the one [`f2`] gives (it is this, with every group
/// computed), so the tree's verdict is the same.
struct LazyF2<'a> {
    view: &'a PassView,
    receiver: usize,
    power: f64,
    /// The receiver is known (without it every feature is missing).
    valid: bool,
    p: (f64, f64),
    r: (f64, f64),
    d: f64,
    out: [f64; N_FEATURES],
    done: u16,
    opp: [Rel; 11],
    n_opp: Option<usize>,
    mates: [Rel; 11],
    n_mates: Option<usize>,
}

impl<'a> LazyF2<'a> {
    fn new(view: &'a PassView, receiver: usize, power: f64) -> LazyF2<'a> {
        let rk = view.teammates.get(receiver);
        let p = view.passer;
        let r = rk.map_or(p, |k| k.pos);
        LazyF2 {
            view,
            receiver,
            power,
            valid: rk.is_some(),
            p,
            r,
            d: dist(p, r),
            out: [f64::NAN; N_FEATURES],
            done: 0,
            opp: [NO_REL; 11],
            n_opp: None,
            mates: [NO_REL; 11],
            n_mates: None,
        }
    }

    /// Feature `i` (NaN when missing).
    fn get(&mut self, i: usize) -> f64 {
        if i >= N_FEATURES {
            return f64::NAN;
        }
        self.ensure(Group::of(i));
        self.out[i]
    }

    fn all(&mut self) {
        for g in Group::ALL {
            self.ensure(g);
        }
    }

    fn ensure(&mut self, g: Group) {
        if !self.valid || self.done & g.bit() != 0 {
            return;
        }
        self.done |= g.bit();
        match g {
            Group::Pass => self.pass(),
            Group::OppNearR => {
                let n = self.opps();
                nearest(
                    &self.opp[..n],
                    |x| x.dist_r,
                    OPP_SLOTS,
                    &mut self.out[AT_OPP_NEAR_R..],
                );
            }
            Group::OppNearLane => {
                let n = self.opps();
                nearest(
                    &self.opp[..n],
                    |x| x.lane,
                    OPP_SLOTS,
                    &mut self.out[AT_OPP_NEAR_LANE..],
                );
            }
            Group::MateNearR => {
                let n = self.mates();
                nearest(
                    &self.mates[..n],
                    |x| x.dist_r,
                    MATE_SLOTS,
                    &mut self.out[AT_MATE_NEAR_R..],
                );
            }
            Group::OppCounts => self.opp_counts(),
            Group::MateCounts => self.mate_counts(),
            Group::Known => {
                self.out[AT_KNOWN] = self.view.opponents.len().min(11) as f64;
                self.out[AT_KNOWN + 1] = self.view.teammates.len() as f64;
            }
            Group::Path => self.path(),
            Group::Summary => self.summary(),
            Group::MateSummary => {
                let n = self.mates();
                let m = self.mates[..n]
                    .iter()
                    .map(|x| x.dist_r)
                    .fold(f64::INFINITY, f64::min);
                self.out[AT_SUMMARY + 5] = if m.is_finite() { m } else { f64::NAN };
            }
        }
    }

    /// The relative measures of the opponents (at most 11: a stack array), once.
    fn opps(&mut self) -> usize {
        if let Some(n) = self.n_opp {
            return n;
        }
        let n = self.view.opponents.len().min(11);
        for (k, o) in self.view.opponents.iter().take(11).enumerate() {
            self.opp[k] = Rel::of(self.p, self.r, o);
        }
        self.n_opp = Some(n);
        n
    }

    /// The same for the other teammates, once.
    fn mates(&mut self) -> usize {
        if let Some(n) = self.n_mates {
            return n;
        }
        let mut n = 0;
        for (k, t) in self.view.teammates.iter().enumerate() {
            if k != self.receiver && n < 11 {
                self.mates[n] = Rel::of(self.p, self.r, t);
                n += 1;
            }
        }
        self.n_mates = Some(n);
        n
    }

    fn pass(&mut self) {
        let (p, r) = (self.p, self.r);
        let dir = (r.1 - p.1).atan2(r.0 - p.0).to_degrees();
        let age = self.view.teammates[self.receiver].age;
        self.out[..AT_OPP_NEAR_R].copy_from_slice(&[
            self.d,
            norm_deg(dir - self.view.body),
            dir,
            age,
            p.0,
            p.1,
            r.0,
            r.1,
        ]);
    }

    /// The counts of opponents, in one pass over them: within radii of the receiver
    /// and of the passer, in the cones along the pass (to the receiver, to 5 m
    /// beyond), in front of the receiver, in the lanes.
    fn opp_counts(&mut self) {
        let n_opp = self.opps();
        let d = self.d;
        let counts = &mut self.out[AT_COUNTS..AT_KNOWN];
        for k in (0..8).chain(16..58) {
            counts[k] = 0.0;
        }
        for x in &self.opp[..n_opp] {
            for (k, rad) in RADII.iter().enumerate() {
                if x.dist_r <= *rad {
                    counts[k] += 1.0;
                }
                if x.dist_p <= *rad {
                    counts[16 + k] += 1.0;
                }
            }
            let a = x.ang_p.abs();
            for (k, c) in CONES.iter().enumerate() {
                if a <= *c && x.dist_p <= d {
                    counts[24 + k] += 1.0;
                }
                if a <= *c && x.dist_p <= d + 5.0 {
                    counts[34 + k] += 1.0;
                }
            }
            for (k, c) in FRONT.iter().enumerate() {
                if x.ang_r <= *c && x.dist_r <= d {
                    counts[44 + k] += 1.0;
                }
            }
            let inside = (0.0..=1.0).contains(&x.along);
            for (k, w) in LANES.iter().enumerate() {
                if inside && x.lane <= *w {
                    counts[50 + k] += 1.0;
                }
            }
        }
    }

    /// The counts of other teammates: within radii of the receiver, in the pass
    /// cones (to 5 m beyond it).
    fn mate_counts(&mut self) {
        let n_mates = self.mates();
        let d = self.d;
        let counts = &mut self.out[AT_COUNTS..AT_KNOWN];
        for k in (8..16).chain(58..62) {
            counts[k] = 0.0;
        }
        for x in &self.mates[..n_mates] {
            for (k, rad) in RADII.iter().enumerate() {
                if x.dist_r <= *rad {
                    counts[8 + k] += 1.0;
                }
            }
            for (k, c) in MATE_CONES.iter().enumerate() {
                if x.ang_p.abs() <= *c && x.dist_p <= d + 5.0 {
                    counts[58 + k] += 1.0;
                }
            }
        }
    }

    /// The ball's path, cycle by cycle, to the receiver: how many opponents could
    /// reach it first, and the best margin.
    fn path(&mut self) {
        let (p, r, d) = (self.p, self.r, self.d);
        let v0 = (KICK_POWER_RATE * self.power).min(3.0);
        let mut reach_first = 0.0;
        let mut best_margin = f64::INFINITY;
        for o in self.view.opponents.iter().take(11) {
            let mut travelled = 0.0;
            let mut v = v0;
            let mut margin = f64::INFINITY;
            let (ux, uy) = ((r.0 - p.0) / d.max(1e-9), (r.1 - p.1) / d.max(1e-9));
            for t in 1..=60 {
                travelled += v;
                v *= BALL_DECAY;
                let s = travelled.min(d);
                let bx = (p.0 + ux * s, p.1 + uy * s);
                let need = ((dist(bx, o.pos) - KICKABLE) / OPP_SPEED).max(0.0) + 1.0;
                margin = margin.min(need - t as f64);
                if travelled >= d || v < 0.05 {
                    break;
                }
            }
            if margin <= 0.0 {
                reach_first += 1.0;
            }
            best_margin = best_margin.min(margin);
        }
        self.out[AT_PATH] = reach_first;
        self.out[AT_PATH + 1] = if best_margin.is_finite() {
            best_margin
        } else {
            f64::NAN
        };
    }

    /// The summaries (see [`f2`]) but the nearest other teammate's
    /// ([`Group::MateSummary`]).
    fn summary(&mut self) {
        let n_opp = self.opps();
        let (p, d) = (self.p, self.d);
        let opp = &self.opp[..n_opp];
        let min = |it: &mut dyn Iterator<Item = f64>| {
            let m = it.fold(f64::INFINITY, f64::min);
            if m.is_finite() { m } else { f64::NAN }
        };
        let out = &mut self.out[AT_SUMMARY..];
        out[0] = min(&mut opp.iter().map(|x| x.dist_r));
        out[1] = if opp.is_empty() {
            f64::NAN
        } else {
            opp.iter().map(|x| x.dist_r).sum::<f64>() / opp.len() as f64
        };
        out[2] = min(&mut opp.iter().map(|x| x.dist_p));
        out[3] = min(&mut opp.iter().map(|x| x.ang_p.abs()));
        out[4] = min(&mut opp
            .iter()
            .filter(|x| (0.0..=1.0).contains(&x.along))
            .map(|x| x.lane));
        out[6] = 1.0
            + self
                .view
                .teammates
                .iter()
                .filter(|t| dist(t.pos, p) < d)
                .count() as f64;
        out[7] = min(&mut opp
            .iter()
            .filter(|x| x.ang_p > 0.0 && x.dist_p <= d + 5.0)
            .map(|x| x.ang_p));
        out[8] = min(&mut opp
            .iter()
            .filter(|x| x.ang_p <= 0.0 && x.dist_p <= d + 5.0)
            .map(|x| -x.ang_p));
    }
}

/// The nearest `slots` of `rels` by `key` (by insertion into a small sorted index
/// list), seven measures each, into `out`.
fn nearest(rels: &[Rel], key: fn(&Rel) -> f64, slots: usize, out: &mut [f64]) {
    let mut idx = [0usize; 11];
    for i in 0..rels.len() {
        idx[i] = i;
        let mut j = i;
        while j > 0 && key(&rels[idx[j - 1]]) > key(&rels[idx[j]]) {
            idx.swap(j - 1, j);
            j -= 1;
        }
    }
    for s in 0..slots.min(rels.len()) {
        rels[idx[s]].put(&mut out[7 * s..]);
    }
}

/// O2 from the tree's verdict: success `+c`, failure `−c`, miss 0. The confidence is
/// kept above 0 (a leaf's corrected frequency can be 0 for a tiny leaf; the paper's
/// O2 for a success is in (0, 1]).
pub fn o2(class: usize, confidence: f64) -> f64 {
    let c = confidence.clamp(1e-6, 1.0);
    match class {
        0 => c,
        1 => -c,
        _ => 0.0,
    }
}

/// h2: O2 of a pass to `view.teammates[receiver]` (F2 included; no allocation).
///
/// The walk reads F2 lazily (only the groups its tests reach are computed); a value
/// the walk cannot follow (missing, or out of a test's range) sends it to the whole
/// vector and [`Tree::classify_known`], so the verdict is always that of the full F2.
pub fn evaluate(tree: &Tree, view: &PassView, receiver: usize, power: f64) -> f64 {
    let mut lazy = LazyF2::new(view, receiver, power);
    if let Some((class, conf)) = tree.classify_known_by(|i| lazy.get(i)) {
        return o2(class, conf);
    }
    lazy.all();
    let (class, conf) = tree.classify_known(&lazy.out);
    o2(class, conf)
}

/// The tree's choice among the candidates: the highest O2 (the first on a tie), with
/// its O2. It must pass: the best of all-failures is still chosen.
pub fn choose(
    tree: &Tree,
    view: &PassView,
    candidates: &[usize],
    power: f64,
) -> Option<(usize, f64)> {
    let mut best: Option<(usize, f64)> = None;
    for &c in candidates {
        let v = evaluate(tree, view, c, power);
        if best.is_none_or(|b| v > b.1) {
            best = Some((c, v));
        }
    }
    best
}

/// h2: a tree model checked for L2 (its attributes F2's names, its classes O2's).
#[derive(Debug, Clone, PartialEq)]
pub struct H2 {
    model: TreeModel,
}

impl H2 {
    fn expect_names() -> Vec<String> {
        feature_names()
    }

    /// Parses and checks a tree model's text; `origin` names it in errors.
    pub fn from_json(text: &str, origin: &str) -> Result<H2, TreeModelError> {
        let names = H2::expect_names();
        let model = TreeModel::from_json(
            text,
            origin,
            &TreeExpect {
                layer: NAME,
                attributes: &names,
                classes: &CLASSES,
            },
        )?;
        Ok(H2 { model })
    }

    pub fn load(path: &std::path::Path) -> Result<H2, TreeModelError> {
        let text = std::fs::read_to_string(path).map_err(|e| TreeModelError {
            origin: path.display().to_string(),
            line: None,
            field: None,
            problem: e.to_string(),
        })?;
        H2::from_json(&text, &path.display().to_string())
    }

    /// The shipped tree.
    pub fn shipped() -> Result<H2, TreeModelError> {
        H2::from_json(SHIPPED_MODEL, SHIPPED_MODEL_PATH)
    }

    /// A model already made for L2 (as `learn train pass` makes it), checked.
    pub fn from_model(model: TreeModel) -> Result<H2, TreeModelError> {
        H2::from_json(&model.to_json(), "<model>")
    }

    pub fn tree(&self) -> &Tree {
        &self.model.tree
    }

    pub fn model(&self) -> &TreeModel {
        &self.model
    }

    /// O2 of a pass to `view.teammates[receiver]`.
    pub fn evaluate(&self, view: &PassView, receiver: usize, power: f64) -> f64 {
        evaluate(&self.model.tree, view, receiver, power)
    }
}

/// One trial, as a dataset row.
#[derive(Debug, Clone, PartialEq)]
pub struct PassTrial {
    pub index: u64,
    pub chooser: Chooser,
    /// The chosen teammate (index into the set-up's teammates).
    pub receiver: usize,
    pub outcome: Outcome,
    pub reason: String,
    pub cycles: u32,
    pub setup: PassSetup,
    /// F2 of the chosen pass at the kick (`None`: the passer did not see the receiver).
    pub features: Option<Vec<f64>>,
    /// The tree's O2 for the chosen pass (the tree chooser only).
    pub o2: Option<f64>,
}

impl PassTrial {
    pub fn columns(p: &PassParams) -> Vec<Column> {
        let mut c = vec![
            Column::number("trial"),
            Column::text("chooser"),
            Column::number("receiver"),
            Column::text("outcome"),
            Column::text("reason"),
            Column::number("cycles"),
            Column::number("passer_x0"),
            Column::number("passer_y0"),
        ];
        for k in 0..p.teammates {
            c.push(Column::number(&format!("mate{k}_x")));
            c.push(Column::number(&format!("mate{k}_y")));
        }
        for k in 0..p.opponents {
            c.push(Column::number(&format!("opp{k}_x")));
            c.push(Column::number(&format!("opp{k}_y")));
        }
        c.push(Column::number("o2"));
        for n in feature_names() {
            c.push(Column::number(&format!("f_{n}")));
        }
        c
    }

    pub fn to_row(&self) -> Vec<Value> {
        let num = |v: f64| {
            if v.is_finite() {
                Value::Num(v)
            } else {
                Value::Missing
            }
        };
        let mut r = vec![
            Value::Num(self.index as f64),
            Value::Text(self.chooser.as_str().into()),
            Value::Num(self.receiver as f64),
            Value::Text(self.outcome.as_str().into()),
            Value::Text(self.reason.clone()),
            Value::Num(f64::from(self.cycles)),
            Value::Num(self.setup.passer.0),
            Value::Num(self.setup.passer.1),
        ];
        for q in self.setup.teammates.iter().chain(&self.setup.opponents) {
            r.push(Value::Num(q.0));
            r.push(Value::Num(q.1));
        }
        r.push(self.o2.map_or(Value::Missing, num));
        match &self.features {
            Some(f) => r.extend(f.iter().map(|v| num(*v))),
            None => r.extend((0..N_FEATURES).map(|_| Value::Missing)),
        }
        r
    }

    /// Reads a row written by [`PassTrial::to_row`] under `p`'s columns (`line` names
    /// it in errors).
    pub fn from_row(row: &[Value], p: &PassParams, line: usize) -> Result<PassTrial, String> {
        let cols = PassTrial::columns(p);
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
        let text = |i: usize| row[i].text().unwrap_or("");
        let chooser = Chooser::parse(text(1)).ok_or_else(|| {
            format!(
                "line {line}: column chooser: {:?} is not random, tree or analytic",
                text(1)
            )
        })?;
        let outcome = Outcome::parse(text(3)).ok_or_else(|| {
            format!(
                "line {line}: column outcome: {:?} is not success, failure or miss",
                text(3)
            )
        })?;
        let receiver = num(2)?;
        if !(receiver >= 0.0 && receiver < f64::from(p.teammates) && receiver.fract() == 0.0) {
            return Err(format!("line {line}: column receiver: {receiver}"));
        }
        let cycles = num(5)?;
        if !(0.0..=1e6).contains(&cycles) {
            return Err(format!("line {line}: column cycles: {cycles}"));
        }
        let mut k = 8;
        let mut pts = |n: u32| -> Result<Vec<(f64, f64)>, String> {
            let mut v = Vec::new();
            for _ in 0..n {
                v.push((num(k)?, num(k + 1)?));
                k += 2;
            }
            Ok(v)
        };
        let teammates = pts(p.teammates)?;
        let opponents = pts(p.opponents)?;
        let o2 = row[k].num();
        let f: Vec<f64> = row[k + 1..]
            .iter()
            .map(|v| v.num().unwrap_or(f64::NAN))
            .collect();
        let features = (!f.iter().all(|v| v.is_nan())).then_some(f);
        Ok(PassTrial {
            index: num(0)? as u64,
            chooser,
            receiver: receiver as usize,
            outcome,
            reason: text(4).to_owned(),
            cycles: cycles as u32,
            setup: PassSetup {
                passer: (num(6)?, num(7)?),
                teammates,
                opponents,
                random_pick: 0,
            },
            features,
            o2,
        })
    }
}

/// T2: the trials whose passer had F2, as C4.5's table (the class: the outcome).
pub fn training_table(trials: &[PassTrial]) -> Table {
    let attributes = feature_names()
        .iter()
        .map(|n| Attribute::continuous(n))
        .collect();
    let cases = trials
        .iter()
        .filter_map(|t| {
            t.features.as_ref().map(|f| Case {
                values: f.iter().map(|v| v.is_finite().then_some(*v)).collect(),
                class: t.outcome.index(),
                weight: 1.0,
            })
        })
        .collect();
    Table {
        relation: Some(NAME.into()),
        attributes,
        class_name: "outcome".into(),
        classes: CLASSES.iter().map(|s| s.to_string()).collect(),
        cases,
    }
}

/// Successes, failures and misses.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PassTally {
    pub success: u64,
    pub failure: u64,
    pub miss: u64,
}

impl PassTally {
    pub fn add(&mut self, o: Outcome) {
        match o {
            Outcome::Success => self.success += 1,
            Outcome::Failure => self.failure += 1,
            Outcome::Miss => self.miss += 1,
        }
    }
    pub fn of<'a>(trials: impl IntoIterator<Item = &'a PassTrial>) -> PassTally {
        let mut t = PassTally::default();
        for x in trials {
            t.add(x.outcome);
        }
        t
    }
    pub fn total(&self) -> u64 {
        self.success + self.failure + self.miss
    }
    pub fn success_pct(&self) -> Proportion {
        Proportion::new(self.success, self.total())
    }
    pub fn failure_pct(&self) -> Proportion {
        Proportion::new(self.failure, self.total())
    }
    pub fn miss_pct(&self) -> Proportion {
        Proportion::new(self.miss, self.total())
    }
}

/// The confidence bins of Table 4 (by the chosen pass's |O2|, 0.1 wide); a bin's
/// index `k` holds `[k/10, (k+1)/10)`, 1.0 in the top one.
pub fn bins(trials: &[PassTrial]) -> [PassTally; 10] {
    let mut b = [PassTally::default(); 10];
    for t in trials {
        if let Some(v) = t.o2 {
            let k = ((v.abs() * 10.0).floor() as usize).min(9);
            b[k].add(t.outcome);
        }
    }
    b
}

/// The `TABLE4` line of one chooser.
pub fn table4_line(chooser: Chooser, t: &PassTally) -> String {
    format!(
        "TABLE4 chooser={} success={:.1}% failure={:.1}% miss={:.1}% n={}",
        chooser.as_str(),
        t.success_pct().percent(),
        t.failure_pct().percent(),
        t.miss_pct().percent(),
        t.total()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random view: up to 11 teammates and 11 opponents anywhere, now and then a
    /// teammate on the passer's spot (a zero-length pass).
    fn random_view(rng: &mut Rng) -> PassView {
        let pt = |rng: &mut Rng| (rng.unit() * 100.0 - 50.0, rng.unit() * 64.0 - 32.0);
        let passer = pt(rng);
        let (n_m, n_o) = (rng.below(12), rng.below(12));
        PassView {
            passer,
            body: rng.unit() * 360.0 - 180.0,
            teammates: (0..n_m)
                .map(|_| Known {
                    pos: if rng.unit() < 0.02 { passer } else { pt(rng) },
                    age: rng.below(5) as f64,
                })
                .collect(),
            opponents: (0..n_o)
                .map(|_| Known {
                    pos: pt(rng),
                    age: rng.below(5) as f64,
                })
                .collect(),
        }
    }

    /// The lazy walk (only the groups its tests read) gives, bit for bit, the verdict
    /// of the whole F2, on the shipped tree and on 20,000 random views; and the walks
    /// that can be followed without the whole vector are most of the full-field ones.
    #[test]
    fn the_lazy_walk_gives_the_verdict_of_the_whole_f2() {
        let h = H2::shipped().expect("the shipped tree");
        let mut rng = Rng::new(99);
        let (mut lazy_full, mut full) = (0, 0);
        for case in 0..20_000 {
            let view = random_view(&mut rng);
            let receiver = rng.below(12);
            let power = 30.0 + rng.unit() * 70.0;
            let mut x = [0.0; N_FEATURES];
            f2(&view, receiver, power, &mut x);
            let (class, conf) = h.tree().classify_known(&x);
            let want = o2(class, conf);
            let got = evaluate(h.tree(), &view, receiver, power);
            assert_eq!(
                want.to_bits(),
                got.to_bits(),
                "case {case}: {got} against {want}"
            );
            if view.teammates.len() == 11 && view.opponents.len() == 11 && receiver < 11 {
                full += 1;
                lazy_full += usize::from(h.tree().classify_known_by(|i| x[i]).is_some());
            }
        }
        assert!(full > 50, "{full} full-field cases");
        assert!(
            lazy_full * 2 > full,
            "only {lazy_full} of {full} full-field walks went without the whole vector"
        );
    }

    fn view() -> PassView {
        PassView {
            passer: (0.0, 0.0),
            body: 0.0,
            teammates: vec![
                Known {
                    pos: (10.0, 0.0),
                    age: 0.0,
                },
                Known {
                    pos: (5.0, 8.0),
                    age: 1.0,
                },
            ],
            opponents: vec![
                Known {
                    pos: (5.0, 1.0),
                    age: 0.0,
                },
                Known {
                    pos: (12.0, -3.0),
                    age: 2.0,
                },
            ],
        }
    }

    #[test]
    fn feature_names_are_174_and_distinct() {
        let n = feature_names();
        assert_eq!(n.len(), N_FEATURES);
        let mut s = n.clone();
        s.sort();
        s.dedup();
        assert_eq!(s.len(), N_FEATURES);
    }

    #[test]
    fn f2_measures_the_pass() {
        let mut x = [0.0; N_FEATURES];
        f2(&view(), 0, 100.0, &mut x);
        let names = feature_names();
        let get = |n: &str| x[names.iter().position(|m| m == n).unwrap()];
        assert_eq!(get("pass_dist"), 10.0);
        assert_eq!(get("pass_ang_body"), 0.0);
        // The opponent at (5, 1) is 1 m off the middle of the lane, left of it.
        assert!((get("opp_near_lane1_lane") - 1.0).abs() < 1e-12);
        assert!((get("opp_near_lane1_along") - 0.5).abs() < 1e-12);
        assert!(get("opp_near_lane1_ang_p") > 0.0);
        assert_eq!(get("opp_lane_1"), 1.0);
        // (12, -3) is beyond the receiver: 3.6 m from the segment's end, not in a lane.
        assert_eq!(get("opp_lane_4"), 1.0);
        assert!((get("opp_near_lane2_lane") - 13f64.sqrt()).abs() < 1e-12);
        assert_eq!(get("opp_seen"), 2.0);
        // Only two opponents: the third slot is unknown.
        assert!(get("opp_near_r3_dist_r").is_nan());
        assert_eq!(get("mate_near_r1_age"), 1.0);
        // Both would get there first: (5, 1) sits on the path, and (12, -3) is 2.5 m
        // (reach included) from the receiver, where the ball arrives in its 5th cycle.
        assert_eq!(get("opp_reach_first"), 2.0);
        assert!(get("path_margin") <= 0.0);
        assert_eq!(get("receiver_rank"), 2.0, "the teammate at 9.4 m is nearer");
    }

    #[test]
    fn judge_labels_from_the_servers_truth() {
        let mates = [(10.0, 0.0)];
        let opps = [(5.0, 5.0)];
        let mut j = PassJudge::new(1.085, 40);
        let o = |ball| PassObservation {
            ball,
            ball_vel: (2.0, 0.0),
            teammates: &mates,
            opponents: &opps,
            mode: Mode::PlayOn,
        };
        assert_eq!(j.observe(&o((2.0, 0.0))), None);
        assert_eq!(
            j.observe(&o((9.5, 0.2))),
            Some((Outcome::Success, Reason::Teammate))
        );
        let mut j = PassJudge::new(1.085, 40);
        assert_eq!(
            j.observe(&o((5.0, 4.5))),
            Some((Outcome::Failure, Reason::Opponent))
        );
        let mut j = PassJudge::new(1.085, 2);
        assert_eq!(j.observe(&o((0.0, 0.0))), None);
        assert_eq!(
            j.observe(&o((0.0, 0.0))),
            Some((Outcome::Miss, Reason::Timeout))
        );
    }

    #[test]
    fn setups_are_seeded_and_inside_the_region() {
        let p = PassParams::default();
        let a = PassSetup::list(&p, 7, 1, 50);
        assert_eq!(a, PassSetup::list(&p, 7, 1, 50));
        assert_ne!(a, PassSetup::list(&p, 8, 1, 50));
        for s in &a {
            assert_eq!(s.teammates.len(), 3);
            assert_eq!(s.opponents.len(), p.opponents as usize);
            assert!(s.random_pick < 3);
            for q in s.teammates.iter().chain(&s.opponents) {
                let d = dist(*q, s.passer);
                assert!((p.dist.0 - 1e-9..=p.dist.1 + 1e-9).contains(&d), "{d}");
            }
        }
    }

    #[test]
    fn rows_round_trip() {
        let p = PassParams::default();
        let s = PassSetup::list(&p, 1, 1, 1).remove(0);
        let mut f = vec![1.5; N_FEATURES];
        f[3] = f64::NAN;
        let t = PassTrial {
            index: 4,
            chooser: Chooser::Tree,
            receiver: 2,
            outcome: Outcome::Failure,
            reason: "opponent".into(),
            cycles: 9,
            setup: PassSetup {
                random_pick: 0,
                ..s
            },
            features: Some(f),
            o2: Some(-0.7),
        };
        let back = PassTrial::from_row(&t.to_row(), &p, 2).unwrap();
        assert_eq!(back.to_row(), t.to_row());
        let mut bad = t.to_row();
        bad[3] = Value::Text("maybe".into());
        assert!(
            PassTrial::from_row(&bad, &p, 7)
                .unwrap_err()
                .contains("line 7")
        );
    }
}
