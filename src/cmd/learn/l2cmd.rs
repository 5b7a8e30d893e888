//! L2's commands: `learn collect pass`, `learn train pass`, `learn table4`,
//! `learn show pass`, and `learn c45` (C4.5 on any ARFF file or pass dataset, with
//! cross-validation and the folds written out for Weka's J48).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use indicatif::ProgressBar;
use learn::c45::{C45Params, Table};
use learn::dataset::{Dataset, DatasetMeta};
use learn::l2::{
    Chooser, H2, PAPER_BINS, PAPER_OVERALL, PassParams, PassSetup, PassTally, PassTrial,
    table4_line, training_table,
};
use learn::tree_model::{TreeModel, TreeProvenance};

use super::pass::{Interceptor, PassChooser, PassScenario};
use super::{ServerArgs, bar, target};

/// The dataset's file stem in its folder.
pub const STEM: &str = "pass";
const TRAIN_STREAM: u64 = 1;
const TEST_STREAM: u64 = 2;

/// The pass scenario's bounds: the defaults, changed by `--scenario` JSON.
pub fn pass_params(s: &ServerArgs) -> Result<PassParams> {
    let p = match &s.scenario {
        None => PassParams::default(),
        Some(j) => serde_json::from_str(j).map_err(|e| anyhow!("--scenario: {e}"))?,
    };
    p.check().map_err(|e| anyhow!("--scenario: {e}"))?;
    Ok(p)
}

/// h1 for the interceptors (the shipped model unless a file is named), or the
/// analytic interception.
pub fn interceptor(analytic: bool, h1_model: Option<&Path>) -> Result<Interceptor> {
    if analytic {
        return Ok(Interceptor::Analytic);
    }
    let h = match h1_model {
        Some(p) => learn::layer::Hypothesis::load(p)?,
        None => learn::layer::Hypothesis::from_json(
            learn::l1::SHIPPED_MODEL,
            learn::l1::SHIPPED_MODEL_PATH,
        )?,
    };
    Ok(Interceptor::Learned(Arc::new(h)))
}

/// h2 from a file, or the shipped tree.
pub fn h2(model: Option<&Path>) -> Result<H2> {
    Ok(match model {
        Some(p) => H2::load(p)?,
        None => H2::shipped()?,
    })
}

fn meta(seed: u64, p: &PassParams, sc: &PassScenario, trials: &[PassTrial]) -> DatasetMeta {
    let t = PassTally::of(trials);
    let examples = trials.iter().filter(|t| t.features.is_some()).count() as u64;
    DatasetMeta {
        format: String::new(),
        version: 0,
        layer: learn::l2::NAME.into(),
        seed,
        scenario: serde_json::to_value(p).unwrap_or_default(),
        lockerroom_version: learn::VERSION.into(),
        server_params_hash: sc.server_params_hash().to_owned(),
        server: sc.server_label.clone(),
        columns: PassTrial::columns(p),
        rows: 0,
        counts: [
            ("success".to_owned(), t.success),
            ("failure".to_owned(), t.failure),
            ("miss".to_owned(), t.miss),
            ("examples".to_owned(), examples),
        ]
        .into(),
        csv_sha256: String::new(),
    }
}

/// `learn collect pass`: T2's random passes, the interceptors on h1.
pub async fn collect(
    trials: usize,
    out: &Path,
    seed: u64,
    how: Interceptor,
    s: &ServerArgs,
) -> Result<()> {
    let params = pass_params(s)?;
    let setups = PassSetup::list(&params, seed, TRAIN_STREAM, trials);
    let started = Instant::now();
    let mut sc = PassScenario::start(target(s, seed)?, params.clone()).await?;
    let pb = bar(trials as u64, "collecting passes");
    let result = sc.run(&setups, &PassChooser::Random, &how, 0, &pb).await;
    pb.finish_and_clear();
    let cycles = sc.cycles;
    let m = meta(seed, &params, &sc, result.as_deref().unwrap_or(&[]));
    sc.finish().await;
    let rows = result?;
    let d = Dataset::new(m, rows.iter().map(PassTrial::to_row).collect())?;
    let (csv, _) = d.write(out, STEM)?;
    let t = PassTally::of(&rows);
    println!(
        "COLLECTED trials={} success={} failure={} miss={} examples={} cycles={cycles} seconds={:.1} out={}",
        t.total(),
        t.success,
        t.failure,
        t.miss,
        d.meta.counts.get("examples").copied().unwrap_or(0),
        started.elapsed().as_secs_f64(),
        csv.display()
    );
    Ok(())
}

/// A pass dataset's scenario and trials, with `file:line` on a bad row.
pub fn read_pass_dataset(path: &Path) -> Result<(Dataset, PassParams, Vec<PassTrial>)> {
    let d = Dataset::read(path, STEM)?;
    if d.meta.layer != learn::l2::NAME {
        bail!(
            "{}: layer {:?}, not a {} dataset",
            path.display(),
            d.meta.layer,
            learn::l2::NAME
        );
    }
    let p: PassParams = serde_json::from_value(d.meta.scenario.clone())
        .map_err(|e| anyhow!("{}: scenario: {e}", path.display()))?;
    p.check()
        .map_err(|e| anyhow!("{}: scenario: {e}", path.display()))?;
    let trials = d
        .rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            PassTrial::from_row(r, &p, i + 2).map_err(|e| anyhow!("{}: {e}", path.display()))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((d, p, trials))
}

