//! FluidBlock sampling exactly as the reference does it (docs/model.md §1): per
//! axis `round((end - start)/2r) - 1` particles at spacing `2r`, the first at
//! `start + 2r`; and the up-front memory estimate.

use super::blocks::BlockSpec;
use super::error::{SceneError, SceneErrorKind};
use super::shape::Keep;
use crate::boundary::Shape;
use nalgebra::Vector3;

/// Rough memory per particle (state, neighbour lists, solver vectors).
pub(crate) const BYTES_PER_PARTICLE: f64 = 1024.0;
/// Scenes estimated above this are refused before sampling (lower where
/// the machine has less memory, see [`memory_limit_bytes`]).
pub(crate) const MEMORY_LIMIT_BYTES: f64 = 20e9;

/// The machine's physical memory in bytes (Linux `/proc/meminfo`), if known.
fn physical_memory_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    (kb.is_finite() && kb > 0.0).then_some(kb * 1024.0)
}

/// The memory a scene may need: [`MEMORY_LIMIT_BYTES`], or the machine's
/// physical memory where that is less.
pub(crate) fn memory_limit_bytes() -> f64 {
    static LIMIT: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
    *LIMIT.get_or_init(|| {
        physical_memory_bytes().map_or(MEMORY_LIMIT_BYTES, |m| m.min(MEMORY_LIMIT_BYTES))
    })
}

/// Particles per axis (as floats, so huge counts do not overflow).
pub(crate) fn axis_counts(
    min: &Vector3<f64>,
    max: &Vector3<f64>,
    particle_radius: f64,
) -> [f64; 3] {
    let d = 2.0 * particle_radius;
    std::array::from_fn(|a| (((max[a] - min[a]) / d).round() - 1.0).max(0.0))
}

/// A block's lattice: particles per axis (as floats), the first point and
/// the spacing `2r`.
pub(crate) struct Lattice {
    pub counts: [f64; 3],
    pub first: Vector3<f64>,
    pub spacing: f64,
}

/// Per axis, the range `[from, to)` of lattice indices (as floats) to visit.
type Window = [(f64, f64); 3];

impl Lattice {
    /// The lattice of a box, centred in it (see [`sample_block`]).
    pub(crate) fn of(min: &Vector3<f64>, max: &Vector3<f64>, particle_radius: f64) -> Self {
        let spacing = 2.0 * particle_radius;
        let counts = axis_counts(min, max, particle_radius);
        let span = Vector3::from_fn(|a, _| (counts[a] - 1.0).max(0.0) * spacing);
        Self {
            counts,
            first: (min + max - span) * 0.5,
            spacing,
        }
    }

    /// The last point (meaningful where every count is positive).
    pub(crate) fn last(&self) -> Vector3<f64> {
        Vector3::from_fn(|a, _| self.first[a] + (self.counts[a] - 1.0).max(0.0) * self.spacing)
    }

    fn point(&self, i: usize, j: usize, k: usize) -> Vector3<f64> {
        self.first + Vector3::new(i as f64, j as f64, k as f64) * self.spacing
    }

    fn everything(&self) -> Window {
        self.counts.map(|n| (0.0, n))
    }

    /// The indices of the points in the box `lo..hi`, widened by one point
    /// on each side against round-off.
    fn within(&self, lo: &Vector3<f64>, hi: &Vector3<f64>) -> Window {
        std::array::from_fn(|a| {
            let from = ((lo[a] - self.first[a]) / self.spacing).floor() - 1.0;
            let to = ((hi[a] - self.first[a]) / self.spacing).ceil() + 2.0;
            let from = from.clamp(0.0, self.counts[a]);
            (from, to.clamp(from, self.counts[a]))
        })
    }
}

/// The lattice points a block's sampling visits: all of them, or for a
/// shape that keeps its inside only those in the shape's bounding box.
fn window(block: &BlockSpec, lattice: &Lattice) -> Window {
    match &block.shape {
        Some(shape) if shape.keep == Keep::Inside => {
            let (lo, hi) = shape.helix.bounds();
            lattice.within(&lo, &hi)
        }
        _ => lattice.everything(),
    }
}

/// Number of particles a block gets, or for a block with a shape an upper
/// bound: the lattice points sampling visits (it tests each one).
pub(crate) fn block_count(block: &BlockSpec, particle_radius: f64) -> f64 {
    let lattice = Lattice::of(&block.min, &block.max, particle_radius);
    window(block, &lattice).iter().map(|(a, b)| b - a).product()
}

/// Whether a shape that keeps its inside may reach beyond the block's
/// lattice (its bounding box reaches a lattice point beyond the last one on
/// some side), so that the block's box cuts part of it off.
pub(crate) fn shape_is_clipped(block: &BlockSpec, particle_radius: f64) -> bool {
    let Some(shape) = block.shape.as_ref().filter(|s| s.keep == Keep::Inside) else {
        return false;
    };
    let lattice = Lattice::of(&block.min, &block.max, particle_radius);
    let (lo, hi) = shape.helix.bounds();
    let last = lattice.last();
    (0..3)
        .any(|a| lo[a] <= lattice.first[a] - lattice.spacing || hi[a] >= last[a] + lattice.spacing)
}

