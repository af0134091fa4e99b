//! Bad input through the `sph` binary: every malformed scene of the table
//! the loader's tests use (`sph-core/tests/common/bad_scenes.rs`), bad
//! flags, and paths that cannot be read or written. Each must exit with
//! code 2 and exactly one line on stderr, `error: ...` naming the file (or
//! flag), the key and the value, never a panic, and leave no output behind.

#[path = "../../sph-core/tests/common/bad_scenes.rs"]
mod bad_scenes;

use bad_scenes::{cases, VALID_SCENE};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

fn temp_dir(tag: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("sph-cli-bad-{}-{tag}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

fn sph(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sph"))
        .args(args)
        .env_remove("SPH_SCENES_DIR")
        .output()
        .expect("run sph")
}

/// The one `error:` line of a bad-input exit, or why the output is wrong.
fn input_error_line(o: &Output) -> Result<String, String> {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    if err.contains("panicked") || err.contains("RUST_BACKTRACE") {
        return Err(format!("panic:\n{err}"));
    }
    if o.status.code() != Some(2) {
        return Err(format!("exit code {:?}, stderr:\n{err}", o.status.code()));
    }
    let lines: Vec<&str> = err.lines().collect();
    if lines.len() != 1 {
        return Err(format!("{} lines on stderr:\n{err}", lines.len()));
    }
    match lines[0].strip_prefix("error: ") {
        Some(rest) => Ok(rest.to_string()),
        None => Err(format!("not an `error:` line: {err}")),
    }
}

/// Exit 2 and one `error:` line containing every needle; returns the line.
#[track_caller]
fn assert_input_error(o: &Output, needles: &[&str]) -> String {
    let line = input_error_line(o).unwrap_or_else(|e| panic!("{e}"));
    for n in needles {
        assert!(line.contains(n), "`{n}` not in: {line}");
    }
    line
}

/// Files below `dir` (none if it does not exist).
fn files_below(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(files_below(&p));
            } else {
                out.push(p);
            }
        }
    }
    out
}

