//! Legacy VTK frames (binary, big endian, `vtkio` 0.6): an unstructured grid
//! with one vertex cell per particle (the data set every VTK reader reads,
//! ParaView's and meshio's alike), and the ParaView collection `series.pvd`.
//!
//! A frame holds the dynamic particles (fluid, then solid) with point data
//! the frame fields of the registry (`sph_solve::fields`): `id`,
//! `velocity` (m/s), `density` (kg/m³), `pressure` (Pa), and `saturation`
//! (0 for fluid) / `porosity` (1 for solids) where the scene has porous
//! coupling; then `phase` (0 fluid, 1 solid) and `time` (the frame's
//! simulated time in s, double precision, the same for every particle: a
//! frame is dated by its own data, as the CSV frames are). The boundary
//! particles are written once, to `boundary.vtk` (`velocity`, `phase` = 2,
//! `id`, `volume` in m³); where the scene has kinematic bodies, also with
//! every frame, to `boundary_NNNNN.vtk` (the frame's number; ParaView opens
//! them as a series).

use super::columns::{frame_columns, ColumnValues};
use sph_core::particles::Phase;
use sph_solve::Simulation;
use std::fmt::Write as _;
use std::path::Path;
use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataSet, IOBuffer, Piece,
    UnstructuredGridPiece, Version, VertexNumbers, Vtk,
};

/// The boundary particles, written with the first frame.
pub const BOUNDARY_FILE: &str = "boundary.vtk";
/// The boundary of frame `index` of a scene with kinematic bodies.
pub fn moving_boundary_file(index: usize) -> String {
    format!("boundary_{index:05}.vtk")
}

/// The ParaView collection of all frames.
pub const SERIES_FILE: &str = "series.pvd";

/// The phase ids of the `phase` array.
pub fn phase_id(phase: Phase) -> i32 {
    match phase {
        Phase::Fluid => 0,
        Phase::Solid => 1,
        Phase::Boundary => 2,
    }
}

/// The dynamic particles of `sim` as one data set: the registry's
/// frame fields (`sph_solve::fields`) as point data, then `phase`, `time`.
pub fn frame_dataset(sim: &Simulation) -> Vtk {
    let set = &sim.particles.dynamic;
    let n = set.len();
    let mut point: Vec<Attribute> = frame_columns(sim)
        .into_iter()
        .map(|column| match column.values {
            ColumnValues::Vectors(v) => Attribute::vectors(column.name).with_data(v),
            ColumnValues::Ints(v) => Attribute::scalars(column.name, 1).with_data(v),
            ColumnValues::Floats(v) => Attribute::scalars(column.name, 1).with_data(v),
        })
        .collect();
    point.push(Attribute::scalars("time", 1).with_data(vec![sim.time; n]));
    particle_grid(
        format!("{} t = {:.6} s", sim.name, sim.time),
        &set.position,
        point,
    )
}

/// The boundary particles of `sim` as one data set.
pub fn boundary_dataset(sim: &Simulation) -> Vtk {
    let b = &sim.particles.boundary;
    let n = b.len();
    let velocity: Vec<f32> = b
        .velocity
        .iter()
        .flat_map(|v| [v.x as f32, v.y as f32, v.z as f32])
        .collect();
    let point = vec![
        Attribute::vectors("velocity").with_data(velocity),
        Attribute::scalars("phase", 1).with_data(vec![phase_id(Phase::Boundary); n]),
        Attribute::scalars("id", 1).with_data((0..n as i32).collect::<Vec<i32>>()),
        Attribute::scalars("volume", 1)
            .with_data(b.volume.iter().map(|&v| v as f32).collect::<Vec<f32>>()),
    ];
    particle_grid(format!("{} boundary", sim.name), &b.position, point)
}

/// Particles as an unstructured grid of vertex cells.
fn particle_grid(
    title: String,
    positions: &[sph_core::Vector3<f64>],
    point: Vec<Attribute>,
) -> Vtk {
    let n = positions.len();
    let points: Vec<f32> = positions
        .iter()
        .flat_map(|p| [p.x as f32, p.y as f32, p.z as f32])
        .collect();
    let cells: Vec<u32> = (0..n as u32).collect();
    grid(title, points, &cells, 1, CellType::Vertex, point)
}

/// An unstructured grid of `points` (x, y, z each) and cells of one type
/// with `per_cell` point indices each, listed in `cells`.
pub fn grid(
    title: String,
    points: Vec<f32>,
    cells: &[u32],
    per_cell: usize,
    kind: CellType,
    point: Vec<Attribute>,
) -> Vtk {
    let num_cells = cells.len() / per_cell;
    let mut vertices = Vec::with_capacity(num_cells * (per_cell + 1));
    for c in cells.chunks_exact(per_cell) {
        vertices.push(per_cell as u32);
        vertices.extend_from_slice(c);
    }
    let piece = UnstructuredGridPiece {
        points: IOBuffer::from(points),
        cells: Cells {
            cell_verts: VertexNumbers::Legacy {
                num_cells: num_cells as u32,
                vertices,
            },
            types: vec![kind; num_cells],
        },
        data: Attributes {
            point,
            cell: Vec::new(),
        },
    };
    Vtk {
        version: Version::new((4, 2)),
        title: title.replace(['\n', '\r'], " "),
        byte_order: ByteOrder::BigEndian,
        data: DataSet::inline(piece),
        file_path: None,
    }
}

