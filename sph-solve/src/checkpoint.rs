//! Checkpoints: the whole evolving state of a [`Simulation`] in a small
//! binary file, so that a resumed run continues bit for bit like an
//! uninterrupted one. What the scene file determines (materials, boundary,
//! rest state of the solids, the kinematic bodies' motions) is rebuilt
//! from the scene, and kinematic bodies are placed at the restored time;
//! only what changes over time is stored: particles in their current order, solver warm
//! starts, rotations, time and run statistics.
//!
//! Layout: the magic `SPHCKPT2`, then little-endian fields in a fixed order
//! (counts as u64 before each array). Floats are stored as their bits.

use crate::precond::ForceDiagonal;
use crate::simulation::Simulation;
use crate::stats::RunStats;
use crate::timers::PhaseTimes;
use crate::warm_start::ChangeHistory;
use sph_core::context::PorousFields;
use sph_core::nalgebra::{Quaternion, UnitQuaternion};
use sph_core::{Matrix3, Vector3};
use std::io::{self, Read, Write};

const MAGIC: &[u8; 8] = b"SPHCKPT2";

/// Why a checkpoint could not be used.
#[derive(Debug)]
pub enum CheckpointError {
    Io(io::Error),
    /// Not a checkpoint, or of another version.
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
        if e.kind() == io::ErrorKind::UnexpectedEof {
            CheckpointError::Format("file ends early".into())
        } else {
            CheckpointError::Io(e)
        }
    }
}

struct Writer<W: Write>(W);

impl<W: Write> Writer<W> {
    fn u64(&mut self, v: u64) -> io::Result<()> {
        self.0.write_all(&v.to_le_bytes())
    }
    fn f64(&mut self, v: f64) -> io::Result<()> {
        self.u64(v.to_bits())
    }
    fn f64s(&mut self, v: &[f64]) -> io::Result<()> {
        self.u64(v.len() as u64)?;
        v.iter().try_for_each(|x| self.f64(*x))
    }
    fn vectors(&mut self, v: &[Vector3<f64>]) -> io::Result<()> {
        self.u64(v.len() as u64)?;
        v.iter()
            .try_for_each(|x| x.iter().try_for_each(|c| self.f64(*c)))
    }
    fn u64s(&mut self, v: impl ExactSizeIterator<Item = u64>) -> io::Result<()> {
        self.u64(v.len() as u64)?;
        v.into_iter().try_for_each(|x| self.u64(x))
    }
}

struct Reader<R: Read>(R);

impl<R: Read> Reader<R> {
    fn u64(&mut self) -> io::Result<u64> {
        let mut b = [0u8; 8];
        self.0.read_exact(&mut b)?;
        Ok(u64::from_le_bytes(b))
    }
    fn f64(&mut self) -> io::Result<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn len(&mut self, expected: Option<usize>, what: &str) -> Result<usize, CheckpointError> {
        let n = self.u64()? as usize;
        match expected {
            Some(e) if e != n => Err(CheckpointError::Mismatch(format!(
                "{what}: {n} in the checkpoint, {e} in the scene"
            ))),
            _ if n > 1 << 36 => Err(CheckpointError::Format(format!(
                "{what}: implausible length {n}"
            ))),
            _ => Ok(n),
        }
    }
    fn f64s(&mut self, expected: Option<usize>, what: &str) -> Result<Vec<f64>, CheckpointError> {
        let n = self.len(expected, what)?;
        (0..n).map(|_| self.f64().map_err(Into::into)).collect()
    }
    fn vectors(
        &mut self,
        expected: Option<usize>,
        what: &str,
    ) -> Result<Vec<Vector3<f64>>, CheckpointError> {
        let n = self.len(expected, what)?;
        (0..n)
            .map(|_| Ok(Vector3::new(self.f64()?, self.f64()?, self.f64()?)))
            .collect()
    }
    fn u64s(&mut self, expected: Option<usize>, what: &str) -> Result<Vec<u64>, CheckpointError> {
        let n = self.len(expected, what)?;
        (0..n).map(|_| self.u64().map_err(Into::into)).collect()
    }
}

