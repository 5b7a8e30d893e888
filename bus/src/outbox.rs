//! The publishing half of a [`crate::session::TeamBus`], on a thread of its own.
//!
//! zenoh 1.x has no truly asynchronous put or declare: their futures are
//! `std::future::ready(self.wait())` (zenoh `api/builders/publisher.rs`), and a put
//! with [`zenoh::qos::CongestionControl::Block`] waits for room in the transmission
//! queue. Called from an agent's async loop, either stalls the loop (and the `(done)`
//! of its cycle) behind the network. So the loop only hands sealed envelopes to this
//! thread, over an unbounded channel, in order; the thread declares the publishers and
//! queryables and does the puts. [`Outbox::flush`] waits, asynchronously, until all
//! that was handed over is in zenoh's hands (deterministic delivery needs a round's
//! batch out before the `(done)`).
//!
//! Invariants: jobs run in the order they were handed over; nothing handed over is
//! dropped here (zenoh's own congestion control may drop in-play traffic, as it did
//! before); the caller never blocks; a failed put is logged and counted, never fatal.

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use config::comms::MessageKind;
use zenoh::Wait;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::sample::Locality;

use crate::shaping::KindSet;

/// What a queryable answers with (called on zenoh's thread for each query).
pub(crate) type Answer = Arc<dyn Fn(&zenoh::query::Query) + Send + Sync>;

enum Job {
    Put {
        key: String,
        bytes: Vec<u8>,
        kind: MessageKind,
    },
    Queryable {
        key: String,
        answer: Answer,
    },
    /// A publisher declared ahead of its first put.
    Declare {
        key: String,
        kind: MessageKind,
    },
    Flush(tokio::sync::oneshot::Sender<()>),
}

/// The handle the session keeps; dropping it lets the thread finish what it holds and
/// end.
pub(crate) struct Outbox {
    tx: Option<std::sync::mpsc::Sender<Job>>,
    done: Option<tokio::sync::oneshot::Receiver<()>>,
    failed: Arc<AtomicU64>,
}

impl Outbox {
    /// Starts the thread over `session` (a clone: zenoh sessions are shared handles).
    pub(crate) fn start(session: zenoh::Session) -> std::io::Result<Outbox> {
        let (tx, rx) = std::sync::mpsc::channel::<Job>();
        let (done_tx, done) = tokio::sync::oneshot::channel();
        let failed = Arc::new(AtomicU64::new(0));
        let f = failed.clone();
        std::thread::Builder::new()
            .name("bus-outbox".into())
            .spawn(move || {
                run(&session, rx, &f);
                let _ = done_tx.send(());
            })?;
        Ok(Outbox {
            tx: Some(tx),
            done: Some(done),
            failed,
        })
    }

    fn send(&self, job: Job) {
        // The thread only ends once `tx` is dropped, so a send fails only if it
        // panicked; then there is nobody to publish, and the failure is counted.
        let sent = self.tx.as_ref().is_some_and(|tx| tx.send(job).is_ok());
        if !sent {
            self.failed.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Hands a sealed envelope over for `key`.
    pub(crate) fn put(&self, key: String, bytes: Vec<u8>, kind: MessageKind) {
        self.send(Job::Put { key, bytes, kind });
    }

    /// Declares the publisher for `key` now, ahead of its first put: a declaration
    /// waits on the router, and one made in the middle of play would hold up every
    /// message queued behind it.
    pub(crate) fn declare(&self, key: String, kind: MessageKind) {
        self.send(Job::Declare { key, kind });
    }

    /// Declares a queryable on `key` answered by `answer`, kept until the bus closes.
    pub(crate) fn queryable(&self, key: String, answer: Answer) {
        self.send(Job::Queryable { key, answer });
    }

    /// Returns once everything handed over before the call has been given to zenoh.
    pub(crate) async fn flush(&self) {
        let (tx, rx) = tokio::sync::oneshot::channel();
        self.send(Job::Flush(tx));
        let _ = rx.await;
    }

    /// Puts and declarations that failed so far.
    pub(crate) fn failed(&self) -> u64 {
        self.failed.load(Ordering::Relaxed)
    }

    /// Ends the thread after it has done all it holds, and waits for that.
    pub(crate) async fn close(&mut self) {
        self.tx = None;
        if let Some(done) = self.done.take() {
            let _ = done.await;
        }
    }
}

fn run(session: &zenoh::Session, rx: std::sync::mpsc::Receiver<Job>, failed: &AtomicU64) {
    let mut publishers: HashMap<String, zenoh::pubsub::Publisher<'static>> = HashMap::new();
    let mut queryables: Vec<zenoh::query::Queryable<()>> = Vec::new();
    let fail = |what: &str, key: &str, e: zenoh::Error| {
        let n = failed.fetch_add(1, Ordering::Relaxed) + 1;
        // The first failure is news; a cut link then fails every put until it mends.
        if n == 1 {
            tracing::warn!(key, error = %e, "bus {what} failed");
        } else {
            tracing::debug!(key, error = %e, failed = n, "bus {what} failed");
        }
    };
    for job in rx {
        let t0 = std::time::Instant::now();
        // Each job gives back the key it was for (to name it if it was slow).
        let key = match job {
            Job::Put { key, bytes, kind } => {
                if let Some(p) = publisher(&mut publishers, session, &key, kind, &fail)
                    && let Err(e) = p.put(bytes).wait()
                {
                    fail("put", &key, e);
                }
                key
            }
            Job::Declare { key, kind } => {
                publisher(&mut publishers, session, &key, kind, &fail);
                key
            }
            Job::Queryable { key, answer } => {
                match session
                    .declare_queryable(key.clone())
                    .callback(move |q| answer(&q))
                    .wait()
                {
                    Ok(q) => queryables.push(q),
                    Err(e) => fail("queryable", &key, e),
                }
                key
            }
            Job::Flush(tx) => {
                let _ = tx.send(());
                continue;
            }
        };
        let took = t0.elapsed();
        if took > std::time::Duration::from_millis(50) {
            // What waits behind a slow put goes out late: say so.
            tracing::warn!(
                key,
                took_ms = took.as_millis() as u64,
                "a bus put held the outbox"
            );
        }
    }
}

/// The publisher for `key`, declared on first use (a failure is counted and logged).
fn publisher<'a>(
    publishers: &'a mut HashMap<String, zenoh::pubsub::Publisher<'static>>,
    session: &zenoh::Session,
    key: &str,
    kind: MessageKind,
    fail: &impl Fn(&str, &str, zenoh::Error),
) -> Option<&'a zenoh::pubsub::Publisher<'static>> {
    if !publishers.contains_key(key) {
        match declare(session, key, kind) {
            Ok(p) => {
                publishers.insert(key.to_owned(), p);
            }
            Err(e) => {
                fail("declare", key, e);
                return None;
            }
        }
    }
    publishers.get(key)
}

fn declare(
    session: &zenoh::Session,
    key: &str,
    kind: MessageKind,
) -> zenoh::Result<zenoh::pubsub::Publisher<'static>> {
    // Sync-point traffic must not be lost to congestion; in-play traffic may be (that
    // is the PTS model), and must never hold up the rest.
    let control = !KindSet::SAY.contains(kind) && kind != MessageKind::Telemetry;
    session
        .declare_publisher(key.to_owned())
        .allowed_destination(Locality::Remote)
        .express(true)
        .congestion_control(if control {
            CongestionControl::Block
        } else {
            CongestionControl::Drop
        })
        .priority(if control {
            Priority::InteractiveHigh
        } else {
            Priority::DEFAULT
        })
        .wait()
}
