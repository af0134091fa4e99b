//! The system operator `M - Δt A` of Eq. 5 (docs/model.md §3) as a sum of blocks,
//! exposed to faer's matrix-free solvers through `LinOp`.
//!
//! Fixed particles are not unknowns: their columns are removed (their entries
//! of the input are ignored) and their rows reduce to `m_k x_k`, so the
//! operator stays symmetric and the solver leaves their change at zero.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::matrix_free::LinOp;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{MatMut, MatRef, Par};
use rayon::prelude::*;
use sph_core::block::Block;
use sph_core::reduce::{add_partials, CHUNK};
use sph_core::{Matrix3, Vector3};

/// `M - Δt Σ_blocks A_block` over all dynamic particle slots.
pub struct SystemOperator<'a> {
    pub blocks: &'a [Box<dyn Block + 'a>],
    /// Mass per slot.
    pub mass: &'a [f64],
    pub dt: f64,
    /// Fixed slots, if any (None also when none of the given slots is fixed).
    pub fixed: Option<&'a [bool]>,
}

impl std::fmt::Debug for SystemOperator<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SystemOperator")
            .field(
                "blocks",
                &self.blocks.iter().map(|b| b.name()).collect::<Vec<_>>(),
            )
            .field("slots", &self.mass.len())
            .field("dt", &self.dt)
            .finish()
    }
}

impl<'a> SystemOperator<'a> {
    pub fn new(
        blocks: &'a [Box<dyn Block + 'a>],
        mass: &'a [f64],
        dt: f64,
        fixed: Option<&'a [bool]>,
    ) -> Self {
        // Without a fixed slot the product needs no masked copy of its input.
        let fixed = fixed.filter(|f| f.par_iter().any(|&x| x));
        Self {
            blocks,
            mass,
            dt,
            fixed,
        }
    }

    /// The scratch a product takes from its stack: the largest of the
    /// blocks', after a copy of the input with the fixed slots zeroed
    /// (where there are fixed slots).
    pub fn product_scratch(&self) -> StackReq {
        let blocks: Vec<StackReq> = self.blocks.iter().map(|b| b.product_scratch()).collect();
        let blocks = StackReq::any_of(&blocks);
        match self.fixed {
            Some(_) => StackReq::new::<Vector3<f64>>(self.slots()).and(blocks),
            None => blocks,
        }
    }

    pub fn slots(&self) -> usize {
        self.mass.len()
    }

    #[inline]
    fn is_fixed(&self, k: usize) -> bool {
        self.fixed.is_some_and(|f| f[k])
    }

    /// `out = A x` summed over blocks, with fixed columns removed, with
    /// scratch from `stack` ([`SystemOperator::product_scratch`]).
    pub fn force_product(
        &self,
        x: &[Vector3<f64>],
        out: &mut [Vector3<f64>],
        stack: &mut MemStack,
    ) {
        out.par_iter_mut().for_each(|o| *o = Vector3::zeros());
        match self.fixed {
            Some(fixed) => {
                let (mut masked, stack) = stack.make_with(x.len(), |_| Vector3::zeros());
                masked.par_iter_mut().enumerate().for_each(|(k, m)| {
                    *m = if fixed[k] { Vector3::zeros() } else { x[k] };
                });
                for b in self.blocks {
                    b.add_product_in(&masked, out, stack);
                }
            }
            None => {
                for b in self.blocks {
                    b.add_product_in(x, out, stack);
                }
            }
        }
    }

    /// `out = (M - Δt A) x`, with scratch of its own (for a product outside
    /// a solver loop).
    pub fn apply_slots(&self, x: &[Vector3<f64>], out: &mut [Vector3<f64>]) {
        let mut buffer = MemBuffer::new(self.product_scratch());
        self.apply_slots_dot(x, out, MemStack::new(&mut buffer));
    }

    /// `out = (M - Δt A) x`, and `x · out` summed chunk by chunk in a fixed
    /// order, in the same pass (a CG iteration's product and curvature),
    /// with scratch from `stack` ([`SystemOperator::product_scratch`]).
    pub fn apply_slots_dot(
        &self,
        x: &[Vector3<f64>],
        out: &mut [Vector3<f64>],
        stack: &mut MemStack,
    ) -> f64 {
        self.force_product(x, out, stack);
        let dt = self.dt;
        let partials: Vec<[f64; 1]> = out
            .par_chunks_mut(CHUNK)
            .zip(x.par_chunks(CHUNK))
            .enumerate()
            .map(|(c, (out, x))| {
                let mut curvature = 0.0;
                for (k, (o, x)) in out.iter_mut().zip(x).enumerate() {
                    let slot = c * CHUNK + k;
                    *o = if self.is_fixed(slot) {
                        x * self.mass[slot]
                    } else {
                        x * self.mass[slot] - *o * dt
                    };
                    curvature += x.dot(o);
                }
                [curvature]
            })
            .collect();
        add_partials(&partials)[0]
    }

    /// The 3×3 diagonal blocks of `A` (of the forces, without `M` and `Δt`).
    pub fn force_diagonal(&self) -> Vec<Matrix3<f64>> {
        let mut d = vec![Matrix3::zeros(); self.slots()];
        self.add_force_diagonal(&mut d);
        d
    }

    /// [`SystemOperator::force_diagonal`] added to `d` (one block per slot).
    pub fn add_force_diagonal(&self, d: &mut [Matrix3<f64>]) {
        assert_eq!(d.len(), self.slots());
        for b in self.blocks {
            b.add_diagonal(d);
        }
    }

    /// The 3×3 diagonal block of `M - Δt A` of slot `k`, from the force
    /// diagonal block `a_kk` (fixed rows: `m I`).
    #[inline]
    pub fn system_diagonal(&self, k: usize, a_kk: &Matrix3<f64>) -> Matrix3<f64> {
        let m = Matrix3::identity() * self.mass[k];
        if self.is_fixed(k) {
            m
        } else {
            m - a_kk * self.dt
        }
    }
}

