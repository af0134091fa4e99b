//! The scene keys the physics terms declare (`sph_core::params` specs in
//! `sph-porous`, `sph-elastic` and `sph-fluid`, handed to the loader by
//! [`sph_solve::terms::scene_keys`]): the reference scenes' coupling
//! coefficients, elastic moduli and fluid viscosities, bad values refused
//! naming file, key and value, the ren2021 model's keys and checks, the
//! materials' elastic and viscosity keys, and the warning for keys that a
//! scene's mode ignores.

use serde_json::{json, Value};
use sph_core::scene::{
    load_scene_file, load_scene_str, LoadedScene, SceneError, SceneErrorKind, SceneOverrides,
};
use sph_core::world::SolveMode;
use sph_elastic::ElasticParams;
use sph_fluid::{FluidViscosity, ViscosityOperator};
use sph_porous::ren2021::Ren2021Params;
use sph_porous::{ADHESION, ADHESION_FALLOFF, DRAG};
use sph_solve::terms::scene_keys;
use std::path::Path;

#[allow(dead_code)]
#[path = "../../sph-core/tests/common/bad_scenes.rs"]
mod bad_scenes;

const REFERENCE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/reference-scenes/");
const BUILTIN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/");

fn reference(name: &str) -> LoadedScene {
    let path = format!("{REFERENCE}{name}");
    load_scene_file(Path::new(&path), &SceneOverrides::default(), &scene_keys())
        .unwrap_or_else(|e| panic!("{e}"))
}

/// A small valid scene (r = 5 cm): a fluid pool and a porous block in a
/// 1 m box, with the coupling keys set (the bad-input suite's scene).
fn small() -> Value {
    serde_json::from_str(bad_scenes::VALID_SCENE).expect("the bad-input suite's scene is JSON")
}

fn load_value(v: &Value) -> Result<LoadedScene, SceneError> {
    load_scene_str(
        &v.to_string(),
        "test.json",
        &SceneOverrides::default(),
        &scene_keys(),
    )
}

/// The warning of `scene` that contains `text` (`what` names it if none does).
fn warning<'a>(scene: &'a LoadedScene, text: &str, what: &str) -> &'a str {
    scene
        .warnings
        .iter()
        .find(|w| w.contains(text))
        .unwrap_or_else(|| panic!("{what}: none among {:?}", scene.warnings))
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
fn reference_scenes_coupling_coefficients() {
    let s = reference("Porous_Climb.json");
    let p = &s.world.settings.params;
    assert_eq!(p.number(&DRAG), 1.0);
    assert_eq!(p.number(&ADHESION), 500.0);
    assert_eq!(p.number(&ADHESION_FALLOFF), 0.5);
    let solid = s.world.materials.get(s.world.solid.material[0]);
    let e = ElasticParams::of(&solid.solid_params().expect("solid").params);
    assert_eq!(e.youngs_modulus, 250_000.0);
    assert_eq!(e.poissons_ratio, 0.33);
    let s = reference("Porous_Seep.json");
    assert_eq!(s.world.settings.params.number(&DRAG), 5.0);
}

/// The viscosity of material `id` of `s`.
fn viscosity_of(s: &LoadedScene, id: u16) -> FluidViscosity {
    FluidViscosity::of(s.world.materials.get(id)).expect("a fluid")
}

/// The fluids' viscosity keys in the reference and built-in scenes, which
/// load without warnings.
#[test]
fn scenes_fluid_viscosities() {
    let climb = reference("Porous_Climb.json");
    let fluid = climb.world.fluid.material[0];
    assert_eq!(viscosity_of(&climb, fluid).viscosity, 0.02);
    for name in ["dam_break.json", "tank.json"] {
        let path = format!("{BUILTIN}{name}");
        let s = load_scene_file(Path::new(&path), &SceneOverrides::default(), &scene_keys())
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(s.warnings.is_empty(), "{name}: {:?}", s.warnings);
        if name == "dam_break.json" {
            assert_eq!(viscosity_of(&s, 0).viscosity, 0.01);
        }
    }
}

