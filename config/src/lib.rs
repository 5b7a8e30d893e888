//! The locker-room agreement: what the team agrees on before the match and at every sync
//! point, as typed data loaded from TOML and validated.
//!
//! Module map:
//! - [`agreement`]: the document ([`AgreementDoc`]), the validated [`Agreement`] with its
//!   content hash, and the [`AgreementSlot`] that never adopts an invalid agreement.
//! - [`formation`]: formations, flexible positions (home point, home range, max range, ball
//!   reaction, marking) and units with captains.
//! - [`set_play`]: set plays for every restart, ours and theirs, and their resolution
//!   against a ball position.
//! - [`switch_rule`]: the formation-switch rule on time remaining and goal difference.
//! - [`protocol`]: the communication protocol (shaping profiles, in-play message kinds,
//!   sync points, bus key and credentials reference).
//! - [`comms`]: the communication data shared with `bus` (message kinds, shaping profiles).
//! - [`pitch`]: rcssserver's field frame and constants, points and areas.
//! - [`error`]: diagnostics (`file:line:col: field.path: why`), collected, never first-only.
//! - `load`: TOML loading with recovery and span lookup (private; see [`Agreement::from_str`]).
//! - [`shipped`]: the agreements in `config/agreements/`, built in.
//! - [`sketch`]: an ASCII drawing of a formation on the pitch, with a legend.
//!
//! Invariants: an [`Agreement`] is always valid (private fields, every constructor
//! validates, serde included); loading never panics on any input; validation reports every
//! problem it finds. This crate knows nothing about networking.

pub mod agreement;
pub mod comms;
pub mod error;
pub mod formation;
mod load;
pub mod pitch;
pub mod protocol;
pub mod set_play;
pub mod shipped;
pub mod sketch;
pub mod switch_rule;

pub use agreement::{Agreement, AgreementDoc, AgreementSlot, ContentHash, Offered};
pub use error::{AgreementErrors, Diagnostic, FieldPath, LineCol, Problem};
pub use formation::{BallReaction, Formation, Marking, Position, Unit, UnitKind, Unum};
pub use pitch::{Area, Circle, Point, Rect, nearest_point_in};
pub use protocol::{Credentials, Protocol};
pub use set_play::{
    Behaviour, Location, ResolvedBehaviour, ResolvedRole, ResolvedSetPlay, SetPlay, SetPlayKind,
    SetPlayRole, SetPlays, Side,
};
pub use shipped::{default_agreement_path, shipped};
pub use switch_rule::{CyclesRemaining, GoalDifference, SwitchCase, SwitchRule};
