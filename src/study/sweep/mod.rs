//! `cosim sweep` and `cosim merge`: a grid of scenario variations run in parallel (one plant
//! model per plant variant, shared read-only; one MuJoCo data per case), streamed to disk case
//! by case, then gathered into one table, a figure and a short report.
//!
//! Files in the output directory:
//! - `sweep-meta.json`: the grid (scenario, varied parameters, case count, shard) or the
//!   Monte-Carlo draws (`--samples`, `--seed`, `--dist`: see [`sample`]);
//! - `cases.jsonl` (or `shard-K-of-N.jsonl`): one JSON row per finished case, appended and
//!   flushed as each case finishes, in completion order, so an interrupted sweep keeps every
//!   finished case and `--resume` runs only the missing ones;
//! - `sweep.csv`, `sweep.json`: the table in case order (identical whatever the thread count);
//! - `sweep.png`: a line plot (one varied parameter) or a heat map (two);
//! - `report.md`: where the controller stays within tolerance, degrades, or goes unstable; for
//!   a Monte-Carlo sweep the fractions within tolerance and stable with their 95 % intervals,
//!   the quantiles of every metric and the worst cases ([`montecarlo`]).

//!
//! - [`params`]: the parameter table, `--vary` and `--shard`;
//! - [`journal`]: the grid and the journal of finished cases on disk;
//! - [`sample`]: the Monte-Carlo distributions and draws;
//! - [`montecarlo`]: the Monte-Carlo summary (fractions, intervals, quantiles, worst cases);
//! - [`watch`]: what a case watches beside the metrics (overshoot, torque use, joint speed)
//!   and the cause of a divergence;
//! - [`criteria`]: the classification of a case and the criteria it failed;
//! - [`spatial_case`]: one case on a spatial scenario (a 6- or 7-DOF arm);
//! - [`table`]: the table, the figure and the report.

pub mod criteria;
mod figure;
pub mod journal;
pub mod montecarlo;
pub mod params;
pub mod sample;
pub mod spatial_case;
pub mod table;
pub mod watch;

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use nalgebra::Vector2;
use rayon::prelude::*;

pub use self::journal::{CaseMetrics, CaseRow, SweepMeta};
use self::journal::{io_err, read_rows, stream_name};
pub use self::montecarlo::MonteCarloSummary;
pub use self::params::{ArgumentError, PARAMETERS, Shard, UnknownParameter, Vary, apply, grid};
pub use self::sample::{Dist, DistSpec, Domain, Sampling};
pub use self::table::report_markdown;
use self::table::write_table;
use self::watch::Watch;
use crate::cosim::{self, PlantKind};
use crate::io::report;
use crate::model::{PlanarChain, VecN};
use crate::record::metrics::MetricsSink;
use crate::scenario::{PlantCache, Resolved, Scenario};
use crate::study::analysis::{self, AnalysisReport};
use crate::study::base::StudyBase;

/// Why a sweep cannot run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// A `--vary`, `--shard` or `--threads` argument is wrong.
    #[error("{0}")]
    Argument(String),
    /// The base scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The output directory cannot be used (the message names it).
    #[error("{0}")]
    Output(String),
    /// Reading or writing results failed.
    #[error("{}: {message}", .path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// Cases were simulated, but the journal or the table could not be written.
    #[error("simulated, but the outputs could not be written: {0}")]
    NotWritten(Box<SweepError>),
}

impl SweepError {
    /// Whether cases had been simulated when it failed ([`SweepError::NotWritten`]).
    pub fn simulated(&self) -> bool {
        matches!(self, SweepError::NotWritten(_))
    }
}

/// The steady-state tolerance (m) when neither `--tolerance` nor the scenario sets one.
pub const DEFAULT_TOLERANCE: f64 = 1e-3;

