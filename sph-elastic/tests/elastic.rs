//! The elasticity block (docs/model.md §3, Peer et al. 2018) on small jittered
//! solid blocks: rest state and affine reconstruction, the matrix-free
//! product against the entries assembled through the energy form, symmetry
//! and definiteness, rigid-motion invariance and momentum, corotation, and
//! the material law (ν, softening, bloating).

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use sph_core::block::{Block, BlockEntry};
use sph_core::context::{PorousFields, StepContext};
use sph_core::kernel::CubicKernel;
use sph_core::material::{Material, MaterialKind, Materials, SolidParams};
use sph_core::neighborhoods::Neighborhoods;
use sph_core::particles::{BoundarySet, ParticleSet, ParticleSystem};
use sph_core::world::Settings;
use sph_elastic::params::HOURGLASS_STIFFNESS;
use sph_elastic::{lame, ElasticParams, ElasticSolids, ElasticityBlock, HourglassBlock};

const R: f64 = 0.02;
const SPACING: f64 = 2.0 * R;
const DT: f64 = 1e-3;
const N_FLUID: usize = 3;

struct Scene {
    particles: ParticleSystem,
    materials: Materials,
    kernel: CubicKernel,
    neighborhoods: Neighborhoods,
    density_hat: Vec<f64>,
    settings: Settings,
    /// Lattice index of each solid (for surface tests).
    lattice: Vec<[usize; 3]>,
    n: usize,
}

/// A solid material of the elastic law `e` (no porosity, no fixed boxes).
fn elastic(e: ElasticParams) -> SolidParams {
    SolidParams {
        params: e.params(),
        ..Default::default()
    }
}

/// `objects` cubes of `n³` solid particles side by side along x (gap of 1.5
/// spacings, closer than `h`), jittered by `jitter` spacings, after a few
/// fluid particles far away (so that solid slots start at `N_FLUID`).
fn scene(seed: u64, n: usize, objects: usize, jitter: f64, params: SolidParams) -> Scene {
    let mut rng = StdRng::seed_from_u64(seed);
    let materials = Materials::new(vec![
        Material::fluid("water", 1000.0, sph_core::params::TermParams::default()),
        Material {
            name: "sponge".into(),
            density0: 600.0,
            kind: MaterialKind::PorousSolid(params),
        },
    ]);
    let v0 = SPACING.powi(3);
    let mut fluid = ParticleSet::default();
    for i in 0..N_FLUID {
        fluid.push(0, 0, Vector3::new(10.0 + i as f64, 10.0, 10.0), 1000.0 * v0);
    }
    let mut solid = ParticleSet::default();
    let mut lattice = Vec::new();
    for o in 0..objects {
        let origin = Vector3::new(o as f64 * (n as f64 + 0.5) * SPACING, 0.0, 0.0);
        for a in 0..n {
            for b in 0..n {
                for c in 0..n {
                    let jit = Vector3::new(
                        rng.gen_range(-jitter..=jitter),
                        rng.gen_range(-jitter..=jitter),
                        rng.gen_range(-jitter..=jitter),
                    );
                    let p = origin + (Vector3::new(a as f64, b as f64, c as f64) + jit) * SPACING;
                    solid.push(1, o as u32, p, 600.0 * v0);
                    lattice.push([a, b, c]);
                }
            }
        }
    }
    let particles = ParticleSystem::new(fluid, solid, BoundarySet::default());
    let density_hat = vec![1.0; particles.n_dynamic()];
    Scene {
        particles,
        materials,
        kernel: CubicKernel::for_particle_radius(R),
        neighborhoods: Neighborhoods::default(),
        density_hat,
        settings: Settings::default(),
        lattice,
        n,
    }
}

fn default_scene(seed: u64) -> Scene {
    scene(seed, 5, 2, 0.2, SolidParams::default())
}

impl Scene {
    fn ctx<'a>(&'a self, porous: Option<&'a PorousFields>) -> StepContext<'a> {
        StepContext {
            particles: &self.particles,
            neighborhoods: &self.neighborhoods,
            density_hat: &self.density_hat,
            kernel: self.kernel,
            volume0: SPACING.powi(3),
            materials: &self.materials,
            settings: &self.settings,
            dt: DT,
            porous,
        }
    }

    fn solids(&self) -> ElasticSolids {
        ElasticSolids::new(&self.particles, self.kernel)
    }

