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
    /// Position of the point in each slot, one array per axis, so that
    /// scanning a cell reads memory in sequence and its distances are
    /// computed several at a time ([`scan_run`]).
    sorted: SortedPoints,
    table: CellTable,
    /// A dense table's array while no table is built (kept for the next).
    spare_starts: Vec<u32>,
    /// Whether this CPU runs the AVX2 scan ([`ScanKind::detect`], at build).
    scan: ScanKind,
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
        let query = [q.x, q.y, q.z];
        let mut scan = |from: u32, to: u32| {
            let run = RunPoints {
                x: &self.sorted.x,
                y: &self.sorted.y,
                z: &self.sorted.z,
                order: &self.order,
                slots: from as usize..to as usize,
            };
            scan_run(self.scan, &run, query, r2, skip, out);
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
        self.sorted.resize(points.len());
        for (i, p) in points.iter().enumerate().rev() {
            let c = linear(p);
            starts[c] -= 1;
            let s = starts[c] as usize;
            self.order[s] = i as u32;
            self.sorted.set(s, p);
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
        self.sorted.resize(points.len());
        for (s, &i) in self.order.iter().enumerate() {
            self.sorted.set(s, &points[i as usize]);
        }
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

/// Cell-sorted positions, one array per axis.
#[derive(Clone, Debug, Default)]
struct SortedPoints {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
}

impl SortedPoints {
    fn clear(&mut self) {
        self.x.clear();
        self.y.clear();
        self.z.clear();
    }

    fn resize(&mut self, len: usize) {
        for axis in [&mut self.x, &mut self.y, &mut self.z] {
            axis.resize(len, 0.0);
        }
    }

    #[inline]
    fn set(&mut self, slot: usize, p: &Vector3<f64>) {
        self.x[slot] = p.x;
        self.y[slot] = p.y;
        self.z[slot] = p.z;
    }
}

/// One run of consecutive slots, `slots`, of the cell-sorted arrays
/// (positions per axis and original indices, all of one length).
struct RunPoints<'a> {
    x: &'a [f64],
    y: &'a [f64],
    z: &'a [f64],
    order: &'a [u32],
    slots: std::ops::Range<usize>,
}

/// Distances tested per chunk of [`scan_run`]: a multiple of every vector
/// width (2 f64 lanes with SSE2, 4 with AVX2), and the eight 32-bit
/// indices of one AVX2 register.
const SCAN_LANES: usize = 8;

/// Which compilation of the scan this CPU runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum ScanKind {
    /// [`scan_run_portable`].
    #[default]
    Portable,
    /// [`scan_run_avx2`]: only made by [`ScanKind::detect`] on a CPU with
    /// AVX2 and POPCNT.
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

impl ScanKind {
    /// The fastest scan this CPU supports.
    fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("popcnt") {
                return ScanKind::Avx2;
            }
        }
        ScanKind::Portable
    }
}

/// Appends the original indices of the run's points closer than `sqrt(r2)`
/// to `q` (except `skip`) to `out`, in slot order. With AVX2 a chunk is
/// tested and packed in vector registers; the expression and its rounding
/// are the same either way.
fn scan_run(kind: ScanKind, run: &RunPoints, q: [f64; 3], r2: f64, skip: u32, out: &mut Vec<u32>) {
    match kind {
        // SAFETY: `Avx2` is made only where the CPU has both features the
        // function enables.
        #[cfg(target_arch = "x86_64")]
        ScanKind::Avx2 => unsafe { scan_run_avx2(run, q, r2, skip, out) },
        ScanKind::Portable => scan_run_portable(run, q, r2, skip, out),
    }
}

