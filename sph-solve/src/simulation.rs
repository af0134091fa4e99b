//! A running simulation: the particles, the solvers' state and the time step
//! of MODEL.md §5 (Algorithm 2; Algorithm 1 behind [`SolveMode::Split`]).

use crate::cg::{norm, solve_change, CgFailure, CgReport, CgSettings};
use crate::operator::SystemOperator;
use crate::stats::{RunStats, StepReport};
use crate::timers::{PhaseClock, PhaseKind};
use rayon::prelude::*;
use sph_core::block::Block;
use sph_core::context::StepContext;
use sph_core::kernel::CubicKernel;
use sph_core::material::{Aabb, Materials};
use sph_core::neighborhoods::Neighborhoods;
use sph_core::neighbors::{morton_order, NeighborSearch, SearchKind};
use sph_core::particles::{gather, ParticleSystem};
use sph_core::world::{Settings, TimeStepControl, World};
use sph_core::Vector3;
use sph_fluid::{viscosity_blocks, DensityPairs, DensityParams, PressureSettings, PressureSolver};

/// Choices that are not part of the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulationOptions {
    pub search: SearchKind,
    pub cg: CgSettings,
    /// Start the CG from the previous step's change `v* - v` instead of 0.
    pub cg_warm_start: bool,
    /// Reorder fluid particles along a Morton curve every this many steps (0: never).
    pub reorder_every: usize,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        Self { search: SearchKind::default(), cg: CgSettings::default(), cg_warm_start: true, reorder_every: 25 }
    }
}

/// Why a step could not be completed.
#[derive(Clone, Debug, PartialEq)]
pub enum StepError {
    NonPressure { block_names: Vec<&'static str>, failure: CgFailure },
    NotFinite { phase: &'static str, particle: usize },
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepError::NonPressure { block_names, failure } => {
                write!(f, "{failure} (blocks: {})", block_names.join(", "))
            }
            StepError::NotFinite { phase, particle } => {
                write!(f, "non-finite value after the {phase} in particle {particle}")
            }
        }
    }
}

impl std::error::Error for StepError {}

/// A simulation in progress.
pub struct Simulation {
    pub name: String,
    pub particle_radius: f64,
    pub materials: Materials,
    pub settings: Settings,
    pub domain: Option<Aabb>,
    pub particles: ParticleSystem,
    pub options: SimulationOptions,
    pub kernel: CubicKernel,
    density_params: DensityParams,
    dynamic_search: Box<dyn NeighborSearch>,
    boundary_search: Box<dyn NeighborSearch>,
    pressure: PressureSolver,
    /// `v* - v` of the last non-pressure solve, per slot (CG warm start).
    previous_change: Vec<Vector3<f64>>,
    /// `ρ̂` of the last step, per dynamic particle.
    pub density_hat: Vec<f64>,
    pub time: f64,
    pub stats: RunStats,
    pub last: StepReport,
}

impl Simulation {
    pub fn new(world: World, options: SimulationOptions) -> Self {
        let kernel = CubicKernel::for_particle_radius(world.particle_radius);
        let density_params = DensityParams::new(kernel, world.particle_radius, &world.materials);
        let mut particles = ParticleSystem::new(world.fluid, world.solid, world.boundary);
        let mut boundary_search = options.search.create();
        // Boundaries are static here: sort them once for locality and index them once.
        if !particles.boundary.is_empty() {
            let order = morton_order(&particles.boundary.position, kernel.h());
            particles.boundary.permute(&order);
            boundary_search.build(&particles.boundary.position, kernel.h());
        }
        let n = particles.n_dynamic();
        let mut sim = Self {
            name: world.name,
            particle_radius: world.particle_radius,
            materials: world.materials,
            settings: world.settings,
            domain: world.domain,
            particles,
            dynamic_search: options.search.create(),
            boundary_search,
            options,
            kernel,
            density_params,
            pressure: PressureSolver::default(),
            previous_change: vec![Vector3::zeros(); n],
            density_hat: vec![1.0; n],
            time: 0.0,
            stats: RunStats::default(),
            last: StepReport::default(),
        };
        sim.reorder_fluid();
        sim
    }

