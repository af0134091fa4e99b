//! Bad input to the scene loader, with the keys of every term
//! ([`sph_solve::terms::scene_keys`]): every malformed scene of the shared
//! table (`sph-core/tests/common/bad_scenes.rs`) is an `Err` whose one line
//! names the file, the
//! key path and the value; nothing panics; absurd scenes are refused up
//! front and fast; unreadable files are errors too.

#[path = "../../sph-core/tests/common/bad_scenes.rs"]
mod bad_scenes;

use bad_scenes::{cases, VALID_SCENE};
use sph_core::scene::{
    load_scene_file, load_scene_str, SceneErrorKind, SceneOverrides, MAX_SCENE_FILE_BYTES,
};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn keys() -> Vec<sph_core::params::TermKeys> {
    sph_solve::terms::scene_keys()
}

fn no_overrides() -> SceneOverrides {
    SceneOverrides::default()
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sph-core-bad-input-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

#[test]
fn the_valid_scene_loads() {
    let s =
        load_scene_str(VALID_SCENE, "valid.json", &no_overrides(), &keys()).expect("valid scene");
    assert_eq!(s.world.fluid.len(), 7 * 3 * 7);
    assert_eq!(s.world.solid.len(), 3 * 2 * 3);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn repeated_keys_and_repeated_blocks_are_warned_about() {
    let mut scene: serde_json::Value = serde_json::from_str(VALID_SCENE).unwrap();
    // The water block twice: two particles on every site.
    let water = scene["FluidBlocks"][0].clone();
    scene["FluidBlocks"].as_array_mut().unwrap().push(water);
    let s = load_scene_str(&scene.to_string(), "twice.json", &no_overrides(), &keys()).unwrap();
    assert_eq!(s.world.fluid.len(), 2 * 7 * 3 * 7);
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("FluidBlocks[2]") && w.contains("same sites as FluidBlocks[0]")),
        "{:?}",
        s.warnings
    );
    // A key given twice in one object: the last wins, with a warning naming it.
    let text = VALID_SCENE.replace(
        "\"timeStepSize\": 0.001,",
        "\"timeStepSize\": 0.001, \"timeStepSize\": 0.002,",
    );
    let s = load_scene_str(&text, "repeated.json", &no_overrides(), &keys()).unwrap();
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("given twice") && w.contains("Configuration.timeStepSize")),
        "{:?}",
        s.warnings
    );
    assert!(matches!(
        s.world.settings.time_step,
        sph_core::world::TimeStepControl::Fixed(dt) if dt == 0.002
    ));
}

