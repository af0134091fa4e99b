//! REN2021 steps 6, 7 and 9 and the Biot stress: the model's explicit
//! forces of a step, from the start-of-step state, as one known force
//! (a right-hand side of the non-pressure solves).

use super::{Ren2021Params, Ren2021State};
use rayon::prelude::*;
use sph_core::block::KnownForce;
use sph_core::context::StepContext;
use sph_core::Vector3;

/// The explicit forces of the model per dynamic particle (N): on fluid
/// particles the drag toward the porous velocity (step 7) and the
/// capillary attraction (step 9), on solid particles the Biot stress's
/// `- b α_B ∇p`. The drag has no reaction on the solid, as in the original.
pub struct Ren2021Forces {
    force: Vec<Vector3<f64>>,
    /// The Darcy velocity per solid particle (step 6), for diagnostics.
    darcy: Vec<Vector3<f64>>,
}

impl Ren2021Forces {
    pub fn new(ctx: &StepContext, state: &Ren2021State) -> Self {
        let particles = ctx.particles;
        let set = &particles.dynamic;
        let nf = particles.n_fluid;
        let p = &Ren2021Params::from_params(&ctx.settings.params);
        let (kernel, v0) = (ctx.kernel, ctx.volume0);
        let x = &set.position;
        let pressure = &state.pore_pressure;
        let fluid_density = ctx
            .materials
            .iter()
            .find(|m| m.is_fluid())
            .map_or(0.0, |m| m.density0);
        let body_force = if p.darcy_gravity {
            ctx.settings.gravity * fluid_density
        } else {
            Vector3::zeros()
        };
        let alpha_b = p.biot_coefficient();

        // ∇p_s = Σ_{s'} V⁰ (p_s' - p_s) ∇W_ss' within the body; the Darcy
        // velocity (step 6) `v_D = -κ/(μ φ⁰) (∇p - ρ_f g)` (the body force
        // only with `darcyGravity`) and the Biot stress's force
        // `- b α_B V⁰ ∇p`.
        let (darcy, solid_force): (Vec<Vector3<f64>>, Vec<Vector3<f64>>) = particles
            .solid_range()
            .into_par_iter()
            .map(|s| {
                let solids = ctx.neighborhoods.split_row(s, nf).1;
                let mut grad = Vector3::zeros();
                for &t in solids {
                    let t = t as usize;
                    if t != s && set.object[t] == set.object[s] {
                        grad += kernel.grad(&(x[s] - x[t]))
                            * (v0 * (pressure[t - nf] - pressure[s - nf]));
                    }
                }
                let phi0 = ctx.materials.get(set.material[s]).porosity0();
                let darcy = if phi0 > 0.0 {
                    -(grad - body_force) * (p.permeability / (p.fluid_viscosity * phi0))
                } else {
                    Vector3::zeros()
                };
                (darcy, -grad * (p.deformation_coupling * alpha_b * v0))
            })
            .unzip();

        // Per fluid particle: the porous velocity
        // `v_poro = Σ_s W_fs (v_D,s + v_s) / Σ_s W_fs` and the drag
        // `m β (v_poro - v_f)/Δt` (step 7), the capillary attraction
        // `m c_cap β Σ_s V⁰ ∇W_fs` (step 9).
        let beta = &state.absorbed;
        let mut force: Vec<Vector3<f64>> = (0..nf)
            .into_par_iter()
            .map(|f| {
                if beta[f] == 0.0 {
                    return Vector3::zeros();
                }
                let solids = ctx.neighborhoods.split_row(f, nf).1;
                let (mut weight, mut velocity, mut attraction) =
                    (0.0, Vector3::zeros(), Vector3::zeros());
                for &s in solids {
                    let s = s as usize;
                    let (w, g) = kernel.w_and_grad(&(x[f] - x[s]));
                    weight += w;
                    velocity += (darcy[s - nf] + set.velocity[s]) * w;
                    attraction += g * v0;
                }
                let mut a = attraction * (p.capillary_force * beta[f]);
                if weight > 0.0 {
                    a += (velocity / weight - set.velocity[f]) * (beta[f] / ctx.dt);
                }
                a * set.mass[f]
            })
            .collect();
        force.extend(solid_force);
        Self { force, darcy }
    }

    /// The Darcy velocity `v_D` per solid particle (step 6).
    pub fn darcy_velocity(&self) -> &[Vector3<f64>] {
        &self.darcy
    }

    /// The force per dynamic particle.
    pub fn forces(&self) -> &[Vector3<f64>] {
        &self.force
    }
}

impl KnownForce for Ren2021Forces {
    fn name(&self) -> &'static str {
        "ren2021"
    }

    fn add_rhs(&self, out: &mut [Vector3<f64>]) {
        out.par_iter_mut()
            .zip(self.force.par_iter())
            .for_each(|(o, f)| *o += f);
    }
}
