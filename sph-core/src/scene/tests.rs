//! Tests of the scene loader: the reference scenes' particle counts (docs/model.md
//! §1), the built-in scenes, every error class (one line naming file, key
//! path and value), warnings and overrides.

use super::*;
use crate::material::MaterialKind;
use crate::world::TimeStepControl;
use serde_json::json;

const REFERENCE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../tests/data/reference-scenes/"
);
const BUILTIN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/");

fn reference(name: &str, overrides: &SceneOverrides) -> LoadedScene {
    let path = format!("{REFERENCE}{name}");
    match load_scene_file(Path::new(&path), overrides, &[]) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn builtin(name: &str) -> LoadedScene {
    let path = format!("{BUILTIN}{name}");
    match load_scene_file(Path::new(&path), &SceneOverrides::default(), &[]) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

/// The unused-keys warning line, which must be the only one naming `key`.
fn unused_line(scene: &LoadedScene) -> &str {
    let lines: Vec<&String> = scene
        .warnings
        .iter()
        .filter(|w| w.starts_with("ignored keys"))
        .collect();
    assert_eq!(lines.len(), 1, "{:?}", scene.warnings);
    lines[0]
}

#[test]
fn porous_climb_counts_and_settings() {
    let s = reference("Porous_Climb.json", &SceneOverrides::default());
    let w = &s.world;
    assert_eq!(w.fluid.len(), 84_882);
    assert_eq!(w.solid.len(), 103_684);
    assert_eq!(w.name, "Porous_Climb");
    assert_eq!(w.particle_radius, 0.01);
    assert!(w.solid.object.iter().all(|&o| o == 0));
    assert!(w.fluid.object.iter().all(|&o| o == 0));
    assert!(w.solid.fixed.iter().all(|&f| !f));
    assert_eq!(w.settings.time_step, TimeStepControl::Fixed(0.001));
    assert_eq!(w.settings.mode, SolveMode::Coupled);
    let solid = w.materials.get(w.solid.material[0]);
    let params = solid.solid_params().expect("solid");
    assert_eq!(params.porosity, 0.6);
    assert!(params.explicit_viscosity.is_none());
    let fluid = w.materials.get(w.fluid.material[0]);
    assert!(fluid.is_fluid());
    // m = ρ⁰ (2r)³.
    assert!((w.fluid.mass[0] - 1000.0 * 8e-6).abs() < 1e-15);
    // Boundary: the 3 × 4 × 1 m container, volumes positive.
    assert!(!w.boundary.is_empty());
    assert!(w.boundary.volume.iter().all(|v| *v > 0.0 && v.is_finite()));
    let domain = w.domain.expect("container");
    assert!((domain.min - Vector3::new(-1.52, -0.02, -0.52)).norm() < 1e-12);
    assert!((domain.max - Vector3::new(1.52, 4.02, 0.52)).norm() < 1e-12);
    // Warnings: one line of unused keys, each once; volume maps stand-in.
    let line = unused_line(&s);
    for key in [
        "numberOfStepsPerRenderUpdate",
        "simulationMethod",
        "particleAttributes",
        "color",
        "mapThickness",
        "mapResolution",
    ] {
        assert_eq!(line.matches(key).count(), 1, "{key} in {line}");
    }
    // rotationAxis is read (with rotationAngle 0 it changes nothing).
    assert!(!line.contains("rotationAxis"), "{line}");
    assert!(s
        .warnings
        .iter()
        .any(|w| w.contains("boundaryHandlingMethod") && w.contains("volume maps")));
    assert_eq!(s.description, None);
}

#[test]
fn porous_seep_counts() {
    let s = reference("Porous_Seep.json", &SceneOverrides::default());
    assert_eq!(s.world.fluid.len(), 112_896);
    assert_eq!(s.world.solid.len(), 112_896);
    let solid = s.world.materials.get(s.world.solid.material[0]);
    assert_eq!(solid.density0, 2000.0);
    let ev = solid
        .solid_params()
        .and_then(|p| p.explicit_viscosity)
        .expect("Standard viscosity");
    assert_eq!(ev.viscosity, 0.01);
    assert_eq!(ev.boundary_viscosity, 0.1);
}

#[test]
fn porous_float_counts() {
    let s = reference("Porous_Float.json", &SceneOverrides::default());
    assert_eq!(s.world.fluid.len(), 6_156);
    assert_eq!(s.world.solid.len(), 1_089);
    assert_eq!(s.world.particle_radius, 0.025);
    // The fluid block's translation shifts it up by 1 cm: first particle at 0.05 + 0.01 + 2r.
    let lowest = s
        .world
        .fluid
        .position
        .iter()
        .map(|p| p.y)
        .fold(f64::INFINITY, f64::min);
    assert!((lowest - 0.11).abs() < 1e-12, "{lowest}");
}

#[test]
fn radius_override_keeps_the_layout_with_fewer_particles() {
    let coarse = reference(
        "Porous_Climb.json",
        &SceneOverrides {
            particle_radius: Some(0.02),
            mode: Some(SolveMode::Split),
        },
    );
    let w = &coarse.world;
    assert_eq!(w.particle_radius, 0.02);
    assert_eq!(w.settings.mode, SolveMode::Split);
    assert!(w.fluid.len() < 84_882 / 4 && !w.fluid.is_empty());
    assert!(w.solid.len() < 103_684 / 4 && !w.solid.is_empty());
    // Per axis round(L / 2r) - 1 at 2r = 0.04: fluid 21·10·23 per pool, solid 22·24·22.
    assert_eq!(w.fluid.len(), 2 * 21 * 10 * 23);
    assert_eq!(w.solid.len(), 22 * 24 * 22);
    assert!((w.fluid.mass[0] - 1000.0 * 0.04f64.powi(3)).abs() < 1e-12);
}

#[test]
fn builtin_dam_break_and_tank() {
    let dam = builtin("dam_break.json");
    assert_eq!(dam.world.fluid.len(), 16_128);
    assert!(dam.world.solid.is_empty());
    assert!(dam
        .description
        .as_deref()
        .is_some_and(|d| !d.contains('\n')));
    assert_eq!(dam.world.settings.stop_at, Some(2.0));
    assert_eq!(dam.world.settings.time_step, TimeStepControl::Fixed(0.001));
    assert!(dam.world.materials.get(0).is_fluid());
    // The column stands in the corner at x = -0.8, y = 0, 3r from each wall.
    let min = crate::material::Aabb::of_points(&dam.world.fluid.position).expect("particles");
    assert!((min.min - Vector3::new(-0.77, 0.03, -0.27)).norm() < 1e-9);

    let tank = builtin("tank.json");
    assert_eq!(tank.world.fluid.len(), 8 * 7 * 8);
    assert_eq!(tank.world.settings.stop_at, Some(1.5));
    // Symmetric: the pool covers the floor with the same gap (3r) to every
    // wall, so no particle starts compressed by the boundary.
    let b = crate::material::Aabb::of_points(&tank.world.fluid.position).expect("particles");
    assert!((b.min - Vector3::new(-0.14, 0.06, -0.14)).norm() < 1e-9);
    assert!((b.max - Vector3::new(0.14, 0.30, 0.14)).norm() < 1e-9);
}

/// A small valid scene (r = 5 cm): fluid pool and a porous block in a 1 m box.
fn small() -> Value {
    json!({
        "Description": "small test scene",
        "Configuration": {
            "particleRadius": 0.05,
            "timeStepSize": 0.001,
            "cflMethod": 0
        },
        "Materials": [
            { "id": "water", "density0": 1000, "PIISPH": {} },
            { "id": "sponge", "density0": 400, "PIISPH": {
                "isFluid": false, "porosity": 0.6 } }
        ],
        "RigidBodies": [
            { "geometryFile": "../models/UnitBox.obj", "translation": [0, 0.5, 0],
              "scale": [1, 1, 1], "isWall": true, "mapInvert": true }
        ],
        "FluidBlocks": [
            { "id": "water", "start": [-0.4, 0.0, -0.4], "end": [0.4, 0.4, 0.4] },
            { "id": "sponge", "start": [-0.2, 0.5, -0.2], "end": [0.2, 0.8, 0.2] }
        ]
    })
}

/// Load `v` with the term keys `keys`, in `mode` if given.
fn load_in_mode(
    v: &Value,
    mode: Option<SolveMode>,
    keys: &[crate::params::TermKeys],
) -> Result<LoadedScene, SceneError> {
    let overrides = SceneOverrides {
        mode,
        ..Default::default()
    };
    load_scene_str(&v.to_string(), "test.json", &overrides, keys)
}

fn load_value(v: &Value) -> Result<LoadedScene, SceneError> {
    load_scene_str(&v.to_string(), "test.json", &SceneOverrides::default(), &[])
}

/// Load `v`, expect an error of `kind` at `path` whose one-line message
/// names the file, the path and shows `value`.
fn expect_err(v: &Value, kind: SceneErrorKind, path: &str, value: &str) -> SceneError {
    let e = match load_value(v) {
        Ok(_) => panic!("expected an error at {path}"),
        Err(e) => e,
    };
    let text = e.to_string();
    assert_eq!(e.kind, kind, "{text}");
    assert_eq!(e.path, path, "{text}");
    assert!(text.starts_with("test.json: "), "{text}");
    assert!(text.contains(path), "{text}");
    assert!(text.contains(value), "{text} lacks {value}");
    assert!(!text.contains('\n'), "{text}");
    e
}

#[test]
fn small_scene_loads() {
    let s = load_value(&small()).expect("valid");
    assert_eq!(s.world.fluid.len(), 7 * 3 * 7);
    assert_eq!(s.world.solid.len(), 3 * 2 * 3);
    assert_eq!(s.description.as_deref(), Some("small test scene"));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!(s.world.name, "test");
    assert!((s.world.solid.mass[0] - 400.0 * 0.1f64.powi(3)).abs() < 1e-12);
}

#[test]
fn syntax_errors_give_line_and_column() {
    let e = load_scene_str(
        "{\n  \"Configuration\": ,\n}",
        "bad.json",
        &SceneOverrides::default(),
        &[],
    )
    .unwrap_err();
    assert_eq!(e.kind, SceneErrorKind::Syntax);
    let text = e.to_string();
    assert!(text.starts_with("bad.json: "), "{text}");
    assert!(text.contains("line 2, column"), "{text}");
    // NaN is not JSON.
    let e = load_scene_str(
        "{\"Configuration\": {\"particleRadius\": NaN}}",
        "n.json",
        &SceneOverrides::default(),
        &[],
    )
    .unwrap_err();
    assert_eq!(e.kind, SceneErrorKind::Syntax);
    let e = load_scene_str("[1, 2]", "a.json", &SceneOverrides::default(), &[]).unwrap_err();
    assert_eq!(e.kind, SceneErrorKind::Type);
}

#[test]
fn missing_file_is_an_io_error() {
    let e = load_scene_file(
        Path::new("/nonexistent/x.json"),
        &SceneOverrides::default(),
        &[],
    )
    .unwrap_err();
    assert_eq!(e.kind, SceneErrorKind::Io);
    assert!(e.to_string().contains("/nonexistent/x.json"));
}

#[test]
fn wrong_types_are_named() {
    let mut v = small();
    v["Configuration"]["particleRadius"] = json!("abc");
    expect_err(
        &v,
        SceneErrorKind::Type,
        "Configuration.particleRadius",
        "\"abc\"",
    );
    let mut v = small();
    v["Configuration"]["gravitation"] = json!([0, -9.81]);
    expect_err(
        &v,
        SceneErrorKind::Type,
        "Configuration.gravitation",
        "[0,-9.81]",
    );
    let mut v = small();
    v["FluidBlocks"][1]["start"] = json!([0, "x", 0]);
    expect_err(&v, SceneErrorKind::Type, "FluidBlocks[1].start[1]", "\"x\"");
    let mut v = small();
    v["Materials"][1]["PIISPH"]["isFluid"] = json!("no");
    expect_err(
        &v,
        SceneErrorKind::Type,
        "Materials[1].PIISPH.isFluid",
        "\"no\"",
    );
    let mut v = small();
    v["Materials"] = json!({"id": "water"});
    expect_err(&v, SceneErrorKind::Type, "Materials", "{\"id\":\"water\"}");
}

#[test]
fn missing_required_keys_are_named() {
    for key in ["start", "end", "id"] {
        let mut v = small();
        v["FluidBlocks"][0].as_object_mut().unwrap().remove(key);
        let e = load_value(&v).unwrap_err();
        assert_eq!(e.kind, SceneErrorKind::Missing, "{e}");
        assert_eq!(e.path, format!("FluidBlocks[0].{key}"));
    }
    let mut v = small();
    v["RigidBodies"][0]
        .as_object_mut()
        .unwrap()
        .remove("geometryFile");
    assert_eq!(
        load_value(&v).unwrap_err().path,
        "RigidBodies[0].geometryFile"
    );
}

#[test]
fn defaults_apply_when_keys_are_absent() {
    let mut v = small();
    v.as_object_mut().unwrap().remove("Configuration");
    // SPlisHSPlasH defaults: r = 0.025, Δt = 1 ms with CFL (cflMethod 1).
    let s = load_value(&v).expect("valid");
    assert_eq!(s.world.particle_radius, 0.025);
    assert_eq!(s.world.settings.gravity, Vector3::new(0.0, -9.81, 0.0));
    assert_eq!(
        s.world.settings.time_step,
        TimeStepControl::Cfl {
            factor: 0.5,
            min: 1e-4,
            max: 5e-3,
            initial: 1e-3
        }
    );
    assert_eq!(s.world.settings.cg_tolerance, 1e-4);
    assert_eq!(s.world.settings.cg_max_iterations, 1000);
}

#[test]
fn unknown_material_id() {
    let mut v = small();
    v["FluidBlocks"][1]["id"] = json!("clay");
    let e = expect_err(&v, SceneErrorKind::Invalid, "FluidBlocks[1].id", "\"clay\"");
    assert!(e.to_string().contains("\"water\", \"sponge\""), "{e}");
}

#[test]
fn invalid_radius_and_time_step() {
    for bad in [
        json!(0),
        json!(-0.01),
        json!("NaN"),
        json!("inf"),
        json!("-Infinity"),
    ] {
        let mut v = small();
        v["Configuration"]["particleRadius"] = bad.clone();
        expect_err(
            &v,
            SceneErrorKind::Invalid,
            "Configuration.particleRadius",
            &bad.to_string(),
        );
        let mut v = small();
        v["Configuration"]["timeStepSize"] = bad.clone();
        expect_err(
            &v,
            SceneErrorKind::Invalid,
            "Configuration.timeStepSize",
            &bad.to_string(),
        );
    }
    let mut v = small();
    v["Configuration"]["cflMethod"] = json!(1);
    v["Configuration"]["cflMaxTimeStepSize"] = json!(1e-5);
    let shown = json!(1e-5).to_string();
    expect_err(
        &v,
        SceneErrorKind::Invalid,
        "Configuration.cflMaxTimeStepSize",
        &shown,
    );
    let e = load_scene_str(
        &small().to_string(),
        "test.json",
        &SceneOverrides {
            particle_radius: Some(f64::NAN),
            mode: None,
        },
        &[],
    )
    .unwrap_err();
    assert!(e.to_string().contains("NaN"), "{e}");
}

#[test]
fn invalid_material_parameters() {
    let cases = [
        (
            "porosity",
            json!(1.0),
            "Materials[1].PIISPH.porosity",
            "1.0",
        ),
        (
            "porosity",
            json!(-0.1),
            "Materials[1].PIISPH.porosity",
            "-0.1",
        ),
    ];
    for (key, value, path, shown) in cases {
        let mut v = small();
        v["Materials"][1]["PIISPH"][key] = value;
        expect_err(&v, SceneErrorKind::Invalid, path, shown);
    }
    let mut v = small();
    v["Materials"][0]["density0"] = json!(-1000);
    expect_err(
        &v,
        SceneErrorKind::Invalid,
        "Materials[0].density0",
        "-1000",
    );
    let mut v = small();
    v["Materials"][1]["PIISPH"]["fixedBoxMin"] = json!([0, 0, 0]);
    expect_err(
        &v,
        SceneErrorKind::Missing,
        "Materials[1].PIISPH.fixedBoxMax",
        "missing",
    );
    let mut v = small();
    v["Materials"][1]["id"] = json!("water");
    expect_err(&v, SceneErrorKind::Invalid, "Materials[1].id", "\"water\"");
}

#[test]
fn invalid_solver_parameters() {
    for (key, value, shown) in [
        ("mode", json!("implicit"), "\"implicit\""),
        ("cgTolerance", json!(0), "0"),
        ("maxIterations", json!(1), "1"),
    ] {
        let mut v = small();
        v["Configuration"]["PIISPH"]["minIterations"] = json!(2);
        v["Configuration"]["PIISPH"][key] = value;
        let path = format!("Configuration.PIISPH.{key}");
        expect_err(&v, SceneErrorKind::Invalid, &path, shown);
    }
}

#[test]
fn solver_and_solid_project_keys() {
    let mut v = small();
    v["Configuration"]["PIISPH"]["mode"] = json!("split");
    v["Configuration"]["PIISPH"]["cgTolerance"] = json!(1e-6);
    v["Configuration"]["PIISPH"]["cgMaxIterations"] = json!(50);
    v["Configuration"]["PIISPH"]["preconditioner"] = json!("rigid-bodies");
    v["Materials"][1]["PIISPH"]["fixedBoxMin"] = json!([-1, 0.5, -1]);
    v["Materials"][1]["PIISPH"]["fixedBoxMax"] = json!([1, 0.65, 1]);
    v["Materials"][1]["PIISPH"]["isCompressible"] = json!(true);
    v["Materials"][1]["viscosityMethod"] = json!(1);
    let s = load_value(&v).expect("valid");
    assert_eq!(s.world.settings.mode, SolveMode::Split);
    assert_eq!(s.world.settings.cg_tolerance, 1e-6);
    assert_eq!(s.world.settings.cg_max_iterations, 50);
    assert_eq!(
        s.world.settings.cg_preconditioner,
        crate::world::CgPreconditioner::RigidBodies
    );
    let MaterialKind::PorousSolid(p) = &s.world.materials.get(1).kind else {
        panic!("solid expected")
    };
    assert!(p.compressible);
    assert_eq!(
        p.explicit_viscosity,
        Some(crate::material::ExplicitViscosity {
            viscosity: 0.01,
            boundary_viscosity: 0.0
        })
    );
    // Lowest layer (y = 0.6) fixed, the upper one (y = 0.7) free.
    let fixed = s.world.solid.fixed.iter().filter(|&&f| f).count();
    assert_eq!(fixed, 9);
    for (p, f) in s.world.solid.position.iter().zip(&s.world.solid.fixed) {
        assert_eq!(*f, p.y < 0.65);
    }
}

#[test]
fn solid_blocks_are_separate_objects() {
    let mut v = small();
    v["FluidBlocks"]
        .as_array_mut()
        .unwrap()
        .push(json!({ "id": "sponge", "start": [0.2, 0.5, 0.2], "end": [0.4, 0.8, 0.4] }));
    let s = load_value(&v).expect("valid");
    let objects: std::collections::BTreeSet<u32> = s.world.solid.object.iter().copied().collect();
    assert_eq!(objects.into_iter().collect::<Vec<_>>(), vec![0, 1]);
    assert_eq!(s.world.solid.len(), 18 + 2);
}

#[test]
fn blocks_with_end_not_beyond_start() {
    let mut v = small();
    v["FluidBlocks"][0]["end"] = json!([0.4, 0.0, 0.4]);
    expect_err(
        &v,
        SceneErrorKind::Invalid,
        "FluidBlocks[0].end",
        "[0.4, 0, 0.4]",
    );
    let mut v = small();
    v["FluidBlocks"][0]["scale"] = json!([1, 0, 1]);
    expect_err(
        &v,
        SceneErrorKind::Invalid,
        "FluidBlocks[0].scale",
        "[1, 0, 1]",
    );
}

#[test]
fn scenes_without_dynamic_particles() {
    let mut v = small();
    v.as_object_mut().unwrap().remove("FluidBlocks");
    let e = load_value(&v).unwrap_err();
    assert_eq!(e.kind, SceneErrorKind::Empty);
    assert!(e.to_string().contains("FluidBlocks"));
    // Blocks too thin for r give no particles: a warning each, then the error.
    let mut v = small();
    v["FluidBlocks"] = json!([{ "id": "water", "start": [0, 0, 0], "end": [0.1, 0.1, 0.1] }]);
    assert_eq!(load_value(&v).unwrap_err().kind, SceneErrorKind::Empty);
}

#[test]
fn huge_blocks_are_refused_up_front() {
    let e = load_scene_file(
        Path::new(&format!("{REFERENCE}Porous_Climb.json")),
        &SceneOverrides {
            particle_radius: Some(2e-4),
            mode: None,
        },
        &[],
    )
    .unwrap_err();
    assert_eq!(e.kind, SceneErrorKind::TooLarge);
    assert_eq!(e.path, "FluidBlocks[0]");
    let text = e.to_string();
    assert!(
        text.contains("Porous_Climb.json") && text.contains("GB"),
        "{text}"
    );
}

#[test]
fn particles_too_close_to_or_inside_boundaries() {
    // Through the floor of the container.
    let mut v = small();
    v["FluidBlocks"][0]["start"] = json!([-0.4, -0.2, -0.4]);
    let e = expect_err(
        &v,
        SceneErrorKind::Placement,
        "FluidBlocks[0]",
        "RigidBodies[0]",
    );
    assert!(e.to_string().contains("particle 0"), "{e}");
    // Closer than r = 0.05 to a wall: one particle per x at 0.46, 0.04 from x = 0.5.
    let mut v = small();
    v["FluidBlocks"][0]["end"] = json!([0.56, 0.4, 0.4]);
    v["FluidBlocks"][0]["start"] = json!([0.36, 0.0, -0.4]);
    expect_err(
        &v,
        SceneErrorKind::Placement,
        "FluidBlocks[0]",
        "closer than r",
    );
    // Inside an obstacle box.
    let mut v = small();
    v["RigidBodies"].as_array_mut().unwrap().push(json!({
        "geometryFile": "UnitBox.obj", "translation": [0, 0.65, 0], "scale": [0.4, 0.4, 0.4]
    }));
    expect_err(
        &v,
        SceneErrorKind::Placement,
        "FluidBlocks[1]",
        "inside RigidBodies[1]",
    );
}

#[test]
fn unsupported_bodies() {
    let mut v = small();
    v["RigidBodies"][0]["geometryFile"] = json!("../models/bunny.obj");
    expect_err(
        &v,
        SceneErrorKind::Unsupported,
        "RigidBodies[0].geometryFile",
        "bunny.obj",
    );
    // The container cannot turn or move (obstacles can, see below).
    let mut v = small();
    v["RigidBodies"][0]["rotationAngle"] = json!(0.5);
    expect_err(
        &v,
        SceneErrorKind::Unsupported,
        "RigidBodies[0].rotationAngle",
        "0.5",
    );
    let mut v = small();
    v["RigidBodies"][0]["motion"] = json!({"type": "translate", "velocity": [0, 1, 0]});
    expect_err(
        &v,
        SceneErrorKind::Unsupported,
        "RigidBodies[0].motion",
        "translate",
    );
    let mut v = small();
    v["RigidBodies"][0]["isDynamic"] = json!(true);
    expect_err(
        &v,
        SceneErrorKind::Unsupported,
        "RigidBodies[0].isDynamic",
        "true",
    );
    let mut v = small();
    v["FluidBlocks"][0]["denseMode"] = json!(1);
    expect_err(
        &v,
        SceneErrorKind::Unsupported,
        "FluidBlocks[0].denseMode",
        "1",
    );
    let mut v = small();
    v["Emitters"] = json!([{ "width": 5 }]);
    expect_err(&v, SceneErrorKind::Unsupported, "Emitters", "Emitters");
}

#[test]
fn unknown_keys_give_one_warning_line() {
    let mut v = small();
    v["Configuration"]["enableZSort"] = json!(true);
    v["Configuration"]["PIISPH"]["someOption"] = json!(1);
    v["RigidBodies"][0]["color"] = json!([1, 0, 0, 1]);
    v["RigidBodies"].as_array_mut().unwrap().push(json!({
        "geometryFile": "UnitBox.obj", "translation": [0, 0.95, 0], "scale": [0.1, 0.05, 0.1],
        "color": [0, 1, 0, 1]
    }));
    v["Materials"][0]["PIISPH"]["porosity"] = json!(0.3);
    let s = load_value(&v).expect("valid");
    let line = unused_line(&s);
    assert_eq!(line.matches("color").count(), 1, "{line}");
    assert!(
        line.contains("enableZSort") && line.contains("someOption"),
        "{line}"
    );
    // A solid key on a fluid is its own warning, not an "unknown key".
    assert!(!line.contains("porosity"), "{line}");
    assert!(s
        .warnings
        .iter()
        .any(|w| w.contains("Materials[0].PIISPH") && w.contains("porosity")));
    assert!(s.warnings.iter().all(|w| !w.contains('\n')));
    // The obstacle adds boundary particles with body id 1.
    assert!(s.world.boundary.body.contains(&1));
}

/// `small()` with a 0.6 × 0.04 × 0.6 m plate above the sponge: body 1.
fn with_plate(motion: Value) -> Value {
    let mut v = small();
    v["RigidBodies"].as_array_mut().unwrap().push(json!({
        "geometryFile": "UnitBox.obj", "translation": [0, 0.92, 0], "scale": [0.6, 0.04, 0.6],
        "motion": motion
    }));
    v
}

#[test]
fn kinematic_bodies_get_their_motion() {
    use crate::boundary::MotionKind;
    let v = with_plate(json!([
        { "type": "translate", "velocity": [0, -0.1, 0], "start": 0.5, "end": 1.0 },
        { "type": "rotate", "axis": [0, 2, 0], "center": [0, 0.9, 0], "angularVelocity": 3.0,
          "start": 1.0 }
    ]));
    let s = load_value(&v).expect("valid");
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let b = &s.world.boundary;
    assert_eq!(b.motions.len(), 2);
    assert!(b.motions[0].is_none());
    let m = b.motions[1].as_ref().expect("plate moves");
    let segs = m.segments();
    assert_eq!(segs.len(), 2);
    assert_eq!((segs[0].start, segs[0].end), (0.5, 1.0));
    assert_eq!(
        segs[0].kind,
        MotionKind::Translate {
            velocity: Vector3::new(0.0, -0.1, 0.0)
        }
    );
    assert_eq!((segs[1].start, segs[1].end), (1.0, f64::INFINITY));
    match segs[1].kind {
        MotionKind::Rotate {
            axis,
            center,
            angular_velocity,
        } => {
            assert_eq!(axis.into_inner(), Vector3::y());
            assert_eq!(center, Vector3::new(0.0, 0.9, 0.0));
            assert_eq!(angular_velocity, 3.0);
        }
        other => panic!("{other:?}"),
    }
    // One segment without an array, start defaulting to 0; a static scene
    // carries no motions at all.
    let s = load_value(&with_plate(
        json!({ "type": "translate", "velocity": [0, -0.1, 0] }),
    ))
    .expect("valid");
    let m = s.world.boundary.motions[1].as_ref().expect("moves");
    assert_eq!(m.segments()[0].start, 0.0);
    assert!(load_value(&small())
        .unwrap()
        .world
        .boundary
        .motions
        .is_empty());
    // Keys of the other kind of segment are reported as unused.
    let s = load_value(&with_plate(json!({
        "type": "translate", "velocity": [0, -0.1, 0], "angularVelocity": 2
    })))
    .expect("valid");
    assert!(unused_line(&s).contains("angularVelocity"));
}

#[test]
fn rotated_obstacles_are_sampled_turned() {
    let mut v = small();
    v["RigidBodies"].as_array_mut().unwrap().push(json!({
        "geometryFile": "UnitBox.obj", "translation": [0.2, 0.9, 0], "scale": [0.4, 0.05, 0.1],
        "rotationAxis": [0, 1, 0], "rotationAngle": std::f64::consts::FRAC_PI_2
    }));
    let s = load_value(&v).expect("valid");
    let b = &s.world.boundary;
    let blade: Vec<Vector3<f64>> = (0..b.len())
        .filter(|&k| b.body[k] == 1)
        .map(|k| b.position[k])
        .collect();
    // A quarter turn about y: 0.4 m long along z, 0.1 m along x.
    let (lo, hi) = blade.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    );
    assert!(
        (hi - lo - Vector3::new(0.1, 0.05, 0.4)).norm() < 1e-12,
        "{lo} {hi}"
    );
    assert!(((lo + hi) / 2.0 - Vector3::new(0.2, 0.9, 0.0)).norm() < 1e-12);
}

#[test]
fn malformed_motions_name_key_and_value() {
    let cases: Vec<(Value, SceneErrorKind, &str, &str)> = vec![
        (
            json!("up"),
            SceneErrorKind::Type,
            "RigidBodies[1].motion",
            "\"up\"",
        ),
        (
            json!({ "velocity": [0, 1, 0] }),
            SceneErrorKind::Missing,
            "RigidBodies[1].motion.type",
            "missing",
        ),
        (
            json!({ "type": "wobble" }),
            SceneErrorKind::Invalid,
            "RigidBodies[1].motion.type",
            "\"wobble\"",
        ),
        (
            json!({ "type": "translate" }),
            SceneErrorKind::Missing,
            "RigidBodies[1].motion.velocity",
            "missing",
        ),
        (
            json!({ "type": "translate", "velocity": [0, 1] }),
            SceneErrorKind::Type,
            "RigidBodies[1].motion.velocity",
            "[0,1]",
        ),
        (
            json!({ "type": "translate", "velocity": [0, "NaN", 0] }),
            SceneErrorKind::Invalid,
            "RigidBodies[1].motion.velocity[1]",
            "NaN",
        ),
        (
            json!({ "type": "translate", "velocity": [0, 1, 0], "start": -1 }),
            SceneErrorKind::Invalid,
            "RigidBodies[1].motion.start",
            "-1",
        ),
        (
            json!({ "type": "translate", "velocity": [0, 1, 0], "start": 2, "end": 1 }),
            SceneErrorKind::Invalid,
            "RigidBodies[1].motion.end",
            "= 1",
        ),
        (
            json!([
                { "type": "translate", "velocity": [0, -1, 0], "start": 0, "end": 2 },
                { "type": "translate", "velocity": [0, 1, 0], "start": 1.5, "end": 3 }
            ]),
            SceneErrorKind::Invalid,
            "RigidBodies[1].motion[1].start",
            "1.5",
        ),
        (
            json!([
                { "type": "translate", "velocity": [0, -1, 0] },
                { "type": "translate", "velocity": [0, 1, 0], "start": 4, "end": 5 }
            ]),
            SceneErrorKind::Invalid,
            "RigidBodies[1].motion[1].start",
            "= 4",
        ),
        (
            json!({ "type": "rotate", "axis": [0, 0, 0], "center": [0, 0, 0], "angularVelocity": 1 }),
            SceneErrorKind::Invalid,
            "RigidBodies[1].motion.axis",
            "[0, 0, 0]",
        ),
        (
            json!({ "type": "rotate", "axis": [0, 1, 0], "angularVelocity": 1 }),
            SceneErrorKind::Missing,
            "RigidBodies[1].motion.center",
            "missing",
        ),
        (
            json!({ "type": "rotate", "axis": [0, 1, 0], "center": [0, 0, 0] }),
            SceneErrorKind::Missing,
            "RigidBodies[1].motion.angularVelocity",
            "missing",
        ),
        (
            json!({ "type": "rotate", "axis": [0, 1, 0], "center": [0, 0, 0], "angularVelocity": "fast" }),
            SceneErrorKind::Type,
            "RigidBodies[1].motion.angularVelocity",
            "\"fast\"",
        ),
        (
            json!([{ "type": "translate", "velocity": [0, 1, 0] }, 3]),
            SceneErrorKind::Type,
            "RigidBodies[1].motion[1]",
            "3",
        ),
    ];
    for (motion, kind, path, value) in cases {
        expect_err(&with_plate(motion), kind, path, value);
    }
    // A zero rotation axis with a non-zero angle.
    let mut v = with_plate(Value::Null);
    v["RigidBodies"][1]["rotationAngle"] = json!(0.3);
    v["RigidBodies"][1]["rotationAxis"] = json!([0, 0, 0]);
    expect_err(
        &v,
        SceneErrorKind::Invalid,
        "RigidBodies[1].rotationAxis",
        "[0, 0, 0]",
    );
}

/// `small()` with the sponge replaced by a helix (a fusilli lying along x,
/// centre (0, 0.6, 0)) cut from a box around it, at particle radius `r`.
fn helix_scene(blades: u32, r: f64) -> Value {
    let mut v = small();
    v["Configuration"]["particleRadius"] = json!(r);
    v["FluidBlocks"][0]["end"] = json!([0.4, 0.3, 0.4]);
    v["FluidBlocks"][1] = json!({
        "id": "sponge", "start": [-0.46, 0.34, -0.3], "end": [0.46, 0.86, 0.3],
        "shape": { "type": "helix", "center": [0, 0.6, 0], "axis": [1, 0, 0],
                   "length": 0.8, "radius": 0.2, "thickness": 0.06, "turns": 1.5,
                   "blades": blades }
    });
    v
}

/// Analytic volume of a twisted strip body: the cross-section of `n`
/// strips `R × t` from the axis, overlapping near it, times the length.
fn helix_volume(n: f64, length: f64, radius: f64, thickness: f64) -> f64 {
    let overlap = if n == 2.0 {
        0.0
    } else {
        n * (thickness / 2.0).powi(2) / (std::f64::consts::PI / n).tan()
    };
    (n * radius * thickness - overlap) * length
}

fn bits(p: &Vector3<f64>) -> [u64; 3] {
    [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]
}

#[test]
fn helix_block_has_the_analytic_volume() {
    // 2r = 1 cm: six particles across a blade.
    let r = 0.005;
    for blades in [2u32, 3, 4] {
        let s = load_value(&helix_scene(blades, r)).expect("valid");
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
        let volume = s.world.solid.len() as f64 * (2.0 * r).powi(3);
        let want = helix_volume(blades as f64, 0.8, 0.2, 0.06);
        let off = volume / want - 1.0;
        assert!(
            off.abs() < 0.02,
            "{blades} blades: {} particles, {volume:.5} m³ vs {want:.5} m³ ({:+.2} %)",
            s.world.solid.len(),
            100.0 * off
        );
    }
    // Coarser (2r = 2 cm, three across a blade): still within a few %.
    let s = load_value(&helix_scene(3, 0.01)).expect("valid");
    let volume = s.world.solid.len() as f64 * 0.02f64.powi(3);
    let off = volume / helix_volume(3.0, 0.8, 0.2, 0.06) - 1.0;
    assert!(off.abs() < 0.05, "{:+.2} %", 100.0 * off);
}

#[test]
fn helix_particles_are_the_block_lattice_points_inside_the_helix() {
    let r = 0.01;
    let s = load_value(&helix_scene(3, r)).expect("valid");
    let v = helix_scene(3, r);
    let root = json::Obj::new(&v, String::new()).unwrap();
    let (materials, _) =
        materials::parse_materials(&root, &[], &mut json::Notes::default()).unwrap();
    let blocks = blocks::parse_blocks(&root, &materials, &mut json::Notes::default()).unwrap();
    let helix = blocks[1].shape.clone().expect("shape").helix;
    // The block's plain lattice, every point of it.
    let mut plain = blocks[1].clone();
    plain.shape = None;
    let lattice = sample::sample_block(&plain, r);
    assert_eq!(lattice.len(), 45 * 25 * 29);
    let inside: Vec<_> = lattice.iter().filter(|p| helix.contains(p)).collect();
    // The loader's particles are exactly those points, in lattice order.
    assert_eq!(s.world.solid.len(), inside.len());
    for (p, q) in s.world.solid.position.iter().zip(&inside) {
        assert_eq!(bits(p), bits(q));
    }
    // Rotating a particle by a blade period (2π/3) about the axis, and
    // nothing else, lands inside the body again (up to round-off for the
    // lattice points on its surface); by half a period, often not.
    let period = std::f64::consts::TAU / 3.0;
    let tolerant = helix.grown(1e-9);
    let mut left = 0;
    for p in &s.world.solid.position {
        for k in 1..3 {
            let q = helix.rotate_about_axis(p, k as f64 * period);
            assert!(tolerant.contains(&q), "{p:?} turned by {k}/3");
        }
        left += usize::from(!tolerant.contains(&helix.rotate_about_axis(p, 0.5 * period)));
    }
    assert!(
        left * 2 > s.world.solid.len(),
        "{left} of {}",
        s.world.solid.len()
    );
    // The axis is inside at every s: the lattice line through the centre
    // (y = 0.6, z = 0 are lattice coordinates here) is all particles
    // (0.4 from the centre are the ends, where round-off decides).
    let on_axis = lattice
        .iter()
        .filter(|p| (p.y - 0.6).abs() < 1e-9 && p.z.abs() < 1e-9 && p.x.abs() < 0.395)
        .count();
    let kept_on_axis = s
        .world
        .solid
        .position
        .iter()
        .filter(|p| (p.y - 0.6).abs() < 1e-9 && p.z.abs() < 1e-9 && p.x.abs() < 0.395)
        .count();
    assert_eq!((on_axis, kept_on_axis), (39, 39));
}

#[test]
fn helix_keep_outside_is_the_complement() {
    let r = 0.01;
    let mut v = helix_scene(3, r);
    let inside = load_value(&v).expect("valid");
    v["FluidBlocks"][1]["shape"]["keep"] = json!("outside");
    let outside = load_value(&v).expect("valid");
    assert_eq!(
        inside.world.solid.len() + outside.world.solid.len(),
        45 * 25 * 29
    );
    let kept: std::collections::HashSet<[u64; 3]> =
        inside.world.solid.position.iter().map(bits).collect();
    assert!(outside
        .world
        .solid
        .position
        .iter()
        .all(|p| !kept.contains(&bits(p))));
    // A translated block moves its shape along.
    let mut v = helix_scene(3, r);
    v["FluidBlocks"][1]["translation"] = json!([0.02, 0.04, 0.0]);
    let moved = load_value(&v).expect("valid");
    assert_eq!(moved.world.solid.len(), inside.world.solid.len());
    for (p, q) in moved
        .world
        .solid
        .position
        .iter()
        .zip(&inside.world.solid.position)
    {
        assert!((p - q - Vector3::new(0.02, 0.04, 0.0)).norm() < 1e-12);
    }
}

#[test]
fn helix_estimates_cut_off_shapes_and_bad_keys() {
    // A box that cuts the helix: a warning naming the shape.
    let mut v = helix_scene(3, 0.01);
    v["FluidBlocks"][1]["end"] = json!([0.3, 0.86, 0.3]);
    let s = load_value(&v).expect("valid");
    assert!(
        s.warnings
            .iter()
            .any(|w| w.starts_with("FluidBlocks[1].shape reaches beyond") && w.contains("cut off")),
        "{:?}",
        s.warnings
    );
    // The memory estimate counts the lattice points in the shape's box:
    // a huge helix is refused up front, a huge box around a small one is not.
    let mut v = helix_scene(3, 0.01);
    v["FluidBlocks"][1]["start"] = json!([-1e4, -1e4, -1e4]);
    v["FluidBlocks"][1]["end"] = json!([1e4, 1e4, 1e4]);
    let started = std::time::Instant::now();
    let s = load_value(&v).expect("only the helix's box is sampled");
    assert!(started.elapsed().as_secs_f64() < 1.0);
    // (Another box, another lattice offset: about the same count.)
    let volume = s.world.solid.len() as f64 * 0.02f64.powi(3);
    let off = volume / helix_volume(3.0, 0.8, 0.2, 0.06) - 1.0;
    assert!(off.abs() < 0.05, "{:+.2} %", 100.0 * off);
    v["FluidBlocks"][1]["shape"]["length"] = json!(1e4);
    v["FluidBlocks"][1]["shape"]["radius"] = json!(1e3);
    v["FluidBlocks"][1]["shape"]["thickness"] = json!(1e2);
    let e = expect_err(&v, SceneErrorKind::TooLarge, "FluidBlocks[1]", "GB");
    assert!(
        e.to_string().contains("use a larger particle radius"),
        "{e}"
    );
    // Keys, each named with its value.
    let cases: &[(&str, Value, SceneErrorKind, &str)] = &[
        (
            "type",
            json!("torus"),
            SceneErrorKind::Unsupported,
            "\"torus\"",
        ),
        (
            "axis",
            json!([0, 0, 0]),
            SceneErrorKind::Invalid,
            "[0, 0, 0]",
        ),
        ("length", json!(0), SceneErrorKind::Invalid, "= 0:"),
        ("radius", json!(-0.2), SceneErrorKind::Invalid, "-0.2"),
        ("thickness", json!(0.35), SceneErrorKind::Invalid, "0.35"),
        ("blades", json!(7), SceneErrorKind::Invalid, "= 7:"),
        ("blades", json!(2.5), SceneErrorKind::Invalid, "2.5"),
        ("turns", json!("NaN"), SceneErrorKind::Invalid, "\"NaN\""),
        ("keep", json!("both"), SceneErrorKind::Invalid, "\"both\""),
        ("center", json!([0, 1]), SceneErrorKind::Type, "[0,1]"),
    ];
    for (key, value, kind, shown) in cases {
        let mut v = helix_scene(3, 0.01);
        v["FluidBlocks"][1]["shape"][*key] = value.clone();
        expect_err(&v, *kind, &format!("FluidBlocks[1].shape.{key}"), shown);
    }
    for key in [
        "type",
        "center",
        "axis",
        "length",
        "radius",
        "thickness",
        "turns",
    ] {
        let mut v = helix_scene(3, 0.01);
        v["FluidBlocks"][1]["shape"]
            .as_object_mut()
            .unwrap()
            .remove(key);
        expect_err(
            &v,
            SceneErrorKind::Missing,
            &format!("FluidBlocks[1].shape.{key}"),
            "missing",
        );
    }
    let mut v = helix_scene(3, 0.01);
    v["FluidBlocks"][1]["shape"] = json!([1, 2]);
    expect_err(&v, SceneErrorKind::Type, "FluidBlocks[1].shape", "[1,2]");
    let mut v = helix_scene(3, 0.01);
    v["FluidBlocks"][1]["scale"] = json!([2, 2, 2]);
    expect_err(
        &v,
        SceneErrorKind::Unsupported,
        "FluidBlocks[1].scale",
        "[2, 2, 2]",
    );
    let mut v = helix_scene(3, 0.01);
    v["FluidBlocks"][1]["shape"]["center"] = json!([1e308, 0, 0]);
    v["FluidBlocks"][1]["translation"] = json!([1e308, 0, 0]);
    expect_err(&v, SceneErrorKind::Invalid, "FluidBlocks[1].shape", "inf");
    // An unknown shape key is listed with the other unused keys.
    let mut v = helix_scene(3, 0.01);
    v["FluidBlocks"][1]["shape"]["colour"] = json!("gold");
    let s = load_value(&v).expect("valid");
    assert!(unused_line(&s).contains("colour"));
}

/// Term keys as the loader is handed them: read where their specs put them
/// (also in objects `Configuration` does not name), defaults where absent,
/// ranges and checks refused naming the key and value, declared keys not
/// warned about as unused, and keys of another mode named once.
#[test]
fn term_keys_are_read_where_their_specs_put_them() {
    use crate::params::{ParamError, ParamRange, ParamSpec, ParamValue, TermKeys, TermParams};
    const COEFFICIENT: ParamSpec = ParamSpec {
        section: "PIISPH",
        key: "testCoefficient",
        default: ParamValue::Number(1.0),
        unit: "1/s",
        range: ParamRange::NonNegative,
        doc: "a coefficient",
    };
    const RATIO: ParamSpec = ParamSpec {
        section: "Extra.inner",
        key: "ratio",
        default: ParamValue::Number(0.25),
        unit: "",
        range: ParamRange::UnitInterval,
        doc: "a ratio",
    };
    const ON: ParamSpec = ParamSpec {
        section: "Extra.inner",
        key: "on",
        default: ParamValue::Flag(false),
        unit: "",
        range: ParamRange::Any,
        doc: "a flag",
    };
    fn below_coefficient(p: &TermParams) -> Result<(), ParamError> {
        let ratio = p.number(&RATIO);
        match ratio < p.number(&COEFFICIENT) {
            true => Ok(()),
            false => Err(ParamError::key(
                &RATIO,
                ratio,
                "must be below testCoefficient",
            )),
        }
    }
    fn not_with_two_materials(
        p: &TermParams,
        materials: &crate::material::Materials,
    ) -> Result<(), ParamError> {
        match p.flag(&ON) && materials.len() > 1 {
            false => Ok(()),
            true => Err(ParamError::path(
                "Materials[1].id",
                1.0,
                "not with the flag",
            )),
        }
    }
    let keys = [TermKeys {
        term: "test",
        params: &[COEFFICIENT, RATIO, ON],
        material_params: &[],
        fluid_material_params: &[],
        modes: &[SolveMode::Split],
        check: Some(below_coefficient),
        check_materials: Some(not_with_two_materials),
        check_fluid_material: None,
    }];
    let load = |v: &Value, mode: Option<SolveMode>| load_in_mode(v, mode, &keys);
    let split = Some(SolveMode::Split);

    let s = load(&small(), split).expect("valid");
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let p = &s.world.settings.params;
    assert_eq!(
        (p.number(&COEFFICIENT), p.number(&RATIO), p.flag(&ON)),
        (1.0, 0.25, false)
    );

    let mut v = small();
    v["Configuration"]["PIISPH"]["testCoefficient"] = json!(2.5);
    v["Configuration"]["Extra"] = json!({ "inner": { "ratio": 0.5, "rati": 1 }, "other": 0 });
    let s = load(&v, split).expect("valid");
    let p = &s.world.settings.params;
    assert_eq!((p.number(&COEFFICIENT), p.number(&RATIO)), (2.5, 0.5));
    let line = unused_line(&s);
    assert!(line.contains("rati,") || line.ends_with("rati"), "{line}");
    assert!(line.contains("other") && !line.contains("ratio"), "{line}");
    assert!(
        !line.contains("inner") && !line.contains("testCoefficient"),
        "{line}"
    );

    let coupled = load(&v, None).expect("valid");
    let ignored: Vec<_> = coupled
        .warnings
        .iter()
        .filter(|w| w.contains("ignores"))
        .collect();
    assert_eq!(
        ignored,
        [
            "mode coupled ignores Configuration.PIISPH.testCoefficient, \
             Configuration.Extra.inner.ratio (parameters of the split mode)"
        ]
    );

    for (path, value, message) in [
        (
            "PIISPH.testCoefficient",
            json!(-1.5),
            "must not be negative",
        ),
        ("Extra.inner.ratio", json!(1.5), "must be in [0, 1]"),
        (
            "Extra.inner.ratio",
            json!(1),
            "must be below testCoefficient",
        ),
    ] {
        let mut v = small();
        let (section, key) = path.rsplit_once('.').unwrap();
        let mut obj = &mut v["Configuration"];
        for part in section.split('.') {
            obj = &mut obj[part];
        }
        obj[key] = value.clone();
        let e = load(&v, split).expect_err(path);
        let text = e.to_string();
        assert_eq!(e.path, format!("Configuration.{path}"), "{text}");
        assert!(
            text.contains(&value.to_string()) && text.contains(message),
            "{text}"
        );
        assert!(
            text.starts_with("test.json: ") && !text.contains('\n'),
            "{text}"
        );
    }
    let mut v = small();
    v["Configuration"]["Extra"] = json!({ "inner": 3 });
    assert_eq!(load(&v, split).unwrap_err().kind, SceneErrorKind::Type);

    // The materials check runs in the term's modes only.
    let mut v = small();
    v["Configuration"]["Extra"] = json!({ "inner": { "on": true } });
    assert!(load(&v, None).is_ok());
    let e = load(&v, split).unwrap_err();
    assert_eq!(e.path, "Materials[1].id", "{e}");
    assert!(e.to_string().contains("not with the flag"), "{e}");
}

#[test]
fn material_term_keys_are_read_in_each_solid() {
    use crate::params::{ParamRange, ParamSpec, ParamValue, TermKeys};
    use std::ops::Bound;
    const STIFFNESS: ParamSpec = ParamSpec {
        section: "PIISPH",
        key: "testStiffness",
        default: ParamValue::Number(2.0),
        unit: "Pa",
        range: ParamRange::Within {
            min: Bound::Excluded(0.0),
            max: Bound::Included(10.0),
            below: "must be positive (Pa)",
            above: "must be at most 10 Pa",
        },
        doc: "a stiffness",
    };
    const LAYER: ParamSpec = ParamSpec {
        section: "Extra",
        key: "layer",
        default: ParamValue::Number(0.5),
        unit: "",
        range: ParamRange::UnitInterval,
        doc: "a fraction in an object of the material",
    };
    let keys = [TermKeys {
        term: "test",
        params: &[],
        material_params: &[STIFFNESS, LAYER],
        fluid_material_params: &[],
        modes: &[SolveMode::Split],
        check: None,
        check_materials: None,
        check_fluid_material: None,
    }];
    let load = |v: &Value, mode: Option<SolveMode>| load_in_mode(v, mode, &keys);
    let split = Some(SolveMode::Split);
    let solid = |s: &LoadedScene| s.world.materials.get(1).solid_params().cloned().unwrap();

    // Absent: the defaults.
    let s = load(&small(), split).expect("valid");
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let p = solid(&s).params;
    assert_eq!((p.number(&STIFFNESS), p.number(&LAYER)), (2.0, 0.5));

    // Given: read, known to the unused-key warning, a misspelt one not.
    let mut v = small();
    v["Materials"][1]["PIISPH"]["testStiffness"] = json!(7.5);
    v["Materials"][1]["PIISPH"]["testStifness"] = json!(1);
    v["Materials"][1]["Extra"] = json!({ "layer": 0.25, "layr": 0 });
    let s = load(&v, split).expect("valid");
    let p = solid(&s).params;
    assert_eq!((p.number(&STIFFNESS), p.number(&LAYER)), (7.5, 0.25));
    let line = unused_line(&s);
    assert!(
        line.contains("testStifness") && line.contains("layr"),
        "{line}"
    );
    assert!(
        !line.contains("testStiffness") && !line.contains("layer") && !line.contains("Extra,"),
        "{line}"
    );
    // A mode that does not read the term says so.
    let coupled = load(&v, None).expect("valid");
    assert!(
        coupled.warnings.iter().any(|w| w
            == "mode coupled ignores Materials[1].PIISPH.testStiffness, \
                Materials[1].Extra.layer (parameters of the split mode)"),
        "{:?}",
        coupled.warnings
    );

    // In a fluid: the key of solids is ignored, and said to be.
    let mut v = small();
    v["Materials"][0]["PIISPH"]["testStiffness"] = json!(7.5);
    let s = load(&v, split).expect("valid");
    assert!(
        s.warnings.iter().any(|w| w
            == "Materials[0].PIISPH: testStiffness apply to solid materials only and are ignored"),
        "{:?}",
        s.warnings
    );

    // Out of range: one line naming file, key path, value and the range's message.
    for (key, value, message) in [
        ("testStiffness", json!(0), "must be positive (Pa)"),
        ("testStiffness", json!(12.5), "must be at most 10 Pa"),
    ] {
        let mut v = small();
        v["Materials"][1]["PIISPH"][key] = value.clone();
        let e = load(&v, split).expect_err(key);
        let text = e.to_string();
        assert_eq!(e.kind, SceneErrorKind::Invalid, "{text}");
        assert_eq!(e.path, format!("Materials[1].PIISPH.{key}"), "{text}");
        assert!(
            text.starts_with("test.json: ")
                && text.contains(&format!("= {value}"))
                && text.contains(message)
                && !text.contains('\n'),
            "{text}"
        );
    }
    let mut v = small();
    v["Materials"][1]["Extra"] = json!({ "layer": 2 });
    let e = load(&v, split).unwrap_err();
    assert_eq!(e.path, "Materials[1].Extra.layer", "{e}");
}