    fn block(
        &self,
        solids: &ElasticSolids,
        porous: Option<&PorousFields>,
    ) -> ElasticityBlock<'static> {
        solids
            .block(
                &self.ctx(porous),
                &solids.deformation_gradients(&self.particles),
            )
            .expect("the scene has solids")
    }

    fn slots(&self) -> usize {
        self.particles.n_dynamic()
    }

    /// Map every solid's rest position through `map` (fluid untouched).
    fn deform(&mut self, solids: &ElasticSolids, map: impl Fn(&Vector3<f64>) -> Vector3<f64>) {
        let offset = self.particles.n_fluid;
        for (s, x0) in solids.rest_positions().iter().enumerate() {
            self.particles.dynamic.position[offset + s] = map(x0);
        }
    }

    fn solid_center(&self) -> Vector3<f64> {
        let x = &self.particles.dynamic.position[self.particles.n_fluid..];
        x.iter().sum::<Vector3<f64>>() / x.len() as f64
    }

    fn set_params(&mut self, params: SolidParams) {
        self.materials = Materials::new(vec![
            Material::fluid("water", 1000.0, sph_core::params::TermParams::default()),
            Material {
                name: "sponge".into(),
                density0: 600.0,
                kind: MaterialKind::PorousSolid(params),
            },
        ]);
    }

    fn porous(&self, saturation: impl Fn(usize) -> f64) -> PorousFields {
        let n = self.slots();
        let offset = self.particles.n_fluid;
        PorousFields {
            porosity: vec![1.0; n],
            saturation: (0..n)
                .map(|k| {
                    if k < offset {
                        0.0
                    } else {
                        saturation(k - offset)
                    }
                })
                .collect(),
        }
    }

    fn is_surface(&self, s: usize) -> bool {
        self.lattice[s].iter().any(|&a| a == 0 || a == self.n - 1)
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

fn product(block: &dyn Block, v: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let mut out = vec![Vector3::zeros(); v.len()];
    block.add_product(v, &mut out);
    out
}

fn rhs(block: &dyn Block, slots: usize) -> Vec<Vector3<f64>> {
    let mut out = vec![Vector3::zeros(); slots];
    block.add_rhs(&mut out);
    out
}

fn norm(v: &[Vector3<f64>]) -> f64 {
    v.iter().map(|x| x.norm_squared()).sum::<f64>().sqrt()
}

fn max_norm(v: &[Vector3<f64>]) -> f64 {
    v.iter().map(|x| x.norm()).fold(0.0, f64::max)
}

fn dot(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x.dot(y)).sum()
}

/// Dense `3n × 3n` matrix (row-major) summed from block entries.
struct Dense {
    n: usize,
    a: Vec<f64>,
}

impl Dense {
    fn assemble(block: &dyn Block, slots: usize) -> Self {
        let mut entries: Vec<BlockEntry> = Vec::new();
        block.add_entries(&mut entries);
        let n = 3 * slots;
        let mut a = vec![0.0; n * n];
        for e in &entries {
            for r in 0..3 {
                for c in 0..3 {
                    a[(3 * e.row + r) * n + 3 * e.col + c] += e.value[(r, c)];
                }
            }
        }
        Self { n, a }
    }

    fn get(&self, r: usize, c: usize) -> f64 {
        self.a[r * self.n + c]
    }

    fn block(&self, k: usize, l: usize) -> Matrix3<f64> {
        Matrix3::from_fn(|r, c| self.get(3 * k + r, 3 * l + c))
    }

    fn multiply(&self, v: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        (0..self.n / 3)
            .map(|k| {
                Vector3::from_fn(|r, _| {
                    (0..self.n)
                        .map(|c| self.get(3 * k + r, c) * v[c / 3][c % 3])
                        .sum()
                })
            })
            .collect()
    }

    fn largest(&self) -> f64 {
        self.a.iter().fold(0.0f64, |m, x| m.max(x.abs()))
    }
}

/// A scene whose solids are rigidly rotated and translated, with rotations
/// extracted, and random saturations with softening, so that every per-pair
/// and per-particle quantity of the block is non-trivial.
fn rotated_softened_scene(seed: u64) -> (Scene, ElasticSolids, PorousFields) {
    rotated_scene(seed, 0.02)
}

/// As [`rotated_softened_scene`] with a non-affine wiggle of `wiggle` spacings.
fn rotated_scene(seed: u64, wiggle: f64) -> (Scene, ElasticSolids, PorousFields) {
    let mut sc = default_scene(seed);
    sc.set_params(elastic(ElasticParams {
        softening_shear: -0.4,
        softening_volume: 0.3,
        bloating: 0.05,
        ..Default::default()
    }));
    let mut solids = sc.solids();
    let q = Rotation3::from_scaled_axis(Vector3::new(0.3, -0.5, 0.2));
    // Rigid motion plus a small non-affine wiggle.
    let mut rng = StdRng::seed_from_u64(seed + 100);
    let offset = sc.particles.n_fluid;
    for (s, x0) in solids.rest_positions().iter().enumerate() {
        let noise = Vector3::from_fn(|_, _| rng.gen_range(-wiggle..=wiggle) * SPACING);
        sc.particles.dynamic.position[offset + s] = q * x0 + Vector3::new(0.1, 0.2, -0.3) + noise;
    }
    solids.rotation_iterations = 100;
    solids.update_rotations(&sc.particles);
    let mut rng = StdRng::seed_from_u64(seed + 200);
    let sat: Vec<f64> = (0..solids.len()).map(|_| rng.gen_range(0.0..1.0)).collect();
    let porous = sc.porous(|s| sat[s]);
    (sc, solids, porous)
}

