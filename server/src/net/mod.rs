//! The UDP front end (being written).
