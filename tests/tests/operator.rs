//! The block operator against its assembled sparse matrix: product,
//! symmetry, positive definiteness, momentum conservation, and CG against a
//! direct solve (docs/model.md §3).

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use sph_core::block::{Block, MemBuffer, MemStack};
use sph_core::context::StepContext;
use sph_core::kernel::CubicKernel;
use sph_core::material::Materials;
use sph_core::neighborhoods::Neighborhoods;
use sph_core::neighbors::{BruteForce, NeighborSearch};
use sph_core::particles::{BoundarySet, ParticleSet, ParticleSystem};
use sph_core::world::Settings;
use sph_core::{Matrix3, Vector3};
use sph_fluid::{
    densities, viscosity_blocks, viscous_forces, DensityParams, FluidViscosity, Morris1997,
    ViscosityOperator, ViscousForm, Weiler2018,
};
use sph_solve::assemble::{assemble, asymmetry, direct_solve, multiply};
use sph_solve::cg::{norm, solve_change, solve_change_with, solve_scratch, CgEngine, CgSettings};
use sph_solve::precond::{ForceDiagonal, SymmetricBlock};
use sph_solve::{PreconditionerKind, SystemOperator};
use sph_tests::distance;

const R: f64 = 0.02;

const OPERATORS: [ViscosityOperator; 2] =
    [ViscosityOperator::Weiler2018, ViscosityOperator::Morris1997];

/// A jittered lattice of fluid with random velocities, plus a boundary floor.
fn blob(
    seed: u64,
    n: usize,
    boundary_viscosity: f64,
    operator: ViscosityOperator,
) -> (ParticleSystem, Materials) {
    let mut rng = StdRng::seed_from_u64(seed);
    let fluid_material = FluidViscosity {
        viscosity: 0.05,
        boundary_viscosity,
        operator,
    }
    .material("water", 1000.0);
    let materials = Materials::new(vec![fluid_material]);
    let mut fluid = ParticleSet::default();
    let mass = 1000.0 * (2.0 * R).powi(3);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let jitter = Vector3::new(
                    rng.gen_range(-0.3..0.3),
                    rng.gen_range(-0.3..0.3),
                    rng.gen_range(-0.3..0.3),
                );
                let p = (Vector3::new(i as f64, j as f64 + 1.0, k as f64) + jitter) * 2.0 * R;
                fluid.push(0, 0, p, mass);
                let v = fluid.velocity.len() - 1;
                fluid.velocity[v] = Vector3::new(
                    rng.gen_range(-1.0..1.0),
                    rng.gen_range(-1.0..1.0),
                    rng.gen_range(-1.0..1.0),
                );
            }
        }
    }
    let mut boundary = BoundarySet::default();
    for i in -1..=n as i32 {
        for k in -1..=n as i32 {
            boundary
                .position
                .push(Vector3::new(i as f64, 0.0, k as f64) * 2.0 * R);
            boundary.velocity.push(Vector3::new(0.3, 0.0, 0.0));
            boundary.volume.push((2.0 * R).powi(3));
            boundary.body.push(0);
        }
    }
    (
        ParticleSystem::new(fluid, ParticleSet::default(), boundary),
        materials,
    )
}

struct Fixture {
    particles: ParticleSystem,
    materials: Materials,
    neighborhoods: Neighborhoods,
    density_hat: Vec<f64>,
    kernel: CubicKernel,
    settings: Settings,
}

fn fixture(seed: u64, n: usize, boundary_viscosity: f64) -> Fixture {
    fixture_of(seed, n, boundary_viscosity, ViscosityOperator::Weiler2018)
}

fn fixture_of(
    seed: u64,
    n: usize,
    boundary_viscosity: f64,
    operator: ViscosityOperator,
) -> Fixture {
    let (particles, materials) = blob(seed, n, boundary_viscosity, operator);
    fixture_for(particles, materials)
}

