//! `lockerroom bench decide FILE...`: the decision-time benchmark over recorded matches
//! (`bench server`, the server's CPU per cycle, is [`super::bench_server`]).
//!
//! Record a match with `lockerroom match --record DIR` (every player writes its
//! transcript), then replay each transcript through a fresh agent and time every
//! decision: from the cycle's last percept (`(think)`) to the commands ready to send.

use std::path::PathBuf;

use agents::replay::{quantile_us, replay};
use anyhow::{Context, Result};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

#[derive(Debug, clap::Subcommand)]
pub enum What {
    /// Replay recorded player transcripts and report decision times (p50, p99).
    Decide {
        /// Player transcripts (`lockerroom player --record FILE`).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Replay as the rigid team.
        #[arg(long)]
        rigid: bool,
        /// Replay each file this many times (to steady the figures).
        #[arg(long, default_value_t = 3)]
        repeat: u32,
    },
    /// The server's CPU per cycle with 22 clients that only answer `(done)`, synch mode,
    /// logging off; ours, and the real rcssserver's side by side with --rcssserver.
    Server {
        /// A real rcssserver binary to measure beside ours.
        #[arg(long)]
        rcssserver: Option<PathBuf>,
        /// Cycles of each match (two halves).
        #[arg(long, default_value_t = 6000)]
        cycles: u32,
        /// Runs of each server, alternating; the medians are reported.
        #[arg(long, default_value_t = 3)]
        runs: u32,
        /// Where each run's server logs go (default a folder under the temp dir).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

pub fn run(args: Args) -> Result<()> {
    match args.what {
        What::Decide {
            files,
            rigid,
            repeat,
        } => decide(&files, rigid, repeat),
        What::Server {
            rcssserver,
            cycles,
            runs,
            out,
        } => super::bench_server::run(rcssserver, cycles, runs, out),
    }
}

fn decide(files: &[PathBuf], rigid: bool, repeat: u32) -> Result<()> {
    let agreement = config::Agreement::default_shipped();
    let mut all = Vec::new();
    let mut percepts = Vec::new();
    for f in files {
        let text = std::fs::read(f).with_context(|| format!("reading {}", f.display()))?;
        let lines = bridge::transcript::parse(&text)
            .map_err(|e| anyhow::anyhow!("{}: {e}", f.display()))?;
        let mut mine = Vec::new();
        for _ in 0..repeat.max(1) {
            let t = replay(&lines, &agreement, rigid);
            mine.extend(t.decisions);
            percepts.extend(t.percepts);
        }
        println!(
            "{}: {} decisions, p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
            f.display(),
            mine.len(),
            quantile_us(&mine, 0.5),
            quantile_us(&mine, 0.99),
            quantile_us(&mine, 1.0)
        );
        all.extend(mine);
    }
    let both: Vec<_> = all
        .iter()
        .zip(percepts.iter())
        .map(|(a, b)| *a + *b)
        .collect();
    println!(
        "DECISION decisions={} p50_us={:.1} p99_us={:.1} cpu_per_cycle_p50_us={:.1} (decision + percept handling)",
        all.len(),
        quantile_us(&all, 0.5),
        quantile_us(&all, 0.99),
        quantile_us(&both, 0.5)
    );
    Ok(())
}
