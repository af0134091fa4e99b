//! Long runs: checkpoints every K steps (`--checkpoint-every`), resuming
//! from the last one (`--resume DIR`), and Ctrl-C, which finishes the current
//! step, writes the frame, a checkpoint and the summary, and exits 130.
//!
//! A checkpoint is two files in `<out>/checkpoint/`: `state.bin`, the
//! simulation's evolving state (`sph_solve::checkpoint`), and `run.json`,
//! what the command line and the output writer need to go on exactly as an
//! uninterrupted run would. Both are written atomically, `state.bin` first.

use crate::cli::Format;
use crate::error::CliError;
use crate::output::write_atomic;
use serde::{Deserialize, Serialize};
use sph_solve::Simulation;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Folder of the checkpoint inside the output directory.
pub const CHECKPOINT_DIR: &str = "checkpoint";
const STATE_FILE: &str = "state.bin";
const RUN_FILE: &str = "run.json";

/// How the run was started and where its output stands.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RunRecord {
    /// The scene file (resolved path) and its display name.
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
    pub summary: Option<PathBuf>,
    pub out: PathBuf,
    /// Frames written so far and the `(time, file)` list of the series.
    pub frames: usize,
    pub series: Vec<(f64, String)>,
    /// Next frame time of a time-based schedule.
    pub next_frame_time: Option<f64>,
    /// Step count at the checkpoint (checked against the state).
    pub steps: usize,
}

impl RunRecord {
    pub fn format(&self) -> Result<Format, CliError> {
        match self.format.as_str() {
            "vtk" => Ok(Format::Vtk),
            "csv" => Ok(Format::Csv),
            "none" => Ok(Format::None),
            other => Err(CliError::input(format!(
                "{}: format = {other:?} is not vtk, csv or none",
                RUN_FILE
            ))),
        }
    }
}

pub fn format_name(format: Format) -> &'static str {
    match format {
        Format::Vtk => "vtk",
        Format::Csv => "csv",
        Format::None => "none",
    }
}

/// Write `<out>/checkpoint/{state.bin,run.json}`.
pub fn write_checkpoint(sim: &Simulation, record: &RunRecord) -> Result<(), CliError> {
    let dir = record.out.join(CHECKPOINT_DIR);
    std::fs::create_dir_all(&dir)
        .map_err(|e| CliError::io("cannot create checkpoint directory", &dir, &e))?;
    let mut state = Vec::new();
    sim.write_checkpoint(&mut state)
        .map_err(|e| CliError::io("cannot encode checkpoint", &dir.join(STATE_FILE), &e))?;
    write_atomic(&dir.join(STATE_FILE), &state)?;
    let json = serde_json::to_string_pretty(record).map_err(|e| {
        CliError::input(format!(
            "cannot encode {}: {e}",
            dir.join(RUN_FILE).display()
        ))
    })?;
    write_atomic(&dir.join(RUN_FILE), json.as_bytes())
}

/// Read the record of the run whose output directory (or checkpoint
/// directory) is `dir`.
pub fn read_record(dir: &Path) -> Result<(PathBuf, RunRecord), CliError> {
    let base = if dir.join(RUN_FILE).is_file() {
        dir.to_path_buf()
    } else {
        dir.join(CHECKPOINT_DIR)
    };
    let path = base.join(RUN_FILE);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| CliError::io("cannot read checkpoint", &path, &e))?;
    let record: RunRecord = serde_json::from_str(&text).map_err(|e| {
        CliError::input(format!("{}: not a checkpoint record: {e}", path.display()))
    })?;
    Ok((base, record))
}

/// Restore the simulation state saved beside the record.
pub fn restore_state(
    sim: &mut Simulation,
    base: &Path,
    record: &RunRecord,
) -> Result<(), CliError> {
    let path = base.join(STATE_FILE);
    let file = std::fs::File::open(&path)
        .map_err(|e| CliError::io("cannot read checkpoint", &path, &e))?;
    sim.restore_checkpoint(file)
        .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
    if sim.stats.steps != record.steps {
        return Err(CliError::input(format!(
            "{}: steps = {} but the state holds {} steps",
            base.join(RUN_FILE).display(),
            record.steps,
            sim.stats.steps
        )));
    }
    Ok(())
}

/// Set when the user presses Ctrl-C; the step loop finishes its step first.
#[derive(Clone, Default)]
pub struct Interrupt(Arc<AtomicBool>);

impl Interrupt {
    /// Install the Ctrl-C handler (once per process; later calls share none
    /// and simply never fire, which only matters in tests).
    pub fn install() -> Self {
        let flag = Interrupt::default();
        let inner = flag.0.clone();
        let _ = ctrlc::set_handler(move || inner.store(true, Ordering::SeqCst));
        flag
    }

    pub fn requested(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}
