//! The `Configuration` block: particle radius, time step control (docs/model.md
//! §5), gravity, end time, boundary method and the `PIISPH` solver block
//! (§3, §4), and the keys the physics terms declare ([`TermKeys`]) in
//! whichever block they sit. Absent keys take SPlisHSPlasH's defaults (a
//! term key its spec's default).

use super::error::SceneError;
use super::json::{Notes, Obj};
use super::term_keys::{
    ignored_by_mode, known_keys, read_term_keys, read_term_sections, section_obj, Level, ModeKeys,
};
use crate::params::{ParamAt, ParamError, TermKeys};
use crate::world::{CgPreconditioner, Settings, SolveMode, TimeStepControl};
use nalgebra::Vector3;
use serde_json::{Map, Value};

type Result<T> = std::result::Result<T, SceneError>;

const CONFIG_KEYS: &[&str] = &[
    "particleRadius",
    "timeStepSize",
    "gravitation",
    "cflMethod",
    "cflFactor",
    "cflMinTimeStepSize",
    "cflMaxTimeStepSize",
    "stopAt",
    "boundaryHandlingMethod",
    "gravityAfterSolve",
    "pressureInSolve",
    "PIISPH",
];

const SOLVER_KEYS: &[&str] = &[
    "minIterations",
    "maxIterations",
    "maxError",
    "mode",
    "cgTolerance",
    "cgMaxIterations",
    "preconditioner",
];

/// The modes that read `Configuration.pressureInSolve`: the ren2021 mode
/// applies the pressure after its solves, as the original.
const PRESSURE_IN_SOLVE_MODES: &[SolveMode] = &[SolveMode::Coupled, SolveMode::Split];

/// SPlisHSPlasH defaults.
const DEFAULT_RADIUS: f64 = 0.025;
const DEFAULT_TIME_STEP: f64 = 0.001;
/// Particle radii outside `[MIN_RADIUS, MAX_RADIUS]` m are refused: below,
/// particle volumes `(2r)³` and masses underflow towards 0; above, kernel
/// support and volumes overflow. Nothing this simulator models needs either.
pub(crate) const MIN_RADIUS: f64 = 1e-9;
pub(crate) const MAX_RADIUS: f64 = 1e6;

/// Physically meaningful ranges, checked when a scene loads (the README's
/// key table states them). Outside them a run cannot be right: a step
/// longer than a second moves particles through many supports, and the
/// solves lose every digit of the smaller terms.
pub mod limits {
    /// Largest time step (fixed, or the CFL bounds) in s.
    pub const MAX_TIME_STEP: f64 = 1.0;
    /// Largest gravity in m/s² (100 g).
    pub const MAX_GRAVITY: f64 = 1000.0;
    /// Rest densities in kg/m³.
    pub const MIN_DENSITY: f64 = 1e-3;
    pub const MAX_DENSITY: f64 = 1e6;
}

/// The error message for a radius outside the range, or None.
pub(crate) fn radius_problem(r: f64) -> Option<&'static str> {
    if r.is_nan() || r <= 0.0 {
        Some("must be positive")
    } else if !(MIN_RADIUS..=MAX_RADIUS).contains(&r) {
        Some("must be between 1e-9 m and 1e6 m")
    } else {
        None
    }
}

/// SPlisHSPlasH's default `cflMethod` is 1 (CFL).
const DEFAULT_CFL_METHOD: i64 = 1;

/// What `Configuration` says.
#[derive(Clone, Debug)]
pub(crate) struct Config {
    pub particle_radius: f64,
    pub settings: Settings,
    /// Paths of the mode-specific keys the scene gives, with the modes
    /// that read them.
    pub mode_keys: ModeKeys,
}

impl Config {
    /// One line for each set of modes naming the keys the scene gives that
    /// `mode` ignores and those modes read, if any.
    pub fn ignored_by_mode(&self, mode: SolveMode) -> Vec<String> {
        ignored_by_mode(&self.mode_keys, mode)
    }
}

