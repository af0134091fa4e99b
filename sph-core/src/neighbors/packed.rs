//! Neighbour lists packed for keeping: each ascending row as the gaps
//! between its indices in 16-bit units.
//!
//! A list kept across steps (the skin's candidates, [`super::SkinnedSearch`])
//! is read once per step by a filter that gathers every candidate's
//! position anyway, and most gaps of a row sorted along a space-filling
//! curve are small: a gap below `0xFFFF` takes one unit (2 bytes instead
//! of 4), any other index three (the escape `0xFFFF` and the index itself,
//! high half first). The first index of a row is a gap from 0.

use super::list::{offsets_of, retain_rows, NeighborList, ROWS_PER_TASK};
use rayon::prelude::*;

/// The unit that announces a full index in the next two units.
const ESCAPE: u16 = u16::MAX;

/// A [`NeighborList`] packed by gaps: row `i` is
/// `units[offsets[i]..offsets[i + 1]]`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PackedList {
    offsets: Vec<u32>,
    units: Vec<u16>,
}

impl PackedList {
    /// `list` packed (two parallel passes: the units per row, then the rows
    /// written straight into their places).
    pub fn pack(list: &NeighborList) -> Self {
        let rows = list.rows();
        let counts: Vec<u32> = (0..rows)
            .into_par_iter()
            .with_min_len(ROWS_PER_TASK)
            .map(|i| encode(list.row(i), |_| {}) as u32)
            .collect();
        let offsets = offsets_of(counts.into_iter());
        let mut units = vec![0u16; offsets[rows] as usize];
        let mut tasks = Vec::with_capacity(rows.div_ceil(ROWS_PER_TASK));
        let mut rest = &mut units[..];
        for start in (0..rows).step_by(ROWS_PER_TASK) {
            let end = (start + ROWS_PER_TASK).min(rows);
            let (head, tail) = rest.split_at_mut((offsets[end] - offsets[start]) as usize);
            tasks.push((start..end, head));
            rest = tail;
        }
        tasks.into_par_iter().for_each(|(chunk, out)| {
            let mut at = 0;
            for i in chunk {
                encode(list.row(i), |u| {
                    out[at] = u;
                    at += 1;
                });
            }
        });
        let packed = Self { offsets, units };
        debug_assert!((0..rows).all(|i| packed.row(i).eq(list.row(i).iter().copied())));
        packed
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Row `i`'s indices, ascending.
    #[inline]
    pub fn row(&self, i: usize) -> Decode<'_> {
        Decode {
            units: &self.units[self.offsets[i] as usize..self.offsets[i + 1] as usize],
            last: 0,
        }
    }

    /// The pairs `(i, j)` of every row `i` for which `keep(i, j)`, as a
    /// [`NeighborList`] (rows and their order unchanged; as
    /// [`NeighborList::retain`], every pair is written and the row grows
    /// only for a kept one).
    pub fn retain(&self, keep: impl Fn(usize, usize) -> bool + Sync) -> NeighborList {
        let mut out = NeighborList::default();
        self.retain_into(keep, &mut out);
        out
    }

    /// [`PackedList::retain`] written over `out` (its arrays reused).
    pub fn retain_into(&self, keep: impl Fn(usize, usize) -> bool + Sync, out: &mut NeighborList) {
        // At most one pair per unit.
        retain_rows(
            self.rows(),
            |rows| (self.offsets[rows.end] - self.offsets[rows.start]) as usize,
            |i| self.row(i),
            keep,
            out,
        )
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.offsets.capacity() * std::mem::size_of::<u32>()
            + self.units.capacity() * std::mem::size_of::<u16>()
    }
}

/// `row`'s units, each handed to `unit` in order; returns their number.
#[inline]
fn encode(row: &[u32], mut unit: impl FnMut(u16)) -> usize {
    let mut count = 0;
    let mut last = 0u32;
    for &j in row {
        let gap = j - last;
        if gap < u32::from(ESCAPE) {
            unit(gap as u16);
            count += 1;
        } else {
            unit(ESCAPE);
            unit((j >> 16) as u16);
            unit(j as u16);
            count += 3;
        }
        last = j;
    }
    count
}

/// The indices of one packed row.
#[derive(Clone, Debug)]
pub struct Decode<'a> {
    units: &'a [u16],
    last: u32,
}

impl Iterator for Decode<'_> {
    type Item = u32;

    #[inline]
    fn next(&mut self) -> Option<u32> {
        let (&first, rest) = self.units.split_first()?;
        if first == ESCAPE {
            let j = (u32::from(rest[0]) << 16) | u32::from(rest[1]);
            self.units = &rest[2..];
            self.last = j;
        } else {
            self.units = rest;
            self.last += u32::from(first);
        }
        Some(self.last)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// Rows with small and large gaps, empty rows, index 0, gaps of exactly
    /// `0xFFFE` and `0xFFFF` (the largest short one and the smallest
    /// escaped one), and indices with either half `0xFFFF`.
    fn lists() -> Vec<NeighborList> {
        let mut rng = StdRng::seed_from_u64(11);
        let random: Vec<Vec<u32>> = (0..700)
            .map(|_| {
                let len = rng.gen_range(0..40);
                let mut row: Vec<u32> = (0..len)
                    .map(|_| {
                        if rng.gen_bool(0.2) {
                            rng.gen_range(0..u32::MAX)
                        } else {
                            rng.gen_range(0..5_000)
                        }
                    })
                    .collect();
                row.sort_unstable();
                row.dedup();
                row
            })
            .collect();
        let edges = vec![
            vec![],
            vec![0],
            vec![0, 0xFFFE, 2 * 0xFFFE, 2 * 0xFFFE + 0xFFFF],
            vec![0xFFFF, 0x1_FFFF, 0xFFFF_0000, 0xFFFF_FFFE, u32::MAX],
            vec![],
        ];
        vec![
            NeighborList::from_rows(&random),
            NeighborList::from_rows(&edges),
        ]
    }

    #[test]
    fn packed_rows_decode_to_the_list_and_retain_as_the_list_does() {
        for list in lists() {
            let packed = PackedList::pack(&list);
            assert_eq!(packed.rows(), list.rows());
            for i in 0..list.rows() {
                assert_eq!(packed.row(i).collect::<Vec<_>>(), list.row(i), "row {i}");
            }
            let keep = |i: usize, j: usize| (i + j) % 3 != 0;
            assert_eq!(packed.retain(keep), list.retain(keep));
            // Smaller than the list where gaps are small.
            let units = packed.units.len();
            assert!(units <= 3 * list.pairs());
        }
        let dense = NeighborList::from_rows(&vec![(0..60).collect::<Vec<u32>>(); 100]);
        let packed = PackedList::pack(&dense);
        assert_eq!(packed.units.len(), dense.pairs());
    }
}
