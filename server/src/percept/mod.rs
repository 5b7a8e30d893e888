//! Percept generation (being written).
