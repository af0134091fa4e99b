//! `sph bench`: run scenes (at their own or given radii, in their own or
//! given solve modes) for a fixed number of steps with output off, through
//! the library (`sph_solve::Simulation`), and write a Table-2-style report:
//! each run beside the paper's Table 2 row (or the reference
//! implementation's run of a shipped file) with the ratios per particle and
//! per iteration (`report.rs`, `anchors.rs`).
//!
//! The measured steps start after an unmeasured stretch from t = 0: by
//! default (`--from auto`) until the end of the scene's first step in
//! which the solves do work (`measure::does_work`). Before it a scene is
//! at rest on its initial lattice (or falls as one piece): the CG takes no
//! iteration, the pressure solve finds nothing compressed, and a step's
//! cost says nothing of the scene in motion that Table 2 timed.

mod anchors;
mod report;

use crate::cli::{BenchArgs, BenchFrom};
use crate::error::CliError;
use crate::measure::{measure, Measured, Stretch};
use crate::output::{check_writable, write_atomic};
use crate::run::setup_threads;
use crate::scenes::check_time_step;
use crate::scenes::{self, ResolvedScene};
use anchors::Anchor;
use sph_core::scene::SceneOverrides;
use sph_core::world::{CgPreconditioner, SolveMode};
use sph_solve::{Simulation, SimulationOptions};
use std::collections::HashSet;
use std::io::Write as _;

/// One scene at one radius in one mode.
#[derive(Clone, Debug)]
pub struct BenchRow {
    pub scene: String,
    pub mode: SolveMode,
    pub radius: f64,
    pub fluid: usize,
    pub solid: usize,
    pub boundary: usize,
    /// Simulated time (s) at which the measured steps start.
    pub from: f64,
    pub measured: Measured,
    /// The published rows it is set beside.
    pub anchors: Vec<Anchor>,
}

/// How long `--from auto` waits for a scene's solves to do work: the
/// scene's own end (`stopAt`), else this many simulated seconds.
pub const AUTO_FROM_LIMIT_S: f64 = 1.0;

