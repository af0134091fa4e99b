//! Command-line arguments of `sph` (clap derive).
//!
//! `sph` without a subcommand is `sph run dam_break` with every default.

use clap::{Args, CommandFactory, Parser, Subcommand, ValueEnum};
use sph_core::neighbors::DEFAULT_CANDIDATE_BUDGET;
use sph_core::world::{CgPreconditioner, SolveMode};
use sph_solve::{
    DEFAULT_NEIGHBOR_SKIN, DEFAULT_PRECONDITIONER_REFRESH, DEFAULT_PRESSURE_PAIRS_HELD_BYTES,
};
use std::path::PathBuf;

/// The scene `sph` runs when no subcommand is given.
pub const DEFAULT_SCENE: &str = "dam_break";

/// Strongly coupled SPH for fluids and porous elastic solids (Böttcher et al. 2025).
// `Args` + the two impls below are what `#[derive(Parser)]` writes, except
// that `parse` reports a bad flag on one line (see `parse_args_or_exit`).
#[derive(Debug, Args)]
#[command(name = "sph", version)]
#[command(after_help = "Without a subcommand, `sph` runs `sph run dam_break` with its defaults.")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

impl CommandFactory for Cli {
    fn command() -> clap::Command {
        <Self as Args>::augment_args(clap::Command::new("sph"))
    }

    fn command_for_update() -> clap::Command {
        <Self as Args>::augment_args_for_update(clap::Command::new("sph"))
    }
}

impl Parser for Cli {
    /// Bad flags and values: one `error:` line and exit code 2.
    fn parse() -> Self {
        crate::error::parse_args_or_exit()
    }
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scene and write its frames, timings and summary.
    Run(RunArgs),
    /// List the built-in scenes with their descriptions.
    Scenes,
    /// Time scenes and write a Table-2-style report beside the paper's numbers.
    Bench(BenchArgs),
    /// Speed against error: sweep CG tolerance, pressure tolerance and Δt for one scene.
    Sweep(SweepArgs),
    /// Draw CSV frames of `sph run --format csv` as PNG pictures.
    Render(crate::render::RenderArgs),
    /// Reconstruct the fluid's surface of VTK frames already written, one triangle mesh per frame.
    Surface(SurfaceArgs),
    /// Compare the simulator with published experiments and exact solutions.
    Validate(ValidateArgs),
}

/// `sph validate`.
#[derive(clap::Args, Debug, Clone)]
pub struct ValidateArgs {
    /// The cases to run [default: all]: hydrostatic, dam-break, darcy,
    /// shear-wave, duct, archimedes, cantilever.
    #[arg(value_name = "CASE")]
    pub cases: Vec<String>,

    /// `ci`: coarse, for CI on two cores; `fine`: the resolution the
    /// tolerances aim at (minutes per case); `mid`: between the two, the
    /// third point of a convergence study.
    #[arg(long, value_enum, default_value = "ci")]
    pub resolution: crate::validate::Resolution,

    /// Directory for `validation.md`, `validation.csv` and the plots.
    #[arg(long, default_value = "out/validate")]
    pub out: std::path::PathBuf,

    /// Speed against physical error: run the cases [default: dam-break,
    /// darcy] at half, the same and twice their time steps and at pressure
    /// tolerances of 0.1, 0.05 and 0.01 %, and write `sweep.md` and
    /// `sweep.csv` (wall time and every check's deviation per setting).
    #[arg(long)]
    pub sweep: bool,

    /// Worker threads [default: all cores].
    #[arg(long)]
    pub threads: Option<u64>,
}

/// Output file format of `sph run`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Legacy binary VTK (an unstructured grid of vertex cells), one file per frame, plus
    /// `series.pvd` and `boundary.vtk`.
    Vtk,
    /// One CSV file per frame (`frame_NNNNN.csv`); boundary rows in the first frame only
    /// (in every frame where kinematic bodies move).
    Csv,
    /// Houdini's bgeo, one file per frame (`frame_NNNNN.bgeo`), the VTK frames' point
    /// attributes; the walls in `boundary.bgeo`.
    Bgeo,
    /// No frames (timings and the summary only).
    None,
}

