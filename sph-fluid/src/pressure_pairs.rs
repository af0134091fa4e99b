//! The pressure solve's per-pair data (docs/model.md §4): for every pair a
//! particle sees (a fluid row all its list neighbours, a solid row its
//! solid ones, `f(s,i) = 0`: a suffix of its sorted list row, so no index
//! array of its own) the scaled gradient `g_ij = f(i,j) V⁰ ∇W_ij`, so that
//! the iterations never evaluate the kernel; and per particle the
//! boundary's sums `Σ_b V_b ∇W_ib` and `Σ_b V_b v_b·∇W_ib`. The gradient is
//! kept as the scalar `s_ij` with `g_ij = s_ij (x_i - x_j)` (the kernel's
//! gradient is radial): 4 bytes per pair instead of 24, the direction taken
//! from the positions, which the passes read for neighbours whose data they
//! read anyway. The back factor `f(j,i) ρ⁰_j/ρ⁰_i` depends only on the two
//! particles' materials, phases and objects, so the one pass that needs it
//! looks it up ([`PressurePairs::back_factor`]) instead of storing it.
//!
//! Built by [`PairArrays::fill`], either with the densities in one walk
//! (one kernel evaluation per pair for both) or by a walk of its own, into
//! arrays that outlive the step: a [`PairData`] kept from the last step
//! (cleared and refilled, grown only when a step has more pairs), or the
//! per-particle arrays on the scratch stack beside the pressure solve's
//! vectors, where that memory is free while the solve runs.

use crate::density::{row_boundary, row_pairs, seen_neighbors, DensityParams};
use rayon::prelude::*;
use sph_core::neighborhoods::Neighborhoods;
use sph_core::neighbors::NeighborList;
use sph_core::pair_chunk::PairChunk;
use sph_core::particles::ParticleSystem;
use sph_core::Vector3;
use std::mem::MaybeUninit;

/// The arrays of the pressure pair data, owned, without the neighbour list
/// they index. A pair with `f(i,j) = 0` (a fully porous material) keeps a
/// zero gradient, which adds nothing to any sum.
#[derive(Clone, Debug, Default)]
pub struct PairData {
    /// Start of row `i`'s pairs in `scale` (`n + 1` entries).
    pub(crate) offsets: Vec<u32>,
    /// `s_ij = f(i,j) V⁰ W'(r_ij)/r_ij` per pair, in single precision: the
    /// pressure iterations stream these every pass (memory-bound), and
    /// their relative rounding (6e-8) is far below the 5e-4 density
    /// tolerance.
    pub(crate) scale: Vec<f32>,
    /// `Σ_b V_b ∇W_ib` per dynamic particle.
    pub(crate) boundary_grad: Vec<Vector3<f64>>,
    /// `Σ_b V_b v_b·∇W_ib` per dynamic particle (zero for static boundaries).
    pub(crate) boundary_flux: Vec<f64>,
}

/// The arrays of the pressure pair data as slices, wherever they are held:
/// in a [`PairData`], or the per-particle ones on a scratch stack beside a
/// vector of the scales ([`PairArrays::fill`]).
#[derive(Clone, Copy, Debug)]
pub struct PairSlices<'n> {
    /// Start of row `i`'s pairs in `scale` (`n + 1` entries).
    pub offsets: &'n [u32],
    /// `s_ij` per pair.
    pub scale: &'n [f32],
    /// `Σ_b V_b ∇W_ib` per dynamic particle.
    pub boundary_grad: &'n [Vector3<f64>],
    /// `Σ_b V_b v_b·∇W_ib` per dynamic particle.
    pub boundary_flux: &'n [f64],
}

/// Per-pair data of one pressure solve: the arrays of [`PairData`] with
/// the step's neighbour list among dynamic particles, whose rows' suffixes
/// its pairs are, and the factors it was filled with.
#[derive(Clone, Copy, Debug)]
pub struct PressurePairs<'n> {
    pub(crate) neighbors: &'n NeighborList,
    pub(crate) data: PairSlices<'n>,
    pub(crate) params: &'n DensityParams,
}

