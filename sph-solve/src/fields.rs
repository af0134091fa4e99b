//! The per-particle fields of a [`Simulation`], listed once.
//!
//! Each entry names a field, says which particles it has a row for, whether
//! a checkpoint saves it, whether the Morton reorder of the fluid permutes
//! it, and how (if at all) frames show it. The reorder
//! (`Simulation::reorder_fluid`), the checkpoint writer and reader
//! (`checkpoint.rs`) and the CSV / VTK frames of `sph run` all walk
//! [`FIELDS`]; a new field is one more entry.

use crate::precond::SymmetricBlock;
use crate::simulation::Simulation;
use sph_core::nalgebra::{Quaternion, UnitQuaternion};
use sph_core::particles::{permute_in_place, Phase};
use sph_core::Vector3;

/// Which particles a field has one row for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rows {
    /// Every dynamic particle (fluid, then solid).
    Dynamic,
    /// The solid particles only (their order never changes).
    Solid,
}

/// How a frame shows a field. Values are in SI units.
#[derive(Clone, Copy)]
pub enum FrameValue {
    /// The particle positions (CSV columns `x,y,z`; the VTK points).
    Points,
    /// A whole number per particle.
    Int(fn(&Simulation, usize) -> i64),
    /// A number per particle.
    Scalar(fn(&Simulation, usize) -> f64),
    /// A vector per particle.
    Vector(fn(&Simulation, usize) -> Vector3<f64>),
}

/// A field's place in the frames.
#[derive(Clone, Copy)]
pub struct FrameColumn {
    /// The VTK array name (and the CSV column of a scalar).
    pub name: &'static str,
    /// CSV columns of a vector (`vx,vy,vz`), empty for scalars.
    pub csv_columns: &'static [&'static str],
    pub value: FrameValue,
    /// Only particles of this phase have a value (CSV leaves the others
    /// empty, VTK writes `fill` for them).
    pub phase: Option<Phase>,
    pub fill: f64,
    /// Not shown for scenes without it (the field is empty).
    pub optional: bool,
    /// In every CSV frame's header, empty where the field is (false: only
    /// in the frames of runs that have it, e.g. the ren2021 mode's fields).
    pub every_csv: bool,
}

/// One per-particle field.
pub struct Field {
    pub name: &'static str,
    pub rows: Rows,
    /// Stored in checkpoints.
    pub saved: bool,
    /// Permuted with the particles when the fluid is reordered.
    pub permuted: bool,
    /// May be empty (a scene without it, or before the first solve).
    pub optional: bool,
    pub frame: Option<FrameColumn>,
    access: &'static (dyn Access + Sync),
}

impl Field {
    /// The element type as stored (`u32`, `f64`, `vec3`, ...).
    pub fn type_name(&self) -> &'static str {
        self.access.type_name()
    }

    /// Rows the field holds now (0 for an optional field not in use).
    pub fn len(&self, sim: &Simulation) -> usize {
        self.access.len(sim)
    }

    pub fn is_empty(&self, sim: &Simulation) -> bool {
        self.len(sim) == 0
    }

    /// Rows the field must have in `sim` (when not empty).
    pub fn expected_len(&self, sim: &Simulation) -> usize {
        match self.rows {
            Rows::Dynamic => sim.particles.n_dynamic(),
            Rows::Solid => sim.particles.n_solid(),
        }
    }

    pub(crate) fn permute(&self, sim: &mut Simulation, order: &[u32]) {
        self.access.permute(sim, order)
    }

    /// Append the field's rows as little-endian bytes.
    pub(crate) fn encode(&self, sim: &Simulation, out: &mut Vec<u8>) {
        self.access.encode(sim, out)
    }

    /// Bytes per row as encoded.
    pub(crate) fn row_bytes(&self) -> usize {
        self.access.row_bytes()
    }

    /// Replace the field by `rows` rows decoded from `bytes`.
    pub(crate) fn decode(&self, sim: &mut Simulation, rows: usize, bytes: &[u8]) -> bool {
        self.access.decode(sim, rows, bytes)
    }
}