/// The neighbourhoods and densities of `particles` (a boundary searched
/// where they have one).
fn fixture_for(particles: ParticleSystem, materials: Materials) -> Fixture {
    let kernel = CubicKernel::for_particle_radius(R);
    let mut search = BruteForce::default();
    let mut boundary_search = BruteForce::default();
    boundary_search.build(&particles.boundary.position, kernel.h());
    let neighborhoods =
        Neighborhoods::find(&particles, kernel.h(), &mut search, Some(&boundary_search));
    let density_hat = densities(
        &particles,
        &neighborhoods,
        &DensityParams::new(kernel, R, &materials),
    );
    Fixture {
        particles,
        materials,
        neighborhoods,
        density_hat,
        kernel,
        settings: Settings::default(),
    }
}

impl Fixture {
    fn context(&self) -> StepContext<'_> {
        StepContext {
            particles: &self.particles,
            neighborhoods: &self.neighborhoods,
            density_hat: &self.density_hat,
            kernel: self.kernel,
            volume0: (2.0 * R).powi(3),
            materials: &self.materials,
            settings: &self.settings,
            dt: 1e-3,
            porous: None,
        }
    }

    fn blocks(&self) -> Vec<Box<dyn Block>> {
        viscosity_blocks(&self.context())
    }
}

fn random_vectors(seed: u64, n: usize) -> Vec<Vector3<f64>> {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            Vector3::new(
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
            )
        })
        .collect()
}

#[test]
fn matrix_free_product_equals_assembled_matrix() {
    for operator in OPERATORS {
        let f = fixture_of(1, 5, 0.1, operator);
        let blocks = f.blocks();
        assert_eq!(blocks.len(), 2, "viscosity and boundary viscosity");
        let op = SystemOperator::new(&blocks, &f.particles.dynamic.mass, 1e-3, None);
        let matrix = assemble(&op);
        let x = random_vectors(2, f.particles.n_dynamic());
        let mut free = vec![Vector3::zeros(); x.len()];
        op.apply_slots(&x, &mut free);
        let assembled = multiply(&matrix, &x);
        let scale = norm(&free);
        for (a, b) in free.iter().zip(&assembled) {
            assert!((a - b).norm() <= 1e-12 * scale, "{operator:?}: {a} vs {b}");
        }
    }
}

/// The streamed viscous force (how the explicit solid viscosity is
/// applied) is the stored blocks' `A v + b`: the pair part bit for bit (the
/// same coefficients summed in the same order), the boundary part, summed
/// per pair instead of as `-D_i v_i + Σ_b K_ib v_b`, to rounding.
#[test]
fn streamed_viscous_forces_equal_the_stored_blocks() {
    streamed_forces_equal_stored::<Weiler2018>(ViscosityOperator::Weiler2018);
    streamed_forces_equal_stored::<Morris1997>(ViscosityOperator::Morris1997);
}

fn streamed_forces_equal_stored<F: ViscousForm>(operator: ViscosityOperator) {
    for boundary_viscosity in [0.0, 0.1] {
        let f = fixture_of(5, 5, boundary_viscosity, operator);
        let blocks = f.blocks();
        let v = &f.particles.dynamic.velocity;
        let mut stored = vec![Vector3::zeros(); v.len()];
        for block in &blocks {
            block.add_product(v, &mut stored);
            block.add_rhs(&mut stored);
        }
        let ctx = f.context();
        let rows = f.particles.fluid_range();
        let nu: Vec<f64> = f
            .materials
            .iter()
            .map(|m| FluidViscosity::of(m).map_or(0.0, |p| p.viscosity))
            .collect();
        let nu_b = vec![boundary_viscosity; nu.len()];
        let streamed = viscous_forces::<F>(&ctx, rows.clone(), &nu, &nu_b, v);
        assert_eq!(streamed.len(), rows.len());
        let scale = norm(&stored);
        assert!(scale > 0.0);
        for (a, b) in streamed.iter().zip(&stored[rows]) {
            if boundary_viscosity == 0.0 {
                assert_eq!(a, b);
            } else {
                assert!((a - b).norm() <= 1e-13 * scale, "{a} vs {b}");
            }
        }
    }
}