    /// Δt for the next step (MODEL.md §5).
    pub fn next_dt(&self) -> f64 {
        match self.settings.time_step {
            TimeStepControl::Fixed(dt) => dt,
            TimeStepControl::Cfl { factor, min, max, .. } => {
                let vmax = self.max_speed();
                if vmax <= 0.0 {
                    max
                } else {
                    (factor * 0.4 * 2.0 * self.particle_radius / vmax).clamp(min, max)
                }
            }
        }
    }

    /// Advance one step.
    pub fn step(&mut self) -> Result<&StepReport, StepError> {
        let dt = self.next_dt();
        let mut clock = PhaseClock::start();
        if self.options.reorder_every > 0 && self.stats.steps > 0 && self.stats.steps % self.options.reorder_every == 0 {
            self.reorder_fluid();
        }
        let neighborhoods = Neighborhoods::find(
            &self.particles,
            self.kernel.h(),
            self.dynamic_search.as_mut(),
            Some(self.boundary_search.as_ref()),
        );
        clock.lap(PhaseKind::Neighbors);

        let pairs = DensityPairs::compute(&self.particles, &neighborhoods, &self.density_params);
        clock.lap(PhaseKind::Density);

        let ctx = StepContext {
            particles: &self.particles,
            neighborhoods: &neighborhoods,
            density_hat: &pairs.density_hat,
            kernel: self.kernel,
            volume0: self.density_params.volume0,
            materials: &self.materials,
            settings: &self.settings,
            dt,
            porous: None,
        };
        let blocks = build_blocks(&ctx);
        let cg = self.solve_nonpressure(&blocks, dt)?;
        drop(blocks);
        clock.lap(PhaseKind::NonPressure);

        self.apply_gravity(dt);
        let pressure_settings = PressureSettings {
            min_iterations: self.settings.pressure_min_iterations,
            max_iterations: self.settings.pressure_max_iterations,
            max_error_percent: self.settings.pressure_max_error_percent,
            ..Default::default()
        };
        let pressure = self.pressure.solve(&mut self.particles, &pairs, dt, &pressure_settings, self.materials.len());
        clock.lap(PhaseKind::Pressure);

        self.integrate(dt);
        self.density_hat = pairs.density_hat;
        if let Some(particle) = self.first_non_finite() {
            return Err(StepError::NotFinite { phase: "integration", particle });
        }
        clock.lap(PhaseKind::Integration);

        self.time += dt;
        self.last = StepReport { dt, cg, pressure, times: clock.finish() };
        self.stats.record(&self.last);
        Ok(&self.last)
    }

    /// The non-pressure solve of Eq. 5 in change form (see `cg`).
    fn solve_nonpressure(
        &mut self,
        blocks: &[Box<dyn Block>],
        dt: f64,
    ) -> Result<Vec<(&'static str, CgReport)>, StepError> {
        if blocks.is_empty() {
            return Ok(Vec::new());
        }
        let set = &self.particles.dynamic;
        let fixed = self.particles.has_fixed().then_some(&set.fixed[..]);
        let op = SystemOperator::new(blocks, &set.mass, dt, fixed);
        let v0 = &set.velocity;
        // rhs = Δt (A v + b); momentum form M v + Δt b only for the report.
        let mut force = vec![Vector3::zeros(); v0.len()];
        op.force_product(v0, &mut force);
        let mut b = vec![Vector3::zeros(); v0.len()];
        for block in blocks {
            block.add_rhs(&mut b);
        }
        let is_fixed = |k: usize| fixed.is_some_and(|f| f[k]);
        let rhs: Vec<Vector3<f64>> = (0..v0.len())
            .into_par_iter()
            .map(|k| if is_fixed(k) { Vector3::zeros() } else { (force[k] + b[k]) * dt })
            .collect();
        let momentum: Vec<Vector3<f64>> =
            (0..v0.len()).into_par_iter().map(|k| v0[k] * set.mass[k] + b[k] * dt).collect();
        let mut delta = if self.options.cg_warm_start {
            let mut d = self.previous_change.clone();
            d.resize(v0.len(), Vector3::zeros());
            for (k, dk) in d.iter_mut().enumerate() {
                if is_fixed(k) {
                    *dk = Vector3::zeros();
                }
            }
            d
        } else {
            vec![Vector3::zeros(); v0.len()]
        };
        let settings = CgSettings {
            tolerance: self.settings.cg_tolerance,
            max_iterations: self.settings.cg_max_iterations,
            ..self.options.cg
        };
        let report = solve_change(&op, &rhs, &mut delta, norm(&momentum), &settings).map_err(|failure| {
            StepError::NonPressure { block_names: blocks.iter().map(|b| b.name()).collect(), failure }
        })?;
        drop(op);
        let velocity = &mut self.particles.dynamic.velocity;
        velocity.par_iter_mut().zip(delta.par_iter()).for_each(|(v, d)| *v += d);
        self.previous_change = delta;
        Ok(vec![("coupled", report)])
    }

