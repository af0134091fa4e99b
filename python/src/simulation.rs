//! `porous_sph.Simulation`: a scene loaded as `sph run` loads it, stepped
//! from Python, with its fields as numpy arrays and its summary as a dict.

use crate::errors::{to_py, SceneError, SimulationError};
use crate::fields::Field;
use crate::threads;
use crate::views::{self, Exports};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sph_cli::error::CliError;
use sph_cli::scenes;
use sph_cli::summary::{RunInfo, Summary};
use sph_core::scene::SceneOverrides;
use sph_core::world::SolveMode;
use sph_solve::{Simulation as Solver, SimulationOptions, StepError};
use std::ffi::CString;
use std::time::{Duration, Instant};

/// A scene being simulated.
///
/// `Simulation(scene, radius=None, mode=None, threads=None)`: `scene` is a
/// scene file (JSON) or the name of a built-in scene (`dam_break`,
/// `capillary`, see `porous_sph.scenes()`); `radius` overrides the
/// particle radius in m, `mode` the non-pressure solve (`coupled`,
/// `split`, `ren2021`), `threads` the worker threads (default: one per
/// core). Bad input raises `SceneError` with the message `sph run` prints.
///
/// The fields (`positions`, `velocities`, `masses`, `ids`, `saturation`,
/// `porosity`) are read-only views over the simulation's buffers; a view
/// shows the state it was fetched at, also after later steps (the
/// simulation then goes on with a copy). `densities` and `pressures` are
/// computed from the state and are copies.
#[pyclass(module = "porous_sph")]
pub struct Simulation {
    solver: Solver,
    exports: Exports,
    pool: rayon::ThreadPool,
    scene_file: String,
    description: Option<String>,
    warnings: Vec<String>,
    /// The end time of the last `run(until=...)`, for the summary.
    end_time: Option<f64>,
    /// Loading and stepping, without the time between calls.
    busy: Duration,
    /// The message of the step that failed, if one did.
    error: Option<String>,
    non_finite: bool,
}

fn parse_mode(mode: &str) -> PyResult<SolveMode> {
    match mode {
        "coupled" => Ok(SolveMode::Coupled),
        "split" => Ok(SolveMode::Split),
        "ren2021" => Ok(SolveMode::Ren2021),
        other => Err(SceneError::new_err(format!(
            "mode {other:?}: not one of coupled, split, ren2021"
        ))),
    }
}

impl Simulation {
    /// One step on the pool, without the GIL. The only change of the
    /// solver: every field that a live view reads is handed to its views
    /// first.
    fn step_once(&mut self, py: Python<'_>) -> PyResult<()> {
        let started = Instant::now();
        self.exports.release(&mut self.solver);
        let (pool, solver) = (&self.pool, &mut self.solver);
        let result = py.detach(|| pool.install(|| solver.step().map(|_| ())));
        self.busy += started.elapsed();
        result.map_err(|e| self.failed(e))
    }

    /// The step error as `sph run` reports it.
    fn failed(&mut self, e: StepError) -> PyErr {
        self.non_finite = matches!(e, StepError::NotFinite { .. });
        self.error = Some(e.to_string());
        to_py(CliError::Simulation(format!(
            "step {} at t = {:.6} s failed: {e}",
            self.solver.stats.steps + 1,
            self.solver.time
        )))
    }

