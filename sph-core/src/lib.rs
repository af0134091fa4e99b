//! Core of the porous SPH simulator: particle sets by phase (structure of
//! arrays), materials and their volume factors (docs/model.md §2), the cubic
//! spline kernel (§1), neighbourhood search, boundary sampling (Akinci 2012),
//! scene files (SPlisHSPlasH JSON), the [`block::Block`] and
//! [`block::KnownForce`] traits that the physics crates implement for the
//! terms of the non-pressure system, and the [`params::ParamSpec`] in which
//! a term declares its scene keys.
//!
//! Depends on no other crate of the workspace; physics crates and the solver
//! depend on it. It names no physics term's parameters: the scene loader
//! reads the keys it is handed ([`params::TermKeys`]), below
//! `Configuration` and in each porous solid or fluid material.

pub mod arena;
pub mod block;
pub mod boundary;
pub mod context;
pub mod kernel;
pub mod lanes;
pub mod material;
pub mod neighborhoods;
pub mod neighbors;
pub mod pair_chunk;
pub mod params;
pub mod particles;
pub mod reduce;
pub mod scene;
pub mod world;

pub use nalgebra;
pub use nalgebra::{Matrix3, Vector3};
