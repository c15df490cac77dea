//! Stacked time-series panels: curves against time in panels that share one time axis and one
//! legend band, so their plotting areas line up; optionally each panel beside a zoom on a time
//! window (the transient after a force edge), with its own y scale.

use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    Area, Axes, DESC_PX, Entry, Fail, KEY_GREY, Swatch, chart_builder, decimate, draw_legend,
    draw_mesh, finite_range, finite_runs, legend_width, padded, plot_pixels, si_scale, text,
    tick_label,
};

pub(super) struct Curve {
    pub(super) label: String,
    pub(super) color: RGBColor,
    pub(super) dashed: bool,
    pub(super) points: Vec<(f64, f64)>,
}

pub(super) struct Panel {
    pub(super) caption: String,
    pub(super) quantity: String,
    pub(super) unit: &'static str,
    pub(super) curves: Vec<Curve>,
    /// Overrides the legend built from the curves (used when colour and line style encode
    /// different things).
    pub(super) legend: Option<Vec<Entry>>,
    /// Time windows shaded behind the curves (s): when forces act.
    pub(super) shaded: Vec<(f64, f64)>,
    /// A y range shaded behind the curves (in the panel's unit): a tolerance band.
    pub(super) band: Option<(f64, f64)>,
    /// Vertical lines at these times (s), each labelled: the settle time.
    pub(super) marks: Vec<(f64, String)>,
}

impl Panel {
    pub(super) fn new(
        caption: &str,
        quantity: &str,
        unit: &'static str,
        curves: Vec<Curve>,
    ) -> Panel {
        Panel {
            caption: caption.into(),
            quantity: quantity.into(),
            unit,
            curves,
            legend: None,
            shaded: Vec::new(),
            band: None,
            marks: Vec::new(),
        }
    }

    /// Shades `windows` (s).
    pub(super) fn shade(mut self, windows: &[(f64, f64)]) -> Panel {
        self.shaded = windows.to_vec();
        self
    }

    /// Shades the y range `lo … hi`.
    pub(super) fn band(mut self, lo: f64, hi: f64) -> Panel {
        self.band = Some((lo, hi));
        self
    }

    /// A labelled vertical line at `t` (s).
    pub(super) fn mark(mut self, t: f64, label: String) -> Panel {
        self.marks.push((t, label));
        self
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
pub(super) fn draw_time_panels(
    area: &Area<'_>,
    panels: &[Panel],
    xlabel: &str,
) -> Result<(), Fail> {
    draw_time_panels_zoomed(area, panels, xlabel, None)
}

/// Share of a row's plotting width the zoom takes when there is one.
const ZOOM_SHARE: f64 = 0.38;

/// The part of `panel` inside `[a, b]` (and one point either side, so curves reach the edges),
/// captioned with the window.
fn zoomed(panel: &Panel, (a, b): (f64, f64)) -> Panel {
    let curves = panel
        .curves
        .iter()
        .map(|c| {
            let lo = c.points.partition_point(|p| p.0 < a).saturating_sub(1);
            let hi = (c.points.partition_point(|p| p.0 <= b) + 1).min(c.points.len());
            Curve {
                label: c.label.clone(),
                color: c.color,
                dashed: c.dashed,
                points: c.points[lo.min(hi)..hi].to_vec(),
            }
        })
        .collect();
    Panel {
        caption: format!(
            "zoom: t = {} … {} s",
            tick_label(a, b - a),
            tick_label(b, b - a)
        ),
        quantity: panel.quantity.clone(),
        unit: panel.unit,
        curves,
        legend: None,
        shaded: panel.shaded.clone(),
        band: panel.band,
        marks: panel.marks.clone(),
    }
}

/// As [`draw_time_panels`], with each panel drawn beside a zoom on the time window `zoom`
/// (s) when it is given and lies inside the data.
pub(super) fn draw_time_panels_zoomed(
    area: &Area<'_>,
    panels: &[Panel],
    xlabel: &str,
    zoom: Option<(f64, f64)>,
) -> Result<(), Fail> {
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
    let zoom = zoom.and_then(|(a, b)| {
        let (a, b) = (a.max(xr.0), b.min(xr.1));
        (b > a && (a, b) != xr).then_some((a, b))
    });
    let rows = area.split_evenly((panels.len(), 1));
    for ((row, panel), legend) in rows.iter().zip(panels).zip(&legends) {
        let (w, _) = row.dim_in_pixel();
        let (plot, side) = row.split_horizontally(w.saturating_sub(band));
        let top = match zoom {
            Some(window) => {
                let (pw, _) = plot.dim_in_pixel();
                let full_w = (pw as f64 * (1.0 - ZOOM_SHARE)).round() as u32;
                let (full, zoom_area) = plot.split_horizontally(full_w);
                let top = draw_time_panel(&full, panel, xr, xlabel)?;
                draw_time_panel(&zoom_area, &zoomed(panel, window), window, xlabel)?;
                top
            }
            None => draw_time_panel(&plot, panel, xr, xlabel)?,
        };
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
        // Behind the curves: the force windows, the band, then the marks.
        let shade = RGBColor(255, 170, 60).mix(0.16);
        for &(a, b) in &panel.shaded {
            let (a, b) = (a.max(xr.0), b.min(xr.1));
            if b > a {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(a, y0), (b, y1)],
                    shade.filled(),
                )))?;
            }
        }
        if let Some((lo, hi)) = panel.band {
            let (lo, hi) = ((lo * scale).max(y0), (hi * scale).min(y1));
            if hi > lo {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(xr.0, lo), (xr.1, hi)],
                    RGBColor(40, 160, 60).mix(0.18).filled(),
                )))?;
            }
        }
        for (t, label) in &panel.marks {
            if (xr.0..=xr.1).contains(t) {
                chart.draw_series(std::iter::once(DashedPathElement::new(
                    vec![(*t, y0), (*t, y1)],
                    6,
                    4,
                    BLACK.mix(0.7).stroke_width(2),
                )))?;
                let style = text(DESC_PX)
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Left, VPos::Top));
                chart
                    .plotting_area()
                    .draw(&Text::new(label.clone(), (*t, y1), style))?;
            }
        }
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
