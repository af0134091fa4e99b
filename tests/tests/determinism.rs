//! Long runs: a run resumed from a checkpoint continues bit for bit like an
//! uninterrupted one (also with a kinematic plate and the CFL step that
//! follows it), two runs of a scene agree bit for bit, and neighbour lists
//! reused within a skin change no bit.

use sph_core::scene::SceneOverrides;
use sph_solve::{Simulation, SimulationOptions};
use sph_tests::{
    plate_scene, run_until, scene_json, scene_path, simulation_from_json,
    simulation_from_json_with_options,
};

fn capillary() -> Simulation {
    let scene = scene_json(&scene_path("capillary"));
    simulation_from_json(
        "capillary",
        &scene,
        SceneOverrides {
            particle_radius: Some(0.06),
            ..Default::default()
        },
    )
}

fn state_bits(sim: &Simulation) -> Vec<u64> {
    let set = &sim.particles.dynamic;
    let mut bits: Vec<u64> = set
        .position
        .iter()
        .chain(&set.velocity)
        .flat_map(|v| v.iter().map(|c| c.to_bits()))
        .collect();
    bits.extend(set.pressure.iter().map(|p| p.to_bits()));
    bits.extend(set.id.iter().map(|&i| i as u64));
    bits.extend(sim.saturation().unwrap_or(&[]).iter().map(|s| s.to_bits()));
    bits.push(sim.time.to_bits());
    bits
}

#[test]
fn resumed_run_matches_uninterrupted_run_bit_for_bit() {
    let mut straight = capillary();
    run_until(&mut straight, 0.12);

    let mut first = capillary();
    run_until(&mut first, 0.06);
    let mut file = Vec::new();
    first.write_checkpoint(&mut file).expect("write");
    drop(first);
    let mut resumed = capillary();
    resumed.restore_checkpoint(&file[..]).expect("restore");
    run_until(&mut resumed, 0.12);

    assert_eq!(straight.stats.steps, resumed.stats.steps);
    assert_eq!(straight.stats.cg_iterations, resumed.stats.cg_iterations);
    assert_eq!(
        straight.stats.pressure_iterations,
        resumed.stats.pressure_iterations
    );
    assert!(
        state_bits(&straight) == state_bits(&resumed),
        "resumed state differs"
    );
}

/// Positions, velocities and volumes of the boundary particles, as bits.
fn boundary_bits(sim: &Simulation) -> Vec<u64> {
    let b = &sim.particles.boundary;
    b.position
        .iter()
        .chain(&b.velocity)
        .flat_map(|v| v.iter().map(|c| c.to_bits()))
        .chain(b.volume.iter().map(|v| v.to_bits()))
        .collect()
}

#[test]
fn resumed_run_with_a_moving_plate_matches_bit_for_bit() {
    // A small CFL factor, so that the plate's 0.25 m/s (3.2 ms) and then
    // the water's speed set the step, below the 4 ms cap.
    let mut scene = plate_scene(true, true);
    scene["Configuration"]["cflFactor"] = 0.05.into();
    scene["Configuration"]["cflMaxTimeStepSize"] = 0.004.into();
    let plate = || simulation_from_json("plate", &scene, Default::default());
    let mut straight = plate();
    run_until(&mut straight, 0.3);
    // Checkpoints while the plate moves (0.1 s) and after it stopped (0.25 s).
    for at in [0.1, 0.25] {
        let mut first = plate();
        run_until(&mut first, at);
        let mut file = Vec::new();
        first.write_checkpoint(&mut file).expect("write");
        drop(first);
        let mut resumed = plate();
        resumed.restore_checkpoint(&file[..]).expect("restore");
        run_until(&mut resumed, 0.3);
        assert_eq!(
            straight.stats.steps, resumed.stats.steps,
            "checkpoint at {at}"
        );
        assert!(
            state_bits(&straight) == state_bits(&resumed),
            "resumed state differs (checkpoint at {at} s)"
        );
        assert!(
            boundary_bits(&straight) == boundary_bits(&resumed),
            "resumed boundary differs (checkpoint at {at} s)"
        );
    }
    // The plate did move, and the CFL step was below its cap.
    assert!(straight.boundary_rebuilds() > 50);
    assert!(straight.stats.steps > 80, "{} steps", straight.stats.steps);
}

