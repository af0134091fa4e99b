//! REN2021 steps 1 and 2: the emission reset and the solids' fluid content.

use rayon::prelude::*;
use sph_core::kernel::CubicKernel;
use sph_core::neighborhoods::Neighborhoods;
use sph_core::particles::ParticleSystem;

/// REN2021 step 1: a fluid particle with no solid neighbour returns its
/// absorbed fraction to its free fraction (`α += β`, `β = 0`).
pub fn reset_emission(
    particles: &mut ParticleSystem,
    neighborhoods: &Neighborhoods,
    absorbed: &mut [f64],
) {
    let nf = particles.n_fluid;
    let alpha = &mut particles.dynamic.free_fraction[..nf];
    alpha
        .par_iter_mut()
        .zip(absorbed[..nf].par_iter_mut())
        .enumerate()
        .for_each(|(f, (a, b))| {
            if *b > 0.0 && neighborhoods.split_row(f, nf).1.is_empty() {
                *a += *b;
                *b = 0.0;
            }
        });
}

/// REN2021 step 2: `ζ_s = Σ_f β_f W_sf / Σ_{s'} W_fs'`, each fluid
/// particle's absorbed fraction shared among its solid neighbours by kernel
/// weight (all particles have the sampling volume `V⁰`, so `V_f/V⁰ = 1`),
/// one value per solid particle. `Σ_s ζ_s = Σ_f β_f` over fluid particles
/// with a solid neighbour within the support.
pub fn fluid_content(
    particles: &ParticleSystem,
    neighborhoods: &Neighborhoods,
    kernel: CubicKernel,
    absorbed: &[f64],
) -> Vec<f64> {
    let nf = particles.n_fluid;
    let x = &particles.dynamic.position;
    // Σ_{s'} W_fs' per fluid particle.
    let weight_sum: Vec<f64> = (0..nf)
        .into_par_iter()
        .map(|f| {
            if absorbed[f] == 0.0 {
                return 0.0;
            }
            let solids = neighborhoods.split_row(f, nf).1;
            solids
                .iter()
                .map(|&s| kernel.w_vec(&(x[f] - x[s as usize])))
                .sum()
        })
        .collect();
    particles
        .solid_range()
        .into_par_iter()
        .map(|s| {
            let fluid = neighborhoods.split_row(s, nf).0;
            fluid
                .iter()
                .map(|&f| f as usize)
                .filter(|&f| absorbed[f] > 0.0 && weight_sum[f] > 0.0)
                .map(|f| absorbed[f] * kernel.w_vec(&(x[s] - x[f])) / weight_sum[f])
                .fold(0.0, |sum, z| sum + z)
        })
        .collect()
}
