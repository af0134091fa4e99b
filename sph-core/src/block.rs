//! The block operator trait (docs/model.md §3, Eq. 5) and the symmetric pair
//! coupling that viscosity, drag and capillary blocks are built from.
//!
//! The non-pressure system is `(M - Δt A) v* = M v + Δt b` with
//! `A = Σ_blocks A_block` and `b = Σ_blocks b_block`. A block knows its rows
//! and columns in the global unknown vector ([`DofLayout`]) and provides its
//! product, its right-hand side, its 3×3 diagonal (for preconditioning) and
//! its entries (to assemble the same operator as a sparse matrix in tests).
//! A force without an operator part is a [`KnownForce`]; [`Terms`] holds a
//! system's blocks and known forces together.

use crate::arena::{Lent, StepArena};
use crate::lanes::{row_sum, Lanes, RowSum};
use crate::neighbors::{NeighborList, RowValues, SelectedPairs};
use crate::pair_chunk::{PairChunk, PAIR_CHUNK};
pub use dyn_stack::{MemBuffer, MemStack, StackReq};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use std::sync::Arc;

/// Layout of the unknown velocities: all fluid particles, then all solid
/// particles. Fixed solid particles keep their slot; the solver removes their
/// rows and columns (docs/model.md §3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct DofLayout {
    pub fluid: usize,
    pub solid: usize,
}

impl DofLayout {
    pub fn new(fluid: usize, solid: usize) -> Self {
        Self { fluid, solid }
    }

    /// Number of particle slots (each is 3 scalar unknowns).
    pub fn len(&self) -> usize {
        self.fluid + self.solid
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    #[inline]
    pub fn fluid_dof(&self, i: usize) -> usize {
        i
    }

    #[inline]
    pub fn solid_dof(&self, s: usize) -> usize {
        self.fluid + s
    }
}

/// One 3×3 entry of an assembled block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockEntry {
    pub row: usize,
    pub col: usize,
    pub value: Matrix3<f64>,
}

/// A linear force block `f = A_block v + b_block` over the global unknowns.
pub trait Block: Send + Sync {
    /// Short name for timing tables and errors.
    fn name(&self) -> &'static str;

    /// The scratch [`Block::add_product_in`] takes from its stack (none by
    /// default).
    fn product_scratch(&self) -> StackReq {
        StackReq::EMPTY
    }

    /// `out += A_block · v` (both indexed by [`DofLayout`] slot), with
    /// scratch from `stack` (at least [`Block::product_scratch`]): the
    /// solver hands every product the same kept memory.
    fn add_product_in(&self, v: &[Vector3<f64>], out: &mut [Vector3<f64>], stack: &mut MemStack);

    /// [`Block::add_product_in`] with scratch of its own (for a product
    /// outside a solver loop).
    fn add_product(&self, v: &[Vector3<f64>], out: &mut [Vector3<f64>]) {
        let mut buffer = MemBuffer::new(self.product_scratch());
        self.add_product_in(v, out, MemStack::new(&mut buffer));
    }

    /// `out += b_block`: forces from known state (zero for viscosity).
    fn add_rhs(&self, _out: &mut [Vector3<f64>]) {}

    /// `out[i] += (A_block)_ii`, the 3×3 diagonal block of row `i`.
    fn add_diagonal(&self, out: &mut [Matrix3<f64>]);

    /// Append every non-zero 3×3 entry of `A_block`.
    fn add_entries(&self, out: &mut Vec<BlockEntry>);
}

/// A force from known state alone, `f = b` with no operator part (buoyancy
/// from the last step's pressure): it enters the right-hand side of the
/// non-pressure system and neither its product nor its diagonal.
pub trait KnownForce: Send + Sync {
    /// Short name for timing tables and errors.
    fn name(&self) -> &'static str;

    /// `out += b` (indexed by [`DofLayout`] slot).
    fn add_rhs(&self, out: &mut [Vector3<f64>]);
}

/// One of the [`Terms`], in the order their right-hand sides are summed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum TermIndex {
    Block(usize),
    Force(usize),
}

/// The terms of one non-pressure system: the blocks, which the operator
/// sums, and the known forces, which only the right-hand side sees. Both
/// right-hand sides are summed in the order the terms were pushed, so that
/// a force placed between two blocks is added between them.
///
/// A block may hold arrays lent by a [`crate::arena::StepArena`] for `'a`.
#[derive(Default)]
pub struct Terms<'a> {
    blocks: Vec<Box<dyn Block + 'a>>,
    forces: Vec<Box<dyn KnownForce + 'a>>,
    order: Vec<TermIndex>,
}

impl<'a> Terms<'a> {
    pub fn push_block(&mut self, block: Box<dyn Block + 'a>) {
        self.order.push(TermIndex::Block(self.blocks.len()));
        self.blocks.push(block);
    }

