//! `lockerroom decode FILE...`: check rcssserver transcripts against the codec.
//!
//! Reads the fixture transcript format (`<`/`>` lines, `#` lines skipped), prints each
//! failure, then exactly `decoded N messages, M failed` (other tools read that line),
//! and exits 1 when M > 0. A malformed client command that the real server also
//! refused (it answered with an error) counts as decoded: the codec agreed with
//! rcssserver.

use std::path::PathBuf;

use anyhow::{Context, Result};
use bridge::check::{LineOutcome, Tally, check_line};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Transcript files (`<dir> <port> <cycle> <payload>` lines).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
}

pub fn run(args: Args) -> Result<()> {
    let tally = decode_files(&args.files, &mut std::io::stdout())?;
    if tally.failed > 0 {
        std::process::exit(1);
    }
    Ok(())
}

/// Decode the files, writing failures and the closing line to `out`.
pub fn decode_files(files: &[PathBuf], out: &mut impl std::io::Write) -> Result<Tally> {
    let mut tally = Tally::default();
    for path in files {
        let text = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        let lines = bridge::transcript::parse(&text)
            .map_err(|e| anyhow::anyhow!("{}:{}", path.display(), e))?;
        for i in 0..lines.len() {
            match check_line(&lines, i) {
                LineOutcome::Ok => tally.decoded += 1,
                LineOutcome::RejectedAsServerDid => {
                    tally.decoded += 1;
                    tally.rejected_as_server_did += 1;
                }
                LineOutcome::Failed(why) => {
                    tally.failed += 1;
                    writeln!(
                        out,
                        "{}:{}: {why}\n    {}",
                        path.display(),
                        lines[i].line,
                        String::from_utf8_lossy(&lines[i].payload)
                    )?;
                }
            }
        }
    }
    tracing::info!(
        rejected = tally.rejected_as_server_did,
        "malformed client commands refused as rcssserver did"
    );
    writeln!(
        out,
        "decoded {} messages, {} failed",
        tally.decoded + tally.failed,
        tally.failed
    )?;
    Ok(tally)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_failures_and_keeps_the_closing_line() {
        let dir = std::env::temp_dir().join(format!("lockerroom-decode-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("t.txt");
        std::fs::write(
            &f,
            "# a comment\n> 6000 0 (init Alpha (version 19))\n< 6000 0 (init l 1 before_kick_off)\n< 6000 0 (bogus 1)\n> 6000 0 (foo)\n< 6000 0 (error illegal_command_form)\n",
        )
        .unwrap();
        let mut out = Vec::new();
        let t = decode_files(&[f], &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(t.failed, 1, "{text}");
        assert_eq!(t.rejected_as_server_did, 1);
        assert!(text.ends_with("decoded 5 messages, 1 failed\n"), "{text}");
        assert!(text.contains("t.txt:4:"), "{text}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
