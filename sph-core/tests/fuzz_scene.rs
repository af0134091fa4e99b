//! Fuzzing the scene loader with proptest: random mutations of the three
//! reference scenes and of the bad-input test scene (random values of
//! random types at random paths, numbers at the extremes, deleted and added
//! keys), random edits of their text, and random JSON documents. Whatever
//! comes in, `load_scene_str` must not panic, and must return either a sane
//! world or an error of one line that starts with the file name.
//!
//! The runs are deterministic (a fixed seed) and capped so that the whole
//! file takes a few seconds in release; `SPH_FUZZ_CASES=N` multiplies the
//! work for a longer local run. A particle radius override of 0.1 m keeps
//! every successful load cheap.

mod common;

use proptest::prelude::*;
use proptest::sample::{select, Index};
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use serde_json::{Map, Value};
use sph_core::scene::{load_scene_str, SceneOverrides};
use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;

/// Outcomes per test (`Ok`, or the error kind), to show that the fuzzing
/// reaches both loaded scenes and every class of error.
static OUTCOMES: Mutex<BTreeMap<(&'static str, String), usize>> = Mutex::new(BTreeMap::new());

fn count(test: &'static str, outcome: String) {
    *OUTCOMES.lock().unwrap().entry((test, outcome)).or_default() += 1;
}

fn outcomes(test: &'static str) -> BTreeMap<String, usize> {
    OUTCOMES
        .lock()
        .unwrap()
        .iter()
        .filter(|((t, _), _)| *t == test)
        .map(|((_, o), n)| (o.clone(), *n))
        .collect()
}

const REFERENCE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../tests/data/reference-scenes/"
);
const REFERENCE_SCENES: [&str; 3] = ["Porous_Climb.json", "Porous_Float.json", "Porous_Seep.json"];

/// The base texts: the reference scenes and the bad-input test scene.
fn bases() -> Vec<String> {
    let mut out: Vec<String> = REFERENCE_SCENES
        .iter()
        .map(|name| {
            let path = format!("{REFERENCE}{name}");
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
        })
        .collect();
    out.push(common::bad_scenes::VALID_SCENE.to_string());
    out
}

/// Keys the loader reads (and some it refuses), so that random objects and
/// added keys hit real code paths.
const KEYS: &[&str] = &[
    "Description",
    "Configuration",
    "Materials",
    "FluidBlocks",
    "RigidBodies",
    "Emitters",
    "FluidModels",
    "particleRadius",
    "timeStepSize",
    "gravitation",
    "cflMethod",
    "cflFactor",
    "cflMinTimeStepSize",
    "cflMaxTimeStepSize",
    "stopAt",
    "boundaryHandlingMethod",
    "PIISPH",
    "minIterations",
    "maxIterations",
    "maxError",
    "drag",
    "adhesion",
    "adhesionFalloff",
    "mode",
    "cgTolerance",
    "cgMaxIterations",
    "preconditioner",
    "id",
    "density0",
    "viscosityMethod",
    "Standard viscosity",
    "viscosityBoundary",
    "isFluid",
    "viscosity",
    "dynamicViscosity",
    "boundaryViscosity",
    "viscosityOperator",
    "porosity",
    "youngsModulus",
    "poissonsRatio",
    "isCompressible",
    "bloating",
    "softeningVolume",
    "softeningShear",
    "hourglassStiffness",
    "fixedBoxMin",
    "fixedBoxMax",
    "denseMode",
    "start",
    "end",
    "translation",
    "scale",
    "geometryFile",
    "rotationAngle",
    "rotationAxis",
    "motion",
    "type",
    "velocity",
    "axis",
    "center",
    "angularVelocity",
    "isDynamic",
    "isWall",
    "mapInvert",
    "",
    "unknownKey",
];

