//! `lockerroom trace-check FILE...`: replay rcssserver physics traces against the
//! embedded server's simulation core (`server::sim::trace`) and report how far apart
//! they are.
//!
//! Per-file summaries go to stderr (with `-v`, the worst samples too); stdout gets
//! exactly one line:
//! `checked N samples, K outside tolerance, max position error E m, max velocity error V m/s`.
//! The exit status is 1 when any sample is outside tolerance, so scripts can rely on it.

use std::path::PathBuf;

use anyhow::{Context, Result};
use server::sim::trace::{self, Report};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Trace transcripts (`*.txt`); companion transcripts (`STEM.NAME.txt`) and game
    /// logs (`STEM.rcg.txt`) next to them are picked up automatically.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
}

pub fn run(args: Args, verbose: bool) -> Result<()> {
    let reports = trace::check_files(&args.files).context("replaying the traces")?;
    let mut total = Report {
        name: "total".into(),
        ..Report::default()
    };
    let mut text = String::new();
    for r in &reports {
        r.describe(&mut text);
        if verbose {
            r.describe_worst(&mut text);
        }
        total.merge(r);
    }
    eprint!("{text}");
    println!("{}", total.summary_line());
    if total.outside > 0 {
        std::process::exit(1);
    }
    Ok(())
}