#[test]
fn rest_neighbourhoods_are_symmetric_per_object_and_within_support() {
    let sc = default_scene(1);
    let solids = sc.solids();
    let list = solids.rest_neighbors();
    let offset = sc.particles.n_fluid;
    let object = &sc.particles.dynamic.object[offset..];
    let x0 = solids.rest_positions();
    let h = sc.kernel.h();
    assert_eq!(solids.len(), 250);
    let mut cross_object_close = 0;
    for i in 0..solids.len() {
        for &j in list.row(i) {
            let j = j as usize;
            assert_ne!(i, j);
            assert_eq!(object[i], object[j]);
            assert!((x0[i] - x0[j]).norm() < h);
            assert!(list.row(j).contains(&(i as u32)));
        }
        // Completeness: every same-object particle within h is a neighbour.
        for j in 0..solids.len() {
            let close = j != i && (x0[i] - x0[j]).norm() < h;
            if close && object[i] == object[j] {
                assert!(list.row(i).contains(&(j as u32)));
            }
            if close && object[i] != object[j] {
                cross_object_close += 1;
            }
        }
    }
    assert!(
        cross_object_close > 0,
        "the objects should be within h of each other"
    );
}

#[test]
fn rest_volume_matches_the_sampling_volume_inside_a_regular_lattice() {
    let sc = scene(2, 5, 1, 0.0, SolidParams::default());
    let solids = sc.solids();
    let center = sc.lattice.iter().position(|l| *l == [2, 2, 2]).unwrap();
    let v0 = SPACING.powi(3);
    let v = solids.rest_volumes()[center];
    assert!((v / v0 - 1.0).abs() < 0.02, "V̄ = {v}, V⁰ = {v0}");
    // Fewer neighbours at the surface: larger rest volume.
    let corner = sc.lattice.iter().position(|l| *l == [0, 0, 0]).unwrap();
    assert!(solids.rest_volumes()[corner] > v);
    // Full neighbourhood: the correction is near the identity (regular
    // lattice, symmetric neighbours).
    let l = solids.correction(center);
    assert!((l - Matrix3::identity()).norm() < 0.05, "L = {l}");
}

#[test]
fn affine_deformation_is_reconstructed_exactly_at_every_particle() {
    // Jittered (a gradient per pair) and on a lattice (a shared palette of
    // gradients): the values read back must be those the corrections were
    // built from, or the reconstruction is not exact.
    for mut sc in [
        default_scene(3),
        scene(3, 7, 1, 0.0, SolidParams::default()),
    ] {
        assert_affine_reconstruction(&mut sc);
    }
}

/// `F = A` at every solid of `sc` after the map `x⁰ ↦ A x⁰ + t`.
fn assert_affine_reconstruction(sc: &mut Scene) {
    let solids = sc.solids();
    let a = Matrix3::new(1.1, 0.05, -0.02, 0.03, 0.95, 0.07, -0.04, 0.01, 1.02);
    let t = Vector3::new(0.3, -0.1, 0.2);
    sc.deform(&solids, |x0| a * x0 + t);
    for (s, f) in solids
        .deformation_gradients(&sc.particles)
        .iter()
        .enumerate()
    {
        assert!((f - a).norm() < 1e-10 * a.norm(), "solid {s}: F = {f}");
    }
}

#[test]
fn a_lattice_shares_rest_frames_and_a_jittered_sampling_keeps_its_own() {
    // A 20³ lattice whose coordinates are exact in binary (1 + k/32, one
    // binade): every interior solid sees the same offsets bit for bit, so
    // their corrections and rest frames are one value; the surface layers
    // add one per kind of neighbourhood.
    let mut sc = scene(4, 20, 1, 0.0, SolidParams::default());
    let offset = sc.particles.n_fluid;
    for (s, [a, b, c]) in sc.lattice.clone().into_iter().enumerate() {
        let exact = |k: usize| 1.0 + k as f64 / 32.0;
        sc.particles.dynamic.position[offset + s] = Vector3::new(exact(a), exact(b), exact(c));
    }
    let lattice = sc.solids();
    let distinct = lattice
        .rest_frame_palette()
        .expect("a lattice gets a palette");
    // h = 2.56 spacings: a solid's L and E see its neighbours' volumes, so
    // the lattice within 4 layers; depths 0-3 from either face or deeper
    // make 9 kinds per axis.
    assert!(distinct <= 9 * 9 * 9, "{distinct} of {}", lattice.len());
    // The values read back through the palette reconstruct affine maps
    // exactly, as those stored per solid do.
    assert_affine_reconstruction(&mut sc);
    let jittered = scene(4, 9, 1, 0.3, SolidParams::default()).solids();
    assert_eq!(jittered.rest_frame_palette(), None);
}

#[test]
fn a_lattice_shares_few_rest_gradients_and_a_jittered_sampling_keeps_its_own() {
    // 7³ lattice points: 26 offsets within h, each gradient and its
    // negation; rounding of the positions may split a few.
    let lattice = scene(4, 7, 1, 0.0, SolidParams::default()).solids();
    let distinct = lattice
        .rest_gradient_palette()
        .expect("a lattice gets a palette");
    assert!(
        (26..=4 * 26).contains(&distinct),
        "{distinct} distinct gradients"
    );
    // 9³ jittered points: every pair its own value, more than a palette holds.
    let jittered = scene(4, 9, 1, 0.3, SolidParams::default()).solids();
    assert!(jittered.rest_neighbors().pairs() > 4096);
    assert_eq!(jittered.rest_gradient_palette(), None);
}

