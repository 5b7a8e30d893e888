//! `lockerroom learn`: layered learning's command line.
//!
//! - `learn collect interception --trials N --out DIR`: run L1's shot scenario (T1's
//!   random defender by default) and write `DIR/interception.csv` + `.json`.
//! - `learn train interception DIR --out MODEL`: train h1 on the saves.
//! - `learn table3 [--examples ...] [--test-shots N] [--seed S] [--plot FILE]`: the
//!   paper's Table 3: collect, train one net per example count, test each and the
//!   analytic interception on the same fresh shots, print the table and `TABLE3` lines.
//!
//! - `learn collect pass --trials N --out DIR`: L2's pass scenario (T2's random
//!   receiver; receivers and opponents on h1), `DIR/pass.csv` + `.json`.
//! - `learn train pass DIR --out MODEL`: C4.5 on the trials with F2.
//! - `learn table4 [--trials 5000] [--seed S]`: the paper's Table 4 for the tree chooser,
//!   then `TABLE4` lines for it, the random and the analytic chooser on the same trials.
//! - `learn show pass [--model FILE]`: the tree, as J48 prints one.
//! - `learn c45 FILE [--cv 10]`: C4.5 on an ARFF file or a pass dataset, cross-validated.
//!
//! - `learn tpot --games N [--half-time C] [--seed S] [--out DIR] [--plot]`: L3's
//!   experiment, TPOT-RL against random passing over successive games (`tpot.rs`;
//!   the player's side of L3 is `tpot_player.rs`).
//!
//! The scenarios run on the embedded server (synch mode, as fast as it goes) unless
//! `--host`/`--port` name an rcssserver (which must run in synch mode with
//! `server::coach_w_referee=true`).

pub mod l2cmd;
pub mod pass;
pub mod plot;
pub mod scenario;
pub mod tpot;
pub mod tpot_player;

