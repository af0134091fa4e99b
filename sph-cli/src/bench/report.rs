//! The bench report: a Markdown table in Table 2's columns with the
//! published row and the ratios under each run, and the same as CSV.

use super::anchors::{self, Anchor, REN_PAIRS};
use super::BenchRow;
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

pub fn ratios(row: &BenchRow, a: &Anchor) -> Ratios {
    let m = &row.measured;
    let (nonpressure_ms, cg_iterations) = nonpressure(row);
    let n = (row.fluid + row.solid) as f64;
    let per_iteration = |ours_ms: f64, ours_it: f64, ms: f64, it: f64| {
        (ours_it > 0.0 && it > 0.0).then(|| (ours_ms / (n * ours_it)) / (ms / (a.particles() * it)))
    };
    let same_counts = (row.fluid as f64 - a.fluid).abs() <= 0.01 * a.fluid
        && (row.solid as f64 - a.solid).abs() <= 0.01 * a.solid.max(1.0);
    Ratios {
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
    }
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

pub fn markdown(rows: &[BenchRow], machine: &Machine, steps: usize, from: f64) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "Machine: {}.", machine.describe());
    let _ = writeln!(
        s,
        "Per-step means over {steps} steps from t = {from} s, output off; times in ms. \
         Under each run: the published row and ours / published, per particle \
         (step) and per particle and iteration (non-pressure CG, pressure); below 1 \
         is cheaper. Table 2 was measured on the authors' machine, so only these \
         ratios compare; the reference implementation's rows were measured on a \
         2-core machine like this one, so for those the ms per step compare too (×). \
         CG residual: the largest honest ‖r‖/‖Δt(Av⁰+b)‖ of any step; ref. measure: \
         the reference's ‖r‖/‖Mv+Δtb‖. ren2021 rows: non-pressure and CG it are the \
         elasticity solve alone, as Table 2 gives them for Ren et al. 2021."
    );
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "| scene | mode | r (m) | fluid | solid | Δt (ms) | ms/step | non-pressure | CG it | pressure | p it | neighbour | ρ err avg % | CG residual | ref. measure |"
    );
    let _ = writeln!(
        s,
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for r in rows {
        let m = &r.measured;
        let (nonpressure_ms, cg_iterations) = nonpressure(r);
        let _ = write!(
            s,
            "| {} | {} | {} | {} | {} | {:.3} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.4} | {:.1e} | {:.1e} |",
            r.scene,
            r.mode.name(),
            r.radius,
            thousands(r.fluid as f64),
            thousands(r.solid as f64),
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
        if let Some(a) = &r.anchor {
            let _ = writeln!(
                s,
                "| ↳ {} | | | {} | {} | {:.2} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {} | | | |",
                a.source,
                thousands(a.fluid),
                thousands(a.solid),
                a.dt_ms,
                a.step_ms,
                a.nonpressure_ms,
                a.cg_iterations,
                a.pressure_ms,
                a.pressure_iterations,
                opt(a.neighbor_ms, 1),
            );
            let q = ratios(r, a);
            let direct = q
                .step_direct
                .map_or(String::new(), |d| format!(" (× {d:.2})"));
            let _ = writeln!(
                s,
                "| ↳ ours / published | | | | | | {:.2}{direct} | {} | | {} | | | | | |",
                q.step_per_particle,
                opt(q.nonpressure_per_particle_iteration, 2),
                opt(q.pressure_per_particle_iteration, 2),
            );
        }
    }
    ren_pairs(&mut s, rows);
    s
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
                "| {ren} / {ours} | {} | {:.2} | {:.2} | {:.1} vs {:.1} | {:.1} vs {:.1} |",
                a.radius,
                ma.step_ms() / mb.step_ms(),
                pa.step_ms / pb.step_ms,
                ma.pressure_iterations_per_step(),
                mb.pressure_iterations_per_step(),
                pa.pressure_iterations,
                pb.pressure_iterations,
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

const CSV_HEADER: &str = "scene,mode,radius,fluid,solid,boundary,steps,dt_ms,step_ms,neighbor_ms,density_ms,porous_ms,nonpressure_ms,cg_iterations,pressure_ms,pressure_iterations,integration_ms,density_error_avg_percent,density_error_max_percent,over_pressure_avg_percent,cg_force_residual_max,cg_momentum_residual_max,neighbor_searches,anchor,anchor_fluid,anchor_solid,anchor_dt_ms,anchor_step_ms,anchor_nonpressure_ms,anchor_cg_iterations,anchor_pressure_ms,anchor_pressure_iterations,ratio_step_per_particle,ratio_nonpressure_per_particle_iteration,ratio_pressure_per_particle_iteration,ratio_step_direct,error";

pub fn csv(rows: &[BenchRow]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{CSV_HEADER}");
    let field = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
    for r in rows {
        let m = &r.measured;
        let _ = write!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            csv_text(&r.scene),
            r.mode.name(),
            r.radius,
            r.fluid,
            r.solid,
            r.boundary,
            m.steps,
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
        match &r.anchor {
            Some(a) => {
                let q = ratios(r, a);
                let _ = write!(
                    s,
                    ",{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    csv_text(a.source),
                    a.fluid,
                    a.solid,
                    a.dt_ms,
                    a.step_ms,
                    a.nonpressure_ms,
                    a.cg_iterations,
                    a.pressure_ms,
                    a.pressure_iterations,
                    q.step_per_particle,
                    field(q.nonpressure_per_particle_iteration),
                    field(q.pressure_per_particle_iteration),
                    field(q.step_direct),
                );
            }
            None => s.push_str(",,,,,,,,,,,,,"),
        }
        let _ = writeln!(s, ",{}", csv_text(m.error.as_deref().unwrap_or("")));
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
        BenchRow {
            scene: "capillary".into(),
            mode: SolveMode::Coupled,
            radius: 0.02,
            fluid: 1000,
            solid: 1000,
            boundary: 10,
            measured: Measured::default(),
            anchor,
        }
    }

    #[test]
    fn csv_has_one_field_per_header_column() {
        let header = CSV_HEADER.split(',').count();
        let rows = [
            row(super::super::anchors::anchor_for("capillary")),
            row(None),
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
        assert_eq!(text.lines().count(), 3);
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
        seconds[PhaseKind::NonPressure as usize] = 1e-3 * a.nonpressure_ms * steps as f64;
        seconds[PhaseKind::Pressure as usize] = 1e-3 * a.pressure_ms * steps as f64;
        seconds[PhaseKind::Neighbors as usize] =
            1e-3 * (a.step_ms - a.nonpressure_ms - a.pressure_ms) * steps as f64;
        same.measured = Measured::synthetic(
            steps,
            seconds,
            (a.cg_iterations * steps as f64) as usize,
            (a.pressure_iterations * steps as f64).round() as usize,
        );
        let q = ratios(&same, &a);
        assert!((q.step_per_particle - 1.0).abs() < 1e-12);
        assert!((q.step_direct.unwrap() - 1.0).abs() < 1e-12);
        // Half the particles at the same cost: twice as costly per particle.
        same.fluid /= 2;
        same.solid /= 2;
        let q = ratios(&same, &a);
        assert!((q.step_per_particle - 2.0).abs() < 1e-3, "{q:?}");
        assert!(q.step_direct.is_none());
    }
}
