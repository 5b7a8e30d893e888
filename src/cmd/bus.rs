//! `lockerroom bus`: team bus tools.
//!
//! - `bench`: publish-to-deliver latency over loopback between two processes, bare zenoh
//!   against the bus (envelope, HMAC, replay check, shaping with the `full` profile), as
//!   ping-pong round trips halved; then the start-up of an embedded router and the time
//!   to the first delivery through it. The echo side is this binary again, as the hidden
//!   `bus bench-peer`.
//! - `tap`: every message on a team's bus, decoded, with refused ones flagged.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use bus::envelope::decode_payload;
use bus::messages::SyncAnnouncement;
use bus::verify::Verifier;
use bus::zenoh::qos::{CongestionControl, Priority};
use bus::{
    BusArgs, BusConfig, BusOptions, Envelope, MessageKind, Mode, PlayMode, ProfileName,
    SendContext, Sender, ShapingConfig, TeamBus, TeamKey, TeamMessage, TeamName, Unum,
};

/// Team bus tools: bench, tap.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: BusCommand,
}

// Parsed once per run: the size difference between variants costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, clap::Subcommand)]
enum BusCommand {
    /// Measure publish-to-deliver latency over loopback: bare zenoh against the bus.
    Bench(BenchArgs),
    /// The echo side of `bus bench` (started by it).
    #[command(hide = true)]
    BenchPeer(PeerArgs),
    /// Print every message on a team's bus, decoded; refused ones are flagged.
    Tap(TapArgs),
}

#[derive(Debug, clap::Args)]
struct BenchArgs {
    /// Measured round trips per pair.
    #[arg(long, default_value_t = 5000)]
    messages: usize,
    /// Round trips before measuring.
    #[arg(long, default_value_t = 500)]
    warmup: usize,
    /// Payload bytes per message.
    #[arg(long, default_value_t = 100)]
    payload: usize,
    /// Skip the router start-up measurement.
    #[arg(long)]
    no_router: bool,
}

#[derive(Debug, clap::Args)]
struct PeerArgs {
    /// The endpoint to connect to.
    #[arg(long)]
    connect: String,
    /// Session mode.
    #[arg(long, value_enum, default_value = "peer")]
    mode: Mode,
}

#[derive(Debug, clap::Args)]
struct TapArgs {
    /// The team whose bus to watch.
    #[arg(long)]
    team: String,
    /// Stop after this many messages.
    #[arg(long)]
    count: Option<usize>,
    /// Stop after this many seconds.
    #[arg(long)]
    seconds: Option<f64>,
    /// The team's router (`tcp/HOST:PORT`): tap as its client (as the players are).
    #[arg(long, value_name = "ENDPOINT")]
    router: Option<String>,
    #[command(flatten)]
    bus: BusArgs,
}

const BENCH_TEAM: &str = "bench";
const BENCH_KEY_ENV: &str = "LOCKERROOM_BENCH_KEY";
const PING: &str = "lockerroom-bench/ping";
const PONG: &str = "lockerroom-bench/pong";

pub fn run(args: Args) -> Result<()> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the tokio runtime")?;
    match args.command {
        BusCommand::Bench(a) => rt.block_on(bench(a)),
        BusCommand::BenchPeer(a) => rt.block_on(bench_peer(a)),
        BusCommand::Tap(a) => rt.block_on(tap(a)),
    }
}

/// Kills and reaps the child when dropped.
struct ChildGuard(Child);

impl Drop for ChildGuard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A free loopback TCP endpoint for a zenoh router (`tcp/127.0.0.1:PORT`), as `bus
/// bench`, `team` and `match` start them.
pub(crate) fn free_endpoint() -> Result<String> {
    let l = std::net::TcpListener::bind("127.0.0.1:0").context("no free port on 127.0.0.1")?;
    Ok(format!("tcp/127.0.0.1:{}", l.local_addr()?.port()))
}

fn spawn_peer(endpoint: &str, mode: Mode, key: &str) -> Result<ChildGuard> {
    let exe = std::env::current_exe().context("cannot find this executable")?;
    let mode = match mode {
        Mode::Client => "client",
        _ => "peer",
    };
    let child = Command::new(exe)
        .args(["bus", "bench-peer", "--connect", endpoint, "--mode", mode])
        .env(BENCH_KEY_ENV, key)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .context("cannot start the bench peer")?;
    Ok(ChildGuard(child))
}

fn bench_key() -> String {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!("bench-key-{t:x}-{:x}", std::process::id())
}

fn options() -> BusOptions {
    BusOptions::new(ShapingConfig::profile(ProfileName::Full))
}

fn sync_ctx() -> SendContext {
    SendContext {
        cycle: 0,
        play_mode: PlayMode::BeforeKickOff,
        position: None,
    }
}

