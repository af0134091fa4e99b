//! Boundary sampling (being written).
