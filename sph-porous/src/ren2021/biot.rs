//! REN2021 step 3: the pore pressure of Biot's theory and the reference
//! pressure of the free fluid.

use super::Ren2021Params;
use sph_core::material::Materials;
use sph_core::particles::ParticleSystem;

/// `p_s = M (ζ_s - α_B ε_v,s)` in Pa per solid particle, with Biot's
/// coefficient `α_B` and modulus `M` of the particle's rest porosity
/// ([`Ren2021Params::biot_modulus`]).
pub fn pore_pressure(
    particles: &ParticleSystem,
    materials: &Materials,
    params: &Ren2021Params,
    content: &[f64],
    volumetric_strain: &[f64],
) -> Vec<f64> {
    let nf = particles.n_fluid;
    let alpha_b = params.biot_coefficient();
    let moduli = material_table(materials, |phi0| params.biot_modulus(phi0));
    content
        .iter()
        .zip(volumetric_strain)
        .enumerate()
        .map(|(k, (&zeta, &strain))| {
            let m = moduli[particles.dynamic.material[nf + k] as usize];
            m * (zeta - alpha_b * strain)
        })
        .collect()
}

/// The free fluid's reference pressure against a solid of rest porosity
/// `phi0`, `p_f = π φ⁰ M` in Pa: absorption stops where `p_s` reaches it,
/// at `ζ ≈ π φ⁰ + α_B ε_v`.
pub fn free_fluid_pressure(params: &Ren2021Params, phi0: f64) -> f64 {
    params.pressure_ratio * phi0 * params.biot_modulus(phi0)
}

/// `value(φ⁰)` per material (0 for fluids), indexed by material id.
pub(crate) fn material_table(materials: &Materials, value: impl Fn(f64) -> f64) -> Vec<f64> {
    materials
        .iter()
        .map(|m| {
            if m.is_fluid() {
                0.0
            } else {
                value(m.porosity0())
            }
        })
        .collect()
}
