//! Figures (PNG): the small plotting toolkit the run and sweep figures are drawn with.
//!
//! This file owns what every figure shares: the embedded font and text styles, [`PlotError`],
//! rendering into memory and writing the PNG, the title band, number formatting for ticks and
//! annotations, range and NaN handling, the min/max decimation of long curves, legends, axes
//! and the stacked time-series panels. The figures themselves live beside it: `run.rs` draws a
//! single run's log (errors, torques, poses, the force-level comparison), `sweep.rs` and
//! `heatmap.rs` a parameter sweep (line plot; heat map with facets, scales from
//! `colour_scale.rs`); all are re-exported here.
//!
//! Everything is drawn with `plotters` on its bitmap backend, with DejaVu Sans embedded in the
//! binary: the `ab_glyph` font path never consults system fonts, so a figure looks the same on
//! every machine and needs nothing installed.
//!
//! Each figure is rendered into memory first and written only once drawing has succeeded, so a
//! failure never leaves a half-drawn PNG behind. Non-finite samples are skipped (they break a
//! curve instead of poisoning its axis range); a figure with nothing finite to show is an error.

mod animation;
mod benchmark;
mod colour_scale;
mod heatmap;
mod leaderboard;
mod panels;
mod poses;
mod response;
mod run;
pub mod spatial;
mod spatial_poses;
mod spatial_response;
mod sweep;
pub mod views;

pub use animation::{ANIMATION_SIZE, AnimationScene, arm_animation, arm_animation_views};
pub use benchmark::benchmark_figure;
pub use colour_scale::Resolution;
pub use heatmap::{HeatCell, HeatFacet, HeatMap, MAX_FACETS, heatmap_figure};
pub use leaderboard::leaderboard_figure;
use panels::{Curve, Panel, draw_time_panels, draw_time_panels_zoomed};
pub use poses::{pose_moments, poses_figure};
pub use response::{ResponseSpec, response_figure};
pub use run::{
    controllers_figure, errors_figure, errors_figure_zoomed, force_levels_figure, torques_figure,
    torques_figure_zoomed,
};
pub use spatial_poses::{SPATIAL_POSES_SIZE, SpatialPoses, spatial_poses_figure};
pub use spatial_response::{SpatialResponseSpec, spatial_response_figure, spatial_response_height};
pub use sweep::{SweepMarks, sweep_line_figure};

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, ValueFormatter};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::register_font;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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
    /// The arguments are inconsistent (lengths that do not match, a run log without a channel
    /// every run records, not `.png`).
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
const KEY_GREY: RGBColor = RGBColor(70, 70, 70);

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

impl Fail {
    /// The [`PlotError`] for the figure at `path`.
    fn at(self, path: &Path) -> PlotError {
        let path = path.to_path_buf();
        match self {
            Fail::NoData => PlotError::NoData { path },
            Fail::Invalid(reason) => PlotError::InvalidInput { path, reason },
            Fail::Draw(reason) => PlotError::Draw { path, reason },
        }
    }
}

/// Registers the embedded font exactly once per process; later calls only report the outcome.
fn font_ready() -> bool {
    static READY: OnceLock<bool> = OnceLock::new();
    *READY.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok())
}

/// Draws `s` as `area.draw_text` would, but with every glyph at its pen position: plotters
/// 0.3.7's ab_glyph renderer draws each glyph from its ink box's left edge at the pen, dropping
/// the glyph's left side bearing (`px_bounds().min.x`), so a glyph with a large bearing (':',
/// '.', '1') lands on the one before it (the odd colon of "stable:" in leaderboard.png, issue
/// 21), and its vertical placement rounds toward zero (below). Each glyph is drawn on its own
/// at pen + bearing, the pen advanced by the font's
/// advances and kerning as plotters lays the string out, so alignment and width are unchanged.
fn draw_glyphs(
    area: &Area<'_>,
    s: &str,
    style: &TextStyle<'_>,
    (x, y): (i32, i32),
) -> Result<(), Fail> {
    use ab_glyph::{Font, FontRef, ScaleFont};
    let Ok(font) = FontRef::try_from_slice(FONT_BYTES) else {
        area.draw_text(s, style, (x, y))?;
        return Ok(());
    };
    let size = style.font.get_size() as f32;
    let font = font.as_scaled(size);
    let mut pens = Vec::with_capacity(s.len());
    let mut pen = 0f32;
    let mut prev = None;
    for c in s.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            pen += font.kern(p, id);
        }
        let bounds = font
            .outline_glyph(font.scaled_glyph(c))
            .map(|g| g.px_bounds().min);
        let bearing = bounds.map_or(0.0, |b| b.x);
        // plotters puts the ink top at `(size / 2 + min.y) as i32`, which truncates toward
        // zero: a glyph rising above size / 2 (digits, capitals) lands 1 px lower than one
        // that does not ('.', ':'), so "0.1" reads "0·1". Undo it: floor, not truncation.
        let dy = bounds.map_or(0, |b| {
            let top = size / 2.0 + b.y;
            top.floor() as i32 - top as i32
        });
        pens.push((c, pen + bearing, dy));
        pen += font.h_advance(id);
        prev = Some(id);
    }
    let start = match style.pos.h_pos {
        HPos::Left => x as f32,
        HPos::Center => x as f32 - pen / 2.0,
        HPos::Right => x as f32 - pen,
    };
    let one = style.pos(Pos::new(HPos::Left, style.pos.v_pos));
    let mut buf = [0u8; 4];
    for (c, at, dy) in pens {
        let glyph = c.encode_utf8(&mut buf);
        area.draw_text(glyph, &one, ((start + at).round() as i32, y + dy))?;
    }
    Ok(())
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
    let with_path = |f: Fail| f.at(path);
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
    // Encoded in memory and written through a fresh temporary renamed into place
    // (io::files): never drawn onto the final name, never through a link.
    let png = encode_png(&buf, (w, h)).map_err(|e| write_err(e.to_string()))?;
    crate::io::files::write_atomically(path, &png).map_err(|e| write_err(e.to_string()))?;
    Ok(())
}