/// The second file format of each surface mesh (beside its VTK file).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MeshFormat {
    /// Wavefront OBJ (Blender, Houdini, most 3D programs).
    Obj,
    /// Stanford PLY, binary.
    Ply,
}

/// Default smoothing length of the surface reconstruction, in particle radii
/// (the kernel's support is twice that: the simulation's own 4 r).
pub const DEFAULT_SMOOTHING_LENGTH: f64 = 2.0;
/// Default marching-cubes cell edge, in particle radii.
pub const DEFAULT_CUBE_SIZE: f64 = 0.5;
/// Default iso-value: the share of the rest density at the surface.
pub const DEFAULT_ISO: f64 = 0.6;

/// How surfaces are reconstructed (splashsurf's marching cubes on the
/// particles' density); shared by `sph run --surface` and `sph surface`.
#[derive(Debug, Clone, Copy, PartialEq, Args)]
pub struct SurfaceParams {
    /// Also reconstruct the outer surface of the porous solids
    /// (`solids_NNNNN.vtk` and .obj/.ply beside each frame).
    #[arg(long, help_heading = "Surface")]
    pub surface_solids: bool,

    /// Smoothing length of the reconstruction's kernel in particle radii
    /// (support radius twice that).
    #[arg(long, value_name = "L", default_value_t = DEFAULT_SMOOTHING_LENGTH, value_parser = positive_f64, allow_negative_numbers = true, help_heading = "Surface")]
    pub smoothing_length: f64,

    /// Marching-cubes cell edge in particle radii, 0.05 to 4 (smaller: finer, slower).
    #[arg(long, value_name = "C", default_value_t = DEFAULT_CUBE_SIZE, value_parser = cube_size, allow_negative_numbers = true, help_heading = "Surface")]
    pub cube_size: f64,

    /// Iso-value of the surface: share of the rest density, in (0, 1).
    #[arg(long, value_name = "ISO", default_value_t = DEFAULT_ISO, value_parser = iso_value, allow_negative_numbers = true, help_heading = "Surface")]
    pub iso: f64,

    /// File format of each mesh beside its VTK file.
    #[arg(long, value_enum, default_value = "obj", help_heading = "Surface")]
    pub mesh_format: MeshFormat,
}

impl Default for SurfaceParams {
    fn default() -> Self {
        Self {
            surface_solids: false,
            smoothing_length: DEFAULT_SMOOTHING_LENGTH,
            cube_size: DEFAULT_CUBE_SIZE,
            iso: DEFAULT_ISO,
            mesh_format: MeshFormat::Obj,
        }
    }
}

/// `sph surface`.
#[derive(Debug, Clone, Args)]
pub struct SurfaceArgs {
    /// VTK frames of `sph run` (`frame_NNNNN.vtk`), or directories holding them.
    #[arg(value_name = "FRAMES", required = true)]
    pub frames: Vec<PathBuf>,

    /// The particle radius r in m of the run that wrote the frames (its
    /// scene's `particleRadius`, or `--radius` of `sph run`).
    #[arg(long, value_name = "R", required = true, value_parser = positive_f64, allow_negative_numbers = true)]
    pub radius: f64,

    /// Output directory [default: beside each frame].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,

    #[command(flatten)]
    pub params: SurfaceParams,

    /// Worker threads [default: all cores].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..), allow_negative_numbers = true)]
    pub threads: Option<u64>,

    /// No line per frame.
    #[arg(short, long)]
    pub quiet: bool,
}

/// The non-pressure solve (docs/model.md §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    /// All blocks in one system (Algorithm 2).
    Coupled,
    /// Viscosity and elasticity on their own, porous coupling explicit (Algorithm 1).
    Split,
    /// The porous model of Ren et al. 2021, the paper's baseline (docs/ren2021.md).
    Ren2021,
}

