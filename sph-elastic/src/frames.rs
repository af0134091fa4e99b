//! Storage of the per-solid rest matrices of the elastic solids
//! ([`crate::rest`]): the kernel correction `L_i` and the rest frame
//! `E_i = Σ_j x⁰_ji ⊗ c_ij`, each read once per step (the rotation update
//! and the block's frames and right-hand side), never in a CG product.
//!
//! On a lattice most solids see the same rest neighbourhood, so the pairs
//! `(L_i, E_i)` repeat bit for bit: 5,858 distinct ones among 110,592
//! solids in the porosity scene at 1 cm, 10,317 / 512,000 at 6 mm, 6,311 /
//! 112,896 on Porous_Seep, 10,095 / 103,684 on Porous_Climb (counted at
//! t = 0). Those keep one copy of each distinct pair (144 bytes) and a
//! 2-byte index per solid instead of 144 bytes per solid; an irregular
//! sampling (Porous_Float: 1,081 distinct corrections among 1,089 solids)
//! keeps one pair per solid.
//! Either way the values read back are the ones computed.

use crate::palette::dedupe;
use nalgebra::Matrix3;

/// `L_i` and `E_i` of one solid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RestFrame {
    pub(crate) correction: Matrix3<f64>,
    pub(crate) rest_frame: Matrix3<f64>,
}

impl RestFrame {
    fn bits(&self) -> [u64; 18] {
        let mut bits = [0; 18];
        for (b, x) in bits
            .iter_mut()
            .zip(self.correction.iter().chain(self.rest_frame.iter()))
        {
            *b = x.to_bits();
        }
        bits
    }
}

#[derive(Debug)]
pub(crate) enum RestFrames {
    Palette {
        values: Vec<RestFrame>,
        index: Vec<u16>,
    },
    PerSolid(Vec<RestFrame>),
}

impl Default for RestFrames {
    fn default() -> Self {
        RestFrames::PerSolid(Vec::new())
    }
}

impl RestFrames {
    /// A palette where it holds fewer bytes (at most half as many distinct
    /// pairs as solids), else one pair per solid.
    pub(crate) fn new(frames: Vec<RestFrame>) -> Self {
        match dedupe(&frames, frames.len() / 2, RestFrame::bits) {
            Some((first, index)) => RestFrames::Palette {
                values: first.iter().map(|&p| frames[p]).collect(),
                index,
            },
            None => RestFrames::PerSolid(frames),
        }
    }

    /// Solid `i`'s `L_i` and `E_i`.
    #[inline]
    pub(crate) fn get(&self, i: usize) -> &RestFrame {
        match self {
            RestFrames::Palette { values, index } => &values[index[i] as usize],
            RestFrames::PerSolid(frames) => &frames[i],
        }
    }

    /// The number of distinct pairs when kept as a palette.
    pub(crate) fn palette_len(&self) -> Option<usize> {
        match self {
            RestFrames::Palette { values, .. } => Some(values.len()),
            RestFrames::PerSolid(_) => None,
        }
    }

    /// Bytes held.
    pub(crate) fn memory_bytes(&self) -> usize {
        let frame = std::mem::size_of::<RestFrame>();
        match self {
            RestFrames::Palette { values, index } => {
                values.capacity() * frame + index.capacity() * 2
            }
            RestFrames::PerSolid(frames) => frames.capacity() * frame,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(a: f64, b: f64) -> RestFrame {
        RestFrame {
            correction: Matrix3::identity() * a,
            rest_frame: Matrix3::from_diagonal_element(b),
        }
    }

    #[test]
    fn repeated_frames_share_a_palette_and_read_back_bitwise() {
        let (a, b, c) = (
            frame(1.0, 1.0),
            frame(1.0 + f64::EPSILON, 1.0),
            frame(1.0, -0.0),
        );
        let frames = vec![a, b, a, a, c, a, b, a];
        let stored = RestFrames::new(frames.clone());
        assert_eq!(stored.palette_len(), Some(3));
        for (i, f) in frames.iter().enumerate() {
            assert_eq!(stored.get(i).bits(), f.bits());
        }
    }

    #[test]
    fn mostly_distinct_frames_stay_per_solid() {
        let frames: Vec<RestFrame> = (0..9).map(|k| frame(k as f64, 1.0)).collect();
        let stored = RestFrames::new(frames.clone());
        assert_eq!(stored.palette_len(), None);
        for (i, f) in frames.iter().enumerate() {
            assert_eq!(stored.get(i), f);
        }
    }
}
