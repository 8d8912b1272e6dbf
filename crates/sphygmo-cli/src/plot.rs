//! The CLI's one plotting helper: line plots in one or more stacked panels sharing the x axis, and grids of
//! scatter panels (pairwise projections), written as both PNG and SVG. Text uses the bundled DejaVu Sans
//! (`assets/DejaVuSans.ttf`, licence beside it), registered with plotters once, so plots do not depend on the
//! system's fonts.

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::output::{commit, temp_sibling, write_atomic};

/// One curve.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Mark every point (for sparse data such as harmonics), not only the line through them.
    pub markers: bool,
}

impl Series {
    pub fn line(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Series {
        Series { label: label.into(), x, y, markers: false }
    }
    pub fn with_markers(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Series {
        Series { label: label.into(), x, y, markers: true }
    }
}

/// One panel: its y-axis label (with units) and its curves.
#[derive(Debug, Clone)]
pub struct Panel {
    pub y_label: String,
    pub series: Vec<Series>,
}

impl Panel {
    pub fn new(y_label: impl Into<String>, series: Vec<Series>) -> Panel {
        Panel { y_label: y_label.into(), series }
    }
}

const FONT: &str = "sans-serif";
const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(90, 90, 90),
];
const WIDTH: u32 = 1000;
const PANEL_HEIGHT: u32 = 360;

fn register_font() -> Result<()> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, include_bytes!("../assets/DejaVuSans.ttf"))
                .map_err(|_| "the bundled font assets/DejaVuSans.ttf is not a valid font".to_string())
        })
        .clone()
        .map_err(|e| anyhow!(e))
}

/// Something drawable on any plotters backend.
trait Figure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>;
}

/// Draw `figure` into `{path_without_ext}.png` and `.svg`, each appearing complete or not at all.
fn render(path_without_ext: &Path, size: (u32, u32), figure: &impl Figure) -> Result<[PathBuf; 2]> {
    register_font()?;
    let png = path_without_ext.with_extension("png");
    let svg = path_without_ext.with_extension("svg");

    let temp = temp_sibling(&png);
    let drawn = (|| {
        let root = BitMapBackend::new(&temp, size).into_drawing_area();
        figure.draw(&root).map_err(|e| anyhow!("{e}"))?;
        root.present().map_err(|e| anyhow!("{e}"))
    })();
    match drawn {
        Ok(()) => commit(&temp, &png)?,
        Err(e) => {
            let _ = std::fs::remove_file(&temp);
            return Err(e.context(format!("cannot draw {}", png.display())));
        }
    }

    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        figure.draw(&root).map_err(|e| anyhow!("cannot draw {}: {e}", svg.display()))?;
        root.present().map_err(|e| anyhow!("cannot draw {}: {e}", svg.display()))?;
    }
    write_atomic(&svg, text.as_bytes())?;
    Ok([png, svg])
}

struct Lines<'a> {
    title: &'a str,
    x_label: &'a str,
    panels: &'a [Panel],
}

impl Figure for Lines<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        draw(root, self.title, self.x_label, self.panels)
    }
}

/// Draw `panels` stacked top to bottom under `title`, sharing `x_label`, into `{path_without_ext}.png` and
/// `{path_without_ext}.svg`. Returns the two paths. Each file appears complete or not at all.
pub fn line_plot(path_without_ext: &Path, title: &str, x_label: &str, panels: &[Panel]) -> Result<[PathBuf; 2]> {
    if panels.is_empty() || panels.iter().any(|p| p.series.iter().all(|s| s.x.is_empty())) {
        return Err(anyhow!("nothing to plot in {}", path_without_ext.display()));
    }
    let size = (WIDTH, PANEL_HEIGHT * panels.len() as u32 + 50);
    render(path_without_ext, size, &Lines { title, x_label, panels })
}

/// One scatter panel: its axis labels (with units) and its points, each with a weight that sets the marker's area
/// (e.g. how many points fall on the same place).
#[derive(Debug, Clone)]
pub struct ScatterCell {
    pub x_label: String,
    pub y_label: String,
    pub points: Vec<(f64, f64, f64)>,
    /// Axis extents to show (padded by 10 %); the points' own extents if `None`.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
}

struct Scatter<'a> {
    title: &'a str,
    cells: &'a [ScatterCell],
    columns: usize,
}

impl Figure for Scatter<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        root.fill(&WHITE)?;
        let body = root.titled(self.title, (FONT, 24))?;
        let rows = self.cells.len().div_ceil(self.columns);
        let areas = body.split_evenly((rows, self.columns));
        let w_max = self.cells.iter().flat_map(|c| c.points.iter().map(|p| p.2)).fold(0.0, f64::max).max(1e-300);
        for (cell, area) in self.cells.iter().zip(&areas) {
            let extent = |r: Option<(f64, f64)>, v: Vec<f64>| match r {
                Some((lo, hi)) => range([lo, hi].into_iter(), 0.1),
                None => range(v.into_iter(), 0.1),
            };
            let xr = extent(cell.x_range, cell.points.iter().map(|p| p.0).collect());
            let yr = extent(cell.y_range, cell.points.iter().map(|p| p.1).collect());
            let mut chart = ChartBuilder::on(area)
                .margin(8)
                .x_label_area_size(38)
                .y_label_area_size(55)
                .build_cartesian_2d(xr, yr)?;
            chart
                .configure_mesh()
                .x_desc(cell.x_label.as_str())
                .y_desc(cell.y_label.as_str())
                .axis_desc_style((FONT, 14))
                .label_style((FONT, 11))
                .x_labels(5)
                .y_labels(5)
                .light_line_style(RGBColor(235, 235, 235))
                .draw()?;
            chart.draw_series(cell.points.iter().map(|&(x, y, w)| {
                let r = (2.0 + 12.0 * (w / w_max).sqrt()).round() as i32;
                Circle::new((x, y), r, COLORS[0].mix(0.6).filled())
            }))?;
        }
        Ok(())
    }
}

