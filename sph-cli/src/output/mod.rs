//! Output of `sph run`: frames (VTK, CSV or bgeo), the ParaView series file,
//! the surface meshes and the JSON summary. Every regular file is written to
//! a temporary name in its directory and renamed into place, so no reader
//! ever sees a half-written file; special files (devices, FIFOs) are
//! written through, never replaced.

pub mod bgeo;
pub mod columns;
pub mod csv;
pub mod summary;
pub mod surface;
pub mod vtk;

use crate::cli::Format;
use crate::error::CliError;
use sph_solve::Simulation;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use surface::SurfaceOutput;

/// Writes the frames of one run into one directory.
pub struct FrameWriter {
    dir: PathBuf,
    format: Format,
    frames: usize,
    /// `(time, file name)` of every frame so far, for `series.pvd` (and,
    /// with surfaces, for their collections whatever the format).
    series: Vec<(f64, String)>,
    /// Surface meshes beside the frames.
    surface: Option<SurfaceOutput>,
}

impl FrameWriter {
    /// Create `dir` (unless the format is `none`) and remove frames a
    /// previous run left there, so that the directory holds one series.
    pub fn create(dir: &Path, format: Format) -> Result<Self, CliError> {
        if format != Format::None {
            check_dir_writable(dir, "output directory")?;
            remove_stale_frames(dir)?;
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            format,
            frames: 0,
            series: Vec::new(),
            surface: None,
        })
    }

    /// Go on writing the series of a resumed run: `frames` frames exist,
    /// `series` lists them for `series.pvd`; nothing is removed.
    pub fn resume(
        dir: &Path,
        format: Format,
        frames: usize,
        series: Vec<(f64, String)>,
    ) -> Result<Self, CliError> {
        if format != Format::None {
            if !dir.is_dir() {
                return Err(CliError::input(format!(
                    "output directory {} of the resumed run is missing",
                    dir.display()
                )));
            }
            check_dir_writable(dir, "output directory")?;
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            format,
            frames,
            series,
            surface: None,
        })
    }

    /// Reconstruct surfaces beside the frames (continuing the series of
    /// the frames written so far).
    pub fn with_surface(mut self, mut surface: SurfaceOutput) -> Self {
        surface.resume(self.series.iter().map(|(t, _)| *t));
        self.surface = Some(surface);
        self
    }

    /// The surface output, when surfaces are reconstructed.
    pub fn surface(&self) -> Option<&SurfaceOutput> {
        self.surface.as_ref()
    }

    /// Remove the files of frame `index` (if there are any).
    pub fn discard_frame(&self, index: usize) -> Result<(), CliError> {
        let mut names = vec![
            format!("frame_{index:05}.vtk"),
            format!("frame_{index:05}.csv"),
            format!("frame_{index:05}.bgeo"),
            vtk::moving_boundary_file(index),
            bgeo::moving_boundary_file(index),
        ];
        for which in [surface::Wrapped::Fluid, surface::Wrapped::Solids] {
            for ext in ["vtk", "obj", "ply"] {
                names.push(format!("{}.{ext}", which.stem(index)));
            }
        }
        for name in names {
            let path = self.dir.join(name);
            match fs::remove_file(&path) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(CliError::io("cannot remove", &path, &e))
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// `(time, file)` of the VTK frames written so far.
    pub fn series(&self) -> &[(f64, String)] {
        &self.series
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Write the current state of `sim` as the next frame.
    pub fn write(&mut self, sim: &Simulation) -> Result<(), CliError> {
        let index = self.frames;
        match self.format {
            Format::None => return Ok(()),
            Format::Vtk => {
                if index == 0 && !sim.particles.boundary.is_empty() {
                    let bytes = vtk::encode(vtk::boundary_dataset(sim)).map_err(|e| {
                        CliError::Output(format!("cannot encode {}: {e}", vtk::BOUNDARY_FILE))
                    })?;
                    write_atomic(&self.dir.join(vtk::BOUNDARY_FILE), &bytes)?;
                }
                // Kinematic bodies move: the boundary of every frame, too.
                if sim.has_kinematic_boundary() {
                    let name = vtk::moving_boundary_file(index);
                    let bytes = vtk::encode(vtk::boundary_dataset(sim))
                        .map_err(|e| CliError::Output(format!("cannot encode {name}: {e}")))?;
                    write_atomic(&self.dir.join(&name), &bytes)?;
                }
                let name = format!("frame_{index:05}.vtk");
                let bytes = vtk::encode(vtk::frame_dataset(sim))
                    .map_err(|e| CliError::Output(format!("cannot encode {name}: {e}")))?;
                write_atomic(&self.dir.join(&name), &bytes)?;
                self.series.push((sim.time, name));
                write_atomic(
                    &self.dir.join(vtk::SERIES_FILE),
                    vtk::pvd_xml(&self.series).as_bytes(),
                )?;
            }
            Format::Csv => {
                let name = format!("frame_{index:05}.csv");
                let boundary = index == 0 || sim.has_kinematic_boundary();
                let text = csv::frame_csv(sim, boundary);
                write_atomic(&self.dir.join(&name), text.as_bytes())?;
                self.note_for_surface(sim.time, name);
            }
            Format::Bgeo => {
                let encoded = |name: &str, bytes: Result<Vec<u8>, String>| {
                    bytes.map_err(|e| CliError::Output(format!("cannot encode {name}: {e}")))
                };
                if index == 0 && !sim.particles.boundary.is_empty() {
                    let bytes = encoded(bgeo::BOUNDARY_FILE, bgeo::boundary_bytes(sim))?;
                    write_atomic(&self.dir.join(bgeo::BOUNDARY_FILE), &bytes)?;
                }
                if sim.has_kinematic_boundary() {
                    let name = bgeo::moving_boundary_file(index);
                    let bytes = encoded(&name, bgeo::boundary_bytes(sim))?;
                    write_atomic(&self.dir.join(&name), &bytes)?;
                }
                let name = format!("frame_{index:05}.bgeo");
                let bytes = encoded(&name, bgeo::frame_bytes(sim))?;
                write_atomic(&self.dir.join(&name), &bytes)?;
                self.note_for_surface(sim.time, name);
            }
        }
        if let Some(surface) = &mut self.surface {
            let ps = &sim.particles;
            let f32s = |p: &[sph_core::Vector3<f64>]| -> Vec<_> {
                p.iter()
                    .map(|v| {
                        splashsurf_lib::nalgebra::Vector3::new(v.x as f32, v.y as f32, v.z as f32)
                    })
                    .collect()
            };
            let (fluid, solids) = ps.dynamic.position.split_at(ps.n_fluid);
            let solids = if surface.params.surface_solids {
                f32s(solids)
            } else {
                Vec::new()
            };
            surface.write_frame(&self.dir, index, sim.time, &f32s(fluid), &solids, &sim.name)?;
        }
        self.frames += 1;
        Ok(())
    }

    /// List a CSV or bgeo frame in the series when surfaces are dated by it
    /// (the VTK frames always are).
    fn note_for_surface(&mut self, time: f64, name: String) {
        if self.surface.is_some() {
            self.series.push((time, name));
        }
    }
}

/// Is `name` one of the files a run writes (`frame_NNNNN.vtk|csv|bgeo`,
/// `boundary_NNNNN.vtk|bgeo`, `series.pvd`, `boundary.vtk|bgeo`, the
/// surface meshes and their collections)?
fn is_run_output(name: &str) -> bool {
    if name == vtk::SERIES_FILE || name == vtk::BOUNDARY_FILE || name == bgeo::BOUNDARY_FILE {
        return true;
    }
    if surface::is_surface_output(name) {
        return true;
    }
    if let Some(digits) = name
        .strip_prefix("boundary_")
        .and_then(|r| r.strip_suffix(".vtk").or_else(|| r.strip_suffix(".bgeo")))
    {
        return digits.len() >= 5 && digits.bytes().all(|b| b.is_ascii_digit());
    }
    let Some(rest) = name.strip_prefix("frame_") else {
        return false;
    };
    let Some(digits) = rest
        .strip_suffix(".vtk")
        .or_else(|| rest.strip_suffix(".csv"))
        .or_else(|| rest.strip_suffix(".bgeo"))
    else {
        return false;
    };
    digits.len() >= 5 && digits.bytes().all(|b| b.is_ascii_digit())
}

fn remove_stale_frames(dir: &Path) -> Result<(), CliError> {
    let entries =
        fs::read_dir(dir).map_err(|e| CliError::io("cannot read output directory", dir, &e))?;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        if is_run_output(name) && entry.file_type().is_ok_and(|t| t.is_file()) {
            let path = entry.path();
            fs::remove_file(&path)
                .map_err(|e| CliError::io("cannot remove old frame", &path, &e))?;
        }
    }
    Ok(())
}

/// Write `bytes` to `path`. A regular file (or a new path) is written
/// through a temporary file in the same directory and a rename, so `path`
/// is either absent, the old file, or complete. Anything else is written
/// through, never replaced: a device (`/dev/null`, `/dev/full`), a FIFO,
/// or a symlink, whose target is written as the path itself would be. A
/// failed write (`/dev/full`: no space left) is an output error (exit 1).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    match fs::symlink_metadata(path) {
        Ok(meta) if meta.file_type().is_symlink() => {
            let target = fs::canonicalize(path)
                .map_err(|e| CliError::write("cannot follow the symlink", path, &e))?;
            write_atomic(&target, bytes)
        }
        Ok(meta) if meta.is_dir() => Err(CliError::Output(format!(
            "cannot write {}: it is a directory",
            path.display()
        ))),
        Ok(meta) if !meta.is_file() => write_through(path, bytes),
        _ => write_renamed(path, bytes),
    }
}

