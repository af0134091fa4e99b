//! `porous_sph`: the simulator as a Python module. A [`Simulation`] loads a
//! scene by file or built-in name (resolved as `sph run` resolves it),
//! steps it, and hands out its particle fields as numpy arrays, read-only
//! views over the simulation's own buffers where their layout allows.
//!
//! Depends on the simulator crates and `sph-cli`'s library (scenes, errors,
//! summary); must not depend on the command's output, rendering or
//! progress modules.

mod errors;
mod fields;
mod simulation;
mod threads;
mod views;

use pyo3::prelude::*;

/// The built-in scenes as `(name, description)` pairs, sorted by name.
#[pyfunction]
fn scenes() -> PyResult<Vec<(String, Option<String>)>> {
    let dir = sph_cli::scenes::scenes_dir();
    let entries = sph_cli::scenes::builtin_scenes(&dir).map_err(errors::to_py)?;
    Ok(entries
        .into_iter()
        .map(|e| (e.name, e.description))
        .collect())
}

/// The directory the built-in scene names resolve in (`$SPH_SCENES_DIR`,
/// else the repository's `scenes/`).
#[pyfunction]
fn scenes_dir() -> String {
    sph_cli::scenes::scenes_dir().display().to_string()
}

#[pymodule]
fn porous_sph(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<simulation::Simulation>()?;
    m.add("SceneError", m.py().get_type::<errors::SceneError>())?;
    m.add(
        "SimulationError",
        m.py().get_type::<errors::SimulationError>(),
    )?;
    m.add_function(wrap_pyfunction!(scenes, m)?)?;
    m.add_function(wrap_pyfunction!(scenes_dir, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
