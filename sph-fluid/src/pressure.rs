//! IISPH pressure solve with porous volume factors (docs/model.md §4; Ihmsen et
//! al. 2014 in the form of Bender & Koschier 2017).
//!
//! Unknown: `p̃_i = p_i / (ρ⁰_i ρ̂_i²)` per dynamic particle. The target is
//! `ρ̂ = 1`, raised by a particle's `compression_allowance` while a soft start
//! removes compression it was sampled with. Relaxed Jacobi
//! with ω = ½ and the reference's diagonal
//! `α_i = 1 / (Δt² (Σ_j |f V⁰ ∇W_ij|² + |Σ_j f V⁰ ∇W_ij + Σ_b V_b ∇W_ib|²))`
//! (for fluid-solid pairs it differs from the exact Jacobi diagonal, which
//! would drop the first sum's solid terms because `f(s,i) = 0`).

use crate::pressure_pairs::PressurePairs;
use rayon::prelude::*;
use sph_core::lanes::{row_sum, Lanes, RowSum};
use sph_core::particles::ParticleSystem;
use sph_core::reduce::CHUNK;
use sph_core::Vector3;

/// Iteration control (docs/model.md §4, Table 2 caption).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureSettings {
    pub min_iterations: usize,
    pub max_iterations: usize,
    /// Allowed average density error per material, percent of ρ⁰.
    pub max_error_percent: f64,
    /// Fraction of last step's `p̃` to start from. 0.6 rather than the
    /// reference's ½: measured on the reference scenes it needs fewer
    /// iterations at an equal or smaller compression and complementarity
    /// error, with an over-pressure below 0.002 % (docs/benchmarks.md); a
    /// full warm start over-pressures (0.1 %).
    pub warm_start: f64,
}

impl Default for PressureSettings {
    fn default() -> Self {
        Self {
            min_iterations: 2,
            max_iterations: 100,
            max_error_percent: 0.05,
            warm_start: 0.6,
        }
    }
}

/// Outcome of one pressure solve.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PressureReport {
    pub iterations: usize,
    /// Largest (over materials) average density error, percent of ρ⁰.
    pub density_error_avg_percent: f64,
    /// Largest single-particle density error, percent of ρ⁰.
    pub density_error_max_percent: f64,
    /// Largest (over materials) average over-pressure, percent of ρ⁰: how
    /// far below the target the predicted density of a particle with
    /// `p > 0` lies (the complementarity of `p ≥ 0` and `ρ ≤ ρ⁰` that the
    /// compression error alone does not see; a too large warm start shows
    /// here).
    pub over_pressure_avg_percent: f64,
    /// Stopped at the iteration limit without reaching the tolerance.
    pub hit_limit: bool,
}

/// The per-particle arrays one pressure solve works in, borrowed from the
/// caller (a simulation's step workspace keeps them between steps, in
/// memory the non-pressure solve uses at another time of the step). Every
/// array is written before it is read: none carries anything from a last
/// solve.
pub struct PressureScratch<'a> {
    /// `s_i = 1 - ρ̂_adv,i`.
    pub source: &'a mut [f64],
    /// `α_i` (already divided by Δt²).
    pub alpha: &'a mut [f64],
    /// `(A p)_i` of the current iterate.
    pub ap: &'a mut [f64],
    /// `Σ_j f V⁰ ∇W_ij + Σ_b V_b ∇W_ib` per particle: both passes of an
    /// iteration take the `i` part of their pair terms out of the pair loop
    /// with it.
    pub gradient_sum: &'a mut [Vector3<f64>],
    /// Pressure acceleration `a_i` of the current iterate; after
    /// [`PressureScratch::solve`], of the final one.
    pub acceleration: &'a mut [Vector3<f64>],
}