#[test]
fn operator_is_symmetric_positive_definite() {
    for operator in OPERATORS {
        operator_of_is_symmetric_positive_definite(operator);
    }
}

fn operator_of_is_symmetric_positive_definite(operator: ViscosityOperator) {
    let f = fixture_of(3, 4, 0.1, operator);
    let blocks = f.blocks();
    // A large Δt makes the force part dominate the mass part.
    let op = SystemOperator::new(&blocks, &f.particles.dynamic.mass, 1.0, None);
    let matrix = assemble(&op);
    assert!(
        asymmetry(&matrix) < 1e-14,
        "asymmetry {}",
        asymmetry(&matrix)
    );
    for seed in 0..20 {
        let x = random_vectors(seed, f.particles.n_dynamic());
        let mut y = vec![Vector3::zeros(); x.len()];
        op.apply_slots(&x, &mut y);
        let quad: f64 = x.iter().zip(&y).map(|(a, b)| a.dot(b)).sum();
        assert!(quad > 0.0, "xᵀ(M - ΔtA)x = {quad}");
    }
}

#[test]
fn viscosity_conserves_momentum_and_damps() {
    for operator in OPERATORS {
        viscosity_of_conserves_momentum_and_damps(operator);
    }
}

fn viscosity_of_conserves_momentum_and_damps(operator: ViscosityOperator) {
    let f = fixture_of(4, 5, 0.0, operator);
    let blocks = f.blocks();
    assert_eq!(blocks.len(), 1);
    let v = &f.particles.dynamic.velocity;
    let mut force = vec![Vector3::zeros(); v.len()];
    blocks[0].add_product(v, &mut force);
    let total: Vector3<f64> = force.iter().sum();
    let magnitude: f64 = force.iter().map(|x| x.norm()).sum();
    assert!(magnitude > 0.0);
    assert!(total.norm() <= 1e-12 * magnitude, "Σ f = {total}");
    // Angular momentum too where the pair force is along x_ij (Weiler
    // 2018); Morris 1997's lies along v_ij and does not conserve it.
    let torque: Vector3<f64> = f
        .particles
        .dynamic
        .position
        .iter()
        .zip(&force)
        .map(|(x, f)| x.cross(f))
        .sum();
    match operator {
        ViscosityOperator::Weiler2018 => {
            assert!(torque.norm() <= 1e-10 * magnitude, "Σ x × f = {torque}")
        }
        ViscosityOperator::Morris1997 => assert!(torque.norm() > 1e-6 * magnitude),
    }
    // Viscosity dissipates: vᵀ A v ≤ 0.
    let power: f64 = v.iter().zip(&force).map(|(a, b)| a.dot(b)).sum();
    assert!(power < 0.0);
    // A rigid translation feels no viscous force.
    let uniform = vec![Vector3::new(1.0, -2.0, 0.5); v.len()];
    let mut none = vec![Vector3::zeros(); v.len()];
    blocks[0].add_product(&uniform, &mut none);
    assert!(norm(&none) <= 1e-12 * magnitude);
}

