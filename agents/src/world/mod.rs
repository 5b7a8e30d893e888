//! The world state (being written).
