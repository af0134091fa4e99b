//! Capillary action / adhesion between fluid and porous solid particles
//! (docs/model.md §3, "Porous coupling", capillary; supplement Eq. 6, `A^cap`).
//!
//! Fluid `i`, porous solid neighbour `s`, with
//! `c_is = C max(0, 1 - η S_s) (m_i + m_s)/(ρ_i φ_i + ρ⁰_s) W_is`
//! (`C` the capillary coefficient, `η` its falloff with the solid's
//! saturation `S_s`, `ρ_i = ρ⁰_f ρ̂_i`, `φ_i` the fluid porosity, §2):
//! - in `A`: `f_i -= Δt c_is (v_i - v_s)`, i.e. the isotropic pair coefficient
//!   `K_is = Δt c_is I` (`f_i = K_is (v_s - v_i)`, `f_s = K_is (v_i - v_s)`);
//! - in `b`: `b_i -= c_is x_is` on the fluid row and `b_s += c_is x_is` on the
//!   solid row: an attraction along the pair, exactly opposite on both rows.
//!
//! `c_is` is computed once per pair and read by both rows, so the block is
//! symmetric, negative semi-definite, and its product and right-hand side
//! conserve linear momentum. The factor `1 - η S_s` is clamped at 0 (for
//! `η > 1`), in `A` and in `b` alike, so that a saturated solid never repels
//! fluid and the operator stays semi-definite.

use sph_core::context::{PorousFields, StepContext};
use sph_core::kernel::CubicKernel;
use sph_core::params::{ParamRange, ParamSpec, ParamValue};
use sph_core::particles::ParticleSet;
use sph_core::Vector3;

/// `Configuration.PIISPH.adhesion`: the capillary coefficient C.
pub const ADHESION: ParamSpec = ParamSpec {
    section: "PIISPH",
    key: "adhesion",
    default: ParamValue::Number(0.0),
    unit: "N/m",
    range: ParamRange::NonNegative,
    doc: "capillary coefficient C",
};

/// `Configuration.PIISPH.adhesionFalloff`: the capillary falloff η with
/// the solid's saturation.
pub const ADHESION_FALLOFF: ParamSpec = ParamSpec {
    section: "PIISPH",
    key: "adhesionFalloff",
    default: ParamValue::Number(0.0),
    unit: "",
    range: ParamRange::UnitInterval,
    doc: "capillary falloff η with the solid's saturation",
};

/// What the capillary strength `c_is` of one pair reads.
pub(crate) struct CapillaryTerm<'a> {
    set: &'a ParticleSet,
    rho0: Vec<f64>,
    density_hat: &'a [f64],
    porosity: &'a [f64],
    saturation: &'a [f64],
    kernel: CubicKernel,
    coefficient: f64,
    falloff: f64,
}

impl<'a> CapillaryTerm<'a> {
    pub(crate) fn new(ctx: &StepContext<'a>, fields: &'a PorousFields) -> Self {
        Self {
            set: &ctx.particles.dynamic,
            rho0: ctx.materials.iter().map(|m| m.density0).collect(),
            density_hat: ctx.density_hat,
            porosity: &fields.porosity,
            saturation: &fields.saturation,
            kernel: ctx.kernel,
            coefficient: ctx.settings.params.number(&ADHESION),
            falloff: ctx.settings.params.number(&ADHESION_FALLOFF),
        }
    }

    /// `c_is = C max(0, 1 - η S_s) (m_i + m_s)/(ρ_i φ_i + ρ⁰_s) W_is` for
    /// fluid `i`, solid `s`, `x = x_i - x_s`.
    #[inline]
    pub(crate) fn strength(&self, i: usize, s: usize, x: &Vector3<f64>) -> f64 {
        let set = self.set;
        let falloff = (1.0 - self.falloff * self.saturation[s]).max(0.0);
        let rho_i = self.rho0[set.material[i] as usize] * self.density_hat[i];
        let denominator = rho_i * self.porosity[i] + self.rho0[set.material[s] as usize];
        self.coefficient * falloff * (set.mass[i] + set.mass[s]) / denominator
            * self.kernel.w_vec(x)
    }
}
