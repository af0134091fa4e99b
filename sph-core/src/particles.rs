//! Particle sets by phase, as structure-of-arrays (docs/model.md §1).

use crate::boundary::Motion;
use crate::material::MaterialId;
use nalgebra::Vector3;

/// The three phases of docs/model.md: fluid `F`, porous solid `S`, boundary `B`.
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
    /// the warm start and for buoyancy (docs/model.md §3, §4).
    pub pressure: Vec<f64>,
    /// Fixed particles are not unknowns and do not move (docs/model.md §3).
    pub fixed: Vec<bool>,
    /// Compression above rest density that the pressure solve tolerates,
    /// `ρ̂ ≤ 1 + allowance`: the particle's initial excess (a block sampled
    /// next to a wall or inside a porous solid), decaying to 0 within a
    /// fraction of a second so that it is removed gently instead of in one
    /// step (a soft start; 0 for every particle that starts uncompressed).
    pub compression_allowance: Vec<f64>,
    /// Free volume fraction `α` of each particle in the porous model of Ren
    /// et al. 2021 (docs/ren2021.md): a fluid particle's rest volume in the
    /// densities and the pressure solve is `α V⁰`, the rest is absorbed by
    /// the solid. 1 for solid rows; empty in the other modes (every particle
    /// then has its whole volume).
    pub free_fraction: Vec<f64>,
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
        self.compression_allowance.push(0.0);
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
        self.compression_allowance = gather(&self.compression_allowance, order);
        if !self.free_fraction.is_empty() {
            self.free_fraction = gather(&self.free_fraction, order);
        }
    }

    /// The free fraction `α_k` of particle `k` (1 without [`Self::free_fraction`]).
    #[inline]
    pub fn free_fraction_of(&self, k: usize) -> f64 {
        self.free_fraction.get(k).copied().unwrap_or(1.0)
    }

    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }
}

/// Gather `values[order[k]]` into a new vector.
pub fn gather<T: Copy>(values: &[T], order: &[u32]) -> Vec<T> {
    order.iter().map(|&i| values[i as usize]).collect()
}

/// `values[k] = values[order[k]]` in the array's own allocation (the
/// permuted copy is transient), so that arrays that live through the run
/// keep their place in memory and a reorder leaves no freed holes between
/// them.
pub fn permute_in_place<T: Copy>(values: &mut [T], order: &[u32]) {
    let permuted = gather(values, order);
    values.copy_from_slice(&permuted);
}

/// Boundary particles (Akinci et al. 2012): position, velocity, volume;
/// and per body its prescribed motion, if any.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BoundarySet {
    pub position: Vec<Vector3<f64>>,
    /// Prescribed velocity (zero for static walls).
    pub velocity: Vec<Vector3<f64>>,
    /// `V_b = 1 / (W_0 + Σ_{k≠b} W_bk)` (docs/model.md §1).
    pub volume: Vec<f64>,
    /// The rigid body each particle belongs to.
    pub body: Vec<u16>,
    /// Prescribed motion of body `k` at index `k` (None, or no entry: the
    /// body is static). Positions above are the bodies' poses at t = 0.
    pub motions: Vec<Option<Motion>>,
}

impl BoundarySet {
    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Does any body have a prescribed motion?
    pub fn has_motion(&self) -> bool {
        self.motions.iter().any(Option::is_some)
    }

    pub fn permute(&mut self, order: &[u32]) {
        assert_eq!(order.len(), self.len());
        self.position = gather(&self.position, order);
        self.velocity = gather(&self.velocity, order);
        self.volume = gather(&self.volume, order);
        self.body = gather(&self.body, order);
    }
}

/// All particles of a simulation. The dynamic particles are one set in
/// unknown order: fluid particles `0..n_fluid`, then porous solid particles
/// (so that [`crate::block::DofLayout`] slot `k` is dynamic particle `k`).
#[derive(Clone, Debug, Default)]
pub struct ParticleSystem {
    pub dynamic: ParticleSet,
    pub n_fluid: usize,
    pub boundary: BoundarySet,
}

impl ParticleSystem {
    /// Join the fluid and solid sets of a scene.
    pub fn new(fluid: ParticleSet, solid: ParticleSet, boundary: BoundarySet) -> Self {
        let n_fluid = fluid.len();
        let mut dynamic = fluid;
        let id_offset = n_fluid as u32;
        dynamic.id.extend(solid.id.iter().map(|i| i + id_offset));
        dynamic.material.extend_from_slice(&solid.material);
        dynamic.object.extend_from_slice(&solid.object);
        dynamic.position.extend_from_slice(&solid.position);
        dynamic.velocity.extend_from_slice(&solid.velocity);
        dynamic.mass.extend_from_slice(&solid.mass);
        dynamic.pressure.extend_from_slice(&solid.pressure);
        dynamic.fixed.extend_from_slice(&solid.fixed);
        dynamic
            .compression_allowance
            .extend_from_slice(&solid.compression_allowance);
        Self {
            dynamic,
            n_fluid,
            boundary,
        }
    }

    pub fn n_solid(&self) -> usize {
        self.dynamic.len() - self.n_fluid
    }

    pub fn n_dynamic(&self) -> usize {
        self.dynamic.len()
    }

    pub fn fluid_range(&self) -> std::ops::Range<usize> {
        0..self.n_fluid
    }

    pub fn solid_range(&self) -> std::ops::Range<usize> {
        self.n_fluid..self.dynamic.len()
    }

    #[inline]
    pub fn phase(&self, k: usize) -> Phase {
        if k < self.n_fluid {
            Phase::Fluid
        } else {
            Phase::Solid
        }
    }

    pub fn layout(&self) -> crate::block::DofLayout {
        crate::block::DofLayout::new(self.n_fluid, self.n_solid())
    }

    pub fn has_fixed(&self) -> bool {
        self.dynamic.fixed.iter().any(|&f| f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The permuted values are the gathered ones, written into the array's
    /// own allocation.
    #[test]
    fn a_permutation_in_place_keeps_the_allocation() {
        let original: Vec<u64> = (0..1000).map(|k| k * k).collect();
        let order: Vec<u32> = (0..1000u32).map(|k| (k * 7 + 3) % 1000).collect();
        let mut values = original.clone();
        let place = values.as_ptr();
        permute_in_place(&mut values, &order);
        assert_eq!(values, gather(&original, &order));
        assert_eq!(values.as_ptr(), place);
    }
}