impl PressureScratch<'_> {
    /// Solve for `p̃` (warm-started from `particles.dynamic.pressure`) given
    /// the step's pair data and densities `density_hat` (of its positions) and the
    /// velocities after the non-pressure forces and gravity, and leave the
    /// final pressure acceleration in [`PressureScratch::acceleration`]
    /// (zero for fixed particles). `material_count` sizes the per-material
    /// error average.
    pub fn solve(
        &mut self,
        particles: &mut ParticleSystem,
        pairs: &PressurePairs<'_>,
        density_hat: &[f64],
        dt: f64,
        settings: &PressureSettings,
        material_count: usize,
    ) -> PressureReport {
        let n = particles.n_dynamic();
        for len in [self.source.len(), self.alpha.len(), self.ap.len()] {
            assert_eq!(len, n);
        }
        assert_eq!(self.gradient_sum.len(), n);
        assert_eq!(self.acceleration.len(), n);
        if n == 0 {
            return PressureReport::default();
        }
        let set = &particles.dynamic;
        let velocity = &set.velocity;
        let position = &set.position;
        let allowance = &set.compression_allowance;
        let fixed = &set.fixed;
        let dt2 = dt * dt;

        // Advected density and diagonal (docs/model.md §4).
        self.source
            .par_iter_mut()
            .zip(self.alpha.par_iter_mut())
            .zip(self.gradient_sum.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((s, alpha), gradient_sum))| {
                let vi = velocity[i];
                let mut div = 0.0;
                let mut sum_sq = 0.0;
                let boundary_grad = pairs.boundary_grad(i);
                let mut sum = boundary_grad;
                let mut moves = !fixed[i];
                for (j, x, s) in pairs.terms(i, position) {
                    let g = x * s;
                    div += g.dot(&(vi - velocity[j]));
                    sum_sq += g.norm_squared();
                    sum += g;
                    moves |= s != 0.0 && !fixed[j];
                }
                *gradient_sum = sum;
                if !moves {
                    // A fixed particle whose neighbours in its density are
                    // all fixed: no pressure can change its density, and its
                    // own pressure moves nobody (it pushes only the
                    // particles its density counts, through the back
                    // factor, and those are fixed). Its row of `A` is zero, so it is no
                    // unknown: `α_i = 0` keeps `p̃_i = 0`, and its density,
                    // however compressed the sampling left it against a
                    // wall, is no error the solve could remove.
                    *s = 0.0;
                    *alpha = 0.0;
                    return;
                }
                // Σ_b V_b (v_i - v_b)·∇W_ib = v_i·Σ_b V_b ∇W_ib - Σ_b V_b v_b·∇W_ib
                let boundary_div = vi.dot(&boundary_grad) - pairs.boundary_flux(i);
                *s = 1.0 + allowance[i] - (density_hat[i] + dt * (div + boundary_div));
                // A partly absorbed particle moves by `α_i a_i` (below):
                // its own column of the diagonal scales with it.
                let denom = dt2 * (sum_sq + set.free_fraction_of(i) * sum.norm_squared());
                *alpha = if denom > 0.0 { 1.0 / denom } else { 0.0 };
            });

        let (fixed, alpha) = (&particles.dynamic.fixed, &*self.alpha);
        let held = |i: usize| fixed[i] && alpha[i] == 0.0;
        particles
            .dynamic
            .pressure
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, p)| {
                *p = if held(i) {
                    0.0
                } else {
                    *p * settings.warm_start
                }
            });
        let mut report = PressureReport::default();
        let mut per_material = vec![([0.0f64; 2], 0usize); material_count];
        for (i, m) in particles.dynamic.material.iter().enumerate() {
            if !held(i) {
                per_material[*m as usize].1 += 1;
            }
        }
        loop {
            pressure_acceleration(particles, pairs, self.gradient_sum, self.acceleration);
            let set = &particles.dynamic;
            let (material, pressure) = (&set.material, &set.pressure);
            let position = &set.position;
            let acc = &*self.acceleration;
            let (source, gradient_sum) = (&*self.source, &*self.gradient_sum);
            // `(A p)_i` and, in the same pass, the compression error and the
            // over-pressure of the current iterate per material and the
            // largest compression, summed per fixed chunk and the chunks in
            // order (deterministic).
            let partials: Vec<(Vec<[f64; 2]>, f64)> = self
                .ap
                .par_chunks_mut(CHUNK)
                .enumerate()
                .map(|(c, chunk)| {
                    let mut sums = vec![[0.0; 2]; material_count];
                    let mut max_err = 0.0f64;
                    for (offset, ap) in chunk.iter_mut().enumerate() {
                        let i = c * CHUNK + offset;
                        // Σ_b V_b ∇W_ib·a_i + Σ_j g_ij·(a_i - a_j)
                        //   = a_i·(gradient sum) - Σ_j g_ij·a_j,
                        // the pair sum kept per component (no reduction
                        // per pair).
                        let (columns, scales) = pairs.row(i);
                        let gathered = row_sum(&GatheredRow {
                            xi: &position[i],
                            columns,
                            scales,
                            position,
                            acceleration: acc,
                        });
                        *ap = dt2 * (acc[i].dot(&gradient_sum[i]) - gathered);
                        if held(i) {
                            continue;
                        }
                        let deviation = *ap - source[i];
                        let err = deviation.max(0.0);
                        let sum = &mut sums[material[i] as usize];
                        sum[0] += err;
                        if pressure[i] > 0.0 {
                            sum[1] += (-deviation).max(0.0);
                        }
                        max_err = max_err.max(err);
                    }
                    (sums, max_err)
                })
                .collect();
            for e in per_material.iter_mut() {
                e.0 = [0.0; 2];
            }
            let mut max_err = 0.0f64;
            for (sums, chunk_max) in &partials {
                for (e, s) in per_material.iter_mut().zip(sums) {
                    e.0[0] += s[0];
                    e.0[1] += s[1];
                }
                max_err = max_err.max(*chunk_max);
            }
            let largest_average = |k: usize| {
                per_material
                    .iter()
                    .filter(|(_, count)| *count > 0)
                    .map(|(sum, count)| sum[k] / *count as f64)
                    .fold(0.0, f64::max)
            };
            report.density_error_avg_percent = 100.0 * largest_average(0);
            report.over_pressure_avg_percent = 100.0 * largest_average(1);
            report.density_error_max_percent = 100.0 * max_err;
            let converged = report.density_error_avg_percent <= settings.max_error_percent;
            if report.iterations >= settings.min_iterations && converged {
                break;
            }
            if report.iterations >= settings.max_iterations {
                report.hit_limit = true;
                break;
            }
            let (source, alpha, ap) = (&*self.source, &*self.alpha, &*self.ap);
            let pressure = &mut particles.dynamic.pressure;
            pressure.par_iter_mut().enumerate().for_each(|(i, p)| {
                *p = (*p - 0.5 * (source[i] - ap[i]) * alpha[i]).max(0.0);
            });
            report.iterations += 1;
        }
        report
    }
}

