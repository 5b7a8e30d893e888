//! Percept generation: what each client is told, as pure functions.
//!
//! Nothing here does I/O or reads a clock; randomness comes in as a [`rng::Rng`] the
//! caller owns and seeds. The inputs are small plain structs ([`Body`], [`SeenPlayer`],
//! [`Viewer`], ...) that the front end fills from the simulation's world, so every
//! formula can be tested against the fixtures without a running server.
//!
//! Module map:
//! - [`geom`]: the few vector and angle helpers, with rcssserver's conventions
//!   (`normalize_angle`, `Rad2IDegRound`, `Quantize`).
//! - [`rng`]: a small seeded generator (uniform, `decide(prob)`, normal).
//! - [`observe`]: the v18+/v19 observation models (`QuantizeObservation`,
//!   `GaussianObservation` of `visualsenderplayer.cpp`).
//! - [`see`]: the player's `see` (objects, order, cut-offs, lines, flags).
//! - [`view`]: view width/quality, visible angle and the visual send intervals, plus the
//!   synch-mode timer schedule of rcssserver's `synctimer.cpp`.
//! - [`body`]: the player's `sense_body`.
//! - [`hear`]: `say` delivery, hear capacity, attention, ear.
//! - [`global`]: `see_global` / `(ok look ...)` for coach and trainer.
//! - [`fullstate`]: `(fullstate ...)` for `fullstate_l` / `fullstate_r`.
//! - [`freeform`]: the online coach's freeform message budget.
//!

pub mod body;
pub mod freeform;
pub mod fullstate;
pub mod geom;
pub mod global;
pub mod hear;
pub mod observe;
pub mod rng;
pub mod see;
pub mod view;

pub use geom::Vec2;
pub use see::{Body, SeenPlayer, Viewer, VisualWorld};