/// The non-pressure CG's preconditioner (docs/model.md §3, "Solver").
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PreconditionerArg {
    /// The inverse of each particle's 3×3 diagonal block.
    BlockJacobi,
    /// Block-Jacobi plus an exact solve on each free elastic body's rigid motions.
    RigidBodies,
}

impl From<PreconditionerArg> for CgPreconditioner {
    fn from(p: PreconditionerArg) -> Self {
        match p {
            PreconditionerArg::BlockJacobi => CgPreconditioner::BlockJacobi,
            PreconditionerArg::RigidBodies => CgPreconditioner::RigidBodies,
        }
    }
}

impl From<ModeArg> for SolveMode {
    fn from(m: ModeArg) -> Self {
        match m {
            ModeArg::Coupled => SolveMode::Coupled,
            ModeArg::Split => SolveMode::Split,
            ModeArg::Ren2021 => SolveMode::Ren2021,
        }
    }
}

#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// A scene file (JSON) or the name of a built-in scene (see `sph scenes`),
    /// e.g. `dam_break` or `capillary/c2500-eta0.7`.
    #[arg(
        value_name = "SCENE",
        required_unless_present = "resume",
        help_heading = "Scene"
    )]
    pub scene: Option<String>,

    /// Override the scene's particle radius r in m.
    #[arg(long, value_name = "R", value_parser = positive_f64, allow_negative_numbers = true, help_heading = "Scene")]
    pub radius: Option<f64>,

    /// Override the scene's non-pressure solve mode.
    #[arg(long, value_enum, help_heading = "Scene")]
    pub mode: Option<ModeArg>,

    /// Continue the run whose output directory (or its `checkpoint/`) is
    /// DIR from its last checkpoint, with the options it was started with,
    /// writing into DIR. `--steps` or `--until` set a new end; `--summary`,
    /// `--threads`, `--neighbor-skin` and `-q` apply; other options that
    /// differ from the run's are refused.
    #[arg(
        long,
        value_name = "DIR",
        conflicts_with = "scene",
        help_heading = "Duration"
    )]
    pub resume: Option<PathBuf>,

    /// Write a checkpoint (`OUT/checkpoint/`) every K steps; Ctrl-C, SIGTERM
    /// and SIGHUP always write one.
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..), allow_negative_numbers = true, help_heading = "Duration")]
    pub checkpoint_every: Option<u64>,

    /// Run this many time steps.
    #[arg(
        long,
        value_name = "N",
        conflicts_with = "until",
        value_parser = positive_count,
        allow_negative_numbers = true,
        help_heading = "Duration"
    )]
    pub steps: Option<usize>,

    /// Run until this simulated time in s [default: the scene's stopAt, else 1 s].
    #[arg(long, value_name = "T", value_parser = positive_f64, allow_negative_numbers = true, help_heading = "Duration")]
    pub until: Option<f64>,

    /// Output directory [default: out/<scene name>].
    #[arg(long, value_name = "DIR", help_heading = "Output")]
    pub out: Option<PathBuf>,

    /// Frame file format [default: vtk].
    #[arg(long, value_enum, help_heading = "Output")]
    pub format: Option<Format>,

    /// Write a frame every K steps [default: frames at t = 0 and every 1/25 s].
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..), allow_negative_numbers = true, help_heading = "Output")]
    pub every: Option<u64>,

    /// Also write a PNG picture to `png/frame_NNNNN.png` every K steps (and at the end).
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..), allow_negative_numbers = true, help_heading = "Output")]
    pub png_every: Option<u64>,

    /// Write a JSON summary of the run to this file.
    #[arg(long, value_name = "FILE", help_heading = "Output")]
    pub summary: Option<PathBuf>,

    /// Beside each frame, reconstruct the fluid's surface as one triangle
    /// mesh: `surface_NNNNN.vtk` (listed in `surface.pvd`) and `.obj` (or
    /// `.ply`). Defaults: smoothing length 2 r, cube size 0.5 r, iso 0.6.
    #[arg(long, help_heading = "Surface")]
    pub surface: bool,

    #[command(flatten)]
    pub surface_params: SurfaceParams,

    /// No progress bar and no timing table.
    #[arg(short, long, help_heading = "Output")]
    pub quiet: bool,

    /// Worker threads [default: all cores].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..), allow_negative_numbers = true, help_heading = "Performance")]
    pub threads: Option<u64>,

    /// Skin of the reused neighbour lists, as a multiple of the support
    /// radius (0: search every step; the lists are exact either way).
    #[arg(long, value_name = "RATIO", default_value_t = DEFAULT_NEIGHBOR_SKIN, value_parser = non_negative_f64, help_heading = "Performance")]
    pub neighbor_skin: f64,
}