    pub fn push_force(&mut self, force: Box<dyn KnownForce + 'a>) {
        self.order.push(TermIndex::Force(self.forces.len()));
        self.forces.push(force);
    }

    /// Append the terms of `other` after these.
    pub fn append(&mut self, other: Terms<'a>) {
        let (blocks, forces) = (self.blocks.len(), self.forces.len());
        self.order.extend(other.order.into_iter().map(|t| match t {
            TermIndex::Block(i) => TermIndex::Block(blocks + i),
            TermIndex::Force(i) => TermIndex::Force(forces + i),
        }));
        self.blocks.extend(other.blocks);
        self.forces.extend(other.forces);
    }

    /// The blocks, in the order they were pushed.
    pub fn blocks(&self) -> &[Box<dyn Block + 'a>] {
        &self.blocks
    }

    /// The known forces, in the order they were pushed.
    pub fn forces(&self) -> &[Box<dyn KnownForce + 'a>] {
        &self.forces
    }

    /// No block and no force.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// Every term's name, in order.
    pub fn names(&self) -> Vec<&'static str> {
        self.order
            .iter()
            .map(|&t| match t {
                TermIndex::Block(i) => self.blocks[i].name(),
                TermIndex::Force(i) => self.forces[i].name(),
            })
            .collect()
    }

    /// `out += Σ b` over every block and force, in order.
    pub fn add_rhs(&self, out: &mut [Vector3<f64>]) {
        for &t in &self.order {
            match t {
                TermIndex::Block(i) => self.blocks[i].add_rhs(out),
                TermIndex::Force(i) => self.forces[i].add_rhs(out),
            }
        }
    }
}

/// The coefficient of one pair: `K = iso·I + aniso·x xᵀ`, symmetric positive
/// semi-definite. It covers viscosity and drag (`aniso ≥ 0`, the kernel form
/// `((v_i - v_j)·x_ij) ∇W_ij`) and capillary adhesion (`iso ≥ 0`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PairCoefficient {
    pub iso: f64,
    pub aniso: f64,
    pub x: Vector3<f64>,
}

impl PairCoefficient {
    /// `K w`.
    #[inline]
    pub fn apply(&self, w: &Vector3<f64>) -> Vector3<f64> {
        w * self.iso + self.x * (self.aniso * self.x.dot(w))
    }

    /// `K` as a matrix.
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::identity() * self.iso + self.x * self.x.transpose() * self.aniso
    }

    /// `Σ K` over `coefficients` as a matrix: the sums of `iso` and of the
    /// six distinct entries of `aniso x xᵀ`, made a matrix once.
    pub fn sum_matrix(coefficients: impl IntoIterator<Item = PairCoefficient>) -> Matrix3<f64> {
        let mut sum = SymmetricSum::default();
        for k in coefficients {
            sum.add_iso(k.iso);
            sum.add_outer(&k.x, k.aniso);
        }
        sum.matrix()
    }
}

/// A sum of symmetric 3×3 matrices `Σ (t I + s a aᵀ)`, kept as the scalar
/// `Σ t` and the six distinct entries of `Σ s a aᵀ`, made a matrix once:
/// the diagonal blocks of pair couplings and of elasticity.
#[derive(Clone, Copy, Debug, Default)]
pub struct SymmetricSum {
    iso: f64,
    /// `[xx, xy, xz, yy, yz, zz]`.
    outer: [f64; 6],
}

impl SymmetricSum {
    /// `+= t I`.
    #[inline]
    pub fn add_iso(&mut self, t: f64) {
        self.iso += t;
    }

    /// `+= s a aᵀ`.
    #[inline]
    pub fn add_outer(&mut self, a: &Vector3<f64>, s: f64) {
        let b = a * s;
        let e = &mut self.outer;
        e[0] += b[0] * a[0];
        e[1] += b[0] * a[1];
        e[2] += b[0] * a[2];
        e[3] += b[1] * a[1];
        e[4] += b[1] * a[2];
        e[5] += b[2] * a[2];
    }

    pub fn matrix(&self) -> Matrix3<f64> {
        let e = &self.outer;
        Matrix3::new(e[0], e[1], e[2], e[1], e[3], e[4], e[2], e[4], e[5])
            + Matrix3::identity() * self.iso
    }
}

/// What a pair stores of its coefficient `K = iso·I + aniso·x xᵀ`; the
/// direction `x = x_i - x_j` is taken from the particles' positions when
/// the coefficient is used. Two forms, so that a coupling without the
/// isotropic part (viscosity) neither stores nor multiplies its zero.
pub trait CoefficientScale: Copy + Send + Sync + std::fmt::Debug {
    /// The full coefficient at direction `x`.
    fn coefficient(&self, x: Vector3<f64>) -> PairCoefficient;

