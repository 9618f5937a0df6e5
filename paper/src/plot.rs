//! Figures as PNG: a grid of panels, each with labelled axes, a legend and any number of line
//! series. Text is rendered with an embedded font (no system fonts needed on a fresh machine).

use plotters::element::DashedPathElement;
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
    /// Drawn thinner, for references and desired values.
    pub thin: bool,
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
            thin: false,
            points: false,
        }
    }

    /// A thin (reference) line.
    pub fn reference(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Series {
            thin: true,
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
    /// The x values are whole numbers (cycles, say): ticks only at whole numbers.
    pub integer_x: bool,
}

impl Panel {
    /// A panel with a continuous x axis.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        series: Vec<Series>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series,
            integer_x: false,
        }
    }

    /// For every series, the earlier series of the panel it lies on (if any): same x values and
    /// every y within [`COINCIDENT`] of the panel's y range of it. Such a series would hide the one
    /// below it, or be hidden by it: it is drawn dashed, with rings for its points.
    pub fn coincident(&self) -> Vec<Option<usize>> {
        let (y0, y1) = range(self.series.iter().flat_map(|s| s.y.iter().copied()));
        let tolerance = COINCIDENT * (y1 - y0);
        let same = |a: &Series, b: &Series| {
            a.x.len() == b.x.len()
                && a.x.iter().zip(&b.x).all(|(p, q)| p == q)
                && a.y
                    .iter()
                    .zip(&b.y)
                    .all(|(p, q)| (p - q).abs() <= tolerance)
        };
        self.series
            .iter()
            .enumerate()
            .map(|(i, s)| (0..i).find(|&j| same(s, &self.series[j])))
            .collect()
    }
}

/// Two series closer than this fraction of the y range at every point count as lying on top of
/// each other (1.5 % is about 3.5 pixels of a panel, less than two line widths).
pub const COINCIDENT: f64 = 0.015;

/// A figure: panels laid out row by row in `cols` columns, and below them a note naming the
/// series that lie on top of others.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Figure title.
    pub title: String,
    /// Number of columns.
    pub cols: usize,
    /// Panels.
    pub panels: Vec<Panel>,
}

/// Ten distinguishable colours (the study of docs/COSIM.md draws nine families in a panel); a
/// panel with more repeats them.
const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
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
    /// The note under the figure: which series lie on top of which (see [`Panel::coincident`]),
    /// with the number of panels where they do; `None` if no series hides another.
    pub fn note(&self) -> Option<String> {
        let mut pairs: Vec<(String, String, usize)> = Vec::new();
        for panel in &self.panels {
            for (i, under) in panel.coincident().into_iter().enumerate() {
                let Some(j) = under else { continue };
                let (top, below) = (&panel.series[i].label, &panel.series[j].label);
                match pairs.iter_mut().find(|(t, b, _)| t == top && b == below) {
                    Some(pair) => pair.2 += 1,
                    None => pairs.push((top.clone(), below.clone(), 1)),
                }
            }
        }
        if pairs.is_empty() {
            return None;
        }
        let list: Vec<String> = pairs
            .iter()
            .map(|(top, below, n)| {
                let panels = if *n == 1 { "panel" } else { "panels" };
                format!("{top} on {below} ({n} {panels})")
            })
            .collect();
        Some(format!(
            "Dashed lines (rings at their points) lie on an earlier line of their panel, within {} % \
             of its y range: {}.",
            COINCIDENT * 100.0,
            list.join("; ")
        ))
    }

    /// Renders the figure to a PNG file.
    pub fn save_png(&self, path: &Path) -> Result<()> {
        register_fonts();
        let cols = self.cols.max(1);
        let rows = self.panels.len().div_ceil(cols);
        let width = PANEL_SIZE.0 * cols as u32;
        let note = self
            .note()
            .map(|n| {
                wrap(
                    &n,
                    (f64::from(width - 2 * NOTE_MARGIN) / NOTE_CHAR_WIDTH) as usize,
                )
            })
            .unwrap_or_default();
        let note_height = if note.is_empty() {
            0
        } else {
            NOTE_LINE * note.len() as u32 + 2 * NOTE_MARGIN
        };
        let height = PANEL_SIZE.1 * rows as u32 + TITLE_HEIGHT + note_height;
        let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| fail(path, "background")(&e))?;
        let (main, footer) = root.split_vertically(height - note_height);
        let main = main
            .titled(&self.title, ("sans-serif", 26))
            .map_err(|e| fail(path, "title")(&e))?;
        let areas = main.split_evenly((rows, cols));
        for (panel, area) in self.panels.iter().zip(areas) {
            draw_panel(panel, &area, path)?;
        }
        let style = ("sans-serif", NOTE_FONT).into_font().color(&BLACK);
        for (k, line) in note.iter().enumerate() {
            let y = NOTE_MARGIN + NOTE_LINE * k as u32;
            footer
                .draw_text(line, &style, (NOTE_MARGIN as i32, y as i32))
                .map_err(|e| fail(path, "note")(&e))?;
        }
        root.present().map_err(|e| fail(path, "cannot write")(&e))?;
        Ok(())
    }
}