impl RunArgs {
    /// `sph run SCENE` with every other option at its default.
    pub fn defaults_for(scene: &str) -> Self {
        Self {
            scene: Some(scene.to_string()),
            resume: None,
            checkpoint_every: None,
            radius: None,
            mode: None,
            steps: None,
            until: None,
            out: None,
            format: None,
            every: None,
            png_every: None,
            summary: None,
            surface: false,
            surface_params: SurfaceParams::default(),
            quiet: false,
            threads: None,
            neighbor_skin: DEFAULT_NEIGHBOR_SKIN,
        }
    }
}

/// The scenes `sph bench` times when none are given: Table 2's rows that
/// every report must have.
pub const BENCH_SCENES: &str = "capillary,seepage,buoyancy,dam";

/// `sph bench --from`: where the measured steps of each run start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BenchFrom {
    /// After the first step in which the scene's solves do work.
    Auto,
    /// At this simulated time (s).
    Time(f64),
}

fn bench_from(s: &str) -> Result<BenchFrom, String> {
    if s.trim() == "auto" {
        Ok(BenchFrom::Auto)
    } else {
        non_negative_f64(s)
            .map(BenchFrom::Time)
            .map_err(|e| format!("{e}, nor `auto`"))
    }
}

#[derive(Debug, Clone, Args)]
pub struct BenchArgs {
    /// Scenes to time (files or built-in names), comma separated.
    #[arg(long, value_name = "A,B", value_delimiter = ',', default_value = BENCH_SCENES, help_heading = "Scenes")]
    pub scenes: Vec<String>,

