//! Payload types the bus defines itself. The agreement and the formation switch belong
//! to `config` and the coach; the bus carries them as opaque serde payloads.

use serde::{Deserialize, Serialize};

use crate::envelope::PlayMode;

/// The coach's announcement on `lockerroom/<team>/sync` that a sync point begins or ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SyncAnnouncement {
    /// True when the sync point begins, false when play resumes.
    pub begins: bool,
    /// The play mode that made (or ended) it.
    pub play_mode: PlayMode,
    /// The cycle of the announcement.
    pub cycle: u32,
}
