//! Jacobi and 3×3 block-Jacobi preconditioners for the non-pressure CG (the
//! coarse correction over rigid motions is `rigid_bodies.rs`).

use crate::operator::{as_vectors_mut, for_each_column, SystemOperator};
use faer::dyn_stack::{MemStack, StackReq};
use faer::matrix_free::{LinOp, Precond};
use faer::reborrow::ReborrowMut;
use faer::{MatMut, MatRef, Par};
use rayon::prelude::*;
use sph_core::arena::{Lent, StepArena};
use sph_core::{Matrix3, Vector3};

/// Which preconditioner the non-pressure CG uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PreconditionerKind {
    /// Inverse of the scalar diagonal.
    Jacobi,
    /// Inverse of each particle's 3×3 diagonal block.
    #[default]
    BlockJacobi,
    /// Block-Jacobi plus the exact solve on each free elastic body's six
    /// rigid motions (`rigid_bodies.rs`): iteration counts that do not grow
    /// with a body's stiffness.
    RigidBodies,
}

impl PreconditionerKind {
    pub fn name(self) -> &'static str {
        match self {
            PreconditionerKind::Jacobi => "jacobi",
            PreconditionerKind::BlockJacobi => "block-jacobi",
            PreconditionerKind::RigidBodies => "rigid-bodies",
        }
    }
}

/// `P⁻¹` as one symmetric 3×3 block per slot (diagonal for Jacobi), on
/// the solve's scratch stack for `'a` (or owned).
#[derive(Debug)]
pub struct Preconditioner<'a> {
    inverse: Lent<'a, SymmetricBlock>,
}

/// A symmetric 3×3 block as its six distinct entries `[xx, xy, xz, yy, yz,
/// zz]` in single precision. Every CG iteration streams one per slot, so
/// this is 24 bytes read instead of 72. A preconditioner only steers the
/// search directions (the residual the CG stops on is computed in double
/// precision from the operator), and storing one triangle makes `P⁻¹`
/// exactly symmetric, as CG's theory asks, where a computed inverse is so
/// only up to rounding.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SymmetricBlock([f32; 6]);

impl SymmetricBlock {
    /// The block of a (nearly) symmetric `m`, from its mean with `mᵀ`.
    pub fn from_matrix(m: &Matrix3<f64>) -> Self {
        let entry = |r: usize, c: usize| (0.5 * (m[(r, c)] + m[(c, r)])) as f32;
        Self([
            entry(0, 0),
            entry(0, 1),
            entry(0, 2),
            entry(1, 1),
            entry(1, 2),
            entry(2, 2),
        ])
    }

    /// The stored triangle: `xx, xy, xz, yy, yz, zz`.
    pub fn entries(&self) -> [f32; 6] {
        self.0
    }

    pub fn from_entries(entries: [f32; 6]) -> Self {
        Self(entries)
    }

    /// The full matrix (exactly symmetric).
    pub fn to_matrix(&self) -> Matrix3<f64> {
        let e = self.0.map(f64::from);
        Matrix3::new(e[0], e[1], e[2], e[1], e[3], e[4], e[2], e[4], e[5])
    }

    /// `B x`.
    #[inline]
    pub fn apply(&self, x: &Vector3<f64>) -> Vector3<f64> {
        let e = self.0.map(f64::from);
        Vector3::new(
            e[0] * x[0] + e[1] * x[1] + e[2] * x[2],
            e[1] * x[0] + e[3] * x[1] + e[4] * x[2],
            e[2] * x[0] + e[4] * x[1] + e[5] * x[2],
        )
    }
}

impl<'a> Preconditioner<'a> {
    /// For `op` from its force diagonal blocks `a_kk` (this step's, or a
    /// few steps old: [`ForceDiagonal`]), combined with this step's masses,
    /// `Δt` and fixed slots, in an array from `arena`.
    pub fn for_operator(
        kind: PreconditionerKind,
        op: &SystemOperator,
        force_diagonal: &[SymmetricBlock],
        arena: &mut StepArena<'a>,
    ) -> Self {
        assert_eq!(force_diagonal.len(), op.slots());
        let mut inverse = arena.uninit(force_diagonal.len());
        inverse
            .slots()
            .par_iter_mut()
            .zip(force_diagonal.par_iter())
            .enumerate()
            .for_each(|(k, (slot, a))| {
                let a = a.to_matrix();
                let block = invert_block(kind, &op.system_diagonal(k, &a));
                slot.write(SymmetricBlock::from_matrix(&block));
            });
        // SAFETY: every slot was written above.
        let inverse = unsafe { inverse.assume_init() };
        Self { inverse }
    }

    /// `P⁻¹` per slot.
    pub fn inverse(&self) -> &[SymmetricBlock] {
        &self.inverse
    }

    /// `out = P⁻¹ x`.
    pub fn apply_slots(&self, x: &[Vector3<f64>], out: &mut [Vector3<f64>]) {
        out.par_iter_mut()
            .zip(x.par_iter())
            .zip(self.inverse.par_iter())
            .for_each(|((o, x), p)| *o = p.apply(x));
    }
}

