//! The scene catalogue in `scenes/` (scenes/README.md): every file loads
//! without errors or warnings and has a one-line Description; the paper's
//! scenes carry Table 1's parameters (supplement, SI units) in each variant;
//! each `paper.json` is its `default.json` at Table 1's radius, with Table 2's
//! particle counts within 10 %; the default variants fit a 2-core run; the
//! kinematic scenes (sponge, propeller) have moving bodies and a CFL step.
//!
//! Counts are checked twice: the loader's against the sampling rule computed
//! from the JSON (docs/model.md §1; for blocks cut to a helix, against its
//! analytic volume within a few %), and the loader's against Table 2.
//! Loading every file, the paper files at full resolution (~3M particles in
//! all), takes a few seconds in release builds and about a GB.

use serde_json::Value;
use sph_core::material::MaterialKind;
use sph_core::scene::{load_scene_file, LoadedScene, SceneOverrides};
use sph_core::world::{SolveMode, TimeStepControl};
use sph_elastic::ElasticParams;
use sph_fluid::FluidViscosity;
use sph_porous::{ADHESION, ADHESION_FALLOFF, DRAG};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes")
}

/// Every `.json` below `scenes/` as (name without `.json`, path), sorted.
fn scene_files() -> Vec<(String, PathBuf)> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<(String, PathBuf)>) {
        let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        for entry in entries {
            let path = entry.expect("directory entry").path();
            if path.is_dir() {
                walk(root, &path, out);
            } else if path.extension().is_some_and(|e| e == "json") {
                let rel = path
                    .strip_prefix(root)
                    .expect("below root")
                    .with_extension("");
                let name = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect::<Vec<_>>()
                    .join("/");
                out.push((name, path));
            }
        }
    }
    let root = scenes_dir();
    let mut out = Vec::new();
    walk(&root, &root, &mut out);
    out.sort();
    assert!(
        out.len() >= 30,
        "only {} scene files in {}",
        out.len(),
        root.display()
    );
    out
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn is_paper(name: &str) -> bool {
    name.ends_with("/paper")
}

fn radius(scene: &Value) -> f64 {
    scene["Configuration"]["particleRadius"]
        .as_f64()
        .expect("Configuration.particleRadius")
}

fn vec3(v: &Value, default: f64) -> [f64; 3] {
    match v.as_array() {
        Some(a) => std::array::from_fn(|i| a[i].as_f64().expect("number")),
        None => [default; 3],
    }
}

/// Analytic volume of a block's helix `shape` (its JSON keys): `n` strips
/// `radius × thickness` from the axis, less the overlap of neighbouring
/// strips next to it, `n (t/2)² cot(π/n)`, times the length.
fn helix_volume(shape: &Value) -> f64 {
    let key = |k: &str| shape[k].as_f64().unwrap_or_else(|| panic!("shape.{k}"));
    let n = shape["blades"].as_f64().unwrap_or(2.0);
    let (length, radius, thickness) = (key("length"), key("radius"), key("thickness"));
    let overlap = n * (thickness / 2.0).powi(2) / (std::f64::consts::PI / n).tan();
    (n * radius * thickness - overlap) * length
}

/// (fluid, solid) particle counts of a scene file at radius `r`, from the
/// JSON alone: per block and axis `round((end - start)/2r) - 1` (`scale`
/// applied first), summed over fluid and solid materials; and whether they
/// are exact. A block with a helix `shape` gets its analytic volume over
/// `(2r)³` (`"keep": "outside"`: the box's count less that), an estimate.
fn json_counts(scene: &Value, r: f64) -> (f64, f64, bool) {
    let fluid_ids: HashSet<&str> = scene["Materials"]
        .as_array()
        .expect("Materials")
        .iter()
        .filter(|m| m["PIISPH"]["isFluid"].as_bool().unwrap_or(true))
        .map(|m| m["id"].as_str().expect("id"))
        .collect();
    let (mut fluid, mut solid, mut exact) = (0.0, 0.0, true);
    for b in scene["FluidBlocks"].as_array().expect("FluidBlocks") {
        let (start, end) = (vec3(&b["start"], 0.0), vec3(&b["end"], 0.0));
        // `translation` moves a block, it does not change its count.
        let scale = vec3(&b["scale"], 1.0);
        let boxed: f64 = (0..3)
            .map(|a| {
                let len = (end[a] - start[a]) * scale[a];
                ((len / (2.0 * r)).round() - 1.0).max(0.0)
            })
            .product();
        let n = match b.get("shape") {
            None => boxed,
            Some(shape) => {
                exact = false;
                let inside = helix_volume(shape) / (2.0 * r).powi(3);
                match shape["keep"].as_str().unwrap_or("inside") {
                    "inside" => inside,
                    "outside" => boxed - inside,
                    other => panic!("shape.keep {other}"),
                }
            }
        };
        if fluid_ids.contains(b["id"].as_str().expect("id")) {
            fluid += n;
        } else {
            solid += n;
        }
    }
    (fluid, solid, exact)
}