/// What to sweep.
#[derive(Debug, Clone)]
pub struct SweepRequest {
    /// Base scenario.
    pub scenario: PathBuf,
    /// Varied parameters (the grid is their Cartesian product, the last varying fastest).
    pub vary: Vec<Vary>,
    /// Random draws instead of a grid (then `vary` must be empty).
    pub sampling: Option<Sampling>,
    /// Classification thresholds beside `tolerance`, over the scenario's `criteria` field by
    /// field (none: the scenario's alone).
    pub criteria: Option<criteria::Criteria>,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
    /// Run only this slice.
    pub shard: Option<Shard>,
    /// Output directory.
    pub out: PathBuf,
    /// Skip the cases already in the output directory.
    pub resume: bool,
    /// Steady-state error tolerance for the report (m); `None`: the scenario's
    /// `criteria.steady_state`, else [`DEFAULT_TOLERANCE`].
    pub tolerance: Option<f64>,
    /// The control law of every case, replacing the scenario's `controller.kind` (unless
    /// `controller` is varied).
    pub controller: Option<String>,
    /// Whether each case also runs the scenario's analysis probes (its `analysis` section:
    /// the realized-impedance and null-space runs after the main one, about as long again).
    /// `None`: in a grid sweep, whose table shows their columns, yes; in a Monte-Carlo sweep,
    /// whose summary and criteria read none of them, no. `Some(b)` decides.
    pub probes: Option<bool>,
}

/// Everything a finished sweep wrote.
#[derive(Debug, Clone)]
pub struct SweepOutcome {
    /// All rows of this run's slice, in case order.
    pub rows: Vec<CaseRow>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Cases skipped because `--resume` found them done.
    pub resumed: usize,
    /// The Monte-Carlo summary, when the sweep drew its cases and the whole table is here.
    pub summary: Option<MonteCarloSummary>,
}

/// Predicted steady-state error of unmeasured static forces, for the law that ran
/// (docs/controllers.md): f_u = −J#ᵀ (g_plant(q) − g_ctrl(q)) at the final configuration, the
/// task-space force the controller's model misses; the error is (Kp_ctrl Υ)⁻¹ f_u for the
/// paper's law (docs/equations.md §3.4: `m g / (Kp_ctrl Υ)` for a payload), Gd⁻¹ Md Λ⁻¹ f_u for
/// `osc-impedance`, Gd⁻¹ f_u for `jt-impedance`; none for `pd-gravity` (not an impedance law).
fn predicted_error<const N: usize>(r: &Resolved, q: &VecN<N>) -> Option<f64> {
    let plant = PlanarChain::<N>::new(&r.plant_chain.params).ok()?;
    let ctrl = PlanarChain::<N>::new(&r.controller_params).ok()?;
    let dg = plant.gravity_torque(q) - ctrl.gravity_torque(q);
    // The missing torque dg acts like an external torque τe = dg on the load side.
    let f_u: Vector2<f64> = crate::control::task::tip_force_equivalent(&ctrl, q, &(-dg)).ok()?;
    let section = &r.scenario.controller;
    let compliance = crate::control::laws::find(&section.kind).ok()?.compliance?;
    let d = ctrl.dynamics(q, &VecN::zeros());
    let j = d.kin.jacobian;
    let lambda_inv = j * d.mass_matrix.try_inverse()? * j.transpose();
    Some((compliance(section, &lambda_inv)? * f_u).norm())
}

/// Refuses a varied law parameter that none of the sweep's laws reads (the cases would be one).
fn check_law_params(vary: &[Vary], kind: &str) -> Result<(), SweepError> {
    let kinds: Vec<String> = match vary.iter().find(|v| v.name == "controller") {
        Some(v) => v.values().iter().map(|x| v.label(*x)).collect(),
        None => vec![kind.to_owned()],
    };
    for v in vary {
        params::check_law_reads("--vary", &v.name, &kinds)
            .map_err(|e| SweepError::Argument(e.0))?;
    }
    Ok(())
}

pub(crate) fn run_case(
    base: &Scenario,
    path: &Path,
    case: usize,
    params: &[(String, f64)],
    cache: &PlantCache,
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
    let mut s = base.clone();
    for (name, v) in params {
        if let Err(e) = apply(&mut s, name, *v) {
            row.status = "error".into();
            row.reason = Some(e.to_string());
            return row;
        }
    }
    run_prepared(s, path, row, cache, speed_bound)
}