/// `P⁻¹` of one slot from its diagonal block `d`.
fn invert_block(kind: PreconditionerKind, d: &Matrix3<f64>) -> Matrix3<f64> {
    match kind {
        PreconditionerKind::Jacobi => Matrix3::from_diagonal(&d.diagonal().map(safe_reciprocal)),
        PreconditionerKind::BlockJacobi | PreconditionerKind::RigidBodies => d
            .try_inverse()
            .filter(|m| m.iter().all(|v| v.is_finite()))
            .unwrap_or_else(|| Matrix3::from_diagonal(&d.diagonal().map(safe_reciprocal))),
    }
}

/// The force diagonal blocks `a_kk` of one system, kept for up to
/// `refresh_every` solves. The preconditioner needs only an approximation
/// of the diagonal (the CG stops on the same residual whatever it is), and
/// a few steps' change of the particles' neighbourhoods, rotations and
/// moduli barely changes it, while computing it costs about one operator
/// product. Masses, `Δt` and fixed slots are this step's
/// ([`Preconditioner::for_operator`]). Kept between steps, so stored as
/// [`SymmetricBlock`]s (24 instead of 72 bytes per slot): the blocks of a
/// symmetric operator are symmetric, and single precision is as much as a
/// preconditioner's blocks need (see there).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ForceDiagonal {
    blocks: Vec<SymmetricBlock>,
    /// Solves that used `blocks` so far.
    uses: usize,
}

impl ForceDiagonal {
    /// The scratch [`ForceDiagonal::for_solve`] takes from its stack for
    /// `op`: the full 3×3 blocks while they are summed.
    pub fn scratch(op: &SystemOperator) -> StackReq {
        StackReq::new::<Matrix3<f64>>(op.slots())
    }

    /// Stored `blocks` (empty: none yet) that have served `uses` solves.
    pub fn from_blocks(blocks: Vec<SymmetricBlock>, uses: usize) -> Self {
        Self { blocks, uses }
    }

    /// The blocks for a solve with `op`: computed afresh when there are
    /// none for its slots or they have served `refresh_every` solves, the
    /// full blocks summed on `stack` ([`ForceDiagonal::scratch`]).
    pub fn for_solve(
        &mut self,
        op: &SystemOperator,
        refresh_every: usize,
        stack: &mut MemStack,
    ) -> &[SymmetricBlock] {
        if self.blocks.len() != op.slots() || self.uses >= refresh_every.max(1) {
            // The old blocks are given back before the full ones are summed.
            self.blocks = Vec::new();
            let (mut full, _) = stack.make_with(op.slots(), |_| Matrix3::zeros());
            op.add_force_diagonal(&mut full);
            self.blocks = full.par_iter().map(SymmetricBlock::from_matrix).collect();
            self.uses = 0;
        }
        self.uses += 1;
        &self.blocks
    }

    /// The stored blocks, one per slot (empty: none yet).
    pub fn blocks(&self) -> &[SymmetricBlock] {
        &self.blocks
    }

    pub(crate) fn blocks_mut(&mut self) -> &mut Vec<SymmetricBlock> {
        &mut self.blocks
    }

    /// Solves that used the stored blocks so far.
    pub fn uses(&self) -> usize {
        self.uses
    }

    pub(crate) fn set_uses(&mut self, uses: usize) {
        self.uses = uses;
    }
}

fn safe_reciprocal(v: f64) -> f64 {
    if v > 0.0 && v.is_finite() {
        1.0 / v
    } else {
        1.0
    }
}

impl LinOp<f64> for Preconditioner<'_> {
    fn apply_scratch(&self, _rhs_ncols: usize, _par: Par) -> StackReq {
        StackReq::EMPTY
    }

    fn nrows(&self) -> usize {
        3 * self.inverse.len()
    }

    fn ncols(&self) -> usize {
        3 * self.inverse.len()
    }

    fn apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, _par: Par, _stack: &mut MemStack) {
        for_each_column(out, rhs, |x, y| self.apply_slots(x, y));
    }

    fn conj_apply(
        &self,
        out: MatMut<'_, f64>,
        rhs: MatRef<'_, f64>,
        par: Par,
        stack: &mut MemStack,
    ) {
        self.apply(out, rhs, par, stack);
    }
}

impl Precond<f64> for Preconditioner<'_> {
    fn apply_in_place_scratch(&self, _rhs_ncols: usize, _par: Par) -> StackReq {
        StackReq::EMPTY
    }

    fn apply_in_place(&self, mut rhs: MatMut<'_, f64>, _par: Par, _stack: &mut MemStack) {
        for c in 0..rhs.ncols() {
            let n = rhs.nrows();
            let mut col = rhs.rb_mut().col_mut(c);
            let mut copy: Vec<f64> = (0..n).map(|r| col[r]).collect();
            let v = as_vectors_mut(&mut copy);
            v.par_iter_mut()
                .zip(self.inverse.par_iter())
                .for_each(|(x, p)| *x = p.apply(x));
            for (r, value) in copy.iter().enumerate() {
                col[r] = *value;
            }
        }
    }

    fn conj_apply_in_place(&self, rhs: MatMut<'_, f64>, par: Par, stack: &mut MemStack) {
        self.apply_in_place(rhs, par, stack);
    }
}
