//! Run figures: one run's log drawn for a reader — tracking and impedance errors, torques, the
//! stroboscopic arm poses, and the force-level comparison of several runs (the paper's Figs.
//! 6-7). The toolkit they are drawn with is in the parent module.

use std::path::Path;

use nalgebra::Vector2;
use plotters::prelude::*;

use super::{
    Curve, Entry, Fail, KEY_GREY, PALETTE, Panel, PlotError, Swatch, draw_time_panels,
    draw_time_panels_zoomed, render, titled,
};
use crate::record::channels::{
    IMPEDANCE_ERROR, NULL_TORQUE, Q, T, TASK_FORCE, TAU, TIP, TRACKING_ERROR,
};
use crate::record::{Channel, RecordError, TimeSeries};

// Figure sizes (width, height) in pixels; stacked figures are taller so each panel keeps a
// readable height.
const ERRORS_SIZE: (u32, u32) = (1200, 900);
const TORQUES_SIZE: (u32, u32) = (1200, 1200);
const FORCE_LEVELS_SIZE: (u32, u32) = (1200, 1200);
/// Width of a figure whose panels each have a zoom beside them.
const ZOOMED_WIDTH: u32 = 1600;

// ---------------------------------------------------------------------------------------------
// Run-log helpers.
//
// A run's figures read its log by channel. Channels every run records, whatever its controller
// (the loop's own: time, joint angles, tip, tracking and impedance errors, joint torque), are
// required: a log without one is broken, and the figure is refused with
// [`PlotError::InvalidInput`] naming the channel instead of quietly losing a curve. A
// controller's own diagnostics (τx, τn) are optional: each reader that uses one says so where it
// looks it up.

/// The message for a log that lacks a channel every run records.
fn missing(e: &RecordError) -> String {
    format!("missing a channel every run records: {e}")
}

/// A channel every run records: its absence is [`Fail::Invalid`] naming it.
fn required<V>(read: Result<V, RecordError>) -> Result<V, Fail> {
    read.map_err(|e| Fail::Invalid(missing(&e)))
}

/// The time axis ([`T`]); a log with no rows has nothing to plot.
fn time_column(ts: &TimeSeries) -> Result<Vec<f64>, Fail> {
    if ts.is_empty() {
        return Err(Fail::NoData);
    }
    required(ts.scalar(&T))
}

/// The curve of `values` against `t`.
pub(super) fn curve(
    t: &[f64],
    values: impl IntoIterator<Item = f64>,
    label: &str,
    color: RGBColor,
    dashed: bool,
) -> Curve {
    Curve {
        label: label.into(),
        color,
        dashed,
        points: t.iter().copied().zip(values).collect(),
    }
}

/// The x and y components of a task-space pair channel's values, one solid curve each.
fn xy_curves(t: &[f64], values: &[Vector2<f64>]) -> Vec<Curve> {
    [
        (0, "x component", PALETTE[0]),
        (1, "y component", PALETTE[1]),
    ]
    .into_iter()
    .map(|(k, label, color)| curve(t, values.iter().map(|v| v[k]), label, color, false))
    .collect()
}

/// One curve per joint `1..=n` of a per-joint channel.
///
/// # Errors
/// [`RecordError::Missing`] if the log lacks the channel or it has fewer than `n` values.
fn joint_curves(
    ts: &TimeSeries,
    t: &[f64],
    channel: &Channel,
    n: usize,
) -> Result<Vec<Curve>, RecordError> {
    (1..=n)
        .map(|k| {
            let color = PALETTE[(k - 1) % PALETTE.len()];
            let v = ts.component(channel, k - 1)?;
            Ok(curve(t, v, &format!("joint {k}"), color, false))
        })
        .collect()
}

const E_CAPTION: &str = "tracking error e = x − x_imp";
const W_CAPTION: &str = "impedance error w";

// ---------------------------------------------------------------------------------------------
// Public figures.

/// Tracking error `e = x − x_imp` (m) and impedance error `w` (N) against time, in two stacked
/// panels (1200 × 900 px). A log with no rows is [`PlotError::NoData`]; one without [`T`],
/// [`TRACKING_ERROR`] or [`IMPEDANCE_ERROR`] (channels every run records) is
/// [`PlotError::InvalidInput`] naming the channel.
pub fn errors_figure(ts: &TimeSeries, title: &str, path: &Path) -> Result<(), PlotError> {
    errors_figure_zoomed(ts, title, None, path)
}