/// Runs one case on a scenario already varied (`row` names the case and its parameters; its
/// status and metrics are filled in): what [`run_case`] does after applying the parameters,
/// for a study that varies a scenario in other ways (the benchmark's pulses and oracle).
pub(crate) fn run_prepared(
    s: Scenario,
    path: &Path,
    mut row: CaseRow,
    cache: &PlantCache,
    speed_bound: f64,
) -> CaseRow {
    let r = match s.resolve_cached(path, None, Some(cache)) {
        Ok(r) => r,
        Err(e) => {
            row.status = "error".into();
            row.reason = Some(e.to_string());
            return row;
        }
    };
    // A case keeps no log: its numbers are accumulated as the rows pass.
    let x0 = Vector2::from(r.scenario.controller.x0);
    let gd_inv = r.scenario.controller.target.gd.try_inverse();
    let f_final: Option<Vector2<f64>> = r
        .forces
        .iter()
        .filter(|f| f.at_tip)
        .map(|f| f.spec.profile.final_value())
        .try_fold(Vector2::zeros(), |acc, v| v.map(|v| acc + v));
    let target = gd_inv.zip(f_final).map(|(gi, f)| (x0, gi * f));
    let mut sinks = (
        MetricsSink::new(report::metrics_spec(&r)),
        Watch::new(target, speed_bound),
    );
    let outcome = match cosim::run_into(&r, PlantKind::Mujoco, &mut sinks) {
        Ok(o) => o,
        Err(e) => {
            row.status = "error".into();
            row.reason = Some(e.to_string());
            return row;
        }
    };
    let (acc, watch) = &sinks;
    let sum = report::summarize_metrics(&r, acc, outcome.abort.as_ref(), PlantKind::Mujoco);
    let m = &sum.metrics;
    row.metrics.max_joint_speed = Some(watch.max_joint_speed());
    row.metrics.torque_use = watch.torque_use(r.torque_limit.as_deref());
    if let Some(a) = &outcome.abort {
        row.status = "diverged".into();
        row.reason = Some(a.reason.clone());
        row.diverged_at = Some(a.time);
        row.metrics.peak_torque = m.peak_tau.iter().copied().reduce(f64::max);
        row.cause = Some(watch.cause(&a.reason));
        return row;
    }
    row.metrics.overshoot = watch.overshoot();
    if watch.exceeded().is_some() {
        row.cause = Some(watch.cause(""));
    }
    if let (Some(gi), Some(f), Some(xe)) = (gd_inv, f_final, acc.final_tip()) {
        row.metrics.steady_state_error = Some((xe - x0 - gi * f).norm());
    }
    let q_end = acc.final_q();
    row.metrics.predicted_error = if q_end.len() == r.n() {
        crate::with_chain_size!(r.n(), N => predicted_error::<N>(&r, &VecN::<N>::from_column_slice(&q_end)), _ => None)
    } else {
        None
    };
    row.metrics.rms_e = Some(m.rms_e);
    row.metrics.max_e = Some(m.max_e);
    row.metrics.rms_w = Some(m.rms_w);
    row.metrics.max_w = m.max_w_after_transient;
    row.metrics.peak_torque = m.peak_tau.iter().copied().reduce(f64::max);
    row.metrics.settle_time = m.settle_time;
    let an: AnalysisReport = analysis::analyse(&r, PlantKind::Mujoco, Some(cache));
    if let Some(ri) = &an.realized_impedance {
        row.metrics.stiffness_x = Some(ri.stiffness[0]);
        row.metrics.stiffness_y = Some(ri.stiffness[1]);
        row.metrics.damping_x = Some(ri.damping[0]);
        row.metrics.damping_y = Some(ri.damping[1]);
    }
    if let Some(au) = &an.null_space_audit {
        row.metrics.posture_drift = Some(au.posture_drift);
        row.metrics.null_tip_drift = Some(au.tip_drift);
        row.metrics.null_motion = Some(au.null_motion);
    }
    row
}

/// Runs a sweep; see the module docs for the files it writes.
///
/// # Errors
/// A bad argument or scenario (before anything runs), or an I/O error.
pub fn run_sweep(req: &SweepRequest) -> Result<SweepOutcome, SweepError> {
    run_sweep_with(req, &Quiet)
}

/// Told how a sweep advances, from the worker threads (the CLI draws a progress bar).
pub trait Progress: Sync {
    /// The sweep is about to run `cases` cases.
    fn start(&self, _cases: usize) {}
    /// One more case finished.
    fn case_done(&self) {}
    /// Every case finished.
    fn finish(&self) {}
}

/// No progress report.
#[derive(Debug, Clone, Copy, Default)]
pub struct Quiet;

impl Progress for Quiet {}

