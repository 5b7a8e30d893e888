//! `lockerroom`: the command line.
//!
//! One binary with subcommands, so a whole match (server, players, coaches) is one
//! executable that re-invokes itself for its child processes. Each subcommand lives in
//! `cmd/`; this file only parses arguments, sets up logging and dispatches.

mod cmd;

use anyhow::Result;
use clap::{ArgAction, Parser, Subcommand};
use tracing_subscriber::EnvFilter;

#[derive(Debug, Parser)]
#[command(
    name = "lockerroom",
    version,
    about = "A RoboCup 2D soccer team after CMUnited, with an embedded rcssserver-compatible server"
)]
struct Cli {
    /// More log output (-v info, -vv debug, -vvv trace). `RUST_LOG` overrides it.
    #[arg(short, long, action = ArgAction::Count, global = true)]
    verbose: u8,

    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Decode rcssserver transcripts (`<`/`>` lines) and report every message that fails.
    Decode(cmd::decode::Args),
    /// Benchmarks over recorded matches (decision time).
    Bench(cmd::bench::Args),
    /// Play a match on the embedded server: 22 player processes, a result line.
    Match(cmd::matchup::Args),
    /// Run one player as its own process against any rcssserver.
    Player(cmd::player::Args),
    /// Start eleven players against any server (the goalie first) and supervise them.
    Team(cmd::team::Args),
    /// Run the embedded rcssserver-compatible soccer server.
    Server(cmd::server::Args),
    /// Team bus tools: bench, tap.
    Bus(cmd::bus::Args),
    /// A zenoh router for the team bus (as `zenohd`): players on several machines.
    Router(cmd::router::Args),
    /// The coach: sync points, agreement publishing, formation switches; switch, status.
    Coach(cmd::coach::Args),
    /// Check and show locker-room agreements.
    Agreement(cmd::agreement::Args),
    /// Replay rcssserver physics traces against the embedded server.
    TraceCheck(cmd::trace_check::Args),
    /// Play seeded scenarios on a real rcssserver and on the embedded server, and
    /// compare every value each client hears (ends `DIFF scenarios=N samples=M outside=K`).
    DiffServer(cmd::diff_server::Args),
    /// Replay a game log (.rcg[.gz]) in the browser: play/pause, seek, speed, next goal.
    Replay(cmd::replay::Args),
    /// Layered learning: collect a layer's training data, train it, Table 3.
    Learn(cmd::learn::Args),
    /// Experiments over many games: soak (memory, crashes and stalls).
    Experiment(cmd::experiment::Args),
}

fn init_tracing(verbose: u8) {
    let default = match verbose {
        0 => "warn",
        1 => "info",
        2 => "debug",
        _ => "trace",
    };
    // zenoh logs connection churn at error level when players leave; it is noise for a
    // match, so it is off unless RUST_LOG asks for it.
    let filter = EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| EnvFilter::new(format!("{default},zenoh=off,zenoh_transport=off")));
    // Logs go to stderr so that the result lines other tools read stay alone on stdout.
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}

/// glibc gives each new thread its own malloc arena, up to 8 per core, and keeps what
/// each arena ever held: a `match` (a server thread per game, tokio and zenoh worker
/// pools) grew from 25 MB to 77 MB over 96 soak games with the default, and to 38 MB
/// with two arenas (`experiment soak --games 200 --half-time 100`; README). Two arenas
/// are plenty for processes that mostly wait on sockets.
fn limit_malloc_arenas() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets an allocator parameter; called before any thread starts.
    unsafe {
        libc::mallopt(libc::M_ARENA_MAX, 2);
    }
}

fn main() -> Result<()> {
    limit_malloc_arenas();
    let cli = Cli::parse();
    init_tracing(cli.verbose);
    match cli.command {
        Command::Decode(args) => cmd::decode::run(args),
        Command::Bench(args) => cmd::bench::run(args),
        Command::Match(args) => cmd::matchup::run(args),
        Command::Player(args) => cmd::player::run(args),
        Command::Team(args) => cmd::team::run(args),
        Command::Server(args) => cmd::server::run(args),
        Command::Bus(args) => cmd::bus::run(args),
        Command::Router(args) => cmd::router::run(args),
        Command::Coach(args) => cmd::coach::run(args),
        Command::Agreement(args) => cmd::agreement::run(args),
        Command::TraceCheck(args) => cmd::trace_check::run(args, cli.verbose > 0),
        Command::DiffServer(args) => cmd::diff_server::run(args),
        Command::Replay(args) => cmd::replay::run(args),
        Command::Learn(args) => cmd::learn::run(args),
        Command::Experiment(args) => cmd::experiment::run(args),
    }
}
