//! fem-solver (being written).
