//! The server's speed over real loopback UDP: 22 players and 2 online coaches (eye on)
//! that answer every `(think)` with `(done)` at once, a 6000-cycle match in synch
//! mode (`cargo bench -p lockerroom-server --bench match`; `MATCH_CYCLES=N` for
//! another length, `MATCH_TRACE=1` to run with a trace-level log subscriber that
//! writes to a sink, i.e. logging on). Prints cycles/s and the server thread's CPU
//! time per cycle.

fn main() {
    let cycles = std::env::var("MATCH_CYCLES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(6000u64);
    let trace = std::env::var("MATCH_TRACE").is_ok();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .expect("runtime");
    if trace {
        // Global, so that the server's own thread logs too.
        let sub = tracing_subscriber::fmt()
            .with_max_level(tracing::Level::TRACE)
            .with_writer(std::io::sink)
            .finish();
        tracing::subscriber::set_global_default(sub).expect("subscriber");
    }
    let report = rt
        .block_on(server::net::bench::run(cycles, 1))
        .expect("bench");
    println!("logging {}: {report}", if trace { "on" } else { "off" });
}
