//! The sweep plot: cost (wall seconds per simulated second) against error,
//! log-log, in two panels (final-position deviation from the tight run in
//! units of r; mean average density error in %), one curve per swept
//! parameter and mode: colour by parameter, filled markers and full lines
//! for coupled, hollow markers and faint lines for split. Lines and markers
//! are drawn with plotters; every label with `crate::font`.

use super::{Parameter, SweepRun};
use crate::font::{labelled_png, text_width, Label, GLYPH_HEIGHT};
use plotters::coord::Shift;
use plotters::prelude::*;
use sph_core::world::SolveMode;

const WIDTH: usize = 1280;
const HEIGHT: usize = 600;
const MARGIN_LEFT: u32 = 90;
const MARGIN_RIGHT: u32 = 20;
const MARGIN_TOP: u32 = 70;
const MARGIN_BOTTOM: u32 = 70;
const TEXT: [u8; 3] = [20, 20, 20];
const SCALE: usize = 2;

const SWEPT: [(Parameter, RGBColor, &str); 3] = [
    (
        Parameter::CgTolerance,
        RGBColor(31, 119, 180),
        "CG TOLERANCE",
    ),
    (
        Parameter::PressureTolerance,
        RGBColor(214, 39, 40),
        "PRESSURE TOLERANCE",
    ),
    (Parameter::TimeStep, RGBColor(44, 160, 44), "TIME STEP"),
];

/// Error measure of a panel.
type ErrorOf = fn(&SweepRun) -> f64;

fn deviation(run: &SweepRun) -> f64 {
    run.deviation_r
}

fn density_error(run: &SweepRun) -> f64 {
    run.measured.density_error_avg_mean()
}

fn cost(run: &SweepRun) -> f64 {
    run.measured.seconds_per_simulated_second()
}

/// A log axis range around the positive finite values, padded by a
/// quarter decade each side.
fn log_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    (lo <= hi).then(|| {
        let pad = 10f64.powf(0.25);
        let (lo, hi) = (lo / pad, hi * pad);
        // At least one decade, so that a tick falls inside.
        if hi / lo < 10.0 {
            let mid = (lo * hi).sqrt();
            (mid / 10f64.sqrt(), mid * 10f64.sqrt())
        } else {
            (lo, hi)
        }
    })
}

/// Tick values of a log axis: decades, and 2 and 5 times them when the
/// range spans fewer than three decades.
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let dense = hi / lo < 1000.0;
    let mut out = Vec::new();
    let mut k = lo.log10().floor() as i32;
    while 10f64.powi(k) <= hi {
        let multiples: &[f64] = if dense { &[1.0, 2.0, 5.0] } else { &[1.0] };
        for m in multiples {
            let v = m * 10f64.powi(k);
            if v >= lo && v <= hi {
                out.push(v);
            }
        }
        k += 1;
    }
    out
}

fn tick_text(v: f64) -> String {
    if (1e-3..1e4).contains(&v) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        let k = v.log10().floor() as i32;
        let m = (v / 10f64.powi(k)).round();
        if m == 1.0 {
            format!("1E{k}")
        } else {
            format!("{m}E{k}")
        }
    }
}

