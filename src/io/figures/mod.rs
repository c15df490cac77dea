//! Figures (PNG) for co-simulation runs and parameter sweeps.
//!
//! Everything is drawn with `plotters` on its bitmap backend, with DejaVu Sans embedded in the
//! binary: the `ab_glyph` font path never consults system fonts, so a figure looks the same on
//! every machine and needs nothing installed.
//!
//! Each figure is rendered into memory first and written only once drawing has succeeded, so a
//! failure never leaves a half-drawn PNG behind. Non-finite samples are skipped (they break a
//! curve instead of poisoning its axis range); a figure with nothing finite to show is an error.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::register_font;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::record::TimeSeries;
use crate::record::channels::Q;

/// Why a figure could not be produced. Every variant carries the output path, and its `Display`
/// starts with that path.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Nothing plottable: no rows, no runs/poses/points, or no finite value at all.
    #[error("{}: no data to plot", .path.display())]
    NoData {
        /// The figure that was not written.
        path: PathBuf,
    },
    /// The arguments are inconsistent (lengths that do not match, no `t` column, not `.png`).
    #[error("{}: invalid input: {reason}", .path.display())]
    InvalidInput {
        /// The figure that was not written.
        path: PathBuf,
        /// What is wrong with the input.
        reason: String,
    },
    /// `plotters` failed while drawing (for instance the embedded font could not be loaded).
    #[error("{}: drawing failed: {reason}", .path.display())]
    Draw {
        /// The figure that was not written.
        path: PathBuf,
        /// The drawing error.
        reason: String,
    },
    /// The finished picture could not be written (missing directory, permissions, full disk).
    #[error("{}: cannot write the PNG: {reason}", .path.display())]
    Write {
        /// The figure that was not written.
        path: PathBuf,
        /// The I/O or encoder error.
        reason: String,
    },
}

impl PlotError {
    /// The output path the failed figure was meant for.
    pub fn path(&self) -> &Path {
        match self {
            PlotError::NoData { path }
            | PlotError::InvalidInput { path, .. }
            | PlotError::Draw { path, .. }
            | PlotError::Write { path, .. } => path,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Figure sizes (width, height) in pixels; stacked figures are taller so each panel keeps a
// readable height.

const ERRORS_SIZE: (u32, u32) = (1200, 900);
const TORQUES_SIZE: (u32, u32) = (1200, 1200);
const FORCE_LEVELS_SIZE: (u32, u32) = (1200, 1200);
const POSES_SIZE: (u32, u32) = (1200, 1000);
const SWEEP_SIZE: (u32, u32) = (1200, 800);
const HEATMAP_SIZE: (u32, u32) = (1200, 900);

const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");

const TITLE_PX: f64 = 26.0;
const CAPTION_PX: f64 = 19.0;
const DESC_PX: f64 = 17.0;
const LABEL_PX: f64 = 15.0;
const LEGEND_PX: f64 = 15.0;

/// Space reserved under the figure title.
const TITLE_BAND: u32 = 52;
/// Width of the y tick-label + axis-description band; shared by stacked panels so their time
/// axes line up exactly.
const Y_LABEL_AREA: u32 = 96;
const X_LABEL_AREA: u32 = 50;

/// Matplotlib's "tab10": distinct, colour-blind-tolerant and familiar from the paper's plots.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
const DIVERGED_RED: RGBColor = RGBColor(220, 20, 20);
const DIVERGED_GREY: RGBColor = RGBColor(64, 64, 64);
const HATCH_GREY: RGBColor = RGBColor(120, 120, 120);
const KEY_GREY: RGBColor = RGBColor(70, 70, 70);
const TIP_TRACE: RGBColor = RGBColor(230, 85, 13);
const TARGET_RED: RGBColor = RGBColor(200, 20, 20);

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type Chart<'a, 'b, X, Y> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<X, Y>>;

/// Internal failure, turned into a [`PlotError`] once the output path is attached.
enum Fail {
    NoData,
    Invalid(String),
    Draw(String),
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for Fail {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        Fail::Draw(e.to_string())
    }
}

/// Registers the embedded font exactly once per process; later calls only report the outcome.
fn font_ready() -> bool {
    static READY: OnceLock<bool> = OnceLock::new();
    *READY.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok())
}

fn text(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).color(&BLACK)
}

/// Renders `draw` into an in-memory RGB buffer and writes it to `path` only if it succeeded.
fn render(
    path: &Path,
    (w, h): (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> Result<(), Fail>,
) -> Result<(), PlotError> {
    let with_path = |f: Fail| match f {
        Fail::NoData => PlotError::NoData {
            path: path.to_path_buf(),
        },
        Fail::Invalid(reason) => PlotError::InvalidInput {
            path: path.to_path_buf(),
            reason,
        },
        Fail::Draw(reason) => PlotError::Draw {
            path: path.to_path_buf(),
            reason,
        },
    };
    let is_png = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        return Err(with_path(Fail::Invalid(
            "the output file name must end in .png".into(),
        )));
    }
    if !font_ready() {
        return Err(with_path(Fail::Draw(
            "the embedded DejaVu Sans font was rejected".into(),
        )));
    }
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| with_path(e.into()))?;
        draw(&root).map_err(with_path)?;
        root.present().map_err(|e| with_path(e.into()))?;
    }
    let write_err = |reason: String| PlotError::Write {
        path: path.to_path_buf(),
        reason,
    };
    // The image encoder's own message for a missing directory is a bare "No such file or
    // directory"; say which directory instead.
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(write_err(format!(
            "directory {} does not exist",
            dir.display()
        )));
    }
    let mut out = BitMapBackend::new(path, (w, h));
    out.blit_bitmap((0, 0), (w, h), &buf)
        .map_err(|e| write_err(e.to_string()))?;
    out.present().map_err(|e| write_err(e.to_string()))?;
    Ok(())
}

/// Draws the figure title and returns the area below it. Long titles are shrunk to fit rather
/// than clipped.
fn titled<'a>(root: &Area<'a>, title: &str) -> Result<Area<'a>, Fail> {
    let (w, _) = root.dim_in_pixel();
    let mut size = TITLE_PX;
    while size > 12.0 && root.estimate_text_size(title, &text(size))?.0 + 40 > w {
        size -= 1.0;
    }
    let style = text(size).pos(Pos::new(HPos::Center, VPos::Top));
    root.draw_text(title, &style, (w as i32 / 2, 16))?;
    Ok(root.split_vertically(TITLE_BAND).1)
}

// ---------------------------------------------------------------------------------------------
// Number formatting.

/// Tick label for `v` on an axis spanning `span`: enough decimals to tell neighbouring ticks
/// apart, trailing zeros dropped.
fn tick_label(v: f64, span: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let decimals = if span.is_finite() && span > 0.0 {
        (2.0 - span.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        3
    };
    // Snapping tiny values to zero avoids "-0" and 1e-17-style noise at the origin.
    let v = if span > 0.0 && v.abs() < span * 1e-9 {
        0.0
    } else {
        v
    };
    trim_zeros(format!("{v:.decimals$}"))
}

fn trim_zeros(s: String) -> String {
    if !s.contains('.') {
        return s;
    }
    let t = s.trim_end_matches('0').trim_end_matches('.');
    if t == "-0" { "0".into() } else { t.into() }
}

/// Scientific notation with up to three significant digits: `2.5e-4`, `1e6`.
fn sci(v: f64) -> String {
    let s = format!("{v:.2e}");
    match s.split_once('e') {
        Some((mantissa, exp)) => format!("{}e{}", trim_zeros(mantissa.to_string()), exp),
        None => s,
    }
}

/// Whether numbers of this magnitude read better in scientific notation.
fn wants_sci(magnitude: f64) -> bool {
    magnitude > 0.0 && !(1e-2..1e4).contains(&magnitude)
}

/// A value shown on its own (cell annotations, parameter ticks): three significant digits.
fn value_label(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if wants_sci(a) {
        sci(v)
    } else {
        let decimals = (2.0 - a.log10().floor()).max(0.0) as usize;
        trim_zeros(format!("{v:.decimals$}"))
    }
}

/// Tick label for a linear axis whose values may be huge or tiny.
fn axis_label(v: f64, span: f64, magnitude: f64) -> String {
    if wants_sci(magnitude) {
        if v.abs() < span * 1e-9 {
            "0".into()
        } else {
            sci(v)
        }
    } else {
        tick_label(v, span)
    }
}

/// SI prefix that brings `max_abs` into a readable range: the factor to multiply values by and
/// the prefix to put in front of the unit. Values from 0.1 to 10⁴ are left alone.
fn si_scale(max_abs: f64) -> (f64, &'static str) {
    if !(max_abs.is_finite() && max_abs > 0.0) || (0.1..1e4).contains(&max_abs) {
        return (1.0, "");
    }
    let exp3 = ((max_abs.log10() / 3.0).floor() as i32 * 3).clamp(-12, 9);
    let prefix = match exp3 {
        -12 => "p",
        -9 => "n",
        -6 => "µ",
        -3 => "m",
        3 => "k",
        6 => "M",
        9 => "G",
        _ => return (1.0, ""),
    };
    (10f64.powi(-exp3), prefix)
}

// ---------------------------------------------------------------------------------------------
// Ranges and data clean-up.

fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Widens `[lo, hi]` by `frac` of its span on each side; a degenerate range gets a span of its
/// own so the axis still has ticks.
fn padded((lo, hi): (f64, f64), frac: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 1e-12 * lo.abs().max(hi.abs()) && span > 0.0 {
        (lo - frac * span, hi + frac * span)
    } else {
        let d = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        (lo - d, hi + d)
    }
}

/// Splits a polyline at non-finite points so a NaN leaves a gap instead of a wild segment.
fn finite_runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut current = Vec::new();
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            current.push((x, y));
        } else if !current.is_empty() {
            runs.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        runs.push(current);
    }
    runs
}