    fn field<'py>(slf: &Bound<'py, Self>, field: Field) -> PyResult<Option<Bound<'py, PyAny>>> {
        let mut this = slf.try_borrow_mut()?;
        let slot = this.exports.slot(field);
        let Some(buffer) = field.buffer(&this.solver) else {
            return Ok(None);
        };
        let name = match field {
            Field::Position => "positions",
            Field::Velocity => "velocities",
            Field::Mass => "masses",
            Field::Id => "ids",
            Field::Saturation => "saturation",
            Field::Porosity => "porosity",
        };
        // SAFETY: the buffer belongs to `slf`'s solver, which changes only
        // in `step_once`, and that moves the buffer into `slot` first.
        unsafe { views::view(slf.as_any(), slot, name, buffer) }.map(Some)
    }
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (scene, radius=None, mode=None, threads=None))]
    fn new(
        py: Python<'_>,
        scene: &str,
        radius: Option<f64>,
        mode: Option<&str>,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        let started = Instant::now();
        if let Some(r) = radius {
            if !(r.is_finite() && r > 0.0) {
                return Err(SceneError::new_err(format!(
                    "radius = {r}: a particle radius is a positive number of metres"
                )));
            }
        }
        let overrides = SceneOverrides {
            particle_radius: radius,
            mode: mode.map(parse_mode).transpose()?,
        };
        let pool = threads::pool(threads)?;
        let resolved = scenes::resolve(scene).map_err(to_py)?;
        let loaded = scenes::load(&resolved, &overrides).map_err(to_py)?;
        scenes::check_time_step(&loaded.world.settings.time_step).map_err(to_py)?;
        for w in &loaded.warnings {
            let message = CString::new(w.replace('\0', " ")).expect("no NUL left");
            PyErr::warn(
                py,
                &py.get_type::<pyo3::exceptions::PyUserWarning>(),
                &message,
                1,
            )?;
        }
        let world = loaded.world;
        let solver =
            py.detach(|| pool.install(|| Solver::new(world, SimulationOptions::default())));
        Ok(Self {
            solver,
            exports: Exports::default(),
            pool,
            scene_file: resolved.path.display().to_string(),
            description: loaded.description,
            warnings: loaded.warnings,
            end_time: None,
            busy: started.elapsed(),
            error: None,
            non_finite: false,
        })
    }

    /// Take one time step.
    fn step(&mut self, py: Python<'_>) -> PyResult<()> {
        self.step_once(py)
    }

    /// Step until the simulated time reaches `until` (s), or take `steps`
    /// steps; exactly one of the two. Ctrl-C stops between steps.
    #[pyo3(signature = (until=None, steps=None))]
    fn run(&mut self, py: Python<'_>, until: Option<f64>, steps: Option<usize>) -> PyResult<()> {
        let end_step = match (until, steps) {
            (Some(t), None) if t.is_finite() => {
                self.end_time = Some(t);
                None
            }
            (Some(t), None) => {
                return Err(SceneError::new_err(format!(
                    "until = {t}: not a finite time"
                )))
            }
            (None, Some(n)) => Some(self.solver.stats.steps + n),
            _ => {
                return Err(SceneError::new_err(
                    "run takes one of until (a time in s) and steps (a count)",
                ))
            }
        };
        loop {
            let done = match (end_step, until) {
                (Some(n), _) => self.solver.stats.steps >= n,
                // A relative slack so that summed Δt round-off does not add
                // a step (as `sph run --until`).
                (None, Some(t)) => self.solver.time >= t * (1.0 - 1e-9),
                (None, None) => true,
            };
            if done {
                return Ok(());
            }
            self.step_once(py)?;
            py.check_signals()?;
        }
    }

    /// Simulated time in s.
    #[getter]
    fn time(&self) -> f64 {
        self.solver.time
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> usize {
        self.solver.stats.steps
    }

    /// Δt of the last step in s (0 before the first).
    #[getter]
    fn dt(&self) -> f64 {
        self.solver.last.dt
    }

    /// Δt the next step takes in s.
    #[getter]
    fn next_dt(&self) -> f64 {
        self.solver.next_dt()
    }

    /// The scene's name (the built-in name, or the file's stem).
    #[getter]
    fn name(&self) -> &str {
        &self.solver.name
    }

    #[getter]
    fn scene_file(&self) -> &str {
        &self.scene_file
    }

    #[getter]
    fn description(&self) -> Option<&str> {
        self.description.as_deref()
    }

    /// The loader's warnings (also issued as `UserWarning`s at load).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    #[getter]
    fn mode(&self) -> &'static str {
        self.solver.settings.mode.name()
    }

    /// Particle radius in m.
    #[getter]
    fn particle_radius(&self) -> f64 {
        self.solver.particle_radius
    }

    #[getter]
    fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Fluid particles: rows `0..n_fluid` of every field.
    #[getter]
    fn n_fluid(&self) -> usize {
        self.solver.particles.n_fluid
    }

    /// Solid particles: rows `n_fluid..n_fluid + n_solid`.
    #[getter]
    fn n_solid(&self) -> usize {
        self.solver.particles.n_solid()
    }

    #[getter]
    fn n_boundary(&self) -> usize {
        self.solver.particles.boundary.len()
    }

    /// Positions in m, (n, 3) float64, a read-only view.
    #[getter]
    fn positions<'py>(slf: &Bound<'py, Self>) -> PyResult<Option<Bound<'py, PyAny>>> {
        Self::field(slf, Field::Position)
    }

    /// Velocities in m/s, (n, 3) float64, a read-only view.
    #[getter]
    fn velocities<'py>(slf: &Bound<'py, Self>) -> PyResult<Option<Bound<'py, PyAny>>> {
        Self::field(slf, Field::Velocity)
    }

    /// Masses in kg, (n,) float64, a read-only view.
    #[getter]
    fn masses<'py>(slf: &Bound<'py, Self>) -> PyResult<Option<Bound<'py, PyAny>>> {
        Self::field(slf, Field::Mass)
    }

    /// Stable particle ids (the index at creation), (n,) uint32, a
    /// read-only view: rows are re-sorted during the run, ids are not.
    #[getter]
    fn ids<'py>(slf: &Bound<'py, Self>) -> PyResult<Option<Bound<'py, PyAny>>> {
        Self::field(slf, Field::Id)
    }

    /// Solid saturation in [0, 1] (0 for fluid rows), (n,) float64, a
    /// read-only view; None for a scene without porous coupling.
    #[getter]
    fn saturation<'py>(slf: &Bound<'py, Self>) -> PyResult<Option<Bound<'py, PyAny>>> {
        Self::field(slf, Field::Saturation)
    }

    /// Fluid porosity (1 for solid rows), (n,) float64, a read-only view;
    /// None for a scene without porous coupling.
    #[getter]
    fn porosity<'py>(slf: &Bound<'py, Self>) -> PyResult<Option<Bound<'py, PyAny>>> {
        Self::field(slf, Field::Porosity)
    }

    /// Densities in kg/m³ of the last step, (n,) float64, a copy (the
    /// simulation holds them relative to each material's rest density).
    #[getter]
    fn densities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let n = self.solver.particles.n_dynamic();
        PyArray1::from_vec(py, (0..n).map(|k| self.solver.density(k)).collect())
    }

    /// Pressures in Pa of the last step, (n,) float64, a copy (the
    /// simulation holds the pressure variable `p / (ρ⁰ ρ̂²)`).
    #[getter]
    fn pressures<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let n = self.solver.particles.n_dynamic();
        PyArray1::from_vec(py, (0..n).map(|k| self.solver.pressure_pa(k)).collect())
    }

    /// The run so far as `sph run --summary` writes it, as a dict.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let info = RunInfo {
            scene_file: self.scene_file.clone(),
            description: self.description.clone(),
            warnings: self.warnings.clone(),
            threads: self.pool.current_num_threads(),
            end_time: self.end_time,
            frames: 0,
            wall_s: self.busy.as_secs_f64(),
            error: self.error.clone(),
            non_finite: self.non_finite,
            surface_frames: 0,
            surface_s: 0.0,
        };
        let json = Summary::collect(&self.solver, &info)
            .to_json()
            .map_err(|e| SimulationError::new_err(format!("cannot encode the summary: {e}")))?;
        let value = py.import("json")?.call_method1("loads", (json,))?;
        Ok(value.cast_into::<PyDict>()?)
    }

    fn __repr__(&self) -> String {
        format!(
            "<porous_sph.Simulation {}: {} fluid, {} solid particles, r = {} m, t = {:.6} s after {} steps>",
            self.solver.name,
            self.solver.particles.n_fluid,
            self.solver.particles.n_solid(),
            self.solver.particle_radius,
            self.solver.time,
            self.solver.stats.steps
        )
    }
}
