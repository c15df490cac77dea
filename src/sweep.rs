//! `cosim sweep` and `cosim merge`: a grid of scenario variations run in parallel (one plant
//! model per plant variant, shared read-only; one MuJoCo data per case), streamed to disk case
//! by case, then gathered into one table, a figure and a short report.
//!
//! Files in the output directory:
//! - `sweep-meta.json`: the grid (scenario, varied parameters, case count, shard);
//! - `cases.jsonl` (or `shard-K-of-N.jsonl`): one JSON row per finished case, appended and
//!   flushed as each case finishes, in completion order, so an interrupted sweep keeps every
//!   finished case and `--resume` runs only the missing ones;
//! - `sweep.csv`, `sweep.json`: the table in case order (identical whatever the thread count);
//! - `sweep.png`: a line plot (one varied parameter) or a heat map (two);
//! - `report.md`: where the controller stays within tolerance, degrades, or goes unstable.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::Mutex;

use nalgebra::{Matrix2, Vector2};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::analysis::{self, AnalysisReport};
use crate::analytic::{PlanarChain, VecN};
use crate::cosim::{self, PlantKind};
use crate::forces::ForceProfile;
use crate::record::metrics::MetricsSink;
use crate::report;
use crate::scenario::{PlantCache, Resolved, Scenario};

/// The parameters a sweep can vary: name, unit, meaning.
pub const PARAMETERS: &[(&str, &str, &str)] = &[
    ("payload", "kg", "unmodelled point mass at the tip (plant)"),
    ("mass_scale", "", "plant link masses × this"),
    ("inertia_scale", "", "plant link inertias × this"),
    ("com_shift_x", "m", "plant COM shift along each link"),
    ("com_shift_y", "m", "plant COM shift across each link"),
    ("damping", "N m s/rad", "plant joint damping added"),
    (
        "friction",
        "N m",
        "plant joint dry friction (frictionloss) added",
    ),
    ("armature", "kg m²", "plant rotor armature added"),
    ("gravity_scale", "", "plant gravity × this"),
    (
        "ctrl_payload",
        "kg",
        "payload the controller's model assumes",
    ),
    ("ctrl_mass_scale", "", "controller model link masses × this"),
    (
        "ctrl_inertia_scale",
        "",
        "controller model link inertias × this",
    ),
    ("force_scale", "", "every force profile × this"),
    ("kp_ctrl", "N s/m", "controller gain Kp_ctrl (× I)"),
    ("kv", "N m s", "null-space damping Kv (× I)"),
    ("kq", "N m/rad", "posture stiffness Kq (× I)"),
    ("gd", "N/m", "target stiffness Gd (× I)"),
    ("cd", "N s/m", "target damping Cd (× I)"),
    ("md", "kg", "target inertia Md (× I)"),
    (
        "control_period",
        "s",
        "control period (a multiple of the physics step)",
    ),
    ("delay", "ticks", "actuation delay (whole number >= 0)"),
    ("noise_q", "rad", "joint angle noise std"),
    ("noise_qd", "rad/s", "joint velocity noise std"),
    ("noise_f", "N", "force measurement noise std"),
    ("seed", "", "noise seed (whole number)"),
];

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
}

/// One `--vary NAME=LO:HI:N`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Vary {
    /// Parameter name (see [`PARAMETERS`]).
    pub name: String,
    /// First value.
    pub lo: f64,
    /// Last value.
    pub hi: f64,
    /// Number of values (>= 1; 1 means just `lo`).
    pub n: usize,
}

impl Vary {
    /// The grid values, evenly spaced from `lo` to `hi`.
    pub fn values(&self) -> Vec<f64> {
        if self.n == 1 {
            return vec![self.lo];
        }
        (0..self.n)
            .map(|i| self.lo + (self.hi - self.lo) * i as f64 / (self.n - 1) as f64)
            .collect()
    }
}