/// [`run_sweep`], reporting progress to `progress`.
///
/// # Errors
/// As [`run_sweep`].
pub fn run_sweep_with(
    req: &SweepRequest,
    progress: &dyn Progress,
) -> Result<SweepOutcome, SweepError> {
    check_arguments(req)?;
    let Prepared {
        mut base,
        resolved_base,
        criteria,
        tolerance,
    } = prepare(req)?;
    // The folder is checked, locked for the whole sweep and claimed before any case runs: no
    // input and no file cosim did not write is replaced.
    let _lock = crate::io::output::prepare(
        &req.out,
        "sweep",
        &owns,
        &[&req.scenario, &resolved_base.model_path],
    )
    .map_err(|e| SweepError::Output(e.to_string()))?;
    let cases = match &req.sampling {
        Some(s) => s.cases().map_err(|e| SweepError::Argument(e.0))?,
        None => grid(&req.vary),
    };
    check_drawn_delays(&cases, &resolved_base)?;
    let mut meta = SweepMeta {
        scenario: req.scenario.display().to_string(),
        vary: req.vary.clone(),
        cases: cases.len(),
        shard: req.shard,
        tolerance,
        controller: req.controller.clone(),
        sampling: req.sampling.clone(),
        criteria: (!criteria.is_empty()).then_some(criteria),
        content: Some(resolved_base.content.clone()),
        probes_skipped: false,
    };
    // After the content hash (which is the user's scenario): the cases run without the probes.
    if !req.probes.unwrap_or(req.sampling.is_none())
        && let StudyBase::Planar(base) = &mut base
        && base.analysis.any()
    {
        base.analysis.realized_impedance = false;
        base.analysis.null_space_audit = false;
        meta.probes_skipped = true;
    }
    let meta_path = req.out.join("sweep-meta.json");
    let stream_path = req.out.join(stream_name(req.shard));
    let (done, file) = open_journal(req, &meta, &meta_path, &stream_path)?;
    let done_ids: std::collections::HashSet<usize> = done.iter().map(|r| r.case).collect();
    let todo: Vec<(usize, &Vec<(String, f64)>)> = cases
        .iter()
        .enumerate()
        .filter(|(i, _)| req.shard.is_none_or(|s| s.owns(*i)) && !done_ids.contains(i))
        .collect();
    let ctx = CaseContext {
        base: &base,
        scenario: &req.scenario,
        speed_bound: meta.criteria().joint_speed_bound(),
        stream_path: &stream_path,
    };
    run_cases(&ctx, &todo, file, req.threads, progress)?;
    let mut rows = read_rows(&stream_path)?;
    rows.sort_by_key(|r| r.case);
    rows.dedup_by_key(|r| r.case);
    let mut files = vec![meta_path, stream_path];
    let mut summary = None;
    if req.shard.is_none() {
        files.extend(
            write_table(&req.out, &meta, &rows).map_err(|e| SweepError::NotWritten(Box::new(e)))?,
        );
        summary = montecarlo::summarize(&meta, &rows, &table::metric_columns());
    }
    Ok(SweepOutcome {
        rows,
        files,
        resumed: done_ids.len(),
        summary,
    })
}

/// The request's own arguments: a grid or a sample (not both, not neither), each parameter
/// varied once, a sane thread count.
fn check_arguments(req: &SweepRequest) -> Result<(), SweepError> {
    if req.vary.is_empty() && req.sampling.is_none() {
        return Err(SweepError::Argument(
            "give at least one --vary NAME=LO:HI:N, or --samples N with --dist NAME=KIND:A:B"
                .to_string(),
        ));
    }
    if !req.vary.is_empty() && req.sampling.is_some() {
        return Err(SweepError::Argument(
            "--vary and --dist cannot be combined: a grid sweep varies, a Monte-Carlo sweep draws; fix the other parameters in the scenario".to_string(),
        ));
    }
    let mut seen = std::collections::HashSet::new();
    for v in &req.vary {
        if !seen.insert(v.name.as_str()) {
            return Err(SweepError::Argument(format!(
                "--vary {} is given twice",
                v.name
            )));
        }
    }
    crate::study::check_threads(req.threads).map_err(|e| SweepError::Argument(e.0))
}

/// The base scenario of every case, checked against the request before any case runs.
struct Prepared {
    /// The scenario as read (planar or spatial), with the request's controller.
    base: StudyBase,
    /// What it resolved to once (a broken scenario fails here, not in every case).
    resolved_base: BaseFacts,
    /// The scenario's criteria, overridden by the request's file.
    criteria: criteria::Criteria,
    /// The steady-state tolerance (m).
    tolerance: f64,
}