/// Loader warnings other than the volume-map stand-in.
fn unexpected_warnings(loaded: &LoadedScene) -> Vec<&String> {
    loaded
        .warnings
        .iter()
        .filter(|w| !w.contains("volume maps"))
        .collect()
}

/// Every scene file loaded once, at its own radius (all of them together
/// take a few seconds in release builds on 2 cores, fusilli/paper's ~1.1M
/// and siggraph/paper's ~670K particles included).
fn loaded() -> &'static Vec<(String, Value, LoadedScene)> {
    static LOADED: OnceLock<Vec<(String, Value, LoadedScene)>> = OnceLock::new();
    LOADED.get_or_init(|| {
        scene_files()
            .into_iter()
            .map(|(name, path)| {
                let json = read_json(&path);
                let scene = load_scene_file(
                    &path,
                    &SceneOverrides::default(),
                    &sph_solve::terms::scene_keys(),
                )
                .unwrap_or_else(|e| panic!("{e}"));
                (name, json, scene)
            })
            .collect()
    })
}

#[test]
fn every_scene_file_loads_cleanly_with_a_description() {
    for (name, json, scene) in loaded() {
        let warnings = unexpected_warnings(scene);
        assert!(warnings.is_empty(), "{name}: warnings {warnings:?}");
        let raw = json["Description"]
            .as_str()
            .unwrap_or_else(|| panic!("{name}: no Description"));
        assert!(
            !raw.trim().is_empty() && !raw.contains('\n'),
            "{name}: Description must be one non-empty line"
        );
        assert_eq!(scene.description.as_deref(), Some(raw.trim()), "{name}");

        // The loader's counts are the JSON rule's; with helix shapes the
        // analytic volume's within a few % (docs/model.md §1: V⁰ = (2r)³).
        let r = scene.world.particle_radius;
        let (fluid, solid, exact) = json_counts(json, r);
        let loaded = (scene.world.fluid.len(), scene.world.solid.len());
        if exact {
            assert_eq!(
                loaded,
                (fluid as usize, solid as usize),
                "{name} at r = {r}: loader vs the rule round((end-start)/2r)-1"
            );
        } else {
            for (what, n, want) in [("fluid", loaded.0, fluid), ("solid", loaded.1, solid)] {
                let off = n as f64 / want - 1.0;
                assert!(
                    off.abs() <= 0.04,
                    "{name} at r = {r}: {n} {what} particles, the shapes' volume says \
                     {want:.0} ({:+.1} %)",
                    100.0 * off
                );
            }
        }
        // Where the file has blocks of a kind, the world has particles of it.
        let has_solid_material = json["Materials"]
            .as_array()
            .expect("Materials")
            .iter()
            .any(|m| m["PIISPH"]["isFluid"] == Value::Bool(false));
        assert!(loaded.0 > 0, "{name}: no fluid particles");
        assert_eq!(loaded.1 > 0, has_solid_material, "{name}: solid particles");
    }
}