use std::net::{SocketAddr, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use learn::dataset::{Dataset, DatasetMeta};
use learn::l1::{Behaviour, Interception, PAPER_TABLE3, ScenarioParams, Shot, Tally, Trial};
use learn::layer::{Hypothesis, Layer, fit};
use learn::mlp::MlpParams;
use learn::rng::Rng;

use scenario::{Policy, Scenario, Target};

/// The dataset's file stem in its folder.
pub const STEM: &str = "interception";
/// The shot streams of a seed: training shots and test shots never overlap.
const TRAIN_STREAM: u64 = 1;
const TEST_STREAM: u64 = 2;

#[derive(Debug, Parser)]
pub struct Args {
    #[command(subcommand)]
    pub action: Action,
}

/// The layers there are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LayerName {
    /// L1, ball interception.
    Interception,
    /// L2, pass evaluation.
    Pass,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum BehaviourArg {
    Random,
    Learned,
    Analytic,
}

/// Where to run the scenario.
#[derive(Debug, Clone, clap::Args)]
pub struct ServerArgs {
    /// An rcssserver's host (default: the embedded server, started here).
    #[arg(long)]
    pub host: Option<String>,
    /// Its player port (with --host).
    #[arg(long, default_value_t = 6000)]
    pub port: u16,
    /// Its trainer port (with --host).
    #[arg(long, default_value_t = 6001)]
    pub trainer_port: u16,
    /// Scenario bounds to change, as JSON (`{"shooter_dist": [20, 28]}`); the rest keep
    /// their defaults (`learn::l1::ScenarioParams`).
    #[arg(long)]
    pub scenario: Option<String>,
}

impl ServerArgs {
    fn scenario(&self) -> Result<ScenarioParams> {
        match &self.scenario {
            None => Ok(ScenarioParams::default()),
            Some(j) => {
                let p: ScenarioParams =
                    serde_json::from_str(j).map_err(|e| anyhow!("--scenario: {e}"))?;
                p.check().map_err(|e| anyhow!("--scenario: {e}"))?;
                Ok(p)
            }
        }
    }
}

/// The method's parameters (the paper's by default).
#[derive(Debug, Clone, clap::Args)]
pub struct MethodArgs {
    /// Step size per example on standardized data (the paper's 1e-6 was for its raw
    /// units).
    #[arg(long, default_value_t = MlpParams::paper().learning_rate)]
    pub learning_rate: f64,
    #[arg(long, default_value_t = MlpParams::paper().epochs)]
    pub epochs: u32,
    #[arg(long, default_value_t = MlpParams::paper().hidden)]
    pub hidden: usize,
    /// Input-to-hidden weight decay per epoch at the start, falling linearly to 0.
    #[arg(long, default_value_t = MlpParams::paper().decay_start)]
    pub decay: f64,
}

impl MethodArgs {
    fn params(&self) -> Result<MlpParams> {
        let p = MlpParams {
            hidden: self.hidden,
            learning_rate: self.learning_rate,
            epochs: self.epochs,
            decay_start: self.decay,
            init: MlpParams::paper().init,
        };
        p.check().map_err(|e| anyhow!("{e}"))?;
        Ok(p)
    }
}

#[derive(Debug, Subcommand)]
pub enum Action {
    /// Run a layer's training scenario and write its dataset.
    Collect {
        layer: LayerName,
        /// Trials (shots) to run.
        #[arg(long)]
        trials: usize,
        /// The dataset's folder.
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The defender's behaviour (T1's random one by default).
        #[arg(long, value_enum, default_value = "random")]
        behaviour: BehaviourArg,
        /// h1's model file, for `--behaviour learned` (L1) or the interceptors (L2).
        #[arg(long)]
        model: Option<PathBuf>,
        /// L2: the receivers and opponents intercept analytically instead of with h1.
        #[arg(long)]
        analytic_interception: bool,
        #[command(flatten)]
        server: ServerArgs,
    },
    /// Train a layer's net on a dataset.
    Train {
        layer: LayerName,
        /// The dataset's folder (or its .csv / .json).
        dataset: PathBuf,
        /// The model file to write.
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Use only the first N training examples (saves).
        #[arg(long)]
        examples: Option<usize>,
        #[command(flatten)]
        method: MethodArgs,
        /// L2: C4.5's pruning confidence level (default 0.25).
        #[arg(long)]
        cf: Option<f64>,
        /// L2: C4.5's fewest cases in two branches (default 2).
        #[arg(long)]
        min_cases: Option<f64>,
    },
    /// The paper's Table 4: the tree chooser's success, failure and miss by confidence,
    /// and the random and analytic choosers on the same trials.
    Table4 {
        #[arg(long, default_value_t = 5000)]
        trials: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// h2's model file (default: the shipped `learn/models/pass.json`).
        #[arg(long)]
        model: Option<PathBuf>,
        /// h1's model file for the interceptors (default: the shipped one).
        #[arg(long)]
        h1: Option<PathBuf>,
        /// The receivers and opponents intercept analytically instead of with h1.
        #[arg(long)]
        analytic_interception: bool,
        #[command(flatten)]
        server: ServerArgs,
    },
    /// Print a layer's model (L2: the tree, as J48 prints one).
    Show {
        layer: LayerName,
        /// The model file (default: the shipped one).
        #[arg(long)]
        model: Option<PathBuf>,
    },
    /// C4.5 (defaults: CF 0.25, 2 cases) on an ARFF file or a pass dataset: the tree's
    /// size and stratified cross-validated accuracy.
    C45 {
        /// An .arff file, or a pass dataset (folder, .csv or .json).
        file: PathBuf,
        /// Folds (0 or 1: no cross-validation).
        #[arg(long, default_value_t = 10)]
        cv: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Write each fold's training and test cases as ARFF here (for J48).
        #[arg(long)]
        folds_out: Option<PathBuf>,
        /// Write the whole table as ARFF.
        #[arg(long)]
        arff_out: Option<PathBuf>,
        /// Print the whole-data tree.
        #[arg(long)]
        dump: bool,
    },
    /// L3's experiment (the paper's Figure 2): a TPOT-RL team against a random passer,
    /// learning carried over from game to game; resumable from its folder.
    Tpot(tpot::TpotCmd),
    /// The paper's Table 3: save % against training examples, learned and analytic.
    Table3 {
        /// Training-example counts, one net each.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "100,200,300,400,500,750,1000,4773"
        )]
        examples: Vec<usize>,
        /// Fresh shots each net (and the analytic interception) is tested on.
        #[arg(long, default_value_t = 1000)]
        test_shots: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Draw save % against examples, the paper's beside ours (PNG).
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Keep the training dataset and the nets in this folder.
        #[arg(long)]
        keep: Option<PathBuf>,
        #[command(flatten)]
        method: MethodArgs,
        #[command(flatten)]
        server: ServerArgs,
    },
}

