//! `response.png` of a spatial run, the per-component counterpart of the planar figure
//! ([`super::response_figure`]): for each task component (x, y, z; and φx, φy, φz of a pose
//! task) the response against the ideal impedance response x_imp and the static target
//! x0 + Gd⁻¹ f (f the task force the law measured, `ffilt_…`); the distance of the tip to its
//! final position with the 2 % settle band and the settle time; the tip force (and, for a pose
//! task, the moment) applied and measured; the posture error q − q*; ϑ̃ when the law records it.
//! Load windows are shaded, and each panel has a zoom on the transient beside it.

use std::path::Path;

use super::{
    Curve, Fail, PALETTE, Panel, PlotError, draw_time_panels_zoomed, render, titled, value_label,
};
use crate::record::TimeSeries;
use crate::record::channels::{Q, T};

/// Width of the figure; height per panel (as the planar figure).
const WIDTH: u32 = 1600;
const PANEL_H: u32 = 260;
/// The task components' column names, in order (a pose task has all six).
const TASK: [&str; 6] = ["x", "y", "z", "phi_x", "phi_y", "phi_z"];
/// How the components are named in captions.
const SHOWN: [&str; 6] = ["x", "y", "z", "φx", "φy", "φz"];

/// What the spatial response figure needs besides the log.
#[derive(Debug, Clone)]
pub struct SpatialResponseSpec {
    /// The task target x0 (m values; m, then rad).
    pub x0: Vec<f64>,
    /// Gd⁻¹, m × m, row-major (m/N; rad/(N m) for the rotational rows).
    pub gd_inverse: Vec<f64>,
    /// The posture q* (rad).
    pub posture: Vec<f64>,
    /// When loads act (s).
    pub windows: Vec<(f64, f64)>,
    /// The time window of the zoom (s).
    pub zoom: Option<(f64, f64)>,
}

/// The figure's height for a task of `m` components, with ϑ̃ or not.
pub fn spatial_response_height(m: usize, theta: bool) -> u32 {
    let panels = m + 3 + usize::from(m == 6) + usize::from(theta);
    super::TITLE_BAND + panels as u32 * PANEL_H
}

fn column(ts: &TimeSeries, name: &str) -> Result<Vec<f64>, Fail> {
    ts.column(name)
        .ok_or_else(|| Fail::Invalid(format!("missing the column `{name}`")))
}

fn curve(
    t: &[f64],
    v: impl IntoIterator<Item = f64>,
    label: &str,
    k: usize,
    dashed: bool,
) -> Curve {
    super::run::curve(t, v, label, PALETTE[k % PALETTE.len()], dashed)
}

/// One panel per task component: actual, x_imp and x0 + Gd⁻¹ f.
fn component_panels(
    ts: &TimeSeries,
    t: &[f64],
    spec: &SpatialResponseSpec,
) -> Result<Vec<Panel>, Fail> {
    let m = spec.x0.len();
    let f: Vec<Vec<f64>> = (0..m)
        .map(|k| column(ts, &format!("ffilt_{}", TASK[k])))
        .collect::<Result<_, _>>()?;
    let mut panels = Vec::with_capacity(m);
    for k in 0..m {
        let (name, shown) = (TASK[k], SHOWN[k]);
        let x = column(ts, name)?;
        let ideal = column(ts, &format!("ximp_{name}"))?;
        let target = (0..t.len()).map(|i| {
            spec.x0[k]
                + (0..m)
                    .map(|j| spec.gd_inverse[k * m + j] * f[j][i])
                    .sum::<f64>()
        });
        let unit = if k < 3 { "m" } else { "rad" };
        let curves = vec![
            curve(t, x, &format!("{shown} (actual)"), 0, false),
            curve(t, ideal, &format!("{shown}_imp (ideal)"), 1, true),
            curve(t, target, &format!("x0 + Gd⁻¹ f ({shown})"), 7, true),
        ];
        panels.push(
            Panel::new(
                &format!("tip {shown}: actual, ideal impedance x_imp, static target x0 + Gd⁻¹ f (f measured)"),
                shown,
                unit,
                curves,
            )
            .shade(&spec.windows),
        );
    }
    Ok(panels)
}

