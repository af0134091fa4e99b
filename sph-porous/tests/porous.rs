//! Porous coupling (docs/model.md §2-§3) on small hand-built scenes: porosity and
//! saturation, the drag and capillary blocks against their assembled
//! entries (symmetry, semi-definiteness, momentum), the directions of the
//! forces, buoyancy from a hydrostatic pressure, and which blocks a scene
//! gets.

use nalgebra::DMatrix;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use sph_core::block::{Block, BlockEntry, KnownForce};
use sph_core::context::{PorousFields, StepContext};
use sph_core::kernel::CubicKernel;
use sph_core::material::{Material, MaterialKind, Materials, SolidParams};
use sph_core::neighborhoods::Neighborhoods;
use sph_core::neighbors::{BruteForce, NeighborSearch};
use sph_core::params::ParamSpec;
use sph_core::particles::{BoundarySet, ParticleSet, ParticleSystem};
use sph_core::world::Settings;
use sph_core::{Matrix3, Vector3};
use sph_porous::*;

/// Settings with the coupling coefficients μ_por, C and η.
fn coupling_settings(drag: f64, adhesion: f64, falloff: f64) -> Settings {
    let mut s = Settings::default();
    s.params.set_number(&DRAG, drag);
    s.params.set_number(&ADHESION, adhesion);
    s.params.set_number(&ADHESION_FALLOFF, falloff);
    s
}

/// `settings` with the term key `spec` set to `v`.
fn with(settings: &Settings, spec: &ParamSpec, v: f64) -> Settings {
    let mut s = settings.clone();
    s.params.set_number(spec, v);
    s
}

const R: f64 = 0.02;
const D: f64 = 2.0 * R;
const RHO_F: f64 = 1000.0;
const RHO_S: f64 = 400.0;
const PHI0: f64 = 0.6;
const DT: f64 = 1e-3;

fn v0() -> f64 {
    D.powi(3)
}

fn materials(solid_porosity: f64) -> Materials {
    Materials::new(vec![
        Material::fluid("water", RHO_F, sph_core::params::TermParams::default()),
        Material {
            name: "sponge".into(),
            density0: RHO_S,
            kind: MaterialKind::PorousSolid(SolidParams {
                porosity: solid_porosity,
                ..Default::default()
            }),
        },
    ])
}

/// `n` lattice points at spacing `spacing` from `origin`.
fn lattice(n: [usize; 3], origin: Vector3<f64>, spacing: f64) -> Vec<Vector3<f64>> {
    let mut out = Vec::new();
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                out.push(origin + Vector3::new(i as f64, j as f64, k as f64) * spacing);
            }
        }
    }
    out
}

fn jitter(points: &mut [Vector3<f64>], seed: u64, amount: f64) {
    let mut rng = StdRng::seed_from_u64(seed);
    for p in points {
        *p += Vector3::new(
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
        ) * amount;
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

struct Fixture {
    particles: ParticleSystem,
    materials: Materials,
    neighborhoods: Neighborhoods,
    density_hat: Vec<f64>,
    kernel: CubicKernel,
    settings: Settings,
    fields: PorousFields,
}

impl Fixture {
    /// Fluid, solid (material 1, one object) and boundary particles at the
    /// given positions; random velocities and, with `random_density`,
    /// normalised densities in [0.85, 1].
    fn new(
        fluid_at: &[Vector3<f64>],
        solid_at: &[Vector3<f64>],
        boundary_at: &[Vector3<f64>],
        solid_porosity: f64,
        seed: u64,
        random_density: bool,
    ) -> Self {
        let materials = materials(solid_porosity);
        let mut fluid = ParticleSet::default();
        for p in fluid_at {
            fluid.push(0, 0, *p, RHO_F * v0());
        }
        let mut solid = ParticleSet::default();
        for p in solid_at {
            solid.push(1, 1, *p, RHO_S * v0());
        }
        let mut boundary = BoundarySet::default();
        for p in boundary_at {
            boundary.position.push(*p);
            boundary.velocity.push(Vector3::zeros());
            boundary.volume.push(v0());
            boundary.body.push(0);
        }
        let mut particles = ParticleSystem::new(fluid, solid, boundary);
        particles.dynamic.velocity = random_vectors(seed, particles.n_dynamic());
        let kernel = CubicKernel::for_particle_radius(R);
        let mut search = BruteForce::default();
        let mut boundary_search = BruteForce::default();
        boundary_search.build(&particles.boundary.position, kernel.h());
        let neighborhoods =
            Neighborhoods::find(&particles, kernel.h(), &mut search, Some(&boundary_search));
        let mut rng = StdRng::seed_from_u64(seed + 1000);
        let density_hat: Vec<f64> = (0..particles.n_dynamic())
            .map(|_| {
                if random_density {
                    rng.gen_range(0.85..1.0)
                } else {
                    1.0
                }
            })
            .collect();
        let mut fields = PorousFields::default();
        porous_fields_into(
            &particles,
            &neighborhoods,
            kernel,
            v0(),
            &materials,
            &density_hat,
            &mut fields,
        );
        let settings = coupling_settings(1.0, 500.0, 0.5);
        Self {
            particles,
            materials,
            neighborhoods,
            density_hat,
            kernel,
            settings,
            fields,
        }
    }

    /// A porous cube overlapped by a larger jittered fluid blob, over a floor.
    fn overlap(seed: u64, solid_n: usize, fluid_n: usize, random_density: bool) -> Self {
        let solid = lattice([solid_n; 3], Vector3::new(0.0, 0.0, 0.0), D);
        let mut fluid = lattice(
            [fluid_n; 3],
            Vector3::repeat(-0.5 * D * (fluid_n - solid_n) as f64 + 0.25 * D),
            D,
        );
        jitter(&mut fluid, seed, 0.2 * D);
        let floor = lattice(
            [fluid_n + 2, 1, fluid_n + 2],
            Vector3::new(-3.0 * D, -2.5 * D, -3.0 * D),
            D,
        );
        Self::new(&fluid, &solid, &floor, PHI0, seed, random_density)
    }

    fn ctx(&self) -> StepContext<'_> {
        self.ctx_with(&self.settings, Some(&self.fields))
    }

    fn ctx_with<'a>(
        &'a self,
        settings: &'a Settings,
        porous: Option<&'a PorousFields>,
    ) -> StepContext<'a> {
        StepContext {
            particles: &self.particles,
            neighborhoods: &self.neighborhoods,
            density_hat: &self.density_hat,
            kernel: self.kernel,
            volume0: v0(),
            materials: &self.materials,
            settings,
            dt: DT,
            porous,
        }
    }

    fn n(&self) -> usize {
        self.particles.n_dynamic()
    }

    fn drag(&self) -> CouplingBlock {
        CouplingBlock::drag(
            &self.ctx(),
            &self.fields,
            &FluidSolidPairs::from_context(&self.ctx()),
        )
    }

    fn capillary(&self) -> CouplingBlock {
        CouplingBlock::capillary(
            &self.ctx(),
            &self.fields,
            &FluidSolidPairs::from_context(&self.ctx()),
        )
    }
}

