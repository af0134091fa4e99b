//! Porous coupling between fluid and porous solids (docs/model.md §2-§3): fluid
//! porosity `φ_i`, solid saturation `S_s`, the drag block, the capillary
//! (adhesion) block with its saturation falloff, and the buoyancy
//! right-hand side from the previous step's fluid pressure; and, in
//! [`ren2021`], the porous model of Ren et al. 2021 that the paper compares
//! against (free and absorbed fractions, Biot pore pressure, Darcy flow,
//! explicit drag, absorption and emission).
//!
//! Each term declares its scene keys beside it as `sph_core::params`
//! specs: [`DRAG`] in [`drag`], [`ADHESION`] and [`ADHESION_FALLOFF`] in
//! [`capillary`] (together [`COUPLING_PARAMS`]), and the ren2021 model's in
//! [`ren2021::params`]; the solver hands them to the scene loader.
//!
//! Depends only on `sph-core`; the volume factors it relies on are material
//! data there. Never on the fluid, elastic or solver crates.
//!
//! Per step: [`porous_fields_into`] (after the densities) gives the
//! [`PorousFields`] that go into `StepContext::porous`; then
//! [`porous_terms`] gives every porous term the scene needs (coupled mode),
//! or [`coupling_blocks`] (drag and capillary, for the split mode's explicit
//! evaluation) and [`buoyancy_force`] (a right-hand side only) separately. Drag and capillary share
//! one [`FluidSolidPairs`] per call and are one [`CouplingBlock`] type; a
//! scene with both gets them fused in one block (the same operator and
//! right-hand side, one pass over the pairs per product instead of two).

pub mod buoyancy;
pub mod capillary;
pub mod coupling;
pub mod drag;
pub mod fields;
pub mod pairs;
pub mod ren2021;

pub use buoyancy::BuoyancyForce;
pub use capillary::{ADHESION, ADHESION_FALLOFF};
pub use coupling::CouplingBlock;
pub use drag::{DRAG, DRAG_DIMENSION_FACTOR};
pub use fields::{
    needs_porous_fields, porous_fields_for, porous_fields_into, porous_fields_into_for,
    POROSITY_FLOOR,
};
pub use pairs::FluidSolidPairs;
pub use sph_core::context::PorousFields;

use sph_core::block::{Block, KnownForce, Terms};
use sph_core::context::StepContext;
use sph_core::params::ParamSpec;

/// The scene keys of the drag and capillary blocks (`Configuration.PIISPH`,
/// docs/model.md §3), read by the coupled and split modes.
pub const COUPLING_PARAMS: &[ParamSpec] = &[DRAG, ADHESION, ADHESION_FALLOFF];

/// Whether the scene has both phases that porous coupling joins.
fn has_both_phases(ctx: &StepContext) -> bool {
    ctx.particles.n_fluid > 0 && ctx.particles.n_solid() > 0
}

/// Every porous term this step needs (docs/model.md §3): drag (`μ_por > 0`)
/// and capillary (`C > 0`) as in [`coupling_blocks`], then buoyancy; none
/// without fluid or without solids. Drag and capillary need `ctx.porous` and
/// are left out without it.
pub fn porous_terms(ctx: &StepContext) -> Terms<'static> {
    let mut terms = Terms::default();
    for block in coupling_blocks(ctx) {
        terms.push_block(block);
    }
    if let Some(force) = buoyancy_force(ctx) {
        terms.push_force(force);
    }
    terms
}

/// Whether the scene needs the drag or the capillary block: both phases,
/// and `μ_por > 0` or `C > 0` (they also need `ctx.porous` to be built).
pub fn needs_coupling(ctx: &StepContext) -> bool {
    has_both_phases(ctx) && (needs_drag(ctx) || needs_capillary(ctx))
}

/// Whether the scene needs buoyancy: fluid and solids.
pub fn needs_buoyancy(ctx: &StepContext) -> bool {
    has_both_phases(ctx)
}

/// The drag and capillary blocks this step needs (those with an operator
/// part), built over one shared [`FluidSolidPairs`]: one fused
/// [`CouplingBlock`] (`"drag+capillary"`) when both `μ_por > 0` and
/// `C > 0`, else the drag or the capillary one that is needed. Empty without fluid, without solids, without `ctx.porous`, or when
/// `μ_por = 0` and `C = 0`.
pub fn coupling_blocks(ctx: &StepContext) -> Vec<Box<dyn Block>> {
    let Some(fields) = ctx.porous else {
        return Vec::new();
    };
    if !has_both_phases(ctx) {
        return Vec::new();
    }
    let block: Box<dyn Block> = match (needs_drag(ctx), needs_capillary(ctx)) {
        (false, false) => return Vec::new(),
        (drag, capillary) => {
            let pairs = FluidSolidPairs::from_context(ctx);
            match (drag, capillary) {
                (true, true) => Box::new(CouplingBlock::fused(ctx, fields, &pairs)),
                (true, false) => Box::new(CouplingBlock::drag(ctx, fields, &pairs)),
                _ => Box::new(CouplingBlock::capillary(ctx, fields, &pairs)),
            }
        }
    };
    vec![block]
}

/// As [`coupling_blocks`], but drag and capillary as separate blocks (over
/// one shared [`FluidSolidPairs`]), e.g. to time them apart.
pub fn separate_coupling_blocks(ctx: &StepContext) -> Vec<Box<dyn Block>> {
    let mut blocks: Vec<Box<dyn Block>> = Vec::new();
    let Some(fields) = ctx.porous else {
        return blocks;
    };
    let (drag, capillary) = (needs_drag(ctx), needs_capillary(ctx));
    if !has_both_phases(ctx) || !(drag || capillary) {
        return blocks;
    }
    let pairs = FluidSolidPairs::from_context(ctx);
    if drag {
        blocks.push(Box::new(CouplingBlock::drag(ctx, fields, &pairs)));
    }
    if capillary {
        blocks.push(Box::new(CouplingBlock::capillary(ctx, fields, &pairs)));
    }
    blocks
}

/// The drag block alone, if the scene needs it (`μ_por > 0`, both phases,
/// `ctx.porous` set).
pub fn drag_block(ctx: &StepContext) -> Option<Box<dyn Block>> {
    let fields = ctx.porous?;
    (has_both_phases(ctx) && needs_drag(ctx)).then(|| {
        Box::new(CouplingBlock::drag(
            ctx,
            fields,
            &FluidSolidPairs::from_context(ctx),
        )) as Box<dyn Block>
    })
}

/// The capillary block alone, if the scene needs it (`C > 0`, both phases,
/// `ctx.porous` set).
pub fn capillary_block(ctx: &StepContext) -> Option<Box<dyn Block>> {
    let fields = ctx.porous?;
    (has_both_phases(ctx) && needs_capillary(ctx)).then(|| {
        Box::new(CouplingBlock::capillary(
            ctx,
            fields,
            &FluidSolidPairs::from_context(ctx),
        )) as Box<dyn Block>
    })
}

/// The buoyancy force (right-hand side only) when the scene has fluid and
/// solids. It reads the previous step's fluid pressures, not `ctx.porous`.
pub fn buoyancy_force(ctx: &StepContext) -> Option<Box<dyn KnownForce>> {
    needs_buoyancy(ctx).then(|| Box::new(BuoyancyForce::new(ctx)) as Box<dyn KnownForce>)
}

fn needs_drag(ctx: &StepContext) -> bool {
    ctx.settings.params.number(&DRAG) > 0.0
}

fn needs_capillary(ctx: &StepContext) -> bool {
    ctx.settings.params.number(&ADHESION) > 0.0
}
