//! `sph run`: load a scene, step it to the end while writing frames and a
//! progress bar, then print the timing table and write the summary.

use crate::cli::{Format, RunArgs};
use crate::error::CliError;
use crate::output::summary::{RunInfo, Summary};
use crate::output::surface::SurfaceOutput;
use crate::output::{check_dir_writable, check_writable, FrameWriter};
use crate::progress::{End, Progress};
use crate::render::live::PngFrames;
use crate::resume::{self, Interrupt, OutputState, RunRecord};
use crate::scenes;
use sph_core::scene::{LoadedScene, SceneOverrides};
use sph_core::world::SolveMode;
use sph_solve::{PhaseKind, Simulation, SimulationOptions, StepError};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Simulated end time when neither the flags nor the scene give one.
const DEFAULT_END_TIME: f64 = 1.0;
/// Frames per simulated second without `--every`.
const FRAMES_PER_SECOND: f64 = 25.0;

/// Build the global rayon pool; returns the number of worker threads.
pub fn setup_threads(threads: Option<u64>) -> Result<usize, CliError> {
    if let Some(n) = threads {
        // Far more threads than cores only slow every parallel loop down
        // (5000 on 2 cores: minutes for one step of a tiny scene).
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        let max = (8 * cores).max(64);
        let n = usize::try_from(n)
            .ok()
            .filter(|&n| n <= max)
            .ok_or_else(|| {
                CliError::input(format!(
                    "--threads {n}: at most {max} (8 per core on {cores} cores)"
                ))
            })?;
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| CliError::input(format!("cannot start {n} worker threads: {e}")))?;
    }
    Ok(rayon::current_num_threads())
}

/// Run `work` on a thread of the global pool and wait for it. A parallel
/// loop started from a thread outside the pool hands its job to the pool
/// and sleeps until it is done, so every loop of a step costs the caller a
/// sleep and a wake-up: on Porous_Float (7K particles, hundreds of short
/// loops per step) 178,000 voluntary context switches in 800 steps, 34,000
/// with the steps run on a worker, which splits the loops itself.
pub fn on_pool<R: Send>(work: impl FnOnce() -> R + Send) -> R {
    rayon::scope(|_| work())
}

