//! Checkpoints through the binary: a run killed (SIGKILL) at every point of
//! a checkpoint write resumes to the frames and summary of an
//! uninterrupted run; damaged checkpoints are refused naming the file;
//! SIGTERM and SIGHUP stop a run as Ctrl-C does; a resumed run numbers its
//! frames, fills its summary and finds its directories as an uninterrupted
//! one; special output files are written through, never replaced.

use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::{temp_dir, without_timings, write_scene};

fn sph_in(cwd: &Path, args: &[&str], env: Option<(&str, &str)>) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sph"));
    cmd.args(args).current_dir(cwd);
    if let Some((k, v)) = env {
        cmd.env(k, v);
    }
    cmd.output().expect("run sph")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The summary without what differs between equal runs (timings, paths).
/// Name and bytes of every frame file and of `series.pvd` in `dir`.
fn frames(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("frame_") || n == "series.pvd")
        .map(|n| (n.clone(), std::fs::read(dir.join(&n)).unwrap()))
        .collect();
    files.sort();
    files
}

fn names(files: &[(String, Vec<u8>)]) -> Vec<&str> {
    files.iter().map(|(n, _)| n.as_str()).collect()
}

/// `sph run soak.json` into `out` with the options every run here shares
/// (a frame every 3 steps unless `extra` says otherwise).
fn run_args<'a>(scene: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let every = if extra.contains(&"--every") {
        &[][..]
    } else {
        &["--every", "3"][..]
    };
    let mut args = vec![
        "run",
        scene,
        "--format",
        "csv",
        "-q",
        "--threads",
        "2",
        "--out",
        out,
    ];
    args.extend_from_slice(every);
    args.extend_from_slice(extra);
    args
}

