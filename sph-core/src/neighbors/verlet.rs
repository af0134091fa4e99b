//! Neighbour lists reused across steps (Verlet lists with a skin).
//!
//! A search at radius `h + s` (the skin `s`) finds candidate lists; while no
//! pair of particles has moved, in all, farther than `s` since that search,
//! every pair now closer than `h` is among the candidates: by the triangle
//! inequality its distance at the search was below `h + δ_i + δ_j ≤ h + s`.
//! Each call then only filters the candidates by the same strict
//! `|q - p|² < h²` test the fast searches use, so the lists are exactly
//! those a fresh search returns, rows in the same ascending order. For a
//! set against itself `δ_i + δ_j` is bounded by the two largest
//! displacements, against another set by the largest of each.
//!
//! The test is on slot positions alone, so any change of the sets (a
//! reordering, a moved boundary) is caught as a displacement: a permutation
//! that moves no slot by more than the skin leaves the lists valid, since
//! they are lists of slots.
//!
//! Candidates cost a wider search (`(1 + s/h)³` as many pairs) and a filter
//! on every call; they pay only when they last a few calls. So each new
//! search estimates, from how fast the particles moved since the last one,
//! how many calls `L` a skin would last, and compares the cost per call of
//! a skinned search and `L - 1` reuses with that of searches at `h` alone
//! (no candidates, nothing to filter), from the measured times of the
//! three kinds of call (running means; a model's ratios until one is
//! measured). Candidates larger than a byte budget are never searched:
//! their bytes would be held through every step (at a million particles
//! more than a tenth of the step's memory), so a large scene searches at
//! `h` every call. A dam break's fast front exhausts an affordable skin every
//! step; a large scene whose lists overflow the caches can make the wider
//! search and the filters dearer than the model says. Timing only chooses
//! how the lists are found, never what they hold: runs stay bitwise
//! reproducible.

use super::{NeighborList, NeighborSearch, PackedList, SearchKind};
use nalgebra::Vector3;
use rayon::prelude::*;

/// The skin a simulation uses by default, as a multiple of the radius:
/// `(1 + 1/8)³ ≈ 1.42` times as many candidates as neighbours. With
/// `h = 4r` and r = 1 cm that is 5 mm, of which pairs may use 4.5 mm: at
/// Δt = 1 ms and particles of speed `v` (m/s) it lasts about `2.25 / v` steps.
pub const DEFAULT_SKIN: f64 = 0.125;

/// Share of the skin that the displacements may use up: the rest is a
/// margin against rounding in the computed distances (far more than the
/// ~1e-16 relative error of a coordinate difference needs).
const SKIN_USABLE: f64 = 0.9;

/// Candidates are never searched when they are expected to serve fewer
/// calls than this, whatever the measured costs: one call cannot gain.
pub const MIN_CALLS_PER_SEARCH: f64 = 2.0;

/// The model's costs of a skinned search (with its filter) and of a reuse,
/// relative to a search at `h` alone, for the kinds of call not yet
/// measured: on a lattice with 33 neighbours per particle, skin h/8, the
/// grid took 23.5 ms for a search at h, 32.1 ms at h (1 + 1/8), and 4.3 ms
/// for a reuse (filter and displacement test), 64K points, 2 threads.
const MODEL_SKINNED_COST: f64 = 1.6;
const MODEL_REUSE_COST: f64 = 0.2;

/// Default [`SkinnedSearch::with_candidate_budget`]: 64 MiB, the
/// candidates of about 500,000 particles of a porous scene.
pub const DEFAULT_CANDIDATE_BUDGET: usize = 64 << 20;

/// Weight of the newest time in the running means.
const COST_SMOOTHING: f64 = 0.3;

/// Neighbour lists of one query set against one point set (or against
/// itself), reused while a skin allows; see the module documentation.
pub struct SkinnedSearch {
    search: Box<dyn NeighborSearch>,
    /// Skin as a multiple of the radius (0: search afresh every call).
    skin_ratio: f64,
    /// Largest candidate lists held between calls, in bytes.
    candidate_budget: usize,
    /// Bytes of the last list returned (0: none yet).
    list_bytes: usize,
    /// The radius `search` was built with and, for a search against another
    /// set, the points it indexes: an index of points that have not moved
    /// (a static boundary) serves every later search. These points are also
    /// where the points were at the last search (every search indexes the
    /// points as they are, or finds them unmoved).
    index_radius: f64,
    index_points: Vec<Vector3<f64>>,
    last: Option<LastSearch>,
    /// Running means of the seconds of a search at `h`, a skinned search
    /// (with its filter) and a reuse.
    costs: [Option<f64>; 3],
    searches: usize,
    skinned_searches: usize,
    calls: usize,
}

/// Index of each kind of call in [`SkinnedSearch::costs`].
const PLAIN: usize = 0;
const SKINNED: usize = 1;
const REUSE: usize = 2;