/// Reads and resolves the base scenario and checks the grid against it: no variants, law
/// parameters the law reads, a grid that fits in memory, delays shorter than the run,
/// criteria the cases can measure.
fn prepare(req: &SweepRequest) -> Result<Prepared, SweepError> {
    let mut base = StudyBase::from_file(&req.scenario)?;
    if let StudyBase::Planar(s) = &base {
        // A case runs the scenario's own forces: its variants would be dropped without a word.
        crate::study::check_no_variants(s, &req.scenario, "sweep")
            .map_err(|e| SweepError::Argument(e.0))?;
    }
    if let Some(kind) = &req.controller {
        base.set_kind(kind);
    }
    check_law_params(&req.vary, base.kind())?;
    if let StudyBase::Spatial(_) = &base {
        check_spatial_names(req)?;
    }
    let resolved_base = BaseFacts::of(&base, &req.scenario)?;
    params::check_grid_size(&req.vary).map_err(|e| SweepError::Argument(e.0))?;
    check_delays(&req.vary, &resolved_base)?;
    // A spatial scenario has no criteria of its own: the request's, over the defaults.
    let own = match &base {
        StudyBase::Planar(s) => s.criteria.clone(),
        StudyBase::Spatial(_) => criteria::Criteria::default(),
    };
    let criteria = match &req.criteria {
        Some(file) => own.overridden_by(file),
        None => own,
    };
    check_criteria_measurable(&criteria, &resolved_base)?;
    let tolerance = req
        .tolerance
        .or(criteria.steady_state)
        .unwrap_or(DEFAULT_TOLERANCE);
    Ok(Prepared {
        base,
        resolved_base,
        criteria,
        tolerance,
    })
}

/// What the checks before any case runs need of the resolved base scenario.
struct BaseFacts {
    /// The scenario file.
    scenario_path: PathBuf,
    /// The plant MJCF.
    model_path: PathBuf,
    /// Control ticks of a run.
    ticks: usize,
    /// Control period (s).
    control_dt: f64,
    /// Whether a torque limit is known (the scenario's, or the motors').
    torque_limited: bool,
    /// The content hashes `--resume` and `cosim merge` compare.
    content: journal::Content,
}

impl BaseFacts {
    /// Resolves `base` (read from `path`) once.
    fn of(base: &StudyBase, path: &Path) -> Result<BaseFacts, SweepError> {
        Ok(match base {
            StudyBase::Planar(s) => {
                let r = s.as_ref().clone().resolve(path, None)?;
                BaseFacts {
                    scenario_path: path.to_path_buf(),
                    model_path: r.model_path.clone(),
                    ticks: r.ticks,
                    control_dt: r.control_dt(),
                    torque_limited: r.torque_limit.is_some(),
                    content: journal::Content::of(s, &r),
                }
            }
            StudyBase::Spatial(s) => {
                let r = s.as_ref().clone().resolve(path, None)?;
                BaseFacts {
                    scenario_path: path.to_path_buf(),
                    model_path: r.model_path.clone(),
                    ticks: r.ticks,
                    control_dt: r.control_dt(),
                    torque_limited: s.torque_limit.is_some(),
                    content: journal::Content::of_spatial(s, &r),
                }
            }
        })
    }

    /// The control ticks as the delay messages print them.
    fn control_dt(&self) -> f64 {
        self.control_dt
    }
}

/// Refuses, before any case runs, a varied or drawn parameter that does not apply to spatial
/// arms (every case would be an error).
fn check_spatial_names(req: &SweepRequest) -> Result<(), SweepError> {
    let names = req.vary.iter().map(|v| (v.name.as_str(), "--vary")).chain(
        req.sampling
            .iter()
            .flat_map(|s| s.dists.iter().map(|d| (d.name.as_str(), "--dist"))),
    );
    for (name, flag) in names {
        if let Some(p) = crate::study::parameters::find(name) {
            p.applies_spatially()
                .map_err(|e| SweepError::Argument(format!("{flag} {name}: {e}")))?;
        }
    }
    Ok(())
}