    /// `K w` at direction `x` (the product's pair term).
    fn apply(&self, x: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64>;

    /// `Σ_j K_ij (v_j - v_i)` over one row's pairs, in row order: the
    /// product's row. `columns` index `positions` and `v` (the column
    /// set's), `scales` holds one coefficient per pair, `xi`, `vi` are the
    /// row particle's position and velocity.
    #[inline]
    fn row_force(
        xi: &Vector3<f64>,
        vi: &Vector3<f64>,
        columns: &[u32],
        scales: &[Self],
        positions: &[Vector3<f64>],
        v: &[Vector3<f64>],
    ) -> Vector3<f64> {
        let pairs = columns.iter().zip(scales).map(|(&j, s)| {
            let j = j as usize;
            (xi - positions[j], *s, v[j])
        });
        pair_force(*vi, pairs)
    }
}

/// Both scalars (16 bytes per pair instead of 40 with the direction).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PairScale {
    pub iso: f64,
    pub aniso: f64,
}

impl CoefficientScale for PairScale {
    #[inline]
    fn coefficient(&self, x: Vector3<f64>) -> PairCoefficient {
        PairCoefficient {
            iso: self.iso,
            aniso: self.aniso,
            x,
        }
    }

    #[inline]
    fn apply(&self, x: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
        self.coefficient(*x).apply(w)
    }
}

/// The anisotropic scalar alone: `K = aniso·x xᵀ`, in single precision (4
/// bytes per pair). The product, the diagonal and the entries all read the
/// same rounded value, so the operator stays exactly symmetric; the
/// rounding (6e-8 relative) is far below the CG's 1e-4 tolerance.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct AnisoScale(pub f32);

impl AnisoScale {
    /// From a double-precision scalar (rounded to nearest).
    #[inline]
    pub fn new(aniso: f64) -> Self {
        Self(aniso as f32)
    }
}

impl CoefficientScale for AnisoScale {
    #[inline]
    fn coefficient(&self, x: Vector3<f64>) -> PairCoefficient {
        PairCoefficient {
            iso: 0.0,
            aniso: f64::from(self.0),
            x,
        }
    }

    #[inline]
    fn apply(&self, x: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
        x * (f64::from(self.0) * x.dot(w))
    }

    /// In vector registers ([`crate::lanes`]), bit for bit the sum of
    /// [`AnisoScale::apply`] over the pairs.
    #[inline]
    fn row_force(
        xi: &Vector3<f64>,
        vi: &Vector3<f64>,
        columns: &[u32],
        scales: &[Self],
        positions: &[Vector3<f64>],
        v: &[Vector3<f64>],
    ) -> Vector3<f64> {
        row_sum(&AnisoRow {
            xi,
            vi,
            columns,
            scales,
            positions,
            v,
        })
    }
}

/// A row of [`AnisoScale`] pairs: `Σ_j a_ij x (x·(v_j - v_i))` with
/// `x = x_i - x_j` ([`CoefficientScale::row_force`]).
struct AnisoRow<'a> {
    xi: &'a Vector3<f64>,
    vi: &'a Vector3<f64>,
    columns: &'a [u32],
    scales: &'a [AnisoScale],
    positions: &'a [Vector3<f64>],
    v: &'a [Vector3<f64>],
}

impl RowSum for AnisoRow<'_> {
    type Output = Vector3<f64>;

    #[inline(always)]
    fn sum<L: Lanes>(&self) -> Vector3<f64> {
        let (xi, vi) = (L::load(self.xi), L::load(self.vi));
        // Of one length, so that one range check covers both reads.
        let n = self.positions.len().min(self.v.len());
        let (positions, v) = (&self.positions[..n], &self.v[..n]);
        let mut f = L::zero();
        for (&j, a) in self.columns.iter().zip(self.scales) {
            let j = j as usize;
            let x = xi.sub(L::load(&positions[j]));
            let w = L::load(&v[j]).sub(vi);
            f = f.add(x.scale(f64::from(a.0) * x.dot(w)));
        }
        f.to_vector()
    }
}

/// The isotropic scalar alone: `K = iso·I`, in single precision (4 bytes
/// per pair), read alike by the product, the diagonal and the entries (see
/// [`AnisoScale`]).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct IsoScale(pub f32);

impl IsoScale {
    /// From a double-precision scalar (rounded to nearest).
    #[inline]
    pub fn new(iso: f64) -> Self {
        Self(iso as f32)
    }
}

impl CoefficientScale for IsoScale {
    #[inline]
    fn coefficient(&self, x: Vector3<f64>) -> PairCoefficient {
        PairCoefficient {
            iso: f64::from(self.0),
            aniso: 0.0,
            x,
        }
    }

    #[inline]
    fn apply(&self, _: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
        w * f64::from(self.0)
    }
}