/// An RGB buffer as PNG bytes (8-bit RGB; the compression and adaptive filter the `image`
/// crate's encoder uses).
fn encode_png(rgb: &[u8], (w, h): (u32, u32)) -> Result<Vec<u8>, png::EncodingError> {
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Default);
        enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut writer = enc.write_header()?;
        writer.write_image_data(rgb)?;
        writer.finish()?;
    }
    Ok(bytes)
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
    draw_glyphs(root, title, &style, (w as i32 / 2, 16))?;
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
    /// An open circle (a marker drawn as a ring).
    Ring(RGBColor),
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
            Swatch::Ring(c) => area.draw(&Circle::new((mid, y), 6, c.stroke_width(2)))?,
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

/// Piecewise-linear colour ramp through `stops` (fraction, RGB), `f` clamped to [0, 1].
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

#[cfg(test)]
mod test_support {
    //! What the figure tests of every file share.

    use std::path::{Path, PathBuf};

    /// A scratch directory per test (tests run in parallel); removed on drop unless
    /// `COSIM_KEEP_PLOTS` is set, so the pictures can be inspected by eye.
    pub(super) struct Scratch(PathBuf);

    impl Scratch {
        pub(super) fn new(name: &str) -> Scratch {
            let dir =
                std::env::temp_dir().join(format!("cosim-plot-{}-{name}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            Scratch(dir)
        }
        pub(super) fn file(&self, name: &str) -> PathBuf {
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
    pub(super) fn assert_png(path: &Path, (w, h): (u32, u32)) {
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
}

#[cfg(test)]
mod tests {
    use super::*;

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

#[cfg(test)]
mod glyph_tests {
    use super::*;

    /// The leftmost column with ink (any channel below 128) in a white RGB buffer `w` wide.
    fn first_ink_column(buf: &[u8], w: usize) -> Option<usize> {
        (0..w).find(|&x| {
            buf.chunks(3 * w)
                .any(|row| row[3 * x..3 * x + 3].iter().any(|&v| v < 128))
        })
    }

    /// The last row with ink in a white RGB buffer `w` wide.
    fn last_ink_row(buf: &[u8], w: usize) -> Option<usize> {
        buf.chunks(3 * w)
            .rposition(|row| row.iter().any(|&v| v < 128))
    }

    /// Renders `s` at (100, 20) in `size` px, by `draw_glyphs` if `fixed`; the buffer.
    fn render_text(s: &str, size: f64, fixed: bool) -> (Vec<u8>, usize) {
        assert!(font_ready());
        let (w, h) = (400usize, 160usize);
        let mut buf = vec![255u8; 3 * w * h];
        {
            let area =
                BitMapBackend::with_buffer(&mut buf, (w as u32, h as u32)).into_drawing_area();
            let style = text(size).pos(Pos::new(HPos::Left, VPos::Top));
            if fixed {
                assert!(draw_glyphs(&area, s, &style, (100, 20)).is_ok());
            } else {
                area.draw_text(s, &style, (100, 20)).unwrap();
            }
            area.present().unwrap();
        }
        (buf, w)
    }

    fn ink_of(s: &str, fixed: bool) -> usize {
        let (buf, w) = render_text(s, 100.0, fixed);
        first_ink_column(&buf, w).expect("ink")
    }

    #[test]
    fn glyphs_keep_their_left_side_bearing() {
        use ab_glyph::{Font, FontRef, ScaleFont};
        let font = FontRef::try_from_slice(FONT_BYTES).unwrap();
        let font = font.as_scaled(100.0);
        for c in ["1", ":"] {
            let ch = c.chars().next().unwrap();
            let bearing = font
                .outline_glyph(font.scaled_glyph(ch))
                .unwrap()
                .px_bounds()
                .min
                .x;
            // DejaVu Sans at 100 px: '1' 9 px, ':' 10 px of left side bearing (measured).
            assert!(bearing > 5.0, "{c}: {bearing}");
            // plotters 0.3.7 puts the ink at the pen (the bug draw_glyphs corrects) ...
            assert_eq!(ink_of(c, false), 100, "{c}");
            // ... draw_glyphs at pen + bearing, to the pixel (anti-aliased edges: ±1).
            let fixed = ink_of(c, true) as f32;
            assert!(
                (fixed - (100.0 + bearing)).abs() <= 1.0,
                "{c}: {fixed} vs {bearing}"
            );
        }
    }

    #[test]
    fn a_period_sits_on_the_baseline_of_the_digits() {
        // At 11 px (the leaderboard's legend) '0' and '.' both end on the baseline; plotters
        // alone draws the period a pixel higher ("0·1").
        let bottom = |s: &str, fixed: bool| {
            let (buf, w) = render_text(s, 11.0, fixed);
            last_ink_row(&buf, w).expect("ink")
        };
        assert_ne!(bottom("0", false), bottom(".", false));
        assert_eq!(bottom("0", true), bottom(".", true));
    }
}