impl Simulation {
    /// Write the evolving state (see the module doc).
    pub fn write_checkpoint(&self, out: impl Write) -> io::Result<()> {
        let mut w = Writer(io::BufWriter::new(out));
        w.0.write_all(MAGIC)?;
        let set = &self.particles.dynamic;
        w.u64(self.particles.n_fluid as u64)?;
        w.f64(self.time)?;
        w.u64s(set.id.iter().map(|&v| v as u64))?;
        w.u64s(set.material.iter().map(|&v| v as u64))?;
        w.u64s(set.object.iter().map(|&v| v as u64))?;
        w.u64s(set.fixed.iter().map(|&v| v as u64))?;
        w.f64s(&set.mass)?;
        w.vectors(&set.position)?;
        w.vectors(&set.velocity)?;
        w.f64s(&set.pressure)?;
        w.f64s(&set.compression_allowance)?;
        let (last_change, change_before) = self.changes.parts();
        w.vectors(last_change)?;
        w.vectors(change_before)?;
        for diagonal in &self.diagonals {
            let (blocks, uses) = diagonal.parts();
            w.u64(uses as u64)?;
            let flat: Vec<f64> = blocks.iter().flat_map(|m| m.iter().copied()).collect();
            w.f64s(&flat)?;
        }
        w.f64s(&self.density_hat)?;
        // The output fields of the last step (they were computed from the
        // positions at its start, so they cannot be recomputed from the state).
        let empty = Vec::new();
        let porous = self.porous.as_ref();
        w.f64s(porous.map_or(&empty, |p| &p.porosity))?;
        w.f64s(porous.map_or(&empty, |p| &p.saturation))?;
        let rotations: Vec<f64> = self
            .rotations()
            .iter()
            .flat_map(|q| q.coords.iter().copied().collect::<Vec<_>>())
            .collect();
        w.f64s(&rotations)?;
        let s = &self.stats;
        for v in [
            s.steps,
            s.cg_iterations,
            s.pressure_iterations,
            s.max_cg_iterations,
            s.max_pressure_iterations,
        ] {
            w.u64(v as u64)?;
        }
        for v in [s.cg_max_iterations_hit, s.pressure_max_iterations_hit] {
            w.u64(v as u64)?;
        }
        w.f64(s.sim_time)?;
        w.f64(s.max_force_residual)?;
        w.f64(s.max_density_error_avg_percent)?;
        w.f64s(&s.times.seconds)?;
        w.u64s(self.ejected.iter().map(|&id| id as u64))?;
        w.0.flush()
    }

