//! Checkpoints: the whole evolving state of a [`Simulation`] in one binary
//! file, so that a resumed run continues bit for bit like an uninterrupted
//! one. What the scene file determines (materials, boundary, rest state of
//! the solids, the kinematic bodies' motions) is rebuilt from the scene,
//! and kinematic bodies are placed at the restored time; only what changes
//! over time is stored: the per-particle fields the registry marks as
//! saved (`fields.rs`), time, run statistics, the last step's report and
//! the ejected particles.
//!
//! Layout (format version [`VERSION`]), little-endian:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `SPHSTATE` |
//! | 4 | format version (u32) |
//! | 8 + n | the scalar state as JSON (floats as their bits), length first |
//! | 8 + n | the caller's own data (e.g. the command line's run record), length first |
//! | 4 | number of fields, then per field: name and element type (each a u8 length and the bytes), rows (u64), bytes (u64), the rows |
//! | 4 | CRC-32 of everything before it |
//!
//! Nothing may follow the checksum. A file that fails any check is refused
//! as a whole: a checkpoint is used entirely or not at all.

use crate::cg::CgReport;
use crate::fields::{field, FIELDS};
use crate::simulation::Simulation;
use crate::stats::{RunStats, StepReport};
use crate::timers::PhaseTimes;
use serde::{Deserialize, Serialize};
use sph_fluid::PressureReport;
use std::io::{self, Read, Write};

const MAGIC: &[u8; 8] = b"SPHSTATE";
/// The magic of format 2 (positional, no checksum), recognised to say so.
const MAGIC_V2: &[u8; 8] = b"SPHCKPT2";
/// The format this build writes and reads.
pub const VERSION: u32 = 4;

/// Why a checkpoint could not be used.
#[derive(Debug)]
pub enum CheckpointError {
    Io(io::Error),
    /// Not a checkpoint, of another format version, or damaged.
    Format(String),
    /// A checkpoint of another scene or resolution.
    Mismatch(String),
}

impl std::fmt::Display for CheckpointError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CheckpointError::Io(e) => write!(f, "{e}"),
            CheckpointError::Format(m) => write!(f, "not a valid checkpoint: {m}"),
            CheckpointError::Mismatch(m) => write!(f, "checkpoint does not match the scene: {m}"),
        }
    }
}

impl std::error::Error for CheckpointError {}

impl From<io::Error> for CheckpointError {
    fn from(e: io::Error) -> Self {
        CheckpointError::Io(e)
    }
}

fn format_error(m: impl Into<String>) -> CheckpointError {
    CheckpointError::Format(m.into())
}

/// A float stored as its bits (JSON text would not give every value back exactly).
#[derive(Clone, Copy, Serialize, Deserialize)]
#[serde(transparent)]
struct Bits(u64);

impl From<f64> for Bits {
    fn from(v: f64) -> Self {
        Bits(v.to_bits())
    }
}

impl From<Bits> for f64 {
    fn from(b: Bits) -> Self {
        f64::from_bits(b.0)
    }
}

/// One non-pressure solve of the last step.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SolveRecord {
    system: String,
    iterations: usize,
    force_residual: Bits,
    momentum_residual: Bits,
    hit_limit: bool,
}

/// Everything but the per-particle fields.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    fluid_particles: usize,
    solid_particles: usize,
    boundary_particles: usize,
    materials: usize,
    time: Bits,
    steps: usize,
    sim_time: Bits,
    phase_seconds: Vec<Bits>,
    cg_iterations: usize,
    pressure_iterations: usize,
    max_cg_iterations: usize,
    max_pressure_iterations: usize,
    cg_max_iterations_hit: usize,
    pressure_max_iterations_hit: usize,
    max_force_residual: Bits,
    max_density_error_avg_percent: Bits,
    /// Solves the stored preconditioner blocks of each system served.
    diagonal_uses: [usize; 2],
    ejected: Vec<u32>,
    last_dt: Bits,
    last_solves: Vec<SolveRecord>,
    last_pressure_iterations: usize,
    last_density_error_avg_percent: Bits,
    last_density_error_max_percent: Bits,
    last_over_pressure_avg_percent: Bits,
    last_pressure_hit_limit: bool,
    last_fresh_neighbor_search: bool,
}