/// Print the loader's warnings, once each, to stderr.
pub fn print_warnings(warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

/// When frames are written.
enum FrameSchedule {
    /// Every this many steps (and at step 0).
    EverySteps(u64),
    /// At t = 0 and every `interval` s of simulated time.
    EveryTime { interval: f64, next: f64 },
}

impl FrameSchedule {
    fn new(every: Option<u64>) -> Self {
        match every {
            Some(k) => FrameSchedule::EverySteps(k.max(1)),
            None => {
                let interval = 1.0 / FRAMES_PER_SECOND;
                FrameSchedule::EveryTime {
                    interval,
                    next: interval,
                }
            }
        }
    }

    /// Is a frame due after the step just taken?
    fn due(&mut self, sim: &Simulation) -> bool {
        match self {
            FrameSchedule::EverySteps(k) => (sim.stats.steps as u64) % *k == 0,
            FrameSchedule::EveryTime { interval, next } => {
                // Slack of a fraction of a step against summed round-off.
                let t = sim.time + 1e-3 * sim.last.dt;
                if t >= *next {
                    *next = ((t / *interval).floor() + 1.0) * *interval;
                    true
                } else {
                    false
                }
            }
        }
    }
}

pub fn run(args: &RunArgs) -> Result<(), CliError> {
    let started = Instant::now();
    // A resumed run takes its options from the checkpoint record.
    let resumed = args
        .resume
        .as_deref()
        .map(resume::read_record)
        .transpose()?;
    let args = &match &resumed {
        Some(found) => args_for_resume(args, found)?,
        None => args.clone(),
    };
    let format = args.format.unwrap_or(Format::Vtk);
    if !args.surface && args.surface_params != Default::default() {
        return Err(CliError::input(
            "--surface-solids, --smoothing-length, --cube-size, --iso and --mesh-format apply with --surface",
        ));
    }
    if args.surface && format == Format::None {
        return Err(CliError::input(
            "--surface writes a mesh beside each frame: not with --format none",
        ));
    }
    let threads = setup_threads(args.threads)?;
    let scene_arg = args
        .scene
        .as_deref()
        .ok_or_else(|| CliError::input("no scene given"))?;
    let mut scene = scenes::resolve(scene_arg)?;
    if let Some(found) = &resumed {
        scene.name = found.record.scene_name.clone();
    }
    let overrides = SceneOverrides {
        particle_radius: args.radius,
        mode: args.mode.map(Into::into),
    };
    let LoadedScene {
        world,
        warnings,
        description,
    } = scenes::load(&scene, &overrides)?;
    scenes::check_time_step(&world.settings.time_step)?;

    let end = match (args.steps, args.until) {
        (Some(n), _) => End::Steps(n),
        (None, Some(t)) => End::Time(t),
        (None, None) => End::Time(
            world
                .settings
                .stop_at
                .filter(|t| t.is_finite() && *t > 0.0)
                .unwrap_or(DEFAULT_END_TIME),
        ),
    };
    let out_dir = match &resumed {
        Some(found) => found.out.clone(),
        None => absolute(
            &args
                .out
                .clone()
                .unwrap_or_else(|| Path::new("out").join(&scene.name)),
        )?,
    };
    let summary_path = args.summary.as_deref().map(absolute).transpose()?;
    if let Some(summary) = &summary_path {
        check_writable(summary, "summary")?;
    }
    let scene_file = absolute(&scene.path)?;
    let scene_checksum = resume::file_checksum(&scene_file);

    let options = SimulationOptions {
        neighbor_skin: args.neighbor_skin,
        ..Default::default()
    };
    let mut sim = Simulation::new(world, options);
    let output = match &resumed {
        Some(found) => {
            let output = resume::restore_state(&mut sim, found)?;
            if output.scene_checksum != scene_checksum {
                return Err(CliError::input(format!(
                    "{}: the scene file changed since the checkpoint in {} was written",
                    scene_file.display(),
                    found.base.display()
                )));
            }
            Some(output)
        }
        None => None,
    };
    let mut writer = match &output {
        Some(o) => {
            let series = o
                .series
                .iter()
                .map(|(t, name)| (f64::from_bits(*t), name.clone()))
                .collect();
            let writer = FrameWriter::resume(&out_dir, format, o.frames, series)?;
            if o.interrupt_frame {
                writer.discard_frame(o.frames)?;
            }
            writer
        }
        None => {
            let writer = FrameWriter::create(&out_dir, format)?;
            resume::remove_stale_checkpoint(&out_dir)?;
            writer
        }
    };
    if args.surface {
        writer = writer.with_surface(SurfaceOutput::new(sim.particle_radius, args.surface_params));
    }
    if args.checkpoint_every.is_some() {
        // Checkpoints go into the output directory whatever the format.
        check_dir_writable(&out_dir, "output directory")?;
    }
    let mut pngs = match &output {
        Some(o) => PngFrames::resume(&out_dir, args.png_every, o.png_frames, o.png_last_step)?,
        None => PngFrames::create(&out_dir, args.png_every)?,
    };
    // After every check of the input, so that bad input is one error line.
    print_warnings(&warnings);

    let mut info = RunInfo {
        scene_file: scene.path.display().to_string(),
        description,
        warnings,
        threads,
        end_time: match end {
            End::Time(t) => Some(t),
            End::Steps(_) => None,
        },
        ..Default::default()
    };

    let mut progress = Progress::new(end, args.quiet);
    let mut schedule = FrameSchedule::new(args.every);
    if let (FrameSchedule::EveryTime { next, .. }, Some(o)) = (&mut schedule, &output) {
        if let Some(t) = o.next_frame_time {
            *next = f64::from_bits(t);
        }
    }
    let long_run = LongRun {
        record: RunRecord {
            version: resume::RECORD_VERSION,
            scene_file,
            scene_name: scene.name.clone(),
            radius: args.radius,
            mode: args.mode.map(|m| SolveMode::from(m).name().to_string()),
            end_steps: args.steps,
            end_time: args.until,
            format: resume::format_name(format).to_string(),
            every: args.every,
            png_every: args.png_every,
            checkpoint_every: args.checkpoint_every,
            summary: summary_path.clone(),
            out: out_dir.clone(),
            state_checksum: 0,
            surface: args
                .surface
                .then(|| resume::SurfaceRecord::of(&args.surface_params)),
        },
        scene_checksum,
        out: out_dir.clone(),
        interrupt: Interrupt::install(),
        last_frame_step: output.as_ref().map(|o| o.last_frame_step),
        checkpoints: Default::default(),
    };
    let outcome = on_pool(|| {
        step_loop(
            &mut sim,
            end,
            &mut writer,
            &mut schedule,
            &mut progress,
            &mut pngs,
            &long_run,
        )
    });
    progress.finish();

    info.frames = writer.frames();
    if let Some(surface) = writer.surface() {
        info.surface_frames = surface.frames;
        info.surface_s = surface.seconds;
    }
    info.wall_s = started.elapsed().as_secs_f64();
    let failure = match outcome {
        Ok(()) => None,
        Err(LoopError::Step(e)) => {
            info.non_finite = matches!(e, StepError::NotFinite { .. });
            info.error = Some(e.to_string());
            Some(CliError::Simulation(format!(
                "step {} at t = {:.6} s failed: {e}",
                sim.stats.steps + 1,
                sim.time
            )))
        }
        Err(LoopError::Failed(why)) => {
            info.error = Some(why.clone());
            Some(CliError::Simulation(format!(
                "step {} at t = {:.6} s: {why}",
                sim.stats.steps, sim.time
            )))
        }
        Err(LoopError::Output(e)) => {
            info.error = Some(e.to_string());
            Some(e)
        }
        Err(LoopError::Interrupted(signal)) => {
            let name = resume::signal_name(signal);
            info.error = Some(format!("interrupted by {name}"));
            Some(CliError::Interrupted {
                message: format!(
                    "interrupted by {name} at t = {:.6} s after step {}; resume with `sph run --resume {}`",
                    sim.time,
                    sim.stats.steps,
                    out_dir.display()
                ),
                signal,
            })
        }
    };

    if !args.quiet {
        let stdout = std::io::stdout();
        let frames_dir = (format != Format::None).then_some(writer.dir());
        let _ = stdout
            .lock()
            .write_all(report(&sim, &info, frames_dir).as_bytes());
    }
    if let Some(path) = &summary_path {
        let summary = Summary::collect(&sim, &info);
        if let Err(e) = crate::output::summary::write(&summary, path) {
            // The run's own failure is the more important message.
            match failure {
                Some(f) => {
                    eprintln!("error: {e}");
                    return Err(f);
                }
                None => return Err(e),
            }
        }
    }
    match failure {
        Some(f) => Err(f),
        None => Ok(()),
    }
}

/// `path` made absolute against the working directory.
fn absolute(path: &Path) -> Result<PathBuf, CliError> {
    std::path::absolute(path).map_err(|e| CliError::io("cannot resolve", path, &e))
}

enum LoopError {
    Step(StepError),
    /// The run cannot be right (most particles lost, a solver that could not act).
    Failed(String),
    Output(CliError),
    /// Stopped by this signal.
    Interrupted(i32),
}

/// Warns while running when a solver stops at its iteration cap or
/// particles leave the domain: the first time, then at most every
/// `WARN_EVERY` steps with the count so far.
#[derive(Default)]
struct Watch {
    last_warned_step: Option<usize>,
    outside: usize,
}

const WARN_EVERY: usize = 500;

impl Watch {
    fn check(&mut self, sim: &Simulation, progress: &Progress) {
        let step = sim.stats.steps;
        let due = self.last_warned_step.is_none_or(|s| step >= s + WARN_EVERY);
        let report = &sim.last;
        if due && (report.cg_hit_limit() || report.pressure.hit_limit) {
            let solver = if report.cg_hit_limit() {
                "non-pressure CG"
            } else {
                "pressure solve"
            };
            progress.warn(&format!(
                "step {step} (t = {:.4} s): the {solver} stopped at its iteration cap ({} CG, {} pressure iterations; \
                 {} CG and {} pressure caps so far), density error {:.4} %",
                sim.time,
                report.cg_iterations(),
                report.pressure.iterations,
                sim.stats.cg_max_iterations_hit,
                sim.stats.pressure_max_iterations_hit,
                report.pressure.density_error_avg_percent
            ));
            self.last_warned_step = Some(step);
        }
        if step % 100 == 0 {
            let outside = sim.particles_outside_domain();
            if outside > self.outside {
                progress.warn(&format!(
                    "step {step} (t = {:.4} s): {outside} particles have left the domain",
                    sim.time
                ));
                self.outside = outside;
            }
        }
    }
}

/// Why the state after a step cannot be a result: most particles ejected
/// (faster than the scene's energy allows) or, checked every
/// `WARN_EVERY / 5` steps and at the end, outside the domain; or a
/// non-pressure solve that stopped at its cap without one iteration.
fn cannot_be_right(sim: &Simulation, last: bool) -> Option<String> {
    let n = sim.particles.n_dynamic();
    let ejected = sim.ejected_particles();
    if 2 * ejected > n {
        return Some(format!(
            "{ejected} of {n} particles were ejected (faster than the scene's energy allows): \
             the time step or the forces are out of proportion"
        ));
    }
    if last || sim.stats.steps.is_multiple_of(WARN_EVERY / 5) {
        let outside = sim.particles_outside_domain();
        if 2 * outside > n {
            return Some(format!("{outside} of {n} particles have left the domain"));
        }
    }
    if let Some((system, _)) = sim
        .last
        .cg
        .iter()
        .find(|(_, r)| r.hit_limit && r.iterations == 0)
    {
        return Some(format!(
            "the {system} non-pressure solve could not act (stopped at its cap after 0 iterations)"
        ));
    }
    None
}

/// Checkpointing and signals for the step loop.
struct LongRun {
    /// The run's options.
    record: RunRecord,
    scene_checksum: u32,
    out: PathBuf,
    interrupt: Interrupt,
    /// Resumed from a checkpoint: the step of its last regular frame (the
    /// frame at the checkpoint's state may not be one).
    last_frame_step: Option<usize>,
    /// Checkpoints written so far by this process.
    checkpoints: std::sync::atomic::AtomicUsize,
}

impl LongRun {
    fn save(
        &self,
        sim: &Simulation,
        writer: &FrameWriter,
        schedule: &FrameSchedule,
        pngs: &PngFrames,
        last_frame_step: usize,
        interrupt_frame: bool,
    ) -> Result<(), CliError> {
        let (png_frames, png_last_step) = pngs.written();
        let output = OutputState {
            version: resume::RECORD_VERSION,
            steps: sim.stats.steps,
            frames: writer.frames(),
            series: writer
                .series()
                .iter()
                .map(|(t, name)| (t.to_bits(), name.clone()))
                .collect(),
            next_frame_time: match schedule {
                FrameSchedule::EveryTime { next, .. } => Some(next.to_bits()),
                FrameSchedule::EverySteps(_) => None,
            },
            last_frame_step,
            interrupt_frame,
            png_frames,
            png_last_step,
            scene_checksum: self.scene_checksum,
        };
        let number = 1 + self
            .checkpoints
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        resume::write_checkpoint(sim, &self.record, &output, &self.out, number)
    }

    fn checkpoint_due(&self, sim: &Simulation) -> bool {
        self.record
            .checkpoint_every
            .is_some_and(|k| (sim.stats.steps as u64).is_multiple_of(k))
    }
}

/// The options of a resumed run: those it was started with; this command's
/// end (`--steps`, `--until`), summary, threads, quietness and neighbour
/// skin (choices that do not change the results); any other option given
/// must be what the run was started with.
fn args_for_resume(args: &RunArgs, found: &resume::Found) -> Result<RunArgs, CliError> {
    let record = &found.record;
    let mode = match record.mode.as_deref() {
        None => None,
        Some("coupled") => Some(crate::cli::ModeArg::Coupled),
        Some("split") => Some(crate::cli::ModeArg::Split),
        Some("ren2021") => Some(crate::cli::ModeArg::Ren2021),
        Some(other) => {
            return Err(CliError::input(format!(
                "checkpoint record: mode = {other:?} is not coupled, split or ren2021"
            )))
        }
    };
    let format = record.format()?;
    let refuse = |flag: &str, given: String, was: String| {
        Err(CliError::input(format!(
            "--{flag} {given}: the run in {} was started with {was}, and a resumed run keeps it \
             (start a new run to change it)",
            found.out.display()
        )))
    };
    let show = |v: Option<String>| v.unwrap_or_else(|| "its default".into());
    if args.radius.is_some() && args.radius != record.radius {
        return refuse(
            "radius",
            show(args.radius.map(|r| r.to_string())),
            show(record.radius.map(|r| format!("--radius {r}"))),
        );
    }
    if args.mode.is_some() && args.mode != mode {
        let name =
            |m: Option<crate::cli::ModeArg>| m.map(|m| SolveMode::from(m).name().to_string());
        return refuse(
            "mode",
            show(name(args.mode)),
            show(name(mode).map(|m| format!("--mode {m}"))),
        );
    }
    if args.format.is_some_and(|f| f != format) {
        let f = resume::format_name(args.format.unwrap());
        return refuse("format", f.into(), format!("--format {}", record.format));
    }
    for (flag, given, was) in [
        ("every", args.every, record.every),
        ("png-every", args.png_every, record.png_every),
        (
            "checkpoint-every",
            args.checkpoint_every,
            record.checkpoint_every,
        ),
    ] {
        if given.is_some() && given != was {
            return refuse(
                flag,
                show(given.map(|k| k.to_string())),
                show(was.map(|k| format!("--{flag} {k}"))),
            );
        }
    }
    let surface = record.surface.as_ref().map(|r| r.params()).transpose()?;
    if (args.surface || args.surface_params != Default::default())
        && (!args.surface || Some(args.surface_params) != surface)
    {
        return refuse(
            "surface",
            "with these parameters".into(),
            match surface {
                Some(_) => "other surface parameters".into(),
                None => "no --surface".into(),
            },
        );
    }
    if let Some(out) = &args.out {
        if absolute(out)? != found.out {
            return refuse(
                "out",
                out.display().to_string(),
                format!("its output in {}", found.out.display()),
            );
        }
    }
    // A new end replaces the old one; a summary inside the output
    // directory moves with it (a copied directory writes its own).
    let (steps, until) = match (args.steps, args.until) {
        (None, None) => (record.end_steps, record.end_time),
        given => given,
    };
    let summary = match &args.summary {
        Some(s) => Some(s.clone()),
        None => record
            .summary
            .as_ref()
            .map(|s| match s.strip_prefix(&record.out) {
                Ok(inside) => found.out.join(inside),
                Err(_) => s.clone(),
            }),
    };
    Ok(RunArgs {
        scene: Some(record.scene_file.display().to_string()),
        resume: None,
        checkpoint_every: record.checkpoint_every,
        radius: record.radius,
        mode,
        steps,
        until,
        out: Some(found.out.clone()),
        format: Some(format),
        every: record.every,
        png_every: record.png_every,
        summary,
        surface: surface.is_some(),
        surface_params: surface.unwrap_or_default(),
        quiet: args.quiet,
        threads: args.threads,
        neighbor_skin: args.neighbor_skin,
    })
}

fn step_loop(
    sim: &mut Simulation,
    end: End,
    writer: &mut FrameWriter,
    schedule: &mut FrameSchedule,
    progress: &mut Progress,
    pngs: &mut PngFrames,
    long_run: &LongRun,
) -> Result<(), LoopError> {
    let mut last_written = match long_run.last_frame_step {
        Some(step) => step,
        None => {
            writer.write(sim).map_err(LoopError::Output)?;
            pngs.step(sim).map_err(LoopError::Output)?;
            sim.stats.steps
        }
    };
    let mut watch = Watch::default();
    while !end.reached(sim) {
        if let Err(e) = sim.step() {
            return Err(LoopError::Step(e));
        }
        if schedule.due(sim) {
            writer.write(sim).map_err(LoopError::Output)?;
            last_written = sim.stats.steps;
        }
        pngs.step(sim).map_err(LoopError::Output)?;
        progress.update(sim);
        watch.check(sim, progress);
        if let Some(why) = cannot_be_right(sim, end.reached(sim)) {
            return Err(LoopError::Failed(why));
        }
        if let Some(signal) = long_run.interrupt.requested() {
            // Finish cleanly: a checkpoint, the frame of this state (outside
            // the schedule: a resumed run removes it), then the summary.
            let extra = last_written != sim.stats.steps;
            long_run
                .save(sim, writer, schedule, pngs, last_written, extra)
                .map_err(LoopError::Output)?;
            if extra {
                writer.write(sim).map_err(LoopError::Output)?;
            }
            return Err(LoopError::Interrupted(signal));
        }
        if long_run.checkpoint_due(sim) {
            long_run
                .save(sim, writer, schedule, pngs, last_written, false)
                .map_err(LoopError::Output)?;
        }
    }
    // The final state, unless it is already the last frame.
    if last_written != sim.stats.steps {
        writer.write(sim).map_err(LoopError::Output)?;
    }
    pngs.finish(sim).map_err(LoopError::Output)?;
    Ok(())
}

/// The end-of-run report: counts, timing table by phase, iterations.
pub fn report(sim: &Simulation, info: &RunInfo, out_dir: Option<&Path>) -> String {
    let stats = &sim.stats;
    let ps = &sim.particles;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: {} fluid, {} solid, {} boundary particles; r = {} m; {} mode; {} threads",
        sim.name,
        ps.n_fluid,
        ps.n_solid(),
        ps.boundary.len(),
        sim.particle_radius,
        sim.settings.mode.name(),
        info.threads
    );
    let _ = writeln!(
        s,
        "{} steps to t = {:.4} s (mean Δt {:.4} ms) in {:.2} s wall{}",
        stats.steps,
        sim.time,
        1e3 * stats.per_step(stats.sim_time),
        info.wall_s,
        match out_dir {
            Some(d) => format!("; {} frames in {}", info.frames, d.display()),
            None => String::new(),
        }
    );
    let total = stats.times.total();
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "{:<20} {:>12} {:>10} {:>7}",
        "phase", "total ms", "ms/step", "%"
    );
    for phase in PhaseKind::ALL {
        let t = stats.times.get(phase);
        let pct = if total > 0.0 { 100.0 * t / total } else { 0.0 };
        let _ = writeln!(
            s,
            "{:<20} {:>12.1} {:>10.3} {:>7.1}",
            phase.name(),
            1e3 * t,
            1e3 * stats.per_step(t),
            pct
        );
    }
    let _ = writeln!(
        s,
        "{:<20} {:>12.1} {:>10.3} {:>7.1}",
        "step",
        1e3 * total,
        1e3 * stats.per_step(total),
        100.0
    );
    if info.surface_frames > 0 {
        // Beside the steps, not part of them: once per frame.
        let _ = writeln!(
            s,
            "{:<20} {:>12.1} {:>10.3}   ({} frames, {:.1} ms per frame)",
            "surface",
            1e3 * info.surface_s,
            1e3 * stats.per_step(info.surface_s),
            info.surface_frames,
            1e3 * info.surface_s / info.surface_frames as f64
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "non-pressure CG: {:.2} iterations/step (max {}, {} steps at the cap), max force residual {:.2e}",
        stats.per_step(stats.cg_iterations as f64),
        stats.max_cg_iterations,
        stats.cg_max_iterations_hit,
        stats.max_force_residual
    );
    let _ = writeln!(
        s,
        "pressure: {:.2} iterations/step (max {}, {} steps at the cap); last density error {:.4} % avg, {:.4} % max",
        stats.per_step(stats.pressure_iterations as f64),
        stats.max_pressure_iterations,
        stats.pressure_max_iterations_hit,
        sim.last.pressure.density_error_avg_percent,
        sim.last.pressure.density_error_max_percent
    );
    let outside = sim.particles_outside_domain();
    if outside > 0 {
        let _ = writeln!(s, "{outside} particles outside the domain");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_solve::CgReport;

    /// Water in a box, one step taken.
    fn stepped() -> Simulation {
        let scene = r#"{
            "Configuration": { "particleRadius": 0.05, "timeStepSize": 0.001, "cflMethod": 0 },
            "Materials": [ { "id": "water", "density0": 1000, "PIISPH": { "viscosity": 0.01 } } ],
            "RigidBodies": [ { "geometryFile": "UnitBox.obj", "translation": [0, 0.5, 0],
                "scale": [1, 1, 1], "isWall": true, "mapInvert": true } ],
            "FluidBlocks": [ { "id": "water", "start": [-0.3, 0.0, -0.3], "end": [0.3, 0.4, 0.3] } ]
        }"#;
        let loaded = sph_core::scene::load_scene_str(
            scene,
            "water.json",
            &Default::default(),
            &sph_solve::terms::scene_keys(),
        )
        .unwrap();
        let mut sim = Simulation::new(loaded.world, SimulationOptions::default());
        sim.step().unwrap();
        sim
    }

    #[test]
    fn a_sound_step_can_be_right() {
        let sim = stepped();
        assert_eq!(cannot_be_right(&sim, true), None);
    }

    #[test]
    fn a_solve_that_could_not_take_one_iteration_fails_the_run() {
        let mut sim = stepped();
        // What a residual that is not a number leaves: the cap reported
        // without one iteration.
        sim.last.cg = vec![(
            "fluid",
            CgReport {
                iterations: 0,
                force_residual: f64::NAN,
                momentum_residual: f64::NAN,
                hit_limit: true,
            },
        )];
        let why = cannot_be_right(&sim, false).expect("a failure");
        assert!(
            why.contains("fluid non-pressure solve could not act"),
            "{why}"
        );
        // At its cap after some iterations it only warns.
        sim.last.cg[0].1.iterations = 100;
        assert_eq!(cannot_be_right(&sim, false), None);
    }

    #[test]
    fn a_non_finite_state_stops_the_run_as_a_failed_step() {
        // The accepted ranges keep scenes from reaching one easily, so it
        // is set by hand: a value that is not a number ends the run
        // (exit 1), it does not go on.
        let mut sim = stepped();
        sim.particles.dynamic.velocity[3].y = f64::NAN;
        let e = sim.step().expect_err("a non-finite state");
        assert!(matches!(e, StepError::NotFinite { .. }), "{e}");
        assert_eq!(
            CliError::Simulation(e.to_string()).exit_code(),
            1,
            "a failed run"
        );
    }

    #[test]
    fn most_particles_out_of_the_domain_fail_the_run() {
        let mut sim = stepped();
        let n = sim.particles.n_dynamic();
        for p in sim.particles.dynamic.position.iter_mut().take(n / 2 + 1) {
            p.y = -50.0;
        }
        let why = cannot_be_right(&sim, true).expect("a failure");
        assert!(why.contains("have left the domain"), "{why}");
        // Half of them is not yet most.
        let mut sim = stepped();
        for p in sim.particles.dynamic.position.iter_mut().take(n / 2) {
            p.y = -50.0;
        }
        assert_eq!(cannot_be_right(&sim, true), None);
    }
}
