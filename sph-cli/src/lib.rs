//! What the `sph` command shares with other front ends (the Python
//! package): resolving and loading scenes by name or path, the one-line
//! errors of bad input and failed runs, and the run summary.
//!
//! Depends on the simulator crates (and clap, for the one-line form of a bad
//! flag); must not depend on the command's modules: nothing here writes
//! frames, plots or progress.

pub mod error;
pub mod scenes;
pub mod summary;
