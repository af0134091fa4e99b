//! Long runs: checkpoints every K steps (`--checkpoint-every`), resuming
//! from the last one (`--resume DIR`), and Ctrl-C, SIGTERM or SIGHUP, which
//! finish the current step, write the frame, a checkpoint and the summary,
//! and exit with 128 + the signal's number (130 for Ctrl-C).
//!
//! A checkpoint is the directory `<out>/checkpoint/` with two files:
//! `state.bin`, the simulation's evolving state (`sph_solve::checkpoint`:
//! format version and checksum) together with where the output stands
//! ([`OutputState`]), and `run.json`, the options the run was started with
//! ([`RunRecord`], absolute paths, the checksum of its `state.bin`).
//!
//! A new checkpoint is written complete and synced to `checkpoint.tmp/`;
//! then the current one is renamed to `checkpoint.old/`, the new one to
//! `checkpoint/`, and the old one removed. Killed at any moment, the
//! output directory holds a complete `checkpoint/` or, between the two
//! renames, a complete `checkpoint.old/`, which `--resume` then uses.

use crate::cli::{Format, MeshFormat, SurfaceParams};
use crate::error::CliError;
use serde::{Deserialize, Serialize};
use sph_solve::Simulation;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicI32, Ordering};

/// Folder of the checkpoint inside the output directory.
pub const CHECKPOINT_DIR: &str = "checkpoint";
/// The previous checkpoint while a new one is renamed into place.
const OLD_DIR: &str = "checkpoint.old";
/// A checkpoint being written.
const NEW_DIR: &str = "checkpoint.tmp";
const STATE_FILE: &str = "state.bin";
const RUN_FILE: &str = "run.json";
/// Version of `run.json` and of [`OutputState`].
pub const RECORD_VERSION: u32 = 2;

/// How the run was started (`run.json`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunRecord {
    pub version: u32,
    /// The scene file (absolute path) and its display name.
    pub scene_file: PathBuf,
    pub scene_name: String,
    pub radius: Option<f64>,
    /// `"coupled"` or `"split"` when overridden.
    pub mode: Option<String>,
    /// End: a step count or a simulated time.
    pub end_steps: Option<usize>,
    pub end_time: Option<f64>,
    pub format: String,
    pub every: Option<u64>,
    pub png_every: Option<u64>,
    pub checkpoint_every: Option<u64>,
    /// The summary file (absolute path).
    pub summary: Option<PathBuf>,
    /// The output directory the run was started with (absolute path); a
    /// resumed run writes where its checkpoint is found.
    pub out: PathBuf,
    /// CRC-32 of the `state.bin` beside this record.
    pub state_checksum: u32,
    /// The surface reconstruction beside the frames (`--surface`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface: Option<SurfaceRecord>,
}

/// `--surface` and its parameters, as a run was started with them.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SurfaceRecord {
    pub solids: bool,
    pub smoothing_length: f64,
    pub cube_size: f64,
    pub iso: f64,
    /// `"obj"` or `"ply"`.
    pub mesh_format: String,
}

impl SurfaceRecord {
    pub fn of(params: &SurfaceParams) -> Self {
        Self {
            solids: params.surface_solids,
            smoothing_length: params.smoothing_length,
            cube_size: params.cube_size,
            iso: params.iso,
            mesh_format: match params.mesh_format {
                MeshFormat::Obj => "obj",
                MeshFormat::Ply => "ply",
            }
            .into(),
        }
    }

    pub fn params(&self) -> Result<SurfaceParams, CliError> {
        let bad = |key: &str, v: String| {
            CliError::input(format!(
                "{RUN_FILE}: surface.{key} = {v} is not a value sph writes"
            ))
        };
        let mesh_format = match self.mesh_format.as_str() {
            "obj" => MeshFormat::Obj,
            "ply" => MeshFormat::Ply,
            other => return Err(bad("mesh_format", format!("{other:?}"))),
        };
        for (key, v, ok) in [
            (
                "smoothing_length",
                self.smoothing_length,
                self.smoothing_length > 0.0,
            ),
            (
                "cube_size",
                self.cube_size,
                (0.05..=4.0).contains(&self.cube_size),
            ),
            ("iso", self.iso, self.iso > 0.0 && self.iso < 1.0),
        ] {
            if !(v.is_finite() && ok) {
                return Err(bad(key, v.to_string()));
            }
        }
        Ok(SurfaceParams {
            surface_solids: self.solids,
            smoothing_length: self.smoothing_length,
            cube_size: self.cube_size,
            iso: self.iso,
            mesh_format,
        })
    }
}

