//! `response.png`: what the controller was asked to do against what the arm did, for a
//! controls paper. The tip's x and y beside the ideal impedance response x_imp and the static
//! target x0 + Gd⁻¹ f; the distance to the final position with the 2 % settle band and the
//! settle time; the tip force applied and the force the controller measured; the posture error
//! q − q* and the null-space velocity ϑ̃ when the controller records it. Force windows are
//! shaded in every panel, and each panel has a zoom on the transient beside it.

use std::path::Path;

use nalgebra::{Matrix2, Vector2};

use super::{
    Curve, Fail, PALETTE, Panel, PlotError, draw_time_panels_zoomed, render, titled, value_label,
};
use crate::record::TimeSeries;
use crate::record::channels::{F_MEASURED, F_TIP, IDEAL, Q, T, TIP};

/// Width of the figure (panels with a zoom beside them); height per panel.
const WIDTH: u32 = 1600;
const PANEL_H: u32 = 260;

/// The null-space velocity channel of a controller that records it (the paper's ϑ̃ (25)).
const THETA_NAME: &str = "theta";

/// What the response figure needs besides the log.
#[derive(Debug, Clone)]
pub struct ResponseSpec {
    /// The target position x0 (m).
    pub x0: [f64; 2],
    /// The target stiffness Gd (N/m).
    pub gd: Matrix2<f64>,
    /// The posture q* (rad).
    pub posture: Vec<f64>,
    /// When forces act (s).
    pub windows: Vec<(f64, f64)>,
    /// The settle time (s), when the run settled.
    pub settle_time: Option<f64>,
    /// The time window of the zoom (s).
    pub zoom: Option<(f64, f64)>,
}

/// [`super::run::curve`] in the `k`-th palette colour.
fn curve(
    t: &[f64],
    v: impl IntoIterator<Item = f64>,
    label: &str,
    k: usize,
    dashed: bool,
) -> Curve {
    super::run::curve(t, v, label, PALETTE[k % PALETTE.len()], dashed)
}