/// Pixel size of one panel.
const PANEL_SIZE: (u32, u32) = (560, 320);
/// Height of the figure title.
const TITLE_HEIGHT: u32 = 50;
/// Font size, line height, margin and mean character width of the note under a figure.
const NOTE_FONT: u32 = 15;
const NOTE_LINE: u32 = 20;
const NOTE_MARGIN: u32 = 12;
const NOTE_CHAR_WIDTH: f64 = 7.0;

/// Chart margins inside a panel (see [`draw_panel`]).
const MARGIN: u32 = 8;
const X_LABEL_AREA: u32 = 38;
const Y_LABEL_AREA: u32 = 62;
const CAPTION_HEIGHT: u32 = 28;
/// Legend layout: font size, height of one entry, width of one character and of the line sample,
/// and the gap between the legend box and the plot's border [px].
const LEGEND_FONT: u32 = 13;
const LEGEND_ENTRY: f64 = 17.5;
const LEGEND_CHAR: f64 = 6.6;
const LEGEND_SAMPLE: f64 = 40.0;
const LEGEND_GAP: f64 = 14.0;

/// Splits `text` into lines of at most `width` characters at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// Where the legend goes, and how much to raise the top of the y range so that it covers no data.
struct Legend {
    position: SeriesLabelPosition,
    /// Fraction of the y range to add above the data; 0 if a corner is free.
    headroom: f64,
}

/// The legend's box as fractions of the plot (width, height), from the number and length of its
/// entries and the panel's pixel size.
fn legend_box(panel: &Panel, (width, height): (u32, u32)) -> (f64, f64) {
    let plot_w = f64::from(width.saturating_sub(Y_LABEL_AREA + 2 * MARGIN).max(1));
    let plot_h = f64::from(
        height
            .saturating_sub(X_LABEL_AREA + CAPTION_HEIGHT + 2 * MARGIN)
            .max(1),
    );
    let chars = panel
        .series
        .iter()
        .map(|s| s.label.chars().count())
        .max()
        .unwrap_or(0);
    let w = LEGEND_SAMPLE + LEGEND_CHAR * chars as f64 + LEGEND_GAP;
    let h = 8.0 + LEGEND_ENTRY * panel.series.len() as f64 + LEGEND_GAP;
    ((w / plot_w).min(1.0), (h / plot_h).min(1.0))
}

