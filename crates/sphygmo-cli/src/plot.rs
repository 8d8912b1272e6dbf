//! The CLI's one plotting helper: line plots in one or more stacked panels sharing the x axis, grids of line
//! panels each on its own scales, and grids of scatter panels (pairwise projections), written as both PNG and SVG.
//! Text uses the bundled DejaVu Sans (`assets/DejaVuSans.ttf`, licence beside it), registered with plotters once,
//! so plots do not depend on the system's fonts.
//!
//! Every figure is drawn once, as SVG (plotters' SVG backend); the PNG is that SVG rasterized by `resvg` (pure Rust,
//! tiny-skia), which anti-aliases lines and text, with the same bundled font loaded from memory. So the two files
//! always show the same figure. Colours come from [`series_color`]: ten qualitative colours, then a low-discrepancy
//! sequence over hue and lightness in CIE LCh, so that no two series of a figure share a colour (500 tested distinct).
//! Legends sit in a column to the right of the plot area (never over a curve); titles are shrunk to fit the
//! figure's width.

use anyhow::{anyhow, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::output::write_atomic;

/// One curve.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Mark every point (for sparse data such as harmonics), not only the line through them.
    pub markers: bool,
    /// Index into [`series_color`]; the series' place in its panel if `None`.
    pub color: Option<usize>,
}

impl Series {
    pub fn line(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Series {
        Series { label: label.into(), x, y, markers: false, color: None }
    }
    pub fn with_markers(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Series {
        Series { label: label.into(), x, y, markers: true, color: None }
    }
    /// Drawn in colour `index` of [`series_color`] (e.g. the same site in the same colour across panels).
    pub fn colored(mut self, index: usize) -> Series {
        self.color = Some(index);
        self
    }
}

/// One panel: its y-axis label (with units) and its curves; optionally a caption above it and a logarithmic y axis.
#[derive(Debug, Clone)]
pub struct Panel {
    pub y_label: String,
    pub series: Vec<Series>,
    pub caption: Option<String>,
    /// Logarithmic y axis: only positive, finite values are drawn.
    pub log_y: bool,
}

impl Panel {
    pub fn new(y_label: impl Into<String>, series: Vec<Series>) -> Panel {
        Panel { y_label: y_label.into(), series, caption: None, log_y: false }
    }
    pub fn captioned(mut self, caption: impl Into<String>) -> Panel {
        self.caption = Some(caption.into());
        self
    }
    pub fn log_y(mut self) -> Panel {
        self.log_y = true;
        self
    }
}

const FONT: &str = "sans-serif";
/// The bundled font's family name, which the rasterizer maps `sans-serif` to.
const FONT_FAMILY: &str = "DejaVu Sans";
const FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// Tableau 10 (the qualitative palette of matplotlib and d3).
const QUALITATIVE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
const WIDTH: u32 = 1000;
const PANEL_HEIGHT: u32 = 360;
const TITLE_SIZE: u32 = 24;
const LEGEND_SIZE: u32 = 15;
const LEGEND_ROW: u32 = 21;
/// The length of the line sample in a legend row, and the gaps around it (px).
const LEGEND_SAMPLE: u32 = 26;
const LEGEND_GAP: u32 = 10;

/// The colour of series `i`: Tableau 10 for the first ten, then points of the R2 low-discrepancy sequence (the
/// plastic number's powers) over hue and lightness in CIE LCh, hue = frac(k/ρ)·360°, L* = 42 + 30·frac(k/ρ²), at
/// chroma 45, converted to sRGB (D65) and clipped. A golden-angle hue sequence at a few fixed lightnesses comes back
/// to within rounding of an earlier colour after ~180 series; this one gives 500 distinct colours (tested).
pub fn series_color(i: usize) -> RGBColor {
    if i < QUALITATIVE.len() {
        return QUALITATIVE[i];
    }
    let k = (i - QUALITATIVE.len() + 1) as f64;
    let hue = (0.754_877_666_246_692_7 * k).fract() * std::f64::consts::TAU;
    let l = 42.0 + 30.0 * (0.569_840_290_998_053_2 * k).fract();
    lab_to_srgb(l, 45.0 * hue.cos(), 45.0 * hue.sin())
}

/// CIE L*a*b* (D65) to 8-bit sRGB, each channel clipped to the gamut.
fn lab_to_srgb(l: f64, a: f64, b: f64) -> RGBColor {
    let fy = (l + 16.0) / 116.0;
    let (fx, fz) = (fy + a / 500.0, fy - b / 200.0);
    let finv = |t: f64| if t > 6.0 / 29.0 { t.powi(3) } else { 3.0 * (6.0f64 / 29.0).powi(2) * (t - 4.0 / 29.0) };
    let (x, y, z) = (0.950_47 * finv(fx), finv(fy), 1.088_83 * finv(fz));
    let lin = [
        3.240_454_2 * x - 1.537_138_5 * y - 0.498_531_4 * z,
        -0.969_266 * x + 1.876_010_8 * y + 0.041_556 * z,
        0.055_643_4 * x - 0.204_025_9 * y + 1.057_225_2 * z,
    ];
    let gamma = |c: f64| {
        let c = c.clamp(0.0, 1.0);
        let s = if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
        (255.0 * s).round() as u8
    };
    RGBColor(gamma(lin[0]), gamma(lin[1]), gamma(lin[2]))
}

fn register_font() -> Result<()> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "the bundled font assets/DejaVuSans.ttf is not a valid font".to_string())
        })
        .clone()
        .map_err(|e| anyhow!(e))
}