#[test]
fn conjugate_gradient_reaches_the_direct_solution() {
    let f = fixture(5, 5, 0.1);
    let blocks = f.blocks();
    let dt = 5e-3;
    let op = SystemOperator::new(&blocks, &f.particles.dynamic.mass, dt, None);
    let matrix = assemble(&op);
    let rhs = random_vectors(6, f.particles.n_dynamic());
    let exact = direct_solve(&matrix, &rhs);
    let mut iterations = Vec::new();
    for (kind, engine) in [
        (PreconditionerKind::Jacobi, CgEngine::Fused),
        (PreconditionerKind::BlockJacobi, CgEngine::Fused),
        (PreconditionerKind::Jacobi, CgEngine::Faer),
        (PreconditionerKind::BlockJacobi, CgEngine::Faer),
    ] {
        let mut x = vec![Vector3::zeros(); rhs.len()];
        let settings = CgSettings {
            tolerance: 1e-10,
            max_iterations: 500,
            preconditioner: kind,
            engine,
            ..Default::default()
        };
        let report = solve_change(&op, &rhs, &mut x, 1.0, &settings).expect("SPD");
        // The reported residual is the true one.
        let mut ax = vec![Vector3::zeros(); x.len()];
        op.apply_slots(&x, &mut ax);
        let true_residual = distance(&ax, &rhs);
        assert!(
            true_residual <= 2e-10 * norm(&rhs),
            "{kind:?}: true residual {true_residual}"
        );
        assert!(!report.hit_limit && report.iterations > 0);
        assert!(report.force_residual <= 1e-10);
        let err: f64 = distance(&x, &exact);
        assert!(err <= 1e-8 * norm(&exact), "{kind:?}: |x - x*| = {err}");
        iterations.push(report.iterations);
    }
    // The same algorithm in exact arithmetic: the two engines need the same
    // number of iterations (to within rounding near the tolerance).
    for (ours, faer) in iterations[..2].iter().zip(&iterations[2..]) {
        assert!(ours.abs_diff(*faer) <= 1, "iterations {iterations:?}");
    }
}

#[test]
fn fixed_slots_leave_the_system_and_keep_it_symmetric() {
    let f = fixture(7, 4, 0.0);
    let blocks = f.blocks();
    let mut fixed = vec![false; f.particles.n_dynamic()];
    for k in (0..fixed.len()).step_by(3) {
        fixed[k] = true;
    }
    let op = SystemOperator::new(&blocks, &f.particles.dynamic.mass, 1e-2, Some(&fixed));
    let matrix = assemble(&op);
    assert!(asymmetry(&matrix) < 1e-14);
    let mut rhs = random_vectors(8, fixed.len());
    for (k, r) in rhs.iter_mut().enumerate() {
        if fixed[k] {
            *r = Vector3::zeros();
        }
    }
    let mut x = vec![Vector3::zeros(); rhs.len()];
    solve_change(
        &op,
        &rhs,
        &mut x,
        1.0,
        &CgSettings {
            tolerance: 1e-10,
            max_iterations: 500,
            ..Default::default()
        },
    )
    .expect("SPD");
    for k in 0..fixed.len() {
        if fixed[k] {
            assert!(x[k].norm() < 1e-12, "fixed slot {k} moved");
        }
    }
    let exact = direct_solve(&matrix, &rhs);
    let err: f64 = distance(&x, &exact);
    assert!(err <= 1e-8 * norm(&exact));
}

