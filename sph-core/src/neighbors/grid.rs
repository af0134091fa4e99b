//! Uniform cell grid neighbour search.
//!
//! Space is cut into cubic cells one search radius wide, so every neighbour
//! of a query lies in the 3 x 3 x 3 block of cells around it. `build` sorts
//! the points by cell and records where each cell's run of points starts;
//! `find` scans those runs for each query, in parallel.
//!
//! Two cell tables share that layout. A dense table (one start per cell of
//! the bounding box) is used while the box holds at most a few cells per
//! point. A particle that flies far away would make the box, and a dense
//! table, unbounded, so then a sparse table is used instead: the sorted keys
//! of the occupied cells, found by binary search. Its keys keep only the low
//! bits of each cell coordinate, so cells that lie a multiple of 2^21 cells
//! apart share a key; that merges a few far cells (their points are then
//! scanned and rejected by the distance test) but never loses a neighbour,
//! and it keeps the cells of the bulk of the particles apart however far an
//! outlier is.
//!
//! The module also holds [`gather_rows`], the parallel compressed-row
//! assembly shared with the k-d tree search.

use super::{NeighborList, NeighborSearch};
use nalgebra::Vector3;
use rayon::prelude::*;

/// Bits per axis of a packed sparse-table key: three axes fit one `u64`.
const AXIS_BITS: u32 = 21;

/// Mask of the low [`AXIS_BITS`] bits of a cell coordinate.
const AXIS_MASK: u64 = (1 << AXIS_BITS) - 1;

/// A dense table is used while it has at most this many cells per point.
const DENSE_CELLS_PER_POINT: u64 = 4;

/// Cells are made this much (relatively) wider than the radius. With cells of
/// exactly the radius, rounding in `p / cell` could put two points whose
/// computed distance is just under the radius two cells apart (out of each
/// other's 27-cell block). The rounding error is about 1e-16 times the cell
/// coordinate, so the slack covers points up to ~1e9 cells from the
/// coordinate origin (cells are counted from the origin, not from the
/// bounding box, so that a far outlier does not cost the bulk precision),
/// and costs no measurable time.
const CELL_SLACK: f64 = 1e-6;

/// Queries handled by one parallel task of [`gather_rows`]: large enough to
/// amortise the task and its buffers, small enough to balance the load.
const QUERY_BLOCK: usize = 256;

/// Where the points of each occupied cell lie in the cell-sorted arrays.
#[derive(Clone, Debug, Default)]
enum CellTable {
    /// Nothing indexed (no points, or a radius that admits no neighbour).
    #[default]
    Empty,
    /// The bounding box has `dims` cells per axis from cell `low`; cell
    /// `low + (x, y, z)` (linear index `(z * ny + y) * nx + x`) holds slots
    /// `starts[c]..starts[c + 1]`.
    Dense {
        low: [i64; 3],
        dims: [i64; 3],
        starts: Vec<u32>,
    },
    /// The occupied cell keys (see [`pack`]), ascending; `keys[k]` holds
    /// slots `starts[k]..starts[k + 1]`.
    Sparse { keys: Vec<u64>, starts: Vec<u32> },
}

/// Uniform grid of cells one radius wide; see the module documentation.
#[derive(Clone, Debug, Default)]
pub struct UniformGrid {
    radius: f64,
    inv_cell: f64,
    /// Original index of the point in each slot (slots are sorted by cell,
    /// and by original index within a cell).
    order: Vec<u32>,
    /// Position of the point in each slot, so that scanning a cell reads
    /// memory in sequence.
    sorted: Vec<Vector3<f64>>,
    table: CellTable,
    /// A dense table's array while no table is built (kept for the next).
    spare_starts: Vec<u32>,
}

impl UniformGrid {
    /// Whether the last `build` chose the dense cell table (for tests that
    /// must cover both tables).
    #[cfg(test)]
    pub(super) fn is_dense(&self) -> bool {
        matches!(self.table, CellTable::Dense { .. })
    }

