//! Cubic spline kernel (docs/model.md §1).

use crate::lanes::in_vector_lanes;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// The 3D cubic spline kernel with support radius `h` (`h = 4 r`, docs/model.md §1).
///
/// `W = k(6q³ - 6q² + 1)` for `q ≤ ½`, `W = 2k(1-q)³` for `½ < q ≤ 1`, else 0,
/// with `q = |x|/h` and `k = 8/(π h³)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubicKernel {
    h: f64,
    inv_h: f64,
    k: f64,
    /// `6k/h`: the gradient's prefactor, `∇W = (6k/h) w'(q) x/|x|`.
    l: f64,
}

impl CubicKernel {
    /// Kernel with support radius `h`.
    pub fn new(h: f64) -> Self {
        assert!(
            h > 0.0 && h.is_finite(),
            "kernel support radius must be positive"
        );
        let k = 8.0 / (PI * h * h * h);
        Self {
            h,
            inv_h: 1.0 / h,
            k,
            l: 6.0 * k / h,
        }
    }

    /// Kernel for particles of radius `r` (`h = 4 r`).
    pub fn for_particle_radius(r: f64) -> Self {
        Self::new(4.0 * r)
    }

    /// Support radius.
    #[inline]
    pub fn h(&self) -> f64 {
        self.h
    }

    /// `W(0)`.
    #[inline]
    pub fn w0(&self) -> f64 {
        self.k
    }

