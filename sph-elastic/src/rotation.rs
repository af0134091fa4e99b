//! Rotation extraction for corotated elasticity (MODEL.md §3; Peer et al.
//! 2018 extract `R_i` from each particle's deformation gradient every step).
//!
//! The iterative method of Müller, Bender, Chentanez and Macklin 2016, "A
//! robust method to extract the rotational part of deformations": starting
//! from a guess `R` (last step's rotation), repeat
//! `ω = Σ_c (R_c × A_c) / (|Σ_c R_c · A_c| + 1e-9)`, `R ← exp(ω) R`
//! (columns `R_c`, `A_c`), until `|ω|` is tiny or the iteration budget is
//! spent. It converges to the rotation of the polar decomposition of `A`
//! (when `det A > 0`), never leaves the rotation group, and degrades
//! gracefully for degenerate `A` (a zero `A` leaves `R` unchanged).
//!
//! Rotations are kept as unit quaternions and renormalised after every
//! update, so warm starting over many steps does not drift off the group.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion};

/// Default iteration budget per step (warm started, so a few suffice).
pub const DEFAULT_ROTATION_ITERATIONS: usize = 10;

/// Stop once the correction angle is below this (radians).
pub const ROTATION_TOLERANCE: f64 = 1e-9;

/// Improve `rotation` towards the rotational part of `a` with at most
/// `max_iterations` steps of Müller et al. 2016. Returns the number of
/// steps taken. A non-finite `a` leaves `rotation` unchanged.
pub fn extract_rotation(
    a: &Matrix3<f64>,
    rotation: &mut UnitQuaternion<f64>,
    max_iterations: usize,
) -> usize {
    if !a.iter().all(|x| x.is_finite()) {
        return 0;
    }
    for iteration in 0..max_iterations {
        let r = rotation.to_rotation_matrix();
        let r = r.matrix();
        let mut cross = nalgebra::Vector3::zeros();
        let mut dot = 0.0;
        for c in 0..3 {
            let rc = r.column(c);
            let ac = a.column(c);
            cross += rc.cross(&ac);
            dot += rc.dot(&ac);
        }
        let omega = cross / (dot.abs() + 1e-9);
        let angle = omega.norm();
        if angle.is_nan() || angle < ROTATION_TOLERANCE {
            return iteration;
        }
        // `exp(ω)` to first order, `(1, ω/2)` normalised: the same fixed
        // point (`ω = 0`) and the same convergence near it, without the
        // sine and cosine (the extraction runs for every solid every step).
        let step = Quaternion::from_parts(1.0, omega * 0.5);
        *rotation = UnitQuaternion::new_normalize(step * rotation.into_inner());
    }
    max_iterations
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};

    fn angle_between(a: &UnitQuaternion<f64>, b: &Matrix3<f64>) -> f64 {
        let b = UnitQuaternion::from_matrix(b);
        a.angle_to(&b)
    }

    #[test]
    fn recovers_the_rotation_of_a_stretched_rotation() {
        let q = Rotation3::from_scaled_axis(Vector3::new(0.4, -1.1, 0.7));
        // A symmetric positive definite stretch.
        let s = Matrix3::new(1.3, 0.2, -0.1, 0.2, 0.8, 0.15, -0.1, 0.15, 1.1);
        assert!(s.symmetric_eigenvalues().iter().all(|&e| e > 0.0));
        let a = q.matrix() * s;
        let mut r = UnitQuaternion::identity();
        let steps = extract_rotation(&a, &mut r, 200);
        assert!(steps < 200, "did not converge");
        assert!(
            angle_between(&r, q.matrix()) < 1e-8,
            "angle {}",
            angle_between(&r, q.matrix())
        );
        // R is a rotation: Rᵀ A is symmetric.
        let rs = r.to_rotation_matrix().matrix().transpose() * a;
        assert!((rs - rs.transpose()).norm() < 1e-7 * rs.norm());
    }

    #[test]
    fn warm_start_converges_in_few_steps() {
        let q = Rotation3::from_scaled_axis(Vector3::new(0.1, 0.2, -0.3));
        let a = q.matrix() * 1.7;
        let mut r = UnitQuaternion::from_scaled_axis(Vector3::new(0.1, 0.2, -0.29));
        extract_rotation(&a, &mut r, DEFAULT_ROTATION_ITERATIONS);
        assert!(angle_between(&r, q.matrix()) < 1e-5);
    }

    #[test]
    fn degenerate_input_keeps_the_guess() {
        let guess = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, 0.0, 0.1));
        let mut r = guess;
        assert_eq!(extract_rotation(&Matrix3::zeros(), &mut r, 10), 0);
        assert_eq!(r, guess);
        let mut nan = Matrix3::identity();
        nan[(0, 1)] = f64::NAN;
        assert_eq!(extract_rotation(&nan, &mut r, 10), 0);
        assert_eq!(r, guess);
    }
}