/// `a_i = -Σ_j (p̃_i + f(j,i) (ρ⁰_j/ρ⁰_i) p̃_j) f(i,j) V⁰ ∇W_ij - p̃_i Σ_b V_b ∇W_ib`
/// (docs/model.md §4), as `-(p̃_i G_i + Σ_j f(j,i) (ρ⁰_j/ρ⁰_i) p̃_j f(i,j) V⁰ ∇W_ij)`
/// with `G_i = Σ_j f(i,j) V⁰ ∇W_ij + Σ_b V_b ∇W_ib` (`gradient_sum`) and
/// `f(i,j) V⁰ ∇W_ij = s_ij (x_i - x_j)`; fixed particles get none. With
/// free fractions (docs/ren2021.md, REN2021 step 4) the pressure acts on the
/// free part `α_i` of a particle's volume and the particle moves by `α_i a_i`:
/// a fully absorbed one feels no pressure.
fn pressure_acceleration(
    particles: &ParticleSystem,
    pairs: &PressurePairs<'_>,
    gradient_sum: &[Vector3<f64>],
    out: &mut [Vector3<f64>],
) {
    let set = &particles.dynamic;
    let (pressure, position) = (&set.pressure, &set.position);
    let (fixed, free_fraction) = (&set.fixed, &set.free_fraction);
    let unit_back = pairs.params.back_factors_are_one(particles);
    out.par_iter_mut().enumerate().for_each(|(i, a)| {
        if fixed[i] {
            *a = Vector3::zeros();
            return;
        }
        let own = gradient_sum[i] * pressure[i];
        // `s * 1 * p = s * p` exactly: the same sum without a lookup.
        let sum = if unit_back {
            back_weighted_sum(own, pairs, i, position, pressure, |_| 1.0)
        } else {
            let back = |j| pairs.back_factor(particles, i, j);
            back_weighted_sum(own, pairs, i, position, pressure, back)
        };
        *a = match free_fraction.get(i) {
            Some(&alpha) => -sum * alpha,
            None => -sum,
        };
    });
}