/// Thins a long polyline to at most about four points per pixel column, keeping each column's
/// first, lowest, highest and last sample so peaks and oscillation envelopes survive.
fn decimate(seg: Vec<(f64, f64)>, (x0, x1): (f64, f64), columns: usize) -> Vec<(f64, f64)> {
    if seg.len() <= 4 * columns || columns == 0 || x1 <= x0 {
        return seg;
    }
    let column = |x: f64| ((x - x0) / (x1 - x0) * columns as f64).floor() as i64;
    let mut out = Vec::with_capacity(4 * columns + 4);
    let mut i = 0;
    while i < seg.len() {
        let c = column(seg[i].0);
        let (mut lo, mut hi, mut j) = (i, i, i);
        while j < seg.len() && column(seg[j].0) == c {
            if seg[j].1 < seg[lo].1 {
                lo = j;
            }
            if seg[j].1 > seg[hi].1 {
                hi = j;
            }
            j += 1;
        }
        let mut keep = [i, lo, hi, j - 1];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(seg[k]);
                last = k;
            }
        }
        i = j;
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Legends, drawn in a band to the right of each plot so they never hide data.

#[derive(Clone, Copy)]
enum Swatch {
    Line(RGBColor),
    Dashed(RGBColor),
    LineDot(RGBColor),
    Square(RGBColor),
    Cross(RGBColor),
    /// A heading line with no sample.
    Heading,
}

#[derive(Clone)]
struct Entry {
    label: String,
    swatch: Swatch,
}

impl Entry {
    fn new(label: impl Into<String>, swatch: Swatch) -> Entry {
        Entry {
            label: label.into(),
            swatch,
        }
    }
}

const LEGEND_ROW: i32 = 24;
const SWATCH_W: i32 = 36;

fn legend_width(area: &Area<'_>, entries: &[Entry]) -> Result<u32, Fail> {
    let mut w = 0;
    for e in entries {
        w = w.max(area.estimate_text_size(&e.label, &text(LEGEND_PX))?.0);
    }
    Ok((w + SWATCH_W as u32 + 50).clamp(150, 400))
}

/// Draws `entries` top-down starting `top` pixels below the top of `area`.
fn draw_legend(area: &Area<'_>, entries: &[Entry], top: i32) -> Result<(), Fail> {
    let x0 = 8;
    let x1 = x0 + SWATCH_W;
    for (i, e) in entries.iter().enumerate() {
        let y = top + 10 + i as i32 * LEGEND_ROW;
        let mid = (x0 + x1) / 2;
        match e.swatch {
            Swatch::Line(c) => {
                area.draw(&PathElement::new(vec![(x0, y), (x1, y)], c.stroke_width(2)))?;
            }
            Swatch::Dashed(c) => {
                let style = c.stroke_width(2);
                area.draw(&DashedPathElement::new(vec![(x0, y), (x1, y)], 9, 5, style))?;
            }
            Swatch::LineDot(c) => {
                area.draw(&PathElement::new(vec![(x0, y), (x1, y)], c.stroke_width(2)))?;
                area.draw(&Circle::new((mid, y), 4, c.filled()))?;
            }
            Swatch::Square(c) => area.draw(&Rectangle::new(
                [(mid - 5, y - 5), (mid + 5, y + 5)],
                c.filled(),
            ))?,
            Swatch::Cross(c) => area.draw(&Cross::new((mid, y), 6, c.stroke_width(3)))?,
            Swatch::Heading => {}
        }
        let tx = if matches!(e.swatch, Swatch::Heading) {
            x0
        } else {
            x1 + 10
        };
        // ab_glyph places glyphs a few pixels above the layout box plotters centres on.
        let style = text(LEGEND_PX).pos(Pos::new(HPos::Left, VPos::Center));
        area.draw_text(&e.label, &style, (tx, y + 3))?;
    }
    Ok(())
}

fn draw_hatched_box(
    area: &Area<'_>,
    (x0, y0): (i32, i32),
    (x1, y1): (i32, i32),
) -> Result<(), Fail> {
    area.draw(&Rectangle::new(
        [(x0, y0), (x1, y1)],
        DIVERGED_GREY.filled(),
    ))?;
    let (w, h) = (x1 - x0, y1 - y0);
    let mut c = 6;
    while c < w + h {
        let a = (x0 + c.min(w), y0 + (c - w).max(0));
        let b = (x0 + (c - h).max(0), y0 + c.min(h));
        area.draw(&PathElement::new(vec![a, b], HATCH_GREY.stroke_width(1)))?;
        c += 6;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Shared chart pieces.

fn chart_builder<'a, 'b>(
    area: &'a Area<'b>,
    caption: Option<&str>,
) -> ChartBuilder<'a, 'b, BitMapBackend<'b>> {
    let mut b = ChartBuilder::on(area);
    b.margin_top(8)
        .margin_bottom(6)
        .margin_left(10)
        .margin_right(24)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA);
    if let Some(c) = caption {
        b.caption(c, text(CAPTION_PX));
    }
    b
}

struct Axes<'f> {
    xlabel: &'f str,
    ylabel: &'f str,
    xfmt: &'f dyn Fn(&f64) -> String,
    yfmt: &'f dyn Fn(&f64) -> String,
    grid: bool,
}

fn draw_mesh<X, Y>(chart: &mut Chart<'_, '_, X, Y>, axes: &Axes<'_>) -> Result<(), Fail>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let grid = if axes.grid {
        BLACK.mix(0.12)
    } else {
        TRANSPARENT
    };
    chart
        .configure_mesh()
        .bold_line_style(grid)
        .light_line_style(TRANSPARENT)
        .axis_style(BLACK.mix(0.8))
        .label_style(text(LABEL_PX))
        .axis_desc_style(text(DESC_PX))
        .x_labels(10)
        .y_labels(9)
        .x_label_formatter(axes.xfmt)
        .y_label_formatter(axes.yfmt)
        .x_desc(axes.xlabel)
        .y_desc(axes.ylabel)
        .draw()?;
    Ok(())
}

/// Pixel rectangle of a chart's plotting area, in backend coordinates.
fn plot_pixels<X: Ranged, Y: Ranged>(chart: &Chart<'_, '_, X, Y>) -> (Range<i32>, Range<i32>) {
    chart.plotting_area().get_pixel_range()
}

/// An axis with caller-chosen ticks. plotters' own `WithKeyPoints` does the same but lacks the
/// value-formatter impl its mesh drawing requires, and its log axis ticks only whole decades.
struct FixedTicks<R> {
    inner: R,
    ticks: Vec<f64>,
}

impl<R: Ranged<ValueType = f64>> Ranged for FixedTicks<R> {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.inner.range()
    }
}

