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
//! how many calls a skin would last, and searches at `h` alone (no
//! candidates, nothing to filter) when that is fewer than
//! [`MIN_CALLS_PER_SEARCH`]: a dam break's fast front would exhaust any
//! affordable skin every step.

use super::{NeighborList, NeighborSearch, SearchKind};
use nalgebra::Vector3;
use rayon::prelude::*;

/// Share of the skin that the displacements may use up: the rest is a
/// margin against rounding in the computed distances (far more than the
/// ~1e-16 relative error of a coordinate difference needs).
const SKIN_USABLE: f64 = 0.9;

/// Candidates are searched when they are expected to serve at least this
/// many calls: on a lattice with 33 neighbours per particle the wider
/// search (skin h/8) costs about 1.4 fresh searches and each filter about
/// a fifth of one, so two calls gain a little and one call loses half a
/// search; the estimate from the last interval's motion is rough.
pub const MIN_CALLS_PER_SEARCH: f64 = 2.5;

/// Neighbour lists of one query set against one point set (or against
/// itself), reused while a skin allows; see the module documentation.
pub struct SkinnedSearch {
    search: Box<dyn NeighborSearch>,
    /// Skin as a multiple of the radius (0: search afresh every call).
    skin_ratio: f64,
    /// The radius `search` was built with and, for a search against another
    /// set, the points it indexes: an index of points that have not moved
    /// (a static boundary) serves every later search.
    index_radius: f64,
    index_points: Vec<Vector3<f64>>,
    last: Option<LastSearch>,
    searches: usize,
    skinned_searches: usize,
    calls: usize,
}

/// What the last search found, and where everything was then.
struct LastSearch {
    radius: f64,
    same_set: bool,
    query_anchor: Vec<Vector3<f64>>,
    /// Empty for a set against itself.
    point_anchor: Vec<Vector3<f64>>,
    /// Calls since the search (the particles moved that many times).
    calls_since: usize,
    /// Pairs closer than `radius (1 + skin)` then; None when that search
    /// was at `radius` alone.
    candidates: Option<NeighborList>,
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
            index_radius: f64::NAN,
            index_points: Vec::new(),
            last: None,
            searches: 0,
            skinned_searches: 0,
            calls: 0,
        }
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
        self.calls += 1;
        let allowed = SKIN_USABLE * self.skin_ratio * radius;
        // How far any pair may have moved apart since the last search.
        let moved = self.last.as_mut().and_then(|last| {
            last.calls_since += 1;
            last.moved(queries, points, radius)
        });
        if let (Some(last), Some(moved)) = (&self.last, moved) {
            if let Some(candidates) = &last.candidates {
                if moved <= allowed {
                    return filter(candidates, queries, points, radius);
                }
            }
        }
        // A new search. With the motion of the last interval, would a skin
        // last long enough to pay? (No history: assume it would.)
        let skinned = self.skin_ratio > 0.0
            && match (&self.last, moved) {
                (Some(last), Some(moved)) if moved > 0.0 => {
                    let per_call = moved / last.calls_since as f64;
                    1.0 + allowed / per_call >= MIN_CALLS_PER_SEARCH
                }
                // NaN (a non-finite position): no skin.
                (_, Some(moved)) => moved == 0.0,
                (_, None) => true,
            };
        let search_radius = if skinned {
            radius * (1.0 + self.skin_ratio)
        } else {
            radius
        };
        self.index(points.unwrap_or(queries), points.is_some(), search_radius);
        let found = self.search.find(queries, points.is_none());
        self.searches += 1;
        let (list, candidates) = if skinned {
            self.skinned_searches += 1;
            (filter(&found, queries, points, radius), Some(found))
        } else {
            (found, None)
        };
        // Anchors are kept even without candidates: the next search
        // estimates the particles' speed from them.
        self.last = (self.skin_ratio > 0.0).then(|| LastSearch {
            radius,
            same_set: points.is_none(),
            query_anchor: queries.to_vec(),
            point_anchor: points.map_or_else(Vec::new, <[_]>::to_vec),
            calls_since: 0,
            candidates,
        });
        list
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
    fn moved(
        &self,
        queries: &[Vector3<f64>],
        points: Option<&[Vector3<f64>]>,
        radius: f64,
    ) -> Option<f64> {
        if radius != self.radius
            || points.is_none() != self.same_set
            || queries.len() != self.query_anchor.len()
            || points.map_or(0, <[_]>::len) != self.point_anchor.len()
        {
            return None;
        }
        let [first, second] = largest_displacements(queries, &self.query_anchor);
        Some(match points {
            None => first + second,
            Some(p) => first + largest_displacements(p, &self.point_anchor)[0],
        })
    }
}

/// The pairs of `candidates` closer than `radius`, with the same expression
/// as the fast searches' distance test (query minus point), so that pairs at
/// a distance equal to the radius are decided alike.
fn filter(
    candidates: &NeighborList,
    queries: &[Vector3<f64>],
    points: Option<&[Vector3<f64>]>,
    radius: f64,
) -> NeighborList {
    let points = points.unwrap_or(queries);
    let r2 = radius * radius;
    candidates.retain(|i, j| (queries[i] - points[j]).norm_squared() < r2)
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
