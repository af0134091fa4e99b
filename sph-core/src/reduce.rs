//! Deterministic parallel reductions: the same inputs give bitwise the same
//! sum whatever the thread count or scheduling, so two runs of a scene agree
//! bit for bit (rayon's `sum` splits work adaptively and may reassociate).

use rayon::prelude::*;

/// Values per chunk: fixed, so the association order never changes. Passes
/// that update several slices and reduce at once (`par_chunks(CHUNK)` zipped)
/// use it too and add their partial sums with [`add_partials`].
pub const CHUNK: usize = 4096;

/// `Σ f(x)` over `values`, summed chunk by chunk in parallel and the chunk
/// sums in order.
pub fn sum_by<T: Sync>(values: &[T], f: impl Fn(&T) -> f64 + Sync) -> f64 {
    let partial: Vec<f64> = values
        .par_chunks(CHUNK)
        .map(|c| c.iter().map(&f).sum::<f64>())
        .collect();
    partial.iter().sum()
}

/// `Σ f(i)` for `i` in `0..n`, deterministically.
pub fn sum_indexed(n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    let chunks = n.div_ceil(CHUNK);
    let partial: Vec<f64> = (0..chunks)
        .into_par_iter()
        .map(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).map(&f).sum::<f64>())
        .collect();
    partial.iter().sum()
}

/// `Σ terms` in two partial sums, of the odd and of the even terms, added
/// at the end. A neighbour sum whose terms are independent of each other is
/// bound by the latency of one running sum (every addition waits for the
/// one before), not by the arithmetic or the memory traffic of its terms;
/// two sums halve that chain. The order of the additions is fixed, so the
/// result is as deterministic as a plain sum (it rounds differently).
#[inline]
pub fn interleaved_sum<T>(terms: impl Iterator<Item = T>) -> T
where
    T: Clone + Default + std::ops::Add<Output = T>,
{
    interleaved_fold(terms, &Plain)
}

/// The terms, zero and addition of an [`interleaved_fold`]: methods rather
/// than closures, so that they are inlined into the loop wherever it is
/// compiled (in a [`crate::lanes::row_sum`], with AVX2).
pub trait Interleave<P> {
    type Sum: Clone;
    fn zero(&self) -> Self::Sum;
    fn term(&self, item: P) -> Self::Sum;
    fn add(&self, a: Self::Sum, b: Self::Sum) -> Self::Sum;
}

/// The terms themselves, added with `+`.
struct Plain;

impl<T: Clone + Default + std::ops::Add<Output = T>> Interleave<T> for Plain {
    type Sum = T;

    #[inline(always)]
    fn zero(&self) -> T {
        T::default()
    }

    #[inline(always)]
    fn term(&self, item: T) -> T {
        item
    }

    #[inline(always)]
    fn add(&self, a: T, b: T) -> T {
        a + b
    }
}

/// [`interleaved_sum`] of `fold.term(item)` over `items`, with the zero and
/// the addition of `fold`: for sums of values without the operator traits
/// (vector registers, `sph_core::lanes`).
#[inline(always)]
pub fn interleaved_fold<P, F: Interleave<P>>(
    mut items: impl Iterator<Item = P>,
    fold: &F,
) -> F::Sum {
    let (mut odd, mut even) = (fold.zero(), fold.zero());
    while let Some(item) = items.next() {
        odd = fold.add(odd, fold.term(item));
        match items.next() {
            Some(item) => even = fold.add(even, fold.term(item)),
            None => break,
        }
    }
    fold.add(odd, even)
}

/// The sums of per-chunk partial sums (several at once), added in chunk
/// order: with chunks of [`CHUNK`] values the result does not depend on
/// the thread count.
pub fn add_partials<const K: usize>(partials: &[[f64; K]]) -> [f64; K] {
    let mut total = [0.0; K];
    for p in partials {
        for (t, v) in total.iter_mut().zip(p) {
            *t += v;
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interleaved_sums_add_odd_and_even_terms_apart() {
        assert_eq!(interleaved_sum(std::iter::empty::<f64>()), 0.0);
        assert_eq!(interleaved_sum([2.5].into_iter()), 2.5);
        let terms = [1e16, 1.0, -1e16, 1.0, 3.0];
        // (1e16 - 1e16 + 3) + (1 + 1); a left-to-right sum loses the first
        // one in 1e16 (its spacing there is 2): the order is the defined one.
        assert_eq!(interleaved_sum(terms.into_iter()), 5.0);
        assert_eq!(terms.iter().sum::<f64>(), 4.0);
        let v = [
            sph_core_vector(1.0),
            sph_core_vector(2.0),
            sph_core_vector(4.0),
        ];
        assert_eq!(interleaved_sum(v.into_iter()), sph_core_vector(7.0));
    }

    fn sph_core_vector(x: f64) -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::new(x, -x, 2.0 * x)
    }

    #[test]
    fn sums_are_exact_and_independent_of_threads() {
        let values: Vec<f64> = (0..100_000)
            .map(|i| ((i * 7919) % 1000) as f64 * 1e-3 + 1e-9 * i as f64)
            .collect();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let four = rayon::ThreadPoolBuilder::new()
            .num_threads(4)
            .build()
            .unwrap();
        let a = one.install(|| sum_by(&values, |v| v * v));
        let b = four.install(|| sum_by(&values, |v| v * v));
        assert_eq!(a.to_bits(), b.to_bits());
        let c = four.install(|| sum_indexed(values.len(), |i| values[i] * values[i]));
        assert_eq!(a.to_bits(), c.to_bits());
        let exact: f64 = values.iter().map(|v| v * v).sum();
        assert!((a - exact).abs() <= 1e-9 * exact);
        assert_eq!(sum_by(&[] as &[f64], |v| *v), 0.0);
        let partials: Vec<[f64; 2]> = four.install(|| {
            values
                .par_chunks(CHUNK)
                .map(|c| [c.iter().map(|v| v * v).sum(), c.len() as f64])
                .collect()
        });
        let [d, count] = add_partials(&partials);
        assert_eq!(a.to_bits(), d.to_bits());
        assert_eq!(count, values.len() as f64);
    }
}
