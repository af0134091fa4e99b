//! `sph bench`: run scenes at several particle radii for a fixed number of
//! steps with output off, through the library (`sph_solve::Simulation`), and
//! report per-step phase timings, iterations and errors as a Markdown table.
//! The neighbour search is also timed on its own (index build + query of
//! the final positions, the boundary index prebuilt as in a step).

use crate::cli::BenchArgs;
use crate::error::CliError;
use crate::output::write_atomic;
use crate::run::{check_time_step, setup_threads};
use crate::scenes::{self, ResolvedScene};
use sph_core::neighborhoods::Neighborhoods;
use sph_core::scene::SceneOverrides;
use sph_solve::{PhaseKind, Simulation, SimulationOptions};
use std::collections::HashSet;
use std::fmt::Write as _;
use std::io::Write as _;
use std::time::Instant;

/// Timed repetitions of the stand-alone neighbour search (after one warm-up).
const SEARCH_REPEATS: usize = 5;

/// One scene at one radius.
#[derive(Clone, Debug, Default)]
struct BenchRow {
    scene: String,
    radius: f64,
    fluid: usize,
    solid: usize,
    boundary: usize,
    steps: usize,
    dt_ms: f64,
    step_ms: f64,
    neighbor_ms: f64,
    density_ms: f64,
    nonpressure_ms: f64,
    cg_iterations: f64,
    pressure_ms: f64,
    pressure_iterations: f64,
    density_error_avg_percent: f64,
    search_alone_ms: f64,
    neighbors_per_particle: f64,
    error: Option<String>,
}

pub fn bench(args: &BenchArgs) -> Result<(), CliError> {
    let threads = setup_threads(args.threads)?;
    let resolved: Vec<ResolvedScene> = args
        .scenes
        .iter()
        .map(|s| scenes::resolve(s))
        .collect::<Result<_, _>>()?;
    let steps = usize::try_from(args.steps).map_err(|_| CliError::input("--steps is too large"))?;
    let mode = args.mode.map(Into::into);
    let mut seen_warnings = HashSet::new();
    let mut rows = Vec::new();
    for scene in &resolved {
        for &radius in &args.radius {
            let overrides = SceneOverrides {
                particle_radius: Some(radius),
                mode,
            };
            let loaded = scenes::load(scene, &overrides)?;
            for w in &loaded.warnings {
                if seen_warnings.insert((scene.name.clone(), w.clone())) {
                    eprintln!("warning: {}: {w}", scene.name);
                }
            }
            check_time_step(&loaded.world.settings.time_step)?;
            if !args.quiet {
                eprintln!(
                    "bench: {} at r = {radius} m: {} fluid, {} solid, {} boundary particles, {steps} steps",
                    scene.name,
                    loaded.world.fluid.len(),
                    loaded.world.solid.len(),
                    loaded.world.boundary.len()
                );
            }
            let row = bench_one(&scene.name, radius, loaded.world, steps);
            if let (Some(e), false) = (&row.error, args.quiet) {
                eprintln!("bench: {} at r = {radius} m failed: {e}", scene.name);
            }
            rows.push(row);
        }
    }
    let table = markdown(&rows, threads, steps);
    let stdout = std::io::stdout();
    let _ = stdout.lock().write_all(table.as_bytes());
    if let Some(path) = &args.out {
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .map_err(|e| CliError::io("cannot create directory", parent, &e))?;
        }
        write_atomic(path, table.as_bytes())?;
    }
    let failed: Vec<String> = rows
        .iter()
        .filter(|r| r.error.is_some())
        .map(|r| format!("{} at r = {}", r.scene, r.radius))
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

fn bench_one(name: &str, radius: f64, world: sph_core::world::World, steps: usize) -> BenchRow {
    let mut sim = Simulation::new(world, SimulationOptions::default());
    let mut error = None;
    for _ in 0..steps {
        if let Err(e) = sim.step() {
            error = Some(e.to_string());
            break;
        }
    }
    let (search_alone_ms, neighbors_per_particle) = time_search(&sim);
    let stats = &sim.stats;
    let ms = |phase: PhaseKind| 1e3 * stats.per_step(stats.times.get(phase));
    BenchRow {
        scene: name.to_string(),
        radius,
        fluid: sim.particles.n_fluid,
        solid: sim.particles.n_solid(),
        boundary: sim.particles.boundary.len(),
        steps: stats.steps,
        dt_ms: 1e3 * stats.per_step(stats.sim_time),
        step_ms: 1e3 * stats.per_step(stats.times.total()),
        neighbor_ms: ms(PhaseKind::Neighbors),
        density_ms: ms(PhaseKind::Density),
        nonpressure_ms: ms(PhaseKind::NonPressure),
        cg_iterations: stats.per_step(stats.cg_iterations as f64),
        pressure_ms: ms(PhaseKind::Pressure),
        pressure_iterations: stats.per_step(stats.pressure_iterations as f64),
        density_error_avg_percent: sim.last.pressure.density_error_avg_percent,
        search_alone_ms,
        neighbors_per_particle,
        error,
    }
}

/// Mean ms of one neighbour search (dynamic index build + dynamic and
/// boundary queries) on the current positions, and mean neighbours per
/// dynamic particle (dynamic + boundary).
fn time_search(sim: &Simulation) -> (f64, f64) {
    let h = sim.kernel.h();
    let ps = &sim.particles;
    let mut boundary = sim.options.search.create();
    boundary.build(&ps.boundary.position, h);
    let mut dynamic = sim.options.search.create();
    let mut found = Neighborhoods::find(ps, h, dynamic.as_mut(), Some(boundary.as_ref()));
    let start = Instant::now();
    for _ in 0..SEARCH_REPEATS {
        found = Neighborhoods::find(ps, h, dynamic.as_mut(), Some(boundary.as_ref()));
    }
    let ms = 1e3 * start.elapsed().as_secs_f64() / SEARCH_REPEATS as f64;
    let n = ps.n_dynamic().max(1) as f64;
    (
        ms,
        (found.dynamic.pairs() + found.boundary.pairs()) as f64 / n,
    )
}

fn markdown(rows: &[BenchRow], threads: usize, steps: usize) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Per-step averages over {steps} steps, {threads} threads, output off. \
         Times in ms; \"search alone\" is one neighbour search (build + find) on the final state."
    );
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "| scene | r (m) | fluid | solid | boundary | Δt (ms) | ms/step | neighbour | density | non-pressure | CG it | pressure | p it | ρ err avg % | search alone | nbrs/particle |"
    );
    let _ = writeln!(
        s,
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for r in rows {
        let _ = write!(
            s,
            "| {} | {} | {} | {} | {} | {:.3} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} | {:.2} | {:.1} | {:.4} | {:.2} | {:.1} |",
            r.scene,
            r.radius,
            r.fluid,
            r.solid,
            r.boundary,
            r.dt_ms,
            r.step_ms,
            r.neighbor_ms,
            r.density_ms,
            r.nonpressure_ms,
            r.cg_iterations,
            r.pressure_ms,
            r.pressure_iterations,
            r.density_error_avg_percent,
            r.search_alone_ms,
            r.neighbors_per_particle,
        );
        if let Some(e) = &r.error {
            let _ = write!(
                s,
                " failed after {} steps: {}",
                r.steps,
                e.replace('|', "/")
            );
        }
        let _ = writeln!(s);
    }
    s
}