/// Rows of a pair coupling: row `i` (a particle of the row set) feels
/// `f_i = Σ_j K_ij (v_j - v_i)` from each column particle `j` in its list.
///
/// The coefficients are computed once per step per pair; the product, the
/// diagonal and the entries all read the same numbers, so they cannot drift
/// apart. A coupling between two different sets (fluid-solid) is stored
/// once per direction from the same per-pair values ([`PairRows::transposed`]),
/// so the assembled operator is exactly symmetric and momentum-conserving
/// (`x_ji = -x_ij` bit for bit, and `K` is even in `x`).
///
/// The coefficients may be lent by a [`StepArena`] for `'a`.
#[derive(Debug, Default)]
pub struct PairRows<'a, S: CoefficientScale = PairScale> {
    /// Slot of this set's first particle in the global unknowns.
    pub row_offset: usize,
    /// Slot of the column set's first particle.
    pub col_offset: usize,
    /// The column indices of each row's pairs.
    index: PairIndex,
    /// One coefficient's scalars per pair, in row order.
    pub scales: Lent<'a, S>,
    /// Number of column particles.
    cols: usize,
    /// The step's positions by slot (rows and columns alike), shared by
    /// every pair coupling of the step ([`crate::neighborhoods::Neighborhoods::positions`]).
    positions: Arc<[Vector3<f64>]>,
}

/// Where the column indices of a pair coupling's rows are.
#[derive(Clone, Debug)]
enum PairIndex {
    /// A list of its own.
    Own(NeighborList),
    /// The first pairs of rows `first_row..` of a list shared with the
    /// step (row `k` holds `offsets[k + 1] - offsets[k]` of them): nothing
    /// per pair but the coefficients.
    Prefix {
        list: Arc<NeighborList>,
        first_row: usize,
        offsets: Vec<u32>,
    },
}

impl Default for PairIndex {
    fn default() -> Self {
        PairIndex::Own(NeighborList::default())
    }
}

impl PairIndex {
    fn rows(&self) -> usize {
        match self {
            PairIndex::Own(list) => list.rows(),
            PairIndex::Prefix { offsets, .. } => offsets.len() - 1,
        }
    }

    fn pairs(&self) -> usize {
        match self {
            PairIndex::Own(list) => list.pairs(),
            PairIndex::Prefix { offsets, .. } => offsets[offsets.len() - 1] as usize,
        }
    }

    /// Row `i`'s column indices and the position of its first pair among
    /// all pairs.
    #[inline]
    fn row(&self, i: usize) -> (&[u32], usize) {
        match self {
            PairIndex::Own(list) => (list.row(i), list.row_start(i)),
            PairIndex::Prefix {
                list,
                first_row,
                offsets,
            } => {
                let (start, end) = (offsets[i] as usize, offsets[i + 1] as usize);
                (&list.row(first_row + i)[..end - start], start)
            }
        }
    }

    /// The rows as a list of their own.
    fn to_list(&self) -> NeighborList {
        match self {
            PairIndex::Own(list) => list.clone(),
            PairIndex::Prefix { offsets, .. } => {
                let indices = (0..self.rows())
                    .flat_map(|i| self.row(i).0)
                    .copied()
                    .collect();
                NeighborList::from_parts(offsets.clone(), indices)
            }
        }
    }

    /// Bytes held, not counting a shared list.
    fn memory_bytes(&self) -> usize {
        match self {
            PairIndex::Own(list) => list.memory_bytes(),
            PairIndex::Prefix { offsets, .. } => offsets.capacity() * std::mem::size_of::<u32>(),
        }
    }
}

impl<'a, S: CoefficientScale> PairRows<'a, S> {
    /// The rows `rows` of `list` (slots `rows` of the unknowns; columns from
    /// `col_offset`, `cols` of them), keeping the pairs `(i, j)` for which
    /// `keep(i, j)`, with coefficients `scale(i, j, x_i - x_j)` (global
    /// indices into `positions`, the positions by slot, which the rows
    /// share), written in place ([`NeighborList::select_pairs`]). Where
    /// each row keeps its first pairs, they are read from `list` itself,
    /// which the rows then share. The coefficients are taken from `arena`.
    pub fn build(
        rows: std::ops::Range<usize>,
        cols: std::ops::Range<usize>,
        list: &Arc<NeighborList>,
        positions: &Arc<[Vector3<f64>]>,
        keep: impl Fn(usize, usize) -> bool + Sync,
        scale: impl Fn(usize, usize, &Vector3<f64>) -> S + Sync,
        arena: &mut StepArena<'a>,
    ) -> Self {
        let first_col = cols.start;
        let scales = |i: usize, columns: &[u32], chunk: &mut PairChunk, out: &mut RowValues<S>| {
            for (&j, x) in columns.iter().zip(chunk.x()) {
                out.push(scale(i, first_col + j as usize, x));
            }
        };
        Self::build_by_chunks(rows, cols, list, positions, keep, scales, arena)
    }