/// `start + Σ_j back(j) s_ij p̃_j (x_i - x_j)` over row `i`'s pressure
/// pairs, added in row order: the pressure acceleration's sum, with the
/// back factor `f(j,i) ρ⁰_j/ρ⁰_i` as `back(j)`, in vector lanes
/// ([`sph_core::lanes`]).
#[inline(always)]
fn back_weighted_sum(
    start: Vector3<f64>,
    pairs: &PressurePairs<'_>,
    i: usize,
    position: &[Vector3<f64>],
    pressure: &[f64],
    back: impl Fn(usize) -> f64,
) -> Vector3<f64> {
    let (columns, scales) = pairs.row(i);
    row_sum(&BackWeightedRow {
        start: &start,
        xi: &position[i],
        columns,
        scales,
        position,
        pressure,
        back,
    })
}

/// The pair sum of [`back_weighted_sum`].
struct BackWeightedRow<'a, B> {
    start: &'a Vector3<f64>,
    xi: &'a Vector3<f64>,
    columns: &'a [u32],
    scales: &'a [f32],
    position: &'a [Vector3<f64>],
    pressure: &'a [f64],
    back: B,
}

impl<B: Fn(usize) -> f64> RowSum for BackWeightedRow<'_, B> {
    type Output = Vector3<f64>;

    #[inline(always)]
    fn sum<L: Lanes>(&self) -> Vector3<f64> {
        let xi = L::load(self.xi);
        // Of one length, so that one range check covers both reads.
        let n = self.position.len().min(self.pressure.len());
        let (position, pressure) = (&self.position[..n], &self.pressure[..n]);
        let mut sum = L::load(self.start);
        for (&j, &s) in self.columns.iter().zip(self.scales) {
            let j = j as usize;
            let x = xi.sub(L::load(&position[j]));
            sum = sum.add(x.scale(f64::from(s) * (self.back)(j) * pressure[j]));
        }
        sum.to_vector()
    }
}

/// `Σ_j s_ij (x_i - x_j)·a_j` over row `i`'s pressure pairs, kept per
/// component over the row and summed at its end (no reduction per pair):
/// the pair part of `(A p)_i`.
struct GatheredRow<'a> {
    xi: &'a Vector3<f64>,
    columns: &'a [u32],
    scales: &'a [f32],
    position: &'a [Vector3<f64>],
    acceleration: &'a [Vector3<f64>],
}

