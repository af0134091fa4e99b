//! Scene files in SPlisHSPlasH's JSON format (the subset the reference scenes
//! and this project's built-in scenes use), turned into a [`World`]:
//! `Configuration` (+ its `PIISPH` block), `Materials`, `FluidBlocks`
//! sampled as docs/model.md §1 says (optionally cut to a procedural `shape`, a
//! twisted helix), `RigidBodies` (boxes, static or kinematic with a
//! prescribed `motion`) sampled with Akinci boundary particles (§1), and an
//! optional one-line `Description`. The keys of the physics terms are the
//! caller's: the loader reads the [`TermKeys`] it is handed into
//! [`Settings::params`](crate::world::Settings::params) (keys below
//! `Configuration`), each porous solid's
//! [`SolidParams::params`](crate::material::SolidParams::params) and each
//! fluid's [`FluidParams::params`](crate::material::FluidParams::params)
//! (keys of a material), and runs their checks.
//!
//! Parsing walks `serde_json::Value`s so that every error names the file,
//! the JSON path of the key and its value, on one line ([`SceneError`]).
//! Keys this project does not use are listed once each in one warning.

mod blocks;
mod bodies;
mod config;
mod error;
mod helix;
mod json;
mod materials;
mod placement;
mod sample;
mod shape;
mod term_keys;
#[cfg(test)]
mod tests;

pub use error::{SceneError, SceneErrorKind};

use crate::boundary::{build_boundary_set, Shape};
use crate::material::{Aabb, MaterialKind};
use crate::neighbors::SearchKind;
use crate::params::TermKeys;
use crate::particles::ParticleSet;
use crate::world::{SolveMode, World};
use json::{Notes, Obj};
use nalgebra::Vector3;
use serde_json::Value;
use std::path::Path;

/// Command-line overrides applied on top of a scene file.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SceneOverrides {
    /// Another particle radius: same layout, other particle count.
    pub particle_radius: Option<f64>,
    /// Another non-pressure solve mode (docs/model.md §5).
    pub mode: Option<SolveMode>,
}

/// A loaded scene: the world at t = 0 and what the loader has to say.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    pub world: World,
    /// One line each: ignored keys (one line for all), stand-ins, empty blocks.
    pub warnings: Vec<String>,
    /// The file's top-level `Description`, if any.
    pub description: Option<String>,
}

/// Top-level keys this project reads.
const ROOT_KEYS: &[&str] = &[
    "Description",
    "Configuration",
    "Materials",
    "FluidBlocks",
    "RigidBodies",
];
/// Top-level blocks that would add particles or motion this project cannot
/// create: refused rather than ignored.
const UNSUPPORTED_BLOCKS: &[&str] = &[
    "FluidModels",
    "Emitters",
    "AnimationFields",
    "TriangleModels",
];

/// Scene files larger than this are refused before reading (the reference
/// scenes are a few KB).
pub const MAX_SCENE_FILE_BYTES: u64 = 64 << 20;

/// Read and load a scene file, with the term keys `keys` (those of every
/// term the caller may run: a key no entry declares is warned about as unused).
pub fn load_scene_file(
    path: &Path,
    overrides: &SceneOverrides,
    keys: &[TermKeys],
) -> Result<LoadedScene, SceneError> {
    let origin = path.display().to_string();
    let text = read_scene_text(path).map_err(|e| e.in_origin(&origin))?;
    load_scene_str(&text, &origin, overrides, keys)
}

