//! The explicit `Standard viscosity` term that the reference scenes give
//! their solids (MODEL.md §3): the kernel form of the viscosity blocks,
//! between particles of the same material and with boundaries, applied after
//! the non-pressure solve as `v ← v + Δt f(v) / m`. It damps the solids.

use crate::viscosity::viscous_blocks;
use rayon::prelude::*;
use sph_core::block::Block;
use sph_core::context::StepContext;
use sph_core::Vector3;

/// The explicit viscosity of the solid materials that ask for it.
pub struct ExplicitViscosity {
    blocks: Vec<Box<dyn Block>>,
}

impl ExplicitViscosity {
    /// None when no solid material has an explicit viscosity.
    pub fn new(ctx: &StepContext) -> Option<Self> {
        let materials = ctx.materials;
        let params =
            |m: &sph_core::material::Material| m.solid_params().and_then(|s| s.explicit_viscosity);
        let nu: Vec<f64> = materials
            .iter()
            .map(|m| params(m).map_or(0.0, |e| e.viscosity))
            .collect();
        let nu_b: Vec<f64> = materials
            .iter()
            .map(|m| params(m).map_or(0.0, |e| e.boundary_viscosity))
            .collect();
        let blocks = viscous_blocks(ctx, ctx.particles.solid_range(), &nu, &nu_b);
        (!blocks.is_empty()).then_some(Self { blocks })
    }

    /// `v ← v + Δt (A v + b) / m` for the affected rows; fixed particles keep their velocity.
    pub fn apply(&self, velocity: &mut [Vector3<f64>], mass: &[f64], fixed: &[bool], dt: f64) {
        let mut force = vec![Vector3::zeros(); velocity.len()];
        for b in &self.blocks {
            b.add_product(velocity, &mut force);
            b.add_rhs(&mut force);
        }
        velocity.par_iter_mut().enumerate().for_each(|(k, v)| {
            if !fixed[k] {
                *v += force[k] * (dt / mass[k]);
            }
        });
    }
}
