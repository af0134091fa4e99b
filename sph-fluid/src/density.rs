//! Normalised densities with overlapping phases (MODEL.md §2) and the
//! per-pair data the pressure solve reuses.
//!
//! `ρ̂_i = c_i V⁰ W_0 + Σ_j f(i,j) V⁰ W_ij + Σ_b V_b W_ib`. One walk over the
//! neighbourhoods computes the densities and stores, for every pair with
//! `f(i,j) > 0`, the scaled gradient `f(i,j) V⁰ ∇W_ij` and the back factor
//! `f(j,i) ρ⁰_j / ρ⁰_i`, so that the pressure iterations never evaluate the
//! kernel again.

use rayon::prelude::*;
use sph_core::kernel::CubicKernel;
use sph_core::material::{Materials, VolumeFactors};
use sph_core::neighborhoods::Neighborhoods;
use sph_core::neighbors::NeighborList;
use sph_core::particles::ParticleSystem;
use sph_core::Vector3;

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
#[derive(Clone, Debug, Default)]
pub struct DensityPairs {
    /// `ρ̂_i` per dynamic particle.
    pub density_hat: Vec<f64>,
    /// Pairs `(i, j)` with `f(i,j) > 0`.
    pub list: NeighborList,
    /// `f(i,j) V⁰ ∇W_ij` per pair of `list`, in single precision: the
    /// pressure iterations stream these every pass (memory-bound), and their
    /// relative rounding (6e-8) is far below the 5e-4 density tolerance.
    pub grad: Vec<Vector3<f32>>,
    /// `f(j,i) ρ⁰_j/ρ⁰_i` per pair of `list` (single precision, as `grad`).
    pub back: Vec<f32>,
    /// `Σ_b V_b ∇W_ib` per dynamic particle.
    pub boundary_grad: Vec<Vector3<f64>>,
    /// `Σ_b V_b v_b·∇W_ib` per dynamic particle (zero for static boundaries).
    pub boundary_flux: Vec<f64>,
}

impl DensityPairs {
    /// Row `i`'s neighbours with their `f(i,j) V⁰ ∇W_ij` and back factors.
    #[inline]
    pub fn row(&self, i: usize) -> (&[u32], &[Vector3<f32>], &[f32]) {
        let neighbors = self.list.row(i);
        let pairs = self.list.row_start(i)..self.list.row_start(i) + neighbors.len();
        (neighbors, &self.grad[pairs.clone()], &self.back[pairs])
    }

    /// One fused walk over `neighborhoods` (MODEL.md §2), in parallel over
    /// chunks of rows. A first, cheap pass counts each row's pairs with
    /// `f(i,j) > 0` (no kernel evaluation), so that the walk writes every
    /// row's values straight into its place in the final arrays: no chunk
    /// buffers and no copy.
    pub fn compute(
        particles: &ParticleSystem,
        neighborhoods: &Neighborhoods,
        params: &DensityParams,
    ) -> Self {
        let n = particles.n_dynamic();
        let dynamic = &neighborhoods.dynamic;
        let counts: Vec<u32> = (0..n)
            .into_par_iter()
            .map(|i| {
                let seen = |&&j: &&u32| params.pair_factors(particles, i, j as usize).0 > 0.0;
                dynamic.row(i).iter().filter(seen).count() as u32
            })
            .collect();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        let mut total = 0u32;
        for c in &counts {
            total += c;
            offsets.push(total);
        }
        drop(counts);
        let pairs = total as usize;
        let mut out = DensityPairs {
            density_hat: vec![0.0; n],
            list: NeighborList::empty(0),
            grad: vec![Vector3::zeros(); pairs],
            back: vec![0.0; pairs],
            boundary_grad: vec![Vector3::zeros(); n],
            boundary_flux: vec![0.0; n],
        };
        let mut neighbors = vec![0u32; pairs];
        {
            // Disjoint slices of the outputs, one set per chunk of rows.
            let mut tasks = Vec::with_capacity(n.div_ceil(ROWS_PER_CHUNK));
            let mut rest = RowsOut {
                first_row: 0,
                first_pair: 0,
                density: &mut out.density_hat,
                boundary_grad: &mut out.boundary_grad,
                boundary_flux: &mut out.boundary_flux,
                neighbors: &mut neighbors,
                grad: &mut out.grad,
                back: &mut out.back,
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
        out.list = NeighborList::from_parts(offsets, neighbors);
        out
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
    neighbors: &'a mut [u32],
    grad: &'a mut [Vector3<f32>],
    back: &'a mut [f32],
}

impl<'a> RowsOut<'a> {
    /// The first `rows` rows (with their `pairs` pairs) and the rest.
    fn split(self, rows: usize, pairs: usize) -> (Self, Self) {
        let (density, density_rest) = self.density.split_at_mut(rows);
        let (boundary_grad, boundary_grad_rest) = self.boundary_grad.split_at_mut(rows);
        let (boundary_flux, boundary_flux_rest) = self.boundary_flux.split_at_mut(rows);
        let (neighbors, neighbors_rest) = self.neighbors.split_at_mut(pairs);
        let (grad, grad_rest) = self.grad.split_at_mut(pairs);
        let (back, back_rest) = self.back.split_at_mut(pairs);
        (
            RowsOut {
                first_row: self.first_row,
                first_pair: self.first_pair,
                density,
                boundary_grad,
                boundary_flux,
                neighbors,
                grad,
                back,
            },
            RowsOut {
                first_row: self.first_row + rows,
                first_pair: self.first_pair + pairs,
                density: density_rest,
                boundary_grad: boundary_grad_rest,
                boundary_flux: boundary_flux_rest,
                neighbors: neighbors_rest,
                grad: grad_rest,
                back: back_rest,
            },
        )
    }
}

/// The density and pair data of row `i`, written into `out` (the row's
/// pairs at `offsets[i]..`, as counted by the same `f(i,j) > 0` test).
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
    let mut p = offsets[i] as usize - out.first_pair;
    for &j in neighborhoods.dynamic.row(i) {
        let j = j as usize;
        let (f, back) = params.pair_factors(particles, i, j);
        if f <= 0.0 {
            continue;
        }
        let (w, grad) = kernel.w_and_grad(&(xi - set.position[j]));
        rho += f * v0 * w;
        out.neighbors[p] = j as u32;
        out.grad[p] = (grad * (f * v0)).cast::<f32>();
        out.back[p] = back as f32;
        p += 1;
    }
    debug_assert_eq!(p + out.first_pair, offsets[i + 1] as usize);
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
