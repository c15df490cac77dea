//! `cosim run`: scenario file → resolved runs (one, or one per variant) → loop → outputs.

use std::path::{Path, PathBuf};

use crate::cosim::{self, PlantKind, RunOutput, SetupError};
use crate::io::output::{self, DirLock, LockError, OutputError, Written};
use crate::io::report::{self, Summary};
use crate::record::metrics::MetricsSink;
use crate::record::{CsvSink, MemorySink};
use crate::scenario::{Scenario, ScenarioError};

/// Why `cosim run` failed before producing results.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The run could not start.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// Outputs could not be written (before anything was simulated: the directory).
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Another process writes to the output directory.
    #[error(transparent)]
    Lock(#[from] LockError),
    /// Something was simulated, but its outputs could not be written (a full disk, a
    /// directory removed under the run): no `summary.json` claims the run completed.
    #[error("simulated, but the outputs could not be written: {0}")]
    NotWritten(String),
    /// A request this kind of scenario does not support (yet).
    #[error("{0}")]
    Unsupported(String),
    /// Several controllers asked of a scenario that already has variants.
    #[error(
        "{}: the scenario has {variants} variants; compare controllers on a scenario without variants (or run one controller)",
        .path.display()
    )]
    VariantsAndControllers {
        /// Scenario file.
        path: PathBuf,
        /// Its variants.
        variants: usize,
    },
}

/// What to run.
#[derive(Debug, Clone)]
pub struct RunRequest {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Plant model replacing the scenario's.
    pub model: Option<PathBuf>,
    /// Controller model replacing the scenario's `controller_model` (`from-mjcf`, `table1` or a
    /// parameter file relative to the working directory).
    pub controller_model: Option<String>,
    /// Output directory.
    pub out: PathBuf,
    /// Plant kind.
    pub plant: PlantKind,
    /// Control laws replacing the scenario's `controller.kind` (empty: the scenario's). With
    /// more than one, each runs in its own sub-directory and they are compared.
    pub controllers: Vec<String>,
    /// Draw figures.
    pub figures: bool,
    /// Write the arm animation (`animation.gif`).
    pub animation: bool,
    /// Write the analysis probe runs as time series of their own
    /// (`probe-realized-impedance.csv`, `probe-null-space-audit.csv`).
    pub probe_logs: bool,
    /// Refuse plants with features the controller's model lacks (`--strict`; the scenario's
    /// `strict` does the same).
    pub strict: bool,
    /// The plant's tip site replacing the scenario's `plant.tip_site` (`--tip-site`).
    pub tip_site: Option<String>,
}

/// One finished run.
#[derive(Debug, Clone)]
pub struct RunRecord {
    /// Variant label, if the scenario has variants.
    pub label: Option<String>,
    /// Its summary.
    pub summary: Summary,
    /// Where it was written.
    pub dir: PathBuf,
    /// What was written.
    pub written: Written,
}

/// Every run of a request.
#[derive(Debug, Clone)]
pub struct RunSet {
    /// The runs, in scenario order.
    pub runs: Vec<RunRecord>,
    /// The force-level comparison figure, for scenarios with variants.
    pub comparison: Option<PathBuf>,
}

impl RunError {
    /// Whether the run simulated before it failed ([`RunError::NotWritten`]): the CLI then
    /// exits with its own code instead of "bad input, nothing simulated".
    pub fn simulated(&self) -> bool {
        matches!(self, RunError::NotWritten(_))
    }
}

impl RunSet {
    /// Whether any run stopped early.
    pub fn any_aborted(&self) -> bool {
        self.runs.iter().any(|r| r.summary.abort.is_some())
    }
}

/// Parses, validates and resolves a scenario into its runs (the variants expanded).
///
/// # Errors
/// The first invalid field.
pub fn resolve_all(
    path: &Path,
    model: Option<&Path>,
) -> Result<Vec<(Option<String>, crate::scenario::Resolved)>, ScenarioError> {
    resolve_all_with(path, model, None, false, None)
}

