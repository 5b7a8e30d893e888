//! Skills (being written).
