//! The `RigidBodies` array: static boxes (the built-in unit cube
//! `UnitBox.obj`, no mesh file is read), containers or obstacles, sampled
//! with boundary particles (MODEL.md §1).

use super::blocks::fmt_vec;
use super::error::{quoted, SceneError};
use super::json::{Notes, Obj};
use crate::boundary::{Geometry, Shape};
use nalgebra::Vector3;
use std::path::Path;

type Result<T> = std::result::Result<T, SceneError>;

const BODY_KEYS: &[&str] = &[
    "geometryFile",
    "translation",
    "scale",
    "rotationAngle",
    "isDynamic",
    "isWall",
    "mapInvert",
];

/// The only geometry file understood: a unit cube centred at the origin.
const UNIT_BOX: &str = "UnitBox.obj";

/// One boundary body and its JSON path.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct BodySpec {
    pub path: String,
    pub shape: Shape,
}

impl BodySpec {
    /// The body's box, for messages.
    pub(crate) fn extent(&self) -> String {
        match self.shape.geometry {
            Geometry::Box { min, max } => format!("{}..{}", fmt_vec(&min), fmt_vec(&max)),
            _ => format!("{:?}", self.shape.geometry),
        }
    }
}

pub(crate) fn parse_bodies(root: &Obj, notes: &mut Notes) -> Result<Vec<BodySpec>> {
    root.array("RigidBodies")?
        .into_iter()
        .map(|item| parse_body(&item.obj()?, notes))
        .collect()
}

fn parse_body(b: &Obj, notes: &mut Notes) -> Result<BodySpec> {
    notes.unused.note(b, BODY_KEYS);
    let file = b.req_string("geometryFile")?;
    let file_name = Path::new(file).file_name().and_then(|f| f.to_str());
    if file_name != Some(UNIT_BOX) {
        return Err(SceneError::unsupported(
            &b.key_path("geometryFile"),
            quoted(file),
            "only the built-in UnitBox.obj is supported (no mesh files are read)",
        ));
    }
    if b.boolean_or("isDynamic", false)? {
        return Err(SceneError::unsupported(
            &b.key_path("isDynamic"),
            true,
            "dynamic rigid bodies are not supported yet",
        ));
    }
    let angle = b.num_or("rotationAngle", 0.0)?;
    if angle != 0.0 {
        return Err(SceneError::unsupported(
            &b.key_path("rotationAngle"),
            angle,
            "rotated boxes are not supported (rotationAngle must be 0)",
        ));
    }
    let translation = b.vec3_or("translation", Vector3::zeros())?;
    let scale = b.vec3_or("scale", Vector3::repeat(1.0))?;
    if scale.iter().any(|&s| s <= 0.0) {
        return Err(SceneError::invalid(
            &b.key_path("scale"),
            fmt_vec(&scale),
            "must be positive on every axis",
        ));
    }
    let is_wall = b.boolean_or("isWall", false)?;
    let invert = b.boolean_or("mapInvert", false)?;
    if is_wall != invert {
        notes.warnings.push(format!(
            "{}: isWall and mapInvert differ; sampled as an obstacle (seen from outside)",
            b.path()
        ));
    }
    let min = translation - scale * 0.5;
    let max = translation + scale * 0.5;
    if !(min.iter().chain(max.iter()).all(|c| c.is_finite())) {
        return Err(SceneError::invalid(
            b.path(),
            format!("{}..{}", fmt_vec(&min), fmt_vec(&max)),
            "translation and scale overflow to infinity",
        ));
    }
    let shape = if is_wall && invert {
        Shape::container_box(min, max)
    } else {
        Shape::obstacle_box(min, max)
    };
    Ok(BodySpec {
        path: b.path().to_string(),
        shape,
    })
}