#[test]
fn preconditioner_blocks_from_another_operator_still_reach_the_direct_solution() {
    let dt = 5e-3;
    let (old, new) = (fixture(5, 5, 0.1), fixture(9, 5, 0.1));
    let (old_blocks, new_blocks) = (old.blocks(), new.blocks());
    let old_op = SystemOperator::new(&old_blocks, &old.particles.dynamic.mass, dt, None);
    let op = SystemOperator::new(&new_blocks, &new.particles.dynamic.mass, dt, None);
    assert_eq!(old_op.slots(), op.slots());
    let (stale, fresh) = (old_op.force_diagonal(), op.force_diagonal());
    assert_ne!(
        stale, fresh,
        "the two jittered blobs have different diagonals"
    );
    let rhs = random_vectors(6, op.slots());
    let exact = direct_solve(&assemble(&op), &rhs);
    let settings = CgSettings {
        tolerance: 1e-10,
        max_iterations: 500,
        ..Default::default()
    };
    // As stored: the symmetric single-precision blocks.
    let stored = |blocks: &[Matrix3<f64>]| -> Vec<SymmetricBlock> {
        blocks.iter().map(SymmetricBlock::from_matrix).collect()
    };
    let (stale, fresh) = (stored(&stale), stored(&fresh));
    assert!(stale
        .iter()
        .zip(&old_op.force_diagonal())
        .all(|(s, a)| (s.to_matrix() - a).norm() <= 1e-6 * a.norm()));
    // Blocks of the old operator, used once so far, refreshed after 3 uses.
    let mut diagonal = ForceDiagonal::from_blocks(stale.clone(), 1);
    for solve in 2..=4 {
        let mut x = vec![Vector3::zeros(); rhs.len()];
        let mut buffer = MemBuffer::new(solve_scratch(&op));
        let report = solve_change_with(
            &op,
            &mut rhs.clone(),
            &mut x,
            1.0,
            &settings,
            &mut diagonal,
            3,
            None,
            MemStack::new(&mut buffer),
        )
        .expect("SPD");
        assert!(!report.hit_limit && report.force_residual <= 1e-10);
        let err: f64 = distance(&x, &exact);
        assert!(
            err <= 1e-8 * norm(&exact),
            "solve {solve}: |x - x*| = {err}"
        );
        // Solves 2 and 3 use the old blocks, the 4th recomputes them.
        let expected = if solve <= 3 { &stale } else { &fresh };
        assert_eq!(diagonal.blocks(), &expected[..], "solve {solve}");
        assert_eq!(diagonal.uses(), if solve <= 3 { solve } else { 1 });
    }
    // Blocks for another slot count are never used.
    let small = fixture(5, 4, 0.1);
    let mut diagonal = ForceDiagonal::from_blocks(fresh.clone(), 1);
    let small_blocks = small.blocks();
    let small_op = SystemOperator::new(&small_blocks, &small.particles.dynamic.mass, dt, None);
    let mut x = vec![Vector3::zeros(); small_op.slots()];
    let mut rhs = random_vectors(7, small_op.slots());
    let mut buffer = MemBuffer::new(solve_scratch(&small_op));
    solve_change_with(
        &small_op,
        &mut rhs,
        &mut x,
        1.0,
        &settings,
        &mut diagonal,
        8,
        None,
        MemStack::new(&mut buffer),
    )
    .expect("SPD");
    assert_eq!(diagonal.blocks(), &stored(&small_op.force_diagonal())[..]);
}

/// On the sampling lattice the two operators see a shear between lattice
/// planes differently (docs/model.md §3): for `v = (0, x²/2, 0)`, whose
/// Laplacian is `(0, 1, 0)`, Morris 1997 weighs pairs by the neighbour
/// set's second moment and returns 0.98 of it (the `0.01 h²` regulariser's
/// share is the rest), Weiler 2018 by the fourth moment, which the lattice
/// holds unevenly, and returns 0.69 of it.
#[test]
fn lattice_shear_is_seen_fully_by_morris_and_at_0_69_by_weiler() {
    let n = 7;
    let centre = (n / 2) as f64 * 2.0 * R;
    for (operator, low, high) in [
        (ViscosityOperator::Weiler2018, 0.67, 0.71),
        (ViscosityOperator::Morris1997, 0.97, 1.0),
    ] {
        let (_, materials) = blob(0, 1, 0.0, operator);
        let mut fluid = ParticleSet::default();
        let mass = 1000.0 * (2.0 * R).powi(3);
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let p = Vector3::new(i as f64, j as f64, k as f64) * 2.0 * R;
                    fluid.push(0, 0, p, mass);
                    let last = fluid.velocity.len() - 1;
                    fluid.velocity[last] = Vector3::new(0.0, 0.5 * (p.x - centre).powi(2), 0.0);
                }
            }
        }
        let particles = ParticleSystem::new(fluid, ParticleSet::default(), BoundarySet::default());
        let f = fixture_for(particles, materials);
        let blocks = f.blocks();
        let v = &f.particles.dynamic.velocity;
        let mut force = vec![Vector3::zeros(); v.len()];
        blocks[0].add_product(v, &mut force);
        let middle = (n / 2) * n * n + (n / 2) * n + n / 2;
        let nu = FluidViscosity::of(f.materials.get(0)).unwrap().viscosity;
        // f_i = m_i ν ∇²v_i.
        let seen = force[middle] / (mass * nu);
        assert!(
            (low..high).contains(&seen.y),
            "{operator:?}: ∇²v_y seen as {}",
            seen.y
        );
        assert!(seen.x.abs() < 1e-9 && seen.z.abs() < 1e-9, "{seen}");
    }
}