#[test]
fn killed_at_every_point_of_a_checkpoint_write_resumes_bit_for_bit() {
    let dir = temp_dir("ckpt", "kill");
    let scene = write_scene(&dir);
    let s = scene.to_str().unwrap();
    let full = dir.join("full");
    let full_summary = full.join("summary.json");
    let out = sph_in(
        &dir,
        &run_args(
            s,
            full.to_str().unwrap(),
            &["--steps", "14", "--summary", full_summary.to_str().unwrap()],
        ),
        None,
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let expected = frames(&full);
    assert_eq!(expected.len(), 6, "{:?}", names(&expected));

    // Checkpoints at steps 4, 8, 12: killed in the second (a first one
    // exists) at each of its six points, and in the first (none yet).
    let cases = (1..=6).map(|k| (2, k)).chain((1..=6).map(|k| (1, k)));
    for (number, point) in cases {
        let killed = dir.join(format!("killed-{number}-{point}"));
        let summary = killed.join("summary.json");
        let spec = format!("{number}:{point}");
        let out = sph_in(
            &dir,
            &run_args(
                s,
                killed.to_str().unwrap(),
                &[
                    "--steps",
                    "14",
                    "--checkpoint-every",
                    "4",
                    "--summary",
                    summary.to_str().unwrap(),
                ],
            ),
            Some(("SPH_CRASH_AT", &spec)),
        );
        assert_eq!(out.status.signal(), Some(9), "{spec}: {}", stderr(&out));
        assert!(!summary.exists(), "{spec}: no summary after kill -9");
        let out = sph_in(
            &dir,
            &[
                "run",
                "--resume",
                killed.to_str().unwrap(),
                "-q",
                "--threads",
                "2",
            ],
            None,
        );
        if number == 1 && point <= 4 {
            // Killed before the first checkpoint was in place: there is none.
            assert_eq!(out.status.code(), Some(2), "{spec}: {}", stderr(&out));
            assert!(
                stderr(&out).contains("no checkpoint"),
                "{spec}: {}",
                stderr(&out)
            );
            continue;
        }
        assert!(out.status.success(), "{spec}: {}", stderr(&out));
        let got = frames(&killed);
        assert_eq!(names(&got), names(&expected), "{spec}");
        assert!(got == expected, "{spec}: frames differ after resuming");
        assert_eq!(
            without_timings(&summary),
            without_timings(&full_summary),
            "{spec}"
        );
        assert!(killed.join("checkpoint/state.bin").is_file(), "{spec}");
        assert!(!killed.join("checkpoint.tmp").exists(), "{spec}");
        assert!(!killed.join("checkpoint.old").exists(), "{spec}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn damaged_checkpoints_are_refused_naming_the_file() {
    let dir = temp_dir("ckpt", "damaged");
    let scene = write_scene(&dir);
    let s = scene.to_str().unwrap();
    let run = dir.join("run");
    let r = run.to_str().unwrap();
    let out = sph_in(
        &dir,
        &run_args(s, r, &["--steps", "6", "--checkpoint-every", "6"]),
        None,
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let state_path = run.join("checkpoint/state.bin");
    let record_path = run.join("checkpoint/run.json");
    let state = std::fs::read(&state_path).unwrap();
    let record = std::fs::read_to_string(&record_path).unwrap();
    let resume = || sph_in(&dir, &["run", "--resume", r, "-q", "--steps", "9"], None);

    let mut damaged: Vec<(String, Vec<u8>)> = Vec::new();
    // A flipped bit in every part of the file: magic, version, header,
    // fields, checksum.
    for at in [
        0,
        9,
        20,
        state.len() / 4,
        state.len() / 2,
        state.len() - 30,
        state.len() - 1,
    ] {
        for bit in [0, 5] {
            let mut b = state.clone();
            b[at] ^= 1 << bit;
            damaged.push((format!("bit {bit} of byte {at} flipped"), b));
        }
    }
    let mut appended = state.clone();
    appended.push(0);
    damaged.push(("a byte appended".into(), appended));
    for keep in [0, 7, state.len() / 2, state.len() - 1] {
        damaged.push((format!("truncated to {keep} bytes"), state[..keep].to_vec()));
    }
    for (what, bytes) in damaged {
        std::fs::write(&state_path, &bytes).unwrap();
        let out = resume();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert_eq!(err.lines().count(), 1, "{what}: {err}");
        assert!(
            err.contains("state.bin") && !err.contains("panicked"),
            "{what}: {err}"
        );
    }
    std::fs::write(&state_path, &state).unwrap();

    // The record: of another checkpoint, a zero checkpoint interval, not JSON.
    let v: serde_json::Value = serde_json::from_str(&record).unwrap();
    let mut other = v.clone();
    other["state_checksum"] = (v["state_checksum"].as_u64().unwrap() ^ 1).into();
    let mut zero = v.clone();
    zero["checkpoint_every"] = 0.into();
    for (what, text) in [
        ("another state's checksum", other.to_string()),
        ("checkpoint_every 0", zero.to_string()),
        ("cut short", record[..record.len() / 2].to_string()),
    ] {
        std::fs::write(&record_path, text).unwrap();
        let out = resume();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert!(
            err.contains("run.json") && !err.contains("panicked"),
            "{what}: {err}"
        );
    }
    std::fs::write(&record_path, &record).unwrap();
    let out = resume();
    assert!(out.status.success(), "intact again: {}", stderr(&out));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Start a long run, wait for its second frame, send `signal`.
fn stopped_by(dir: &Path, scene: &str, out: &Path, summary: &Path, signal: &str) -> Output {
    let child = Command::new(env!("CARGO_BIN_EXE_sph"))
        .args(run_args(
            scene,
            out.to_str().unwrap(),
            &[
                "--steps",
                "4000",
                "--every",
                "500",
                "--summary",
                summary.to_str().unwrap(),
            ],
        ))
        .current_dir(dir)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    // Waiting for a file, not for a time: the run is well under way then.
    let second_frame = out.join("frame_00001.csv");
    while !second_frame.exists() {
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    child.wait_with_output().expect("wait")
}

#[test]
fn sigterm_and_sighup_stop_like_ctrl_c_and_resume_as_if_never_stopped() {
    let dir = temp_dir("ckpt", "signals");
    let scene = write_scene(&dir);
    let s = scene.to_str().unwrap();
    let full = dir.join("full");
    let full_summary = full.join("summary.json");
    let out = sph_in(
        &dir,
        &run_args(
            s,
            full.to_str().unwrap(),
            &[
                "--steps",
                "4000",
                "--every",
                "500",
                "--summary",
                full_summary.to_str().unwrap(),
            ],
        ),
        None,
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let expected = frames(&full);
    for (signal, code, name) in [
        ("-TERM", 143, "SIGTERM"),
        ("-HUP", 129, "SIGHUP"),
        ("-INT", 130, "Ctrl-C"),
    ] {
        let out_dir = dir.join(name);
        let summary = dir.join(format!("{name}.json"));
        let out = stopped_by(&dir, s, &out_dir, &summary, signal);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(code), "{name}: {err}");
        assert!(err.contains(name) && err.contains("--resume"), "{err}");
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
        assert!(v["error"].as_str().unwrap().contains(name), "{v}");
        let steps = v["steps"].as_u64().unwrap();
        assert!(steps > 0 && steps < 4000, "{steps}");
        assert!(out_dir.join("checkpoint/state.bin").is_file());
        // The last frame shows where it stopped.
        let stopped = frames(&out_dir);
        let (_, last) = stopped.last().unwrap();
        let last = String::from_utf8_lossy(last);
        let time = last.lines().nth(1).unwrap().rsplit(',').next().unwrap();
        let sim_time = v["sim_time"].as_f64().unwrap();
        assert!((time.parse::<f64>().unwrap() - sim_time).abs() <= 1e-12 * sim_time);

        let resumed = sph_in(
            &dir,
            &[
                "run",
                "--resume",
                out_dir.to_str().unwrap(),
                "-q",
                "--threads",
                "2",
            ],
            None,
        );
        assert!(resumed.status.success(), "{}", stderr(&resumed));
        let got = frames(&out_dir);
        assert_eq!(names(&got), names(&expected), "{name}: frame numbering");
        assert!(got == expected, "{name}: frames differ after resuming");
        assert_eq!(without_timings(&summary), without_timings(&full_summary));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn resumes_find_their_paths_keep_their_summary_and_refuse_other_options() {
    let dir = temp_dir("ckpt", "honest");
    let scene = write_scene(&dir);
    let here = dir.join("here");
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&here).unwrap();
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::fs::copy(&scene, here.join("soak.json")).unwrap();
    // Relative scene, output and summary paths, from `here`.
    let out = sph_in(
        &here,
        &run_args(
            "soak.json",
            "out",
            &[
                "--steps",
                "40",
                "--every",
                "20",
                "--checkpoint-every",
                "40",
                "--summary",
                "out/summary.json",
            ],
        ),
        None,
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let original = here.join("out");
    let finished = without_timings(&original.join("summary.json"));
    for key in ["density_error_avg_percent", "density_error_max_percent"] {
        assert!(finished[key].as_f64().unwrap() > 0.0, "{key}: {finished}");
    }

    // Resuming the finished run from elsewhere changes nothing.
    let out = sph_in(
        &elsewhere,
        &["run", "--resume", original.to_str().unwrap(), "-q"],
        None,
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(without_timings(&original.join("summary.json")), finished);
    assert!(!elsewhere.join("out").exists());

    // Options that would change the run are refused; a new end is honoured.
    let o = original.to_str().unwrap();
    for flag in [
        &["--radius", "0.04"][..],
        &["--format", "vtk"],
        &["--every", "3"],
        &["--mode", "split"],
        &["--out", "other"],
    ] {
        let mut args = vec!["run", "--resume", o, "-q"];
        args.extend_from_slice(flag);
        let out = sph_in(&elsewhere, &args, None);
        assert_eq!(out.status.code(), Some(2), "{flag:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(flag[0]), "{}", stderr(&out));
    }
    // A copy of the output directory resumes into the copy.
    let copy = dir.join("copy");
    assert!(Command::new("cp")
        .args(["-r", o, copy.to_str().unwrap()])
        .status()
        .unwrap()
        .success());
    let before = frames(&original);
    let out = sph_in(
        &elsewhere,
        &[
            "run",
            "--resume",
            copy.to_str().unwrap(),
            "-q",
            "--steps",
            "60",
        ],
        None,
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(frames(&original) == before, "the original is untouched");
    assert_eq!(
        names(&frames(&copy)),
        [
            "frame_00000.csv",
            "frame_00001.csv",
            "frame_00002.csv",
            "frame_00003.csv"
        ]
    );
    let v = without_timings(&copy.join("summary.json"));
    assert_eq!(v["steps"], 60);

    // The scene changed since the checkpoint: refused.
    let text = std::fs::read_to_string(here.join("soak.json")).unwrap();
    std::fs::write(here.join("soak.json"), text.replace("0.02", "0.03")).unwrap();
    let out = sph_in(
        &elsewhere,
        &["run", "--resume", o, "-q", "--steps", "60"],
        None,
    );
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("soak.json"), "{}", stderr(&out));

    // Another run into the same directory leaves no checkpoint to resume.
    let out = sph_in(
        &here,
        &run_args("soak.json", "out", &["--steps", "2"]),
        None,
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let out = sph_in(&elsewhere, &["run", "--resume", o, "-q"], None);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("no checkpoint"), "{}", stderr(&out));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn special_output_files_are_written_through_never_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = temp_dir("ckpt", "special");
    let scene = write_scene(&dir);
    let s = scene.to_str().unwrap();
    let summary_run = |summary: &str| {
        sph_in(
            &dir,
            &[
                "run",
                s,
                "--steps",
                "2",
                "--format",
                "none",
                "-q",
                "--summary",
                summary,
            ],
            None,
        )
    };
    // /dev/null stays the device.
    let out = summary_run("/dev/null");
    assert!(out.status.success(), "{}", stderr(&out));
    let meta = std::fs::metadata("/dev/null").unwrap();
    assert!(meta.file_type().is_char_device());
    // /dev/full: no space left is a failed run (exit 1) naming the file.
    let out = summary_run("/dev/full");
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("/dev/full"), "{}", stderr(&out));
    assert!(std::fs::metadata("/dev/full")
        .unwrap()
        .file_type()
        .is_char_device());
    // A FIFO gets the summary and stays a FIFO.
    let fifo = dir.join("fifo");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let out = summary_run(fifo.to_str().unwrap());
    assert!(out.status.success(), "{}", stderr(&out));
    let text = reader.join().unwrap();
    assert!(text.contains("\"steps\": 2"), "{text}");
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    // A symlink stays a symlink; its target gets the summary.
    let target = dir.join("target.json");
    std::fs::write(&target, "old").unwrap();
    let link = dir.join("link.json");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let out = summary_run(link.to_str().unwrap());
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::read_to_string(&target)
        .unwrap()
        .contains("\"steps\": 2"));
    // A summary path that cannot be written is found before the run.
    let out = summary_run("/proc/sph-summary.json");
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("/proc/sph-summary.json"),
        "{}",
        stderr(&out)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_full_disk_while_running_is_a_failed_run_not_bad_input() {
    // The second frame's name leads to /dev/full: the run starts (its
    // paths are writable), writes frame 0, then cannot write frame 1.
    let dir = temp_dir("ckpt", "full");
    let scene = write_scene(&dir);
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::os::unix::fs::symlink("/dev/full", out.join("frame_00001.csv")).unwrap();
    let summary = dir.join("summary.json");
    let (s, o, sm) = (
        scene.to_str().unwrap(),
        out.to_str().unwrap(),
        summary.to_str().unwrap(),
    );
    let run = sph_in(
        &dir,
        &run_args(s, o, &["--steps", "6", "--summary", sm]),
        None,
    );
    let err = stderr(&run);
    assert_eq!(run.status.code(), Some(1), "{err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(
        lines[0].starts_with("error: cannot write /dev/full") && lines[0].contains("No space"),
        "{err}"
    );
    assert!(out.join("frame_00000.csv").is_file());
    // The summary says why, and the device is still the device.
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert!(
        v["error"].as_str().is_some_and(|e| e.contains("No space")),
        "{v}"
    );
    assert_eq!(v["steps"], 3, "{v}");
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::metadata("/dev/full")
        .unwrap()
        .file_type()
        .is_char_device());
    let _ = std::fs::remove_dir_all(&dir);
}