#[test]
fn rotations_of_a_stretched_rotation_are_recovered() {
    let mut sc = default_scene(4);
    let mut solids = sc.solids();
    let q = Rotation3::from_scaled_axis(Vector3::new(-0.2, 0.6, 0.4));
    let s = Matrix3::new(1.08, 0.02, 0.0, 0.02, 0.93, -0.03, 0.0, -0.03, 1.01);
    sc.deform(&solids, |x0| q * (s * x0));
    solids.rotation_iterations = 100;
    solids.update_rotations(&sc.particles);
    for i in 0..solids.len() {
        assert!(
            (solids.rotation(i) - q.matrix()).norm() < 1e-8,
            "solid {i}: R = {}",
            solids.rotation(i)
        );
    }
    // Warm start: a further small rotation is tracked with the default budget.
    let mut solids_default = solids;
    solids_default.rotation_iterations = sph_elastic::rotation::DEFAULT_ROTATION_ITERATIONS;
    let dq = Rotation3::from_scaled_axis(Vector3::new(0.01, 0.0, -0.01));
    sc.deform(&solids_default, |x0| dq * (q * (s * x0)));
    solids_default.update_rotations(&sc.particles);
    let target = (dq * q).into_inner();
    for i in 0..solids_default.len() {
        assert!((solids_default.rotation(i) - target).norm() < 1e-5);
    }
}

/// The matrix-free product of `block` equals its assembled entries on
/// three random vectors (from `seed` on), leaves the fluid rows untouched
/// and has `vᵀ A v < 0`.
fn assert_product_matches_entries(block: &dyn Block, slots: usize, seed: u64) -> Dense {
    let dense = Dense::assemble(block, slots);
    for seed in seed..seed + 3 {
        let v = random_vectors(seed, slots);
        let free = product(block, &v);
        let assembled = dense.multiply(&v);
        let scale = norm(&free);
        assert!(scale > 0.0);
        for (k, (a, b)) in free.iter().zip(&assembled).enumerate() {
            assert!((a - b).norm() <= 1e-10 * scale, "slot {k}: {a} vs {b}");
        }
        assert!(free[..N_FLUID].iter().all(|f| *f == Vector3::zeros()));
        assert!(dot(&v, &free) < 0.0, "vᵀ A v = {}", dot(&v, &free));
    }
    dense
}

#[test]
fn matrix_free_product_equals_assembled_energy_form() {
    let (sc, solids, porous) = rotated_softened_scene(5);
    let block = sc.block(&solids, Some(&porous));
    assert_product_matches_entries(&block, sc.slots(), 10);
}

#[test]
fn diagonal_equals_assembled_diagonal_blocks() {
    let (sc, solids, porous) = rotated_softened_scene(6);
    let block = sc.block(&solids, Some(&porous));
    let dense = Dense::assemble(&block, sc.slots());
    let mut diagonal = vec![Matrix3::zeros(); sc.slots()];
    block.add_diagonal(&mut diagonal);
    let scale = dense.largest();
    for (k, d) in diagonal.iter().enumerate() {
        let expected = dense.block(k, k);
        assert!(
            (d - expected).norm() <= 1e-10 * scale,
            "slot {k}: {d} vs {expected}"
        );
    }
    // The diagonal is negative definite at every solid.
    for d in &diagonal[N_FLUID..] {
        assert!(d.symmetric_eigenvalues().iter().all(|&e| e < 0.0));
    }
}

#[test]
fn assembled_operator_is_symmetric_and_negative_semidefinite() {
    let (sc, solids, porous) = rotated_softened_scene(7);
    let block = sc.block(&solids, Some(&porous));
    let dense = Dense::assemble(&block, sc.slots());
    let largest = dense.largest();
    let mut asym = 0.0f64;
    for r in 0..dense.n {
        for c in 0..r {
            asym = asym.max((dense.get(r, c) - dense.get(c, r)).abs());
        }
    }
    assert!(asym <= 1e-13 * largest, "asymmetry {asym} of {largest}");
    for seed in 0..20 {
        let v = random_vectors(100 + seed, sc.slots());
        let f = product(&block, &v);
        let quad = dot(&v, &f);
        assert!(quad < 0.0, "vᵀ A v = {quad}");
    }
}

#[test]
fn rigid_motions_feel_no_force() {
    let sc0 = default_scene(8);
    let solids0 = sc0.solids();
    // Rigidly rotated (no wiggle): an infinitesimal rotation of a deformed
    // state is not force free in the linearised corotated model.
    let (sc1, solids1, porous1) = rotated_scene(8, 0.0);
    for (sc, solids, porous) in [(&sc0, &solids0, None), (&sc1, &solids1, Some(&porous1))] {
        let block = sc.block(solids, porous);
        let reference = norm(&product(&block, &random_vectors(9, sc.slots())));
        let c = sc.solid_center();
        let translation = vec![Vector3::new(0.4, -1.0, 0.7); sc.slots()];
        let omega = Vector3::new(0.5, 0.8, -0.3);
        let rotation: Vec<Vector3<f64>> = sc
            .particles
            .dynamic
            .position
            .iter()
            .map(|x| omega.cross(&(x - c)))
            .collect();
        for v in [translation, rotation] {
            let f = product(&block, &v);
            // Velocities here are O(1) like the random ones.
            assert!(
                norm(&f) <= 1e-9 * reference,
                "rigid force {} vs {reference}",
                norm(&f)
            );
        }
    }
}

