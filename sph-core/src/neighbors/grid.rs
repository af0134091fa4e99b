//! Uniform cell grid (being written).
use super::{NeighborList, NeighborSearch};
use nalgebra::Vector3;
#[derive(Default)]
pub struct UniformGrid {
    inner: super::BruteForce,
}
impl NeighborSearch for UniformGrid {
    fn name(&self) -> &'static str {
        "grid"
    }
    fn build(&mut self, points: &[Vector3<f64>], radius: f64) {
        self.inner.build(points, radius)
    }
    fn find(&self, queries: &[Vector3<f64>], same_set: bool) -> NeighborList {
        self.inner.find(queries, same_set)
    }
}
