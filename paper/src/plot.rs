//! Figures as PNG: a grid of panels, each with labelled axes, a legend and any number of line
//! series. Text is rendered with an embedded font (no system fonts needed on a fresh machine).

use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::path::Path;
use std::sync::Once;

/// A figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("figure {path}: {message}")]
pub struct PlotError {
    /// The PNG file.
    pub path: String,
    /// What plotters reported.
    pub message: String,
}

type Result<T> = std::result::Result<T, PlotError>;

/// Wraps a plotters error (whose types are generic over the backend) with the file name.
fn fail(path: &Path, context: &str) -> impl Fn(&dyn std::fmt::Display) -> PlotError + use<> {
    let path = path.display().to_string();
    let context = context.to_owned();
    move |e| PlotError {
        path: path.clone(),
        message: format!("{context}: {e}"),
    }
}

/// One line of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// x values.
    pub x: Vec<f64>,
    /// y values.
    pub y: Vec<f64>,
    /// Dashed lines are drawn thinner, for references and desired values.
    pub dashed: bool,
    /// Draw a dot at every point (for studies with few points).
    pub points: bool,
}

impl Series {
    /// A solid line.
    pub fn new(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Series {
            label: label.into(),
            x: x.to_vec(),
            y: y.to_vec(),
            dashed: false,
            points: false,
        }
    }

    /// A thin (reference) line.
    pub fn reference(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Series {
            dashed: true,
            ..Series::new(label, x, y)
        }
    }

    /// A line with a dot at every point.
    pub fn with_points(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Series {
            points: true,
            ..Series::new(label, x, y)
        }
    }
}

/// One chart.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// x-axis label (with unit).
    pub x_label: String,
    /// y-axis label (with unit).
    pub y_label: String,
    /// Lines.
    pub series: Vec<Series>,
}

/// A figure: panels laid out row by row in `cols` columns.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Figure title.
    pub title: String,
    /// Number of columns.
    pub cols: usize,
    /// Panels.
    pub panels: Vec<Panel>,
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];

fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is compiled into the binary by the epaint_default_fonts crate.
        let _ = register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1e-9)
    };
    (lo - pad, hi + pad)
}

impl Figure {
    /// Renders the figure to a PNG file.
    pub fn save_png(&self, path: &Path) -> Result<()> {
        register_fonts();
        let rows = self.panels.len().div_ceil(self.cols.max(1));
        let (w, h) = (560 * self.cols as u32, 320 * rows as u32 + 50);
        let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| fail(path, "background")(&e))?;
        let root = root
            .titled(&self.title, ("sans-serif", 26))
            .map_err(|e| fail(path, "title")(&e))?;
        let areas = root.split_evenly((rows, self.cols.max(1)));
        for (panel, area) in self.panels.iter().zip(areas) {
            draw_panel(panel, &area, path)?;
        }
        root.present().map_err(|e| fail(path, "cannot write")(&e))?;
        Ok(())
    }
}

/// The corner whose box (40 % of the width, 35 % of the height) covers the fewest data points, so
/// that the legend hides as little of the curves as possible.
fn legend_corner(panel: &Panel, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> SeriesLabelPosition {
    let (w, h) = (x1 - x0, y1 - y0);
    // (position, horizontal band, vertical band); bands: 0 = low, 1 = middle, 2 = high. Corners
    // first, so that they win ties.
    let corners = [
        (SeriesLabelPosition::UpperRight, 2, 2),
        (SeriesLabelPosition::UpperLeft, 0, 2),
        (SeriesLabelPosition::LowerRight, 2, 0),
        (SeriesLabelPosition::LowerLeft, 0, 0),
        (SeriesLabelPosition::MiddleRight, 2, 1),
        (SeriesLabelPosition::MiddleLeft, 0, 1),
    ];
    let in_band = |v: f64, lo: f64, span: f64, band: u8, size: f64| match band {
        0 => v < lo + size * span,
        1 => (v - (lo + 0.5 * span)).abs() < 0.5 * size * span,
        _ => v > lo + span - size * span,
    };
    // Points along every segment, so that sparse series (a few dots) count where their lines run.
    let along = |s: &Series| -> Vec<(f64, f64)> {
        let points: Vec<(f64, f64)> = s.x.iter().copied().zip(s.y.iter().copied()).collect();
        let steps = if points.len() < 50 { 20 } else { 1 };
        points
            .windows(2)
            .flat_map(|w| {
                (0..steps).map(move |k| {
                    let f = k as f64 / steps as f64;
                    (
                        w[0].0 + f * (w[1].0 - w[0].0),
                        w[0].1 + f * (w[1].1 - w[0].1),
                    )
                })
            })
            .chain(points.last().copied())
            .collect()
    };
    let covered = |x_band: u8, y_band: u8| {
        panel
            .series
            .iter()
            .flat_map(along)
            .filter(|&(x, y)| in_band(x, x0, w, x_band, 0.4) && in_band(y, y0, h, y_band, 0.35))
            .count()
    };
    corners
        .into_iter()
        .min_by_key(|&(_, x_band, y_band)| covered(x_band, y_band))
        .map_or(SeriesLabelPosition::UpperRight, |(p, _, _)| p)
}

fn draw_panel(
    panel: &Panel,
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    path: &Path,
) -> Result<()> {
    let err = fail(path, &format!("panel {:?}", panel.title));
    let (x0, x1) = range(panel.series.iter().flat_map(|s| s.x.iter().copied()));
    let (y0, y1) = range(panel.series.iter().flat_map(|s| s.y.iter().copied()));
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(38)
        .y_label_area_size(62)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()
        .map_err(|e| err(&e))?;
    for (i, s) in panel.series.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        let style = ShapeStyle {
            color: color.to_rgba(),
            filled: false,
            stroke_width: if s.dashed { 1 } else { 2 },
        };
        chart
            .draw_series(LineSeries::new(
                s.x.iter().copied().zip(s.y.iter().copied()),
                style,
            ))
            .map_err(|e| err(&e))?
            .label(s.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
        if s.points {
            chart
                .draw_series(s.x.iter().zip(&s.y).map(|(&x, &y)| {
                    Circle::new((x, y), if s.dashed { 2 } else { 4 }, color.filled())
                }))
                .map_err(|e| err(&e))?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font(("sans-serif", 13))
        .position(legend_corner(panel, (x0, x1), (y0, y1)))
        .draw()
        .map_err(|e| err(&e))?;
    Ok(())
}
