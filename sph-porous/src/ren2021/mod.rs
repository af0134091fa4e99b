//! The porous model of Ren, Xu, Li 2021 ("Unified Particle System for
//! Multiple-fluid Flow and Porous Material"), the baseline of the paper's
//! comparison (docs/ren2021.md), built on this project's densities,
//! pressure solve and elasticity.
//!
//! Each fluid particle splits its volume into a free fraction `α` (kept in
//! `ParticleSet::free_fraction`, which the densities and the pressure solve
//! read) and an absorbed fraction `β = 1 - α` ([`Ren2021State::absorbed`]).
//! Each solid particle has a fluid content `ζ` and a pore pressure `p`.
//! The steps of docs/ren2021.md live here, one group per file:
//!
//! - [`content`]: step 1 (emission reset), step 2 (fluid content `ζ`);
//! - [`params`]: the model's scene keys and their checks;
//! - [`biot`]: step 3 (Biot pore pressure, the free fluid's reference pressure);
//! - [`exchange`]: step 8 (absorption and emission flux, the fractions' floor);
//! - [`forces`]: step 6 (Darcy velocity), step 7 (drag toward the porous
//!   velocity), step 9 (capillary attraction) and the Biot stress, as one
//!   known force of the step.

pub mod biot;
pub mod content;
pub mod exchange;
pub mod forces;
pub mod params;

pub use forces::Ren2021Forces;
pub use params::{Ren2021Params, REN2021_PARAMS};

use sph_core::kernel::CubicKernel;
use sph_core::material::Materials;
use sph_core::neighborhoods::Neighborhoods;
use sph_core::particles::ParticleSystem;
use sph_core::Matrix3;

/// The per-particle state of the model besides the free fractions `α`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Ren2021State {
    /// Absorbed fraction `β` per dynamic particle (the total over porous
    /// bodies; 0 for solid rows); `α + β = 1` for every fluid particle.
    pub absorbed: Vec<f64>,
    /// Fluid content `ζ` per solid particle: absorbed fluid volume per
    /// solid particle volume `V⁰` (REN2021 step 2).
    pub content: Vec<f64>,
    /// Pore pressure `p` per solid particle in Pa (REN2021 step 3).
    pub pore_pressure: Vec<f64>,
    /// Volumetric strain `ε_v = det F - 1` per solid particle, of the last
    /// deformation gradients (what step 3 of the next step reads).
    pub volumetric_strain: Vec<f64>,
}

/// What the steps before the densities read.
#[derive(Clone, Copy)]
pub struct ExchangeInputs<'a> {
    pub neighborhoods: &'a Neighborhoods,
    pub kernel: CubicKernel,
    /// Sampling volume `V⁰ = (2r)³`.
    pub volume0: f64,
    pub materials: &'a Materials,
    pub params: &'a Ren2021Params,
    pub dt: f64,
}

impl Ren2021State {
    /// A dry start: nothing absorbed, no content, no pressure, no strain.
    /// Sets every particle's free fraction to 1.
    pub fn new(particles: &mut ParticleSystem) -> Self {
        let (n, ns) = (particles.n_dynamic(), particles.n_solid());
        particles.dynamic.free_fraction = vec![1.0; n];
        Self {
            absorbed: vec![0.0; n],
            content: vec![0.0; ns],
            pore_pressure: vec![0.0; ns],
            volumetric_strain: vec![0.0; ns],
        }
    }

    /// The steps before the densities: emission reset (1), fluid content
    /// (2) and pore pressure (3), the exchange between free and absorbed
    /// fluid (8), then content and pore pressure of the exchanged state,
    /// which the forces of the step (6, 7) and the frames read.
    pub fn exchange(&mut self, particles: &mut ParticleSystem, inputs: &ExchangeInputs) {
        content::reset_emission(particles, inputs.neighborhoods, &mut self.absorbed);
        self.update_pressure(particles, inputs);
        exchange::exchange(
            particles,
            inputs,
            &self.content,
            &self.pore_pressure,
            &mut self.absorbed,
        );
        self.update_pressure(particles, inputs);
    }

    /// Steps 2 and 3 from the current `β` and strains.
    fn update_pressure(&mut self, particles: &ParticleSystem, inputs: &ExchangeInputs) {
        self.content = content::fluid_content(
            particles,
            inputs.neighborhoods,
            inputs.kernel,
            &self.absorbed,
        );
        self.pore_pressure = biot::pore_pressure(
            particles,
            inputs.materials,
            inputs.params,
            &self.content,
            &self.volumetric_strain,
        );
    }

    /// Keep `ε_v = det F - 1` of the step's deformation gradients (one per
    /// solid particle; none without elastic solids: no strain).
    pub fn record_strain(&mut self, deformation: &[Matrix3<f64>]) {
        if deformation.len() == self.volumetric_strain.len() {
            for (e, f) in self.volumetric_strain.iter_mut().zip(deformation) {
                *e = f.determinant() - 1.0;
            }
        }
    }

    /// Saturation per solid particle, `min(1, ζ_s/φ⁰_s)`: the share of the
    /// pore space the absorbed fluid fills (a solid of zero porosity is
    /// saturated by any content).
    pub fn saturation(&self, particles: &ParticleSystem, materials: &Materials) -> Vec<f64> {
        let nf = particles.n_fluid;
        self.content
            .iter()
            .enumerate()
            .map(|(k, &zeta)| {
                let phi0 = materials
                    .get(particles.dynamic.material[nf + k])
                    .porosity0();
                if phi0 > 0.0 {
                    (zeta / phi0).clamp(0.0, 1.0)
                } else if zeta > 0.0 {
                    1.0
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Total absorbed volume `Σ_f β_f V⁰` in m³ (with `volume0 = V⁰`).
    pub fn absorbed_volume(&self, particles: &ParticleSystem, volume0: f64) -> f64 {
        self.absorbed[particles.fluid_range()].iter().sum::<f64>() * volume0
    }
}