/// [`resolve_all`] with the controller model overridden (see [`RunRequest::controller_model`]),
/// with `strict`, the scenario's `strict` set, and with `tip_site`, the plant's tip site.
///
/// # Errors
/// The first invalid field.
pub fn resolve_all_with(
    path: &Path,
    model: Option<&Path>,
    controller_model: Option<&str>,
    strict: bool,
    tip_site: Option<&str>,
) -> Result<Vec<(Option<String>, crate::scenario::Resolved)>, ScenarioError> {
    resolve_scenario(
        Scenario::from_file(path)?,
        path,
        model,
        controller_model,
        strict,
        tip_site,
    )
}

/// [`resolve_all_with`] on a scenario already parsed (from `path`, which names it in errors and
/// anchors its relative paths): what a caller that edits the scenario before running it (the
/// Python package's `overrides`) resolves.
///
/// # Errors
/// The first invalid field.
pub fn resolve_scenario(
    mut s: Scenario,
    path: &Path,
    model: Option<&Path>,
    controller_model: Option<&str>,
    strict: bool,
    tip_site: Option<&str>,
) -> Result<Vec<(Option<String>, crate::scenario::Resolved)>, ScenarioError> {
    s.strict |= strict;
    if let Some(site) = tip_site {
        s.plant.tip_site = site.to_string();
    }
    if let Some(cm) = controller_model {
        s.controller_model = match cm {
            "from-mjcf" | "table1" => cm.to_string(),
            // Given on the command line: relative to the working directory, not the scenario.
            file => std::path::absolute(file)
                .map_or_else(|_| file.to_string(), |p| p.display().to_string()),
        };
    }
    if s.variants.is_empty() {
        return Ok(vec![(None, s.resolve(path, model)?)]);
    }
    let mut labels = std::collections::HashSet::new();
    let mut out = Vec::new();
    for (i, v) in s.variants.iter().enumerate() {
        // A label names a sub-directory of --out: "." or ".." would write into --out itself
        // or its parent.
        // A folder name has at most 255 bytes; keep well inside it.
        if v.slug().len() > MAX_LABEL_BYTES {
            return Err(ScenarioError::Invalid {
                path: path.to_path_buf(),
                field: format!("variants[{i}].label"),
                message: format!(
                    "a label of {} bytes names a sub-directory of --out; expected at most {MAX_LABEL_BYTES}",
                    v.slug().len()
                ),
            });
        }
        if v.slug().is_empty() || v.slug().chars().all(|c| c == '.') || !labels.insert(v.slug()) {
            return Err(ScenarioError::Invalid {
                path: path.to_path_buf(),
                field: format!("variants[{i}].label"),
                message: format!(
                    "'{}': labels must be non-empty and distinct, and name a sub-directory of --out (not '.' or '..')",
                    v.label
                ),
            });
        }
        let mut one = s.clone();
        one.forces = v.forces.clone();
        one.variants.clear();
        let r = one.resolve(path, model).map_err(|e| match e {
            ScenarioError::Invalid {
                path,
                field,
                message,
            } if field.starts_with("forces") => ScenarioError::Invalid {
                path,
                field: format!("variants[{i}].{field}"),
                message,
            },
            e => e,
        })?;
        out.push((Some(v.label.clone()), r));
    }
    Ok(out)
}

/// The longest variant label (as its folder name, in bytes): file systems allow 255.
pub const MAX_LABEL_BYTES: usize = 100;

/// Runs a request and writes every output; the output directory is checked before any
/// simulation starts.
///
/// # Errors
/// [`RunError`]; a run that stops early is not an error (its summary says why).
pub fn execute(req: &RunRequest) -> Result<RunSet, RunError> {
    execute_resolved(req, resolve_request(req)?)
}