/// [`scan_run`] with AVX2: eight candidates per step, their distances
/// four at a time, and the hits packed to the front of the eight with one
/// permutation ([`LEFT_PACK`]) and stored at once. The distance is the
/// portable expression lane by lane (no fused multiply-add), so both
/// versions keep the same points.
///
/// # Safety
///
/// The CPU must support AVX2 and POPCNT.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,popcnt")]
unsafe fn scan_run_avx2(run: &RunPoints, q: [f64; 3], r2: f64, skip: u32, out: &mut Vec<u32>) {
    use std::arch::x86_64::*;
    let std::ops::Range {
        start: from,
        end: to,
    } = run.slots.clone();
    let total = run.order.len();
    assert!(from <= to && to <= total && [run.x, run.y, run.z].iter().all(|a| a.len() == total));
    let start = out.len();
    // A chunk always stores eight indices, the last one of a run past its end.
    out.reserve(to - from + SCAN_LANES);
    let (qx, qy, qz) = (
        _mm256_set1_pd(q[0]),
        _mm256_set1_pd(q[1]),
        _mm256_set1_pd(q[2]),
    );
    let limit = _mm256_set1_pd(r2);
    let skipped = _mm256_set1_epi32(skip as i32);
    let mut kept = 0;
    let mut c = from;
    // Chunks may reach past the run into the next slots (their lanes are
    // masked off), but not past the arrays' end: the rest goes lane by lane.
    while c < to && c + SCAN_LANES <= total {
        // Hit bits of lanes c..c + 4 and c + 4..c + 8.
        let mut hits = 0;
        for half in 0..2 {
            let k = c + 4 * half;
            // SAFETY: k + 4 <= c + 8 <= total, the length of every array.
            let (x, y, z) = unsafe {
                (
                    _mm256_loadu_pd(run.x.as_ptr().add(k)),
                    _mm256_loadu_pd(run.y.as_ptr().add(k)),
                    _mm256_loadu_pd(run.z.as_ptr().add(k)),
                )
            };
            let (dx, dy, dz) = (
                _mm256_sub_pd(qx, x),
                _mm256_sub_pd(qy, y),
                _mm256_sub_pd(qz, z),
            );
            let d2 = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                _mm256_mul_pd(dz, dz),
            );
            let below = _mm256_cmp_pd::<_CMP_LT_OQ>(d2, limit);
            hits |= (_mm256_movemask_pd(below) as usize) << (4 * half);
        }
        // SAFETY: c + 8 <= total.
        let order = unsafe { _mm256_loadu_si256(run.order.as_ptr().add(c).cast()) };
        let is_skip = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(order, skipped)));
        let in_run = if to - c >= SCAN_LANES {
            (1 << SCAN_LANES) - 1
        } else {
            (1 << (to - c)) - 1
        };
        let hits = hits & !(is_skip as usize) & in_run;
        // SAFETY: the table row is 8 bytes.
        let lanes = unsafe { _mm_loadl_epi64(LEFT_PACK[hits].as_ptr().cast()) };
        let packed = _mm256_permutevar8x32_epi32(order, _mm256_cvtepu8_epi32(lanes));
        // SAFETY: `kept` counts hits before slot c, so kept + 8 <=
        // (c - from) + 8 < (to - from) + 8: within the capacity reserved.
        unsafe { _mm256_storeu_si256(out.as_mut_ptr().add(start + kept).cast(), packed) };
        kept += hits.count_ones() as usize;
        c += SCAN_LANES;
    }
    // SAFETY: the first `kept` slots after `start` were written above.
    unsafe { out.set_len(start + kept) };
    if c < to {
        let tail = RunPoints {
            slots: c..to,
            ..*run
        };
        scan_run_portable(&tail, q, r2, skip, out);
    }
}

/// For each 8-bit hit mask, the lanes of its set bits in ascending order
/// (the rest 0): the permutation that packs a chunk's hits to its front.
#[cfg(target_arch = "x86_64")]
const LEFT_PACK: [[u8; SCAN_LANES]; 1 << SCAN_LANES] = {
    let mut table = [[0u8; SCAN_LANES]; 1 << SCAN_LANES];
    let mut mask = 0;
    while mask < table.len() {
        let (mut lane, mut next) = (0, 0);
        while lane < SCAN_LANES {
            if mask & (1 << lane) != 0 {
                table[mask][next] = lane as u8;
                next += 1;
            }
            lane += 1;
        }
        mask += 1;
    }
    table
};

