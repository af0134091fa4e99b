//! Pair sums over a row with one pair's three components in one vector
//! register.
//!
//! The CG's products and the pressure iterations are loops over a row's
//! pairs that read a column's vectors (position, velocity, acceleration),
//! combine them with the row particle's and add the result to the row's
//! sum. Component by component that is three loads, three subtractions and
//! three products per vector; with the three components in the lanes of a
//! 256-bit register (loaded from the `Vector3<f64>` arrays with a
//! three-lane mask: the fourth lane is neither read nor used) it is one of
//! each.
//!
//! A sum is written once, generic over [`Lanes`] ([`RowSum`]), and run by
//! [`row_sum`] in AVX2 registers where the CPU has them (checked at run
//! time), else one component at a time ([`Components`]). The two forms
//! agree bit for bit: the same products and sums in the same order, the
//! dot product as `(a₀b₀ + a₁b₁) + a₂b₂` and no fused multiply-adds, so a
//! result does not depend on the CPU it was computed on.
//!
//! What a sum does per pair must be in its loop or in `#[inline(always)]`
//! functions and methods it calls: a closure holding register arithmetic
//! is compiled apart from the loop, without AVX2, and called per pair
//! (hence `sph_core::reduce::Interleave`).
//!
//! The module also holds the run-time choice of AVX2 for the loops the
//! compiler vectorises by itself ([`in_vector_lanes`], the kernels of a
//! chunk of pairs, `crate::kernel`): the pair loops' one dispatch.
//!
//! Needs nalgebra's vectors alone.

use nalgebra::{Matrix3, Vector3};

/// A 3-vector's arithmetic, component-wise, as the row sums use it.
pub trait Lanes: Copy {
    fn zero() -> Self;
    fn load(v: &Vector3<f64>) -> Self;
    /// Column `c` of `m`.
    fn load_column(m: &Matrix3<f64>, c: usize) -> Self;
    fn add(self, other: Self) -> Self;
    fn sub(self, other: Self) -> Self;
    /// Component-wise product.
    fn mul(self, other: Self) -> Self;
    /// Every component times `s`.
    fn scale(self, s: f64) -> Self;
    /// `(a₀b₀ + a₁b₁) + a₂b₂`.
    fn dot(self, other: Self) -> f64;
    /// `(a₀ + a₁) + a₂`.
    fn sum(self) -> f64;
    fn to_vector(self) -> Vector3<f64>;
}

/// The portable form: one component at a time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Components(pub Vector3<f64>);

impl Lanes for Components {
    #[inline(always)]
    fn zero() -> Self {
        Components(Vector3::zeros())
    }

    #[inline(always)]
    fn load(v: &Vector3<f64>) -> Self {
        Components(*v)
    }

    #[inline(always)]
    fn load_column(m: &Matrix3<f64>, c: usize) -> Self {
        Components(m.column(c).into_owned())
    }

    #[inline(always)]
    fn add(self, other: Self) -> Self {
        Components(self.0 + other.0)
    }

    #[inline(always)]
    fn sub(self, other: Self) -> Self {
        Components(self.0 - other.0)
    }

    #[inline(always)]
    fn mul(self, other: Self) -> Self {
        Components(self.0.component_mul(&other.0))
    }

    #[inline(always)]
    fn scale(self, s: f64) -> Self {
        Components(self.0 * s)
    }

    #[inline(always)]
    fn dot(self, other: Self) -> f64 {
        let (a, b) = (self.0, other.0);
        (a.x * b.x + a.y * b.y) + a.z * b.z
    }

    #[inline(always)]
    fn sum(self) -> f64 {
        (self.0.x + self.0.y) + self.0.z
    }

    #[inline(always)]
    fn to_vector(self) -> Vector3<f64> {
        self.0
    }
}

/// A sum over a row's pairs, written once for both forms of [`Lanes`].
pub trait RowSum {
    type Output;

