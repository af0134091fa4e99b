//! A scene turned into particles: what the solver starts from.

use crate::material::{Aabb, Materials};
use crate::params::TermParams;
use crate::particles::{BoundarySet, ParticleSet};
use nalgebra::Vector3;

/// How the non-pressure forces are solved (docs/model.md §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SolveMode {
    /// All blocks in one system (Algorithm 2).
    #[default]
    Coupled,
    /// Viscosity and elasticity on their own, porous coupling explicit (Algorithm 1).
    Split,
    /// The porous model of Ren, Xu, Li 2021 (docs/ren2021.md): fluid volumes
    /// scaled by their free fraction, absorption, Darcy flow and Biot pore
    /// pressure explicit; viscosity and elasticity solved on their own as
    /// in the split mode.
    Ren2021,
}

impl SolveMode {
    pub fn name(self) -> &'static str {
        match self {
            SolveMode::Coupled => "coupled",
            SolveMode::Split => "split",
            SolveMode::Ren2021 => "ren2021",
        }
    }
}

/// The non-pressure CG's preconditioner (docs/model.md §3, "Solver").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CgPreconditioner {
    /// The inverse of each particle's 3×3 diagonal block.
    #[default]
    BlockJacobi,
    /// Block-Jacobi plus an exact solve on each free elastic body's six
    /// rigid motions: for stiff bodies, whose rigid motions block-Jacobi
    /// cannot see (six more operator products a solve).
    RigidBodies,
}

impl CgPreconditioner {
    /// The scene key's value.
    pub fn name(self) -> &'static str {
        match self {
            CgPreconditioner::BlockJacobi => "block-jacobi",
            CgPreconditioner::RigidBodies => "rigid-bodies",
        }
    }
}

/// Time step control (docs/model.md §5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeStepControl {
    /// `cflMethod` 0: the fixed `timeStepSize`.
    Fixed(f64),
    /// `cflMethod` 1: `Δt = factor · 0.4 · 2r / max|v|` clamped to `[min, max]`.
    Cfl {
        factor: f64,
        min: f64,
        max: f64,
        initial: f64,
    },
}

/// Solver settings of a scene (`Configuration` and its `PIISPH` block).
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    pub time_step: TimeStepControl,
    /// Gravitational acceleration in m/s².
    pub gravity: Vector3<f64>,
    /// Add `Δt g` after the non-pressure solve, as the reference
    /// implementation does, instead of solving with `M g` in its right-hand
    /// side (`gravityAfterSolve`). The implicit drag then never sees gravity
    /// and steady seepage is `g Δt` faster than the drag law's Darcy speed:
    /// for reproducing the reference only.
    pub gravity_after_solve: bool,
    /// Carry the fluid's last-step pressure acceleration into the
    /// non-pressure solve as a known force (`pressureInSolve`, docs/model.md
    /// §4). The implicit drag and viscosity then act on the velocity the
    /// pressure will give, so steady seepage is the drag law's Darcy speed
    /// instead of lagging it by `-Δt a^p`; the pressure solve starts from
    /// the solved velocity less that known part and solves the whole
    /// pressure as before.
    pub pressure_in_solve: bool,
    /// Simulated end time in s (`stopAt`; None: run until told).
    pub stop_at: Option<f64>,
    /// Pressure solve: iteration bounds and the allowed average density error in percent.
    pub pressure_min_iterations: usize,
    pub pressure_max_iterations: usize,
    pub pressure_max_error_percent: f64,
    /// Non-pressure CG: relative tolerance on the force residual and iteration cap.
    pub cg_tolerance: f64,
    pub cg_max_iterations: usize,
    /// Non-pressure CG: the preconditioner (`preconditioner`).
    pub cg_preconditioner: CgPreconditioner,
    pub mode: SolveMode,
    /// The values of the scene keys the physics terms declare
    /// ([`crate::params`]), e.g. the porous coupling's coefficients.
    pub params: TermParams,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            time_step: TimeStepControl::Fixed(1e-3),
            gravity: Vector3::new(0.0, -9.81, 0.0),
            gravity_after_solve: false,
            pressure_in_solve: true,
            stop_at: None,
            pressure_min_iterations: 2,
            pressure_max_iterations: 100,
            pressure_max_error_percent: 0.05,
            cg_tolerance: 1e-4,
            // A safety net, not a budget: a stiff solid (E = 10 GPa, r 2.5 cm,
            // Δt 1 ms) needs up to ~210 iterations, and a capped CG can leave a
            // residual larger than the right-hand side (5.8 at 100).
            cg_max_iterations: 1000,
            cg_preconditioner: CgPreconditioner::BlockJacobi,
            mode: SolveMode::Coupled,
            params: TermParams::default(),
        }
    }
}

/// Everything the solver needs at t = 0.
#[derive(Clone, Debug)]
pub struct World {
    /// Scene name (file stem or built-in name).
    pub name: String,
    /// Particle radius r in m (`h = 4 r`, `V⁰ = (2r)³`).
    pub particle_radius: f64,
    pub materials: Materials,
    pub fluid: ParticleSet,
    pub solid: ParticleSet,
    pub boundary: BoundarySet,
    pub settings: Settings,
    /// The region particles may occupy (the container's inside, padded);
    /// particles outside it are counted as lost.
    pub domain: Option<Aabb>,
}

impl World {
    /// Sampling volume `V⁰ = (2r)³` (docs/model.md §1).
    pub fn sampling_volume(&self) -> f64 {
        (2.0 * self.particle_radius).powi(3)
    }
}