/// Table 1 (SI units) for one file of the catalogue.
#[derive(Clone, Copy, Debug)]
struct Table1 {
    solid_density: f64,
    porosity: f64,
    youngs_modulus: f64,
    poissons_ratio: f64,
    adhesion: f64,
    falloff: f64,
    drag: f64,
    /// Fixed Δt; None: the CFL step of sponge and propeller.
    time_step: Option<f64>,
    /// Kinematic viscosity of the fluid (μ^f / ρ⁰_f).
    fluid_viscosity: f64,
    /// Pores may collapse (isCompressible, supplement Eq. 20).
    compressible: bool,
}

const BASE: Table1 = Table1 {
    solid_density: 0.0,
    porosity: 0.0,
    youngs_modulus: 0.0,
    poissons_ratio: 0.33,
    adhesion: 0.0,
    falloff: 0.0,
    drag: 0.0,
    time_step: Some(1e-3),
    fluid_viscosity: 0.02,
    compressible: false,
};

/// Table 1's values for a file name (`scene/variant`, `scene/default`,
/// `scene/paper`, or the old top-level copies); None for files outside the
/// paper's catalogue.
fn table1(name: &str) -> Option<Table1> {
    let (scene, variant) = match name {
        "capillary" => ("capillary", "default"),
        "seepage" => ("seepage", "default"),
        _ => name.split_once('/')?,
    };
    let default_variant = match scene {
        "porosity" => "phi0.6",
        "capillary" => "c500-eta0.5",
        "wall" => "drag5",
        "comparison" => "slow",
        "buoyancy" => "light",
        "seepage" => "drag10",
        "sponge" => "nu0.49",
        _ => "",
    };
    let v = if variant == "default" || variant == "paper" {
        default_variant
    } else {
        variant
    };
    let t = match (scene, v) {
        ("porosity", _) => Table1 {
            solid_density: 2000.0,
            porosity: match v {
                "phi0.4" => 0.4,
                "phi0.6" => 0.6,
                "phi0.8" => 0.8,
                _ => panic!("{name}: unknown variant"),
            },
            youngs_modulus: 250e3,
            drag: 5.0,
            ..BASE
        },
        ("capillary", _) => {
            let (adhesion, falloff) = match v {
                "c0-eta0" => (0.0, 0.0),
                "c2500-eta0.7" => (2500.0, 0.7),
                "c500-eta1.0" => (500.0, 1.0),
                "c500-eta0.5" => (500.0, 0.5),
                _ => panic!("{name}: unknown variant"),
            };
            Table1 {
                solid_density: 1000.0,
                porosity: 0.6,
                youngs_modulus: 250e3,
                adhesion,
                falloff,
                drag: 1.0,
                ..BASE
            }
        }
        ("wall", _) => Table1 {
            solid_density: 3000.0,
            porosity: 0.6,
            youngs_modulus: 750e3,
            drag: match v {
                "drag0.5" => 0.5,
                "drag5" => 5.0,
                "drag50" => 50.0,
                _ => panic!("{name}: unknown variant"),
            },
            ..BASE
        },
        // The ren2021 variants: Table 1's values with "*" (C, η, μ_por)
        // do not exist for the model of Ren et al. 2021 (left at 0).
        ("comparison", "ren-slow" | "ren-fast") => Table1 {
            solid_density: 1300.0,
            porosity: 0.6,
            youngs_modulus: 250e3,
            ..BASE
        },
        ("comparison", _) => Table1 {
            solid_density: 1300.0,
            porosity: 0.6,
            youngs_modulus: 250e3,
            adhesion: 1000.0,
            falloff: 1.0,
            drag: match v {
                "slow" => 5.0,
                "fast" => 0.5,
                _ => panic!("{name}: unknown variant"),
            },
            ..BASE
        },
        ("dam", "ren" | "ren-gravity") => Table1 {
            solid_density: 3000.0,
            porosity: 0.4,
            youngs_modulus: 1000e3,
            ..BASE
        },
        ("dam", _) => Table1 {
            solid_density: 3000.0,
            porosity: 0.4,
            youngs_modulus: 1000e3,
            drag: 5.0,
            ..BASE
        },
        ("buoyancy", _) => Table1 {
            solid_density: match v {
                "light" => 400.0,
                "medium" => 514.3,
                "heavy" => 700.0,
                _ => panic!("{name}: unknown variant"),
            },
            porosity: 0.55,
            youngs_modulus: 750e3,
            drag: 1.0,
            ..BASE
        },
        ("seepage", _) => {
            let (drag, adhesion, falloff) = match v {
                "drag10" => (10.0, 0.0, 0.0),
                "drag50" => (50.0, 0.0, 0.0),
                "c2500" => (10.0, 2500.0, 0.7),
                _ => panic!("{name}: unknown variant"),
            };
            Table1 {
                solid_density: 2000.0,
                porosity: 0.5,
                youngs_modulus: 500e3,
                adhesion,
                falloff,
                drag,
                ..BASE
            }
        }
        ("fusilli", _) => Table1 {
            solid_density: 1500.0,
            porosity: 0.8,
            youngs_modulus: 1e8,
            poissons_ratio: 0.4,
            adhesion: 2400.0,
            falloff: 0.88,
            drag: 1.0,
            ..BASE
        },
        ("siggraph", _) => Table1 {
            solid_density: 50000.0,
            porosity: 0.75,
            youngs_modulus: 1e10,
            poissons_ratio: 0.49,
            adhesion: 2000.0,
            falloff: 0.7,
            drag: 0.5,
            time_step: Some(5e-4),
            ..BASE
        },
        // μ^f 50 Pa s; compressible pores so that a squeeze can press water
        // out. `lambda0`: the reference code's elasticity, which drops λ
        // from the volume term (docs/model.md §3): its μ = E/(2(1+ν)) of Table 1
        // (83.9 kPa) and no λ, i.e. E = 2μ, ν = 0 (scenes/README.md).
        ("sponge", _) => Table1 {
            solid_density: 1000.0,
            porosity: 0.6,
            youngs_modulus: match v {
                "nu0.49" => 250e3,
                "lambda0" => 250e3 / 1.49,
                _ => panic!("{name}: unknown variant"),
            },
            poissons_ratio: if v == "lambda0" { 0.0 } else { 0.49 },
            adhesion: 1000.0,
            falloff: 0.7,
            drag: 0.5,
            time_step: None,
            fluid_viscosity: 0.05,
            compressible: true,
        },
        ("propeller", _) => Table1 {
            solid_density: 150.0,
            porosity: 0.55,
            youngs_modulus: 750e3,
            adhesion: 75.0,
            falloff: 0.8,
            drag: 1.0,
            time_step: None,
            ..BASE
        },
        _ => return None,
    };
    Some(t)
}