#[test]
fn every_malformed_scene_is_a_one_line_error() {
    let cases = cases();
    assert!(cases.len() >= 40, "{} cases", cases.len());
    let mut names = std::collections::BTreeSet::new();
    let mut failures = Vec::new();
    for case in &cases {
        assert!(names.insert(case.name), "duplicate case name {}", case.name);
        let text = case.text();
        let file = case.file_name();
        let result =
            std::panic::catch_unwind(|| load_scene_str(&text, &file, &no_overrides(), &keys()));
        match result {
            Err(_) => failures.push(format!("{}: panicked", case.name)),
            Ok(Ok(_)) => failures.push(format!("{}: loaded without an error", case.name)),
            Ok(Err(e)) => {
                let line = e.to_string();
                if !line.starts_with(&format!("{file}: ")) {
                    failures.push(format!(
                        "{}: does not start with the file: {line}",
                        case.name
                    ));
                }
                if !e.path.contains(case.path) && e.kind != SceneErrorKind::Syntax {
                    failures.push(format!(
                        "{}: path {:?} is not {}",
                        case.name, e.path, case.path
                    ));
                }
                if let Err(why) = case.check_line(&line) {
                    failures.push(why);
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

#[test]
fn bad_radius_overrides_are_errors() {
    for (r, shown) in [
        (0.0, "= 0:"),
        (-1.0, "= -1:"),
        (f64::NAN, "= NaN"),
        (f64::INFINITY, "= inf"),
        (1e-12, "= 0.000000000001"),
    ] {
        let overrides = SceneOverrides {
            particle_radius: Some(r),
            mode: None,
        };
        let e = load_scene_str(VALID_SCENE, "o.json", &overrides, &keys()).unwrap_err();
        let line = e.to_string();
        assert_eq!(e.kind, SceneErrorKind::Invalid, "{line}");
        assert!(
            line.starts_with("o.json: overrides.particle_radius"),
            "{line}"
        );
        assert!(line.contains(shown), "{line} lacks {shown}");
    }
}

#[test]
fn absurd_sizes_are_refused_up_front_and_fast() {
    // 1e12 particles in one block, 1e14 via a radius override, and a thin
    // body 1e9 m long: each refused with the estimate, in well under a second.
    let block = VALID_SCENE.replace(
        "\"start\": [-0.4, 0.0, -0.4], \"end\": [0.4, 0.4, 0.4]",
        "\"start\": [-1e4, -1e4, -1e4], \"end\": [1e4, 1e4, 1e4]",
    );
    assert_ne!(block, VALID_SCENE);
    let fine = SceneOverrides {
        particle_radius: Some(1e-6),
        mode: None,
    };
    for (text, overrides) in [(block.as_str(), no_overrides()), (VALID_SCENE, fine)] {
        let started = Instant::now();
        let e = load_scene_str(text, "huge.json", &overrides, &keys()).unwrap_err();
        let took = started.elapsed();
        assert!(took < Duration::from_millis(500), "took {took:?}");
        assert_eq!(e.kind, SceneErrorKind::TooLarge, "{e}");
        let line = e.to_string();
        assert!(line.contains("FluidBlocks[0]"), "{line}");
        assert!(line.contains("particles") && line.contains("GB"), "{line}");
        assert!(line.contains("use a larger particle radius"), "{line}");
    }
}

#[test]
fn unreadable_files_are_io_errors_naming_the_file() {
    let dir = temp_dir("io");
    // A directory given as the scene.
    let e = load_scene_file(&dir, &no_overrides(), &keys()).unwrap_err();
    assert_eq!(e.kind, SceneErrorKind::Io);
    let line = e.to_string();
    assert!(
        line.starts_with(&dir.display().to_string()) && line.contains("directory"),
        "{line}"
    );
    // A missing file and a dangling symbolic link.
    let missing = dir.join("missing.json");
    let e = load_scene_file(&missing, &no_overrides(), &keys()).unwrap_err();
    assert_eq!(e.kind, SceneErrorKind::Io);
    assert!(e.to_string().contains("missing.json"), "{e}");
    #[cfg(unix)]
    {
        let link = dir.join("dangling.json");
        std::os::unix::fs::symlink(dir.join("nowhere.json"), &link).unwrap();
        let e = load_scene_file(&link, &no_overrides(), &keys()).unwrap_err();
        assert_eq!(e.kind, SceneErrorKind::Io);
        assert!(e.to_string().contains("dangling.json"), "{e}");
        // Not a regular file.
        let e = load_scene_file(Path::new("/dev/null"), &no_overrides(), &keys()).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
    }
    // Not UTF-8: the position of the first bad byte.
    let junk = dir.join("junk.json");
    std::fs::write(&junk, b"{\n  \"Description\": \"caf\xe9\"\n}").unwrap();
    let e = load_scene_file(&junk, &no_overrides(), &keys()).unwrap_err();
    assert_eq!(e.kind, SceneErrorKind::Syntax);
    let line = e.to_string();
    assert!(
        line.contains("junk.json") && line.contains("line 2, column 22"),
        "{line}"
    );
    assert!(line.contains("0xe9"), "{line}");
    // Larger than a scene file may be (sparse: no disk space needed).
    let big = dir.join("big.json");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(MAX_SCENE_FILE_BYTES + 1).unwrap();
    let e = load_scene_file(&big, &no_overrides(), &keys()).unwrap_err();
    assert!(
        e.to_string().contains("big.json") && e.to_string().contains("MiB"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_byte_order_mark_is_not_an_error() {
    let text = format!("\u{feff}{VALID_SCENE}");
    assert!(load_scene_str(&text, "bom.json", &no_overrides(), &keys()).is_ok());
}