pub fn run(args: Args) -> Result<()> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("starting the runtime")?;
    match args.action {
        Action::Collect {
            layer: LayerName::Pass,
            trials,
            out,
            seed,
            model,
            analytic_interception,
            server,
            behaviour,
        } => {
            if !matches!(behaviour, BehaviourArg::Random) {
                bail!(
                    "--behaviour is L1's defender; the pass scenario's interceptors use h1 \
                     (or --analytic-interception)"
                );
            }
            let how = l2cmd::interceptor(analytic_interception, model.as_deref())?;
            rt.block_on(l2cmd::collect(trials, &out, seed, how, &server))
        }
        Action::Train {
            layer: LayerName::Pass,
            dataset,
            out,
            cf,
            min_cases,
            examples,
            ..
        } => {
            let d = learn::c45::C45Params::default();
            let method = learn::c45::C45Params {
                cf: cf.unwrap_or(d.cf),
                min_cases: min_cases.unwrap_or(d.min_cases),
                ..d
            };
            method.check()?;
            l2cmd::train(&dataset, &out, &method, examples)
        }
        Action::Table4 {
            trials,
            seed,
            model,
            h1,
            analytic_interception,
            server,
        } => {
            if trials == 0 {
                bail!("--trials: at least 1");
            }
            let how = l2cmd::interceptor(analytic_interception, h1.as_deref())?;
            rt.block_on(l2cmd::table4(trials, seed, model.as_deref(), how, &server))
        }
        Action::Tpot(cmd) => tpot::run(cmd),
        Action::Show { layer, model } => match layer {
            LayerName::Pass => l2cmd::show(model.as_deref()),
            LayerName::Interception => {
                let h: Hypothesis<Interception> = match model {
                    Some(p) => Hypothesis::load(&p)?,
                    None => Hypothesis::from_json(
                        learn::l1::SHIPPED_MODEL,
                        learn::l1::SHIPPED_MODEL_PATH,
                    )?,
                };
                println!("{}", h.model().to_json());
                Ok(())
            }
        },
        Action::C45 {
            file,
            cv,
            seed,
            folds_out,
            arff_out,
            dump,
        } => l2cmd::c45(&file, cv, seed, folds_out.as_ref(), arff_out.as_ref(), dump),
        Action::Collect {
            layer: LayerName::Interception,
            trials,
            out,
            seed,
            behaviour,
            model,
            server,
            analytic_interception,
        } => {
            if analytic_interception {
                bail!("--analytic-interception is L2's; L1's defender takes --behaviour analytic");
            }
            let policy = policy(behaviour, model.as_deref())?;
            rt.block_on(collect(trials, &out, seed, policy, &server))
        }
        Action::Train {
            layer: LayerName::Interception,
            dataset,
            out,
            seed,
            examples,
            method,
            cf,
            min_cases,
        } => {
            if cf.is_some() || min_cases.is_some() {
                bail!("--cf and --min-cases are C4.5's (learn train pass); L1 trains a net");
            }
            train(&dataset, &out, seed, examples, &method.params()?)
        }
        Action::Table3 {
            examples,
            test_shots,
            seed,
            plot,
            keep,
            method,
            server,
        } => {
            let method = method.params()?;
            if examples.is_empty() || examples.contains(&0) {
                bail!("--examples: give positive counts, e.g. 100,200,750");
            }
            if test_shots == 0 {
                bail!("--test-shots: at least 1");
            }
            rt.block_on(table3(
                &examples,
                test_shots,
                seed,
                plot.as_deref(),
                keep.as_deref(),
                &method,
                &server,
            ))
        }
    }
}

