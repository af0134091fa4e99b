//! Scenes of the validation cases, written as scene files are (the same
//! loader, so a case runs what `sph run` would run), and the stepping loop.

use crate::error::CliError;
use serde_json::{json, Value};
use sph_core::scene::{load_scene_str, SceneOverrides};
use sph_core::world::World;
use sph_solve::{Simulation, SimulationOptions};

/// A scene file's `Configuration` for a fixed time step `dt` (s), particle
/// radius `r` (m) and pressure tolerance `max_error` (% of ρ⁰).
pub fn configuration(r: f64, dt: f64, max_error: f64) -> Value {
    json!({
        "particleRadius": r,
        "timeStepSize": dt,
        "cflMethod": 0,
        "gravitation": [0.0, -9.81, 0.0],
        "boundaryHandlingMethod": 0,
        "PIISPH": { "minIterations": 2, "maxIterations": 500, "maxError": max_error }
    })
}

/// A closed box-shaped container (`RigidBodies` entry) from `min` to `max`.
pub fn container(min: [f64; 3], max: [f64; 3]) -> Value {
    let centre: Vec<f64> = (0..3).map(|k| 0.5 * (min[k] + max[k])).collect();
    let scale: Vec<f64> = (0..3).map(|k| max[k] - min[k]).collect();
    json!({
        "geometryFile": "UnitBox.obj",
        "translation": centre,
        "scale": scale,
        "isWall": true,
        "mapInvert": true
    })
}

/// A `FluidBlocks` entry of material `id`.
pub fn block(id: &str, start: [f64; 3], end: [f64; 3]) -> Value {
    json!({ "id": id, "denseMode": 0, "start": start, "end": end })
}

/// A `FluidBlocks` entry of material `id` with `n` particles per axis at
/// spacing 2r centred on `c`, its faces at `c ± n r` (a block from `start`
/// to `end` holds `round((end - start) / 2r) - 1` particles per axis, the
/// first at `start + 2r`).
pub fn centred_block(id: &str, c: [f64; 3], n: [usize; 3], r: f64) -> Value {
    let half = |k: usize| (n[k] + 1) as f64 * r;
    block(
        id,
        [c[0] - half(0), c[1] - half(1), c[2] - half(2)],
        [c[0] + half(0), c[1] + half(1), c[2] + half(2)],
    )
}

/// The world of a scene given as JSON.
pub fn world(name: &str, scene: &Value) -> Result<World, CliError> {
    let loaded = load_scene_str(
        &scene.to_string(),
        name,
        &SceneOverrides::default(),
        &sph_solve::terms::scene_keys(),
    )
    .map_err(|e| CliError::Simulation(format!("validation scene {name}: {e}")))?;
    let mut world = loaded.world;
    world.name = name.to_string();
    Ok(world)
}

/// A simulation of `world` with the default options.
pub fn simulation(world: World) -> Simulation {
    Simulation::new(world, SimulationOptions::default())
}

/// Step until `t` (s); `observe` sees the state after every step.
pub fn advance(
    sim: &mut Simulation,
    t: f64,
    mut observe: impl FnMut(&Simulation),
) -> Result<(), CliError> {
    // A step ends within a thousandth of Δt of `t` rather than one step past it.
    while sim.time < t - 1e-3 * sim.next_dt() {
        let t0 = sim.time;
        if let Err(e) = sim.step() {
            return Err(CliError::Simulation(format!(
                "{}: t = {t0:.4} s: {e}",
                sim.name
            )));
        }
        observe(sim);
    }
    Ok(())
}

/// Least-squares line `y = a + b x` through `points`: `(a, b)`.
pub fn fit_line(points: &[(f64, f64)]) -> (f64, f64) {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(sx, sy), (x, y)| (sx + x / n, sy + y / n));
    let (sxy, sxx) = points.iter().fold((0.0, 0.0), |(sxy, sxx), (x, y)| {
        (sxy + (x - mx) * (y - my), sxx + (x - mx) * (x - mx))
    });
    let b = sxy / sxx;
    (my - b * mx, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitted_line_is_exact_on_a_line() {
        let points: Vec<(f64, f64)> = (0..5).map(|k| (k as f64, 3.0 - 2.0 * k as f64)).collect();
        let (a, b) = fit_line(&points);
        assert!((a - 3.0).abs() < 1e-12 && (b + 2.0).abs() < 1e-12);
    }
}
