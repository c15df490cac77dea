//! Sweep figures: a parameter study drawn for a reader — metrics against one varied parameter
//! (a line plot with diverged cases marked) and a metric over two (a heat map with a colour
//! bar). The toolkit they are drawn with is in the parent module.

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    Area, Axes, Chart, DESC_PX, Entry, Fail, FixedTicks, LABEL_PX, LEGEND_PX, PALETTE, PlotError,
    Swatch, axis_label, chart_builder, draw_legend, draw_mesh, finite_range, interpolate,
    legend_width, log_ticks, nice_ticks, padded, plot_pixels, render, sci, text, titled,
    value_label, wants_sci,
};

const SWEEP_SIZE: (u32, u32) = (1200, 800);
const HEATMAP_SIZE: (u32, u32) = (1200, 900);

const DIVERGED_RED: RGBColor = RGBColor(220, 20, 20);
const DIVERGED_GREY: RGBColor = RGBColor(64, 64, 64);
const HATCH_GREY: RGBColor = RGBColor(120, 120, 120);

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

/// A dark grey box with "/" hatching: the legend key for diverged heat-map cells.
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

#[cfg(test)]
mod tests {
    use super::super::test_support::{Scratch, assert_png};
    use super::*;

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
}
