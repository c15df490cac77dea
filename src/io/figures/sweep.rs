//! Sweep line figures: metrics against one varied parameter, with the tolerance drawn as a line,
//! the axis scale stated, and diverged cases marked by cause. Heat maps over two parameters (and
//! facets for more) are in `heatmap.rs`; the toolkit both are drawn with is in the parent module.

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::{
    Axes, Chart, Entry, Fail, FixedTicks, PALETTE, PlotError, Swatch, axis_label, chart_builder,
    draw_legend, draw_mesh, finite_range, legend_width, log_ticks, padded, plot_pixels, render,
    sci, titled, value_label, wants_sci,
};

const SWEEP_SIZE: (u32, u32) = (1200, 800);

/// Diverged marks, one colour per cause in order of first appearance (red first: a single
/// cause, or an unknown one, is red).
const CAUSE_COLOURS: [RGBColor; 5] = [
    RGBColor(220, 20, 20),
    RGBColor(230, 120, 0),
    RGBColor(140, 30, 160),
    RGBColor(120, 70, 20),
    RGBColor(0, 0, 0),
];

/// What the line figure marks besides its series.
#[derive(Debug, Clone, Copy, Default)]
pub struct SweepMarks<'a> {
    /// The criterion's bound on the plotted metric: drawn as a dashed line and kept in range.
    pub tolerance: Option<f64>,
    /// Per series, per x: why that case diverged, for the cases that did (the X's colour and
    /// legend entry). Empty when unknown: every X is then "diverged".
    pub causes: &'a [Vec<Option<String>>],
}

/// One sweep series split into what gets drawn: finite points (line runs) and diverged x's.
struct SweepSeries<'s> {
    label: &'s str,
    color: RGBColor,
    runs: Vec<Vec<(f64, f64)>>,
    /// x and the colour of its mark.
    diverged: Vec<(f64, RGBColor)>,
}

fn draw_sweep<Y: Ranged<ValueType = f64>>(
    chart: &mut Chart<'_, '_, RangedCoordf64, Y>,
    series: &[SweepSeries<'_>],
    x_mark_y: f64,
    tolerance: Option<(f64, f64, f64)>,
) -> Result<(), Fail> {
    if let Some((t, x0, x1)) = tolerance {
        chart.draw_series(std::iter::once(DashedPathElement::new(
            vec![(x0, t), (x1, t)],
            10,
            6,
            BLACK.stroke_width(2),
        )))?;
    }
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
                .map(|&(x, c)| Cross::new((x, x_mark_y), 8, c.stroke_width(3))),
        )?;
    }
    Ok(())
}

/// Line plot of metrics against one varied parameter (1200 × 800 px). Each series pairs a
/// legend label with one value per `x`; `None` (or a non-finite value) is a diverged case,
/// marked with an X along the top of the plot (coloured by its cause in `marks`) and left as a
/// gap in the line. With `log_y` the y axis is logarithmic unless some finite value is ≤ 0, in
/// which case it stays linear; the y label says which.
#[allow(clippy::too_many_arguments)] // the signature mirrors the caller's sweep description
pub fn sweep_line_figure(
    x: &[f64],
    series: &[(String, Vec<Option<f64>>)],
    xlabel: &str,
    ylabel: &str,
    title: &str,
    path: &Path,
    log_y: bool,
    marks: SweepMarks<'_>,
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
        if let Some((k, c)) = marks
            .causes
            .iter()
            .enumerate()
            .find(|(_, c)| c.len() != x.len())
        {
            return Err(Fail::Invalid(format!(
                "causes of series {k} have {} entries for {} x values",
                c.len(),
                x.len()
            )));
        }
        let mut cause_keys: Vec<&str> = Vec::new();
        for c in marks.causes.iter().flatten().flatten() {
            if !cause_keys.contains(&c.as_str()) {
                cause_keys.push(c);
            }
        }
        let cause_colour = |k: usize, i: usize| {
            let cause = marks.causes.get(k).and_then(|c| c[i].as_deref());
            let n = cause.map_or(0, |c| cause_keys.iter().position(|k| *k == c).unwrap_or(0));
            CAUSE_COLOURS[n % CAUSE_COLOURS.len()]
        };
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
                            s.diverged.push((x[i], cause_colour(k, i)));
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
        let tol = marks.tolerance.filter(|t| t.is_finite());
        let use_log =
            log_y && yr.is_some() && values().all(|v| v > 0.0) && tol.is_none_or(|t| t > 0.0);
        let yr = yr.map(|(lo, hi)| match tol {
            Some(t) => (lo.min(t), hi.max(t)),
            None => (lo, hi),
        });
        let ylabel = format!("{ylabel}, {} scale", if use_log { "log" } else { "linear" });
        let ylabel = ylabel.as_str();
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
        if let Some(t) = tol {
            legend.push(Entry::new(
                format!("tolerance {}", sci(t)),
                Swatch::Dashed(BLACK),
            ));
        }
        if any_diverged {
            if cause_keys.is_empty() {
                legend.push(Entry::new("diverged", Swatch::Cross(CAUSE_COLOURS[0])));
            }
            for (n, c) in cause_keys.iter().enumerate() {
                legend.push(Entry::new(
                    format!("diverged: {c}"),
                    Swatch::Cross(CAUSE_COLOURS[n % CAUSE_COLOURS.len()]),
                ));
            }
        }
        let tol_line = tol.map(|t| (t, xr.0, xr.1));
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
            draw_sweep(&mut chart, &prepared, y1 / (y1 / y0).powf(0.04), tol_line)?;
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
            draw_sweep(&mut chart, &prepared, y1 - 0.04 * yspan, tol_line)?;
            plot_pixels(&chart).1.start
        };
        draw_legend(&side, &legend, top - side.get_base_pixel().1)
    })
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
        let cause = |i: usize| match i {
            3 | 5 => Some("energy-growth".to_string()),
            6 => Some("singularity".to_string()),
            _ => None,
        };
        let causes: Vec<Vec<Option<String>>> =
            vec![(0..7).map(cause).collect(), (0..7).map(cause).collect()];
        let lin = dir.file("sweep_lin.png");
        sweep_line_figure(
            &x,
            &series,
            "stiffness scale k (-)",
            "error (m)",
            "Error vs stiffness",
            &lin,
            false,
            SweepMarks::default(),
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
            SweepMarks {
                tolerance: Some(1e-3),
                causes: &causes,
            },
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
            SweepMarks::default(),
        )
        .unwrap();
        assert_png(&fallback, SWEEP_SIZE);
        let bad = vec![("short".to_string(), vec![Some(1.0)])];
        let err = sweep_line_figure(
            &x,
            &bad,
            "k",
            "m",
            "t",
            &fallback,
            false,
            SweepMarks::default(),
        )
        .unwrap_err();
        assert!(matches!(err, PlotError::InvalidInput { .. }), "{err}");
    }
}