/// The system names of the step's solves (`StepReport::cg`).
fn system_name(name: &str) -> Option<&'static str> {
    ["coupled", "fluid", "solid"]
        .into_iter()
        .find(|&n| n == name)
}

fn put_bytes(out: &mut Vec<u8>, bytes: &[u8]) {
    out.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
    out.extend_from_slice(bytes);
}

fn put_name(out: &mut Vec<u8>, name: &str) {
    out.push(name.len() as u8);
    out.extend_from_slice(name.as_bytes());
}

/// Reads the checked body of a checkpoint.
struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], CheckpointError> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len())
            .ok_or_else(|| format_error(format!("{what}: the file ends early")))?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u8(&mut self, what: &str) -> Result<u8, CheckpointError> {
        Ok(self.take(1, what)?[0])
    }
    fn u32(&mut self, what: &str) -> Result<u32, CheckpointError> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().unwrap()))
    }
    fn u64(&mut self, what: &str) -> Result<u64, CheckpointError> {
        Ok(u64::from_le_bytes(self.take(8, what)?.try_into().unwrap()))
    }
    fn block(&mut self, what: &str) -> Result<&'a [u8], CheckpointError> {
        let n = self.u64(what)?;
        let n = usize::try_from(n).map_err(|_| format_error(format!("{what}: bad length")))?;
        self.take(n, what)
    }
    fn name(&mut self, what: &str) -> Result<&'a str, CheckpointError> {
        let n = self.u8(what)? as usize;
        std::str::from_utf8(self.take(n, what)?)
            .map_err(|_| format_error(format!("{what}: not text")))
    }
}

impl Simulation {
    /// Write the evolving state (see the module doc).
    pub fn write_checkpoint(&self, out: impl Write) -> io::Result<()> {
        self.write_checkpoint_with(&[], out)
    }

    /// [`Simulation::write_checkpoint`] with `app`, bytes of the caller's
    /// own (covered by the checksum, given back by
    /// [`Simulation::restore_checkpoint_with`]).
    pub fn write_checkpoint_with(&self, app: &[u8], mut out: impl Write) -> io::Result<()> {
        out.write_all(&self.checkpoint_bytes(app))?;
        out.flush()
    }