/// Draw one panel; its labels are pushed to `labels`.
fn panel(
    area: &DrawingArea<BitMapBackend, Shift>,
    runs: &[SweepRun],
    error: ErrorOf,
    x_label: &str,
    y_range: (f64, f64),
    labels: &mut Vec<Label>,
) -> Result<(), String> {
    let fail = |e: DrawingAreaErrorKind<_>| format!("plot: {e}");
    let x_range = log_range(runs.iter().filter(|r| !r.reference).map(error))
        .ok_or_else(|| format!("plot: no positive finite {x_label} to draw"))?;
    let mut chart = ChartBuilder::on(area)
        .margin_left(MARGIN_LEFT)
        .margin_right(MARGIN_RIGHT)
        .margin_top(MARGIN_TOP)
        .margin_bottom(MARGIN_BOTTOM)
        .build_cartesian_2d(
            (x_range.0..x_range.1).log_scale(),
            (y_range.0..y_range.1).log_scale(),
        )
        .map_err(fail)?;
    let grid = RGBColor(225, 225, 225);
    let xt = ticks(x_range.0, x_range.1);
    let yt = ticks(y_range.0, y_range.1);
    for &x in &xt {
        chart
            .draw_series(LineSeries::new([(x, y_range.0), (x, y_range.1)], grid))
            .map_err(fail)?;
        let (px, py) = chart.backend_coord(&(x, y_range.0));
        let text = tick_text(x);
        labels.push(Label {
            x: px as i64 - text_width(&text, SCALE) as i64 / 2,
            y: py as i64 + 8,
            text,
            vertical: false,
            rgb: TEXT,
        });
    }
    for &y in &yt {
        chart
            .draw_series(LineSeries::new([(x_range.0, y), (x_range.1, y)], grid))
            .map_err(fail)?;
        let (px, py) = chart.backend_coord(&(x_range.0, y));
        let text = tick_text(y);
        labels.push(Label {
            x: px as i64 - 8 - text_width(&text, SCALE) as i64,
            y: py as i64 - (GLYPH_HEIGHT * SCALE) as i64 / 2,
            text,
            vertical: false,
            rgb: TEXT,
        });
    }
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(x_range.0, y_range.0), (x_range.1, y_range.1)],
            BLACK.stroke_width(1),
        )))
        .map_err(fail)?;
    for (parameter, color, _) in SWEPT {
        for mode in [SolveMode::Coupled, SolveMode::Split] {
            let mut points: Vec<(f64, f64, f64)> = runs
                .iter()
                .filter(|r| r.parameter == parameter && r.mode == mode && !r.reference)
                .map(|r| (r.value, error(r), cost(r)))
                .filter(|(_, e, c)| e.is_finite() && *e > 0.0 && c.is_finite() && *c > 0.0)
                .collect();
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            let xy: Vec<(f64, f64)> = points.iter().map(|p| (p.1, p.2)).collect();
            let (line, marker) = match mode {
                SolveMode::Coupled => (color.stroke_width(2), color.filled()),
                SolveMode::Split | SolveMode::Ren2021 => {
                    (color.mix(0.45).stroke_width(2), color.stroke_width(2))
                }
            };
            chart
                .draw_series(LineSeries::new(xy.iter().copied(), line))
                .map_err(fail)?;
            chart
                .draw_series(xy.iter().map(|&p| Circle::new(p, 5, marker)))
                .map_err(fail)?;
        }
    }
    // Axis titles, relative to the panel's pixel range.
    let ((left, top), (right, bottom)) = {
        let (x, y) = area.get_pixel_range();
        ((x.start, y.start), (x.end, y.end))
    };
    let x_mid = (left + MARGIN_LEFT as i32 + right - MARGIN_RIGHT as i32) / 2;
    labels.push(Label {
        x: x_mid as i64 - text_width(x_label, SCALE) as i64 / 2,
        y: bottom as i64 - MARGIN_BOTTOM as i64 / 2 + 4,
        text: x_label.to_string(),
        vertical: false,
        rgb: TEXT,
    });
    let y_label = "WALL S PER SIMULATED S";
    let y_mid = (top + MARGIN_TOP as i32 + bottom - MARGIN_BOTTOM as i32) / 2;
    labels.push(Label {
        x: left as i64 + 6,
        y: y_mid as i64 - text_width(y_label, SCALE) as i64 / 2,
        text: y_label.to_string(),
        vertical: true,
        rgb: TEXT,
    });
    Ok(())
}

