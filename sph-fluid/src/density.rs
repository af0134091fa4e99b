//! Normalised densities with overlapping phases (MODEL.md §2) and the
//! per-pair data the pressure solve reuses.
//!
//! `ρ̂_i = c_i V⁰ W_0 + Σ_j f(i,j) V⁰ W_ij + Σ_b V_b W_ib`. One walk over the
//! neighbourhoods computes the densities and stores, for every pair a
//! particle sees (all of a fluid particle's, a solid's solid neighbours),
//! the scaled gradient `f(i,j) V⁰ ∇W_ij` and the back factor
//! `f(j,i) ρ⁰_j / ρ⁰_i`, so that the pressure iterations never evaluate the
//! kernel again.

use rayon::prelude::*;
use sph_core::kernel::CubicKernel;
use sph_core::material::{Materials, VolumeFactors};
use sph_core::neighborhoods::Neighborhoods;
use sph_core::neighbors::{offsets_of, NeighborList};
use sph_core::particles::ParticleSystem;
use sph_core::Vector3;
use std::mem::MaybeUninit;

/// What the density walk needs besides the particles.
#[derive(Clone, Debug)]
pub struct DensityParams {
    pub kernel: CubicKernel,
    /// Sampling volume `V⁰ = (2r)³`.
    pub volume0: f64,
    pub factors: VolumeFactors,
    /// `ρ⁰_b/ρ⁰_a` at `a · materials + b`: a table lookup instead of a
    /// division per pair.
    density_ratio: Vec<f64>,
    materials: usize,
}

impl DensityParams {
    pub fn new(kernel: CubicKernel, particle_radius: f64, materials: &Materials) -> Self {
        Self {
            kernel,
            volume0: (2.0 * particle_radius).powi(3),
            factors: materials.volume_factors(),
            density_ratio: materials
                .iter()
                .flat_map(|a| materials.iter().map(move |b| b.density0 / a.density0))
                .collect(),
            materials: materials.len(),
        }
    }

    /// `f(i,j)` and `f(j,i) ρ⁰_j/ρ⁰_i` for dynamic particles `i`, `j` (MODEL.md §2).
    #[inline]
    pub fn pair_factors(&self, particles: &ParticleSystem, i: usize, j: usize) -> (f64, f64) {
        let set = &particles.dynamic;
        let (mi, mj) = (set.material[i], set.material[j]);
        let nf = particles.n_fluid;
        let ratio = self.density_ratio[mi as usize * self.materials + mj as usize];
        match (i < nf, j < nf) {
            (true, true) => (1.0, ratio),
            (true, false) => (self.factors.fluid_sees(mj), 0.0),
            (false, true) => (
                self.factors.solid_sees_fluid(),
                self.factors.fluid_sees(mi) * ratio,
            ),
            (false, false) => {
                let same = set.object[i] == set.object[j];
                (
                    self.factors.solid_sees_solid(mi, same),
                    self.factors.solid_sees_solid(mj, same) * ratio,
                )
            }
        }
    }
}

/// Densities of one step and the pair data for the pressure solve.
///
/// The pairs are those of the step's dynamic neighbour list (whose rows are
/// sorted ascending, fluid before solid, [`NeighborList`]): a fluid row keeps
/// all its neighbours, a solid row its solid ones (a solid does not see
/// fluid, `f(s,i) = 0`), so a row's pairs are a suffix of its list row and
/// need no index array of their own. A pair with `f(i,j) = 0` (a fully
/// porous material) keeps a zero gradient and back factor, which add
/// nothing to any sum.
#[derive(Clone, Debug)]
pub struct DensityPairs<'n> {
    /// `ρ̂_i` per dynamic particle.
    pub density_hat: Vec<f64>,
    /// The step's neighbour list among dynamic particles.
    pub(crate) neighbors: &'n NeighborList,
    /// Start of row `i`'s pairs in `grad` and `back` (`n + 1` entries).
    pub(crate) offsets: Vec<u32>,
    /// `f(i,j) V⁰ ∇W_ij` per pair, in single precision: the pressure
    /// iterations stream these every pass (memory-bound), and their relative
    /// rounding (6e-8) is far below the 5e-4 density tolerance.
    pub(crate) grad: Vec<Vector3<f32>>,
    /// `f(j,i) ρ⁰_j/ρ⁰_i` per pair (single precision, as `grad`).
    pub(crate) back: Vec<f32>,
    /// `Σ_b V_b ∇W_ib` per dynamic particle.
    pub boundary_grad: Vec<Vector3<f64>>,
    /// `Σ_b V_b v_b·∇W_ib` per dynamic particle (zero for static boundaries).
    pub boundary_flux: Vec<f64>,
}

