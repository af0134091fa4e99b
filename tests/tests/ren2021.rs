//! The porous model of Ren et al. 2021 (the `ren2021` mode, docs/ren2021.md)
//! at a coarse radius: fluid volume (free plus absorbed) is conserved by
//! absorption and emission, the fractions stay in [0, 1], absorption stops
//! near the pressure ratio's cap, a dry block beside water absorbs and a
//! saturated one in air emits, a slower absorption rate absorbs less.

use serde_json::{json, Value};
use sph_core::scene::SceneOverrides;
use sph_solve::Simulation;
use sph_tests::{scene_json, scene_path, simulation_from_json};

/// Radius of these runs (the comparison scene: 560 fluid, 729 solid particles).
const RADIUS: f64 = 0.05;

/// The exchange per step scales with `κ (V⁰ ∇W)² ∝ κ / h²` (REN2021 step 8):
/// the built-in variants' 1e-10 m² at r = 2 cm, scaled to this radius, so
/// that the rates of scenes/README.md have the same effect here.
const PERMEABILITY: f64 = 1e-10 * (RADIUS / 0.02) * (RADIUS / 0.02);
const SLOW: f64 = 0.5;
const FAST: f64 = 10.0;

/// The comparison scene (water on both sides of a porous block) in the
/// ren2021 mode with the given `Configuration.PIISPH.ren2021` keys.
fn comparison(ren2021: Value) -> Value {
    let mut scene = scene_json(&scene_path("comparison/default"));
    let solver = scene["Configuration"]["PIISPH"].as_object_mut().unwrap();
    for key in ["drag", "adhesion", "adhesionFalloff"] {
        solver.remove(key);
    }
    solver.insert("mode".into(), json!("ren2021"));
    solver.insert("ren2021".into(), ren2021);
    // The pools reach the block (their inner faces 2 cm from it), so that
    // absorption starts at once.
    for b in scene["FluidBlocks"].as_array_mut().unwrap() {
        if b["id"] == "fluid" {
            let (inner, value) = if b["start"][0].as_f64().unwrap() < 0.0 {
                ("end", -0.5)
            } else {
                ("start", 0.5)
            };
            b[inner][0] = json!(value);
        }
    }
    scene
}

fn run(name: &str, scene: &Value) -> Simulation {
    let overrides = SceneOverrides {
        particle_radius: Some(RADIUS),
        ..Default::default()
    };
    simulation_from_json(name, scene, overrides)
}

/// `(Σ_f α_f, Σ_f β_f)` over fluid particles.
fn fractions(sim: &Simulation) -> (f64, f64) {
    let nf = sim.particles.n_fluid;
    let alpha = sim.particles.dynamic.free_fraction[..nf].iter().sum();
    let beta = sim.ren2021.as_ref().unwrap().absorbed[..nf].iter().sum();
    (alpha, beta)
}

/// After each step: every fluid particle's `α + β` is 1 and both are in
/// [0, 1] (so the fluid volume, free plus absorbed, is the particles'
/// volume); fails if absorption or emission moved volume into or out of
/// nothing, or let a fraction leave its range.
fn check_fractions(name: &str, sim: &Simulation) {
    let nf = sim.particles.n_fluid;
    let alpha = &sim.particles.dynamic.free_fraction;
    let beta = &sim.ren2021.as_ref().unwrap().absorbed;
    for f in 0..nf {
        assert!(
            (0.0..=1.0).contains(&alpha[f]) && (0.0..=1.0).contains(&beta[f]),
            "{name}: particle {f} has α = {}, β = {}",
            alpha[f],
            beta[f]
        );
        assert!(
            (alpha[f] + beta[f] - 1.0).abs() <= 1e-14,
            "{name}: particle {f}: α + β = {}",
            alpha[f] + beta[f]
        );
    }
    let (a, b) = fractions(sim);
    assert!(
        (a + b - nf as f64).abs() <= 1e-12 * nf as f64,
        "{name}: free plus absorbed volume {} of {nf} particles' volume",
        a + b
    );
}

/// The absorbed fraction `Σ β / n_fluid` after `steps` steps, with the
/// fractions checked after every step.
fn absorbed_after(name: &str, scene: &Value, steps: usize) -> (Simulation, f64) {
    let mut sim = run(name, scene);
    for _ in 0..steps {
        sim.step().unwrap_or_else(|e| panic!("{name}: {e}"));
        check_fractions(name, &sim);
    }
    let share = fractions(&sim).1 / sim.particles.n_fluid as f64;
    (sim, share)
}

#[test]
fn dry_block_beside_water_absorbs_and_keeps_the_fluid_volume() {
    let scene = comparison(json!({ "absorptionRate": FAST, "permeability": PERMEABILITY }));
    let (sim, share) = absorbed_after("dry block", &scene, 150);
    assert!(share > 0.02, "absorbed share {share}");
    let content: f64 = sim.ren2021.as_ref().unwrap().content.iter().sum();
    assert!(content > 0.0, "fluid content {content}");
    println!("absorbed share after 150 steps: {share:.4}");
}

