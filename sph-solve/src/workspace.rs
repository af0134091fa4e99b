//! The memory a step works in, owned by the simulation and kept from step
//! to step: arrays are cleared and refilled, and grow only when a step needs
//! more than the last (a scene's steps need about the same), so that after
//! the first step none of them is allocated, nor its pages faulted in,
//! again. What a step still allocates: the blocks of the non-pressure
//! system, which hold their coefficients from their construction to the end
//! of the solve, and the scales of pressure pair data too large to hold
//! (docs/performance.md, "Memory").
//!
//! - **Scratch** ([`StepWorkspace::stack`], [`StepWorkspace::lend_scratch`]):
//!   one buffer that the phases of a step take their short-lived arrays
//!   from in turn, sized by the largest [`StackReq`]: the elastic solids'
//!   deformation gradients and the stresses made from them while the blocks
//!   are built; the non-pressure solve's right-hand side and CG vectors;
//!   then the pressure solve's per-particle arrays, with those of pressure
//!   pair data built after the non-pressure solve. No phase holds
//!   another's, so the buffer costs the largest of them, not the sum.
//! - **Neighbour lists**: refilled in place by the step's search, with the
//!   copy of the positions that the pair couplings read their directions
//!   from ([`Neighborhoods::positions`]).
//! - **Densities**: the step's `ρ̂` is computed into the buffer of the step
//!   before last ([`StepWorkspace::densities`], [`StepWorkspace::recycle_densities`]).
//! - **Pressure pair data** ([`StepWorkspace::with_pressure_pairs`]): filled
//!   in the density walk and kept when it is at most
//!   [`crate::SimulationOptions::pressure_pairs_held_bytes`]; larger pair
//!   data (a million particles) is built after the non-pressure solve by a
//!   walk of its own and not kept, so that the step's memory peak, in the
//!   CG, never holds it (docs/performance.md, "Memory"). Its per-particle
//!   arrays are then taken from the scratch stack, beside the pressure
//!   solve's vectors, which leave room there (the stack is sized by the
//!   non-pressure solve); its scales, one per pair, are allocated per step.
//!
//! The porosity and saturation are computed over the last step's arrays
//! (`Simulation::porous`).
//!
//! Nothing here changes a result: every array is written before it is read.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use sph_core::neighborhoods::Neighborhoods;
use sph_core::particles::ParticleSystem;
use sph_core::Vector3;
use sph_fluid::{densities_into, DensityParams, PairArrays, PairData, PairSlices, PressurePairs};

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

    /// The scratch buffer, grown to hold `req`, lent out until
    /// [`StepWorkspace::return_scratch`]: for the part of a step that takes
    /// scratch while it also changes the simulation (the rotations and
    /// stresses of the elastic solids before the non-pressure solve).
    pub fn lend_scratch(&mut self, req: StackReq) -> MemBuffer {
        grown_buffer(&mut self.scratch, req);
        self.scratch.take().expect("grown above")
    }

    /// Take back the buffer of [`StepWorkspace::lend_scratch`].
    pub fn return_scratch(&mut self, buffer: MemBuffer) {
        self.scratch = Some(buffer);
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
    /// the particles and the scratch stack grown to `req`. Pair data built
    /// now keep their per-particle arrays on the stack as well, below the
    /// part `f` gets; only the scales, one per pair, take memory of their own.
    pub fn with_pressure_pairs<R>(
        &mut self,
        particles: &mut ParticleSystem,
        neighborhoods: &Neighborhoods,
        params: &DensityParams,
        req: StackReq,
        f: impl FnOnce(&PressurePairs<'_>, &mut ParticleSystem, &mut MemStack) -> R,
    ) -> R {
        if self.pairs_current {
            let pairs = PressurePairs::new(neighborhoods, &self.pairs, params);
            return f(&pairs, particles, grown(&mut self.scratch, req));
        }
        let n = particles.n_dynamic();
        let rows = StackReq::all_of(&[
            StackReq::new::<u32>(n + 1),
            StackReq::new::<Vector3<f64>>(n),
            StackReq::new::<f64>(n),
        ]);
        let stack = grown(&mut self.scratch, rows.and(req));
        let (mut offsets, stack) = stack.make_with(n + 1, |_| 0u32);
        let (mut boundary_grad, stack) = stack.make_with(n, |_| Vector3::zeros());
        let (mut boundary_flux, stack) = stack.make_with(n, |_| 0.0);
        let mut scale = Vec::new();
        PairArrays {
            offsets: &mut offsets,
            scale: &mut scale,
            boundary_grad: &mut boundary_grad,
            boundary_flux: &mut boundary_flux,
        }
        .fill(particles, neighborhoods, params, None);
        let slices = PairSlices {
            offsets: &offsets,
            scale: &scale,
            boundary_grad: &boundary_grad,
            boundary_flux: &boundary_flux,
        };
        let pairs = PressurePairs::from_slices(neighborhoods, slices, params);
        f(&pairs, particles, stack)
    }
}

/// The stack on `scratch`, which is first replaced by a buffer for `req`
/// if it cannot hold it (the old one given back before the new one is taken).
fn grown(scratch: &mut Option<MemBuffer>, req: StackReq) -> &mut MemStack {
    MemStack::new(grown_buffer(scratch, req))
}

/// The buffer of [`grown`].
fn grown_buffer(scratch: &mut Option<MemBuffer>, req: StackReq) -> &mut MemBuffer {
    let fits = scratch
        .as_mut()
        .is_some_and(|buffer| MemStack::new(buffer).can_hold(req));
    if !fits {
        *scratch = None;
        *scratch = Some(MemBuffer::new(req));
    }
    scratch.as_mut().expect("allocated above")
}
