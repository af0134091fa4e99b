//! The block operator trait (MODEL.md §3, Eq. 5) and the symmetric pair
//! coupling that viscosity, drag and capillary blocks are built from.
//!
//! The non-pressure system is `(M - Δt A) v* = M v + Δt b` with
//! `A = Σ_blocks A_block` and `b = Σ_blocks b_block`. A block knows its rows
//! and columns in the global unknown vector ([`DofLayout`]) and provides its
//! product, its right-hand side, its 3×3 diagonal (for preconditioning) and
//! its entries (to assemble the same operator as a sparse matrix in tests).

use crate::neighbors::NeighborList;
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

/// Layout of the unknown velocities: all fluid particles, then all solid
/// particles. Fixed solid particles keep their slot; the solver removes their
/// rows and columns (MODEL.md §3).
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

    /// `out += A_block · v` (both indexed by [`DofLayout`] slot).
    fn add_product(&self, v: &[Vector3<f64>], out: &mut [Vector3<f64>]);

    /// `out += b_block`: forces from known state (zero for viscosity).
    fn add_rhs(&self, _out: &mut [Vector3<f64>]) {}

    /// `out[i] += (A_block)_ii`, the 3×3 diagonal block of row `i`.
    fn add_diagonal(&self, out: &mut [Matrix3<f64>]);

    /// Append every non-zero 3×3 entry of `A_block`.
    fn add_entries(&self, out: &mut Vec<BlockEntry>);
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
    pub fn sum_matrix<'a>(
        coefficients: impl IntoIterator<Item = &'a PairCoefficient>,
    ) -> Matrix3<f64> {
        let mut iso = 0.0;
        let mut outer = [0.0; 6];
        for k in coefficients {
            let x = k.x * k.aniso;
            iso += k.iso;
            outer[0] += x[0] * k.x[0];
            outer[1] += x[0] * k.x[1];
            outer[2] += x[0] * k.x[2];
            outer[3] += x[1] * k.x[1];
            outer[4] += x[1] * k.x[2];
            outer[5] += x[2] * k.x[2];
        }
        symmetric_matrix(&outer) + Matrix3::identity() * iso
    }
}

/// The symmetric matrix of the entries `[xx, xy, xz, yy, yz, zz]`.
#[inline]
pub fn symmetric_matrix(e: &[f64; 6]) -> Matrix3<f64> {
    Matrix3::new(e[0], e[1], e[2], e[1], e[3], e[4], e[2], e[4], e[5])
}

/// Rows of a pair coupling: row `i` (a particle of the row set) feels
/// `f_i = Σ_j K_ij (v_j - v_i)` from each column particle `j` in its list.
///
/// The coefficients are computed once per step per pair; the product, the
/// diagonal and the entries all read the same numbers, so they cannot drift
/// apart. A coupling between two different sets (fluid-solid) is stored
/// once per direction from the same per-pair values ([`PairRows::transposed`]),
/// so the assembled operator is exactly symmetric and momentum-conserving.
#[derive(Clone, Debug, Default)]
pub struct PairRows {
    /// Slot of this set's first particle in the global unknowns.
    pub row_offset: usize,
    /// Slot of the column set's first particle.
    pub col_offset: usize,
    pub list: NeighborList,
    /// One coefficient per pair of `list`.
    pub coefficients: Vec<PairCoefficient>,
}

impl PairRows {
    /// The rows `rows` of `list` (slots `rows` of the unknowns; columns from
    /// `col_offset`), keeping the pairs `(i, j)` for which `coefficient(i, j)`
    /// is `Some`: filter and coefficients in one pass ([`NeighborList::filter_map`]).
    pub fn build(
        rows: std::ops::Range<usize>,
        col_offset: usize,
        list: &NeighborList,
        coefficient: impl Fn(usize, usize) -> Option<PairCoefficient> + Sync,
    ) -> Self {
        let row_offset = rows.start;
        let (list, coefficients) = list.filter_map(rows, coefficient);
        Self {
            row_offset,
            col_offset,
            list,
            coefficients,
        }
    }

    /// The same pairs seen from the column set (`cols` particles): row `j`
    /// holds `K_ji = K_ij` for every `i` that had `j`.
    pub fn transposed(&self, cols: usize) -> Self {
        let (list, source) = self.list.transpose(cols);
        let coefficients = source
            .iter()
            .map(|&p| self.coefficients[p as usize])
            .collect();
        Self {
            row_offset: self.col_offset,
            col_offset: self.row_offset,
            list,
            coefficients,
        }
    }

    pub fn rows(&self) -> usize {
        self.list.rows()
    }

    /// `out_i += Σ_j K_ij (v_j - v_i)` for this set's rows.
    pub fn add_product(&self, v: &[Vector3<f64>], out: &mut [Vector3<f64>]) {
        let rows = &mut out[self.row_offset..self.row_offset + self.rows()];
        rows.par_iter_mut().enumerate().for_each(|(i, out_i)| {
            let vi = v[self.row_offset + i];
            let start = self.list.row_start(i);
            let mut f = Vector3::zeros();
            for (k, &j) in self.list.row(i).iter().enumerate() {
                f += self.coefficients[start + k].apply(&(v[self.col_offset + j as usize] - vi));
            }
            *out_i += f;
        });
    }

    /// `out_i += -Σ_j K_ij`.
    pub fn add_diagonal(&self, out: &mut [Matrix3<f64>]) {
        let rows = &mut out[self.row_offset..self.row_offset + self.rows()];
        rows.par_iter_mut().enumerate().for_each(|(i, d)| {
            let row = &self.coefficients[self.list.row_start(i)..self.list.row_start(i + 1)];
            *d -= PairCoefficient::sum_matrix(row);
        });
    }

    /// Entries `(i,i) -= K_ij`, `(i,j) += K_ij`.
    pub fn add_entries(&self, out: &mut Vec<BlockEntry>) {
        for i in 0..self.rows() {
            let start = self.list.row_start(i);
            let row = self.row_offset + i;
            for (k, &j) in self.list.row(i).iter().enumerate() {
                let m = self.coefficients[start + k].matrix();
                out.push(BlockEntry {
                    row,
                    col: row,
                    value: -m,
                });
                out.push(BlockEntry {
                    row,
                    col: self.col_offset + j as usize,
                    value: m,
                });
            }
        }
    }

    pub fn memory_bytes(&self) -> usize {
        self.list.memory_bytes()
            + self.coefficients.capacity() * std::mem::size_of::<PairCoefficient>()
    }
}
