//! The players' telemetry, as the coach (and the match command) receive it.
//!
//! Players publish [`PlayerTelemetry`] on `lockerroom/<team>/telemetry/<unum>/player/<unum>`
//! (`TeamBus::publish_telemetry`). A [`bus::TeamBus`] never delivers telemetry (it is for
//! tools, not teammates), so the coach declares its own subscriber on the same session
//! and runs every sample through the bus's [`Verifier`]: the tag, the team, the key and
//! the sender's sequence window are checked before anything is read, as for any bus
//! message. Telemetry is not shaped (it is not team communication), so what a player
//! reports arrives whatever the in-play profile.

use bus::verify::Verifier;
use bus::{MessageKind, Sender, TeamKey, TeamKeys, TeamName};
use config::PlayerTelemetry;

use crate::error::CoachError;

/// Samples buffered between zenoh and the caller; more are dropped (and counted).
const QUEUE: usize = 4096;

/// A verified stream of one team's player telemetry.
pub struct TelemetryFeed {
    _subscriber: bus::zenoh::pubsub::Subscriber<()>,
    rx: tokio::sync::mpsc::Receiver<(String, Vec<u8>)>,
    verifier: Verifier,
    keys: TeamKeys,
    refused: u64,
    overflow: std::sync::Arc<std::sync::atomic::AtomicU64>,
}

impl TelemetryFeed {
    /// Subscribes to `team`'s telemetry on `session`.
    pub async fn declare(
        session: &bus::zenoh::Session,
        team: TeamName,
        key: TeamKey,
    ) -> Result<Self, CoachError> {
        let keys = TeamKeys::new(team.clone());
        let (tx, rx) = tokio::sync::mpsc::channel(QUEUE);
        let overflow = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
        let ov = overflow.clone();
        let subscriber = session
            .declare_subscriber(format!(
                "{}/telemetry/**",
                bus::keys::ROOT.to_owned() + "/" + team.as_str()
            ))
            .callback(move |s| {
                let k = s.key_expr().as_str().to_owned();
                let b = s.payload().to_bytes().into_owned();
                if tx.try_send((k, b)).is_err() {
                    ov.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                }
            })
            .await
            .map_err(|e| CoachError::Control(format!("telemetry subscriber: {e}")))?;
        Ok(TelemetryFeed {
            _subscriber: subscriber,
            rx,
            // Telemetry is checked for replays by sequence only: the feed has no cycle of
            // its own that players' reports could be stale against.
            verifier: Verifier::new(team, key, u32::MAX),
            keys,
            refused: 0,
            overflow,
        })
    }

    fn check(&mut self, key: &str, bytes: &[u8]) -> Option<PlayerTelemetry> {
        if !self.keys.is_telemetry(key) {
            return None;
        }
        let env = match self.verifier.verify(key, bytes, None) {
            Ok(e) => e,
            Err(r) => {
                self.refused += 1;
                if self.refused.is_power_of_two() {
                    tracing::warn!(key, count = self.refused, "refused telemetry: {}", r.detail);
                }
                return None;
            }
        };
        let Sender::Player(unum) = env.sender else {
            return None;
        };
        if env.kind != MessageKind::Telemetry {
            return None;
        }
        match bus::envelope::decode_payload::<PlayerTelemetry>(&env.payload) {
            Ok(t) if t.unum == unum.get() => Some(t),
            Ok(t) => {
                tracing::warn!(key, claimed = t.unum, sender = %unum, "telemetry about another player, ignored");
                None
            }
            // Other telemetry topics (counters, ...) are not reports.
            Err(_) => None,
        }
    }

    /// Every report queued now, without waiting.
    pub fn drain(&mut self) -> Vec<PlayerTelemetry> {
        let mut out = Vec::new();
        while let Ok((k, b)) = self.rx.try_recv() {
            out.extend(self.check(&k, &b));
        }
        out
    }

    /// Waits for the next report.
    pub async fn next(&mut self) -> Option<PlayerTelemetry> {
        loop {
            let (k, b) = self.rx.recv().await?;
            if let Some(t) = self.check(&k, &b) {
                return Some(t);
            }
        }
    }

    /// Samples refused by the verifier, and samples dropped because the queue was full.
    pub fn dropped(&self) -> (u64, u64) {
        (
            self.refused,
            self.overflow.load(std::sync::atomic::Ordering::Relaxed),
        )
    }
}
