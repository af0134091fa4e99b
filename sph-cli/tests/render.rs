//! End-to-end tests of `sph render` and `sph run --png-every`: pictures of
//! hand-written CSV frames with known pixels, of the CSV frames of a tiny
//! run, and the errors on bad input.

use image::RgbImage;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

/// 75 fluid particles at r = 5 cm in a unit box (as in tests/cli.rs).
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

const HEADER: &str = "phase,id,x,y,z,vx,vy,vz,density,pressure,saturation,porosity";
const WHITE: [u8; 3] = [255, 255, 255];

fn temp_dir(tag: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let dir =
        std::env::temp_dir().join(format!("sph-render-test-{}-{tag}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

fn sph(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sph"))
        .args(args)
        .env_remove("SPH_SCENES_DIR")
        .output()
        .expect("run sph")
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

fn load(path: &Path) -> RgbImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("decode {}: {e}", path.display()))
        .to_rgb8()
}

fn px(img: &RgbImage, x: u32, y: u32) -> [u8; 3] {
    img.get_pixel(x, y).0
}

fn is_blue(c: [u8; 3]) -> bool {
    c[2] > c[1] && c[1] > c[0] && c[2] > c[0] + 60
}

fn corners_white(img: &RgbImage) {
    let (w, h) = (img.width() - 1, img.height() - 1);
    for (x, y) in [(0, 0), (w, 0), (0, h), (w, h)] {
        assert_eq!(px(img, x, y), WHITE, "corner ({x}, {y})");
    }
}

/// One CSV row.
fn row(phase: &str, id: usize, [x, y, z]: [f64; 3], saturation: Option<f64>) -> String {
    let sat = saturation.map(|v| v.to_string()).unwrap_or_default();
    format!("{phase},{id},{x},{y},{z},0,0,0,1000,0,{sat},\n")
}

/// A hand-written frame. Framed to the box [-1, 1]³ in 200 x 100 pixels
/// the scale is 100 / 2.2 px/m and x = X m lands at pixel 100 + 45.45 X,
/// y = 0 at pixel row 50:
///
/// - x = -1: fluid at z = +0.5 in front of dry solid at z = -0.5 (pixel 54),
/// - x = -0.5, 0, 0.5: solid with saturation 0, 0.5, 1 (pixels 77, 100, 122).
fn synthetic_frame(dir: &Path) -> PathBuf {
    let mut text = format!("{HEADER}\n");
    text += &row("fluid", 0, [-1.0, 0.0, 0.5], None);
    text += &row("solid", 1, [-1.0, 0.0, -0.5], Some(0.0));
    text += &row("solid", 2, [-0.5, 0.0, 0.0], Some(0.0));
    text += &row("solid", 3, [0.0, 0.0, 0.0], Some(0.5));
    text += &row("solid", 4, [0.5, 0.0, 0.0], Some(1.0));
    let path = dir.join("frame_00000.csv");
    std::fs::write(&path, text).expect("write frame");
    path
}

fn render_synthetic(dir: &Path, frame: &Path, extra: &[&str]) -> RgbImage {
    let out = dir.join("png");
    let mut args = vec![
        "render",
        s(frame),
        "--out",
        s(&out),
        "--width",
        "200",
        "--height",
        "100",
        "--radius-px",
        "8",
        "--bounds",
        "-1,-1,-1,1,1,1",
        "-q",
    ];
    args.extend_from_slice(extra);
    let o = sph(&args);
    assert_ok(&o);
    assert!(o.stdout.is_empty(), "-q prints nothing");
    load(&out.join("frame_00000.png"))
}

#[test]
fn synthetic_frame_has_size_background_colours_and_depth_order() {
    let dir = temp_dir("synthetic");
    let frame = synthetic_frame(&dir);
    let img = render_synthetic(&dir, &frame, &[]);
    assert_eq!((img.width(), img.height()), (200, 100));
    corners_white(&img);
    // Between the particles: background.
    assert_eq!(px(&img, 66, 50), WHITE);
    assert_eq!(px(&img, 100, 30), WHITE);

    // The near fluid particle hides the dry solid behind it.
    let front = px(&img, 54, 50);
    assert!(is_blue(front), "fluid in front: {front:?}");

    // Saturation: dry is tan (red > green > blue), wet is dark green-blue
    // (green and blue above red), half way is half way.
    let (dry, mid, wet) = (px(&img, 77, 50), px(&img, 100, 50), px(&img, 122, 50));
    assert!(dry[0] > dry[1] && dry[1] > dry[2], "dry {dry:?}");
    assert!(wet[1] > wet[0] && wet[2] > wet[0], "wet {wet:?}");
    for k in 0..3 {
        let expect = (f64::from(dry[k]) + f64::from(wet[k])) / 2.0;
        assert!(
            (f64::from(mid[k]) - expect).abs() <= 2.0,
            "half saturated {mid:?} between {dry:?} and {wet:?}"
        );
    }
    // Colour ratios of the specified end points (#c8a165 dry, #1f5f5b wet)
    // survive the shading, which scales all channels alike.
    let ratio = |c: [u8; 3], a: usize, b: usize| f64::from(c[a]) / f64::from(c[b]);
    assert!((ratio(dry, 0, 2) - 200.0 / 101.0).abs() < 0.05, "{dry:?}");
    assert!((ratio(wet, 1, 0) - 95.0 / 31.0).abs() < 0.1, "{wet:?}");

    // Looking the other way (from -z, `--axis z`) the dry solid is in front.
    let back = render_synthetic(&dir, &frame, &["--axis", "z"]);
    // x is mirrored: x = -1 is now at pixel 145.
    let c = px(&back, 145, 50);
    assert!(
        c[0] > c[1] && c[1] > c[2],
        "dry solid in front from -z: {c:?}"
    );
    // A hyphenated axis value parses as a value, not a flag.
    let side = render_synthetic(&dir, &frame, &["--axis", "-x"]);
    corners_white(&side);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A directory of CSV frames of a tiny run.
fn tiny_run(tag: &str) -> (PathBuf, PathBuf) {
    let dir = temp_dir(tag);
    let scene = dir.join("tiny.json");
    std::fs::write(&scene, TINY_SCENE).expect("write scene");
    let frames = dir.join("frames");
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
        s(&frames),
        "-q",
    ]);
    assert_ok(&o);
    (dir, frames)
}

#[test]
fn renders_the_csv_frames_of_a_run() {
    let (dir, frames) = tiny_run("run-csv");
    assert_eq!(sorted_files(&frames, ".csv").len(), 4);

    // A directory: all its frames, to png/ beside them by default.
    let o = sph(&["render", s(&frames), "--width", "160", "--height", "120"]);
    assert_ok(&o);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("4 pictures"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let png = frames.join("png");
    let names = sorted_files(&png, ".png");
    assert_eq!(
        names,
        [
            "frame_00000.png",
            "frame_00001.png",
            "frame_00002.png",
            "frame_00003.png"
        ]
    );
    let first = load(&png.join(&names[0]));
    let last = load(&png.join(&names[3]));
    for img in [&first, &last] {
        assert_eq!((img.width(), img.height()), (160, 120));
        corners_white(img);
        let blue = img.pixels().filter(|p| is_blue(p.0)).count();
        assert!(blue > 100, "{blue} blue pixels");
    }
    // Frames after the first have no boundary rows; they borrow the first
    // frame's walls and so keep its framing.
    let walls = |img: &RgbImage| {
        img.pixels()
            .filter(|p| p.0 != WHITE && p.0[0] == p.0[1] && p.0[1] == p.0[2])
            .count()
    };
    assert!(walls(&first) > 1000 && walls(&last) > 1000);

    // A single file, walls left out, to a chosen directory.
    let out = dir.join("pics");
    let one = frames.join("frame_00002.csv");
    let o = sph(&[
        "render",
        s(&one),
        "--out",
        s(&out),
        "--no-boundary",
        "--axis=-y",
        "-q",
    ]);
    assert_ok(&o);
    let img = load(&out.join("frame_00002.png"));
    assert_eq!((img.width(), img.height()), (800, 600));
    corners_white(&img);
    assert_eq!(walls(&img), 0, "no walls with --no-boundary");
    assert!(img.pixels().filter(|p| is_blue(p.0)).count() > 1000);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn run_writes_pictures_every_k_steps() {
    let dir = temp_dir("png-every");
    let scene = dir.join("tiny.json");
    std::fs::write(&scene, TINY_SCENE).expect("write scene");
    let out = dir.join("out");
    // A stale picture of an earlier run goes away.
    std::fs::create_dir_all(out.join("png")).unwrap();
    std::fs::write(out.join("png").join("frame_00009.png"), b"old").unwrap();
    let o = sph(&[
        "run",
        s(&scene),
        "--steps",
        "5",
        "--png-every",
        "2",
        "--format",
        "none",
        "--out",
        s(&out),
        "-q",
    ]);
    assert_ok(&o);
    // Steps 0, 2, 4 and the final step 5.
    let names = sorted_files(&out.join("png"), ".png");
    assert_eq!(
        names,
        [
            "frame_00000.png",
            "frame_00001.png",
            "frame_00002.png",
            "frame_00003.png"
        ]
    );
    let leftovers: Vec<_> = std::fs::read_dir(out.join("png"))
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left behind");
    for n in &names {
        let img = load(&out.join("png").join(n));
        assert_eq!((img.width(), img.height()), (800, 600));
        corners_white(&img);
        assert!(img.pixels().filter(|p| is_blue(p.0)).count() > 1000);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_is_one_line_naming_file_and_line() {
    let dir = temp_dir("bad");
    let missing = dir.join("frame_00042.csv");
    assert_input_error(&sph(&["render", s(&missing)]), s(&missing));

    let bad = dir.join("bad.csv");
    let text = format!(
        "{HEADER}\n{}fluid,1,0.1,oops,0,0,0,0,1000,0,,\n",
        row("fluid", 0, [0.0, 0.0, 0.0], None)
    );
    std::fs::write(&bad, text).unwrap();
    let o = sph(&["render", s(&bad), "--out", s(&dir.join("png"))]);
    assert_input_error(&o, &format!("{}:3:", bad.display()));
    assert!(stderr(&o).contains("oops"), "{}", stderr(&o));

    let short = dir.join("short.csv");
    std::fs::write(&short, format!("{HEADER}\nfluid,0,1\n")).unwrap();
    let o = sph(&["render", s(&short)]);
    assert_input_error(&o, &format!("{}:2:", short.display()));

    let empty = temp_dir("bad-empty-dir");
    assert_input_error(&sph(&["render", s(&empty)]), s(&empty));
    // Nothing was written for the bad frames.
    assert!(!dir.join("png").exists());
    // A picture directory that takes no files is found before drawing.
    let good = dir.join("frame_00000.csv");
    std::fs::write(
        &good,
        format!("{HEADER}\n{}", row("fluid", 0, [0.0, 0.0, 0.0], None)),
    )
    .unwrap();
    let o = sph(&["render", s(&good), "--out", "/proc"]);
    assert_input_error(&o, "/proc: cannot create files");
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&empty);
}
