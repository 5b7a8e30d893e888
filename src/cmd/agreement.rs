//! `lockerroom agreement`: check and show locker-room agreements.
//!
//! - `check FILE...`: validates each agreement and prints a summary (version, hash,
//!   formations, units and captains, set plays, switch rule, protocol); every problem of
//!   an invalid one goes to stderr as `file:line:col: field: why`, and the command fails.
//!   With no FILE it checks the agreements built into this binary.
//! - `show FILE [--formation NAME]`: draws a formation on an ASCII pitch with a legend.
//! - `push --team NAME FILE [--at next|half-time] [bus flags]`: validates FILE here (with
//!   `file:line:col` errors), sends it to the team's running coach over the control
//!   channel, and prints the coach's answer; fails if the coach refuses, with its reason.
//!
//! A FILE that does not exist but is the name of a built-in agreement (`default`,
//! `attacking`) means that agreement.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use config::comms::ShapingParams;
use config::{Agreement, AgreementErrors, Formation};

/// Check and show locker-room agreements.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: AgreementCommand,
}

// Parsed once per run: the size difference between variants (the bus flags of `push`)
// costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, clap::Subcommand)]
enum AgreementCommand {
    /// Validate agreements and print a summary of each; fail if any is invalid.
    Check(CheckArgs),
    /// Draw a formation's positions on an ASCII pitch, with a legend.
    Show(ShowArgs),
    /// Send an agreement to the team's running coach, to publish at a sync point.
    Push(PushArgs),
}

#[derive(Debug, clap::Args)]
struct PushArgs {
    /// The team whose coach gets it.
    #[arg(long)]
    team: String,
    /// The agreement file (TOML), or the name of a built-in agreement.
    file: PathBuf,
    /// When the coach publishes it: next (sync point) or half-time.
    #[arg(long, default_value = "next", value_parser = coach::control::PushTiming::parse)]
    at: coach::control::PushTiming,
    /// Seconds to wait for the coach's answer.
    #[arg(long, default_value_t = 10.0)]
    timeout: f64,
    #[command(flatten)]
    bus: bus::BusArgs,
}

#[derive(Debug, clap::Args)]
struct CheckArgs {
    /// Agreement files (TOML), or names of built-in agreements. None: every built-in one.
    files: Vec<PathBuf>,
}

#[derive(Debug, clap::Args)]
struct ShowArgs {
    /// The agreement file (TOML), or the name of a built-in agreement.
    file: PathBuf,
    /// The formation to draw; the agreement's initial formation if not given.
    #[arg(long)]
    formation: Option<String>,
}

/// Runs `lockerroom agreement`.
pub fn run(args: Args) -> Result<()> {
    match args.command {
        AgreementCommand::Check(a) => check(a),
        AgreementCommand::Show(a) => show(a),
        AgreementCommand::Push(a) => push(a),
    }
}

