//! Space-filling curve order (being written).
use nalgebra::Vector3;
/// Permutation sorting `points` along a Morton curve of cells of size `cell`.
pub fn morton_order(points: &[Vector3<f64>], _cell: f64) -> Vec<u32> {
    (0..points.len() as u32).collect()
}
