//! Buoyancy on porous solids from the fluid pressure (docs/model.md §3, "Porous
//! coupling", buoyancy; the fluid-side pressure term of §4).
//!
//! Solid `s` only, in `b`: `b_s -= Σ_{j∈F} m_j (1-φ⁰_s) V⁰ p̃_j ∇W_sj`, with
//! the fluid's pressure variable `p̃_j` (m²/s²) of the previous step
//! (`particles.dynamic.pressure`). In the pressure solve a fluid particle `j`
//! next to a solid `s` feels `-m_j p̃_j (1-φ⁰_s) V⁰ ∇W_js` (since `f(s,j) = 0`,
//! fluid pressure only pushes fluid); this block is its exact reaction on the
//! solid, applied one step late. It has no operator part: a
//! [`KnownForce`], seen by the right-hand side alone.

use rayon::prelude::*;
use sph_core::block::KnownForce;
use sph_core::context::StepContext;
use sph_core::Vector3;

/// The buoyancy right-hand side on the solid rows.
pub struct BuoyancyForce {
    /// Slot of the first solid particle.
    offset: usize,
    /// `b_s` per solid particle.
    rhs: Vec<Vector3<f64>>,
}

impl BuoyancyForce {
    /// Buoyancy from the fluid pressures stored in `ctx.particles`.
    pub fn new(ctx: &StepContext) -> Self {
        let StepContext {
            particles,
            neighborhoods,
            kernel,
            volume0,
            materials,
            ..
        } = *ctx;
        let set = &particles.dynamic;
        let nf = particles.n_fluid;
        let solid_fraction: Vec<f64> = materials.iter().map(|m| 1.0 - m.porosity0()).collect();
        let rhs = particles
            .solid_range()
            .into_par_iter()
            .map(|s| {
                let xs = set.position[s];
                let (fluids, _) = neighborhoods.split_row(s, nf);
                let mut sum = Vector3::zeros();
                for &j in fluids {
                    let j = j as usize;
                    let weight = set.mass[j] * set.pressure[j];
                    if weight != 0.0 {
                        sum += kernel.grad(&(xs - set.position[j])) * weight;
                    }
                }
                sum * (-solid_fraction[set.material[s] as usize] * volume0)
            })
            .collect();
        Self { offset: nf, rhs }
    }

    /// `b_s` per solid particle (slot `n_fluid + k` for entry `k`).
    pub fn rhs(&self) -> &[Vector3<f64>] {
        &self.rhs
    }
}

impl KnownForce for BuoyancyForce {
    fn name(&self) -> &'static str {
        "buoyancy"
    }

    fn add_rhs(&self, out: &mut [Vector3<f64>]) {
        out[self.offset..self.offset + self.rhs.len()]
            .par_iter_mut()
            .zip(self.rhs.par_iter())
            .for_each(|(o, b)| *o += b);
    }
}
