//! The JSON summary of a run (`sph run --summary FILE`, and the Python
//! package's `Simulation.summary()`).
//!
//! Timings (ms) and iteration counts are per-step averages over the run;
//! density errors, speeds and energies are those of the last step / final
//! state. Non-finite numbers are written as `null`.

use serde::Serialize;
use sph_solve::{PhaseKind, Simulation};

/// Facts about a run that the simulation does not hold.
#[derive(Clone, Debug, Default)]
pub struct RunInfo {
    pub scene_file: String,
    pub description: Option<String>,
    pub warnings: Vec<String>,
    pub threads: usize,
    /// The simulated end time the run aimed for (None with `--steps`).
    pub end_time: Option<f64>,
    /// Frames written.
    pub frames: usize,
    /// Wall-clock seconds of the whole command (loading, steps, output).
    pub wall_s: f64,
    /// The step error that stopped the run, if any.
    pub error: Option<String>,
    /// A step produced NaN or infinity.
    pub non_finite: bool,
    /// Frames whose surfaces were reconstructed, and the seconds that took.
    pub surface_frames: usize,
    pub surface_s: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub scene: String,
    pub scene_file: String,
    pub description: Option<String>,
    pub mode: &'static str,
    pub particle_radius: f64,
    pub threads: usize,
    pub fluid_particles: usize,
    pub solid_particles: usize,
    pub boundary_particles: usize,
    pub steps: usize,
    pub sim_time: f64,
    pub end_time: Option<f64>,
    pub dt_avg_ms: f64,
    pub step_ms: f64,
    pub neighbor_ms: f64,
    pub density_ms: f64,
    pub nonpressure_ms: f64,
    pub nonpressure_iterations: f64,
    pub pressure_ms: f64,
    pub pressure_iterations: f64,
    pub integration_ms: f64,
    pub max_cg_iterations: usize,
    pub max_pressure_iterations: usize,
    /// Steps whose non-pressure CG stopped at its iteration cap.
    pub cg_max_iterations_hit: usize,
    /// Steps whose pressure solve stopped at its iteration cap.
    pub pressure_max_iterations_hit: usize,
    /// Largest honest force residual `‖r‖ / ‖Δt (A v + b)‖` over the steps.
    pub nonpressure_residual_max: f64,
    pub density_error_avg_percent: f64,
    pub density_error_max_percent: f64,
    /// Average over-pressure of the last step (% of ρ⁰, see
    /// `PressureReport::over_pressure_avg_percent`).
    pub over_pressure_avg_percent: f64,
    /// Largest per-step average density error over the run.
    pub density_error_avg_percent_run_max: f64,
    pub max_speed: f64,
    pub kinetic_energy: f64,
    pub finite: bool,
    pub error: Option<String>,
    pub fluid_mass: f64,
    pub solid_mass: f64,
    pub particles_outside_domain: usize,
    /// Particles that were ever faster than a free fall from the top of the domain.
    pub ejected_particles: usize,
    /// Average saturation of the solid particles.
    pub saturation_avg: f64,
    /// Fraction of fluid particles inside porous solids.
    pub fluid_in_solid: f64,
    pub frames: usize,
    /// Frames with surface meshes (`--surface`) by this process, and the
    /// reconstruction's milliseconds per such frame (0 without).
    pub surface_frames: usize,
    pub surface_ms_per_frame: f64,
    pub wall_s: f64,
    pub warnings: Vec<String>,
}

impl Summary {
    pub fn collect(sim: &Simulation, info: &RunInfo) -> Self {
        let stats = &sim.stats;
        let ms = |phase: PhaseKind| 1e3 * stats.per_step(stats.times.get(phase));
        let finite_state = sim
            .particles
            .dynamic
            .position
            .iter()
            .chain(&sim.particles.dynamic.velocity)
            .all(|v| v.iter().all(|c| c.is_finite()));
        Self {
            scene: sim.name.clone(),
            scene_file: info.scene_file.clone(),
            description: info.description.clone(),
            mode: sim.settings.mode.name(),
            particle_radius: sim.particle_radius,
            threads: info.threads,
            fluid_particles: sim.particles.n_fluid,
            solid_particles: sim.particles.n_solid(),
            boundary_particles: sim.particles.boundary.len(),
            steps: stats.steps,
            sim_time: sim.time,
            end_time: info.end_time,
            dt_avg_ms: 1e3 * stats.per_step(stats.sim_time),
            step_ms: 1e3 * stats.per_step(stats.times.total()),
            neighbor_ms: ms(PhaseKind::Neighbors),
            density_ms: ms(PhaseKind::Density),
            nonpressure_ms: ms(PhaseKind::NonPressure),
            nonpressure_iterations: stats.per_step(stats.cg_iterations as f64),
            pressure_ms: ms(PhaseKind::Pressure),
            pressure_iterations: stats.per_step(stats.pressure_iterations as f64),
            integration_ms: ms(PhaseKind::Integration),
            max_cg_iterations: stats.max_cg_iterations,
            max_pressure_iterations: stats.max_pressure_iterations,
            cg_max_iterations_hit: stats.cg_max_iterations_hit,
            pressure_max_iterations_hit: stats.pressure_max_iterations_hit,
            nonpressure_residual_max: stats.max_force_residual,
            density_error_avg_percent: sim.last.pressure.density_error_avg_percent,
            density_error_max_percent: sim.last.pressure.density_error_max_percent,
            over_pressure_avg_percent: sim.last.pressure.over_pressure_avg_percent,
            density_error_avg_percent_run_max: stats.max_density_error_avg_percent,
            max_speed: sim.max_speed(),
            kinetic_energy: sim.kinetic_energy(),
            finite: !info.non_finite && finite_state,
            error: info.error.clone(),
            // `+ 0.0` turns the -0.0 of an empty sum into 0.
            fluid_mass: sim.fluid_mass() + 0.0,
            solid_mass: sim.solid_mass() + 0.0,
            particles_outside_domain: sim.particles_outside_domain(),
            ejected_particles: sim.ejected_particles(),
            saturation_avg: sim.saturation_avg(),
            fluid_in_solid: sim.fluid_in_solid(),
            frames: info.frames,
            surface_frames: info.surface_frames,
            surface_ms_per_frame: if info.surface_frames > 0 {
                1e3 * info.surface_s / info.surface_frames as f64
            } else {
                0.0
            },
            wall_s: info.wall_s,
            warnings: info.warnings.clone(),
        }
    }

    /// As pretty JSON, one line per key, ending in a newline.
    pub fn to_json(&self) -> serde_json::Result<String> {
        let mut text = serde_json::to_string_pretty(self)?;
        text.push('\n');
        Ok(text)
    }
}