/// A value stored in a field, with its byte encoding.
trait Element: Copy + Send + Sync + 'static {
    const TYPE: &'static str;
    const BYTES: usize;
    fn put(&self, out: &mut Vec<u8>);
    fn get(bytes: &[u8]) -> Self;
}

fn f64_at(bytes: &[u8], k: usize) -> f64 {
    f64::from_le_bytes(bytes[8 * k..8 * k + 8].try_into().expect("8 bytes"))
}

impl Element for u32 {
    const TYPE: &'static str = "u32";
    const BYTES: usize = 4;
    fn put(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes())
    }
    fn get(b: &[u8]) -> Self {
        u32::from_le_bytes(b.try_into().expect("4 bytes"))
    }
}

impl Element for u16 {
    const TYPE: &'static str = "u16";
    const BYTES: usize = 2;
    fn put(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes())
    }
    fn get(b: &[u8]) -> Self {
        u16::from_le_bytes(b.try_into().expect("2 bytes"))
    }
}

impl Element for bool {
    const TYPE: &'static str = "bool";
    const BYTES: usize = 1;
    fn put(&self, out: &mut Vec<u8>) {
        out.push(*self as u8)
    }
    fn get(b: &[u8]) -> Self {
        b[0] != 0
    }
}

impl Element for f64 {
    const TYPE: &'static str = "f64";
    const BYTES: usize = 8;
    fn put(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes())
    }
    fn get(b: &[u8]) -> Self {
        f64_at(b, 0)
    }
}

impl Element for Vector3<f64> {
    const TYPE: &'static str = "vec3";
    const BYTES: usize = 24;
    fn put(&self, out: &mut Vec<u8>) {
        self.iter().for_each(|c| c.put(out))
    }
    fn get(b: &[u8]) -> Self {
        Vector3::new(f64_at(b, 0), f64_at(b, 1), f64_at(b, 2))
    }
}

impl Element for UnitQuaternion<f64> {
    /// `i, j, k, w`.
    const TYPE: &'static str = "quat";
    const BYTES: usize = 32;
    fn put(&self, out: &mut Vec<u8>) {
        self.coords.iter().for_each(|c| c.put(out))
    }
    fn get(b: &[u8]) -> Self {
        let c = |k| f64_at(b, k);
        UnitQuaternion::new_unchecked(Quaternion::new(c(3), c(0), c(1), c(2)))
    }
}

impl Element for SymmetricBlock {
    const TYPE: &'static str = "sym3f32";
    const BYTES: usize = 24;
    fn put(&self, out: &mut Vec<u8>) {
        self.entries()
            .iter()
            .for_each(|c| out.extend_from_slice(&c.to_le_bytes()))
    }
    fn get(b: &[u8]) -> Self {
        let c = |k: usize| f32::from_le_bytes(b[4 * k..4 * k + 4].try_into().expect("4 bytes"));
        SymmetricBlock::from_entries([c(0), c(1), c(2), c(3), c(4), c(5)])
    }
}

/// Type-erased access to one field of a simulation.
trait Access {
    fn type_name(&self) -> &'static str;
    fn row_bytes(&self) -> usize;
    fn len(&self, sim: &Simulation) -> usize;
    fn permute(&self, sim: &mut Simulation, order: &[u32]);
    fn encode(&self, sim: &Simulation, out: &mut Vec<u8>);
    fn decode(&self, sim: &mut Simulation, rows: usize, bytes: &[u8]) -> bool;
}

/// A field of element type `T`: how to read it and how to replace it
/// (`None`: the simulation has no place for it, e.g. rotations without solids).
struct Typed<T> {
    get: fn(&Simulation) -> &[T],
    get_mut: fn(&mut Simulation) -> Option<&mut Vec<T>>,
}

