//! `sph sweep`: speed against error for one scene. Each of CG tolerance,
//! pressure tolerance and Δt is swept on its own (the other two at the
//! scene's values), in every requested solve mode, for the same simulated
//! time; each run records the cost (wall seconds per simulated second) and
//! its errors: mean and largest density error, the honest CG residual
//! reached, and the RMS deviation of the final particle positions (units of
//! r) from a run with that parameter tight (`--reference`) in the same mode,
//! and, for split runs, from the coupled one. Writes `sweep.csv` and the
//! plot `sweep.png` (`plot.rs`).

mod plot;

use crate::cli::SweepArgs;
use crate::error::CliError;
use crate::measure::{measure, Measured, Stretch};
use crate::output::{check_writable, write_atomic};
use crate::run::setup_threads;
use crate::scenes::check_time_step;
use crate::scenes::{self, ResolvedScene};
use sph_core::nalgebra::Vector3;
use sph_core::scene::SceneOverrides;
use sph_core::world::{SolveMode, TimeStepControl, World};
use sph_solve::{Simulation, SimulationOptions};
use std::fmt::Write as _;
use std::path::Path;

/// The swept parameter of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parameter {
    CgTolerance,
    PressureTolerance,
    TimeStep,
}

impl Parameter {
    pub fn name(self) -> &'static str {
        match self {
            Parameter::CgTolerance => "cg_tolerance",
            Parameter::PressureTolerance => "pressure_tolerance",
            Parameter::TimeStep => "dt",
        }
    }

    fn get(self, s: Setting) -> f64 {
        match self {
            Parameter::CgTolerance => s.cg_tolerance,
            Parameter::PressureTolerance => s.pressure_tolerance,
            Parameter::TimeStep => s.dt,
        }
    }

    fn set(self, mut s: Setting, value: f64) -> Setting {
        match self {
            Parameter::CgTolerance => s.cg_tolerance = value,
            Parameter::PressureTolerance => s.pressure_tolerance = value,
            Parameter::TimeStep => s.dt = value,
        }
        s
    }
}

/// The solver settings one run uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setting {
    pub cg_tolerance: f64,
    /// Average density error allowed, % of ρ⁰.
    pub pressure_tolerance: f64,
    pub dt: f64,
}

/// One run of the sweep.
#[derive(Clone, Debug)]
pub struct SweepRun {
    pub mode: SolveMode,
    pub parameter: Parameter,
    pub value: f64,
    pub setting: Setting,
    pub measured: Measured,
    /// The tight run of this parameter and mode.
    pub reference: bool,
    /// RMS of |x - x_reference| over the dynamic particles at the end, in
    /// units of r, against the tight run of the same parameter and mode.
    pub deviation_r: f64,
    /// The same against the coupled tight run of this parameter (equal to
    /// `deviation_r` for coupled runs; NaN where no coupled run was made).
    pub deviation_from_coupled_r: f64,
}

/// Final positions by particle id.
fn positions_by_id(sim: &Simulation) -> Vec<Vector3<f64>> {
    let set = &sim.particles.dynamic;
    let mut by_id: Vec<(u32, Vector3<f64>)> = set
        .id
        .iter()
        .copied()
        .zip(set.position.iter().copied())
        .collect();
    by_id.sort_unstable_by_key(|(id, _)| *id);
    by_id.into_iter().map(|(_, x)| x).collect()
}

fn rms_deviation(a: &[Vector3<f64>], b: &[Vector3<f64>], r: f64) -> f64 {
    if a.is_empty() || a.len() != b.len() {
        return f64::NAN;
    }
    let sum: f64 = a.iter().zip(b).map(|(x, y)| (x - y).norm_squared()).sum();
    (sum / a.len() as f64).sqrt() / r
}

fn apply(world: &mut World, setting: &Setting) {
    let s = &mut world.settings;
    s.cg_tolerance = setting.cg_tolerance;
    s.pressure_max_error_percent = setting.pressure_tolerance;
    s.time_step = TimeStepControl::Fixed(setting.dt);
}

