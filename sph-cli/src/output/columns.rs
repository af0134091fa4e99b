//! The frame fields of the registry (`sph_solve::fields`) as typed
//! columns, one value per dynamic particle (fluid, then solid), at the
//! 32-bit widths the particle formats store, followed by `phase` (0 fluid,
//! 1 solid): what a VTK or bgeo frame writes, each in its own types. A
//! value of another phase's field (a fluid particle's porosity) is the
//! field's `fill`.

use super::vtk::phase_id;
use sph_solve::fields::{frame_fields, FrameValue};
use sph_solve::Simulation;

/// The values of one column.
pub enum ColumnValues {
    /// Three per particle, `x y z` in turn.
    Vectors(Vec<f32>),
    Ints(Vec<i32>),
    Floats(Vec<f32>),
}

/// One named column of a frame.
pub struct Column {
    pub name: &'static str,
    pub values: ColumnValues,
}

/// The frame's columns in file order (optional fields the scene does not
/// have left out; positions are not among them).
pub fn frame_columns(sim: &Simulation) -> Vec<Column> {
    let ps = &sim.particles;
    let n = ps.dynamic.len();
    let mut columns = Vec::new();
    for (field, c) in frame_fields() {
        if c.optional && field.is_empty(sim) {
            continue;
        }
        let own = |k: usize| c.phase.is_none_or(|p| p == ps.phase(k));
        let values = match c.value {
            FrameValue::Points => continue,
            FrameValue::Vector(v) => ColumnValues::Vectors(
                (0..n)
                    .flat_map(|k| {
                        let x = v(sim, k);
                        [x.x as f32, x.y as f32, x.z as f32]
                    })
                    .collect(),
            ),
            FrameValue::Int(v) => ColumnValues::Ints(
                (0..n)
                    .map(|k| if own(k) { v(sim, k) } else { c.fill as i64 } as i32)
                    .collect(),
            ),
            FrameValue::Scalar(v) => ColumnValues::Floats(
                (0..n)
                    .map(|k| if own(k) { v(sim, k) } else { c.fill } as f32)
                    .collect(),
            ),
        };
        columns.push(Column {
            name: c.name,
            values,
        });
    }
    columns.push(Column {
        name: "phase",
        values: ColumnValues::Ints((0..n).map(|k| phase_id(ps.phase(k))).collect()),
    });
    columns
}