impl<T: Element> Access for Typed<T> {
    fn type_name(&self) -> &'static str {
        T::TYPE
    }

    fn row_bytes(&self) -> usize {
        T::BYTES
    }

    fn len(&self, sim: &Simulation) -> usize {
        (self.get)(sim).len()
    }

    fn permute(&self, sim: &mut Simulation, order: &[u32]) {
        if let Some(values) = (self.get_mut)(sim) {
            if !values.is_empty() {
                permute_in_place(values, order);
            }
        }
    }

    fn encode(&self, sim: &Simulation, out: &mut Vec<u8>) {
        (self.get)(sim).iter().for_each(|v| v.put(out))
    }

    fn decode(&self, sim: &mut Simulation, rows: usize, bytes: &[u8]) -> bool {
        if bytes.len() != rows * T::BYTES {
            return false;
        }
        let values: Vec<T> = bytes.chunks_exact(T::BYTES).map(T::get).collect();
        match (self.get_mut)(sim) {
            Some(slot) => {
                *slot = values;
                true
            }
            None => values.is_empty(),
        }
    }
}

fn density(sim: &Simulation, k: usize) -> f64 {
    sim.density(k)
}

fn pressure_pa(sim: &Simulation, k: usize) -> f64 {
    sim.pressure_pa(k)
}

/// The scalar column of field `name` in the frames.
const fn scalar(name: &'static str, value: fn(&Simulation, usize) -> f64) -> FrameColumn {
    FrameColumn {
        name,
        csv_columns: &[],
        value: FrameValue::Scalar(value),
        phase: None,
        fill: 0.0,
        optional: false,
        every_csv: true,
    }
}

/// A porous field: shown for one phase only, absent without porous coupling.
const fn porous(name: &'static str, phase: Phase, fill: f64) -> FrameColumn {
    FrameColumn {
        name,
        csv_columns: &[],
        value: FrameValue::Scalar(porous_value(phase)),
        phase: Some(phase),
        fill,
        optional: true,
        every_csv: true,
    }
}

const fn porous_value(phase: Phase) -> fn(&Simulation, usize) -> f64 {
    match phase {
        Phase::Solid => |s, k| s.saturation().map_or(0.0, |v| v[k]),
        _ => |s, k| s.porosity().map_or(1.0, |v| v[k]),
    }
}

/// A field of the porous model of Ren et al. 2021: shown for one phase
/// only, absent in the other modes.
const fn ren2021_column(
    name: &'static str,
    phase: Phase,
    value: fn(&Simulation, usize) -> f64,
) -> FrameColumn {
    FrameColumn {
        name,
        csv_columns: &[],
        value: FrameValue::Scalar(value),
        phase: Some(phase),
        fill: 0.0,
        optional: true,
        every_csv: false,
    }
}

/// A column of the ren2021 mode's state (docs/ren2021.md), named `$name`:
/// saved, empty outside that mode, permuted where it has a row per dynamic
/// particle (a solid row's order never changes), and shown in frames for
/// the particles of `$phase` if one is given.
macro_rules! ren2021_state {
    ($name:ident: $member:ident, $rows:expr $(, $phase:expr)?) => {
        Field {
            name: stringify!($name),
            rows: $rows,
            saved: true,
            permuted: matches!($rows, Rows::Dynamic),
            optional: true,
            frame: ren2021_state!(@frame $name, $member, $rows $(, $phase)?),
            access: &Typed::<f64> {
                get: |s| s.ren2021.as_ref().map_or(&[], |r| &r.$member[..]),
                get_mut: |s| s.ren2021.as_mut().map(|r| &mut r.$member),
            },
        }
    };
    (@frame $name:ident, $member:ident, $rows:expr) => {
        None
    };
    (@frame $name:ident, $member:ident, $rows:expr, $phase:expr) => {
        Some(ren2021_column(stringify!($name), $phase, |s, k| {
            let row = row_in(s, $rows, k);
            s.ren2021.as_ref().map_or(0.0, |r| r.$member[row])
        }))
    };
}

/// The row of dynamic particle `k` in a field of `rows`.
fn row_in(sim: &Simulation, rows: Rows, k: usize) -> usize {
    match rows {
        Rows::Dynamic => k,
        Rows::Solid => k - sim.particles.n_fluid,
    }
}

/// A column of the dynamic particle set that checkpoints save and the
/// reorder permutes, but frames do not show; the field is named after it.
macro_rules! dynamic_state {
    ($member:ident: $ty:ty) => {
        Field {
            name: stringify!($member),
            rows: Rows::Dynamic,
            saved: true,
            permuted: true,
            optional: false,
            frame: None,
            access: &Typed::<$ty> {
                get: |s| &s.particles.dynamic.$member,
                get_mut: |s| Some(&mut s.particles.dynamic.$member),
            },
        }
    };
}

