//! `lockerroom experiment`: many games, one harness.
//!
//! Module map:
//! - this file: the experiment kinds (the subcommands) and the plan each one expands
//!   into: one [`harness::GameSpec`] per game, with its seed and both teams' set-ups;
//! - [`harness`]: plays a plan, `--jobs` games at a time, each a `lockerroom match` child
//!   with its own embedded server, routers and 22 players; one CSV row per game as it
//!   ends; `--resume DIR` plays only the games the CSV lacks;
//! - [`measure`]: the per-game measures, from the game log and the players' match logs;
//! - [`report`]: the markdown table and the PNG plots, from the CSV alone
//!   (`experiment report DIR` redraws them);
//! - [`soak`]: `experiment soak`, memory and stalls over many games;
//! - [`versus`]: `experiment versus`, our `lockerroom team` against another team's
//!   `start.sh` on rcssserver or ours, each game in a private network namespace, and
//!   the measures that say why a game was lost (`versus.csv`).
//!
//! Every game is reproducible: the match holds its first `(think)` for everyone, applies
//! each round's commands in a fixed order, and (by default here) the bus delivers in
//! lockstep, so the seed in a CSV row replays that game (`lockerroom match --seed S ...`,
//! the row's `command` column).

pub mod harness;
pub mod measure;
pub mod report;
mod soak;
pub mod versus;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use clap::{Parser, Subcommand};

use super::player::{CommsMode, Delivery};
use harness::{GameSpec, Team};

#[derive(Debug, Parser)]
pub struct Args {
    #[command(subcommand)]
    pub kind: Kind,
}

#[derive(Debug, Subcommand)]
pub enum Kind {
    /// N short matches back to back: memory per process kind, crashes and stalls.
    Soak(soak::SoakArgs),
    /// One team under in-play communication loss (q, rate, latency, range) against a
    /// fixed opponent: the measures against q, with 95% intervals.
    CommsLoss(CommsLossArgs),
    /// The paper's Table 5: the flexible team against the same agent with flexible
    /// positioning off.
    FlexibleVsRigid(FlexibleVsRigidArgs),
    /// A round-robin of the shipped formations, the switch rule off: win/draw/loss and
    /// goal matrices and a heat map.
    Formations(FormationsArgs),
    /// Our team against a base team (a `start.sh` with helios-base's conventions) on the
    /// real rcssserver and/or ours, each game in its own private network namespace.
    Versus(VersusArgs),
    /// Redraw an experiment's table and plots from its CSV alone.
    Report(ReportArgs),
}

/// What every experiment takes.
#[derive(Debug, Clone, clap::Args)]
pub struct Common {
    /// Games at once (each with its own server, routers and 22 players); default the
    /// core count.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Length of a half, in cycles (a whole number of seconds: 10 cycles each);
    /// default 1000, and a full-length 3000 for `versus`.
    #[arg(long)]
    pub half_time: Option<u32>,
    /// Seed of game 1 at every point (game k uses seed + k - 1, so points are paired).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The run's folder: games.csv, report.md, the PNGs, and each game's logs.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Go on with the run in DIR: its own arguments, only the games its CSV lacks.
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// How team messages travel during play.
    #[arg(long, value_enum, default_value = "bus")]
    pub comms: CommsMode,
    /// How the bus delivers: lockstep (reproducible, the default here) or asap.
    #[arg(long, value_enum, default_value = "lockstep")]
    pub bus_delivery: Delivery,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Opponent {
    /// The rigid team (flexible positioning off).
    Rigid,
    /// The flexible team with no in-play communication (q = 0).
    Flexible,
}

#[derive(Debug, clap::Args)]
pub struct CommsLossArgs {
    /// The arrival probabilities q to play at.
    #[arg(long, value_delimiter = ',', value_parser = bus::args::parse_q,
          default_value = "0,0.1,0.25,0.5,0.75,0.9,1")]
    pub q: Vec<f64>,
    /// A rate limit X/Y (messages per cycles) at every point.
    #[arg(long, value_parser = bus::args::parse_rate)]
    pub rate: Option<(u32, u32)>,
    /// Latency in cycles at every point.
    #[arg(long)]
    pub latency: Option<u32>,
    /// Range in metres at every point.
    #[arg(long, value_parser = bus::args::parse_range)]
    pub range: Option<f64>,
    /// The fixed opponent.
    #[arg(long, value_enum, default_value = "flexible")]
    pub opponent: Opponent,
    /// Games per point.
    #[arg(long, default_value_t = 4)]
    pub games: u32,
    #[command(flatten)]
    pub common: Common,
}

