//! The sweep's files on disk: the grid (`sweep-meta.json`) and the journal of finished cases
//! (`cases.jsonl` or one per shard), one JSON row per case, appended as cases finish.

use std::io::BufRead;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::SweepError;
use super::params::{Shard, Vary};
use super::sample::Sampling;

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
    /// The steady-state error predicted for unmeasured static forces by the law that ran
    /// (docs/controllers.md): its static compliance to f_u, the task-space part of the
    /// plant/model gravity mismatch (m); none for `pd-gravity`.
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
    /// How far the tip passed the target along Gd⁻¹ f, over |Gd⁻¹ f| (0: never).
    #[serde(default)]
    pub overshoot: Option<f64>,
    /// max_i peak |τ_i| / torque_limit_i, for a scenario with a torque limit.
    #[serde(default)]
    pub torque_use: Option<f64>,
    /// The largest joint speed |q̇_i| (rad/s).
    #[serde(default)]
    pub max_joint_speed: Option<f64>,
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
    /// Why it diverged (or went faster than the joint-speed bound), from what the run did
    /// before it stopped ([`super::watch::Watch::cause`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cause: Option<super::watch::Cause>,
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
    /// The control law that replaced the scenario's (`cosim sweep --controller`), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<String>,
    /// The Monte-Carlo draws (`--samples`, `--seed`, `--dist`), instead of a grid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampling: Option<Sampling>,
    /// The classification thresholds beside the tolerance (`--criteria`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub criteria: Option<super::criteria::Criteria>,
    /// What the cases were computed from, by content: `--resume` and `merge` compare it, so
    /// an edited scenario or model is noticed even under the same path. (Absent in journals
    /// written before it existed; those are refused by `--resume` and `merge`.)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub content: Option<Content>,
    /// The scenario asks for analysis probes but the cases did not run them (a Monte-Carlo
    /// sweep's default, or `--no-probes`): their columns are empty. Absent (false) in journals
    /// written before it existed, which ran them as the scenario said.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub probes_skipped: bool,
}

/// The content the cases of a sweep depend on, as SHA-256 hashes.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Content {
    /// The scenario as parsed (its JSON re-serialised, so whitespace and key order do not
    /// count, but every value does), with `--controller` applied.
    pub scenario_sha256: String,
    /// Each model file the scenario reads (the plant MJCF, a controller-model JSON), as
    /// (path, SHA-256).
    pub files: Vec<(String, String)>,
}

impl Content {
    /// The content of `base` (parsed from `path`, resolved as `resolved`).
    pub fn of(base: &crate::scenario::Scenario, resolved: &crate::scenario::Resolved) -> Content {
        use sha2::{Digest, Sha256};
        let json = serde_json::to_string(base).unwrap_or_default();
        let mut files = vec![resolved.model_path.clone()];
        if !matches!(base.controller_model.as_str(), "from-mjcf" | "table1") {
            let dir = resolved.path.parent().unwrap_or(Path::new("."));
            files.push(dir.join(&base.controller_model));
        }
        Content {
            scenario_sha256: format!("{:x}", Sha256::digest(json.as_bytes())),
            files: files
                .iter()
                .map(|p| (p.display().to_string(), crate::io::report::sha256_file(p)))
                .collect(),
        }
    }

    /// The content of the spatial scenario `base` (parsed from `path`, resolved as
    /// `resolved`): its JSON, the plant MJCF and a controller parameter file if it names one.
    pub fn of_spatial(
        base: &crate::scenario::spatial::SpatialScenario,
        resolved: &crate::scenario::spatial::SpatialResolved,
    ) -> Content {
        use sha2::{Digest, Sha256};
        let json = serde_json::to_string(base).unwrap_or_default();
        let mut files = vec![resolved.model_path.clone()];
        if base.controller_model != "from-mjcf" {
            let dir = resolved.path.parent().unwrap_or(Path::new("."));
            files.push(dir.join(&base.controller_model));
        }
        Content {
            scenario_sha256: format!("{:x}", Sha256::digest(json.as_bytes())),
            files: files
                .iter()
                .map(|p| (p.display().to_string(), crate::io::report::sha256_file(p)))
                .collect(),
        }
    }

