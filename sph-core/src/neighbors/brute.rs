//! Brute-force neighbour search: the reference the fast searches are tested against.

use super::{NeighborList, NeighborSearch};
use nalgebra::Vector3;
use rayon::prelude::*;

/// Tests every pair; O(n m). For tests and tiny sets.
#[derive(Clone, Debug, Default)]
pub struct BruteForce {
    points: Vec<Vector3<f64>>,
    radius: f64,
}

impl NeighborSearch for BruteForce {
    fn name(&self) -> &'static str {
        "brute-force"
    }

    fn build(&mut self, points: &[Vector3<f64>], radius: f64) {
        self.points = points.to_vec();
        self.radius = radius;
    }

    fn find(&self, queries: &[Vector3<f64>], same_set: bool) -> NeighborList {
        let r2 = self.radius * self.radius;
        let rows: Vec<Vec<u32>> = queries
            .par_iter()
            .enumerate()
            .map(|(i, q)| {
                self.points
                    .iter()
                    .enumerate()
                    .filter(|&(j, p)| !(same_set && i == j) && (q - p).norm_squared() < r2)
                    .map(|(j, _)| j as u32)
                    .collect()
            })
            .collect();
        NeighborList::from_rows(&rows)
    }

    fn release(&mut self) {
        *self = Self::default();
    }
}