/// The runs of `req`, resolved (for the pre-run report before [`execute_resolved`]).
///
/// # Errors
/// As [`resolve_all_with`].
pub fn resolve_request(
    req: &RunRequest,
) -> Result<Vec<(Option<String>, crate::scenario::Resolved)>, ScenarioError> {
    resolve_all_with(
        &req.scenario,
        req.model.as_deref(),
        req.controller_model.as_deref(),
        req.strict,
        req.tip_site.as_deref(),
    )
}

/// [`execute`] on runs already resolved by [`resolve_request`].
///
/// # Errors
/// As [`execute`].
pub fn execute_resolved(
    req: &RunRequest,
    mut resolved: Vec<(Option<String>, crate::scenario::Resolved)>,
) -> Result<RunSet, RunError> {
    // The law does not change how a scenario resolves, only what runs on it.
    match req.controllers.as_slice() {
        [] => {}
        [kind] => {
            for (_, r) in &mut resolved {
                r.scenario.controller.kind = kind.clone();
            }
        }
        kinds => {
            if resolved.len() > 1 || resolved.iter().any(|(l, _)| l.is_some()) {
                return Err(RunError::VariantsAndControllers {
                    path: req.scenario.clone(),
                    variants: resolved.len(),
                });
            }
            let (_, base) = resolved.remove(0);
            for kind in kinds {
                let mut r = base.clone();
                r.scenario.controller.kind = kind.clone();
                resolved.push((Some(kind.clone()), r));
            }
        }
    }
    let comparing_controllers = req.controllers.len() > 1;
    // Inputs a run's files must not replace: the scenario, the plant models, a controller
    // parameter file.
    let mut inputs: Vec<&Path> = vec![&req.scenario];
    inputs.extend(resolved.iter().map(|(_, r)| r.model_path.as_path()));
    let cm = req.controller_model.as_deref().map(Path::new);
    inputs.extend(cm);
    let owns = |name: &str| output::RUN_FILES.contains(&name);
    let _lock: DirLock = output::prepare(&req.out, "run", &owns, &inputs)?;
    // An earlier run's files are removed from every directory before the first simulation, so
    // none of them sits beside this run's (or stands in for a file this run fails to write).
    output::remove_run_files(&req.out)?;
    let dirs: Vec<PathBuf> = resolved
        .iter()
        .map(|(label, _)| match label {
            Some(l) => req.out.join(crate::scenario::slug(l)),
            None => req.out.clone(),
        })
        .collect();
    for dir in &dirs {
        output::ensure_writable_dir(dir)?;
        output::claim(dir, "run", &owns, &inputs)?;
        output::remove_run_files(dir)?;
    }
    let mut runs = Vec::new();
    let mut logs: Vec<(String, RunOutput)> = Vec::new();
    for ((label, r), dir) in resolved.iter().zip(dirs) {
        let command = command_line(
            req,
            r,
            if label.is_some() && !comparing_controllers {
                &req.out
            } else {
                &dir
            },
        );
        let (out, summary, written) = stream_run(r, req, &dir, &command)?;
        if let Some(l) = label {
            logs.push((l.clone(), out));
        }
        runs.push(RunRecord {
            label: label.clone(),
            summary,
            dir,
            written,
        });
    }
    let not_written = |e: RunError| RunError::NotWritten(e.to_string());
    let comparison = if comparing_controllers {
        Some(compare_controllers(&req.out, &runs, &logs, req.figures).map_err(not_written)?)
    } else if logs.is_empty() || !req.figures {
        None
    } else {
        let p = req.out.join("force_levels.png");
        let refs: Vec<(String, &crate::record::TimeSeries)> =
            logs.iter().map(|(l, o)| (l.clone(), &o.log)).collect();
        output::draw_atomically(&p, |tmp| {
            crate::io::figures::force_levels_figure(
                &refs,
                "Force-level comparison (Figs. 6-7): e, w and tip displacement",
                tmp,
            )
            .map_err(|e| OutputError::Plot(e.to_string()))
        })
        .map_err(|e| not_written(e.into()))?;
        Some(p)
    };
    Ok(RunSet { runs, comparison })
}

