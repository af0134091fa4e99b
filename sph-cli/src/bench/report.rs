//! The bench report: a Markdown table in Table 2's columns with the
//! published row and the ratios under each run, and the same as CSV.

use super::anchors::{self, Anchor, REN_PAIRS};
use super::BenchRow;
use crate::cli::BenchFrom;
use sph_core::world::SolveMode;
use sph_solve::PhaseKind;
use std::fmt::Write as _;

/// The machine a report was measured on.
#[derive(Clone, Debug, PartialEq)]
pub struct Machine {
    pub cpu: String,
    pub logical_cpus: usize,
    pub threads: usize,
}

impl Machine {
    pub fn this_one(threads: usize) -> Self {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|text| {
                text.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split_once(':'))
                    .map(|(_, v)| v.trim().to_string())
            })
            .unwrap_or_else(|| std::env::consts::ARCH.to_string());
        let logical_cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        Self {
            cpu,
            logical_cpus,
            threads,
        }
    }

    pub fn describe(&self) -> String {
        let build = if cfg!(debug_assertions) {
            "debug build (timings meaningless)"
        } else {
            "optimised build"
        };
        format!(
            "{}, {} logical CPUs, {} threads, {build}",
            self.cpu, self.logical_cpus, self.threads
        )
    }
}

/// Ours over the published row: per particle for the step, per particle and
/// iteration for the two solves; `None` where an iteration count is zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ratios {
    pub step_per_particle: f64,
    pub nonpressure_per_particle_iteration: Option<f64>,
    pub pressure_per_particle_iteration: Option<f64>,
    /// ms per step over ms per step, for a run on the same kind of machine
    /// with the same particle counts (within 1 %).
    pub step_direct: Option<f64>,
}

/// A row's non-pressure ms and CG iterations per step: for the ren2021
/// mode its elasticity solve alone (the solid system), as Table 2 reports
/// for Ren et al. 2021; else the whole non-pressure phase.
pub fn nonpressure(row: &BenchRow) -> (f64, f64) {
    let m = &row.measured;
    match row.mode {
        SolveMode::Ren2021 => {
            let (iterations, ms) = m.solid_solve_per_step();
            (ms, iterations)
        }
        _ => (
            m.phase_ms(PhaseKind::NonPressure),
            m.cg_iterations_per_step(),
        ),
    }
}

/// The ratios of a run against its published row; none for a run that
/// measured the scene at rest, whose costs and iterations compare with
/// nothing in the published rows.
pub fn ratios(row: &BenchRow, a: &Anchor) -> Option<Ratios> {
    let m = &row.measured;
    if m.at_rest() {
        return None;
    }
    let (nonpressure_ms, cg_iterations) = nonpressure(row);
    let n = (row.fluid + row.solid) as f64;
    let per_iteration = |ours_ms: f64, ours_it: f64, ms: Option<f64>, it: Option<f64>| {
        let (ms, it) = (ms?, it?);
        (ours_it > 0.0 && it > 0.0).then(|| (ours_ms / (n * ours_it)) / (ms / (a.particles() * it)))
    };
    let same_counts = (row.fluid as f64 - a.fluid).abs() <= 0.01 * a.fluid
        && (row.solid as f64 - a.solid).abs() <= 0.01 * a.solid.max(1.0);
    Some(Ratios {
        step_per_particle: (m.step_ms() / n) / (a.step_ms / a.particles()),
        nonpressure_per_particle_iteration: per_iteration(
            nonpressure_ms,
            cg_iterations,
            a.nonpressure_ms,
            a.cg_iterations,
        ),
        pressure_per_particle_iteration: per_iteration(
            m.phase_ms(PhaseKind::Pressure),
            m.pressure_iterations_per_step(),
            a.pressure_ms,
            a.pressure_iterations,
        ),
        step_direct: (a.same_machine && same_counts).then(|| m.step_ms() / a.step_ms),
    })
}

fn thousands(n: f64) -> String {
    let digits = format!("{:.0}", n);
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "—".to_string(), |v| format!("{v:.digits$}"))
}

