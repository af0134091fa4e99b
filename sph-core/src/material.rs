//! Materials and their volume factors (docs/model.md §2, §6).

use crate::params::TermParams;
use nalgebra::Vector3;

/// Index of a material in [`Materials`].
pub type MaterialId = u16;

/// An axis-aligned box, used for fixed regions and domain checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vector3<f64>,
    pub max: Vector3<f64>,
}

impl Aabb {
    pub fn new(min: Vector3<f64>, max: Vector3<f64>) -> Self {
        Self { min, max }
    }

    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        (0..3).all(|a| p[a] >= self.min[a] && p[a] <= self.max[a])
    }

    /// The smallest box holding all `points` (None for an empty set).
    pub fn of_points(points: &[Vector3<f64>]) -> Option<Self> {
        let first = points.first()?;
        let mut b = Aabb::new(*first, *first);
        for p in points {
            b.min = b.min.inf(p);
            b.max = b.max.sup(p);
        }
        Some(b)
    }
}

/// Explicit viscosity between particles of one material and with boundaries
/// (the reference scenes' `Standard viscosity` block, docs/model.md §3), kinematic, m²/s.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ExplicitViscosity {
    pub viscosity: f64,
    pub boundary_viscosity: f64,
}

/// Parameters of a fluid material: the keys the physics terms read for
/// it (e.g. the viscosity's kinematic viscosity and operator) are the
/// terms' own, in `params`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct FluidParams {
    /// The values of the fluid material keys the terms declare
    /// ([`TermKeys::fluid_material_params`](crate::params::TermKeys::fluid_material_params)).
    pub params: TermParams,
}

/// Parameters of a porous elastic solid material (docs/model.md §2, §6).
/// The keys the physics terms read for it (e.g. the elasticity's Young's
/// modulus and Poisson's ratio) are the terms' own, in `params`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SolidParams {
    /// Rest porosity φ⁰ in [0, 1).
    pub porosity: f64,
    /// Pores may collapse: only the solid phase is incompressible (Eq. 20).
    pub compressible: bool,
    /// Particles inside any of these boxes are fixed.
    pub fixed_boxes: Vec<Aabb>,
    /// Explicit extra viscosity, if the scene asks for it.
    pub explicit_viscosity: Option<ExplicitViscosity>,
    /// The values of the material keys the terms declare
    /// ([`TermKeys::material_params`](crate::params::TermKeys::material_params)).
    pub params: TermParams,
}

/// What a material is.
#[derive(Clone, Debug, PartialEq)]
pub enum MaterialKind {
    Fluid(FluidParams),
    PorousSolid(SolidParams),
}

/// A material: name, rest density and kind.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// The scene's `id`.
    pub name: String,
    /// Rest density ρ⁰ in kg/m³. For a porous solid this is the volume-averaged
    /// density `(1 - φ⁰) ρ_phase` (docs/model.md §1).
    pub density0: f64,
    pub kind: MaterialKind,
}

impl Material {
    /// A fluid with the values `params` of the terms' fluid material keys.
    pub fn fluid(name: &str, density0: f64, params: TermParams) -> Self {
        Self {
            name: name.to_string(),
            density0,
            kind: MaterialKind::Fluid(FluidParams { params }),
        }
    }

    pub fn is_fluid(&self) -> bool {
        matches!(self.kind, MaterialKind::Fluid(_))
    }

    /// Rest porosity φ⁰ (0 for fluids).
    pub fn porosity0(&self) -> f64 {
        match &self.kind {
            MaterialKind::Fluid(_) => 0.0,
            MaterialKind::PorousSolid(s) => s.porosity,
        }
    }

    pub fn fluid_params(&self) -> Option<&FluidParams> {
        match &self.kind {
            MaterialKind::Fluid(f) => Some(f),
            MaterialKind::PorousSolid(_) => None,
        }
    }

    pub fn solid_params(&self) -> Option<&SolidParams> {
        match &self.kind {
            MaterialKind::Fluid(_) => None,
            MaterialKind::PorousSolid(s) => Some(s),
        }
    }
}

/// All materials of a scene, indexed by [`MaterialId`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Materials {
    list: Vec<Material>,
}

impl Materials {
    pub fn new(list: Vec<Material>) -> Self {
        assert!(list.len() < MaterialId::MAX as usize);
        Self { list }
    }

    pub fn get(&self, id: MaterialId) -> &Material {
        &self.list[id as usize]
    }

    pub fn iter(&self) -> impl Iterator<Item = &Material> {
        self.list.iter()
    }

    pub fn len(&self) -> usize {
        self.list.len()
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    pub fn find(&self, name: &str) -> Option<MaterialId> {
        self.list
            .iter()
            .position(|m| m.name == name)
            .map(|i| i as MaterialId)
    }

    /// Volume factors of docs/model.md §2 for this set of materials.
    pub fn volume_factors(&self) -> VolumeFactors {
        VolumeFactors {
            solid_fraction: self.list.iter().map(|m| 1.0 - m.porosity0()).collect(),
            compressible: self
                .list
                .iter()
                .map(|m| m.solid_params().is_some_and(|s| s.compressible))
                .collect(),
        }
    }
}

/// The volume factors `f(i,j)` and self factors `c_i` of docs/model.md §2,
/// tabulated per material so that density and pressure loops share one formula.
#[derive(Clone, Debug, PartialEq)]
pub struct VolumeFactors {
    /// `1 - φ⁰` per material (1 for fluids).
    solid_fraction: Vec<f64>,
    /// Compressible-pore solid (Eq. 20) per material.
    compressible: Vec<bool>,
}

impl VolumeFactors {
    /// `f(i,j)` for a fluid particle `i` and a neighbour of material `mat_j`
    /// (fluid: 1; solid: its solid fraction `1 - φ⁰_j`).
    #[inline]
    pub fn fluid_sees(&self, mat_j: MaterialId) -> f64 {
        self.solid_fraction[mat_j as usize]
    }

    /// `f(i,j)` for a solid particle `i` and a fluid neighbour: a solid does
    /// not see fluid in its density.
    #[inline]
    pub fn solid_sees_fluid(&self) -> f64 {
        0.0
    }

    /// `f(i,j)` for two solid particles: 1 (Eq. 22), or `1 - φ⁰` for
    /// neighbours of the same object of a compressible-pore material (Eq. 20).
    #[inline]
    pub fn solid_sees_solid(&self, mat_i: MaterialId, same_object: bool) -> f64 {
        if same_object && self.compressible[mat_i as usize] {
            self.solid_fraction[mat_i as usize]
        } else {
            1.0
        }
    }

    /// The self factor `c_i`: `1 - φ⁰` for compressible-pore solids, else 1.
    #[inline]
    pub fn self_factor(&self, mat_i: MaterialId) -> f64 {
        if self.compressible[mat_i as usize] {
            self.solid_fraction[mat_i as usize]
        } else {
            1.0
        }
    }
}