    /// Particle radii in m to run each scene at (comma separated) [default: each scene's own].
    #[arg(long, value_name = "R", value_delimiter = ',', num_args = 1.., value_parser = positive_f64,
          allow_negative_numbers = true, help_heading = "Scenes")]
    pub radius: Vec<f64>,

    /// Non-pressure solve modes to run each scene in (comma separated) [default: the scene's own].
    /// With ren2021 among them, `comparison` and `dam` run Table 2's rows of
    /// both porous models: their ren-* variants in the ren2021 mode, the
    /// others (comparison/slow, comparison/fast, dam) in the other modes.
    #[arg(
        long,
        value_enum,
        value_name = "MODE",
        value_delimiter = ',',
        help_heading = "Scenes"
    )]
    pub mode: Vec<ModeArg>,

    /// Time steps per run.
    #[arg(long, value_name = "N", default_value_t = 50, value_parser = clap::value_parser!(u64).range(1..), allow_negative_numbers = true, help_heading = "Run")]
    pub steps: u64,

    /// Where the measured steps start: `auto` runs each scene unmeasured
    /// until the end of its first step in which the solves do work (the
    /// non-pressure CG iterates or the pressure solve finds the fluid
    /// compressed), so that they time the scene in motion rather than at
    /// rest on its initial lattice (at most until the scene's `stopAt`,
    /// else 1 s); a number T runs every scene unmeasured to T simulated
    /// seconds (0: measure from the start).
    #[arg(long, value_name = "auto|T", default_value = "auto", value_parser = bench_from, help_heading = "Run")]
    pub from: BenchFrom,

    /// Worker threads [default: all cores].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..), allow_negative_numbers = true, help_heading = "Run")]
    pub threads: Option<u64>,

    /// Skin of the reused neighbour lists, as a multiple of the support
    /// radius (0: search every step; the lists are exact either way).
    #[arg(long, value_name = "RATIO", default_value_t = DEFAULT_NEIGHBOR_SKIN, value_parser = non_negative_f64, help_heading = "Run")]
    pub neighbor_skin: f64,

    /// The non-pressure CG's preconditioner [default: the scene's
    /// `preconditioner`, else block-jacobi].
    #[arg(long, value_enum, value_name = "KIND", help_heading = "Run")]
    pub preconditioner: Option<PreconditionerArg>,

    /// Recompute the non-pressure preconditioner's diagonal blocks every N
    /// solves (1: every step; the solution meets the same tolerance).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_PRECONDITIONER_REFRESH as u64, value_parser = clap::value_parser!(u64).range(1..), help_heading = "Run")]
    pub preconditioner_refresh: u64,

    /// Largest neighbour candidates in MiB held between steps per list; a
    /// scene whose candidates would be larger searches afresh every step.
    #[arg(long, value_name = "MIB", default_value_t = (DEFAULT_CANDIDATE_BUDGET >> 20) as u64, help_heading = "Run")]
    pub neighbor_candidates_held_mib: u64,

    /// Largest pressure pair data in MiB built with the densities and held
    /// through the non-pressure solve; larger ones are built after it by a
    /// walk of their own, which lowers the step's memory peak (0: always).
    #[arg(long, value_name = "MIB", default_value_t = (DEFAULT_PRESSURE_PAIRS_HELD_BYTES >> 20) as u64, help_heading = "Run")]
    pub pressure_pairs_held_mib: u64,

    /// Also write the Markdown report to this file.
    #[arg(long, value_name = "FILE.md", help_heading = "Output")]
    pub out: Option<PathBuf>,

    /// Also write the report as CSV to this file.
    #[arg(long, value_name = "FILE.csv", help_heading = "Output")]
    pub csv: Option<PathBuf>,

    /// No per-run progress lines on stderr.
    #[arg(short, long, help_heading = "Output")]
    pub quiet: bool,
}

#[derive(Debug, Clone, Args)]
pub struct SweepArgs {
    /// The scene (a file or a built-in name).
    #[arg(value_name = "SCENE")]
    pub scene: String,

    /// Particle radius in m [default: the scene's own].
    #[arg(long, value_name = "R", value_parser = positive_f64, allow_negative_numbers = true, help_heading = "Scene")]
    pub radius: Option<f64>,

    /// Simulated time of every run in s.
    #[arg(long, value_name = "T", default_value_t = 0.2, value_parser = positive_f64, allow_negative_numbers = true, help_heading = "Scene")]
    pub until: f64,

    /// Non-pressure solve modes, each swept on the same axes (comma separated).
    #[arg(long, value_enum, value_name = "MODE", value_delimiter = ',', default_values_t = [ModeArg::Coupled, ModeArg::Split], help_heading = "Scene")]
    pub mode: Vec<ModeArg>,

    /// CG relative tolerances to sweep (comma separated; the others at the scene's values).
    #[arg(long, value_name = "TOL", value_delimiter = ',', value_parser = positive_f64, allow_negative_numbers = true,
          default_values_t = [1e-2, 1e-3, 1e-4, 1e-5, 1e-6], help_heading = "Sweep")]
    pub cg_tol: Vec<f64>,

    /// Pressure tolerances to sweep: average density error in % of ρ⁰ (comma separated).
    #[arg(long, value_name = "PERCENT", value_delimiter = ',', value_parser = positive_f64, allow_negative_numbers = true,
          default_values_t = [1.0, 0.3, 0.1, 0.05, 0.01], help_heading = "Sweep")]
    pub pressure_tol: Vec<f64>,

    /// Time steps to sweep in s (comma separated).
    #[arg(long, value_name = "DT", value_delimiter = ',', value_parser = positive_f64, allow_negative_numbers = true,
          default_values_t = [4e-3, 2e-3, 1e-3, 5e-4], help_heading = "Sweep")]
    pub dt: Vec<f64>,

    /// Tolerances of the tight-tolerance run every other is measured against:
    /// CG tolerance, pressure tolerance (%), Δt (s).
    #[arg(long, value_name = "CG,P,DT", value_delimiter = ',', value_parser = positive_f64,
          default_values_t = [1e-8, 0.001, 2.5e-4], help_heading = "Sweep")]
    pub reference: Vec<f64>,

    /// Worker threads [default: all cores].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..), allow_negative_numbers = true, help_heading = "Run")]
    pub threads: Option<u64>,

    /// Output directory for sweep.csv and sweep.png [default: out/sweep/SCENE].
    #[arg(long, value_name = "DIR", help_heading = "Output")]
    pub out: Option<PathBuf>,

    /// No per-run progress lines on stderr.
    #[arg(short, long, help_heading = "Output")]
    pub quiet: bool,
}