/// A fluid's viscosity keys: dynamic viscosity divided by ρ⁰, the boundary
/// viscosity and the operator read; in a solid they are ignored and said
/// to be.
#[test]
fn fluid_material_parameters() {
    let mut v = small();
    v["Materials"][0]["PIISPH"] = json!({ "dynamicViscosity": 20.0, "boundaryViscosity": 0.5,
        "viscosityOperator": "morris1997" });
    v["Materials"][1]["PIISPH"]["boundaryViscosity"] = json!(0.1);
    let s = load_value(&v).expect("valid");
    let f = viscosity_of(&s, 0);
    assert!((f.viscosity - 0.02).abs() < 1e-15);
    assert_eq!(f.boundary_viscosity, 0.5);
    assert_eq!(f.operator, ViscosityOperator::Morris1997);
    assert!(
        s.warnings.iter().any(|w| {
            w == "Materials[1].PIISPH: boundaryViscosity apply to fluid materials only and are ignored"
        }),
        "{:?}",
        s.warnings
    );
    let mut v = small();
    v["Materials"][0]["PIISPH"] = json!({});
    let d = viscosity_of(&load_value(&v).expect("valid"), 0);
    assert_eq!(d, FluidViscosity::default());
    assert_eq!(d.operator, ViscosityOperator::Weiler2018);
}

#[test]
fn invalid_fluid_material_parameters() {
    let mut v = small();
    v["Materials"][0]["PIISPH"]["viscosity"] = json!(-0.01);
    expect_err(
        &v,
        SceneErrorKind::Invalid,
        "Materials[0].PIISPH.viscosity",
        "-0.01",
    );
    let mut v = small();
    v["Materials"][0]["PIISPH"]["dynamicViscosity"] = json!(20);
    let e = expect_err(
        &v,
        SceneErrorKind::Invalid,
        "Materials[0].PIISPH.dynamicViscosity",
        "20",
    );
    assert!(e.to_string().contains("not both"), "{e}");
    let mut v = small();
    v["Materials"][0]["PIISPH"] = json!({ "dynamicViscosity": 2e9 });
    let e = expect_err(
        &v,
        SceneErrorKind::Invalid,
        "Materials[0].PIISPH.dynamicViscosity",
        "2000000000",
    );
    assert!(e.to_string().contains("ν = μ/ρ⁰"), "{e}");
    let mut v = small();
    v["Materials"][0]["PIISPH"]["viscosityOperator"] = json!("xsph");
    let e = expect_err(
        &v,
        SceneErrorKind::Invalid,
        "Materials[0].PIISPH.viscosityOperator",
        "\"xsph\"",
    );
    assert!(
        e.to_string()
            .contains("must be \"weiler2018\" or \"morris1997\""),
        "{e}"
    );
}

#[test]
fn invalid_elastic_material_parameters() {
    for (key, value, shown) in [
        ("poissonsRatio", json!(0.5), "0.5"),
        ("poissonsRatio", json!(-1.0), "-1.0"),
        ("youngsModulus", json!(0), "0"),
        ("youngsModulus", json!("nan"), "\"nan\""),
        ("hourglassStiffness", json!(-0.5), "-0.5"),
        ("hourglassStiffness", json!(1000), "1000"),
    ] {
        let mut v = small();
        v["Materials"][1]["PIISPH"][key] = value;
        let path = format!("Materials[1].PIISPH.{key}");
        expect_err(&v, SceneErrorKind::Invalid, &path, shown);
    }
}

