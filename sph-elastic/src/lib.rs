//! Porous elastic solids: the implicit corotated linear elasticity block of
//! Peer et al. 2018 (MODEL.md §3): rest neighbourhoods and rest volumes,
//! kernel correction `L`, rotations extracted each step (Müller et al. 2016,
//! warm-started), the velocity part in the operator and the present
//! deformation in the right-hand side, with saturation-dependent softening
//! and bloating; fixed particles leave the system.
//!
//! Depends only on `sph-core` (the block trait, particles, materials); never
//! on the fluid, porous or solver crates.