/// Drag and capillary apart, then fused.
fn all_coupling_blocks(f: &Fixture) -> Vec<Box<dyn Block>> {
    let mut blocks = separate_coupling_blocks(&f.ctx());
    blocks.extend(coupling_blocks(&f.ctx()));
    blocks
}

fn product(block: &dyn Block, v: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let mut out = vec![Vector3::zeros(); v.len()];
    block.add_product(v, &mut out);
    out
}

fn rhs(block: &dyn Block, n: usize) -> Vec<Vector3<f64>> {
    let mut out = vec![Vector3::zeros(); n];
    block.add_rhs(&mut out);
    out
}

/// A known force's right-hand side over `n` slots.
fn force(force: &dyn KnownForce, n: usize) -> Vec<Vector3<f64>> {
    let mut out = vec![Vector3::zeros(); n];
    force.add_rhs(&mut out);
    out
}

/// The block's entries as a dense `3n × 3n` matrix.
fn dense(block: &dyn Block, n: usize) -> DMatrix<f64> {
    let mut entries: Vec<BlockEntry> = Vec::new();
    block.add_entries(&mut entries);
    let mut a = DMatrix::zeros(3 * n, 3 * n);
    for e in &entries {
        for r in 0..3 {
            for c in 0..3 {
                a[(3 * e.row + r, 3 * e.col + c)] += e.value[(r, c)];
            }
        }
    }
    a
}

fn flat(v: &[Vector3<f64>]) -> nalgebra::DVector<f64> {
    nalgebra::DVector::from_iterator(3 * v.len(), v.iter().flat_map(|x| [x[0], x[1], x[2]]))
}

fn total(v: &[Vector3<f64>]) -> Vector3<f64> {
    v.iter().sum()
}

fn magnitude(v: &[Vector3<f64>]) -> f64 {
    v.iter().map(|x| x.norm()).sum()
}

#[test]
fn product_and_diagonal_equal_the_assembled_entries() {
    let f = Fixture::overlap(1, 4, 6, true);
    let blocks = all_coupling_blocks(&f);
    let names: Vec<_> = blocks.iter().map(|b| b.name()).collect();
    assert_eq!(names, ["drag", "capillary", "drag+capillary"]);
    for block in &blocks {
        let a = dense(block.as_ref(), f.n());
        assert!(a.amax() > 0.0, "{}: no entries", block.name());
        for seed in 0..3 {
            let v = random_vectors(10 + seed, f.n());
            let free = product(block.as_ref(), &v);
            let assembled = &a * flat(&v);
            let scale = flat(&free).amax();
            assert!(scale > 0.0);
            assert!(
                (flat(&free) - assembled).amax() <= 1e-12 * scale,
                "{}: product differs",
                block.name()
            );
        }
        let mut diagonal = vec![Matrix3::zeros(); f.n()];
        block.add_diagonal(&mut diagonal);
        let largest = a.amax();
        for (k, d) in diagonal.iter().enumerate() {
            let from_entries = a.fixed_view::<3, 3>(3 * k, 3 * k).into_owned();
            assert!(
                (d - from_entries).amax() <= 1e-12 * largest,
                "{}: diagonal {k}",
                block.name()
            );
        }
    }
}

