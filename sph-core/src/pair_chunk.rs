//! A chunk of one row's pairs and their kernel values, computed together in
//! vector lanes ([`CubicKernel::w_and_grad_scales`],
//! [`CubicKernel::viscous_weights`]): the scratch of a pair walk, made once
//! per parallel task and refilled for every chunk of every row it walks.

use crate::kernel::CubicKernel;
use nalgebra::Vector3;

/// The most pairs of a row a [`PairChunk`] holds (a chunk's values stay in
/// the first cache).
pub const PAIR_CHUNK: usize = 64;

/// Up to [`PAIR_CHUNK`] pairs of one row: their directions `x_i - x_j`,
/// squared distances, and the kernel values last computed for them.
pub struct PairChunk {
    len: usize,
    x: [Vector3<f64>; PAIR_CHUNK],
    r2: [f64; PAIR_CHUNK],
    first: [f64; PAIR_CHUNK],
    second: [f64; PAIR_CHUNK],
}

impl Default for PairChunk {
    fn default() -> Self {
        Self {
            len: 0,
            x: [Vector3::zeros(); PAIR_CHUNK],
            r2: [0.0; PAIR_CHUNK],
            first: [0.0; PAIR_CHUNK],
            second: [0.0; PAIR_CHUNK],
        }
    }
}

impl PairChunk {
    /// Holds the pairs with directions `x` (the first [`PAIR_CHUNK`] of
    /// them) and their squared distances.
    #[inline]
    pub fn fill(&mut self, x: impl Iterator<Item = Vector3<f64>>) {
        let mut len = 0;
        for ((slot, r2), x) in self.x.iter_mut().zip(self.r2.iter_mut()).zip(x) {
            *slot = x;
            *r2 = x.norm_squared();
            len += 1;
        }
        self.len = len;
    }

    /// The pairs' directions `x_i - x_j`.
    #[inline]
    pub fn x(&self) -> &[Vector3<f64>] {
        &self.x[..self.len]
    }

    /// The pairs' squared distances `|x_i - x_j|²`.
    #[inline]
    pub fn r2(&self) -> &[f64] {
        &self.r2[..self.len]
    }

    /// `(W, c)` of every pair, `∇W = c x` ([`CubicKernel::w_and_grad_scale`]
    /// bit for bit).
    #[inline]
    pub fn w_and_grad_scales(&mut self, kernel: &CubicKernel) -> (&[f64], &[f64]) {
        let n = self.len;
        let (w, c) = (&mut self.first[..n], &mut self.second[..n]);
        kernel.w_and_grad_scales(&self.r2[..n], w, c);
        (w, c)
    }

    /// The squared distances and viscous weights of every pair
    /// ([`CubicKernel::viscous_weight`] bit for bit).
    #[inline]
    pub fn viscous_weights(&mut self, kernel: &CubicKernel) -> (&[f64], &[f64]) {
        let n = self.len;
        let w = &mut self.first[..n];
        kernel.viscous_weights(&self.r2[..n], w);
        (&self.r2[..n], w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chunk_holds_at_most_its_capacity_and_its_values_are_the_scalar_ones() {
        let kernel = CubicKernel::new(0.04);
        let x = |k: usize| Vector3::new(0.0007 * k as f64, -0.0003 * k as f64, 0.0001);
        let mut chunk = PairChunk::default();
        chunk.fill((0..PAIR_CHUNK + 5).map(x));
        assert_eq!(chunk.x().len(), PAIR_CHUNK);
        let (w, c) = chunk.w_and_grad_scales(&kernel);
        for (k, (w, c)) in w.iter().zip(c).enumerate() {
            assert_eq!((*w, *c), kernel.w_and_grad_scale(&x(k)));
        }
        chunk.fill((0..3).map(x));
        assert_eq!(chunk.r2(), &[0, 1, 2].map(|k| x(k).norm_squared()));
        let (_, weights) = chunk.viscous_weights(&kernel);
        assert_eq!(weights, [0, 1, 2].map(|k| kernel.viscous_weight(&x(k))));
    }
}
