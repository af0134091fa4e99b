//! Neighbour lists in compressed-row form.

use crate::arena::{Lent, StepArena};
use rayon::prelude::*;
use std::mem::MaybeUninit;
use std::ops::Range;

/// Rows handled by one parallel task of the list passes here and in
/// `packed.rs`.
pub(crate) const ROWS_PER_TASK: usize = 512;

/// Chunks of rows one parallel wave of [`NeighborList::fill_by_chunks`]
/// builds before appending them: enough tasks to keep many threads busy,
/// few pairs besides the list (64 × 512 rows of a dense neighbourhood are
/// about 10 MB).
pub(crate) const CHUNKS_PER_WAVE: usize = 64;

/// Neighbours of each query point in compressed rows: row `i` is
/// `indices[offsets[i]..offsets[i+1]]`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct NeighborList {
    offsets: Vec<u32>,
    indices: Vec<u32>,
}

/// The pairs a [`NeighborList::select_pairs`] kept.
#[derive(Clone, Debug, PartialEq)]
pub enum SelectedPairs {
    /// Row `k` kept the first `offsets[k + 1] - offsets[k]` pairs of the
    /// selected row `rows.start + k` of the source list.
    Prefix(Vec<u32>),
    /// A list of their own.
    List(NeighborList),
}

/// The value slots of one row's kept pairs in [`NeighborList::select_pairs_in`],
/// written in pair order by [`RowValues::push`]; the selection checks that
/// every slot was written before it reads them.
pub struct RowValues<'s, T> {
    slots: &'s mut [MaybeUninit<T>],
    written: usize,
}

impl<'s, T> RowValues<'s, T> {
    fn new(slots: &'s mut [MaybeUninit<T>]) -> Self {
        Self { slots, written: 0 }
    }

    /// The next pair's value.
    #[inline]
    pub fn push(&mut self, value: T) {
        self.slots[self.written].write(value);
        self.written += 1;
    }

    /// Panics unless every slot was written.
    fn assert_full(&self) {
        assert_eq!(
            self.written,
            self.slots.len(),
            "a row's values must be one per kept pair"
        );
    }
}

impl NeighborList {
    /// An empty list for `rows` query points.
    pub fn empty(rows: usize) -> Self {
        Self {
            offsets: vec![0; rows + 1],
            indices: Vec::new(),
        }
    }

    /// Build from one vector per row.
    pub fn from_rows(rows: &[Vec<u32>]) -> Self {
        let mut offsets = Vec::with_capacity(rows.len() + 1);
        let mut indices = Vec::with_capacity(rows.iter().map(Vec::len).sum());
        offsets.push(0);
        for r in rows {
            indices.extend_from_slice(r);
            offsets.push(indices.len() as u32);
        }
        Self { offsets, indices }
    }

    /// Build from raw compressed rows.
    pub fn from_parts(offsets: Vec<u32>, indices: Vec<u32>) -> Self {
        assert!(!offsets.is_empty() && offsets[0] == 0);
        assert_eq!(*offsets.last().unwrap() as usize, indices.len());
        Self { offsets, indices }
    }