/// The report's first sentence: what was averaged and where the measured
/// steps start.
fn window(steps: usize, from: BenchFrom) -> String {
    match from {
        BenchFrom::Time(t) => {
            format!("Per-step means over {steps} steps from t = {t} s, output off; times in ms.")
        }
        BenchFrom::Auto => format!(
            "Per-step means over {steps} steps from the time in the from column, output off; \
             times in ms. Each run first ran unmeasured from t = 0 to the end of its first step \
             in which the solves did work (the non-pressure CG iterated or the pressure solve \
             found the fluid compressed): before it the scene is at rest on its initial lattice \
             or falls as one piece, and its steps iterate and cost nothing like the scene in \
             motion (`--from T` measures every run from t = T s instead)."
        ),
    }
}

pub fn markdown(rows: &[BenchRow], machine: &Machine, steps: usize, from: BenchFrom) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "Machine: {}.", machine.describe());
    let _ = writeln!(
        s,
        "{} Under each run: the published row and ours / published, per particle \
         (step) and per particle and iteration (non-pressure CG, pressure); below 1 \
         is cheaper. Table 2 was measured on the authors' machine, so only these \
         ratios compare; the reference implementation's rows were measured on a \
         2-core machine like this one, so for those the ms per step compare too (×). \
         CG residual: the largest honest ‖r‖/‖Δt(Av⁰+b)‖ of any step; ref. measure: \
         the reference's ‖r‖/‖Mv+Δtb‖. ren2021 rows: non-pressure and CG it are the \
         elasticity solve alone, as Table 2 gives them for Ren et al. 2021.",
        window(steps, from)
    );
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "| scene | mode | r (m) | fluid | solid | from (s) | Δt (ms) | ms/step | non-pressure | CG it | pressure | p it | neighbour | ρ err avg % | CG residual | ref. measure |"
    );
    let _ = writeln!(
        s,
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for r in rows {
        let m = &r.measured;
        let (nonpressure_ms, cg_iterations) = nonpressure(r);
        let _ = write!(
            s,
            "| {} | {} | {} | {} | {} | {:.3} | {:.3} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.4} | {:.1e} | {:.1e} |",
            r.scene,
            r.mode.name(),
            r.radius,
            thousands(r.fluid as f64),
            thousands(r.solid as f64),
            r.from,
            m.dt_ms(),
            m.step_ms(),
            nonpressure_ms,
            cg_iterations,
            m.phase_ms(PhaseKind::Pressure),
            m.pressure_iterations_per_step(),
            m.phase_ms(PhaseKind::Neighbors),
            m.density_error_avg_mean(),
            m.force_residual_max,
            m.momentum_residual_max,
        );
        if let Some(e) = &m.error {
            let _ = write!(
                s,
                " failed after {} steps: {}",
                m.steps,
                e.replace('|', "/")
            );
        }
        let _ = writeln!(s);
        for a in &r.anchors {
            let _ = writeln!(
                s,
                "| ↳ {} | | | {} | {} | | {:.2} | {:.1} | {} | {} | {} | {} | {} | | | |",
                a.source,
                thousands(a.fluid),
                thousands(a.solid),
                a.dt_ms,
                a.step_ms,
                opt(a.nonpressure_ms, 1),
                opt(a.cg_iterations, 1),
                opt(a.pressure_ms, 1),
                opt(a.pressure_iterations, 1),
                opt(a.neighbor_ms, 1),
            );
            match ratios(r, a) {
                Some(q) => {
                    let direct = q
                        .step_direct
                        .map_or(String::new(), |d| format!(" (× {d:.2})"));
                    let _ = writeln!(
                        s,
                        "| ↳ ours / published | | | | | | | {:.2}{direct} | {} | | {} | | | | | |",
                        q.step_per_particle,
                        opt(q.nonpressure_per_particle_iteration, 2),
                        opt(q.pressure_per_particle_iteration, 2),
                    );
                }
                None => {
                    let _ = writeln!(
                        s,
                        "| ↳ ours / published | | | | | | | — (at rest) | — | | — | | | | | |"
                    );
                }
            }
        }
    }
    at_rest(&mut s, rows);
    ren_pairs(&mut s, rows);
    s
}

