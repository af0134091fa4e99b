//! Helpers shared by the binary's run tests: a fresh directory, a small
//! porous scene, a summary without its timings.

use std::path::{Path, PathBuf};

/// An empty directory for one test, `sph-<prefix>-<name>-<pid>` under the
/// system's temporary directory.
pub fn temp_dir(prefix: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sph-{prefix}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// A small porous scene: fluid beside a porous block in a box.
pub fn write_scene(dir: &Path) -> PathBuf {
    let path = dir.join("soak.json");
    let scene = r#"{
        "Configuration": { "particleRadius": 0.05, "timeStepSize": 0.002, "cflMethod": 0,
            "PIISPH": { "drag": 1.0, "adhesion": 500.0, "adhesionFalloff": 0.5 } },
        "Materials": [
            { "id": "water", "density0": 1000, "PIISPH": { "viscosity": 0.02 } },
            { "id": "sponge", "density0": 400, "PIISPH": { "isFluid": false, "porosity": 0.6,
                "youngsModulus": 250000.0, "poissonsRatio": 0.33 } } ],
        "RigidBodies": [ { "geometryFile": "UnitBox.obj", "translation": [0, 0.5, 0], "scale": [1.2, 1, 0.6],
            "isWall": true, "mapInvert": true } ],
        "FluidBlocks": [
            { "id": "water", "start": [-0.55, 0.05, -0.25], "end": [-0.15, 0.45, 0.25] },
            { "id": "sponge", "start": [0.0, 0.05, -0.25], "end": [0.4, 0.45, 0.25] } ]
    }"#;
    std::fs::write(&path, scene).expect("scene");
    path
}

/// A run's summary without what differs between identical runs (timings,
/// the scene file's path).
pub fn without_timings(summary: &Path) -> serde_json::Value {
    let text =
        std::fs::read_to_string(summary).unwrap_or_else(|e| panic!("{}: {e}", summary.display()));
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
    let obj = v.as_object_mut().expect("object");
    obj.retain(|k, _| !(k.ends_with("_ms") || k == "wall_s" || k == "scene_file"));
    v
}