/// Scatter panels in a grid of `columns` columns, into `{path_without_ext}.png` and `.svg`.
pub fn scatter_grid(
    path_without_ext: &Path,
    title: &str,
    cells: &[ScatterCell],
    columns: usize,
) -> Result<[PathBuf; 2]> {
    if cells.is_empty() || columns == 0 || cells.iter().all(|c| c.points.is_empty()) {
        return Err(anyhow!("nothing to plot in {}", path_without_ext.display()));
    }
    let rows = cells.len().div_ceil(columns) as u32;
    render(path_without_ext, (360 * columns as u32, 320 * rows + 50), &Scatter { title, cells, columns })
}

fn range(values: impl Iterator<Item = f64>, pad: f64) -> std::ops::Range<f64> {
    let (lo, hi) =
        values.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let span = if hi > lo { hi - lo } else { lo.abs().max(1.0) };
    (lo - pad * span)..(hi + pad * span)
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    panels: &[Panel],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let body = root.titled(title, (FONT, 24))?;
    let areas = body.split_evenly((panels.len(), 1));
    for (panel, area) in panels.iter().zip(&areas) {
        let xr = range(panel.series.iter().flat_map(|s| s.x.iter().copied()), 0.0);
        let yr = range(panel.series.iter().flat_map(|s| s.y.iter().copied()), 0.08);
        let mut chart =
            ChartBuilder::on(area).margin(12).x_label_area_size(45).y_label_area_size(75).build_cartesian_2d(xr, yr)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(panel.y_label.as_str())
            .axis_desc_style((FONT, 17))
            .label_style((FONT, 14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for (i, s) in panel.series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let points: Vec<(f64, f64)> = s.x.iter().copied().zip(s.y.iter().copied()).collect();
            chart
                .draw_series(LineSeries::new(points.iter().copied(), color.stroke_width(2)))?
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(3)));
            if s.markers {
                chart.draw_series(points.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font((FONT, 15))
            .draw()?;
    }
    Ok(())
}

/// One horizontal bar chart: a label per bar and one value per panel (e.g. this run's measure and a published
/// one), each panel on its own scale; a NaN value draws no bar.
pub struct BarPanel {
    pub x_label: String,
    pub values: Vec<f64>,
}

struct Bars<'a> {
    title: &'a str,
    labels: &'a [String],
    panels: &'a [BarPanel],
}

impl Figure for Bars<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        root.fill(&WHITE)?;
        let body = root.titled(self.title, (FONT, 22))?;
        let areas = body.split_evenly((1, self.panels.len()));
        let n = self.labels.len();
        for (k, (panel, area)) in self.panels.iter().zip(&areas).enumerate() {
            let hi = panel.values.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max).max(1e-12) * 1.08;
            let labels = self.labels;
            let mut chart = ChartBuilder::on(area)
                .margin(10)
                .x_label_area_size(45)
                .y_label_area_size(if k == 0 { 170 } else { 10 })
                .build_cartesian_2d(0.0..hi, -0.5..(n as f64 - 0.5))?;
            chart
                .configure_mesh()
                .disable_y_mesh()
                .x_desc(panel.x_label.as_str())
                .axis_desc_style((FONT, 15))
                .label_style((FONT, 13))
                .y_labels(n)
                // The first bar at the top: row i is drawn at y = n − 1 − i.
                .y_label_formatter(&|y| {
                    let i = (n as f64 - 1.0 - y).round();
                    if k == 0 && i >= 0.0 && (i as usize) < n && (y - y.round()).abs() < 1e-6 {
                        labels[i as usize].clone()
                    } else {
                        String::new()
                    }
                })
                .light_line_style(RGBColor(235, 235, 235))
                .draw()?;
            let color = COLORS[k % COLORS.len()];
            chart.draw_series(panel.values.iter().enumerate().filter(|(_, v)| v.is_finite()).map(|(i, &v)| {
                let y = (n - 1 - i) as f64;
                Rectangle::new([(0.0, y - 0.38), (v, y + 0.38)], color.filled())
            }))?;
        }
        Ok(())
    }
}

/// Horizontal bars, one row per label (the first at the top), one panel per [`BarPanel`] side by side.
pub fn bar_chart(path_without_ext: &Path, title: &str, labels: &[String], panels: &[BarPanel]) -> Result<[PathBuf; 2]> {
    if labels.is_empty() || panels.is_empty() || panels.iter().any(|p| p.values.len() != labels.len()) {
        return Err(anyhow!("nothing to plot in {}", path_without_ext.display()));
    }
    let size = (420 + 330 * panels.len() as u32, 24 * labels.len() as u32 + 110);
    render(path_without_ext, size, &Bars { title, labels, panels })
}
