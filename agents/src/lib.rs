//! `agents`: the player, built as the paper's team member agent architecture.
//!
//! Module map:
//! - [`world`]: the world state (what the agent believes): self-localization, ball and
//!   players with confidence, game state; updated from percepts and teammates' messages.
//! - [`skills`]: external behaviours' building blocks, one job each (go to point,
//!   intercept, kick to, dribble, shoot, pass, clear, hold, goalie, neck and view).
//! - [`team`]: the locker-room agreement's use: internal state, internal behaviours
//!   (role, formation belief, position map, set plays), and the external behaviour that
//!   picks the cycle's skill.

pub mod skills;
pub mod team;
pub mod world;
