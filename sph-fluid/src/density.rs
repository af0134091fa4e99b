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
use sph_core::neighbors::{concat, NeighborList};
use sph_core::particles::ParticleSystem;
use sph_core::Vector3;

/// What the density walk needs besides the particles.
#[derive(Clone, Debug)]
pub struct DensityParams {
    pub kernel: CubicKernel,
    /// Sampling volume `V⁰ = (2r)³`.
    pub volume0: f64,
    pub factors: VolumeFactors,
    /// Rest density per material.
    pub density0: Vec<f64>,
}

impl DensityParams {
    pub fn new(kernel: CubicKernel, particle_radius: f64, materials: &Materials) -> Self {
        Self {
            kernel,
            volume0: (2.0 * particle_radius).powi(3),
            factors: materials.volume_factors(),
            density0: materials.iter().map(|m| m.density0).collect(),
        }
    }

    /// `f(i,j)` and `f(j,i) ρ⁰_j/ρ⁰_i` for dynamic particles `i`, `j` (MODEL.md §2).
    #[inline]
    pub fn pair_factors(&self, particles: &ParticleSystem, i: usize, j: usize) -> (f64, f64) {
        let set = &particles.dynamic;
        let (mi, mj) = (set.material[i], set.material[j]);
        let nf = particles.n_fluid;
        let ratio = self.density0[mj as usize] / self.density0[mi as usize];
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
    /// One fused walk over `neighborhoods` (MODEL.md §2), in parallel over
    /// chunks of rows that each fill their own buffers (no allocation per
    /// particle), joined in order in parallel.
    pub fn compute(
        particles: &ParticleSystem,
        neighborhoods: &Neighborhoods,
        params: &DensityParams,
    ) -> Self {
        let n = particles.n_dynamic();
        let dynamic = &neighborhoods.dynamic;
        let chunks: Vec<ChunkData> = (0..n.div_ceil(ROWS_PER_CHUNK))
            .into_par_iter()
            .map(|c| {
                let rows = c * ROWS_PER_CHUNK..((c + 1) * ROWS_PER_CHUNK).min(n);
                // At most every pair of the rows is kept: no buffer grows.
                let pairs = dynamic.row_start(rows.end) - dynamic.row_start(rows.start);
                let mut chunk = ChunkData::with_capacity(rows.len(), pairs);
                for i in rows {
                    walk_row(particles, neighborhoods, params, i, &mut chunk);
                }
                chunk
            })
            .collect();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        let mut base = 0u32;
        for chunk in &chunks {
            offsets.extend(chunk.row_ends.iter().map(|e| base + e));
            base += chunk.neighbors.len() as u32;
        }
        DensityPairs {
            density_hat: join(&chunks, |c| &c.density),
            list: NeighborList::from_parts(offsets, join(&chunks, |c| &c.neighbors)),
            grad: join(&chunks, |c| &c.grad),
            back: join(&chunks, |c| &c.back),
            boundary_grad: join(&chunks, |c| &c.boundary_grad),
            boundary_flux: join(&chunks, |c| &c.boundary_flux),
        }
    }
}

/// Rows handled by one parallel task.
const ROWS_PER_CHUNK: usize = 512;

/// The density and pair data of one row, appended to `chunk`.
fn walk_row(
    particles: &ParticleSystem,
    neighborhoods: &Neighborhoods,
    params: &DensityParams,
    i: usize,
    chunk: &mut ChunkData,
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
    for &j in neighborhoods.dynamic.row(i) {
        let j = j as usize;
        let (f, back) = params.pair_factors(particles, i, j);
        if f <= 0.0 {
            continue;
        }
        let (w, grad) = kernel.w_and_grad(&(xi - set.position[j]));
        rho += f * v0 * w;
        chunk.neighbors.push(j as u32);
        chunk.grad.push((grad * (f * v0)).cast::<f32>());
        chunk.back.push(back as f32);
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
    chunk.density.push(rho);
    chunk.boundary_grad.push(gb);
    chunk.boundary_flux.push(flux);
    chunk.row_ends.push(chunk.neighbors.len() as u32);
}

/// Buffers of one chunk of rows.
struct ChunkData {
    density: Vec<f64>,
    boundary_grad: Vec<Vector3<f64>>,
    boundary_flux: Vec<f64>,
    /// End of each row within this chunk's pairs.
    row_ends: Vec<u32>,
    neighbors: Vec<u32>,
    grad: Vec<Vector3<f32>>,
    back: Vec<f32>,
}

/// One buffer of every chunk, concatenated in order.
fn join<T: Copy + Send + Sync>(chunks: &[ChunkData], part: impl Fn(&ChunkData) -> &[T]) -> Vec<T> {
    concat(&chunks.iter().map(part).collect::<Vec<_>>())
}

impl ChunkData {
    fn with_capacity(rows: usize, pairs: usize) -> Self {
        Self {
            density: Vec::with_capacity(rows),
            boundary_grad: Vec::with_capacity(rows),
            boundary_flux: Vec::with_capacity(rows),
            row_ends: Vec::with_capacity(rows),
            neighbors: Vec::with_capacity(pairs),
            grad: Vec::with_capacity(pairs),
            back: Vec::with_capacity(pairs),
        }
    }
}
