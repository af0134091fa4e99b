//! The explicit `Standard viscosity` term that the reference scenes give
//! their solids (docs/model.md §3): the kernel form of the viscosity blocks,
//! between particles of the same material and with boundaries, applied after
//! the non-pressure solve as `v ← v + Δt f(v) / m`. It damps the solids.

use crate::viscosity::{viscous_forces, Weiler2018};
use rayon::prelude::*;
use sph_core::context::StepContext;
use sph_core::material::{Material, Materials};
use sph_core::Vector3;

/// The explicit viscosity of the solid materials that ask for it: their
/// kinematic viscosities among themselves and against boundaries.
pub struct ExplicitViscosity {
    nu: Vec<f64>,
    nu_b: Vec<f64>,
}

impl ExplicitViscosity {
    /// None when no solid material has an explicit viscosity.
    pub fn new(materials: &Materials) -> Option<Self> {
        let params = |m: &Material| m.solid_params().and_then(|s| s.explicit_viscosity);
        let nu: Vec<f64> = materials
            .iter()
            .map(|m| params(m).map_or(0.0, |e| e.viscosity))
            .collect();
        let nu_b: Vec<f64> = materials
            .iter()
            .map(|m| params(m).map_or(0.0, |e| e.boundary_viscosity))
            .collect();
        let any = nu.iter().chain(&nu_b).any(|&nu| nu > 0.0);
        any.then_some(Self { nu, nu_b })
    }

    /// The velocity change `Δt f(v) / m` of every solid particle (index in
    /// the solids), at the dynamic velocities of `ctx` (after the
    /// non-pressure solve); zero for fixed particles. The force is streamed
    /// from the neighbourhoods: applied once, it is not worth storing.
    pub fn velocity_change(&self, ctx: &StepContext) -> Vec<Vector3<f64>> {
        let set = &ctx.particles.dynamic;
        let rows = ctx.particles.solid_range();
        let first = rows.start;
        let mut change =
            viscous_forces::<Weiler2018>(ctx, rows, &self.nu, &self.nu_b, &set.velocity);
        let dt = ctx.dt;
        change.par_iter_mut().enumerate().for_each(|(k, dv)| {
            let i = first + k;
            *dv = if set.fixed[i] {
                Vector3::zeros()
            } else {
                *dv * (dt / set.mass[i])
            };
        });
        change
    }
}