#[derive(Debug, clap::Args)]
pub struct FlexibleVsRigidArgs {
    /// Games (the paper played 38). The flexible team takes the left side in odd games
    /// and the right in even ones.
    #[arg(long, default_value_t = 38)]
    pub games: u32,
    #[command(flatten)]
    pub common: Common,
}

#[derive(Debug, clap::Args)]
pub struct FormationsArgs {
    /// The formations (of the default agreement) to play; default all of them.
    #[arg(long, value_delimiter = ',')]
    pub formations: Vec<String>,
    /// Games per ordered pair (so each pair plays twice this, both sides).
    #[arg(long, default_value_t = 3)]
    pub games: u32,
    #[command(flatten)]
    pub common: Common,
}

#[derive(Debug, clap::Args)]
pub struct VersusArgs {
    /// The opponent's start script (`-h HOST -p PORT -t TEAM`, as helios-base's).
    #[arg(long, value_name = "PATH/start.sh")]
    pub opponent: PathBuf,
    /// Its team name on the server (default: from its folder, `helios-base` → HELIOS).
    #[arg(long)]
    pub opponent_name: Option<String>,
    /// The servers to play on, each a point of the run, alternating game by game:
    /// `embedded` (ours) and/or `rcssserver=PATH`.
    #[arg(long, value_delimiter = ',', value_parser = versus::parse_server,
          default_value = "embedded")]
    pub server: Vec<versus::ServerKind>,
    /// Games on each server. Ours takes the left side in odd games, the right in even.
    #[arg(long, default_value_t = 10)]
    pub games: u32,
    /// Our team's name on the server.
    #[arg(long, default_value = "LOCKER")]
    pub team: String,
    /// Our locker-room agreement (a file or a shipped name).
    #[arg(long)]
    pub agreement: Option<PathBuf>,
    /// Seconds a game may take before it is stopped and counted as failed (default:
    /// 60 + a second for every 20 cycles).
    #[arg(long)]
    pub timeout: Option<u64>,
    /// Our players record their transcripts, with every decision, into each game's
    /// `record/` folder.
    #[arg(long)]
    pub record: bool,
    #[command(flatten)]
    pub common: Common,
}

#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// The run's folder (with games.csv).
    pub dir: PathBuf,
}

pub fn run(args: Args) -> Result<()> {
    match args.kind {
        Kind::Soak(a) => soak::soak(a),
        Kind::Report(a) => {
            let md = report::write(&a.dir)?;
            println!("{md}");
            Ok(())
        }
        kind => {
            // A resumed run takes its own arguments back from its folder.
            let (kind, argv) = match resume_dir(&kind) {
                Some(dir) => {
                    let argv = harness::read_argv(&dir)?;
                    let parsed = Args::try_parse_from(
                        std::iter::once("experiment".to_string()).chain(argv.iter().cloned()),
                    )
                    .map_err(|e| anyhow!("{}: the saved arguments: {e}", dir.display()))?;
                    let mut kind = parsed.kind;
                    let jobs = common(&kind).and_then(|c| c.jobs);
                    if let Some(c) = common_mut(&mut kind) {
                        c.out = Some(dir.clone());
                        c.jobs = jobs;
                    }
                    (kind, argv)
                }
                None => {
                    // The arguments after `experiment`, saved for --resume.
                    let argv: Vec<String> = std::env::args()
                        .skip_while(|a| a != "experiment")
                        .skip(1)
                        .collect();
                    (kind, argv)
                }
            };
            let c = common(&kind)
                .cloned()
                .ok_or_else(|| anyhow!("no common flags"))?;
            let dir = c.out.clone().unwrap_or_else(|| {
                PathBuf::from("experiments").join(match &kind {
                    Kind::CommsLoss(_) => "comms-loss",
                    Kind::FlexibleVsRigid(_) => "flexible-vs-rigid",
                    Kind::Versus(_) => "versus",
                    _ => "formations",
                })
            });
            std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
            let plan = plan(&kind, &dir)?;
            harness::save_argv(&dir, &argv)?;
            let jobs = c.jobs.unwrap_or_else(|| {
                std::thread::available_parallelism().map_or(2, std::num::NonZeroUsize::get)
            });
            if jobs == 0 {
                bail!("--jobs must be at least 1");
            }
            harness::play(&dir, &plan, jobs, c.quiet)?;
            let md = report::write(&dir)?;
            println!("{md}");
            Ok(())
        }
    }
}

