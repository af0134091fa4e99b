//! Coupled (Algorithm 2) against split (Algorithm 1) on the capillary scene
//! at one coarse resolution: time per step, CG iterations, density error,
//! and the largest fixed Δt each mode survives for 0.5 s, at several drags.
//!
//! `cargo run --release -p sph-tests --example coupled_vs_split -- [radius] [drag,..] [Δt ms,..]`

use serde_json::json;
use sph_core::scene::SceneOverrides;
use sph_core::world::SolveMode;
use sph_tests::{scene_json, scene_path, simulation_from_json};
use std::time::Instant;

struct Outcome {
    survived: bool,
    steps: usize,
    ms_per_step: f64,
    cg_iterations: f64,
    pressure_iterations: f64,
    density_error: f64,
    max_speed: f64,
    note: String,
}

fn run(radius: f64, drag: f64, dt: f64, mode: SolveMode) -> Outcome {
    let mut scene = scene_json(&scene_path("capillary"));
    scene["Configuration"]["PIISPH"]["drag"] = json!(drag);
    scene["Configuration"]["timeStepSize"] = json!(dt);
    let overrides = SceneOverrides {
        particle_radius: Some(radius),
        mode: Some(mode),
    };
    let mut sim = simulation_from_json("capillary", &scene, overrides);
    let start = Instant::now();
    let mut note = String::new();
    let mut survived = true;
    while sim.time < 0.5 - 1e-9 {
        if let Err(e) = sim.step() {
            survived = false;
            note = format!("t = {:.3}: {e}", sim.time);
            break;
        }
        // Faster than free fall from 10 m: the state is no longer physical.
        if sim.max_speed() > 14.0 {
            survived = false;
            note = format!("t = {:.3}: speed {:.1} m/s", sim.time, sim.max_speed());
            break;
        }
    }
    let steps = sim.stats.steps.max(1);
    Outcome {
        survived,
        steps: sim.stats.steps,
        ms_per_step: 1e3 * start.elapsed().as_secs_f64() / steps as f64,
        cg_iterations: sim.stats.cg_iterations as f64 / steps as f64,
        pressure_iterations: sim.stats.pressure_iterations as f64 / steps as f64,
        density_error: sim.stats.max_density_error_avg_percent,
        max_speed: sim.max_speed(),
        note,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let radius: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0.04);
    let drags: Vec<f64> = args
        .get(2)
        .map(|s| s.split(',').filter_map(|d| d.parse().ok()).collect())
        .unwrap_or_else(|| vec![1.0, 50.0, 500.0]);
    let steps_ms: Vec<f64> = args
        .get(3)
        .map(|s| s.split(',').filter_map(|d| d.parse().ok()).collect())
        .unwrap_or_else(|| vec![1.0, 2.0, 4.0, 8.0, 12.0, 16.0, 24.0, 32.0]);
    println!(
        "capillary scene, r = {radius} m, threads = {}",
        rayon::current_num_threads()
    );
    println!("| drag Pa s | mode | Δt ms | survived 0.5 s | steps | ms/step | CG it/step | pressure it/step | max avg density error % | max speed m/s | note |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for &drag in &drags {
        for mode in [SolveMode::Coupled, SolveMode::Split] {
            let mut largest = None;
            for &dt_ms in &steps_ms {
                let o = run(radius, drag, dt_ms * 1e-3, mode);
                println!(
                    "| {drag} | {} | {dt_ms} | {} | {} | {:.1} | {:.2} | {:.2} | {:.4} | {:.2} | {} |",
                    mode.name(),
                    if o.survived { "yes" } else { "no" },
                    o.steps,
                    o.ms_per_step,
                    o.cg_iterations,
                    o.pressure_iterations,
                    o.density_error,
                    o.max_speed,
                    o.note
                );
                if !o.survived {
                    break;
                }
                largest = Some(dt_ms);
            }
            println!(
                "<!-- drag {drag}, {}: largest surviving Δt = {largest:?} ms -->",
                mode.name()
            );
        }
    }
}
