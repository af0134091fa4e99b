//! The same operator as the matrix-free [`SystemOperator`], assembled as a
//! faer sparse matrix from each block's entries: for tests on small systems
//! (product, symmetry, CG against a direct solve) and for debugging.

use crate::operator::SystemOperator;
use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Col, Side};
use sph_core::block::BlockEntry;
use sph_core::Vector3;
use std::collections::BTreeMap;

/// Assemble `M - Δt A` (fixed rows and columns handled as the operator does)
/// as a `3n × 3n` sparse matrix.
pub fn assemble(op: &SystemOperator) -> SparseColMat<usize, f64> {
    let mut entries: Vec<BlockEntry> = Vec::new();
    for b in op.blocks {
        b.add_entries(&mut entries);
    }
    let fixed = |k: usize| op.fixed.is_some_and(|f| f[k]);
    let mut sum: BTreeMap<(usize, usize), f64> = BTreeMap::new();
    for e in &entries {
        if fixed(e.row) || fixed(e.col) {
            continue;
        }
        for a in 0..3 {
            for b in 0..3 {
                let v = -op.dt * e.value[(a, b)];
                if v != 0.0 {
                    *sum.entry((3 * e.row + a, 3 * e.col + b)).or_insert(0.0) += v;
                }
            }
        }
    }
    for (k, m) in op.mass.iter().enumerate() {
        for a in 0..3 {
            *sum.entry((3 * k + a, 3 * k + a)).or_insert(0.0) += m;
        }
    }
    let triplets: Vec<Triplet<usize, usize, f64>> = sum
        .into_iter()
        .map(|((row, col), val)| Triplet { row, col, val })
        .collect();
    let n = 3 * op.slots();
    SparseColMat::try_new_from_triplets(n, n, &triplets)
        .expect("indices are in range by construction")
}

/// Product of an assembled matrix with a slot vector.
pub fn multiply(matrix: &SparseColMat<usize, f64>, x: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let xs = Col::from_fn(3 * x.len(), |r| x[r / 3][r % 3]);
    let y = matrix * &xs;
    (0..x.len())
        .map(|k| Vector3::new(y[3 * k], y[3 * k + 1], y[3 * k + 2]))
        .collect()
}

/// Solve the assembled system directly (sparse Cholesky, LU if that fails).
pub fn direct_solve(matrix: &SparseColMat<usize, f64>, rhs: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let b = Col::from_fn(3 * rhs.len(), |r| rhs[r / 3][r % 3]);
    let x = match matrix.sp_cholesky(Side::Lower) {
        Ok(llt) => llt.solve(&b),
        Err(_) => matrix
            .sp_lu()
            .expect("assembled system is singular")
            .solve(&b),
    };
    (0..rhs.len())
        .map(|k| Vector3::new(x[3 * k], x[3 * k + 1], x[3 * k + 2]))
        .collect()
}

/// Largest `|a_ij - a_ji|` relative to the largest entry.
pub fn asymmetry(matrix: &SparseColMat<usize, f64>) -> f64 {
    let dense = matrix.to_dense();
    let mut largest = 0.0f64;
    let mut diff = 0.0f64;
    for i in 0..dense.nrows() {
        for j in 0..dense.ncols() {
            largest = largest.max(dense[(i, j)].abs());
            diff = diff.max((dense[(i, j)] - dense[(j, i)]).abs());
        }
    }
    if largest > 0.0 {
        diff / largest
    } else {
        0.0
    }
}
