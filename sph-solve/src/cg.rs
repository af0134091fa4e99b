//! The non-pressure solve of Eq. 5 by faer's matrix-free conjugate gradient,
//! in change form so that the stopping test measures the forces.
//!
//! With `v* = v + δ`, `(M - Δt A) v* = M v + Δt b` becomes
//! `(M - Δt A) δ = Δt (A v + b)`: the right-hand side is the force part of the
//! system, and faer's relative test `‖r‖ ≤ tol ‖rhs‖` is exactly the honest
//! measure `‖r‖ / ‖Δt (A v + b)‖` of MODEL.md §3. The measure of the
//! reference implementation, `‖r‖ / ‖M v + Δt b‖`, is reported beside it.

use crate::operator::{as_scalars, as_scalars_mut, SystemOperator};
use crate::precond::{Preconditioner, PreconditionerKind};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::matrix_free::conjugate_gradient::{
    conjugate_gradient, conjugate_gradient_scratch, CgError, CgParams,
};
use faer::matrix_free::InitialGuessStatus;
use faer::{ColRef, MatMut, Par};
use rayon::prelude::*;
use sph_core::reduce::sum_by;
use sph_core::Vector3;

/// Stopping rule and start of the CG.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CgSettings {
    /// Relative tolerance on `‖r‖ / ‖Δt (A v + b)‖`.
    pub tolerance: f64,
    pub max_iterations: usize,
    /// Absolute floor on `‖r‖` per unit of `‖m‖₂`, in m/s: a velocity error
    /// below which a system counts as solved (a tank at rest stops at once).
    pub velocity_floor: f64,
    pub preconditioner: PreconditionerKind,
}

impl Default for CgSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-4,
            max_iterations: 100,
            velocity_floor: 1e-9,
            preconditioner: PreconditionerKind::default(),
        }
    }
}

/// Outcome of one non-pressure solve.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CgReport {
    pub iterations: usize,
    /// `‖r‖ / ‖Δt (A v + b)‖` (0 when the right-hand side vanishes).
    pub force_residual: f64,
    /// `‖r‖ / ‖M v + Δt b‖`, the reference implementation's measure.
    pub momentum_residual: f64,
    /// Stopped at `max_iterations` without reaching the tolerance.
    pub hit_limit: bool,
}

/// Why the non-pressure solve failed.
#[derive(Clone, Debug, PartialEq)]
pub enum CgFailure {
    /// The operator was found not to be positive definite.
    NotPositiveDefinite { iterations_allowed: usize },
}

impl std::fmt::Display for CgFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CgFailure::NotPositiveDefinite { .. } => {
                write!(
                    f,
                    "non-pressure CG: operator M - Δt A is not positive definite"
                )
            }
        }
    }
}

/// Solve `op δ = rhs` for `δ`, starting from the given `delta`.
/// `momentum_rhs_norm` is `‖M v + Δt b‖`, used only for the report.
pub fn solve_change(
    op: &SystemOperator,
    rhs: &[Vector3<f64>],
    delta: &mut [Vector3<f64>],
    momentum_rhs_norm: f64,
    settings: &CgSettings,
) -> Result<CgReport, CgFailure> {
    let n = 3 * op.slots();
    if n == 0 {
        return Ok(CgReport::default());
    }
    let rhs_norm = norm(rhs);
    let mass_norm = sum_by(op.mass, |m| 3.0 * m * m).sqrt();
    let floor = settings.velocity_floor * mass_norm;
    if rhs_norm <= floor {
        // Already solved: the forces are below the floor.
        delta.par_iter_mut().for_each(|d| *d = Vector3::zeros());
        return Ok(CgReport {
            iterations: 0,
            force_residual: 0.0,
            momentum_residual: 0.0,
            hit_limit: false,
        });
    }
    let precond = Preconditioner::new(settings.preconditioner, &op.diagonal());
    let params = CgParams {
        // Always `MaybeNonZero`: faer 0.24's CG leaves its residual
        // uninitialised when told the guess is zero (it only sets the norm),
        // so a zero guess would start from garbage. One extra product.
        initial_guess: InitialGuessStatus::MaybeNonZero,
        abs_tolerance: floor,
        rel_tolerance: settings.tolerance,
        max_iters: settings.max_iterations,
        ..Default::default()
    };
    let par = Par::Seq;
    let mut buffer = MemBuffer::new(conjugate_gradient_scratch(&precond, op, 1, par));
    let stack = MemStack::new(&mut buffer);
    let rhs_col = ColRef::from_slice(as_scalars(rhs));
    let out = MatMut::from_column_major_slice_mut(as_scalars_mut(delta), n, 1);
    let mut iterations = 0usize;
    let result = conjugate_gradient(
        out,
        &precond,
        op,
        rhs_col.as_mat(),
        params,
        |_| iterations += 1,
        par,
        stack,
    );
    let reference = momentum_rhs_norm.max(f64::MIN_POSITIVE);
    match result {
        Ok(info) => Ok(CgReport {
            iterations: info.iter_count,
            force_residual: info.abs_residual / rhs_norm,
            momentum_residual: info.abs_residual / reference,
            hit_limit: false,
        }),
        Err(CgError::NoConvergence { abs_residual, .. }) => Ok(CgReport {
            iterations: settings.max_iterations.max(iterations),
            force_residual: abs_residual / rhs_norm,
            momentum_residual: abs_residual / reference,
            hit_limit: true,
        }),
        Err(_) => Err(CgFailure::NotPositiveDefinite {
            iterations_allowed: settings.max_iterations,
        }),
    }
}

/// Euclidean norm of a slot vector.
pub fn norm(v: &[Vector3<f64>]) -> f64 {
    sum_by(v, |x| x.norm_squared()).sqrt()
}