/// Where the output of the run stands at the checkpoint (stored in
/// `state.bin`, under its checksum).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OutputState {
    pub version: u32,
    /// Step count at the checkpoint (checked against the state).
    pub steps: usize,
    /// Regular frames written so far (the interrupt's frame not counted).
    pub frames: usize,
    /// The `(time bits, file)` list of the series of regular frames.
    pub series: Vec<(u64, String)>,
    /// Next frame time of a time-based schedule, as bits.
    pub next_frame_time: Option<u64>,
    /// Step of the last regular frame.
    pub last_frame_step: usize,
    /// The frame written when the run was stopped by a signal, outside the
    /// schedule (index `frames`): removed when the run resumes, so that the
    /// frames are numbered as an uninterrupted run numbers them.
    pub interrupt_frame: bool,
    /// PNG pictures written so far and the step of the last one.
    pub png_frames: usize,
    pub png_last_step: Option<usize>,
    /// CRC-32 of the scene file's bytes when the run started.
    pub scene_checksum: u32,
}

impl RunRecord {
    pub fn format(&self) -> Result<Format, CliError> {
        match self.format.as_str() {
            "vtk" => Ok(Format::Vtk),
            "csv" => Ok(Format::Csv),
            "bgeo" => Ok(Format::Bgeo),
            "none" => Ok(Format::None),
            other => Err(CliError::input(format!(
                "{RUN_FILE}: format = {other:?} is not vtk, csv, bgeo or none"
            ))),
        }
    }

    /// Refuse what no run could have written.
    fn check(&self, path: &Path) -> Result<(), CliError> {
        let bad =
            |key: &str, why: &str| Err(CliError::input(format!("{}: {key} {why}", path.display())));
        if self.version != RECORD_VERSION {
            return bad(
                "version",
                &format!("= {}, this sph reads {RECORD_VERSION}", self.version),
            );
        }
        for (key, v) in [
            ("every", self.every),
            ("png_every", self.png_every),
            ("checkpoint_every", self.checkpoint_every),
        ] {
            if v == Some(0) {
                return bad(key, "= 0 must be at least 1");
            }
        }
        if self.end_steps == Some(0) {
            return bad("end_steps", "= 0 must be at least 1");
        }
        if self.end_steps.is_some() && self.end_time.is_some() {
            return bad("end_steps", "and end_time are both set");
        }
        if let Some(t) = self.end_time.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return bad("end_time", &format!("= {t} must be a finite time above 0"));
        }
        if let Some(r) = self.radius.filter(|r| !(r.is_finite() && *r > 0.0)) {
            return bad("radius", &format!("= {r} must be a finite length above 0"));
        }
        for (key, p) in [
            ("scene_file", Some(&self.scene_file)),
            ("out", Some(&self.out)),
        ]
        .into_iter()
        .chain([("summary", self.summary.as_ref())])
        {
            if p.is_some_and(|p| !p.is_absolute()) {
                return bad(key, "must be an absolute path");
            }
        }
        if let Some(surface) = &self.surface {
            surface.params()?;
        }
        self.format().map(drop)
    }
}

pub fn format_name(format: Format) -> &'static str {
    match format {
        Format::Vtk => "vtk",
        Format::Csv => "csv",
        Format::Bgeo => "bgeo",
        Format::None => "none",
    }
}

/// CRC-32 of a file's bytes (0 if it cannot be read: the scene loader
/// reports that).
pub fn file_checksum(path: &Path) -> u32 {
    fs::read(path).map_or(0, |b| crc32fast::hash(&b))
}

