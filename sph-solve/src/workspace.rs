//! The memory a step works in, owned by the simulation and kept from step
//! to step: arrays are cleared and refilled, and grow only when a step needs
//! more than any before it (a scene's steps need about the same), so that
//! after the first steps none of them is allocated, nor its pages faulted
//! in, again.
//!
//! - **Scratch** ([`StepWorkspace::lend_nonpressure`],
//!   [`StepWorkspace::with_pressure_pairs`]): one buffer that the phases of
//!   a step take their arrays from in turn. While the non-pressure system
//!   is built and solved, its start is the blocks' arena
//!   ([`sph_core::arena::StepArena`]: the viscosity's pair coefficients,
//!   the elastic solids' frames), sized by what the blocks of any step so
//!   far took; above it lie first the elastic solids' deformation gradients
//!   and the stresses made from them while the blocks are built, then the
//!   non-pressure solve's right-hand side and CG vectors. The pressure
//!   solve then takes the buffer from its start: the per-particle arrays
//!   and the per-pair scales of pressure pair data built after the
//!   non-pressure solve, and the solve's vectors. No phase holds another's,
//!   so the buffer costs the largest of them, not the sum. The blocks'
//!   part is sized before they are built, by the terms' bounds
//!   (`TermBuilder::arena_bound`); the first solve, before any has said
//!   what it takes, gets generous room, whose unused pages are never
//!   touched. A new buffer has a little room to spare, and an array for
//!   which there is still no room comes from the heap for that step.
//! - **Neighbour lists**: refilled in place by the step's search, with the
//!   copy of the positions that the pair couplings read their directions
//!   from ([`Neighborhoods::positions`]).
//! - **Densities**: the step's `ρ̂` is computed into the buffer of the step
//!   before last ([`StepWorkspace::densities`], [`StepWorkspace::recycle_densities`]).
//! - **Pressure pair data** ([`StepWorkspace::with_pressure_pairs`]): filled
//!   in the density walk and kept when it is at most
//!   [`crate::SimulationOptions::pressure_pairs_held_bytes`]; larger pair
//!   data (a million particles) is built after the non-pressure solve by a
//!   walk of its own, on the scratch buffer, so that the step's memory peak,
//!   in the CG, never holds it beside the blocks (docs/performance.md,
//!   "Memory").
//!
//! The porosity and saturation are computed over the last step's arrays
//! (`Simulation::porous`). What a step still allocates is small: the
//! blocks' per-particle arrays, the porous coupling's pairs.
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
    /// The most that a step's blocks took from their arena, and the most
    /// scratch a non-pressure solve took: the parts of the buffer lent for
    /// the next non-pressure phase.
    blocks: StackReq,
    solve: StackReq,
}

impl StepWorkspace {
    /// The scratch buffer lent for a step's non-pressure phase, until
    /// [`StepWorkspace::return_scratch`] (the phase also changes the
    /// simulation: the rotations of the elastic solids), with the part at
    /// its start that the blocks' arena gets: room for `blocks_bound` (at
    /// most what this step's blocks take) and for what the blocks of any
    /// step so far took, and above it room for `below_solve` (what the
    /// phase takes while it builds the blocks) or the solve's scratch: as
    /// much as any solve so far took, or `first_solve` before the first.
    /// Room the step does not use costs no memory, since its pages are
    /// never touched.
    pub fn lend_nonpressure(
        &mut self,
        blocks_bound: StackReq,
        below_solve: StackReq,
        first_solve: StackReq,
    ) -> (MemBuffer, StackReq) {
        let blocks = blocks_bound.or(self.blocks);
        let solve = if self.solve == StackReq::EMPTY {
            first_solve
        } else {
            self.solve
        };
        let req = blocks.and(StackReq::any_of(&[below_solve, solve]));
        grown_buffer(&mut self.scratch, req);
        (self.scratch.take().expect("grown above"), blocks)
    }

    /// Note what a step's blocks took from their arena
    /// ([`sph_core::arena::StepArena::needed`]) and what its non-pressure
    /// solve took as scratch, for the next [`StepWorkspace::lend_nonpressure`].
    pub fn record_nonpressure(&mut self, blocks: StackReq, solve: StackReq) {
        self.blocks = self.blocks.or(blocks);
        self.solve = self.solve.or(solve);
    }

    /// Take back the buffer of [`StepWorkspace::lend_nonpressure`].
    pub fn return_scratch(&mut self, buffer: MemBuffer) {
        self.scratch = Some(buffer);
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
    /// now are on the stack as well, below the part `f` gets: the memory
    /// that the blocks of the non-pressure solve held.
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
        // Room for a scale per pair of the list: those of the pair data are
        // among them.
        let arrays = StackReq::all_of(&[
            StackReq::new::<u32>(n + 1),
            StackReq::new::<Vector3<f64>>(n),
            StackReq::new::<f64>(n),
            StackReq::new::<f32>(neighborhoods.dynamic.pairs()),
        ]);
        let stack = grown(&mut self.scratch, arrays.and(req));
        let (mut offsets, stack) = stack.make_with(n + 1, |_| 0u32);
        let (mut boundary_grad, stack) = stack.make_with(n, |_| Vector3::zeros());
        let (mut boundary_flux, stack) = stack.make_with(n, |_| 0.0);
        let mut arrays = PairArrays {
            offsets: &mut offsets,
            boundary_grad: &mut boundary_grad,
            boundary_flux: &mut boundary_flux,
        };
        let pairs = arrays.count_pairs(particles, neighborhoods);
        let (room, stack) = stack.make_uninit::<f32>(pairs);
        arrays.fill(particles, neighborhoods, params, None, room);
        // SAFETY: `fill` wrote every one of the `pairs` slots, and
        // `MaybeUninit<f32>` has the layout of `f32`.
        let scale: &[f32] = unsafe { std::slice::from_raw_parts(room.as_ptr().cast(), pairs) };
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

/// The buffer of [`grown`]. A new buffer has room for a little more than
/// `req`, so that needs that vary from step to step by a few pairs do not
/// replace it again (its pages cost memory only once they are used).
fn grown_buffer(scratch: &mut Option<MemBuffer>, req: StackReq) -> &mut MemBuffer {
    let fits = scratch
        .as_mut()
        .is_some_and(|buffer| MemStack::new(buffer).can_hold(req));
    if !fits {
        *scratch = None;
        *scratch = Some(MemBuffer::new(with_headroom(req)));
    }
    scratch.as_mut().expect("allocated above")
}

/// `req` and 1/32 more.
fn with_headroom(req: StackReq) -> StackReq {
    let bytes = req.size_bytes();
    StackReq::new_aligned::<u8>(bytes + bytes / 32, req.align_bytes())
}
