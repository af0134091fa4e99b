//! Porous drag between fluid and porous solid particles (docs/model.md §3,
//! "Porous coupling", drag; supplement Eq. 6, `A^drag`).
//!
//! Fluid `i`, porous solid neighbour `s`:
//! `f_i += d μ_por (m_i m_s)/(ρ⁰_s ρ_i φ_i) ((v_i - v_s)·x_is)/(|x_is|² + 0.01h²) ∇W_is`,
//! `d = 10`, `ρ_i = ρ⁰_f ρ̂_i`, `φ_i` the fluid porosity (§2). With
//! `CubicKernel::viscous_weight` `w_is` this is `f_i = K_is (v_s - v_i)`,
//! `K_is = a_is x_is x_isᵀ`, `a_is = d μ_por m_i m_s/(ρ⁰_s ρ_i φ_i) w_is ≥ 0`.
//! The coefficient is computed once per pair from the fluid particle's
//! `ρ_i, φ_i` and the solid's `ρ⁰_s`, and the solid row reads the same
//! number (`f_s = K_is (v_i - v_s)`): the block is symmetric, negative
//! semi-definite and conserves linear and angular momentum.

use sph_core::context::{PorousFields, StepContext};
use sph_core::kernel::CubicKernel;
use sph_core::params::{ParamRange, ParamSpec, ParamValue};
use sph_core::particles::ParticleSet;
use sph_core::Vector3;

/// `d` of the Weiler et al. 2018 kernel form in 3D (as for viscosity).
pub const DRAG_DIMENSION_FACTOR: f64 = 10.0;

/// `Configuration.PIISPH.drag`: the porous viscosity (drag) coefficient μ_por.
pub const DRAG: ParamSpec = ParamSpec {
    section: "PIISPH",
    key: "drag",
    default: ParamValue::Number(0.0),
    unit: "Pa s",
    range: ParamRange::NonNegative,
    doc: "porous viscosity (drag) coefficient μ_por",
};

/// What the drag coefficient of one pair reads.
pub(crate) struct DragTerm<'a> {
    set: &'a ParticleSet,
    rho0: Vec<f64>,
    density_hat: &'a [f64],
    porosity: &'a [f64],
    kernel: CubicKernel,
    /// `d μ_por`.
    scale: f64,
}

impl<'a> DragTerm<'a> {
    pub(crate) fn new(ctx: &StepContext<'a>, fields: &'a PorousFields) -> Self {
        Self {
            set: &ctx.particles.dynamic,
            rho0: ctx.materials.iter().map(|m| m.density0).collect(),
            density_hat: ctx.density_hat,
            porosity: &fields.porosity,
            kernel: ctx.kernel,
            scale: DRAG_DIMENSION_FACTOR * ctx.settings.params.number(&DRAG),
        }
    }

    /// `a_is = d μ_por m_i m_s/(ρ⁰_s ρ_i φ_i) w_is` for fluid `i`, solid `s`,
    /// `x = x_i - x_s`.
    #[inline]
    pub(crate) fn aniso(&self, i: usize, s: usize, x: &Vector3<f64>) -> f64 {
        let set = self.set;
        let rho_i = self.rho0[set.material[i] as usize] * self.density_hat[i];
        let rho0_s = self.rho0[set.material[s] as usize];
        self.scale * set.mass[i] * set.mass[s] / (rho0_s * rho_i * self.porosity[i])
            * self.kernel.viscous_weight(x)
    }
}