    /// [`PairRows::build`] with the coefficients made up to
    /// [`PAIR_CHUNK`] pairs of a row at a time: `scales(i, columns, chunk,
    /// out)` pushes to `out` one coefficient per pair of row `i` with the
    /// column particles `columns` (of the column set: slot `cols.start +
    /// j`), whose directions `x_i - x_j` `chunk` holds, in their order, so
    /// that a chunk's kernel weights can be computed in vector lanes
    /// ([`PairChunk`]).
    pub fn build_by_chunks(
        rows: std::ops::Range<usize>,
        cols: std::ops::Range<usize>,
        list: &Arc<NeighborList>,
        positions: &Arc<[Vector3<f64>]>,
        keep: impl Fn(usize, usize) -> bool + Sync,
        scales: impl Fn(usize, &[u32], &mut PairChunk, &mut RowValues<S>) + Sync,
        arena: &mut StepArena<'a>,
    ) -> Self {
        let (first_col, n_cols) = (cols.start, cols.len());
        let fill_row =
            |chunk: &mut PairChunk, i: usize, columns: &[u32], out: &mut RowValues<S>| {
                let xi = positions[i];
                for columns in columns.chunks(PAIR_CHUNK) {
                    chunk.fill(
                        columns
                            .iter()
                            .map(|&j| xi - positions[first_col + j as usize]),
                    );
                    scales(i, columns, chunk, out);
                }
            };
        let (selected, scales) = list.select_pairs_in(
            rows.clone(),
            |i, j| keep(i, first_col + j),
            fill_row,
            true,
            arena,
        );
        let index = match selected {
            SelectedPairs::List(own) => PairIndex::Own(own),
            SelectedPairs::Prefix(offsets) => PairIndex::Prefix {
                list: Arc::clone(list),
                first_row: rows.start,
                offsets,
            },
        };
        debug_assert!((0..index.rows())
            .flat_map(|i| index.row(i).0)
            .all(|&j| (j as usize) < n_cols));
        Self::with_index(rows, cols, index, scales, Arc::clone(positions))
    }

    /// From a list whose row `k` is slot `rows.start + k` and whose column
    /// `j` is slot `cols.start + j`, with one scale per pair, and the
    /// positions by slot.
    pub fn from_shared(
        rows: std::ops::Range<usize>,
        cols: std::ops::Range<usize>,
        list: NeighborList,
        scales: Vec<S>,
        positions: Arc<[Vector3<f64>]>,
    ) -> Self {
        let index = PairIndex::Own(list);
        Self::with_index(rows, cols, index, scales.into(), positions)
    }

    fn with_index(
        rows: std::ops::Range<usize>,
        cols: std::ops::Range<usize>,
        index: PairIndex,
        scales: Lent<'a, S>,
        positions: Arc<[Vector3<f64>]>,
    ) -> Self {
        assert_eq!(index.rows(), rows.len());
        assert_eq!(index.pairs(), scales.len());
        assert!(rows.end <= positions.len() && cols.end <= positions.len());
        Self {
            row_offset: rows.start,
            col_offset: cols.start,
            index,
            scales,
            cols: cols.len(),
            positions,
        }
    }

    /// Whether the rows read their column indices from the list they were
    /// built from (each row kept its first pairs) rather than a copy.
    pub fn shares_list(&self) -> bool {
        matches!(self.index, PairIndex::Prefix { .. })
    }

    /// Number of pairs.
    pub fn pairs(&self) -> usize {
        self.index.pairs()
    }

    /// The column indices (local) of row `i`'s pairs.
    pub fn columns(&self, i: usize) -> &[u32] {
        self.index.row(i).0
    }

    /// The same pairs seen from the column set (`cols` particles): row `j`
    /// holds `K_ji = K_ij` for every `i` that had `j`.
    pub fn transposed(&self, cols: usize) -> Self {
        assert_eq!(cols, self.cols);
        let (list, source) = match &self.index {
            PairIndex::Own(list) => list.transpose(cols),
            shared => shared.to_list().transpose(cols),
        };
        let scales: Vec<S> = source.iter().map(|&p| self.scales[p as usize]).collect();
        Self {
            row_offset: self.col_offset,
            col_offset: self.row_offset,
            index: PairIndex::Own(list),
            scales: scales.into(),
            cols: self.rows(),
            positions: Arc::clone(&self.positions),
        }
    }

