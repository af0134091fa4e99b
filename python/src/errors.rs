//! The module's exceptions: the `sph` command's one-line messages, raised
//! as `SceneError` (bad input, exit code 2 there) or `SimulationError`
//! (a failed run, exit code 1 there).

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::PyErr;
use sph_cli::error::CliError;

pyo3::create_exception!(
    porous_sph,
    SceneError,
    PyValueError,
    "A scene that does not load or an option that does not fit it."
);
pyo3::create_exception!(
    porous_sph,
    SimulationError,
    PyRuntimeError,
    "A step that failed (a non-finite state, a failed solve)."
);

/// `e` as the exception of its kind, with the message `sph` prints after `error: `.
pub fn to_py(e: CliError) -> PyErr {
    let message = e.to_string();
    match e {
        CliError::Input(_) => SceneError::new_err(message),
        CliError::Simulation(_) | CliError::Output(_) | CliError::Interrupted { .. } => {
            SimulationError::new_err(message)
        }
    }
}