/// Log-axis ticks inside `[lo, hi]` (both > 0): 1-2-5 per decade over a few decades, whole
/// decades (thinned) over many, every integer mantissa inside a single decade.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (d0, d1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let decades = d1 - d0;
    let in_range = |mantissas: &[f64], stride: i32| -> Vec<f64> {
        (d0..=d1)
            .filter(|d| (d - d0) % stride == 0)
            .flat_map(|d| mantissas.iter().map(move |m| m * 10f64.powi(d)))
            .filter(|v| (lo..=hi).contains(v))
            .collect()
    };
    let ticks = match decades {
        ..=3 => in_range(&[1.0, 2.0, 5.0], 1),
        4..=8 => in_range(&[1.0], 1),
        _ => in_range(&[1.0], (decades + 7) / 8),
    };
    if ticks.len() >= 3 {
        ticks
    } else {
        in_range(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0], 1)
    }
}

// ---------------------------------------------------------------------------------------------
// Stacked time-series panels.

struct Curve {
    label: String,
    color: RGBColor,
    dashed: bool,
    points: Vec<(f64, f64)>,
}

struct Panel {
    caption: String,
    quantity: String,
    unit: &'static str,
    curves: Vec<Curve>,
    /// Overrides the legend built from the curves (used when colour and line style encode
    /// different things).
    legend: Option<Vec<Entry>>,
}

impl Panel {
    fn new(caption: &str, quantity: &str, unit: &'static str, curves: Vec<Curve>) -> Panel {
        Panel {
            caption: caption.into(),
            quantity: quantity.into(),
            unit,
            curves,
            legend: None,
        }
    }

    fn legend_entries(&self) -> Vec<Entry> {
        match &self.legend {
            Some(custom) => custom.clone(),
            None => self
                .curves
                .iter()
                .map(|c| {
                    let swatch = if c.dashed {
                        Swatch::Dashed(c.color)
                    } else {
                        Swatch::Line(c.color)
                    };
                    Entry::new(c.label.clone(), swatch)
                })
                .collect(),
        }
    }
}

/// Draws `panels` stacked top to bottom, sharing one time axis and one legend-band width so
/// their plotting areas line up.
fn draw_time_panels(area: &Area<'_>, panels: &[Panel], xlabel: &str) -> Result<(), Fail> {
    let all_points = || {
        panels
            .iter()
            .flat_map(|p| &p.curves)
            .flat_map(|c| &c.points)
    };
    let xs = all_points()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|p| p.0);
    let Some(xr) = finite_range(xs) else {
        return Err(Fail::NoData);
    };
    let xr = padded(xr, 0.0);
    let legends: Vec<Vec<Entry>> = panels.iter().map(Panel::legend_entries).collect();
    let mut band = 0;
    for l in &legends {
        band = band.max(legend_width(area, l)?);
    }
    let rows = area.split_evenly((panels.len(), 1));
    for ((row, panel), legend) in rows.iter().zip(panels).zip(&legends) {
        let (w, _) = row.dim_in_pixel();
        let (plot, side) = row.split_horizontally(w.saturating_sub(band));
        let top = draw_time_panel(&plot, panel, xr, xlabel)?;
        draw_legend(&side, legend, top - side.get_base_pixel().1)?;
    }
    Ok(())
}

/// Draws one panel and returns the backend y of its plotting area's top edge (for the legend).
fn draw_time_panel(
    area: &Area<'_>,
    panel: &Panel,
    xr: (f64, f64),
    xlabel: &str,
) -> Result<i32, Fail> {
    let ys = panel
        .curves
        .iter()
        .flat_map(|c| &c.points)
        .filter(|(x, _)| x.is_finite())
        .map(|p| p.1);
    let yr = finite_range(ys);
    let (scale, prefix) = yr.map_or((1.0, ""), |(lo, hi)| si_scale(lo.abs().max(hi.abs())));
    let (y0, y1) = yr.map_or((0.0, 1.0), |(lo, hi)| {
        padded((lo * scale, hi * scale), 0.06)
    });
    let ylabel = format!("{} ({}{})", panel.quantity, prefix, panel.unit);

    let mut chart =
        chart_builder(area, Some(&panel.caption)).build_cartesian_2d(xr.0..xr.1, y0..y1)?;
    let (xspan, yspan) = (xr.1 - xr.0, y1 - y0);
    let xfmt = move |v: &f64| tick_label(*v, xspan);
    // An empty panel's placeholder 0..1 axis would look like real values.
    let has_data = yr.is_some();
    let yfmt = move |v: &f64| {
        if has_data {
            tick_label(*v, yspan)
        } else {
            String::new()
        }
    };
    let axes = Axes {
        xlabel,
        ylabel: &ylabel,
        xfmt: &xfmt,
        yfmt: &yfmt,
        grid: true,
    };
    draw_mesh(&mut chart, &axes)?;
    let (px, _) = plot_pixels(&chart);

    if yr.is_none() {
        let style = text(DESC_PX)
            .color(&KEY_GREY)
            .pos(Pos::new(HPos::Center, VPos::Center));
        chart
            .plotting_area()
            .draw(&Text::new("no data", ((xr.0 + xr.1) / 2.0, 0.5), style))?;
    } else {
        if y0 < 0.0 && y1 > 0.0 {
            let zero = PathElement::new(
                vec![(xr.0, 0.0), (xr.1, 0.0)],
                BLACK.mix(0.45).stroke_width(1),
            );
            chart.draw_series(std::iter::once(zero))?;
        }
        let columns = (px.end - px.start).max(1) as usize;
        for c in &panel.curves {
            let style = c.color.stroke_width(2);
            for seg in finite_runs(&c.points) {
                let seg: Vec<(f64, f64)> = decimate(seg, xr, columns)
                    .into_iter()
                    .map(|(x, y)| (x, y * scale))
                    .collect();
                if c.dashed {
                    chart.draw_series(std::iter::once(DashedPathElement::new(seg, 9, 5, style)))?;
                } else {
                    chart.draw_series(std::iter::once(PathElement::new(seg, style)))?;
                }
            }
        }
    }
    Ok(plot_pixels(&chart).1.start)
}

// ---------------------------------------------------------------------------------------------
// Run-log helpers.

/// Number of joints: the width of the joint-angle channel.
fn joint_count(ts: &TimeSeries) -> usize {
    ts.count(&Q).unwrap_or(0)
}

fn time_column(ts: &TimeSeries) -> Result<Vec<f64>, Fail> {
    if ts.is_empty() {
        return Err(Fail::NoData);
    }
    ts.column("t")
        .ok_or_else(|| Fail::Invalid("the run log has no time column `t`".into()))
}

/// The curve of column `name` against `t`, or `None` if the log lacks that column.
fn column_curve(
    ts: &TimeSeries,
    t: &[f64],
    name: &str,
    label: &str,
    color: RGBColor,
    dashed: bool,
) -> Option<Curve> {
    let v = ts.column(name)?;
    Some(Curve {
        label: label.into(),
        color,
        dashed,
        points: t.iter().copied().zip(v).collect(),
    })
}

fn xy_curves(ts: &TimeSeries, t: &[f64], prefix: &str) -> Vec<Curve> {
    [
        ("x", "x component", PALETTE[0]),
        ("y", "y component", PALETTE[1]),
    ]
    .into_iter()
    .filter_map(|(axis, label, color)| {
        column_curve(ts, t, &format!("{prefix}_{axis}"), label, color, false)
    })
    .collect()
}

fn joint_curves(ts: &TimeSeries, t: &[f64], prefix: &str, n: usize) -> Vec<Curve> {
    (1..=n)
        .filter_map(|k| {
            let color = PALETTE[(k - 1) % PALETTE.len()];
            column_curve(
                ts,
                t,
                &format!("{prefix}{k}"),
                &format!("joint {k}"),
                color,
                false,
            )
        })
        .collect()
}

const E_CAPTION: &str = "tracking error e = x − x_imp";
const W_CAPTION: &str = "impedance error w";

// ---------------------------------------------------------------------------------------------
// Public figures.