impl<'n> PressurePairs<'n> {
    /// `data` as filled from `neighborhoods` with `params` ([`PairData::fill`]).
    pub fn new(
        neighborhoods: &'n Neighborhoods,
        data: &'n PairData,
        params: &'n DensityParams,
    ) -> Self {
        Self::from_slices(neighborhoods, data.slices(), params)
    }

    /// Arrays filled from `neighborhoods` with `params` ([`PairArrays::fill`]).
    pub fn from_slices(
        neighborhoods: &'n Neighborhoods,
        data: PairSlices<'n>,
        params: &'n DensityParams,
    ) -> Self {
        let rows = neighborhoods.dynamic.rows();
        assert_eq!(data.offsets.len(), rows + 1);
        assert_eq!(data.scale.len(), data.offsets[rows] as usize);
        assert_eq!(data.boundary_grad.len(), rows);
        assert_eq!(data.boundary_flux.len(), rows);
        Self {
            neighbors: &neighborhoods.dynamic,
            data,
            params,
        }
    }

    /// Row `i`'s neighbours with their gradient scales `s_ij`: the one
    /// place the solve's passes read the pair data (the iterations' pair
    /// sums take it as it is, to hold a pair in vector registers,
    /// `sph_core::lanes`).
    #[inline]
    pub fn row(&self, i: usize) -> (&'n [u32], &'n [f32]) {
        let data = self.data;
        let pairs = data.offsets[i] as usize..data.offsets[i + 1] as usize;
        let row = self.neighbors.row(i);
        let neighbors = &row[row.len() - pairs.len()..];
        (neighbors, &data.scale[pairs])
    }

    /// The back factor `f(j,i) ρ⁰_j/ρ⁰_i` of pair `(i, j)`
    /// ([`DensityParams::pair_factors`]).
    #[inline]
    pub fn back_factor(&self, particles: &ParticleSystem, i: usize, j: usize) -> f64 {
        self.params.pair_factors(particles, i, j).1
    }

    /// `Σ_b V_b ∇W_ib` of row `i`.
    #[inline]
    pub fn boundary_grad(&self, i: usize) -> Vector3<f64> {
        self.data.boundary_grad[i]
    }

    /// `Σ_b V_b v_b·∇W_ib` of row `i`.
    #[inline]
    pub fn boundary_flux(&self, i: usize) -> f64 {
        self.data.boundary_flux[i]
    }

    /// Row `i`'s pairs as `(j, x_i - x_j, s_ij)` at `position` (the
    /// step's), with `f(i,j) V⁰ ∇W_ij = s_ij (x_i - x_j)`, from
    /// [`PressurePairs::row`] (each pass applies `s_ij` where it costs the
    /// fewest products).
    #[inline]
    pub fn terms<'a>(
        &'a self,
        i: usize,
        position: &'a [Vector3<f64>],
    ) -> impl Iterator<Item = (usize, Vector3<f64>, f64)> + 'a {
        let (neighbors, scales) = self.row(i);
        let xi = position[i];
        neighbors.iter().zip(scales).map(move |(&j, &s)| {
            let j = j as usize;
            (j, xi - position[j], f64::from(s))
        })
    }

    /// Bytes of pair data `neighborhoods` would give at most (every list
    /// pair seen).
    pub fn bytes_at_most(neighborhoods: &Neighborhoods) -> usize {
        let rows = neighborhoods.dynamic.rows();
        neighborhoods.dynamic.pairs() * std::mem::size_of::<f32>()
            + rows * (std::mem::size_of::<Vector3<f64>>() + std::mem::size_of::<f64>())
    }
}

