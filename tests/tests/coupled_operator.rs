//! The coupled operator `M - Δt A` of Eq. 5 with every block of a porous
//! scene (viscosity, elasticity, drag, capillary, buoyancy) on real states:
//! matrix-free product equals the assembled matrix, symmetric positive
//! definite, momentum-conserving, and CG reaches the direct solution.

use serde_json::json;
use sph_core::scene::SceneOverrides;
use sph_core::Vector3;
use sph_solve::assemble::{assemble, asymmetry, direct_solve, multiply};
use sph_solve::cg::{norm, solve_change, solve_change_with, solve_scratch, CgSettings};
use sph_solve::precond::ForceDiagonal;
use sph_solve::rigid_bodies::RigidBodies;
use sph_solve::{PreconditionerKind, Simulation, SystemOperator};
use sph_tests::{distance, run_until, scene_json, scene_path, simulation_from_json};

/// The capillary scene at 8 cm (a few hundred particles) with strong drag
/// and adhesion, advanced until fluid and solid overlap.
fn porous_state() -> Simulation {
    porous_state_with(1.0)
}

/// [`porous_state`] with the solid's Young's modulus scaled by `stiffer`.
fn porous_state_with(stiffer: f64) -> Simulation {
    porous_state_of(stiffer, "block-jacobi")
}

/// [`porous_state_with`] solved with the scene's `preconditioner`.
fn porous_state_of(stiffer: f64, preconditioner: &str) -> Simulation {
    porous_state_at(stiffer, preconditioner, 1e-4, 0.0)
}

/// [`porous_state_of`] with the CG's tolerance `tolerance` and the solid's
/// zero-energy-mode control `hourglass` (0: none).
fn porous_state_at(
    stiffer: f64,
    preconditioner: &str,
    tolerance: f64,
    hourglass: f64,
) -> Simulation {
    let mut scene = scene_json(&scene_path("capillary"));
    scene["Materials"][1]["PIISPH"]["hourglassStiffness"] = json!(hourglass);
    scene["Configuration"]["PIISPH"]["preconditioner"] = json!(preconditioner);
    scene["Configuration"]["PIISPH"]["cgTolerance"] = json!(tolerance);
    let modulus = &mut scene["Materials"][1]["PIISPH"]["youngsModulus"];
    *modulus = json!(modulus.as_f64().expect("a solid's modulus") * stiffer);
    scene["Configuration"]["PIISPH"]["drag"] = json!(5.0);
    scene["Configuration"]["PIISPH"]["adhesion"] = json!(2500.0);
    let mut sim = simulation_from_json(
        "capillary",
        &scene,
        SceneOverrides {
            particle_radius: Some(0.08),
            ..Default::default()
        },
    );
    run_until(&mut sim, 0.05);
    sim
}

fn random_vectors(seed: u64, n: usize) -> Vec<Vector3<f64>> {
    // A small deterministic generator: no dependency needed.
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    (0..n)
        .map(|_| Vector3::new(next(), next(), next()))
        .collect()
}

#[test]
fn coupled_operator_is_symmetric_positive_definite_and_matches_its_matrix() {
    let mut sim = porous_state();
    let dt = 1e-3;
    let terms = sim.coupled_terms(dt);
    let blocks = terms.blocks();
    let names: Vec<&str> = blocks.iter().map(|b| b.name()).collect();
    assert!(
        names.contains(&"viscosity") && names.contains(&"elasticity"),
        "{names:?}"
    );
    assert!(
        names.iter().any(|n| n.contains("drag")) && names.iter().any(|n| n.contains("capillary")),
        "{names:?}"
    );
    let mass = sim.particles.dynamic.mass.clone();
    let n = mass.len();
    for step_size in [dt, 0.05] {
        let op = SystemOperator::new(blocks, &mass, step_size, None);
        let matrix = assemble(&op);
        assert!(
            asymmetry(&matrix) < 1e-12,
            "asymmetry {}",
            asymmetry(&matrix)
        );
        for seed in 0..10 {
            let x = random_vectors(seed, n);
            let mut free = vec![Vector3::zeros(); n];
            op.apply_slots(&x, &mut free);
            let assembled = multiply(&matrix, &x);
            let diff = distance(&free, &assembled);
            assert!(diff <= 1e-10 * norm(&free), "product differs by {diff}");
            let quad: f64 = x.iter().zip(&free).map(|(a, b)| a.dot(b)).sum();
            assert!(quad > 0.0, "xᵀ(M - ΔtA)x = {quad} at Δt = {step_size}");
        }
        let rhs = random_vectors(99, n);
        let exact = direct_solve(&matrix, &rhs);
        let mut x = vec![Vector3::zeros(); n];
        let settings = CgSettings {
            tolerance: 1e-10,
            max_iterations: 2000,
            ..Default::default()
        };
        let report = solve_change(&op, &rhs, &mut x, 1.0, &settings).expect("SPD");
        assert!(!report.hit_limit);
        let err = distance(&x, &exact);
        assert!(err <= 1e-7 * norm(&exact), "CG vs direct: {err}");
    }
}

