//! The terms of the non-pressure system (docs/model.md §3, Eq. 5) as one
//! list: each entry says which system of the split mode it belongs to,
//! whether a scene needs it and how it is built from the step's state. The
//! time step asks the list for the terms of a scene ([`step_terms`]); a new
//! term is one entry here and its physics crate's constructor.

use sph_core::block::Terms;
use sph_core::context::StepContext;
use sph_core::Matrix3;
use sph_elastic::ElasticSolids;
use sph_fluid::{needs_viscosity, viscosity_blocks};
use sph_porous::{buoyancy_force, coupling_blocks, needs_buoyancy, needs_coupling};

/// What a term is built from: the step's state, and the elastic solids
/// with this step's deformation gradients (None without elastic solids).
#[derive(Clone, Copy)]
pub struct TermInputs<'a> {
    pub step: &'a StepContext<'a>,
    pub elastic: Option<(&'a ElasticSolids, &'a [Matrix3<f64>])>,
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
    /// Whether the scene needs the term (a quick test of its ingredients;
    /// `build` may still find nothing to build, e.g. a viscous material no
    /// particle uses).
    pub needed: fn(&TermInputs) -> bool,
    /// Push the term's blocks and known forces.
    pub build: fn(&TermInputs, &mut Terms),
}

/// Every term, in the order the operator sums their products and the
/// right-hand side their forces.
pub const TERM_BUILDERS: &[TermBuilder] = &[
    TermBuilder {
        name: "viscosity",
        system: System::Fluid,
        needed: |t| needs_viscosity(t.step),
        build: |t, terms| {
            for block in viscosity_blocks(t.step) {
                terms.push_block(block);
            }
        },
    },
    TermBuilder {
        name: "elasticity",
        system: System::Solid,
        needed: |t| t.elastic.is_some(),
        build: |t, terms| {
            let block = t
                .elastic
                .and_then(|(solids, deformation)| solids.block(t.step, deformation));
            if let Some(block) = block {
                terms.push_block(Box::new(block));
            }
        },
    },
    TermBuilder {
        name: "buoyancy",
        system: System::Solid,
        needed: |t| needs_buoyancy(t.step),
        build: |t, terms| {
            if let Some(force) = buoyancy_force(t.step) {
                terms.push_force(force);
            }
        },
    },
    TermBuilder {
        name: "drag and capillary",
        system: System::Coupling,
        needed: |t| needs_coupling(t.step),
        build: |t, terms| {
            for block in coupling_blocks(t.step) {
                terms.push_block(block);
            }
        },
    },
];

/// The terms of `system` (all of them for None) that the scene needs, in
/// the order of [`TERM_BUILDERS`].
pub fn step_terms(inputs: &TermInputs, system: Option<System>) -> Terms {
    let mut terms = Terms::default();
    for builder in TERM_BUILDERS {
        if system.is_none_or(|s| s == builder.system) && (builder.needed)(inputs) {
            (builder.build)(inputs, &mut terms);
        }
    }
    terms
}
