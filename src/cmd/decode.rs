//! `lockerroom decode FILE...`: check rcssserver transcripts and game logs against
//! the codec.
//!
//! A file is a game log when it starts with `ULG` or is gzip (`.rcg`, `.rcg.gz`,
//! the fixtures' `*.rcg.txt`): every line must decode and re-encode byte for byte, as
//! rcssserver wrote it. Anything else is read as the fixture transcript format
//! (`<`/`>` lines, `#` lines skipped). A file that is neither, or cannot be read, is
//! reported in one line and skipped; the rest are still checked.
//!
//! Prints each failure, then exactly
//! `decoded N messages, M failed (F files: T transcripts, G game logs, S skipped)`
//! (other tools read the line up to the parenthesis), and exits 1 when M > 0. A
//! malformed client command that the real server also refused (it answered with an
//! error) counts as decoded: the codec agreed with rcssserver.

use std::path::PathBuf;

use anyhow::Result;
use bridge::check::{LineOutcome, Tally, check_line};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Transcript files (`<dir> <port> <cycle> <payload>` lines) and game logs.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
}

pub fn run(args: Args) -> Result<()> {
    let tally = decode_files(&args.files, &mut std::io::stdout())?;
    if tally.messages.failed > 0 {
        std::process::exit(1);
    }
    Ok(())
}

/// What [`decode_files`] found.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct FileTally {
    pub messages: Tally,
    pub transcripts: usize,
    pub game_logs: usize,
    /// Files that could not be read, or are neither a transcript nor a game log.
    pub skipped: usize,
}

/// Decode the files, writing failures and the closing line to `out`.
pub fn decode_files(files: &[PathBuf], out: &mut impl std::io::Write) -> Result<FileTally> {
    let mut t = FileTally::default();
    for path in files {
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) => {
                t.skipped += 1;
                writeln!(out, "{}: skipped: cannot read it: {e}", path.display())?;
                continue;
            }
        };
        if bytes.starts_with(b"ULG") || bytes.starts_with(&[0x1f, 0x8b]) {
            t.game_logs += 1;
            check_game_log(path, &bytes, &mut t.messages, out)?;
            continue;
        }
        let lines = match bridge::transcript::parse(&bytes) {
            Ok(l) => l,
            Err(e) => {
                t.skipped += 1;
                writeln!(
                    out,
                    "{}: skipped: neither a transcript nor a game log ({e})",
                    path.display()
                )?;
                continue;
            }
        };
        t.transcripts += 1;
        for i in 0..lines.len() {
            match check_line(&lines, i) {
                LineOutcome::Ok => t.messages.decoded += 1,
                LineOutcome::RejectedAsServerDid => {
                    t.messages.decoded += 1;
                    t.messages.rejected_as_server_did += 1;
                }
                LineOutcome::Failed(why) => {
                    t.messages.failed += 1;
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
        rejected = t.messages.rejected_as_server_did,
        "malformed client commands refused as rcssserver did"
    );
    writeln!(
        out,
        "decoded {} messages, {} failed ({} files: {} transcripts, {} game logs, {} skipped)",
        t.messages.decoded + t.messages.failed,
        t.messages.failed,
        files.len(),
        t.transcripts,
        t.game_logs,
        t.skipped
    )?;
    Ok(t)
}

/// Every record of a game log decodes, and a plain-text log re-encodes line for line
/// (rcssserver's logs are written by the same rules as ours).
fn check_game_log(
    path: &std::path::Path,
    bytes: &[u8],
    tally: &mut Tally,
    out: &mut impl std::io::Write,
) -> Result<()> {
    let parsed = bridge::rcg::decode_file_bytes(bytes);
    for e in &parsed.errors {
        tally.failed += 1;
        writeln!(out, "{}:{}: {e}", path.display(), e.line)?;
    }
    if bytes.starts_with(&[0x1f, 0x8b]) {
        tally.decoded += parsed.records.len();
        return Ok(());
    }
    let mut buf = Vec::new();
    for (i, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line = raw.strip_suffix(b"\r").unwrap_or(raw);
        let Ok(Some(record)) = bridge::rcg::decode_line(line) else {
            continue; // blank, or an error reported above
        };
        buf.clear();
        record.encode(&mut buf);
        if buf == line {
            tally.decoded += 1;
        } else {
            tally.failed += 1;
            writeln!(
                out,
                "{}:{}: re-encodes differently\n    log:  {}\n    ours: {}",
                path.display(),
                i + 1,
                String::from_utf8_lossy(line),
                String::from_utf8_lossy(&buf)
            )?;
        }
    }
    Ok(())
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
        assert_eq!(t.messages.failed, 1, "{text}");
        assert_eq!(t.messages.rejected_as_server_did, 1);
        assert!(
            text.ends_with(
                "decoded 5 messages, 1 failed (1 files: 1 transcripts, 0 game logs, 0 skipped)\n"
            ),
            "{text}"
        );
        assert!(text.contains("t.txt:4:"), "{text}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Issue 12: the fixture folders hold a README and game logs beside the
    /// transcripts; a game log is checked as one, a README is skipped in one line, and
    /// the rest go on.
    #[test]
    fn game_logs_are_checked_and_other_files_skipped() {
        let fixtures = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/fixtures");
        let files = vec![
            fixtures.join("rcssserver-physics/README.txt"),
            fixtures.join("rcssserver-physics/kick.rcg.txt"),
            fixtures.join("rcssserver/short_game.rcg.gz"),
            fixtures.join("rcssserver-physics/no-such-file.txt"),
            fixtures.join("rcssserver-physics/kick.txt"),
        ];
        let mut out = Vec::new();
        let t = decode_files(&files, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(t.messages.failed, 0, "{text}");
        assert_eq!((t.transcripts, t.game_logs, t.skipped), (1, 2, 2), "{text}");
        assert!(t.messages.decoded > 1000, "{text}");
        assert_eq!(text.matches("skipped:").count(), 2, "{text}");
        assert!(
            text.lines()
                .last()
                .unwrap()
                .ends_with("(5 files: 1 transcripts, 2 game logs, 2 skipped)"),
            "{text}"
        );
        // A damaged line in a game log is a failure that names the file and line.
        let dir =
            std::env::temp_dir().join(format!("lockerroom-decode-rcg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let log = std::fs::read(fixtures.join("rcssserver-physics/kick.rcg.txt")).unwrap();
        let mut bad = log.clone();
        let at = bad.windows(6).position(|w| w == b"(show ").unwrap();
        bad[at + 7] = b'x';
        let f = dir.join("bad.rcg.txt");
        std::fs::write(&f, &bad).unwrap();
        let mut out = Vec::new();
        let t = decode_files(&[f], &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(t.messages.failed, 1, "{text}");
        assert!(text.contains("bad.rcg.txt:"), "{text}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