/// The text of a scene file: a regular file of at most
/// [`MAX_SCENE_FILE_BYTES`] bytes of UTF-8.
fn read_scene_text(path: &Path) -> Result<String, SceneError> {
    let io = |message: String| SceneError::new(SceneErrorKind::Io, "", message);
    let meta =
        std::fs::metadata(path).map_err(|e| io(format!("cannot read the scene file: {e}")))?;
    if meta.is_dir() {
        return Err(io("cannot read the scene file: it is a directory".into()));
    }
    if !meta.is_file() {
        return Err(io(
            "cannot read the scene file: not a regular file (a device, pipe or socket)".into(),
        ));
    }
    if meta.len() > MAX_SCENE_FILE_BYTES {
        return Err(io(format!(
            "the scene file has {} bytes, more than the {} MiB a scene file may have",
            meta.len(),
            MAX_SCENE_FILE_BYTES >> 20
        )));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| {
            use std::io::Read;
            f.take(MAX_SCENE_FILE_BYTES + 1).read_to_end(&mut bytes)
        })
        .map_err(|e| io(format!("cannot read the scene file: {e}")))?;
    if bytes.len() as u64 > MAX_SCENE_FILE_BYTES {
        return Err(io(format!(
            "the scene file is larger than the {} MiB a scene file may have",
            MAX_SCENE_FILE_BYTES >> 20
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let text = String::from_utf8_lossy(&e.as_bytes()[..at]);
        let line = text.matches('\n').count() + 1;
        let column = text.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        SceneError::new(
            SceneErrorKind::Syntax,
            "",
            format!(
                "not UTF-8 text: invalid byte 0x{:02x} at line {line}, column {column} \
                 (byte offset {at})",
                e.as_bytes()[at]
            ),
        )
    })
}

/// Load a scene from JSON text; `origin` names it in messages (a file name)
/// and its file stem becomes the world's name; `keys` as for [`load_scene_file`].
pub fn load_scene_str(
    text: &str,
    origin: &str,
    overrides: &SceneOverrides,
    keys: &[TermKeys],
) -> Result<LoadedScene, SceneError> {
    // A byte order mark (as some Windows editors write) is not an error.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    load(text, origin, overrides, keys).map_err(|e| e.in_origin(origin))
}

/// A hash of the positions of a block, bit for bit.
fn sites_hash(positions: &[Vector3<f64>]) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for p in positions {
        p.iter().for_each(|c| c.to_bits().hash(&mut h));
    }
    h.finish()
}

/// The scene's JSON, and the paths of keys given twice in one object (of
/// which the last is used).
fn parse_json(text: &str) -> Result<(Value, Vec<String>), SceneError> {
    json::parse_noting_duplicates(text).map_err(|e| {
        let full = e.to_string();
        let suffix = format!(" at line {} column {}", e.line(), e.column());
        let msg = full.strip_suffix(&suffix).unwrap_or(&full);
        SceneError::new(
            SceneErrorKind::Syntax,
            "",
            format!(
                "JSON syntax error at line {}, column {}: {msg}",
                e.line(),
                e.column()
            ),
        )
    })
}

fn load(
    text: &str,
    origin: &str,
    overrides: &SceneOverrides,
    keys: &[TermKeys],
) -> Result<LoadedScene, SceneError> {
    let (value, duplicates) = parse_json(text)?;
    let root = Obj::new(&value, String::new())?;
    let mut notes = Notes::default();
    if !duplicates.is_empty() {
        notes.warnings.push(format!(
            "keys given twice in one object (the last value is used): {}",
            duplicates.join(", ")
        ));
    }
    notes
        .unused
        .note(&root, &[ROOT_KEYS, UNSUPPORTED_BLOCKS].concat());
    for key in UNSUPPORTED_BLOCKS {
        let given = match root.raw(key) {
            Some(Value::Array(a)) => !a.is_empty(),
            Some(Value::Object(o)) => !o.is_empty(),
            Some(Value::Null) | None => false,
            Some(_) => true,
        };
        if given {
            return Err(SceneError::new(
                SceneErrorKind::Unsupported,
                key,
                "this project does not support this block",
            ));
        }
    }
    // One line, as `sph scenes` lists it.
    let description = root
        .string("Description")?
        .map(|d| d.split_whitespace().collect::<Vec<_>>().join(" "));

    let config = config::parse_configuration(&root, keys, &mut notes)?;
    let mut settings = config.settings.clone();
    let r = match overrides.particle_radius {
        Some(r) => {
            if let Some(problem) = config::radius_problem(r) {
                return Err(SceneError::invalid("overrides.particle_radius", r, problem));
            }
            r
        }
        None => config.particle_radius,
    };
    if let Some(mode) = overrides.mode {
        settings.mode = mode;
    }
    notes.warnings.extend(config.ignored_by_mode(settings.mode));

    let (materials, material_mode_keys) = materials::parse_materials(&root, keys, &mut notes)?;
    notes.warnings.extend(term_keys::ignored_by_mode(
        &material_mode_keys,
        settings.mode,
    ));
    for term in keys.iter().filter(|t| t.modes.contains(&settings.mode)) {
        if let Some(check) = term.check_materials {
            check(&settings.params, &materials).map_err(|e| {
                config::param_error(root.object("Configuration").ok().flatten().as_ref(), e)
            })?;
        }
    }
    let blocks = blocks::parse_blocks(&root, &materials, &mut notes)?;
    let bodies = bodies::parse_bodies(&root, &mut notes)?;

    // Refuse what would not fit before sampling anything.
    let mut total = 0.0;
    for b in &blocks {
        let n = sample::block_count(b, r);
        sample::check_memory(&b.path, Some(b.extent()), n, "this block", r)?;
        total += n;
    }
    for b in &bodies {
        let n = sample::body_count(&b.shape, r);
        sample::check_memory(&b.path, Some(b.extent()), n, "this body's boundary", r)?;
        total += n;
    }
    sample::check_memory("", None, total, "the scene", r)?;

    let v0 = (2.0 * r).powi(3);
    let mut fluid = ParticleSet::default();
    let mut solid = ParticleSet::default();
    let mut objects = 0u32;
    // The sites of each block so far, to find blocks that repeat one.
    let mut sampled: Vec<(u64, &str)> = Vec::new();
    for b in &blocks {
        if sample::shape_is_clipped(b, r) {
            let shape = b.shape.as_ref().map_or("", |s| s.path.as_str());
            notes.warnings.push(format!(
                "{shape} reaches beyond the lattice of {} {} at particle radius {r}: \
                 the part outside is cut off",
                b.path,
                b.extent()
            ));
        }
        let positions = sample::sample_block(b, r);
        if positions.is_empty() {
            notes.warnings.push(match &b.shape {
                None => format!(
                    "{} is too thin for particle radius {r}: no particles",
                    b.path
                ),
                Some(s) => format!(
                    "{}: no lattice point of {} at particle radius {r} is kept: no particles",
                    s.path, b.path
                ),
            });
            continue;
        }
        let sites = sites_hash(&positions);
        if let Some((_, first)) = sampled.iter().find(|(h, _)| *h == sites) {
            notes.warnings.push(format!(
                "{} puts its {} particles on the same sites as {first}: two particles \
                 on every site (twice the mass there)",
                b.path,
                positions.len()
            ));
        }
        sampled.push((sites, &b.path));
        placement::check_placement(b, &positions, &bodies, r)?;
        let material = materials.get(b.material);
        let mass = material.density0 * v0;
        match &material.kind {
            MaterialKind::Fluid(_) => {
                for p in positions {
                    fluid.push(b.material, 0, p, mass);
                }
            }
            MaterialKind::PorousSolid(params) => {
                for p in positions {
                    solid.push(b.material, objects, p, mass);
                    let fixed = params.fixed_boxes.iter().any(|f| f.contains(&p));
                    if let Some(last) = solid.fixed.last_mut() {
                        *last = fixed;
                    }
                }
                objects += 1;
            }
        }
    }
    if fluid.is_empty() && solid.is_empty() {
        return Err(SceneError::new(
            SceneErrorKind::Empty,
            "FluidBlocks",
            format!("the scene has no fluid or solid particles at particle radius {r}"),
        ));
    }

    let shapes: Vec<Shape> = bodies.iter().map(|b| b.shape).collect();
    let mut search = SearchKind::default().create();
    let mut boundary = build_boundary_set(&shapes, r, search.as_mut())
        .map_err(|e| SceneError::new(SceneErrorKind::Invalid, "RigidBodies", e.to_string()))?;
    if bodies.iter().any(|b| b.motion.is_some()) {
        boundary.motions = bodies.iter().map(|b| b.motion.clone()).collect();
    }

    if let Some(line) = notes.unused.warning() {
        notes.warnings.insert(0, line);
    }
    let name = Path::new(origin)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or(origin)
        .to_string();
    let world = World {
        name,
        particle_radius: r,
        materials,
        fluid,
        solid,
        boundary,
        settings,
        domain: domain(&shapes, r),
    };
    Ok(LoadedScene {
        world,
        warnings: notes.warnings,
        description,
    })
}

/// The union of the containers' insides, padded by `2r` (None without a container).
fn domain(shapes: &[Shape], r: f64) -> Option<Aabb> {
    let pad = Vector3::repeat(2.0 * r);
    shapes
        .iter()
        .filter_map(Shape::inside_bounds)
        .map(|(min, max)| Aabb::new(min - pad, max + pad))
        .reduce(|a, b| Aabb::new(a.min.inf(&b.min), a.max.sup(&b.max)))
}
