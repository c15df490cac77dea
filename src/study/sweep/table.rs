//! The sweep's table and report: `sweep.csv`, `sweep.json`, the figure and `report.md`, in case
//! order.

use crate::io::markdown::{code, text};
use crate::io::output::write_atomically;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::SweepError;
use super::journal::{CaseMetrics, CaseRow, SweepMeta, io_err};

/// A metric column: header (name and unit) and how to read it from a row.
pub(super) type MetricColumn = (&'static str, fn(&CaseMetrics) -> Option<f64>);

pub(super) fn metric_columns() -> Vec<MetricColumn> {
    vec![
        ("rms_e_m", |m| m.rms_e),
        ("max_e_m", |m| m.max_e),
        ("rms_w_N", |m| m.rms_w),
        ("max_w_after_transient_N", |m| m.max_w),
        ("steady_state_error_m", |m| m.steady_state_error),
        ("predicted_error_m", |m| m.predicted_error),
        ("peak_torque_Nm", |m| m.peak_torque),
        ("settle_time_s", |m| m.settle_time),
        ("stiffness_x_N_per_m", |m| m.stiffness_x),
        ("stiffness_y_N_per_m", |m| m.stiffness_y),
        ("damping_x_Ns_per_m", |m| m.damping_x),
        ("damping_y_Ns_per_m", |m| m.damping_y),
        ("posture_drift_rad", |m| m.posture_drift),
        ("null_tip_drift_m", |m| m.null_tip_drift),
        ("null_motion_rad", |m| m.null_motion),
        ("overshoot", |m| m.overshoot),
        ("torque_use", |m| m.torque_use),
        ("max_joint_speed_rad_per_s", |m| m.max_joint_speed),
    ]
}

fn fmt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| format!("{x:e}"))
}

pub(super) fn write_table(
    out: &Path,
    meta: &SweepMeta,
    rows: &[CaseRow],
) -> Result<Vec<PathBuf>, SweepError> {
    let csv_path = out.join("sweep.csv");
    // Built in memory (a row is a few hundred bytes, the cases are bounded) and renamed into
    // place: an interrupted write leaves no torn table under the final name.
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = vec!["case".into()];
    header.extend(meta.param_names());
    header.extend(["status".into(), "diverged_at_s".into()]);
    header.extend(metric_columns().iter().map(|(n, _)| n.to_string()));
    header.extend(["class", "failed", "cause", "cause_detail", "reason"].map(String::from));
    w.write_record(&header).map_err(|e| io_err(&csv_path, e))?;
    for r in rows {
        let mut rec: Vec<String> = vec![r.case.to_string()];
        rec.extend(
            r.params
                .iter()
                .enumerate()
                .map(|(k, (_, v))| meta.label(k, *v)),
        );
        rec.push(r.status.clone());
        rec.push(fmt(r.diverged_at));
        rec.extend(metric_columns().iter().map(|(_, f)| fmt(f(&r.metrics))));
        let k = meta.classify(r);
        rec.push(k.class.to_string());
        rec.push(k.failed.join(" "));
        rec.push(
            r.cause
                .as_ref()
                .map_or_else(String::new, |c| c.kind.clone()),
        );
        rec.push(
            r.cause
                .as_ref()
                .map_or_else(String::new, |c| c.detail.clone()),
        );
        rec.push(r.reason.clone().unwrap_or_default());
        w.write_record(&rec).map_err(|e| io_err(&csv_path, e))?;
    }
    let bytes = w.into_inner().map_err(|e| io_err(&csv_path, e.error()))?;
    write_atomically(&csv_path, &bytes).map_err(|e| io_err(&csv_path, e))?;
    let json_path = out.join("sweep.json");
    let summary = super::montecarlo::summarize(meta, rows, &metric_columns());
    let doc = match &summary {
        Some(sum) => serde_json::json!({ "meta": meta, "summary": sum, "rows": rows }),
        None => serde_json::json!({ "meta": meta, "rows": rows }),
    };
    write_atomically(
        &json_path,
        (serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n").as_bytes(),
    )
    .map_err(|e| io_err(&json_path, e))?;
    let mut files = vec![csv_path, json_path];
    if let Some(sum) = &summary {
        // A Monte-Carlo sweep has no grid to draw: its report is the numbers.
        let md = out.join("report.md");
        write_atomically(&md, monte_carlo_report(meta, sum).as_bytes())
            .map_err(|e| io_err(&md, e))?;
        files.push(md);
        return Ok(files);
    }
    let png = out.join("sweep.png");
    let drew = super::figure::draw(meta, rows, &png);
    if let Err(e) = drew {
        // The figure's error names the file already.
        return Err(SweepError::Output(e.to_string()));
    }
    files.push(png);
    let md = out.join("report.md");
    write_atomically(&md, report_markdown(meta, rows).as_bytes()).map_err(|e| io_err(&md, e))?;
    files.push(md);
    Ok(files)
}

/// The class, with the criteria that failed or the cause of a divergence.
fn class_cell(meta: &SweepMeta, r: &CaseRow) -> String {
    let k = meta.classify(r);
    match (&r.cause, k.class) {
        (Some(c), "unstable") => format!("unstable ({})", c.kind),
        (_, "degraded") => format!("degraded ({})", k.failed.join(", ")),
        (_, c) => c.to_string(),
    }
}

/// The thresholds beside the tolerance, as a sentence (empty when there are none).
fn criteria_text(c: &super::criteria::Criteria) -> String {
    use super::criteria::TorqueBound;
    let mut parts = Vec::new();
    if let Some(v) = c.transient {
        parts.push(format!("max |x − x_imp| ≤ {v} m"));
    }
    if let Some(v) = c.overshoot {
        parts.push(format!("overshoot ≤ {v} of |Gd⁻¹ f|"));
    }
    if let Some(v) = c.settle_time {
        parts.push(format!("settle time ≤ {v} s"));
    }
    match c.peak_torque {
        Some(TorqueBound::Value(v)) => parts.push(format!("peak |τ| ≤ {v} N m")),
        Some(TorqueBound::Named(_)) => {
            parts.push("commanded torque within the scenario's torque_limit".into())
        }
        None => {}
    }
    let speed = format!(
        " A case whose joints pass {} rad/s is unstable.",
        c.joint_speed_bound()
    );
    if parts.is_empty() {
        speed
    } else {
        format!(" Also: {}.{speed}", parts.join("; "))
    }
}

fn monte_carlo_report(meta: &SweepMeta, sum: &super::montecarlo::MonteCarloSummary) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Monte-Carlo sweep report\n");
    let _ = writeln!(
        s,
        "Scenario {}{}; tolerance: steady-state error against the ideal impedance (|x(end) − x0 − Gd⁻¹ f|) ≤ {} m.\n",
        code(&meta.scenario),
        meta.controller
            .as_ref()
            .map_or_else(String::new, |k| format!(", controller `{k}`")),
        meta.tolerance
    );
    s.push_str(&probes_note(meta));
    s.push_str(&sum.markdown());
    s
}

