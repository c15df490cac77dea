//! `report.html`: one self-contained page per run — what ran (scenario, plant model, what the
//! controller's model does not know about the plant), how it went (status, the summary table
//! with units), the figures and the animation inline as data URIs, and the command that
//! reproduces it. Nothing is loaded from the network; the page works from a file, mailed or
//! archived. A small inline script marks any picture that fails to decode (and logs it to the
//! console), so a broken page says so.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use base64::Engine as _;

use crate::io::output::{OutputError, write_atomically};
use crate::io::report::Summary;
use crate::model::ChainParams;

/// The pictures a run page embeds, in order, with their captions.
const PICTURES: &[(&str, &str)] = &[
    (
        "animation.gif",
        "The arm over the run: tip trace, x0, the ideal tip x_imp, the forces (slow motion after each force edge).",
    ),
    (
        "response.png",
        "Tip x and y against the ideal impedance x_imp and the static target x0 + Gd⁻¹ f; distance to the final position with the 2 % settle band and the settle time; the tip force applied and measured; the posture error q − q* and ϑ̃. Force windows shaded.",
    ),
    (
        "errors.png",
        "Tracking error e = x − x_imp and impedance error w (13).",
    ),
    (
        "torques.png",
        "Task force τx, null-space torque τn and joint torque τ.",
    ),
    (
        "poses.png",
        "The arm at the events: before, into, during and after each force window, at the settle time and at the end.",
    ),
];

/// Escapes text for HTML element content and attribute values.
pub(crate) fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A JSON value in a table cell: numbers to 6 significant digits, lists inline.
pub(crate) fn cell(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => "n/a".to_string(),
        serde_json::Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), num),
        serde_json::Value::Array(a) => {
            let items: Vec<String> = a.iter().map(cell).collect();
            format!("[{}]", items.join(", "))
        }
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

pub(crate) fn num(x: f64) -> String {
    if x == 0.0 || (1e-3..1e5).contains(&x.abs()) {
        let s = format!("{x:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{x:.4e}")
    }
}

/// Where the controller's model and the plant differ, one line each (names as in the
/// scenario's `controller_params` / the MJCF; SI units).
fn model_gaps(summary: &Summary) -> Vec<String> {
    let r = &summary.reproduce;
    let mut gaps = Vec::new();
    compare_params(&r.controller_params, &r.plant_params, &mut gaps);
    // The pre-run report, less what the parameter comparison above already lists.
    for u in &summary.unknown_to_controller {
        if !matches!(u.feature, "damping" | "armature" | "gravity") {
            gaps.push(u.to_string());
        }
    }
    gaps
}

fn compare_params(ctrl: &ChainParams, plant: &ChainParams, gaps: &mut Vec<String>) {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()));
    if ctrl.links.len() != plant.links.len() {
        gaps.push(format!(
            "the controller's model has {} links, the plant {}",
            ctrl.links.len(),
            plant.links.len()
        ));
        return;
    }
    for k in 0..2 {
        if !close(ctrl.gravity[k], plant.gravity[k]) {
            gaps.push(format!(
                "gravity[{k}]: controller {} m/s², plant {} m/s²",
                num(ctrl.gravity[k]),
                num(plant.gravity[k])
            ));
        }
    }
    for (i, (c, p)) in ctrl.links.iter().zip(&plant.links).enumerate() {
        let l = i + 1;
        let scalars = [
            ("mass", c.mass, p.mass, "kg"),
            ("inertia", c.inertia, p.inertia, "kg m²"),
            ("offset", c.offset, p.offset, "rad"),
            ("armature", c.armature, p.armature, "kg m²"),
            ("damping", c.damping, p.damping, "N m s/rad"),
        ];
        for (name, a, b, unit) in scalars {
            if !close(a, b) {
                gaps.push(format!(
                    "link {l} {name}: controller {} {unit}, plant {} {unit}",
                    num(a),
                    num(b)
                ));
            }
        }
        for (name, a, b) in [("com", c.com, p.com), ("next", c.next, p.next)] {
            if !(close(a[0], b[0]) && close(a[1], b[1])) {
                gaps.push(format!(
                    "link {l} {name}: controller [{}, {}] m, plant [{}, {}] m",
                    num(a[0]),
                    num(a[1]),
                    num(b[0]),
                    num(b[1])
                ));
            }
        }
    }
}

