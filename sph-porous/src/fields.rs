//! Fluid porosity and solid saturation (docs/model.md §2, "Densities with
//! overlapping phases", last two paragraphs).
//!
//! - Fluid porosity: `φ_i = 1 - Σ_{s∈S} (1-φ⁰_s) V⁰ W_is - Σ_b V_b W_ib`,
//!   the volume fraction around fluid particle `i` not taken by solid matter
//!   (a boundary counts as a solid of zero porosity), kept in
//!   `[POROSITY_FLOOR, 1]` because it divides in the coupling terms (§3).
//! - Solid saturation: `S_s = min(1, Σ_{j∈F} V⁰ W_sj / (φ⁰_s N_s))` with
//!   `N_s = (m_s/ρ_s) W_0 + Σ_{t∈S, same material} (m_t/ρ_t) W_st` at the
//!   current densities (`m_t/ρ_t = V⁰/ρ̂_t`, since `m = ρ⁰ V⁰`). A solid of
//!   zero rest porosity is saturated (1) as soon as any fluid particle is
//!   within its support, else dry (0).
//!
//! Both are one parallel pass over the rows of the step's neighbourhoods;
//! fluid particles get saturation 0 and solid particles porosity 1.

use rayon::prelude::*;
use sph_core::context::{PorousFields, StepContext};
use sph_core::kernel::CubicKernel;
use sph_core::material::Materials;
use sph_core::neighborhoods::Neighborhoods;
use sph_core::particles::ParticleSystem;

/// Lower bound of the fluid porosity `φ_i` (it divides in drag and capillary terms).
pub const POROSITY_FLOOR: f64 = 1e-3;

/// Lower bound of `ρ̂` where the saturation divides by it (never reached by
/// a density that includes its own `c_i V⁰ W_0` term).
const DENSITY_HAT_FLOOR: f64 = 1e-9;

/// Porosity of every fluid particle and saturation of every solid particle,
/// indexed by dynamic particle (docs/model.md §2), written over `fields`
/// (the last step's: their arrays are reused). `density_hat` is the step's
/// normalised density `ρ̂` per dynamic particle.
pub fn porous_fields_into(
    particles: &ParticleSystem,
    neighborhoods: &Neighborhoods,
    kernel: CubicKernel,
    volume0: f64,
    materials: &Materials,
    density_hat: &[f64],
    fields: &mut PorousFields,
) {
    let set = &particles.dynamic;
    let boundary = &particles.boundary;
    let n = particles.n_dynamic();
    let nf = particles.n_fluid;
    assert_eq!(
        density_hat.len(),
        n,
        "one normalised density per dynamic particle"
    );
    let porosity0: Vec<f64> = materials.iter().map(|m| m.porosity0()).collect();

    let PorousFields {
        porosity,
        saturation,
    } = fields;
    porosity.clear();
    porosity.resize(n, 1.0);
    porosity[..nf]
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, phi)| {
            let xi = set.position[i];
            let (_, solids) = neighborhoods.split_row(i, nf);
            let mut solid = 0.0;
            for &s in solids {
                let s = s as usize;
                solid += (1.0 - porosity0[set.material[s] as usize])
                    * kernel.w_vec(&(xi - set.position[s]));
            }
            let mut occupied = solid * volume0;
            for &b in neighborhoods.boundary.row(i) {
                let b = b as usize;
                occupied += boundary.volume[b] * kernel.w_vec(&(xi - boundary.position[b]));
            }
            *phi = (1.0 - occupied).clamp(POROSITY_FLOOR, 1.0);
        });

    saturation.clear();
    saturation.resize(n, 0.0);
    saturation[nf..]
        .par_iter_mut()
        .enumerate()
        .for_each(|(k, sat)| {
            let s = nf + k;
            let (fluids, solids) = neighborhoods.split_row(s, nf);
            if fluids.is_empty() {
                return;
            }
            let mat = set.material[s];
            let phi0 = porosity0[mat as usize];
            if phi0 <= 0.0 {
                *sat = 1.0;
                return;
            }
            let xs = set.position[s];
            let fluid: f64 = fluids
                .iter()
                .map(|&j| kernel.w_vec(&(xs - set.position[j as usize])))
                .sum::<f64>()
                * volume0;
            let mut norm = kernel.w0() / density_hat[s].max(DENSITY_HAT_FLOOR);
            for &t in solids {
                let t = t as usize;
                if set.material[t] == mat {
                    norm += kernel.w_vec(&(xs - set.position[t]))
                        / density_hat[t].max(DENSITY_HAT_FLOOR);
                }
            }
            norm *= volume0;
            *sat = (fluid / (phi0 * norm)).clamp(0.0, 1.0);
        });
}

/// The porous fields of a step's context in new arrays
/// ([`porous_fields_into_for`]).
pub fn porous_fields_for(ctx: &StepContext) -> PorousFields {
    let mut fields = PorousFields::default();
    porous_fields_into_for(ctx, &mut fields);
    fields
}

/// [`porous_fields_into`] on a step's context (its `porous` field is not read).
pub fn porous_fields_into_for(ctx: &StepContext, fields: &mut PorousFields) {
    porous_fields_into(
        ctx.particles,
        ctx.neighborhoods,
        ctx.kernel,
        ctx.volume0,
        ctx.materials,
        ctx.density_hat,
        fields,
    );
}

/// Whether a scene's step needs porosity and saturation: it has both fluid
/// and porous solid particles (docs/model.md §3: no solid, no porous fields).
pub fn needs_porous_fields(particles: &ParticleSystem) -> bool {
    particles.n_fluid > 0 && particles.n_solid() > 0
}