    /// Whether the last `build` chose the sparse cell table.
    #[cfg(test)]
    pub(super) fn is_sparse(&self) -> bool {
        matches!(self.table, CellTable::Sparse { .. })
    }

    /// Integer cell of a position ([`cell_at`]).
    #[inline]
    fn cell_of(&self, p: &Vector3<f64>) -> [i64; 3] {
        cell_at(self.inv_cell, p)
    }

    /// Appends the original indices of all indexed points at distance
    /// strictly less than the radius from `q` (except `skip`) to `out`, in
    /// no particular order.
    fn query_into(&self, q: &Vector3<f64>, skip: Option<u32>, out: &mut Vec<u32>) {
        let r2 = self.radius * self.radius;
        // No point has the index u32::MAX (build admits at most that many).
        let skip = skip.unwrap_or(u32::MAX);
        let mut scan = |from: u32, to: u32| {
            let (from, to) = (from as usize, to as usize);
            // Branch-free compaction: every candidate is written and the
            // length advances only for a neighbour. Whether a candidate is
            // one follows no pattern a branch predictor could learn, and the
            // mispredictions cost more than the writes (a third of the
            // search time on a lattice, measured).
            let start = out.len();
            out.resize(start + (to - from), 0);
            let slots = &mut out[start..];
            let mut kept = 0;
            for (p, &j) in self.sorted[from..to].iter().zip(&self.order[from..to]) {
                // The same expression as the brute-force reference, so that
                // pairs at a distance equal to the radius are decided alike.
                let hit = (q - p).norm_squared() < r2;
                slots[kept] = j;
                kept += (hit & (j != skip)) as usize;
            }
            out.truncate(start + kept);
        };
        let c = self.cell_of(q);
        match &self.table {
            CellTable::Empty => {}
            CellTable::Dense { low, dims, starts } => {
                // Range of cells to visit per axis, relative to `low` and cut
                // to the box; a query outside the box may have none.
                let mut lo = [0i64; 3];
                let mut hi = [0i64; 3];
                for a in 0..3 {
                    let c = c[a].saturating_sub(low[a]);
                    lo[a] = c.saturating_sub(1).max(0);
                    hi[a] = c.saturating_add(1).min(dims[a] - 1);
                    if lo[a] > hi[a] {
                        return;
                    }
                }
                // Cells adjacent in x are adjacent in the table, so each
                // (y, z) row of three cells is one run of slots.
                let [nx, ny, _] = *dims;
                for z in lo[2]..=hi[2] {
                    for y in lo[1]..=hi[1] {
                        let row = (z * ny + y) * nx;
                        let first = (row + lo[0]) as usize;
                        let last = (row + hi[0]) as usize;
                        scan(starts[first], starts[last + 1]);
                    }
                }
            }
            CellTable::Sparse { keys, starts } => {
                // Slots of the occupied cells with keys in [from, to]: keys
                // ascend, so they are one run, found by one binary search.
                let mut run = |from: u64, to: u64| {
                    let first = keys.partition_point(|&k| k < from);
                    let mut last = first;
                    while last < keys.len() && keys[last] <= to {
                        last += 1;
                    }
                    if last > first {
                        scan(starts[first], starts[last]);
                    }
                };
                // Wrapping keeps every step exact even for saturated cells:
                // the key of the neighbour's own cell is always among the 27.
                let wrap = |c: i64, d: i64| (c.wrapping_add(d) as u64) & AXIS_MASK;
                let x0 = wrap(c[0], -1);
                for dz in -1..=1 {
                    let z = wrap(c[2], dz);
                    for dy in -1..=1 {
                        let y = wrap(c[1], dy);
                        if x0 + 2 <= AXIS_MASK {
                            // x in the low bits: the three cells of a row
                            // have consecutive keys.
                            run(pack(x0, y, z), pack(x0 + 2, y, z));
                        } else {
                            // The row wraps around: three separate cells.
                            for dx in -1..=1 {
                                let k = pack(wrap(c[0], dx), y, z);
                                run(k, k);
                            }
                        }
                    }
                }
            }
        }
    }

