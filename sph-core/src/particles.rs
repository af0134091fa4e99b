//! Particle sets by phase, as structure-of-arrays (MODEL.md §1).

use crate::material::MaterialId;
use nalgebra::Vector3;

/// The three phases of MODEL.md: fluid `F`, porous solid `S`, boundary `B`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Phase {
    Fluid,
    Solid,
    Boundary,
}

impl Phase {
    pub fn name(self) -> &'static str {
        match self {
            Phase::Fluid => "fluid",
            Phase::Solid => "solid",
            Phase::Boundary => "boundary",
        }
    }
}

/// Dynamic particles of one phase (fluid or porous solid).
///
/// Persistent state only; per-step fields (densities, porosity, saturation)
/// are computed from it each step by the solver.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleSet {
    /// Stable id of each particle (its index at creation), kept across reorders.
    pub id: Vec<u32>,
    pub material: Vec<MaterialId>,
    /// Object index: each FluidBlock of a solid material is one object.
    pub object: Vec<u32>,
    pub position: Vec<Vector3<f64>>,
    pub velocity: Vec<Vector3<f64>>,
    /// Mass `m = ρ⁰ V⁰` in kg.
    pub mass: Vec<f64>,
    /// Pressure variable `p̃ = p / (ρ⁰ ρ̂²)` of the last step (m²/s²), kept for
    /// the warm start and for buoyancy (MODEL.md §3, §4).
    pub pressure: Vec<f64>,
    /// Fixed particles are not unknowns and do not move (MODEL.md §3).
    pub fixed: Vec<bool>,
}

impl ParticleSet {
    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Append one particle at rest.
    pub fn push(&mut self, material: MaterialId, object: u32, position: Vector3<f64>, mass: f64) {
        self.id.push(self.position.len() as u32);
        self.material.push(material);
        self.object.push(object);
        self.position.push(position);
        self.velocity.push(Vector3::zeros());
        self.mass.push(mass);
        self.pressure.push(0.0);
        self.fixed.push(false);
    }

    /// Reorder every array so that new index `k` holds old particle `order[k]`.
    pub fn permute(&mut self, order: &[u32]) {
        assert_eq!(order.len(), self.len());
        self.id = gather(&self.id, order);
        self.material = gather(&self.material, order);
        self.object = gather(&self.object, order);
        self.position = gather(&self.position, order);
        self.velocity = gather(&self.velocity, order);
        self.mass = gather(&self.mass, order);
        self.pressure = gather(&self.pressure, order);
        self.fixed = gather(&self.fixed, order);
    }

    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }
}

/// Gather `values[order[k]]` into a new vector.
pub fn gather<T: Copy>(values: &[T], order: &[u32]) -> Vec<T> {
    order.iter().map(|&i| values[i as usize]).collect()
}

/// Boundary particles (Akinci et al. 2012): position, velocity, volume.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BoundarySet {
    pub position: Vec<Vector3<f64>>,
    /// Prescribed velocity (zero for static walls).
    pub velocity: Vec<Vector3<f64>>,
    /// `V_b = 1 / (W_0 + Σ_{k≠b} W_bk)` (MODEL.md §1).
    pub volume: Vec<f64>,
    /// The rigid body each particle belongs to.
    pub body: Vec<u16>,
}

impl BoundarySet {
    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    pub fn permute(&mut self, order: &[u32]) {
        assert_eq!(order.len(), self.len());
        self.position = gather(&self.position, order);
        self.velocity = gather(&self.velocity, order);
        self.volume = gather(&self.volume, order);
        self.body = gather(&self.body, order);
    }
}
