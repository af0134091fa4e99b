//! The terms of the non-pressure system (docs/model.md §3, Eq. 5) as one
//! list: each entry says which system of the split mode it belongs to,
//! whether a scene needs it and how it is built from the step's state. The
//! time step asks the list for the terms of a scene ([`step_terms`]); a new
//! term is one entry here and its physics crate's constructor. Each entry
//! also says which porous model it belongs to: this paper's coupling
//! (coupled and split modes) or Ren et al. 2021 (the ren2021 mode), and
//! carries the scene keys its physics crate declares for it (below
//! `Configuration` and in each porous solid material), with their checks:
//! [`scene_keys`] is what the scene loader is handed.

use sph_core::arena::StepArena;
use sph_core::block::{StackReq, Terms};
use sph_core::context::StepContext;
use sph_core::params::{FluidMaterialCheck, MaterialsCheck, ParamSpec, ParamsCheck, TermKeys};
use sph_core::world::SolveMode;
use sph_core::Matrix3;
use sph_elastic::{
    needs_hourglass_control, ElasticSolids, ELASTIC_MATERIAL_PARAMS, HOURGLASS_MATERIAL_PARAMS,
};
use sph_fluid::params::check_fluid_viscosity;
use sph_fluid::{
    needs_viscosity, viscosity_arena_bound, viscosity_blocks_in, FLUID_MATERIAL_PARAMS,
};
use sph_porous::ren2021::params::{check_biot_modulus, check_moduli};
use sph_porous::ren2021::{Ren2021Forces, Ren2021State, REN2021_PARAMS};
use sph_porous::{
    buoyancy_force, coupling_blocks, needs_buoyancy, needs_coupling, COUPLING_PARAMS,
};

/// What a term is built from: the step's state, and the elastic solids
/// with the weighted stresses of this step's deformation
/// ([`ElasticSolids::present_stresses`]; None without elastic solids).
#[derive(Clone, Copy)]
pub struct TermInputs<'a> {
    pub step: &'a StepContext<'a>,
    pub elastic: Option<(&'a ElasticSolids, &'a [Matrix3<f64>])>,
    /// The state of the porous model of Ren et al. 2021 (its mode only).
    pub ren2021: Option<&'a Ren2021State>,
}

/// Which porous model a term belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PorousModel {
    /// Both (viscosity, elasticity).
    Any,
    /// This paper's coupling: the coupled and split modes.
    Coupling,
    /// Ren et al. 2021: the ren2021 mode.
    Ren2021,
}

impl PorousModel {
    /// Whether a step in `mode` uses terms of this model.
    pub fn in_mode(self, mode: SolveMode) -> bool {
        self.modes().contains(&mode)
    }

    /// The modes that use terms of this model.
    pub fn modes(self) -> &'static [SolveMode] {
        match self {
            PorousModel::Any => &[SolveMode::Coupled, SolveMode::Split, SolveMode::Ren2021],
            PorousModel::Coupling => &[SolveMode::Coupled, SolveMode::Split],
            PorousModel::Ren2021 => &[SolveMode::Ren2021],
        }
    }
}

/// The system of the split mode (Algorithm 1) a term belongs to; the
/// coupled mode (Algorithm 2) solves all of them in one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum System {
    /// The fluid's implicit system.
    Fluid,
    /// The solids' implicit system.
    Solid,
    /// The porous coupling: evaluated at the start-of-step velocities.
    Coupling,
}

/// One term of the non-pressure system.
pub struct TermBuilder {
    /// The name of what it builds, for listings and tests.
    pub name: &'static str,
    pub system: System,
    pub model: PorousModel,
    /// Whether the scene needs the term (a quick test of its ingredients;
    /// `build` may still find nothing to build, e.g. a viscous material no
    /// particle uses).
    pub needed: fn(&TermInputs) -> bool,
    /// Push the term's blocks and known forces, their largest arrays taken
    /// from the arena.
    pub build: for<'a> fn(&TermInputs, &mut StepArena<'a>, &mut Terms<'a>),
    /// At most what `build` takes from the arena, so that a step sizes the
    /// arena before it builds the terms (the inputs' elastic stresses may
    /// be empty: a bound does not read them).
    pub arena_bound: fn(&TermInputs) -> StackReq,
    /// The scene keys below `Configuration` the term reads (declared in its
    /// physics crate).
    pub params: &'static [ParamSpec],
    /// The keys of each porous solid material the term reads (declared in
    /// its physics crate; sections relative to the material's object).
    pub material_params: &'static [ParamSpec],
    /// The keys of each fluid material the term reads (declared in its
    /// physics crate; sections relative to the material's object).
    pub fluid_material_params: &'static [ParamSpec],
    /// A check of the keys' values against each other, when they are read.
    pub check: Option<ParamsCheck>,
    /// A check of the keys' values against the materials, in the term's modes.
    pub check_materials: Option<MaterialsCheck>,
    /// A check of one fluid material's key values against each other and
    /// its rest density, when they are read.
    pub check_fluid_material: Option<FluidMaterialCheck>,
}

impl TermBuilder {
    /// The term's scene keys as the scene loader reads them.
    pub fn keys(&self) -> TermKeys {
        TermKeys {
            term: self.name,
            params: self.params,
            material_params: self.material_params,
            fluid_material_params: self.fluid_material_params,
            modes: self.model.modes(),
            check: self.check,
            check_materials: self.check_materials,
            check_fluid_material: self.check_fluid_material,
        }
    }
}