/// Writes the response figure (1600 px wide, 260 px per panel).
///
/// # Errors
/// [`PlotError::NoData`] for an empty log; [`PlotError::InvalidInput`] for a log without the
/// channels every run records (t, q, x, x_imp, f) or a posture of the wrong length.
pub fn response_figure(
    ts: &TimeSeries,
    spec: &ResponseSpec,
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    let theta = ts.columns().iter().any(|c| c.starts_with(THETA_NAME));
    let panels_n = if theta { 6 } else { 5 };
    let height = super::TITLE_BAND + panels_n * PANEL_H;
    render(path, (WIDTH, height), |root| {
        if ts.is_empty() {
            return Err(Fail::NoData);
        }
        let need = |e: crate::record::RecordError| {
            Fail::Invalid(format!("missing a channel every run records: {e}"))
        };
        let t = ts.scalar(&T).map_err(need)?;
        let x = ts.pair(&TIP).map_err(need)?;
        let ideal = ts.pair(&IDEAL).map_err(need)?;
        let f = ts.pair(&F_TIP).map_err(need)?;
        let q = ts.components(&Q).map_err(need)?;
        if q.len() != spec.posture.len() {
            return Err(Fail::Invalid(format!(
                "posture has {} angles for {} joints",
                spec.posture.len(),
                q.len()
            )));
        }
        let gd_inv = spec
            .gd
            .try_inverse()
            .ok_or_else(|| Fail::Invalid("Gd is singular".into()))?;
        let x0 = Vector2::from(spec.x0);
        let target: Vec<Vector2<f64>> = f.iter().map(|f| x0 + gd_inv * f).collect();
        let tip_panel = |k: usize, axis: &str| {
            Panel::new(
                &format!("tip {axis}: actual, ideal impedance x_imp, static target x0 + Gd⁻¹ f"),
                axis,
                "m",
                vec![
                    curve(
                        &t,
                        x.iter().map(|v| v[k]),
                        &format!("{axis} (actual)"),
                        0,
                        false,
                    ),
                    curve(
                        &t,
                        ideal.iter().map(|v| v[k]),
                        &format!("{axis}_imp (ideal)"),
                        1,
                        true,
                    ),
                    curve(
                        &t,
                        target.iter().map(|v| v[k]),
                        &format!("x0 + Gd⁻¹ f ({axis})"),
                        7,
                        true,
                    ),
                ],
            )
            .shade(&spec.windows)
        };
        // The settle band of record::metrics: |x − x(end)| within 2 % of the total travel.
        let (first, last) = (x[0], x[x.len() - 1]);
        let total = (last - first).norm();
        let band = if total > 1e-4 { 0.02 * total } else { 1e-5 };
        let mut settle = Panel::new(
            "distance to the final position |x − x(end)|, 2 % band (green)",
            "|x − x(end)|",
            "m",
            vec![curve(
                &t,
                x.iter().map(|v| (v - last).norm()),
                "|x − x(end)|",
                0,
                false,
            )],
        )
        .shade(&spec.windows)
        .band(0.0, band);
        if let Some(ts) = spec.settle_time {
            settle = settle.mark(ts, format!(" settled {} s", value_label(ts)));
        }
        let mut force_curves = vec![
            curve(&t, f.iter().map(|v| v[0]), "f_x applied", 0, false),
            curve(&t, f.iter().map(|v| v[1]), "f_y applied", 1, false),
        ];
        if let Ok(fm) = ts.pair(&F_MEASURED) {
            force_curves.push(curve(&t, fm.iter().map(|v| v[0]), "f_x measured", 2, true));
            force_curves.push(curve(&t, fm.iter().map(|v| v[1]), "f_y measured", 3, true));
        }
        let mut panels = vec![
            tip_panel(0, "x"),
            tip_panel(1, "y"),
            settle,
            Panel::new(
                "force at the tip: applied, and as the controller measured it",
                "f",
                "N",
                force_curves,
            )
            .shade(&spec.windows),
            Panel::new(
                "posture error q − q* (null-space compliance)",
                "q − q*",
                "rad",
                q.iter()
                    .enumerate()
                    .map(|(i, qi)| {
                        let qs = spec.posture[i];
                        curve(
                            &t,
                            qi.iter().map(|v| v - qs),
                            &format!("joint {}", i + 1),
                            i,
                            false,
                        )
                    })
                    .collect(),
            )
            .shade(&spec.windows),
        ];
        if theta {
            let cols: Vec<String> = ts
                .columns()
                .iter()
                .filter(|c| c.starts_with(THETA_NAME))
                .cloned()
                .collect();
            let curves = cols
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

#[cfg(test)]
mod tests {
    use super::super::test_support::{Scratch, assert_png};
    use super::*;
    use crate::control::paper::channels::THETA_TILDE;
    use crate::record::channels::TRACKING_ERROR;
    use crate::record::{Declare, Layout, Recorder};

    fn layout(theta: bool) -> Layout {
        let mut d = Declare::new();
        d.record(&T, &[0.0]);
        d.record(&Q, &[0.0; 3]);
        d.record(&TIP, &[0.0; 2]);
        d.record(&IDEAL, &[0.0; 2]);
        d.record(&TRACKING_ERROR, &[0.0; 2]);
        d.record(&F_TIP, &[0.0; 2]);
        if theta {
            d.record(&THETA_TILDE, &[0.0]);
        }
        d.finish().unwrap()
    }

    fn log(theta: bool) -> TimeSeries {
        let layout = layout(theta);
        let mut ts = TimeSeries::with_capacity(layout, 3000);
        for i in 0..3000 {
            let t = i as f64 * 1e-3;
            let on = if t >= 1.0 { 1.0 } else { 0.0 };
            let s = on * (1.0 - (-(t - 1.0) * 8.0).exp());
            let mut row = vec![t, 1.0, 1.6, -2.6, 0.4 + 0.1 * s, 2.0 + 0.05 * s];
            row.extend([
                0.4 + 0.1 * s,
                2.0 + 0.05 * s,
                0.0,
                0.0,
                20.0 * on,
                10.0 * on,
            ]);
            if theta {
                row.push(0.01 * s * (-t).exp());
            }
            ts.push(&row);
        }
        ts
    }

    fn spec() -> ResponseSpec {
        ResponseSpec {
            x0: [0.4, 2.0],
            gd: Matrix2::identity() * 200.0,
            posture: vec![1.0, 1.6, -2.6],
            windows: vec![(1.0, 3.0)],
            settle_time: Some(1.49),
            zoom: Some((1.0, 1.5)),
        }
    }

    #[test]
    fn response_figure_has_a_panel_per_quantity() {
        let dir = Scratch::new("response");
        let p = dir.file("with_theta.png");
        response_figure(&log(true), &spec(), "response", &p).unwrap();
        assert_png(&p, (WIDTH, super::super::TITLE_BAND + 6 * PANEL_H));
        let p = dir.file("without.png");
        response_figure(&log(false), &spec(), "response", &p).unwrap();
        assert_png(&p, (WIDTH, super::super::TITLE_BAND + 5 * PANEL_H));
        let mut bad = spec();
        bad.posture.pop();
        let e = response_figure(&log(false), &bad, "response", &p).unwrap_err();
        assert!(
            e.to_string().contains("posture has 2 angles for 3 joints"),
            "{e}"
        );
    }
}