#[test]
fn coupling_operators_are_symmetric_and_negative_semidefinite() {
    let f = Fixture::overlap(2, 3, 5, true);
    for block in all_coupling_blocks(&f) {
        let a = dense(block.as_ref(), f.n());
        let largest = a.amax();
        assert!(largest > 0.0);
        let asym = (&a - a.transpose()).amax();
        assert!(
            asym <= 1e-14 * largest,
            "{}: asymmetry {asym}",
            block.name()
        );
        // -A + δI is positive definite (Cholesky succeeds) for a tiny δ:
        // every eigenvalue of A is ≤ δ.
        let shifted = -&a + DMatrix::identity(a.nrows(), a.ncols()) * (1e-12 * largest);
        assert!(
            shifted.cholesky().is_some(),
            "{}: A has a positive eigenvalue",
            block.name()
        );
        for seed in 0..10 {
            let v = random_vectors(100 + seed, f.n());
            let power: f64 = v
                .iter()
                .zip(product(block.as_ref(), &v))
                .map(|(a, b)| a.dot(&b))
                .sum();
            assert!(power < 0.0, "{}: vᵀAv = {power}", block.name());
        }
    }
}

#[test]
fn coupling_conserves_momentum() {
    let f = Fixture::overlap(3, 4, 6, true);
    let x = &f.particles.dynamic.position;
    for block in all_coupling_blocks(&f) {
        let v = &f.particles.dynamic.velocity;
        let mut force = product(block.as_ref(), v);
        let b = rhs(block.as_ref(), f.n());
        for (o, r) in force.iter_mut().zip(&b) {
            *o += r;
        }
        let m = magnitude(&force);
        assert!(m > 0.0);
        assert!(
            total(&force).norm() <= 1e-12 * m,
            "{}: Σ f = {}",
            block.name(),
            total(&force)
        );
        // Fluid and solid parts are opposite.
        let nf = f.particles.n_fluid;
        let on_fluid = total(&force[..nf]);
        assert!(on_fluid.norm() > 1e-6 * m);
        assert!((on_fluid + total(&force[nf..])).norm() <= 1e-12 * m);
        // The right-hand side acts along the pairs: no torque.
        let torque: Vector3<f64> = x.iter().zip(&b).map(|(p, q)| p.cross(q)).sum();
        assert!(
            torque.norm() <= 1e-12 * magnitude(&b).max(1e-300),
            "{}: Σ x × b = {torque}",
            block.name()
        );
    }
    // Drag acts along x_is: its product exerts no torque either.
    let drag = f.drag();
    let force = product(&drag, &f.particles.dynamic.velocity);
    let torque: Vector3<f64> = x.iter().zip(&force).map(|(p, q)| p.cross(q)).sum();
    assert!(torque.norm() <= 1e-12 * magnitude(&force));
}

#[test]
fn fused_block_is_drag_plus_capillary() {
    let f = Fixture::overlap(14, 4, 6, true);
    let separate = separate_coupling_blocks(&f.ctx());
    let fused = coupling_blocks(&f.ctx());
    assert_eq!(fused.len(), 1);
    let fused = fused[0].as_ref();
    let n = f.n();
    let v = random_vectors(15, n);
    let (mut a, mut b, mut d) = (
        vec![Vector3::zeros(); n],
        vec![Vector3::zeros(); n],
        vec![Matrix3::zeros(); n],
    );
    for block in &separate {
        block.add_product(&v, &mut a);
        block.add_rhs(&mut b);
        block.add_diagonal(&mut d);
    }
    let mut fd = vec![Matrix3::zeros(); n];
    fused.add_diagonal(&mut fd);
    let (fa, fb) = (product(fused, &v), rhs(fused, n));
    for k in 0..n {
        assert!((fa[k] - a[k]).norm() <= 1e-12 * magnitude(&a));
        assert!((fb[k] - b[k]).norm() <= 1e-12 * magnitude(&b));
        assert!((fd[k] - d[k]).amax() <= 1e-12 * d.iter().map(|m| m.amax()).fold(0.0, f64::max));
    }
    let sum = dense(separate[0].as_ref(), n) + dense(separate[1].as_ref(), n);
    assert!((dense(fused, n) - &sum).amax() <= 1e-12 * sum.amax());
}

#[test]
fn solid_rows_are_the_transpose_of_the_fluid_rows() {
    let f = Fixture::overlap(4, 4, 6, true);
    let ns = f.particles.n_solid();
    let drag = f.drag();
    let capillary = f.capillary();
    let fused = CouplingBlock::fused(
        &f.ctx(),
        &f.fields,
        &FluidSolidPairs::from_context(&f.ctx()),
    );
    for (fluid, solid) in [drag.rows(), capillary.rows(), fused.rows()] {
        assert!(!fluid.scales.is_empty());
        let t = fluid.transposed(ns);
        assert_eq!(t.rows(), solid.rows());
        assert!((0..t.rows()).all(|i| t.columns(i) == solid.columns(i)));
        assert_eq!(t.scales[..], solid.scales[..]);
        assert_eq!(
            (t.row_offset, t.col_offset),
            (solid.row_offset, solid.col_offset)
        );
        assert_eq!(
            (fluid.row_offset, fluid.col_offset),
            (0, f.particles.n_fluid)
        );
    }
    // The pairs are exactly the fluid-solid pairs of the neighbourhoods.
    let pairs = FluidSolidPairs::from_context(&f.ctx());
    let nf = f.particles.n_fluid;
    let expected: usize = (0..nf)
        .map(|i| f.neighborhoods.split_row(i, nf).1.len())
        .sum();
    let from_solids: usize = (nf..f.n())
        .map(|s| f.neighborhoods.split_row(s, nf).0.len())
        .sum();
    assert_eq!(pairs.len(), expected);
    assert_eq!(pairs.len(), from_solids);
}

