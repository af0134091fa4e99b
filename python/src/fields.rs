//! The particle fields that the module hands out as views: where each lives
//! in the simulation and how its storage is kept for the views when the
//! simulation is about to change it.
//!
//! Rows are the dynamic particles, fluid first (`0..n_fluid`), then solid;
//! fluid rows are re-sorted along a Morton curve from time to time, which
//! replaces every one of these buffers (`ParticleSet::permute`), and the
//! porous fields are recomputed into fresh buffers every step.

use sph_core::Vector3;
use sph_solve::Simulation;
use std::any::Any;

// A `Vector3<f64>` is `#[repr(C)]` over `[[f64; 3]; 1]`: a slice of them is
// a contiguous row-major (n, 3) array of f64, which is what the views of
// positions and velocities read.
const _: () = assert!(std::mem::size_of::<Vector3<f64>>() == 3 * std::mem::size_of::<f64>());
const _: () = assert!(std::mem::align_of::<Vector3<f64>>() == std::mem::align_of::<f64>());

/// A field of the dynamic particles that is stored as a buffer of its own.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    Position,
    Velocity,
    Mass,
    Id,
    Saturation,
    Porosity,
}

/// The storage of one field, borrowed from the simulation.
pub enum Buffer<'a> {
    /// Rows of three f64.
    Vectors(&'a [Vector3<f64>]),
    Scalars(&'a [f64]),
    Ids(&'a [u32]),
}

/// Storage moved out of the simulation, owned by the views that read it.
pub type Kept = Box<dyn Any + Send + Sync>;

impl Field {
    pub const ALL: [Field; 6] = [
        Field::Position,
        Field::Velocity,
        Field::Mass,
        Field::Id,
        Field::Saturation,
        Field::Porosity,
    ];

    pub fn index(self) -> usize {
        self as usize
    }

    /// The field's buffer; None for the porous fields of a scene without
    /// porous coupling.
    pub fn buffer(self, sim: &Simulation) -> Option<Buffer<'_>> {
        let set = &sim.particles.dynamic;
        Some(match self {
            Field::Position => Buffer::Vectors(&set.position),
            Field::Velocity => Buffer::Vectors(&set.velocity),
            Field::Mass => Buffer::Scalars(&set.mass),
            Field::Id => Buffer::Ids(&set.id),
            Field::Saturation => Buffer::Scalars(&sim.porous.as_ref()?.saturation),
            Field::Porosity => Buffer::Scalars(&sim.porous.as_ref()?.porosity),
        })
    }

    /// Move the field's storage out of `sim` and leave an equal copy in its
    /// place: the moved storage keeps its address, so views over it stay
    /// valid whatever the simulation does next with its copy.
    pub fn keep(self, sim: &mut Simulation) -> Option<Kept> {
        let set = &mut sim.particles.dynamic;
        Some(match self {
            Field::Position => swap_copy(&mut set.position),
            Field::Velocity => swap_copy(&mut set.velocity),
            Field::Mass => swap_copy(&mut set.mass),
            Field::Id => swap_copy(&mut set.id),
            Field::Saturation => swap_copy(&mut sim.porous.as_mut()?.saturation),
            Field::Porosity => swap_copy(&mut sim.porous.as_mut()?.porosity),
        })
    }
}

fn swap_copy<T: Clone + Send + Sync + 'static>(values: &mut Vec<T>) -> Kept {
    let copy = values.clone();
    Box::new(std::mem::replace(values, copy))
}
