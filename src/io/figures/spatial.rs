//! The time-series figure of a spatial run: the task displacement x − x0, the tracking error e
//! and the impedance error w, one curve per task component, and the joint torques, stacked
//! (1200 × 1400 px). The arm drawn in 3-D (poses, animation) is still planar-only.

use std::path::Path;

use super::run::curve;
use super::{Fail, PALETTE, Panel, PlotError, draw_time_panels, render, titled};
use crate::record::channels::{T, TAU};
use crate::record::{Channel, TimeSeries};

const SIZE: (u32, u32) = (1200, 1400);

/// The slot of channel `key` in the log, if it is there.
fn channel<'a>(ts: &'a TimeSeries, key: &str) -> Result<&'a Channel, Fail> {
    ts.layout()
        .slots()
        .iter()
        .find(|s| s.channel.key == key)
        .map(|s| &s.channel)
        .ok_or_else(|| Fail::Invalid(format!("missing the spatial channel `{key}`")))
}

/// One curve per component of a named channel (its column names as labels), minus `offset`.
fn component_curves(
    ts: &TimeSeries,
    t: &[f64],
    key: &str,
    offset: &[f64],
) -> Result<Vec<super::Curve>, Fail> {
    let c = channel(ts, key)?;
    let names = c.column_names(0);
    let mut out = Vec::with_capacity(names.len());
    for (k, name) in names.iter().enumerate() {
        let v = ts
            .component(c, k)
            .map_err(|e| Fail::Invalid(e.to_string()))?;
        let o = offset.get(k).copied().unwrap_or(0.0);
        out.push(curve(
            t,
            v.into_iter().map(|x| x - o),
            name,
            PALETTE[k % PALETTE.len()],
            k >= 3,
        ));
    }
    Ok(out)
}

/// Draws the figure of a spatial run's log `ts` whose task target is `x0`. Rotational
/// components of a pose task are dashed. A log with no rows is [`PlotError::NoData`].
///
/// # Errors
/// [`PlotError`]: no rows, a missing channel, the file.
pub fn spatial_timeseries_figure(
    ts: &TimeSeries,
    x0: &[f64],
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    render(path, SIZE, |root| {
        if ts.is_empty() {
            return Err(Fail::NoData);
        }
        let t = ts.scalar(&T).map_err(|e| Fail::Invalid(e.to_string()))?;
        let n = ts.count(&TAU).map_err(|e| Fail::Invalid(e.to_string()))?;
        let tau = (0..n)
            .map(|k| {
                let v = ts
                    .component(&TAU, k)
                    .map_err(|e| Fail::Invalid(e.to_string()))?;
                Ok(curve(
                    &t,
                    v,
                    &format!("joint {}", k + 1),
                    PALETTE[k % PALETTE.len()],
                    false,
                ))
            })
            .collect::<Result<Vec<_>, Fail>>()?;
        let panels = [
            Panel::new(
                "task displacement x − x0 (dashed: orientation, rad)",
                "x − x0",
                "m",
                component_curves(ts, &t, "task_x", x0)?,
            ),
            Panel::new(
                "tracking error e = x − x_imp",
                "e",
                "m",
                component_curves(ts, &t, "task_e", &[])?,
            ),
            Panel::new(
                "impedance error w (13)",
                "w",
                "N",
                component_curves(ts, &t, "task_w", &[])?,
            ),
            Panel::new("joint torque τ", "τ", "N m", tau),
        ];
        let area = titled(root, title)?;
        draw_time_panels(&area, &panels, "t (s)")
    })
}