    /// The sum with the vectors in `L`. Implementations are
    /// `#[inline(always)]`, so that [`row_sum`] compiles them with AVX2.
    fn sum<L: Lanes>(&self) -> Self::Output;
}

/// `row.sum()` in AVX2 registers where the CPU has them, else on
/// [`Components`]; bit for bit the same either way.
#[inline]
pub fn row_sum<R: RowSum>(row: &R) -> R::Output {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, the one feature the function enables.
        return unsafe { avx2::row_sum(row) };
    }
    row.sum::<Components>()
}

/// Runs `lanes`, a loop over pairs for the compiler to vectorise,
/// compiled for AVX2 where the CPU has it (checked at run time; the check
/// is one cached load), else at the build's own target (SSE2 on x86-64).
/// Without fused multiply-adds either way, so the rounding is the same.
#[inline(always)]
pub(crate) fn in_vector_lanes(lanes: impl FnOnce()) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has the one feature the function enables.
        return unsafe { with_avx2(lanes) };
    }
    lanes()
}

/// `lanes` compiled for AVX2 (inlined here, so its loop is vectorised
/// with the feature).
///
/// # Safety
///
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn with_avx2(lanes: impl FnOnce()) {
    lanes()
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Lanes, RowSum};
    use nalgebra::{Matrix3, Vector3};
    use std::arch::x86_64::*;

    /// A vector's components in lanes 0-2 of an AVX register (lane 3 is
    /// zero after a load and never read). Made only inside [`row_sum`],
    /// which runs on CPUs with AVX2.
    #[derive(Clone, Copy)]
    pub(super) struct Avx2(__m256d);

    /// The three lanes of a `Vector3<f64>`.
    #[inline(always)]
    fn three_lanes() -> __m256i {
        // SAFETY: AVX (see `Avx2`).
        unsafe { _mm256_set_epi64x(0, -1, -1, -1) }
    }

    // SAFETY (every method): an `Avx2` exists only inside `row_sum`, on a
    // CPU with AVX2; the masked load reads the vector's three f64s only.
    impl Lanes for Avx2 {
        #[inline(always)]
        fn zero() -> Self {
            Avx2(unsafe { _mm256_setzero_pd() })
        }

        #[inline(always)]
        fn load(v: &Vector3<f64>) -> Self {
            Avx2(unsafe { _mm256_maskload_pd(v.as_ptr(), three_lanes()) })
        }

        #[inline(always)]
        fn load_column(m: &Matrix3<f64>, c: usize) -> Self {
            // Column-major storage: column `c` is the three f64s from 3c.
            let column = &m.as_slice()[3 * c..3 * c + 3];
            Avx2(unsafe { _mm256_maskload_pd(column.as_ptr(), three_lanes()) })
        }

        #[inline(always)]
        fn add(self, other: Self) -> Self {
            Avx2(unsafe { _mm256_add_pd(self.0, other.0) })
        }

        #[inline(always)]
        fn sub(self, other: Self) -> Self {
            Avx2(unsafe { _mm256_sub_pd(self.0, other.0) })
        }

        #[inline(always)]
        fn mul(self, other: Self) -> Self {
            Avx2(unsafe { _mm256_mul_pd(self.0, other.0) })
        }

        #[inline(always)]
        fn scale(self, s: f64) -> Self {
            Avx2(unsafe { _mm256_mul_pd(self.0, _mm256_set1_pd(s)) })
        }

        #[inline(always)]
        fn dot(self, other: Self) -> f64 {
            self.mul(other).sum()
        }

        #[inline(always)]
        fn sum(self) -> f64 {
            unsafe {
                let low = _mm256_castpd256_pd128(self.0);
                let high = _mm256_extractf128_pd(self.0, 1);
                _mm_cvtsd_f64(_mm_add_sd(_mm_add_sd(low, _mm_unpackhi_pd(low, low)), high))
            }
        }

        #[inline(always)]
        fn to_vector(self) -> Vector3<f64> {
            let mut lanes = [0.0; 4];
            unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), self.0) };
            Vector3::new(lanes[0], lanes[1], lanes[2])
        }
    }

    /// `row.sum()` with [`Avx2`] lanes, compiled for AVX2.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn row_sum<R: RowSum>(row: &R) -> R::Output {
        row.sum::<Avx2>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// Every operation, chained as the row sums chain them.
    struct Chain<'a> {
        a: &'a [Vector3<f64>],
        b: &'a [Vector3<f64>],
        s: &'a [f64],
    }

    impl RowSum for Chain<'_> {
        type Output = (Vector3<f64>, f64);

        #[inline(always)]
        fn sum<L: Lanes>(&self) -> (Vector3<f64>, f64) {
            let mut v = L::zero();
            let mut d = 0.0;
            for ((a, b), &s) in self.a.iter().zip(self.b).zip(self.s) {
                let (a, b) = (L::load(a), L::load(b));
                let x = a.sub(b);
                d += x.dot(a.add(b)) + x.mul(b).sum();
                v = v.add(x.scale(s * x.dot(b)));
            }
            (v.to_vector(), d)
        }
    }

    /// A matrix's columns, loaded as lanes, are its columns.
    struct Columns<'a>(&'a Matrix3<f64>);

    impl RowSum for Columns<'_> {
        type Output = [Vector3<f64>; 3];

        #[inline(always)]
        fn sum<L: Lanes>(&self) -> [Vector3<f64>; 3] {
            [0, 1, 2].map(|c| L::load_column(self.0, c).to_vector())
        }
    }

    #[test]
    fn a_matrix_column_loads_as_that_column() {
        let m = Matrix3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0);
        let expected = [0, 1, 2].map(|c| m.column(c).into_owned());
        assert_eq!(row_sum(&Columns(&m)), expected);
        assert_eq!(Columns(&m).sum::<Components>(), expected);
    }

    fn bits(v: &Vector3<f64>) -> [u64; 3] {
        [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
    }

    /// The dispatched form (AVX2 on a CPU that has it) is the portable
    /// one bit for bit, and the portable one is nalgebra's arithmetic: over
    /// rows of every length, values of mixed sign and magnitude.
    #[test]
    fn vector_lanes_give_the_components_arithmetic_bit_for_bit() {
        let mut rng = StdRng::seed_from_u64(11);
        let mut random = |s: f64| {
            Vector3::new(
                rng.gen_range(-s..s),
                rng.gen_range(-s..s),
                rng.gen_range(-s..s),
            )
        };
        let a: Vec<Vector3<f64>> = (0..70).map(|k| random(10f64.powi(k % 5 - 2))).collect();
        let b: Vec<Vector3<f64>> = (0..70).map(|_| random(3.0)).collect();
        let s: Vec<f64> = (0..70).map(|k| (k as f64 - 20.0) * 0.37).collect();
        for len in 0..70 {
            let chain = Chain {
                a: &a[..len],
                b: &b[..len],
                s: &s[..len],
            };
            let (lanes, lanes_d) = row_sum(&chain);
            let (portable, portable_d) = chain.sum::<Components>();
            assert_eq!(bits(&lanes), bits(&portable), "{len} pairs");
            assert_eq!(lanes_d.to_bits(), portable_d.to_bits(), "{len} pairs");
            let mut v = Vector3::zeros();
            let mut d = 0.0;
            for k in 0..len {
                let x = a[k] - b[k];
                d += x.dot(&(a[k] + b[k])) + x.component_mul(&b[k]).sum();
                v += x * (s[k] * x.dot(&b[k]));
            }
            assert_eq!(bits(&portable), bits(&v), "{len} pairs");
            assert_eq!(portable_d.to_bits(), d.to_bits(), "{len} pairs");
        }
    }
}
