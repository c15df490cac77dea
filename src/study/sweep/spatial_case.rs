//! One study case on a spatial scenario (a 6- or 7-DOF arm, docs/spatial.md): the study
//! parameters set through the registry's spatial side ([`crate::study::parameters::Param::apply_spatial`]),
//! the scenario resolved and run by the spatial runner ([`crate::spatial_run::run_spatial_into`])
//! into streaming sinks (no log kept), and the outcome written into the same [`CaseRow`] as a
//! planar case: status `ok`, `diverged` (with the reason, time and cause) or `error`; the
//! steady-state error |x(end) − x0 − Gd⁻¹ f| against the final tip load, RMS and max |e|, peak
//! torque, peak joint speed and torque use. The planar-only columns (w, the realized stiffness
//! and damping, the null-space audit, the overshoot, the settle time and the predicted error
//! of unmeasured forces) stay empty.

use std::path::Path;

use super::journal::{CaseMetrics, CaseRow};
use super::watch::Watch;
use crate::cosim::PlantKind;
use crate::scenario::spatial::SpatialScenario;
use crate::study::parameters;

/// Sets one study parameter on a spatial scenario.
///
/// # Errors
/// An unknown name, a law index out of range, or a parameter that does not apply to spatial
/// arms (the message names it).
pub fn apply_spatial(
    s: &mut SpatialScenario,
    name: &str,
    v: f64,
) -> Result<(), crate::invalid::Invalid> {
    let p = parameters::find(name)
        .ok_or_else(|| crate::invalid::Invalid(format!("unknown study parameter '{name}'")))?;
    if name == "controller" && crate::control::laws::names().get(v as usize).is_none() {
        return Err(crate::invalid::Invalid(format!(
            "controller #{v}: no such registered law"
        )));
    }
    p.apply_spatial(s, v)
}

/// Runs case `case` of a study on the spatial scenario `base` (read from `path`) with
/// `params` applied; `speed_bound` (rad/s) is the joint speed the case is watched against.
pub(crate) fn run_spatial_case(
    base: &SpatialScenario,
    path: &Path,
    case: usize,
    params: &[(String, f64)],
    speed_bound: f64,
) -> CaseRow {
    let mut row = CaseRow {
        case,
        params: params.to_vec(),
        status: "ok".to_string(),
        reason: None,
        diverged_at: None,
        metrics: CaseMetrics::default(),
        cause: None,
    };
    let error = |mut row: CaseRow, reason: String| {
        row.status = "error".into();
        row.reason = Some(reason);
        row
    };
    let mut s = base.clone();
    for (name, v) in params {
        if let Err(e) = apply_spatial(&mut s, name, *v) {
            return error(row, e.0);
        }
    }
    let r = match s.resolve(path, None) {
        Ok(r) => r,
        Err(e) => return error(row, e.to_string()),
    };
    let mut sinks = (
        crate::spatial_run::Metrics::default(),
        Watch::new(None, speed_bound),
    );
    let run = match crate::spatial_run::run_spatial_into(&r, PlantKind::Mujoco, &mut sinks) {
        Ok(run) => run,
        Err(e) => return error(row, e.to_string()),
    };
    let (metrics, watch) = &sinks;
    row.metrics.max_joint_speed = Some(watch.max_joint_speed());
    let limit: Option<Vec<f64>> = r
        .scenario
        .torque_limit
        .as_ref()
        .map(|l| match l.as_slice() {
            [v] => vec![*v; r.n()],
            l => l.to_vec(),
        });
    row.metrics.torque_use = watch.torque_use(limit.as_deref());
    row.metrics.peak_torque = metrics.peak_torque();
    if let Some(a) = &run.outcome.abort {
        row.status = "diverged".into();
        row.reason = Some(a.reason.clone());
        row.diverged_at = Some(a.time);
        row.cause = Some(watch.cause(&a.reason));
        return row;
    }
    if watch.exceeded().is_some() {
        row.cause = Some(watch.cause(""));
    }
    row.metrics.steady_state_error = Some(run.statics.error);
    row.metrics.rms_e = Some(metrics.rms_e());
    row.metrics.max_e = Some(metrics.max_e());
    row
}