/// The scene's own settings; a CFL scene is swept around its largest step.
fn scene_setting(world: &World) -> Setting {
    let s = &world.settings;
    Setting {
        cg_tolerance: s.cg_tolerance,
        pressure_tolerance: s.pressure_max_error_percent,
        dt: match s.time_step {
            TimeStepControl::Fixed(dt) => dt,
            TimeStepControl::Cfl { max, .. } => max,
        },
    }
}

struct Runner<'a> {
    scene: &'a ResolvedScene,
    radius: Option<f64>,
    until: f64,
    quiet: bool,
}

impl Runner<'_> {
    fn load(&self, mode: SolveMode) -> Result<World, CliError> {
        let overrides = SceneOverrides {
            particle_radius: self.radius,
            mode: Some(mode),
        };
        let loaded = scenes::load(self.scene, &overrides)?;
        check_time_step(&loaded.world.settings.time_step)?;
        Ok(loaded.world)
    }

    fn run(
        &self,
        mode: SolveMode,
        setting: Setting,
    ) -> Result<(Measured, Vec<Vector3<f64>>, f64), CliError> {
        let mut world = self.load(mode)?;
        apply(&mut world, &setting);
        let r = world.particle_radius;
        let mut sim = Simulation::new(world, SimulationOptions::default());
        let measured = measure(&mut sim, Stretch::Until(self.until));
        if !self.quiet {
            eprintln!(
                "sweep: {} {}, CG tol {:e}, pressure {} %, dt {} s: {:.2} s per simulated s, {} steps{}",
                self.scene.name,
                mode.name(),
                setting.cg_tolerance,
                setting.pressure_tolerance,
                setting.dt,
                measured.seconds_per_simulated_second(),
                measured.steps,
                measured
                    .error
                    .as_ref()
                    .map_or(String::new(), |e| format!(", failed: {e}"))
            );
        }
        Ok((measured, positions_by_id(&sim), r))
    }
}

pub fn sweep(args: &SweepArgs) -> Result<(), CliError> {
    let threads = setup_threads(args.threads)?;
    let [reference_cg, reference_p, reference_dt] = args.reference[..] else {
        return Err(CliError::input(format!(
            "--reference takes three values CG,P,DT, got {}",
            args.reference.len()
        )));
    };
    let scene = scenes::resolve(&args.scene)?;
    let out_dir = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join("sweep").join(&scene.name));
    let csv_path = out_dir.join("sweep.csv");
    let png_path = out_dir.join("sweep.png");
    check_writable(&csv_path, "sweep table")?;
    check_writable(&png_path, "sweep plot")?;
    let runner = Runner {
        scene: &scene,
        radius: args.radius,
        until: args.until,
        quiet: args.quiet,
    };
    let base = scene_setting(&runner.load(SolveMode::Coupled)?);
    let tight = Setting {
        cg_tolerance: reference_cg,
        pressure_tolerance: reference_p,
        dt: reference_dt,
    };
    let modes: Vec<SolveMode> = args.mode.iter().map(|&m| m.into()).collect();
    let sweeps: [(Parameter, &[f64]); 3] = [
        (Parameter::CgTolerance, &args.cg_tol),
        (Parameter::PressureTolerance, &args.pressure_tol),
        (Parameter::TimeStep, &args.dt),
    ];
    let mut runs = Vec::new();
    let mut r = f64::NAN;
    for (parameter, values) in sweeps {
        // Each parameter's error is measured against a run that differs from
        // the scene only in that parameter, set tight, in the same mode: the
        // other two parameters' own errors then cancel out and the curve
        // shows what this one costs. Split runs are also compared with the
        // coupled reference (their splitting error).
        let reference_setting = parameter.set(base, parameter.get(tight));
        let mut coupled_reference: Option<Vec<Vector3<f64>>> = None;
        for &mode in &modes {
            let (reference, reference_positions, radius) = runner.run(mode, reference_setting)?;
            r = radius;
            if let Some(e) = &reference.error {
                return Err(CliError::Simulation(format!(
                    "the tight {} reference run ({}) failed: {e}",
                    parameter.name(),
                    mode.name()
                )));
            }
            if mode == SolveMode::Coupled {
                coupled_reference = Some(reference_positions.clone());
            }
            runs.push(SweepRun {
                mode,
                parameter,
                value: parameter.get(tight),
                setting: reference_setting,
                measured: reference,
                reference: true,
                deviation_r: 0.0,
                deviation_from_coupled_r: f64::NAN,
            });
            for &value in values {
                let setting = parameter.set(base, value);
                let (measured, positions, _) = runner.run(mode, setting)?;
                let failed = measured.error.is_some();
                let deviation = |to: &[Vector3<f64>]| {
                    if failed {
                        f64::NAN
                    } else {
                        rms_deviation(&positions, to, r)
                    }
                };
                runs.push(SweepRun {
                    mode,
                    parameter,
                    value,
                    setting,
                    reference: false,
                    deviation_r: deviation(&reference_positions),
                    deviation_from_coupled_r: coupled_reference
                        .as_deref()
                        .map_or(f64::NAN, deviation),
                    measured,
                });
            }
        }
    }
    write_atomic(&csv_path, csv(&runs).as_bytes())?;
    let title = format!(
        "{} r = {} m, {} s simulated, {threads} threads",
        scene.name, r, args.until
    );
    let png = plot::draw(&runs, &title).map_err(CliError::Simulation)?;
    write_atomic(&png_path, &png)?;
    println!(
        "sweep: {} runs, wrote {} and {}",
        runs.len(),
        csv_path.display(),
        png_path.display()
    );
    Ok(())
}

