//! The team layer: the paper's internal state, internal behaviours and the locker-room
//! agreement's use.
//!
//! - [`situation`]: what internal behaviours read of the world, in our frame.
//! - [`internal`]: the internal state and the [`internal::LockerRoom`] holding the
//!   agreement (reachable only from internal behaviours).
//! - [`behaviours`]: the internal behaviours (formation, roles, set plays, flexible
//!   positions, marking).

pub mod behaviours;
pub mod external;
pub mod internal;
pub mod situation;