/// Boundary particles a body gets: exactly the lattice points that
/// [`crate::boundary::sample_box`] puts on a box's surface (segments of at
/// most `2r` per edge, which a thin long box has many more of than its area
/// says), else one per `(2r)²` of surface.
pub(crate) fn body_count(shape: &Shape, particle_radius: f64) -> f64 {
    let d = 2.0 * particle_radius;
    match shape.extents() {
        Some(e) => {
            // Segments per axis as the sampler counts them (an upper bound
            // by one where round-off decides).
            let n: [f64; 3] = std::array::from_fn(|a| {
                let l = e[a];
                if l > 0.0 {
                    (l / d).ceil().max(1.0)
                } else {
                    0.0
                }
            });
            let all: f64 = n.iter().map(|k| k + 1.0).product();
            let inner: f64 = n.iter().map(|k| (k - 1.0).max(0.0)).product();
            all - inner
        }
        None => shape.area() / (d * d),
    }
}

/// Refuse `count` particles if they would need more than the memory limit;
/// the message gives the estimate.
pub(crate) fn check_memory(
    path: &str,
    value: Option<String>,
    count: f64,
    what: &str,
    particle_radius: f64,
) -> Result<(), SceneError> {
    let bytes = count * BYTES_PER_PARTICLE;
    let limit = memory_limit_bytes();
    if bytes.is_finite() && bytes <= limit {
        return Ok(());
    }
    let message = if count.is_finite() && bytes.is_finite() {
        format!(
            "{what} would need ~{count:.3e} particles at particle radius {particle_radius} m, \
             ~{:.3e} GB at ~1 KB per particle (limit {:.1} GB); use a larger particle radius",
            bytes / 1e9,
            limit / 1e9
        )
    } else {
        // Sizes near the largest float overflow the estimate itself.
        format!(
            "{what} would need more particles than can be counted at particle radius \
             {particle_radius} m (its size overflows; limit {:.1} GB); use a smaller size",
            limit / 1e9
        )
    };
    let e = SceneError::new(SceneErrorKind::TooLarge, path, message);
    Err(match value {
        Some(v) => e.with_value(v),
        None => e,
    })
}

/// Particle positions of a block: x outermost, z innermost (as the reference).
/// The caller has checked the count with [`check_memory`].
///
/// The count per axis is the reference's (docs/model.md §1); the lattice is
/// centred in the block, which puts the first particle at `start + 2r`
/// exactly when `(end - start)/2r` is a whole number (every reference scene
/// at its own radius). Otherwise, e.g. with a coarser `--radius`, the
/// reference rule would leave a gap of only r on the far side and start the
/// particles next to a wall compressed (Akinci boundaries count the wall
/// layer fully), so the rounding slack is split between both sides.
///
/// A block with a shape keeps the points of this lattice that the shape
/// keeps, in the same order.
pub(crate) fn sample_block(block: &BlockSpec, particle_radius: f64) -> Vec<Vector3<f64>> {
    let lattice = Lattice::of(&block.min, &block.max, particle_radius);
    let [(i0, i1), (j0, j1), (k0, k1)] =
        window(block, &lattice).map(|(a, b)| (a as usize, b as usize));
    let mut out = Vec::with_capacity((i1 - i0) * (j1 - j0) * (k1 - k0));
    for i in i0..i1 {
        for j in j0..j1 {
            for k in k0..k1 {
                let p = lattice.point(i, j, k);
                if block.shape.as_ref().map_or(true, |s| s.keeps(&p)) {
                    out.push(p);
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block(min: [f64; 3], max: [f64; 3]) -> BlockSpec {
        BlockSpec {
            path: "FluidBlocks[0]".into(),
            material: 0,
            min: Vector3::from(min),
            max: Vector3::from(max),
            shape: None,
        }
    }

    #[test]
    fn counts_follow_the_reference_rule() {
        // 0.99 / 0.02 = 49.5 rounds up: 49 particles.
        let b = block([-0.47, 0.01, -0.47], [0.47, 1.0, 0.47]);
        assert_eq!(axis_counts(&b.min, &b.max, 0.01), [46.0, 49.0, 46.0]);
        let p = sample_block(&b, 0.01);
        assert_eq!(p.len(), 46 * 49 * 46);
        // A whole number of spacings (x, z): the first particle at start + 2r,
        // as the reference. 49.5 spacings (y): the slack is split, so the
        // lattice sits r/2 lower than the reference's and both gaps are 1.5r.
        assert!((p[0] - Vector3::new(-0.45, 0.025, -0.45)).norm() < 1e-12);
        let last = p[p.len() - 1];
        assert!((last - Vector3::new(0.45, 0.985, 0.45)).norm() < 1e-12);
    }

    #[test]
    fn thin_blocks_are_empty_and_huge_ones_are_refused() {
        let b = block([0.0; 3], [0.01, 1.0, 1.0]);
        assert_eq!(block_count(&b, 0.01), 0.0);
        let b = block([0.0; 3], [10.0; 3]);
        let e =
            check_memory("FluidBlocks[0]", None, block_count(&b, 1e-4), "block", 1e-4).unwrap_err();
        assert_eq!(e.kind, SceneErrorKind::TooLarge);
        assert!(e.to_string().contains("GB"));
    }
}
