//! `sph surface FRAMES...`: the surface meshes of VTK frames already
//! written by `sph run`, as `sph run --surface` writes them beside its
//! frames (`surface_NNNNN.vtk` and .obj/.ply, `surface.pvd`; the solids'
//! with `--surface-solids`). The fluid is the particles with `phase` 0, the
//! solids those with `phase` 1.
//!
//! Every frame is read and checked before the first mesh is written, so a
//! bad frame leaves no meshes behind.

use crate::cli::SurfaceArgs;
use crate::error::CliError;
use crate::output::surface::{write_mesh, Wrapped};
use crate::output::{check_dir_writable, frame_files, vtk, write_atomic};
use crate::run::{on_pool, setup_threads};
use splashsurf_lib::nalgebra::Vector3;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The particles of one frame that the meshes wrap.
struct Frame {
    fluid: Vec<Vector3<f32>>,
    solids: Vec<Vector3<f32>>,
    /// The frame's simulated time (its `time` field); frames without one
    /// are dated by their number in the surfaces' collection.
    time: Option<f64>,
}

/// Read one VTK frame of `sph run`: its points, `phase` and `time`.
fn read_frame(path: &Path) -> Result<Frame, CliError> {
    let bad = |why: String| CliError::input(format!("{}: {why}", path.display()));
    let data = vtk::read_legacy(path)?;
    let n = data.points.len() / 3;
    let phase: Vec<i64> = data
        .array("phase")
        .ok_or_else(|| bad("no `phase` point field (is this a frame of `sph run`?)".into()))?
        .clone()
        .cast_into::<i64>()
        .ok_or_else(|| bad("the `phase` field is not whole numbers".into()))?;
    if phase.len() != n {
        return Err(bad(format!(
            "{} `phase` values for {n} points",
            phase.len()
        )));
    }
    let time = data
        .array("time")
        .and_then(|t| t.clone().cast_into::<f64>())
        .and_then(|t| t.first().copied());
    let mut frame = Frame {
        fluid: Vec::new(),
        solids: Vec::new(),
        time,
    };
    for (k, &p) in phase.iter().enumerate() {
        let x = &data.points[3 * k..3 * k + 3];
        if !x.iter().all(|c| c.is_finite()) {
            return Err(bad(format!("point {k} is not finite")));
        }
        let v = Vector3::new(x[0] as f32, x[1] as f32, x[2] as f32);
        match p {
            0 => frame.fluid.push(v),
            1 => frame.solids.push(v),
            2 => {}
            other => return Err(bad(format!("point {k} has phase {other}, not 0, 1 or 2"))),
        }
    }
    Ok(frame)
}

/// The frame number of `frame_NNNNN.vtk`: the meshes take it.
fn frame_index(path: &Path) -> Result<usize, CliError> {
    path.file_name()
        .and_then(|n| n.to_str())
        .and_then(|n| n.strip_prefix("frame_"))
        .and_then(|n| n.strip_suffix(".vtk"))
        .filter(|d| d.len() >= 5 && d.bytes().all(|b| b.is_ascii_digit()))
        .and_then(|d| d.parse().ok())
        .ok_or_else(|| {
            CliError::input(format!(
                "{}: not a frame of `sph run` (frame_NNNNN.vtk, whose number the meshes take)",
                path.display()
            ))
        })
}

pub fn surface(args: &SurfaceArgs) -> Result<(), CliError> {
    setup_threads(args.threads)?;
    let files = frame_files(&args.frames, "vtk")?;
    // Every frame is sound before anything is written.
    for file in &files {
        frame_index(file)?;
        read_frame(file)?;
    }
    let out_of = |file: &Path| -> PathBuf {
        match &args.out {
            Some(out) => out.clone(),
            None => file
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
        }
    };
    let mut targets = std::collections::HashMap::new();
    for file in &files {
        let dir = out_of(file);
        if let Some(first) = targets.insert((dir.clone(), frame_index(file)?), file) {
            return Err(CliError::input(format!(
                "{} and {} would write the same meshes in {}; give them different --out directories",
                first.display(),
                file.display(),
                dir.display()
            )));
        }
    }
    for file in &files {
        check_dir_writable(&out_of(file), "output directory")?;
    }
    let wrapped: &[Wrapped] = if args.params.surface_solids {
        &[Wrapped::Fluid, Wrapped::Solids]
    } else {
        &[Wrapped::Fluid]
    };
    // `(time, index)` of the meshes written into each directory.
    let mut series: BTreeMap<PathBuf, Vec<(f64, usize)>> = BTreeMap::new();
    let mut seconds = 0.0;
    for file in &files {
        let frame = read_frame(file)?;
        let index = frame_index(file)?;
        let dir = out_of(file);
        let name = file.file_name().map_or_else(
            || file.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        for &which in wrapped {
            let particles = match which {
                Wrapped::Fluid => &frame.fluid,
                Wrapped::Solids => &frame.solids,
            };
            let started = Instant::now();
            let mesh = on_pool(|| {
                crate::output::surface::reconstruct(particles, args.radius, &args.params)
            })
            .map_err(|e| CliError::Output(format!("{}: {e}", file.display())))?;
            let ms = 1e3 * started.elapsed().as_secs_f64();
            seconds += ms / 1e3;
            if !args.quiet {
                println!(
                    "{name}: {} particles -> {} ({} triangles) in {ms:.1} ms",
                    particles.len(),
                    which.stem(index),
                    mesh.triangles.len()
                );
            }
            let title = format!("{name} surface");
            write_mesh(
                &dir,
                &which.stem(index),
                mesh,
                args.params.mesh_format,
                &title,
            )?;
        }
        series
            .entry(dir)
            .or_default()
            .push((frame.time.unwrap_or(index as f64), index));
    }
    for (dir, list) in &series {
        for &which in wrapped {
            let entries: Vec<(f64, String)> = list
                .iter()
                .map(|&(t, k)| (t, format!("{}.vtk", which.stem(k))))
                .collect();
            write_atomic(
                &dir.join(which.series_file()),
                vtk::pvd_xml(&entries).as_bytes(),
            )?;
        }
    }
    if !args.quiet {
        println!(
            "{} frames, {:.1} ms of reconstruction per frame",
            files.len(),
            1e3 * seconds / files.len() as f64
        );
    }
    Ok(())
}
