//! The rigid motions of each free elastic body as the coarse space of the
//! non-pressure preconditioner (docs/model.md §3, "Solver").
//!
//! Elasticity resists every motion of a body but its six rigid ones (three
//! translations, three rotations), which it leaves almost free: a stiff
//! body's system `M - Δt A` then has a few small eigenvalues (those
//! motions, held by mass and drag alone) far below the many large ones of
//! its deformations. Block-Jacobi sees each particle alone and cannot tell
//! a rigid motion from a deformation, so the CG needs many iterations to
//! build one up from particle-sized corrections, the more the stiffer the
//! body and the more particles it has. The two-level preconditioner
//! `P⁻¹ = B⁻¹ + Z (Zᵀ S Z)⁻¹ Zᵀ` adds the exact solve on those motions:
//! `Z` holds, per body `b`, the columns `e_l` (translation) and
//! `e_l × (x_k - c_b)` (rotation about its centre `c_b`) on its particles'
//! slots and zero elsewhere, `S` is the system operator, and `Zᵀ S Z` is
//! one 6×6 block per body, from six products of `S` (one per motion, every
//! body at once: bodies share no pair of the operator's solid rows). The
//! sum of a symmetric positive definite `B⁻¹` and a semi-definite
//! correction is symmetric positive definite, as CG needs.

use crate::operator::SystemOperator;
use faer::dyn_stack::{MemStack, StackReq};
use nalgebra::{Matrix6, Vector6};
use rayon::prelude::*;
use sph_core::reduce::CHUNK;
use sph_core::Vector3;

/// Which slots belong to which free body, and their arms from its centre.
#[derive(Clone, Debug, Default)]
pub struct RigidBodies {
    /// The bodies' slots, body by body.
    slots: Vec<u32>,
    /// `x_k - c_b` per entry of `slots`.
    arms: Vec<Vector3<f64>>,
    /// Body `b`'s entries are `offsets[b]..offsets[b + 1]`.
    offsets: Vec<usize>,
}

/// Bodies smaller than this are left to block-Jacobi: their rigid motions
/// are a few particles' own.
const SMALLEST_BODY: usize = 8;

impl RigidBodies {
    /// The free bodies among the dynamic slots `first_solid..`: the
    /// particles of each `object`, unless one of them is `excluded` (fixed,
    /// or outside the system being solved: a body held at one particle has
    /// no free rigid motion). Each body's centre is its particles' mean
    /// position.
    pub fn new(
        position: &[Vector3<f64>],
        object: &[u32],
        first_solid: usize,
        excluded: &[bool],
    ) -> Self {
        let mut members: Vec<(u32, u32)> = (first_solid..position.len())
            .map(|k| (object[k], k as u32))
            .collect();
        members.sort_unstable();
        let mut bodies = RigidBodies {
            offsets: vec![0],
            ..Default::default()
        };
        for group in members.chunk_by(|a, b| a.0 == b.0) {
            let slots = group.iter().map(|&(_, k)| k as usize);
            if group.len() < SMALLEST_BODY || slots.clone().any(|k| excluded[k]) {
                continue;
            }
            let centre =
                slots.clone().map(|k| position[k]).sum::<Vector3<f64>>() / group.len() as f64;
            for k in slots {
                bodies.slots.push(k as u32);
                bodies.arms.push(position[k] - centre);
            }
            bodies.offsets.push(bodies.slots.len());
        }
        bodies
    }

    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `Zᵀ r` per body: `[Σ_k r_k, Σ_k (x_k - c_b) × r_k]`.
    pub fn restrict(&self, r: &[Vector3<f64>]) -> Vec<Vector6<f64>> {
        (0..self.len())
            .map(|b| {
                let range = self.offsets[b]..self.offsets[b + 1];
                let partials: Vec<Vector6<f64>> = self.slots[range.clone()]
                    .par_chunks(CHUNK)
                    .zip(self.arms[range].par_chunks(CHUNK))
                    .map(|(slots, arms)| {
                        let (mut force, mut torque) = (Vector3::zeros(), Vector3::zeros());
                        for (&k, arm) in slots.iter().zip(arms) {
                            let rk = r[k as usize];
                            force += rk;
                            torque += arm.cross(&rk);
                        }
                        stack_motion(&force, &torque)
                    })
                    .collect();
                partials.iter().sum()
            })
            .collect()
    }