/// The scenes of the catalogue with their paper files: Table 1's radius and
/// Table 2's (fluid, solid) counts (None: the paper gives none).
const PAPER: &[(&str, f64, Option<(f64, f64)>)] = &[
    ("porosity", 0.01, Some((110.6e3, 110.6e3))),
    ("capillary", 0.01, Some((84.9e3, 104.7e3))),
    ("wall", 0.01, None),
    ("comparison", 0.01, Some((84.9e3, 104.0e3))),
    ("dam", 0.01, Some((32.0e3, 15.5e3))),
    ("buoyancy", 0.01, Some((242.0e3, 18.4e3))),
    ("seepage", 0.01, Some((110.6e3, 110.6e3))),
    ("siggraph", 0.0075, Some((425.3e3, 240.4e3))),
    ("sponge", 0.015, Some((61.5e3, 21.3e3))),
    ("propeller", 0.01, Some((875.0e3, 16.5e3))),
    ("fusilli", 0.0075, Some((1000.0e3, 78.7e3))),
];

/// Named variants each scene must have (besides default and paper).
const VARIANTS: &[(&str, &[&str])] = &[
    ("porosity", &["phi0.4", "phi0.6", "phi0.8"]),
    (
        "capillary",
        &["c0-eta0", "c2500-eta0.7", "c500-eta1.0", "c500-eta0.5"],
    ),
    ("wall", &["drag0.5", "drag5", "drag50"]),
    ("comparison", &["slow", "fast", "ren-slow", "ren-fast"]),
    ("dam", &["ren", "ren-gravity"]),
    ("buoyancy", &["light", "medium", "heavy"]),
    ("seepage", &["drag10", "drag50", "c2500"]),
    ("sponge", &["nu0.49", "lambda0"]),
];

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(1.0)
}

