//! Neighbourhood search: neighbour lists in compressed rows, one interface,
//! a uniform cell grid, a k-d tree (kiddo; the `kdtree` feature, for tests
//! and benches), brute force for tests, and
//! lists reused across steps within a skin (kept packed by index gaps).

mod brute;
mod grid;
#[cfg(any(test, feature = "kdtree"))]
mod kdtree;
mod list;
mod morton;
mod packed;
#[cfg(test)]
mod tests;
mod verlet;

pub use brute::BruteForce;
pub use grid::UniformGrid;
#[cfg(any(test, feature = "kdtree"))]
pub use kdtree::KdTreeSearch;
pub use list::{concat, offsets_of, NeighborList, RowValues, SelectedPairs};
pub use morton::morton_order;
pub use packed::PackedList;
pub use verlet::{SkinnedSearch, DEFAULT_CANDIDATE_BUDGET, DEFAULT_SKIN, MIN_CALLS_PER_SEARCH};

use nalgebra::Vector3;

/// A fixed-radius neighbour search over one indexed point set.
///
/// `build` indexes a set of points; `find` returns, for each query point, the
/// indices of all indexed points at distance strictly less than the radius,
/// sorted ascending. With `same_set`, the queries are the indexed points
/// themselves and each point's own index is left out.
pub trait NeighborSearch: Send + Sync {
    fn name(&self) -> &'static str;
    fn build(&mut self, points: &[Vector3<f64>], radius: f64);
    fn find(&self, queries: &[Vector3<f64>], same_set: bool) -> NeighborList;
    /// [`NeighborSearch::find`] written over `out` (a search may reuse its arrays).
    fn find_into(&self, queries: &[Vector3<f64>], same_set: bool, out: &mut NeighborList) {
        *out = self.find(queries, same_set);
    }
    /// Give back the index's memory: as if nothing were indexed, until the
    /// next `build`. For an index that a search over moving points rebuilds
    /// anyway (at 1M particles the grid holds 28 bytes per point).
    fn release(&mut self);
}

/// Which search to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SearchKind {
    #[default]
    Grid,
    /// kiddo's k-d tree (the `kdtree` feature: an independent check of the grid).
    #[cfg(any(test, feature = "kdtree"))]
    KdTree,
    BruteForce,
}

impl SearchKind {
    pub fn create(self) -> Box<dyn NeighborSearch> {
        match self {
            SearchKind::Grid => Box::new(UniformGrid::default()),
            #[cfg(any(test, feature = "kdtree"))]
            SearchKind::KdTree => Box::new(KdTreeSearch::default()),
            SearchKind::BruteForce => Box::new(BruteForce::default()),
        }
    }
}