/// Write into the existing special file `path` (no truncation, no rename).
fn write_through(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    let result = (|| -> std::io::Result<()> {
        let mut f = fs::OpenOptions::new().write(true).open(path)?;
        f.write_all(bytes)?;
        f.flush()
    })();
    result.map_err(|e| CliError::write("cannot write", path, &e))
}

fn temp_beside(path: &Path) -> PathBuf {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    dir.join(format!(".{file_name}.tmp-{}", std::process::id()))
}

fn write_renamed(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    let tmp = temp_beside(path);
    let result = (|| -> std::io::Result<()> {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.flush()?;
        drop(f);
        fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = fs::remove_file(&tmp);
        CliError::write("cannot write", path, &e)
    })
}

/// Check before the run that new files can be made in `dir`, creating it
/// (`what` names it in the message): a directory on a read-only file
/// system, or one that takes no new files such as `/proc`, is bad input
/// (exit 2) found up front, not a run that fails at its first frame.
pub fn check_dir_writable(dir: &Path, what: &str) -> Result<(), CliError> {
    fs::create_dir_all(dir).map_err(|e| CliError::io(&format!("cannot create {what}"), dir, &e))?;
    if !dir.is_dir() {
        return Err(CliError::input(format!(
            "{what} {} is not a directory",
            dir.display()
        )));
    }
    let probe = dir.join(format!(".sph-probe-{}", std::process::id()));
    match fs::File::create(&probe) {
        Ok(_) => {
            let _ = fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(CliError::input(format!(
            "{what} {}: cannot create files in it: {e}",
            dir.display()
        ))),
    }
}

/// [`check_dir_writable`] that leaves the file system as it found it: the
/// directories it had to create are removed again, so that a command which
/// checks its output locations before reading its input leaves nothing
/// behind when the input is bad.
pub fn check_dir_writable_leaving_nothing(dir: &Path, what: &str) -> Result<(), CliError> {
    // The missing directories, deepest first.
    let mut missing = Vec::new();
    let mut next = Some(dir);
    while let Some(d) = next.filter(|d| !d.as_os_str().is_empty()) {
        if fs::symlink_metadata(d).is_ok() {
            break;
        }
        missing.push(d.to_path_buf());
        next = d.parent();
    }
    let result = check_dir_writable(dir, what);
    for d in &missing {
        let _ = fs::remove_dir(d);
    }
    result
}

/// Check before the run that `path` can be written as [`write_atomic`]
/// will write it, creating its directory: a bad path is bad input (exit 2)
/// found up front, not after the run.
pub fn check_writable(path: &Path, what: &str) -> Result<(), CliError> {
    let bad = |why: String| CliError::input(format!("{what} {}: {why}", path.display()));
    match fs::symlink_metadata(path) {
        Ok(meta) if meta.file_type().is_symlink() => {
            let target = fs::canonicalize(path)
                .map_err(|e| bad(format!("cannot follow the symlink: {e}")))?;
            check_writable(&target, what)
        }
        Ok(meta) if meta.is_dir() => Err(bad("is a directory".into())),
        Ok(meta) if !meta.is_file() => {
            // A device or FIFO: opened when written (a FIFO would block
            // here until read), so only its permission is checked.
            let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes())
                .map_err(|_| bad("a path with a NUL byte".into()))?;
            // SAFETY: `c` is a valid NUL-terminated string for the call.
            if unsafe { libc::access(c.as_ptr(), libc::W_OK) } == 0 {
                Ok(())
            } else {
                Err(bad(std::io::Error::last_os_error().to_string()))
            }
        }
        _ => {
            if let Some(p) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
                fs::create_dir_all(p)
                    .map_err(|e| bad(format!("cannot create its directory: {e}")))?;
            }
            if path.exists() {
                fs::OpenOptions::new()
                    .append(true)
                    .open(path)
                    .map_err(|e| bad(e.to_string()))?;
            }
            // The rename needs a temporary file beside it.
            let tmp = temp_beside(path);
            fs::File::create(&tmp)
                .map_err(|e| bad(format!("cannot create files in its directory: {e}")))?;
            let _ = fs::remove_file(&tmp);
            Ok(())
        }
    }
}