    /// `out += Z c`: body `b`'s translation `c_b[0..3]` and rotation
    /// `c_b[3..6]` at its slots, `t + ω × (x_k - c_b)`.
    pub fn add_prolonged(&self, c: &[Vector6<f64>], out: &mut [Vector3<f64>]) {
        for (b, motion) in c.iter().enumerate() {
            let t = motion.fixed_rows::<3>(0).into_owned();
            let omega = motion.fixed_rows::<3>(3).into_owned();
            let range = self.offsets[b]..self.offsets[b + 1];
            for (&k, arm) in self.slots[range.clone()].iter().zip(&self.arms[range]) {
                out[k as usize] += t + omega.cross(arm);
            }
        }
    }

    /// `Z e_l` summed over the bodies into `out` (zero elsewhere): the
    /// motion `l` (0-2 translation along axis `l`, 3-5 rotation about
    /// axis `l - 3`) of every body at once.
    fn motion(&self, l: usize, out: &mut [Vector3<f64>]) {
        out.par_iter_mut().for_each(|o| *o = Vector3::zeros());
        let axis = Vector3::from_fn(|i, _| if i == l % 3 { 1.0 } else { 0.0 });
        for (&k, arm) in self.slots.iter().zip(&self.arms) {
            out[k as usize] = if l < 3 { axis } else { axis.cross(arm) };
        }
    }
}

fn stack_motion(force: &Vector3<f64>, torque: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(force.x, force.y, force.z, torque.x, torque.y, torque.z)
}

/// The coarse part `Z (Zᵀ S Z)⁻¹ Zᵀ` of the preconditioner.
#[derive(Clone, Debug)]
pub struct CoarseCorrection<'a> {
    bodies: &'a RigidBodies,
    /// `(Zᵀ S Z)⁻¹` per body (zero for a body whose block is not positive
    /// definite: it is left to block-Jacobi).
    inverse: Vec<Matrix6<f64>>,
}

impl<'a> CoarseCorrection<'a> {
    /// The scratch [`CoarseCorrection::new`] takes from its stack for `op`:
    /// a motion, its product and the product's own.
    pub fn scratch(op: &SystemOperator) -> StackReq {
        StackReq::new::<Vector3<f64>>(op.slots())
            .array(2)
            .and(op.product_scratch())
    }

    /// `Zᵀ S Z` of `op` over `bodies` by six products, inverted per body.
    pub fn new(op: &SystemOperator, bodies: &'a RigidBodies, stack: &mut MemStack) -> Self {
        let slots = op.slots();
        let (mut motion, stack) = stack.make_with(slots, |_| Vector3::zeros());
        let (mut product, stack) = stack.make_with(slots, |_| Vector3::zeros());
        let mut blocks = vec![Matrix6::zeros(); bodies.len()];
        for l in 0..6 {
            bodies.motion(l, &mut motion);
            op.apply_slots_dot(&motion, &mut product, stack);
            for (block, column) in blocks.iter_mut().zip(bodies.restrict(&product)) {
                block.set_column(l, &column);
            }
        }
        let inverse = blocks
            .iter()
            .map(|g| {
                // Exactly symmetric, as Zᵀ S Z of a symmetric S is.
                let g = (g + g.transpose()) * 0.5;
                g.cholesky().map_or_else(Matrix6::zeros, |c| c.inverse())
            })
            .collect();
        Self { bodies, inverse }
    }

