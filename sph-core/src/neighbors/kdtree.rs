//! k-d tree neighbour search on the `kiddo` crate.
//!
//! kiddo finds the candidates of each query (an inclusive radius query,
//! slightly widened); the exact strict `< radius` test is then made here,
//! with the same arithmetic as the brute-force reference, so that pairs at a
//! distance equal to the radius are decided alike by every search.

use super::grid::gather_rows;
use super::{NeighborList, NeighborSearch};
use kiddo::dist::SquaredEuclidean;
use kiddo::ImmutableKdTree;
use nalgebra::Vector3;

/// Relative widening of the squared radius handed to kiddo. kiddo may round
/// its distances differently from ours (a different order of operations), so
/// its query must return a superset of the pairs that pass our own test.
const RADIUS_SLACK: f64 = 1e-9;

/// Fixed-radius search over an immutable k-d tree. Items of the tree are the
/// indices of the points.
#[derive(Default)]
pub struct KdTreeSearch {
    points: Vec<Vector3<f64>>,
    radius: f64,
    /// `None` when nothing is indexed: no points, or a radius that admits no
    /// neighbour.
    tree: Option<ImmutableKdTree<f64, 3>>,
}

impl NeighborSearch for KdTreeSearch {
    fn name(&self) -> &'static str {
        "kdtree"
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
        self.points.clear();
        self.points.extend_from_slice(points);
        self.radius = radius;
        self.tree = None;
        // A radius that is zero, negative or NaN admits no pair under the
        // strict `<` test.
        if points.is_empty() || radius.is_nan() || radius <= 0.0 {
            return;
        }
        let coords: Vec<[f64; 3]> = points.iter().map(|p| [p.x, p.y, p.z]).collect();
        match ImmutableKdTree::new_from_slice(&coords) {
            Ok(tree) => self.tree = Some(tree),
            // The only error for an immutable tree is an index overflow of
            // the u32 items, which the assertion above rules out.
            Err(e) => panic!("k-d tree construction failed: {e}"),
        }
    }

    fn find(&self, queries: &[Vector3<f64>], same_set: bool) -> NeighborList {
        let mut out = NeighborList::default();
        self.find_into(queries, same_set, &mut out);
        out
    }

    fn find_into(&self, queries: &[Vector3<f64>], same_set: bool, list: &mut NeighborList) {
        let Some(tree) = &self.tree else {
            *list = NeighborList::empty(queries.len());
            return;
        };
        let r2 = self.radius * self.radius;
        let search_r2 = r2 * (1.0 + RADIUS_SLACK);
        gather_rows(
            queries.len(),
            |i, out| {
                let q = &queries[i];
                let skip = same_set.then_some(i as u32);
                tree.query(&[q.x, q.y, q.z])
                    .within::<SquaredEuclidean<f64>>(search_r2)
                    .unsorted()
                    .visit(|hit| {
                        let j = hit.item;
                        if Some(j) != skip && (q - self.points[j as usize]).norm_squared() < r2 {
                            out.push(j);
                        }
                    });
            },
            list,
        );
    }

    fn release(&mut self) {
        *self = Self::default();
    }
}