#[test]
fn the_catalogue_is_complete() {
    let names: HashSet<String> = scene_files().into_iter().map(|(n, _)| n).collect();
    for (scene, _, _) in PAPER {
        for file in ["default", "paper"] {
            assert!(
                names.contains(&format!("{scene}/{file}")),
                "no scenes/{scene}/{file}.json"
            );
        }
    }
    for (scene, variants) in VARIANTS {
        for v in *variants {
            assert!(
                names.contains(&format!("{scene}/{v}")),
                "no scenes/{scene}/{v}.json"
            );
        }
    }
    // Paths that tests and docs name.
    for old in [
        "capillary",
        "seepage",
        "buoyancy/light",
        "buoyancy/heavy",
        "dam_break",
        "tank",
    ] {
        assert!(names.contains(old), "no scenes/{old}.json");
    }
    // Every file of a scene directory is a known variant, default or paper.
    for name in &names {
        if let Some((scene, v)) = name.split_once('/') {
            let known = VARIANTS
                .iter()
                .find(|(s, _)| *s == scene)
                .is_some_and(|(_, vs)| vs.contains(&v));
            assert!(
                known || v == "default" || v == "paper",
                "scenes/{name}.json: not a variant of the catalogue"
            );
            assert!(table1(name).is_some(), "{name}: no Table 1 entry");
        }
    }
}

#[test]
fn every_variant_carries_table_1_parameters() {
    for (name, _, scene) in loaded() {
        let Some(t) = table1(name) else { continue };
        let w = &scene.world;
        let s = &w.settings;
        let what = |key: &str| format!("{name}: {key}");
        match t.time_step {
            Some(dt) => assert_eq!(s.time_step, TimeStepControl::Fixed(dt), "{}", what("Δt")),
            // CFL (docs/model.md §5): factor 0.5, capped at the 1 ms of the other scenes.
            None => match s.time_step {
                TimeStepControl::Cfl {
                    factor, min, max, ..
                } => assert!(
                    close(factor, 0.5) && close(min, 1e-5) && close(max, 1e-3),
                    "{}",
                    what("CFL")
                ),
                other => panic!("{}: {other:?}", what("CFL time step")),
            },
        }
        // The scenes of Table 2 with a CFL step are those with kinematic bodies.
        assert_eq!(
            w.boundary.has_motion(),
            t.time_step.is_none(),
            "{}",
            what("kinematic bodies")
        );
        let (drag, adhesion, falloff) = (
            s.params.number(&DRAG),
            s.params.number(&ADHESION),
            s.params.number(&ADHESION_FALLOFF),
        );
        assert!(
            close(drag, t.drag),
            "{}: {} vs {}",
            what("drag"),
            drag,
            t.drag
        );
        assert!(close(adhesion, t.adhesion), "{}", what("adhesion"));
        assert!(close(falloff, t.falloff), "{}", what("adhesionFalloff"));
        assert_eq!(
            (s.pressure_min_iterations, s.pressure_max_iterations),
            (2, 100),
            "{}",
            what("pressure iterations")
        );
        assert!(
            close(s.pressure_max_error_percent, 0.05),
            "{}",
            what("maxError")
        );
        assert!(s.stop_at.is_some_and(|t| t > 0.0), "{}", what("stopAt"));
        // The ren-* variants run the model of Ren et al. 2021.
        let ren = name
            .rsplit('/')
            .next()
            .is_some_and(|v| v.starts_with("ren"));
        assert_eq!(s.mode == SolveMode::Ren2021, ren, "{}", what("mode"));

        let mut fluids = 0;
        let mut solids = 0;
        for m in w.materials.iter() {
            match &m.kind {
                MaterialKind::Fluid(f) => {
                    fluids += 1;
                    assert!(close(m.density0, 1000.0), "{}", what("fluid density0"));
                    // μ^f 20 Pa s (sponge 50) at 1000 kg/m³.
                    assert!(
                        close(
                            FluidViscosity::from_params(&f.params, m.density0).viscosity,
                            t.fluid_viscosity
                        ),
                        "{}",
                        what("fluid viscosity")
                    );
                }
                MaterialKind::PorousSolid(p) => {
                    solids += 1;
                    assert!(
                        close(m.density0, t.solid_density),
                        "{}",
                        what("solid density0")
                    );
                    assert!(close(p.porosity, t.porosity), "{}", what("porosity"));
                    let e = ElasticParams::of(&p.params);
                    assert!(close(e.youngs_modulus, t.youngs_modulus), "{}", what("E"));
                    assert!(close(e.poissons_ratio, t.poissons_ratio), "{}", what("ν"));
                    assert_eq!(p.compressible, t.compressible, "{}", what("isCompressible"));
                }
            }
        }
        assert_eq!(
            (fluids, solids),
            (1, 1),
            "{name}: one fluid and one solid material"
        );

        let fixed = w.solid.fixed.iter().filter(|&&f| f).count();
        let scene_name = name.split('/').next().unwrap_or(name);
        match scene_name {
            "siggraph" => assert_eq!(fixed, w.solid.len(), "{name}: every letter particle fixed"),
            "wall" | "dam" => assert!(
                fixed > 0 && fixed * 5 < w.solid.len(),
                "{name}: {fixed} of {} solid particles fixed (the bottom layer)",
                w.solid.len()
            ),
            _ => assert_eq!(fixed, 0, "{name}: no fixed particles"),
        }
    }
}