/// Writes `sweep-meta.json` and starts the journal: with `--resume` (after checking that the
/// folder holds this sweep) the complete rows already there, without a line an interruption
/// cut short; else an empty one. Returns those rows and the journal's open descriptor.
fn open_journal(
    req: &SweepRequest,
    meta: &SweepMeta,
    meta_path: &Path,
    stream_path: &Path,
) -> Result<(Vec<CaseRow>, std::fs::File), SweepError> {
    if req.resume {
        check_resume(meta_path, stream_path, meta)?;
    }
    clean_stale(&req.out, req.resume, stream_path)?;
    crate::io::output::write_atomically(
        meta_path,
        serde_json::to_string_pretty(meta)
            .unwrap_or_default()
            .as_bytes(),
    )
    .map_err(|e| io_err(meta_path, e))?;
    let done: Vec<CaseRow> = if req.resume {
        read_rows(stream_path)?
    } else {
        Vec::new()
    };
    // Start the stream afresh with only the complete rows: a line cut short by an interruption
    // would otherwise swallow the next row appended after it.
    let mut clean = String::new();
    for r in &done {
        clean.push_str(&serde_json::to_string(r).unwrap_or_default());
        clean.push('\n');
    }
    // Written to a fresh temporary (never through a link or into a FIFO at the journal's name)
    // renamed into place; the same descriptor takes the rows that follow.
    let (tmp, mut file) =
        crate::io::files::temporary_beside(stream_path).map_err(|e| io_err(stream_path, e))?;
    file.write_all(clean.as_bytes())
        .and_then(|()| std::fs::rename(&tmp, stream_path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            io_err(stream_path, e)
        })?;
    crate::io::output::record_written(stream_path);
    Ok((done, file))
}

/// What every case of a sweep shares.
struct CaseContext<'a> {
    base: &'a StudyBase,
    scenario: &'a Path,
    speed_bound: f64,
    stream_path: &'a Path,
}

/// Runs the cases `todo` on `threads` worker threads (all cores by default), appending each
/// row to the journal `file` as it finishes (flushed); a panic inside a case becomes that
/// case's row. A failed write stops nothing but is returned once every case finished.
fn run_cases(
    ctx: &CaseContext<'_>,
    todo: &[(usize, &Vec<(String, f64)>)],
    file: std::fs::File,
    threads: Option<usize>,
    progress: &dyn Progress,
) -> Result<(), SweepError> {
    let writer = Mutex::new(std::io::BufWriter::new(file));
    let cache = PlantCache::default();
    progress.start(todo.len());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| SweepError::Argument(format!("cannot start the worker threads: {e}")))?;
    let write_error: Mutex<Option<SweepError>> = Mutex::new(None);
    pool.install(|| {
        todo.par_iter().for_each(|(i, params)| {
            let row = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                ctx.base
                    .run_case(ctx.scenario, *i, params, &cache, ctx.speed_bound)
            })) {
                Ok(r) => r,
                Err(p) => CaseRow {
                    case: *i,
                    params: params.to_vec(),
                    status: "error".into(),
                    reason: Some(format!(
                        "panic: {}",
                        p.downcast_ref::<&str>()
                            .map(|s| s.to_string())
                            .or_else(|| p.downcast_ref::<String>().cloned())
                            .unwrap_or_default()
                    )),
                    diverged_at: None,
                    metrics: CaseMetrics::default(),
                    cause: None,
                },
            };
            let line = serde_json::to_string(&row).unwrap_or_default();
            if let Ok(mut w) = writer.lock()
                && let Err(e) = writeln!(w, "{line}").and_then(|_| w.flush())
                && let Ok(mut we) = write_error.lock()
            {
                we.get_or_insert(io_err(ctx.stream_path, e));
            }
            progress.case_done();
        });
    });
    progress.finish();
    if let Some(e) = write_error.into_inner().ok().flatten() {
        return Err(SweepError::NotWritten(Box::new(e)));
    }
    Ok(())
}

/// `--resume` continues only the sweep whose journal is in `--out`: the same content (scenario
/// and model files, by hash), grid or draws, controller and shard.
fn check_resume(meta_path: &Path, stream_path: &Path, meta: &SweepMeta) -> Result<(), SweepError> {
    let text = match crate::io::files::read_text_bounded(meta_path, crate::io::files::META_LIMIT) {
        Ok(Some(t)) => t,
        Ok(None) => {
            if read_rows(stream_path)?.is_empty() {
                return Ok(());
            }
            return Err(SweepError::Argument(format!(
                "--resume: {} holds finished cases but no sweep-meta.json says what they were computed from; use a fresh --out",
                stream_path.display()
            )));
        }
        Err(e) => return Err(io_err(meta_path, e)),
    };
    let old: SweepMeta = serde_json::from_str(&text).map_err(|e| io_err(meta_path, e))?;
    let why = old.mismatch(meta).or_else(|| {
        (old.shard != meta.shard).then(|| {
            format!(
                "the shard differs ({:?} vs {:?})",
                old.shard.map(|s| format!("{}/{}", s.k, s.n)),
                meta.shard.map(|s| format!("{}/{}", s.k, s.n))
            )
        })
    });
    match why {
        None => Ok(()),
        Some(why) => Err(SweepError::Argument(format!(
            "--resume: {} describes another sweep than this one: {why} (journal: {}, now: {}); use a fresh --out, or run without --resume to start over",
            meta_path.display(),
            old.scenario,
            meta.scenario
        ))),
    }
}