/// The corner (or side) whose legend box covers no data, preferring corners; if every place
/// covers some, the upper right corner above the data, with the y range raised to make room.
fn legend_place(
    panel: &Panel,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    size: (f64, f64),
) -> Legend {
    let (w, h) = (x1 - x0, y1 - y0);
    let (fw, fh) = size;
    // (position, horizontal band, vertical band); bands: 0 = low, 1 = middle, 2 = high. Corners
    // first, so that they win ties.
    let places = [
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
    let points: Vec<(f64, f64)> = panel.series.iter().flat_map(along).collect();
    let covered = |x_band: u8, y_band: u8| {
        points
            .iter()
            .filter(|&&(x, y)| in_band(x, x0, w, x_band, fw) && in_band(y, y0, h, y_band, fh))
            .count()
    };
    let free = places
        .into_iter()
        .find(|&(_, x_band, y_band)| covered(x_band, y_band) == 0);
    match free {
        Some((position, _, _)) => Legend {
            position,
            headroom: 0.0,
        },
        // Raise the top so that the box's band lies above every point: the band is the top `fh`
        // of the new range, i.e. the added part when it is fh / (1 - fh) of the old range.
        None => Legend {
            position: SeriesLabelPosition::UpperRight,
            headroom: fh / (1.0 - fh).max(0.2),
        },
    }
}

fn draw_panel(
    panel: &Panel,
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    path: &Path,
) -> Result<()> {
    let err = fail(path, &format!("panel {:?}", panel.title));
    let (x0, x1) = if panel.integer_x {
        // A quarter of a unit on each side of the whole numbers from the first x to the last.
        let (lo, hi) = panel
            .series
            .iter()
            .flat_map(|s| s.x.iter().copied())
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            });
        if lo.is_finite() {
            (lo.floor() - 0.25, hi.ceil() + 0.25)
        } else {
            (0.0, 1.0)
        }
    } else {
        range(panel.series.iter().flat_map(|s| s.x.iter().copied()))
    };
    let (y0, mut y1) = range(panel.series.iter().flat_map(|s| s.y.iter().copied()));
    let legend = legend_place(
        panel,
        (x0, x1),
        (y0, y1),
        legend_box(panel, area.dim_in_pixel()),
    );
    y1 += legend.headroom * (y1 - y0);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 18))
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    let whole = |x: &f64| format!("{x:.0}");
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(225, 225, 225));
    if panel.integer_x {
        // One tick per whole number (the key points of a range from n - 0.25 to m + 0.25 with at
        // most m - n + 1 points are n, n + 1, ..., m).
        let count = ((x1 - x0 - 0.5).round() as usize + 1).clamp(1, 12);
        mesh.x_labels(count).x_label_formatter(&whole);
    }
    mesh.draw().map_err(|e| err(&e))?;
    let coincident = panel.coincident();
    let mut rank = 0;
    for (i, s) in panel.series.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        let style = ShapeStyle {
            color: color.to_rgba(),
            filled: false,
            stroke_width: if s.thin { 1 } else { 2 },
        };
        let points = s.x.iter().copied().zip(s.y.iter().copied());
        let label = s.label.as_str();
        if coincident[i].is_some() {
            // On top of an earlier line: dashed, so that the line below shows in the gaps, with a
            // different dash for each further series on the same line.
            let (dash, gap) = (8 - 2 * (rank % 3), 6 + 2 * (rank % 3));
            chart
                .draw_series(DashedLineSeries::new(points, dash, gap, style))
                .map_err(|e| err(&e))?
                .label(label)
                .legend(move |(x, y)| {
                    DashedPathElement::new(vec![(x, y), (x + 18, y)], 4, 3, style)
                });
            if s.points {
                let radius = 6 + 2 * (rank % 3);
                chart
                    .draw_series(
                        s.x.iter()
                            .zip(&s.y)
                            .map(|(&x, &y)| Circle::new((x, y), radius, style)),
                    )
                    .map_err(|e| err(&e))?;
            }
            rank += 1;
        } else {
            chart
                .draw_series(LineSeries::new(points, style))
                .map_err(|e| err(&e))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
            if s.points {
                let radius = if s.thin { 2 } else { 4 };
                chart
                    .draw_series(
                        s.x.iter()
                            .zip(&s.y)
                            .map(|(&x, &y)| Circle::new((x, y), radius, color.filled())),
                    )
                    .map_err(|e| err(&e))?;
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font(("sans-serif", LEGEND_FONT))
        .position(legend.position)
        .draw()
        .map_err(|e| err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(label: &str, y: &[f64]) -> Series {
        let x: Vec<f64> = (0..y.len()).map(|k| k as f64).collect();
        Series::new(label, &x, y)
    }

    #[test]
    fn a_series_within_the_tolerance_of_an_earlier_one_is_coincident() {
        let panel = Panel::new(
            "p",
            "x",
            "y",
            vec![
                line("a", &[0.0, 1.0, 2.0, 10.0]),
                line("b", &[5.0, 5.0, 5.0, 5.0]),
                // 0.1 off `a` everywhere: 1 % of the range 0..10 (plus padding).
                line("c", &[0.1, 1.1, 2.1, 10.1]),
                // 1 off `a` at one point: visibly apart.
                line("d", &[0.0, 2.0, 2.0, 10.0]),
            ],
        );
        assert_eq!(panel.coincident(), [None, None, Some(0), None]);
        let figure = Figure {
            title: "t".to_owned(),
            cols: 1,
            panels: vec![panel],
        };
        let note = figure.note().expect("a note");
        assert!(note.contains("c on a (1 panel)"), "{note}");
        assert!(!note.contains("d on"), "{note}");
    }

    #[test]
    fn series_on_different_x_values_never_coincide() {
        let mut shifted = line("b", &[0.0, 1.0]);
        shifted.x = vec![0.5, 1.5];
        let panel = Panel::new("p", "x", "y", vec![line("a", &[0.0, 1.0]), shifted]);
        assert_eq!(panel.coincident(), [None, None]);
        let figure = Figure {
            title: "t".to_owned(),
            cols: 1,
            panels: vec![panel],
        };
        assert_eq!(figure.note(), None);
    }

    #[test]
    fn the_legend_takes_a_free_corner_or_makes_room_above_the_data() {
        let range = (-0.05, 1.05);
        // Data only in the lower half: the upper right corner is free.
        let low = Panel::new("p", "x", "y", vec![line("a", &[0.0, 0.2, 0.1, 0.0])]);
        let legend = legend_place(&low, (0.0, 3.0), range, (0.3, 0.3));
        assert!(matches!(legend.position, SeriesLabelPosition::UpperRight));
        assert_eq!(legend.headroom, 0.0);
        // Data across the whole height at both ends and in the middle: no place is free.
        let full = Panel::new(
            "p",
            "x",
            "y",
            vec![
                line("a", &[0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0]),
                line("b", &[1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0]),
            ],
        );
        let legend = legend_place(&full, (0.0, 6.0), range, (0.3, 0.3));
        assert!(legend.headroom > 0.0);
        // The raised range puts the legend's band (its top 30 %) above every point.
        let top = range.1 + legend.headroom * (range.1 - range.0);
        let band_bottom = top - 0.3 * (top - range.0);
        assert!(band_bottom >= 1.0, "{band_bottom}");
    }

    #[test]
    fn notes_wrap_at_spaces() {
        assert_eq!(wrap("aa bb cc dd", 5), ["aa bb", "cc dd"]);
        assert_eq!(wrap("abcdefgh ij", 4), ["abcdefgh", "ij"]);
    }
}