struct Stats {
    p50: f64,
    p99: f64,
    mean: f64,
}

/// One-way latencies (round trip / 2) in microseconds.
fn stats(mut rtts: Vec<Duration>) -> Stats {
    rtts.sort();
    let us = |d: Duration| d.as_secs_f64() * 1e6 / 2.0;
    let at = |q: f64| us(rtts[((rtts.len() as f64 * q) as usize).min(rtts.len() - 1)]);
    let mean = rtts.iter().map(|d| us(*d)).sum::<f64>() / rtts.len() as f64;
    Stats {
        p50: at(0.50),
        p99: at(0.99),
        mean,
    }
}

async fn bench(a: BenchArgs) -> Result<()> {
    if a.messages == 0 {
        bail!("--messages must be at least 1");
    }
    let key = bench_key();
    let team_key = TeamKey::from_bytes(key.as_bytes())?;
    let ep = free_endpoint()?;
    let session = bus::zenoh::open(BusConfig::peer_listening(&ep).to_zenoh()?)
        .await
        .map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
    let _peer = spawn_peer(&ep, Mode::Peer, &key)?;
    let payload = vec![0x42u8; a.payload];

    // Bare zenoh: a publisher and a subscriber each way, with the bus's publisher settings
    // for sync-point traffic (express, blocking congestion control, high priority).
    let ping = session
        .declare_publisher(PING)
        .express(true)
        .congestion_control(CongestionControl::Block)
        .priority(Priority::InteractiveHigh)
        .await
        .map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
    let pong = session
        .declare_subscriber(PONG)
        .await
        .map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
    let deadline = Instant::now() + Duration::from_secs(10);
    while !ping
        .matching_status()
        .await
        .map_err(|e| anyhow::anyhow!("zenoh: {e}"))?
        .matching()
    {
        if Instant::now() > deadline {
            bail!("the bench peer did not subscribe within 10 s");
        }
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    // The bus: the same exchange as authenticated envelopes through the full pipeline.
    let mut node = TeamBus::with_session(
        session.clone(),
        TeamName::new(BENCH_TEAM)?,
        Sender::Coach,
        team_key,
        options(),
    )
    .await?;
    node.set_context(sync_ctx());
    if !node.wait_for_subscribers(Duration::from_secs(10)).await? {
        bail!("the bench peer did not join the bus within 10 s");
    }
    // The two pairs take turns, one round trip each, so that both see the same load on a
    // shared machine.
    let mut bare = Vec::with_capacity(a.messages);
    let mut shaped = Vec::with_capacity(a.messages);
    let mut lost_warmup = 0;
    for i in 0..a.warmup + a.messages {
        let measured = i >= a.warmup;
        let t = Instant::now();
        ping.put(payload.clone())
            .await
            .map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
        // The first echoes may be lost while the echo's own publisher is being matched.
        match tokio::time::timeout(Duration::from_secs(2), pong.recv_async()).await {
            Ok(Ok(_)) if measured => bare.push(t.elapsed()),
            Ok(Ok(_)) => {}
            _ if !measured => lost_warmup += 1,
            _ => bail!("no echo from the bench peer (bare zenoh, message {i})"),
        }
        let t = Instant::now();
        node.publish(MessageKind::Formation, &payload)?;
        let mut got = false;
        let deadline = t + Duration::from_secs(2);
        while !got && Instant::now() < deadline {
            if node.wait_incoming(Duration::from_secs(2)).await {
                got = !node.receive_control(0).is_empty();
            }
        }
        match (got, measured) {
            (true, true) => shaped.push(t.elapsed()),
            (true, false) => {}
            (false, false) => lost_warmup += 1,
            (false, true) => bail!("no echo from the bench peer (bus, message {i})"),
        }
    }
    let counters = node.counters();
    node.close().await?;

    let (b, s) = (stats(bare), stats(shaped));
    println!(
        "publish-to-deliver over loopback, two processes, {} messages of {} bytes (round trip / 2)",
        a.messages, a.payload
    );
    println!(
        "  bare zenoh: p50 {:7.1} us  p99 {:7.1} us  mean {:7.1} us",
        b.p50, b.p99, b.mean
    );
    println!(
        "  bus:        p50 {:7.1} us  p99 {:7.1} us  mean {:7.1} us",
        s.p50, s.p99, s.mean
    );
    println!(
        "  bus/bare p99 ratio {:.2} (target <= 1.2); bus p99 target <= 500 us",
        s.p99 / b.p99
    );
    println!(
        "  bus counters: sent {} delivered {} dropped {} (warm-up echoes lost: {lost_warmup})",
        counters.sent,
        counters.delivered,
        counters.receive_dropped.total()
    );
    if !a.no_router {
        router_startup(&key).await?;
    }
    session
        .close()
        .await
        .map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
    Ok(())
}

/// Router start-up, then a client in another process and one here, until the first
/// message has gone there and back.
async fn router_startup(key: &str) -> Result<()> {
    let ep = free_endpoint()?;
    let t0 = Instant::now();
    let router = bus::router::start(&ep).await?;
    let t_router = t0.elapsed();
    let _peer = spawn_peer(&ep, Mode::Client, key)?;
    let mut node = TeamBus::open(
        &BusConfig::client(&ep),
        TeamName::new(BENCH_TEAM)?,
        Sender::Coach,
        TeamKey::from_bytes(key.as_bytes())?,
        options(),
    )
    .await?;
    let t_client = t0.elapsed();
    node.set_context(sync_ctx());
    if !node.wait_for_subscribers(Duration::from_secs(10)).await? {
        bail!("the router client did not join within 10 s");
    }
    let t_matched = t0.elapsed();
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        node.publish(MessageKind::Formation, &vec![1u8; 16])?;
        if node.wait_incoming(Duration::from_millis(20)).await
            && !node.receive_control(0).is_empty()
        {
            break;
        }
        if Instant::now() > deadline {
            bail!("no delivery through the router within 10 s");
        }
    }
    let t_first = t0.elapsed();
    println!("embedded router, client mode (the other client a new process):");
    println!(
        "  router up {:.1} ms; local client open {:.1} ms; remote subscriber matched {:.1} ms; first round trip done {:.1} ms (all from router start)",
        ms(t_router),
        ms(t_client),
        ms(t_matched),
        ms(t_first)
    );
    node.close().await?;
    router.close().await?;
    Ok(())
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

async fn bench_peer(a: PeerArgs) -> Result<()> {
    let key = std::env::var(BENCH_KEY_ENV).context("the bench peer needs its key")?;
    let cfg = match a.mode {
        Mode::Client => BusConfig::client(&a.connect),
        _ => BusConfig::peer_connecting(&a.connect),
    };
    let session = bus::zenoh::open(cfg.to_zenoh()?)
        .await
        .map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
    let back = session
        .declare_publisher(PONG)
        .express(true)
        .congestion_control(CongestionControl::Block)
        .priority(Priority::InteractiveHigh)
        .await
        .map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
    // The bare echo: a subscriber and a publisher, with one channel hop each way like the
    // bus's own receive path.
    let ping = session
        .declare_subscriber(PING)
        .await
        .map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
    tokio::spawn(async move {
        while let Ok(s) = ping.recv_async().await {
            if back.put(s.payload().clone()).await.is_err() {
                break;
            }
        }
    });
    let mut node = TeamBus::with_session(
        session.clone(),
        TeamName::new(BENCH_TEAM)?,
        Sender::Player(Unum::new(2)?),
        TeamKey::from_bytes(key.as_bytes())?,
        options(),
    )
    .await?;
    node.set_context(sync_ctx());
    // Echo until the parent goes away: it holds our stdin, which closes when it exits
    // (or kills us), so no echo outlives its bench.
    std::thread::spawn(|| {
        let mut buf = [0u8; 1];
        let _ = std::io::Read::read(&mut std::io::stdin(), &mut buf);
        std::process::exit(0);
    });
    loop {
        if node.wait_incoming(Duration::from_secs(1)).await {
            for m in node.receive_control(0) {
                node.publish(m.envelope.kind, &m.decode::<Vec<u8>>()?)?;
            }
        }
    }
}

async fn tap(a: TapArgs) -> Result<()> {
    let team = TeamName::new(a.team.as_str())?;
    let key = match a.bus.team_key() {
        Ok(k) => Some(k),
        Err(e) => {
            eprintln!("warning: {e}; messages are shown unverified");
            None
        }
    };
    let config = match &a.router {
        Some(ep) => bus::BusConfig::client(ep.clone()),
        None => a.bus.bus_config(),
    };
    let session = bus::zenoh::open(config.to_zenoh()?)
        .await
        .map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
    let mut verifier = key.map(|k| Verifier::new(team.clone(), k, u32::MAX));
    let keys = bus::TeamKeys::new(team);
    let sub = session
        .declare_subscriber(keys.all())
        .await
        .map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
    eprintln!("tapping {}", keys.all());
    let stop = a
        .seconds
        .map(|s| Instant::now() + Duration::from_secs_f64(s.max(0.0)));
    let mut seen = 0usize;
    loop {
        if a.count.is_some_and(|n| seen >= n) {
            break;
        }
        let left = match stop {
            Some(t) => t.saturating_duration_since(Instant::now()),
            None => Duration::from_secs(3600),
        };
        if left.is_zero() {
            break;
        }
        let sample = match tokio::time::timeout(left, sub.recv_async()).await {
            Ok(Ok(s)) => s,
            Ok(Err(_)) => break,
            Err(_) => continue,
        };
        seen += 1;
        let key_expr = sample.key_expr().as_str().to_owned();
        let bytes = sample.payload().to_bytes();
        let line = match verifier.as_mut() {
            Some(v) => match v.verify(&key_expr, &bytes, None) {
                Ok(env) => describe(&key_expr, &env, ""),
                Err(r) => match Envelope::decode_unverified(&bytes) {
                    Ok(env) => describe(
                        &key_expr,
                        &env,
                        &format!("REJECTED ({:?}: {}) ", r.reason, r.detail),
                    ),
                    Err(_) => format!(
                        "{key_expr} REJECTED ({:?}: {}) {} bytes",
                        r.reason,
                        r.detail,
                        bytes.len()
                    ),
                },
            },
            None => match Envelope::decode_unverified(&bytes) {
                Ok(env) => describe(&key_expr, &env, "UNVERIFIED "),
                Err(e) => format!("{key_expr} UNDECODABLE ({e}) {} bytes", bytes.len()),
            },
        };
        println!("{line}");
    }
    session
        .close()
        .await
        .map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
    Ok(())
}

fn describe(key: &str, env: &Envelope, flag: &str) -> String {
    format!(
        "{key} {flag}sender={} seq={} cycle={} mode={:?} kind={} {}",
        env.sender.segment(),
        env.seq,
        env.cycle,
        env.play_mode,
        env.kind.as_str(),
        summary(env)
    )
}

/// The payload decoded as the type its kind carries, else its length.
fn summary(env: &Envelope) -> String {
    let p = &env.payload;
    let decoded = match env.kind {
        MessageKind::Agreement => decode_payload::<config::Agreement>(p)
            .ok()
            .map(|a| format!("agreement {a:?}")),
        MessageKind::SyncPoint => decode_payload::<SyncAnnouncement>(p)
            .ok()
            .map(|s| format!("{s:?}")),
        MessageKind::Formation => decode_payload::<config::FormationSwitch>(p).ok().map(|s| {
            format!(
                "switch formation={} effective_cycle={} agreement={}",
                s.formation, s.effective_cycle, s.agreement_version
            )
        }),
        MessageKind::Telemetry => decode_payload::<config::PlayerTelemetry>(p).ok().map(|t| {
            format!(
                "telemetry unum={} cycle={} agreement={} hash={} formation={} since={} position={}",
                t.unum,
                t.cycle,
                t.agreement_version,
                t.agreement_hash.get(..12).unwrap_or(&t.agreement_hash),
                t.formation,
                t.formation_adopted_cycle,
                t.position
            )
        }),
        _ => decode_payload::<TeamMessage>(p)
            .ok()
            .map(|m| format!("{m:?}")),
    };
    decoded.unwrap_or_else(|| format!("payload {} bytes", p.len()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn envelope(kind: MessageKind, payload: Vec<u8>) -> Envelope {
        Envelope {
            team: TeamName::new("Alpha").unwrap(),
            sender: Sender::Coach,
            epoch: 1,
            seq: 0,
            cycle: 200,
            play_mode: PlayMode::HalfTime,
            kind,
            position: None,
            payload,
        }
    }

    #[test]
    fn switches_and_telemetry_are_decoded() {
        let sw = config::FormationSwitch {
            formation: "2-4-4".into(),
            effective_cycle: 200,
            agreement_version: "default-v1".into(),
        };
        let e = envelope(
            MessageKind::Formation,
            bus::envelope::encode_payload(&sw).unwrap(),
        );
        assert_eq!(
            summary(&e),
            "switch formation=2-4-4 effective_cycle=200 agreement=default-v1"
        );
        let t = config::PlayerTelemetry {
            unum: 7,
            cycle: 201,
            agreement_version: "attacking-v1".into(),
            agreement_hash: "b641ccfe2c44f63ab189".into(),
            agreement_adopted_cycle: 200,
            formation: "3-4-3".into(),
            formation_adopted_cycle: 200,
            position: 7,
        };
        let e = envelope(
            MessageKind::Telemetry,
            bus::envelope::encode_payload(&t).unwrap(),
        );
        assert_eq!(
            summary(&e),
            "telemetry unum=7 cycle=201 agreement=attacking-v1 hash=b641ccfe2c44 formation=3-4-3 since=200 position=7"
        );
        // Bytes that are not the kind's payload show as their length.
        let e = envelope(MessageKind::Telemetry, vec![1, 2, 3]);
        assert_eq!(summary(&e), "payload 3 bytes");
    }
}
