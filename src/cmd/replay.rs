//! `lockerroom replay FILE.rcg[.gz]`: replay a game log in the browser.
//!
//! Decodes the log (rcssserver's or ours; gzip or plain), reports every bad line with
//! its number and byte offset, and serves the web monitor's replay page (play/pause,
//! seek by cycle, speed x0.5 to x16, next goal) on `--web` (127.0.0.1:8080) until
//! Ctrl-C. `--check` only decodes and prints a summary.

use std::net::SocketAddr;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use bridge::rcg;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The game log (`.rcg` or `.rcg.gz`).
    pub file: PathBuf,
    /// Address of the web page.
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub web: SocketAddr,
    /// Decode only: print the summary and the bad lines, serve nothing.
    #[arg(long)]
    pub check: bool,
}

pub fn run(args: Args) -> Result<()> {
    let bytes = std::fs::read(&args.file)
        .with_context(|| format!("cannot read {}", args.file.display()))?;
    let parsed = rcg::decode_file_bytes(&bytes);
    let name = args.file.display().to_string();
    let errors: Vec<String> = parsed
        .errors
        .iter()
        .map(|e| format!("{name}: {e}"))
        .collect();
    for e in &errors {
        eprintln!("{e}");
    }
    let frames = rcg::frames(&parsed.records);
    let (first, last) = match (frames.first(), frames.last()) {
        (Some(a), Some(b)) => (a.show.time, b.show.time),
        _ => bail!(
            "{name} has no show lines to replay ({} bad lines)",
            errors.len()
        ),
    };
    let end = frames.last().map(|f| &f.team);
    println!(
        "{name}: {} records, {} frames, cycles {first}-{last}, {} {}-{} {}, {} bad lines",
        parsed.records.len(),
        frames.len(),
        end.and_then(|t| t.left.as_deref()).unwrap_or("null"),
        end.map_or(0, |t| t.score_l),
        end.map_or(0, |t| t.score_r),
        end.and_then(|t| t.right.as_deref()).unwrap_or("null"),
        errors.len()
    );
    if args.check {
        return Ok(());
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()?;
    rt.block_on(async move {
        let served = monitor::serve_replay(args.web, &frames, &name, &errors).await?;
        println!("replaying at {}  (Ctrl-C stops)", served.url());
        tokio::signal::ctrl_c().await?;
        served.stop().await;
        Ok(())
    })
}