    /// `c = (Zᵀ S Z)⁻¹ Zᵀ r` per body, and `(Zᵀ r)·c`, the correction's
    /// share of `r·P⁻¹ r`.
    pub fn solve(&self, r: &[Vector3<f64>]) -> (Vec<Vector6<f64>>, f64) {
        let restricted = self.bodies.restrict(r);
        let c: Vec<Vector6<f64>> = restricted
            .iter()
            .zip(&self.inverse)
            .map(|(zr, g)| g * zr)
            .collect();
        let share = restricted.iter().zip(&c).map(|(a, b)| a.dot(b)).sum();
        (c, share)
    }

    /// `out += Z c`.
    pub fn add_prolonged(&self, c: &[Vector6<f64>], out: &mut [Vector3<f64>]) {
        self.bodies.add_prolonged(c, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two bodies of a few particles and one body held at a particle.
    fn bodies() -> (Vec<Vector3<f64>>, RigidBodies) {
        let position: Vec<Vector3<f64>> = (0..40)
            .map(|k| Vector3::new((k % 4) as f64, ((k / 4) % 3) as f64 * 0.5, (k / 12) as f64))
            .collect();
        // Slots 0..4 fluid; objects 7 (4..20), 3 (20..32), 9 (32..40).
        let object: Vec<u32> = (0..40)
            .map(|k| match k {
                0..=3 => 0,
                4..=19 => 7,
                20..=31 => 3,
                _ => 9,
            })
            .collect();
        let mut excluded = vec![false; 40];
        excluded[35] = true;
        let bodies = RigidBodies::new(&position, &object, 4, &excluded);
        (position, bodies)
    }

    #[test]
    fn free_bodies_are_found_and_a_held_one_is_not() {
        let (_, bodies) = bodies();
        assert_eq!(bodies.len(), 2);
        assert!(bodies.slots.iter().all(|&k| (4..32).contains(&k)));
        // Each body's arms sum to zero: the centre is their mean.
        for b in 0..bodies.len() {
            let range = bodies.offsets[b]..bodies.offsets[b + 1];
            let sum: Vector3<f64> = bodies.arms[range].iter().sum();
            assert!(sum.norm() < 1e-12);
        }
    }

    /// `Zᵀ` and `Z` are each other's transposes: `(Zᵀ r)·c = r·(Z c)`.
    #[test]
    fn restriction_is_the_transpose_of_prolongation() {
        let (position, bodies) = bodies();
        let r: Vec<Vector3<f64>> = position
            .iter()
            .enumerate()
            .map(|(k, x)| Vector3::new(x.y - 0.3 * k as f64, x.z * x.x, 1.0 + (k % 5) as f64))
            .collect();
        let c = vec![
            Vector6::new(0.3, -1.0, 2.0, 0.7, 0.1, -0.4),
            Vector6::new(-2.0, 0.5, 0.25, -0.3, 1.5, 0.9),
        ];
        let mut zc = vec![Vector3::zeros(); r.len()];
        bodies.add_prolonged(&c, &mut zc);
        let left: f64 = bodies
            .restrict(&r)
            .iter()
            .zip(&c)
            .map(|(a, b)| a.dot(b))
            .sum();
        let right: f64 = r.iter().zip(&zc).map(|(a, b)| a.dot(b)).sum();
        assert!(
            (left - right).abs() < 1e-10 * left.abs().max(1.0),
            "{left} vs {right}"
        );
        // Z e_l is the motion the prolongation of the unit vector gives.
        for l in 0..6 {
            let mut motion = vec![Vector3::zeros(); r.len()];
            bodies.motion(l, &mut motion);
            let mut unit = vec![Vector6::zeros(); 2];
            unit[0][l] = 1.0;
            unit[1][l] = 1.0;
            let mut prolonged = vec![Vector3::zeros(); r.len()];
            bodies.add_prolonged(&unit, &mut prolonged);
            assert_eq!(motion, prolonged);
        }
    }
}