#[test]
fn coupled_forces_conserve_momentum() {
    let mut sim = porous_state();
    let terms = sim.coupled_terms(1e-3);
    // Buoyancy, the one known force, is the one-step-late reaction of the
    // fluid pressure: its partner is the pressure solve, so it alone does
    // not sum to zero.
    let forces: Vec<&str> = terms.forces().iter().map(|f| f.name()).collect();
    assert_eq!(forces, ["buoyancy"]);
    let v = sim.particles.dynamic.velocity.clone();
    let mut scale = 0.0;
    for block in terms.blocks() {
        let mut f = vec![Vector3::zeros(); v.len()];
        block.add_product(&v, &mut f);
        block.add_rhs(&mut f);
        let total: Vector3<f64> = f.iter().sum();
        let magnitude: f64 = f.iter().map(|x| x.norm()).sum();
        scale += magnitude;
        assert!(
            total.norm() <= 1e-10 * magnitude.max(1e-30),
            "{}: Σ f = {total} of {magnitude}",
            block.name()
        );
    }
    assert!(scale > 0.0);
}

#[test]
fn the_term_list_builds_what_each_scene_needs_in_its_order() {
    use sph_solve::terms::{System, TERM_BUILDERS};
    // Every system's terms, in the list's order: the fluid's, the solids',
    // then the coupling's.
    let systems: Vec<System> = TERM_BUILDERS.iter().map(|b| b.system).collect();
    let mut sorted = systems.clone();
    sorted.sort_by_key(|s| match s {
        System::Fluid => 0,
        System::Solid => 1,
        System::Coupling => 2,
    });
    assert_eq!(systems, sorted);

    let mut porous = porous_state();
    let terms = porous.coupled_terms(1e-3);
    assert_eq!(
        terms.names(),
        ["viscosity", "elasticity", "buoyancy", "drag+capillary"]
    );
    assert_eq!(terms.blocks().len(), 3);

    // Without adhesion the coupling is drag alone; without fluid, the
    // solids' elasticity alone.
    let mut scene = scene_json(&scene_path("capillary"));
    scene["Configuration"]["PIISPH"]["adhesion"] = json!(0.0);
    let coarse = SceneOverrides {
        particle_radius: Some(0.08),
        ..Default::default()
    };
    let mut no_adhesion = simulation_from_json("capillary", &scene, coarse.clone());
    assert_eq!(
        no_adhesion.coupled_terms(1e-3).names(),
        ["viscosity", "elasticity", "buoyancy", "drag"]
    );
    scene["FluidBlocks"]
        .as_array_mut()
        .expect("blocks")
        .retain(|b| b["id"] != "fluid");
    let mut dry = simulation_from_json("capillary", &scene, coarse);
    assert_eq!(dry.particles.n_fluid, 0);
    assert!(dry.particles.n_solid() > 0);
    assert_eq!(dry.coupled_terms(1e-3).names(), ["elasticity"]);
}

/// A step sizes its blocks' arena by the terms' bounds before it builds
/// them (`TermBuilder::arena_bound`): what the blocks take must fit, with
/// either viscosity operator, with and without fluid.
#[test]
fn the_arena_bound_holds_what_the_blocks_take() {
    let coarse = SceneOverrides {
        particle_radius: Some(0.08),
        ..Default::default()
    };
    let mut scene = scene_json(&scene_path("capillary"));
    let mut scenes = vec![scene.clone()];
    scene["Materials"][0]["PIISPH"]["viscosityOperator"] = json!("morris1997");
    scenes.push(scene.clone());
    scene["FluidBlocks"]
        .as_array_mut()
        .expect("blocks")
        .retain(|b| b["id"] != "fluid");
    scenes.push(scene);
    for scene in &scenes {
        let mut sim = simulation_from_json("capillary", scene, coarse.clone());
        run_until(&mut sim, 0.02);
        let (terms, took, bound) = sim.coupled_terms_in_arena(1e-3);
        assert!(!terms.blocks().is_empty());
        assert!(
            took.size_bytes() > 0,
            "the blocks took nothing from the arena"
        );
        assert!(
            took.size_bytes() <= bound.size_bytes(),
            "took {} bytes, bound {}",
            took.size_bytes(),
            bound.size_bytes()
        );
    }
}

