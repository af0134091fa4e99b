//! Writing the JSON summary of a run (`--summary FILE`); what it holds is
//! [`sph_cli::summary::Summary`].

use super::write_atomic;
use crate::error::CliError;
use std::path::Path;

pub use sph_cli::summary::{RunInfo, Summary};

/// Write `summary` as pretty JSON, atomically.
pub fn write(summary: &Summary, path: &Path) -> Result<(), CliError> {
    let text = summary
        .to_json()
        .map_err(|e| CliError::Output(format!("cannot encode summary {}: {e}", path.display())))?;
    write_atomic(path, text.as_bytes())
}