    /// The pairs of row `i`: column index, direction `x_i - x_j` and
    /// scalars (local indices).
    #[inline]
    fn row_pairs(&self, i: usize) -> impl Iterator<Item = (usize, Vector3<f64>, &S)> + '_ {
        let (row, start) = self.index.row(i);
        let xi = self.positions[self.row_offset + i];
        let columns = &self.positions[self.col_offset..self.col_offset + self.cols];
        row.iter()
            .zip(&self.scales[start..start + row.len()])
            .map(move |(&j, s)| (j as usize, xi - columns[j as usize], s))
    }

    /// The coefficients of row `i` with their column indices.
    #[inline]
    fn row_coefficients(&self, i: usize) -> impl Iterator<Item = (usize, PairCoefficient)> + '_ {
        self.row_pairs(i).map(|(j, x, s)| (j, s.coefficient(x)))
    }

    pub fn rows(&self) -> usize {
        self.index.rows()
    }

    /// `out_i += Σ_j K_ij (v_j - v_i)` for this set's rows.
    pub fn add_product(&self, v: &[Vector3<f64>], out: &mut [Vector3<f64>]) {
        let rows = &mut out[self.row_offset..self.row_offset + self.rows()];
        let columns = self.col_offset..self.col_offset + self.cols;
        let (positions, v_columns) = (&self.positions[columns.clone()], &v[columns]);
        rows.par_iter_mut().enumerate().for_each(|(i, out_i)| {
            let (row, start) = self.index.row(i);
            let k = self.row_offset + i;
            let scales = &self.scales[start..start + row.len()];
            *out_i += S::row_force(&self.positions[k], &v[k], row, scales, positions, v_columns);
        });
    }

    /// `out_i += -Σ_j K_ij`.
    pub fn add_diagonal(&self, out: &mut [Matrix3<f64>]) {
        let rows = &mut out[self.row_offset..self.row_offset + self.rows()];
        rows.par_iter_mut().enumerate().for_each(|(i, d)| {
            *d -= PairCoefficient::sum_matrix(self.row_coefficients(i).map(|(_, k)| k));
        });
    }

    /// Entries `(i,i) -= K_ij`, `(i,j) += K_ij`.
    pub fn add_entries(&self, out: &mut Vec<BlockEntry>) {
        for i in 0..self.rows() {
            let row = self.row_offset + i;
            for (j, k) in self.row_coefficients(i) {
                let m = k.matrix();
                out.push(BlockEntry {
                    row,
                    col: row,
                    value: -m,
                });
                out.push(BlockEntry {
                    row,
                    col: self.col_offset + j,
                    value: m,
                });
            }
        }
    }

    /// Bytes held, counting neither the shared positions nor a shared list.
    pub fn memory_bytes(&self) -> usize {
        self.index.memory_bytes() + std::mem::size_of_val(&*self.scales)
    }
}

/// `Σ_j K_ij (v_j - v_i)` over a row's pairs `(x_i - x_j, scalars, v_j)`:
/// the pair term of every product of a pair coupling, stored or streamed.
#[inline]
fn pair_force<S: CoefficientScale>(
    vi: Vector3<f64>,
    pairs: impl Iterator<Item = (Vector3<f64>, S, Vector3<f64>)>,
) -> Vector3<f64> {
    let mut f = Vector3::zeros();
    for (x, s, vj) in pairs {
        f += s.apply(&x, &(vj - vi));
    }
    f
}