#[test]
fn every_malformed_scene_exits_2_with_one_line() {
    let dir = temp_dir("table");
    let cases = cases();
    assert!(cases.len() >= 40);
    let mut failures = Vec::new();
    for case in &cases {
        let scene = dir.join(case.file_name());
        std::fs::write(&scene, case.text()).unwrap();
        let out = dir.join(format!("out-{}", case.name));
        let summary = dir.join(format!("summary-{}.json", case.name));
        let o = sph(&[
            "run",
            s(&scene),
            "--steps",
            "2",
            "--format",
            "csv",
            "--out",
            s(&out),
            "--summary",
            s(&summary),
            "-q",
        ]);
        match input_error_line(&o) {
            Err(why) => failures.push(format!("{}: {why}", case.name)),
            Ok(line) => {
                if let Err(why) = case.check_line(&line) {
                    failures.push(why);
                }
            }
        }
        // Refused before anything was written.
        let written = files_below(&out);
        if !written.is_empty() || summary.exists() {
            failures.push(format!("{}: left output behind: {written:?}", case.name));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_flags_exit_2_with_one_line_naming_the_flag() {
    let dir = temp_dir("flags");
    let scene = dir.join("valid.json");
    std::fs::write(&scene, VALID_SCENE).unwrap();
    let out = dir.join("out");
    let sc = s(&scene);
    let table: &[(&[&str], &[&str])] = &[
        (&["--radius", "0"], &["--radius", "'0'"]),
        (&["--radius", "-1"], &["--radius", "'-1'"]),
        (&["--radius", "nan"], &["--radius", "'nan'"]),
        (&["--radius", "inf"], &["--radius", "'inf'"]),
        (&["--radius", "abc"], &["--radius", "'abc'"]),
        (
            &["--radius", "1e-12"],
            &["valid.json", "overrides.particle_radius", "0.000000000001"],
        ),
        (&["--steps", "0"], &["--steps", "'0'"]),
        (&["--steps", "-3"], &["--steps", "'-3'"]),
        (&["--steps", "many"], &["--steps", "'many'"]),
        (&["--until", "-1"], &["--until", "'-1'"]),
        (&["--until", "0"], &["--until", "'0'"]),
        (&["--until", "NaN"], &["--until", "'NaN'"]),
        (&["--every", "0"], &["--every", "'0'"]),
        (&["--every", "-2"], &["--every", "'-2'"]),
        (&["--threads", "0"], &["--threads", "'0'"]),
        (&["--threads", "100000"], &["--threads 100000", "at most"]),
        (
            &["--format", "xml"],
            &["--format", "'xml'", "vtk, csv, bgeo, none"],
        ),
        (&["--cube-size", "0.01"], &["--cube-size", "'0.01'"]),
        (&["--iso", "1"], &["--iso", "'1'"]),
        (
            &["--smoothing-length", "-2"],
            &["--smoothing-length", "'-2'"],
        ),
        (
            &["--mesh-format", "stl"],
            &["--mesh-format", "'stl'", "obj, ply"],
        ),
        (&["--mode", "fast"], &["--mode", "'fast'", "coupled, split"]),
        (&["--steps", "2", "--until", "1"], &["--steps", "--until"]),
        (&["--no-such-flag"], &["--no-such-flag"]),
    ];
    for (flags, needles) in table {
        let mut args = vec!["run", sc, "--out", s(&out), "-q"];
        args.extend_from_slice(flags);
        let o = sph(&args);
        let line = input_error_line(&o).unwrap_or_else(|e| panic!("{flags:?}: {e}"));
        for n in *needles {
            assert!(line.contains(n), "{flags:?}: `{n}` not in: {line}");
        }
        assert!(!out.exists(), "{flags:?}: wrote {out:?}");
    }
    // No scene at all, and bench's flags.
    assert_input_error(&sph(&["run"]), &["<SCENE>"]);
    assert_input_error(&sph(&["bench", "--radius", "0"]), &["--radius", "'0'"]);
    assert_input_error(&sph(&["bench", "--steps", "0"]), &["--steps", "'0'"]);
    assert_input_error(&sph(&["frobnicate"]), &["frobnicate"]);
    // Help and version are not errors.
    let o = sph(&["run", "--help"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("--radius"));
    let o = sph(&["--version"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("sph "));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unreadable_scenes_exit_2_naming_the_path() {
    let dir = temp_dir("unreadable");
    // A directory (without default.json) given as the scene.
    let sub = dir.join("a-directory");
    std::fs::create_dir_all(&sub).unwrap();
    assert_input_error(
        &sph(&["run", s(&sub), "--format", "none"]),
        &["a-directory"],
    );
    // A missing file and a dangling symbolic link.
    let missing = dir.join("missing.json");
    assert_input_error(
        &sph(&["run", s(&missing), "--format", "none"]),
        &["missing.json"],
    );
    #[cfg(unix)]
    {
        let link = dir.join("dangling.json");
        std::os::unix::fs::symlink(dir.join("nowhere.json"), &link).unwrap();
        assert_input_error(
            &sph(&["run", s(&link), "--format", "none"]),
            &["dangling.json"],
        );
    }
    // A FIFO and a symbolic link loop: named as such, not as missing.
    #[cfg(unix)]
    {
        let fifo = dir.join("fifo.json");
        assert!(Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success());
        let line = assert_input_error(
            &sph(&["run", s(&fifo), "--format", "none"]),
            &["fifo.json", "FIFO"],
        );
        assert!(!line.contains("not found"), "{line}");
        let a = dir.join("loop-a.json");
        let b = dir.join("loop-b.json");
        std::os::unix::fs::symlink(&b, &a).unwrap();
        std::os::unix::fs::symlink(&a, &b).unwrap();
        let line = assert_input_error(
            &sph(&["run", s(&a), "--format", "none"]),
            &["loop-a.json", "symlink"],
        );
        assert!(!line.contains("not found"), "{line}");
        let line = assert_input_error(&sph(&["run", s(&sub), "--format", "none"]), &["directory"]);
        assert!(!line.contains("not found"), "{line}");
    }
    // Binary junk that is not UTF-8.
    let junk = dir.join("junk.json");
    std::fs::write(&junk, [0x7f, b'E', b'L', b'F', 0xff, 0xfe, 0x00, 0x01]).unwrap();
    assert_input_error(
        &sph(&["run", s(&junk), "--format", "none"]),
        &["junk.json", "not UTF-8", "line 1, column 5", "0xff"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unwritable_outputs_exit_2_before_the_run() {
    let dir = temp_dir("unwritable");
    let scene = dir.join("valid.json");
    std::fs::write(&scene, VALID_SCENE).unwrap();
    let file = dir.join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    // --out below a regular file, and --out naming the file itself.
    for out in [file.join("frames"), file.clone()] {
        let o = sph(&["run", s(&scene), "--steps", "1", "--out", s(&out), "-q"]);
        assert_input_error(&o, &["a-file"]);
    }
    // --summary below a regular file, and a directory as --summary.
    let o = sph(&[
        "run",
        s(&scene),
        "--steps",
        "1",
        "--format",
        "none",
        "--summary",
        s(&file.join("s.json")),
        "-q",
    ]);
    assert_input_error(&o, &["a-file"]);
    let o = sph(&[
        "run",
        s(&scene),
        "--steps",
        "1",
        "--format",
        "none",
        "--summary",
        s(&dir),
        "-q",
    ]);
    assert_input_error(&o, &["is a directory"]);
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a directory");
    // A directory that exists but takes no new files (/proc): the frames,
    // the checkpoints of a run without frames, and every report file of
    // `sph bench` are checked before anything runs (nothing on stdout).
    let o = sph(&["run", s(&scene), "--steps", "1", "--out", "/proc", "-q"]);
    assert_input_error(&o, &["/proc", "cannot create files"]);
    let o = sph(&[
        "run",
        s(&scene),
        "--steps",
        "1",
        "--format",
        "none",
        "--checkpoint-every",
        "1",
        "--out",
        "/proc",
        "-q",
    ]);
    assert_input_error(&o, &["/proc", "cannot create files"]);
    for flag in ["--out", "--csv"] {
        let o = sph(&[
            "bench",
            "--scenes",
            s(&scene),
            "--steps",
            "1",
            flag,
            "/proc/sph-bench-report",
        ]);
        assert_input_error(&o, &[flag, "/proc/sph-bench-report"]);
        assert!(o.stdout.is_empty(), "the bench ran first");
    }
    // A scene with warnings (ignored keys, volume maps): still one line, the
    // warnings wait until the input has passed every check.
    let reference = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/reference-scenes/Porous_Float.json"
    );
    let o = sph(&[
        "run",
        reference,
        "--radius",
        "0.05",
        "--steps",
        "1",
        "--out",
        s(&file.join("frames")),
        "-q",
    ]);
    assert_input_error(&o, &["a-file"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn absurd_scene_is_refused_fast_with_the_estimate() {
    let dir = temp_dir("absurd");
    let scene = dir.join("absurd.json");
    let text = VALID_SCENE.replace(
        "\"start\": [-0.4, 0.0, -0.4], \"end\": [0.4, 0.4, 0.4]",
        "\"start\": [-1e4, -1e4, -1e4], \"end\": [1e4, 1e4, 1e4]",
    );
    assert_ne!(text, VALID_SCENE);
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("out");
    for extra in [&[][..], &["--radius", "1e-6"][..]] {
        let scene = if extra.is_empty() {
            scene.clone()
        } else {
            let valid = dir.join("fine.json");
            std::fs::write(&valid, VALID_SCENE).unwrap();
            valid
        };
        let mut args = vec!["run", s(&scene), "--out", s(&out), "-q"];
        args.extend_from_slice(extra);
        let started = Instant::now();
        let o = sph(&args);
        let took = started.elapsed();
        assert_input_error(
            &o,
            &[
                "FluidBlocks[0]",
                "particles",
                "GB",
                "larger particle radius",
            ],
        );
        assert!(took < Duration::from_secs(3), "took {took:?}");
        assert!(!out.exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