#[test]
fn drag_opposes_relative_velocity() {
    let mut f = Fixture::overlap(5, 4, 6, false);
    let nf = f.particles.n_fluid;
    let flow = Vector3::new(1.0, 0.0, 0.0);
    let mut v = vec![Vector3::zeros(); f.n()];
    for vi in &mut v[..nf] {
        *vi = flow;
    }
    let drag = f.drag();
    let force = product(&drag, &v);
    let mut touched = 0;
    for (i, fi) in force[..nf].iter().enumerate() {
        assert!(fi.dot(&flow) <= 0.0, "fluid {i} pushed along the flow");
        if fi.norm() > 0.0 {
            touched += 1;
        }
    }
    assert!(touched > 10);
    assert!(total(&force[..nf]).dot(&flow) < 0.0);
    assert!(total(&force[nf..]).dot(&flow) > 0.0, "solid dragged along");
    // A common velocity of both phases feels no drag.
    let uniform = vec![Vector3::new(0.3, -1.0, 2.0); f.n()];
    assert!(magnitude(&product(&drag, &uniform)) <= 1e-12 * magnitude(&force));
    // Linear in μ_por.
    f.settings.params.set_number(&DRAG, 3.0);
    let tripled = product(&f.drag(), &v);
    for (a, b) in tripled.iter().zip(&force) {
        assert!((a - b * 3.0).norm() <= 1e-12 * magnitude(&force));
    }
}

#[test]
fn capillary_rhs_pulls_fluid_toward_the_solid() {
    // A fluid layer next to the +x face of a porous cube.
    let solid = lattice([4, 4, 4], Vector3::zeros(), D);
    let fluid = lattice([2, 4, 4], Vector3::new(4.0 * D, 0.0, 0.0), D);
    let f = Fixture::new(&fluid, &solid, &[], PHI0, 6, false);
    let block = f.capillary();
    let b = rhs(&block, f.n());
    let nf = f.particles.n_fluid;
    let x = &f.particles.dynamic.position;
    for i in 0..nf {
        if x[i].x < 4.5 * D {
            // The first layer, one spacing from the face: pulled in (-x).
            assert!(b[i].x < 0.0, "fluid {i}: {}", b[i]);
            assert!(
                b[i].y.abs() + b[i].z.abs() < b[i].x.abs(),
                "fluid {i}: {}",
                b[i]
            );
        } else {
            // The second layer is at distance h from the face: no pairs.
            assert_eq!(b[i], Vector3::zeros());
        }
    }
    let on_solid = total(&b[nf..]);
    assert!(on_solid.x > 0.0, "solid pulled toward the fluid");
    assert!((on_solid + total(&b[..nf])).norm() <= 1e-12 * magnitude(&b));
}

#[test]
fn capillary_falls_off_with_saturation() {
    let f = Fixture::overlap(7, 4, 6, true);
    let ctx = f.ctx();
    let pairs = FluidSolidPairs::from_context(&ctx);
    let nf = f.particles.n_fluid;
    let with = |saturation: f64, falloff: f64| {
        let mut fields = f.fields.clone();
        for s in &mut fields.saturation[nf..] {
            *s = saturation;
        }
        let settings = with(&f.settings, &ADHESION_FALLOFF, falloff);
        let block =
            CouplingBlock::capillary(&f.ctx_with(&settings, Some(&fields)), &fields, &pairs);
        (
            rhs(&block, f.n()),
            product(&block, &f.particles.dynamic.velocity),
        )
    };
    let (dry_b, dry_a) = with(0.0, 0.5);
    let (half_b, half_a) = with(1.0, 0.5);
    let (none_b, none_a) = with(1.0, 1.0);
    let (clamped_b, _) = with(1.0, 2.0);
    assert!(magnitude(&dry_b) > 0.0 && magnitude(&dry_a) > 0.0);
    for k in 0..f.n() {
        assert!((half_b[k] - dry_b[k] * 0.5).norm() <= 1e-12 * magnitude(&dry_b));
        assert!((half_a[k] - dry_a[k] * 0.5).norm() <= 1e-12 * magnitude(&dry_a));
    }
    assert_eq!(magnitude(&none_b) + magnitude(&none_a), 0.0);
    assert_eq!(magnitude(&clamped_b), 0.0, "a saturated solid never repels");
}