/// Writes `dir/report.html` for one run. `command` is the command line that reproduces it;
/// the pictures are read from `dir` (those not written, e.g. under `--no-figures`, are left
/// out and the page says so).
///
/// # Errors
/// [`OutputError::Io`] naming the file.
pub fn write_run_report(
    dir: &Path,
    summary: &Summary,
    command: &str,
) -> Result<PathBuf, OutputError> {
    let path = dir.join("report.html");
    let page = run_page(dir, summary, command);
    write_atomically(&path, page.as_bytes()).map_err(|error| OutputError::Io {
        path: path.clone(),
        error,
    })?;
    Ok(path)
}

fn run_page(dir: &Path, summary: &Summary, command: &str) -> String {
    let r = &summary.reproduce;
    // Names from the user are shown with hidden characters (bidi overrides) as escapes.
    let name = Path::new(&r.scenario_file).file_name().map_or_else(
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
    let _ = write!(
        h,
        "<h1>{}</h1>\n<p class=\"status {}\">{}</p>\n<p>{}</p>\n",
        esc(&name),
        summary.status,
        match &summary.abort {
            Some(a) => format!("STOPPED at t = {:.4} s: {}", a.time, esc(&a.reason)),
            None => format!(
                "completed: {} s simulated, {} rows",
                num(summary.metrics.simulated_time),
                summary.metrics.rows
            ),
        },
        esc(&summary.description)
    );
    let _ = write!(
        h,
        "<h2>Reproduce</h2>\n<pre class=\"cmd\">{}</pre>\n",
        esc(command)
    );

    h.push_str("<h2>Summary</h2>\n<table><tr><th>metric</th><th>value</th><th>unit</th></tr>\n");
    let metrics = serde_json::to_value(&summary.metrics).unwrap_or_default();
    if let Some(m) = metrics.as_object() {
        for (k, v) in m {
            match v.as_object() {
                Some(inner) => {
                    for (k2, v2) in inner {
                        let key = format!("{k}.{k2}");
                        let unit = summary
                            .metric_units
                            .get(key.as_str())
                            .copied()
                            .unwrap_or("");
                        let _ = writeln!(
                            h,
                            "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
                            esc(&key),
                            esc(&cell(v2)),
                            esc(unit)
                        );
                    }
                }
                None => {
                    let unit = summary.metric_units.get(k.as_str()).copied().unwrap_or("");
                    let _ = writeln!(
                        h,
                        "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
                        esc(k),
                        esc(&cell(v)),
                        esc(unit)
                    );
                }
            }
        }
    }
    h.push_str("</table>\n");
    if let Some(a) = &summary.analysis {
        let text = serde_json::to_string_pretty(a).unwrap_or_default();
        let _ = writeln!(
            h,
            "<details><summary>Realized impedance and null-space audit</summary><pre>{}</pre></details>",
            esc(&text)
        );
    }

    h.push_str("<h2>Figures</h2>\n");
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

    h.push_str("<h2>Plant and controller model</h2>\n<table>\n");
    let rows = [
        ("plant", format!("{:?}", r.plant)),
        ("model file", crate::io::display::visible(&r.model_file)),
        ("model SHA-256", r.model_sha256.clone()),
        ("MuJoCo", r.mujoco_version.clone()),
        ("integrator", r.integrator.to_string()),
        ("physics step", format!("{} s", num(r.physics_dt))),
        (
            "control period",
            format!("{} s ({} steps)", num(r.control_period), r.control_every),
        ),
        ("controller", r.scenario.controller.kind.clone()),
        ("q0", format!("{:?} rad", r.q0)),
    ];
    for (k, v) in rows {
        let _ = writeln!(h, "<tr><td>{}</td><td>{}</td></tr>", esc(k), esc(&v));
    }
    h.push_str("</table>\n<h3>What the controller's model does not know about the plant</h3>\n");
    let gaps = model_gaps(summary);
    if gaps.is_empty() {
        h.push_str(
            "<p>Nothing: the controller's analytic model has the plant's parameters exactly \
             (within 1e-12), and the plant has nothing its model lacks (no joint limits, friction, stiffness, constraints, tendons, fluid, contacts or actuator limits).</p>\n",
        );
    } else {
        h.push_str("<ul>\n");
        for g in &gaps {
            let _ = writeln!(h, "<li>{}</li>", esc(g));
        }
        h.push_str("</ul>\n");
    }

    let scenario = serde_json::to_string_pretty(&r.scenario).unwrap_or_default();
    let _ = write!(
        h,
        "<h2>Scenario</h2>\n<details open><summary>{} (every default explicit)</summary><pre>{}</pre></details>\n",
        esc(&crate::io::display::visible(&r.scenario_file)),
        esc(&scenario)
    );
    h.push_str("<h2>timeseries.csv columns</h2>\n<details><summary>");
    let _ = write!(h, "{} columns", summary.columns.len());
    h.push_str("</summary><table><tr><th>column</th><th>unit</th><th>meaning</th></tr>\n");
    for c in &summary.columns {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&c.name),
            esc(c.unit),
            esc(c.description)
        );
    }
    h.push_str("</table></details>\n");
    let _ = write!(h, "<script>{SELF_CHECK}</script>\n</body></html>\n");
    h
}