#[test]
fn particles_start_3r_from_the_container_and_solids_do_not_overlap() {
    for (name, _, scene) in loaded() {
        if table1(name).is_none() {
            continue;
        }
        let w = &scene.world;
        let r = w.particle_radius;
        // The domain is the container's inside padded by 2r.
        let domain = w.domain.unwrap_or_else(|| panic!("{name}: no container"));
        let gap = |p: &sph_core::Vector3<f64>| {
            (0..3)
                .map(|a| (p[a] - domain.min[a]).min(domain.max[a] - p[a]))
                .fold(f64::INFINITY, f64::min)
                - 2.0 * r
        };
        let closest = w
            .fluid
            .position
            .iter()
            .map(gap)
            .fold(f64::INFINITY, f64::min);
        assert!(
            closest >= 2.9 * r,
            "{name}: a fluid particle starts {:.2}r from the container",
            closest / r
        );
        // Porous particles 2r from a wall start compressed by the boundary
        // (fixed ones cannot relax: the pressure solve never converges).
        let closest = w
            .solid
            .position
            .iter()
            .map(gap)
            .fold(f64::INFINITY, f64::min);
        assert!(
            closest >= 2.9 * r,
            "{name}: a solid particle starts {:.2}r from the container",
            closest / r
        );
        if is_paper(name) {
            // The pair checks below take seconds at the paper's counts; the
            // paper files have their defaults' layout (checked elsewhere).
            continue;
        }
        // Solid particles (several blocks per letter in siggraph) are at
        // least one spacing apart: no doubles where blocks meet.
        let d = 2.0 * r;
        let cell = |p: &sph_core::Vector3<f64>| [0, 1, 2].map(|a| (p[a] / d).floor() as i64);
        let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
        for (i, p) in w.solid.position.iter().enumerate() {
            grid.entry(cell(p)).or_default().push(i);
        }
        for (i, p) in w.solid.position.iter().enumerate() {
            let c = cell(p);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let Some(js) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                            continue;
                        };
                        for &j in js {
                            if j != i {
                                let dist = (w.solid.position[j] - p).norm();
                                assert!(
                                    dist > 0.99 * d,
                                    "{name}: solid particles {i} and {j} {dist} m apart"
                                );
                            }
                        }
                    }
                }
            }
        }
        // Fluid and solid start apart (>= 3r between particles).
        for p in &w.fluid.position {
            let c = cell(p);
            for dx in -2..=2 {
                for dy in -2..=2 {
                    for dz in -2..=2 {
                        let Some(js) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                            continue;
                        };
                        for &j in js {
                            let near = (w.solid.position[j] - p).norm();
                            assert!(
                                near >= 2.99 * r,
                                "{name}: fluid {:.2}r from a solid",
                                near / r
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn paper_files_are_their_default_at_table_1_radius_with_table_2_counts() {
    let files: HashMap<String, PathBuf> = scene_files().into_iter().collect();
    for (scene, r_paper, table2) in PAPER {
        let paper = read_json(&files[&format!("{scene}/paper")]);
        let default = read_json(&files[&format!("{scene}/default")]);
        assert!(
            close(radius(&paper), *r_paper),
            "{scene}/paper: r = {}",
            radius(&paper)
        );
        let r_default = radius(&default);
        assert!(
            r_default > *r_paper,
            "{scene}: default r {r_default} not coarser"
        );

        // Same parameters and tank; the particle radius differs.
        let strip = |mut v: Value| {
            v["Configuration"]
                .as_object_mut()
                .expect("Configuration")
                .remove("particleRadius");
            v
        };
        let (p, d) = (strip(paper.clone()), strip(default.clone()));
        for key in ["Configuration", "Materials", "RigidBodies"] {
            assert_eq!(
                p[key], d[key],
                "{scene}: paper.json and default.json differ in {key}"
            );
        }
        // Same blocks: equal, except siggraph's letter boxes, widened by r
        // (scenes/README.md), which differ by r_default - r_paper.
        let (pb, db) = (
            p["FluidBlocks"].as_array().expect("FluidBlocks"),
            d["FluidBlocks"].as_array().expect("FluidBlocks"),
        );
        assert_eq!(pb.len(), db.len(), "{scene}: number of blocks");
        let tolerance = if *scene == "siggraph" {
            r_default - r_paper + 1e-9
        } else {
            1e-12
        };
        for (a, b) in pb.iter().zip(db) {
            assert_eq!(a["id"], b["id"], "{scene}: block materials");
            for key in ["start", "end"] {
                let (x, y) = (vec3(&a[key], 0.0), vec3(&b[key], 0.0));
                assert!(
                    (0..3).all(|i| (x[i] - y[i]).abs() <= tolerance),
                    "{scene}: block {key} {x:?} (paper) vs {y:?} (default)"
                );
            }
            assert_eq!(a.get("shape"), b.get("shape"), "{scene}: block shapes");
        }

        // The loader's counts (checked against the JSON above).
        let world = &loaded()
            .iter()
            .find(|(n, _, _)| *n == format!("{scene}/paper"))
            .expect("loaded")
            .2
            .world;
        let (fluid, solid) = (world.fluid.len(), world.solid.len());
        match table2 {
            Some((f2, s2)) => {
                for (what, n, want) in [("fluid", fluid, f2), ("solid", solid, s2)] {
                    let off = n as f64 / want - 1.0;
                    assert!(
                        off.abs() <= 0.10,
                        "{scene}/paper: {n} {what} particles, Table 2 {want} ({:+.1} %)",
                        100.0 * off
                    );
                }
            }
            None => assert!(
                fluid > 10_000 && solid > 1_000,
                "{scene}/paper: {fluid} / {solid}"
            ),
        }
    }
}

#[test]
fn default_resolution_fits_a_two_core_run() {
    // ~5-10 µs per particle per step on 2 cores: particles × steps ≤ 6e7
    // keeps a default variant within about 10 minutes.
    for (name, _, scene) in loaded() {
        if table1(name).is_none() || is_paper(name) {
            continue;
        }
        let w = &scene.world;
        let n = w.fluid.len() + w.solid.len();
        let stop = w.settings.stop_at.expect("stopAt");
        // CFL scenes: their steps stay at the 1 ms cap at the default
        // resolution (the fastest particles and blades allow more;
        // measured, scenes/README.md), so count steps of the cap.
        let dt = match w.settings.time_step {
            TimeStepControl::Fixed(dt) => dt,
            TimeStepControl::Cfl { max, .. } => max,
        };
        let work = n as f64 * (stop / dt).round();
        assert!(
            n <= 27_000,
            "{name}: {n} particles at the default resolution"
        );
        assert!(
            work <= 6e7,
            "{name}: {n} particles × {} steps",
            (stop / dt).round()
        );
    }
}
