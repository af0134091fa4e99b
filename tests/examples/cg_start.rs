//! Which initial guess makes the non-pressure CG converge faster (docs/model.md
//! §3): the old velocity `v`, or `v` plus the previous step's change?
//!
//! `cargo run --release -p sph-tests --example cg_start`

use sph_core::scene::SceneOverrides;
use sph_solve::{Simulation, SimulationOptions};
use sph_tests::{run_until, scene_path};

fn average_cg_iterations(scene: &str, radius: f64, until: f64, warm: bool) -> (f64, f64) {
    let overrides = SceneOverrides {
        particle_radius: Some(radius),
        ..Default::default()
    };
    let loaded = sph_core::scene::load_scene_file(
        &scene_path(scene),
        &overrides,
        &sph_solve::terms::scene_keys(),
    )
    .expect("scene");
    let options = SimulationOptions {
        cg_warm_start: warm,
        ..Default::default()
    };
    let mut sim = Simulation::new(loaded.world, options);
    run_until(&mut sim, until);
    (
        sim.stats.cg_iterations as f64 / sim.stats.steps as f64,
        sim.stats.max_force_residual,
    )
}

fn main() {
    println!("| scene | r m | simulated s | CG it/step from v | from v + previous change | max residual (v) | max residual (warm) |");
    println!("|---|---|---|---|---|---|---|");
    for (scene, radius, until) in [
        ("dam_break", 0.02, 0.5),
        ("capillary", 0.04, 0.5),
        ("seepage", 0.04, 0.5),
    ] {
        let (cold, cold_res) = average_cg_iterations(scene, radius, until, false);
        let (warm, warm_res) = average_cg_iterations(scene, radius, until, true);
        println!("| {scene} | {radius} | {until} | {cold:.2} | {warm:.2} | {cold_res:.1e} | {warm_res:.1e} |");
    }
}
