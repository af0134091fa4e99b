//! Surface meshes of the particles: `splashsurf_lib`'s marching cubes on the
//! SPH density of the particle positions (cubic spline kernel, particle
//! volume `(2r)³`, the project's own), one closed triangle mesh per set.
//!
//! A mesh is written twice: legacy binary VTK (an unstructured grid of
//! triangles, for ParaView; `vtkio` 0.6 as the frames) and OBJ or binary PLY
//! (`splashsurf_lib`'s writers, for Blender and Houdini). Every file goes
//! through a temporary name and a rename, as the frames do.
//!
//! The reconstruction's parallel loops run on rayon's global pool, the one
//! `--threads` sizes, from a worker of that pool.

use super::write_atomic;
use crate::cli::{MeshFormat, SurfaceParams};
use crate::error::CliError;
use splashsurf_lib::mesh::{MeshWithData, TriMesh3d};
use splashsurf_lib::nalgebra::Vector3;
use splashsurf_lib::Parameters;
use std::path::Path;
use std::time::Instant;
use vtkio::model::CellType;

/// The ParaView collection of the fluid's surfaces.
pub const SURFACE_SERIES_FILE: &str = "surface.pvd";
/// The ParaView collection of the solids' surfaces.
pub const SOLIDS_SERIES_FILE: &str = "solids.pvd";

/// Which particles a mesh wraps, and the stem of its files.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrapped {
    /// The fluid: `surface_NNNNN`.
    Fluid,
    /// The porous solids: `solids_NNNNN`.
    Solids,
}

impl Wrapped {
    pub fn stem(self, index: usize) -> String {
        match self {
            Wrapped::Fluid => format!("surface_{index:05}"),
            Wrapped::Solids => format!("solids_{index:05}"),
        }
    }

    pub fn series_file(self) -> &'static str {
        match self {
            Wrapped::Fluid => SURFACE_SERIES_FILE,
            Wrapped::Solids => SOLIDS_SERIES_FILE,
        }
    }
}

/// The second file extension of a mesh.
pub fn mesh_extension(format: MeshFormat) -> &'static str {
    match format {
        MeshFormat::Obj => "obj",
        MeshFormat::Ply => "ply",
    }
}

/// splashsurf's parameters for particles of radius `radius` (m).
fn parameters(radius: f64, params: &SurfaceParams) -> Parameters<f32> {
    let r = radius as f32;
    let mut p = Parameters::new(
        r,
        2.0 * params.smoothing_length as f32 * r,
        params.cube_size as f32 * r,
    );
    p.iso_surface_threshold = params.iso as f32;
    p
}

/// The surface of the particles at `positions` (m); an empty mesh for none.
pub fn reconstruct(
    positions: &[Vector3<f32>],
    radius: f64,
    params: &SurfaceParams,
) -> Result<TriMesh3d<f32>, String> {
    if positions.is_empty() {
        return Ok(TriMesh3d::default());
    }
    splashsurf_lib::reconstruct_surface::<i64, f32>(positions, &parameters(radius, params))
        .map(|r| r.mesh)
        .map_err(|e| {
            let mut msg = e.to_string();
            let mut source = std::error::Error::source(&e);
            while let Some(s) = source {
                msg.push_str(&format!(": {s}"));
                source = s.source();
            }
            format!("surface reconstruction failed: {msg}")
        })
}

/// `mesh` as one binary legacy VTK unstructured grid of triangles.
pub fn vtk_bytes(mesh: &TriMesh3d<f32>, title: &str) -> Result<Vec<u8>, String> {
    let points: Vec<f32> = mesh.vertices.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
    let cells: Vec<u32> = mesh
        .triangles
        .iter()
        .flat_map(|t| t.map(|k| k as u32))
        .collect();
    let vtk = super::vtk::grid(
        title.into(),
        points,
        &cells,
        3,
        CellType::Triangle,
        Vec::new(),
    );
    super::vtk::encode(vtk)
}

/// Write `mesh` as `DIR/STEM.vtk` and `DIR/STEM.obj|ply`.
pub fn write_mesh(
    dir: &Path,
    stem: &str,
    mesh: TriMesh3d<f32>,
    format: MeshFormat,
    title: &str,
) -> Result<(), CliError> {
    let vtk_name = format!("{stem}.vtk");
    let bytes = vtk_bytes(&mesh, title)
        .map_err(|e| CliError::Output(format!("cannot encode {vtk_name}: {e}")))?;
    write_atomic(&dir.join(&vtk_name), &bytes)?;
    let path = dir.join(format!("{stem}.{}", mesh_extension(format)));
    let tmp = dir.join(format!(".{stem}.tmp-{}", std::process::id()));
    let mesh = MeshWithData::new(mesh);
    let written = match format {
        MeshFormat::Obj => splashsurf_lib::io::obj_format::mesh_to_obj(&mesh, &tmp),
        MeshFormat::Ply => splashsurf_lib::io::ply_format::mesh_to_ply(&mesh, &tmp),
    };
    let renamed = written
        .map_err(|e| format!("{e:#}"))
        .and_then(|()| std::fs::rename(&tmp, &path).map_err(|e| e.to_string()));
    renamed.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        CliError::Output(format!("cannot write {}: {e}", path.display()))
    })
}

/// Surfaces beside the frames of a run, with the time they took.
#[derive(Clone, Debug)]
pub struct SurfaceOutput {
    /// The particle radius in m.
    pub radius: f64,
    pub params: SurfaceParams,
    /// Seconds spent reconstructing, over all meshes.
    pub seconds: f64,
    /// Frames reconstructed.
    pub frames: usize,
    /// `(time, frame index)` of every surface frame so far.
    series: Vec<(f64, usize)>,
}