    /// What differs from `other` (`None`: the same content), for a message.
    pub fn differs_from(&self, other: &Content) -> Option<String> {
        let short = |h: &str| h.chars().take(12).collect::<String>();
        if self.scenario_sha256 != other.scenario_sha256 {
            return Some(format!(
                "the scenario's content differs (SHA-256 {} vs {})",
                short(&self.scenario_sha256),
                short(&other.scenario_sha256)
            ));
        }
        if self.files.len() != other.files.len() {
            return Some(format!(
                "the model files differ ({} vs {} files)",
                self.files.len(),
                other.files.len()
            ));
        }
        for ((pa, ha), (pb, hb)) in self.files.iter().zip(&other.files) {
            if ha != hb {
                return Some(format!(
                    "model file {pa}{} differs (SHA-256 {} vs {})",
                    if pa == pb {
                        String::new()
                    } else {
                        format!(" (now {pb})")
                    },
                    short(ha),
                    short(hb)
                ));
            }
        }
        None
    }
}

impl SweepMeta {
    /// The parameter columns of the table: the varied or the sampled parameters, in order.
    pub fn param_names(&self) -> Vec<String> {
        match &self.sampling {
            Some(s) => s.dists.iter().map(|d| d.name.clone()).collect(),
            None => self.vary.iter().map(|v| v.name.clone()).collect(),
        }
    }

    /// How parameter `k`'s value `v` is shown in tables (a categorical one by its name).
    pub fn label(&self, k: usize, v: f64) -> String {
        match self.vary.get(k) {
            Some(vary) if self.sampling.is_none() => vary.label(v),
            _ => format!("{v}"),
        }
    }

    /// The criteria in force (none given: only the tolerance and the default speed bound).
    pub fn criteria(&self) -> super::criteria::Criteria {
        self.criteria.clone().unwrap_or_default()
    }

    /// Classifies a row with this sweep's tolerance and criteria.
    pub fn classify(&self, row: &CaseRow) -> super::criteria::Classified {
        super::criteria::classify(row, self.tolerance, &self.criteria())
    }

    /// Whether `other` describes the same cases (the scenario, the grid or the draws, the
    /// controller).
    pub fn same_cases(&self, other: &SweepMeta) -> bool {
        self.scenario == other.scenario
            && self.vary == other.vary
            && self.sampling == other.sampling
            && self.controller == other.controller
    }

    /// Why the cases journaled under `self` cannot be joined with those of `other` (`None`:
    /// they can): the content of the scenario or a model file, then the grid, the draws and
    /// the controller, each named. The scenario's path may differ (shards run elsewhere).
    pub fn mismatch(&self, other: &SweepMeta) -> Option<String> {
        match (&self.content, &other.content) {
            (Some(a), Some(b)) => {
                if let Some(d) = a.differs_from(b) {
                    return Some(d);
                }
            }
            _ => {
                return Some(
                    "a journal without content hashes (written by an older cosim) cannot be checked against the scenario"
                        .to_string(),
                );
            }
        }
        if self.vary != other.vary {
            return Some(format!(
                "the grid differs ({} vs {})",
                describe_vary(&self.vary),
                describe_vary(&other.vary)
            ));
        }
        if self.sampling != other.sampling {
            let d = |s: &Option<Sampling>| {
                s.as_ref().map_or_else(
                    || "no draws".to_string(),
                    |s| format!("{} samples, seed {}", s.samples, s.seed),
                )
            };
            return Some(format!(
                "the Monte-Carlo draws differ ({} vs {}, or their distributions)",
                d(&self.sampling),
                d(&other.sampling)
            ));
        }
        if self.probes_skipped != other.probes_skipped {
            let d = |skipped: bool| if skipped { "skipped" } else { "run" };
            return Some(format!(
                "the scenario's analysis probes were {} then and are {} now (--probes, --no-probes)",
                d(self.probes_skipped),
                d(other.probes_skipped)
            ));
        }
        if self.controller != other.controller {
            return Some(format!(
                "--controller differs ({:?} vs {:?})",
                self.controller, other.controller
            ));
        }
        self.criteria_mismatch(other)
    }

