//! CSV frames: one row per particle, SI units.
//!
//! Columns: `phase`, the frame columns of the field registry
//! (`sph_solve::fields`: `id,x,y,z,vx,vy,vz,density,pressure,saturation,porosity`)
//! and `time`, with `phase` one of `fluid`, `solid`, `boundary` and `time` the frame's
//! simulated time in s (the same in every row: a frame of a run with CFL
//! steps is dated by its own rows). `saturation` is filled
//! for solid rows and `porosity` for fluid rows when the solver provides
//! them, and is empty otherwise; boundary rows (first frame only where the
//! boundary is static, every frame where the scene has kinematic bodies)
//! leave density and pressure empty. Runs in the ren2021 mode add
//! `free_fraction,absorbed_fraction` (fluid rows) and
//! `fluid_content,pore_pressure` (solid rows) before `time`.

use sph_core::particles::Phase;
use sph_solve::fields::{frame_fields, Field, FrameColumn, FrameValue};
use sph_solve::Simulation;
use std::fmt::Write as _;

/// The header: `phase`, the registry's frame columns in `sim`'s CSV
/// frames ([`in_csv`]), `time`.
pub fn header(sim: &Simulation) -> String {
    let mut h = String::from("phase");
    for (_, c) in frame_fields().filter(|(f, c)| in_csv(sim, f, c)) {
        match c.value {
            FrameValue::Points | FrameValue::Vector(_) => {
                c.csv_columns.iter().for_each(|n| {
                    h.push(',');
                    h.push_str(n)
                });
            }
            FrameValue::Int(_) | FrameValue::Scalar(_) => {
                h.push(',');
                h.push_str(c.name)
            }
        }
    }
    h.push_str(",time");
    h
}

/// Is the column in `sim`'s CSV frames: in every one, or its field in use
/// (the ren2021 mode's fields only in its runs)?
fn in_csv(sim: &Simulation, field: &Field, column: &FrameColumn) -> bool {
    column.every_csv || !field.is_empty(sim)
}

/// Is the column shown for `sim` (an optional field in use)?
fn shown(sim: &Simulation, field: &Field, column: &FrameColumn) -> bool {
    !column.optional || !field.is_empty(sim)
}

/// The frame as CSV text; boundary rows only with `with_boundary`.
pub fn frame_csv(sim: &Simulation, with_boundary: bool) -> String {
    let ps = &sim.particles;
    let set = &ps.dynamic;
    let rows = set.len() + if with_boundary { ps.boundary.len() } else { 0 };
    let columns: Vec<_> = frame_fields()
        .filter(|(f, c)| in_csv(sim, f, c))
        .map(|(f, c)| (c, shown(sim, f, c)))
        .collect();
    let mut s = String::with_capacity(64 + rows * 160);
    s.push_str(&header(sim));
    s.push('\n');
    for k in 0..set.len() {
        let phase = ps.phase(k);
        s.push_str(phase.name());
        for &(c, shown) in &columns {
            let value = shown && c.phase.is_none_or(|p| p == phase);
            match c.value {
                FrameValue::Points => push_vector(&mut s, Some(set.position[k])),
                FrameValue::Vector(v) => push_vector(&mut s, value.then(|| v(sim, k))),
                FrameValue::Int(v) => {
                    let _ = write!(s, ",{}", Opt(value.then(|| v(sim, k))));
                }
                FrameValue::Scalar(v) => {
                    let _ = write!(s, ",{}", Opt(value.then(|| v(sim, k))));
                }
            }
        }
        let _ = writeln!(s, ",{}", sim.time);
    }
    if with_boundary {
        // Boundary particles: their index as id, position and velocity; the
        // other columns empty.
        let b = &ps.boundary;
        for k in 0..b.len() {
            s.push_str(Phase::Boundary.name());
            for (c, _) in &columns {
                match (c.name, c.value) {
                    ("id", _) => {
                        let _ = write!(s, ",{k}");
                    }
                    (_, FrameValue::Points) => push_vector(&mut s, Some(b.position[k])),
                    ("velocity", _) => push_vector(&mut s, Some(b.velocity[k])),
                    (_, FrameValue::Vector(_)) => push_vector(&mut s, None),
                    _ => s.push(','),
                }
            }
            let _ = writeln!(s, ",{}", sim.time);
        }
    }
    s
}

fn push_vector(s: &mut String, v: Option<sph_core::Vector3<f64>>) {
    match v {
        Some(v) => {
            let _ = write!(s, ",{},{},{}", v.x, v.y, v.z);
        }
        None => s.push_str(",,,"),
    }
}

/// An optional number: empty when absent.
struct Opt<T>(Option<T>);

impl<T: std::fmt::Display> std::fmt::Display for Opt<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.0 {
            Some(v) => write!(f, "{v}"),
            None => Ok(()),
        }
    }
}
