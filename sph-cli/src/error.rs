//! Errors of the command line and their exit codes: 2 for bad input (scene,
//! flags, checkpoints, output paths found unwritable before the run), 1 for
//! a run that failed (the simulation, or writing its output, e.g. a full
//! disk), 128 + the signal's number for a run stopped by a signal.

use std::fmt;
use std::path::Path;

/// Why a command stopped; `main` prints it as one `error: ...` line.
#[derive(Debug)]
pub enum CliError {
    /// Bad input: a scene that does not load, a path that cannot be written.
    Input(String),
    /// The simulation failed (non-finite state, failed solve).
    Simulation(String),
    /// Output could not be written while running (a full disk).
    Output(String),
    /// Stopped by a signal (Ctrl-C, SIGTERM, SIGHUP) after saving frame,
    /// checkpoint and summary.
    Interrupted { message: String, signal: i32 },
}

impl CliError {
    pub fn input(msg: impl Into<String>) -> Self {
        CliError::Input(msg.into())
    }

    /// An I/O failure on `path`, as one line naming it.
    pub fn io(what: &str, path: &Path, err: &std::io::Error) -> Self {
        CliError::Input(format!("{what} {}: {err}", path.display()))
    }

    /// A write to `path` that failed while running.
    pub fn write(what: &str, path: &Path, err: &std::io::Error) -> Self {
        CliError::Output(format!("{what} {}: {err}", path.display()))
    }

    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) => 2,
            CliError::Simulation(_) | CliError::Output(_) => 1,
            CliError::Interrupted { signal, .. } => (128 + signal).clamp(129, 255) as u8,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let msg = match self {
            CliError::Input(m)
            | CliError::Simulation(m)
            | CliError::Output(m)
            | CliError::Interrupted { message: m, .. } => m,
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

/// Parse the process's arguments as `C`. A bad flag or value is reported as
/// every other bad input is: one `error: ...` line on stderr and exit code 2
/// (clap's own report spans several lines: usage, tips, a pointer to
/// `--help`). `--help` and `--version` print as clap prints them.
pub fn parse_args_or_exit<C: clap::Parser>() -> C {
    use clap::error::ErrorKind;
    match C::try_parse() {
        Ok(c) => c,
        Err(e) => match e.kind() {
            ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => e.exit(),
            _ => {
                eprintln!("error: {}", clap_error_line(&e));
                std::process::exit(2)
            }
        },
    }
}

/// A clap error as one line: its message, value and tips, without the usage
/// and the pointer to `--help` (which the line ends with, in short).
pub fn clap_error_line(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let mut line = String::new();
    for part in text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .filter(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
    {
        let part = part.strip_prefix("error:").map_or(part, str::trim_start);
        if !line.is_empty() {
            // A list after "...:" or "[possible values: ...]" continues the
            // sentence; a tip is a sentence of its own.
            line.push_str(if line.ends_with(':') || part.starts_with('[') {
                " "
            } else {
                "; "
            });
        }
        line.push_str(part);
    }
    if line.is_empty() {
        line = e.kind().to_string();
    }
    line.push_str(" (see --help)");
    line
}