#[test]
fn forces_conserve_linear_momentum() {
    let (sc, solids, porous) = rotated_softened_scene(9);
    let block = sc.block(&solids, Some(&porous));
    let f = product(&block, &random_vectors(11, sc.slots()));
    let total: Vector3<f64> = f.iter().sum();
    let magnitude: f64 = f.iter().map(|x| x.norm()).sum();
    assert!(total.norm() <= 1e-12 * magnitude, "Σ f = {total}");
    let b = rhs(&block, sc.slots());
    let total: Vector3<f64> = b.iter().sum();
    let magnitude: f64 = b.iter().map(|x| x.norm()).sum();
    assert!(magnitude > 0.0);
    assert!(total.norm() <= 1e-12 * magnitude, "Σ b = {total}");
}

#[test]
fn objects_do_not_interact() {
    let (sc, solids, porous) = rotated_softened_scene(10);
    let block = sc.block(&solids, Some(&porous));
    let object = &sc.particles.dynamic.object;
    let mut v = random_vectors(12, sc.slots());
    for (k, vk) in v.iter_mut().enumerate() {
        if k < N_FLUID || object[k] != 0 {
            *vk = Vector3::zeros();
        }
    }
    let f = product(&block, &v);
    for k in N_FLUID..sc.slots() {
        if object[k] == 1 {
            assert_eq!(f[k], Vector3::zeros());
        } else {
            assert!(f[k] != Vector3::zeros());
        }
    }
    let mut entries = Vec::new();
    block.add_entries(&mut entries);
    assert!(entries
        .iter()
        .all(|e| object[e.row] == object[e.col] && e.row >= N_FLUID && e.col >= N_FLUID));
}

#[test]
fn rhs_vanishes_at_rest_and_after_a_rigid_rotation() {
    let mut sc = default_scene(11);
    let mut solids = sc.solids();
    // Scale: the rhs of a 1 % stretch.
    let c0 = sc.solid_center();
    sc.deform(&solids, |x0| c0 + (x0 - c0) * 1.01);
    solids.update_rotations(&sc.particles);
    let stretched = max_norm(&rhs(&sc.block(&solids, None), sc.slots()));
    assert!(stretched > 0.0);

    sc.deform(&solids, |x0| *x0);
    solids.reset_rotations();
    solids.update_rotations(&sc.particles);
    let at_rest = max_norm(&rhs(&sc.block(&solids, None), sc.slots()));
    assert!(
        at_rest <= 1e-10 * stretched,
        "rest rhs {at_rest} vs {stretched}"
    );

    let q = Rotation3::from_axis_angle(
        &Unit::new_normalize(Vector3::new(1.0, 2.0, -0.5)),
        30f64.to_radians(),
    );
    let t = Vector3::new(0.5, -0.2, 0.1);
    sc.deform(&solids, |x0| q * x0 + t);
    // Without the new rotations, the rigid rotation looks like a large strain.
    let stale = max_norm(&rhs(&sc.block(&solids, None), sc.slots()));
    assert!(
        stale > 5.0 * stretched,
        "stale rotations: {stale} vs {stretched}"
    );
    // With them (warm-started over a few steps' worth of updates), it is stress free.
    for _ in 0..10 {
        solids.update_rotations(&sc.particles);
    }
    // The extraction stops at |ω| < 1e-9 rad, so strains of ~1e-9 remain.
    let rotated = max_norm(&rhs(&sc.block(&solids, None), sc.slots()));
    assert!(
        rotated <= 1e-6 * stretched,
        "rotated rhs {rotated} vs {stretched}"
    );
}

#[test]
fn stretched_block_pulls_back_and_compressed_block_pushes_out() {
    for (factor, sign) in [(1.03, -1.0), (0.97, 1.0)] {
        let mut sc = scene(12, 5, 1, 0.2, SolidParams::default());
        let mut solids = sc.solids();
        let c0 = solids.rest_positions().iter().sum::<Vector3<f64>>() / solids.len() as f64;
        sc.deform(&solids, |x0| c0 + (x0 - c0) * factor);
        solids.update_rotations(&sc.particles);
        let b = rhs(&sc.block(&solids, None), sc.slots());
        let c = sc.solid_center();
        let x = &sc.particles.dynamic.position;
        let radial: f64 = (N_FLUID..sc.slots()).map(|k| b[k].dot(&(x[k] - c))).sum();
        assert!(
            sign * radial > 0.0,
            "factor {factor}: Σ f·(x - c) = {radial}"
        );
        // The surface carries the response; the particles on the faces
        // (not edges or corners) point the right way.
        let mut surface = 0.0;
        let mut interior = 0.0;
        for s in 0..solids.len() {
            let k = N_FLUID + s;
            if sc.is_surface(s) {
                surface += b[k].norm();
            } else {
                interior += b[k].norm();
            }
        }
        assert!(surface > interior, "surface {surface}, interior {interior}");
    }
}