impl PairData {
    /// The pair data of `neighborhoods` at the current positions, and the
    /// densities (as [`crate::density::densities`]) into `density_hat` if
    /// given ([`PairArrays::fill`]), in the arrays kept from the last call.
    pub fn fill(
        &mut self,
        particles: &ParticleSystem,
        neighborhoods: &Neighborhoods,
        params: &DensityParams,
        density_hat: Option<&mut [f64]>,
    ) {
        let n = particles.n_dynamic();
        self.offsets.clear();
        self.offsets.resize(n + 1, 0);
        self.boundary_grad.clear();
        self.boundary_grad.resize(n, Vector3::zeros());
        self.boundary_flux.clear();
        self.boundary_flux.resize(n, 0.0);
        let mut arrays = PairArrays {
            offsets: &mut self.offsets,
            boundary_grad: &mut self.boundary_grad,
            boundary_flux: &mut self.boundary_flux,
        };
        let pairs = arrays.count_pairs(particles, neighborhoods);
        self.scale.clear();
        self.scale.reserve(pairs);
        let room = &mut self.scale.spare_capacity_mut()[..pairs];
        arrays.fill(particles, neighborhoods, params, density_hat, room);
        // SAFETY: `fill` wrote every one of the `pairs` slots.
        unsafe {
            self.scale.set_len(pairs);
        }
    }

    /// The arrays as slices.
    pub fn slices(&self) -> PairSlices<'_> {
        PairSlices {
            offsets: &self.offsets,
            scale: &self.scale,
            boundary_grad: &self.boundary_grad,
            boundary_flux: &self.boundary_flux,
        }
    }
}

/// Where [`PairArrays::fill`] writes the pressure pair data's
/// per-particle arrays: slices of `n + 1` and `n` entries (a
/// [`PairData`]'s, or taken from a scratch stack that the pressure solve's
/// vectors leave room on). The scales go to room of their own, one slot
/// per pair ([`PairArrays::count_pairs`]).
pub struct PairArrays<'a> {
    pub offsets: &'a mut [u32],
    pub boundary_grad: &'a mut [Vector3<f64>],
    pub boundary_flux: &'a mut [f64],
}

impl PairArrays<'_> {
    /// The row offsets of the pair data of `neighborhoods`; returns the
    /// number of pairs, the slots [`PairArrays::fill`] needs for the scales.
    pub fn count_pairs(
        &mut self,
        particles: &ParticleSystem,
        neighborhoods: &Neighborhoods,
    ) -> usize {
        let n = particles.n_dynamic();
        assert_eq!(self.offsets.len(), n + 1);
        let counts = (0..n).map(|i| seen_neighbors(particles, neighborhoods, i).len() as u32);
        let mut total = 0u32;
        self.offsets[0] = 0;
        for (offset, count) in self.offsets[1..].iter_mut().zip(counts) {
            total += count;
            *offset = total;
        }
        total as usize
    }

    /// The pair data of `neighborhoods` at the current positions, with the
    /// offsets of [`PairArrays::count_pairs`] and the scales into `scale`
    /// (every slot written), and the densities (as
    /// [`crate::density::densities`]) into `density_hat` if given, from one
    /// walk over the rows in parallel over chunks, every row's pairs written
    /// straight into their place (no chunk buffers, no copy, no zero fill of
    /// the scales).
    pub fn fill(
        self,
        particles: &ParticleSystem,
        neighborhoods: &Neighborhoods,
        params: &DensityParams,
        density_hat: Option<&mut [f64]>,
        scale: &mut [MaybeUninit<f32>],
    ) {
        let n = particles.n_dynamic();
        assert_eq!(self.offsets.len(), n + 1);
        assert_eq!(self.boundary_grad.len(), n);
        assert_eq!(self.boundary_flux.len(), n);
        let offsets = &*self.offsets;
        let pairs = offsets[n] as usize;
        assert_eq!(scale.len(), pairs, "one scale slot per pair");
        {
            let mut tasks = Vec::with_capacity(n.div_ceil(ROWS_PER_CHUNK));
            let mut rest = RowsOut {
                rows: 0..n,
                first_pair: 0,
                density: density_hat,
                boundary_grad: self.boundary_grad,
                boundary_flux: self.boundary_flux,
                scale,
            };
            while !rest.rows.is_empty() {
                let rows = ROWS_PER_CHUNK.min(rest.rows.len());
                let end = rest.rows.start + rows;
                let pairs = (offsets[end] - offsets[rest.rows.start]) as usize;
                let (head, tail) = rest.split(rows, pairs);
                tasks.push(head);
                rest = tail;
            }
            tasks.into_par_iter().for_each(|mut task| {
                let mut chunk = PairChunk::default();
                for i in task.rows.clone() {
                    let local = i - task.rows.start;
                    let pairs = offsets[i] as usize - task.first_pair
                        ..offsets[i + 1] as usize - task.first_pair;
                    let scales = &mut task.scale[pairs];
                    let rho = row_pairs(
                        particles,
                        neighborhoods,
                        params,
                        i,
                        &mut chunk,
                        |k, f, c| {
                            scales[k].write((c * (f * params.volume0)) as f32);
                        },
                    );
                    let density;
                    (
                        density,
                        task.boundary_grad[local],
                        task.boundary_flux[local],
                    ) = row_boundary(particles, neighborhoods, params, i, rho, &mut chunk);
                    if let Some(out) = &mut task.density {
                        out[local] = density;
                    }
                }
            });
        }
        // Every slot is written: the rows' pair ranges `offsets[i]..offsets[i
        // + 1]` cover `0..pairs` without overlap, and `row_pairs` visits every
        // pair of its row (its seen neighbours and its range have the same
        // length).
    }
}