    fn apply_gravity(&mut self, dt: f64) {
        let g = self.settings.gravity * dt;
        let set = &mut self.particles.dynamic;
        set.velocity.par_iter_mut().zip(set.fixed.par_iter()).for_each(|(v, &fixed)| {
            if !fixed {
                *v += g;
            }
        });
    }

    /// `v ← v + Δt a_p`, `x ← x + Δt v` (MODEL.md §4).
    fn integrate(&mut self, dt: f64) {
        let acc = &self.pressure.acceleration;
        let set = &mut self.particles.dynamic;
        set.velocity
            .par_iter_mut()
            .zip(set.position.par_iter_mut())
            .zip(set.fixed.par_iter())
            .zip(acc.par_iter())
            .for_each(|(((v, x), &fixed), a)| {
                if !fixed {
                    *v += a * dt;
                    *x += *v * dt;
                }
            });
    }

    /// Sort fluid particles along a Morton curve (solids keep their order:
    /// their rest neighbourhoods refer to it).
    fn reorder_fluid(&mut self) {
        let nf = self.particles.n_fluid;
        if nf < 2 {
            return;
        }
        let mut order = morton_order(&self.particles.dynamic.position[..nf], self.kernel.h());
        order.extend(nf as u32..self.particles.n_dynamic() as u32);
        self.particles.dynamic.permute(&order);
        self.previous_change = gather(&self.previous_change, &order);
        self.density_hat = gather(&self.density_hat, &order);
    }

    fn first_non_finite(&self) -> Option<usize> {
        let set = &self.particles.dynamic;
        (0..set.len()).into_par_iter().find_first(|&k| {
            !(set.position[k].iter().all(|v| v.is_finite()) && set.velocity[k].iter().all(|v| v.is_finite()))
        })
    }

    pub fn max_speed(&self) -> f64 {
        self.particles.dynamic.velocity.par_iter().map(|v| v.norm()).reduce(|| 0.0, f64::max)
    }

    pub fn kinetic_energy(&self) -> f64 {
        let set = &self.particles.dynamic;
        set.velocity.par_iter().zip(set.mass.par_iter()).map(|(v, m)| 0.5 * m * v.norm_squared()).sum()
    }

    /// Density in kg/m³ of dynamic particle `k` at the last step.
    pub fn density(&self, k: usize) -> f64 {
        self.materials.get(self.particles.dynamic.material[k]).density0 * self.density_hat[k]
    }

    /// Pressure in Pa of dynamic particle `k`: `p = ρ⁰ ρ̂² p̃` (MODEL.md §4).
    pub fn pressure_pa(&self, k: usize) -> f64 {
        let rho_hat = self.density_hat[k];
        self.materials.get(self.particles.dynamic.material[k]).density0 * rho_hat * rho_hat
            * self.particles.dynamic.pressure[k]
    }

    /// Dynamic particles outside the scene's domain.
    pub fn particles_outside_domain(&self) -> usize {
        match &self.domain {
            Some(d) => self.particles.dynamic.position.par_iter().filter(|p| !d.contains(p)).count(),
            None => 0,
        }
    }

    pub fn fluid_mass(&self) -> f64 {
        self.particles.dynamic.mass[self.particles.fluid_range()].iter().sum()
    }

    pub fn solid_mass(&self) -> f64 {
        self.particles.dynamic.mass[self.particles.solid_range()].iter().sum()
    }
}

/// Every block the scene needs this step; nothing for terms it does not use.
fn build_blocks(ctx: &StepContext) -> Vec<Box<dyn Block>> {
    viscosity_blocks(ctx)
}