/// What the last search found, and where everything was then.
struct LastSearch {
    radius: f64,
    same_set: bool,
    query_anchor: Vec<Vector3<f64>>,
    /// Calls since the search (the particles moved that many times).
    calls_since: usize,
    /// Pairs closer than `radius (1 + skin)` then, packed by index gaps
    /// (about half the bytes of the list: they are kept between steps);
    /// None when that search was at `radius` alone.
    candidates: Option<PackedList>,
}

impl SkinnedSearch {
    /// A cache over `kind` searches with a skin of `skin_ratio` times the
    /// radius (0 or less, or not finite: every call searches afresh).
    pub fn new(kind: SearchKind, skin_ratio: f64) -> Self {
        Self {
            search: kind.create(),
            skin_ratio: if skin_ratio.is_finite() && skin_ratio > 0.0 {
                skin_ratio
            } else {
                0.0
            },
            candidate_budget: usize::MAX,
            list_bytes: 0,
            index_radius: f64::NAN,
            index_points: Vec::new(),
            last: None,
            costs: [None; 3],
            searches: 0,
            skinned_searches: 0,
            calls: 0,
        }
    }

    /// The same search, holding no candidates of more than `bytes`
    /// (estimated before a search from the last candidates, or from the
    /// last list grown by the skin's volume `(1 + s)³` and halved by the
    /// packing; with neither, the first search is at `h`, to measure).
    pub fn with_candidate_budget(mut self, bytes: usize) -> Self {
        self.candidate_budget = bytes;
        self
    }

    /// For every query, the points at distance strictly below `radius`,
    /// sorted ascending: the contract of [`NeighborSearch::find`]. `points`
    /// None: the queries against themselves, each without its own index.
    pub fn find(
        &mut self,
        queries: &[Vector3<f64>],
        points: Option<&[Vector3<f64>]>,
        radius: f64,
    ) -> NeighborList {
        let mut out = NeighborList::default();
        self.find_into(queries, points, radius, &mut out);
        out
    }

    /// [`SkinnedSearch::find`] written over `out` (its arrays reused).
    pub fn find_into(
        &mut self,
        queries: &[Vector3<f64>],
        points: Option<&[Vector3<f64>]>,
        radius: f64,
        out: &mut NeighborList,
    ) {
        self.calls += 1;
        let started = std::time::Instant::now();
        let allowed = SKIN_USABLE * self.skin_ratio * radius;
        // How far any pair may have moved apart since the last search.
        let point_anchor = &self.index_points;
        let moved = self.last.as_mut().and_then(|last| {
            last.calls_since += 1;
            last.moved(queries, points, point_anchor, radius)
        });
        if let (Some(last), Some(moved)) = (&self.last, moved) {
            if let Some(candidates) = &last.candidates {
                if moved <= allowed {
                    candidates.retain_into(closer_than(queries, points, radius), out);
                    self.list_bytes = out.memory_bytes();
                    self.record(REUSE, started);
                    return;
                }
            }
        }
        // A new search. With the motion of the last interval, how many
        // calls would a skin last? (At rest or without history: many.)
        let lifetime = match (&self.last, moved) {
            (Some(last), Some(moved)) if moved > 0.0 => {
                1.0 + allowed / (moved / last.calls_since as f64)
            }
            // NaN (a non-finite position): no skin.
            (_, Some(moved)) if moved.is_nan() => 1.0,
            _ => f64::INFINITY,
        };
        let fits = self.candidates_fit();
        let skinned = self.skin_ratio > 0.0 && fits == Some(true) && self.skin_pays(lifetime);
        // The last search's candidates and anchors are of no further use:
        // given back before the new search builds its lists (at 1M
        // particles 115 + 25 MB, held through the search's own peak).
        self.last = None;
        let search_radius = if skinned {
            radius * (1.0 + self.skin_ratio)
        } else {
            radius
        };
        self.index(points.unwrap_or(queries), points.is_some(), search_radius);
        self.searches += 1;
        let candidates = if skinned {
            self.skinned_searches += 1;
            // The search is the step's memory peak at a million particles:
            // the last list is given back before it, and the plain
            // candidates once packed, before the new list is made from the
            // packed ones. So at most the plain and the packed candidates
            // are held together, never beside a list.
            *out = NeighborList::default();
            let found = self.search.find(queries, points.is_none());
            self.release_own_index(points.is_none());
            let packed = PackedList::pack(&found);
            drop(found);
            packed.retain_into(closer_than(queries, points, radius), out);
            self.record(SKINNED, started);
            Some(packed)
        } else {
            self.search.find_into(queries, points.is_none(), out);
            self.release_own_index(points.is_none());
            self.record(PLAIN, started);
            None
        };
        self.list_bytes = out.memory_bytes();
        // Anchors are kept even without candidates: the next search
        // estimates the particles' speed from them (unless no candidates
        // would fit).
        self.last = (self.skin_ratio > 0.0 && fits != Some(false)).then(|| LastSearch {
            radius,
            same_set: points.is_none(),
            query_anchor: queries.to_vec(),
            calls_since: 0,
            candidates,
        });
    }

    /// The queries' own index (`same_set`) given back after a search: the
    /// next search rebuilds it, so it is not held until then
    /// ([`SkinnedSearch::index`]).
    fn release_own_index(&mut self, same_set: bool) {
        if same_set {
            self.search.release();
        }
    }