/// A legacy VTK file read back: its points, point data and cells (each a
/// count followed by that many point indices).
pub struct ReadBack {
    pub points: Vec<f64>,
    pub point_data: Vec<Attribute>,
    pub cells: Vec<u32>,
}

impl ReadBack {
    /// The point array `name`, if there is one.
    pub fn array(&self, name: &str) -> Option<&IOBuffer> {
        self.point_data.iter().find_map(|a| match a {
            Attribute::DataArray(d) if d.name == name => Some(&d.data),
            _ => None,
        })
    }
}

/// Read a binary legacy VTK file of `sph` (an unstructured grid), or
/// PolyData of vertices or polygons; errors name `path`.
pub fn read_legacy(path: &Path) -> Result<ReadBack, crate::error::CliError> {
    let bad = |why: String| crate::error::CliError::input(format!("{}: {why}", path.display()));
    let bytes =
        std::fs::read(path).map_err(|e| crate::error::CliError::io("cannot read", path, &e))?;
    let vtk = Vtk::parse_legacy_be(&bytes[..])
        .map_err(|e| bad(format!("not a binary legacy VTK file: {e}")))?;
    let (points, data, cells) = match vtk.data {
        DataSet::UnstructuredGrid { pieces, .. } => match pieces.into_iter().next() {
            Some(Piece::Inline(p)) => (p.points, p.data, Some(p.cells.cell_verts)),
            _ => return Err(bad("no inline piece".into())),
        },
        DataSet::PolyData { pieces, .. } => match pieces.into_iter().next() {
            Some(Piece::Inline(p)) => {
                let cells = p.polys.or(p.verts);
                (p.points, p.data, cells)
            }
            _ => return Err(bad("no inline piece".into())),
        },
        _ => return Err(bad("not a point or mesh data set of `sph`".into())),
    };
    let points: Vec<f64> = points
        .cast_into::<f64>()
        .ok_or_else(|| bad("points are not numbers".into()))?;
    let cells = match cells {
        None => Vec::new(),
        Some(VertexNumbers::Legacy { vertices, .. }) => vertices,
        Some(VertexNumbers::XML { .. }) => return Err(bad("cells not in legacy form".into())),
    };
    Ok(ReadBack {
        points,
        point_data: data.point,
        cells,
    })
}

/// Binary legacy bytes of `vtk`.
pub fn encode(vtk: Vtk) -> Result<Vec<u8>, String> {
    let mut bytes = Vec::new();
    vtk.write_legacy(&mut bytes).map_err(|e| format!("{e:?}"))?;
    Ok(bytes)
}

/// The ParaView collection of `(time, file)` frames.
pub fn pvd_xml(frames: &[(f64, String)]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, file) in frames {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{}\"/>",
            xml_escape(file)
        );
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    s
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pvd_lists_frames_with_times() {
        let xml = pvd_xml(&[
            (0.0, "frame_00000.vtk".into()),
            (0.04, "frame_00001.vtk".into()),
        ]);
        assert!(xml.contains("timestep=\"0\" group=\"\" part=\"0\" file=\"frame_00000.vtk\""));
        assert!(xml.contains("timestep=\"0.04\""));
        assert_eq!(xml.matches("<DataSet").count(), 2);
    }

    #[test]
    fn grid_encodes_vertices_and_arrays() {
        let pos = vec![
            sph_core::Vector3::new(0.0, 1.0, 2.0),
            sph_core::Vector3::new(3.0, 4.0, 5.0),
        ];
        let vtk = particle_grid(
            "test".into(),
            &pos,
            vec![Attribute::scalars("density", 1).with_data(vec![1000.0f32, 999.0])],
        );
        let bytes = encode(vtk).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.starts_with("# vtk DataFile Version 4.2\ntest\nBINARY\n"));
        assert!(text.contains("DATASET UNSTRUCTURED_GRID"));
        assert!(text.contains("POINTS 2 float"));
        assert!(text.contains("CELLS 2 4"));
        assert!(text.contains("CELL_TYPES 2"));
        assert!(text.contains("POINT_DATA 2"));
        assert!(text.contains("SCALARS density float 1"));
    }

    #[test]
    fn binary_frame_parses_back() {
        let pos = vec![
            sph_core::Vector3::new(0.5, 1.0, 2.0),
            sph_core::Vector3::new(3.0, 4.0, 5.0),
        ];
        let vtk = particle_grid(
            "round trip".into(),
            &pos,
            vec![
                Attribute::vectors("velocity").with_data(vec![1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0]),
                Attribute::scalars("phase", 1).with_data(vec![0i32, 1]),
            ],
        );
        let bytes = encode(vtk).unwrap();
        let back = Vtk::parse_legacy_be(&bytes[..]).unwrap();
        match back.data {
            DataSet::UnstructuredGrid { pieces, .. } => {
                let Some(Piece::Inline(piece)) = pieces.into_iter().next() else {
                    panic!("no inline piece")
                };
                assert_eq!(piece.num_points(), 2);
                assert_eq!(piece.cells.types, vec![CellType::Vertex; 2]);
                assert_eq!(piece.data.point.len(), 2);
                assert_eq!(
                    piece.points.cast_into::<f32>().unwrap(),
                    vec![0.5, 1.0, 2.0, 3.0, 4.0, 5.0]
                );
            }
            other => panic!("not an unstructured grid: {other:?}"),
        }
    }
}