/// Width of `text` in the bundled font at `size` px (a generous estimate if it cannot be measured).
fn text_width(text: &str, size: u32) -> u32 {
    (FONT, size).into_font().box_size(text).map(|(w, _)| w).unwrap_or(size * text.chars().count() as u32)
}

/// The largest title size, at most [`TITLE_SIZE`] and at least 11 px, at which `title` fits `width` with margins.
fn title_size(title: &str, width: u32) -> u32 {
    (11..=TITLE_SIZE).rev().find(|&s| text_width(title, s) + 24 <= width).unwrap_or(11)
}

/// Something drawable on any plotters backend.
trait Figure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>;
}

/// Draw `figure` into `{path_without_ext}.svg`, rasterize that into `{path_without_ext}.png`, each file appearing
/// complete or not at all.
fn render(path_without_ext: &Path, size: (u32, u32), figure: &impl Figure) -> Result<[PathBuf; 2]> {
    register_font()?;
    let png = path_without_ext.with_extension("png");
    let svg = path_without_ext.with_extension("svg");
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        figure.draw(&root).map_err(|e| anyhow!("cannot draw {}: {e}", svg.display()))?;
        root.present().map_err(|e| anyhow!("cannot draw {}: {e}", svg.display()))?;
    }
    let bytes = rasterize(&text).with_context(|| format!("cannot draw {}", png.display()))?;
    write_atomic(&png, &bytes)?;
    write_atomic(&svg, text.as_bytes())?;
    Ok([png, svg])
}

/// An SVG document as an anti-aliased PNG of its own size, its text in the bundled font.
pub fn rasterize(svg: &str) -> Result<Vec<u8>> {
    use resvg::{tiny_skia, usvg};
    static FONTS: OnceLock<usvg::FontdbResolver> = OnceLock::new();
    let fonts = FONTS.get_or_init(|| {
        usvg::FontdbResolver::new(|| {
            let mut db = usvg::fontdb::Database::new();
            db.load_font_data(FONT_BYTES.to_vec());
            db.set_sans_serif_family(FONT_FAMILY);
            db
        })
    });
    let options = usvg::Options { font_family: FONT_FAMILY.to_string(), ..Default::default() };
    let resolvers = usvg::Resolvers { font: fonts, ..Default::default() };
    let tree = usvg::Tree::from_str(svg, &options, &resolvers).map_err(|e| anyhow!("the SVG does not parse: {e}"))?;
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| anyhow!("cannot make a {}×{} image", size.width(), size.height()))?;
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| anyhow!("cannot encode the PNG: {e}"))
}

struct Lines<'a> {
    title: &'a str,
    x_label: &'a str,
    panels: &'a [Panel],
    legend_width: u32,
}

impl Figure for Lines<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        root.fill(&WHITE)?;
        let body = root.titled(self.title, (FONT, title_size(self.title, root.dim_in_pixel().0)))?;
        let areas = body.split_evenly((self.panels.len(), 1));
        for (panel, area) in self.panels.iter().zip(&areas) {
            draw_panel(area, panel, Some(self.x_label), self.legend_width)?;
        }
        Ok(())
    }
}

/// The width of the legend column that `panels` need (0 if none has two or more series): the same for every
/// panel of a figure, so that their x axes line up.
fn legend_width(panels: &[Panel]) -> u32 {
    panels
        .iter()
        .filter(|p| p.series.len() >= 2)
        .flat_map(|p| &p.series)
        .map(|s| text_width(&s.label, LEGEND_SIZE) + LEGEND_SAMPLE + 3 * LEGEND_GAP)
        .max()
        .unwrap_or(0)
}

