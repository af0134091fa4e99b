//! The non-pressure solve of Eq. 5 by a matrix-free preconditioned conjugate
//! gradient (ours, fused and parallel; faer's as the cross-check), in change
//! form so that the stopping test measures the forces.
//!
//! With `v* = v + δ`, `(M - Δt A) v* = M v + Δt b` becomes
//! `(M - Δt A) δ = Δt (A v + b)`: the right-hand side is the force part of the
//! system, and the relative test `‖r‖ ≤ tol ‖rhs‖` is exactly the honest
//! measure `‖r‖ / ‖Δt (A v + b)‖` of docs/model.md §3. The measure of the
//! reference implementation, `‖r‖ / ‖M v + Δt b‖`, is reported beside it.

use crate::operator::SystemOperator;
use crate::precond::{ForceDiagonal, Preconditioner, PreconditionerKind, SymmetricBlock};
use crate::rigid_bodies::{CoarseCorrection, RigidBodies};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use rayon::prelude::*;
use sph_core::arena::StepArena;
use sph_core::reduce::{add_partials, sum_by, CHUNK};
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
    pub engine: CgEngine,
}

impl Default for CgSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-4,
            max_iterations: 100,
            velocity_floor: 1e-9,
            preconditioner: PreconditionerKind::default(),
            engine: CgEngine::default(),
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

/// Which implementation runs the conjugate gradient.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CgEngine {
    /// This crate's preconditioned CG on slot vectors: every vector update
    /// fused with the dot products that follow it, in parallel, with
    /// deterministic chunked sums; one operator product per iteration.
    #[default]
    Fused,
    /// faer's `matrix_free::conjugate_gradient` through `LinOp`: kept as the
    /// independent implementation the fused one is checked against.
    #[cfg(feature = "cross-check")]
    Faer,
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
    let mut fresh = ForceDiagonal::default();
    let mut residual = rhs.to_vec();
    let mut buffer = MemBuffer::new(solve_scratch(op));
    solve_change_with(
        op,
        &mut residual,
        delta,
        momentum_rhs_norm,
        settings,
        &mut fresh,
        1,
        None,
        MemStack::new(&mut buffer),
    )
}

/// The scratch [`solve_change_with`] takes from its stack for `op`: the
/// preconditioner's full blocks while they are summed
/// ([`ForceDiagonal::scratch`]); then the preconditioner's inverse blocks,
/// and above them two slot vectors (the product and the search direction)
/// and the product's own ([`SystemOperator::product_scratch`]).
pub fn solve_scratch(op: &SystemOperator) -> StackReq {
    StackReq::any_of(&[
        ForceDiagonal::scratch(op),
        StackReq::new::<SymmetricBlock>(op.slots()).and(StackReq::any_of(&[
            CoarseCorrection::scratch(op),
            StackReq::new::<Vector3<f64>>(op.slots())
                .array(2)
                .and(op.product_scratch()),
        ])),
    ])
}

/// [`solve_change`] with the preconditioner built from `diagonal`, whose
/// blocks are refreshed after `refresh_every` solves (1: every solve), and
/// its vectors from `stack` ([`solve_scratch`]). With
/// [`PreconditionerKind::RigidBodies`] the rigid motions of `bodies` are
/// solved exactly besides (faer's CG, the cross-check, uses the
/// block-Jacobi part alone). The right-hand side is overwritten: the CG's
/// residual starts in its place.
#[allow(clippy::too_many_arguments)]
pub fn solve_change_with(
    op: &SystemOperator,
    rhs: &mut [Vector3<f64>],
    delta: &mut [Vector3<f64>],
    momentum_rhs_norm: f64,
    settings: &CgSettings,
    diagonal: &mut ForceDiagonal,
    refresh_every: usize,
    bodies: Option<&RigidBodies>,
    stack: &mut MemStack,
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
    let blocks = diagonal.for_solve(op, refresh_every, stack);
    let mut arena = StepArena::new(stack);
    let precond = Preconditioner::for_operator(settings.preconditioner, op, blocks, &mut arena);
    let stack = arena.rest();
    let coarse = bodies
        .filter(|b| settings.preconditioner == PreconditionerKind::RigidBodies && !b.is_empty())
        .map(|b| CoarseCorrection::new(op, b, stack));
    let stop = floor.max(settings.tolerance * rhs_norm);
    let outcome = match settings.engine {
        CgEngine::Fused => fused_pcg(
            op,
            &precond,
            coarse.as_ref(),
            rhs,
            delta,
            stop,
            settings.max_iterations,
            stack,
        ),
        #[cfg(feature = "cross-check")]
        CgEngine::Faer => faer_pcg(op, &precond, rhs, delta, settings, floor),
    }
    .ok_or(CgFailure::NotPositiveDefinite {
        iterations_allowed: settings.max_iterations,
    })?;
    let reference = momentum_rhs_norm.max(f64::MIN_POSITIVE);
    Ok(CgReport {
        iterations: outcome.iterations,
        force_residual: outcome.residual / rhs_norm,
        momentum_residual: outcome.residual / reference,
        hit_limit: !outcome.converged,
    })
}

/// Where a CG run ended.
struct CgOutcome {
    iterations: usize,
    /// `‖r‖` of the (recursively updated) residual.
    residual: f64,
    converged: bool,
}