fn push(args: PushArgs) -> Result<()> {
    let (label, loaded) = load(&args.file);
    if let Err(errors) = loaded {
        eprintln!("{errors}");
        bail!(
            "{label} is invalid ({} problem(s)); nothing sent",
            errors.len()
        );
    }
    let (origin, text) =
        coach::match_support::read_agreement(&args.file).map_err(|e| anyhow::anyhow!("{e}"))?;
    let cmd = coach::control::ControlCommand::Push {
        origin,
        text,
        timing: args.at,
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let answer = rt.block_on(super::coach::send(&args.team, &args.bus, cmd, args.timeout))?;
    println!("{answer}");
    Ok(())
}

/// Loads `file`, or the built-in agreement of that name when no such file exists.
fn load(file: &Path) -> (String, Result<Agreement, AgreementErrors>) {
    match Agreement::read_source(file) {
        Ok((origin, text)) => {
            let label = if file.exists() {
                origin.clone()
            } else {
                format!("{} (built in)", file.display())
            };
            (label, Agreement::from_str(&text, &origin))
        }
        Err(e) => (file.display().to_string(), Err(e)),
    }
}

fn check(args: CheckArgs) -> Result<()> {
    let files: Vec<PathBuf> = if args.files.is_empty() {
        config::shipped()
            .iter()
            .map(|(name, _)| PathBuf::from(name))
            .collect()
    } else {
        args.files
    };
    let mut invalid = 0;
    for file in &files {
        let (label, loaded) = load(file);
        match loaded {
            Ok(a) => print!("{label}: valid\n{}\n", summary(&a)),
            Err(errors) => {
                invalid += 1;
                println!("{label}: INVALID, {} problem(s)\n", errors.len());
                eprintln!("{errors}");
            }
        }
    }
    if invalid > 0 {
        bail!("{invalid} of {} agreement(s) invalid", files.len());
    }
    Ok(())
}

fn show(args: ShowArgs) -> Result<()> {
    let (label, loaded) = load(&args.file);
    let a = match loaded {
        Ok(a) => a,
        Err(errors) => {
            eprintln!("{errors}");
            bail!("{label} is invalid ({} problem(s))", errors.len());
        }
    };
    let f = match &args.formation {
        None => a.initial_formation(),
        Some(name) => match a.formation(name) {
            Some(f) => f,
            None => {
                let known: Vec<&str> = a.formations().iter().map(|f| f.name.as_str()).collect();
                bail!(
                    "{label} has no formation {name:?} (it has {})",
                    known.join(", ")
                );
            }
        },
    };
    println!(
        "{} from {label} ({}, {})",
        f.name,
        a.version(),
        a.hash().short()
    );
    if !f.description.is_empty() {
        println!("{}", f.description);
    }
    println!("our goal on the left, theirs on the right; y grows downwards (rcssserver's frame)\n");
    print!("{}", config::sketch::sketch(f));
    println!();
    print!("{}", config::sketch::legend(f));
    Ok(())
}

/// The multi-line summary `check` prints for a valid agreement.
fn summary(a: &Agreement) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "  version      {}", a.version());
    let _ = writeln!(s, "  hash         sha256:{}", a.hash());
    if !a.description().is_empty() {
        let _ = writeln!(s, "  description  {}", a.description());
    }
    let initial = &a.initial_formation().name;
    let names: Vec<String> = a
        .formations()
        .iter()
        .map(|f| {
            if &f.name == initial {
                format!("{} (initial)", f.name)
            } else {
                f.name.clone()
            }
        })
        .collect();
    let _ = writeln!(s, "  formations   {}", names.join(", "));
    for f in a.formations() {
        let _ = writeln!(s, "    {} units (* captain)", f.name);
        for line in units(f) {
            let _ = writeln!(s, "      {line}");
        }
    }
    let _ = writeln!(s, "  switch rule");
    for c in &a.switch_rule().cases {
        let _ = writeln!(s, "    {c}");
    }
    let _ = writeln!(s, "    otherwise -> {initial}");
    let _ = writeln!(s, "  set plays");
    for (kind, side, play) in a.set_plays().iter() {
        let roles: Vec<String> = play
            .roles
            .iter()
            .map(|r| {
                let by = match r.filled_by_mirrored {
                    Some(m) if play.mirror_y => format!("{}/{m}", r.filled_by),
                    _ => r.filled_by.to_string(),
                };
                format!("{}({by}) at {}: {}", r.name, r.location, r.behaviour)
            })
            .collect();
        let mirrored = if play.mirror_y { ", mirrored" } else { "" };
        let _ = writeln!(s, "    {kind} {side}{mirrored}");
        for r in roles {
            let _ = writeln!(s, "      {r}");
        }
    }
    let p = a.protocol();
    let _ = writeln!(
        s,
        "  protocol     bus key {}, credentials from {}",
        p.bus_key, p.credentials
    );
    let _ = writeln!(s, "    during play      {}", shaping(&p.during_play));
    let kinds: Vec<&str> = p.in_play_kinds().iter().map(|k| k.as_str()).collect();
    let _ = writeln!(
        s,
        "    in-play kinds    {}",
        if kinds.is_empty() {
            "none".to_owned()
        } else {
            kinds.join(", ")
        }
    );
    let _ = writeln!(s, "    at sync points   {}", shaping(&p.at_sync_points));
    let yes_no = if p.stoppages_are_sync_points {
        "yes"
    } else {
        "no"
    };
    let _ = writeln!(s, "    stoppages are sync points: {yes_no}");
    s
}

