//! Morton (Z-order) ordering of points, for cache locality.
//!
//! Points are binned into cubic cells, each cell gets the Morton code of its
//! integer coordinates (the bits of x, y and z interleaved), and the points
//! are sorted by that code. Points close in space then mostly get close
//! indices, so that particle data reordered this way is read in sequence by
//! the neighbour loops.

use nalgebra::Vector3;
use rayon::prelude::*;

/// Bits per axis of a Morton code: three axes fit one `u64`.
const AXIS_BITS: u32 = 21;

/// Mask of the low [`AXIS_BITS`] bits of a cell coordinate. Coordinates of
/// a box wider than 2^21 cells wrap around (keep only their low bits): that
/// keeps the bulk of the points in order when a few lie very far away, where
/// clamping would pile the bulk onto one plane of cells.
const AXIS_MASK: u64 = (1 << AXIS_BITS) - 1;

/// Permutation sorting `points` along a Morton curve of cells of size `cell`:
/// new index `k` holds old point `order[k]`.
///
/// Cells are counted from the bounding box's lower corner, so negative
/// coordinates are fine; a box more than 2^21 cells wide wraps around (the
/// order is then a Morton order of the cell coordinates modulo 2^21). Points
/// in the same cell keep their relative order, so the result is
/// deterministic. A `cell` that is not positive (or NaN) gives the identity.
pub fn morton_order(points: &[Vector3<f64>], cell: f64) -> Vec<u32> {
    assert!(
        points.len() <= u32::MAX as usize,
        "morton_order orders at most u32::MAX points"
    );
    let Some(first) = points.first() else {
        return Vec::new();
    };
    if cell.is_nan() || cell <= 0.0 {
        return (0..points.len() as u32).collect();
    }
    let origin = points.iter().fold(*first, |m, p| m.inf(p));
    // An infinite cell gives inv = 0: one cell, hence the identity.
    let inv = 1.0 / cell;
    let mut keyed: Vec<(u64, u32)> = points
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            // Coordinates are >= 0 relative to the lower corner, so `as u64`
            // (which rounds towards zero and saturates) is a floor here.
            let c = [0, 1, 2].map(|a| (((p[a] - origin[a]) * inv) as u64) & AXIS_MASK);
            (morton_code(c), i as u32)
        })
        .collect();
    // The index in the pair breaks ties, so an unstable sort gives a stable
    // (and deterministic) order.
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// Morton code of a cell: bit `b` of x, y, z goes to bit `3b`, `3b + 1`,
/// `3b + 2`. Bits above the low 21 of each coordinate are ignored.
pub(super) fn morton_code(c: [u64; 3]) -> u64 {
    spread(c[0]) | (spread(c[1]) << 1) | (spread(c[2]) << 2)
}

/// Moves bit `b` of the low 21 bits of `v` to bit `3b`: each step doubles the
/// size of the groups of bits moved apart, with masks keeping the groups.
fn spread(v: u64) -> u64 {
    let mut x = v & AXIS_MASK;
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}