/// The plot as PNG bytes.
pub fn draw(runs: &[SweepRun], title: &str) -> Result<Vec<u8>, String> {
    let y_range = log_range(runs.iter().map(cost))
        .ok_or_else(|| "plot: no run has a finite cost".to_string())?;
    let mut buffer = vec![255u8; 3 * WIDTH * HEIGHT];
    let mut labels = Vec::new();
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (WIDTH as u32, HEIGHT as u32))
            .into_drawing_area();
        root.fill(&WHITE).map_err(|e| format!("plot: {e}"))?;
        let (left, right) = root.split_horizontally(WIDTH as u32 / 2);
        panel(
            &left,
            runs,
            deviation,
            "FINAL POSITIONS: RMS DEVIATION FROM THE TIGHT RUN (R)",
            y_range,
            &mut labels,
        )?;
        panel(
            &right,
            runs,
            density_error,
            "MEAN AVERAGE DENSITY ERROR (%)",
            y_range,
            &mut labels,
        )?;
        // Legend along the top: a colour per parameter, a style per mode.
        let mut x = MARGIN_LEFT as i32;
        let y = 44;
        let entries = SWEPT
            .iter()
            .map(|(_, color, name)| (*color, SolveMode::Coupled, name.to_string()))
            .chain([
                (
                    RGBColor(90, 90, 90),
                    SolveMode::Coupled,
                    "COUPLED".to_string(),
                ),
                (RGBColor(90, 90, 90), SolveMode::Split, "SPLIT".to_string()),
            ]);
        for (color, mode, text) in entries {
            let (line, marker) = match mode {
                SolveMode::Coupled => (color.stroke_width(2), color.filled()),
                SolveMode::Split | SolveMode::Ren2021 => {
                    (color.mix(0.45).stroke_width(2), color.stroke_width(2))
                }
            };
            root.draw(&PathElement::new(vec![(x, y), (x + 30, y)], line))
                .map_err(|e| format!("plot: {e}"))?;
            root.draw(&Circle::new((x + 15, y), 5, marker))
                .map_err(|e| format!("plot: {e}"))?;
            labels.push(Label {
                x: (x + 38) as i64,
                y: (y - 6) as i64,
                text: text.clone(),
                vertical: false,
                rgb: TEXT,
            });
            x += 38 + text_width(&text, SCALE) as i32 + 30;
        }
        root.present().map_err(|e| format!("plot: {e}"))?;
    }
    labels.push(Label {
        x: MARGIN_LEFT as i64,
        y: 10,
        text: title.to_string(),
        vertical: false,
        rgb: TEXT,
    });
    labelled_png(buffer, WIDTH, HEIGHT, &labels, SCALE)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::Measured;
    use crate::sweep::Setting;

    #[test]
    fn log_ticks_and_labels() {
        assert_eq!(
            ticks(0.5, 300.0),
            vec![0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0]
        );
        assert_eq!(ticks(1e-7, 1e-2), vec![1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2]);
        assert_eq!(tick_text(0.05), "0.05");
        assert_eq!(tick_text(100.0), "100");
        assert_eq!(tick_text(1e-5), "1E-5");
        assert_eq!(tick_text(2e-6), "2E-6");
        let (lo, hi) = log_range([1.0, 1.0].into_iter()).unwrap();
        assert!(hi / lo >= 10.0 - 1e-9);
        assert!(log_range([0.0, f64::NAN].into_iter()).is_none());
    }

    fn run(mode: SolveMode, parameter: Parameter, value: f64, err: f64, cost: f64) -> SweepRun {
        let mut m = Measured::synthetic(10, [cost * 0.01, 0.0, 0.0, 0.0, 0.0, 0.0], 10, 20);
        m.wall_seconds = cost * m.sim_time;
        SweepRun {
            mode,
            parameter,
            value,
            setting: Setting {
                cg_tolerance: 1e-4,
                pressure_tolerance: 0.05,
                dt: 1e-3,
            },
            measured: m,
            reference: false,
            deviation_r: err,
            deviation_from_coupled_r: err,
        }
    }

    #[test]
    fn plot_draws_every_curve_and_is_a_png() {
        let mut runs = vec![run(
            SolveMode::Coupled,
            Parameter::TimeStep,
            1e-4,
            0.0,
            50.0,
        )];
        runs[0].reference = true;
        for (k, (p, _, _)) in SWEPT.iter().enumerate() {
            for mode in [SolveMode::Coupled, SolveMode::Split] {
                for i in 0..3 {
                    let v = 10f64.powi(-(i as i32));
                    runs.push(run(mode, *p, v, 0.1 * v * (k + 1) as f64, 10.0 / v));
                }
            }
        }
        // Density errors are zero in the synthetic runs: that panel must fail
        // clearly rather than draw nothing.
        assert!(draw(&runs, "TEST").unwrap_err().contains("DENSITY"));
        for r in runs.iter_mut() {
            r.measured = {
                let mut m = r.measured.clone();
                m.force_density_error_for_tests(0.01 + r.deviation_r);
                m
            };
        }
        let png = draw(&runs, "TEST").unwrap();
        let img = image::load_from_memory(&png).unwrap().to_rgb8();
        assert_eq!(
            (img.width() as usize, img.height() as usize),
            (WIDTH, HEIGHT)
        );
        // Every parameter's colour appears (its curves were drawn).
        for (_, c, _) in SWEPT {
            assert!(
                img.pixels().any(|p| p.0 == [c.0, c.1, c.2]),
                "colour {c:?} missing"
            );
        }
    }
}
