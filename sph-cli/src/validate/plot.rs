//! One plot per validation case: the simulation's curve or points against
//! the reference (published points, an exact curve), on linear axes. Lines
//! and markers are drawn with plotters, labels with `crate::font`.

use crate::font::{labelled_png, text_width, Label, GLYPH_HEIGHT};
use plotters::prelude::*;

const WIDTH: usize = 900;
const HEIGHT: usize = 600;
const MARGIN_LEFT: i32 = 100;
const MARGIN_RIGHT: i32 = 30;
const MARGIN_TOP: i32 = 60;
const MARGIN_BOTTOM: i32 = 70;
const TEXT: [u8; 3] = [20, 20, 20];
const SCALE: usize = 2;
const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
    RGBColor(127, 127, 127),
];
/// The legend's first row (pixels from the top) and the distance between
/// rows: entries wrap when a row is full, and the plot moves down.
const LEGEND_TOP: i32 = 40;
const LEGEND_ROW: i32 = 24;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeriesStyle {
    Line,
    Points,
}

/// One curve of a plot.
#[derive(Clone, Debug)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub style: SeriesStyle,
}

impl Series {
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            style: SeriesStyle::Line,
        }
    }

    pub fn points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            style: SeriesStyle::Points,
        }
    }
}

/// A plot of a case.
#[derive(Clone, Debug)]
pub struct Plot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

/// A range around the finite values, padded by 5 % each side.
fn range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    (lo <= hi).then(|| {
        let pad = if hi > lo {
            0.05 * (hi - lo)
        } else {
            0.5 * lo.abs().max(1.0)
        };
        (lo - pad, hi + pad)
    })
}

/// Ticks at 1, 2 or 5 times a power of ten, about six over the range.
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let raw = (hi - lo) / 6.0;
    let power = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * power)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * power);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

fn tick_text(v: f64, step: f64) -> String {
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s.trim_start_matches(['-', '0', '.']).is_empty() {
        s[1..].to_string()
    } else {
        s
    }
}

impl Plot {
    /// Where each series' legend entry starts (its mark's left end and
    /// middle height), row after row within the plot's width.
    fn legend_places(&self) -> Vec<(i32, i32)> {
        let (mut x, mut y) = (MARGIN_LEFT, LEGEND_TOP);
        let mut places = Vec::with_capacity(self.series.len());
        for series in &self.series {
            let width = 38 + text_width(&series.label.to_uppercase(), SCALE) as i32;
            if x > MARGIN_LEFT && x + width > WIDTH as i32 - MARGIN_RIGHT {
                (x, y) = (MARGIN_LEFT, y + LEGEND_ROW);
            }
            places.push((x, y));
            x += width + 30;
        }
        places
    }