/// Tracking error `e = x − x_imp` (m) and impedance error `w` (N) against time, in two stacked
/// panels (1200 × 900 px). Missing columns are skipped; a log with no rows is
/// [`PlotError::NoData`], one without a `t` column [`PlotError::InvalidInput`].
pub fn errors_figure(ts: &TimeSeries, title: &str, path: &Path) -> Result<(), PlotError> {
    render(path, ERRORS_SIZE, |root| {
        let t = time_column(ts)?;
        let panels = [
            Panel::new(E_CAPTION, "e", "m", xy_curves(ts, &t, "e")),
            Panel::new(W_CAPTION, "w", "N", xy_curves(ts, &t, "w")),
        ];
        let area = titled(root, title)?;
        draw_time_panels(&area, &panels, "t (s)")
    })
}

/// Task-space force `τx` (N), null-space torque `τn` (N m, one curve per joint) and joint torque
/// `τ` (N m) against time, in three stacked panels (1200 × 1200 px). The joint count is the
/// number of `q<k>` columns; missing columns are skipped.
pub fn torques_figure(ts: &TimeSeries, title: &str, path: &Path) -> Result<(), PlotError> {
    render(path, TORQUES_SIZE, |root| {
        let t = time_column(ts)?;
        let n = joint_count(ts);
        let panels = [
            Panel::new("task-space force τx", "τx", "N", xy_curves(ts, &t, "taux")),
            Panel::new(
                "null-space torque τn",
                "τn",
                "N m",
                joint_curves(ts, &t, "taun", n),
            ),
            Panel::new("joint torque τ", "τ", "N m", joint_curves(ts, &t, "tau", n)),
        ];
        let area = titled(root, title)?;
        draw_time_panels(&area, &panels, "t (s)")
    })
}

/// Force-level comparison (the paper's Figs. 6-7), 1200 × 1200 px: tracking error `e`,
/// impedance error `w` and tip displacement from the start `(x − x(0), y − y(0))`, one colour
/// per run, x components solid and y components dashed. `runs` pairs a legend label (e.g.
/// `"f = [20, 10] N"`) with its log.
pub fn force_levels_figure(
    runs: &[(String, &TimeSeries)],
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    render(path, FORCE_LEVELS_SIZE, |root| {
        if runs.is_empty() {
            return Err(Fail::NoData);
        }
        let mut e = Vec::new();
        let mut w = Vec::new();
        let mut d = Vec::new();
        for (i, (label, ts)) in runs.iter().enumerate() {
            if ts.is_empty() {
                continue;
            }
            let t = ts
                .column("t")
                .ok_or_else(|| Fail::Invalid(format!("run \"{label}\" has no time column `t`")))?;
            let color = PALETTE[i % PALETTE.len()];
            for (axis, dashed) in [("x", false), ("y", true)] {
                e.extend(column_curve(
                    ts,
                    &t,
                    &format!("e_{axis}"),
                    label,
                    color,
                    dashed,
                ));
                w.extend(column_curve(
                    ts,
                    &t,
                    &format!("w_{axis}"),
                    label,
                    color,
                    dashed,
                ));
                if let Some(p) = ts.column(axis) {
                    // The displacement is measured from the first usable sample, so a NaN in
                    // the very first row does not blank the whole curve.
                    let p0 = p
                        .iter()
                        .copied()
                        .find(|v| v.is_finite())
                        .unwrap_or(f64::NAN);
                    let points = t.iter().copied().zip(p.iter().map(|v| v - p0)).collect();
                    d.push(Curve {
                        label: label.clone(),
                        color,
                        dashed,
                        points,
                    });
                }
            }
        }
        let legend = |x_key: &str, y_key: &str| {
            let mut entries: Vec<Entry> = runs
                .iter()
                .enumerate()
                .map(|(i, (label, _))| {
                    Entry::new(label.clone(), Swatch::Line(PALETTE[i % PALETTE.len()]))
                })
                .collect();
            entries.push(Entry::new("", Swatch::Heading));
            entries.push(Entry::new(x_key, Swatch::Line(KEY_GREY)));
            entries.push(Entry::new(y_key, Swatch::Dashed(KEY_GREY)));
            Some(entries)
        };
        let mut pe = Panel::new(E_CAPTION, "e", "m", e);
        pe.legend = legend("e_x (solid)", "e_y (dashed)");
        let mut pw = Panel::new(W_CAPTION, "w", "N", w);
        pw.legend = legend("w_x (solid)", "w_y (dashed)");
        let mut pd = Panel::new("tip displacement from the start", "displacement", "m", d);
        pd.legend = legend("x − x(0) (solid)", "y − y(0) (dashed)");
        let area = titled(root, title)?;
        draw_time_panels(&area, &[pe, pw, pd], "t (s)")
    })
}

/// Light-to-dark blue ramp for pose times: early poses stay visible on white, late ones read as
/// "on top".
fn pose_color(f: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 3] = [
        (0.0, [170.0, 205.0, 235.0]),
        (0.5, [49.0, 130.0, 189.0]),
        (1.0, [8.0, 40.0, 100.0]),
    ];
    interpolate(&STOPS, f)
}