impl FromStr for Vary {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad =
            |why: &str| format!("--vary '{s}': {why}; expected NAME=LO:HI:N, e.g. payload=0:2:9");
        let (name, range) = s.split_once('=').ok_or_else(|| bad("no '='"))?;
        let name = name.trim();
        let Some((_, unit, _)) = PARAMETERS.iter().find(|(p, _, _)| *p == name) else {
            let names: Vec<&str> = PARAMETERS.iter().map(|p| p.0).collect();
            return Err(format!(
                "--vary '{s}': unknown parameter '{name}'; known: {}",
                names.join(", ")
            ));
        };
        let parts: Vec<&str> = range.split(':').collect();
        if parts.len() != 3 {
            return Err(bad("the range needs three ':'-separated fields"));
        }
        let num = |p: &str, what: &str| {
            p.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(&format!("{what} '{p}' is not a finite number")))
        };
        let lo = num(parts[0], "LO")?;
        let hi = num(parts[1], "HI")?;
        let n: usize = parts[2]
            .trim()
            .parse()
            .map_err(|_| bad(&format!("N '{}' is not a whole number", parts[2])))?;
        if n == 0 {
            return Err(bad("N = 0 gives an empty range"));
        }
        if hi < lo {
            return Err(bad(&format!(
                "HI = {hi} is below LO = {lo} (an empty range)"
            )));
        }
        if n > 1 && hi == lo {
            return Err(bad("LO = HI with N > 1 repeats one value"));
        }
        let v = Vary {
            name: name.to_string(),
            lo,
            hi,
            n,
        };
        if *unit == "ticks" || name == "seed" {
            for x in v.values() {
                if x < 0.0 || x.fract() != 0.0 {
                    return Err(bad(&format!(
                        "{name} must take whole values >= 0, and {x} is not"
                    )));
                }
            }
        }
        Ok(v)
    }
}

/// `--shard K/N`: the K-th of N interleaved slices of the grid (case i belongs to shard
/// i mod N + 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 1-based shard index.
    pub k: usize,
    /// Number of shards.
    pub n: usize,
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad =
            |why: String| format!("--shard '{s}': {why}; expected K/N with 1 <= K <= N, e.g. 1/4");
        let (k, n) = s.split_once('/').ok_or_else(|| bad("no '/'".to_string()))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| bad(format!("K '{k}' is not a whole number")))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| bad(format!("N '{n}' is not a whole number")))?;
        if n == 0 || k == 0 || k > n {
            return Err(bad(format!("shard {k} of {n} is out of range")));
        }
        Ok(Shard { k, n })
    }
}

impl Shard {
    fn owns(&self, case: usize) -> bool {
        case % self.n + 1 == self.k
    }
}

/// Sets one varied parameter on a scenario.
///
/// # Errors
/// An unknown name (the CLI checks names first, so only programmatic callers see this).
pub fn apply(s: &mut Scenario, name: &str, v: f64) -> Result<(), String> {
    let gain = |x: f64| crate::control::Gain::Scalar(x);
    let scale_force = |p: &mut ForceProfile, k: f64| match p {
        ForceProfile::Constant { value, .. }
        | ForceProfile::OnOff { value, .. }
        | ForceProfile::Ramp { value, .. } => *value = value.map(|x| x * k),
        ForceProfile::Sinusoid {
            amplitude, offset, ..
        } => {
            *amplitude = amplitude.map(|x| x * k);
            *offset = offset.map(|x| x * k);
        }
    };
    match name {
        "payload" => s.plant_perturbation.payload = v,
        "mass_scale" => s.plant_perturbation.mass_scale = v,
        "inertia_scale" => s.plant_perturbation.inertia_scale = v,
        "com_shift_x" => s.plant_perturbation.com_shift[0] = v,
        "com_shift_y" => s.plant_perturbation.com_shift[1] = v,
        "damping" => s.plant_perturbation.damping = v,
        "friction" => s.plant_perturbation.friction = v,
        "armature" => s.plant_perturbation.armature = v,
        "gravity_scale" => s.plant_perturbation.gravity_scale = v,
        "ctrl_payload" => s.controller_perturbation.payload = v,
        "ctrl_mass_scale" => s.controller_perturbation.mass_scale = v,
        "ctrl_inertia_scale" => s.controller_perturbation.inertia_scale = v,
        "force_scale" => {
            s.forces
                .iter_mut()
                .for_each(|f| scale_force(&mut f.profile, v));
            for var in &mut s.variants {
                var.forces
                    .iter_mut()
                    .for_each(|f| scale_force(&mut f.profile, v));
            }
        }
        "kp_ctrl" => s.controller.kp_ctrl = gain(v),
        "kv" => s.controller.kv = gain(v),
        "kq" => s.controller.kq = gain(v),
        "gd" => s.controller.target.gd = Matrix2::identity() * v,
        "cd" => s.controller.target.cd = Matrix2::identity() * v,
        "md" => s.controller.target.md = Matrix2::identity() * v,
        "control_period" => s.control_period = Some(v),
        "delay" => s.delay_ticks = v as usize,
        "noise_q" => s.noise.q = v,
        "noise_qd" => s.noise.qd = v,
        "noise_f" => s.noise.force = v,
        "seed" => s.noise.seed = v as u64,
        _ => return Err(format!("unknown sweep parameter '{name}'")),
    }
    Ok(())
}

