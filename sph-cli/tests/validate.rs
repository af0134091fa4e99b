//! `sph validate` at the CI resolution: the cases whose figures the method
//! reaches there (docs/validation.md) pass every check, and the run writes
//! its table, report and plots.

use std::path::PathBuf;
use std::process::{Command, Output};

/// `sph validate CASES --threads 1 --out DIR` (one thread: the CI
/// scenes are small enough that a second thread only adds
/// synchronisation, and the tests of this file run side by side), with
/// the rows of its `validation.csv`.
fn validate(tag: &str, cases: &[&str], extra: &[&str]) -> (Output, PathBuf, Vec<String>) {
    let out = std::env::temp_dir().join(format!("sph-validate-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let output = Command::new(env!("CARGO_BIN_EXE_sph"))
        .arg("validate")
        .args(cases)
        .args(extra)
        .args(["--threads", "1", "--out"])
        .arg(&out)
        .output()
        .expect("run sph validate");
    let csv = std::fs::read_to_string(out.join("validation.csv")).unwrap_or_else(|e| {
        panic!(
            "validation.csv: {e}\n{}",
            String::from_utf8_lossy(&output.stderr)
        )
    });
    let rows = csv.lines().skip(1).map(str::to_string).collect();
    (output, out, rows)
}

/// The cases whose figures the method reaches at the CI resolution pass
/// every check, and the run writes its table, report and a plot per case.
fn cases_pass_at_ci_resolution(tag: &str, cases: &[&str], min_rows: usize) {
    let (output, out, rows) = validate(tag, cases, &["--resolution", "ci"]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(rows.len() >= min_rows, "{rows:#?}");
    for case in cases {
        assert!(
            rows.iter().any(|r| r.starts_with(&format!("{case},"))),
            "{case} missing"
        );
        assert!(
            out.join(format!("{case}-1.png")).is_file(),
            "{case}: no plot"
        );
    }
    assert!(rows.iter().all(|r| r.ends_with(",true")), "{rows:#?}");
    assert!(stdout.contains(" passed, 0 failed"), "{stdout}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn hydrostatic_tank_passes_at_ci_resolution() {
    cases_pass_at_ci_resolution("hydrostatic", &["hydrostatic"], 4);
}

#[test]
fn dam_break_darcy_and_cantilever_pass_at_ci_resolution() {
    cases_pass_at_ci_resolution("flows", &["dam-break", "darcy", "cantilever"], 8);
}

/// The viscosity cases (docs/validation.md): each operator's shear-wave
/// decay is its own (its brute-force value on the sampling lattice, within
/// 2 %), so that the bulk viscosity reported is the operator's, not a
/// solver's shortfall; Morris 1997 with its no-slip wall reaches the exact
/// bulk viscosity and duct flow; Weiler 2018's rows against the exact
/// values are the documented limit (exit 1).
#[test]
fn viscosity_operators_decay_at_their_lattice_rate_and_morris_reaches_the_exact_flows() {
    let (output, out, rows) = validate("viscous", &["shear-wave", "duct"], &[]);
    let csv = rows.join("\n");
    let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
    assert_eq!(rows.len(), 10, "{csv}");
    let passes = |r: &&str| r.ends_with(",true");
    let lattice: Vec<&&str> = rows.iter().filter(|r| r.contains("lattice")).collect();
    assert_eq!(lattice.len(), 2, "{csv}");
    assert!(lattice.iter().all(|r| passes(r)), "{csv}");
    let morris: Vec<&&str> = rows.iter().filter(|r| r.contains("Morris 1997")).collect();
    assert_eq!(morris.len(), 5, "{csv}");
    assert!(morris.iter().all(|r| passes(r)), "{csv}");
    // From the end: pass, tolerance, deviation, unit, reference, measured.
    let weiler_bulk: f64 = rows[0].rsplit(',').nth(5).unwrap().parse().unwrap();
    assert!(weiler_bulk > 0.5 && weiler_bulk < 1.05, "{csv}");
    assert_eq!(
        output.status.code(),
        Some(if rows.iter().all(passes) { 0 } else { 1 })
    );
    let _ = std::fs::remove_dir_all(&out);
}