    /// Counting sort of the points into a dense table over the bounding box
    /// of cells `low..low + dims`, in the arrays of the last build. Each
    /// point's cell is computed where it is used (twice) rather than
    /// stored: a division and a floor per axis cost less than a stored
    /// array's memory.
    fn build_dense(
        &mut self,
        points: &[Vector3<f64>],
        low: [i64; 3],
        dims: [i64; 3],
        total: usize,
        mut starts: Vec<u32>,
    ) {
        let [nx, ny, _] = dims;
        let inv_cell = self.inv_cell;
        let linear = |p: &Vector3<f64>| {
            let c = cell_at(inv_cell, p);
            let [x, y, z] = [0, 1, 2].map(|a| c[a] - low[a]);
            ((z * ny + y) * nx + x) as usize
        };
        // `starts[c]` counts the points of cells up to `c`: the end of cell
        // `c`'s run. Filling from the last point back moves each end to its
        // cell's start, and within a cell the slots hold ascending original
        // indices (a stable sort, so results are deterministic).
        starts.clear();
        starts.resize(total + 1, 0);
        for p in points {
            starts[linear(p)] += 1;
        }
        let mut sum = 0;
        for count in &mut starts[..total] {
            sum += *count;
            *count = sum;
        }
        starts[total] = sum;
        self.order.resize(points.len(), 0);
        self.sorted.resize(points.len(), Vector3::zeros());
        for (i, p) in points.iter().enumerate().rev() {
            let c = linear(p);
            starts[c] -= 1;
            let s = starts[c] as usize;
            self.order[s] = i as u32;
            self.sorted[s] = *p;
        }
        self.table = CellTable::Dense { low, dims, starts };
    }

    /// Sort of the points by cell key into a sparse table.
    fn build_sparse(&mut self, points: &[Vector3<f64>]) {
        // Sorting (key, index) pairs gives the same stable order as the dense
        // table, whatever the sort algorithm does with ties.
        let mut pairs: Vec<(u64, u32)> = points
            .par_iter()
            .enumerate()
            .map(|(i, p)| {
                let [x, y, z] = self.cell_of(p).map(|v| v as u64 & AXIS_MASK);
                (pack(x, y, z), i as u32)
            })
            .collect();
        pairs.par_sort_unstable();
        self.order.clear();
        self.order.extend(pairs.iter().map(|&(_, i)| i));
        self.sorted.clear();
        self.sorted
            .extend(self.order.iter().map(|&i| points[i as usize]));
        let mut keys = Vec::new();
        let mut starts = Vec::new();
        for (s, &(key, _)) in pairs.iter().enumerate() {
            if keys.last() != Some(&key) {
                keys.push(key);
                starts.push(s as u32);
            }
        }
        starts.push(pairs.len() as u32);
        self.table = CellTable::Sparse { keys, starts };
    }
}

/// Integer cell of a position for cells `1 / inv_cell` wide. `as i64`
/// saturates coordinates beyond the `i64` range; saturation is monotone, so
/// cells of neighbours stay at most one apart.
#[inline]
fn cell_at(inv_cell: f64, p: &Vector3<f64>) -> [i64; 3] {
    [0, 1, 2].map(|a| (p[a] * inv_cell).floor() as i64)
}

/// Packs cell coordinates (each masked to [`AXIS_BITS`] bits) into one key
/// with x in the low bits, so that keys sort by z, then y, then x.
#[inline]
fn pack(x: u64, y: u64, z: u64) -> u64 {
    (z << (2 * AXIS_BITS)) | (y << AXIS_BITS) | x
}