fn common(k: &Kind) -> Option<&Common> {
    match k {
        Kind::CommsLoss(a) => Some(&a.common),
        Kind::FlexibleVsRigid(a) => Some(&a.common),
        Kind::Formations(a) => Some(&a.common),
        Kind::Versus(a) => Some(&a.common),
        _ => None,
    }
}

fn common_mut(k: &mut Kind) -> Option<&mut Common> {
    match k {
        Kind::CommsLoss(a) => Some(&mut a.common),
        Kind::FlexibleVsRigid(a) => Some(&mut a.common),
        Kind::Formations(a) => Some(&mut a.common),
        Kind::Versus(a) => Some(&mut a.common),
        _ => None,
    }
}

fn resume_dir(k: &Kind) -> Option<PathBuf> {
    common(k).and_then(|c| c.resume.clone())
}

/// The `lockerroom match` flags every game of a run shares.
fn match_flags(c: &Common) -> Vec<String> {
    vec![
        "--half-time".into(),
        c.half_time.unwrap_or(1000).to_string(),
        "--comms".into(),
        c.comms.as_str().into(),
        "--bus-delivery".into(),
        c.bus_delivery.as_str().into(),
    ]
}

/// The games an experiment plays, in order.
fn plan(kind: &Kind, dir: &Path) -> Result<Vec<GameSpec>> {
    let mut out = Vec::new();
    match kind {
        Kind::CommsLoss(a) => {
            if a.games == 0 {
                bail!("--games must be at least 1");
            }
            if a.q.is_empty() {
                bail!("--q needs at least one arrival probability");
            }
            let mut refine = String::new();
            if let Some((x, y)) = a.rate {
                refine.push_str(&format!(",rate={x}/{y}"));
            }
            if let Some(l) = a.latency {
                refine.push_str(&format!(",latency={l}"));
            }
            if let Some(r) = a.range {
                refine.push_str(&format!(",range={r}"));
            }
            let opponent = match a.opponent {
                Opponent::Rigid => Team::rigid("Fixed"),
                Opponent::Flexible => Team::flexible("Fixed").shaped("lossy,q=0"),
            };
            for q in &a.q {
                for g in 0..a.games {
                    let left = Team::flexible("Lossy").shaped(&format!("lossy,q={q}{refine}"));
                    out.push(GameSpec::new(
                        out.len(),
                        "comms-loss",
                        format!("q={q}"),
                        g + 1,
                        a.common.seed + u64::from(g),
                        left,
                        opponent.clone(),
                        match_flags(&a.common),
                    ));
                }
            }
        }
        Kind::FlexibleVsRigid(a) => {
            if a.games == 0 {
                bail!("--games must be at least 1");
            }
            for g in 0..a.games {
                let (f, r) = (Team::flexible("Flexible"), Team::rigid("Rigid"));
                let (left, right) = if g % 2 == 0 { (f, r) } else { (r, f) };
                out.push(GameSpec::new(
                    out.len(),
                    "flexible-vs-rigid",
                    "flexible-vs-rigid".into(),
                    g + 1,
                    a.common.seed + u64::from(g),
                    left,
                    right,
                    match_flags(&a.common),
                ));
            }
        }
        Kind::Formations(a) => {
            if a.games == 0 {
                bail!("--games must be at least 1");
            }
            let files = formation_agreements(&a.formations, &dir.join("agreements"))?;
            if files.len() < 2 {
                bail!("--formations needs at least two formations for a round-robin");
            }
            for (i, (fa, pa)) in files.iter().enumerate() {
                for (j, (fb, pb)) in files.iter().enumerate() {
                    if i == j {
                        continue;
                    }
                    for g in 0..a.games {
                        out.push(GameSpec::new(
                            out.len(),
                            "formations",
                            format!("{fa} vs {fb}"),
                            g + 1,
                            a.common.seed + u64::from(g),
                            Team::formation(fa, pa),
                            Team::formation(fb, pb),
                            match_flags(&a.common),
                        ));
                    }
                }
            }
        }
        Kind::Versus(a) => {
            if a.games == 0 {
                bail!("--games must be at least 1");
            }
            if a.server.is_empty() {
                bail!("--server needs at least one server");
            }
            if !a.opponent.is_file() {
                bail!(
                    "--opponent {}: no such file (a team's start.sh, such as ../shared/reference/helios-base/bin/start.sh)",
                    a.opponent.display()
                );
            }
            let half_time = a.common.half_time.unwrap_or(3000);
            if half_time == 0 || half_time % 10 != 0 {
                bail!(
                    "--half-time {half_time}: a whole number of seconds (a multiple of 10 cycles) for rcssserver's half_time"
                );
            }
            let name = a
                .opponent_name
                .clone()
                .unwrap_or_else(|| versus::opponent_name(&a.opponent));
            if name == a.team {
                bail!("--team and the opponent are both named {name}; give --opponent-name");
            }
            let opponent = std::fs::canonicalize(&a.opponent)
                .with_context(|| format!("--opponent {}", a.opponent.display()))?;
            let mut team_flags = vec!["--comms".to_string(), a.common.comms.as_str().into()];
            if let Some(p) = &a.agreement {
                team_flags.extend(["--agreement".into(), p.display().to_string()]);
            }
            if a.record {
                team_flags.push("--record".into());
                team_flags.push("{game}/record".into());
            }
            let timeout = a.timeout.unwrap_or(60 + u64::from(half_time) / 10);
            // Games alternate between the servers, so a run stopped half-way has
            // about as many games on each.
            for g in 0..a.games {
                for server in &a.server {
                    let ours_left = g % 2 == 0;
                    let us = harness::Team::named(&a.team, "lockerroom");
                    let them = harness::Team::named(&name, &format!("opponent:{name}"));
                    let (left, right) = if ours_left { (us, them) } else { (them, us) };
                    let spec = GameSpec::new(
                        out.len(),
                        "versus",
                        server.name().into(),
                        g + 1,
                        a.common.seed + u64::from(g),
                        left,
                        right,
                        Vec::new(),
                    )
                    .against(versus::VersusGame {
                        server: server.clone(),
                        opponent: opponent.clone(),
                        opponent_name: name.clone(),
                        team_name: a.team.clone(),
                        ours_left,
                        half_time,
                        team_flags: team_flags.clone(),
                        timeout: std::time::Duration::from_secs(timeout),
                    });
                    out.push(spec);
                }
            }
        }
        Kind::Soak(_) | Kind::Report(_) => {}
    }
    Ok(out)
}