    /// Which thresholds differ from `other`'s (the tolerance and each criterion, by name):
    /// rows judged under one set must not be reported under another, and the joint-speed
    /// bound stops a run early, so it changes the rows themselves.
    fn criteria_mismatch(&self, other: &SweepMeta) -> Option<String> {
        let mut diffs = Vec::new();
        if self.tolerance.to_bits() != other.tolerance.to_bits() {
            diffs.push(format!(
                "tolerance {} vs {} m",
                self.tolerance, other.tolerance
            ));
        }
        let fields = |c: &SweepMeta| match serde_json::to_value(c.criteria()) {
            Ok(serde_json::Value::Object(m)) => m,
            _ => serde_json::Map::new(),
        };
        let (a, b) = (fields(self), fields(other));
        let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
        keys.sort();
        keys.dedup();
        let shown =
            |v: Option<&serde_json::Value>| v.map_or("none".to_string(), ToString::to_string);
        for k in keys {
            if a.get(k) != b.get(k) {
                diffs.push(format!("{k} {} vs {}", shown(a.get(k)), shown(b.get(k))));
            }
        }
        (!diffs.is_empty()).then(|| format!("the criteria differ ({})", diffs.join(", ")))
    }
}

fn describe_vary(v: &[Vary]) -> String {
    if v.is_empty() {
        return "none".to_string();
    }
    v.iter()
        .map(|v| match &v.list {
            Some(l) => format!("{}={:?}", v.name, l),
            None => format!("{}={}:{}:{}", v.name, v.lo, v.hi, v.n),
        })
        .collect::<Vec<_>>()
        .join(" ")
}

pub(super) fn io_err(path: &Path, e: impl std::fmt::Display) -> SweepError {
    SweepError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

pub(super) fn read_rows(path: &Path) -> Result<Vec<CaseRow>, SweepError> {
    Ok(read_numbered_rows(path)?
        .into_iter()
        .map(|(_, r)| r)
        .collect())
}

/// The rows of a journal with their 1-based line numbers (for messages about one row).
pub(super) fn read_numbered_rows(path: &Path) -> Result<Vec<(usize, CaseRow)>, SweepError> {
    // A regular file only (a FIFO or a link to /dev/zero is refused, not read), of bounded size.
    let f = match crate::io::files::open_regular(path, crate::io::files::JOURNAL_LIMIT) {
        Ok(Some(f)) => f,
        Ok(None) => return Ok(Vec::new()),
        Err(e) => return Err(io_err(path, e)),
    };
    let mut rows = Vec::new();
    for (i, line) in std::io::BufReader::new(f).lines().enumerate() {
        let line = line.map_err(|e| io_err(path, e))?;
        // A line cut short by an interrupted write is ignored: that case is simply run again.
        if let Ok(r) = serde_json::from_str::<CaseRow>(&line) {
            rows.push((i + 1, r));
        }
    }
    Ok(rows)
}

/// Why journal row `row` (line `line` of `path`) does not belong to the sweep of `meta`, whose
/// cases are `cases` (`None`: it does): its case index is outside the grid, its shard does not
/// own it, or its parameters are not that case's. (A row is the output of one case; a row that
/// claims another's place would put a result where it was never computed.)
pub(super) fn row_outside_grid(
    meta: &SweepMeta,
    cases: &[Vec<(String, f64)>],
    path: &Path,
    line: usize,
    row: &CaseRow,
) -> Option<String> {
    let at = format!("{} line {line}", path.display());
    let Some(expected) = cases.get(row.case) else {
        return Some(format!(
            "{at}: case {} is outside the grid of {} cases (0 to {})",
            row.case,
            cases.len(),
            cases.len().saturating_sub(1)
        ));
    };
    if let Some(s) = meta.shard
        && !s.owns(row.case)
    {
        return Some(format!(
            "{at}: case {} does not belong to shard {}/{}",
            row.case, s.k, s.n
        ));
    }
    // Exact: the parameters are written and read back through serde_json's round-trip floats.
    let same = row.params.len() == expected.len()
        && row
            .params
            .iter()
            .zip(expected)
            .all(|((n, v), (m, w))| n == m && v.to_bits() == w.to_bits());
    (!same).then(|| {
        format!(
            "{at}: case {} has parameters {:?}, but the grid's case {} is {:?}",
            row.case, row.params, row.case, expected
        )
    })
}

pub(super) fn stream_name(shard: Option<Shard>) -> String {
    match shard {
        Some(s) => format!("shard-{}-of-{}.jsonl", s.k, s.n),
        None => "cases.jsonl".to_string(),
    }
}