/// The rigid motions of a stiff free body, which block-Jacobi cannot see,
/// solved exactly besides it (`rigid_bodies.rs`): the CG reaches the same
/// direct solution in fewer iterations.
#[test]
fn rigid_body_coarse_correction_reaches_the_direct_solution_in_fewer_iterations() {
    let mut sim = porous_state_with(1e4);
    let dt = 1e-3;
    let terms = sim.coupled_terms(dt);
    let set = &sim.particles.dynamic;
    let op = SystemOperator::new(terms.blocks(), &set.mass, dt, Some(&set.fixed));
    let bodies = RigidBodies::new(
        &set.position,
        &set.object,
        sim.particles.n_fluid,
        &set.fixed,
    );
    assert_eq!(bodies.len(), 1, "the capillary scene's one free block");
    let exact = direct_solve(&assemble(&op), &random_vectors(5, op.slots()));
    let mut iterations = Vec::new();
    for kind in [
        PreconditionerKind::BlockJacobi,
        PreconditionerKind::RigidBodies,
    ] {
        let settings = CgSettings {
            tolerance: 1e-10,
            max_iterations: 5000,
            preconditioner: kind,
            ..Default::default()
        };
        let mut x = vec![Vector3::zeros(); op.slots()];
        let mut buffer = sph_core::block::MemBuffer::new(solve_scratch(&op));
        let report = solve_change_with(
            &op,
            &mut random_vectors(5, op.slots()),
            &mut x,
            1.0,
            &settings,
            &mut ForceDiagonal::default(),
            1,
            Some(&bodies),
            sph_core::block::MemStack::new(&mut buffer),
        )
        .expect("SPD");
        assert!(!report.hit_limit, "{kind:?}");
        let err = distance(&x, &exact);
        assert!(err <= 1e-6 * norm(&exact), "{kind:?}: CG vs direct {err}");
        iterations.push(report.iterations);
    }
    assert!(iterations[1] < iterations[0], "{iterations:?}");
}

/// A stiff free block's rigid motion has the system's smallest eigenvalues,
/// so a residual test stops block-Jacobi's CG long before that motion is
/// solved; `preconditioner: "rigid-bodies"` (the scene key, read by the
/// solver) solves it exactly. Measured over five steps of a stiff block
/// (E 10⁴ times the scene's): at the tolerance 1e-4 the block-Jacobi
/// velocities were 2.4 m/s (27 %) from the converged ones, the
/// rigid-bodies velocities 0.12 m/s; converged (1e-9), both agree and
/// rigid-bodies took 200 iterations to block-Jacobi's 260.
#[test]
fn rigid_bodies_key_solves_a_stiff_blocks_motion_that_block_jacobi_leaves() {
    let run = |preconditioner: &str, tolerance: f64| {
        let mut sim = porous_state_at(1e4, preconditioner, tolerance, 0.0);
        let mut iterations = 0;
        for _ in 0..5 {
            let report = sim.step().expect("step");
            iterations += report.cg.iter().map(|(_, r)| r.iterations).sum::<usize>();
        }
        (iterations, sim.particles.dynamic.velocity.clone())
    };
    let (block_jacobi, rigid) = (run("block-jacobi", 1e-4), run("rigid-bodies", 1e-4));
    let (converged, rigid_converged) = (run("block-jacobi", 1e-9), run("rigid-bodies", 1e-9));
    let scale = norm(&converged.1);
    assert!(
        distance(&rigid_converged.1, &converged.1) <= 1e-5 * scale,
        "converged solutions differ"
    );
    assert!(
        rigid_converged.0 < converged.0,
        "{} vs {}",
        rigid_converged.0,
        converged.0
    );
    let (off_block_jacobi, off_rigid) = (
        distance(&block_jacobi.1, &converged.1),
        distance(&rigid.1, &converged.1),
    );
    assert!(
        off_rigid < 0.2 * off_block_jacobi,
        "at 1e-4: rigid-bodies {off_rigid}, block-Jacobi {off_block_jacobi} m/s off"
    );
}

/// The slowest motions of a stiff free block besides its rigid ones are
/// the zero-energy modes of the first-order elasticity (particle-scale
/// patterns that only the mass holds), so the control that stiffens them
/// (`hourglassStiffness`) cuts the CG's iterations; measured here over five
/// steps of the capillary block at 8 cm with E 10⁴ times the scene's, 55
/// iterations without the control and 32 with α = 1 under rigid-bodies, 42
/// and 37 under block-Jacobi.
#[test]
fn zero_energy_mode_control_cuts_a_stiff_blocks_cg_iterations() {
    let iterations = |preconditioner: &str, hourglass: f64| {
        let mut sim = porous_state_at(1e4, preconditioner, 1e-4, hourglass);
        (0..5)
            .map(|_| {
                let report = sim.step().expect("step");
                report.cg.iter().map(|(_, r)| r.iterations).sum::<usize>()
            })
            .sum::<usize>()
    };
    for (preconditioner, at_most) in [("block-jacobi", 0.95), ("rigid-bodies", 0.75)] {
        let (free, controlled) = (
            iterations(preconditioner, 0.0),
            iterations(preconditioner, 1.0),
        );
        assert!(
            controlled as f64 <= at_most * free as f64,
            "{preconditioner}: {controlled} iterations with the control, {free} without"
        );
    }
}