/// [`errors_figure`] with each panel beside a zoom on the time window `zoom` (s), e.g. the
/// half second after the first force edge where the transient is (1600 × 900 px then).
///
/// # Errors
/// As [`errors_figure`].
pub fn errors_figure_zoomed(
    ts: &TimeSeries,
    title: &str,
    zoom: Option<(f64, f64)>,
    path: &Path,
) -> Result<(), PlotError> {
    let size = if zoom.is_some() {
        ZOOMED_WIDTH
    } else {
        ERRORS_SIZE.0
    };
    render(path, (size, ERRORS_SIZE.1), |root| {
        let t = time_column(ts)?;
        let e = required(ts.pair(&TRACKING_ERROR))?;
        let w = required(ts.pair(&IMPEDANCE_ERROR))?;
        let panels = [
            Panel::new(E_CAPTION, "e", "m", xy_curves(&t, &e)),
            Panel::new(W_CAPTION, "w", "N", xy_curves(&t, &w)),
        ];
        let area = titled(root, title)?;
        draw_time_panels_zoomed(&area, &panels, "t (s)", zoom)
    })
}

/// The panels of [`torques_figure`], top to bottom.
fn torques_panels(ts: &TimeSeries, t: &[f64]) -> Result<Vec<Panel>, Fail> {
    let n = required(ts.count(&Q))?;
    let tau = required(joint_curves(ts, t, &TAU, n))?;
    let mut panels = Vec::with_capacity(3);
    // τx and τn are the paper controller's own diagnostics, not channels every run has: a
    // controller without a task-space force or a null-space torque does not record them, and
    // its figure then leaves those panels out rather than failing or drawing empty axes. One
    // that is there but unreadable (τn narrower than the joints) is still an error.
    let broken = |e: RecordError| Fail::Invalid(e.to_string());
    if ts.layout().find(&TASK_FORCE).is_some() {
        let taux = ts.pair(&TASK_FORCE).map_err(broken)?;
        panels.push(Panel::new(
            "task-space force τx",
            "τx",
            "N",
            xy_curves(t, &taux),
        ));
    }
    if ts.layout().find(&NULL_TORQUE).is_some() {
        let taun = joint_curves(ts, t, &NULL_TORQUE, n).map_err(broken)?;
        panels.push(Panel::new("null-space torque τn", "τn", "N m", taun));
    }
    panels.push(Panel::new("joint torque τ", "τ", "N m", tau));
    Ok(panels)
}

/// Task-space force `τx` (N), null-space torque `τn` (N m, one curve per joint) and joint torque
/// `τ` (N m) against time, in three stacked panels (1200 × 1200 px). The joint count is the
/// width of [`Q`]. τx and τn are the controller's own diagnostics: a log without
/// [`TASK_FORCE`] or [`NULL_TORQUE`] gets the figure without that panel. A log with no rows is
/// [`PlotError::NoData`]; one without [`T`], [`Q`] or [`TAU`] (channels every run records) is
/// [`PlotError::InvalidInput`] naming the channel.
pub fn torques_figure(ts: &TimeSeries, title: &str, path: &Path) -> Result<(), PlotError> {
    torques_figure_zoomed(ts, title, None, path)
}

/// [`torques_figure`] with each panel beside a zoom on the time window `zoom` (s), where the
/// peak torques are readable (1600 × 1200 px then).
///
/// # Errors
/// As [`torques_figure`].
pub fn torques_figure_zoomed(
    ts: &TimeSeries,
    title: &str,
    zoom: Option<(f64, f64)>,
    path: &Path,
) -> Result<(), PlotError> {
    let size = if zoom.is_some() {
        ZOOMED_WIDTH
    } else {
        TORQUES_SIZE.0
    };
    render(path, (size, TORQUES_SIZE.1), |root| {
        let t = time_column(ts)?;
        let panels = torques_panels(ts, &t)?;
        let area = titled(root, title)?;
        draw_time_panels_zoomed(&area, &panels, "t (s)", zoom)
    })
}