/// The command line that reproduces a run of `req` (with `r`'s law) into `out`.
fn command_line(req: &RunRequest, r: &crate::scenario::Resolved, out: &Path) -> String {
    fn quote(s: &str) -> String {
        crate::io::display::shell_quote(std::ffi::OsStr::new(s))
    }
    // Paths shown losslessly: bytes that are not UTF-8 and bidi controls as `$'…'` escapes.
    let path = |p: &Path| crate::io::display::shell_quote(p.as_os_str());
    let mut c = format!("cosim run --scenario {}", path(&req.scenario));
    if let Some(m) = &req.model {
        c += &format!(" --model {}", path(m));
    }
    if let Some(cm) = &req.controller_model {
        c += &format!(" --controller-model {}", quote(cm));
    }
    if req.plant == PlantKind::Analytic {
        c += " --plant analytic";
    }
    if req.strict {
        c += " --strict";
    }
    if let Some(site) = &req.tip_site {
        c += &format!(" --tip-site {}", quote(site));
    }
    if !req.controllers.is_empty() {
        c += &format!(" --controller {}", r.scenario.controller.kind);
    }
    if !req.figures {
        c += " --no-figures";
    } else if !req.animation {
        c += " --no-animation";
    }
    if req.probe_logs {
        c += " --probe-logs";
    }
    c + &format!(" --out {}", path(out))
}

/// Rows kept in memory per run for its figures: beyond this a run's figure copy is a min/max
/// envelope (a figure is about 1000 px wide, so 20 000 rows still give 20 per pixel column).
pub const FIGURE_ROWS: usize = 20_000;

/// One run, streamed: rows go to `timeseries.csv` as they are made, into the metrics and into a
/// bounded copy for the figures, so memory does not grow with the run's length. The directory
/// was emptied of an earlier run's files ([`output::remove_run_files`]); the CSV is renamed into
/// place when the loop ends, the figures as each is drawn, and `summary.json` is written last,
/// so a run that does not finish never leaves a summary, and a summary only describes files
/// that are complete.
fn stream_run(
    r: &crate::scenario::Resolved,
    req: &RunRequest,
    dir: &Path,
    command: &str,
) -> Result<(RunOutput, Summary, Written), RunError> {
    let csv_path = dir.join("timeseries.csv");
    let mut sinks = (
        CsvSink::new(&csv_path),
        MetricsSink::new(report::metrics_spec(r)),
        MemorySink::decimated(if req.figures { FIGURE_ROWS } else { 4 }),
    );
    let outcome = cosim::run_into(r, req.plant, &mut sinks).map_err(|e| {
        if e.simulated() {
            RunError::NotWritten(e.to_string())
        } else {
            e.into()
        }
    })?;
    let (_, metrics, figure_copy) = sinks;
    let (summary, probe_logs) = summarize(
        r,
        req.plant,
        &metrics,
        outcome.abort.as_ref(),
        req.probe_logs,
    );
    let out = RunOutput {
        log: figure_copy.into_series(),
        poses: outcome.poses,
        abort: outcome.abort,
        n: r.n(),
    };
    let mut written = Written {
        files: vec![csv_path],
        ..Written::default()
    };
    let not_written = |e: OutputError| RunError::NotWritten(e.to_string());
    for p in &probe_logs {
        let path = dir.join(format!("probe-{}.csv", p.name));
        output::write_csv(&path, &p.output).map_err(not_written)?;
        written.files.push(path);
    }
    output::write_figures(dir, &out, &summary, req.figures, &mut written).map_err(not_written)?;
    if req.animation {
        output::write_animation(dir, &out, &summary, &mut written).map_err(not_written)?;
    }
    written
        .files
        .push(crate::io::html::write_run_report(dir, &summary, command).map_err(not_written)?);
    let s = dir.join("summary.json");
    output::write_summary(&s, &summary).map_err(not_written)?;
    written.files.push(s);
    Ok((out, summary, written))
}

