//! Replay protection: per-sender sequence windows and a cycle window.
//!
//! An eavesdropper can record a valid envelope and send it again; its tag still
//! verifies. So a receiver accepts each (sender, epoch, seq) at most once, with a sliding
//! window of [`SEQ_WINDOW`] sequence numbers per sender as in IPsec ESP (RFC 4303 §3.4.3)
//! and DTLS (RFC 6347 §4.1.2.6), which tolerates reordering but not duplicates. A
//! restarted sender opens a new, higher epoch; envelopes of an older epoch are refused.
//! On top of that, an envelope whose game cycle lies more than the cycle window behind
//! the newest cycle seen from that sender, or behind the receiver's own cycle, is stale.
//!
//! The guard is pure (no clock): the receiver passes its cycle in. It must only see
//! envelopes whose tag has verified, or forgeries could move the windows.

use std::collections::HashMap;

use crate::keys::Sender;

/// How many sequence numbers behind the newest one are still accepted (once each).
pub const SEQ_WINDOW: u64 = 128;

/// The default cycle window: 100 cycles, 10 s of game time at rcssserver's default
/// `simulator_step` of 100 ms.
pub const DEFAULT_CYCLE_WINDOW: u32 = 100;

/// Why an envelope was refused as a replay.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplayReason {
    /// An epoch older than one already seen from the sender.
    StaleEpoch,
    /// The same sequence number was already accepted.
    Duplicate,
    /// More than [`SEQ_WINDOW`] behind the newest sequence number.
    TooOld,
    /// The game cycle is outside the cycle window.
    StaleCycle,
}

#[derive(Debug, Clone, Copy)]
struct Window {
    epoch: u64,
    highest: u64,
    /// Bit i set: `highest - i` was accepted.
    seen: u128,
    newest_cycle: u32,
}

/// The replay state of one receiver.
#[derive(Debug, Clone)]
pub struct ReplayGuard {
    cycle_window: u32,
    peers: HashMap<Sender, Window>,
}

impl ReplayGuard {
    /// A guard with the given cycle window (see [`DEFAULT_CYCLE_WINDOW`]).
    pub fn new(cycle_window: u32) -> Self {
        ReplayGuard {
            cycle_window,
            peers: HashMap::new(),
        }
    }

    /// Checks an authenticated envelope and, if fresh, records it. `now` is the
    /// receiver's game cycle, if it knows one.
    pub fn check(
        &mut self,
        sender: Sender,
        epoch: u64,
        seq: u64,
        cycle: u32,
        now: Option<u32>,
    ) -> Result<(), ReplayReason> {
        let stale = |newest: u32| cycle.saturating_add(self.cycle_window) < newest;
        if now.is_some_and(stale) {
            return Err(ReplayReason::StaleCycle);
        }
        let Some(w) = self.peers.get_mut(&sender) else {
            self.peers.insert(
                sender,
                Window {
                    epoch,
                    highest: seq,
                    seen: 1,
                    newest_cycle: cycle,
                },
            );
            return Ok(());
        };
        if epoch < w.epoch {
            return Err(ReplayReason::StaleEpoch);
        }
        if epoch > w.epoch {
            *w = Window {
                epoch,
                highest: seq,
                seen: 1,
                newest_cycle: cycle,
            };
            return Ok(());
        }
        if stale(w.newest_cycle) {
            return Err(ReplayReason::StaleCycle);
        }
        if seq > w.highest {
            let shift = seq - w.highest;
            w.seen = if shift >= 128 { 0 } else { w.seen << shift };
            w.seen |= 1;
            w.highest = seq;
        } else {
            let back = w.highest - seq;
            if back >= SEQ_WINDOW {
                return Err(ReplayReason::TooOld);
            }
            let bit = 1u128 << back;
            if w.seen & bit != 0 {
                return Err(ReplayReason::Duplicate);
            }
            w.seen |= bit;
        }
        w.newest_cycle = w.newest_cycle.max(cycle);
        Ok(())
    }
}

impl Default for ReplayGuard {
    fn default() -> Self {
        ReplayGuard::new(DEFAULT_CYCLE_WINDOW)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::keys::Unum;

    fn p(n: u8) -> Sender {
        Sender::Player(Unum::new(n).unwrap())
    }

    #[test]
    fn duplicates_are_refused_reordering_is_not() {
        let mut g = ReplayGuard::default();
        assert_eq!(g.check(p(1), 5, 10, 100, None), Ok(()));
        assert_eq!(g.check(p(1), 5, 12, 100, None), Ok(()));
        assert_eq!(g.check(p(1), 5, 11, 100, None), Ok(()));
        assert_eq!(
            g.check(p(1), 5, 11, 100, None),
            Err(ReplayReason::Duplicate)
        );
        assert_eq!(
            g.check(p(1), 5, 12, 100, None),
            Err(ReplayReason::Duplicate)
        );
        // Another sender has its own window.
        assert_eq!(g.check(p(2), 5, 11, 100, None), Ok(()));
    }

    #[test]
    fn the_sequence_window_slides() {
        let mut g = ReplayGuard::default();
        assert_eq!(g.check(p(1), 1, 0, 0, None), Ok(()));
        assert_eq!(g.check(p(1), 1, 200, 0, None), Ok(()));
        assert_eq!(g.check(p(1), 1, 0, 0, None), Err(ReplayReason::TooOld));
        assert_eq!(g.check(p(1), 1, 72, 0, None), Err(ReplayReason::TooOld));
        assert_eq!(g.check(p(1), 1, 73, 0, None), Ok(()));
        assert_eq!(g.check(p(1), 1, 73, 0, None), Err(ReplayReason::Duplicate));
    }

    #[test]
    fn epochs_only_move_forward() {
        let mut g = ReplayGuard::default();
        assert_eq!(g.check(p(3), 10, 50, 0, None), Ok(()));
        assert_eq!(g.check(p(3), 11, 0, 0, None), Ok(()));
        assert_eq!(
            g.check(p(3), 10, 51, 0, None),
            Err(ReplayReason::StaleEpoch)
        );
        assert_eq!(g.check(p(3), 11, 0, 0, None), Err(ReplayReason::Duplicate));
    }

    #[test]
    fn old_cycles_are_stale() {
        let mut g = ReplayGuard::new(50);
        assert_eq!(g.check(p(4), 1, 0, 1000, None), Ok(()));
        assert_eq!(
            g.check(p(4), 1, 1, 949, None),
            Err(ReplayReason::StaleCycle)
        );
        assert_eq!(g.check(p(4), 1, 2, 950, None), Ok(()));
        assert_eq!(
            g.check(p(5), 1, 0, 10, Some(100)),
            Err(ReplayReason::StaleCycle)
        );
        assert_eq!(g.check(p(5), 1, 0, 60, Some(100)), Ok(()));
    }
}