#[test]
fn porosity_is_one_far_away_and_reduced_inside_a_solid() {
    // A 7³ porous cube, one fluid particle at its centre (between lattice
    // points), one far away, one next to a wall, one inside a doubled wall.
    let solid = lattice([7; 3], Vector3::zeros(), D);
    let centre = Vector3::repeat(3.5 * D);
    let far = Vector3::new(2.0, 2.0, 2.0);
    let wall_point = Vector3::new(-2.0, 0.0, 0.0);
    let near_wall = wall_point + Vector3::new(0.5 * D, 0.0, 0.0);
    let buried = Vector3::new(-2.0, -2.0, 0.0);
    let mut boundary = lattice(
        [1, 5, 5],
        wall_point - Vector3::new(0.0, 2.0 * D, 2.0 * D),
        D,
    );
    let block = lattice([5; 3], buried - Vector3::repeat(2.0 * D), D);
    boundary.extend(block.iter().copied());
    boundary.extend(block.iter().map(|p| p + Vector3::repeat(0.5 * D)));
    let f = Fixture::new(
        &[centre, far, near_wall, buried],
        &solid,
        &boundary,
        PHI0,
        8,
        false,
    );
    let phi = &f.fields.porosity;
    eprintln!(
        "porosity: centre {}, far {}, wall {}, buried {}",
        phi[0], phi[1], phi[2], phi[3]
    );
    assert!(
        (phi[0] - PHI0).abs() < 0.03,
        "inside the solid: φ = {}",
        phi[0]
    );
    assert_eq!(phi[1], 1.0);
    assert!(
        phi[2] < 0.9 && phi[2] > 0.3,
        "next to a wall: φ = {}",
        phi[2]
    );
    assert_eq!(phi[3], POROSITY_FLOOR, "overfull boundary");
    for s in f.particles.solid_range() {
        assert_eq!(phi[s], 1.0);
    }
    // A solid of rest porosity φ⁰ leaves that fraction to the fluid.
    let denser = Fixture::new(&[centre], &solid, &[], 0.2, 8, false);
    assert!((denser.fields.porosity[0] - 0.2).abs() < 0.03);
}

#[test]
fn saturation_is_zero_when_dry_rises_with_fluid_and_caps_at_one() {
    let solid = lattice([5; 3], Vector3::zeros(), D);
    let dry = Fixture::new(&[], &solid, &[], PHI0, 9, false);
    assert!(dry.fields.saturation.iter().all(|&s| s == 0.0));
    // Far fluid does not wet it.
    let apart = Fixture::new(&[Vector3::repeat(1.0)], &solid, &[], PHI0, 9, false);
    assert_eq!(apart.fields.saturation[0], 0.0, "fluid particles get 0");
    assert!(apart.fields.saturation[1..].iter().all(|&s| s == 0.0));

    // A sparse fluid lattice (1/8 of the particle density) inside: partly wet.
    let sparse_fluid = lattice([3; 3], Vector3::repeat(0.5 * D), 2.0 * D);
    let sparse = Fixture::new(&sparse_fluid, &solid, &[], PHI0, 9, false);
    // More fluid: every second of the full lattice.
    let mut more_fluid = sparse_fluid.clone();
    more_fluid.extend(lattice([2; 3], Vector3::repeat(1.5 * D), 2.0 * D));
    let more = Fixture::new(&more_fluid, &solid, &[], PHI0, 9, false);
    // Overfull: the full lattice overlapping the whole cube.
    let full_fluid = lattice([6; 3], Vector3::repeat(-0.5 * D), D);
    let full = Fixture::new(&full_fluid, &solid, &[], PHI0, 9, false);

    let centre = |f: &Fixture| f.particles.n_fluid + 62; // lattice point (2, 2, 2)
    let s_sparse = sparse.fields.saturation[centre(&sparse)];
    let s_more = more.fields.saturation[centre(&more)];
    eprintln!("saturation at the centre: sparse {s_sparse}, more {s_more}");
    assert!(
        s_sparse > 0.1 && s_sparse < 0.4,
        "1/8 of the fluid: S = {s_sparse}"
    );
    assert!(
        s_more > s_sparse && s_more < 1.0,
        "S = {s_more} after adding fluid"
    );
    for k in 0..solid.len() {
        let (a, b) = (
            sparse.fields.saturation[sparse.particles.n_fluid + k],
            more.fields.saturation[more.particles.n_fluid + k],
        );
        assert!((0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b));
        assert!(b >= a, "saturation fell when fluid was added");
    }
    assert_eq!(full.fields.saturation[centre(&full)], 1.0, "pores overfull");
    for f in [&sparse, &more, &full] {
        assert!(f.fields.saturation[..f.particles.n_fluid]
            .iter()
            .all(|&s| s == 0.0));
        assert!(f.fields.saturation.iter().all(|s| (0.0..=1.0).contains(s)));
    }

    // A zero-porosity solid: saturated once any fluid is near.
    let closed = Fixture::new(&[Vector3::repeat(-0.5 * D)], &solid, &[], 0.0, 9, false);
    let nf = closed.particles.n_fluid;
    assert_eq!(
        closed.fields.saturation[nf], 1.0,
        "corner particle next to the fluid"
    );
    assert_eq!(closed.fields.saturation[nf + 124], 0.0, "far corner");
}

/// A porous cube immersed in a larger fluid lattice (pores filled), with
/// `p̃ = pressure(depth)` below the fluid surface.
fn immersed(pressure: impl Fn(f64) -> f64) -> Fixture {
    let solid = lattice([4; 3], Vector3::zeros(), D);
    let fluid = lattice([12; 3], Vector3::repeat(-3.5 * D), D);
    let top = fluid.iter().map(|p| p.y).fold(f64::MIN, f64::max) + 0.5 * D;
    let mut f = Fixture::new(&fluid, &solid, &[], PHI0, 10, false);
    for i in f.particles.fluid_range() {
        f.particles.dynamic.pressure[i] = pressure(top - f.particles.dynamic.position[i].y);
    }
    f
}