/// A whole number of at least 1.
fn positive_count(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        Ok(_) => Err(format!("`{s}` must be at least 1")),
        Err(_) => Err(format!("`{s}` is not a whole number of at least 1")),
    }
}

/// A finite number of at least zero.
fn non_negative_f64(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        Ok(_) => Err(format!("`{s}` must be a finite number of at least 0")),
        Err(_) => Err(format!("`{s}` is not a number")),
    }
}

/// A marching-cubes cell edge in particle radii, in [0.05, 4].
fn cube_size(s: &str) -> Result<f64, String> {
    let v = positive_f64(s)?;
    if (0.05..=4.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("`{s}` must be between 0.05 and 4 particle radii"))
    }
}

/// An iso-value strictly between 0 and 1.
fn iso_value(s: &str) -> Result<f64, String> {
    let v = positive_f64(s)?;
    if v < 1.0 {
        Ok(v)
    } else {
        Err(format!("`{s}` must lie between 0 and 1"))
    }
}

/// A finite number greater than zero.
fn positive_f64(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("`{s}` must be a finite number greater than 0"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn bench_radii_default_and_list() {
        let cli = Cli::parse_from(["sph", "bench"]);
        match cli.command {
            Some(Command::Bench(b)) => {
                assert!(b.radius.is_empty() && b.mode.is_empty());
                assert_eq!(b.scenes.join(","), BENCH_SCENES);
                assert_eq!(b.steps, 50);
                assert_eq!(b.from, BenchFrom::Auto);
            }
            other => panic!("unexpected {other:?}"),
        }
        let cli = Cli::parse_from([
            "sph",
            "bench",
            "--radius",
            "0.05,0.04",
            "--scenes",
            "a,b",
            "--mode",
            "coupled,split",
        ]);
        match cli.command {
            Some(Command::Bench(b)) => {
                assert_eq!(b.radius, vec![0.05, 0.04]);
                assert_eq!(b.mode, vec![ModeArg::Coupled, ModeArg::Split]);
                assert_eq!(b.scenes, vec!["a".to_string(), "b".to_string()]);
                assert_eq!(b.from, BenchFrom::Auto);
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn bench_from_is_auto_or_a_time() {
        let from = |v: &str| match Cli::try_parse_from(["sph", "bench", "--from", v]) {
            Ok(Cli {
                command: Some(Command::Bench(b)),
                ..
            }) => Some(b.from),
            _ => None,
        };
        assert_eq!(from("auto"), Some(BenchFrom::Auto));
        assert_eq!(from("0"), Some(BenchFrom::Time(0.0)));
        assert_eq!(from("0.3"), Some(BenchFrom::Time(0.3)));
        assert_eq!(from("-1"), None);
        assert_eq!(from("soon"), None);
    }

    #[test]
    fn steps_and_until_conflict() {
        assert!(Cli::try_parse_from(["sph", "run", "x", "--steps", "3", "--until", "1"]).is_err());
        assert!(Cli::try_parse_from(["sph", "run", "x", "--radius", "-1"]).is_err());
        assert!(Cli::try_parse_from(["sph", "run", "x", "--every", "0"]).is_err());
    }
}