    /// Number of rows (query points).
    pub fn rows(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Total number of (query, neighbour) pairs.
    pub fn pairs(&self) -> usize {
        self.indices.len()
    }

    #[inline]
    pub fn row(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Offset of row `i`'s first pair in the flat pair arrays.
    #[inline]
    pub fn row_start(&self, i: usize) -> usize {
        self.offsets[i] as usize
    }

    pub fn offsets(&self) -> &[u32] {
        &self.offsets
    }

    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// The transposed list: row `j` holds every `i` that has `j` as neighbour,
    /// for `cols` indexed points. Also returns, for each pair of the
    /// transpose, the flat index of the same pair in `self`, so that per-pair
    /// values computed once can be shared by both directions.
    pub fn transpose(&self, cols: usize) -> (NeighborList, Vec<u32>) {
        let mut counts = vec![0u32; cols + 1];
        for &j in &self.indices {
            counts[j as usize + 1] += 1;
        }
        for k in 0..cols {
            counts[k + 1] += counts[k];
        }
        let offsets = counts.clone();
        let mut fill = counts;
        let mut indices = vec![0u32; self.indices.len()];
        let mut source = vec![0u32; self.indices.len()];
        for i in 0..self.rows() {
            for p in self.row_start(i)..self.row_start(i + 1) {
                let j = self.indices[p] as usize;
                let slot = fill[j] as usize;
                indices[slot] = i as u32;
                source[slot] = p as u32;
                fill[j] += 1;
            }
        }
        (NeighborList { offsets, indices }, source)
    }

    /// The rows `rows` of this list, keeping the pairs `(i, j)` for which
    /// `keep(i, j)`, with `value(i, j)` for each in pair order: row `k` of
    /// the result is row `rows.start + k` of `self`, column indices are
    /// unchanged ([`NeighborList::select_pairs`] as a list of its own).
    pub fn select<T: Copy + Send + Sync>(
        &self,
        rows: Range<usize>,
        keep: impl Fn(usize, usize) -> bool + Sync,
        value: impl Fn(usize, usize) -> T + Sync,
    ) -> (NeighborList, Vec<T>) {
        match self.select_pairs(rows, keep, value, false) {
            (SelectedPairs::List(list), values) => (list, values),
            (SelectedPairs::Prefix(_), _) => unreachable!("no prefix was allowed"),
        }
    }

    /// [`NeighborList::select`], or, with `allow_prefix` and where every
    /// row keeps the first of its pairs and drops the rest (as a viscosity
    /// among the fluid does, whose neighbours come first in a sorted row),
    /// only the kept pairs' row offsets: the column indices are then this
    /// list's own, and a copy of them would only cost memory. Two parallel
    /// passes: the first counts each row's kept pairs (`keep` only, which
    /// should be cheap), the second writes indices (unless a prefix) and
    /// values straight into their final places (no buffer per chunk, no
    /// join, nothing allocated beyond the result).
    pub fn select_pairs<T: Copy + Send + Sync>(
        &self,
        rows: Range<usize>,
        keep: impl Fn(usize, usize) -> bool + Sync,
        value: impl Fn(usize, usize) -> T + Sync,
        allow_prefix: bool,
    ) -> (SelectedPairs, Vec<T>) {
        let fill_row = |_: &mut (), i: usize, columns: &[u32], out: &mut RowValues<T>| {
            for &j in columns {
                out.push(value(i, j as usize));
            }
        };
        let (selected, values) =
            self.select_pairs_in(rows, keep, fill_row, allow_prefix, &mut StepArena::heap());
        (selected, values.into_vec())
    }

    /// [`NeighborList::select_pairs`] with the values in an array from
    /// `arena` (the column indices, when not a prefix, in a list of their
    /// own), made a row at a time: `fill_row(scratch, i, columns, out)`
    /// pushes to `out` the values of row `i`'s kept pairs, whose column
    /// indices are `columns`, one each in their order (so that a row's
    /// values can be computed in vector lanes), with a `scratch` made once
    /// per parallel task.
    pub fn select_pairs_in<'a, T: Copy + Send + Sync, C: Default>(
        &self,
        rows: Range<usize>,
        keep: impl Fn(usize, usize) -> bool + Sync,
        fill_row: impl Fn(&mut C, usize, &[u32], &mut RowValues<T>) + Sync,
        allow_prefix: bool,
        arena: &mut StepArena<'a>,
    ) -> (SelectedPairs, Lent<'a, T>) {
        let first = rows.start;
        // Per row: the kept pairs, and whether they are the row's first ones
        // (as many kept as come before the first dropped one).
        let counts: Vec<(u32, bool)> = rows
            .clone()
            .into_par_iter()
            .map(|i| {
                let row = self.row(i);
                let mut kept = 0;
                let mut first_dropped = None;
                for (p, &j) in row.iter().enumerate() {
                    if keep(i, j as usize) {
                        kept += 1;
                    } else if first_dropped.is_none() {
                        first_dropped = Some(p);
                    }
                }
                (kept as u32, kept == first_dropped.unwrap_or(row.len()))
            })
            .collect();
        let prefix = allow_prefix && counts.par_iter().all(|&(_, prefix)| prefix);
        let offsets = offsets_of(counts.into_iter().map(|(kept, _)| kept));
        let pairs = offsets[offsets.len() - 1] as usize;
        // Of `n` pairs, the indices to store: none for a prefix.
        let stored = |n: usize| if prefix { 0 } else { n };
        // Filled below, every pair exactly once (no zeroing pass).
        let mut indices: Vec<u32> = Vec::with_capacity(stored(pairs));
        let mut values = arena.uninit::<T>(pairs);
        // Disjoint output slices, one pair per chunk of rows.
        let mut tasks = Vec::with_capacity(rows.len().div_ceil(ROWS_PER_TASK));
        let (mut index_rest, mut value_rest) = (
            &mut indices.spare_capacity_mut()[..stored(pairs)],
            values.slots(),
        );
        for start in (0..rows.len()).step_by(ROWS_PER_TASK) {
            let end = (start + ROWS_PER_TASK).min(rows.len());
            let pairs = (offsets[end] - offsets[start]) as usize;
            let (index_head, index_tail) = index_rest.split_at_mut(stored(pairs));
            let (value_head, value_tail) = value_rest.split_at_mut(pairs);
            tasks.push((start..end, index_head, value_head));
            (index_rest, value_rest) = (index_tail, value_tail);
        }
        let offsets_ref = &offsets;
        tasks
            .into_par_iter()
            .for_each(|(local, index_out, value_out)| {
                let mut p = 0;
                let mut scratch = C::default();
                for k in local.clone() {
                    let i = first + k;
                    let row = self.row(i);
                    let kept = (offsets_ref[k + 1] - offsets_ref[k]) as usize;
                    let mut values = RowValues::new(&mut value_out[p..p + kept]);
                    if prefix {
                        fill_row(&mut scratch, i, &row[..kept], &mut values);
                        values.assert_full();
                        p += kept;
                        continue;
                    }
                    let indices = &mut index_out[p..p + kept];
                    let mut written = 0;
                    for &j in row {
                        if keep(i, j as usize) {
                            indices[written].write(j);
                            written += 1;
                        }
                    }
                    assert_eq!(
                        written, kept,
                        "keep must decide a pair alike in both passes"
                    );
                    // SAFETY: the loop above wrote all `kept` indices.
                    let columns =
                        unsafe { std::slice::from_raw_parts(indices.as_ptr().cast::<u32>(), kept) };
                    fill_row(&mut scratch, i, columns, &mut values);
                    values.assert_full();
                    p += kept;
                }
                // The count pass kept the same pairs: the slices are full.
                assert_eq!(
                    p,
                    value_out.len(),
                    "keep must decide a pair alike in both passes"
                );
            });
        // SAFETY: the chunks' slices cover `0..pairs` (indices: none for a
        // prefix) without overlap, and each chunk wrote all of its indices
        // and values (asserted above: a full `RowValues` has written every
        // slot it was given).
        let values = unsafe {
            if !prefix {
                indices.set_len(pairs);
            }
            values.assume_init()
        };
        let selected = if prefix {
            SelectedPairs::Prefix(offsets)
        } else {
            SelectedPairs::List(NeighborList { offsets, indices })
        };
        (selected, values)
    }

    /// The pairs `(i, j)` of every row `i` for which `keep(i, j)`, rows and
    /// their order unchanged: [`NeighborList::select`] without values,
    /// and without a branch on `keep` (every pair is written, the row grows
    /// only for a kept one), which pays where kept and dropped pairs follow
    /// no pattern, as in a filter by distance.
    pub fn retain(&self, keep: impl Fn(usize, usize) -> bool + Sync) -> NeighborList {
        let mut out = NeighborList::default();
        self.retain_into(keep, &mut out);
        out
    }

    /// [`NeighborList::retain`] written over `out` (its arrays reused).
    pub fn retain_into(&self, keep: impl Fn(usize, usize) -> bool + Sync, out: &mut NeighborList) {
        retain_rows(
            self.rows(),
            |rows| self.row_start(rows.end) - self.row_start(rows.start),
            |i| self.row(i).iter().copied(),
            keep,
            out,
        )
    }

    /// This list made that of `rows` rows built chunk by chunk, its arrays
    /// reused: `chunk(range)` gives the rows of `range` (at most
    /// `chunk_rows` of them) as their pair counts, or their row ends
    /// relative to the chunk, as `ends_are_lengths` says, and their indices.
    /// The chunks are built in parallel waves of [`CHUNKS_PER_WAVE`], each
    /// appended before the next is built, so that besides the list the
    /// chunks' buffers hold one wave's pairs, not a second copy of the list
    /// (at a million particles the search's memory peak).
    ///
    /// # Panics
    ///
    /// If there are more than `u32::MAX` pairs in all (the offsets are `u32`).
    pub(crate) fn fill_by_chunks(
        &mut self,
        rows: usize,
        chunk_rows: usize,
        ends_are_lengths: bool,
        chunk: impl Fn(Range<usize>) -> (Vec<u32>, Vec<u32>) + Sync,
    ) {
        self.offsets.clear();
        self.offsets.reserve(rows + 1);
        self.offsets.push(0u32);
        self.indices.clear();
        let chunks = rows.div_ceil(chunk_rows);
        for first in (0..chunks).step_by(CHUNKS_PER_WAVE) {
            let wave: Vec<(Vec<u32>, Vec<u32>)> = (first..(first + CHUNKS_PER_WAVE).min(chunks))
                .into_par_iter()
                .map(|c| chunk(c * chunk_rows..((c + 1) * chunk_rows).min(rows)))
                .collect();
            for (ends, indices) in &wave {
                assert!(
                    self.indices.len() + indices.len() <= u32::MAX as usize,
                    "neighbour list holds at most u32::MAX pairs"
                );
                let base = self.indices.len() as u32;
                if ends_are_lengths {
                    let mut end = base;
                    self.offsets.extend(ends.iter().map(|len| {
                        end += len;
                        end
                    }));
                } else {
                    self.offsets.extend(ends.iter().map(|e| base + e));
                }
                self.indices.extend_from_slice(indices);
            }
        }
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        (self.offsets.capacity() + self.indices.capacity()) * std::mem::size_of::<u32>()
    }
}

/// The pairs `(i, j)` of rows `0..rows` (row `i`'s indices from `row(i)`)
/// for which `keep(i, j)`, in parallel over chunks of rows, each chunk's
/// pairs written into room for at most `bound(its rows)` of them: every pair
/// is written, and the row grows only for a kept one (no branch on `keep`).
pub(crate) fn retain_rows<R: Iterator<Item = u32>>(
    rows: usize,
    bound: impl Fn(Range<usize>) -> usize + Sync,
    row: impl Fn(usize) -> R + Sync,
    keep: impl Fn(usize, usize) -> bool + Sync,
    out: &mut NeighborList,
) {
    out.fill_by_chunks(rows, ROWS_PER_TASK, false, |chunk| {
        let mut ends = Vec::with_capacity(chunk.len());
        let room = bound(chunk.clone());
        let mut indices: Vec<u32> = Vec::with_capacity(room);
        let slots = &mut indices.spare_capacity_mut()[..room];
        let mut kept = 0;
        for i in chunk {
            for j in row(i) {
                slots[kept].write(j);
                kept += keep(i, j as usize) as usize;
            }
            ends.push(kept as u32);
        }
        // SAFETY: every slot below `kept` was written when `kept`
        // passed it (no zeroing pass over the candidates).
        unsafe { indices.set_len(kept) };
        (ends, indices)
    });
}

/// Row offsets (`rows + 1` of them, from 0) of rows with `counts` pairs:
/// their running sum.
pub fn offsets_of(counts: impl ExactSizeIterator<Item = u32>) -> Vec<u32> {
    let mut offsets = Vec::with_capacity(counts.len() + 1);
    offsets.push(0u32);
    let mut total = 0u32;
    for c in counts {
        total += c;
        offsets.push(total);
    }
    offsets
}

/// The concatenation of `parts`, copied in parallel.
pub fn concat<T: Copy + Send + Sync>(parts: &[&[T]]) -> Vec<T> {
    let mut out = Vec::new();
    concat_into(parts, &mut out);
    out
}

/// [`concat`] written over `out` (its capacity reused).
pub fn concat_into<T: Copy + Send + Sync>(parts: &[&[T]], out: &mut Vec<T>) {
    let total = parts.iter().map(|p| p.len()).sum();
    out.clear();
    out.reserve(total);
    let mut rest = &mut out.spare_capacity_mut()[..total];
    let mut targets = Vec::with_capacity(parts.len());
    for p in parts {
        let (head, tail) = rest.split_at_mut(p.len());
        targets.push(head);
        rest = tail;
    }
    targets
        .into_par_iter()
        .zip(parts.par_iter())
        .for_each(|(target, part)| {
            for (t, v) in target.iter_mut().zip(part.iter()) {
                t.write(*v);
            }
        });
    // SAFETY: the targets cover the first `total` slots, each written above.
    unsafe { out.set_len(total) };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn select_keeps_rows_in_order() {
        let rows: Vec<Vec<u32>> = (0..1500u32).map(|i| (0..i % 7).collect()).collect();
        let list = NeighborList::from_rows(&rows);
        let (kept, values) = list.select(3..1400, |_, j| j % 2 == 0, |i, j| i * 10 + j);
        let expected: Vec<Vec<u32>> = rows[3..1400]
            .iter()
            .map(|r| r.iter().copied().filter(|j| j % 2 == 0).collect())
            .collect();
        assert_eq!(kept, NeighborList::from_rows(&expected));
        let flat: Vec<usize> = (0..kept.rows())
            .flat_map(|k| kept.row(k).iter().map(move |&j| (k + 3) * 10 + j as usize))
            .collect();
        assert_eq!(values, flat);
    }

    #[test]
    fn a_selection_of_each_row_s_first_pairs_keeps_only_their_offsets() {
        let rows: Vec<Vec<u32>> = (0..1500u32).map(|i| (0..i % 11).collect()).collect();
        let list = NeighborList::from_rows(&rows);
        let first_ones = |i: usize, j: usize| j < i % 5;
        let value = |i: usize, j: usize| i * 10 + j;
        let (own, own_values) = list.select(3..1400, first_ones, value);
        match list.select_pairs(3..1400, first_ones, value, true) {
            (SelectedPairs::Prefix(offsets), values) => {
                assert_eq!(offsets, own.offsets());
                assert_eq!(values, own_values);
                for k in 0..own.rows() {
                    let kept = (offsets[k + 1] - offsets[k]) as usize;
                    assert_eq!(&list.row(3 + k)[..kept], own.row(k));
                }
            }
            other => panic!("each row keeps its first pairs: {other:?}"),
        }
        // One row that drops a pair before a kept one: a list of its own.
        let gap = |i: usize, j: usize| first_ones(i, j) && !(i == 702 && j == 0);
        let (selected, values) = list.select_pairs(3..1400, gap, value, true);
        let (expected, expected_values) = list.select(3..1400, gap, value);
        assert!(
            selected == SelectedPairs::List(expected),
            "a list of its own"
        );
        assert_eq!(values, expected_values);
    }

    #[test]
    fn retain_keeps_pairs_in_order() {
        let rows: Vec<Vec<u32>> = (0..1500u32).map(|i| (0..i % 9).collect()).collect();
        let list = NeighborList::from_rows(&rows);
        let keep = |i: usize, j: usize| (i + j) % 3 != 0;
        let kept = list.retain(keep);
        let expected: Vec<Vec<u32>> = rows
            .iter()
            .enumerate()
            .map(|(i, r)| r.iter().copied().filter(|&j| keep(i, j as usize)).collect())
            .collect();
        assert_eq!(kept, NeighborList::from_rows(&expected));
        assert_eq!(list.retain(|_, _| true), list);
        assert_eq!(list.retain(|_, _| false).pairs(), 0);
    }

    #[test]
    fn transpose_maps_pairs_back() {
        let list = NeighborList::from_rows(&[vec![1, 2], vec![], vec![0, 2]]);
        let (t, src) = list.transpose(3);
        assert_eq!(t.row(0), &[2]);
        assert_eq!(t.row(1), &[0]);
        assert_eq!(t.row(2), &[0, 2]);
        for j in 0..3 {
            for (k, &i) in t.row(j).iter().enumerate() {
                let p = src[t.row_start(j) + k] as usize;
                assert_eq!(list.indices()[p] as usize, j);
                assert!(list.row_start(i as usize) <= p && p < list.row_start(i as usize + 1));
            }
        }
    }
}