#[test]
fn buoyancy_of_an_immersed_solid_points_up() {
    let g = 9.81;
    // Hydrostatic: p = ρ⁰ g depth, p̃ = p/(ρ⁰ ρ̂²) = g depth at ρ̂ = 1.
    let f = immersed(|depth| g * depth);
    let terms = porous_terms(&f.ctx());
    // A known force: no block of the terms is buoyancy.
    assert!(terms.blocks().iter().all(|b| b.name() != "buoyancy"));
    let buoyancy = terms
        .forces()
        .iter()
        .find(|b| b.name() == "buoyancy")
        .expect("buoyancy force");
    let b = force(buoyancy.as_ref(), f.n());
    let nf = f.particles.n_fluid;
    assert!(
        b[..nf].iter().all(|x| *x == Vector3::zeros()),
        "fluid rows get nothing"
    );
    let lift = total(&b[nf..]);
    // Archimedes for the solid phase: (1 - φ⁰) V_solid ρ⁰_f g.
    let expected = (1.0 - PHI0) * f.particles.n_solid() as f64 * v0() * RHO_F * g;
    eprintln!(
        "buoyancy: lift {} N, Archimedes (solid phase) {expected} N",
        lift.y
    );
    assert!(lift.y > 0.0);
    assert!(
        (lift.y - expected).abs() < 0.05 * expected,
        "lift {} vs {expected}",
        lift.y
    );
    assert!(
        lift.x.abs() < 1e-6 * lift.y && lift.z.abs() < 1e-6 * lift.y,
        "lift {lift}"
    );
    // Each solid particle is pushed up.
    for (s, bs) in b.iter().enumerate().skip(nf) {
        assert!(bs.y > 0.0, "solid {s}: {bs}");
    }
}

#[test]
fn buoyancy_is_zero_without_pressure() {
    let f = immersed(|_| 0.0);
    let buoyancy = buoyancy_force(&f.ctx()).expect("fluid and solid");
    assert_eq!(magnitude(&force(buoyancy.as_ref(), f.n())), 0.0);
    // A uniform pressure in the filled pores gives no force (no gradient).
    let g = immersed(|_| 5.0);
    let b = force(buoyancy_force(&g.ctx()).unwrap().as_ref(), g.n());
    let hydrostatic = (1.0 - PHI0) * g.particles.n_solid() as f64 * v0() * RHO_F * 5.0 / D;
    assert!(
        magnitude(&b) < 1e-9 * hydrostatic,
        "|b| = {}",
        magnitude(&b)
    );
}

#[test]
fn blocks_a_scene_does_not_need_are_not_built() {
    let f = Fixture::overlap(11, 3, 5, false);
    let names = |settings: &Settings, porous: Option<&PorousFields>| -> Vec<&'static str> {
        porous_terms(&f.ctx_with(settings, porous)).names()
    };
    let all = f.settings.clone();
    let no_drag = with(&all, &DRAG, 0.0);
    let no_capillary = with(&all, &ADHESION, 0.0);
    let neither = with(&no_drag, &ADHESION, 0.0);
    assert_eq!(names(&all, Some(&f.fields)), ["drag+capillary", "buoyancy"]);
    assert_eq!(names(&no_drag, Some(&f.fields)), ["capillary", "buoyancy"]);
    assert_eq!(names(&no_capillary, Some(&f.fields)), ["drag", "buoyancy"]);
    assert_eq!(names(&neither, Some(&f.fields)), ["buoyancy"]);
    assert_eq!(
        names(&all, None),
        ["buoyancy"],
        "drag and capillary need the porous fields"
    );
    assert!(drag_block(&f.ctx_with(&no_drag, Some(&f.fields))).is_none());
    assert!(capillary_block(&f.ctx_with(&no_capillary, Some(&f.fields))).is_none());
    assert_eq!(drag_block(&f.ctx()).unwrap().name(), "drag");
    assert_eq!(capillary_block(&f.ctx()).unwrap().name(), "capillary");
    let separate: Vec<_> = separate_coupling_blocks(&f.ctx())
        .iter()
        .map(|b| b.name())
        .collect();
    assert_eq!(separate, ["drag", "capillary"]);
    let only: Vec<_> = separate_coupling_blocks(&f.ctx_with(&no_drag, Some(&f.fields)))
        .iter()
        .map(|b| b.name())
        .collect();
    assert_eq!(only, ["capillary"]);
    assert!(separate_coupling_blocks(&f.ctx_with(&neither, Some(&f.fields))).is_empty());
    assert_eq!(
        coupling_blocks(&f.ctx_with(&neither, Some(&f.fields))).len(),
        0
    );

    // No solids, or no fluid: nothing at all.
    let fluid_only = Fixture::new(
        &lattice([3; 3], Vector3::zeros(), D),
        &[],
        &[],
        PHI0,
        12,
        false,
    );
    assert!(porous_terms(&fluid_only.ctx()).is_empty());
    assert!(!needs_coupling(&fluid_only.ctx()) && !needs_buoyancy(&fluid_only.ctx()));
    assert!(!needs_porous_fields(&fluid_only.particles));
    assert!(fluid_only.fields.saturation.iter().all(|&s| s == 0.0));
    let solid_only = Fixture::new(
        &[],
        &lattice([3; 3], Vector3::zeros(), D),
        &[],
        PHI0,
        12,
        false,
    );
    assert!(porous_terms(&solid_only.ctx()).is_empty());
    assert!(buoyancy_force(&solid_only.ctx()).is_none());
    assert!(!needs_coupling(&solid_only.ctx()) && !needs_buoyancy(&solid_only.ctx()));
    assert!(needs_coupling(&f.ctx()) && needs_buoyancy(&f.ctx()));
    assert!(needs_porous_fields(&f.particles));
}