    /// Whether candidates of a new search would fit the budget (None: no
    /// estimate yet), from the last candidates or the last list.
    fn candidates_fit(&self) -> Option<bool> {
        if self.candidate_budget == usize::MAX {
            return Some(true);
        }
        let last = self.last.as_ref().and_then(|l| l.candidates.as_ref());
        let estimate = match last {
            Some(candidates) => candidates.memory_bytes() as f64,
            None if self.list_bytes > 0 => {
                self.list_bytes as f64 * (1.0 + self.skin_ratio).powi(3) / 2.0
            }
            None => return None,
        };
        Some(estimate <= self.candidate_budget as f64)
    }

    /// Whether a skinned search and `lifetime - 1` reuses cost less per
    /// call than searches at `h` alone.
    fn skin_pays(&self, lifetime: f64) -> bool {
        if lifetime < MIN_CALLS_PER_SEARCH {
            return false;
        }
        if lifetime.is_infinite() {
            return true;
        }
        // Relative costs: measured where both are, else the model's.
        let [plain, skinned, reuse] = self.costs;
        let ratio = |cost: Option<f64>, model: f64| match (cost, plain) {
            (Some(c), Some(p)) if p > 0.0 => c / p,
            _ => model,
        };
        let skinned = ratio(skinned, MODEL_SKINNED_COST);
        let reuse = ratio(reuse, MODEL_REUSE_COST);
        skinned + (lifetime - 1.0) * reuse < lifetime
    }

    /// Add the time since `started` to the running mean of a kind of call.
    fn record(&mut self, kind: usize, started: std::time::Instant) {
        let t = started.elapsed().as_secs_f64();
        let mean = &mut self.costs[kind];
        *mean = Some(mean.map_or(t, |m| m + COST_SMOOTHING * (t - m)));
    }

    /// Index `points` at `radius`, unless the index already holds exactly
    /// these points of another set at that radius.
    fn index(&mut self, points: &[Vector3<f64>], other_set: bool, radius: f64) {
        if other_set && radius == self.index_radius && points == &self.index_points[..] {
            return;
        }
        self.search.build(points, radius);
        self.index_radius = radius;
        self.index_points.clear();
        if other_set {
            self.index_points.extend_from_slice(points);
        } else {
            // The queries' own index is rebuilt by every search.
            self.index_radius = f64::NAN;
        }
    }

    /// Searches done (with and without skin), those with a skin, and lists
    /// asked for.
    pub fn searches(&self) -> usize {
        self.searches
    }

    pub fn skinned_searches(&self) -> usize {
        self.skinned_searches
    }

    pub fn calls(&self) -> usize {
        self.calls
    }
}

impl LastSearch {
    /// The largest possible change of a pair's distance since the search
    /// (`δ_i + δ_j`; infinite for a non-finite position), or None when the
    /// sets or the radius are not those of the search.
    /// `point_anchor`: the points at the search (empty for a set against
    /// itself).
    fn moved(
        &self,
        queries: &[Vector3<f64>],
        points: Option<&[Vector3<f64>]>,
        point_anchor: &[Vector3<f64>],
        radius: f64,
    ) -> Option<f64> {
        if radius != self.radius
            || points.is_none() != self.same_set
            || queries.len() != self.query_anchor.len()
            || points.map_or(0, <[_]>::len) != point_anchor.len()
        {
            return None;
        }
        let [first, second] = largest_displacements(queries, &self.query_anchor);
        Some(match points {
            None => first + second,
            Some(p) => first + largest_displacements(p, point_anchor)[0],
        })
    }
}

/// Whether query `i` and point `j` are closer than `radius`, with the same
/// expression as the fast searches' distance test (query minus point), so
/// that pairs at a distance equal to the radius are decided alike: the
/// filter of the candidates.
fn closer_than<'a>(
    queries: &'a [Vector3<f64>],
    points: Option<&'a [Vector3<f64>]>,
    radius: f64,
) -> impl Fn(usize, usize) -> bool + Sync + 'a {
    let points = points.unwrap_or(queries);
    let r2 = radius * radius;
    move |i, j| (queries[i] - points[j]).norm_squared() < r2
}

/// The largest and the second largest `|now_k - then_k|` (infinite if a
/// position is not finite; the second is 0 for a single point).
fn largest_displacements(now: &[Vector3<f64>], then: &[Vector3<f64>]) -> [f64; 2] {
    let top_two = |[a, b]: [f64; 2], d: f64| {
        if d > a {
            [d, a]
        } else if d > b {
            [a, d]
        } else {
            [a, b]
        }
    };
    let [a, b] = now
        .par_iter()
        .zip(then.par_iter())
        .map(|(x, y)| {
            let d = (x - y).norm_squared();
            if d.is_nan() {
                f64::INFINITY
            } else {
                d
            }
        })
        .fold(|| [0.0; 2], top_two)
        .reduce(|| [0.0; 2], |l, [a, b]| top_two(top_two(l, a), b));
    [a.sqrt(), b.sqrt()]
}
