//! A block's optional `shape`: of the block's lattice (docs/model.md §1) only the
//! points inside the shape are kept (`"keep": "inside"`, the default), or
//! only those outside it (`"outside"`: e.g. water around a solid of that
//! shape). The one shape so far is the twisted helix ([`Helix`], a fusilli):
//!
//! ```json
//! "shape": { "type": "helix", "center": [0, 0.45, 0], "axis": [1, 0, 0],
//!            "length": 2.05, "radius": 0.33, "thickness": 0.14,
//!            "turns": 1.5, "blades": 3, "keep": "inside" }
//! ```
//!
//! `center` is in the block's coordinates: the block's `translation` moves
//! it too.

use super::blocks::fmt_vec;
use super::error::{quoted, SceneError};
use super::helix::{max_thickness, Helix, MAX_BLADES, MIN_BLADES};
use super::json::{Notes, Obj};
use nalgebra::Vector3;

type Result<T> = std::result::Result<T, SceneError>;

const SHAPE_KEYS: &[&str] = &[
    "type",
    "center",
    "axis",
    "length",
    "radius",
    "thickness",
    "turns",
    "blades",
    "keep",
];

/// Which lattice points of the block a shape keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Keep {
    Inside,
    Outside,
}

#[derive(Clone, Debug, PartialEq)]
pub(crate) struct BlockShape {
    /// JSON path, e.g. `FluidBlocks[1].shape`.
    pub path: String,
    pub helix: Helix,
    pub keep: Keep,
}

impl BlockShape {
    /// Whether the block keeps its lattice point `p`.
    pub(crate) fn keeps(&self, p: &Vector3<f64>) -> bool {
        self.helix.contains(p) == (self.keep == Keep::Inside)
    }
}

fn positive(s: &Obj, key: &str) -> Result<f64> {
    let x = s
        .num(key)?
        .ok_or_else(|| SceneError::missing(&s.key_path(key)))?;
    s.ensure(x > 0.0, key, x, "must be positive")?;
    Ok(x)
}

/// The `shape` of block `b`, if it has one; `translation` is the block's.
pub(crate) fn parse_shape(
    b: &Obj,
    translation: &Vector3<f64>,
    notes: &mut Notes,
) -> Result<Option<BlockShape>> {
    let Some(s) = b.object("shape")? else {
        return Ok(None);
    };
    notes.unused.note(&s, SHAPE_KEYS);
    let kind = s.req_string("type")?;
    if kind != "helix" {
        return Err(SceneError::unsupported(
            &s.key_path("type"),
            quoted(kind),
            "the only block shape is \"helix\"",
        ));
    }
    let center = s.req_vec3("center")?;
    let axis = s.req_vec3("axis")?;
    // Scaled to a largest component of 1 first, so that neither tiny nor
    // huge components under- or overflow when the helix normalises it.
    let largest = axis.amax();
    if largest == 0.0 {
        return Err(SceneError::invalid(
            &s.key_path("axis"),
            fmt_vec(&axis),
            "must be a non-zero direction",
        ));
    }
    let axis = axis / largest;
    let length = positive(&s, "length")?;
    let radius = positive(&s, "radius")?;
    let blades = s.int_or("blades", 2)?;
    s.ensure(
        (MIN_BLADES..=MAX_BLADES).contains(&blades),
        "blades",
        blades as f64,
        &format!("must be a whole number from {MIN_BLADES} to {MAX_BLADES}"),
    )?;
    let blades = blades as u32;
    let thickness = positive(&s, "thickness")?;
    let widest = max_thickness(radius, blades);
    s.ensure(
        thickness < widest,
        "thickness",
        thickness,
        &format!(
            "must be less than 2·radius·sin(π/blades) = {widest:.6} m \
             (wider blades merge into a solid core)"
        ),
    )?;
    let turns = s
        .num("turns")?
        .ok_or_else(|| SceneError::missing(&s.key_path("turns")))?;
    let keep = s.choice(
        "keep",
        &[("inside", Keep::Inside), ("outside", Keep::Outside)],
        Keep::Inside,
    )?;
    let helix = Helix::new(
        center + translation,
        axis,
        length,
        radius,
        thickness,
        turns,
        blades,
    );
    let (lo, hi) = helix.bounds();
    let twist = std::f64::consts::TAU * turns / length;
    if !(lo.iter().chain(hi.iter()).all(|c| c.is_finite()) && twist.is_finite()) {
        return Err(SceneError::invalid(
            s.path(),
            format!("{}..{}", fmt_vec(&lo), fmt_vec(&hi)),
            "center, length and radius (translated), or turns per length, overflow to infinity",
        ));
    }
    Ok(Some(BlockShape {
        path: s.path().to_string(),
        helix,
        keep,
    }))
}
