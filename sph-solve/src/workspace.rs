//! The memory a step works in, owned by the simulation and kept from step
//! to step: arrays are cleared and refilled, and grow only when a step needs
//! more than the last (a scene's steps need about the same), so a step after
//! the first allocates none of its large arrays and faults no page in.
//!
//! - **Scratch** ([`StepWorkspace::stack`]): one buffer that the phases of
//!   a step take their short-lived vectors from in turn, sized by the
//!   largest [`StackReq`]: the non-pressure solve's right-hand side and CG
//!   vectors, then the pressure solve's per-particle arrays. Neither phase
//!   holds the other's, so the buffer costs the larger of the two, not the sum.
//! - **Neighbour lists**: refilled in place by the step's search.
//! - **Densities**: the step's `ρ̂` is computed into the buffer of the step
//!   before last ([`StepWorkspace::densities`], [`StepWorkspace::recycle_densities`]).
//! - **Pressure pair data** ([`StepWorkspace::with_pressure_pairs`]): filled
//!   in the density walk and kept when it is at most
//!   [`crate::SimulationOptions::pressure_pairs_held_bytes`]; larger pair
//!   data (a million particles) is built after the non-pressure solve by a
//!   walk of its own and not kept, so that the step's memory peak, in the
//!   CG, never holds it (docs/performance.md, "Memory").
//!
//! Nothing here changes a result: every array is written before it is read.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use sph_core::neighborhoods::Neighborhoods;
use sph_core::particles::ParticleSystem;
use sph_fluid::{densities_into, DensityParams, PairData, PressurePairs};

/// See the module documentation.
#[derive(Default)]
pub struct StepWorkspace {
    /// The last step's neighbour lists, refilled by the next.
    pub(crate) neighborhoods: Neighborhoods,
    scratch: Option<MemBuffer>,
    /// The spare `ρ̂` buffer (the step before last's).
    density_hat: Vec<f64>,
    /// Kept pressure pair data.
    pairs: PairData,
    /// Whether `pairs` are this step's (filled with the densities).
    pairs_current: bool,
}

impl StepWorkspace {
    /// The scratch stack, grown to hold `req` if it does not.
    pub fn stack(&mut self, req: StackReq) -> &mut MemStack {
        grown(&mut self.scratch, req)
    }

    /// Bytes of the scratch buffer.
    pub fn scratch_bytes(&self) -> usize {
        self.scratch.as_ref().map_or(0, |b| b.len())
    }

    /// `ρ̂` of the current positions, in the spare buffer, with the pressure
    /// pair data from the same walk when they are at most `held_bytes`
    /// ([`PressurePairs::bytes_at_most`]).
    pub fn densities(
        &mut self,
        particles: &ParticleSystem,
        neighborhoods: &Neighborhoods,
        params: &DensityParams,
        held_bytes: usize,
    ) -> Vec<f64> {
        let mut density_hat = std::mem::take(&mut self.density_hat);
        density_hat.clear();
        density_hat.resize(particles.n_dynamic(), 0.0);
        self.pairs_current = PressurePairs::bytes_at_most(neighborhoods) <= held_bytes;
        if self.pairs_current {
            self.pairs
                .fill(particles, neighborhoods, params, Some(&mut density_hat));
        } else {
            self.pairs = PairData::default();
            densities_into(particles, neighborhoods, params, &mut density_hat);
        }
        density_hat
    }

    /// Take back a `ρ̂` buffer no longer needed (the next step's spare).
    pub fn recycle_densities(&mut self, density_hat: Vec<f64>) {
        self.density_hat = density_hat;
    }

    /// `f` with this step's pressure pair data (kept from
    /// [`StepWorkspace::densities`], or built now and dropped after `f`),
    /// the particles and the scratch stack grown to `req`.
    pub fn with_pressure_pairs<R>(
        &mut self,
        particles: &mut ParticleSystem,
        neighborhoods: &Neighborhoods,
        params: &DensityParams,
        req: StackReq,
        f: impl FnOnce(&PressurePairs<'_>, &mut ParticleSystem, &mut MemStack) -> R,
    ) -> R {
        let built;
        let data = if self.pairs_current {
            &self.pairs
        } else {
            let mut data = PairData::default();
            data.fill(particles, neighborhoods, params, None);
            built = data;
            &built
        };
        let pairs = PressurePairs::new(neighborhoods, data, params);
        f(&pairs, particles, grown(&mut self.scratch, req))
    }
}

/// The stack on `scratch`, which is first replaced by a buffer for `req`
/// if it cannot hold it (the old one given back before the new one is taken).
fn grown(scratch: &mut Option<MemBuffer>, req: StackReq) -> &mut MemStack {
    let fits = scratch
        .as_mut()
        .is_some_and(|buffer| MemStack::new(buffer).can_hold(req));
    if !fits {
        *scratch = None;
        *scratch = Some(MemBuffer::new(req));
    }
    MemStack::new(scratch.as_mut().expect("allocated above"))
}
