//! Porous elastic solids: the implicit corotated linear elasticity block of
//! Peer et al. 2018 (docs/model.md §3): rest neighbourhoods and rest volumes,
//! kernel correction `L`, rotations extracted each step (Müller et al. 2016,
//! warm-started), the velocity part in the operator and the present
//! deformation in the right-hand side, with saturation-dependent softening
//! and bloating; fixed particles leave the system. Beside it, the optional
//! control of the zero-energy modes that first-order elasticity leaves
//! free ([`hourglass`]). The material keys they read (Young's modulus,
//! Poisson's ratio, bloating, softening, the zero-energy-mode stiffness)
//! are declared here ([`params`]).
//!
//! Depends only on `sph-core` (the block trait, particles, materials); never
//! on the fluid, porous or solver crates.
//!
//! Use: build [`ElasticSolids`] once at t = 0; every step call
//! [`ElasticSolids::update_rotations`] on the current positions, then
//! [`ElasticSolids::block`] with the deformation gradients it returned for
//! the step's [`ElasticityBlock`].

pub mod block;
mod frames;
mod gradients;
pub mod hourglass;
mod palette;
pub mod params;
pub mod rest;
pub mod rotation;

pub use block::{lame, saturated_lame, ElasticityBlock};
pub use hourglass::{needs_hourglass_control, HourglassBlock};
pub use params::{ElasticParams, ELASTIC_MATERIAL_PARAMS, HOURGLASS_MATERIAL_PARAMS};
pub use rest::ElasticSolids;
pub use rotation::extract_rotation;
