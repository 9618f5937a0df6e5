//! Figures as PNG: a grid of panels, each with labelled axes, a legend and any number of line
//! series. Text is rendered with an embedded font (no system fonts needed on a fresh machine).

use anyhow::{Context, Result, anyhow};
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::path::Path;
use std::sync::Once;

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
}

impl Series {
    /// A solid line.
    pub fn new(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Series { label: label.into(), x: x.to_vec(), y: y.to_vec(), dashed: false }
    }

    /// A thin (reference) line.
    pub fn reference(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Series { dashed: true, ..Series::new(label, x, y) }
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
        let _ = register_font("sans-serif", FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT);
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
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 * lo.abs().max(1e-9) };
    (lo - pad, hi + pad)
}

impl Figure {
    /// Renders the figure to a PNG file.
    pub fn save_png(&self, path: &Path) -> Result<()> {
        register_fonts();
        let rows = self.panels.len().div_ceil(self.cols.max(1));
        let (w, h) = (560 * self.cols as u32, 360 * rows as u32 + 50);
        let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let root = root.titled(&self.title, ("sans-serif", 26)).map_err(|e| anyhow!("{e}"))?;
        let areas = root.split_evenly((rows, self.cols.max(1)));
        for (panel, area) in self.panels.iter().zip(areas) {
            draw_panel(panel, &area).with_context(|| format!("panel {:?} of {}", panel.title, path.display()))?;
        }
        root.present().map_err(|e| anyhow!("cannot write {}: {e}", path.display()))?;
        Ok(())
    }
}

fn draw_panel(panel: &Panel, area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<()> {
    let (x0, x1) = range(panel.series.iter().flat_map(|s| s.x.iter().copied()));
    let (y0, y1) = range(panel.series.iter().flat_map(|s| s.y.iter().copied()));
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(38)
        .y_label_area_size(62)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    for (i, s) in panel.series.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        let style = ShapeStyle { color: color.to_rgba(), filled: false, stroke_width: if s.dashed { 1 } else { 2 } };
        chart
            .draw_series(LineSeries::new(s.x.iter().copied().zip(s.y.iter().copied()), style))
            .map_err(|e| anyhow!("{e}"))?
            .label(s.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    Ok(())
}
