//! REN2021 step 8: absorption and emission between a fluid particle's free
//! and absorbed fractions.

use super::biot::{free_fluid_pressure, material_table};
use super::ExchangeInputs;
use rayon::prelude::*;
use sph_core::particles::ParticleSystem;
use sph_core::Vector3;

/// Fractions below this are zeroed and the rest renormalised (REN2021 step 8).
pub const FRACTION_FLOOR: f64 = 0.01;

/// REN2021 step 8 for every fluid particle with solid neighbours:
/// `q_f = c_abs (κ/μ) Σ_s V⁰ (α_f + ζ_s)(p_f - p_s) ∇W_fs`,
/// `Δβ_f = Δt q_f·Σ_s V⁰ ∇W_fs`, clamped to `[-β_f, α_f]`; then
/// `α -= Δβ`, `β += Δβ` and [`floor_fractions`]. Each particle's
/// `α + β` stays 1, so the fluid volume, free plus absorbed, is kept.
pub fn exchange(
    particles: &mut ParticleSystem,
    inputs: &ExchangeInputs,
    content: &[f64],
    pore_pressure: &[f64],
    absorbed: &mut [f64],
) {
    let p = inputs.params;
    let rate = p.absorption_rate * p.permeability / p.fluid_viscosity;
    if rate == 0.0 {
        return;
    }
    let reference = material_table(inputs.materials, |phi0| free_fluid_pressure(p, phi0));
    let nf = particles.n_fluid;
    let set = &mut particles.dynamic;
    let (x, material) = (&set.position, &set.material);
    let (kernel, v0, dt) = (inputs.kernel, inputs.volume0, inputs.dt);
    set.free_fraction[..nf]
        .par_iter_mut()
        .zip(absorbed[..nf].par_iter_mut())
        .enumerate()
        .for_each(|(f, (alpha, beta))| {
            let solids = inputs.neighborhoods.split_row(f, nf).1;
            if solids.is_empty() {
                return;
            }
            let mut flux = Vector3::zeros();
            let mut gradient = Vector3::zeros();
            for &s in solids {
                let s = s as usize;
                let g = kernel.grad(&(x[f] - x[s])) * v0;
                let pf = reference[material[s] as usize];
                flux += g * ((*alpha + content[s - nf]) * (pf - pore_pressure[s - nf]));
                gradient += g;
            }
            let change = (dt * rate * flux.dot(&gradient)).clamp(-*beta, *alpha);
            *alpha -= change;
            *beta += change;
            floor_fractions(alpha, beta);
        });
}

/// Zero a fraction below [`FRACTION_FLOOR`] and scale both to sum 1.
pub fn floor_fractions(alpha: &mut f64, beta: &mut f64) {
    if *alpha < FRACTION_FLOOR {
        *alpha = 0.0;
    }
    if *beta < FRACTION_FLOOR {
        *beta = 0.0;
    }
    let total = *alpha + *beta;
    if total > 0.0 {
        *alpha /= total;
        *beta /= total;
    } else {
        *alpha = 1.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The floor zeroes small fractions and keeps the sum at 1.
    #[test]
    fn floor_keeps_the_sum_and_zeroes_small_fractions() {
        for (a, b) in [(0.005, 0.995), (0.7, 0.3), (0.999, 0.001), (0.5, 0.5)] {
            let (mut alpha, mut beta) = (a, b);
            floor_fractions(&mut alpha, &mut beta);
            assert!((alpha + beta - 1.0).abs() <= 1e-15, "{alpha} + {beta}");
            assert!(alpha == 0.0 || alpha >= FRACTION_FLOOR);
            assert!(beta == 0.0 || beta >= FRACTION_FLOOR);
        }
        let (mut alpha, mut beta) = (0.005, 0.995);
        floor_fractions(&mut alpha, &mut beta);
        assert_eq!((alpha, beta), (0.0, 1.0));
    }
}
