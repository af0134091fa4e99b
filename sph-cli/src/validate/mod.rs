//! `sph validate`: the simulator against published experiments and exact
//! solutions (docs/validation.md). Each case builds its scene, runs it at
//! the chosen resolution and compares what it measures with a reference
//! value that comes from outside the simulator (a measured table of an
//! experiment, a closed-form solution, a force balance of the model's own
//! equations in the continuum). The table goes to stdout, and the out
//! directory gets `validation.csv`, `validation.md` and one plot per case.

mod cases;
mod plot;
mod scene;
mod sweep;

pub use plot::{Plot, Series};

use crate::cli::ValidateArgs;
use crate::error::CliError;
use crate::output::{check_dir_writable, write_atomic};
use crate::run::setup_threads;
use std::fmt::Write as _;
use std::time::Instant;

/// How finely a case resolves its scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Resolution {
    /// Coarse enough for CI on two cores (seconds to a minute per case).
    Ci,
    /// Between the two (the geometric mean of their particle radii) with
    /// the fine aims: the third point of a convergence study.
    Mid,
    /// The resolution the tolerances are aimed at.
    Fine,
}

impl Resolution {
    pub fn name(self) -> &'static str {
        match self {
            Resolution::Ci => "ci",
            Resolution::Mid => "mid",
            Resolution::Fine => "fine",
        }
    }

    /// `ci` or `fine` of a pair (an aim or a window: `mid` takes `fine`'s).
    pub fn pick<T>(self, ci: T, fine: T) -> T {
        match self {
            Resolution::Ci => ci,
            Resolution::Mid | Resolution::Fine => fine,
        }
    }

    /// A particle radius (or spacing) from those of `ci` and `fine`:
    /// `mid` is their geometric mean.
    pub fn radius(self, ci: f64, fine: f64) -> f64 {
        match self {
            Resolution::Ci => ci,
            Resolution::Mid => (ci * fine).sqrt(),
            Resolution::Fine => fine,
        }
    }
}

/// How far a measured value may be from its reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tolerance {
    /// `|measured - reference| ≤ t |reference|`.
    Relative(f64),
    /// `|measured - reference| ≤ t`.
    Absolute(f64),
}

/// One compared quantity.
#[derive(Clone, Debug)]
pub struct Check {
    pub quantity: String,
    pub measured: f64,
    pub reference: f64,
    pub tolerance: Tolerance,
    /// Units of `measured` and `reference`.
    pub unit: &'static str,
}

impl Check {
    pub fn new(
        quantity: impl Into<String>,
        measured: f64,
        reference: f64,
        tolerance: Tolerance,
        unit: &'static str,
    ) -> Self {
        Self {
            quantity: quantity.into(),
            measured,
            reference,
            tolerance,
            unit,
        }
    }

    /// `measured - reference`, relative where the tolerance is.
    pub fn deviation(&self) -> f64 {
        let d = self.measured - self.reference;
        match self.tolerance {
            Tolerance::Relative(_) => d / self.reference.abs(),
            Tolerance::Absolute(_) => d,
        }
    }

    pub fn passed(&self) -> bool {
        let limit = match self.tolerance {
            Tolerance::Relative(t) | Tolerance::Absolute(t) => t,
        };
        self.measured.is_finite() && self.deviation().abs() <= limit
    }

    fn deviation_text(&self) -> String {
        match self.tolerance {
            Tolerance::Relative(_) => format!("{:+.2} %", 100.0 * self.deviation()),
            Tolerance::Absolute(_) => format!("{:+.4}", self.deviation()),
        }
    }

    fn tolerance_text(&self) -> String {
        match self.tolerance {
            Tolerance::Relative(t) => {
                let percent = format!("{:.3}", 100.0 * t);
                format!("{} %", percent.trim_end_matches('0').trim_end_matches('.'))
            }
            Tolerance::Absolute(t) => format!("{t}"),
        }
    }
}

/// What one case gives.
#[derive(Clone, Debug, Default)]
pub struct CaseOutcome {
    pub checks: Vec<Check>,
    pub plots: Vec<Plot>,
    /// Lines for the report: the set-up, the resolution, what was measured how.
    pub notes: Vec<String>,
}

/// What a case gets to run with.
pub struct CaseContext {
    pub resolution: Resolution,
    /// Multiplies the time steps of the cases that take part in a sweep.
    pub dt_factor: f64,
    /// The pressure tolerance (% of ρ⁰) those cases use instead of their own.
    pub pressure_tolerance: Option<f64>,
}

impl CaseContext {
    /// A case's time step `dt` as the sweep sets it.
    pub fn dt(&self, dt: f64) -> f64 {
        dt * self.dt_factor
    }

    /// A case's pressure tolerance `max_error` (%) as the sweep sets it.
    pub fn max_error(&self, max_error: f64) -> f64 {
        self.pressure_tolerance.unwrap_or(max_error)
    }
}

/// A validation case.
pub struct Case {
    pub name: &'static str,
    /// One line: what is compared with what.
    pub summary: &'static str,
    pub run: fn(&CaseContext) -> Result<CaseOutcome, CliError>,
}