/// The metrics of one case (all SI).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct CaseMetrics {
    /// RMS |x − x_imp| (m).
    pub rms_e: Option<f64>,
    /// max |x − x_imp| (m).
    pub max_e: Option<f64>,
    /// RMS |w| (N).
    pub rms_w: Option<f64>,
    /// max |w| after the transient (N).
    pub max_w: Option<f64>,
    /// |x(end) − (x0 + Gd⁻¹ f)|: the steady-state error against the ideal impedance (m).
    pub steady_state_error: Option<f64>,
    /// The steady-state error the notes predict for unmeasured static forces:
    /// |(Kp_ctrl Υ)⁻¹ f_u| with f_u the task-space part of the plant/model gravity mismatch (m).
    pub predicted_error: Option<f64>,
    /// max |τ_i| over joints (N m).
    pub peak_torque: Option<f64>,
    /// 2 % settle time (s).
    pub settle_time: Option<f64>,
    /// Realized static stiffness along x and y (N/m).
    pub stiffness_x: Option<f64>,
    /// See `stiffness_x`.
    pub stiffness_y: Option<f64>,
    /// Realized damping along x and y (N s/m).
    pub damping_x: Option<f64>,
    /// See `damping_x`.
    pub damping_y: Option<f64>,
    /// Null-space audit: posture drift with no force (rad).
    pub posture_drift: Option<f64>,
    /// Null-space audit: tip drift while the null space moves (m).
    pub null_tip_drift: Option<f64>,
    /// Null-space audit: null-space motion under the push (rad).
    pub null_motion: Option<f64>,
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseRow {
    /// Case index in the full grid.
    pub case: usize,
    /// The varied parameters' values, in `--vary` order.
    pub params: Vec<(String, f64)>,
    /// `ok`, `diverged` (the run stopped early) or `error` (the case could not run).
    pub status: String,
    /// Why it diverged or failed.
    pub reason: Option<String>,
    /// Time of divergence (s).
    pub diverged_at: Option<f64>,
    /// Metrics.
    pub metrics: CaseMetrics,
}

/// The grid, written to `sweep-meta.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepMeta {
    /// Base scenario file.
    pub scenario: String,
    /// Varied parameters.
    pub vary: Vec<Vary>,
    /// Cases in the full grid.
    pub cases: usize,
    /// Shard of this directory, if any.
    pub shard: Option<Shard>,
    /// Steady-state error tolerance used by the report (m).
    pub tolerance: f64,
}