/// Morris 1997's no-slip wall (docs/model.md §3): next to a flat wall of
/// one particle layer, a shear `u_x = y` that vanishes on the wall feels
/// no viscous force, however far the fluid rests from the wall; with the
/// wall particles' own velocity (Weiler 2018's wall term) it feels the
/// friction of a wall at another place.
#[test]
fn morris_wall_holds_a_shear_that_vanishes_on_the_wall() {
    let spacing = 2.0 * R;
    let mut weiler = Vec::new();
    for gap in [2.0 * R, 2.5 * R] {
        let mut seen = Vec::new();
        for operator in OPERATORS {
            let (_, materials) = blob(0, 1, 0.05, operator);
            let mut fluid = ParticleSet::default();
            let mass = 1000.0 * spacing.powi(3);
            for i in 0..7 {
                for j in 0..4 {
                    for k in 0..7 {
                        let p = Vector3::new(
                            i as f64 * spacing,
                            gap + j as f64 * spacing,
                            k as f64 * spacing,
                        );
                        fluid.push(0, 0, p, mass);
                        let last = fluid.velocity.len() - 1;
                        fluid.velocity[last] = Vector3::new(p.y, 0.0, 0.0);
                    }
                }
            }
            let mut boundary = BoundarySet::default();
            for i in -3..10 {
                for k in -3..10 {
                    boundary.position.push(Vector3::new(
                        i as f64 * spacing,
                        0.0,
                        k as f64 * spacing,
                    ));
                    boundary.velocity.push(Vector3::zeros());
                    boundary.body.push(0);
                }
            }
            let kernel = CubicKernel::for_particle_radius(R);
            boundary.volume = sph_core::boundary::boundary_volumes(
                &boundary.position,
                &kernel,
                &mut BruteForce::default(),
            );
            let particles = ParticleSystem::new(fluid, ParticleSet::default(), boundary);
            let f = fixture_for(particles, materials);
            let blocks = f.blocks();
            assert_eq!(blocks.len(), 2);
            let v = &f.particles.dynamic.velocity;
            let (mut pairs, mut wall) = (
                vec![Vector3::zeros(); v.len()],
                vec![Vector3::zeros(); v.len()],
            );
            blocks[0].add_product(v, &mut pairs);
            blocks[1].add_product(v, &mut wall);
            blocks[1].add_rhs(&mut wall);
            // The middle particle of the layer next to the wall.
            let middle = 3 * 28 + 3;
            assert!(pairs[middle].x > 0.0, "the shear drags the layer along");
            seen.push((pairs[middle].x + wall[middle].x) / pairs[middle].x);
        }
        // Morris: the wall balances the fluid's drag at every gap.
        assert!(seen[1].abs() < 1e-6, "gap {gap}: Morris leaves {seen:?}");
        weiler.push(seen[0]);
    }
    // Weiler's wall term, with the wall particles' own velocity, balances
    // it at one gap only: its no-slip plane moves with the fluid's rest
    // distance from the wall.
    assert!((weiler[0] - weiler[1]).abs() > 0.05, "{weiler:?}");
}
