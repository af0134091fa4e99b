//! End-to-end tests of the `sph` binary on a tiny scene (75 fluid particles
//! at r = 5 cm in a unit box) written to a temporary directory.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

const TINY_SCENE: &str = r#"{
	"Description": "Tiny test scene: a small block of water in a unit box",
	"Configuration": {
		"particleRadius": 0.05,
		"timeStepSize": 0.001,
		"cflMethod": 0,
		"stopAt": 0.01,
		"boundaryHandlingMethod": 0
	},
	"Materials": [ { "id": "water", "density0": 1000, "PIISPH": { "viscosity": 0.01 } } ],
	"RigidBodies": [
		{ "geometryFile": "UnitBox.obj", "translation": [0, 0.5, 0], "scale": [1, 1, 1], "isWall": true, "mapInvert": true }
	],
	"FluidBlocks": [ { "id": "water", "start": [-0.3, 0.0, -0.3], "end": [0.3, 0.4, 0.3] } ]
}
"#;
/// 5 x 3 x 5 particles (docs/model.md §1 sampling).
const TINY_FLUID: usize = 75;

/// A fresh, empty directory for one test.
fn temp_dir(tag: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("sph-cli-test-{}-{tag}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

/// A temp dir holding `tiny.json`; returns (dir, scene path).
fn tiny_scene(tag: &str) -> (PathBuf, PathBuf) {
    let dir = temp_dir(tag);
    let scene = dir.join("tiny.json");
    std::fs::write(&scene, TINY_SCENE).expect("write scene");
    (dir, scene)
}

fn sph(args: &[&str]) -> Output {
    sph_env(args, &[])
}

fn sph_env(args: &[&str], env: &[(&str, &Path)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sph"));
    cmd.args(args).env_remove("SPH_SCENES_DIR");
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().expect("run sph")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_ok(o: &Output) {
    assert_eq!(
        o.status.code(),
        Some(0),
        "stderr:\n{}\nstdout:\n{}",
        stderr(o),
        String::from_utf8_lossy(&o.stdout)
    );
}

/// Exit code 2 and exactly one line on stderr, an `error:` naming `needle`.
fn assert_input_error(o: &Output, needle: &str) {
    assert_eq!(o.status.code(), Some(2), "stderr:\n{}", stderr(o));
    let err = stderr(o);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "expected one line, got:\n{err}");
    assert!(lines[0].starts_with("error: "), "{err}");
    assert!(lines[0].contains(needle), "`{needle}` not named in: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

fn sorted_files(dir: &Path, ext: &str) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("read dir")
        .flatten()
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| n.ends_with(ext))
        .collect();
    v.sort();
    v
}

#[test]
fn csv_frames_have_header_and_rows() {
    let (dir, scene) = tiny_scene("csv");
    let out = dir.join("frames");
    let o = sph(&[
        "run",
        s(&scene),
        "--steps",
        "3",
        "--every",
        "1",
        "--format",
        "csv",
        "--out",
        s(&out),
        "-q",
    ]);
    assert_ok(&o);
    assert!(o.stdout.is_empty(), "-q prints nothing on stdout");
    let files = sorted_files(&out, ".csv");
    assert_eq!(
        files,
        [
            "frame_00000.csv",
            "frame_00001.csv",
            "frame_00002.csv",
            "frame_00003.csv"
        ]
    );
    let mut last_time = -1.0;
    for (i, f) in files.iter().enumerate() {
        let text = std::fs::read_to_string(out.join(f)).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some("phase,id,x,y,z,vx,vy,vz,density,pressure,saturation,porosity,time")
        );
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        assert!(
            rows.iter().all(|r| r.len() == 13),
            "{f}: every row has 13 fields"
        );
        let fluid = rows.iter().filter(|r| r[0] == "fluid").count();
        let boundary = rows.iter().filter(|r| r[0] == "boundary").count();
        assert_eq!(fluid, TINY_FLUID, "{f}");
        if i == 0 {
            assert!(boundary > 0, "boundary rows in the first frame");
        } else {
            assert_eq!(boundary, 0, "{f}: boundary rows only in the first frame");
        }
        // Every row carries the frame's time; frames are dated in order.
        let time: f64 = rows[0][12].parse().expect("time is a number");
        assert!(rows.iter().all(|r| r[12].parse::<f64>() == Ok(time)), "{f}");
        assert!(
            time > last_time || (i == 0 && time == 0.0),
            "{f}: t = {time}"
        );
        last_time = time;
        for r in rows.iter().filter(|r| r[0] == "fluid") {
            let density: f64 = r[8].parse().expect("density is a number");
            assert!(density > 0.0 && density.is_finite());
            for c in &r[2..8] {
                assert!(c.parse::<f64>().is_ok_and(f64::is_finite), "{f}: {c}");
            }
        }
    }
    // No temporary files left behind.
    assert!(std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .all(|e| !e.file_name().to_string_lossy().starts_with('.')));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `TINY_SCENE` with a 0.5 × 0.04 × 0.5 m plate 0.2 m above the water that
/// moves up at 1 m/s (body 1).
fn tiny_plate_scene(tag: &str) -> (PathBuf, PathBuf) {
    let (dir, scene) = tiny_scene(tag);
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&scene).unwrap()).unwrap();
    v["RigidBodies"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!({
            "geometryFile": "UnitBox.obj", "translation": [0, 0.6, 0], "scale": [0.5, 0.04, 0.5],
            "motion": { "type": "translate", "velocity": [0, 1, 0] }
        }));
    std::fs::write(&scene, v.to_string()).unwrap();
    (dir, scene)
}

#[test]
fn moving_boundaries_are_in_every_frame() {
    let (dir, scene) = tiny_plate_scene("moving");
    let csv = dir.join("csv");
    let o = sph(&[
        "run",
        s(&scene),
        "--steps",
        "2",
        "--every",
        "1",
        "--format",
        "csv",
        "--out",
        s(&csv),
        "-q",
    ]);
    assert_ok(&o);
    // The highest boundary row of each frame: the plate's top, 1 mm higher per step.
    let tops: Vec<f64> = sorted_files(&csv, ".csv")
        .iter()
        .map(|f| {
            let text = std::fs::read_to_string(csv.join(f)).unwrap();
            // Boundary rows over the plate's footprint below the lid.
            text.lines()
                .filter(|l| l.starts_with("boundary,"))
                .map(|l| {
                    let c: Vec<f64> = l
                        .split(',')
                        .skip(2)
                        .take(3)
                        .map(|c| c.parse().unwrap())
                        .collect();
                    c
                })
                .filter(|c| c[0].abs() < 0.3 && c[2].abs() < 0.3 && c[1] < 0.9)
                .map(|c| c[1])
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    assert_eq!(tops.len(), 3);
    for (k, top) in tops.iter().enumerate() {
        assert!(
            (top - (0.62 + 0.001 * k as f64)).abs() < 1e-9,
            "frame {k}: {top}"
        );
    }
    let vtk = dir.join("vtk");
    let o = sph(&[
        "run",
        s(&scene),
        "--steps",
        "2",
        "--every",
        "1",
        "--out",
        s(&vtk),
        "-q",
    ]);
    assert_ok(&o);
    assert_eq!(
        sorted_files(&vtk, ".vtk"),
        [
            "boundary.vtk",
            "boundary_00000.vtk",
            "boundary_00001.vtk",
            "boundary_00002.vtk",
            "frame_00000.vtk",
            "frame_00001.vtk",
            "frame_00002.vtk"
        ]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn vtk_frames_boundary_and_series() {
    let (dir, scene) = tiny_scene("vtk");
    let out = dir.join("vtk");
    let o = sph(&[
        "run",
        s(&scene),
        "--steps",
        "2",
        "--every",
        "1",
        "--out",
        s(&out),
        "-q",
    ]);
    assert_ok(&o);
    let files = sorted_files(&out, ".vtk");
    assert_eq!(
        files,
        [
            "boundary.vtk",
            "frame_00000.vtk",
            "frame_00001.vtk",
            "frame_00002.vtk"
        ]
    );
    for f in &files {
        let bytes = std::fs::read(out.join(f)).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.starts_with("# vtk DataFile Version"), "{f}");
        assert!(text.contains("DATASET UNSTRUCTURED_GRID"), "{f}");
    }
    let frame =
        String::from_utf8_lossy(&std::fs::read(out.join("frame_00001.vtk")).unwrap()).into_owned();
    assert!(frame.contains(&format!("POINTS {TINY_FLUID} float")));
    for name in ["velocity", "density", "pressure", "phase", "id"] {
        assert!(frame.contains(name), "array {name} in frame");
    }
    let pvd = std::fs::read_to_string(out.join("series.pvd")).unwrap();
    assert!(pvd.contains("type=\"Collection\""));
    assert_eq!(pvd.matches("<DataSet ").count(), 3);
    assert!(pvd.contains("file=\"frame_00002.vtk\""));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn default_frames_every_25th_of_a_second() {
    let (dir, scene) = tiny_scene("schedule");
    let out = dir.join("frames");
    let o = sph(&[
        "run",
        s(&scene),
        "--until",
        "0.1",
        "--format",
        "csv",
        "--out",
        s(&out),
        "-q",
    ]);
    assert_ok(&o);
    // t = 0, 0.04, 0.08 and the final state at 0.1.
    assert_eq!(sorted_files(&out, ".csv").len(), 4);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn summary_has_keys_and_is_finite() {
    let (dir, scene) = tiny_scene("summary");
    let summary = dir.join("nested").join("summary.json");
    let o = sph(&[
        "run",
        s(&scene),
        "--steps",
        "3",
        "--format",
        "none",
        "--summary",
        s(&summary),
        "--threads",
        "1",
    ]);
    assert_ok(&o);
    let stdout = String::from_utf8_lossy(&o.stdout);
    for phase in [
        "neighbour search",
        "density",
        "non-pressure solve",
        "pressure solve",
        "integration",
    ] {
        assert!(
            stdout.contains(phase),
            "timing table lists {phase}:\n{stdout}"
        );
    }
    let text = std::fs::read_to_string(&summary).expect("summary written");
    let v: serde_json::Value = serde_json::from_str(&text).expect("summary is JSON");
    for key in [
        "scene",
        "fluid_particles",
        "solid_particles",
        "boundary_particles",
        "steps",
        "sim_time",
        "dt_avg_ms",
        "step_ms",
        "neighbor_ms",
        "nonpressure_ms",
        "nonpressure_iterations",
        "pressure_ms",
        "pressure_iterations",
        "density_error_avg_percent",
        "density_error_max_percent",
        "max_speed",
        "kinetic_energy",
        "finite",
        "fluid_mass",
        "solid_mass",
        "mode",
        "particle_radius",
        "cg_max_iterations_hit",
        "pressure_max_iterations_hit",
        "max_cg_iterations",
        "max_pressure_iterations",
        "nonpressure_residual_max",
        "particles_outside_domain",
        "threads",
        "warnings",
    ] {
        assert!(v.get(key).is_some(), "summary key {key} missing:\n{text}");
    }
    assert_eq!(v["finite"], serde_json::Value::Bool(true));
    assert_eq!(v["steps"], 3);
    assert_eq!(v["fluid_particles"], TINY_FLUID);
    assert_eq!(v["solid_particles"], 0);
    assert_eq!(v["threads"], 1);
    assert_eq!(v["scene"], "tiny");
    assert_eq!(v["mode"], "coupled");
    assert!(
        (v["fluid_mass"].as_f64().unwrap() - TINY_FLUID as f64 * 1000.0 * 0.1f64.powi(3)).abs()
            < 1e-9
    );
    assert!((v["sim_time"].as_f64().unwrap() - 0.003).abs() < 1e-12);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_scene_path_is_one_line_exit_2() {
    let dir = temp_dir("badpath");
    let missing = dir.join("no-such-scene.json");
    let o = sph(&["run", s(&missing), "--steps", "1", "--format", "none"]);
    assert_input_error(&o, "no-such-scene");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn broken_scene_is_one_line_exit_2() {
    let dir = temp_dir("broken");
    let scene = dir.join("broken.json");
    std::fs::write(&scene, "{ \"Configuration\": { \"particleRadius\": -1 } }").unwrap();
    let o = sph(&["run", s(&scene), "--steps", "1", "--format", "none"]);
    assert_input_error(&o, "broken.json");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unwritable_out_is_one_line_exit_2() {
    let (dir, scene) = tiny_scene("unwritable");
    let file = dir.join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let out = file.join("frames");
    let o = sph(&["run", s(&scene), "--steps", "1", "--out", s(&out), "-q"]);
    assert_input_error(&o, "a-file");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_flags_exit_2() {
    let o = sph(&["run", "x", "--steps", "2", "--until", "1"]);
    assert_eq!(o.status.code(), Some(2));
    let o = sph(&["run", "x", "--format", "xml"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn builtin_names_and_listing_use_scenes_dir() {
    let (dir, _) = tiny_scene("builtin");
    std::fs::create_dir_all(dir.join("family")).unwrap();
    std::fs::write(dir.join("family").join("variant-a.json"), TINY_SCENE).unwrap();
    let env = [("SPH_SCENES_DIR", dir.as_path())];
    let o = sph_env(&["scenes"], &env);
    assert_ok(&o);
    let listing = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = listing.lines().collect();
    assert_eq!(lines.len(), 2, "{listing}");
    assert!(lines[0].starts_with("family/variant-a "));
    assert!(lines[1].starts_with("tiny "));
    assert!(lines[1].contains("Tiny test scene"));

    let summary = dir.join("s.json");
    let o = sph_env(
        &[
            "run",
            "family/variant-a",
            "--steps",
            "1",
            "--format",
            "none",
            "-q",
            "--summary",
            s(&summary),
        ],
        &env,
    );
    assert_ok(&o);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert_eq!(v["scene"], "family/variant-a");
    let o = sph_env(&["run", "nope", "--steps", "1"], &env);
    assert_input_error(&o, "nope");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_writes_markdown_table() {
    let (dir, scene) = tiny_scene("bench");
    let md = dir.join("bench.md");
    let o = sph(&[
        "bench",
        "--scenes",
        s(&scene),
        "--radius",
        "0.05",
        "--steps",
        "2",
        "--out",
        s(&md),
        "-q",
    ]);
    assert_ok(&o);
    let table = std::fs::read_to_string(&md).unwrap();
    assert_eq!(table, String::from_utf8_lossy(&o.stdout));
    let rows: Vec<&str> = table
        .lines()
        .filter(|l| l.starts_with("| tiny |"))
        .collect();
    assert_eq!(rows.len(), 1, "{table}");
    assert!(rows[0].contains(&format!("| {TINY_FLUID} |")), "{table}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_runs_each_mode_and_writes_csv_beside_the_markdown() {
    let (dir, scene) = tiny_scene("bench-modes");
    let (md, csv) = (dir.join("r/bench.md"), dir.join("r/bench.csv"));
    let o = sph(&[
        "bench",
        "--scenes",
        s(&scene),
        "--steps",
        "2",
        "--mode",
        "coupled,split",
        "--out",
        s(&md),
        "--csv",
        s(&csv),
        "-q",
    ]);
    assert_ok(&o);
    let table = std::fs::read_to_string(&md).unwrap();
    assert!(table.starts_with("Machine: "), "{table}");
    assert!(table.contains("| tiny | coupled | 0.05 |"), "{table}");
    assert!(table.contains("| tiny | split | 0.05 |"), "{table}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    let header: Vec<&str> = lines[0].split(',').collect();
    let steps = header.iter().position(|h| *h == "steps").unwrap();
    for row in &lines[1..] {
        assert_eq!(row.split(',').nth(steps), Some("2"), "{row}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The columns of a `sph bench --csv` file by name, and its rows.
fn bench_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    // Fields split at the commas outside quotes (the anchor's name holds one).
    let fields = |line: &str| {
        let (mut out, mut field, mut quoted) = (Vec::new(), String::new(), false);
        for c in line.chars() {
            match c {
                '"' => quoted = !quoted,
                ',' if !quoted => out.push(std::mem::take(&mut field)),
                c => field.push(c),
            }
        }
        out.push(field);
        out
    };
    let mut lines = text.lines().map(fields);
    let header = lines.next().unwrap();
    (header, lines.collect())
}

fn column<'a>(header: &[String], row: &'a [String], name: &str) -> &'a str {
    let k = header.iter().position(|h| h == name).unwrap();
    &row[k]
}

/// `sph bench --scenes capillary --threads 2 -q` with `args` besides.
fn bench_capillary(args: &[&str]) -> Output {
    let mut all = vec!["bench", "--scenes", "capillary", "--threads", "2", "-q"];
    all.extend_from_slice(args);
    sph(&all)
}

#[test]
fn bench_by_default_measures_the_capillary_scene_in_motion() {
    // As a newcomer runs it, with fewer steps. Capillary's pools and block
    // fall freely for 44 ms before they reach the floor and the solves have
    // work.
    let dir = temp_dir("bench-auto");
    let csv = dir.join("b.csv");
    let o = bench_capillary(&["--steps", "2", "--csv", s(&csv)]);
    assert_ok(&o);
    let report = String::from_utf8_lossy(&o.stdout);
    assert!(
        report.contains("from the time in the from column"),
        "{report}"
    );
    assert!(!report.contains("at rest."), "{report}");
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    let (header, rows) = bench_csv(&csv);
    let row = &rows[0];
    let number = |name: &str| column(&header, row, name).parse::<f64>().unwrap();
    assert!(number("from_s") > 0.0, "{row:?}");
    assert_eq!(column(&header, row, "at_rest"), "false");
    assert!(number("cg_iterations") > 0.0, "{row:?}");
    assert!(number("density_error_avg_percent") > 0.0, "{row:?}");
    assert!(number("cg_force_residual_max") > 0.0, "{row:?}");
    assert!(
        number("ratio_nonpressure_per_particle_iteration") > 0.0,
        "{row:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_from_a_time_measures_from_it_and_warns_of_a_scene_at_rest() {
    let dir = temp_dir("bench-from");
    let csv = dir.join("b.csv");
    let o = bench_capillary(&["--from", "0", "--steps", "2", "--csv", s(&csv)]);
    assert_ok(&o);
    let report = String::from_utf8_lossy(&o.stdout);
    assert!(report.contains("over 2 steps from t = 0 s,"), "{report}");
    assert!(report.contains("**Warning: at rest.**"), "{report}");
    assert!(report.contains("— (at rest)"), "{report}");
    assert!(stderr(&o).contains("warning: capillary"), "{}", stderr(&o));
    let (header, rows) = bench_csv(&csv);
    let row = &rows[0];
    assert_eq!(column(&header, row, "from_s"), "0");
    assert_eq!(column(&header, row, "at_rest"), "true");
    assert_eq!(column(&header, row, "cg_iterations"), "0");
    assert_eq!(column(&header, row, "ratio_step_per_particle"), "");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_names_the_preconditioner_it_was_given() {
    let o = bench_capillary(&[
        "--from",
        "0",
        "--steps",
        "1",
        "--preconditioner",
        "rigid-bodies",
    ]);
    assert_ok(&o);
    let report = String::from_utf8_lossy(&o.stdout);
    assert!(
        report.contains("Non-pressure CG preconditioner: rigid-bodies in every run"),
        "{report}"
    );
    let bad = bench_capillary(&["--preconditioner", "ilu"]);
    assert!(!bad.status.success());
}

#[test]
fn sweep_writes_csv_and_plot() {
    let (dir, scene) = tiny_scene("sweep");
    let out = dir.join("sweep");
    let o = sph(&[
        "sweep",
        s(&scene),
        "--until",
        "0.004",
        "--cg-tol",
        "1e-2,1e-5",
        "--pressure-tol",
        "1,0.01",
        "--dt",
        "2e-3,1e-3",
        "--reference",
        "1e-8,0.001,5e-4",
        "--out",
        s(&out),
        "-q",
    ]);
    assert_ok(&o);
    let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    // Per mode (coupled, split) and parameter: one tight run and two swept.
    assert_eq!(text.lines().count(), 1 + 2 * 3 * 3, "{text}");
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (reference, deviation, sim_time) = (
        col("reference"),
        col("position_deviation_rms_r"),
        col("sim_time"),
    );
    for row in text.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        let d: f64 = f[deviation].parse().unwrap();
        if f[reference] == "true" {
            assert_eq!(d, 0.0);
        } else {
            assert!(d.is_finite() && d >= 0.0, "{row}");
        }
        // Every run simulates the same time.
        let t: f64 = f[sim_time].parse().unwrap();
        assert!((t - 0.004).abs() < 1e-9, "{row}");
    }
    let png = std::fs::read(out.join("sweep.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // A wrong --reference is one error line and nothing written.
    let out2 = dir.join("sweep2");
    let o = sph(&[
        "sweep",
        s(&scene),
        "--reference",
        "1e-8,0.001",
        "--out",
        s(&out2),
    ]);
    assert_input_error(&o, "--reference");
    assert!(!out2.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_that_ejects_most_particles_exits_1_and_the_summary_says_why() {
    // The longest step and the strongest gravity a scene may ask for, each
    // in range, together: the first step throws the water through the
    // floor, faster than the scene's energy allows. Not a result.
    let dir = temp_dir("ejected");
    let scene = dir.join("thrown.json");
    let text = TINY_SCENE.replace(
        "\"timeStepSize\": 0.001",
        "\"timeStepSize\": 1.0, \"gravitation\": [0, -1000, 0]",
    );
    assert_ne!(text, TINY_SCENE);
    std::fs::write(&scene, text).unwrap();
    let summary = dir.join("summary.json");
    let o = sph(&[
        "run",
        s(&scene),
        "--steps",
        "5",
        "--format",
        "none",
        "-q",
        "--summary",
        s(&summary),
    ]);
    assert_eq!(o.status.code(), Some(1), "stderr:\n{}", stderr(&o));
    let err = stderr(&o);
    let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("error: ")).collect();
    assert_eq!(errors.len(), 1, "{err}");
    assert!(
        errors[0].contains("step 1") && errors[0].contains("particles were ejected"),
        "{err}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert!(
        v["error"]
            .as_str()
            .is_some_and(|e| e.contains("particles were ejected")),
        "{v}"
    );
    assert_eq!(v["steps"], 1, "{v}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The state after `steps` steps of the capillary scene at 4 cm (fluid,
/// porous elastic solid, drag, adhesion and buoyancy), run through the
/// library on `threads` threads with the options `sph run` uses: one CSV
/// row per dynamic particle, as `sph run --format csv` writes it.
fn library_rows(steps: usize, threads: usize) -> Vec<String> {
    use sph_core::scene::{load_scene_file, SceneOverrides};
    use sph_solve::{Simulation, SimulationOptions};
    let overrides = SceneOverrides {
        particle_radius: Some(0.04),
        ..Default::default()
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/capillary.json");
    let world = load_scene_file(&path, &overrides, &sph_solve::terms::scene_keys())
        .expect("scene loads")
        .world;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    let sim = pool.install(|| {
        let mut sim = Simulation::new(world, SimulationOptions::default());
        for _ in 0..steps {
            sim.step().expect("step");
        }
        sim
    });
    let set = &sim.particles.dynamic;
    let (saturation, porosity) = (sim.saturation(), sim.porosity());
    let n_fluid = sim.particles.n_fluid;
    let opt = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
    (0..set.len())
        .map(|k| {
            let (x, v) = (set.position[k], set.velocity[k]);
            let (phase, sat, por) = if k < n_fluid {
                ("fluid", None, porosity.map(|p| p[k]))
            } else {
                ("solid", saturation.map(|s| s[k]), None)
            };
            format!(
                "{phase},{},{},{},{},{},{},{},{},{},{},{},{}",
                set.id[k],
                x.x,
                x.y,
                x.z,
                v.x,
                v.y,
                v.z,
                sim.density(k),
                sim.pressure_pa(k),
                opt(sat),
                opt(por),
                sim.time
            )
        })
        .collect()
}

#[test]
fn the_library_gives_the_numbers_of_the_binary() {
    // Every block of the coupled system is in this scene; 30 steps take in
    // a Morton reorder (every 25) and searches that refill kept lists.
    let steps = 30;
    let dir = temp_dir("library");
    let out = dir.join("frames");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/capillary.json");
    let steps_arg = steps.to_string();
    let o = sph(&[
        "run",
        s(&scene),
        "--radius",
        "0.04",
        "--steps",
        &steps_arg,
        "--every",
        &steps_arg,
        "--format",
        "csv",
        "--threads",
        "2",
        "--out",
        s(&out),
        "-q",
    ]);
    assert_ok(&o);
    let text = std::fs::read_to_string(out.join("frame_00001.csv")).expect("last frame");
    let binary: Vec<&str> = text
        .lines()
        .skip(1)
        .filter(|l| !l.starts_with("boundary"))
        .collect();
    let library = library_rows(steps, 2);
    assert!(library.iter().any(|r| r.starts_with("solid")));
    assert_eq!(binary.len(), library.len());
    for (b, l) in binary.iter().zip(&library) {
        assert_eq!(b, l, "binary (left) and library (right) differ");
    }
    // The state moved: the comparison is not one of two initial states.
    let first = std::fs::read_to_string(out.join("frame_00000.csv")).expect("first frame");
    assert!(first.lines().nth(1) != binary.first().copied());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bgeo_frames_carry_the_vtk_attributes() {
    use splashsurf_lib::io::bgeo_format::{load_bgeo_file, AttributeStorage};
    let (dir, scene) = tiny_scene("bgeo");
    let out = dir.join("out");
    let o = sph(&[
        "run",
        s(&scene),
        "--steps",
        "2",
        "--every",
        "2",
        "--format",
        "bgeo",
        "--threads",
        "1",
        "--out",
        s(&out),
        "-q",
    ]);
    assert_ok(&o);
    assert_eq!(
        sorted_files(&out, ".bgeo"),
        ["boundary.bgeo", "frame_00000.bgeo", "frame_00001.bgeo"]
    );
    let frame = load_bgeo_file(out.join("frame_00001.bgeo")).expect("bgeo reads back");
    assert_eq!(frame.header.num_points as usize, TINY_FLUID);
    let names: Vec<&str> = frame
        .attribute_data
        .iter()
        .map(|(n, _)| n.as_str())
        .collect();
    for name in ["id", "velocity", "density", "pressure", "phase", "time"] {
        assert!(names.contains(&name), "{name} in {names:?}");
    }
    let attribute =
        |name: &str| &frame.attribute_data[names.iter().position(|n| *n == name).unwrap()].1;
    match attribute("phase") {
        AttributeStorage::Int(p) => assert!(p.iter().all(|&p| p == 0)),
        other => panic!("phase {other:?}"),
    }
    match attribute("time") {
        AttributeStorage::Float(t) => assert!(t.iter().all(|&t| (t - 0.002).abs() < 1e-7)),
        other => panic!("time {other:?}"),
    }
    // The same values as the VTK frame of the same run (one thread: bitwise the same run).
    let vtk_out = dir.join("vtk");
    let o = sph(&[
        "run",
        s(&scene),
        "--steps",
        "2",
        "--every",
        "2",
        "--threads",
        "1",
        "--out",
        s(&vtk_out),
        "-q",
    ]);
    assert_ok(&o);
    let vtk = vtkio::Vtk::import(vtk_out.join("frame_00001.vtk")).expect("vtk frame");
    let vtkio::model::DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!("not an unstructured grid")
    };
    let Some(vtkio::model::Piece::Inline(piece)) = pieces.into_iter().next() else {
        panic!("no piece")
    };
    let vtk_density: Vec<f32> = piece
        .data
        .point
        .iter()
        .find_map(|a| match a {
            vtkio::model::Attribute::DataArray(d) if d.name == "density" => {
                d.data.clone().cast_into::<f32>()
            }
            _ => None,
        })
        .expect("density in the VTK frame");
    match attribute("density") {
        AttributeStorage::Float(d) => assert_eq!(d, &vtk_density),
        other => panic!("density {other:?}"),
    }
    match attribute("velocity") {
        AttributeStorage::Vector(3, v) => assert_eq!(v.len(), 3 * TINY_FLUID),
        other => panic!("velocity {other:?}"),
    }
    match &frame.positions {
        AttributeStorage::Vector(3, p) => {
            assert!(p.iter().all(|c| c.is_finite() && c.abs() < 1.0))
        }
        other => panic!("positions {other:?}"),
    }
    let boundary = load_bgeo_file(out.join("boundary.bgeo")).expect("boundary reads back");
    assert!(boundary.header.num_points > 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn surfaces_beside_frames_and_from_frames() {
    let (dir, scene) = tiny_scene("surface");
    let out = dir.join("out");
    let o = sph(&[
        "run",
        s(&scene),
        "--steps",
        "2",
        "--every",
        "1",
        "--surface",
        "--mesh-format",
        "ply",
        "--out",
        s(&out),
    ]);
    assert_ok(&o);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("(3 frames, "), "{stdout}");
    assert_eq!(
        sorted_files(&out, ".ply"),
        [
            "surface_00000.ply",
            "surface_00001.ply",
            "surface_00002.ply"
        ]
    );
    let mesh = std::fs::read(out.join("surface_00002.vtk")).unwrap();
    let text = String::from_utf8_lossy(&mesh);
    assert!(text.contains("DATASET UNSTRUCTURED_GRID"));
    let pvd = std::fs::read_to_string(out.join("surface.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet ").count(), 3);
    assert!(pvd.contains("file=\"surface_00002.vtk\""));

    // The same meshes again from the frames, into another directory.
    let again = dir.join("again");
    let o = sph(&[
        "surface",
        s(&out),
        "--radius",
        "0.05",
        "--mesh-format",
        "ply",
        "--out",
        s(&again),
        "-q",
    ]);
    assert_ok(&o);
    assert_eq!(sorted_files(&again, ".ply"), sorted_files(&out, ".ply"));
    // A bad frame is refused before any mesh is written.
    let bad = dir.join("bad");
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::copy(out.join("frame_00000.vtk"), bad.join("frame_00000.vtk")).unwrap();
    std::fs::write(bad.join("frame_00001.vtk"), "not a frame").unwrap();
    let o = sph(&["surface", s(&bad), "--radius", "0.05"]);
    assert_input_error(&o, "frame_00001.vtk");
    assert!(sorted_files(&bad, ".vtk").len() == 2, "nothing written");
    // A frame without the phase field.
    std::fs::copy(out.join("surface_00000.vtk"), bad.join("frame_00001.vtk")).unwrap();
    let o = sph(&["surface", s(&bad), "--radius", "0.05"]);
    assert_input_error(&o, "no `phase` point field");
    let o = sph(&[
        "surface",
        s(&out),
        s(&bad.join("frame_00000.vtk")),
        "--radius",
        "0.05",
        "--out",
        s(&again),
    ]);
    assert_input_error(&o, "would write the same meshes");
    let o = sph(&["surface", s(&dir.join("missing")), "--radius", "0.05"]);
    assert_input_error(&o, "missing");
    let o = sph(&["run", s(&scene), "--surface", "--format", "none"]);
    assert_input_error(&o, "--format none");
    let o = sph(&["run", s(&scene), "--surface", "--cube-size", "0"]);
    assert_input_error(&o, "--cube-size");
    let o = sph(&["run", s(&scene), "--iso", "0.5"]);
    assert_input_error(&o, "apply with --surface");
    let _ = std::fs::remove_dir_all(&dir);
}
