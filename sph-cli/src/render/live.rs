//! `sph run --png-every K`: pictures straight from the simulation,
//! `png/frame_NNNNN.png` in the output directory at step 0, every K steps
//! and at the end.

use super::{encode_png, render, RenderOptions, RenderParticle};
use crate::error::CliError;
use crate::output::{check_dir_writable, write_atomic};
use sph_core::particles::Phase;
use sph_solve::Simulation;
use std::path::{Path, PathBuf};

/// The sub-directory of the output directory that holds the pictures.
pub const PNG_DIR: &str = "png";

/// The particles of `sim` as the renderer sees them: fluid, solid (with the
/// saturation of the last step, 0 without porous coupling), boundary.
pub fn particles_of(sim: &Simulation) -> Vec<RenderParticle> {
    let ps = &sim.particles;
    let n = ps.n_dynamic();
    let saturation = sim.saturation().filter(|s| s.len() == n);
    let mut out = Vec::with_capacity(n + ps.boundary.len());
    for (k, &position) in ps.dynamic.position.iter().enumerate() {
        let phase = ps.phase(k);
        out.push(RenderParticle {
            position,
            phase,
            saturation: match (phase, saturation) {
                (Phase::Solid, Some(s)) => s[k],
                _ => 0.0,
            },
        });
    }
    out.extend(ps.boundary.position.iter().map(|&position| RenderParticle {
        position,
        phase: Phase::Boundary,
        saturation: 0.0,
    }));
    out
}

/// Writes the pictures of one run (nothing when `every` is None).
pub struct PngFrames {
    dir: PathBuf,
    every: Option<u64>,
    options: RenderOptions,
    frames: usize,
    last_step: Option<usize>,
}

impl PngFrames {
    /// With `every`, create `out_dir/png` and remove the pictures a previous
    /// run left there.
    pub fn create(out_dir: &Path, every: Option<u64>) -> Result<Self, CliError> {
        let dir = out_dir.join(PNG_DIR);
        if every.is_some() {
            check_dir_writable(&dir, "picture directory")?;
            let entries = std::fs::read_dir(&dir)
                .map_err(|e| CliError::io("cannot read output directory", &dir, &e))?;
            for entry in entries.flatten() {
                let name = entry.file_name();
                let stale = name.to_str().is_some_and(is_picture_name)
                    && entry.file_type().is_ok_and(|t| t.is_file());
                if stale {
                    let path = entry.path();
                    std::fs::remove_file(&path)
                        .map_err(|e| CliError::io("cannot remove old picture", &path, &e))?;
                }
            }
        }
        Ok(Self {
            dir,
            every: every.map(|k| k.max(1)),
            options: RenderOptions::default(),
            frames: 0,
            last_step: None,
        })
    }

    /// Go on with the pictures of a resumed run: `frames` exist, the last
    /// of them at `last_step`; nothing is removed.
    pub fn resume(
        out_dir: &Path,
        every: Option<u64>,
        frames: usize,
        last_step: Option<usize>,
    ) -> Result<Self, CliError> {
        let dir = out_dir.join(PNG_DIR);
        if every.is_some() {
            check_dir_writable(&dir, "picture directory")?;
        }
        Ok(Self {
            dir,
            every: every.map(|k| k.max(1)),
            options: RenderOptions::default(),
            frames,
            last_step,
        })
    }

    /// Pictures written so far and the step of the last one.
    pub fn written(&self) -> (usize, Option<usize>) {
        (self.frames, self.last_step)
    }

    /// Write a picture if one is due at the current step (step 0 and every K).
    pub fn step(&mut self, sim: &Simulation) -> Result<(), CliError> {
        match self.every {
            Some(k) if (sim.stats.steps as u64).is_multiple_of(k) => self.write(sim),
            _ => Ok(()),
        }
    }

    /// Write the final state unless it is already the last picture.
    pub fn finish(&mut self, sim: &Simulation) -> Result<(), CliError> {
        if self.every.is_some() && self.last_step != Some(sim.stats.steps) {
            self.write(sim)?;
        }
        Ok(())
    }

    fn write(&mut self, sim: &Simulation) -> Result<(), CliError> {
        let img = render(&particles_of(sim), 2.0 * sim.particle_radius, &self.options);
        let bytes = encode_png(&img)?;
        let path = self.dir.join(format!("frame_{:05}.png", self.frames));
        write_atomic(&path, &bytes)?;
        self.frames += 1;
        self.last_step = Some(sim.stats.steps);
        Ok(())
    }
}

/// `frame_NNNNN.png` (five or more digits).
fn is_picture_name(name: &str) -> bool {
    name.strip_prefix("frame_")
        .and_then(|r| r.strip_suffix(".png"))
        .is_some_and(|d| d.len() >= 5 && d.bytes().all(|b| b.is_ascii_digit()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picture_names() {
        assert!(is_picture_name("frame_00012.png"));
        assert!(!is_picture_name("frame_12.png"));
        assert!(!is_picture_name("frame_00012.csv"));
        assert!(!is_picture_name("dam_break.png"));
    }
}