/// One agreement file per formation: the default agreement starting in it, with the
/// switch rule off (no cases), so a game measures the formation itself.
fn formation_agreements(wanted: &[String], dir: &Path) -> Result<Vec<(String, PathBuf)>> {
    let base = config::Agreement::shipped("default")
        .ok_or_else(|| anyhow!("the default agreement is not shipped"))?
        .map_err(|e| anyhow!("the default agreement: {e}"))?;
    let names: Vec<String> = base
        .doc()
        .formations
        .iter()
        .map(|f| f.name.clone())
        .collect();
    let chosen: Vec<String> = if wanted.is_empty() {
        names.clone()
    } else {
        for w in wanted {
            if !names.contains(w) {
                bail!(
                    "--formations: unknown formation {w:?}; the default agreement has {}",
                    names.join(", ")
                );
            }
        }
        wanted.to_vec()
    };
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut out = Vec::new();
    for f in chosen {
        let mut doc = base.clone().into_doc();
        doc.initial_formation = f.clone();
        doc.switch_rule.cases.clear();
        doc.version = format!("formation-{f}");
        doc.description = format!("The default agreement in {f} throughout (no switch rule).");
        let a = config::Agreement::from_doc(doc, &format!("formation {f}"))
            .map_err(|e| anyhow!("the {f} agreement: {e}"))?;
        let text = a
            .doc()
            .canonical_toml()
            .map_err(|e| anyhow!("writing the {f} agreement: {e}"))?;
        let path = dir.join(format!("{f}.toml"));
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        out.push((f, path));
    }
    Ok(out)
}