fn number(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

/// Numbers: small ones (the scale of the scenes), and the extremes. The range
/// between (tens to hundreds of metres) is left out: there, valid scenes of
/// millions of particles would only make the fuzzing slow.
fn arb_number() -> impl Strategy<Value = Value> {
    prop_oneof![
        (-3i64..=3).prop_map(Value::from),
        (-2.0f64..2.0).prop_map(number),
        select(vec![
            0.0,
            -0.0,
            0.5,
            1.0,
            -1.0,
            0.01,
            0.025,
            1e-9,
            1e-12,
            1e-300,
            -1e-300,
            5e-324,
            f64::MIN_POSITIVE,
            1e300,
            -1e300,
            f64::MAX,
            f64::MIN,
            1e15,
            9.1e15,
            1e19,
            0.4999999999,
            0.9999999999,
            -0.9999999999,
        ])
        .prop_map(number),
        select(vec![i64::MIN, i64::MAX, i64::MIN + 1, 1 << 53]).prop_map(Value::from),
        Just(Value::from(u64::MAX)),
    ]
}

fn arb_string() -> impl Strategy<Value = String> {
    prop_oneof![
        select(vec![
            "",
            "NaN",
            "nan",
            "inf",
            "-Infinity",
            "+inf",
            "coupled",
            "split",
            "water",
            "fluid",
            "solid",
            "sponge",
            "UnitBox.obj",
            "../models/UnitBox.obj",
            "bunny.obj",
            "0.05",
            "1e400",
            "\u{0}",
            "é",
            "\n\n",
            "\u{2028}",
            "\u{feff}",
            " ",
        ])
        .prop_map(str::to_string),
        "\\PC{0,12}",
    ]
}

fn arb_key() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => select(KEYS).prop_map(str::to_string),
        1 => "\\PC{0,8}",
    ]
}

/// Random JSON values of every type, nested up to 3 deep.
fn arb_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        1 => Just(Value::Null),
        1 => any::<bool>().prop_map(Value::Bool),
        3 => arb_number(),
        2 => arb_string().prop_map(Value::String),
    ];
    leaf.prop_recursive(3, 24, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Value::Array),
            // Three numbers: what start, end, scale and gravitation take.
            prop::collection::vec(arb_number(), 3).prop_map(Value::Array),
            prop::collection::vec((arb_key(), inner), 0..4)
                .prop_map(|kv| Value::Object(kv.into_iter().collect::<Map<_, _>>())),
        ]
    })
}

/// One edit of a JSON tree, at the node an `Index` picks.
#[derive(Clone, Debug)]
enum Edit {
    Replace(Value),
    Delete,
    /// Set a key on the node if it is an object (else replace the node).
    SetKey(String, Value),
    /// Append a copy of an element (arrays) or nothing.
    Duplicate,
    /// Replace one of the numbers of the tree (the index picks among them).
    Number(Value),
}

fn arb_edit() -> impl Strategy<Value = (Index, Edit)> {
    let edit = prop_oneof![
        4 => arb_json().prop_map(Edit::Replace),
        2 => arb_number().prop_map(Edit::Replace),
        2 => Just(Edit::Delete),
        3 => (arb_key(), arb_json()).prop_map(|(k, v)| Edit::SetKey(k, v)),
        1 => Just(Edit::Duplicate),
        6 => arb_number().prop_map(Edit::Number),
    ];
    (any::<Index>(), edit)
}

#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Item(usize),
}