impl<'n> DensityPairs<'n> {
    /// Row `i`'s neighbours with their `f(i,j) V⁰ ∇W_ij` and back factors.
    #[inline]
    pub fn row(&self, i: usize) -> (&[u32], &[Vector3<f32>], &[f32]) {
        let pairs = self.offsets[i] as usize..self.offsets[i + 1] as usize;
        let row = self.neighbors.row(i);
        let neighbors = &row[row.len() - pairs.len()..];
        (neighbors, &self.grad[pairs.clone()], &self.back[pairs])
    }

    /// One fused walk over `neighborhoods` (MODEL.md §2), in parallel over
    /// chunks of rows, writing every row's values straight into its place
    /// in the final arrays (no chunk buffers and no copy). Each row's pair
    /// count is its list row's length less, for a solid row, its fluid
    /// neighbours: found by bisection in the sorted row.
    pub fn compute(
        particles: &ParticleSystem,
        neighborhoods: &'n Neighborhoods,
        params: &DensityParams,
    ) -> Self {
        let n = particles.n_dynamic();
        let dynamic = &neighborhoods.dynamic;
        let offsets =
            offsets_of((0..n).map(|i| seen_neighbors(particles, neighborhoods, i).len() as u32));
        let pairs = offsets[n] as usize;
        let mut out = DensityPairs {
            density_hat: vec![0.0; n],
            neighbors: dynamic,
            offsets: Vec::new(),
            // Filled below, every pair exactly once (no zeroing pass).
            grad: Vec::with_capacity(pairs),
            back: Vec::with_capacity(pairs),
            boundary_grad: vec![Vector3::zeros(); n],
            boundary_flux: vec![0.0; n],
        };
        {
            // Disjoint slices of the outputs, one set per chunk of rows.
            let mut tasks = Vec::with_capacity(n.div_ceil(ROWS_PER_CHUNK));
            let mut rest = RowsOut {
                first_row: 0,
                first_pair: 0,
                density: &mut out.density_hat,
                boundary_grad: &mut out.boundary_grad,
                boundary_flux: &mut out.boundary_flux,
                grad: &mut out.grad.spare_capacity_mut()[..pairs],
                back: &mut out.back.spare_capacity_mut()[..pairs],
            };
            while !rest.density.is_empty() {
                let rows = ROWS_PER_CHUNK.min(rest.density.len());
                let end = rest.first_row + rows;
                let pairs = (offsets[end] - offsets[rest.first_row]) as usize;
                let (head, tail) = rest.split(rows, pairs);
                tasks.push(head);
                rest = tail;
            }
            tasks.into_par_iter().for_each(|mut task| {
                for i in task.first_row..task.first_row + task.density.len() {
                    walk_row(particles, neighborhoods, params, i, &offsets, &mut task);
                }
            });
        }
        // SAFETY: the rows' pair ranges `offsets[i]..offsets[i + 1]` cover
        // `0..pairs` without overlap, and `walk_row` wrote every pair of
        // its row (its seen neighbours and its range have the same length).
        unsafe {
            out.grad.set_len(pairs);
            out.back.set_len(pairs);
        }
        out.offsets = offsets;
        out
    }
}

/// The neighbours row `i` sees (`f(i,j)` stored, MODEL.md §2): all of a
/// fluid particle's, a solid's solid ones (a solid does not see fluid,
/// `f(s,i) = 0`), which its ascending row lists last.
#[inline]
fn seen_neighbors<'a>(
    particles: &ParticleSystem,
    neighborhoods: &'a Neighborhoods,
    i: usize,
) -> &'a [u32] {
    let nf = particles.n_fluid;
    if i < nf {
        neighborhoods.dynamic.row(i)
    } else {
        neighborhoods.split_row(i, nf).1
    }
}

/// Rows handled by one parallel task.
const ROWS_PER_CHUNK: usize = 512;