/// Whether `name` is one of the files a sweep or a merge writes into its folder: the table,
/// figure and report ([`TABLE_FILES`]), `sweep-meta.json` and the journals (`cases.jsonl`,
/// `shard-K-of-N.jsonl`).
pub fn owns(name: &str) -> bool {
    TABLE_FILES.contains(&name)
        || name == "sweep-meta.json"
        || name == "cases.jsonl"
        || (name.starts_with("shard-") && name.ends_with(".jsonl"))
}

/// The files a sweep writes into its output directory, apart from the journals.
const TABLE_FILES: [&str; 5] = [
    "sweep.csv",
    "sweep.json",
    "sweep.png",
    "report.md",
    "report.html",
];

/// Removes what an earlier sweep left in `out` that this one would not rewrite at once: the
/// table, figure and report (rewritten only when every case is done, so an interrupted sweep
/// never sits beside an older sweep's table) and, unless resuming, every journal (`cases.jsonl`,
/// `shard-*.jsonl`) but this run's. Other files are left alone.
fn clean_stale(out: &Path, resume: bool, stream_path: &Path) -> Result<(), SweepError> {
    let entries = std::fs::read_dir(out).map_err(|e| io_err(out, e))?;
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        let journal =
            name == "cases.jsonl" || (name.starts_with("shard-") && name.ends_with(".jsonl"));
        let stale =
            TABLE_FILES.contains(&name.as_str()) || (journal && !(resume && p == stream_path));
        if stale && p.is_file() {
            std::fs::remove_file(&p).map_err(|e| io_err(&p, e))?;
        }
    }
    Ok(())
}

/// The Monte-Carlo counterpart of [`check_delays`]: a drawn delay as long as the run makes
/// that case an error; say so before any case runs (a study whose every case is an error would
/// otherwise end with success "n/a"). Draws that also vary the control period are left to
/// each case.
fn check_drawn_delays(cases: &[Vec<(String, f64)>], base: &BaseFacts) -> Result<(), SweepError> {
    let varies_period = |c: &Vec<(String, f64)>| c.iter().any(|(n, _)| n == "control_period");
    let long = |c: &Vec<(String, f64)>| {
        c.iter()
            .find(|(n, d)| n == "delay" && *d >= base.ticks as f64)
            .map(|(_, d)| *d)
    };
    let over: Vec<(usize, f64)> = cases
        .iter()
        .enumerate()
        .filter(|(_, c)| !varies_period(c))
        .filter_map(|(i, c)| long(c).map(|d| (i, d)))
        .collect();
    if let Some(&(i, d)) = over.first() {
        return Err(SweepError::Argument(format!(
            "--dist delay: {} of {} drawn delays are not shorter than the run ({} control ticks of {} s; first: case {i}, {d} ticks); expected draws from 0 to {}",
            over.len(),
            cases.len(),
            base.ticks,
            base.control_dt(),
            base.ticks.saturating_sub(1)
        )));
    }
    Ok(())
}

/// A criterion the cases cannot measure would pass every one of them: `"peak_torque":
/// "limit"` needs a torque limit (the scenario's `torque_limit`, or motor ranges with
/// `actuator_limits_known`); without one every case has no torque use to judge.
fn check_criteria_measurable(
    criteria: &criteria::Criteria,
    base: &BaseFacts,
) -> Result<(), SweepError> {
    if matches!(
        criteria.peak_torque,
        Some(criteria::TorqueBound::Named(criteria::TorqueLimit::Limit))
    ) && !base.torque_limited
    {
        return Err(SweepError::Argument(format!(
            "{}: the criterion (scenario or --criteria) \"peak_torque\": \"limit\" cannot be judged: the scenario has no torque limit (no `torque_limit`, and no motor ctrlrange/forcerange with `actuator_limits_known`); give a bound in N m, or a torque limit",
            base.scenario_path.display()
        )));
    }
    Ok(())
}