    /// `W(r)` for a distance `r ≥ 0`. Both pieces are computed and one is
    /// selected, without a branch: whether a pair lies within `h/2`
    /// follows no pattern a branch predictor could learn, and a loop of
    /// selects runs in vector lanes ([`Self::w_and_grad_scales`]).
    #[inline(always)]
    pub fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        let a = 1.0 - q;
        let inner = self.k * (6.0 * q * q * (q - 1.0) + 1.0);
        let outer = 2.0 * self.k * a * a * a;
        if q <= 0.5 {
            inner
        } else if q <= 1.0 {
            outer
        } else {
            0.0
        }
    }

    /// `W(x)`.
    #[inline]
    pub fn w_vec(&self, x: &Vector3<f64>) -> f64 {
        self.w(x.norm())
    }

    /// `∇W(x)`; zero at `x = 0` and outside the support.
    #[inline]
    pub fn grad(&self, x: &Vector3<f64>) -> Vector3<f64> {
        let r2 = x.norm_squared();
        self.grad_at(x, r2, r2.sqrt())
    }

    /// `(W(x), ∇W(x))` from one square root, bitwise equal to
    /// [`Self::w_vec`] and [`Self::grad`].
    #[inline]
    pub fn w_and_grad(&self, x: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let r2 = x.norm_squared();
        let r = r2.sqrt();
        (self.w(r), x * self.grad_scale_at(r2, r))
    }

    /// `(W(x), c)` with `∇W(x) = c x` (`c = W'(r)/r`; zero at `x = 0` and
    /// outside the support), from one square root: `x * c` is bitwise
    /// [`Self::grad`]`(x)`. A pair's gradient kept as the scalar `c` costs a
    /// third of the vector's memory.
    #[inline]
    pub fn w_and_grad_scale(&self, x: &Vector3<f64>) -> (f64, f64) {
        let r2 = x.norm_squared();
        let r = r2.sqrt();
        (self.w(r), self.grad_scale_at(r2, r))
    }

    /// `∇W(x)` given `r2 = |x|²` and `r = √r2`.
    #[inline]
    fn grad_at(&self, x: &Vector3<f64>, r2: f64, r: f64) -> Vector3<f64> {
        x * self.grad_scale_at(r2, r)
    }

    /// `W'(r)/r` given `r2 = r²`: zero at `r = 0` and outside the support
    /// (selected, without a branch, as in [`Self::w`]).
    #[inline(always)]
    fn grad_scale_at(&self, r2: f64, r: f64) -> f64 {
        let c = self.grad_factor(r) / r;
        if self.outside(r2) {
            0.0
        } else {
            c
        }
    }

    /// Whether a pair at squared distance `r2` has no gradient: at `r = 0`
    /// (a particle and itself) or outside the support.
    #[inline(always)]
    fn outside(&self, r2: f64) -> bool {
        r2 <= 1e-24 * self.h * self.h || r2 > self.h * self.h
    }

    /// `w[k] = W(r_k)` and `c[k] = W'(r_k)/r_k` at the squared distances
    /// `r2[k]`: [`Self::w_and_grad_scale`] bit for bit, four pairs at a
    /// time where the CPU has AVX2 (two with the SSE2 every x86-64 has).
    /// A row's pairs walked a chunk at a time cost a fraction of one at a
    /// time, whose square root and division are most of a pair's work.
    pub fn w_and_grad_scales(&self, r2: &[f64], w: &mut [f64], c: &mut [f64]) {
        assert!(r2.len() == w.len() && r2.len() == c.len());
        in_vector_lanes(|| self.w_and_grad_scales_lanes(r2, w, c));
    }

    /// The loop of [`Self::w_and_grad_scales`] ([`crate::lanes::in_vector_lanes`]).
    #[inline(always)]
    fn w_and_grad_scales_lanes(&self, r2: &[f64], w: &mut [f64], c: &mut [f64]) {
        for ((w, c), &r2) in w.iter_mut().zip(c.iter_mut()).zip(r2) {
            let r = r2.sqrt();
            *w = self.w(r);
            *c = self.grad_scale_at(r2, r);
        }
    }

    /// The weight `w ≥ 0` of the kernel form of Weiler et al. 2018 used by
    /// viscosity and drag (docs/model.md §3):
    /// `((v_i - v_j)·x_ij) / (|x_ij|² + 0.01h²) ∇W_ij = -w x_ij x_ijᵀ (v_i - v_j)`.
    #[inline]
    pub fn viscous_weight(&self, x: &Vector3<f64>) -> f64 {
        self.viscous_weight_at(x.norm_squared())
    }

    /// [`Self::viscous_weight`] at `r2 = |x|²`, its cut-offs selected
    /// without a branch as in [`Self::w`].
    #[inline(always)]
    fn viscous_weight_at(&self, r2: f64) -> f64 {
        let r = r2.sqrt();
        // One division per pair (this runs for every viscosity and drag pair).
        let w = -self.grad_factor(r) / (r * (r2 + 0.01 * self.h * self.h));
        if self.outside(r2) {
            0.0
        } else {
            w
        }
    }

    /// `weight[k] =` [`Self::viscous_weight`] at squared distance `r2[k]`,
    /// bit for bit, four pairs at a time where the CPU has AVX2 (two with
    /// the SSE2 every x86-64 has): a pair coupling's coefficients made a
    /// chunk of its row at a time cost a fraction of one pair at a time,
    /// whose square root and division are most of a pair's work.
    pub fn viscous_weights(&self, r2: &[f64], weight: &mut [f64]) {
        assert_eq!(r2.len(), weight.len());
        in_vector_lanes(|| self.viscous_weights_lanes(r2, weight));
    }

    /// The loop of [`Self::viscous_weights`] ([`crate::lanes::in_vector_lanes`]).
    #[inline(always)]
    fn viscous_weights_lanes(&self, r2: &[f64], weight: &mut [f64]) {
        for (w, &r2) in weight.iter_mut().zip(r2) {
            *w = self.viscous_weight_at(r2);
        }
    }

    /// `dW/dr` at distance `r` (non-positive), its pieces selected
    /// without a branch as in [`Self::w`].
    #[inline(always)]
    pub fn grad_factor(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        let a = 1.0 - q;
        let inner = self.l * q * (3.0 * q - 2.0);
        let outer = -self.l * a * a;
        if q <= 0.5 {
            inner
        } else if q <= 1.0 {
            outer
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn lattice(r: f64, h: f64) -> Vec<Vector3<f64>> {
        let d = 2.0 * r;
        let n = (h / d).ceil() as i32 + 1;
        let mut pts = Vec::new();
        for i in -n..=n {
            for j in -n..=n {
                for k in -n..=n {
                    pts.push(Vector3::new(i as f64, j as f64, k as f64) * d);
                }
            }
        }
        pts
    }

    #[test]
    fn normalisation_on_a_regular_lattice() {
        // Σ_j V⁰ W(x_i - x_j) = 1 within 1 % at the default sampling (V⁰ = (2r)³, h = 4r).
        let r = 0.01;
        let kernel = CubicKernel::for_particle_radius(r);
        let v0 = (2.0 * r).powi(3);
        let sum: f64 = lattice(r, kernel.h())
            .iter()
            .map(|x| v0 * kernel.w_vec(x))
            .sum();
        assert!((sum - 1.0).abs() < 0.01, "Σ V W = {sum}");
    }

    #[test]
    fn gradient_sums_to_zero_on_a_symmetric_lattice() {
        let r = 0.025;
        let kernel = CubicKernel::for_particle_radius(r);
        let sum: Vector3<f64> = lattice(r, kernel.h()).iter().map(|x| kernel.grad(x)).sum();
        assert!(sum.norm() < 1e-9 * kernel.w0() / kernel.h(), "Σ ∇W = {sum}");
    }

    #[test]
    fn integral_is_one() {
        // ∫ W dV = ∫ 4π r² W(r) dr = 1 (midpoint rule).
        let kernel = CubicKernel::new(0.7);
        let n = 20000;
        let dr = kernel.h() / n as f64;
        let total: f64 = (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                4.0 * PI * r * r * kernel.w(r) * dr
            })
            .sum();
        assert_relative_eq!(total, 1.0, epsilon = 1e-6);
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let kernel = CubicKernel::new(0.1);
        let eps = 1e-7;
        for x in [
            Vector3::new(0.01, 0.02, -0.015),
            Vector3::new(0.04, -0.03, 0.02),
            Vector3::new(-0.06, 0.05, 0.0),
            Vector3::new(0.0, 0.0, 0.049),
        ] {
            let g = kernel.grad(&x);
            for axis in 0..3 {
                let mut xp = x;
                let mut xm = x;
                xp[axis] += eps;
                xm[axis] -= eps;
                let fd = (kernel.w_vec(&xp) - kernel.w_vec(&xm)) / (2.0 * eps);
                assert_relative_eq!(
                    g[axis],
                    fd,
                    epsilon = 1e-5 * kernel.w0() / kernel.h(),
                    max_relative = 1e-5
                );
            }
        }
    }

    #[test]
    fn fused_value_and_gradient_are_bitwise_the_separate_ones() {
        let kernel = CubicKernel::new(0.1);
        for x in [
            Vector3::new(0.01, 0.02, -0.015),
            Vector3::new(0.04, -0.03, 0.02),
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.2, 0.0, 0.0),
        ] {
            assert_eq!(kernel.w_and_grad(&x), (kernel.w_vec(&x), kernel.grad(&x)));
            let (w, scale) = kernel.w_and_grad_scale(&x);
            assert_eq!((w, x * scale), (kernel.w_vec(&x), kernel.grad(&x)));
        }
    }

    #[test]
    fn viscous_weight_reproduces_the_kernel_form() {
        let kernel = CubicKernel::new(0.1);
        let x = Vector3::new(0.02, -0.03, 0.01);
        let dv = Vector3::new(0.3, 0.1, -0.7);
        let direct = kernel.grad(&x) * (dv.dot(&x) / (x.norm_squared() + 0.01 * 0.01));
        let via_weight = -(x * x.transpose()) * dv * kernel.viscous_weight(&x);
        assert_relative_eq!(direct, via_weight, max_relative = 1e-12);
        assert!(kernel.viscous_weight(&x) > 0.0);
    }

    #[test]
    fn continuous_at_half_support_and_zero_outside() {
        let kernel = CubicKernel::new(1.0);
        assert_relative_eq!(kernel.w(0.5 - 1e-12), kernel.w(0.5 + 1e-12), epsilon = 1e-9);
        assert_relative_eq!(
            kernel.grad_factor(0.5 - 1e-12),
            kernel.grad_factor(0.5 + 1e-12),
            epsilon = 1e-9
        );
        assert_eq!(kernel.w(1.0 + 1e-9), 0.0);
        assert_eq!(kernel.grad(&Vector3::new(1.1, 0.0, 0.0)), Vector3::zeros());
        assert_eq!(kernel.grad(&Vector3::zeros()), Vector3::zeros());
        assert_relative_eq!(kernel.w(0.0), kernel.w0());
    }

    /// The kernel written piece by piece with branches, as Eq. 1 of
    /// docs/model.md reads: `(W, c, w)` at squared distance `r2`.
    fn piecewise(kernel: &CubicKernel, r2: f64) -> (f64, f64, f64) {
        let (h, k) = (kernel.h(), kernel.w0());
        let l = 6.0 * k / h;
        let r = r2.sqrt();
        let q = r * (1.0 / h);
        let (w, slope) = if q <= 0.5 {
            (k * (6.0 * q * q * (q - 1.0) + 1.0), l * q * (3.0 * q - 2.0))
        } else if q <= 1.0 {
            let a = 1.0 - q;
            (2.0 * k * a * a * a, -l * a * a)
        } else {
            (0.0, 0.0)
        };
        if r2 <= 1e-24 * h * h || r2 > h * h {
            return (w, 0.0, 0.0);
        }
        (w, slope / r, -slope / (r * (r2 + 0.01 * h * h)))
    }

    #[test]
    fn batched_kernels_are_bitwise_the_piecewise_definition() {
        let kernel = CubicKernel::new(0.04);
        let h = kernel.h();
        // Spread over the support and past it, with the pieces' seams, the
        // support's edge and a particle and itself.
        let mut r2: Vec<f64> = (0..1000)
            .map(|k| {
                let r = 1.1 * h * ((k * 7919 % 1000) as f64 / 1000.0);
                r * r
            })
            .collect();
        let half = 0.5 * h;
        r2.extend([
            0.0,
            1e-30,
            half * half,
            h * h,
            h * h * (1.0 + 1e-15),
            4.0 * h * h,
        ]);
        let n = r2.len();
        let (mut w, mut c, mut v) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        kernel.w_and_grad_scales(&r2, &mut w, &mut c);
        kernel.viscous_weights(&r2, &mut v);
        for k in 0..n {
            let (pw, pc, pv) = piecewise(&kernel, r2[k]);
            assert_eq!((w[k], c[k], v[k]), (pw, pc, pv), "r2 = {}", r2[k]);
            let x = Vector3::new(r2[k].sqrt(), 0.0, 0.0);
            if x.norm_squared() == r2[k] {
                assert_eq!(kernel.w_and_grad_scale(&x), (pw, pc));
                assert_eq!(kernel.viscous_weight(&x), pv);
            }
        }
        // The portable lanes give the same as whatever this CPU dispatched to.
        let (mut w2, mut c2, mut v2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        kernel.w_and_grad_scales_lanes(&r2, &mut w2, &mut c2);
        kernel.viscous_weights_lanes(&r2, &mut v2);
        assert_eq!((w, c, v), (w2, c2, v2));
    }
}
