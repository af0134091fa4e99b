//! The fluid-solid pairs of one step, shared by the drag and capillary blocks
//! (docs/model.md §3, "Porous coupling": each pair has one coefficient, used with
//! opposite signs on the fluid and the solid row).
//!
//! The pairs are taken once from the fluid rows of the dynamic neighbourhood
//! (the solid tail of each row, [`Neighborhoods::split_row`]) with
//! solid-local column indices, and transposed once, keeping for every pair
//! of a solid row the flat index of the same pair in the fluid rows. Every
//! per-pair value is computed once, in fluid-row order, and gathered for the
//! solid rows: both directions read bitwise identical numbers, so the
//! assembled operator is exactly symmetric and conserves momentum.

use rayon::prelude::*;
use sph_core::block::{PairRows, PairScale};
use sph_core::context::StepContext;
use sph_core::neighborhoods::Neighborhoods;
use sph_core::neighbors::{offsets_of, NeighborList};
use sph_core::particles::ParticleSystem;
use sph_core::Vector3;
use std::sync::Arc;

/// Fluid → solid pairs and their transpose.
#[derive(Clone, Debug, Default)]
pub struct FluidSolidPairs {
    /// Number of fluid particles (slot of the first solid particle).
    pub n_fluid: usize,
    /// Row `i` (fluid particle `i`): its solid neighbours, as solid-local
    /// indices `s - n_fluid`.
    pub fluid_rows: NeighborList,
    /// Row `k` (solid particle `n_fluid + k`): its fluid neighbours.
    pub solid_rows: NeighborList,
    /// For each pair of `solid_rows`, the flat index of the same pair in `fluid_rows`.
    pub source: Vec<u32>,
}

impl FluidSolidPairs {
    /// The pairs of `neighborhoods` between fluid and solid particles.
    pub fn new(particles: &ParticleSystem, neighborhoods: &Neighborhoods) -> Self {
        let nf = particles.n_fluid;
        let ns = particles.n_solid();
        let counts: Vec<u32> = (0..nf)
            .into_par_iter()
            .map(|i| neighborhoods.split_row(i, nf).1.len() as u32)
            .collect();
        let offsets = offsets_of(counts.into_iter());
        let nf32 = nf as u32;
        let indices: Vec<u32> = (0..nf)
            .into_par_iter()
            .flat_map_iter(|i| {
                neighborhoods
                    .split_row(i, nf)
                    .1
                    .iter()
                    .map(move |&s| s - nf32)
            })
            .collect();
        let fluid_rows = NeighborList::from_parts(offsets, indices);
        let (solid_rows, source) = fluid_rows.transpose(ns);
        Self {
            n_fluid: nf,
            fluid_rows,
            solid_rows,
            source,
        }
    }

    /// [`FluidSolidPairs::new`] on a step's context.
    pub fn from_context(ctx: &StepContext) -> Self {
        Self::new(ctx.particles, ctx.neighborhoods)
    }

    /// Number of fluid-solid pairs (each counted once).
    pub fn len(&self) -> usize {
        self.fluid_rows.pairs()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `value(i, s)` for every pair, fluid `i` and solid `s` as dynamic
    /// particle indices, in flat fluid-row order.
    pub fn map_pairs<T: Send>(&self, value: impl Fn(usize, usize) -> T + Sync) -> Vec<T> {
        let nf = self.n_fluid;
        let value = &value;
        (0..self.fluid_rows.rows())
            .into_par_iter()
            .flat_map_iter(|i| {
                self.fluid_rows
                    .row(i)
                    .iter()
                    .map(move |&k| value(i, nf + k as usize))
            })
            .collect()
    }

    /// Per-pair values (fluid-row order) gathered into solid-row order.
    pub fn to_solid_order<T: Copy + Send + Sync>(&self, values: &[T]) -> Vec<T> {
        debug_assert_eq!(values.len(), self.len());
        self.source
            .par_iter()
            .map(|&p| values[p as usize])
            .collect()
    }

    /// The fluid rows (slots `0..n_fluid`, columns the solid slots) and the
    /// solid rows (slots `n_fluid..`, columns the fluid slots) of a pair
    /// coupling with one coefficient per pair (fluid-row order).
    /// `positions` are the dynamic particles' (the directions `x_is`), by
    /// slot, shared by both directions.
    pub fn pair_rows(
        &self,
        scales: Vec<PairScale>,
        positions: &Arc<[Vector3<f64>]>,
    ) -> (PairRows<'static>, PairRows<'static>) {
        assert_eq!(scales.len(), self.len());
        let (fluid, solid) = (0..self.n_fluid, self.n_fluid..positions.len());
        let solid_rows = PairRows::from_shared(
            solid.clone(),
            fluid.clone(),
            self.solid_rows.clone(),
            self.to_solid_order(&scales),
            Arc::clone(positions),
        );
        let fluid_rows = PairRows::from_shared(
            fluid,
            solid,
            self.fluid_rows.clone(),
            scales,
            Arc::clone(positions),
        );
        (fluid_rows, solid_rows)
    }

    /// `Σ_{pairs p of fluid row i} term(p)` per fluid particle (`p` a flat
    /// fluid-row pair index).
    pub fn fluid_row_sums(&self, term: impl Fn(usize) -> Vector3<f64> + Sync) -> Vec<Vector3<f64>> {
        let list = &self.fluid_rows;
        (0..list.rows())
            .into_par_iter()
            .map(|i| (list.row_start(i)..list.row_start(i + 1)).map(&term).sum())
            .collect()
    }

    /// `Σ_{pairs p of solid row k} term(p)` per solid particle, `p` the flat
    /// *fluid-row* index of the pair (so values computed in fluid-row order
    /// are read directly).
    pub fn solid_row_sums(&self, term: impl Fn(usize) -> Vector3<f64> + Sync) -> Vec<Vector3<f64>> {
        let list = &self.solid_rows;
        (0..list.rows())
            .into_par_iter()
            .map(|k| {
                self.source[list.row_start(k)..list.row_start(k + 1)]
                    .iter()
                    .map(|&p| term(p as usize))
                    .sum()
            })
            .collect()
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.fluid_rows.memory_bytes()
            + self.solid_rows.memory_bytes()
            + self.source.capacity() * std::mem::size_of::<u32>()
    }
}