/// `sph validate`.
pub fn validate(args: &ValidateArgs) -> Result<(), CliError> {
    setup_threads(args.threads)?;
    let all = cases::all();
    let selected: Vec<&Case> = if args.cases.is_empty() && args.sweep {
        all.iter()
            .filter(|c| sweep::CASES.contains(&c.name))
            .collect()
    } else if args.cases.is_empty() {
        all.iter().collect()
    } else {
        args.cases
            .iter()
            .map(|name| {
                all.iter().find(|c| c.name == name.as_str()).ok_or_else(|| {
                    let names: Vec<&str> = all.iter().map(|c| c.name).collect();
                    CliError::input(format!(
                        "sph validate: no case {name:?}; the cases are {}",
                        names.join(", ")
                    ))
                })
            })
            .collect::<Result<_, _>>()?
    };
    let out = &args.out;
    check_dir_writable(out, "output directory")?;
    if args.sweep {
        return sweep::sweep(&selected, args.resolution, out);
    }
    let ctx = CaseContext {
        resolution: args.resolution,
        dt_factor: 1.0,
        pressure_tolerance: None,
    };
    let mut rows: Vec<(&Case, Check)> = Vec::new();
    let mut report = format!("# Validation ({} resolution)\n\n", args.resolution.name());
    for case in &selected {
        eprintln!("{}: {}", case.name, case.summary);
        let start = Instant::now();
        let outcome = crate::run::on_pool(|| (case.run)(&ctx))?;
        let seconds = start.elapsed().as_secs_f64();
        let _ = writeln!(report, "## {}\n\n{}\n", case.name, case.summary);
        for note in &outcome.notes {
            let _ = writeln!(report, "- {note}");
        }
        let _ = writeln!(report, "- wall time: {seconds:.1} s\n");
        for (k, p) in outcome.plots.iter().enumerate() {
            let file = format!("{}-{}.png", case.name, k + 1);
            let png = p.draw().map_err(CliError::Simulation)?;
            write_atomic(&out.join(&file), &png)?;
            let _ = writeln!(report, "![{}]({file})\n", p.title);
        }
        for c in outcome.checks {
            rows.push((case, c));
        }
        eprintln!("{}: done in {seconds:.1} s", case.name);
    }
    let table = table_text(&rows);
    print!("{table}");
    let _ = writeln!(report, "## Table\n\n{}", markdown_table(&rows));
    write_atomic(&out.join("validation.md"), report.as_bytes())?;
    write_atomic(&out.join("validation.csv"), csv_text(&rows).as_bytes())?;
    let failed = rows.iter().filter(|(_, c)| !c.passed()).count();
    if failed > 0 {
        return Err(CliError::Simulation(format!(
            "{failed} of {} checks outside their tolerance (table above; {})",
            rows.len(),
            out.join("validation.md").display()
        )));
    }
    Ok(())
}

fn columns(case: &Case, c: &Check) -> [String; 7] {
    [
        case.name.to_string(),
        c.quantity.clone(),
        format!("{:.4} {}", c.measured, c.unit),
        format!("{:.4} {}", c.reference, c.unit),
        c.deviation_text(),
        c.tolerance_text(),
        if c.passed() { "pass" } else { "FAIL" }.to_string(),
    ]
}

const HEADER: [&str; 7] = [
    "case",
    "quantity",
    "measured",
    "reference",
    "deviation",
    "tolerance",
    "pass",
];

fn table_text(rows: &[(&Case, Check)]) -> String {
    let cells: Vec<[String; 7]> = rows.iter().map(|(case, c)| columns(case, c)).collect();
    let mut widths = HEADER.map(|h| h.chars().count());
    for row in &cells {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let line = |cells: &[String]| {
        let mut s = String::new();
        for (k, (cell, w)) in cells.iter().zip(widths).enumerate() {
            let pad = w - cell.chars().count();
            if k > 0 {
                s.push_str("  ");
            }
            s.push_str(cell);
            s.push_str(&" ".repeat(pad));
        }
        s.trim_end().to_string() + "\n"
    };
    let mut out = line(&HEADER.map(String::from));
    for row in &cells {
        out.push_str(&line(row));
    }
    let passed = rows.iter().filter(|(_, c)| c.passed()).count();
    let _ = writeln!(out, "{passed} passed, {} failed", rows.len() - passed);
    out
}

fn markdown_table(rows: &[(&Case, Check)]) -> String {
    let mut out = format!("| {} |\n|{}\n", HEADER.join(" | "), "---|".repeat(7));
    for (case, c) in rows {
        let _ = writeln!(out, "| {} |", columns(case, c).join(" | "));
    }
    out
}

fn csv_text(rows: &[(&Case, Check)]) -> String {
    let mut out = String::from("case,quantity,measured,reference,unit,deviation,tolerance,pass\n");
    for (case, c) in rows {
        let tolerance = match c.tolerance {
            Tolerance::Relative(t) => format!("rel {t}"),
            Tolerance::Absolute(t) => format!("abs {t}"),
        };
        let _ = writeln!(
            out,
            "{},\"{}\",{},{},{},{},{},{}",
            case.name,
            c.quantity.replace('"', "'"),
            c.measured,
            c.reference,
            c.unit,
            c.deviation(),
            tolerance,
            c.passed()
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_pass_inside_and_fail_outside_their_tolerance() {
        let rel = Check::new("x", 1.02, 1.0, Tolerance::Relative(0.03), "");
        assert!(rel.passed());
        assert!((rel.deviation() - 0.02).abs() < 1e-12);
        assert!(!Check::new("x", 1.04, 1.0, Tolerance::Relative(0.03), "").passed());
        assert!(!Check::new("x", -0.96, -1.0, Tolerance::Absolute(0.03), "").passed());
        assert!(Check::new("x", -0.98, -1.0, Tolerance::Absolute(0.03), "").passed());
        assert!(!Check::new("x", f64::NAN, 1.0, Tolerance::Absolute(1e9), "").passed());
    }

    #[test]
    fn relative_tolerances_print_without_trailing_zeros() {
        let text = |t| Check::new("x", 1.0, 1.0, Tolerance::Relative(t), "").tolerance_text();
        assert_eq!(text(0.10), "10 %");
        assert_eq!(text(0.03), "3 %");
        assert_eq!(text(0.005), "0.5 %");
    }
}