#[test]
fn slow_absorption_absorbs_less_than_fast() {
    let slow = comparison(json!({ "absorptionRate": SLOW, "permeability": PERMEABILITY }));
    let fast = comparison(json!({ "absorptionRate": FAST, "permeability": PERMEABILITY }));
    let (_, slow_share) = absorbed_after("slow", &slow, 250);
    let (_, fast_share) = absorbed_after("fast", &fast, 250);
    println!("absorbed share after 250 steps: slow {slow_share:.4}, fast {fast_share:.4}");
    assert!(slow_share > 0.0, "slow absorbed nothing");
    assert!(
        slow_share < 0.8 * fast_share,
        "slow {slow_share} against fast {fast_share}"
    );
}

#[test]
fn absorption_stops_near_the_pressure_ratio_cap() {
    let ratio = 0.3;
    let mut scene = comparison(json!({
        "absorptionRate": 5.0 * FAST, "permeability": PERMEABILITY, "pressureRatio": ratio
    }));
    // Without gravity the pools rest against the block: the exchange is
    // the only thing that moves fluid into it. A rate high enough that the
    // weaker drive of the low pressure ratio still lifts fractions past the
    // 0.01 floor.
    scene["Configuration"]["gravitation"] = json!([0.0, 0.0, 0.0]);
    let (sim, _) = absorbed_after("capped", &scene, 300);
    let state = sim.ren2021.as_ref().unwrap();
    let phi0 = 0.6;
    let cap = ratio * phi0;
    let max = state.content.iter().copied().fold(0.0, f64::max);
    let wet: Vec<f64> = state.content.iter().copied().filter(|&z| z > 0.0).collect();
    let mean = wet.iter().sum::<f64>() / wet.len().max(1) as f64;
    println!(
        "cap {cap}: max content {max:.4}, mean of {} wet {mean:.4}",
        wet.len()
    );
    assert!(
        max > 0.5 * cap,
        "largest content {max} far below the cap {cap}"
    );
    assert!(max < 1.3 * cap, "largest content {max} above the cap {cap}");
}

#[test]
fn saturated_block_in_air_emits() {
    // The comparison's block, no pools: fluid sampled on the block's
    // lattice, all of it absorbed at the start.
    let mut scene = comparison(json!({ "absorptionRate": FAST, "permeability": PERMEABILITY }));
    let blocks = scene["FluidBlocks"].as_array_mut().unwrap();
    blocks.retain(|b| b["id"] == "solid");
    let mut water = blocks[0].clone();
    water["id"] = json!("fluid");
    blocks.push(water);
    let mut sim = run("saturated", &scene);
    let nf = sim.particles.n_fluid;
    sim.particles.dynamic.free_fraction[..nf].fill(0.0);
    sim.ren2021.as_mut().unwrap().absorbed[..nf].fill(1.0);
    check_fractions("saturated", &sim);
    for _ in 0..100 {
        sim.step().unwrap_or_else(|e| panic!("saturated: {e}"));
        check_fractions("saturated", &sim);
    }
    let share = fractions(&sim).1 / nf as f64;
    println!("absorbed share after 100 steps: {share:.4}");
    assert!(share < 0.95, "absorbed share {share}: nothing emitted");
}

/// Every state of the model as bits: positions, velocities, free and
/// absorbed fractions, fluid content, pore pressure.
fn ren_bits(sim: &Simulation) -> Vec<u64> {
    let set = &sim.particles.dynamic;
    let state = sim.ren2021.as_ref().unwrap();
    set.position
        .iter()
        .chain(&set.velocity)
        .flat_map(|v| v.iter().map(|c| c.to_bits()))
        .chain(set.free_fraction.iter().map(|a| a.to_bits()))
        .chain(state.absorbed.iter().map(|b| b.to_bits()))
        .chain(state.content.iter().map(|z| z.to_bits()))
        .chain(state.pore_pressure.iter().map(|p| p.to_bits()))
        .collect()
}

/// A run of the ren2021 mode resumed from a checkpoint taken while it
/// absorbs continues bit for bit like the uninterrupted one (the model's
/// state is in the checkpoint, and the reorder carries it).
#[test]
fn resumed_ren2021_run_matches_uninterrupted_run_bit_for_bit() {
    let scene = comparison(json!({ "absorptionRate": 5.0 * FAST, "permeability": PERMEABILITY }));
    let (straight, _) = absorbed_after("straight", &scene, 160);
    let (first, share) = absorbed_after("first", &scene, 100);
    assert!(share > 0.0, "nothing absorbed at the checkpoint");
    let mut file = Vec::new();
    first.write_checkpoint(&mut file).expect("write");
    drop(first);
    let mut resumed = run("resumed", &scene);
    resumed.restore_checkpoint(&file[..]).expect("restore");
    for _ in 0..60 {
        resumed.step().expect("step");
    }
    assert!(fractions(&resumed).1 > 0.0);
    assert_eq!(straight.stats.steps, resumed.stats.steps);
    assert!(
        ren_bits(&straight) == ren_bits(&resumed),
        "resumed state differs"
    );
}
