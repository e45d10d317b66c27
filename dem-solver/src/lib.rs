//! dem-solver (being written).