/// A warning under the table naming the runs whose measured steps saw
/// the scene at rest.
fn at_rest(s: &mut String, rows: &[BenchRow]) {
    let runs: Vec<String> = rows
        .iter()
        .filter(|r| r.measured.at_rest())
        .map(|r| {
            format!(
                "{} ({}, r = {} m, from t = {:.3} s)",
                r.scene,
                r.mode.name(),
                r.radius,
                r.from
            )
        })
        .collect();
    if runs.is_empty() {
        return;
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "**Warning: at rest.** No solve did work in any measured step of {}: no CG \
         iteration, no compression. Such a run times a scene at rest on its initial \
         lattice, so its ratios are left out; measure it later (`--from auto`, or \
         `--from T` with a later T) or over more steps.",
        runs.join(", ")
    );
}

/// Table 2's Ren et al. 2021 rows against ours on the same scene and
/// radius, where both ran: ms per step Ren / ours and the pressure
/// iterations of each, measured and published.
fn ren_pairs(s: &mut String, rows: &[BenchRow]) {
    let key = |r: &BenchRow| anchors::catalogue_key(&r.scene);
    let mut lines = Vec::new();
    for (ren, ours) in REN_PAIRS {
        for a in rows
            .iter()
            .filter(|r| r.mode == SolveMode::Ren2021 && key(r) == *ren)
        {
            let Some(b) = rows
                .iter()
                .find(|r| r.mode != SolveMode::Ren2021 && key(r) == *ours && r.radius == a.radius)
            else {
                continue;
            };
            let (Some(pa), Some(pb)) = (anchors::anchor_for(ren), anchors::anchor_for(ours)) else {
                continue;
            };
            let (ma, mb) = (&a.measured, &b.measured);
            lines.push(format!(
                "| {ren} / {ours} | {} | {:.2} | {:.2} | {:.1} vs {:.1} | {} vs {} |",
                a.radius,
                ma.step_ms() / mb.step_ms(),
                pa.step_ms / pb.step_ms,
                ma.pressure_iterations_per_step(),
                mb.pressure_iterations_per_step(),
                opt(pa.pressure_iterations, 1),
                opt(pb.pressure_iterations, 1),
            ));
        }
    }
    if lines.is_empty() {
        return;
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "Ren et al. 2021 against ours (Table 2's pairs): ms per step Ren / ours, and \
         pressure iterations per step Ren vs ours, measured here and in Table 2."
    );
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "| Ren / ours | r (m) | ms/step, here | ms/step, Table 2 | p it, here | p it, Table 2 |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|");
    for line in lines {
        let _ = writeln!(s, "{line}");
    }
}

const CSV_HEADER: &str = "scene,mode,radius,fluid,solid,boundary,steps,from_s,at_rest,dt_ms,step_ms,neighbor_ms,density_ms,porous_ms,nonpressure_ms,cg_iterations,pressure_ms,pressure_iterations,integration_ms,density_error_avg_percent,density_error_max_percent,over_pressure_avg_percent,cg_force_residual_max,cg_momentum_residual_max,neighbor_searches,anchor,anchor_fluid,anchor_solid,anchor_dt_ms,anchor_step_ms,anchor_nonpressure_ms,anchor_cg_iterations,anchor_pressure_ms,anchor_pressure_iterations,ratio_step_per_particle,ratio_nonpressure_per_particle_iteration,ratio_pressure_per_particle_iteration,ratio_step_direct,error";