/// Every per-particle field; frames show those with a `frame` column in
/// this order.
pub static FIELDS: &[Field] = &[
    Field {
        name: "id",
        rows: Rows::Dynamic,
        saved: true,
        permuted: true,
        optional: false,
        frame: Some(FrameColumn {
            name: "id",
            csv_columns: &[],
            value: FrameValue::Int(|s, k| s.particles.dynamic.id[k] as i64),
            phase: None,
            fill: 0.0,
            optional: false,
            every_csv: true,
        }),
        access: &Typed::<u32> {
            get: |s| &s.particles.dynamic.id,
            get_mut: |s| Some(&mut s.particles.dynamic.id),
        },
    },
    Field {
        name: "position",
        rows: Rows::Dynamic,
        saved: true,
        permuted: true,
        optional: false,
        frame: Some(FrameColumn {
            name: "position",
            csv_columns: &["x", "y", "z"],
            value: FrameValue::Points,
            phase: None,
            fill: 0.0,
            optional: false,
            every_csv: true,
        }),
        access: &Typed::<Vector3<f64>> {
            get: |s| &s.particles.dynamic.position,
            get_mut: |s| Some(&mut s.particles.dynamic.position),
        },
    },
    Field {
        name: "velocity",
        rows: Rows::Dynamic,
        saved: true,
        permuted: true,
        optional: false,
        frame: Some(FrameColumn {
            name: "velocity",
            csv_columns: &["vx", "vy", "vz"],
            value: FrameValue::Vector(|s, k| s.particles.dynamic.velocity[k]),
            phase: None,
            fill: 0.0,
            optional: false,
            every_csv: true,
        }),
        access: &Typed::<Vector3<f64>> {
            get: |s| &s.particles.dynamic.velocity,
            get_mut: |s| Some(&mut s.particles.dynamic.velocity),
        },
    },
    Field {
        name: "density_hat",
        rows: Rows::Dynamic,
        saved: true,
        permuted: true,
        optional: false,
        frame: Some(scalar("density", density)),
        access: &Typed::<f64> {
            get: |s| &s.density_hat,
            get_mut: |s| Some(&mut s.density_hat),
        },
    },
    Field {
        name: "pressure",
        rows: Rows::Dynamic,
        saved: true,
        permuted: true,
        optional: false,
        frame: Some(scalar("pressure", pressure_pa)),
        access: &Typed::<f64> {
            get: |s| &s.particles.dynamic.pressure,
            get_mut: |s| Some(&mut s.particles.dynamic.pressure),
        },
    },
    Field {
        name: "saturation",
        rows: Rows::Dynamic,
        saved: true,
        permuted: true,
        optional: true,
        frame: Some(porous("saturation", Phase::Solid, 0.0)),
        access: &Typed::<f64> {
            get: |s| s.porous.as_ref().map_or(&[], |p| &p.saturation[..]),
            get_mut: |s| Some(&mut s.porous.get_or_insert_with(Default::default).saturation),
        },
    },
    Field {
        name: "porosity",
        rows: Rows::Dynamic,
        saved: true,
        permuted: true,
        optional: true,
        frame: Some(porous("porosity", Phase::Fluid, 1.0)),
        access: &Typed::<f64> {
            get: |s| s.porous.as_ref().map_or(&[], |p| &p.porosity[..]),
            get_mut: |s| Some(&mut s.porous.get_or_insert_with(Default::default).porosity),
        },
    },
    // The porous model of Ren et al. 2021 (docs/ren2021.md; its mode only).
    Field {
        name: "free_fraction",
        rows: Rows::Dynamic,
        saved: true,
        permuted: true,
        optional: true,
        frame: Some(ren2021_column("free_fraction", Phase::Fluid, |s, k| {
            s.particles.dynamic.free_fraction_of(k)
        })),
        access: &Typed::<f64> {
            get: |s| &s.particles.dynamic.free_fraction,
            get_mut: |s| Some(&mut s.particles.dynamic.free_fraction),
        },
    },
    ren2021_state!(absorbed_fraction: absorbed, Rows::Dynamic, Phase::Fluid),
    ren2021_state!(fluid_content: content, Rows::Solid, Phase::Solid),
    ren2021_state!(pore_pressure: pore_pressure, Rows::Solid, Phase::Solid),
    // The strains the next step's pore pressure reads.
    ren2021_state!(volumetric_strain: volumetric_strain, Rows::Solid),
    dynamic_state!(material: u16),
    dynamic_state!(object: u32),
    dynamic_state!(fixed: bool),
    dynamic_state!(mass: f64),
    dynamic_state!(compression_allowance: f64),
    // The CG's warm start: `v* - v` of the last two non-pressure solves.
    Field {
        name: "cg_change_last",
        rows: Rows::Dynamic,
        saved: true,
        permuted: true,
        optional: true,
        frame: None,
        access: &Typed::<Vector3<f64>> {
            get: |s| s.changes.last(),
            get_mut: |s| Some(s.changes.last_mut()),
        },
    },
    Field {
        name: "cg_change_before_last",
        rows: Rows::Dynamic,
        saved: true,
        permuted: true,
        optional: true,
        frame: None,
        access: &Typed::<Vector3<f64>> {
            get: |s| s.changes.before_last(),
            get_mut: |s| Some(s.changes.before_last_mut()),
        },
    },
    // The last step's pressure acceleration, a known force of the next
    // non-pressure solve (`pressureInSolve`).
    Field {
        name: "pressure_acceleration",
        rows: Rows::Dynamic,
        saved: true,
        permuted: true,
        optional: true,
        frame: None,
        access: &Typed::<Vector3<f64>> {
            get: |s| &s.pressure_acceleration,
            get_mut: |s| Some(&mut s.pressure_acceleration),
        },
    },
    // The preconditioner's diagonal blocks of the step's systems (coupled:
    // the first; split: fluid, solid).
    Field {
        name: "diagonal_0",
        rows: Rows::Dynamic,
        saved: true,
        permuted: true,
        optional: true,
        frame: None,
        access: &Typed::<SymmetricBlock> {
            get: |s| s.diagonals[0].blocks(),
            get_mut: |s| Some(s.diagonals[0].blocks_mut()),
        },
    },
    Field {
        name: "diagonal_1",
        rows: Rows::Dynamic,
        saved: true,
        permuted: true,
        optional: true,
        frame: None,
        access: &Typed::<SymmetricBlock> {
            get: |s| s.diagonals[1].blocks(),
            get_mut: |s| Some(s.diagonals[1].blocks_mut()),
        },
    },
    // Solids keep their order (their rest neighbourhoods refer to it).
    Field {
        name: "rotation",
        rows: Rows::Solid,
        saved: true,
        permuted: false,
        optional: false,
        frame: None,
        access: &Typed::<UnitQuaternion<f64>> {
            get: |s| s.rotations(),
            get_mut: |s| s.rotations_mut(),
        },
    },
];