/// The scene error for a term check's error `e`; `c` is `Configuration`
/// if the scene gives it.
pub(crate) fn param_error(c: Option<&Obj>, e: ParamError) -> SceneError {
    match e.at {
        ParamAt::Path(path) => SceneError::invalid(&path, e.value, &e.message),
        ParamAt::Key(section, key) => match c.map(|c| section_obj(c, section)) {
            Some(Ok(Some(o))) => o
                .ensure(false, key, e.value, &e.message)
                .expect_err("ensure(false) is an error"),
            _ => SceneError::invalid(
                &format!("Configuration.{section}.{key}"),
                e.value,
                &e.message,
            ),
        },
    }
}

/// Parse `Configuration` of `root` (all defaults if it is absent), with the
/// term keys `keys`.
pub(crate) fn parse_configuration(
    root: &Obj,
    keys: &[TermKeys],
    notes: &mut Notes,
) -> Result<Config> {
    let empty = Value::Object(Map::new());
    let c = match root.object("Configuration")? {
        Some(c) => c,
        None => Obj::new(&empty, "Configuration".to_string())?,
    };
    notes
        .unused
        .note(&c, &known_keys(CONFIG_KEYS, "", Level::Configuration, keys));

    let r = c.num_or("particleRadius", DEFAULT_RADIUS)?;
    if let Some(problem) = radius_problem(r) {
        c.ensure(false, "particleRadius", r, problem)?;
    }

    let dt = c.num_or("timeStepSize", DEFAULT_TIME_STEP)?;
    c.ensure(dt > 0.0, "timeStepSize", dt, "must be positive")?;
    let max_dt = limits::MAX_TIME_STEP;
    let too_long = format!("must be at most {max_dt} s");
    c.ensure(dt <= max_dt, "timeStepSize", dt, &too_long)?;
    let time_step = match c.int_or("cflMethod", DEFAULT_CFL_METHOD)? {
        0 => TimeStepControl::Fixed(dt),
        1 => {
            let factor = c.num_or("cflFactor", 0.5)?;
            c.ensure(factor > 0.0, "cflFactor", factor, "must be positive")?;
            let min = c.num_or("cflMinTimeStepSize", 1e-4)?;
            c.ensure(min > 0.0, "cflMinTimeStepSize", min, "must be positive")?;
            c.ensure(min <= max_dt, "cflMinTimeStepSize", min, &too_long)?;
            let max = c.num_or("cflMaxTimeStepSize", 5e-3)?;
            c.ensure(
                max >= min,
                "cflMaxTimeStepSize",
                max,
                "must not be below cflMinTimeStepSize",
            )?;
            c.ensure(max <= max_dt, "cflMaxTimeStepSize", max, &too_long)?;
            TimeStepControl::Cfl {
                factor,
                min,
                max,
                initial: dt.clamp(min, max),
            }
        }
        m => {
            return Err(SceneError::unsupported(
                &c.key_path("cflMethod"),
                m,
                "only 0 (fixed time step) and 1 (CFL) are supported",
            ))
        }
    };

    let gravity = c.vec3_or("gravitation", Vector3::new(0.0, -9.81, 0.0))?;
    c.ensure(
        gravity.norm() <= limits::MAX_GRAVITY,
        "gravitation",
        gravity.norm(),
        &format!("must be at most {} m/s² in magnitude", limits::MAX_GRAVITY),
    )?;
    let gravity_after_solve = c.boolean_or("gravityAfterSolve", false)?;
    let pressure_in_solve = c.boolean_or("pressureInSolve", true)?;

    // SPlisHSPlasH writes stopAt = -1 for "never"; a run here needs an end.
    let stop_at = match c.num("stopAt")? {
        None => None,
        Some(t) => {
            c.ensure(
                t > 0.0,
                "stopAt",
                t,
                "must be a positive end time in s (for a run without one, give --steps or --until)",
            )?;
            Some(t)
        }
    };

    boundary_method(&c, notes)?;

    let mut settings = Settings {
        time_step,
        gravity,
        gravity_after_solve,
        pressure_in_solve,
        stop_at,
        ..Settings::default()
    };
    let mut mode_keys = Vec::new();
    if let Some(s) = c.object("PIISPH")? {
        solver_block(&s, keys, &mut settings, &mut mode_keys, notes)?;
    }
    read_term_sections(
        &c,
        "PIISPH",
        Level::Configuration,
        keys,
        &mut settings.params,
        &mut mode_keys,
        notes,
    )?;
    for check in keys.iter().filter_map(|t| t.check) {
        check(&settings.params).map_err(|e| param_error(Some(&c), e))?;
    }
    if c.has("pressureInSolve") {
        mode_keys.push((c.key_path("pressureInSolve"), PRESSURE_IN_SOLVE_MODES));
    }
    Ok(Config {
        particle_radius: r,
        settings,
        mode_keys,
    })
}