/// One line per run and published row it is set beside (one line for a
/// run with none): the run's columns repeat on each of its lines.
pub fn csv(rows: &[BenchRow]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{CSV_HEADER}");
    let field = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
    for r in rows {
        let m = &r.measured;
        let mut run = String::new();
        let _ = write!(
            run,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            csv_text(&r.scene),
            r.mode.name(),
            r.radius,
            r.fluid,
            r.solid,
            r.boundary,
            m.steps,
            r.from,
            m.at_rest(),
            m.dt_ms(),
            m.step_ms(),
            m.phase_ms(PhaseKind::Neighbors),
            m.phase_ms(PhaseKind::Density),
            m.phase_ms(PhaseKind::Porous),
            m.phase_ms(PhaseKind::NonPressure),
            m.cg_iterations_per_step(),
            m.phase_ms(PhaseKind::Pressure),
            m.pressure_iterations_per_step(),
            m.phase_ms(PhaseKind::Integration),
            m.density_error_avg_mean(),
            m.density_error_max,
            m.over_pressure_avg_mean(),
            m.force_residual_max,
            m.momentum_residual_max,
            m.neighbor_searches,
        );
        let error = csv_text(m.error.as_deref().unwrap_or(""));
        if r.anchors.is_empty() {
            let _ = writeln!(s, "{run},,,,,,,,,,,,,,{error}");
        }
        for a in &r.anchors {
            let q = ratios(r, a);
            let _ = writeln!(
                s,
                "{run},{},{},{},{},{},{},{},{},{},{},{},{},{},{error}",
                csv_text(a.source),
                a.fluid,
                a.solid,
                a.dt_ms,
                a.step_ms,
                field(a.nonpressure_ms),
                field(a.cg_iterations),
                field(a.pressure_ms),
                field(a.pressure_iterations),
                field(q.map(|q| q.step_per_particle)),
                field(q.and_then(|q| q.nonpressure_per_particle_iteration)),
                field(q.and_then(|q| q.pressure_per_particle_iteration)),
                field(q.and_then(|q| q.step_direct)),
            );
        }
    }
    s
}