pub fn bench(args: &BenchArgs) -> Result<(), CliError> {
    let threads = setup_threads(args.threads)?;
    let resolved: Vec<ResolvedScene> = args
        .scenes
        .iter()
        .map(|s| scenes::resolve(s))
        .collect::<Result<_, _>>()?;
    let steps = usize::try_from(args.steps).map_err(|_| CliError::input("--steps is too large"))?;
    let radii: Vec<Option<f64>> = if args.radius.is_empty() {
        vec![None]
    } else {
        args.radius.iter().copied().map(Some).collect()
    };
    let modes: Vec<Option<SolveMode>> = if args.mode.is_empty() {
        vec![None]
    } else {
        args.mode.iter().map(|&m| Some(m.into())).collect()
    };
    // Check every output location before the first (long) run.
    for (path, flag) in [(&args.out, "--out"), (&args.csv, "--csv")] {
        if let Some(path) = path {
            check_writable(path, flag)?;
        }
    }
    // With ren2021 among the modes, a family with Table 2 rows of Ren et al.
    // 2021 (comparison, dam) runs each mode's rows of that table: its Ren
    // variants in the ren2021 mode, this paper's in the others.
    let ren_rows = modes.contains(&Some(SolveMode::Ren2021));
    let mut jobs = Vec::new();
    for (arg, scene) in args.scenes.iter().zip(&resolved) {
        for &radius in &radii {
            for &mode in &modes {
                let ren2021 = mode == Some(SolveMode::Ren2021);
                match anchors::table2_rows(arg, ren2021).filter(|_| ren_rows) {
                    Some(names) => {
                        for name in names {
                            jobs.push((scenes::resolve(name)?, radius, mode));
                        }
                    }
                    None => jobs.push((scene.clone(), radius, mode)),
                }
            }
        }
    }
    let mut seen_warnings = HashSet::new();
    let mut rows = Vec::new();
    for (scene, radius, mode) in jobs {
        let overrides = SceneOverrides {
            particle_radius: radius,
            mode,
        };
        let loaded = scenes::load(&scene, &overrides)?;
        for w in &loaded.warnings {
            if seen_warnings.insert((scene.name.clone(), w.clone())) {
                eprintln!("warning: {}: {w}", scene.name);
            }
        }
        check_time_step(&loaded.world.settings.time_step)?;
        let mut world = loaded.world;
        if let Some(preconditioner) = args.preconditioner {
            world.settings.cg_preconditioner = preconditioner.into();
        }
        let warm_up = match args.from {
            BenchFrom::Auto => {
                Stretch::UntilWork(world.settings.stop_at.unwrap_or(AUTO_FROM_LIMIT_S))
            }
            BenchFrom::Time(t) => Stretch::Until(t),
        };
        let (r, m) = (world.particle_radius, world.settings.mode);
        if !args.quiet {
            eprintln!(
                "bench: {} at r = {r} m, {}: {} fluid, {} solid, {} boundary particles, {steps} steps",
                scene.name,
                m.name(),
                world.fluid.len(),
                world.solid.len(),
                world.boundary.len()
            );
        }
        let options = SimulationOptions {
            neighbor_skin: args.neighbor_skin,
            preconditioner_refresh: usize::try_from(args.preconditioner_refresh)
                .unwrap_or(usize::MAX),
            neighbor_candidates_held_bytes: mib_to_bytes(args.neighbor_candidates_held_mib),
            pressure_pairs_held_bytes: mib_to_bytes(args.pressure_pairs_held_mib),
            ..Default::default()
        };
        let mut sim = Simulation::new(world, options);
        let warm_up = measure(&mut sim, warm_up);
        let from = sim.time;
        if let (BenchFrom::Auto, true, None) = (args.from, warm_up.at_rest(), &warm_up.error) {
            eprintln!(
                "warning: {}: no solve did work before t = {from:.3} s; measuring from there",
                scene.name
            );
        } else if !args.quiet && warm_up.error.is_none() {
            eprintln!(
                "bench: {}: measuring from t = {from:.3} s ({} unmeasured steps)",
                scene.name, warm_up.steps
            );
        }
        let measured = match warm_up.error {
            Some(_) => warm_up,
            None => measure(&mut sim, Stretch::Steps(steps)),
        };
        if let (Some(e), false) = (&measured.error, args.quiet) {
            eprintln!("bench: {} at r = {r} m failed: {e}", scene.name);
        }
        if measured.at_rest() {
            eprintln!(
                "warning: {} at r = {r} m ({}): no solve did work in the measured steps \
                 from t = {from:.3} s: the scene is at rest there and its ratios are left out",
                scene.name,
                m.name()
            );
        }
        rows.push(BenchRow {
            scene: scene.name.clone(),
            mode: m,
            radius: r,
            fluid: sim.particles.n_fluid,
            solid: sim.particles.n_solid(),
            boundary: sim.particles.boundary.len(),
            from,
            measured,
            anchors: anchors::anchors_for(&scene.name),
        });
    }
    let machine = report::Machine::this_one(threads);
    let mut markdown = report::markdown(&rows, &machine, steps, args.from);
    if let Some(preconditioner) = args.preconditioner {
        // After the machine's line: every run's non-pressure CG used it.
        let name = CgPreconditioner::from(preconditioner).name();
        let line =
            format!("Non-pressure CG preconditioner: {name} in every run (`--preconditioner`).\n");
        let at = markdown.find('\n').map_or(0, |k| k + 1);
        markdown.insert_str(at, &line);
    }
    let _ = std::io::stdout().lock().write_all(markdown.as_bytes());
    if let Some(path) = &args.out {
        write_atomic(path, markdown.as_bytes())?;
    }
    if let Some(path) = &args.csv {
        write_atomic(path, report::csv(&rows).as_bytes())?;
    }
    let failed: Vec<String> = rows
        .iter()
        .filter(|r| r.measured.error.is_some())
        .map(|r| format!("{} at r = {} ({})", r.scene, r.radius, r.mode.name()))
        .collect();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(CliError::Simulation(format!(
            "{} run(s) failed: {}",
            failed.len(),
            failed.join(", ")
        )))
    }
}

/// `mib` MiB in bytes (saturating).
fn mib_to_bytes(mib: u64) -> usize {
    usize::try_from(mib)
        .ok()
        .and_then(|mib| mib.checked_mul(1 << 20))
        .unwrap_or(usize::MAX)
}