/// |x − x(end)| of the tip position with the 2 % band of its travel (as the planar metrics)
/// and the settle time: the first logged time after which it stays inside.
fn settle_panel(ts: &TimeSeries, t: &[f64], windows: &[(f64, f64)]) -> Result<Panel, Fail> {
    let p: Vec<Vec<f64>> = TASK[..3]
        .iter()
        .map(|c| column(ts, c))
        .collect::<Result<_, _>>()?;
    let Some(last) = t.len().checked_sub(1) else {
        return Err(Fail::NoData);
    };
    let first = 0;
    let dist = |a: usize, b: usize| {
        (0..3)
            .map(|k| (p[k][a] - p[k][b]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let d: Vec<f64> = (0..t.len()).map(|i| dist(i, last)).collect();
    let total = dist(first, last);
    let band = if total > 1e-4 { 0.02 * total } else { 1e-5 };
    let mut panel = Panel::new(
        "distance of the tip to its final position |x − x(end)|, 2 % band (green)",
        "|x − x(end)|",
        "m",
        vec![curve(t, d.iter().copied(), "|x − x(end)|", 0, false)],
    )
    .shade(windows)
    .band(0.0, band);
    if let Some(i) = d.iter().rposition(|v| *v > band)
        && i + 1 < t.len()
    {
        let ts = t[i + 1];
        panel = panel.mark(ts, format!(" settled {} s", value_label(ts)));
    }
    Ok(panel)
}

/// Applied and measured tip force (`f`, `fm`) or moment (`m`, `mm`) components.
fn load_panel(
    ts: &TimeSeries,
    t: &[f64],
    moment: bool,
    windows: &[(f64, f64)],
) -> Result<Panel, Fail> {
    let (applied, measured, what, unit) = if moment {
        ("m", "mm", "moment", "N m")
    } else {
        ("f", "fm", "force", "N")
    };
    let mut curves = Vec::with_capacity(6);
    for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
        let a = column(ts, &format!("{applied}_{axis}"))?;
        curves.push(curve(t, a, &format!("{applied}_{axis} applied"), k, false));
    }
    for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
        if let Some(v) = ts.column(&format!("{measured}_{axis}")) {
            curves.push(curve(
                t,
                v,
                &format!("{applied}_{axis} measured"),
                k + 3,
                true,
            ));
        }
    }
    Ok(Panel::new(
        &format!("{what} at the tip: applied, and as the controller measured it"),
        applied,
        unit,
        curves,
    )
    .shade(windows))
}

/// Writes the spatial response figure (1600 px wide, 260 px per panel).
///
/// # Errors
/// [`PlotError::NoData`] for an empty log; [`PlotError::InvalidInput`] for a log without the
/// spatial channels, a posture or Gd⁻¹ of the wrong size.
pub fn spatial_response_figure(
    ts: &TimeSeries,
    spec: &SpatialResponseSpec,
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    let m = spec.x0.len();
    let theta: Vec<String> = ts
        .columns()
        .iter()
        .filter(|c| c.starts_with("theta"))
        .cloned()
        .collect();
    let height = spatial_response_height(m, !theta.is_empty());
    render(path, (WIDTH, height), |root| {
        if ts.is_empty() {
            return Err(Fail::NoData);
        }
        if !(m == 3 || m == 6) || spec.gd_inverse.len() != m * m {
            return Err(Fail::Invalid(format!(
                "a task of {m} components with Gd⁻¹ of {} values",
                spec.gd_inverse.len()
            )));
        }
        let need = |e: crate::record::RecordError| {
            Fail::Invalid(format!("missing a channel every run records: {e}"))
        };
        let t = ts.scalar(&T).map_err(need)?;
        let q = ts.components(&Q).map_err(need)?;
        if q.len() != spec.posture.len() {
            return Err(Fail::Invalid(format!(
                "posture has {} angles for {} joints",
                spec.posture.len(),
                q.len()
            )));
        }
        let mut panels = component_panels(ts, &t, spec)?;
        panels.push(settle_panel(ts, &t, &spec.windows)?);
        panels.push(load_panel(ts, &t, false, &spec.windows)?);
        if m == 6 {
            panels.push(load_panel(ts, &t, true, &spec.windows)?);
        }
        let posture = q
            .iter()
            .enumerate()
            .map(|(i, qi)| {
                curve(
                    &t,
                    qi.iter().map(|v| v - spec.posture[i]),
                    &format!("joint {}", i + 1),
                    i,
                    false,
                )
            })
            .collect();
        panels.push(
            Panel::new(
                "posture error q − q* (null-space compliance)",
                "q − q*",
                "rad",
                posture,
            )
            .shade(&spec.windows),
        );
        if !theta.is_empty() {
            let curves = theta
                .iter()
                .enumerate()
                .filter_map(|(i, c)| {
                    ts.column(c)
                        .map(|v| curve(&t, v, &format!("ϑ̃{}", i + 1), i, false))
                })
                .collect();
            panels.push(
                Panel::new("null-space velocity ϑ̃ = L# q̇ (25)", "ϑ̃", "rad/s", curves)
                    .shade(&spec.windows),
            );
        }
        let area = titled(root, title)?;
        draw_time_panels_zoomed(&area, &panels, "t (s)", spec.zoom)
    })
}
