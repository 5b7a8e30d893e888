//! The sans-io simulation core (being written).
