//! Teamwork (being written).