/// rhs and product of a uniform compression of one regular block with `ν`.
fn volumetric_response(poissons_ratio: f64) -> (f64, f64) {
    let params = elastic(ElasticParams {
        youngs_modulus: 1e5,
        poissons_ratio,
        ..Default::default()
    });
    let mut sc = scene(13, 5, 1, 0.2, params);
    let mut solids = sc.solids();
    let c0 = solids.rest_positions().iter().sum::<Vector3<f64>>() / solids.len() as f64;
    sc.deform(&solids, |x0| c0 + (x0 - c0) * 0.99);
    solids.update_rotations(&sc.particles);
    let block = sc.block(&solids, None);
    let b = rhs(&block, sc.slots());
    let c = sc.solid_center();
    let v: Vec<Vector3<f64>> = sc
        .particles
        .dynamic
        .position
        .iter()
        .map(|x| c - x)
        .collect();
    let f = product(&block, &v);
    (norm(&b), norm(&f))
}

#[test]
fn volumetric_stiffness_follows_poissons_ratio() {
    // Uniform compression: ε = -e I exactly, P = -(2μ + 3λ) e I, so the force
    // scales with the bulk modulus 2μ + 3λ = E / (1 - 2ν) at fixed E. Without
    // λ in the tr(ε) term it would scale with 2μ = E / (1 + ν) instead.
    let (b30, f30) = volumetric_response(0.3);
    let (b45, f45) = volumetric_response(0.45);
    let bulk = |nu: f64| {
        let (mu, lambda) = lame(1e5, nu);
        2.0 * mu + 3.0 * lambda
    };
    let expected = bulk(0.45) / bulk(0.3);
    assert!((expected - 4.0).abs() < 1e-12);
    assert!(
        (b45 / b30 / expected - 1.0).abs() < 1e-8,
        "rhs ratio {} vs {expected}",
        b45 / b30
    );
    assert!(
        (f45 / f30 / expected - 1.0).abs() < 1e-8,
        "product ratio {} vs {expected}",
        f45 / f30
    );
    let (mu30, _) = lame(1e5, 0.3);
    let (mu45, _) = lame(1e5, 0.45);
    assert!(
        (b45 / b30 - mu45 / mu30).abs() > 1.0,
        "a λ-free law would give {}",
        mu45 / mu30
    );
}

/// rhs and product of a pure shear (trace-free, symmetric) of one regular block.
fn shear_response(params: SolidParams, saturation: f64) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    let mut sc = scene(14, 5, 1, 0.2, params);
    let mut solids = sc.solids();
    let gamma = 0.02;
    let shear = Matrix3::new(0.0, gamma, 0.0, gamma, 0.0, 0.0, 0.0, 0.0, 0.0);
    let c0 = solids.rest_positions().iter().sum::<Vector3<f64>>() / solids.len() as f64;
    sc.deform(&solids, |x0| x0 + shear * (x0 - c0));
    solids.update_rotations(&sc.particles);
    let porous = sc.porous(|_| saturation);
    let block = sc.block(&solids, Some(&porous));
    // Velocities from the rest positions, so that Σ_j V̄_j (v_j - v_i) ⊗ g_ij is
    // exactly the trace-free shear (x would add a second-order trace).
    let mut v = vec![Vector3::zeros(); sc.slots()];
    for (s, x0) in solids.rest_positions().iter().enumerate() {
        v[N_FLUID + s] = shear * (x0 - c0);
    }
    (rhs(&block, sc.slots()), product(&block, &v))
}

#[test]
fn shear_softening_halves_the_shear_response() {
    let dry = shear_response(SolidParams::default(), 1.0);
    let soft = shear_response(
        elastic(ElasticParams {
            softening_shear: -0.5,
            ..Default::default()
        }),
        1.0,
    );
    let soft_volume = shear_response(
        elastic(ElasticParams {
            softening_volume: -0.5,
            ..Default::default()
        }),
        1.0,
    );
    let unsaturated = shear_response(
        elastic(ElasticParams {
            softening_shear: -0.5,
            ..Default::default()
        }),
        0.0,
    );
    let scale = norm(&dry.0);
    assert!(scale > 0.0);
    for k in 0..dry.0.len() {
        assert!(
            (soft.0[k] - dry.0[k] * 0.5).norm() <= 1e-9 * scale,
            "rhs slot {k}"
        );
        assert!(
            (soft.1[k] - dry.1[k] * 0.5).norm() <= 1e-9 * norm(&dry.1),
            "product slot {k}"
        );
        // A pure shear has no volumetric part: σ_vol does not act.
        assert!((soft_volume.0[k] - dry.0[k]).norm() <= 1e-9 * scale);
        assert!((unsaturated.0[k] - dry.0[k]).norm() <= 1e-9 * scale);
    }
}