/// A delay as long as the run is refused by every case; say it once, before any case runs.
/// (When the control period is varied too, each case checks its own length.)
fn check_delays(vary: &[Vary], base: &BaseFacts) -> Result<(), SweepError> {
    if vary.iter().any(|v| v.name == "control_period") {
        return Ok(());
    }
    if let Some(v) = vary.iter().find(|v| v.name == "delay")
        && let Some(d) = v.values().into_iter().find(|d| *d >= base.ticks as f64)
    {
        return Err(SweepError::Argument(format!(
            "--vary delay: {d} ticks is not shorter than the run ({} control ticks of {} s); expected delays from 0 to {}",
            base.ticks,
            base.control_dt(),
            base.ticks - 1
        )));
    }
    Ok(())
}

/// Joins the shard directories of one sweep into the table the unsharded sweep writes, in
/// `out`.
///
/// # Errors
/// Directories of different sweeps, missing cases, or I/O errors.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<SweepOutcome, SweepError> {
    let mut meta: Option<SweepMeta> = None;
    let mut rows: BTreeMap<usize, CaseRow> = BTreeMap::new();
    // Writing the merged table into a shard would replace its sweep-meta.json and table.
    let same_dir = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    };
    if let Some(d) = dirs.iter().find(|d| same_dir(d, out)) {
        return Err(SweepError::Argument(format!(
            "merge --out {}: it is one of the directories being merged ({}); give a new directory",
            out.display(),
            d.display()
        )));
    }
    for d in dirs {
        let mp = d.join("sweep-meta.json");
        let text = crate::io::files::read_text_bounded(&mp, crate::io::files::META_LIMIT)
            .map_err(|e| io_err(&mp, e))?
            .ok_or_else(|| {
                io_err(
                    &mp,
                    "No such file or directory (os error 2) (is this a sweep output directory?)",
                )
            })?;
        let m: SweepMeta = serde_json::from_str(&text).map_err(|e| io_err(&mp, e))?;
        let why = match &meta {
            Some(first) => first.mismatch(&m),
            None if m.content.is_none() => {
                Some("its journal has no content hashes (written by an older cosim)".to_string())
            }
            None => None,
        };
        if let Some(why) = why {
            return Err(SweepError::Argument(format!(
                "merge: {} belongs to another sweep than {}: {why}",
                d.display(),
                dirs[0].display()
            )));
        }
        let stream = d.join(stream_name(m.shard));
        let cases = match &m.sampling {
            Some(s) => s.cases().map_err(|e| SweepError::Argument(e.0))?,
            None => grid(&m.vary),
        };
        for (line, r) in journal::read_numbered_rows(&stream)? {
            if let Some(why) = journal::row_outside_grid(&m, &cases, &stream, line, &r) {
                return Err(SweepError::Argument(format!("merge: {why}")));
            }
            if rows.contains_key(&r.case) {
                return Err(SweepError::Argument(format!(
                    "merge: {} line {line}: case {} is already in the merge (a duplicate row, or two directories of one shard)",
                    stream.display(),
                    r.case
                )));
            }
            rows.insert(r.case, r);
        }
        meta.get_or_insert(m);
    }
    let mut meta =
        meta.ok_or_else(|| SweepError::Argument("merge: give at least one directory".to_string()))?;
    let missing: Vec<usize> = (0..meta.cases).filter(|i| !rows.contains_key(i)).collect();
    if !missing.is_empty() {
        return Err(SweepError::Argument(format!(
            "merge: {} of {} cases are missing (first: {:?}); run the missing shards or --resume them",
            missing.len(),
            meta.cases,
            &missing[..missing.len().min(10)]
        )));
    }
    meta.shard = None;
    let journals: Vec<PathBuf> = dirs
        .iter()
        .flat_map(|d| {
            std::fs::read_dir(d)
                .into_iter()
                .flatten()
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.file_name().is_some_and(|n| owns(&n.to_string_lossy())))
        })
        .collect();
    let inputs: Vec<&Path> = journals.iter().map(PathBuf::as_path).collect();
    let _lock = crate::io::output::prepare(out, "sweep", &owns, &inputs)
        .map_err(|e| SweepError::Output(e.to_string()))?;
    clean_stale(out, false, Path::new(""))?;
    let rows: Vec<CaseRow> = rows.into_values().collect();
    let mp = out.join("sweep-meta.json");
    crate::io::output::write_atomically(
        &mp,
        serde_json::to_string_pretty(&meta)
            .unwrap_or_default()
            .as_bytes(),
    )
    .map_err(|e| io_err(&mp, e))?;
    let mut files = vec![mp];
    files.extend(write_table(out, &meta, &rows)?);
    let summary = montecarlo::summarize(&meta, &rows, &table::metric_columns());
    Ok(SweepOutcome {
        rows,
        files,
        resumed: 0,
        summary,
    })
}