impl SurfaceOutput {
    pub fn new(radius: f64, params: SurfaceParams) -> Self {
        Self {
            radius,
            params,
            seconds: 0.0,
            frames: 0,
            series: Vec::new(),
        }
    }

    /// Go on with the series of a resumed run: the frames before are at `times`.
    pub fn resume(&mut self, times: impl IntoIterator<Item = f64>) {
        self.series = times.into_iter().enumerate().map(|(k, t)| (t, k)).collect();
    }

    /// The sets to wrap.
    pub fn wrapped(&self) -> &'static [Wrapped] {
        if self.params.surface_solids {
            &[Wrapped::Fluid, Wrapped::Solids]
        } else {
            &[Wrapped::Fluid]
        }
    }

    /// Reconstruct and write the meshes of frame `index` at `time`, of the
    /// particles `fluid` and `solids`.
    pub fn write_frame(
        &mut self,
        dir: &Path,
        index: usize,
        time: f64,
        fluid: &[Vector3<f32>],
        solids: &[Vector3<f32>],
        name: &str,
    ) -> Result<(), CliError> {
        for &which in self.wrapped() {
            let positions = match which {
                Wrapped::Fluid => fluid,
                Wrapped::Solids => solids,
            };
            let started = Instant::now();
            let mesh =
                reconstruct(positions, self.radius, &self.params).map_err(CliError::Output)?;
            self.seconds += started.elapsed().as_secs_f64();
            let title = format!("{name} surface t = {time:.6} s");
            write_mesh(
                dir,
                &which.stem(index),
                mesh,
                self.params.mesh_format,
                &title,
            )?;
        }
        self.frames += 1;
        self.series.truncate(index);
        self.series.push((time, index));
        for &which in self.wrapped() {
            let list: Vec<(f64, String)> = self
                .series
                .iter()
                .map(|&(t, k)| (t, format!("{}.vtk", which.stem(k))))
                .collect();
            write_atomic(
                &dir.join(which.series_file()),
                super::vtk::pvd_xml(&list).as_bytes(),
            )?;
        }
        Ok(())
    }
}

/// Is `name` one of the surface files (`surface_NNNNN.*`, `solids_NNNNN.*`,
/// their `.pvd`)?
pub fn is_surface_output(name: &str) -> bool {
    if name == SURFACE_SERIES_FILE || name == SOLIDS_SERIES_FILE {
        return true;
    }
    let Some(rest) = name
        .strip_prefix("surface_")
        .or_else(|| name.strip_prefix("solids_"))
    else {
        return false;
    };
    let Some((digits, ext)) = rest.split_once('.') else {
        return false;
    };
    digits.len() >= 5
        && digits.bytes().all(|b| b.is_ascii_digit())
        && matches!(ext, "vtk" | "obj" | "ply")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ball of particles on the lattice of spacing 2r.
    fn ball(r: f32, n: i32) -> Vec<Vector3<f32>> {
        let mut p = Vec::new();
        for i in -n..=n {
            for j in -n..=n {
                for k in -n..=n {
                    if i * i + j * j + k * k <= n * n {
                        p.push(Vector3::new(i as f32, j as f32, k as f32) * 2.0 * r);
                    }
                }
            }
        }
        p
    }

    #[test]
    fn a_ball_gets_a_closed_surface_at_its_edge() {
        let r = 0.01;
        let particles = ball(r, 6);
        let mesh = reconstruct(&particles, r as f64, &SurfaceParams::default()).unwrap();
        assert!(
            mesh.triangles.len() > 100,
            "{} triangles",
            mesh.triangles.len()
        );
        // Every edge is shared by two triangles: closed.
        let mut edges = std::collections::HashMap::new();
        for t in &mesh.triangles {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        assert!(edges.values().all(|&c| c == 2));
        // The vertices lie about one particle radius outside the outer particles.
        let outer = 6.0 * 2.0 * r;
        for v in &mesh.vertices {
            let d = v.norm();
            assert!(d > outer - 2.0 * r && d < outer + 3.0 * r, "vertex at {d}");
        }
    }

    #[test]
    fn a_particle_far_away_gets_a_mesh_of_its_own() {
        // An ejected particle far from the rest: the sparse grid keeps the
        // reconstruction small, and the lone particle is a small closed blob.
        let r = 0.01;
        let mut particles = ball(r, 3);
        particles.push(Vector3::new(1.0e4, 0.0, 0.0));
        let mesh = reconstruct(&particles, r as f64, &SurfaceParams::default()).unwrap();
        let far = mesh.vertices.iter().filter(|v| v.x > 1.0e3).count();
        assert!(
            far > 0 && far < mesh.vertices.len() / 2,
            "{far} far vertices"
        );
    }

    #[test]
    fn no_particles_no_triangles() {
        let mesh = reconstruct(&[], 0.01, &SurfaceParams::default()).unwrap();
        assert!(mesh.triangles.is_empty());
        let bytes = vtk_bytes(&mesh, "empty").unwrap();
        assert!(String::from_utf8_lossy(&bytes).contains("POINTS 0 float"));
    }

    #[test]
    fn recognises_surface_files() {
        assert!(is_surface_output("surface_00000.vtk"));
        assert!(is_surface_output("solids_00012.ply"));
        assert!(is_surface_output("surface.pvd"));
        assert!(!is_surface_output("surface_1.vtk"));
        assert!(!is_surface_output("surface_00001.csv"));
        assert!(!is_surface_output("frame_00001.vtk"));
    }
}
