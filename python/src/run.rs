//! `cosim.run`: a scenario (with dotted-path `overrides` applied to its JSON before it is
//! checked) → one run per variant, in memory (nothing written: the summary `cosim run` would
//! write and every row of its `timeseries.csv`) or, with `out`, through `cosim run`'s own
//! writer (every standard output). The simulation runs with the GIL released.

use std::path::{Path, PathBuf};

use cosim::cosim::PlantKind;
use cosim::runner::{self, RunRequest};
use cosim::scenario::{Resolved, Scenario, ScenarioError};
use numpy::PyArrayMethods;
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::errors::Kind;
use crate::{Failure, py_to_json};

/// Applies `overrides` (dotted paths, `controller.kp_ctrl` or `forces.0.profile.value`, to
/// JSON values) to the scenario's JSON and parses it, so an override is checked as the file is
/// (unknown fields refused, the field named).
fn scenario_with(
    path: &Path,
    overrides: &[(String, serde_json::Value)],
) -> Result<Scenario, Failure> {
    if overrides.is_empty() {
        return Ok(Scenario::from_file(path)?);
    }
    let text = std::fs::read_to_string(path).map_err(|error| {
        Failure::from(ScenarioError::Io {
            path: path.to_path_buf(),
            error,
        })
    })?;
    let mut doc: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Failure::new(Kind::Scenario, format!("{}: {e}", path.display())))?;
    for (dotted, value) in overrides {
        let bad = |why: String| {
            Failure::new(
                Kind::Scenario,
                format!("{}: overrides['{dotted}']: {why}", path.display()),
            )
        };
        let keys: Vec<&str> = dotted.split('.').collect();
        if keys.iter().any(|k| k.is_empty()) {
            return Err(bad(
                "expected a dotted path of field names (e.g. controller.kp_ctrl)".into(),
            ));
        }
        let mut node = &mut doc;
        for (i, key) in keys.iter().enumerate() {
            let last = i + 1 == keys.len();
            node = match node {
                serde_json::Value::Object(map) => {
                    if last {
                        map.insert((*key).to_owned(), value.clone());
                        break;
                    }
                    map.entry((*key).to_owned())
                        .or_insert_with(|| serde_json::json!({}))
                }
                serde_json::Value::Array(list) => {
                    let len = list.len();
                    let idx: usize = key.parse().map_err(|_| {
                        bad(format!(
                            "'{key}' indexes a list: expected 0 to {}",
                            len.saturating_sub(1)
                        ))
                    })?;
                    let slot = list.get_mut(idx).ok_or_else(|| {
                        bad(format!("index {idx} is past the list's {len} items"))
                    })?;
                    if last {
                        *slot = value.clone();
                        break;
                    }
                    slot
                }
                other => {
                    return Err(bad(format!(
                        "'{}' is {other}, not an object or a list",
                        keys[..i].join(".")
                    )));
                }
            };
        }
    }
    Ok(Scenario::from_json(&doc.to_string(), path)?)
}

/// One run as Python receives it: (label, summary JSON, column names, rows, directory).
type RunTuple = (
    Option<String>,
    String,
    Vec<String>,
    Option<Vec<f64>>,
    Option<PathBuf>,
);

/// Runs `scenario`; returns a list of (label, summary JSON, columns, rows × columns array or
/// None, output directory or None), one per variant. `python/cosim/__init__.py` makes `Run`s.
#[pyfunction]
#[pyo3(signature = (scenario, *, model=None, controller_model=None, controller=None, plant="mujoco", out=None, overrides=None, figures=true, animation=true, strict=false, tip_site=None))]
#[allow(clippy::too_many_arguments)]
pub fn run<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    model: Option<PathBuf>,
    controller_model: Option<String>,
    controller: Option<String>,
    plant: &str,
    out: Option<PathBuf>,
    overrides: Option<Vec<(String, Bound<'py, PyAny>)>>,
    figures: bool,
    animation: bool,
    strict: bool,
    tip_site: Option<String>,
) -> PyResult<Bound<'py, PyList>> {
    let plant = match plant {
        "mujoco" => PlantKind::Mujoco,
        "analytic" => PlantKind::Analytic,
        p => {
            return Err(Failure::new(
                Kind::Scenario,
                format!("plant '{p}': expected 'mujoco' or 'analytic'"),
            )
            .into());
        }
    };
    let overrides = overrides
        .unwrap_or_default()
        .into_iter()
        .map(|(k, v)| Ok((k, py_to_json(&v)?)))
        .collect::<PyResult<Vec<_>>>()?;
    let runs: Vec<RunTuple> = py.detach(|| -> Result<Vec<RunTuple>, Failure> {
        let s = scenario_with(&scenario, &overrides)?;
        let mut resolved = runner::resolve_scenario(
            s,
            &scenario,
            model.as_deref(),
            controller_model.as_deref(),
            strict,
            tip_site.as_deref(),
        )?;
        if let Some(kind) = &controller {
            cosim::control::laws::find(kind).map_err(|e| {
                Failure::new(
                    Kind::Controller,
                    format!("{}: controller: {e}", scenario.display()),
                )
            })?;
        }
        match out {
            None => in_memory(&mut resolved, controller.as_deref(), plant),
            Some(out) => {
                let req = RunRequest {
                    scenario: scenario.clone(),
                    model: model.clone(),
                    controller_model: controller_model.clone(),
                    out,
                    plant,
                    controllers: controller.into_iter().collect(),
                    figures,
                    animation: figures && animation,
                    probe_logs: false,
                    strict,
                    tip_site: tip_site.clone(),
                };
                let set = runner::execute_resolved(&req, resolved)?;
                set.runs
                    .into_iter()
                    .map(|r| {
                        let text = serde_json::to_string(&r.summary)
                            .map_err(|e| Failure::new(Kind::Other, e.to_string()))?;
                        Ok((r.label, text, Vec::new(), None, Some(r.dir)))
                    })
                    .collect()
            }
        }
    })?;
    let list = PyList::empty(py);
    for (label, summary, columns, rows, dir) in runs {
        let width = columns.len();
        let data = match rows {
            Some(rows) => {
                let n = rows.len().checked_div(width).unwrap_or(0);
                let a = numpy::PyArray1::from_vec(py, rows);
                Some(a.reshape([n, width])?)
            }
            None => None,
        };
        list.append((label, summary, columns, data, dir))?;
    }
    Ok(list)
}

fn in_memory(
    resolved: &mut [(Option<String>, Resolved)],
    controller: Option<&str>,
    plant: PlantKind,
) -> Result<Vec<RunTuple>, Failure> {
    let mut runs = Vec::new();
    for (label, r) in resolved.iter_mut() {
        if let Some(kind) = controller {
            r.scenario.controller.kind = kind.to_owned();
        }
        let (summary, series) = runner::run_in_memory(r, plant)?;
        let text = serde_json::to_string(&summary)
            .map_err(|e| Failure::new(Kind::Other, e.to_string()))?;
        let mut rows = Vec::with_capacity(series.len() * series.width());
        for row in series.rows() {
            rows.extend_from_slice(row);
        }
        runs.push((
            label.clone(),
            text,
            series.columns().to_vec(),
            Some(rows),
            None,
        ));
    }
    Ok(runs)
}