/// [`scan_run`] for any CPU. Each chunk first computes its distances
/// (independent lanes, which the compiler vectorises), then compacts the
/// hits without a branch: every candidate is written and the length
/// advances only for a neighbour. Whether a candidate is one follows no
/// pattern a branch predictor could learn, and the mispredictions cost
/// more than the writes (a third of the search time on a lattice,
/// measured).
#[inline(always)]
fn scan_run_portable(run: &RunPoints, q: [f64; 3], r2: f64, skip: u32, out: &mut Vec<u32>) {
    let range = run.slots.clone();
    let (x, y, z) = (
        &run.x[range.clone()],
        &run.y[range.clone()],
        &run.z[range.clone()],
    );
    let order = &run.order[range];
    let len = order.len();
    let start = out.len();
    out.reserve(len);
    let room = &mut out.spare_capacity_mut()[..len];
    let mut kept = 0;
    // `(q - p).norm_squared()` of the brute-force reference, term by term
    // in its order, so that pairs at a distance equal to the radius are
    // decided alike.
    let hit = |x: f64, y: f64, z: f64| {
        let (dx, dy, dz) = (q[0] - x, q[1] - y, q[2] - z);
        dx * dx + dy * dy + dz * dz < r2
    };
    let chunks = len / SCAN_LANES * SCAN_LANES;
    let lanes = |a: &'_ [f64], c: usize| -> [f64; SCAN_LANES] {
        a[c..c + SCAN_LANES].try_into().expect("a whole chunk")
    };
    for c in (0..chunks).step_by(SCAN_LANES) {
        let (xc, yc, zc) = (lanes(x, c), lanes(y, c), lanes(z, c));
        let mut hits = [false; SCAN_LANES];
        for k in 0..SCAN_LANES {
            hits[k] = hit(xc[k], yc[k], zc[k]);
        }
        for (&j, is_hit) in order[c..c + SCAN_LANES].iter().zip(hits) {
            // SAFETY: `kept` counts hits among the candidates before this
            // one, so it is at most this candidate's index, below `len`.
            unsafe { room.get_unchecked_mut(kept) }.write(j);
            kept += (is_hit & (j != skip)) as usize;
        }
    }
    for k in chunks..len {
        let j = order[k];
        room[kept].write(j);
        kept += (hit(x[k], y[k], z[k]) & (j != skip)) as usize;
    }
    // SAFETY: slots `start..start + kept` were written above (every slot up
    // to the last kept one was), within the reserved capacity.
    unsafe { out.set_len(start + kept) };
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
        self.scan = ScanKind::detect();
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

#[cfg(test)]
mod scan_tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// The chunked scan (both compilations) keeps exactly the points the
    /// brute-force test keeps, in slot order, appended after what `out`
    /// held: at every run length around the chunk width (whole chunks and
    /// a tail), for runs inside longer arrays whose other slots are all
    /// hits (a chunk reaching past the run must not keep them) and runs
    /// that end the arrays, with points at exactly the radius and the
    /// skipped index.
    #[test]
    fn a_chunked_scan_keeps_what_the_brute_force_test_keeps_at_every_run_length() {
        let mut rng = StdRng::seed_from_u64(7);
        let q = Vector3::new(0.3, -0.2, 0.1);
        let radius = 0.25;
        let r2 = radius * radius;
        for len in 0..4 * SCAN_LANES + 3 {
            for (before, after) in [(0, 0), (3, 11), (5, 2)] {
                let mut points = vec![q; before];
                points.extend((0..len).map(|k| match k % 5 {
                    // On the sphere along an axis: excluded by `<`.
                    0 => q + Vector3::new(radius, 0.0, 0.0),
                    _ => q + Vector3::from_fn(|_, _| rng.gen_range(-0.3..0.3)),
                }));
                points.extend(std::iter::repeat(q).take(after));
                let order: Vec<u32> = (0..points.len() as u32).map(|k| 3 * k + 1).collect();
                let slots = before..before + len;
                let skip = order.get(before + len / 2).copied().unwrap_or(u32::MAX);
                let xyz = |a: usize| points.iter().map(|p| p[a]).collect::<Vec<f64>>();
                let (x, y, z) = (xyz(0), xyz(1), xyz(2));
                let run = RunPoints {
                    x: &x,
                    y: &y,
                    z: &z,
                    order: &order,
                    slots: slots.clone(),
                };
                let expected: Vec<u32> = [9, 9]
                    .into_iter()
                    .chain(
                        points[slots.clone()]
                            .iter()
                            .zip(&order[slots])
                            .filter(|(p, &j)| (q - *p).norm_squared() < r2 && j != skip)
                            .map(|(_, &j)| j),
                    )
                    .collect();
                let query = [q.x, q.y, q.z];
                let mut dispatched = vec![9, 9];
                scan_run(ScanKind::detect(), &run, query, r2, skip, &mut dispatched);
                assert_eq!(dispatched, expected, "run of {len} after {before}");
                let mut portable = vec![9, 9];
                scan_run_portable(&run, query, r2, skip, &mut portable);
                assert_eq!(portable, expected, "run of {len} after {before}, portable");
            }
        }
    }
}