fn interpolate(stops: &[(f64, [f64; 3])], f: f64) -> RGBColor {
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let i = stops
        .iter()
        .rposition(|s| s.0 <= f)
        .unwrap_or(0)
        .min(stops.len() - 2);
    let (a, b) = (stops[i], stops[i + 1]);
    let u = ((f - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
    let c = |k: usize| (a.1[k] + u * (b.1[k] - a.1[k])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// Stroboscopic picture of the arm (1200 × 1000 px): each `(time s, points base → joints →
/// tip)` pose as a polyline with joint dots, coloured light (early) to dark (late), with the tip
/// trace and, if given, the target `x0` as a cross. Both axes are in metres at equal scale.
pub fn poses_figure(
    poses: &[(f64, Vec<[f64; 2]>)],
    target: Option<[f64; 2]>,
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    render(path, POSES_SIZE, |root| {
        let finite = |p: &[f64; 2]| p[0].is_finite() && p[1].is_finite();
        let target = target.filter(finite);
        let pts = || {
            poses
                .iter()
                .flat_map(|(_, pose)| pose.iter())
                .chain(target.iter())
                .filter(|p| finite(p))
        };
        let (Some(xr), Some(yr)) = (
            finite_range(pts().map(|p| p[0])),
            finite_range(pts().map(|p| p[1])),
        ) else {
            return Err(Fail::NoData);
        };

        // Colour by time where times are usable, else by order.
        let tr = finite_range(poses.iter().map(|p| p.0));
        let frac = |i: usize, t: f64| match tr {
            Some((lo, hi)) if hi > lo && t.is_finite() => (t - lo) / (hi - lo),
            _ if poses.len() > 1 => i as f64 / (poses.len() - 1) as f64,
            _ => 1.0,
        };
        let mut order: Vec<usize> = (0..poses.len()).collect();
        order.sort_by(|&a, &b| frac(a, poses[a].0).total_cmp(&frac(b, poses[b].0)));

        let mut legend = vec![Entry::new("pose at", Swatch::Heading)];
        let tspan = tr.map_or(0.0, |(lo, hi)| hi - lo);
        let samples: Vec<usize> = if poses.len() <= 6 {
            order.clone()
        } else {
            (0..5).map(|k| order[k * (order.len() - 1) / 4]).collect()
        };
        for &i in &samples {
            let t = poses[i].0;
            let label = if t.is_finite() {
                format!("t = {} s", tick_label(t, tspan.max(1e-9)))
            } else {
                format!("pose {}", i + 1)
            };
            legend.push(Entry::new(label, Swatch::LineDot(pose_color(frac(i, t)))));
        }
        legend.push(Entry::new("", Swatch::Heading));
        legend.push(Entry::new("base", Swatch::Square(BLACK)));
        legend.push(Entry::new("tip trace", Swatch::Line(TIP_TRACE)));
        if target.is_some() {
            legend.push(Entry::new("target x₀", Swatch::Cross(TARGET_RED)));
        }

        let area = titled(root, title)?;
        let band = legend_width(&area, &legend)?;
        let (w, _) = area.dim_in_pixel();
        let (plot, side) = area.split_horizontally(w.saturating_sub(band));

        // Equal aspect: find the plotting area's pixel size with a throw-away chart (building
        // one draws nothing without a caption), then widen the shorter data span to match.
        let (pw, ph) = {
            let probe = chart_builder(&plot, None).build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
            let (px, py) = plot_pixels(&probe);
            (
                (px.end - px.start).max(1) as f64,
                (py.end - py.start).max(1) as f64,
            )
        };
        let (xr, yr) = (padded(xr, 0.08), padded(yr, 0.08));
        let m_per_px = ((xr.1 - xr.0) / pw).max((yr.1 - yr.0) / ph);
        let (cx, cy) = ((xr.0 + xr.1) / 2.0, (yr.0 + yr.1) / 2.0);
        let (hx, hy) = (m_per_px * pw / 2.0, m_per_px * ph / 2.0);
        let (x0, x1, y0, y1) = (cx - hx, cx + hx, cy - hy, cy + hy);

        let mut chart = chart_builder(&plot, None).build_cartesian_2d(x0..x1, y0..y1)?;
        let (xspan, yspan) = (x1 - x0, y1 - y0);
        let xfmt = move |v: &f64| tick_label(*v, xspan);
        let yfmt = move |v: &f64| tick_label(*v, yspan);
        let axes = Axes {
            xlabel: "x (m)",
            ylabel: "y (m)",
            xfmt: &xfmt,
            yfmt: &yfmt,
            grid: true,
        };
        draw_mesh(&mut chart, &axes)?;

        for &i in &order {
            let (t, pose) = &poses[i];
            let color = pose_color(frac(i, *t));
            let line: Vec<(f64, f64)> = pose.iter().map(|p| (p[0], p[1])).collect();
            for seg in finite_runs(&line) {
                chart.draw_series(std::iter::once(PathElement::new(
                    seg,
                    color.stroke_width(2),
                )))?;
            }
            let dots = pose
                .iter()
                .skip(1)
                .filter(|p| finite(p))
                .map(|p| Circle::new((p[0], p[1]), 4, color.filled()));
            chart.draw_series(dots)?;
        }
        let tips: Vec<(f64, f64)> = order
            .iter()
            .filter_map(|&i| poses[i].1.last())
            .map(|p| (p[0], p[1]))
            .collect();
        for seg in finite_runs(&tips) {
            chart.draw_series(std::iter::once(PathElement::new(
                seg,
                TIP_TRACE.stroke_width(2),
            )))?;
        }
        if let Some(base) = order
            .iter()
            .filter_map(|&i| poses[i].1.first())
            .find(|p| finite(p))
        {
            let (bx, by) = chart.backend_coord(&(base[0], base[1]));
            root.draw(&Rectangle::new(
                [(bx - 6, by - 6), (bx + 6, by + 6)],
                BLACK.filled(),
            ))?;
        }
        if let Some(x0) = target {
            chart.draw_series(std::iter::once(Cross::new(
                (x0[0], x0[1]),
                9,
                TARGET_RED.stroke_width(3),
            )))?;
        }
        let top = plot_pixels(&chart).1.start;
        draw_legend(&side, &legend, top - side.get_base_pixel().1)
    })
}

/// One sweep series split into what gets drawn: finite points (line runs) and diverged x's.
struct SweepSeries<'s> {
    label: &'s str,
    color: RGBColor,
    runs: Vec<Vec<(f64, f64)>>,
    diverged: Vec<f64>,
}

fn draw_sweep<Y: Ranged<ValueType = f64>>(
    chart: &mut Chart<'_, '_, RangedCoordf64, Y>,
    series: &[SweepSeries<'_>],
    x_mark_y: f64,
) -> Result<(), Fail> {
    for s in series {
        for run in &s.runs {
            if run.len() > 1 {
                chart.draw_series(std::iter::once(PathElement::new(
                    run.clone(),
                    s.color.stroke_width(2),
                )))?;
            }
            chart.draw_series(run.iter().map(|&p| Circle::new(p, 4, s.color.filled())))?;
        }
    }
    for s in series {
        chart.draw_series(
            s.diverged
                .iter()
                .map(|&x| Cross::new((x, x_mark_y), 8, DIVERGED_RED.stroke_width(3))),
        )?;
    }
    Ok(())
}

/// Line plot of metrics against one varied parameter (1200 × 800 px). Each series pairs a
/// legend label with one value per `x`; `None` (or a non-finite value) is a diverged case,
/// marked with a red X along the top of the plot and left as a gap in the line. With `log_y`
/// the y axis is logarithmic unless some finite value is ≤ 0, in which case it stays linear.
pub fn sweep_line_figure(
    x: &[f64],
    series: &[(String, Vec<Option<f64>>)],
    xlabel: &str,
    ylabel: &str,
    title: &str,
    path: &Path,
    log_y: bool,
) -> Result<(), PlotError> {
    render(path, SWEEP_SIZE, |root| {
        if x.is_empty() || series.is_empty() {
            return Err(Fail::NoData);
        }
        if let Some((label, v)) = series.iter().find(|(_, v)| v.len() != x.len()) {
            return Err(Fail::Invalid(format!(
                "series \"{label}\" has {} values for {} x values",
                v.len(),
                x.len()
            )));
        }
        // Lines follow the parameter order even if the caller's x is not sorted.
        let mut idx: Vec<usize> = (0..x.len()).filter(|&i| x[i].is_finite()).collect();
        idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
        let prepared: Vec<SweepSeries<'_>> = series
            .iter()
            .enumerate()
            .map(|(k, (label, values))| {
                let mut s = SweepSeries {
                    label,
                    color: PALETTE[k % PALETTE.len()],
                    runs: vec![Vec::new()],
                    diverged: Vec::new(),
                };
                for &i in &idx {
                    match values[i].filter(|v| v.is_finite()) {
                        Some(v) => s
                            .runs
                            .last_mut()
                            .expect("runs starts non-empty")
                            .push((x[i], v)),
                        None => {
                            s.diverged.push(x[i]);
                            s.runs.push(Vec::new());
                        }
                    }
                }
                s.runs.retain(|r| !r.is_empty());
                s
            })
            .collect();
        let values = || prepared.iter().flat_map(|s| &s.runs).flatten().map(|p| p.1);
        let any_diverged = prepared.iter().any(|s| !s.diverged.is_empty());
        let yr = finite_range(values());
        if yr.is_none() && !any_diverged {
            return Err(Fail::NoData);
        }
        let use_log = log_y && yr.is_some() && values().all(|v| v > 0.0);
        let xr = padded(
            finite_range(idx.iter().map(|&i| x[i])).ok_or(Fail::NoData)?,
            0.05,
        );
        let xspan = xr.1 - xr.0;
        let xmag = xr.0.abs().max(xr.1.abs());
        let xfmt = move |v: &f64| axis_label(*v, xspan, xmag);

        let mut legend: Vec<Entry> = prepared
            .iter()
            .map(|s| Entry::new(s.label, Swatch::LineDot(s.color)))
            .collect();
        if any_diverged {
            legend.push(Entry::new("diverged", Swatch::Cross(DIVERGED_RED)));
        }
        let area = titled(root, title)?;
        let band = legend_width(&area, &legend)?;
        let (w, _) = area.dim_in_pixel();
        let (plot, side) = area.split_horizontally(w.saturating_sub(band));

        let top = if use_log {
            let (lo, hi) = yr.expect("use_log implies finite values");
            let ratio = if hi > lo { hi / lo } else { 4.0 };
            // Extra headroom on top keeps the diverged marks clear of the data.
            let (y0, y1) = (
                lo / ratio.powf(0.06),
                hi * ratio.powf(if any_diverged { 0.16 } else { 0.06 }),
            );
            let yaxis = FixedTicks {
                inner: LogCoord::from((y0..y1).log_scale()),
                ticks: log_ticks(y0, y1),
            };
            let mut chart = chart_builder(&plot, None).build_cartesian_2d(xr.0..xr.1, yaxis)?;
            // One notation for the whole axis: mixing "0.01" with "5e-3" reads as a unit change.
            let all_sci = wants_sci(y0) || wants_sci(y1);
            let yfmt = move |v: &f64| if all_sci { sci(*v) } else { value_label(*v) };
            draw_mesh(
                &mut chart,
                &Axes {
                    xlabel,
                    ylabel,
                    xfmt: &xfmt,
                    yfmt: &yfmt,
                    grid: true,
                },
            )?;
            draw_sweep(&mut chart, &prepared, y1 / (y1 / y0).powf(0.04))?;
            plot_pixels(&chart).1.start
        } else {
            let (lo, hi) = yr.unwrap_or((0.0, 1.0));
            let (y0, mut y1) = padded((lo, hi), 0.06);
            if any_diverged {
                y1 += 0.1 * (y1 - y0);
            }
            let mut chart = chart_builder(&plot, None).build_cartesian_2d(xr.0..xr.1, y0..y1)?;
            let (yspan, ymag) = (y1 - y0, y0.abs().max(y1.abs()));
            let yfmt = move |v: &f64| axis_label(*v, yspan, ymag);
            draw_mesh(
                &mut chart,
                &Axes {
                    xlabel,
                    ylabel,
                    xfmt: &xfmt,
                    yfmt: &yfmt,
                    grid: true,
                },
            )?;
            draw_sweep(&mut chart, &prepared, y1 - 0.04 * yspan)?;
            plot_pixels(&chart).1.start
        };
        draw_legend(&side, &legend, top - side.get_base_pixel().1)
    })
}

/// Viridis (matplotlib), sampled at nine points: perceptually uniform and still ordered in
/// grey-scale print.
fn viridis(f: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 9] = [
        (0.000, [68.0, 1.0, 84.0]),
        (0.125, [71.0, 44.0, 122.0]),
        (0.250, [59.0, 81.0, 139.0]),
        (0.375, [44.0, 113.0, 142.0]),
        (0.500, [33.0, 144.0, 141.0]),
        (0.625, [39.0, 173.0, 129.0]),
        (0.750, [92.0, 200.0, 99.0]),
        (0.875, [170.0, 220.0, 50.0]),
        (1.000, [253.0, 231.0, 37.0]),
    ];
    interpolate(&STOPS, f)
}

/// Ticks at 1-2-5 multiples of a power of ten, at most about `max_n` of them inside `[lo, hi]`.
fn nice_ticks(lo: f64, hi: f64, max_n: usize) -> Vec<f64> {
    let span = hi - lo;
    if !span.is_finite() || span <= 0.0 {
        return vec![lo];
    }
    let raw = span / max_n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = mag
        * match raw / mag {
            m if m <= 1.0 => 1.0,
            m if m <= 2.0 => 2.0,
            m if m <= 5.0 => 5.0,
            _ => 10.0,
        };
    let first = (lo / step).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// Index ticks for a categorical heat-map axis: every cell when there are few, else a stride.
fn index_ticks(n: usize) -> Vec<f64> {
    let stride = n.div_ceil(12).max(1);
    (0..n).step_by(stride).map(|i| i as f64).collect()
}

/// Heat map of a metric over two varied parameters (1200 × 900 px): `values[iy][ix]` at
/// `(xs[ix], ys[iy])`, one equal-sized cell per grid point (the parameter grids need not be
/// uniform), a viridis colour bar labelled `zlabel`, each cell annotated with its value when the
/// grid is at most 12 × 12, and diverged cells (`None` or non-finite) dark grey and hatched.
#[allow(clippy::too_many_arguments)] // the signature mirrors the caller's sweep description
pub fn heatmap_figure(
    xs: &[f64],
    ys: &[f64],
    values: &[Vec<Option<f64>>],
    xlabel: &str,
    ylabel: &str,
    zlabel: &str,
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    render(path, HEATMAP_SIZE, |root| {
        if xs.is_empty() || ys.is_empty() {
            return Err(Fail::NoData);
        }
        if values.len() != ys.len() {
            return Err(Fail::Invalid(format!(
                "{} value rows for {} y values",
                values.len(),
                ys.len()
            )));
        }
        if let Some((iy, row)) = values.iter().enumerate().find(|(_, r)| r.len() != xs.len()) {
            return Err(Fail::Invalid(format!(
                "value row {iy} has {} entries for {} x values",
                row.len(),
                xs.len()
            )));
        }
        let (nx, ny) = (xs.len(), ys.len());
        let cell = |ix: usize, iy: usize| values[iy][ix].filter(|v| v.is_finite());
        let zr = finite_range(values.iter().flatten().filter_map(|v| *v));
        let any_diverged = values
            .iter()
            .flatten()
            .any(|v| !v.is_some_and(f64::is_finite));
        let (z0, z1) = match zr {
            Some((lo, hi)) if hi > lo => (lo, hi),
            Some(r) => padded(r, 0.0),
            None => (0.0, 1.0),
        };
        let zfrac = |z: f64| (z - z0) / (z1 - z0);

        let area = titled(root, title)?;
        let (w, _) = area.dim_in_pixel();
        let (plot, side) = area.split_horizontally(w.saturating_sub(240));

        let xfmt = |v: &f64| {
            xs.get(v.round().max(0.0) as usize)
                .map_or(String::new(), |x| value_label(*x))
        };
        let yfmt = |v: &f64| {
            ys.get(v.round().max(0.0) as usize)
                .map_or(String::new(), |y| value_label(*y))
        };
        let xr = FixedTicks {
            inner: RangedCoordf64::from(-0.5..nx as f64 - 0.5),
            ticks: index_ticks(nx),
        };
        let yr = FixedTicks {
            inner: RangedCoordf64::from(-0.5..ny as f64 - 0.5),
            ticks: index_ticks(ny),
        };
        let mut chart = chart_builder(&plot, None).build_cartesian_2d(xr, yr)?;
        draw_mesh(
            &mut chart,
            &Axes {
                xlabel,
                ylabel,
                xfmt: &xfmt,
                yfmt: &yfmt,
                grid: false,
            },
        )?;

        let (px, py) = plot_pixels(&chart);
        let cell_w = (px.end - px.start) as f64 / nx as f64;
        let cell_h = (py.end - py.start) as f64 / ny as f64;
        let annotate = nx <= 12 && ny <= 12;
        let outline = cell_w >= 6.0 && cell_h >= 6.0;
        for iy in 0..ny {
            for ix in 0..nx {
                let (cx, cy) = (ix as f64, iy as f64);
                let corners = [(cx - 0.5, cy - 0.5), (cx + 0.5, cy + 0.5)];
                let fill = cell(ix, iy).map_or(DIVERGED_GREY, |z| viridis(zfrac(z)));
                chart.draw_series(std::iter::once(Rectangle::new(corners, fill.filled())))?;
                if cell(ix, iy).is_none() {
                    // "/" hatching as lines x + y = c across the unit cell, clipped to it.
                    let hatch = (1..10).map(|k| {
                        let c = k as f64 * 0.2;
                        let a = (cx - 0.5 + c.min(1.0), cy - 0.5 + (c - 1.0).max(0.0));
                        let b = (cx - 0.5 + (c - 1.0).max(0.0), cy - 0.5 + c.min(1.0));
                        PathElement::new(vec![a, b], HATCH_GREY.stroke_width(1))
                    });
                    chart.draw_series(hatch)?;
                }
                if outline {
                    chart.draw_series(std::iter::once(Rectangle::new(
                        corners,
                        WHITE.stroke_width(1),
                    )))?;
                }
                if annotate {
                    let (label, color) = match cell(ix, iy) {
                        Some(z) => {
                            let c = viridis(zfrac(z));
                            let luma = 0.299 * c.0 as f64 + 0.587 * c.1 as f64 + 0.114 * c.2 as f64;
                            (value_label(z), if luma > 140.0 { BLACK } else { WHITE })
                        }
                        None => ("diverged".to_string(), WHITE),
                    };
                    let mut size = 16.0;
                    while size > 9.0 {
                        let (tw, th) = plot.estimate_text_size(&label, &text(size))?;
                        if (tw as f64) < cell_w - 6.0 && (th as f64) < cell_h - 4.0 {
                            break;
                        }
                        size -= 1.0;
                    }
                    let (tw, _) = plot.estimate_text_size(&label, &text(size))?;
                    if (tw as f64) < cell_w - 4.0 {
                        let (bx, by) = chart.backend_coord(&(cx, cy));
                        let style = text(size)
                            .color(&color)
                            .pos(Pos::new(HPos::Center, VPos::Center));
                        root.draw_text(&label, &style, (bx, by + (size * 0.18) as i32))?;
                    }
                }
            }
        }

        // Colour bar: a strip of one-pixel rectangles aligned with the plotting area.
        let base = side.get_base_pixel();
        let (top, bottom) = (py.start - base.1, py.end - base.1);
        let (sx0, sx1) = (16, 46);
        for y in top..bottom {
            let f = 1.0 - (y - top) as f64 / (bottom - top - 1).max(1) as f64;
            side.draw(&Rectangle::new(
                [(sx0, y), (sx1, y + 1)],
                viridis(f).filled(),
            ))?;
        }
        side.draw(&Rectangle::new(
            [(sx0, top), (sx1, bottom)],
            BLACK.stroke_width(1),
        ))?;
        let (zspan, zmag) = (z1 - z0, z0.abs().max(z1.abs()));
        let mut label_w = 0;
        for z in nice_ticks(z0, z1, 8) {
            let y = bottom - 1 - (zfrac(z) * (bottom - top - 1) as f64).round() as i32;
            side.draw(&PathElement::new(
                vec![(sx1, y), (sx1 + 6, y)],
                BLACK.stroke_width(1),
            ))?;
            let label = axis_label(z, zspan, zmag);
            label_w = label_w.max(side.estimate_text_size(&label, &text(LABEL_PX))?.0 as i32);
            let style = text(LABEL_PX).pos(Pos::new(HPos::Left, VPos::Center));
            side.draw_text(&label, &style, (sx1 + 10, y + 3))?;
        }
        let zstyle = text(DESC_PX)
            .transform(FontTransform::Rotate270)
            .pos(Pos::new(HPos::Center, VPos::Center));
        side.draw_text(
            zlabel,
            &zstyle,
            (sx1 + 10 + label_w + 22, (top + bottom) / 2),
        )?;
        if any_diverged {
            let y = bottom + 26;
            draw_hatched_box(&side, (sx0, y - 9), (sx1, y + 9))?;
            let style = text(LEGEND_PX).pos(Pos::new(HPos::Left, VPos::Center));
            side.draw_text("diverged", &style, (sx1 + 10, y + 3))?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scratch directory per test (tests run in parallel); removed on drop unless
    /// `COSIM_KEEP_PLOTS` is set, so the pictures can be inspected by eye.
    struct Scratch(PathBuf);

    impl Scratch {
        fn new(name: &str) -> Scratch {
            let dir =
                std::env::temp_dir().join(format!("cosim-plot-{}-{name}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            Scratch(dir)
        }
        fn file(&self, name: &str) -> PathBuf {
            self.0.join(name)
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            if std::env::var_os("COSIM_KEEP_PLOTS").is_none() {
                let _ = std::fs::remove_dir_all(&self.0);
            }
        }
    }

    /// Asserts `path` is a PNG of the given size, reading the IHDR chunk directly.
    fn assert_png(path: &Path, (w, h): (u32, u32)) {
        let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(bytes.len() > 24, "{} is too short", path.display());
        assert_eq!(
            &bytes[..8],
            b"\x89PNG\r\n\x1a\n",
            "{} is not a PNG",
            path.display()
        );
        let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
        assert_eq!(
            (be(16), be(20)),
            (w, h),
            "{} has the wrong size",
            path.display()
        );
    }

    fn run_columns(n: usize) -> Vec<String> {
        let mut c = vec!["t".to_string()];
        let joint = |p: &'static str| (1..=n).map(move |k| format!("{p}{k}"));
        c.extend(joint("q"));
        c.extend(joint("qd"));
        for s in [
            "x", "y", "xd", "yd", "ximp_x", "ximp_y", "e_x", "e_y", "w_x", "w_y", "z_x", "z_y",
            "xi_x", "xi_y",
        ] {
            c.push(s.into());
        }
        c.extend((1..=n - 2).map(|k| format!("theta{k}")));
        c.extend(["taux_x".into(), "taux_y".into()]);
        c.extend(joint("taun"));
        c.extend(joint("tau"));
        for s in ["f_x", "f_y", "fo_x", "fo_y", "cond"] {
            c.push(s.into());
        }
        c
    }

    /// A plausible damped response to a tip force of size `gain`, with a NaN and an infinity
    /// planted in the error columns.
    fn synthetic_run(n: usize, rows: usize, gain: f64) -> TimeSeries {
        let columns = run_columns(n);
        let mut ts = TimeSeries::with_capacity(crate::record::Layout::from_names(&columns), rows);
        for i in 0..rows {
            let t = i as f64 * 0.002;
            let decay = (-3.0 * t).exp();
            let row: Vec<f64> = columns
                .iter()
                .map(|c| {
                    let k = c
                        .trim_start_matches(|ch: char| ch.is_ascii_alphabetic())
                        .parse::<f64>()
                        .unwrap_or(1.0);
                    match c.as_str() {
                        "t" => t,
                        "x" => 0.5 + 0.01 * gain * (1.0 - decay),
                        "y" => 0.3 - 0.005 * gain * (1.0 - decay),
                        "e_x" if i == 100 => f64::NAN,
                        "e_y" if i == 150 => f64::INFINITY,
                        "e_x" => 1e-4 * gain * decay * (12.0 * t).sin(),
                        "e_y" => -6e-5 * gain * decay * (9.0 * t).cos(),
                        "w_x" => 0.8 * gain * decay * (7.0 * t).sin(),
                        "w_y" => -0.5 * gain * decay * (5.0 * t).cos(),
                        "taux_x" => 20.0 * gain * (1.0 - decay),
                        "taux_y" => -10.0 * gain * (1.0 - decay),
                        "cond" => 3.0,
                        s if s.starts_with("taun") => 0.3 * k * decay * (4.0 * t + k).sin(),
                        s if s.starts_with("tau") => {
                            5.0 * gain / k * (1.0 - decay) + 0.2 * (3.0 * t * k).sin()
                        }
                        _ => (t + k).sin(),
                    }
                })
                .collect();
            ts.push(&row);
        }
        ts
    }

    #[test]
    fn errors_figure_writes_a_png_despite_nan() {
        let dir = Scratch::new("errors");
        let path = dir.file("errors.png");
        errors_figure(
            &synthetic_run(3, 1500, 1.0),
            "Tracking and impedance errors (n = 3)",
            &path,
        )
        .unwrap();
        assert_png(&path, ERRORS_SIZE);
    }

    #[test]
    fn torques_figure_writes_a_png() {
        let dir = Scratch::new("torques");
        let path = dir.file("torques.png");
        torques_figure(&synthetic_run(4, 1500, 1.0), "Torques (n = 4)", &path).unwrap();
        assert_png(&path, TORQUES_SIZE);
    }

    #[test]
    fn force_levels_figure_writes_a_png() {
        let dir = Scratch::new("levels");
        let path = dir.file("levels.png");
        let runs = [
            synthetic_run(3, 1500, 0.5),
            synthetic_run(3, 1500, 1.0),
            synthetic_run(3, 1500, 2.0),
        ];
        let labelled: Vec<(String, &TimeSeries)> =
            ["f = [10, 5] N", "f = [20, 10] N", "f = [40, 20] N"]
                .iter()
                .map(|s| s.to_string())
                .zip(runs.iter())
                .collect();
        force_levels_figure(&labelled, "Force levels", &path).unwrap();
        assert_png(&path, FORCE_LEVELS_SIZE);
        assert!(matches!(
            force_levels_figure(&[], "x", &path),
            Err(PlotError::NoData { .. })
        ));
    }

    #[test]
    fn poses_figure_writes_a_png() {
        let dir = Scratch::new("poses");
        let path = dir.file("poses.png");
        let poses: Vec<(f64, Vec<[f64; 2]>)> = (0..8)
            .map(|k| {
                let t = k as f64 * 0.25;
                let a = [0.6 + 0.1 * t, -0.9 + 0.05 * t, 0.7 - 0.08 * t];
                let mut p = vec![[0.0, 0.0]];
                let mut ang = 0.0;
                for (j, ai) in a.iter().enumerate() {
                    ang += ai;
                    let last = p[j];
                    p.push([last[0] + 0.4 * f64::cos(ang), last[1] + 0.4 * f64::sin(ang)]);
                }
                if k == 3 {
                    p[2] = [f64::NAN, 0.0];
                }
                (t, p)
            })
            .collect();
        poses_figure(&poses, Some([0.8, 0.5]), "Arm poses", &path).unwrap();
        assert_png(&path, POSES_SIZE);
    }

    #[test]
    fn sweep_line_figure_marks_diverged_cases() {
        let dir = Scratch::new("sweep");
        let x = [0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0];
        let series = vec![
            (
                "RMS |e|".to_string(),
                vec![
                    Some(3e-3),
                    Some(1.5e-3),
                    Some(8e-4),
                    Some(f64::NAN),
                    Some(2e-4),
                    None,
                    None,
                ],
            ),
            (
                "max |e|".to_string(),
                vec![
                    Some(9e-3),
                    Some(5e-3),
                    Some(2.1e-3),
                    Some(1e-3),
                    Some(7e-4),
                    Some(5e-4),
                    None,
                ],
            ),
        ];
        let lin = dir.file("sweep_lin.png");
        sweep_line_figure(
            &x,
            &series,
            "stiffness scale k (-)",
            "error (m)",
            "Error vs stiffness",
            &lin,
            false,
        )
        .unwrap();
        assert_png(&lin, SWEEP_SIZE);
        let log = dir.file("sweep_log.png");
        sweep_line_figure(
            &x,
            &series,
            "stiffness scale k (-)",
            "error (m)",
            "Error vs stiffness (log)",
            &log,
            true,
        )
        .unwrap();
        assert_png(&log, SWEEP_SIZE);
        let fallback = dir.file("sweep_fallback.png");
        let signed = vec![(
            "bias".to_string(),
            vec![
                Some(-1.0),
                Some(0.5),
                None,
                Some(2.0),
                Some(1.0),
                Some(0.0),
                Some(3.0),
            ],
        )];
        sweep_line_figure(
            &x,
            &signed,
            "k (-)",
            "bias (N)",
            "Signed metric, log requested",
            &fallback,
            true,
        )
        .unwrap();
        assert_png(&fallback, SWEEP_SIZE);
        let bad = vec![("short".to_string(), vec![Some(1.0)])];
        let err = sweep_line_figure(&x, &bad, "k", "m", "t", &fallback, false).unwrap_err();
        assert!(matches!(err, PlotError::InvalidInput { .. }), "{err}");
    }

    #[test]
    fn heatmap_figure_writes_small_and_large_grids() {
        let dir = Scratch::new("heatmap");
        let xs = [1.0, 2.0, 5.0, 10.0, 20.0];
        let ys = [0.1, 0.2, 0.5, 1.0];
        let values: Vec<Vec<Option<f64>>> = ys
            .iter()
            .map(|&y| {
                xs.iter()
                    .map(|&x| {
                        if x * y > 9.0 {
                            None
                        } else {
                            Some(1e-3 * x / (1.0 + y))
                        }
                    })
                    .collect()
            })
            .collect();
        let small = dir.file("heat_small.png");
        heatmap_figure(
            &xs,
            &ys,
            &values,
            "stiffness K (N/m)",
            "damping ratio ζ (-)",
            "RMS error (m)",
            "RMS error over K and ζ",
            &small,
        )
        .unwrap();
        assert_png(&small, HEATMAP_SIZE);

        let xs: Vec<f64> = (0..20).map(|i| 100.0 * (i + 1) as f64).collect();
        let ys: Vec<f64> = (0..15).map(|i| 0.05 * (i + 1) as f64).collect();
        let values: Vec<Vec<Option<f64>>> = ys
            .iter()
            .map(|&y| {
                xs.iter()
                    .map(|&x| {
                        if y > 0.6 && x > 1500.0 {
                            None
                        } else if x == 300.0 {
                            Some(f64::NAN)
                        } else {
                            Some((x / 100.0).sin() * y)
                        }
                    })
                    .collect()
            })
            .collect();
        let large = dir.file("heat_large.png");
        heatmap_figure(
            &xs,
            &ys,
            &values,
            "K (N/m)",
            "ζ (-)",
            "metric (N)",
            "Large grid",
            &large,
        )
        .unwrap();
        assert_png(&large, HEATMAP_SIZE);

        let err = heatmap_figure(&xs, &ys, &values[1..], "x", "y", "z", "t", &large).unwrap_err();
        assert!(matches!(err, PlotError::InvalidInput { .. }), "{err}");
    }

    #[test]
    fn long_logs_render() {
        let dir = Scratch::new("long");
        let path = dir.file("long.png");
        errors_figure(&synthetic_run(3, 100_000, 1.0), "100 000 rows", &path).unwrap();
        assert_png(&path, ERRORS_SIZE);
    }

    #[test]
    fn empty_series_is_no_data() {
        let dir = Scratch::new("empty");
        let path = dir.file("empty.png");
        let ts = TimeSeries::with_capacity(crate::record::Layout::from_names(&run_columns(3)), 0);
        let err = errors_figure(&ts, "empty", &path).unwrap_err();
        assert!(matches!(err, PlotError::NoData { .. }));
        assert!(err.to_string().contains("no data to plot"), "{err}");
        assert!(err.to_string().contains("empty.png"), "{err}");
        assert!(!path.exists());
    }

    #[test]
    fn all_nan_series_is_no_data() {
        let dir = Scratch::new("allnan");
        let path = dir.file("nan.png");
        let mut ts = TimeSeries::with_capacity(
            crate::record::Layout::from_names(&["t".into(), "e_x".into()]),
            3,
        );
        for t in [0.0, 0.1, 0.2] {
            ts.push(&[t, f64::NAN]);
        }
        assert!(matches!(
            errors_figure(&ts, "nan", &path),
            Err(PlotError::NoData { .. })
        ));
    }

    #[test]
    fn missing_optional_columns_are_skipped() {
        let dir = Scratch::new("sparse");
        let path = dir.file("sparse.png");
        let mut ts = TimeSeries::with_capacity(
            crate::record::Layout::from_names(&[
                "t".into(),
                "e_x".into(),
                "q1".into(),
                "tau1".into(),
            ]),
            50,
        );
        for i in 0..50 {
            let t = i as f64 * 0.01;
            ts.push(&[t, 0.02 * t, 0.0, 3.0 * t]);
        }
        errors_figure(&ts, "Only e_x present", &path).unwrap();
        assert_png(&path, ERRORS_SIZE);
        let path = dir.file("sparse_torques.png");
        torques_figure(&ts, "Only τ1 present", &path).unwrap();
        assert_png(&path, TORQUES_SIZE);
    }

    #[test]
    fn missing_time_column_is_invalid() {
        let dir = Scratch::new("notime");
        let mut ts =
            TimeSeries::with_capacity(crate::record::Layout::from_names(&["e_x".into()]), 1);
        ts.push(&[1.0]);
        let err = errors_figure(&ts, "x", &dir.file("a.png")).unwrap_err();
        assert!(matches!(err, PlotError::InvalidInput { .. }), "{err}");
    }

    #[test]
    fn unwritable_path_names_the_path() {
        let dir = Scratch::new("nodir");
        let path = dir.file("does/not/exist/errors.png");
        let err = errors_figure(&synthetic_run(3, 100, 1.0), "x", &path).unwrap_err();
        assert!(matches!(err, PlotError::Write { .. }), "{err}");
        assert!(
            err.to_string().contains(&path.display().to_string()),
            "{err}"
        );
        assert_eq!(err.path(), path);
        let err =
            errors_figure(&synthetic_run(3, 100, 1.0), "x", &dir.file("errors.svg")).unwrap_err();
        assert!(matches!(err, PlotError::InvalidInput { .. }), "{err}");
    }

    #[test]
    fn formatting_helpers() {
        assert_eq!(tick_label(0.30000000000000004, 1.0), "0.3");
        assert_eq!(tick_label(-1e-20, 1.0), "0");
        assert_eq!(sci(2.5e-4), "2.5e-4");
        assert_eq!(value_label(1234.0), "1234");
        assert_eq!(value_label(0.01234), "0.0123");
        assert_eq!(si_scale(2e-4), (1e6, "µ"));
        assert_eq!(si_scale(0.05), (1e3, "m"));
        assert_eq!(si_scale(3.0), (1.0, ""));
        let ticks = nice_ticks(0.0, 1.0, 5);
        assert_eq!((ticks.len(), ticks[0], ticks[5]), (6, 0.0, 1.0));
        let thin = decimate(
            (0..10_000).map(|i| (i as f64, (i % 7) as f64)).collect(),
            (0.0, 9999.0),
            100,
        );
        assert!(thin.len() <= 400 && thin.iter().any(|p| p.1 == 6.0));
    }
}