/// The fields shown in frames, in order.
pub fn frame_fields() -> impl Iterator<Item = (&'static Field, &'static FrameColumn)> {
    FIELDS
        .iter()
        .filter_map(|f| f.frame.as_ref().map(|c| (f, c)))
}

/// The field called `name`.
pub fn field(name: &str) -> Option<&'static Field> {
    FIELDS.iter().find(|f| f.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::SimulationOptions;

    /// Water beside a porous block, no walls: every kind of field in use,
    /// in the scene's mode (split) or `mode`.
    fn soak_in(mode: Option<sph_core::world::SolveMode>) -> Simulation {
        let scene = r#"{
            "Configuration": { "particleRadius": 0.025, "timeStepSize": 0.002, "cflMethod": 0, "mode": "split",
                "PIISPH": { "drag": 1.0 } },
            "Materials": [
                { "id": "water", "density0": 1000, "PIISPH": { "viscosity": 0.02 } },
                { "id": "sponge", "density0": 400, "PIISPH": { "isFluid": false, "porosity": 0.6,
                    "youngsModulus": 250000.0, "poissonsRatio": 0.33 } } ],
            "FluidBlocks": [
                { "id": "water", "start": [-0.35, 0.05, -0.15], "end": [-0.05, 0.35, 0.15] },
                { "id": "sponge", "start": [0.0, 0.05, -0.15], "end": [0.3, 0.35, 0.15] } ]
        }"#;
        let overrides = sph_core::scene::SceneOverrides {
            mode,
            ..Default::default()
        };
        let loaded = sph_core::scene::load_scene_str(
            scene,
            "soak.json",
            &overrides,
            &crate::terms::scene_keys(),
        )
        .unwrap();
        Simulation::new(loaded.world, SimulationOptions::default())
    }

    /// The fields of the porous model of Ren et al. 2021, in use in its mode only.
    const REN2021_FIELDS: &[&str] = &[
        "free_fraction",
        "absorbed_fraction",
        "fluid_content",
        "pore_pressure",
        "volumetric_strain",
    ];

    /// Each row of `field`, encoded, keyed by the particle's id.
    fn rows_by_id(sim: &Simulation, field: &Field) -> std::collections::HashMap<u32, Vec<u8>> {
        let mut bytes = Vec::new();
        field.encode(sim, &mut bytes);
        let size = field.row_bytes();
        let ids = &sim.particles.dynamic.id;
        bytes
            .chunks_exact(size)
            .enumerate()
            .map(|(k, row)| (ids[k], row.to_vec()))
            .collect()
    }

    #[test]
    fn the_reorder_moves_every_permuted_field_with_its_particle() {
        for mode in [None, Some(sph_core::world::SolveMode::Ren2021)] {
            reorder_moves_every_permuted_field(mode);
        }
    }

    fn reorder_moves_every_permuted_field(mode: Option<sph_core::world::SolveMode>) {
        let ren2021 = mode == Some(sph_core::world::SolveMode::Ren2021);
        let mut sim = soak_in(mode);
        for k in 0..sim.particles.n_dynamic() {
            // A shear, so that the viscous solve has work to do.
            let y = sim.particles.dynamic.position[k].y;
            sim.particles.dynamic.velocity[k] = Vector3::new(y, 0.0, 0.0);
        }
        for _ in 0..3 {
            sim.step().unwrap();
            // Move the fluid so that the Morton order changes.
            sim.particles.dynamic.position[..sim.particles.n_fluid].reverse();
        }
        let permuted: Vec<&Field> = FIELDS
            .iter()
            .filter(|f| f.permuted && f.rows == Rows::Dynamic)
            .collect();
        for f in &permuted {
            // The solid system's diagonal stays empty while the solid rests.
            if f.name != "diagonal_1" && (ren2021 || !REN2021_FIELDS.contains(&f.name)) {
                assert_eq!(f.len(&sim), f.expected_len(&sim), "{} in use", f.name);
            }
        }
        if let Some(state) = sim.ren2021.as_mut() {
            // Distinct rows, so that a field left behind by the reorder shows.
            let nf = sim.particles.n_fluid;
            for f in 0..nf {
                let beta = f as f64 / nf as f64;
                state.absorbed[f] = beta;
                sim.particles.dynamic.free_fraction[f] = 1.0 - beta;
            }
        }
        let before: Vec<_> = permuted.iter().map(|f| rows_by_id(&sim, f)).collect();
        let ids = sim.particles.dynamic.id.clone();
        sim.reorder_fluid();
        assert_ne!(ids, sim.particles.dynamic.id, "the order changed");
        for (f, before) in permuted.iter().zip(before) {
            assert_eq!(
                rows_by_id(&sim, f),
                before,
                "{} follows its particles",
                f.name
            );
        }
    }

    #[test]
    fn names_are_unique_and_exactly_the_dynamic_rows_are_permuted() {
        for (k, f) in FIELDS.iter().enumerate() {
            assert!(FIELDS[..k].iter().all(|g| g.name != f.name), "{}", f.name);
            // A field of every dynamic particle must follow the reorder.
            assert_eq!(f.rows == Rows::Dynamic, f.permuted, "{}", f.name);
        }
    }
}
