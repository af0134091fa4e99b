//! The fluid-solid pair coupling that drag and capillary action share
//! (docs/model.md §3, "Porous coupling"; supplement Eq. 5-6: `A^por = A^cap +
//! A^drag` fills the fluid-solid off-diagonal blocks, their negative sums
//! the diagonal), and the fused block used when a scene has both.
//!
//! Each pair `(i, s)` gets one coefficient `K_is = Δt c_is I + a_is x_is x_isᵀ`
//! (capillary `c_is`, drag `a_is`; either may be absent), computed once in
//! fluid-row order and gathered for the solid rows (see [`FluidSolidPairs`]).
//! The capillary right-hand side `∓ c_is x_is` is summed from the same
//! numbers. One [`CouplingBlock`] holds drag, capillary action or both;
//! the fused one is exactly the sum of the other two, with half their
//! storage and one pass over the pairs per product instead of two.

use crate::capillary::CapillaryTerm;
use crate::drag::DragTerm;
use crate::pairs::FluidSolidPairs;
use rayon::prelude::*;
use sph_core::block::{Block, BlockEntry, MemStack, PairCoefficient, PairRows, PairScale};
use sph_core::context::{PorousFields, StepContext};
use sph_core::{Matrix3, Vector3};

/// Both rows of a fluid-solid pair coupling and its right-hand side.
pub(crate) struct CouplingRows {
    pub(crate) fluid: PairRows<'static>,
    pub(crate) solid: PairRows<'static>,
    /// `b_i` per fluid particle (empty without capillary action).
    fluid_rhs: Vec<Vector3<f64>>,
    /// `b_s` per solid particle (empty without capillary action).
    solid_rhs: Vec<Vector3<f64>>,
}

impl CouplingRows {
    pub(crate) fn build(
        ctx: &StepContext,
        pairs: &FluidSolidPairs,
        drag: Option<&DragTerm>,
        capillary: Option<&CapillaryTerm>,
    ) -> Self {
        let set = &ctx.particles.dynamic;
        // `iso` holds `c_is` (the right-hand side's factor) until scaled by Δt.
        let mut coefficients = pairs.map_pairs(|i, s| {
            let x = set.position[i] - set.position[s];
            PairCoefficient {
                iso: capillary.map_or(0.0, |c| c.strength(i, s, &x)),
                aniso: drag.map_or(0.0, |d| d.aniso(i, s, &x)),
                x,
            }
        });
        let (mut fluid_rhs, mut solid_rhs) = (Vec::new(), Vec::new());
        if capillary.is_some() {
            fluid_rhs = pairs.fluid_row_sums(|p| -coefficients[p].x * coefficients[p].iso);
            solid_rhs = pairs.solid_row_sums(|p| coefficients[p].x * coefficients[p].iso);
            let dt = ctx.dt;
            coefficients.par_iter_mut().for_each(|k| k.iso *= dt);
        }
        let scales = coefficients
            .par_iter()
            .map(|k| PairScale {
                iso: k.iso,
                aniso: k.aniso,
            })
            .collect();
        drop(coefficients);
        let (fluid, solid) = pairs.pair_rows(scales, &ctx.neighborhoods.positions);
        Self {
            fluid,
            solid,
            fluid_rhs,
            solid_rhs,
        }
    }

    pub(crate) fn add_product(&self, v: &[Vector3<f64>], out: &mut [Vector3<f64>]) {
        self.fluid.add_product(v, out);
        self.solid.add_product(v, out);
    }

    pub(crate) fn add_rhs(&self, out: &mut [Vector3<f64>]) {
        let add = |out: &mut [Vector3<f64>], rhs: &[Vector3<f64>]| {
            out[..rhs.len()]
                .par_iter_mut()
                .zip(rhs.par_iter())
                .for_each(|(o, b)| *o += b);
        };
        add(&mut out[self.fluid.row_offset..], &self.fluid_rhs);
        add(&mut out[self.solid.row_offset..], &self.solid_rhs);
    }

    pub(crate) fn add_diagonal(&self, out: &mut [Matrix3<f64>]) {
        self.fluid.add_diagonal(out);
        self.solid.add_diagonal(out);
    }

    pub(crate) fn add_entries(&self, out: &mut Vec<BlockEntry>) {
        self.fluid.add_entries(out);
        self.solid.add_entries(out);
    }

    pub(crate) fn memory_bytes(&self) -> usize {
        self.fluid.memory_bytes()
            + self.solid.memory_bytes()
            + (self.fluid_rhs.capacity() + self.solid_rhs.capacity())
                * std::mem::size_of::<Vector3<f64>>()
    }
}

/// A fluid-solid pair coupling block: drag (`"drag"`), capillary action
/// (`"capillary"`), or both in one (`"drag+capillary"`, `K_is = Δt c_is I +
/// a_is x_is x_isᵀ` per pair and the capillary right-hand side, exactly the
/// sum of the other two).
pub struct CouplingBlock {
    name: &'static str,
    rows: CouplingRows,
}

impl CouplingBlock {
    /// Drag with the scene's `μ_por` ([`crate::DRAG`]) over `pairs`.
    pub fn drag(ctx: &StepContext, fields: &PorousFields, pairs: &FluidSolidPairs) -> Self {
        let drag = DragTerm::new(ctx, fields);
        Self::build("drag", ctx, pairs, Some(&drag), None)
    }

    /// Capillary action with the scene's `C` ([`crate::ADHESION`]) and `η`
    /// ([`crate::ADHESION_FALLOFF`]) at this step's `Δt`, over `pairs`.
    pub fn capillary(ctx: &StepContext, fields: &PorousFields, pairs: &FluidSolidPairs) -> Self {
        let capillary = CapillaryTerm::new(ctx, fields);
        Self::build("capillary", ctx, pairs, None, Some(&capillary))
    }

    /// Drag and capillary action in one block over `pairs`.
    pub fn fused(ctx: &StepContext, fields: &PorousFields, pairs: &FluidSolidPairs) -> Self {
        let drag = DragTerm::new(ctx, fields);
        let capillary = CapillaryTerm::new(ctx, fields);
        Self::build("drag+capillary", ctx, pairs, Some(&drag), Some(&capillary))
    }

    fn build(
        name: &'static str,
        ctx: &StepContext,
        pairs: &FluidSolidPairs,
        drag: Option<&DragTerm>,
        capillary: Option<&CapillaryTerm>,
    ) -> Self {
        Self {
            name,
            rows: CouplingRows::build(ctx, pairs, drag, capillary),
        }
    }

    /// The fluid rows (slots `0..n_fluid`) and the solid rows of `A`.
    pub fn rows(&self) -> (&PairRows<'static>, &PairRows<'static>) {
        (&self.rows.fluid, &self.rows.solid)
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.rows.memory_bytes()
    }
}

impl Block for CouplingBlock {
    fn name(&self) -> &'static str {
        self.name
    }

    fn add_product_in(&self, v: &[Vector3<f64>], out: &mut [Vector3<f64>], _: &mut MemStack) {
        self.rows.add_product(v, out);
    }

    fn add_rhs(&self, out: &mut [Vector3<f64>]) {
        self.rows.add_rhs(out);
    }

    fn add_diagonal(&self, out: &mut [Matrix3<f64>]) {
        self.rows.add_diagonal(out);
    }

    fn add_entries(&self, out: &mut Vec<BlockEntry>) {
        self.rows.add_entries(out);
    }
}