/// The scene keys of every term, for the scene loader
/// (`sph_core::scene::load_scene_file`).
pub fn scene_keys() -> Vec<TermKeys> {
    TERM_BUILDERS.iter().map(TermBuilder::keys).collect()
}

/// Every term, in the order the operator sums their products and the
/// right-hand side their forces.
pub const TERM_BUILDERS: &[TermBuilder] = &[
    TermBuilder {
        name: "viscosity",
        system: System::Fluid,
        model: PorousModel::Any,
        needed: |t| needs_viscosity(t.step),
        build: |t, arena, terms| {
            for block in viscosity_blocks_in(t.step, arena) {
                terms.push_block(block);
            }
        },
        arena_bound: |t| viscosity_arena_bound(t.step),
        params: &[],
        material_params: &[],
        fluid_material_params: FLUID_MATERIAL_PARAMS,
        check: None,
        check_materials: None,
        check_fluid_material: Some(check_fluid_viscosity),
    },
    TermBuilder {
        name: "elasticity",
        system: System::Solid,
        model: PorousModel::Any,
        needed: |t| t.elastic.is_some(),
        build: |t, arena, terms| {
            let block = t
                .elastic
                .and_then(|(solids, stress)| solids.block_of_stresses_in(t.step, stress, arena));
            if let Some(block) = block {
                terms.push_block(Box::new(block));
            }
        },
        arena_bound: |t| {
            t.elastic
                .map_or(StackReq::EMPTY, |(solids, _)| solids.block_arena_bound())
        },
        params: &[],
        material_params: ELASTIC_MATERIAL_PARAMS,
        fluid_material_params: &[],
        check: None,
        check_materials: None,
        check_fluid_material: None,
    },
    TermBuilder {
        name: "hourglass control",
        system: System::Solid,
        model: PorousModel::Any,
        needed: |t| t.elastic.is_some() && needs_hourglass_control(t.step),
        build: |t, _, terms| {
            let block = t
                .elastic
                .and_then(|(solids, _)| solids.hourglass_block(t.step));
            if let Some(block) = block {
                terms.push_block(Box::new(block));
            }
        },
        arena_bound: |_| StackReq::EMPTY,
        params: &[],
        material_params: HOURGLASS_MATERIAL_PARAMS,
        fluid_material_params: &[],
        check: None,
        check_materials: None,
        check_fluid_material: None,
    },
    TermBuilder {
        name: "buoyancy",
        system: System::Solid,
        model: PorousModel::Coupling,
        needed: |t| needs_buoyancy(t.step),
        build: |t, _, terms| {
            if let Some(force) = buoyancy_force(t.step) {
                terms.push_force(force);
            }
        },
        arena_bound: |_| StackReq::EMPTY,
        params: &[],
        material_params: &[],
        fluid_material_params: &[],
        check: None,
        check_materials: None,
        check_fluid_material: None,
    },
    TermBuilder {
        name: "drag and capillary",
        system: System::Coupling,
        model: PorousModel::Coupling,
        needed: |t| needs_coupling(t.step),
        build: |t, _, terms| {
            for block in coupling_blocks(t.step) {
                terms.push_block(block);
            }
        },
        arena_bound: |_| StackReq::EMPTY,
        params: COUPLING_PARAMS,
        material_params: &[],
        fluid_material_params: &[],
        check: None,
        check_materials: None,
        check_fluid_material: None,
    },
    TermBuilder {
        name: "ren2021 drag, capillary and Biot stress",
        system: System::Coupling,
        model: PorousModel::Ren2021,
        needed: |t| t.ren2021.is_some(),
        build: |t, _, terms| {
            if let Some(state) = t.ren2021 {
                terms.push_force(Box::new(Ren2021Forces::new(t.step, state)));
            }
        },
        arena_bound: |_| StackReq::EMPTY,
        params: REN2021_PARAMS,
        material_params: &[],
        fluid_material_params: &[],
        check: Some(check_moduli),
        check_materials: Some(check_biot_modulus),
        check_fluid_material: None,
    },
];

/// At most what [`step_terms`] takes from its arena for `system` (all
/// systems for None).
pub fn step_terms_arena_bound(inputs: &TermInputs, system: Option<System>) -> StackReq {
    let bounds: Vec<StackReq> = scene_terms(inputs, system)
        .map(|builder| (builder.arena_bound)(inputs))
        .collect();
    StackReq::all_of(&bounds)
}

/// The entries of [`TERM_BUILDERS`] for `system` (all for None) that the
/// scene needs in its mode's porous model, in order.
fn scene_terms<'t>(
    inputs: &'t TermInputs,
    system: Option<System>,
) -> impl Iterator<Item = &'static TermBuilder> + 't {
    let mode = inputs.step.settings.mode;
    TERM_BUILDERS.iter().filter(move |builder| {
        system.is_none_or(|s| s == builder.system)
            && builder.model.in_mode(mode)
            && (builder.needed)(inputs)
    })
}

/// The terms of `system` (all of them for None) that the scene needs in
/// its mode's porous model, in the order of [`TERM_BUILDERS`], with their
/// largest arrays from `arena`.
pub fn step_terms<'a>(
    inputs: &TermInputs,
    system: Option<System>,
    arena: &mut StepArena<'a>,
) -> Terms<'a> {
    let mut terms = Terms::default();
    for builder in scene_terms(inputs, system) {
        (builder.build)(inputs, arena, &mut terms);
    }
    terms
}