const CSV_HEADER: &str = "mode,parameter,value,reference,cg_tolerance,pressure_tolerance_percent,dt,steps,sim_time,wall_seconds,seconds_per_simulated_second,density_error_avg_mean_percent,density_error_avg_max_percent,density_error_max_percent,cg_force_residual_mean,cg_force_residual_max,cg_iterations_per_step,pressure_iterations_per_step,cg_limit_steps,pressure_limit_steps,position_deviation_rms_r,position_deviation_from_coupled_rms_r,error";

fn csv(runs: &[SweepRun]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{CSV_HEADER}");
    for run in runs {
        let m = &run.measured;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},\"{}\"",
            run.mode.name(),
            run.parameter.name(),
            run.value,
            run.reference,
            run.setting.cg_tolerance,
            run.setting.pressure_tolerance,
            run.setting.dt,
            m.steps,
            m.sim_time,
            m.wall_seconds,
            m.seconds_per_simulated_second(),
            m.density_error_avg_mean(),
            m.density_error_avg_max,
            m.density_error_max,
            m.force_residual_mean(),
            m.force_residual_max,
            m.cg_iterations_per_step(),
            m.pressure_iterations_per_step(),
            m.cg_limit_steps,
            m.pressure_limit_steps,
            run.deviation_r,
            run.deviation_from_coupled_r,
            m.error.as_deref().unwrap_or("").replace('"', "'"),
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deviation_is_rms_in_units_of_r() {
        let a = vec![Vector3::zeros(), Vector3::zeros()];
        let b = vec![Vector3::new(0.3, 0.0, 0.0), Vector3::new(0.0, 0.4, 0.0)];
        // sqrt((0.09 + 0.16) / 2) / 0.1
        let d = rms_deviation(&a, &b, 0.1);
        assert!((d - (0.125f64).sqrt() / 0.1).abs() < 1e-12, "{d}");
        assert!(rms_deviation(&a, &b[..1], 0.1).is_nan());
    }

    #[test]
    fn csv_rows_match_the_header() {
        let run = SweepRun {
            mode: SolveMode::Split,
            parameter: Parameter::TimeStep,
            value: 1e-3,
            setting: Setting {
                cg_tolerance: 1e-4,
                pressure_tolerance: 0.05,
                dt: 1e-3,
            },
            measured: Measured::default(),
            reference: false,
            deviation_r: 0.5,
            deviation_from_coupled_r: 0.7,
        };
        let text = csv(&[run]);
        let header = CSV_HEADER.split(',').count();
        for line in text.lines() {
            assert_eq!(line.split(',').count(), header, "{line}");
        }
    }
}