impl RowSum for GatheredRow<'_> {
    type Output = f64;

    #[inline(always)]
    fn sum<L: Lanes>(&self) -> f64 {
        let xi = L::load(self.xi);
        // Of one length, so that one range check covers both reads.
        let n = self.position.len().min(self.acceleration.len());
        let (position, acceleration) = (&self.position[..n], &self.acceleration[..n]);
        let mut gathered = L::zero();
        for (&j, &s) in self.columns.iter().zip(self.scales) {
            let j = j as usize;
            let x = xi.sub(L::load(&position[j]));
            let a = L::load(&acceleration[j]);
            gathered = gathered.add(x.mul(a).scale(f64::from(s)));
        }
        gathered.sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pressure_pairs::PairData;
    use crate::DensityParams;
    use sph_core::kernel::CubicKernel;
    use sph_core::material::{Material, Materials};
    use sph_core::neighbors::NeighborList;
    use sph_core::particles::{BoundarySet, ParticleSet};

    /// Two particles at rest, `fixed` as given, one pair with
    /// `f V⁰ ∇W_01 = s x_01 = g`: one pressure solve of `settings` from the
    /// start `pressure` (warm start 1) at densities `density_hat`, its
    /// report and final `p̃`, with `g` and `Δt`.
    fn solve_pair(
        pressure: [f64; 2],
        fixed: [bool; 2],
        density_hat: [f64; 2],
        settings: &PressureSettings,
    ) -> (PressureReport, Vec<f64>, Vector3<f64>, f64) {
        let mut fluid = ParticleSet::default();
        fluid.push(0, 0, Vector3::zeros(), 1.0);
        fluid.push(0, 0, Vector3::new(0.01, -0.002, -0.001), 1.0);
        fluid.fixed = fixed.to_vec();
        let mut particles =
            ParticleSystem::new(fluid, ParticleSet::default(), BoundarySet::default());
        let scale = -300.0f32;
        let g = (particles.dynamic.position[0] - particles.dynamic.position[1]) * f64::from(scale);
        let neighbors = NeighborList::from_rows(&[vec![1], vec![0]]);
        let data = PairData {
            offsets: vec![0, 1, 2],
            scale: vec![scale, scale],
            boundary_grad: vec![Vector3::zeros(); 2],
            boundary_flux: vec![0.0; 2],
        };
        let materials = Materials::new(vec![Material::fluid(
            "water",
            1000.0,
            sph_core::params::TermParams::default(),
        )]);
        let params = DensityParams::new(CubicKernel::for_particle_radius(0.01), 0.01, &materials);
        let pairs = PressurePairs {
            neighbors: &neighbors,
            data: data.slices(),
            params: &params,
        };
        let (mut s, mut alpha, mut ap) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
        let (mut gradient_sum, mut acceleration) =
            (vec![Vector3::zeros(); 2], vec![Vector3::zeros(); 2]);
        let mut scratch = PressureScratch {
            source: &mut s,
            alpha: &mut alpha,
            ap: &mut ap,
            gradient_sum: &mut gradient_sum,
            acceleration: &mut acceleration,
        };
        let dt = 1e-3;
        particles.dynamic.pressure = pressure.to_vec();
        let report = scratch.solve(&mut particles, &pairs, &density_hat, dt, settings, 1);
        (report, particles.dynamic.pressure, g, dt)
    }

    /// Two fluid particles at rest and at rest density, one pair with
    /// `f V⁰ ∇W_01 = s x_01 = g`, and a start with pressure only on particle 0: it
    /// pushes both apart, `(A p)_0 = (A p)_1 = -2 p̃ Δt² |g|²`, so nothing
    /// is compressed, and particle 0 (p > 0) is predicted `2 p̃ Δt² |g|²`
    /// below its target: the over-pressure, averaged over both, is
    /// `p̃ Δt² |g|²`.
    #[test]
    fn over_pressure_of_a_pushing_start_is_exact_and_invisible_to_the_compression_error() {
        let settings = PressureSettings {
            min_iterations: 0,
            max_iterations: 0,
            max_error_percent: 0.05,
            warm_start: 1.0,
        };
        let start = 40.0;
        let free = [false; 2];
        let (report, _, g, dt) = solve_pair([start, 0.0], free, [1.0; 2], &settings);
        let expected = 100.0 * start * dt * dt * g.norm_squared();
        assert_eq!(report.density_error_avg_percent, 0.0);
        assert!(
            (report.over_pressure_avg_percent - expected).abs() <= 1e-12 * expected,
            "{} % against {expected} %",
            report.over_pressure_avg_percent
        );
        // Pressure on both: each pushes the pair apart, `(A p)_i = -4 p̃ Δt²
        // |g|²` for both, and both have p > 0: four times the above.
        let (report, _, _, _) = solve_pair([start; 2], free, [1.0; 2], &settings);
        assert!((report.over_pressure_avg_percent - 4.0 * expected).abs() <= 1e-12 * expected);
    }

    /// Two fixed particles sampled 30 % over their rest density: no
    /// pressure can change their densities, so they are no unknowns. The
    /// solve stops at its minimum with no error and zero pressure instead
    /// of running to its limit against a compression of 30 %. With one of
    /// them free, both are unknowns again: the compression is an error, and
    /// the fixed one builds pressure that pushes the free one away.
    #[test]
    fn fixed_particles_compressed_among_fixed_ones_are_no_unknowns() {
        let settings = PressureSettings {
            min_iterations: 2,
            max_iterations: 50,
            max_error_percent: 0.05,
            warm_start: 0.6,
        };
        let (report, pressure, _, _) = solve_pair([5.0; 2], [true; 2], [1.3; 2], &settings);
        assert_eq!(report.iterations, 2);
        assert!(!report.hit_limit);
        assert_eq!(report.density_error_avg_percent, 0.0);
        assert_eq!(pressure, vec![0.0; 2]);
        let (report, pressure, _, _) = solve_pair([0.0; 2], [true, false], [1.3; 2], &settings);
        assert!(report.iterations > 2, "{report:?}");
        assert!(pressure[0] > 0.0 && pressure[1] > 0.0, "{pressure:?}");
    }
}