    /// Continue from a checkpoint written by [`Simulation::write_checkpoint`]
    /// for the same scene (this simulation must be freshly built from it).
    pub fn restore_checkpoint(&mut self, input: impl Read) -> Result<(), CheckpointError> {
        let mut r = Reader(io::BufReader::new(input));
        let mut magic = [0u8; 8];
        r.0.read_exact(&mut magic)?;
        if &magic != MAGIC {
            return Err(CheckpointError::Format("wrong magic number".into()));
        }
        let n = self.particles.n_dynamic();
        let n_fluid = r.u64()? as usize;
        if n_fluid != self.particles.n_fluid {
            return Err(CheckpointError::Mismatch(format!(
                "{n_fluid} fluid particles in the checkpoint, {} in the scene",
                self.particles.n_fluid
            )));
        }
        let time = r.f64()?;
        let id = r.u64s(Some(n), "particle ids")?;
        let material = r.u64s(Some(n), "materials")?;
        let object = r.u64s(Some(n), "objects")?;
        let fixed = r.u64s(Some(n), "fixed flags")?;
        let mass = r.f64s(Some(n), "masses")?;
        let position = r.vectors(Some(n), "positions")?;
        let velocity = r.vectors(Some(n), "velocities")?;
        let pressure = r.f64s(Some(n), "pressures")?;
        let allowance = r.f64s(Some(n), "compression allowance")?;
        let last_change = r.vectors(None, "CG warm start")?;
        let change_before = r.vectors(None, "CG warm start")?;
        if [&last_change, &change_before]
            .iter()
            .any(|c| ![0, n].contains(&c.len()))
        {
            return Err(CheckpointError::Mismatch(
                "CG warm start of another particle count".into(),
            ));
        }
        let mut diagonals: [ForceDiagonal; 2] = Default::default();
        for diagonal in &mut diagonals {
            let uses = r.u64()? as usize;
            let flat = r.f64s(None, "preconditioner diagonal")?;
            if ![0, 9 * n].contains(&flat.len()) {
                return Err(CheckpointError::Mismatch(
                    "preconditioner diagonal of another particle count".into(),
                ));
            }
            let blocks = flat
                .chunks_exact(9)
                .map(Matrix3::from_column_slice)
                .collect();
            *diagonal = ForceDiagonal::from_parts(blocks, uses);
        }
        let density_hat = r.f64s(Some(n), "densities")?;
        let porosity = r.f64s(None, "porosity")?;
        let saturation = r.f64s(None, "saturation")?;
        if ![0, n].contains(&porosity.len()) || porosity.len() != saturation.len() {
            return Err(CheckpointError::Mismatch(
                "porous fields of another particle count".into(),
            ));
        }
        let rotations = r.f64s(Some(4 * self.particles.n_solid()), "rotations")?;
        let mut counts = [0usize; 7];
        for c in counts.iter_mut() {
            *c = r.u64()? as usize;
        }
        let sim_time = r.f64()?;
        let max_force_residual = r.f64()?;
        let max_density_error_avg_percent = r.f64()?;
        let seconds = r.f64s(Some(PhaseTimes::default().seconds.len()), "timers")?;
        let ejected = r.u64s(None, "ejected particles")?;
        if material.iter().any(|&m| m as usize >= self.materials.len()) {
            return Err(CheckpointError::Mismatch("unknown material index".into()));
        }
        let set = &mut self.particles.dynamic;
        set.id = id.into_iter().map(|v| v as u32).collect();
        set.material = material.into_iter().map(|v| v as u16).collect();
        set.object = object.into_iter().map(|v| v as u32).collect();
        set.fixed = fixed.into_iter().map(|v| v != 0).collect();
        set.mass = mass;
        set.position = position;
        set.velocity = velocity;
        set.pressure = pressure;
        set.compression_allowance = allowance;
        self.changes = ChangeHistory::from_parts(last_change, change_before);
        self.diagonals = diagonals;
        self.density_hat = density_hat;
        let quaternions = rotations
            .chunks_exact(4)
            .map(|c| UnitQuaternion::new_unchecked(Quaternion::new(c[3], c[0], c[1], c[2])))
            .collect();
        self.set_rotations(quaternions);
        self.time = time;
        self.ejected = ejected.into_iter().map(|id| id as u32).collect();
        let mut times = PhaseTimes::default();
        times.seconds.copy_from_slice(&seconds);
        self.stats = RunStats {
            steps: counts[0],
            cg_iterations: counts[1],
            pressure_iterations: counts[2],
            max_cg_iterations: counts[3],
            max_pressure_iterations: counts[4],
            cg_max_iterations_hit: counts[5],
            pressure_max_iterations_hit: counts[6],
            sim_time,
            times,
            max_force_residual,
            max_density_error_avg_percent,
        };
        self.porous = (!porosity.is_empty()).then_some(PorousFields {
            porosity,
            saturation,
        });
        // Kinematic bodies are functions of time: not stored, but put where
        // their motions have them at the restored time.
        self.place_boundary_at_current_time();
        Ok(())
    }
}
