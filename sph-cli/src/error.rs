//! Errors of the command line and their exit codes: 2 for bad input (scene,
//! flags, paths that cannot be written), 1 for a simulation that failed.

use std::fmt;
use std::path::Path;

/// Why a command stopped; `main` prints it as one `error: ...` line.
#[derive(Debug)]
pub enum CliError {
    /// Bad input: a scene that does not load, a path that cannot be written.
    Input(String),
    /// The simulation failed (non-finite state, failed solve).
    Simulation(String),
}

impl CliError {
    pub fn input(msg: impl Into<String>) -> Self {
        CliError::Input(msg.into())
    }

    /// An I/O failure on `path`, as one line naming it.
    pub fn io(what: &str, path: &Path, err: &std::io::Error) -> Self {
        CliError::Input(format!("{what} {}: {err}", path.display()))
    }

    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) => 2,
            CliError::Simulation(_) => 1,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let msg = match self {
            CliError::Input(m) | CliError::Simulation(m) => m,
        };
        // Keep it to one line whatever the source said.
        let mut first = true;
        for line in msg.lines().map(str::trim).filter(|l| !l.is_empty()) {
            if !first {
                f.write_str("; ")?;
            }
            f.write_str(line)?;
            first = false;
        }
        Ok(())
    }
}

impl std::error::Error for CliError {}
