//! `report.html` of a spatial run: the planar page's counterpart ([`crate::io::html`]), with
//! its rules: one self-contained page, every picture inline as a data URI read back from the
//! run's folder (no link followed, no FIFO opened), every text from the input escaped
//! ([`esc`]; names with hidden characters shown as escapes), nothing loaded or executed but the
//! page's own check that marks a picture that fails to decode. It shows the status, the
//! command that reproduces the run, the statics against the law's prediction and the metrics
//! with units, the figures, what the controller's model does not know, the scenario as parsed
//! and the column table.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::io::html::{SELF_CHECK, STYLE, cell, esc, figure, num};
use crate::io::output::{OutputError, write_atomically};
use crate::record::ColumnDoc;
use crate::scenario::spatial::SpatialScenario;
use crate::spatial_run::SpatialSummary;

/// The pictures a spatial run page embeds, in order, with their captions.
const PICTURES: &[(&str, &str)] = &[
    (
        "animation.gif",
        "The arm over the run in the front view (the vertical plane through the base and x0) and the top view: tip trace, x0, x_imp, the forces' part in each view, a zoom on the tip.",
    ),
    (
        "response.png",
        "Each task component against the ideal impedance x_imp and the static target x0 + Gd⁻¹ f; the distance to the final position with the 2 % band; the tip load applied and measured; q − q* and ϑ̃. Load windows shaded.",
    ),
    (
        "timeseries.png",
        "x − x0, the tracking error e, the impedance error w (13) per task component, and the joint torques.",
    ),
    (
        "poses.png",
        "The arm at the events in the front and the top view, each above a zoom on the tip (x0, x0 + Gd⁻¹ f, the tip trace, the forces).",
    ),
];

/// The unit of a summary entry.
fn unit(key: &str) -> &'static str {
    match key {
        "simulated_time" | "physics_dt" => "s",
        "rms_e" | "max_e" | "statics.error" => "m (rad in a pose task)",
        "peak_tau" => "N m",
        "statics.x0" | "statics.displacement" | "statics.predicted" | "statics.final_x" => {
            "m, then rad"
        }
        "statics.task_force" => "N, then N m",
        _ => "",
    }
}

/// The summary's rows (metric, value, unit), the statics expanded, the long lists left to the
/// sections below.
fn summary_rows(summary: &SpatialSummary) -> Vec<(String, String, &'static str)> {
    let v = serde_json::to_value(summary).unwrap_or_default();
    let skip = [
        "columns",
        "unknowns",
        "reproduce",
        "files",
        "description",
        "abort",
        "scenario",
    ];
    let mut rows = Vec::new();
    for (k, v) in v.as_object().into_iter().flatten() {
        if skip.contains(&k.as_str()) {
            continue;
        }
        match v.as_object() {
            Some(inner) => {
                for (k2, v2) in inner {
                    let key = format!("{k}.{k2}");
                    let u = unit(&key);
                    rows.push((key, cell(v2), u));
                }
            }
            None => rows.push((k.clone(), cell(v), unit(k))),
        }
    }
    rows
}

/// Writes `dir/report.html` for a spatial run; the pictures are read from `dir` (those not
/// written are left out and the page says so).
///
/// # Errors
/// [`OutputError::Io`] naming the file.
pub fn write_spatial_report(
    dir: &Path,
    summary: &SpatialSummary,
    scenario: &SpatialScenario,
    columns: &[ColumnDoc],
) -> Result<PathBuf, OutputError> {
    let path = dir.join("report.html");
    let page = page(dir, summary, scenario, columns);
    write_atomically(&path, page.as_bytes()).map_err(|error| OutputError::Io {
        path: path.clone(),
        error,
    })?;
    Ok(path)
}

fn page(
    dir: &Path,
    summary: &SpatialSummary,
    scenario: &SpatialScenario,
    columns: &[ColumnDoc],
) -> String {
    let name = Path::new(&summary.scenario).file_name().map_or_else(
        || "cosim run".into(),
        |f| crate::io::display::visible(&f.to_string_lossy()),
    );
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
         <title>cosim: {}</title><style>{STYLE}</style></head><body>\n",
        esc(&name)
    );
    let status = match &summary.abort {
        Some(a) => format!("STOPPED at t = {:.4} s: {}", a.time, esc(&a.reason)),
        None => format!(
            "completed: {} s simulated, {} joints, {:?} task (m = {}), {} on the {:?} plant",
            num(summary.simulated_time),
            summary.joints,
            summary.task,
            summary.task_dimension,
            esc(&summary.controller),
            summary.plant
        ),
    };
    let class = if summary.abort.is_some() {
        "aborted"
    } else {
        "completed"
    };
    let _ = write!(
        h,
        "<h1>{}</h1>\n<p class=\"status {class}\">{status}</p>\n<p>{}</p>\n\
         <h2>Reproduce</h2>\n<pre class=\"cmd\">{}</pre>\n",
        esc(&name),
        esc(&summary.description),
        esc(&summary.reproduce)
    );
    h.push_str("<h2>Summary</h2>\n<table><tr><th>metric</th><th>value</th><th>unit</th></tr>\n");
    for (k, v, u) in summary_rows(summary) {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&k),
            esc(&v),
            esc(u)
        );
    }
    h.push_str("</table>\n<h2>Figures</h2>\n");
    let mut missing = Vec::new();
    for (file, caption) in PICTURES {
        match figure(dir, file, caption) {
            Some(f) => h.push_str(&f),
            None => missing.push(*file),
        }
    }
    if !missing.is_empty() {
        let _ = writeln!(
            h,
            "<p class=\"note\">Not written for this run: {}.</p>",
            esc(&missing.join(", "))
        );
    }
    tail(&mut h, summary, scenario, columns);
    h
}

/// What the controller does not know, the scenario and the columns, and the page's end.
fn tail(
    h: &mut String,
    summary: &SpatialSummary,
    scenario: &SpatialScenario,
    columns: &[ColumnDoc],
) {
    h.push_str("<h2>What the controller's model does not know about the plant</h2>\n");
    if summary.unknowns.is_empty() {
        h.push_str("<p>Nothing the pre-run report lists.</p>\n");
    } else {
        h.push_str("<ul>\n");
        for u in &summary.unknowns {
            let _ = writeln!(h, "<li>{}</li>", esc(u));
        }
        h.push_str("</ul>\n");
    }
    let text = serde_json::to_string_pretty(scenario).unwrap_or_default();
    let _ = write!(
        h,
        "<h2>Scenario</h2>\n<details open><summary>{}</summary><pre>{}</pre></details>\n",
        esc(&crate::io::display::visible(&summary.scenario)),
        esc(&text)
    );
    let _ = write!(
        h,
        "<h2>timeseries.csv columns</h2>\n<details><summary>{} columns</summary>\
         <table><tr><th>column</th><th>unit</th><th>meaning</th></tr>\n",
        columns.len()
    );
    for c in columns {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&c.name),
            esc(c.unit),
            esc(c.description)
        );
    }
    let _ = write!(
        h,
        "</table></details>\n<script>{SELF_CHECK}</script>\n</body></html>\n"
    );
}