/// M2 on a dataset: the model, ready to save.
pub fn fit(d: &Dataset, trials: &[PassTrial], method: &C45Params) -> Result<TreeModel> {
    let table = training_table(trials);
    if table.cases.is_empty() {
        bail!("no trials with F2 to train on");
    }
    let tree = learn::c45::train(&table, method)?;
    let right = table
        .cases
        .iter()
        .filter(|c| tree.classify(&c.values).class == c.class)
        .count();
    Ok(TreeModel {
        layer: learn::l2::NAME.into(),
        provenance: TreeProvenance {
            dataset_hash: d.hash().to_owned(),
            examples: table.cases.len() as u64,
            method: method.clone(),
            lockerroom_version: learn::VERSION.into(),
            training_accuracy: 100.0 * right as f64 / table.cases.len() as f64,
        },
        tree,
    })
}

/// `learn train pass` (on the trials up to the `examples`-th with F2, when given).
pub fn train(dir: &Path, out: &Path, method: &C45Params, examples: Option<usize>) -> Result<()> {
    let started = Instant::now();
    let (d, _, mut trials) = read_pass_dataset(dir)?;
    if let Some(k) = examples {
        let mut n = 0;
        let end = trials
            .iter()
            .position(|t| {
                n += usize::from(t.features.is_some());
                n >= k
            })
            .map(|i| i + 1);
        match end {
            Some(e) if k > 0 => trials.truncate(e),
            _ => bail!(
                "{}: {n} training examples, fewer than --examples {k}",
                dir.display()
            ),
        }
    }
    let model = fit(&d, &trials, method)?;
    // Loads back as h2, or it is not written.
    let h = H2::from_model(model)?;
    h.model().save(out)?;
    let t = h.tree();
    println!(
        "TRAINED examples={} leaves={} size={} training_accuracy={:.1}% seconds={:.1} out={}",
        h.model().provenance.examples,
        t.leaves(),
        t.size(),
        h.model().provenance.training_accuracy,
        started.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}

/// `learn show pass`.
pub fn show(model: Option<&Path>) -> Result<()> {
    let h = h2(model)?;
    let p = &h.model().provenance;
    println!(
        "h2 (L2, pass evaluation): C4.5 tree, {} leaves, {} nodes; trained on {} examples (dataset {}), \
         training accuracy {:.1}%, CF {} min cases {}, lockerroom {}\n",
        h.tree().leaves(),
        h.tree().size(),
        p.examples,
        p.dataset_hash,
        p.training_accuracy,
        p.method.cf,
        p.method.min_cases,
        p.lockerroom_version
    );
    print!("{}", h.tree().dump());
    Ok(())
}

fn pct(n: u64, of: u64) -> f64 {
    if of == 0 {
        0.0
    } else {
        100.0 * n as f64 / of as f64
    }
}

/// `learn table4`.
pub async fn table4(
    trials: usize,
    seed: u64,
    model: Option<&Path>,
    how: Interceptor,
    s: &ServerArgs,
) -> Result<()> {
    let started = Instant::now();
    let params = pass_params(s)?;
    let h = Arc::new(h2(model)?);
    let setups = PassSetup::list(&params, seed, TEST_STREAM, trials);
    let mut sc =
        PassScenario::start(target(s, seed.wrapping_add(TEST_STREAM))?, params.clone()).await?;
    let pb = bar((3 * trials) as u64, "table 4");
    let mut results = Vec::new();
    for chooser in [
        PassChooser::Tree(h.clone()),
        PassChooser::Random,
        PassChooser::Analytic,
    ] {
        let got = sc.run(&setups, &chooser, &how, 0, &pb).await;
        match got {
            Ok(g) => results.push((chooser.kind(), g)),
            Err(e) => {
                pb.finish_and_clear();
                sc.finish().await;
                return Err(e);
            }
        }
    }
    pb.finish_and_clear();
    let cycles = sc.cycles;
    sc.finish().await;

    println!(
        "Table 4 (L2, pass evaluation by a C4.5 tree): {trials} trials, seed {seed}; the passer \
         chooses among {} receivers with {} opponents; receivers and opponents intercept with {}.\n",
        params.teammates,
        params.opponents,
        match how {
            Interceptor::Learned(_) => "h1",
            Interceptor::Analytic => "the analytic interception",
        }
    );
    let tree_trials = &results[0].1;
    let overall = PassTally::of(tree_trials);
    println!(
        "| confidence of the chosen pass | n | success % | failure % | miss % | paper: n | paper: S / F / M % |"
    );
    println!("|---|---|---|---|---|---|---|");
    let (ps, pf, pm) = PAPER_OVERALL;
    println!(
        "| all | {} | **{:.1}** | {:.1} | {:.1} | 5000 | {ps:.0} / {pf:.0} / {pm:.0} |",
        overall.total(),
        overall.success_pct().percent(),
        overall.failure_pct().percent(),
        overall.miss_pct().percent()
    );
    let bins = learn::l2::bins(tree_trials);
    for k in (0..10).rev() {
        let b = bins[k];
        if b.total() == 0 {
            continue;
        }
        let lo = k as f64 / 10.0;
        let paper = PAPER_BINS
            .iter()
            .find(|x| (x.0 - lo).abs() < 1e-9)
            .map_or("– | –".to_owned(), |x| {
                format!("{} | {:.0} / {:.0} / {:.0}", x.2, x.3, x.4, x.5)
            });
        println!(
            "| {lo:.1}–{:.1} | {} | {:.1} | {:.1} | {:.1} | {paper} |",
            lo + 0.1,
            b.total(),
            pct(b.success, b.total()),
            pct(b.failure, b.total()),
            pct(b.miss, b.total())
        );
    }
    let predicted_miss = tree_trials.iter().filter(|t| t.o2 == Some(0.0)).count();
    let no_features = tree_trials.iter().filter(|t| t.features.is_none()).count();
    println!(
        "\n(|O2| bins; {predicted_miss} chosen passes were predicted misses (O2 = 0, bin 0.0); \
         {no_features} trials the passer saw no receiver and passed at random.)\n"
    );
    for (c, t) in &results {
        println!("{}", table4_line(*c, &PassTally::of(t)));
    }
    let agree = |a: Chooser, b: Chooser| {
        let x = &results.iter().find(|r| r.0 == a).map(|r| &r.1);
        let y = &results.iter().find(|r| r.0 == b).map(|r| &r.1);
        match (x, y) {
            (Some(x), Some(y)) => x
                .iter()
                .zip(y.iter())
                .filter(|(p, q)| p.receiver == q.receiver)
                .count(),
            _ => 0,
        }
    };
    println!(
        "TABLE4_AGREE tree_random={} tree_analytic={} n={trials}",
        agree(Chooser::Tree, Chooser::Random),
        agree(Chooser::Tree, Chooser::Analytic)
    );
    println!(
        "TABLE4_TIME seconds={:.1} cycles={cycles}",
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// A table from an ARFF file, or from a pass dataset (folder, .csv or .json).
pub fn read_table(path: &Path) -> Result<Table> {
    if path.extension().is_some_and(|e| e == "arff") {
        return Ok(learn::arff::read(path)?);
    }
    let (_, _, trials) = read_pass_dataset(path)?;
    Ok(training_table(&trials))
}

/// `learn c45`: C4.5 with its defaults on a table: the whole-data tree's size, and
/// stratified k-fold cross-validation (the folds can be written out as ARFF pairs, so
/// J48 runs on exactly the same folds).
pub fn c45(
    file: &Path,
    cv: usize,
    seed: u64,
    folds_out: Option<&PathBuf>,
    arff_out: Option<&PathBuf>,
    dump: bool,
) -> Result<()> {
    let t = read_table(file)?;
    let name = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "data".into());
    if let Some(p) = arff_out {
        std::fs::write(p, learn::arff::write(&t, &name))
            .with_context(|| format!("writing {}", p.display()))?;
    }
    let p = C45Params::default();
    let started = Instant::now();
    let tree = learn::c45::train(&t, &p)?;
    let train_secs = started.elapsed().as_secs_f64();
    if dump {
        print!("{}", tree.dump());
    }
    println!(
        "C45_TREE file={} cases={} attributes={} leaves={} size={} seconds={train_secs:.2}",
        file.display(),
        t.cases.len(),
        t.attributes.len(),
        tree.leaves(),
        tree.size()
    );
    if cv >= 2 {
        if cv > t.cases.len() {
            bail!("--cv {cv}: more folds than the {} cases", t.cases.len());
        }
        let folds = learn::c45::folds(&t, cv, seed);
        if let Some(dir) = folds_out {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            for k in 0..cv {
                let train = learn::c45::subset(&t, &folds, |g| g != k);
                let test = learn::c45::subset(&t, &folds, |g| g == k);
                for (what, part) in [("train", &train), ("test", &test)] {
                    let f = dir.join(format!("fold{k}-{what}.arff"));
                    std::fs::write(&f, learn::arff::write(part, &name))
                        .with_context(|| format!("writing {}", f.display()))?;
                }
            }
        }
        let pb = ProgressBar::hidden();
        let r = learn::c45::cross_validate(&t, &folds, &p)?;
        drop(pb);
        println!(
            "C45_CV file={} folds={cv} seed={seed} accuracy={:.2}% correct={} of={} mean_size={:.1} mean_leaves={:.1}",
            file.display(),
            r.accuracy(),
            r.correct,
            r.total,
            r.mean_size,
            r.mean_leaves
        );
    }
    Ok(())
}