#[test]
fn softening_is_bounded_below() {
    let (mu, lambda) = lame(1e5, 0.3);
    let params = ElasticParams {
        softening_shear: -3.0,
        softening_volume: -0.5,
        ..Default::default()
    };
    let (m, l, bloat) = sph_elastic::saturated_lame(&params, 1.0);
    assert!((m - 1e-3 * mu).abs() < 1e-9 * mu);
    assert!((l - 0.5 * lambda).abs() < 1e-9 * lambda);
    assert_eq!(bloat, 0.0);
}

#[test]
fn bloating_pushes_the_surface_outward_when_saturated() {
    let params = elastic(ElasticParams {
        bloating: 0.1,
        softening_volume: -0.5,
        ..Default::default()
    });
    let mut sc = scene(15, 5, 1, 0.2, params);
    let mut solids = sc.solids();
    solids.update_rotations(&sc.particles);
    let dry = sc.porous(|_| 0.0);
    let b_dry = rhs(&sc.block(&solids, Some(&dry)), sc.slots());
    assert!(
        max_norm(&b_dry) < 1e-6,
        "no saturation, no bloating: {}",
        max_norm(&b_dry)
    );
    let wet = sc.porous(|_| 1.0);
    let b = rhs(&sc.block(&solids, Some(&wet)), sc.slots());
    let c = sc.solid_center();
    let x = &sc.particles.dynamic.position;
    let radial: f64 = (N_FLUID..sc.slots()).map(|k| b[k].dot(&(x[k] - c))).sum();
    assert!(radial > 0.0, "Σ f·(x - c) = {radial}");
    // At rest the bloating stress is the uniform P = -λβ I with the dry λ
    // (σ_vol does not touch it): the same forces as a dry block compressed
    // uniformly by e = λβ / (2μ + 3λ), where P = -(2μ + 3λ) e I.
    let (mu, lambda) = lame(1e5, 0.3);
    let e = lambda * 0.1 / (2.0 * mu + 3.0 * lambda);
    sc.set_params(SolidParams::default());
    let c0 = solids.rest_positions().iter().sum::<Vector3<f64>>() / solids.len() as f64;
    sc.deform(&solids, |x0| c0 + (x0 - c0) * (1.0 - e));
    solids.update_rotations(&sc.particles);
    let compressed = rhs(&sc.block(&solids, None), sc.slots());
    // The force sum reads only the stresses, R (identity) and rest data.
    for k in N_FLUID..sc.slots() {
        assert!(
            (compressed[k] - b[k]).norm() <= 1e-8 * max_norm(&b),
            "slot {k}: {} vs {}",
            compressed[k],
            b[k]
        );
    }
}

#[test]
fn missing_saturation_means_dry() {
    let (sc, solids, _) = rotated_softened_scene(16);
    let zero = sc.porous(|_| 0.0);
    let a = sc.block(&solids, None);
    let b = sc.block(&solids, Some(&zero));
    assert_eq!(rhs(&a, sc.slots()), rhs(&b, sc.slots()));
    let v = random_vectors(17, sc.slots());
    assert_eq!(product(&a, &v), product(&b, &v));
}

#[test]
fn no_solids_no_block() {
    let mut fluid = ParticleSet::default();
    fluid.push(0, 0, Vector3::zeros(), 1.0);
    let particles = ParticleSystem::new(fluid, ParticleSet::default(), BoundarySet::default());
    let kernel = CubicKernel::for_particle_radius(R);
    let solids = ElasticSolids::new(&particles, kernel);
    assert!(solids.is_empty());
    let materials = Materials::new(vec![Material::fluid(
        "water",
        1000.0,
        sph_core::params::TermParams::default(),
    )]);
    let neighborhoods = Neighborhoods::default();
    let settings = Settings::default();
    let ctx = StepContext {
        particles: &particles,
        neighborhoods: &neighborhoods,
        density_hat: &[1.0],
        kernel,
        volume0: SPACING.powi(3),
        materials: &materials,
        settings: &settings,
        dt: DT,
        porous: None,
    };
    assert!(solids
        .block(&ctx, &solids.deformation_gradients(&particles))
        .is_none());
}

/// A softened solid with the zero-energy-mode control at `alpha`.
fn hourglass_params(alpha: f64) -> SolidParams {
    let mut params = elastic(ElasticParams {
        softening_shear: -0.4,
        ..Default::default()
    });
    params.params.set_number(&HOURGLASS_STIFFNESS, alpha);
    params
}

/// [`rotated_scene`]'s rigidly moved, wiggled and saturated solids with the
/// zero-energy-mode control.
fn hourglass_scene(seed: u64, wiggle: f64) -> (Scene, ElasticSolids, PorousFields) {
    let (mut sc, solids, porous) = rotated_scene(seed, wiggle);
    sc.set_params(hourglass_params(0.7));
    (sc, solids, porous)
}

fn hourglass_block(sc: &Scene, solids: &ElasticSolids, porous: &PorousFields) -> HourglassBlock {
    solids
        .hourglass_block(&sc.ctx(Some(porous)))
        .expect("the material asks for the control")
}

