//! `sph render FRAMES...`: one PNG per CSV frame of `sph run --format csv`.

use super::frames::{expand, read_frame};
use super::mesh::{read_surface, surface_beside};
use super::{
    encode_png, estimate_spacing, render_with_surface, Axis, Bounds, RenderOptions, RenderParticle,
};
use crate::error::CliError;
use crate::output::is_frame_name;
use crate::output::{check_dir_writable_leaving_nothing, write_atomic};
use clap::Args;
use sph_core::particles::Phase;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Args)]
pub struct RenderArgs {
    /// CSV frames written by `sph run --format csv`, or directories of them
    /// (each stands for all its frame_*.csv files).
    #[arg(value_name = "FRAMES", required = true, num_args = 1..)]
    pub frames: Vec<PathBuf>,

    /// Output directory [default: `png/` beside each frame]. Each picture is
    /// named after its frame: frame_00003.csv gives frame_00003.png.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,

    /// View direction: `-z` looks from +z toward -z (x right, y up), `-y`
    /// looks down from above, `x` looks from -x toward +x, and so on.
    #[arg(long, value_name = "AXIS", default_value = "-z", allow_hyphen_values = true,
          value_parser = parse_axis)]
    pub axis: Axis,

    /// Picture width in pixels.
    #[arg(long, value_name = "W", default_value_t = 800,
          value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: u32,

    /// Picture height in pixels.
    #[arg(long, value_name = "H", default_value_t = 600,
          value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: u32,

    /// Splat radius in pixels [default: half the particle spacing].
    #[arg(long = "radius-px", value_name = "P", value_parser = positive_f64)]
    pub radius_px: Option<f64>,

    /// The box to frame, in m [default: all particles of each frame].
    #[arg(long, value_name = "MINX,MINY,MINZ,MAXX,MAXY,MAXZ", allow_hyphen_values = true,
          value_parser = parse_bounds)]
    pub bounds: Option<Bounds>,

    /// Leave out the boundary (wall) particles.
    #[arg(long)]
    pub no_boundary: bool,

    /// Draw only the particles inside --bounds (a cut-away view, e.g. half the tank).
    #[arg(long, requires = "bounds")]
    pub cut: bool,

    /// Draw the fluid as its surface mesh, shaded, instead of its particles:
    /// `surface_NNNNN.vtk` beside each frame_NNNNN.csv (`sph run --surface`
    /// or `sph surface`).
    #[arg(long)]
    pub surface: bool,

    /// Print nothing on success.
    #[arg(short, long)]
    pub quiet: bool,
}

fn parse_axis(s: &str) -> Result<Axis, String> {
    s.parse()
}

fn parse_bounds(s: &str) -> Result<Bounds, String> {
    s.parse()
}

fn positive_f64(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(_) => Err(format!("`{s}` must be a finite number greater than 0")),
        Err(_) => Err(format!("`{s}` is not a number")),
    }
}

impl RenderArgs {
    pub fn options(&self) -> RenderOptions {
        RenderOptions {
            width: self.width,
            height: self.height,
            axis: self.axis,
            radius_px: self.radius_px,
            bounds: self.bounds,
            boundary: !self.no_boundary,
            cut: self.cut,
        }
    }
}

/// Where the picture of `frame` goes.
fn picture_path(frame: &Path, out: Option<&Path>) -> PathBuf {
    let dir = match out {
        Some(d) => d.to_path_buf(),
        None => match frame.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.join("png"),
            _ => PathBuf::from("png"),
        },
    };
    let stem = frame
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "frame".into());
    dir.join(format!("{stem}.png"))
}

/// Boundary rows are in the first CSV frame of a run only (walls do not
/// move): frames without them borrow those of the first frame_*.csv in
/// their directory, read once per directory.
#[derive(Default)]
struct BoundaryCache {
    by_dir: HashMap<PathBuf, Vec<RenderParticle>>,
}