/// Says when the scenario's analysis probes were skipped (their columns are then empty).
fn probes_note(meta: &SweepMeta) -> String {
    if !meta.probes_skipped {
        return String::new();
    }
    let why = if meta.sampling.is_some() {
        "a Monte-Carlo sweep's default: its summary and criteria read none of them; `--probes` runs them"
    } else {
        "`--no-probes`"
    };
    format!(
        "The scenario's analysis probes (realized impedance, null-space audit) were not run ({why}): the stiffness, damping, posture-drift and null-space columns are empty.\n\n"
    )
}

/// The short markdown report: how many cases are within tolerance, degraded, unstable; where
/// the boundaries lie; prediction and measurement side by side.
pub fn report_markdown(meta: &SweepMeta, rows: &[CaseRow]) -> String {
    let tol = meta.tolerance;
    let class = |r: &CaseRow| meta.classify(r).class;
    let mut s = String::new();
    let _ = writeln!(s, "# Sweep report\n");
    let _ = writeln!(
        s,
        "Scenario {}; {} cases over {}.",
        code(&meta.scenario),
        rows.len(),
        meta.vary
            .iter()
            .map(|v| format!("{} = {}..{} ({} values)", code(&v.name), v.lo, v.hi, v.n))
            .collect::<Vec<_>>()
            .join(" × ")
    );
    let _ = writeln!(
        s,
        "Tolerance: steady-state error against the ideal impedance (|x(end) − x0 − Gd⁻¹ f|) ≤ {tol} m.{}\n",
        criteria_text(&meta.criteria())
    );
    s.push_str(&probes_note(meta));
    for c in ["within tolerance", "degraded", "unstable", "error"] {
        let n = rows.iter().filter(|r| class(r) == c).count();
        let _ = writeln!(s, "- **{c}**: {n} case(s)");
    }
    let _ = writeln!(s);
    if let Some(first_bad) = rows.iter().find(|r| class(r) != "within tolerance") {
        let _ = writeln!(
            s,
            "First case outside tolerance (grid order): {} ({}): {}.\n",
            first_bad.case,
            text(
                &first_bad
                    .params
                    .iter()
                    .zip(&meta.vary)
                    .map(|((n, v), vary)| format!("{n} = {}", vary.label(*v)))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            text(&match &first_bad.cause {
                Some(c) => format!("{}: {}", c.kind, c.detail),
                None => first_bad.reason.clone().unwrap_or_else(|| format!(
                    "failed {}; steady-state error {}",
                    meta.classify(first_bad).failed.join(", "),
                    fmt(first_bad.metrics.steady_state_error)
                )),
            })
        );
    }
    let _ = writeln!(
        s,
        "| case | {} | class | steady-state error (m) | predicted (m) | max e (m) | stiffness x, y (N/m) | posture drift (rad) | null-space tip drift (m) |",
        meta.vary
            .iter()
            .map(|v| text(&v.name))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(
        s,
        "|---|{}---|---|---|---|---|---|---|",
        "---|".repeat(meta.vary.len())
    );
    let g = |v: Option<f64>| v.map_or_else(|| "—".to_string(), |x| format!("{x:.3e}"));
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {}, {} | {} | {} |",
            r.case,
            r.params
                .iter()
                .zip(&meta.vary)
                .map(|((_, v), vary)| text(&vary.label(*v)))
                .collect::<Vec<_>>()
                .join(" | "),
            text(&class_cell(meta, r)),
            g(r.metrics.steady_state_error),
            g(r.metrics.predicted_error),
            g(r.metrics.max_e),
            g(r.metrics.stiffness_x),
            g(r.metrics.stiffness_y),
            g(r.metrics.posture_drift),
            g(r.metrics.null_tip_drift)
        );
    }
    let _ = writeln!(
        s,
        "\n`predicted` is the law's static error under unmeasured static forces (docs/controllers.md): with f_u = −J#ᵀ(g_plant − g_model) at the final configuration, (Kp_ctrl Υ)⁻¹ f_u for the paper's law (m g / (Kp_ctrl Υ) for a tip payload), Gd⁻¹ Md Λ⁻¹ f_u for osc-impedance, Gd⁻¹ f_u for jt-impedance, none for pd-gravity; dry friction and dynamics are not in it."
    );
    s
}
