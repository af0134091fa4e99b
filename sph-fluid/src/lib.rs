//! Fluid physics: densities with porous volume factors (docs/model.md §2), the
//! implicit viscosity blocks of Weiler et al. 2018 and Morris et al. 1997 (§3)
//! with the fluid material keys they read ([`params`]) and the porosity-aware
//! IISPH pressure solver (§4); both read a fluid particle's free fraction
//! `α` where the particles have one (the ren2021 mode, docs/ren2021.md).
//!
//! Depends only on `sph-core`; it knows nothing of the solver that sums its
//! blocks nor of the elastic and porous crates.

pub mod density;
pub mod explicit_viscosity;
pub mod params;
pub mod pressure;
pub mod pressure_pairs;
pub mod viscosity;

pub use density::{densities, densities_into, DensityParams};
pub use explicit_viscosity::ExplicitViscosity;
pub use params::{FluidViscosity, ViscosityOperator, FLUID_MATERIAL_PARAMS};
pub use pressure::{PressureReport, PressureScratch, PressureSettings};
pub use pressure_pairs::{PairArrays, PairData, PairSlices, PressurePairs};
pub use viscosity::{
    needs_viscosity, viscosity_arena_bound, viscosity_blocks, viscosity_blocks_in, viscous_blocks,
    viscous_forces, BoundaryViscosityBlock, Morris1997, ViscosityBlock, ViscousForm, Weiler2018,
};