/// Three derivations of one operator (matrix-free force sum, closed-form
/// diagonal, explicit coefficients of each pair's error) agree, and the
/// operator is symmetric and negative semi-definite, as the Hessian of an
/// energy is.
#[test]
fn hourglass_product_and_diagonal_equal_the_assembled_energy_form() {
    let (sc, solids, porous) = hourglass_scene(31, 0.02);
    let block = hourglass_block(&sc, &solids, &porous);
    let dense = assert_product_matches_entries(&block, sc.slots(), 40);
    let largest = dense.largest();
    let mut diagonal = vec![Matrix3::zeros(); sc.slots()];
    block.add_diagonal(&mut diagonal);
    for (k, d) in diagonal.iter().enumerate() {
        let expected = dense.block(k, k);
        assert!(
            (d - expected).norm() <= 1e-10 * largest,
            "slot {k}: {d} vs {expected}"
        );
    }
    let mut asym = 0.0f64;
    for r in 0..dense.n {
        for c in 0..r {
            asym = asym.max((dense.get(r, c) - dense.get(c, r)).abs());
        }
    }
    assert!(asym <= 1e-13 * largest, "asymmetry {asym} of {largest}");
}

/// The control resists only what the deformation gradient cannot see:
/// every affine velocity field (translation, rotation, uniform strain) and
/// a rigidly moved rest state feel no force, momentum is conserved, and a
/// wiggle is pulled back.
#[test]
fn hourglass_control_leaves_affine_motions_free_and_conserves_momentum() {
    let (sc, solids, porous) = hourglass_scene(32, 0.0);
    let block = hourglass_block(&sc, &solids, &porous);
    let reference = norm(&product(&block, &random_vectors(33, sc.slots())));
    let strain = Matrix3::new(0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.7, 0.3, 0.1);
    let c = sc.solid_center();
    let fields: Vec<Box<dyn Fn(&Vector3<f64>) -> Vector3<f64>>> = vec![
        Box::new(|_| Vector3::new(0.4, -1.0, 0.7)),
        Box::new(move |x| Vector3::new(0.5, 0.8, -0.3).cross(&(x - c))),
        Box::new(move |x| strain * (x - c)),
    ];
    for field in &fields {
        let v: Vec<Vector3<f64>> = sc.particles.dynamic.position.iter().map(field).collect();
        let f = product(&block, &v);
        assert!(norm(&f) <= 1e-9 * reference, "{} vs {reference}", norm(&f));
    }
    // A rigidly moved rest state: no force of the present displacement.
    let b = rhs(&block, sc.slots());
    let scale = block.len() as f64 * reference;
    assert!(norm(&b) <= 1e-9 * scale, "rigid rhs {}", norm(&b));
    // A wiggled one: pulled back, with no net force.
    let (sc, solids, porous) = hourglass_scene(34, 0.05);
    let block = hourglass_block(&sc, &solids, &porous);
    let b = rhs(&block, sc.slots());
    assert!(norm(&b) > 0.0);
    for f in [b, product(&block, &random_vectors(35, sc.slots()))] {
        let total: Vector3<f64> = f.iter().sum();
        let magnitude: f64 = f.iter().map(|x| x.norm()).sum();
        assert!(total.norm() <= 1e-12 * magnitude, "Σ f = {total}");
    }
}

/// On a lattice the first-order elasticity sees no deformation in a field
/// that alternates from particle to particle (a zero-energy mode), so
/// only the mass holds it inside the body; the control resists it there.
#[test]
fn a_checkerboard_is_free_inside_the_elasticity_and_the_control_resists_it() {
    let mut sc = scene(36, 9, 1, 0.0, SolidParams::default());
    sc.set_params(hourglass_params(1.0));
    let solids = sc.solids();
    let elasticity = sc.block(&solids, None);
    let control = solids
        .hourglass_block(&sc.ctx(None))
        .expect("the material asks for the control");
    let offset = sc.particles.n_fluid;
    let alternating: Vec<Vector3<f64>> = (0..sc.slots())
        .map(|k| match k.checked_sub(offset) {
            Some(s) => {
                let [a, b, c] = sc.lattice[s];
                Vector3::x() * if (a + b + c) % 2 == 0 { 1.0 } else { -1.0 }
            }
            None => Vector3::zeros(),
        })
        .collect();
    // Rows whose neighbours all have full neighbourhoods (three spacings
    // from the surface) feel nothing from the checkerboard's elasticity;
    // the control pulls each of them back, as strongly as the elasticity
    // pulls the surface rows that do see the pattern.
    let f = product(&elasticity, &alternating);
    let g = product(&control, &alternating);
    let surface = max_norm(&f);
    let interior: Vec<usize> = (0..solids.len())
        .filter(|&s| sc.lattice[s].iter().all(|&a| (3..6).contains(&a)))
        .collect();
    assert_eq!(interior.len(), 27);
    for s in interior {
        let k = offset + s;
        assert!(
            f[k].norm() <= 1e-9 * surface,
            "interior solid {s}: {}",
            f[k]
        );
        assert!(
            g[k].dot(&alternating[k]) < -0.1 * surface,
            "interior solid {s}: control {} against the elasticity's {surface} at the surface",
            g[k]
        );
    }
}