    /// The plot as PNG bytes.
    pub fn draw(&self) -> Result<Vec<u8>, String> {
        let all = || self.series.iter().flat_map(|s| s.points.iter());
        let x_range = range(all().map(|p| p.0)).ok_or("plot: no finite x")?;
        let y_range = range(all().map(|p| p.1)).ok_or("plot: no finite y")?;
        let fail = |e: DrawingAreaErrorKind<_>| format!("plot: {e}");
        let mut buffer = vec![255u8; 3 * WIDTH * HEIGHT];
        let mut labels: Vec<Label> = Vec::new();
        let legend = self.legend_places();
        let legend_rows = legend
            .last()
            .map_or(1, |&(_, y)| (y - LEGEND_TOP) / LEGEND_ROW + 1);
        let label = |x: i64, y: i64, text: String, vertical: bool| Label {
            x,
            y,
            text,
            vertical,
            rgb: TEXT,
        };
        {
            let root = BitMapBackend::with_buffer(&mut buffer, (WIDTH as u32, HEIGHT as u32))
                .into_drawing_area();
            root.fill(&WHITE).map_err(|e| format!("plot: {e}"))?;
            let mut chart = ChartBuilder::on(&root)
                .margin_left(MARGIN_LEFT as u32)
                .margin_right(MARGIN_RIGHT as u32)
                .margin_top((MARGIN_TOP + LEGEND_ROW * (legend_rows - 1)) as u32)
                .margin_bottom(MARGIN_BOTTOM as u32)
                .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)
                .map_err(fail)?;
            let grid = RGBColor(225, 225, 225);
            let xt = ticks(x_range.0, x_range.1);
            let yt = ticks(y_range.0, y_range.1);
            let step = |t: &[f64]| if t.len() > 1 { t[1] - t[0] } else { 1.0 };
            for &x in &xt {
                chart
                    .draw_series(LineSeries::new([(x, y_range.0), (x, y_range.1)], grid))
                    .map_err(fail)?;
                let (px, py) = chart.backend_coord(&(x, y_range.0));
                let text = tick_text(x, step(&xt));
                let w = text_width(&text, SCALE) as i64;
                labels.push(label(px as i64 - w / 2, py as i64 + 8, text, false));
            }
            for &y in &yt {
                chart
                    .draw_series(LineSeries::new([(x_range.0, y), (x_range.1, y)], grid))
                    .map_err(fail)?;
                let (px, py) = chart.backend_coord(&(x_range.0, y));
                let text = tick_text(y, step(&yt));
                let w = text_width(&text, SCALE) as i64;
                let half = (GLYPH_HEIGHT * SCALE) as i64 / 2;
                labels.push(label(px as i64 - 8 - w, py as i64 - half, text, false));
            }
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x_range.0, y_range.0), (x_range.1, y_range.1)],
                    BLACK.stroke_width(1),
                )))
                .map_err(fail)?;
            for (k, (series, &(legend_x, legend_y))) in self.series.iter().zip(&legend).enumerate()
            {
                let color = COLORS[k % COLORS.len()];
                let pts = series
                    .points
                    .iter()
                    .copied()
                    .filter(|p| p.0.is_finite() && p.1.is_finite());
                match series.style {
                    SeriesStyle::Line => {
                        chart
                            .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                            .map_err(fail)?;
                        root.draw(&PathElement::new(
                            vec![(legend_x, legend_y), (legend_x + 30, legend_y)],
                            color.stroke_width(2),
                        ))
                        .map_err(|e| format!("plot: {e}"))?;
                    }
                    SeriesStyle::Points => {
                        chart
                            .draw_series(pts.map(|p| Circle::new(p, 4, color.filled())))
                            .map_err(fail)?;
                        root.draw(&Circle::new((legend_x + 15, legend_y), 4, color.filled()))
                            .map_err(|e| format!("plot: {e}"))?;
                    }
                }
                let text = series.label.to_uppercase();
                labels.push(label(
                    legend_x as i64 + 38,
                    legend_y as i64 - 6,
                    text,
                    false,
                ));
            }
            root.present().map_err(|e| format!("plot: {e}"))?;
        }
        let x_mid = (MARGIN_LEFT + WIDTH as i32 - MARGIN_RIGHT) as i64 / 2;
        let x_label = self.x_label.to_uppercase();
        labels.push(label(
            x_mid - text_width(&x_label, SCALE) as i64 / 2,
            HEIGHT as i64 - MARGIN_BOTTOM as i64 / 2,
            x_label,
            false,
        ));
        let y_mid = (MARGIN_TOP + HEIGHT as i32 - MARGIN_BOTTOM) as i64 / 2;
        let y_label = self.y_label.to_uppercase();
        labels.push(label(
            12,
            y_mid - text_width(&y_label, SCALE) as i64 / 2,
            y_label,
            true,
        ));
        labels.push(label(
            MARGIN_LEFT as i64,
            8,
            self.title.to_uppercase(),
            false,
        ));
        labelled_png(buffer, WIDTH, HEIGHT, &labels, SCALE)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside() {
        let t = ticks(0.0, 1.0);
        assert_eq!(t.len(), 6);
        for (k, v) in t.iter().enumerate() {
            assert!((v - 0.2 * k as f64).abs() < 1e-12, "{t:?}");
        }
        let t = ticks(-3.3, 7.9);
        assert!(t.iter().all(|v| (-3.3..=7.9).contains(v)));
        assert_eq!(tick_text(0.4, 0.2), "0.4");
        assert_eq!(tick_text(-0.0, 0.2), "0.0");
    }

    #[test]
    fn every_series_is_drawn_in_its_colour() {
        let plot = Plot {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![
                Series::line("exact", vec![(0.0, 0.0), (1.0, 1.0)]),
                Series::points("sim", vec![(0.5, 0.4), (0.7, 0.8)]),
            ],
        };
        let png = plot.draw().unwrap();
        let img = image::load_from_memory(&png).unwrap().to_rgb8();
        for c in &COLORS[..2] {
            assert!(img.pixels().any(|p| p.0 == [c.0, c.1, c.2]));
        }
    }

    #[test]
    fn a_long_legend_wraps_inside_the_plot_and_every_label_is_drawn() {
        let series: Vec<Series> = (0..6)
            .map(|k| {
                Series::line(
                    format!("series number {k} with a long name"),
                    vec![(0.0, k as f64)],
                )
            })
            .collect();
        let plot = Plot {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series,
        };
        let places = plot.legend_places();
        assert_eq!(places.len(), 6);
        assert!(places.last().unwrap().1 > LEGEND_TOP, "one row: {places:?}");
        for (series, &(x, _)) in plot.series.iter().zip(&places) {
            let end = x + 38 + text_width(&series.label.to_uppercase(), SCALE) as i32;
            assert!(end <= WIDTH as i32 - MARGIN_RIGHT, "{places:?}");
        }
        let png = plot.draw().unwrap();
        let img = image::load_from_memory(&png).unwrap().to_rgb8();
        for c in &COLORS[..6] {
            assert!(img.pixels().any(|p| p.0 == [c.0, c.1, c.2]));
        }
    }
}