/// Every node's path, the root first.
fn paths(v: &Value, here: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    out.push(here.clone());
    match v {
        Value::Object(map) => {
            for (k, child) in map {
                here.push(Step::Key(k.clone()));
                paths(child, here, out);
                here.pop();
            }
        }
        Value::Array(items) => {
            for (i, child) in items.iter().enumerate() {
                here.push(Step::Item(i));
                paths(child, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

fn node<'a>(v: &'a Value, path: &[Step]) -> &'a Value {
    path.iter().fold(v, |v, step| match step {
        Step::Key(k) => &v[k.as_str()],
        Step::Item(i) => &v[*i],
    })
}

fn node_mut<'a>(v: &'a mut Value, path: &[Step]) -> &'a mut Value {
    path.iter().fold(v, |v, step| match step {
        Step::Key(k) => &mut v[k.as_str()],
        Step::Item(i) => &mut v[*i],
    })
}

fn apply(root: &mut Value, index: &Index, edit: &Edit) {
    let mut all = Vec::new();
    paths(root, &mut Vec::new(), &mut all);
    if let Edit::Number(x) = edit {
        let numbers: Vec<&Vec<Step>> = all.iter().filter(|p| node(root, p).is_number()).collect();
        if !numbers.is_empty() {
            let path = (*index.get(&numbers)).clone();
            *node_mut(root, &path) = x.clone();
        }
        return;
    }
    let path = index.get(&all).clone();
    match edit {
        Edit::Replace(value) => *node_mut(root, &path) = value.clone(),
        Edit::Delete => match path.split_last() {
            None => *root = Value::Object(Map::new()),
            Some((last, parent)) => match (node_mut(root, parent), last) {
                (Value::Object(map), Step::Key(k)) => {
                    map.remove(k);
                }
                (Value::Array(items), Step::Item(i)) => {
                    items.remove(*i);
                }
                _ => {}
            },
        },
        Edit::SetKey(key, value) => match node_mut(root, &path) {
            Value::Object(map) => {
                map.insert(key.clone(), value.clone());
            }
            other => *other = value.clone(),
        },
        Edit::Number(_) => unreachable!("handled above"),
        Edit::Duplicate => {
            if let Value::Array(items) = node_mut(root, &path) {
                if let Some(first) = items.first().cloned() {
                    items.push(first);
                }
            }
        }
    }
}

/// Text edits that break the syntax in the ways people do.
#[derive(Clone, Debug)]
enum TextEdit {
    Truncate,
    DeleteRange(usize),
    Insert(String),
    ReplaceChar(char),
}

fn arb_text_edit() -> impl Strategy<Value = (Index, TextEdit)> {
    let junk = prop_oneof![
        select(vec![
            "{", "}", "[", "]", ",", ":", "\"", "NaN", "Infinity", "1e400", "-", "\u{0}", "\\",
            "//", "/*", "'", "\u{fffd}", "true", "null", "0x10", ".5", "01",
        ])
        .prop_map(str::to_string),
        "\\PC{1,4}",
    ];
    let edit = prop_oneof![
        1 => Just(TextEdit::Truncate),
        2 => (1usize..20).prop_map(TextEdit::DeleteRange),
        3 => junk.prop_map(TextEdit::Insert),
        2 => any::<char>().prop_map(TextEdit::ReplaceChar),
    ];
    (any::<Index>(), edit)
}

fn apply_text(text: &str, index: &Index, edit: &TextEdit) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    if chars.is_empty() {
        chars.push(' ');
    }
    let at = index.index(chars.len());
    match edit {
        TextEdit::Truncate => chars.truncate(at),
        TextEdit::DeleteRange(n) => {
            let end = (at + n).min(chars.len());
            chars.drain(at..end);
        }
        TextEdit::Insert(s) => {
            chars.splice(at..at, s.chars());
        }
        TextEdit::ReplaceChar(c) => chars[at] = *c,
    }
    chars.into_iter().collect()
}

/// The property: no panic; `Ok` is a sane world, `Err` one line naming the file.
fn check(test: &'static str, text: &str) -> Result<(), TestCaseError> {
    let overrides = SceneOverrides {
        particle_radius: Some(0.1),
        mode: None,
    };
    let result = catch_unwind(AssertUnwindSafe(|| {
        load_scene_str(text, "fuzz.json", &overrides, &[])
    }));
    match result {
        Err(payload) => {
            let msg = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            Err(TestCaseError::fail(format!(
                "load_scene_str panicked: {msg}"
            )))
        }
        Ok(Ok(scene)) => {
            count(test, "Ok".into());
            let w = &scene.world;
            prop_assert!(!w.fluid.is_empty() || !w.solid.is_empty());
            for set in [&w.fluid, &w.solid] {
                prop_assert!(set.position.iter().all(|p| p.iter().all(|c| c.is_finite())));
                prop_assert!(set.mass.iter().all(|m| m.is_finite() && *m > 0.0));
            }
            prop_assert!(w.boundary.volume.iter().all(|v| v.is_finite() && *v > 0.0));
            prop_assert!(scene.warnings.iter().all(|l| !l.contains('\n')));
            Ok(())
        }
        Ok(Err(e)) => {
            count(test, format!("{:?}", e.kind));
            let line = e.to_string();
            prop_assert!(!line.contains('\n') && !line.contains('\r'), "{line:?}");
            prop_assert!(line.starts_with("fuzz.json: "), "{line}");
            prop_assert!(line.len() > "fuzz.json: ".len() + 5, "{line}");
            Ok(())
        }
    }
}