/// Whether `name` is a frame of `sph run` in `extension`:
/// `frame_NNNNN.<extension>`, five or more digits.
pub fn is_frame_name(name: &str, extension: &str) -> bool {
    name.strip_prefix("frame_")
        .and_then(|n| n.strip_suffix(extension))
        .and_then(|n| n.strip_suffix('.'))
        .is_some_and(|d| d.len() >= 5 && d.bytes().all(|b| b.is_ascii_digit()))
}

/// The frames in `extension` that `paths` name: files as given,
/// directories as the frames in them (`frame_NNNNN.<extension>`), in name
/// order. A directory without one, or a path that is neither, is an error.
pub fn frame_files(paths: &[PathBuf], extension: &str) -> Result<Vec<PathBuf>, CliError> {
    let mut files = Vec::new();
    for path in paths {
        if path.is_dir() {
            let entries = fs::read_dir(path)
                .map_err(|e| CliError::io("cannot read frames directory", path, &e))?;
            let mut found: Vec<PathBuf> = entries
                .flatten()
                .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
                .filter(|e| {
                    e.file_name()
                        .to_str()
                        .is_some_and(|n| is_frame_name(n, extension))
                })
                .map(|e| e.path())
                .collect();
            if found.is_empty() {
                return Err(CliError::input(format!(
                    "{}: no frames (frame_NNNNN.{extension}) in it",
                    path.display()
                )));
            }
            found.sort();
            files.extend(found);
        } else if path.is_file() {
            files.push(path.clone());
        } else {
            return Err(CliError::input(format!(
                "{}: no such frame file or directory",
                path.display()
            )));
        }
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recognises_own_files_only() {
        assert!(is_run_output("frame_00000.vtk"));
        assert!(is_run_output("frame_12345.csv"));
        assert!(is_run_output("frame_123456.csv"));
        assert!(is_run_output("series.pvd"));
        assert!(is_run_output("boundary.vtk"));
        assert!(is_run_output("boundary_00012.vtk"));
        assert!(is_run_output("frame_00003.bgeo"));
        assert!(is_run_output("boundary.bgeo"));
        assert!(is_run_output("boundary_00012.bgeo"));
        assert!(is_run_output("surface_00003.obj"));
        assert!(is_run_output("solids.pvd"));
        assert!(!is_run_output("boundary_12.vtk"));
        assert!(!is_run_output("boundary_00012.csv"));
        assert!(!is_run_output("frame_1.vtk"));
        assert!(!is_run_output("frame_0000a.vtk"));
        assert!(!is_run_output("summary.json"));
        assert!(!is_run_output("notes_00000.vtk"));
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = std::env::temp_dir().join(format!("sph-cli-atomic-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.txt");
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "two");
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(names.len(), 1);
        assert!(write_atomic(&path.join("below-a-file"), b"x").is_err());
        let _ = fs::remove_dir_all(&dir);
    }
}
