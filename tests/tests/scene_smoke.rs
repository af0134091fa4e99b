//! Smoke run of every scene file in `scenes/` (each variant, the paper
//! files' layouts through their default files): a few steps at a coarse
//! radius, chosen per file so that it has about `SMOKE_PARTICLES` particles,
//! must stay finite, keep every particle in the domain and meet the pressure
//! tolerance unless the solve hit its cap, and eject no particle (faster
//! than a fall from the container's top). The full-resolution check is
//! `scripts/smoke.sh` (0.2 s of each default variant).

use sph_core::scene::{load_scene_file, SceneOverrides};
use sph_core::world::SolveMode;
use sph_solve::{Simulation, SimulationOptions};
use sph_tests::assert_density_within_tolerance;
use std::path::{Path, PathBuf};

/// Target number of dynamic particles per smoke run.
const SMOKE_PARTICLES: f64 = 1500.0;
const SMOKE_STEPS: usize = 5;

fn json_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("scenes directory") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            json_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "json")
            && path.file_stem().is_some_and(|s| s != "paper")
        {
            out.push(path);
        }
    }
}

/// The radius at which a scene has about `SMOKE_PARTICLES` dynamic particles
/// (never finer than its own).
fn smoke_radius(path: &Path) -> f64 {
    let loaded = load_scene_file(
        path,
        &SceneOverrides::default(),
        &sph_solve::terms::scene_keys(),
    )
    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let w = &loaded.world;
    let n = (w.fluid.len() + w.solid.len()) as f64;
    w.particle_radius * (n / SMOKE_PARTICLES).cbrt().max(1.0)
}

#[test]
fn every_scene_file_runs_a_few_steps_at_a_coarse_radius() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut files = Vec::new();
    json_files(&root, &mut files);
    files.sort();
    assert!(files.len() >= 25, "only {} scene files", files.len());
    for path in &files {
        let name = path.strip_prefix(&root).unwrap().display().to_string();
        let radius = smoke_radius(path);
        let overrides = SceneOverrides {
            particle_radius: Some(radius),
            ..Default::default()
        };
        let loaded = load_scene_file(path, &overrides, &sph_solve::terms::scene_keys())
            .unwrap_or_else(|e| panic!("{name} at r = {radius}: {e}"));
        let mut sim = Simulation::new(loaded.world, SimulationOptions::default());
        let n = sim.particles.n_dynamic();
        assert!(n > 0, "{name}: no particles at r = {radius}");
        for step in 0..SMOKE_STEPS {
            let report = sim
                .step()
                .unwrap_or_else(|e| panic!("{name} at r = {radius}: step {step} failed: {e}"))
                .clone();
            assert_density_within_tolerance(&name, &sim, &report);
        }
        assert!(sim.kinetic_energy().is_finite(), "{name}: not finite");
        assert_eq!(sim.particles_outside_domain(), 0, "{name}: particles lost");
        // Nothing faster than a fall from the container's top.
        assert_eq!(sim.ejected_particles(), 0, "{name}: ejected particles");
        assert_eq!(
            sim.particles.n_dynamic(),
            n,
            "{name}: particle count changed"
        );
        println!(
            "{name}: r = {radius:.4} m, {} fluid, {} solid, {} steps, max speed {:.3} m/s",
            sim.particles.n_fluid,
            sim.particles.n_solid(),
            sim.stats.steps,
            sim.max_speed()
        );
    }
}

/// Every scene file with a porous solid, in the ren2021 mode (the porous
/// model of Ren et al. 2021, docs/ren2021.md), at the smoke radius: a few
/// steps stay finite, keep the particles in the domain and every fluid
/// particle's free and absorbed fractions in [0, 1] with sum 1.
#[test]
fn every_scene_with_a_porous_solid_runs_in_the_ren2021_mode() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut files = Vec::new();
    json_files(&root, &mut files);
    files.sort();
    let mut porous = 0;
    for path in &files {
        let name = path.strip_prefix(&root).unwrap().display().to_string();
        let radius = smoke_radius(path);
        let overrides = SceneOverrides {
            particle_radius: Some(radius),
            mode: Some(SolveMode::Ren2021),
        };
        let loaded = load_scene_file(path, &overrides, &sph_solve::terms::scene_keys())
            .unwrap_or_else(|e| panic!("{name} at r = {radius}: {e}"));
        if loaded.world.solid.is_empty() {
            continue;
        }
        porous += 1;
        let mut sim = Simulation::new(loaded.world, SimulationOptions::default());
        for step in 0..SMOKE_STEPS {
            sim.step()
                .unwrap_or_else(|e| panic!("{name} (ren2021) at r = {radius}: step {step}: {e}"));
        }
        assert!(sim.kinetic_energy().is_finite(), "{name}: not finite");
        assert_eq!(sim.particles_outside_domain(), 0, "{name}: particles lost");
        let nf = sim.particles.n_fluid;
        let state = sim.ren2021.as_ref().expect("ren2021 state");
        for f in 0..nf {
            let (a, b) = (sim.particles.dynamic.free_fraction[f], state.absorbed[f]);
            assert!(
                (0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b) && (a + b - 1.0).abs() < 1e-14,
                "{name}: particle {f}: α = {a}, β = {b}"
            );
        }
        assert!(
            state.pore_pressure.iter().all(|p| p.is_finite()),
            "{name}: pore pressure"
        );
        println!(
            "{name} (ren2021): r = {radius:.4} m, {} fluid, {} solid, absorbed {:.4}",
            nf,
            sim.particles.n_solid(),
            state.absorbed.iter().sum::<f64>()
        );
    }
    assert!(porous >= 15, "only {porous} scenes with a porous solid");
}