/// A solid's elastic keys: read where given, the defaults where not; in a
/// fluid they are ignored and said to be; a misspelt one is warned about.
#[test]
fn elastic_material_parameters() {
    let mut v = small();
    v["Materials"][1]["PIISPH"]["bloating"] = json!(0.1);
    v["Materials"][1]["PIISPH"]["softeningShear"] = json!(-0.5);
    v["Materials"][1]["PIISPH"]["youngsModulu"] = json!(1e6);
    v["Materials"][0]["PIISPH"]["softeningVolume"] = json!(0.2);
    let s = load_value(&v).expect("valid");
    let solid = s.world.materials.get(1).solid_params().expect("solid");
    let e = ElasticParams::of(&solid.params);
    assert_eq!(
        e,
        ElasticParams {
            youngs_modulus: 1e5,
            poissons_ratio: 0.3,
            bloating: 0.1,
            softening_shear: -0.5,
            softening_volume: 0.0,
        }
    );
    let line = warning(&s, "ignored keys", "an unused-keys warning");
    assert!(line.starts_with("ignored keys"), "{line}");
    assert!(line.contains("youngsModulu"), "{line}");
    for declared in [
        "bloating",
        "softeningShear",
        "youngsModulus,",
        "poissonsRatio",
    ] {
        assert!(!line.contains(declared), "{line}");
    }
    assert!(
        s.warnings.iter().any(|w| {
            w
            == "Materials[0].PIISPH: softeningVolume apply to solid materials only and are ignored"
        }),
        "{:?}",
        s.warnings
    );
}

#[test]
fn small_scene_loads_without_warnings() {
    let s = load_value(&small()).expect("valid");
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let p = &s.world.settings.params;
    assert_eq!(
        (
            p.number(&DRAG),
            p.number(&ADHESION),
            p.number(&ADHESION_FALLOFF)
        ),
        (1.0, 10.0, 0.5)
    );
}

#[test]
fn invalid_coupling_parameters() {
    for (key, value, shown) in [
        ("drag", json!(-1), "-1"),
        ("adhesion", json!(-5.0), "-5.0"),
        ("adhesionFalloff", json!(1.5), "1.5"),
    ] {
        let mut v = small();
        v["Configuration"]["PIISPH"]["minIterations"] = json!(2);
        v["Configuration"]["PIISPH"][key] = value;
        let path = format!("Configuration.PIISPH.{key}");
        expect_err(&v, SceneErrorKind::Invalid, &path, shown);
    }
}

/// A misspelt term key is warned about as unused; the declared ones are not.
#[test]
fn misspelt_term_keys_are_warned_about() {
    let mut v = small();
    v["Configuration"]["PIISPH"]["dragg"] = json!(1.0);
    v["Configuration"]["PIISPH"]["ren2021"] = json!({ "permeabilty": 1e-10 });
    let s = load_value(&v).expect("valid");
    let line = warning(&s, "ignored keys", "an unused-keys warning");
    assert!(line.starts_with("ignored keys"), "{line}");
    assert!(
        line.contains("dragg") && line.contains("permeabilty"),
        "{line}"
    );
    assert!(!line.contains("adhesion"), "{line}");
}

/// `Configuration.PIISPH.ren2021`: values read in SI units, defaults for
/// absent keys, bad values refused naming the key and value, and Biot's
/// modulus checked against the materials' porosity in the ren2021 mode.
#[test]
fn ren2021_parameters() {
    let mut v = small();
    v["Configuration"]["PIISPH"] = json!({
        "mode": "ren2021",
        "ren2021": { "permeability": 2e-10, "absorptionRate": 5.0, "darcyGravity": true }
    });
    let s = load_value(&v).expect("valid");
    let p = Ren2021Params::from_params(&s.world.settings.params);
    assert_eq!(s.world.settings.mode, SolveMode::Ren2021);
    assert_eq!(p.permeability, 2e-10);
    assert_eq!(p.absorption_rate, 5.0);
    assert!(p.darcy_gravity);
    assert_eq!(p.pressure_ratio, Ren2021Params::default().pressure_ratio);
    for (key, value, shown) in [
        ("permeability", json!(0.0), "0"),
        ("fluidViscosity", json!(-1e-3), "-0.001"),
        ("absorptionRate", json!(-1), "-1"),
        ("pressureRatio", json!(-0.5), "-0.5"),
        ("fluidBulkModulus", json!(0), "0"),
        ("porousBulkModulus", json!(2e6), "2000000"),
        ("capillaryForce", json!(-2.0), "-2"),
        ("deformationCoupling", json!(-1.0), "-1"),
    ] {
        let mut v = small();
        v["Configuration"]["PIISPH"]["ren2021"] = json!({ key: value });
        let path = format!("Configuration.PIISPH.ren2021.{key}");
        expect_err(&v, SceneErrorKind::Invalid, &path, shown);
    }
    // K_s small against K_f with α_B < φ⁰: M < 0 at porosity 0.6.
    let mut v = small();
    v["Configuration"]["PIISPH"] = json!({
        "mode": "ren2021",
        "ren2021": { "porousBulkModulus": 9e5, "solidBulkModulus": 1e3, "fluidBulkModulus": 1e9 }
    });
    expect_err(
        &v,
        SceneErrorKind::Invalid,
        "Materials[1].PIISPH.porosity",
        "0.6",
    );
}

