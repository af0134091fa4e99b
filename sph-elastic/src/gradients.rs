//! Storage of the rest kernel gradients `w_ij` of the elastic pairs
//! ([`crate::rest`]), rounded to single precision.
//!
//! Solids are sampled on lattices, so the rest offsets `x⁰_i - x⁰_j`, and
//! with them the gradients, take a few dozen distinct values (a few per
//! lattice offset where rounding of the positions splits one). Those are
//! kept once, as a palette, and each pair holds a 2-byte index into it:
//! the elastic passes, which read every pair twice per CG iteration,
//! stream 6 instead of 16 bytes per pair, and the values are bit for bit
//! those of one vector per pair. The palette holds the single-precision
//! values widened to double (exactly), so that the passes, which are
//! bound by arithmetic rather than memory, do not widen them again for
//! every pair (on Porous_Climb, timed in one run, that made the force
//! pass 24-35 % and the outer-product pass 32 % faster). Irregular
//! samplings, with more distinct values than fit a palette, keep one
//! single-precision vector per pair.

use crate::palette::dedupe;
use nalgebra::Vector3;

/// Largest palette: 96 KB of values, so that the lookups stay in the
/// core's caches (a larger one would trade the streamed bytes for
/// scattered reads); a lattice's few dozen values take a few hundred bytes.
pub const MAX_PALETTE: usize = 4096;

#[derive(Debug)]
pub(crate) enum RestGradients {
    Palette {
        /// The distinct single-precision values, widened.
        values: Vec<Vector3<f64>>,
        index: Vec<u16>,
    },
    PerPair(Vec<Vector3<f32>>),
}

impl Default for RestGradients {
    fn default() -> Self {
        RestGradients::PerPair(Vec::new())
    }
}

/// The gradients of one row's pairs.
#[derive(Clone, Copy)]
pub(crate) enum RowGradients<'a> {
    Palette {
        values: &'a [Vector3<f64>],
        index: &'a [u16],
    },
    PerPair(&'a [Vector3<f32>]),
}

impl RestGradients {
    /// A palette where the distinct values (by bit pattern) are at most
    /// [`MAX_PALETTE`], else one vector per pair; in pair order either way.
    pub(crate) fn new(gradients: Vec<Vector3<f32>>) -> Self {
        let key = |w: &Vector3<f32>| [w.x.to_bits(), w.y.to_bits(), w.z.to_bits()];
        match dedupe(&gradients, MAX_PALETTE, key) {
            Some((first, index)) => RestGradients::Palette {
                values: first.iter().map(|&p| gradients[p].cast()).collect(),
                index,
            },
            None => RestGradients::PerPair(gradients),
        }
    }

    /// The gradients of the `len` pairs from flat pair index `start`.
    #[inline]
    pub(crate) fn row(&self, start: usize, len: usize) -> RowGradients<'_> {
        match self {
            RestGradients::Palette { values, index } => RowGradients::Palette {
                values,
                index: &index[start..start + len],
            },
            RestGradients::PerPair(w) => RowGradients::PerPair(&w[start..start + len]),
        }
    }

    /// The number of distinct values when kept as a palette.
    pub(crate) fn palette_len(&self) -> Option<usize> {
        match self {
            RestGradients::Palette { values, .. } => Some(values.len()),
            RestGradients::PerPair(_) => None,
        }
    }

    /// Bytes held.
    pub(crate) fn memory_bytes(&self) -> usize {
        match self {
            RestGradients::Palette { values, index } => {
                values.capacity() * std::mem::size_of::<Vector3<f64>>() + index.capacity() * 2
            }
            RestGradients::PerPair(w) => w.capacity() * std::mem::size_of::<Vector3<f32>>(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all(g: &RestGradients, len: usize) -> Vec<Vector3<f32>> {
        match g.row(0, len) {
            RowGradients::Palette { values, index } => {
                index.iter().map(|&k| values[k as usize].cast()).collect()
            }
            RowGradients::PerPair(w) => w.to_vec(),
        }
    }

    #[test]
    fn repeated_values_share_a_palette_and_read_back_bitwise() {
        let a = Vector3::new(0.1f32, -0.2, 0.3);
        let b = Vector3::new(-0.1f32, 0.2, -0.3);
        let c = Vector3::new(0.0f32, -0.0, 1.0);
        let pairs = vec![a, b, a, c, b, a];
        let g = RestGradients::new(pairs.clone());
        assert_eq!(g.palette_len(), Some(3));
        let back = all(&g, pairs.len());
        for (x, y) in back.iter().zip(&pairs) {
            assert_eq!(x.map(f32::to_bits), y.map(f32::to_bits));
        }
        // A row in the middle.
        match g.row(2, 3) {
            RowGradients::Palette { values, index } => {
                let row: Vec<Vector3<f32>> =
                    index.iter().map(|&k| values[k as usize].cast()).collect();
                assert_eq!(row, vec![a, c, b]);
            }
            _ => unreachable!(),
        }
    }

    #[test]
    fn signed_zeros_are_distinct_values() {
        let g = RestGradients::new(vec![
            Vector3::new(0.0f32, 0.0, 0.0),
            Vector3::new(-0.0f32, 0.0, 0.0),
        ]);
        let back = all(&g, 2);
        assert_eq!(back[1].x.to_bits(), (-0.0f32).to_bits());
    }

    #[test]
    fn too_many_distinct_values_keep_one_vector_per_pair() {
        let pairs: Vec<Vector3<f32>> = (0..MAX_PALETTE + 1)
            .map(|k| Vector3::new(k as f32, 0.0, 1.0))
            .collect();
        let g = RestGradients::new(pairs.clone());
        assert_eq!(g.palette_len(), None);
        assert_eq!(all(&g, pairs.len()), pairs);
        let fits = RestGradients::new(pairs[..MAX_PALETTE].to_vec());
        assert_eq!(fits.palette_len(), Some(MAX_PALETTE));
        assert_eq!(all(&fits, MAX_PALETTE), pairs[..MAX_PALETTE].to_vec());
    }
}
