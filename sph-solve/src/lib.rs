//! The solver: sums whatever blocks a scene needs into one operator
//! (docs/model.md §3, Eq. 5), from one list of the system's terms
//! (`terms`: which system each belongs to, whether a scene needs it, how
//! it is built, the scene keys its physics crate declares for it; callers
//! hand `terms::scene_keys()` to the scene loader), solves it with a matrix-free block-Jacobi PCG
//! (`cg`: ours, fused and parallel; faer's CG as the cross-check), and runs the
//! coupled (Algorithm 2) and split (Algorithm 1) time steps with the
//! pressure solve of `sph-fluid` (§4, §5), and the ren2021 step (the
//! porous model of Ren et al. 2021 from `sph-porous::ren2021`,
//! docs/ren2021.md).
//!
//! Depends on `sph-core` and the physics crates; nothing depends on it but
//! the command line and the tests. The `cross-check` feature (the tests
//! crate's) adds what only tests use: the operator assembled as a sparse
//! matrix (`assemble`) and faer's CG beside the fused one.

#[cfg(feature = "cross-check")]
pub mod assemble;
pub mod cg;
pub mod checkpoint;
pub mod fields;
pub mod operator;
pub mod precond;
pub mod rigid_bodies;

pub use cg::{CgReport, CgSettings};
pub use operator::SystemOperator;
pub use precond::PreconditionerKind;
pub mod simulation;
pub mod stats;
pub mod terms;
pub mod timers;
pub mod warm_start;
pub mod workspace;

pub use simulation::{
    Simulation, SimulationOptions, StepError, DEFAULT_NEIGHBOR_SKIN,
    DEFAULT_PRECONDITIONER_REFRESH, DEFAULT_PRESSURE_PAIRS_HELD_BYTES,
};
/// The fluid's viscosity operators (a fluid material's `viscosityOperator`),
/// for front ends that name them.
pub use sph_fluid::ViscosityOperator;
pub use stats::{RunStats, StepReport};
pub use timers::{PhaseKind, PhaseTimes};