impl NeighborSearch for UniformGrid {
    fn name(&self) -> &'static str {
        "grid"
    }

    /// # Panics
    ///
    /// If there are more points than `u32` indices (a neighbour list cannot
    /// name them).
    fn build(&mut self, points: &[Vector3<f64>], radius: f64) {
        assert!(
            points.len() <= u32::MAX as usize,
            "neighbour search indexes at most u32::MAX points"
        );
        self.radius = radius;
        self.order.clear();
        self.sorted.clear();
        // The dense table's array is refilled by the next dense table.
        let starts = match std::mem::take(&mut self.table) {
            CellTable::Dense { starts, .. } => starts,
            _ => std::mem::take(&mut self.spare_starts),
        };
        // A radius that is zero, negative or NaN admits no pair under the
        // strict `<` test, so there is nothing to index.
        if points.is_empty() || radius.is_nan() || radius <= 0.0 {
            return;
        }
        // An infinite radius gives inv_cell = 0: one cell holding everything.
        self.inv_cell = 1.0 / (radius * (1.0 + CELL_SLACK));
        let first = self.cell_of(&points[0]);
        let (low, high) = points
            .par_iter()
            .map(|p| {
                let c = self.cell_of(p);
                (c, c)
            })
            .reduce(
                || (first, first),
                |(low, high), (l, h)| {
                    (
                        [0, 1, 2].map(|a| low[a].min(l[a])),
                        [0, 1, 2].map(|a| high[a].max(h[a])),
                    )
                },
            );
        // Cells per axis of the bounding box and their product; `None` when
        // that overflows, which is far too many for a dense table anyway.
        let dims = [0, 1, 2].map(|a| high[a].checked_sub(low[a]).and_then(|d| d.checked_add(1)));
        let total = dims
            .iter()
            .try_fold(1u64, |acc, &d| d.and_then(|d| acc.checked_mul(d as u64)));
        match total {
            Some(total) if total <= DENSE_CELLS_PER_POINT * points.len() as u64 => {
                // Every axis fits, since their product does.
                let dims = dims.map(|d| d.unwrap_or(1));
                self.build_dense(points, low, dims, total as usize, starts);
            }
            _ => self.build_sparse(points),
        }
    }

    fn find(&self, queries: &[Vector3<f64>], same_set: bool) -> NeighborList {
        let mut out = NeighborList::default();
        self.find_into(queries, same_set, &mut out);
        out
    }

    fn find_into(&self, queries: &[Vector3<f64>], same_set: bool, out: &mut NeighborList) {
        if matches!(self.table, CellTable::Empty) {
            *out = NeighborList::empty(queries.len());
            return;
        }
        gather_rows(
            queries.len(),
            |i, out| {
                let skip = same_set.then_some(i as u32);
                self.query_into(&queries[i], skip, out);
            },
            out,
        );
    }

    /// Forgets the index, and keeps its arrays for the next build: a
    /// search over moving points rebuilds it every step, and arrays
    /// allocated afresh would be faulted in afresh.
    fn release(&mut self) {
        self.order.clear();
        self.sorted.clear();
        if let CellTable::Dense { starts, .. } = std::mem::take(&mut self.table) {
            self.spare_starts = starts;
        }
    }
}

/// Builds a neighbour list of `rows` rows in parallel. `row(i, out)` appends
/// the neighbours of query `i` to `out` in any order; each row is sorted here.
///
/// Queries are processed in blocks, each with one growing buffer, so there is
/// one pass over the queries and no allocation per row; the blocks are
/// appended to the compressed rows wave by wave
/// ([`NeighborList::fill_by_chunks`]).
///
/// # Panics
///
/// If there are more than `u32::MAX` pairs in all (the list's offsets are `u32`).
/// The list is written over `out`, whose arrays are reused.
pub(super) fn gather_rows<F>(rows: usize, row: F, out: &mut NeighborList)
where
    F: Fn(usize, &mut Vec<u32>) + Sync,
{
    out.fill_by_chunks(rows, QUERY_BLOCK, true, |range| {
        let mut lengths = Vec::with_capacity(range.len());
        let mut indices = Vec::new();
        for i in range {
            let start = indices.len();
            row(i, &mut indices);
            indices[start..].sort_unstable();
            lengths.push((indices.len() - start) as u32);
        }
        (lengths, indices)
    });
}