/// `dir/file` as an inline `<figure>` with its caption, or `None` when it was not written.
pub(crate) fn figure(dir: &Path, file: &str, caption: &str) -> Option<String> {
    // Read back without following a link or opening a FIFO planted under the name.
    let bytes = crate::io::files::read_bounded(&dir.join(file), crate::io::files::PAGE_PART_LIMIT)
        .ok()??;
    let mime = if file.ends_with(".gif") {
        "image/gif"
    } else {
        "image/png"
    };
    let data = base64::engine::general_purpose::STANDARD.encode(&bytes);
    Some(format!(
        "<figure><img data-name=\"{}\" alt=\"{}\" src=\"data:{mime};base64,{data}\">\
         <figcaption>{}: {}</figcaption></figure>\n",
        esc(file),
        esc(caption),
        esc(file),
        esc(caption)
    ))
}

pub(crate) const STYLE: &str = "body{font-family:system-ui,sans-serif;max-width:1280px;margin:2em auto;\
padding:0 1em;color:#222}h1{margin-bottom:.2em}table{border-collapse:collapse;margin:.5em 0}\
td,th{border:1px solid #ccc;padding:.25em .6em;text-align:left;font-variant-numeric:tabular-nums}\
th{background:#f3f3f3}pre{background:#f7f7f7;padding:.6em;overflow-x:auto}\
pre.cmd{font-size:1.05em}figure{margin:1em 0}img{max-width:100%;height:auto;\
border:1px solid #ddd}figcaption{color:#555;font-size:.95em}.status{font-weight:bold}\
.status.aborted{color:#b00}.status.completed{color:#060}.note{color:#a60}";

/// Marks pictures that failed to decode, and logs them to the console.
pub(crate) const SELF_CHECK: &str = "window.addEventListener('load',function(){\
var imgs=Array.prototype.slice.call(document.images);\
var bad=imgs.filter(function(i){return !(i.complete&&i.naturalWidth>0);});\
document.body.setAttribute('data-images',String(imgs.length));\
document.body.setAttribute('data-broken',String(bad.length));\
bad.forEach(function(i){i.style.outline='3px solid red';\
console.error('cosim report: image failed to load: '+i.getAttribute('data-name'));});});";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_numbers_are_short() {
        assert_eq!(esc("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        assert_eq!(num(0.1), "0.1");
        assert_eq!(num(1867.25), "1867.25");
        assert_eq!(num(1.6e-8), "1.6000e-8");
        assert_eq!(cell(&serde_json::json!([1.0, null])), "[1, n/a]");
    }

    #[test]
    fn parameter_gaps_are_named_with_units() {
        let a = ChainParams::table1();
        let mut b = a.clone();
        b.links[2].mass += 1.0;
        b.links[0].com[0] += 0.01;
        let mut gaps = Vec::new();
        compare_params(&a, &b, &mut gaps);
        assert_eq!(gaps.len(), 2, "{gaps:?}");
        assert!(
            gaps[0].contains("link 1 com: controller [0.8, 0] m, plant [0.81, 0] m"),
            "{gaps:?}"
        );
        assert!(
            gaps[1].contains("link 3 mass: controller 2 kg, plant 3 kg"),
            "{gaps:?}"
        );
        let mut none = Vec::new();
        compare_params(&a, &a, &mut none);
        assert!(none.is_empty());
    }
}
