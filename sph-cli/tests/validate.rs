//! `sph validate` at the CI resolution: the cases whose figures the method
//! reaches there (docs/validation.md) pass every check, and the run writes
//! its table, report and plots.

use std::process::Command;

#[test]
fn validation_cases_pass_at_ci_resolution() {
    let out = std::env::temp_dir().join(format!("sph-validate-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let cases = ["hydrostatic", "dam-break", "darcy", "cantilever"];
    let output = Command::new(env!("CARGO_BIN_EXE_sph"))
        .arg("validate")
        .args(cases)
        .args(["--resolution", "ci", "--threads", "2", "--out"])
        .arg(&out)
        .output()
        .expect("run sph validate");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let csv = std::fs::read_to_string(out.join("validation.csv")).expect("validation.csv");
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(rows.len() >= 12, "{csv}");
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
    assert!(rows.iter().all(|r| r.ends_with(",true")), "{csv}");
    assert!(stdout.contains(" passed, 0 failed"), "{stdout}");
    let _ = std::fs::remove_dir_all(&out);
}

/// The viscosity cases (docs/validation.md): each operator's shear-wave
/// decay is its own (its brute-force value on the sampling lattice, within
/// 2 %), so that the bulk viscosity reported is the operator's, not a
/// solver's shortfall; Morris 1997 with its no-slip wall reaches the exact
/// bulk viscosity and duct flow; Weiler 2018's rows against the exact
/// values are the documented limit (exit 1).
#[test]
fn viscosity_operators_decay_at_their_lattice_rate_and_morris_reaches_the_exact_flows() {
    let out = std::env::temp_dir().join(format!("sph-validate-viscous-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let output = Command::new(env!("CARGO_BIN_EXE_sph"))
        .args(["validate", "shear-wave", "duct", "--threads", "2", "--out"])
        .arg(&out)
        .output()
        .expect("run sph validate");
    let csv = std::fs::read_to_string(out.join("validation.csv")).expect("validation.csv");
    let rows: Vec<&str> = csv.lines().skip(1).collect();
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