fn write_synced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = fs::File::create(path)?;
    f.write_all(bytes)?;
    f.sync_all()
}

fn sync_dir(dir: &Path) -> std::io::Result<()> {
    fs::File::open(dir)?.sync_all()
}

/// For crash tests: with `SPH_CRASH_AT=N:K` in the environment the process
/// kills itself (SIGKILL, as `kill -9` would) at point K (1 to 6) of its
/// N-th checkpoint write.
fn crash_point(checkpoint: usize, point: usize) {
    let Ok(spec) = std::env::var("SPH_CRASH_AT") else {
        return;
    };
    if spec == format!("{checkpoint}:{point}") {
        // SAFETY: sending a signal to this process has no memory effects.
        unsafe {
            libc::kill(libc::getpid(), libc::SIGKILL);
        }
    }
}

/// Write `<out>/checkpoint/` (see the module doc for the order of writes);
/// `number` counts this process's checkpoints from 1.
pub fn write_checkpoint(
    sim: &Simulation,
    record: &RunRecord,
    output: &OutputState,
    out: &Path,
    number: usize,
) -> Result<(), CliError> {
    let crash = |point| crash_point(number, point);
    let fail = |what: &str, path: &Path, e: std::io::Error| CliError::write(what, path, &e);
    let app = serde_json::to_vec(output).expect("plain data");
    let state = sim.checkpoint_bytes(&app);
    let mut record = record.clone();
    record.state_checksum = crc32fast::hash(&state);
    let json = serde_json::to_string_pretty(&record).expect("plain data");

    let new = out.join(NEW_DIR);
    if new.exists() {
        fs::remove_dir_all(&new).map_err(|e| fail("cannot remove", &new, e))?;
    }
    fs::create_dir_all(&new).map_err(|e| fail("cannot create", &new, e))?;
    crash(1);
    write_synced(&new.join(STATE_FILE), &state)
        .map_err(|e| fail("cannot write", &new.join(STATE_FILE), e))?;
    crash(2);
    write_synced(&new.join(RUN_FILE), json.as_bytes())
        .map_err(|e| fail("cannot write", &new.join(RUN_FILE), e))?;
    sync_dir(&new).map_err(|e| fail("cannot sync", &new, e))?;
    crash(3);

    let current = out.join(CHECKPOINT_DIR);
    let old = out.join(OLD_DIR);
    if current.exists() {
        // `checkpoint/` is complete, so a `checkpoint.old/` beside it is stale.
        if old.exists() {
            fs::remove_dir_all(&old).map_err(|e| fail("cannot remove", &old, e))?;
        }
        fs::rename(&current, &old).map_err(|e| fail("cannot rename", &current, e))?;
    }
    crash(4);
    fs::rename(&new, &current).map_err(|e| fail("cannot rename", &new, e))?;
    sync_dir(out).map_err(|e| fail("cannot sync", out, e))?;
    crash(5);
    if old.exists() {
        fs::remove_dir_all(&old).map_err(|e| fail("cannot remove", &old, e))?;
    }
    crash(6);
    Ok(())
}

/// Remove the checkpoint a previous run left in `out` (a fresh run must
/// not be resumed as the old one).
pub fn remove_stale_checkpoint(out: &Path) -> Result<(), CliError> {
    for name in [CHECKPOINT_DIR, OLD_DIR, NEW_DIR] {
        let dir = out.join(name);
        if dir.join(STATE_FILE).exists() || dir.join(RUN_FILE).exists() || name == NEW_DIR {
            if dir.is_dir() {
                fs::remove_dir_all(&dir)
                    .map_err(|e| CliError::io("cannot remove old checkpoint", &dir, &e))?;
            }
        }
    }
    Ok(())
}

/// A checkpoint found on disk.
pub struct Found {
    /// The directory holding `state.bin` and `run.json`.
    pub base: PathBuf,
    /// The output directory the resumed run writes to (holds `base`).
    pub out: PathBuf,
    pub record: RunRecord,
}