/// `out[k] += Σ_j K_ij (v_j - v_i)` for the rows `i = rows.start + k` of
/// `list` over the pairs with `keep(i, j)`, each pair's coefficient computed
/// as it is used (`scale(i, j, x_i - x_j)`) and never stored; rows and
/// columns index `positions` and `v` alike. The pairs, coefficients and
/// order of summation of [`PairRows::build`] followed by
/// [`PairRows::add_product`], without the pair storage: for a coupling
/// applied once per step (an explicit force), where storing would only cost
/// memory.
pub fn add_streamed_product<S: CoefficientScale>(
    rows: std::ops::Range<usize>,
    list: &NeighborList,
    positions: &[Vector3<f64>],
    keep: impl Fn(usize, usize) -> bool + Sync,
    scale: impl Fn(usize, usize, &Vector3<f64>) -> S + Sync,
    v: &[Vector3<f64>],
    out: &mut [Vector3<f64>],
) {
    let first = rows.start;
    out[..rows.len()]
        .par_iter_mut()
        .enumerate()
        .for_each(|(k, out_i)| {
            let i = first + k;
            let xi = positions[i];
            let pairs = list.row(i).iter().filter_map(|&j| {
                let j = j as usize;
                keep(i, j).then(|| {
                    let x = xi - positions[j];
                    (x, scale(i, j, &x), v[j])
                })
            });
            *out_i += pair_force(v[i], pairs);
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of particles, each the neighbour of the next `reach` on
    /// either side, with velocities of no pattern.
    fn chain(
        n: usize,
        reach: usize,
    ) -> (Arc<NeighborList>, Arc<[Vector3<f64>]>, Vec<Vector3<f64>>) {
        let rows: Vec<Vec<u32>> = (0..n)
            .map(|i| {
                (i.saturating_sub(reach)..(i + reach + 1).min(n))
                    .filter(|&j| j != i)
                    .map(|j| j as u32)
                    .collect()
            })
            .collect();
        let position = (0..n)
            .map(|i| Vector3::new(i as f64 * 0.1, (i % 3) as f64 * 0.02, 0.0))
            .collect();
        let velocity = (0..n)
            .map(|i| Vector3::new((i * 7 % 5) as f64, -(i as f64), 0.5))
            .collect();
        (Arc::new(NeighborList::from_rows(&rows)), position, velocity)
    }

    #[test]
    fn rows_sharing_the_list_equal_rows_of_their_own() {
        // Rows 0..30 with the columns below 30: each row's first pairs.
        let (list, x, v) = chain(40, 4);
        let (rows, cols) = (0..30, 0..30);
        let keep = |_: usize, j: usize| j < 30;
        let scale =
            |i: usize, j: usize, d: &Vector3<f64>| AnisoScale::new((i + 2 * j) as f64 * d.norm());
        // The shared rows' coefficients lent from a buffer, the others owned.
        let mut buffer = MemBuffer::new(StackReq::new::<AnisoScale>(list.pairs()));
        let mut arena = StepArena::new(MemStack::new(&mut buffer));
        let shared = PairRows::build(
            rows.clone(),
            cols.clone(),
            &list,
            &x,
            keep,
            scale,
            &mut arena,
        );
        assert!(shared.shares_list());
        assert!(matches!(shared.scales, Lent::Stack(_)));
        let (own_list, own_scales) =
            list.select(rows.clone(), keep, |i, j| scale(i, j, &(x[i] - x[j])));
        let own = PairRows::from_shared(rows, cols, own_list, own_scales, Arc::clone(&x));
        assert!(!own.shares_list());
        assert_eq!(shared.pairs(), own.pairs());
        let (mut a, mut b) = (vec![Vector3::zeros(); 40], vec![Vector3::zeros(); 40]);
        shared.add_product(&v, &mut a);
        own.add_product(&v, &mut b);
        assert_eq!(a, b);
        let (mut a, mut b) = (vec![Matrix3::zeros(); 40], vec![Matrix3::zeros(); 40]);
        shared.add_diagonal(&mut a);
        own.add_diagonal(&mut b);
        assert_eq!(a, b);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        shared.add_entries(&mut a);
        own.add_entries(&mut b);
        assert_eq!(a.len(), b.len());
        assert!(a
            .iter()
            .zip(&b)
            .all(|(p, q)| (p.row, p.col, p.value) == (q.row, q.col, q.value)));
        let (ta, tb) = (shared.transposed(30), own.transposed(30));
        let (mut a, mut b) = (vec![Vector3::zeros(); 40], vec![Vector3::zeros(); 40]);
        ta.add_product(&v, &mut a);
        tb.add_product(&v, &mut b);
        assert_eq!(a, b);
        // The shared rows hold no index of their own.
        assert!(shared.memory_bytes() + 4 * own.pairs() <= own.memory_bytes());
    }

    /// A block whose only part is a right-hand side of one value per slot.
    struct Constant(&'static str, f64);

    impl Block for Constant {
        fn name(&self) -> &'static str {
            self.0
        }
        fn add_product_in(&self, _: &[Vector3<f64>], _: &mut [Vector3<f64>], _: &mut MemStack) {}
        fn add_rhs(&self, out: &mut [Vector3<f64>]) {
            out.iter_mut().for_each(|o| o.x += self.1);
        }
        fn add_diagonal(&self, _: &mut [Matrix3<f64>]) {}
        fn add_entries(&self, _: &mut Vec<BlockEntry>) {}
    }

    impl KnownForce for Constant {
        fn name(&self) -> &'static str {
            self.0
        }
        fn add_rhs(&self, out: &mut [Vector3<f64>]) {
            out.iter_mut().for_each(|o| o.x += self.1);
        }
    }

    #[test]
    fn terms_sum_their_right_hand_sides_in_the_order_they_were_pushed() {
        // 1 + 2⁵³ rounds to 2⁵³: summed in the order pushed the 1 is lost,
        // summed blocks first (1 - 2⁵³ is exact) it is not.
        let mut terms = Terms::default();
        terms.push_block(Box::new(Constant("a", 1.0)));
        terms.push_force(Box::new(Constant("f", 9007199254740992.0)));
        let mut tail = Terms::default();
        tail.push_block(Box::new(Constant("b", -9007199254740992.0)));
        tail.push_force(Box::new(Constant("g", 3.0)));
        terms.append(tail);
        assert_eq!(terms.names(), ["a", "f", "b", "g"]);
        let blocks: Vec<_> = terms.blocks().iter().map(|b| b.name()).collect();
        let forces: Vec<_> = terms.forces().iter().map(|f| f.name()).collect();
        assert_eq!((blocks, forces), (vec!["a", "b"], vec!["f", "g"]));
        let mut out = vec![Vector3::zeros(); 2];
        terms.add_rhs(&mut out);
        assert_eq!(out, vec![Vector3::new(3.0, 0.0, 0.0); 2]);
        assert!(!terms.is_empty() && Terms::default().is_empty());
    }

    #[test]
    fn rows_longer_than_a_chunk_get_each_pair_its_own_coefficient() {
        // Rows of up to 80 pairs (more than a chunk), the columns below 150:
        // shared prefixes for most rows, the last rows a list of their own.
        let (list, x, v) = chain(200, 40);
        let (rows, cols) = (0..190, 0..150);
        let keep = |i: usize, j: usize| j < 150 && (i < 150 || !j.is_multiple_of(3));
        let scale = |i: usize, j: usize, d: &Vector3<f64>| {
            AnisoScale::new((i + 2 * j) as f64 * d.norm_squared())
        };
        let by_chunks =
            |i: usize, columns: &[u32], chunk: &mut PairChunk, out: &mut RowValues<AnisoScale>| {
                assert!(columns.len() <= PAIR_CHUNK);
                for (&j, r2) in columns.iter().zip(chunk.r2()) {
                    out.push(AnisoScale::new((i + 2 * j as usize) as f64 * r2));
                }
            };
        let chunked = PairRows::build_by_chunks(
            rows.clone(),
            cols.clone(),
            &list,
            &x,
            keep,
            by_chunks,
            &mut StepArena::heap(),
        );
        let (own_list, own_scales) =
            list.select(rows.clone(), keep, |i, j| scale(i, j, &(x[i] - x[j])));
        assert!(own_list.row(50).len() > PAIR_CHUNK);
        let own = PairRows::from_shared(rows, cols, own_list, own_scales, Arc::clone(&x));
        assert_eq!(&*chunked.scales, &*own.scales);
        let (mut a, mut b) = (vec![Vector3::zeros(); 200], vec![Vector3::zeros(); 200]);
        chunked.add_product(&v, &mut a);
        own.add_product(&v, &mut b);
        assert_eq!(a, b);
    }

    #[test]
    fn rows_that_skip_a_first_pair_keep_a_list_of_their_own() {
        let (list, x, _) = chain(40, 4);
        let keep = |i: usize, j: usize| j < 30 && (i, j) != (10, 6);
        let unit = |_: usize, _: usize, _: &Vector3<f64>| AnisoScale::new(1.0);
        let rows = PairRows::build(0..30, 0..30, &list, &x, keep, unit, &mut StepArena::heap());
        assert!(!rows.shares_list());
        assert_eq!(rows.columns(10), &[7, 8, 9, 11, 12, 13, 14]);
    }

    /// The product's row of [`AnisoScale`] pairs in vector lanes is the
    /// sum of [`AnisoScale::apply`] over the pairs bit for bit, on this
    /// CPU's lanes and on the portable ones: rows of every length up to
    /// past a cache line of pairs, repeated columns, zero and negative
    /// scales, and a pair of a particle with itself (no force, no NaN).
    #[test]
    fn aniso_rows_in_vector_lanes_are_the_pair_terms_summed_in_order() {
        use rand::rngs::StdRng;
        use rand::{Rng, SeedableRng};
        let mut rng = StdRng::seed_from_u64(11);
        let n = 300;
        let mut random = |s: f64| {
            Vector3::new(
                rng.gen_range(-s..s),
                rng.gen_range(-s..s),
                rng.gen_range(-s..s),
            )
        };
        let positions: Vec<Vector3<f64>> = (0..n).map(|_| random(0.1)).collect();
        let v: Vec<Vector3<f64>> = (0..n).map(|_| random(3.0)).collect();
        let bits = |f: Vector3<f64>| f.map(f64::to_bits);
        let mut rng = StdRng::seed_from_u64(12);
        for len in 0..90 {
            let i = rng.gen_range(0..n);
            let mut columns: Vec<u32> = (0..len).map(|_| rng.gen_range(0..n as u32)).collect();
            if len > 3 {
                columns[2] = i as u32;
            }
            let scales: Vec<AnisoScale> = (0..len)
                .map(|k| match k % 7 {
                    0 => 0.0,
                    1 => -rng.gen_range(0.0..1e3),
                    _ => rng.gen_range(0.0..1e3),
                })
                .map(AnisoScale)
                .collect();
            let row = AnisoRow {
                xi: &positions[i],
                vi: &v[i],
                columns: &columns,
                scales: &scales,
                positions: &positions,
                v: &v,
            };
            let mut definition = Vector3::zeros();
            for (&j, a) in columns.iter().zip(&scales) {
                let j = j as usize;
                definition += a.apply(&(positions[i] - positions[j]), &(v[j] - v[i]));
            }
            let dispatched =
                AnisoScale::row_force(&positions[i], &v[i], &columns, &scales, &positions, &v);
            assert_eq!(bits(dispatched), bits(definition), "row of {len} pairs");
            assert_eq!(
                bits(row.sum::<crate::lanes::Components>()),
                bits(definition),
                "row of {len} pairs"
            );
        }
    }
}