/// `boundaryHandlingMethod`: 0 Akinci 2012 particles (what this project does),
/// 1 density maps, 2 volume maps; boundary particles stand in for both maps
/// (docs/model.md §1).
fn boundary_method(c: &Obj, notes: &mut Notes) -> Result<()> {
    let path = c.key_path("boundaryHandlingMethod");
    match c.int_or("boundaryHandlingMethod", 0)? {
        0 => {}
        1 => notes.warnings.push(format!(
            "{path} = 1 (density maps, Koschier & Bender 2017): boundary particles \
             (Akinci et al. 2012) stand in for density maps"
        )),
        2 => notes.warnings.push(format!(
            "{path} = 2 (volume maps, Bender et al. 2019): boundary particles \
             (Akinci et al. 2012) stand in for volume maps"
        )),
        m => {
            return Err(SceneError::unsupported(
                &path,
                m,
                "boundary handling method must be 0, 1 or 2",
            ))
        }
    }
    Ok(())
}

/// `Configuration.PIISPH`: pressure solve bounds, the term keys that sit
/// in it (e.g. the porous coupling coefficients, docs/model.md §6) and this
/// project's `mode`, `cgTolerance`, `cgMaxIterations`.
fn solver_block(
    s: &Obj,
    keys: &[TermKeys],
    settings: &mut Settings,
    mode_keys: &mut ModeKeys,
    notes: &mut Notes,
) -> Result<()> {
    notes.unused.note(
        s,
        &known_keys(SOLVER_KEYS, "PIISPH", Level::Configuration, keys),
    );
    let d = Settings::default();

    let min_it = s.int_or("minIterations", d.pressure_min_iterations as i64)?;
    s.ensure(
        min_it >= 0,
        "minIterations",
        min_it as f64,
        "must not be negative",
    )?;
    let max_it = s.int_or("maxIterations", d.pressure_max_iterations as i64)?;
    s.ensure(
        max_it >= 1,
        "maxIterations",
        max_it as f64,
        "must be at least 1",
    )?;
    s.ensure(
        max_it >= min_it,
        "maxIterations",
        max_it as f64,
        "must not be below minIterations",
    )?;
    let max_error = s.num_or("maxError", d.pressure_max_error_percent)?;
    s.ensure(
        max_error > 0.0,
        "maxError",
        max_error,
        "must be positive (percent)",
    )?;

    read_term_keys(
        s,
        "PIISPH",
        Level::Configuration,
        keys,
        &mut settings.params,
        mode_keys,
    )?;

    let mode = s.choice(
        "mode",
        &[
            ("coupled", SolveMode::Coupled),
            ("split", SolveMode::Split),
            ("ren2021", SolveMode::Ren2021),
        ],
        d.mode,
    )?;
    let preconditioner = s.choice(
        "preconditioner",
        &[
            ("block-jacobi", CgPreconditioner::BlockJacobi),
            ("rigid-bodies", CgPreconditioner::RigidBodies),
        ],
        d.cg_preconditioner,
    )?;
    let cg_tol = s.num_or("cgTolerance", d.cg_tolerance)?;
    s.ensure(cg_tol > 0.0, "cgTolerance", cg_tol, "must be positive")?;
    let cg_max = s.int_or("cgMaxIterations", d.cg_max_iterations as i64)?;
    s.ensure(
        cg_max >= 1,
        "cgMaxIterations",
        cg_max as f64,
        "must be at least 1",
    )?;

    settings.pressure_min_iterations = min_it as usize;
    settings.pressure_max_iterations = max_it as usize;
    settings.pressure_max_error_percent = max_error;
    settings.mode = mode;
    settings.cg_tolerance = cg_tol;
    settings.cg_max_iterations = cg_max as usize;
    settings.cg_preconditioner = preconditioner;
    Ok(())
}
