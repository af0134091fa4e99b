//! Running a simulation for a measured stretch (a number of steps or a
//! simulated time) and what `sph bench` and `sph sweep` report of it: time by
//! phase, iterations, density errors and CG residuals, accumulated step by
//! step from the solver's step reports.

use sph_solve::{PhaseKind, PhaseTimes, Simulation, StepReport};
use std::time::Instant;

/// How long a measured run lasts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stretch {
    Steps(usize),
    /// Until this simulated time (s).
    Until(f64),
    /// Until the end of the first step in which the solves do work
    /// ([`does_work`]), or this simulated time (s) if none does before it.
    UntilWork(f64),
}

/// Whether a step's solves had anything to do: the non-pressure CG
/// iterated, or the pressure solve found the fluid compressed. Neither
/// holds while a scene is at rest on its initial lattice or falls as one
/// piece: no velocity differences for the viscosity, no strain for the
/// elasticity, no particle closer to its neighbours than the lattice.
pub fn does_work(report: &StepReport) -> bool {
    report.cg_iterations() > 0 || report.pressure.density_error_avg_percent > 0.0
}

/// What a run measured; per-step averages come from the sums.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Measured {
    pub steps: usize,
    pub sim_time: f64,
    /// Wall-clock seconds of the whole stretch (steps only, no set-up).
    pub wall_seconds: f64,
    pub times: PhaseTimes,
    pub cg_iterations: usize,
    pub pressure_iterations: usize,
    /// Sum over steps of the step's average density error (% of ρ⁰).
    density_error_avg_sum: f64,
    /// Largest average density error of any step (% of ρ⁰).
    pub density_error_avg_max: f64,
    /// Largest single-particle density error of any step (% of ρ⁰).
    pub density_error_max: f64,
    /// Sum over steps of the average over-pressure (% of ρ⁰).
    over_pressure_avg_sum: f64,
    /// Sum and largest of the honest (force) CG residual per step.
    force_residual_sum: f64,
    pub force_residual_max: f64,
    /// Largest residual in the reference implementation's measure.
    pub momentum_residual_max: f64,
    pub cg_limit_steps: usize,
    pub pressure_limit_steps: usize,
    /// Steps in which the solves did work ([`does_work`]).
    pub working_steps: usize,
    /// Steps whose neighbour lists were searched afresh (the others
    /// filtered reused candidates).
    pub neighbor_searches: usize,
    /// CG iterations and seconds of the solves of the solid system alone
    /// (split and ren2021 modes: the elasticity).
    pub solid_cg_iterations: usize,
    pub solid_solve_seconds: f64,
    /// Why the run stopped early, if it did.
    pub error: Option<String>,
}

impl Measured {
    fn record(&mut self, report: &StepReport) {
        self.steps += 1;
        self.sim_time += report.dt;
        self.times.add(&report.times);
        self.cg_iterations += report.cg_iterations();
        let (iterations, seconds) = report.solve_of("solid");
        self.solid_cg_iterations += iterations;
        self.solid_solve_seconds += seconds;
        self.pressure_iterations += report.pressure.iterations;
        let p = &report.pressure;
        self.density_error_avg_sum += p.density_error_avg_percent;
        self.density_error_avg_max = self.density_error_avg_max.max(p.density_error_avg_percent);
        self.density_error_max = self.density_error_max.max(p.density_error_max_percent);
        self.over_pressure_avg_sum += p.over_pressure_avg_percent;
        let force = report.force_residual();
        self.force_residual_sum += force;
        self.force_residual_max = self.force_residual_max.max(force);
        self.momentum_residual_max = self.momentum_residual_max.max(report.momentum_residual());
        self.cg_limit_steps += report.cg_hit_limit() as usize;
        self.pressure_limit_steps += p.hit_limit as usize;
        self.working_steps += does_work(report) as usize;
        self.neighbor_searches += report.fresh_neighbor_search as usize;
    }

