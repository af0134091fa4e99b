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

/// The shear wave's decay is the viscosity operator's own (its brute-force
/// value on the sampling lattice, within 2 %), so that the bulk viscosity
/// it reports is the operator's, not a solver's shortfall; the first row,
/// the operator against the exact ν, is the documented limit (exit 1).
#[test]
fn shear_wave_decays_at_the_viscosity_operators_rate() {
    let out = std::env::temp_dir().join(format!("sph-validate-shear-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let output = Command::new(env!("CARGO_BIN_EXE_sph"))
        .args(["validate", "shear-wave", "--threads", "2", "--out"])
        .arg(&out)
        .output()
        .expect("run sph validate");
    let csv = std::fs::read_to_string(out.join("validation.csv")).expect("validation.csv");
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 2, "{csv}");
    assert!(
        rows[1].contains("lattice") && rows[1].ends_with(",true"),
        "{csv}"
    );
    let measured: f64 = rows[0].split(',').nth(2).unwrap().parse().unwrap();
    assert!(measured > 0.5 && measured < 1.05, "{csv}");
    assert_eq!(
        output.status.code(),
        Some(if rows[0].ends_with(",true") { 0 } else { 1 })
    );
    let _ = std::fs::remove_dir_all(&out);
}