/// One line a unit: "defenders    left_back, left_centre_back*, ..." with the captain starred.
fn units(f: &Formation) -> Vec<String> {
    if f.units.is_empty() {
        return vec!["none".to_owned()];
    }
    f.units
        .iter()
        .map(|u| {
            let members: Vec<String> = u
                .members
                .iter()
                .map(|m| {
                    if *m == u.captain {
                        format!("{m}*")
                    } else {
                        m.clone()
                    }
                })
                .collect();
            format!("{:<12} {}", u.kind.as_str(), members.join(", "))
        })
        .collect()
}

/// "lossy (q 0.9, 2 per 1 cycles, latency 1)".
fn shaping(p: &ShapingParams) -> String {
    let mut parts = Vec::new();
    if let Some(q) = p.arrival_probability {
        parts.push(format!("q {q}"));
    }
    match (p.max_messages, p.per_cycles) {
        (Some(x), y) => parts.push(format!("{x} per {} cycle(s)", y.unwrap_or(1))),
        (None, Some(y)) => parts.push(format!("window {y} cycles")),
        (None, None) => {}
    }
    if let Some(b) = p.max_payload_bytes {
        parts.push(format!("{b} bytes"));
    }
    if let Some(l) = p.latency_cycles {
        parts.push(format!("latency {l}"));
    }
    if let Some(j) = p.jitter_cycles {
        parts.push(format!("jitter {j}"));
    }
    if let Some(r) = p.range_m {
        parts.push(format!("range {r} m"));
    }
    let name = format!("{:?}", p.profile).to_lowercase();
    if parts.is_empty() {
        name
    } else {
        format!("{name} ({})", parts.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_names_everything_check_promises() {
        let a = Agreement::default_shipped();
        let s = summary(&a);
        for needle in [
            "version      default-v1",
            &format!("sha256:{}", a.hash()),
            "4-4-2 (initial)",
            "defenders    left_back, left_centre_back*, right_centre_back, right_back",
            "losing by 1 or more with under 1000 cycles left -> 2-4-4",
            "otherwise -> 4-4-2",
            "corner_kick ours, mirrored",
            "kicker(6/9) at ball + (-0.6, 0.0): pass to near_post",
            "credentials from environment variable LOCKERROOM_TEAM_KEY",
            "in-play kinds    ball, intent, role_switch, mark, pass",
            "stoppages are sync points: no",
        ] {
            assert!(s.contains(needle), "summary lacks {needle:?}:\n{s}");
        }
    }

    #[test]
    fn a_name_that_is_not_a_file_means_the_built_in_agreement() {
        let (label, a) = load(Path::new("attacking"));
        assert_eq!(label, "attacking (built in)");
        assert_eq!(
            a.map(|a| a.version().to_owned()),
            Ok("attacking-v1".to_owned())
        );
        let (_, missing) = load(Path::new("no/such/file.toml"));
        assert!(missing.is_err());
    }

    #[test]
    fn shaping_reads_as_a_short_line() {
        let mut p = ShapingParams::named(config::comms::ProfileName::Lossy);
        assert_eq!(shaping(&p), "lossy");
        p.arrival_probability = Some(0.5);
        p.max_messages = Some(2);
        assert_eq!(shaping(&p), "lossy (q 0.5, 2 per 1 cycle(s))");
    }
}