/// View a contiguous column of `3n` scalars as `n` vectors.
pub fn as_vectors(values: &[f64]) -> &[Vector3<f64>] {
    assert_eq!(values.len() % 3, 0);
    // SAFETY: `Vector3<f64>` is `repr(C)` over `[f64; 3]`: same size, alignment
    // of f64, no padding; the length is a multiple of 3.
    unsafe { std::slice::from_raw_parts(values.as_ptr() as *const Vector3<f64>, values.len() / 3) }
}

/// Mutable version of [`as_vectors`].
pub fn as_vectors_mut(values: &mut [f64]) -> &mut [Vector3<f64>] {
    assert_eq!(values.len() % 3, 0);
    // SAFETY: as in `as_vectors`; the borrow is unique.
    unsafe {
        std::slice::from_raw_parts_mut(values.as_mut_ptr() as *mut Vector3<f64>, values.len() / 3)
    }
}

/// View `n` vectors as `3n` scalars.
pub fn as_scalars(values: &[Vector3<f64>]) -> &[f64] {
    // SAFETY: see `as_vectors`.
    unsafe { std::slice::from_raw_parts(values.as_ptr() as *const f64, values.len() * 3) }
}

/// Mutable version of [`as_scalars`].
pub fn as_scalars_mut(values: &mut [Vector3<f64>]) -> &mut [f64] {
    // SAFETY: see `as_vectors`.
    unsafe { std::slice::from_raw_parts_mut(values.as_mut_ptr() as *mut f64, values.len() * 3) }
}

/// Apply `f(input, output)` column by column of faer matrices of `3n` rows,
/// in place when the columns are contiguous (faer's CG workspace is).
pub(crate) fn for_each_column(
    mut out: MatMut<'_, f64>,
    rhs: MatRef<'_, f64>,
    mut f: impl FnMut(&[Vector3<f64>], &mut [Vector3<f64>]),
) {
    let n = rhs.nrows();
    for c in 0..rhs.ncols() {
        let input = rhs.col(c);
        let contiguous =
            input.try_as_col_major().is_some() && out.rb().col(c).try_as_col_major().is_some();
        if contiguous {
            let i = input.try_as_col_major().expect("checked contiguous");
            let o = out
                .rb_mut()
                .col_mut(c)
                .try_as_col_major_mut()
                .expect("checked contiguous");
            f(as_vectors(i.as_slice()), as_vectors_mut(o.as_slice_mut()));
        } else {
            let copy_in: Vec<f64> = (0..n).map(|r| input[r]).collect();
            let mut copy_out = vec![0.0; n];
            f(as_vectors(&copy_in), as_vectors_mut(&mut copy_out));
            let mut o = out.rb_mut().col_mut(c);
            for (r, v) in copy_out.iter().enumerate() {
                o[r] = *v;
            }
        }
    }
}

impl LinOp<f64> for SystemOperator<'_> {
    fn apply_scratch(&self, _rhs_ncols: usize, _par: Par) -> StackReq {
        self.product_scratch()
    }

    fn nrows(&self) -> usize {
        3 * self.slots()
    }

    fn ncols(&self) -> usize {
        3 * self.slots()
    }

    fn apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, _par: Par, stack: &mut MemStack) {
        for_each_column(out, rhs, |x, y| {
            self.apply_slots_dot(x, y, stack);
        });
    }

    fn conj_apply(
        &self,
        out: MatMut<'_, f64>,
        rhs: MatRef<'_, f64>,
        par: Par,
        stack: &mut MemStack,
    ) {
        // Real and symmetric: the conjugate is the operator itself.
        self.apply(out, rhs, par, stack);
    }
}