/// The output slices of a run of rows starting at `first_row`, whose pairs
/// start at flat index `first_pair`.
struct RowsOut<'a> {
    first_row: usize,
    first_pair: usize,
    density: &'a mut [f64],
    boundary_grad: &'a mut [Vector3<f64>],
    boundary_flux: &'a mut [f64],
    grad: &'a mut [MaybeUninit<Vector3<f32>>],
    back: &'a mut [MaybeUninit<f32>],
}

impl<'a> RowsOut<'a> {
    /// The first `rows` rows (with their `pairs` pairs) and the rest.
    fn split(self, rows: usize, pairs: usize) -> (Self, Self) {
        let (density, density_rest) = self.density.split_at_mut(rows);
        let (boundary_grad, boundary_grad_rest) = self.boundary_grad.split_at_mut(rows);
        let (boundary_flux, boundary_flux_rest) = self.boundary_flux.split_at_mut(rows);
        let (grad, grad_rest) = self.grad.split_at_mut(pairs);
        let (back, back_rest) = self.back.split_at_mut(pairs);
        (
            RowsOut {
                first_row: self.first_row,
                first_pair: self.first_pair,
                density,
                boundary_grad,
                boundary_flux,
                grad,
                back,
            },
            RowsOut {
                first_row: self.first_row + rows,
                first_pair: self.first_pair + pairs,
                density: density_rest,
                boundary_grad: boundary_grad_rest,
                boundary_flux: boundary_flux_rest,
                grad: grad_rest,
                back: back_rest,
            },
        )
    }
}