/// The summary of one run from its metrics (with the analysis probes of a completed run that
/// asks for them), and the probes' own logs when `probe_logs`.
fn summarize(
    r: &crate::scenario::Resolved,
    plant: PlantKind,
    metrics: &MetricsSink,
    abort: Option<&cosim::Abort>,
    probe_logs: bool,
) -> (Summary, Vec<crate::study::analysis::ProbeLog>) {
    let mut summary = report::summarize_metrics(r, metrics, abort, plant);
    if abort.is_none()
        && (r.scenario.analysis.realized_impedance || r.scenario.analysis.null_space_audit)
    {
        summary.analysis = Some(crate::study::analysis::analyse_keeping_logs(
            r, plant, None, probe_logs,
        ));
    }
    let logs = summary
        .analysis
        .as_mut()
        .map(|a| std::mem::take(&mut a.probe_logs))
        .unwrap_or_default();
    (summary, logs)
}

/// One run kept in memory, nothing written: the summary `cosim run` writes as `summary.json`
/// for it and every row of `timeseries.csv`, from the same sinks (the Python package's
/// `cosim.run` without `out`).
///
/// # Errors
/// [`RunError::Setup`] when the run cannot start; a run that stops early is not an error.
pub fn run_in_memory(
    r: &crate::scenario::Resolved,
    plant: PlantKind,
) -> Result<(Summary, crate::record::TimeSeries), RunError> {
    let mut sinks = (
        MetricsSink::new(report::metrics_spec(r)),
        MemorySink::full(),
    );
    let outcome = cosim::run_into(r, plant, &mut sinks)?;
    let (metrics, log) = sinks;
    let (summary, _) = summarize(r, plant, &metrics, outcome.abort.as_ref(), false);
    Ok((summary, log.into_series()))
}

/// The controllers run on one scenario, side by side: `controllers.csv` (one row of metrics per
/// law) and, with figures, `controllers.png` (|e|, |w| and |τ| of each over time). Returns the
/// table's path.
fn compare_controllers(
    out: &Path,
    runs: &[RunRecord],
    logs: &[(String, RunOutput)],
    figures: bool,
) -> Result<PathBuf, RunError> {
    let table = out.join("controllers.csv");
    let io = |e: &dyn std::fmt::Display| OutputError::Csv {
        path: table.clone(),
        message: e.to_string(),
    };
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "controller",
        "status",
        "rms_e_m",
        "max_e_m",
        "rms_w_N",
        "steady_state_relative_error",
        "settle_time_s",
        "peak_torque_Nm",
    ])
    .map_err(|e| io(&e))?;
    let num = |v: Option<f64>| v.map_or_else(String::new, |x| format!("{x:e}"));
    for r in runs {
        let m = &r.summary.metrics;
        w.write_record([
            r.label.clone().unwrap_or_default(),
            r.summary.status.to_string(),
            num(Some(m.rms_e)),
            num(Some(m.max_e)),
            num(Some(m.rms_w)),
            num(m.steady_state.as_ref().map(|s| s.relative_error)),
            num(m.settle_time),
            num(m.peak_tau.iter().copied().reduce(f64::max)),
        ])
        .map_err(|e| io(&e))?;
    }
    let bytes = w.into_inner().map_err(|e| io(e.error()))?;
    output::write_atomically(&table, &bytes).map_err(|e| io(&e))?;
    if figures {
        let refs: Vec<(String, &crate::record::TimeSeries)> =
            logs.iter().map(|(l, o)| (l.clone(), &o.log)).collect();
        output::draw_atomically(&out.join("controllers.png"), |tmp| {
            crate::io::figures::controllers_figure(
                &refs,
                "Controllers on one scenario: |e|, |w| and |τ|",
                tmp,
            )
            .map_err(|e| OutputError::Plot(e.to_string()))
        })?;
    }
    Ok(table)
}
