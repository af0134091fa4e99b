//! Shared helpers for the integration tests: load built-in scenes and run
//! them through the library.

use sph_core::scene::{load_scene_file, SceneOverrides};
use sph_solve::{Simulation, SimulationOptions};
use std::path::PathBuf;

/// Path of a built-in scene file.
pub fn scene_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../scenes")
        .join(format!("{name}.json"))
}

/// Path of one of the reference implementation's scene files in `../shared`.
pub fn reference_scene_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/reference-scenes")
        .join(format!("{name}.json"))
}

/// A simulation of a built-in scene (or a `.json` path), optionally at
/// another particle radius.
pub fn simulation(name: &str, radius: Option<f64>) -> Simulation {
    simulation_with(
        name,
        SceneOverrides {
            particle_radius: radius,
            ..Default::default()
        },
    )
}

/// A simulation of a built-in scene (or a `.json` path) with overrides.
pub fn simulation_with(name: &str, overrides: SceneOverrides) -> Simulation {
    let path = if name.ends_with(".json") {
        PathBuf::from(name)
    } else {
        scene_path(name)
    };
    let loaded = load_scene_file(&path, &overrides).unwrap_or_else(|e| panic!("{e}"));
    Simulation::new(loaded.world, SimulationOptions::default())
}
