//! Long runs: a run resumed from a checkpoint continues bit for bit like an
//! uninterrupted one, and two runs of a scene agree bit for bit.

use sph_core::scene::SceneOverrides;
use sph_solve::Simulation;
use sph_tests::{run_until, scene_json, scene_path, simulation_from_json};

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