fn policy(b: BehaviourArg, model: Option<&Path>) -> Result<Policy> {
    Ok(match b {
        BehaviourArg::Random => Policy::Random,
        BehaviourArg::Analytic => Policy::Analytic,
        BehaviourArg::Learned => {
            let path = model.ok_or_else(|| anyhow!("--behaviour learned needs --model FILE"))?;
            Policy::Learned(Arc::new(Hypothesis::load(path)?))
        }
    })
}

pub(crate) fn target(s: &ServerArgs, seed: u64) -> Result<Target> {
    Ok(match &s.host {
        None => Target::Embedded { seed },
        Some(h) => {
            let player: SocketAddr = (h.as_str(), s.port)
                .to_socket_addrs()
                .with_context(|| format!("--host {h}"))?
                .next()
                .ok_or_else(|| anyhow!("--host {h}: no address"))?;
            Target::Remote {
                player,
                trainer_port: s.trainer_port,
            }
        }
    })
}

pub(crate) fn bar(len: u64, what: &str) -> ProgressBar {
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template("{msg:>22} [{elapsed_precise}] {bar:30} {pos}/{len} ({eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b.set_message(what.to_owned());
    b
}

fn meta(seed: u64, params: &ScenarioParams, sc: &Scenario, trials: &[Trial]) -> DatasetMeta {
    let t = Tally::of(trials);
    let examples = Interception::example_count(trials) as u64;
    DatasetMeta {
        format: String::new(),
        version: 0,
        layer: Interception::NAME.into(),
        seed,
        scenario: serde_json::to_value(params).unwrap_or_default(),
        lockerroom_version: learn::VERSION.into(),
        server_params_hash: sc.server_params_hash().to_owned(),
        server: sc.server_label.clone(),
        columns: Trial::columns(),
        rows: 0,
        counts: [
            ("save".to_owned(), t.saves),
            ("goal".to_owned(), t.goals),
            ("miss".to_owned(), t.misses),
            ("examples".to_owned(), examples),
        ]
        .into(),
        csv_sha256: String::new(),
    }
}

fn dataset(meta: DatasetMeta, trials: &[Trial]) -> Result<Dataset> {
    Ok(Dataset::new(
        meta,
        trials.iter().map(Trial::to_row).collect(),
    )?)
}

async fn collect(
    trials: usize,
    out: &Path,
    seed: u64,
    policy: Policy,
    s: &ServerArgs,
) -> Result<()> {
    let params = s.scenario()?;
    let shots = Shot::list(&params, seed, TRAIN_STREAM, trials);
    let started = Instant::now();
    let mut sc = Scenario::start(target(s, seed)?, params.clone()).await?;
    let pb = bar(trials as u64, "collecting");
    let result = sc.run(&shots, &policy, 0, &pb).await;
    pb.finish_and_clear();
    let cycles = sc.cycles;
    let m = meta(seed, &params, &sc, result.as_deref().unwrap_or(&[]));
    sc.finish().await;
    let rows = result?;
    let d = dataset(m, &rows)?;
    let (csv, _) = d.write(out, STEM)?;
    let t = Tally::of(&rows);
    let secs = started.elapsed().as_secs_f64();
    println!(
        "COLLECTED trials={} saves={} goals={} misses={} examples={} cycles={cycles} seconds={secs:.1} out={}",
        t.total(),
        t.saves,
        t.goals,
        t.misses,
        d.meta.counts.get("examples").copied().unwrap_or(0),
        csv.display()
    );
    Ok(())
}

/// A dataset's trials, with `file:line` on a bad row.
fn trials_of(d: &Dataset, origin: &Path) -> Result<Vec<Trial>> {
    if d.meta.layer != Interception::NAME {
        bail!(
            "{}: layer {:?}, not an {} dataset",
            origin.display(),
            d.meta.layer,
            Interception::NAME
        );
    }
    d.rows
        .iter()
        .enumerate()
        .map(|(i, r)| Trial::from_row(r, i + 2).map_err(|e| anyhow!("{}: {e}", origin.display())))
        .collect()
}

fn train(
    dir: &Path,
    out: &Path,
    seed: u64,
    examples: Option<usize>,
    method: &MlpParams,
) -> Result<()> {
    let d = Dataset::read(dir, STEM)?;
    let trials = trials_of(&d, dir)?;
    let picked = first_examples(&trials, examples.unwrap_or(usize::MAX));
    let n = Interception::example_count(&picked);
    if n == 0 {
        bail!("{}: no saves with features to train on", dir.display());
    }
    if let Some(k) = examples
        && n < k
    {
        bail!(
            "{}: {n} training examples, fewer than --examples {k}",
            dir.display()
        );
    }
    let (h, report) = fit::<Interception>(&picked, d.hash(), method, seed, learn::VERSION)?;
    h.model().save(out)?;
    println!(
        "TRAINED examples={} epochs={} rmse={:.2}deg seed={seed} out={}",
        h.model().provenance.examples,
        report.epochs,
        report.rmse,
        out.display()
    );
    Ok(())
}

/// The trials up to and including the `k`-th training example.
fn first_examples(trials: &[Trial], k: usize) -> Vec<Trial> {
    let mut n = 0;
    let mut v = Vec::new();
    for t in trials {
        if n >= k {
            break;
        }
        if t.is_example() {
            n += 1;
        }
        v.push(t.clone());
    }
    v
}

/// One Table 3 row.
struct Row {
    examples: usize,
    paper: Option<f64>,
    tally: Tally,
}

#[allow(clippy::too_many_arguments)]
async fn table3(
    examples: &[usize],
    test_shots: usize,
    seed: u64,
    plot_to: Option<&Path>,
    keep: Option<&Path>,
    method: &MlpParams,
    s: &ServerArgs,
) -> Result<()> {
    let started = Instant::now();
    let params = s.scenario()?;
    let most = examples.iter().copied().max().unwrap_or(0);
    let mut sc = Scenario::start(target(s, seed)?, params.clone()).await?;

    // T1: random trials until the largest training set is there.
    let mut rng = Rng::stream(seed, TRAIN_STREAM);
    let mut trials: Vec<Trial> = Vec::new();
    let pb = bar(most as u64, "collecting saves");
    let mut saves = 0usize;
    while saves < most {
        // Ask for what the save rate so far says is left, in batches.
        let rate = if trials.is_empty() {
            0.3
        } else {
            (saves as f64 / trials.len() as f64).max(0.05)
        };
        let batch = (((most - saves) as f64 / rate) * 1.05).ceil() as usize;
        let batch = batch.clamp(20, 2000);
        let shots: Vec<Shot> = (0..batch)
            .map(|_| Shot::sample(&params, &mut rng))
            .collect();
        let quiet = ProgressBar::hidden();
        let got = sc
            .run(&shots, &Policy::Random, trials.len() as u64, &quiet)
            .await?;
        saves += Interception::example_count(&got);
        trials.extend(got);
        pb.set_position(saves.min(most) as u64);
    }
    pb.finish_and_clear();
    let collected = started.elapsed();
    let random = Tally::of(&trials);
    let d = dataset(meta(seed, &params, &sc, &trials), &trials)?;
    if let Some(dir) = keep {
        d.write(dir, STEM)?;
    }

    // The collection's server is done with: the test gets a fresh one (below), so the
    // test shots meet a server in the same state whatever the training took.
    let mut cycles = sc.cycles;
    sc.finish().await;

    // M1: one net per example count.
    let train_started = Instant::now();
    let trained = examples
        .iter()
        .map(|&k| {
            let picked = first_examples(&trials, k);
            fit::<Interception>(&picked, d.hash(), method, seed, learn::VERSION)
                .map(|(h, report)| (k, h, report))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let train_time = train_started.elapsed();
    let mut nets = Vec::new();
    for (k, h, report) in trained {
        tracing::info!(examples = k, rmse = report.rmse, "trained");
        if let Some(dir) = keep {
            h.model()
                .save(&dir.join(format!("interception-{k}.json")))?;
        }
        nets.push((k, Arc::new(h)));
    }

    // The test: the same fresh shots for every net and for the analytic interception,
    // on a server of its own (the embedded one seeded from the seed's test stream).
    let mut sc =
        Scenario::start(target(s, seed.wrapping_add(TEST_STREAM))?, params.clone()).await?;
    let tests = Shot::list(&params, seed, TEST_STREAM, test_shots);
    let pb = bar((test_shots * (nets.len() + 1)) as u64, "testing");
    let analytic = sc.run(&tests, &Policy::Analytic, 0, &pb).await?;
    if let Some(dir) = keep {
        dataset(meta(seed, &params, &sc, &analytic), &analytic)?
            .write(dir, &format!("{STEM}-test-analytic"))?;
    }
    let analytic = Tally::of(&analytic);
    let mut rows = Vec::new();
    for (k, h) in &nets {
        let got = sc.run(&tests, &Policy::Learned(h.clone()), 0, &pb).await?;
        if let Some(dir) = keep {
            dataset(meta(seed, &params, &sc, &got), &got)?
                .write(dir, &format!("{STEM}-test-{k}"))?;
        }
        let paper = PAPER_TABLE3
            .iter()
            .find(|(n, _)| *n as usize == *k)
            .map(|(_, p)| *p);
        rows.push(Row {
            examples: *k,
            paper,
            tally: Tally::of(&got),
        });
    }
    pb.finish_and_clear();
    cycles += sc.cycles;
    sc.finish().await;
    let elapsed = started.elapsed();

    println!(
        "Table 3 (L1, learned ball interception): {test_shots} test shots, seed {seed}; \
         {} random training trials ({} saves, {} goals, {} misses).\n",
        random.total(),
        random.saves,
        random.goals,
        random.misses
    );
    println!(
        "| training examples | paper: save % | saves | goals | misses | save % of on-target (95% interval) |"
    );
    println!("|---|---|---|---|---|---|");
    let fmt = |t: &Tally| {
        let p = t.saves_of_on_target();
        let (lo, hi) = p.wilson95();
        format!(
            "{} | {} | {} | **{:.1}** ({lo:.1}–{hi:.1})",
            t.saves,
            t.goals,
            t.misses,
            p.percent()
        )
    };
    for r in &rows {
        let paper = r.paper.map_or("–".to_owned(), |p| format!("{p:.0}"));
        println!("| {} | {paper} | {} |", r.examples, fmt(&r.tally));
    }
    println!("| analytic | – | {} |", fmt(&analytic));
    println!();
    for r in &rows {
        println!(
            "{}",
            learn::l1::table3_line(r.examples as u64, &r.tally, Behaviour::Learned)
        );
        println!(
            "{}",
            learn::l1::table3_line(r.examples as u64, &analytic, Behaviour::Analytic)
        );
    }
    println!(
        "TABLE3_TIME seconds={:.1} collect={:.1} train={:.1} cycles={cycles}",
        elapsed.as_secs_f64(),
        collected.as_secs_f64(),
        train_time.as_secs_f64()
    );
    if let Some(p) = plot_to {
        let ours: Vec<(usize, f64, (f64, f64))> = rows
            .iter()
            .map(|r| {
                let p = r.tally.saves_of_on_target();
                (r.examples, p.percent(), p.wilson95())
            })
            .collect();
        plot::table3(p, &ours, analytic.saves_of_on_target().percent())?;
        eprintln!("plot written to {}", p.display());
    }

    Ok(())
}