/// What to sweep.
#[derive(Debug, Clone)]
pub struct SweepRequest {
    /// Base scenario.
    pub scenario: PathBuf,
    /// Varied parameters (the grid is their Cartesian product, the last varying fastest).
    pub vary: Vec<Vary>,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
    /// Run only this slice.
    pub shard: Option<Shard>,
    /// Output directory.
    pub out: PathBuf,
    /// Skip the cases already in the output directory.
    pub resume: bool,
    /// Show a progress bar on stderr.
    pub progress: bool,
    /// Steady-state error tolerance for the report (m).
    pub tolerance: f64,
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
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> SweepError {
    SweepError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// The grid points in case order (the last `--vary` varies fastest).
pub fn grid(vary: &[Vary]) -> Vec<Vec<(String, f64)>> {
    let mut cases: Vec<Vec<(String, f64)>> = vec![vec![]];
    for v in vary {
        let vals = v.values();
        cases = cases
            .into_iter()
            .flat_map(|c| {
                vals.iter().map(move |&x| {
                    let mut c2 = c.clone();
                    c2.push((v.name.clone(), x));
                    c2
                })
            })
            .collect();
    }
    cases
}

/// Predicted steady-state error of unmeasured static forces (the notes: `m g / (Kp_ctrl Υ)` for
/// a payload): f_u = −J#ᵀ (g_plant(q) − g_ctrl(q)) at the final configuration, error
/// (Kp_ctrl Υ)⁻¹ f_u.
fn predicted_error<const N: usize>(r: &Resolved, q: &VecN<N>) -> Option<f64> {
    let plant = PlanarChain::<N>::new(&r.plant_chain.params).ok()?;
    let ctrl = PlanarChain::<N>::new(&r.controller_params).ok()?;
    let dg = plant.gravity_torque(q) - ctrl.gravity_torque(q);
    // The missing torque dg acts like an external torque τe = dg on the load side.
    let f_u: Vector2<f64> = crate::control::task::tip_force_equivalent(&ctrl, q, &(-dg)).ok()?;
    let kp = r
        .scenario
        .controller
        .kp_ctrl
        .to_matrix::<2>(
            "kp_ctrl",
            "",
            crate::control::config::Definiteness::Positive,
        )
        .ok()?;
    let ups = r.scenario.controller.target.factorise().ok()?.upsilon();
    Some(((kp * ups).try_inverse()? * f_u).norm())
}

fn run_case(
    base: &Scenario,
    path: &Path,
    case: usize,
    params: &[(String, f64)],
    cache: &PlantCache,
) -> CaseRow {
    let mut row = CaseRow {
        case,
        params: params.to_vec(),
        status: "ok".to_string(),
        reason: None,
        diverged_at: None,
        metrics: CaseMetrics::default(),
    };
    let mut s = base.clone();
    for (name, v) in params {
        if let Err(e) = apply(&mut s, name, *v) {
            row.status = "error".into();
            row.reason = Some(e);
            return row;
        }
    }
    let r = match s.resolve_cached(path, None, Some(cache)) {
        Ok(r) => r,
        Err(e) => {
            row.status = "error".into();
            row.reason = Some(e.to_string());
            return row;
        }
    };
    // A case keeps no log: its numbers are accumulated as the rows pass.
    let mut acc = MetricsSink::new(report::metrics_spec(&r));
    let outcome = match cosim::run_into(&r, PlantKind::Mujoco, &mut acc) {
        Ok(o) => o,
        Err(e) => {
            row.status = "error".into();
            row.reason = Some(e.to_string());
            return row;
        }
    };
    let sum = report::summarize_metrics(&r, &acc, outcome.abort.as_ref(), PlantKind::Mujoco);
    let m = &sum.metrics;
    if let Some(a) = &outcome.abort {
        row.status = "diverged".into();
        row.reason = Some(a.reason.clone());
        row.diverged_at = Some(a.time);
        row.metrics.peak_torque = m.peak_tau.iter().copied().reduce(f64::max);
        return row;
    }
    let x0 = Vector2::from(r.scenario.controller.x0);
    let gd_inv = r.scenario.controller.target.gd.try_inverse();
    let f_final: Option<Vector2<f64>> = r
        .forces
        .iter()
        .filter(|f| f.at_tip)
        .map(|f| f.spec.profile.final_value())
        .try_fold(Vector2::zeros(), |acc, v| v.map(|v| acc + v));
    if let (Some(gi), Some(f), Some(xe)) = (gd_inv, f_final, acc.final_tip()) {
        row.metrics.steady_state_error = Some((xe - x0 - gi * f).norm());
    }
    let q_end = acc.final_q();
    row.metrics.predicted_error = match r.n() {
        3 if q_end.len() == 3 => predicted_error::<3>(&r, &VecN::<3>::from_column_slice(&q_end)),
        4 if q_end.len() == 4 => predicted_error::<4>(&r, &VecN::<4>::from_column_slice(&q_end)),
        _ => None,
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

fn read_rows(path: &Path) -> Result<Vec<CaseRow>, SweepError> {
    let f = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(io_err(path, e)),
    };
    let mut rows = Vec::new();
    for line in std::io::BufReader::new(f).lines() {
        let line = line.map_err(|e| io_err(path, e))?;
        // A line cut short by an interrupted write is ignored: that case is simply run again.
        if let Ok(r) = serde_json::from_str::<CaseRow>(&line) {
            rows.push(r);
        }
    }
    Ok(rows)
}

fn stream_name(shard: Option<Shard>) -> String {
    match shard {
        Some(s) => format!("shard-{}-of-{}.jsonl", s.k, s.n),
        None => "cases.jsonl".to_string(),
    }
}

/// Runs a sweep; see the module docs for the files it writes.
///
/// # Errors
/// A bad argument or scenario (before anything runs), or an I/O error.
pub fn run_sweep(req: &SweepRequest) -> Result<SweepOutcome, SweepError> {
    if req.vary.is_empty() {
        return Err(SweepError::Argument(
            "give at least one --vary NAME=LO:HI:N".to_string(),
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
    if req.threads == Some(0) {
        return Err(SweepError::Argument(
            "--threads 0: expected at least 1 worker thread".to_string(),
        ));
    }
    let base = Scenario::from_file(&req.scenario)?;
    // Resolve the base once so a broken scenario fails before any case runs.
    base.clone().resolve(&req.scenario, None)?;
    crate::output::ensure_writable_dir(&req.out).map_err(|e| SweepError::Output(e.to_string()))?;
    let cases = grid(&req.vary);
    let meta = SweepMeta {
        scenario: req.scenario.display().to_string(),
        vary: req.vary.clone(),
        cases: cases.len(),
        shard: req.shard,
        tolerance: req.tolerance,
    };
    let meta_path = req.out.join("sweep-meta.json");
    if req.resume
        && let Ok(text) = std::fs::read_to_string(&meta_path)
    {
        {
            let old: SweepMeta = serde_json::from_str(&text).map_err(|e| io_err(&meta_path, e))?;
            if old.vary != meta.vary || old.scenario != meta.scenario || old.shard != meta.shard {
                return Err(SweepError::Argument(format!(
                    "--resume: {} describes another sweep ({} with {:?}); use a fresh --out",
                    meta_path.display(),
                    old.scenario,
                    old.vary.iter().map(|v| &v.name).collect::<Vec<_>>()
                )));
            }
        }
    }
    std::fs::write(
        &meta_path,
        serde_json::to_string_pretty(&meta).unwrap_or_default(),
    )
    .map_err(|e| io_err(&meta_path, e))?;
    let stream_path = req.out.join(stream_name(req.shard));
    let done: Vec<CaseRow> = if req.resume {
        read_rows(&stream_path)?
    } else {
        Vec::new()
    };
    let done_ids: std::collections::HashSet<usize> = done.iter().map(|r| r.case).collect();
    let todo: Vec<(usize, &Vec<(String, f64)>)> = cases
        .iter()
        .enumerate()
        .filter(|(i, _)| req.shard.is_none_or(|s| s.owns(*i)) && !done_ids.contains(i))
        .collect();
    // Start the stream afresh with only the complete rows: a line cut short by an interruption
    // would otherwise swallow the next row appended after it.
    let mut clean = String::new();
    for r in &done {
        clean.push_str(&serde_json::to_string(r).unwrap_or_default());
        clean.push('\n');
    }
    std::fs::write(&stream_path, clean).map_err(|e| io_err(&stream_path, e))?;
    let file = std::fs::OpenOptions::new()
        .append(true)
        .open(&stream_path)
        .map_err(|e| io_err(&stream_path, e))?;
    let writer = Mutex::new(std::io::BufWriter::new(file));
    let cache = PlantCache::default();
    let bar = if req.progress {
        let b = indicatif::ProgressBar::new(todo.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} cases, ETA {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(req.threads.unwrap_or(0))
        .build()
        .map_err(|e| SweepError::Argument(format!("cannot start the worker threads: {e}")))?;
    let write_error: Mutex<Option<SweepError>> = Mutex::new(None);
    pool.install(|| {
        todo.par_iter().for_each(|(i, params)| {
            let row = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                run_case(&base, &req.scenario, *i, params, &cache)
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
                },
            };
            let line = serde_json::to_string(&row).unwrap_or_default();
            if let Ok(mut w) = writer.lock()
                && let Err(e) = writeln!(w, "{line}").and_then(|_| w.flush())
                && let Ok(mut we) = write_error.lock()
            {
                we.get_or_insert(io_err(&stream_path, e));
            }
            bar.inc(1);
        });
    });
    bar.finish_and_clear();
    if let Some(e) = write_error.into_inner().ok().flatten() {
        return Err(e);
    }
    drop(writer);
    let mut rows = read_rows(&stream_path)?;
    rows.sort_by_key(|r| r.case);
    rows.dedup_by_key(|r| r.case);
    let mut files = vec![meta_path, stream_path];
    if req.shard.is_none() {
        files.extend(write_table(&req.out, &meta, &rows)?);
    }
    Ok(SweepOutcome {
        rows,
        files,
        resumed: done_ids.len(),
    })
}

/// Joins the shard directories of one sweep into the table the unsharded sweep writes, in
/// `out`.
///
/// # Errors
/// Directories of different sweeps, missing cases, or I/O errors.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<SweepOutcome, SweepError> {
    let mut meta: Option<SweepMeta> = None;
    let mut rows: BTreeMap<usize, CaseRow> = BTreeMap::new();
    for d in dirs {
        let mp = d.join("sweep-meta.json");
        let text = std::fs::read_to_string(&mp)
            .map_err(|e| io_err(&mp, format!("{e} (is this a sweep output directory?)")))?;
        let m: SweepMeta = serde_json::from_str(&text).map_err(|e| io_err(&mp, e))?;
        if let Some(first) = &meta
            && (first.vary != m.vary || first.scenario != m.scenario)
        {
            return Err(SweepError::Argument(format!(
                "{} belongs to another sweep than {}",
                d.display(),
                dirs[0].display()
            )));
        }
        let stream = d.join(stream_name(m.shard));
        for r in read_rows(&stream)? {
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
    crate::output::ensure_writable_dir(out).map_err(|e| SweepError::Output(e.to_string()))?;
    let rows: Vec<CaseRow> = rows.into_values().collect();
    let mp = out.join("sweep-meta.json");
    std::fs::write(&mp, serde_json::to_string_pretty(&meta).unwrap_or_default())
        .map_err(|e| io_err(&mp, e))?;
    let mut files = vec![mp];
    files.extend(write_table(out, &meta, &rows)?);
    Ok(SweepOutcome {
        rows,
        files,
        resumed: 0,
    })
}

/// A metric column: header (name and unit) and how to read it from a row.
type MetricColumn = (&'static str, fn(&CaseMetrics) -> Option<f64>);

fn metric_columns() -> Vec<MetricColumn> {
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
    ]
}

fn fmt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| format!("{x:e}"))
}

fn write_table(out: &Path, meta: &SweepMeta, rows: &[CaseRow]) -> Result<Vec<PathBuf>, SweepError> {
    let csv_path = out.join("sweep.csv");
    let mut w = csv::Writer::from_path(&csv_path).map_err(|e| io_err(&csv_path, e))?;
    let mut header: Vec<String> = vec!["case".into()];
    header.extend(meta.vary.iter().map(|v| v.name.clone()));
    header.extend(["status".into(), "diverged_at_s".into()]);
    header.extend(metric_columns().iter().map(|(n, _)| n.to_string()));
    header.push("reason".into());
    w.write_record(&header).map_err(|e| io_err(&csv_path, e))?;
    for r in rows {
        let mut rec: Vec<String> = vec![r.case.to_string()];
        rec.extend(r.params.iter().map(|(_, v)| format!("{v}")));
        rec.push(r.status.clone());
        rec.push(fmt(r.diverged_at));
        rec.extend(metric_columns().iter().map(|(_, f)| fmt(f(&r.metrics))));
        rec.push(r.reason.clone().unwrap_or_default());
        w.write_record(&rec).map_err(|e| io_err(&csv_path, e))?;
    }
    w.flush().map_err(|e| io_err(&csv_path, e))?;
    let json_path = out.join("sweep.json");
    let doc = serde_json::json!({ "meta": meta, "rows": rows });
    std::fs::write(
        &json_path,
        serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n",
    )
    .map_err(|e| io_err(&json_path, e))?;
    let png = out.join("sweep.png");
    let mut files = vec![csv_path, json_path];
    let ok = |r: &CaseRow, f: fn(&CaseMetrics) -> Option<f64>| {
        if r.status == "ok" {
            f(&r.metrics)
        } else {
            None
        }
    };
    let drew = match meta.vary.as_slice() {
        [v] => {
            let x: Vec<f64> = rows.iter().map(|r| r.params[0].1).collect();
            let mut series = vec![
                (
                    "steady-state error |x − x_ss|".to_string(),
                    rows.iter()
                        .map(|r| ok(r, |m| m.steady_state_error))
                        .collect(),
                ),
                (
                    "max |x − x_imp|".to_string(),
                    rows.iter().map(|r| ok(r, |m| m.max_e)).collect::<Vec<_>>(),
                ),
            ];
            if rows
                .iter()
                .any(|r| r.metrics.predicted_error.is_some_and(|p| p > 0.0))
            {
                series.push((
                    "predicted (Kp_ctrl Υ)⁻¹ f_u".to_string(),
                    rows.iter().map(|r| ok(r, |m| m.predicted_error)).collect(),
                ));
            }
            crate::io::figures::sweep_line_figure(
                &x,
                &series,
                &axis_label(&v.name),
                "error (m)",
                &format!("sweep of {}", v.name),
                &png,
                true,
            )
        }
        [a, b, ..] => {
            let xs = b.values();
            let ys = a.values();
            let values: Vec<Vec<Option<f64>>> = (0..ys.len())
                .map(|iy| {
                    (0..xs.len())
                        .map(|ix| {
                            rows.iter()
                                .find(|r| r.params[0].1 == ys[iy] && r.params[1].1 == xs[ix])
                                .and_then(|r| ok(r, |m| m.steady_state_error))
                                .map(|v| v * 1e3)
                        })
                        .collect()
                })
                .collect();
            crate::io::figures::heatmap_figure(
                &xs,
                &ys,
                &values,
                &axis_label(&b.name),
                &axis_label(&a.name),
                "steady-state error (mm)",
                &format!("sweep of {} × {}", a.name, b.name),
                &png,
            )
        }
        [] => Ok(()),
    };
    if let Err(e) = drew {
        return Err(io_err(&png, e));
    }
    files.push(png);
    let md = out.join("report.md");
    std::fs::write(&md, report_markdown(meta, rows)).map_err(|e| io_err(&md, e))?;
    files.push(md);
    Ok(files)
}

fn axis_label(name: &str) -> String {
    match PARAMETERS.iter().find(|p| p.0 == name) {
        Some((n, u, _)) if !u.is_empty() => format!("{n} ({u})"),
        _ => name.to_string(),
    }
}

/// The short markdown report: how many cases are within tolerance, degraded, unstable; where
/// the boundaries lie; prediction and measurement side by side.
pub fn report_markdown(meta: &SweepMeta, rows: &[CaseRow]) -> String {
    let tol = meta.tolerance;
    let class = |r: &CaseRow| match (r.status.as_str(), r.metrics.steady_state_error) {
        ("ok", Some(e)) if e <= tol => "within tolerance",
        ("ok", _) => "degraded",
        ("diverged", _) => "unstable",
        _ => "error",
    };
    let mut s = String::new();
    let _ = writeln!(s, "# Sweep report\n");
    let _ = writeln!(
        s,
        "Scenario `{}`; {} cases over {}.",
        meta.scenario,
        rows.len(),
        meta.vary
            .iter()
            .map(|v| format!("`{}` = {}..{} ({} values)", v.name, v.lo, v.hi, v.n))
            .collect::<Vec<_>>()
            .join(" × ")
    );
    let _ = writeln!(
        s,
        "Tolerance: steady-state error against the ideal impedance (|x(end) − x0 − Gd⁻¹ f|) ≤ {tol} m.\n"
    );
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
            first_bad
                .params
                .iter()
                .map(|(n, v)| format!("{n} = {v}"))
                .collect::<Vec<_>>()
                .join(", "),
            first_bad.reason.clone().unwrap_or_else(|| format!(
                "steady-state error {}",
                fmt(first_bad.metrics.steady_state_error)
            ))
        );
    }
    let _ = writeln!(
        s,
        "| case | {} | class | steady-state error (m) | predicted (m) | max e (m) | stiffness x, y (N/m) | posture drift (rad) | null-space tip drift (m) |",
        meta.vary
            .iter()
            .map(|v| v.name.as_str())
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
                .map(|(_, v)| format!("{v}"))
                .collect::<Vec<_>>()
                .join(" | "),
            class(r),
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
        "\n`predicted` is the notes' estimate for unmeasured static forces, (Kp_ctrl Υ)⁻¹ f_u with f_u = −J#ᵀ(g_plant − g_model) at the final configuration (m g / (Kp_ctrl Υ) for a tip payload); dry friction and dynamics are not in it."
    );
    s
}
