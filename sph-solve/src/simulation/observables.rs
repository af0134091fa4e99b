//! What a simulation's state says, apart from the stepping that changes
//! it: energies, speeds and their bounds, densities and pressures in SI
//! units, porosity and saturation, masses.

use super::{speed_limit_of, Simulation};
use rayon::prelude::*;
use sph_core::reduce::sum_indexed;
use sph_core::Vector3;

impl Simulation {
    /// `√(2 |g| H)` with H the height of the domain along gravity (of the
    /// particles at t = 0 without a container): the speed of a free fall
    /// from the domain's top to its floor.
    pub fn free_fall_speed(&self) -> f64 {
        let g = self.settings.gravity.norm();
        let height = match &self.domain {
            Some(d) if g > 0.0 => ((d.max - d.min).dot(&self.settings.gravity).abs() / g).max(0.0),
            _ => 0.0,
        };
        (2.0 * g * height).sqrt()
    }

    /// The mechanical energy (J) the scene can give its particles: the
    /// kinetic energy of the initial motion plus the potential energy of
    /// every particle above the domain's floor (the lowest point of the
    /// domain along gravity). Pressure, viscosity, drag and elasticity only
    /// move energy between particles or dissipate it, so no particle can
    /// ever hold more than all of it (None without a domain: particles may
    /// fall without end).
    pub(super) fn available_energy(&self) -> Option<f64> {
        let domain = self.domain.as_ref()?;
        let g = self.settings.gravity;
        // The domain's lowest corner along g.
        let floor = Vector3::from_fn(|k, _| {
            if g[k] > 0.0 {
                domain.max[k]
            } else {
                domain.min[k]
            }
        });
        let set = &self.particles.dynamic;
        Some(sum_indexed(set.len(), |k| {
            let m = set.mass[k];
            0.5 * m * set.velocity[k].norm_squared()
                + m * g.dot(&(floor - set.position[k])).max(0.0)
        }))
    }

    /// Particles that were ever faster than the scene's energy allows
    /// ([`Simulation::speed_limit`]): set in motion by the solver, not by
    /// physics. A dam-break front, a splash or a jet stays below it.
    pub fn ejected_particles(&self) -> usize {
        self.ejected.len()
    }

    /// The largest speed a particle of mass `m` can reach by the current
    /// time: all of the scene's energy budget in this one particle,
    /// `√(2 E / m)`, plus twice the fastest kinematic body's speed so far (a
    /// particle hit by a body moving at `v_b` leaves it at up to `2 v_b`
    /// faster than it came). Infinite without a domain.
    pub fn speed_limit(&self, m: f64) -> f64 {
        let vb = self.boundary_speed_during(0.0, self.time);
        self.energy_budget
            .map_or(f64::INFINITY, |e| speed_limit_of(e, m, vb))
    }

    /// The last step's pressure acceleration `a_i` per dynamic particle
    /// (docs/model.md §4), if the scene carries it (`pressureInSolve`) or
    /// [`SimulationOptions::keep_pressure_acceleration`] keeps it.
    pub fn pressure_acceleration(&self) -> Option<&[Vector3<f64>]> {
        let a = &self.pressure_acceleration;
        let kept = self.options.keep_pressure_acceleration || self.settings.pressure_in_solve;
        (kept && a.len() == self.particles.n_dynamic()).then_some(&a[..])
    }

    pub fn max_speed(&self) -> f64 {
        self.particles
            .dynamic
            .velocity
            .par_iter()
            .map(|v| v.norm())
            .reduce(|| 0.0, f64::max)
    }

    pub fn kinetic_energy(&self) -> f64 {
        let set = &self.particles.dynamic;
        sum_indexed(set.len(), |k| {
            0.5 * set.mass[k] * set.velocity[k].norm_squared()
        })
    }

    /// Density in kg/m³ of dynamic particle `k` at the last step.
    pub fn density(&self, k: usize) -> f64 {
        self.materials
            .get(self.particles.dynamic.material[k])
            .density0
            * self.density_hat[k]
    }