/// A scene with both models' keys: one warning naming the keys its mode
/// ignores, in either direction (also when `--mode` picks the mode).
#[test]
fn keys_of_the_other_porous_model_are_named_once() {
    let mut v = small();
    v["Configuration"]["PIISPH"]["ren2021"] = json!({ "permeability": 1e-10 });
    let coupled = load_value(&v).expect("valid");
    let line = warning(&coupled, "ignores", "a warning for ren2021 keys");
    assert!(
        line.contains("Configuration.PIISPH.ren2021.permeability") && line.contains("coupled"),
        "{line}"
    );
    let ren = load_scene_str(
        &v.to_string(),
        "test.json",
        &SceneOverrides {
            mode: Some(SolveMode::Ren2021),
            ..Default::default()
        },
        &scene_keys(),
    )
    .expect("valid");
    let line = warning(&ren, "ignores", "a warning for the coupling keys");
    assert_eq!(
        line,
        "mode ren2021 ignores Configuration.PIISPH.drag, Configuration.PIISPH.adhesion, \
         Configuration.PIISPH.adhesionFalloff (parameters of the coupled and split modes)"
    );
    for key in ["drag", "adhesion", "adhesionFalloff"] {
        assert!(
            line.contains(&format!("Configuration.PIISPH.{key}")),
            "{line}"
        );
    }
    assert!(!line.contains("permeability"), "{line}");
    // A scene with only its mode's keys: no such warning.
    let plain = load_value(&small()).expect("valid");
    assert!(plain.warnings.iter().all(|w| !w.contains("ignores")));
}

/// The README's key tables list every declared term key with its unit.
#[test]
fn readme_lists_every_term_key_with_its_unit() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md"))
        .expect("README.md");
    let keys = scene_keys();
    let configuration = keys.iter().flat_map(|t| t.params).map(|s| (s, s.path()));
    let materials = keys
        .iter()
        .flat_map(|t| t.material_params.iter().chain(t.fluid_material_params))
        .map(|s| (s, s.material_path()));
    for (spec, path) in configuration.chain(materials) {
        let (plain, dotted) = (format!("`{}`", spec.key), format!(".{}`", spec.key));
        let line = readme
            .lines()
            .filter(|l| l.starts_with("| `"))
            .find(|l| l.contains(&plain) || l.contains(&dotted))
            .unwrap_or_else(|| panic!("README.md lists no {path}"));
        assert!(line.contains(spec.unit), "{path}: {line}");
    }
}

/// Every key is declared once, by one term, with a default in its range.
#[test]
fn each_term_key_is_declared_once_with_a_default_in_its_range() {
    let keys = scene_keys();
    let configuration = keys.iter().flat_map(|t| t.params).map(|s| (s, s.path()));
    let materials = keys
        .iter()
        .flat_map(|t| t.material_params.iter().chain(t.fluid_material_params))
        .map(|s| (s, s.material_path()));
    let specs: Vec<_> = configuration.chain(materials).collect();
    for (i, (a, path)) in specs.iter().enumerate() {
        assert!(
            specs[i + 1..].iter().all(|(_, other)| other != path),
            "{path} declared twice"
        );
        match (a.default, a.range) {
            (sph_core::params::ParamValue::Number(v), _) => {
                assert_eq!(a.range.problem(v), None, "{path}")
            }
            (
                sph_core::params::ParamValue::Choice(name),
                sph_core::params::ParamRange::OneOf(names),
            ) => assert!(names.contains(&name), "{path}"),
            (sph_core::params::ParamValue::Choice(_), _) => panic!("{path}: no names"),
            _ => {}
        }
    }
}
