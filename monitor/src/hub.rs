//! [`MonitorHub`]: where the server loop publishes frames and web viewers pick them up.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use bridge::rcg::Frame;
use bridge::types::PlayMode;
use tokio::sync::broadcast;

use crate::frame;

/// Frames buffered per viewer before a slow one starts skipping.
pub const CHANNEL_DEPTH: usize = 64;

#[derive(Default)]
struct Last {
    json: Option<Arc<str>>,
    mode: Option<PlayMode>,
    score: (u32, u32),
}

/// A tokio broadcast of JSON frames, plus the latest one for viewers that join late.
///
/// `every` > 1 publishes only every Nth cycle (for synch mode, where cycles come much
/// faster than a screen can show them); a frame whose play mode or score changed, or
/// that carries messages, is always published.
pub struct MonitorHub {
    tx: broadcast::Sender<Arc<str>>,
    last: Mutex<Last>,
    every: u64,
    seen: AtomicU64,
    published: AtomicU64,
}

impl MonitorHub {
    pub fn new(every: u32) -> Arc<MonitorHub> {
        let (tx, _) = broadcast::channel(CHANNEL_DEPTH);
        Arc::new(MonitorHub {
            tx,
            last: Mutex::new(Last::default()),
            every: u64::from(every.max(1)),
            seen: AtomicU64::new(0),
            published: AtomicU64::new(0),
        })
    }

    /// Offer one cycle's frame (cheap when decimated away).
    pub fn publish(&self, f: &Frame) {
        let n = self.seen.fetch_add(1, Ordering::Relaxed);
        let Ok(mut last) = self.last.lock() else {
            return;
        };
        let score = (f.team.score_l, f.team.score_r);
        let changed = last.mode != Some(f.play_mode) || last.score != score || !f.msgs.is_empty();
        if !changed && !n.is_multiple_of(self.every) {
            return;
        }
        let json: Arc<str> = Arc::from(frame::to_json(f));
        last.json = Some(json.clone());
        last.mode = Some(f.play_mode);
        last.score = score;
        drop(last);
        self.published.fetch_add(1, Ordering::Relaxed);
        // No receivers is fine: nobody is watching yet.
        let _ = self.tx.send(json);
    }

    /// A closure for the server's frame sink (`server::log::FrameSink`).
    pub fn publisher(self: &Arc<Self>) -> impl Fn(&Frame) + Send + Sync + 'static {
        let hub = Arc::clone(self);
        move |f: &Frame| hub.publish(f)
    }

    pub fn subscribe(&self) -> broadcast::Receiver<Arc<str>> {
        self.tx.subscribe()
    }

    /// The latest published frame.
    pub fn latest(&self) -> Option<Arc<str>> {
        self.last.lock().ok().and_then(|l| l.json.clone())
    }

    /// Frames offered and frames published so far.
    pub fn counts(&self) -> (u64, u64) {
        (
            self.seen.load(Ordering::Relaxed),
            self.published.load(Ordering::Relaxed),
        )
    }

    /// Viewers connected now.
    pub fn viewers(&self) -> usize {
        self.tx.receiver_count()
    }
}