/// Draw `panels` stacked top to bottom under `title`, sharing `x_label`, into `{path_without_ext}.png` and
/// `{path_without_ext}.svg`, each panel with two or more series with its legend in a column on the right. Returns
/// the two paths. Each file appears complete or not at all.
pub fn line_plot(path_without_ext: &Path, title: &str, x_label: &str, panels: &[Panel]) -> Result<[PathBuf; 2]> {
    if panels.is_empty() || panels.iter().any(|p| p.series.iter().all(|s| s.x.is_empty())) {
        return Err(anyhow!("nothing to plot in {}", path_without_ext.display()));
    }
    register_font()?;
    let legend_width = legend_width(panels);
    // Tall enough for the longest legend.
    let rows = panels.iter().map(|p| p.series.len() as u32).max().unwrap_or(0);
    let panel_height = PANEL_HEIGHT.max(LEGEND_ROW * rows + 60);
    let size = (WIDTH + legend_width, panel_height * panels.len() as u32 + 50);
    render(path_without_ext, size, &Lines { title, x_label, panels, legend_width })
}

struct LineGrid<'a> {
    title: &'a str,
    x_label: &'a str,
    cells: &'a [Panel],
    columns: usize,
}

impl Figure for LineGrid<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        root.fill(&WHITE)?;
        let body = root.titled(self.title, (FONT, title_size(self.title, root.dim_in_pixel().0)))?;
        let rows = self.cells.len().div_ceil(self.columns);
        let areas = body.split_evenly((rows, self.columns));
        for (k, (cell, area)) in self.cells.iter().zip(&areas).enumerate() {
            // The x axis is named under the bottom row only.
            let bottom = k + self.columns >= self.cells.len();
            draw_panel(area, cell, bottom.then_some(self.x_label), 0)?;
        }
        Ok(())
    }
}