    /// The checkpoint as bytes.
    pub fn checkpoint_bytes(&self, app: &[u8]) -> Vec<u8> {
        let s = &self.stats;
        let last = &self.last;
        let header = Header {
            fluid_particles: self.particles.n_fluid,
            solid_particles: self.particles.n_solid(),
            boundary_particles: self.particles.boundary.len(),
            materials: self.materials.len(),
            time: self.time.into(),
            steps: s.steps,
            sim_time: s.sim_time.into(),
            phase_seconds: s.times.seconds.iter().map(|&v| v.into()).collect(),
            cg_iterations: s.cg_iterations,
            pressure_iterations: s.pressure_iterations,
            max_cg_iterations: s.max_cg_iterations,
            max_pressure_iterations: s.max_pressure_iterations,
            cg_max_iterations_hit: s.cg_max_iterations_hit,
            pressure_max_iterations_hit: s.pressure_max_iterations_hit,
            max_force_residual: s.max_force_residual.into(),
            max_density_error_avg_percent: s.max_density_error_avg_percent.into(),
            diagonal_uses: [self.diagonals[0].uses(), self.diagonals[1].uses()],
            ejected: self.ejected.iter().copied().collect(),
            last_dt: last.dt.into(),
            last_solves: last
                .cg
                .iter()
                .map(|(name, r)| SolveRecord {
                    system: name.to_string(),
                    iterations: r.iterations,
                    force_residual: r.force_residual.into(),
                    momentum_residual: r.momentum_residual.into(),
                    hit_limit: r.hit_limit,
                })
                .collect(),
            last_pressure_iterations: last.pressure.iterations,
            last_density_error_avg_percent: last.pressure.density_error_avg_percent.into(),
            last_density_error_max_percent: last.pressure.density_error_max_percent.into(),
            last_over_pressure_avg_percent: last.pressure.over_pressure_avg_percent.into(),
            last_pressure_hit_limit: last.pressure.hit_limit,
            last_fresh_neighbor_search: last.fresh_neighbor_search,
        };
        let mut out = Vec::new();
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        put_bytes(
            &mut out,
            &serde_json::to_vec(&header).expect("the header is plain data"),
        );
        put_bytes(&mut out, app);
        let saved: Vec<_> = FIELDS.iter().filter(|f| f.saved).collect();
        out.extend_from_slice(&(saved.len() as u32).to_le_bytes());
        for f in saved {
            put_name(&mut out, f.name);
            put_name(&mut out, f.type_name());
            let rows = f.len(self);
            out.extend_from_slice(&(rows as u64).to_le_bytes());
            out.extend_from_slice(&((rows * f.row_bytes()) as u64).to_le_bytes());
            f.encode(self, &mut out);
        }
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    /// Continue from a checkpoint written by [`Simulation::write_checkpoint`]
    /// for the same scene (this simulation must be freshly built from it).
    pub fn restore_checkpoint(&mut self, mut input: impl Read) -> Result<(), CheckpointError> {
        let mut bytes = Vec::new();
        input.read_to_end(&mut bytes)?;
        self.restore_checkpoint_with(&bytes).map(drop)
    }

    /// Restore from the bytes of a checkpoint; returns the caller's data
    /// stored with it. The file is checked whole (magic, version, checksum,
    /// every field's name, type and length against the scene) before
    /// anything is changed; after an error, build the simulation afresh.
    pub fn restore_checkpoint_with(&mut self, bytes: &[u8]) -> Result<Vec<u8>, CheckpointError> {
        if bytes.len() >= 8 && &bytes[..8] == MAGIC_V2 {
            return Err(format_error(format!(
                "format version 2 of an older sph; this one reads version {VERSION}"
            )));
        }
        if bytes.len() < 8 || &bytes[..8] != MAGIC {
            return Err(format_error("wrong magic number"));
        }
        if bytes.len() < 16 {
            return Err(format_error("the file ends early"));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap());
        if version != VERSION {
            return Err(format_error(format!(
                "format version {version}; this sph reads version {VERSION}"
            )));
        }
        let (body, crc) = bytes.split_at(bytes.len() - 4);
        if crc32fast::hash(body).to_le_bytes() != crc {
            return Err(format_error(
                "checksum mismatch (the file is damaged, truncated or has bytes appended)",
            ));
        }
        let mut r = Cursor {
            bytes: body,
            at: 12,
        };
        let header: Header = serde_json::from_slice(r.block("header")?)
            .map_err(|e| format_error(format!("header: {e}")))?;
        let app = r.block("caller data")?.to_vec();
        self.check_header(&header)?;

        // Decode every field into a copy first: nothing changes unless all fit.
        let count = r.u32("field count")? as usize;
        let mut fields = Vec::with_capacity(count);
        for _ in 0..count {
            let name = r.name("field name")?;
            let type_name = r.name("field type")?;
            let rows = r.u64("field rows")?;
            let data = r.block("field data")?;
            let f = field(name)
                .filter(|f| f.saved)
                .ok_or_else(|| format_error(format!("unknown field {name:?}")))?;
            if type_name != f.type_name() {
                return Err(format_error(format!(
                    "field {name}: type {type_name}, expected {}",
                    f.type_name()
                )));
            }
            let expected = f.expected_len(self);
            let rows = usize::try_from(rows).unwrap_or(usize::MAX);
            if rows != expected && !(f.optional && rows == 0) {
                return Err(CheckpointError::Mismatch(format!(
                    "{name}: {rows} rows in the checkpoint, {expected} in the scene"
                )));
            }
            if data.len() != rows * f.row_bytes() {
                return Err(format_error(format!("field {name}: bad length")));
            }
            if fields
                .iter()
                .any(|(g, _, _): &(&_, _, _)| std::ptr::eq(*g, f))
            {
                return Err(format_error(format!("field {name} twice")));
            }
            fields.push((f, rows, data));
        }
        if r.at != body.len() {
            return Err(format_error("bytes after the last field"));
        }
        if let Some(missing) = FIELDS
            .iter()
            .filter(|f| f.saved)
            .find(|f| !fields.iter().any(|(g, _, _)| std::ptr::eq(*g, *f)))
        {
            return Err(format_error(format!("field {} missing", missing.name)));
        }
        // Checked whole: from here on only values change.
        for (f, rows, data) in fields {
            if !f.decode(self, rows, data) {
                return Err(format_error(format!("field {}: bad length", f.name)));
            }
        }
        if self
            .particles
            .dynamic
            .material
            .iter()
            .any(|&m| m as usize >= self.materials.len())
        {
            return Err(CheckpointError::Mismatch("unknown material index".into()));
        }
        self.apply_header(header)?;
        // Kinematic bodies are functions of time: not stored, but put where
        // their motions have them at the restored time.
        self.place_boundary_at_current_time();
        Ok(app)
    }

    fn check_header(&self, h: &Header) -> Result<(), CheckpointError> {
        let scene = [
            ("fluid particles", self.particles.n_fluid, h.fluid_particles),
            (
                "solid particles",
                self.particles.n_solid(),
                h.solid_particles,
            ),
            (
                "boundary particles",
                self.particles.boundary.len(),
                h.boundary_particles,
            ),
            ("materials", self.materials.len(), h.materials),
        ];
        for (what, here, there) in scene {
            if here != there {
                return Err(CheckpointError::Mismatch(format!(
                    "{there} {what} in the checkpoint, {here} in the scene"
                )));
            }
        }
        if h.phase_seconds.len() != PhaseTimes::default().seconds.len() {
            return Err(format_error("timers of another build"));
        }
        if h.ejected
            .iter()
            .any(|&id| id as usize >= self.particles.n_dynamic())
        {
            return Err(format_error("ejected particle id out of range"));
        }
        let time: f64 = h.time.into();
        if !time.is_finite() || time < 0.0 {
            return Err(format_error(format!("time {time}")));
        }
        Ok(())
    }

    /// Set the scalar state from a checked header.
    fn apply_header(&mut self, h: Header) -> Result<(), CheckpointError> {
        let mut times = PhaseTimes::default();
        for (t, &b) in times.seconds.iter_mut().zip(&h.phase_seconds) {
            *t = b.into();
        }
        self.time = h.time.into();
        self.stats = RunStats {
            steps: h.steps,
            sim_time: h.sim_time.into(),
            times,
            cg_iterations: h.cg_iterations,
            pressure_iterations: h.pressure_iterations,
            max_cg_iterations: h.max_cg_iterations,
            max_pressure_iterations: h.max_pressure_iterations,
            cg_max_iterations_hit: h.cg_max_iterations_hit,
            pressure_max_iterations_hit: h.pressure_max_iterations_hit,
            max_force_residual: h.max_force_residual.into(),
            max_density_error_avg_percent: h.max_density_error_avg_percent.into(),
        };
        for (d, uses) in self.diagonals.iter_mut().zip(h.diagonal_uses) {
            d.set_uses(uses);
        }
        self.ejected = h.ejected.into_iter().collect();
        let mut cg = Vec::new();
        for s in h.last_solves {
            let system = system_name(&s.system)
                .ok_or_else(|| format_error(format!("unknown system {:?}", s.system)))?;
            cg.push((
                system,
                CgReport {
                    iterations: s.iterations,
                    force_residual: s.force_residual.into(),
                    momentum_residual: s.momentum_residual.into(),
                    hit_limit: s.hit_limit,
                },
            ));
        }
        self.last = StepReport {
            dt: h.last_dt.into(),
            cg,
            pressure: PressureReport {
                iterations: h.last_pressure_iterations,
                density_error_avg_percent: h.last_density_error_avg_percent.into(),
                density_error_max_percent: h.last_density_error_max_percent.into(),
                over_pressure_avg_percent: h.last_over_pressure_avg_percent.into(),
                hit_limit: h.last_pressure_hit_limit,
            },
            times: PhaseTimes::default(),
            fresh_neighbor_search: h.last_fresh_neighbor_search,
            solve_seconds: Vec::new(),
        };
        if self
            .porous
            .as_ref()
            .is_some_and(|p| p.porosity.len() != p.saturation.len())
        {
            return Err(CheckpointError::Mismatch(
                "porosity and saturation of different lengths".into(),
            ));
        }
        if self.porous.as_ref().is_some_and(|p| p.porosity.is_empty()) {
            self.porous = None;
        }
        Ok(())
    }
}