/// Find and read the record of the run whose output directory (or
/// checkpoint directory) is `dir`.
pub fn read_record(dir: &Path) -> Result<Found, CliError> {
    let dir = std::path::absolute(dir).map_err(|e| CliError::io("cannot resolve", dir, &e))?;
    let base = if dir.join(RUN_FILE).is_file() {
        dir.clone()
    } else if dir.join(CHECKPOINT_DIR).join(RUN_FILE).is_file() {
        dir.join(CHECKPOINT_DIR)
    } else if dir.join(OLD_DIR).join(RUN_FILE).is_file() {
        dir.join(OLD_DIR)
    } else if !dir.is_dir() {
        return Err(CliError::input(format!(
            "--resume {}: no such directory",
            dir.display()
        )));
    } else {
        return Err(CliError::input(format!(
            "--resume {}: no checkpoint there (no {CHECKPOINT_DIR}/{RUN_FILE})",
            dir.display()
        )));
    };
    let out = base
        .parent()
        .map_or_else(|| base.clone(), Path::to_path_buf);
    let path = base.join(RUN_FILE);
    let text =
        fs::read_to_string(&path).map_err(|e| CliError::io("cannot read checkpoint", &path, &e))?;
    let record: RunRecord = serde_json::from_str(&text).map_err(|e| {
        CliError::input(format!("{}: not a checkpoint record: {e}", path.display()))
    })?;
    record.check(&path)?;
    Ok(Found { base, out, record })
}

/// Restore the simulation state saved beside the record; returns where
/// the output stood.
pub fn restore_state(sim: &mut Simulation, found: &Found) -> Result<OutputState, CliError> {
    let path = found.base.join(STATE_FILE);
    let bytes = fs::read(&path).map_err(|e| CliError::io("cannot read checkpoint", &path, &e))?;
    let app = sim
        .restore_checkpoint_with(&bytes)
        .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
    if crc32fast::hash(&bytes) != found.record.state_checksum {
        return Err(CliError::input(format!(
            "{}: state_checksum does not match {} (the two files are of different checkpoints)",
            found.base.join(RUN_FILE).display(),
            path.display()
        )));
    }
    let output: OutputState = serde_json::from_slice(&app)
        .map_err(|e| CliError::input(format!("{}: output state: {e}", path.display())))?;
    if output.version != RECORD_VERSION || output.steps != sim.stats.steps {
        return Err(CliError::input(format!(
            "{}: output state of version {} at {} steps, the simulation at {} steps",
            path.display(),
            output.version,
            output.steps,
            sim.stats.steps
        )));
    }
    Ok(output)
}

/// Which signal stopped the run (0: none yet).
static SIGNAL: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(signal: libc::c_int) {
    // An atomic store is all a signal handler may safely do here.
    SIGNAL.store(signal, Ordering::SeqCst);
}

/// Set when the process gets SIGINT (Ctrl-C), SIGTERM or SIGHUP; the step
/// loop finishes its step first. A second signal of the same kind ends the
/// process at once (the handler is reset to the default after the first).
#[derive(Clone, Copy, Default)]
pub struct Interrupt;

impl Interrupt {
    /// Install the handlers.
    pub fn install() -> Self {
        for signal in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
            // SAFETY: `on_signal` only stores to an atomic, which is
            // async-signal-safe; `sigaction` is given a zeroed, then filled,
            // struct that lives for the call.
            unsafe {
                let mut action: libc::sigaction = std::mem::zeroed();
                action.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as usize;
                action.sa_flags = libc::SA_RESETHAND | libc::SA_RESTART;
                libc::sigemptyset(&mut action.sa_mask);
                libc::sigaction(signal, &action, std::ptr::null_mut());
            }
        }
        Interrupt
    }

    /// The signal received so far, if any.
    pub fn requested(&self) -> Option<i32> {
        match SIGNAL.load(Ordering::SeqCst) {
            0 => None,
            s => Some(s),
        }
    }
}

/// The name of a signal the run stops on.
pub fn signal_name(signal: i32) -> &'static str {
    match signal {
        libc::SIGINT => "Ctrl-C (SIGINT)",
        libc::SIGTERM => "SIGTERM",
        libc::SIGHUP => "SIGHUP",
        _ => "a signal",
    }
}