#[test]
fn two_runs_are_bitwise_identical() {
    let mut a = capillary();
    let mut b = capillary();
    run_until(&mut a, 0.08);
    run_until(&mut b, 0.08);
    assert!(state_bits(&a) == state_bits(&b));
}

#[test]
fn a_checkpoint_of_another_scene_is_refused() {
    let mut sim = capillary();
    run_until(&mut sim, 0.01);
    let mut file = Vec::new();
    sim.write_checkpoint(&mut file).expect("write");
    let scene = scene_json(&scene_path("capillary"));
    let mut other = simulation_from_json(
        "capillary",
        &scene,
        SceneOverrides {
            particle_radius: Some(0.08),
            ..Default::default()
        },
    );
    let err = other
        .restore_checkpoint(&file[..])
        .expect_err("other resolution");
    assert!(err.to_string().contains("does not match"), "{err}");
    assert!(other.restore_checkpoint(&b"garbage"[..]).is_err());
    assert!(other.restore_checkpoint(&file[..file.len() / 2]).is_err());
}

#[test]
fn reused_neighbour_lists_change_no_bit() {
    // Capillary (fluid, a porous solid, a static boundary) and the moving
    // plate (a kinematic boundary, CFL steps): without a skin every step
    // searches afresh; with one, steps filter reused candidates while the
    // particles stay within it. The lists are the same, so every bit of
    // the runs must be.
    let capillary_scene = scene_json(&scene_path("capillary"));
    let coarse = SceneOverrides {
        particle_radius: Some(0.06),
        ..Default::default()
    };
    let mut plate = plate_scene(true, true);
    plate["Configuration"]["cflFactor"] = 0.05.into();
    plate["Configuration"]["cflMaxTimeStepSize"] = 0.004.into();
    for (name, scene, overrides, until) in [
        ("capillary", &capillary_scene, coarse, 0.12),
        ("plate", &plate, SceneOverrides::default(), 0.3),
    ] {
        let run = |skin: f64| {
            let options = SimulationOptions {
                neighbor_skin: skin,
                ..Default::default()
            };
            let mut sim =
                simulation_from_json_with_options(name, scene, overrides.clone(), options);
            run_until(&mut sim, until);
            sim
        };
        let fresh = run(0.0);
        let [searches, skinned, calls] = fresh.neighbor_searches();
        assert_eq!((searches, skinned), (calls, 0), "{name}: no skin, no reuse");
        for skin in [0.125, 0.5] {
            let reused = run(skin);
            let [searches, skinned, calls] = reused.neighbor_searches();
            // The first search keeps candidates (no history) and the slow
            // start reuses them; later choices also depend on timing.
            assert!(
                skinned >= 1 && searches < calls,
                "{name}, skin {skin}: {searches} searches ({skinned} with skin) for {calls} lists"
            );
            assert!(
                state_bits(&fresh) == state_bits(&reused),
                "{name}, skin {skin}: state differs"
            );
            assert_eq!(fresh.stats.cg_iterations, reused.stats.cg_iterations);
        }
    }
}

#[test]
fn pressure_pairs_built_after_the_solve_change_no_bit() {
    // Capillary (fluid, a porous solid, a static boundary, viscosity):
    // pressure pairs from the density walk and held through the CG, or
    // built after it by a walk of their own, are the same numbers, so
    // every bit of the runs must be.
    let scene = scene_json(&scene_path("capillary"));
    let coarse = SceneOverrides {
        particle_radius: Some(0.06),
        ..Default::default()
    };
    let run = |held_bytes: usize| {
        let options = SimulationOptions {
            pressure_pairs_held_bytes: held_bytes,
            ..Default::default()
        };
        let mut sim =
            simulation_from_json_with_options("capillary", &scene, coarse.clone(), options);
        run_until(&mut sim, 0.08);
        sim
    };
    let held = run(usize::MAX);
    let after = run(0);
    assert!(held.stats.steps > 10 && held.stats.pressure_iterations > 0);
    assert!(state_bits(&held) == state_bits(&after), "state differs");
    assert_eq!(held.stats.cg_iterations, after.stats.cg_iterations);
    assert_eq!(
        held.stats.pressure_iterations,
        after.stats.pressure_iterations
    );
}
