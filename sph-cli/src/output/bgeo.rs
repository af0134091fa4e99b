//! Houdini bgeo frames (the classic binary `Bgeo` V5 layout), written with
//! `splashsurf_lib`'s bgeo writer: its [`BgeoFile`] carries named point
//! attributes (float, int, float vectors), so a frame holds the attributes
//! of the VTK frames under the same names: the registry's frame fields
//! (`id`, `velocity`, `density`, `pressure`, `saturation`, `porosity`, and
//! the ren2021 mode's fields), `phase` (0 fluid, 1 solid, 2 boundary) and
//! `time` (the frame's simulated time in s). Positions are Houdini's `P`.
//! Values are 32-bit, the format's only width.

use super::columns::{frame_columns, ColumnValues};
use super::vtk::phase_id;
use sph_core::particles::Phase;
use sph_solve::Simulation;
use splashsurf_lib::io::bgeo_format::{
    write_bgeo_file, AttribDefinition, AttributeStorage, BgeoAttributeType, BgeoFile, BgeoHeader,
};

/// The walls' particles, written with the first frame.
pub const BOUNDARY_FILE: &str = "boundary.bgeo";
/// The boundary of frame `index` of a scene with kinematic bodies.
pub fn moving_boundary_file(index: usize) -> String {
    format!("boundary_{index:05}.bgeo")
}

/// Named point attributes in file order.
struct Points {
    positions: Vec<f32>,
    attributes: Vec<(String, AttributeStorage)>,
}

impl Points {
    fn new(positions: &[sph_core::Vector3<f64>]) -> Self {
        Self {
            positions: positions
                .iter()
                .flat_map(|p| [p.x as f32, p.y as f32, p.z as f32])
                .collect(),
            attributes: Vec::new(),
        }
    }

    fn float(&mut self, name: &str, values: Vec<f32>) {
        self.attributes
            .push((name.to_string(), AttributeStorage::Float(values)));
    }

    fn int(&mut self, name: &str, values: Vec<i32>) {
        self.attributes
            .push((name.to_string(), AttributeStorage::Int(values)));
    }

    fn vector(&mut self, name: &str, values: Vec<f32>) {
        self.attributes
            .push((name.to_string(), AttributeStorage::Vector(3, values)));
    }

    /// The file's bytes (uncompressed).
    fn encode(self) -> Result<Vec<u8>, String> {
        let n = self.positions.len() / 3;
        let num_points = i32::try_from(n)
            .map_err(|_| format!("{n} particles: more than bgeo's {}", i32::MAX))?;
        let definitions: Vec<AttribDefinition> = self
            .attributes
            .iter()
            .map(|(name, storage)| {
                let (attr_type, size) = match storage {
                    AttributeStorage::Float(_) => (BgeoAttributeType::Float, 1),
                    AttributeStorage::Int(_) => (BgeoAttributeType::Int, 1),
                    AttributeStorage::Vector(k, _) => (BgeoAttributeType::Vector, *k),
                };
                AttribDefinition {
                    name: name.clone(),
                    size,
                    attr_type,
                    // Zero as int and as float bits alike.
                    default_values: vec![0; size],
                }
            })
            .collect();
        let file = BgeoFile {
            header: BgeoHeader {
                magic_bytes: *b"Bgeo",
                version_char: b'V',
                version: 5,
                num_points,
                num_prims: 0,
                num_point_groups: 0,
                num_prim_groups: 0,
                num_point_attrib: definitions.len() as i32,
                num_vertex_attrib: 0,
                num_prim_attrib: 0,
                num_attrib: 0,
            },
            positions: AttributeStorage::Vector(3, self.positions),
            // The homogeneous coordinate of each point.
            weights: AttributeStorage::Float(vec![1.0; n]),
            attribute_definitions: definitions,
            attribute_data: self.attributes,
        };
        let mut bytes = Vec::new();
        write_bgeo_file(&file, &mut bytes, false).map_err(|e| format!("{e:#}"))?;
        Ok(bytes)
    }
}

/// The dynamic particles of `sim` (fluid, then solid) as bgeo bytes.
pub fn frame_bytes(sim: &Simulation) -> Result<Vec<u8>, String> {
    let n = sim.particles.dynamic.len();
    let mut points = Points::new(&sim.particles.dynamic.position);
    for column in frame_columns(sim) {
        match column.values {
            ColumnValues::Vectors(v) => points.vector(column.name, v),
            ColumnValues::Ints(v) => points.int(column.name, v),
            ColumnValues::Floats(v) => points.float(column.name, v),
        }
    }
    points.float("time", vec![sim.time as f32; n]);
    points.encode()
}

/// The boundary particles of `sim` as bgeo bytes (`velocity`, `phase` = 2,
/// `id`, `volume` in m³, `time`).
pub fn boundary_bytes(sim: &Simulation) -> Result<Vec<u8>, String> {
    let b = &sim.particles.boundary;
    let n = b.len();
    let mut points = Points::new(&b.position);
    points.vector(
        "velocity",
        b.velocity
            .iter()
            .flat_map(|v| [v.x as f32, v.y as f32, v.z as f32])
            .collect(),
    );
    points.int("phase", vec![phase_id(Phase::Boundary); n]);
    points.int("id", (0..n as i32).collect());
    points.float("volume", b.volume.iter().map(|&v| v as f32).collect());
    points.float("time", vec![sim.time as f32; n]);
    points.encode()
}

#[cfg(test)]
mod tests {
    use super::*;
    use splashsurf_lib::io::bgeo_format::load_bgeo_file;

    #[test]
    fn named_attributes_read_back() {
        let pos = vec![
            sph_core::Vector3::new(0.5, 1.0, 2.0),
            sph_core::Vector3::new(3.0, 4.0, 5.0),
        ];
        let mut points = Points::new(&pos);
        points.vector("velocity", vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        points.int("phase", vec![0, 1]);
        points.float("density", vec![1000.0, 999.5]);
        let bytes = points.encode().unwrap();
        let path = std::env::temp_dir().join(format!("sph-bgeo-{}.bgeo", std::process::id()));
        std::fs::write(&path, &bytes).unwrap();
        let back = load_bgeo_file(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        assert_eq!(back.header.num_points, 2);
        let names: Vec<_> = back
            .attribute_data
            .iter()
            .map(|(n, _)| n.as_str())
            .collect();
        assert_eq!(names, ["velocity", "phase", "density"]);
        match &back.positions {
            AttributeStorage::Vector(3, p) => assert_eq!(p, &[0.5, 1.0, 2.0, 3.0, 4.0, 5.0]),
            other => panic!("positions {other:?}"),
        }
        match &back.attribute_data[1].1 {
            AttributeStorage::Int(v) => assert_eq!(v, &[0, 1]),
            other => panic!("phase {other:?}"),
        }
        match &back.attribute_data[2].1 {
            AttributeStorage::Float(v) => assert_eq!(v, &[1000.0, 999.5]),
            other => panic!("density {other:?}"),
        }
    }
}