/// Line panels in a grid of `columns` columns, each on its own scales with its caption (e.g. one row per site:
/// pressure, flow, velocity), into `{path_without_ext}.png` and `.svg`. No legends: say in the caption what a cell
/// shows.
pub fn line_grid(
    path_without_ext: &Path,
    title: &str,
    x_label: &str,
    cells: &[Panel],
    columns: usize,
) -> Result<[PathBuf; 2]> {
    if cells.is_empty() || columns == 0 || cells.iter().any(|p| p.series.iter().all(|s| s.x.is_empty())) {
        return Err(anyhow!("nothing to plot in {}", path_without_ext.display()));
    }
    let rows = cells.len().div_ceil(columns) as u32;
    let size = (400 * columns as u32, 240 * rows + 60);
    render(path_without_ext, size, &LineGrid { title, x_label, cells, columns })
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
        let body = root.titled(self.title, (FONT, title_size(self.title, root.dim_in_pixel().0)))?;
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
                Circle::new((x, y), r, QUALITATIVE[0].mix(0.6).filled())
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

/// The runs of drawable points of a series: (x, y) with y → log10 y on a log axis, split where a point cannot be
/// drawn (not finite, or not positive on a log axis).
fn drawable_runs(s: &Series, log_y: bool) -> Vec<Vec<(f64, f64)>> {
    let mut runs = vec![Vec::new()];
    for (&x, &y) in s.x.iter().zip(&s.y) {
        let y = if log_y {
            if y > 0.0 {
                y.log10()
            } else {
                f64::NAN
            }
        } else {
            y
        };
        if x.is_finite() && y.is_finite() {
            runs.last_mut().expect("never empty").push((x, y));
        } else if !runs.last().expect("never empty").is_empty() {
            runs.push(Vec::new());
        }
    }
    runs.retain(|r| !r.is_empty());
    runs
}

/// One panel in `area`: its chart, named x axis if `x_label` is given, and with `legend_width` > 0 its legend in a
/// column of that width on the right.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    x_label: Option<&str>,
    legend_width: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (plot_area, legend_area) = area.split_horizontally(area.dim_in_pixel().0.saturating_sub(legend_width));
    let runs: Vec<Vec<Vec<(f64, f64)>>> = panel.series.iter().map(|s| drawable_runs(s, panel.log_y)).collect();
    let points = || runs.iter().flatten().flatten();
    let xr = range(points().map(|p| p.0), 0.0);
    let yr = range(points().map(|p| p.1), 0.08);
    let mut builder = ChartBuilder::on(&plot_area);
    builder.margin(12).x_label_area_size(if x_label.is_some() { 45 } else { 28 }).y_label_area_size(75);
    if let Some(caption) = &panel.caption {
        let width = plot_area.dim_in_pixel().0;
        builder.caption(caption, (FONT, title_size(caption, width).min(17)));
    }
    let x_span = xr.end - xr.start;
    let mut chart = builder.build_cartesian_2d(xr, yr)?;
    let log_label = |v: &f64| format!("{:.0e}", 10f64.powf(*v));
    let integer_label = |v: &f64| format!("{v:.0}");
    // Counts (beats, say) are labelled as whole numbers, one label each while they are few.
    let integer_x = points().all(|p| p.0.fract() == 0.0);
    // About one y label per 40 px, so that small panels are not crowded.
    let y_labels = (plot_area.dim_in_pixel().1 / 40).clamp(4, 10) as usize;
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(panel.y_label.as_str())
        .y_labels(y_labels)
        .axis_desc_style((FONT, 17))
        .label_style((FONT, 14))
        .light_line_style(RGBColor(235, 235, 235));
    if let Some(x_label) = x_label {
        mesh.x_desc(x_label);
    }
    if integer_x && x_span <= 20.0 {
        mesh.x_labels(x_span as usize + 1).x_label_formatter(&integer_label);
    }
    if panel.log_y {
        mesh.y_label_formatter(&log_label);
    }
    mesh.draw()?;
    for (i, (s, runs)) in panel.series.iter().zip(&runs).enumerate() {
        let color = series_color(s.color.unwrap_or(i));
        for run in runs {
            chart.draw_series(LineSeries::new(run.iter().copied(), color.stroke_width(2)))?;
            if s.markers {
                chart.draw_series(run.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
            }
        }
    }
    if legend_width > 0 && panel.series.len() >= 2 {
        let style = TextStyle::from((FONT, LEGEND_SIZE).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
        for (i, s) in panel.series.iter().enumerate() {
            let color = series_color(s.color.unwrap_or(i));
            let y = (24 + LEGEND_ROW * i as u32) as i32;
            let (x0, x1) = (LEGEND_GAP as i32, (LEGEND_GAP + LEGEND_SAMPLE) as i32);
            // A single marked point is shown by its marker alone.
            if !(s.markers && s.x.len() <= 1) {
                legend_area.draw(&PathElement::new(vec![(x0, y), (x1, y)], color.stroke_width(3)))?;
            }
            if s.markers {
                legend_area.draw(&Circle::new(((x0 + x1) / 2, y), 4, color.filled()))?;
            }
            legend_area.draw(&Text::new(s.label.clone(), (x1 + LEGEND_GAP as i32, y), style.clone()))?;
        }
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
            let color = series_color(k);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_palette_never_repeats_and_stays_visible_on_white() {
        let colors: Vec<RGBColor> = (0..500).map(series_color).collect();
        for (i, a) in colors.iter().enumerate() {
            for b in &colors[..i] {
                assert_ne!((a.0, a.1, a.2), (b.0, b.1, b.2), "colour {i} repeats");
            }
            // Not too pale to see on the white background.
            let luma = 0.299 * a.0 as f64 + 0.587 * a.1 as f64 + 0.114 * a.2 as f64;
            assert!(luma < 215.0, "colour {i} {a:?} is too pale (luma {luma:.0})");
        }
    }

    #[test]
    fn titles_shrink_to_fit() {
        register_font().unwrap();
        let long = "a very long title that would be clipped at the right edge of a narrow figure, twice over";
        let s = title_size(long, 600);
        assert!(s < TITLE_SIZE && text_width(long, s) + 24 <= 600, "size {s}, width {}", text_width(long, s));
        assert_eq!(title_size("short", 600), TITLE_SIZE);
    }

    #[test]
    fn log_axes_drop_what_they_cannot_draw_and_split_the_line_there() {
        let s = Series::line("c", vec![1.0, 2.0, 3.0, 4.0, 5.0], vec![f64::INFINITY, 0.1, 0.0, 0.01, 1e-3]);
        let runs = drawable_runs(&s, true);
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0], vec![(2.0, -1.0)]);
        assert_eq!(runs[1].len(), 2);
        assert!((runs[1][1].1 + 3.0).abs() < 1e-12);
    }

    /// The PNG is anti-aliased: a diagonal line leaves many pixels part way between its colour and the white
    /// background (an aliased line leaves almost none).
    #[test]
    fn the_png_is_anti_aliased() {
        let dir = tempfile::tempdir().unwrap();
        let x: Vec<f64> = (0..100).map(|k| k as f64).collect();
        let panel =
            Panel::new("y (unit)", vec![Series::line("diagonal", x.clone(), x.iter().map(|v| 0.7 * v).collect())]);
        let [png, svg] = line_plot(&dir.path().join("aa"), "anti-aliasing", "x (unit)", &[panel]).unwrap();
        assert!(std::fs::read_to_string(svg).unwrap().contains("<svg"));
        let pixmap = resvg::tiny_skia::Pixmap::load_png(&png).unwrap();
        let (w, h) = (pixmap.width() as usize, pixmap.height() as usize);
        assert_eq!((w, h), (WIDTH as usize, PANEL_HEIGHT as usize + 50));
        let blue = QUALITATIVE[0];
        // Pixels of the line's hue (blue clearly above red) that are neither the full colour nor white.
        let partial = pixmap
            .pixels()
            .iter()
            .filter(|p| {
                let (r, b) = (p.red() as i32, p.blue() as i32);
                b > r + 20 && (r - blue.0 as i32).abs() > 12 && r < 245
            })
            .count();
        assert!(partial > 200, "only {partial} partly covered pixels along the line");
    }
}