/// Force-level comparison (the paper's Figs. 6-7), 1200 × 1200 px: tracking error `e`,
/// impedance error `w` and tip displacement from the start `(x − x(0), y − y(0))`, one colour
/// per run, x components solid and y components dashed. `runs` pairs a legend label (e.g.
/// `"f = [20, 10] N"`) with its log. Runs with no rows are left out; a run without [`T`],
/// [`TRACKING_ERROR`], [`IMPEDANCE_ERROR`] or [`TIP`] (channels every run records) is
/// [`PlotError::InvalidInput`] naming the run and the channel.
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
            let read = || -> Result<_, RecordError> {
                Ok((
                    ts.scalar(&T)?,
                    ts.pair(&TRACKING_ERROR)?,
                    ts.pair(&IMPEDANCE_ERROR)?,
                    ts.pair(&TIP)?,
                ))
            };
            let (t, ev, wv, tip) =
                read().map_err(|e| Fail::Invalid(format!("run \"{label}\": {}", missing(&e))))?;
            let color = PALETTE[i % PALETTE.len()];
            for (k, dashed) in [(0, false), (1, true)] {
                e.push(curve(&t, ev.iter().map(|v| v[k]), label, color, dashed));
                w.push(curve(&t, wv.iter().map(|v| v[k]), label, color, dashed));
                // The displacement is measured from the first usable sample, so a NaN in the
                // very first row does not blank the whole curve.
                let p0 = tip
                    .iter()
                    .map(|v| v[k])
                    .find(|v| v.is_finite())
                    .unwrap_or(f64::NAN);
                d.push(curve(
                    &t,
                    tip.iter().map(|v| v[k] - p0),
                    label,
                    color,
                    dashed,
                ));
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

/// Several controllers on one scenario: |e|, |w| and the joint-torque norm |τ| of each run over
/// time, one colour per run.
///
/// # Errors
/// [`PlotError::NoData`] without runs; [`PlotError::InvalidInput`] for a run lacking a channel.
pub fn controllers_figure(
    runs: &[(String, &TimeSeries)],
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    render(path, FORCE_LEVELS_SIZE, |root| {
        if runs.is_empty() {
            return Err(Fail::NoData);
        }
        let (mut e, mut w, mut tau) = (Vec::new(), Vec::new(), Vec::new());
        for (i, (label, ts)) in runs.iter().enumerate() {
            if ts.is_empty() {
                continue;
            }
            let read = || -> Result<_, RecordError> {
                Ok((
                    ts.scalar(&T)?,
                    ts.pair(&TRACKING_ERROR)?,
                    ts.pair(&IMPEDANCE_ERROR)?,
                    ts.components(&TAU)?,
                ))
            };
            let (t, ev, wv, tv) =
                read().map_err(|e| Fail::Invalid(format!("run \"{label}\": {}", missing(&e))))?;
            let color = PALETTE[i % PALETTE.len()];
            e.push(curve(&t, ev.iter().map(|v| v.norm()), label, color, false));
            w.push(curve(&t, wv.iter().map(|v| v.norm()), label, color, false));
            let norm = (0..t.len()).map(|k| tv.iter().map(|j| j[k] * j[k]).sum::<f64>().sqrt());
            tau.push(curve(&t, norm, label, color, false));
        }
        let legend = || {
            Some(
                runs.iter()
                    .enumerate()
                    .map(|(i, (label, _))| {
                        Entry::new(label.clone(), Swatch::Line(PALETTE[i % PALETTE.len()]))
                    })
                    .collect::<Vec<Entry>>(),
            )
        };
        let mut pe = Panel::new("tracking error |e| = |x − x_imp|", "|e|", "m", e);
        pe.legend = legend();
        let mut pw = Panel::new("impedance error |w|", "|w|", "N", w);
        pw.legend = legend();
        let mut pt = Panel::new("joint torque |τ|", "|τ|", "N m", tau);
        pt.legend = legend();
        let area = titled(root, title)?;
        draw_time_panels(&area, &[pe, pw, pt], "t (s)")
    })
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{Scratch, assert_png};
    use super::*;
    use crate::control::paper::channels::{THETA_TILDE, XI};
    use crate::record::channels::{CONDITION, F_OTHER, F_TIP, IDEAL, QD, RESIDUAL, TIP_VELOCITY};
    use crate::record::{Declare, Layout, Recorder};

    /// A layout of the given channels and widths, declared as a run declares its own.
    fn declare(channels: &[(&'static Channel, usize)]) -> Layout {
        let mut d = Declare::new();
        for &(c, width) in channels {
            d.record(c, &vec![0.0; width]);
        }
        d.finish().unwrap()
    }

    /// The channels of a paper-controller run with `n` joints: the loop's and the controller's
    /// own diagnostics.
    fn run_layout(n: usize) -> Layout {
        declare(&[
            (&T, 1),
            (&Q, n),
            (&QD, n),
            (&TIP, 2),
            (&TIP_VELOCITY, 2),
            (&IDEAL, 2),
            (&TRACKING_ERROR, 2),
            (&IMPEDANCE_ERROR, 2),
            (&RESIDUAL, 2),
            (&XI, 2),
            (&THETA_TILDE, n - 2),
            (&TASK_FORCE, 2),
            (&NULL_TORQUE, n),
            (&TAU, n),
            (&F_TIP, 2),
            (&F_OTHER, 2),
            (&CONDITION, 1),
        ])
    }

    /// A log of `rows` rows of the given channels, every value the row's time.
    fn ramp_log(channels: &[(&'static Channel, usize)], rows: usize) -> TimeSeries {
        let layout = declare(channels);
        let width = layout.width();
        let mut ts = TimeSeries::with_capacity(layout, rows);
        for i in 0..rows {
            ts.push(&vec![i as f64 * 0.01; width]);
        }
        ts
    }

    /// A plausible damped response to a tip force of size `gain`, with a NaN and an infinity
    /// planted in the error columns.
    fn synthetic_run(n: usize, rows: usize, gain: f64) -> TimeSeries {
        let layout = run_layout(n);
        let columns = layout.column_names();
        let mut ts = TimeSeries::with_capacity(layout, rows);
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
        let ts = TimeSeries::with_capacity(run_layout(3), 0);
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
            declare(&[(&T, 1), (&TRACKING_ERROR, 2), (&IMPEDANCE_ERROR, 2)]),
            3,
        );
        for t in [0.0, 0.1, 0.2] {
            ts.push(&[t, f64::NAN, f64::NAN, f64::NAN, f64::NAN]);
        }
        assert!(matches!(
            errors_figure(&ts, "nan", &path),
            Err(PlotError::NoData { .. })
        ));
    }

    /// The panels' captions, top to bottom.
    fn torques_captions(ts: &TimeSeries) -> Vec<String> {
        let t = time_column(ts).ok().expect("a time column");
        let panels = torques_panels(ts, &t).ok().expect("the torques panels");
        panels.into_iter().map(|p| p.caption).collect()
    }

    #[test]
    fn missing_optional_channels_are_skipped() {
        let dir = Scratch::new("sparse");
        assert_eq!(
            torques_captions(&synthetic_run(3, 10, 1.0)),
            [
                "task-space force τx",
                "null-space torque τn",
                "joint torque τ"
            ]
        );
        // What every run records, without the paper controller's diagnostics (z, τx, τn).
        let ts = ramp_log(
            &[
                (&T, 1),
                (&Q, 1),
                (&TIP, 2),
                (&TRACKING_ERROR, 2),
                (&IMPEDANCE_ERROR, 2),
                (&TAU, 1),
            ],
            50,
        );
        let path = dir.file("sparse.png");
        errors_figure(&ts, "No controller diagnostics", &path).unwrap();
        assert_png(&path, ERRORS_SIZE);
        assert_eq!(torques_captions(&ts), ["joint torque τ"]);
        let path = dir.file("sparse_torques.png");
        torques_figure(&ts, "Only τ present", &path).unwrap();
        assert_png(&path, TORQUES_SIZE);
    }

    /// Asserts that drawing failed as invalid input naming `needles`, and wrote nothing.
    fn assert_refused(result: Result<(), PlotError>, path: &Path, needles: &[&str]) {
        let err = result.unwrap_err();
        assert!(matches!(err, PlotError::InvalidInput { .. }), "{err}");
        for n in needles {
            assert!(err.to_string().contains(n), "{err} should name {n}");
        }
        assert!(!path.exists());
    }

    #[test]
    fn missing_required_channels_are_invalid() {
        let dir = Scratch::new("required");
        let path = dir.file("a.png");
        let no_time = ramp_log(&[(&TRACKING_ERROR, 2), (&IMPEDANCE_ERROR, 2)], 1);
        assert_refused(errors_figure(&no_time, "x", &path), &path, &["`t`"]);
        let no_w = ramp_log(&[(&T, 1), (&TRACKING_ERROR, 2)], 5);
        assert_refused(errors_figure(&no_w, "x", &path), &path, &["`w`"]);
        let no_tau = ramp_log(&[(&T, 1), (&Q, 3), (&TASK_FORCE, 2), (&NULL_TORQUE, 3)], 5);
        assert_refused(torques_figure(&no_tau, "x", &path), &path, &["`tau`"]);
        let no_q = ramp_log(&[(&T, 1), (&TAU, 3)], 5);
        assert_refused(torques_figure(&no_q, "x", &path), &path, &["`q`"]);
        let narrow_tau = ramp_log(&[(&T, 1), (&Q, 3), (&TAU, 2)], 5);
        assert_refused(torques_figure(&narrow_tau, "x", &path), &path, &["`tau`"]);
        // An optional channel that is there must still be readable.
        let narrow_taun = ramp_log(&[(&T, 1), (&Q, 3), (&NULL_TORQUE, 2), (&TAU, 3)], 5);
        assert_refused(torques_figure(&narrow_taun, "x", &path), &path, &["`taun`"]);
        let good = synthetic_run(3, 50, 1.0);
        let no_tip = ramp_log(&[(&T, 1), (&TRACKING_ERROR, 2), (&IMPEDANCE_ERROR, 2)], 5);
        let runs = [("good".to_string(), &good), ("no tip".to_string(), &no_tip)];
        assert_refused(
            force_levels_figure(&runs, "x", &path),
            &path,
            &["run \"no tip\"", "`x`"],
        );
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
}