/// A CSV field, quoted when it holds a separator, quote or line break.
fn csv_text(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::Measured;
    use sph_core::world::SolveMode;

    fn row(anchor: Option<Anchor>) -> BenchRow {
        let anchors = anchor.into_iter().collect();
        BenchRow {
            scene: "capillary".into(),
            mode: SolveMode::Coupled,
            radius: 0.02,
            fluid: 1000,
            solid: 1000,
            boundary: 10,
            from: 0.0,
            measured: Measured::default(),
            anchors,
        }
    }

    #[test]
    fn csv_has_one_field_per_header_column() {
        let header = CSV_HEADER.split(',').count();
        // The dam break is set beside three reference runs: a line each.
        let dam_break = BenchRow {
            anchors: super::super::anchors::anchors_for("dam_break"),
            ..row(None)
        };
        let rows = [
            row(super::super::anchors::anchor_for("capillary")),
            row(None),
            dam_break,
        ];
        let text = csv(&rows);
        // Separators outside quotes.
        let fields = |line: &str| {
            let mut quoted = false;
            1 + line
                .chars()
                .filter(|&c| {
                    quoted ^= c == '"';
                    c == ',' && !quoted
                })
                .count()
        };
        for line in text.lines() {
            assert_eq!(fields(line), header, "{line}");
        }
        assert_eq!(text.lines().count(), 6);
        let dfsph = text.lines().filter(|l| l.contains("DFSPH")).count();
        assert_eq!(dfsph, 2, "{text}");
    }

    fn machine() -> Machine {
        Machine {
            cpu: "test".into(),
            logical_cpus: 2,
            threads: 2,
        }
    }

    #[test]
    fn a_run_at_rest_is_named_and_has_no_ratios() {
        let a = super::super::anchors::anchor_for("capillary").unwrap();
        // Ten steps in which no solve did work, then ten in which they did.
        let at_rest = BenchRow {
            measured: Measured::synthetic(10, [1e-3; 6], 0, 20),
            ..row(Some(a))
        };
        let moving = BenchRow {
            measured: Measured::synthetic(10, [1e-3; 6], 40, 20),
            from: 0.021,
            ..row(Some(a))
        };
        assert!(ratios(&at_rest, &a).is_none());
        assert!(ratios(&moving, &a).is_some());
        let text = markdown(&[at_rest.clone()], &machine(), 10, BenchFrom::Time(0.0));
        assert!(text.contains("**Warning: at rest.**"), "{text}");
        assert!(text.contains("capillary (coupled, r = 0.02 m, from t = 0.000 s)"));
        assert!(text.contains("— (at rest)"), "{text}");
        let text = markdown(&[moving.clone()], &machine(), 10, BenchFrom::Auto);
        assert!(!text.contains("at rest."), "{text}");
        assert!(text.contains("| capillary | coupled | 0.02 | 1,000 | 1,000 | 0.021 |"));
        // The CSV: at_rest set and no ratio for the run at rest.
        let text = csv(&[at_rest, moving]);
        // Fields split at the commas outside quotes (the anchor's name holds one).
        let fields = |line: &str| {
            let mut quoted = false;
            line.split(|c| {
                quoted ^= c == '"';
                c == ',' && !quoted
            })
            .map(str::to_string)
            .collect::<Vec<_>>()
        };
        let lines: Vec<Vec<String>> = text.lines().map(fields).collect();
        let col = |name: &str| lines[0].iter().position(|h| *h == name).unwrap();
        let (rest, ratio) = (col("at_rest"), col("ratio_step_per_particle"));
        assert_eq!(
            (lines[1][rest].as_str(), lines[1][ratio].as_str()),
            ("true", "")
        );
        assert_eq!(lines[2][rest], "false");
        assert!(lines[2][ratio].parse::<f64>().is_ok(), "{text}");
    }

    #[test]
    fn the_header_says_where_the_measured_steps_start() {
        let rows = [row(None)];
        let given = markdown(&rows, &machine(), 30, BenchFrom::Time(0.3));
        assert!(given.contains("Per-step means over 30 steps from t = 0.3 s, output off"));
        let auto = markdown(&rows, &machine(), 30, BenchFrom::Auto);
        assert!(auto.contains("from the time in the from column"), "{auto}");
        assert!(
            auto.contains("first step in which the solves did work"),
            "{auto}"
        );
        for text in [given, auto] {
            assert!(text.contains("| solid | from (s) | Δt (ms) |"), "{text}");
        }
    }

    #[test]
    fn thousands_separators() {
        assert_eq!(thousands(84882.0), "84,882");
        assert_eq!(thousands(999.0), "999");
        assert_eq!(thousands(1_000_000.0), "1,000,000");
    }

    #[test]
    fn ratio_of_a_run_twice_as_costly_per_particle() {
        let a = super::super::anchors::anchor_for("Porous_Float").unwrap();
        let r = row(Some(a));
        // A run with the anchor's counts, times and iterations: every ratio 1.
        let mut same = BenchRow {
            fluid: a.fluid as usize,
            solid: a.solid as usize,
            ..r
        };
        let steps = 10;
        let mut seconds = [0.0; 6];
        let (nonpressure_ms, pressure_ms) = (a.nonpressure_ms.unwrap(), a.pressure_ms.unwrap());
        seconds[PhaseKind::NonPressure as usize] = 1e-3 * nonpressure_ms * steps as f64;
        seconds[PhaseKind::Pressure as usize] = 1e-3 * pressure_ms * steps as f64;
        seconds[PhaseKind::Neighbors as usize] =
            1e-3 * (a.step_ms - nonpressure_ms - pressure_ms) * steps as f64;
        same.measured = Measured::synthetic(
            steps,
            seconds,
            (a.cg_iterations.unwrap() * steps as f64) as usize,
            (a.pressure_iterations.unwrap() * steps as f64).round() as usize,
        );
        let q = ratios(&same, &a).unwrap();
        assert!((q.step_per_particle - 1.0).abs() < 1e-12);
        assert!((q.step_direct.unwrap() - 1.0).abs() < 1e-12);
        // Half the particles at the same cost: twice as costly per particle.
        same.fluid /= 2;
        same.solid /= 2;
        let q = ratios(&same, &a).unwrap();
        assert!((q.step_per_particle - 2.0).abs() < 1e-3, "{q:?}");
        assert!(q.step_direct.is_none());
    }
}