impl BoundaryCache {
    fn for_frame(&mut self, frame: &Path) -> &[RenderParticle] {
        let dir = match frame.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        self.by_dir.entry(dir).or_insert_with_key(|dir| {
            let first = std::fs::read_dir(dir).ok().and_then(|entries| {
                entries
                    .flatten()
                    .filter(|e| {
                        e.file_name()
                            .to_str()
                            .is_some_and(|n| is_frame_name(n, "csv"))
                    })
                    .map(|e| e.path())
                    .min()
            });
            // Best effort: a frame that cannot be read here is reported when
            // it is rendered itself.
            first
                .and_then(|f| read_frame(&f).ok())
                .map(|ps| {
                    ps.into_iter()
                        .filter(|p| p.phase == Phase::Boundary)
                        .collect()
                })
                .unwrap_or_default()
        })
    }
}

pub fn render_frames(args: &RenderArgs) -> Result<(), CliError> {
    let frames = expand(&args.frames)?;
    let targets: Vec<PathBuf> = frames
        .iter()
        .map(|f| picture_path(f, args.out.as_deref()))
        .collect();
    let mut seen = HashSet::new();
    for (frame, target) in frames.iter().zip(&targets) {
        if !seen.insert(target) {
            return Err(CliError::input(format!(
                "two frames would be written to {} (the second is {}); render them to different --out directories",
                target.display(),
                frame.display()
            )));
        }
    }
    // Every picture directory is checked before the first frame is drawn.
    let mut checked = HashSet::new();
    for dir in targets
        .iter()
        .filter_map(|t| t.parent().filter(|d| !d.as_os_str().is_empty()))
    {
        if checked.insert(dir) {
            check_dir_writable_leaving_nothing(dir, "output directory")?;
        }
    }
    // Every surface is there before the first picture is drawn.
    let surfaces: Vec<Option<PathBuf>> = frames
        .iter()
        .map(|f| {
            if !args.surface {
                return Ok(None);
            }
            match surface_beside(f) {
                Some(s) if s.is_file() => Ok(Some(s)),
                Some(s) => Err(CliError::input(format!(
                    "--surface: no surface mesh {} beside {} (write it with `sph surface`)",
                    s.display(),
                    f.display()
                ))),
                None => Err(CliError::input(format!(
                    "--surface: {} is not named frame_NNNNN.csv, so it has no surface_NNNNN.vtk",
                    f.display()
                ))),
            }
        })
        .collect::<Result<_, _>>()?;
    let opts = args.options();
    let mut boundaries = BoundaryCache::default();
    let mut dirs = HashSet::new();
    for ((frame, target), surface) in frames.iter().zip(&targets).zip(&surfaces) {
        let mut particles = read_frame(frame)?;
        let triangles = surface.as_deref().map(read_surface).transpose()?;
        // Spacing from the moving particles before borrowed walls join them.
        let spacing = estimate_spacing(&particles).unwrap_or(0.0);
        if opts.boundary && !particles.iter().any(|p| p.phase == Phase::Boundary) {
            particles.extend_from_slice(boundaries.for_frame(frame));
        }
        let img = render_with_surface(&particles, spacing, &opts, triangles.as_deref());
        let bytes = encode_png(&img)?;
        if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
            if dirs.insert(dir.to_path_buf()) {
                std::fs::create_dir_all(dir)
                    .map_err(|e| CliError::io("cannot create output directory", dir, &e))?;
            }
        }
        write_atomic(target, &bytes)?;
    }
    if !args.quiet {
        let mut dirs: Vec<_> = dirs.into_iter().collect();
        dirs.sort();
        let where_ = dirs
            .iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>()
            .join(", ");
        println!(
            "{} picture{} ({}x{}, looking along {}) in {where_}",
            frames.len(),
            if frames.len() == 1 { "" } else { "s" },
            opts.width,
            opts.height,
            opts.axis
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picture_paths() {
        assert_eq!(
            picture_path(Path::new("out/run/frame_00003.csv"), None),
            PathBuf::from("out/run/png/frame_00003.png")
        );
        assert_eq!(
            picture_path(Path::new("frame_00003.csv"), None),
            PathBuf::from("png/frame_00003.png")
        );
        assert_eq!(
            picture_path(Path::new("a/frame_1.csv"), Some(Path::new("pics"))),
            PathBuf::from("pics/frame_1.png")
        );
    }

    #[test]
    fn positive_numbers_only() {
        assert_eq!(positive_f64("2.5"), Ok(2.5));
        assert!(positive_f64("0").is_err());
        assert!(positive_f64("x").is_err());
        assert!(positive_f64("inf").is_err());
    }
}
