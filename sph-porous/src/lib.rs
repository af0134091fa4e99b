//! Porous coupling between fluid and porous solids (MODEL.md §2-§3): fluid
//! porosity `φ_i`, solid saturation `S_s`, the drag block, the capillary
//! (adhesion) block with its saturation falloff, and the buoyancy
//! right-hand side from the previous step's fluid pressure.
//!
//! Depends only on `sph-core`; the volume factors it relies on are material
//! data there. Never on the fluid, elastic or solver crates.