/// The density and pair data of row `i`, written into `out` (the row's
/// pairs at `offsets[i]..`: the suffix of its list row that it sees).
fn walk_row(
    particles: &ParticleSystem,
    neighborhoods: &Neighborhoods,
    params: &DensityParams,
    i: usize,
    offsets: &[u32],
    out: &mut RowsOut,
) {
    let set = &particles.dynamic;
    let boundary = &particles.boundary;
    let kernel = params.kernel;
    let v0 = params.volume0;
    let xi = set.position[i];
    let c_i = if i < particles.n_fluid {
        1.0
    } else {
        params.factors.self_factor(set.material[i])
    };
    let mut rho = c_i * v0 * kernel.w0();
    let pairs = offsets[i] as usize - out.first_pair..offsets[i + 1] as usize - out.first_pair;
    let seen = seen_neighbors(particles, neighborhoods, i);
    debug_assert_eq!(seen.len(), pairs.len());
    let grads = &mut out.grad[pairs.clone()];
    let backs = &mut out.back[pairs];
    for ((&j, g), b) in seen.iter().zip(grads).zip(backs) {
        let j = j as usize;
        let (f, back) = params.pair_factors(particles, i, j);
        let (w, grad) = kernel.w_and_grad(&(xi - set.position[j]));
        rho += f * v0 * w;
        g.write((grad * (f * v0)).cast::<f32>());
        b.write(back as f32);
    }
    let mut gb = Vector3::zeros();
    let mut flux = 0.0;
    for &b in neighborhoods.boundary.row(i) {
        let b = b as usize;
        let (w, grad) = kernel.w_and_grad(&(xi - boundary.position[b]));
        rho += boundary.volume[b] * w;
        let g = grad * boundary.volume[b];
        gb += g;
        flux += boundary.velocity[b].dot(&g);
    }
    let local = i - out.first_row;
    out.density[local] = rho;
    out.boundary_grad[local] = gb;
    out.boundary_flux[local] = flux;
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_core::material::{Material, MaterialKind, SolidParams};
    use sph_core::neighbors::BruteForce;
    use sph_core::particles::{BoundarySet, ParticleSet};

    /// Fluid overlapping two touching solid objects, one of a material
    /// with compressible pores and one fully porous (`f = 0` for fluid
    /// seeing it), on a floor: every row's pairs are, in order, its list
    /// neighbours with `f(i,j) > 0` plus the zero-factor ones a fluid row
    /// keeps, with exactly the gradient and back factor of
    /// [`DensityParams::pair_factors`], and the densities are the direct sums.
    #[test]
    fn pairs_are_the_seen_neighbours_with_their_factors_and_densities_the_direct_sums() {
        let r = 0.05;
        let solid = |porosity: f64, compressible: bool| Material {
            name: format!("solid {porosity}"),
            density0: 500.0,
            kind: MaterialKind::PorousSolid(SolidParams {
                porosity,
                compressible,
                ..Default::default()
            }),
        };
        let materials = Materials::new(vec![
            Material::fluid("water", 1000.0, 0.0),
            solid(0.4, true),
            solid(1.0, false),
        ]);
        let mut fluid = ParticleSet::default();
        let mut solids = ParticleSet::default();
        let lattice = |i: usize, j: usize, k: usize| {
            Vector3::new(i as f64, j as f64 + 1.0, k as f64) * 2.0 * r
        };
        for (i, j, k) in
            (0..6).flat_map(|i| (0..4).flat_map(move |j| (0..4).map(move |k| (i, j, k))))
        {
            // Fluid offset by half a spacing, through both objects.
            fluid.push(0, 0, lattice(i, j, k) + Vector3::repeat(r), 1.0);
            let (material, object) = if i < 3 { (1, 1) } else { (2, 2) };
            solids.push(material, object, lattice(i, j, k), 1.0);
        }
        let mut boundary = BoundarySet::default();
        for (i, k) in (0..6).flat_map(|i| (0..4).map(move |k| (i, k))) {
            boundary
                .position
                .push(lattice(i, 0, k) - Vector3::new(0.0, 2.0 * r, 0.0));
            boundary.velocity.push(Vector3::new(0.1, 0.0, 0.0));
            boundary.volume.push((2.0 * r).powi(3));
            boundary.body.push(0);
        }
        let particles = ParticleSystem::new(fluid, solids, boundary);
        let kernel = CubicKernel::for_particle_radius(r);
        let mut search = BruteForce::default();
        let mut boundary_search = BruteForce::default();
        sph_core::neighbors::NeighborSearch::build(
            &mut boundary_search,
            &particles.boundary.position,
            kernel.h(),
        );
        let neighborhoods =
            Neighborhoods::find(&particles, kernel.h(), &mut search, Some(&boundary_search));
        let params = DensityParams::new(kernel, r, &materials);
        let pairs = DensityPairs::compute(&particles, &neighborhoods, &params);

        let set = &particles.dynamic;
        let nf = particles.n_fluid;
        let (mut fluid_pairs, mut zero_pairs, mut solid_pairs) = (0, 0, 0);
        for i in 0..particles.n_dynamic() {
            let (neighbors, grads, backs) = pairs.row(i);
            let expected: Vec<u32> = neighborhoods
                .dynamic
                .row(i)
                .iter()
                .copied()
                .filter(|&j| i < nf || j as usize >= nf)
                .collect();
            assert_eq!(neighbors, &expected[..], "row {i}");
            let c_i = if i < nf {
                1.0
            } else {
                params.factors.self_factor(set.material[i])
            };
            let mut rho = c_i * params.volume0 * kernel.w0();
            for ((&j, g), &back) in neighbors.iter().zip(grads).zip(backs) {
                let j = j as usize;
                let (f, expected_back) = params.pair_factors(&particles, i, j);
                let x = set.position[i] - set.position[j];
                let expected_grad = (kernel.grad(&x) * (f * params.volume0)).cast::<f32>();
                assert_eq!(*g, expected_grad, "pair ({i}, {j})");
                assert_eq!(back, expected_back as f32, "pair ({i}, {j})");
                rho += f * params.volume0 * kernel.w_vec(&x);
                match (i < nf, f > 0.0) {
                    (true, true) => fluid_pairs += 1,
                    (true, false) => zero_pairs += 1,
                    (false, _) => {
                        assert!(f > 0.0);
                        solid_pairs += 1
                    }
                }
            }
            for &b in neighborhoods.boundary.row(i) {
                let b = b as usize;
                rho += particles.boundary.volume[b]
                    * kernel.w_vec(&(set.position[i] - particles.boundary.position[b]));
            }
            assert!(
                (pairs.density_hat[i] - rho).abs() <= 1e-12 * rho,
                "ρ̂_{i} = {} vs {rho}",
                pairs.density_hat[i]
            );
        }
        // Every kind of pair occurs: seen, fully porous (kept at zero), and
        // solid-solid within and across objects.
        assert!(fluid_pairs > 0 && zero_pairs > 0 && solid_pairs > 0);
    }
}