/// Rows handled by one parallel task.
const ROWS_PER_CHUNK: usize = 512;

/// The output slices of a run of rows, whose pairs start at flat index
/// `first_pair`.
struct RowsOut<'a> {
    rows: std::ops::Range<usize>,
    first_pair: usize,
    density: Option<&'a mut [f64]>,
    boundary_grad: &'a mut [Vector3<f64>],
    boundary_flux: &'a mut [f64],
    scale: &'a mut [MaybeUninit<f32>],
}

impl<'a> RowsOut<'a> {
    /// The first `rows` rows (with their `pairs` pairs) and the rest.
    fn split(self, rows: usize, pairs: usize) -> (Self, Self) {
        let (density, density_rest) = match self.density {
            Some(density) => {
                let (head, tail) = density.split_at_mut(rows);
                (Some(head), Some(tail))
            }
            None => (None, None),
        };
        let (boundary_grad, boundary_grad_rest) = self.boundary_grad.split_at_mut(rows);
        let (boundary_flux, boundary_flux_rest) = self.boundary_flux.split_at_mut(rows);
        let (scale, scale_rest) = self.scale.split_at_mut(pairs);
        let middle = self.rows.start + rows;
        (
            RowsOut {
                rows: self.rows.start..middle,
                first_pair: self.first_pair,
                density,
                boundary_grad,
                boundary_flux,
                scale,
            },
            RowsOut {
                rows: middle..self.rows.end,
                first_pair: self.first_pair + pairs,
                density: density_rest,
                boundary_grad: boundary_grad_rest,
                boundary_flux: boundary_flux_rest,
                scale: scale_rest,
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::density::densities;
    use crate::density::tests::overlapping_phases;

    /// Every row's pairs are, in order, its list neighbours with `f(i,j) > 0`
    /// plus the zero-factor ones a fluid row keeps, with exactly the gradient
    /// of [`DensityParams::pair_factors`] and its back factor, and its boundary
    /// sums are the direct sums; both walks give the same pairs, and the one
    /// with densities the same densities as [`densities`].
    #[test]
    fn pairs_are_the_seen_neighbours_with_their_factors_in_both_walks() {
        let (particles, neighborhoods, params) = overlapping_phases();
        let kernel = params.kernel;
        let mut alone = PairData::default();
        alone.fill(&particles, &neighborhoods, &params, None);
        let pairs = PressurePairs::new(&neighborhoods, &alone, &params);
        // Refilled arrays (from data of another size) are those of a first fill.
        let mut held = PairData::default();
        held.fill(&particles, &neighborhoods, &params, None);
        held.scale.truncate(3);
        let mut density_hat = vec![0.0; particles.n_dynamic()];
        held.fill(&particles, &neighborhoods, &params, Some(&mut density_hat));
        assert_eq!(density_hat, densities(&particles, &neighborhoods, &params));
        assert_eq!((&alone.offsets, &alone.scale), (&held.offsets, &held.scale));
        assert_eq!(
            (&alone.boundary_grad, &alone.boundary_flux),
            (&held.boundary_grad, &held.boundary_flux)
        );
        assert!(alone.scale.len() * 4 <= PressurePairs::bytes_at_most(&neighborhoods));
        let set = &particles.dynamic;
        let boundary = &particles.boundary;
        let nf = particles.n_fluid;
        let mut moving_boundary_rows = 0;
        let (mut fluid_pairs, mut zero_pairs, mut solid_pairs) = (0, 0, 0);
        for i in 0..particles.n_dynamic() {
            let (neighbors, scales) = pairs.row(i);
            let expected: Vec<u32> = neighborhoods
                .dynamic
                .row(i)
                .iter()
                .copied()
                .filter(|&j| i < nf || j as usize >= nf)
                .collect();
            assert_eq!(neighbors, &expected[..], "row {i}");
            for (&j, &s) in neighbors.iter().zip(scales) {
                let j = j as usize;
                let (f, expected_back) = params.pair_factors(&particles, i, j);
                let x = set.position[i] - set.position[j];
                // s x_ij is f V⁰ ∇W_ij to single precision.
                let expected_grad = kernel.grad(&x) * (f * params.volume0);
                let grad = x * f64::from(s);
                assert!(
                    (grad - expected_grad).norm() <= 1e-7 * expected_grad.norm(),
                    "pair ({i}, {j})"
                );
                assert!(f == 0.0 || grad.norm() > 0.0, "pair ({i}, {j})");
                assert_eq!(
                    pairs.back_factor(&particles, i, j),
                    expected_back,
                    "pair ({i}, {j})"
                );
                match (i < nf, f > 0.0) {
                    (true, true) => fluid_pairs += 1,
                    (true, false) => zero_pairs += 1,
                    (false, _) => {
                        assert!(f > 0.0);
                        solid_pairs += 1
                    }
                }
            }
            // The passes' view: the same pairs, directions and factors.
            let terms: Vec<_> = pairs.terms(i, &set.position).collect();
            assert_eq!(terms.len(), neighbors.len());
            for (&(j, x, s), (&expected_j, &expected_s)) in
                terms.iter().zip(neighbors.iter().zip(scales))
            {
                assert_eq!(j, expected_j as usize);
                assert_eq!(x, set.position[i] - set.position[j]);
                assert_eq!(s, f64::from(expected_s));
            }
            let (mut grad_sum, mut flux) = (Vector3::zeros(), 0.0);
            for &b in neighborhoods.boundary.row(i) {
                let b = b as usize;
                let g = kernel.grad(&(set.position[i] - boundary.position[b])) * boundary.volume[b];
                grad_sum += g;
                flux += boundary.velocity[b].dot(&g);
            }
            let scale = grad_sum.norm() + 1.0;
            assert!(
                (pairs.boundary_grad(i) - grad_sum).norm() <= 1e-12 * scale,
                "row {i}"
            );
            assert!(
                (pairs.boundary_flux(i) - flux).abs() <= 1e-12 * scale,
                "row {i}"
            );
            moving_boundary_rows += usize::from(flux != 0.0);
        }
        // Every kind of pair occurs: seen, fully porous (kept at zero), and
        // solid-solid within and across objects; rows see the moving floor.
        assert!(fluid_pairs > 0 && zero_pairs > 0 && solid_pairs > 0);
        assert!(moving_boundary_rows > 0);
    }
}
