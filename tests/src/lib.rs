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

/// Path of one of the reference implementation's scene files, kept as test
/// data in `tests/data/reference-scenes/`.
pub fn reference_scene_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("data/reference-scenes")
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
    let loaded = load_scene_file(&path, &overrides, &sph_solve::terms::scene_keys())
        .unwrap_or_else(|e| panic!("{e}"));
    Simulation::new(loaded.world, SimulationOptions::default())
}

/// A scene file as JSON, to be changed by a test before loading.
pub fn scene_json(path: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A simulation of a scene given as JSON.
pub fn simulation_from_json(
    name: &str,
    scene: &serde_json::Value,
    overrides: SceneOverrides,
) -> Simulation {
    simulation_from_json_with_options(name, scene, overrides, SimulationOptions::default())
}

/// A simulation of a scene given as JSON, with other simulation options.
pub fn simulation_from_json_with_options(
    name: &str,
    scene: &serde_json::Value,
    overrides: SceneOverrides,
    options: SimulationOptions,
) -> Simulation {
    let loaded = sph_core::scene::load_scene_str(
        &scene.to_string(),
        &format!("{name}.json"),
        &overrides,
        &sph_solve::terms::scene_keys(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    Simulation::new(loaded.world, options)
}

/// A step's pressure solve met the scene's density tolerance, unless it
/// stopped at its iteration cap (counted and warned about elsewhere).
pub fn assert_density_within_tolerance(
    name: &str,
    sim: &Simulation,
    report: &sph_solve::StepReport,
) {
    if !report.pressure.hit_limit {
        assert!(
            report.pressure.density_error_avg_percent
                <= sim.settings.pressure_max_error_percent + 1e-12,
            "{name}: density error {} % at t = {:.4}",
            report.pressure.density_error_avg_percent,
            sim.time
        );
    }
}

/// Run until `t` (simulated seconds), panicking with the time on a failed step.
pub fn run_until(sim: &mut Simulation, t: f64) {
    while sim.time < t - 1e-9 {
        let now = sim.time;
        if let Err(e) = sim.step() {
            panic!("{}: step failed at t = {now:.4}: {e}", sim.name);
        }
    }
}

/// Mean position of the solid particles.
pub fn solid_centre(sim: &Simulation) -> sph_core::Vector3<f64> {
    let solids = &sim.particles.dynamic.position[sim.particles.solid_range()];
    solids.iter().sum::<sph_core::Vector3<f64>>() / solids.len().max(1) as f64
}

/// Mean position of the fluid particles.
pub fn fluid_centre(sim: &Simulation) -> sph_core::Vector3<f64> {
    let fluid = &sim.particles.dynamic.position[sim.particles.fluid_range()];
    fluid.iter().sum::<sph_core::Vector3<f64>>() / fluid.len().max(1) as f64
}

/// A 0.8 × 0.5 × 0.3 m tank with 0.2 m of water (r = 2 cm) and a vertical
/// plate standing in it at x = -0.25 that, with `moving`, moves +x at
/// 0.25 m/s from 0.021 s to 0.221 s, then stops (the times lie between
/// steps of 2 ms, so which steps move the plate does not hinge on round-off).
pub fn plate_scene(moving: bool, cfl: bool) -> serde_json::Value {
    let mut plate = serde_json::json!({
        "geometryFile": "UnitBox.obj", "translation": [-0.25, 0.22, 0.0],
        "scale": [0.04, 0.4, 0.28]
    });
    if moving {
        plate["motion"] = serde_json::json!([
            { "type": "translate", "velocity": [0.25, 0, 0], "start": 0.021, "end": 0.221 }
        ]);
    }
    serde_json::json!({
        "Configuration": {
            "particleRadius": 0.02, "timeStepSize": 0.002, "cflMethod": if cfl { 1 } else { 0 },
            "cflFactor": 0.5, "cflMinTimeStepSize": 1e-4, "cflMaxTimeStepSize": 0.002,
            "stopAt": 1.0, "PIISPH": { "minIterations": 2, "maxIterations": 100, "maxError": 0.05 }
        },
        "Materials": [ { "id": "water", "density0": 1000, "PIISPH": { "viscosity": 0.01 } } ],
        "RigidBodies": [
            { "geometryFile": "UnitBox.obj", "translation": [0, 0.25, 0], "scale": [0.8, 0.5, 0.3],
              "isWall": true, "mapInvert": true },
            plate
        ],
        "FluidBlocks": [
            { "id": "water", "start": [-0.38, 0.02, -0.14], "end": [-0.29, 0.22, 0.14] },
            { "id": "water", "start": [-0.21, 0.02, -0.14], "end": [0.38, 0.22, 0.14] }
        ]
    })
}

/// `‖a - b‖` over all slots of two slot vectors.
pub fn distance(a: &[sph_core::Vector3<f64>], b: &[sph_core::Vector3<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(a, b)| (a - b).norm_squared())
        .sum::<f64>()
        .sqrt()
}