/// Preconditioned CG (Hestenes-Stiefel with `P⁻¹` = the block-Jacobi
/// inverse `B⁻¹`, plus `Z G⁻¹ Zᵀ` with a `coarse` correction) until
/// `‖r‖ ≤ stop` or `max_iterations` products. Per iteration: one product
/// (its last pass also sums `p·Ap`), one fused pass updating `δ`, `r` with
/// `r·r` and `r·B⁻¹r`, one pass for `p = B⁻¹r + β p`; the coarse part adds
/// `(Zᵀ r)·c` to `r·z` and `Z c` to `p` (`c = G⁻¹ Zᵀ r`). None when a
/// search direction has `p·Ap ≤ 0` (not positive definite).
fn fused_pcg(
    op: &SystemOperator,
    precond: &Preconditioner,
    coarse: Option<&CoarseCorrection>,
    rhs: &mut [Vector3<f64>],
    delta: &mut [Vector3<f64>],
    stop: f64,
    max_iterations: usize,
    stack: &mut MemStack,
) -> Option<CgOutcome> {
    let slots = rhs.len();
    let inverse = precond.inverse();
    let (mut product, stack) = stack.make_with(slots, |_| Vector3::zeros());
    // r = rhs - op δ (no product for a zero start), in the right-hand side's place.
    let residual = rhs;
    if delta.par_iter().any(|d| *d != Vector3::zeros()) {
        op.apply_slots_dot(delta, &mut product, stack);
        residual
            .par_iter_mut()
            .zip(product.par_iter())
            .for_each(|(r, a)| *r -= a);
    }
    // z = P⁻¹ r is not stored: the passes that need it apply P⁻¹ to r
    // again (one slot's block read instead of a vector's, and one vector
    // less held while the CG runs, the step's memory peak).
    let (mut direction, stack) = stack.make_with(slots, |_| Vector3::zeros());
    let partials: Vec<[f64; 2]> = direction
        .par_chunks_mut(CHUNK)
        .zip(residual.par_chunks(CHUNK))
        .zip(inverse.par_chunks(CHUNK))
        .map(|((z, r), p)| {
            let mut sums = [0.0; 2];
            for ((z, r), p) in z.iter_mut().zip(r).zip(p) {
                *z = p.apply(r);
                sums[0] += r.norm_squared();
                sums[1] += r.dot(z);
            }
            sums
        })
        .collect();
    let [mut rr, mut rz] = add_partials(&partials);
    if let Some(coarse) = coarse {
        let (c, share) = coarse.solve(residual);
        rz += share;
        coarse.add_prolonged(&c, &mut direction);
    }
    let mut iterations = 0;
    while rr.sqrt() > stop && iterations < max_iterations {
        let curvature = op.apply_slots_dot(&direction, &mut product, stack);
        if !(curvature > 0.0 && curvature.is_finite()) {
            return None;
        }
        let alpha = rz / curvature;
        let partials: Vec<[f64; 2]> = delta
            .par_chunks_mut(CHUNK)
            .zip(residual.par_chunks_mut(CHUNK))
            .zip(direction.par_chunks(CHUNK))
            .zip(product.par_chunks(CHUNK))
            .zip(inverse.par_chunks(CHUNK))
            .map(|((((d, r), p), ap), inv)| {
                let mut sums = [0.0; 2];
                for k in 0..d.len() {
                    d[k] += p[k] * alpha;
                    r[k] -= ap[k] * alpha;
                    let z = inv[k].apply(&r[k]);
                    sums[0] += r[k].norm_squared();
                    sums[1] += r[k].dot(&z);
                }
                sums
            })
            .collect();
        let [rr_next, mut rz_next] = add_partials(&partials);
        let correction = coarse.map(|coarse| {
            let (c, share) = coarse.solve(residual);
            rz_next += share;
            (coarse, c)
        });
        let beta = rz_next / rz;
        direction
            .par_iter_mut()
            .zip(residual.par_iter())
            .zip(inverse.par_iter())
            .for_each(|((p, r), inv)| *p = inv.apply(r) + *p * beta);
        if let Some((coarse, c)) = correction {
            coarse.add_prolonged(&c, &mut direction);
        }
        rr = rr_next;
        rz = rz_next;
        iterations += 1;
    }
    let residual = rr.sqrt();
    Some(CgOutcome {
        iterations,
        residual,
        converged: residual <= stop,
    })
}

/// The same solve by faer's CG (relative tolerance on `‖rhs‖`, absolute
/// `floor`).
#[cfg(feature = "cross-check")]
fn faer_pcg(
    op: &SystemOperator,
    precond: &Preconditioner,
    rhs: &[Vector3<f64>],
    delta: &mut [Vector3<f64>],
    settings: &CgSettings,
    floor: f64,
) -> Option<CgOutcome> {
    use crate::operator::{as_scalars, as_scalars_mut};
    use faer::matrix_free::conjugate_gradient::{
        conjugate_gradient, conjugate_gradient_scratch, CgError, CgParams,
    };
    use faer::matrix_free::InitialGuessStatus;
    use faer::{ColRef, MatMut, Par};
    let n = 3 * op.slots();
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
    let mut buffer = MemBuffer::new(conjugate_gradient_scratch(precond, op, 1, par));
    let stack = MemStack::new(&mut buffer);
    let rhs_col = ColRef::from_slice(as_scalars(rhs));
    let out = MatMut::from_column_major_slice_mut(as_scalars_mut(delta), n, 1);
    let result = conjugate_gradient(
        out,
        precond,
        op,
        rhs_col.as_mat(),
        params,
        |_| {},
        par,
        stack,
    );
    match result {
        Ok(info) => Some(CgOutcome {
            iterations: info.iter_count,
            residual: info.abs_residual,
            converged: true,
        }),
        Err(CgError::NoConvergence { abs_residual, .. }) => Some(CgOutcome {
            iterations: settings.max_iterations,
            residual: abs_residual,
            converged: false,
        }),
        Err(_) => None,
    }
}

/// Euclidean norm of a slot vector.
pub fn norm(v: &[Vector3<f64>]) -> f64 {
    sum_by(v, |x| x.norm_squared()).sqrt()
}
