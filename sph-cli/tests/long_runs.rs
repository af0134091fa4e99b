//! Long runs through the binary: a run resumed from its checkpoint ends
//! with the same frames and summary as an uninterrupted one, and Ctrl-C
//! stops after the current step with frame, checkpoint and summary (exit 130).

use std::process::Command;

mod common;
use common::{temp_dir, without_timings, write_scene};

fn sph(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sph"))
        .args(args)
        .output()
        .expect("run sph")
}

#[test]
fn resumed_run_ends_like_an_uninterrupted_one() {
    let dir = temp_dir("long", "resume");
    let scene = write_scene(&dir);
    let full = dir.join("full");
    let s = scene.to_str().unwrap();
    let out = sph(&[
        "run",
        s,
        "--steps",
        "30",
        "--every",
        "10",
        "--format",
        "csv",
        "-q",
        "--threads",
        "2",
        "--out",
        full.to_str().unwrap(),
        "--summary",
        full.join("summary.json").to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The same run, stopped at step 10 with a checkpoint there.
    let stop10 = dir.join("stop10");
    let out = sph(&[
        "run",
        s,
        "--steps",
        "10",
        "--every",
        "10",
        "--format",
        "csv",
        "-q",
        "--threads",
        "2",
        "--checkpoint-every",
        "10",
        "--out",
        stop10.to_str().unwrap(),
        "--summary",
        stop10.join("summary.json").to_str().unwrap(),
    ]);
    assert!(out.status.success());
    assert!(
        stop10.join("checkpoint/state.bin").is_file()
            && stop10.join("checkpoint/run.json").is_file()
    );
    // Its record says 10 steps; resume it with the end of the full run.
    let record_path = stop10.join("checkpoint/run.json");
    let mut record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&record_path).unwrap()).unwrap();
    record["end_steps"] = serde_json::json!(30);
    record["summary"] = serde_json::json!(stop10.join("summary.json"));
    std::fs::write(&record_path, record.to_string()).unwrap();
    let out = sph(&[
        "run",
        "--resume",
        stop10.to_str().unwrap(),
        "-q",
        "--threads",
        "2",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for frame in ["frame_00001.csv", "frame_00002.csv", "frame_00003.csv"] {
        let a = std::fs::read(full.join(frame)).expect(frame);
        let b = std::fs::read(stop10.join(frame)).expect(frame);
        assert!(a == b, "{frame} differs after resuming");
    }
    assert_eq!(
        without_timings(&full.join("summary.json")),
        without_timings(&stop10.join("summary.json"))
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ctrl_c_finishes_the_step_and_saves_everything() {
    let dir = temp_dir("long", "interrupt");
    let scene = write_scene(&dir);
    let out_dir = dir.join("out");
    let summary = dir.join("summary.json");
    let mut child = Command::new(env!("CARGO_BIN_EXE_sph"))
        .args([
            "run",
            scene.to_str().unwrap(),
            "--steps",
            "100000",
            "--format",
            "csv",
            "--every",
            "1000",
            "-q",
            "--out",
            out_dir.to_str().unwrap(),
            "--summary",
            summary.to_str().unwrap(),
        ])
        .spawn()
        .expect("spawn");
    // Let it load and take some steps.
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let exit = child.wait().expect("wait");
    assert_eq!(exit.code(), Some(130));
    assert!(out_dir.join("checkpoint/state.bin").is_file());
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).expect("summary")).unwrap();
    let steps = s["steps"].as_u64().unwrap();
    assert!(steps > 0 && steps < 100000);
    let frames = std::fs::read_dir(&out_dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with("frame_"))
        .count();
    assert!(frames >= 2, "first and last frame");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn iteration_caps_are_warned_about_while_running_and_counted() {
    let dir = temp_dir("long", "caps");
    let scene = write_scene(&dir);
    // Two pressure iterations cannot reach 1e-6 % once the water has landed.
    let text = std::fs::read_to_string(&scene).unwrap().replace(
        r#""PIISPH": { "drag": 1.0,"#,
        r#""PIISPH": { "minIterations": 2, "maxIterations": 2, "maxError": 1e-6, "drag": 1.0,"#,
    );
    std::fs::write(&scene, text).unwrap();
    let summary = dir.join("summary.json");
    let out = sph(&[
        "run",
        scene.to_str().unwrap(),
        "--steps",
        "200",
        "--format",
        "none",
        "-q",
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr
            .lines()
            .any(|l| l.starts_with("warning: step") && l.contains("iteration cap")),
        "{stderr}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert!(s["pressure_max_iterations_hit"].as_u64().unwrap() > 0);
    let _ = std::fs::remove_dir_all(&dir);
}
