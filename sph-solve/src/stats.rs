//! What one step reports and what a run accumulates for its summary.

use crate::cg::CgReport;
use crate::timers::PhaseTimes;
use sph_fluid::PressureReport;

/// The outcome of one time step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepReport {
    pub dt: f64,
    /// The non-pressure solves of this step (one when coupled).
    pub cg: Vec<(&'static str, CgReport)>,
    pub pressure: PressureReport,
    pub times: PhaseTimes,
    /// Whether the neighbour lists were searched afresh (false: filtered
    /// from candidates reused within the skin).
    pub fresh_neighbor_search: bool,
    /// Seconds of each non-pressure solve of `cg` (its right-hand side and
    /// CG), by the same names: the ren2021 mode's "solid" one is its
    /// elasticity alone, what Table 2 reports for Ren et al. 2021.
    pub solve_seconds: Vec<(&'static str, f64)>,
}

impl StepReport {
    /// Summed CG iterations of the step's non-pressure solves.
    pub fn cg_iterations(&self) -> usize {
        self.cg.iter().map(|(_, r)| r.iterations).sum()
    }

    /// Largest honest (force) residual among the step's solves.
    pub fn force_residual(&self) -> f64 {
        self.cg
            .iter()
            .map(|(_, r)| r.force_residual)
            .fold(0.0, f64::max)
    }

    /// Largest reference (momentum) residual among the step's solves.
    pub fn momentum_residual(&self) -> f64 {
        self.cg
            .iter()
            .map(|(_, r)| r.momentum_residual)
            .fold(0.0, f64::max)
    }

    /// CG iterations and seconds of the solve called `name` (0 without one).
    pub fn solve_of(&self, name: &str) -> (usize, f64) {
        let iterations = self
            .cg
            .iter()
            .filter(|(n, _)| *n == name)
            .map(|(_, r)| r.iterations)
            .sum();
        let seconds = self
            .solve_seconds
            .iter()
            .filter(|(n, _)| *n == name)
            .map(|(_, s)| s)
            .sum();
        (iterations, seconds)
    }

    pub fn cg_hit_limit(&self) -> bool {
        self.cg.iter().any(|(_, r)| r.hit_limit)
    }
}

/// Totals over a run, for per-step averages.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunStats {
    pub steps: usize,
    pub sim_time: f64,
    pub times: PhaseTimes,
    pub cg_iterations: usize,
    pub pressure_iterations: usize,
    pub max_cg_iterations: usize,
    pub max_pressure_iterations: usize,
    pub cg_max_iterations_hit: usize,
    pub pressure_max_iterations_hit: usize,
    pub max_force_residual: f64,
    pub max_density_error_avg_percent: f64,
}

impl RunStats {
    pub fn record(&mut self, step: &StepReport) {
        self.steps += 1;
        self.sim_time += step.dt;
        self.times.add(&step.times);
        let cg = step.cg_iterations();
        self.cg_iterations += cg;
        self.max_cg_iterations = self.max_cg_iterations.max(cg);
        self.pressure_iterations += step.pressure.iterations;
        self.max_pressure_iterations = self.max_pressure_iterations.max(step.pressure.iterations);
        self.cg_max_iterations_hit += step.cg_hit_limit() as usize;
        self.pressure_max_iterations_hit += step.pressure.hit_limit as usize;
        self.max_force_residual = self.max_force_residual.max(step.force_residual());
        self.max_density_error_avg_percent = self
            .max_density_error_avg_percent
            .max(step.pressure.density_error_avg_percent);
    }

    /// Average over steps of a per-run total (0 with no steps).
    pub fn per_step(&self, total: f64) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            total / self.steps as f64
        }
    }
}