    /// Pressure in Pa of dynamic particle `k`: `p = ρ⁰ ρ̂² p̃` (docs/model.md §4).
    pub fn pressure_pa(&self, k: usize) -> f64 {
        let rho_hat = self.density_hat[k];
        self.materials
            .get(self.particles.dynamic.material[k])
            .density0
            * rho_hat
            * rho_hat
            * self.particles.dynamic.pressure[k]
    }

    /// Dynamic particles outside the scene's domain.
    pub fn particles_outside_domain(&self) -> usize {
        match &self.domain {
            Some(d) => self
                .particles
                .dynamic
                .position
                .par_iter()
                .filter(|p| !d.contains(p))
                .count(),
            None => 0,
        }
    }

    /// Rotations of the solid particles (empty without solids).
    pub fn rotations(&self) -> &[sph_core::nalgebra::UnitQuaternion<f64>] {
        self.elastic.as_ref().map_or(&[], |e| e.rotations())
    }

    pub(crate) fn rotations_mut(
        &mut self,
    ) -> Option<&mut Vec<sph_core::nalgebra::UnitQuaternion<f64>>> {
        self.elastic.as_mut().map(|e| e.rotations_mut())
    }

    /// Saturation `S_s` per dynamic particle (0 for fluid) of the last step;
    /// None for scenes without porous coupling.
    pub fn saturation(&self) -> Option<&[f64]> {
        self.porous.as_ref().map(|p| &p.saturation[..])
    }

    /// Fluid porosity `φ_i` per dynamic particle (1 for solids) of the last
    /// step; None for scenes without porous coupling.
    pub fn porosity(&self) -> Option<&[f64]> {
        self.porous.as_ref().map(|p| &p.porosity[..])
    }

    /// Average saturation over solid particles (0 without solids).
    pub fn saturation_avg(&self) -> f64 {
        match self.saturation() {
            Some(s) if self.particles.n_solid() > 0 => {
                s[self.particles.solid_range()].iter().sum::<f64>()
                    / self.particles.n_solid() as f64
            }
            _ => 0.0,
        }
    }

    /// Fraction of the fluid volume inside porous solids: the fluid
    /// particles with `1 - Σ_s (1-φ⁰_s) V⁰ W_is < 0.999` (boundaries not
    /// counted) whole, and of every other particle its absorbed fraction
    /// `β` (ren2021 mode; absorbed fluid is inside a solid by definition;
    /// 0 in the other modes, where this is the fraction of particles inside).
    pub fn fluid_in_solid(&self) -> f64 {
        let (nf, ns) = (self.particles.n_fluid, self.particles.n_solid());
        if nf == 0 || ns == 0 {
            return 0.0;
        }
        let set = &self.particles.dynamic;
        let mut search = self.options.search.create();
        search.build(&set.position[nf..], self.kernel.h());
        let list = search.find(&set.position[..nf], false);
        let v0 = self.density_params.volume0;
        let is_inside = |i: usize| {
            let covered: f64 = list
                .row(i)
                .iter()
                .map(|&s| {
                    let s = nf + s as usize;
                    let fraction = 1.0 - self.materials.get(set.material[s]).porosity0();
                    fraction * v0 * self.kernel.w_vec(&(set.position[i] - set.position[s]))
                })
                .sum();
            1.0 - covered < 0.999
        };
        match &self.ren2021 {
            None => (0..nf).into_par_iter().filter(|&i| is_inside(i)).count() as f64 / nf as f64,
            Some(state) => {
                let beta = &state.absorbed;
                sum_indexed(nf, |i| if is_inside(i) { 1.0 } else { beta[i] }) / nf as f64
            }
        }
    }

    pub fn fluid_mass(&self) -> f64 {
        self.particles.dynamic.mass[self.particles.fluid_range()]
            .iter()
            .sum()
    }

    pub fn solid_mass(&self) -> f64 {
        self.particles.dynamic.mass[self.particles.solid_range()]
            .iter()
            .sum()
    }
}