/// Porosity and saturation against the formulas summed over every particle
/// of the scene (no neighbour lists), at random normalised densities:
/// `φ_i = 1 - Σ_s (1-φ⁰) V⁰ W_is - Σ_b V_b W_ib` (clamped to
/// `[POROSITY_FLOOR, 1]`) and `S_s = min(1, Σ_j V⁰ W_sj / (φ⁰ N_s))`,
/// `N_s = V⁰ W_0/ρ̂_s + Σ_{t≠s} V⁰ W_st/ρ̂_t`.
#[test]
fn porosity_and_saturation_are_the_sums_over_all_particles() {
    // A solid inside a larger fluid blob (soaked), and a small fluid blob
    // inside a larger solid (partly saturated at the blob's rim).
    let (mut low_porosity, mut partly_saturated) = (0, 0);
    let solid = lattice([6; 3], Vector3::zeros(), D);
    let mut fluid = lattice([3; 3], Vector3::repeat(1.75 * D), D);
    jitter(&mut fluid, 14, 0.2 * D);
    for f in [
        Fixture::overlap(13, 4, 6, true),
        Fixture::new(&fluid, &solid, &[], PHI0, 14, true),
    ] {
        let (l, p) = check_porous_fields(&f);
        low_porosity += l;
        partly_saturated += p;
    }
    // The scenes exercise both formulas away from their clamps.
    assert!(low_porosity > 0);
    assert!(partly_saturated > 0);
}

/// Asserts the fields of `f` against the sums; returns the number of
/// fluid particles with `φ < 0.8` and of solids with `0 < S < 1`.
fn check_porous_fields(f: &Fixture) -> (usize, usize) {
    let fields = porous_fields_for(&f.ctx());
    let set = &f.particles.dynamic;
    let boundary = &f.particles.boundary;
    let nf = f.particles.n_fluid;
    let n = f.particles.n_dynamic();
    let w = |a: Vector3<f64>, b: Vector3<f64>| f.kernel.w_vec(&(a - b));
    for i in 0..nf {
        let solid: f64 = (nf..n)
            .map(|s| (1.0 - PHI0) * v0() * w(set.position[i], set.position[s]))
            .sum();
        let wall: f64 = (0..boundary.position.len())
            .map(|b| boundary.volume[b] * w(set.position[i], boundary.position[b]))
            .sum();
        let expected = (1.0 - solid - wall).clamp(POROSITY_FLOOR, 1.0);
        approx::assert_relative_eq!(fields.porosity[i], expected, max_relative = 1e-12);
        assert_eq!(fields.saturation[i], 0.0, "fluid {i} has no saturation");
    }
    let mut partly_saturated = 0;
    for s in nf..n {
        let fluid: f64 = (0..nf)
            .map(|j| v0() * w(set.position[s], set.position[j]))
            .sum();
        let norm: f64 = v0() * f.kernel.w0() / f.density_hat[s]
            + (nf..n)
                .filter(|&t| t != s)
                .map(|t| v0() * w(set.position[s], set.position[t]) / f.density_hat[t])
                .sum::<f64>();
        let expected = (fluid / (PHI0 * norm)).min(1.0);
        approx::assert_relative_eq!(
            fields.saturation[s],
            expected,
            max_relative = 1e-12,
            epsilon = 1e-15
        );
        assert_eq!(fields.porosity[s], 1.0, "solid {s} has no porosity");
        if expected > 0.0 && expected < 1.0 {
            partly_saturated += 1;
        }
    }
    let low_porosity = fields.porosity[..nf].iter().filter(|&&p| p < 0.8).count();
    (low_porosity, partly_saturated)
}