/// Cases per property, times `SPH_FUZZ_CASES` if set.
fn runner(cases: u32) -> TestRunner {
    let factor = std::env::var("SPH_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse::<u32>().ok())
        .unwrap_or(1)
        .max(1);
    let config = Config {
        cases: cases * factor,
        failure_persistence: None,
        max_shrink_iters: 256,
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha))
}

fn run<S: Strategy>(cases: u32, strategy: S, test: impl Fn(S::Value) -> Result<(), TestCaseError>)
where
    S::Value: std::fmt::Debug,
{
    if let Err(e) = runner(cases).run(&strategy, test) {
        panic!("{e}");
    }
}

#[test]
fn mutated_scenes_never_panic() {
    let bases: Vec<Value> = bases()
        .iter()
        .map(|t| serde_json::from_str(t).expect("base scenes are JSON"))
        .collect();
    let n = bases.len();
    run(
        6000,
        (0..n, prop::collection::vec(arb_edit(), 1..5)),
        |(base, edits)| {
            let mut v = bases[base].clone();
            for (index, edit) in &edits {
                apply(&mut v, index, edit);
            }
            check("mutated", &v.to_string())
        },
    );
    let seen = outcomes("mutated");
    eprintln!("mutated scenes: {seen:?}");
    for kind in [
        "Ok",
        "Type",
        "Missing",
        "Invalid",
        "Unsupported",
        "TooLarge",
    ] {
        assert!(seen.contains_key(kind), "no {kind} among {seen:?}");
    }
}

#[test]
fn edited_scene_text_never_panics() {
    let bases = bases();
    let n = bases.len();
    run(
        3000,
        (0..n, prop::collection::vec(arb_text_edit(), 1..4)),
        |(base, edits)| {
            let mut text = bases[base].clone();
            for (index, edit) in &edits {
                text = apply_text(&text, index, edit);
            }
            check("edited", &text)
        },
    );
    let seen = outcomes("edited");
    eprintln!("edited texts: {seen:?}");
    assert!(seen.contains_key("Syntax"), "{seen:?}");
}

#[test]
fn random_documents_never_panic() {
    // Random values at the root, and random sections in an empty scene.
    run(1000, arb_json(), |v| check("random", &v.to_string()));
    let sections = prop::collection::vec(
        (
            select(vec![
                "Configuration",
                "Materials",
                "FluidBlocks",
                "RigidBodies",
            ]),
            arb_json(),
        ),
        1..5,
    );
    run(1000, sections, |kv| {
        let doc: Map<String, Value> = kv.into_iter().map(|(k, v)| (k.to_string(), v)).collect();
        check("random", &Value::Object(doc).to_string())
    });
    eprintln!("random documents: {:?}", outcomes("random"));
}

#[test]
fn the_mutators_change_the_scenes() {
    // A guard against a fuzzer that tests nothing: edits take effect.
    use proptest::strategy::ValueTree;
    let mut runner = runner(1);
    let index = any::<Index>().new_tree(&mut runner).unwrap().current();
    let mut v: Value = serde_json::from_str(common::bad_scenes::VALID_SCENE).unwrap();
    let before = v.clone();
    apply(&mut v, &index, &Edit::Delete);
    assert_ne!(v, before);
    let t = apply_text("{\"a\": 1}", &index, &TextEdit::Truncate);
    assert!(t.chars().count() < 8);
}