    fn per_step(&self, total: f64) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            total / self.steps as f64
        }
    }

    /// Mean ms per step of one phase.
    pub fn phase_ms(&self, phase: PhaseKind) -> f64 {
        1e3 * self.per_step(self.times.get(phase))
    }

    /// Mean ms per step of all phases together.
    pub fn step_ms(&self) -> f64 {
        1e3 * self.per_step(self.times.total())
    }

    /// Mean time step in ms.
    pub fn dt_ms(&self) -> f64 {
        1e3 * self.per_step(self.sim_time)
    }

    pub fn cg_iterations_per_step(&self) -> f64 {
        self.per_step(self.cg_iterations as f64)
    }

    /// Mean CG iterations and ms per step of the solid system's solves.
    pub fn solid_solve_per_step(&self) -> (f64, f64) {
        (
            self.per_step(self.solid_cg_iterations as f64),
            1e3 * self.per_step(self.solid_solve_seconds),
        )
    }

    pub fn pressure_iterations_per_step(&self) -> f64 {
        self.per_step(self.pressure_iterations as f64)
    }

    /// Mean over steps of the average density error (% of ρ⁰).
    pub fn density_error_avg_mean(&self) -> f64 {
        self.per_step(self.density_error_avg_sum)
    }

    /// Mean over steps of the average over-pressure (% of ρ⁰).
    pub fn over_pressure_avg_mean(&self) -> f64 {
        self.per_step(self.over_pressure_avg_sum)
    }

    /// Mean over steps of the honest CG residual.
    pub fn force_residual_mean(&self) -> f64 {
        self.per_step(self.force_residual_sum)
    }

    /// No step of the run did work ([`does_work`]): it timed the scene at
    /// rest, where the iteration counts, errors and costs say nothing of
    /// the scene in motion.
    pub fn at_rest(&self) -> bool {
        self.steps > 0 && self.working_steps == 0
    }

    /// Wall-clock seconds per simulated second.
    pub fn seconds_per_simulated_second(&self) -> f64 {
        if self.sim_time > 0.0 {
            self.wall_seconds / self.sim_time
        } else {
            f64::NAN
        }
    }
}

#[cfg(test)]
impl Measured {
    /// A run of `steps` steps of 1 ms with these phase seconds and iterations.
    pub fn synthetic(
        steps: usize,
        seconds: [f64; 6],
        cg_iterations: usize,
        pressure_iterations: usize,
    ) -> Self {
        Self {
            steps,
            sim_time: 1e-3 * steps as f64,
            wall_seconds: seconds.iter().sum(),
            times: PhaseTimes { seconds },
            cg_iterations,
            pressure_iterations,
            working_steps: if cg_iterations > 0 { steps } else { 0 },
            ..Self::default()
        }
    }

    /// Make every step's average density error `percent`.
    pub fn force_density_error_for_tests(&mut self, percent: f64) {
        self.density_error_avg_sum = percent * self.steps as f64;
        self.density_error_avg_max = percent;
        if percent > 0.0 {
            self.working_steps = self.steps;
        }
    }
}

/// Step `sim` for `stretch`; a failing step ends the run and is recorded.
pub fn measure(sim: &mut Simulation, stretch: Stretch) -> Measured {
    crate::run::on_pool(|| measure_here(sim, stretch))
}

fn measure_here(sim: &mut Simulation, stretch: Stretch) -> Measured {
    let mut out = Measured::default();
    let start = Instant::now();
    loop {
        let done = match stretch {
            Stretch::Steps(n) => out.steps >= n,
            // Half a step of slack so that rounding in the summed Δt does
            // not add a step.
            Stretch::Until(t) => sim.time + 0.5 * sim.next_dt() >= t,
            Stretch::UntilWork(t) => out.working_steps > 0 || sim.time + 0.5 * sim.next_dt() >= t,
        };
        if done {
            break;
        }
        match sim.step() {
            Ok(report) => {
                let report = report.clone();
                out.record(&report);
            }
            Err(e) => {
                out.error = Some(e.to_string());
                break;
            }
        }
    }
    out.wall_seconds = start.elapsed().as_secs_f64();
    out
}