/// Timing on ~140K particles (run with `--release --ignored --nocapture`).
#[test]
#[ignore]
fn timing_at_scale() {
    use sph_core::neighbors::UniformGrid;
    use std::time::Instant;
    let fluid_at = lattice([48; 3], Vector3::zeros(), D);
    let solid_at = lattice([30; 3], Vector3::repeat(9.5 * D), D);
    let materials = materials(PHI0);
    let mut fluid = ParticleSet::default();
    for p in &fluid_at {
        fluid.push(0, 0, *p, RHO_F * v0());
    }
    let mut solid = ParticleSet::default();
    for p in &solid_at {
        solid.push(1, 1, *p, RHO_S * v0());
    }
    let mut particles = ParticleSystem::new(fluid, solid, BoundarySet::default());
    particles.dynamic.velocity = random_vectors(1, particles.n_dynamic());
    particles.dynamic.pressure = (0..particles.n_dynamic())
        .map(|k| k as f64 * 1e-5)
        .collect();
    let kernel = CubicKernel::for_particle_radius(R);
    let mut search = UniformGrid::default();
    let neighborhoods = Neighborhoods::find(&particles, kernel.h(), &mut search, None);
    let density_hat = vec![1.0; particles.n_dynamic()];
    let settings = coupling_settings(1.0, 500.0, 0.5);
    let time = |label: &str, f: &mut dyn FnMut()| {
        let start = Instant::now();
        let reps = 10;
        for _ in 0..reps {
            f();
        }
        eprintln!(
            "{label}: {:.3} ms",
            start.elapsed().as_secs_f64() * 1e3 / reps as f64
        );
    };
    let mut fields = PorousFields::default();
    time("porous_fields", &mut || {
        porous_fields_into(
            &particles,
            &neighborhoods,
            kernel,
            v0(),
            &materials,
            &density_hat,
            &mut fields,
        )
    });
    let ctx = StepContext {
        particles: &particles,
        neighborhoods: &neighborhoods,
        density_hat: &density_hat,
        kernel,
        volume0: v0(),
        materials: &materials,
        settings: &settings,
        dt: DT,
        porous: Some(&fields),
    };
    let mut pairs = FluidSolidPairs::default();
    time("FluidSolidPairs::new", &mut || {
        pairs = FluidSolidPairs::from_context(&ctx)
    });
    eprintln!(
        "{} fluid, {} solid, {} fluid-solid pairs",
        particles.n_fluid,
        particles.n_solid(),
        pairs.len()
    );
    time("CouplingBlock::drag", &mut || {
        drop(CouplingBlock::drag(&ctx, &fields, &pairs))
    });
    time("CouplingBlock::capillary", &mut || {
        drop(CouplingBlock::capillary(&ctx, &fields, &pairs))
    });
    time("BuoyancyForce::new", &mut || drop(BuoyancyForce::new(&ctx)));
    time("CouplingBlock::fused", &mut || {
        drop(CouplingBlock::fused(&ctx, &fields, &pairs))
    });
    time("porous_terms (fused + buoyancy)", &mut || {
        drop(porous_terms(&ctx))
    });
    let mut blocks = separate_coupling_blocks(&ctx);
    blocks.extend(coupling_blocks(&ctx));
    let v = particles.dynamic.velocity.clone();
    let mut out = vec![Vector3::zeros(); v.len()];
    for b in &blocks {
        time(&format!("{} add_product", b.name()), &mut || {
            b.add_product(&v, &mut out)
        });
    }
}

/// The model of Ren et al. 2021 (docs/ren2021.md), REN2021 step 6: inside a
/// solid block with a linear pore pressure `p = G·x`, the Darcy velocity
/// of an interior particle is `-κ/(μ φ⁰) G` (the SPH gradient on the
/// lattice, within 10 %).
#[test]
fn ren2021_darcy_velocity_follows_the_pore_pressure_gradient() {
    use sph_porous::ren2021::{Ren2021Forces, Ren2021State};
    let solid = lattice([9; 3], Vector3::zeros(), D);
    let mut f = Fixture::new(&[], &solid, &[], PHI0, 3, false);
    let mut state = Ren2021State::new(&mut f.particles);
    let g = Vector3::new(2.0e5, -1.0e5, 0.5e5);
    state.pore_pressure = solid.iter().map(|x| g.dot(x)).collect();
    let ctx = f.ctx();
    let forces = Ren2021Forces::new(&ctx, &state);
    let p = &sph_porous::ren2021::Ren2021Params::from_params(&ctx.settings.params);
    let expected = -g * (p.permeability / (p.fluid_viscosity * PHI0));
    let centre = 4 * 81 + 4 * 9 + 4;
    let got = forces.darcy_velocity()[centre];
    assert!(
        (got - expected).norm() <= 0.1 * expected.norm(),
        "{got:?} against {expected:?}"
    );
    // No fluid, no deformation coupling: no force.
    assert!(forces.forces().iter().all(|f| f.norm() == 0.0));
}

/// REN2021 step 7: a partly absorbed fluid particle inside a solid moving at
/// `u` with no pore pressure gets the drag `m β (u - v_f)/Δt` (the porous
/// velocity is the solid's), a free one none, and the solid no reaction.
#[test]
fn ren2021_drag_pulls_absorbed_fluid_toward_the_porous_velocity() {
    use sph_porous::ren2021::{Ren2021Forces, Ren2021State};
    let solid = lattice([5; 3], Vector3::zeros(), D);
    let fluid = vec![
        Vector3::repeat(2.0 * D + 0.5 * R),
        Vector3::repeat(2.0 * D - 0.5 * R),
    ];
    let mut f = Fixture::new(&fluid, &solid, &[], PHI0, 4, false);
    let u = Vector3::new(0.3, -0.1, 0.2);
    for v in &mut f.particles.dynamic.velocity[2..] {
        *v = u;
    }
    let mut state = Ren2021State::new(&mut f.particles);
    state.absorbed[0] = 0.4;
    f.particles.dynamic.free_fraction[0] = 0.6;
    let ctx = f.ctx();
    let forces = Ren2021Forces::new(&ctx, &state);
    let set = &f.particles.dynamic;
    let expected = (u - set.velocity[0]) * (set.mass[0] * 0.4 / DT);
    let got = forces.forces()[0];
    assert!(
        (got - expected).norm() <= 1e-12 * expected.norm(),
        "{got:?} against {expected:?}"
    );
    assert_eq!(forces.forces()[1], Vector3::zeros(), "a free particle");
    assert!(forces.forces()[2..].iter().all(|f| f.norm() == 0.0));
}
