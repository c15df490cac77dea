//! `cosim benchmark`: a versioned robustness suite ([`suite`]) run for every law, scored per
//! category ([`score`]) and written as a leaderboard ([`output`]); `check` recomputes committed
//! results and names every unit that differs; `merge` joins result folders (shards, or a
//! user's law run from their own binary) only when they ran the same suite.
//!
//! A **unit** is one case run by one row of the table (a law, or the **oracle**: the paper's law
//! whose model is the plant's true one, every plant perturbation mirrored onto the controller's
//! model), or one margin search of one row. Units are independent: a unit's result depends on
//! the suite, its id and the row only, so threads, shards and resumes give the same numbers.
//! Each unit is appended to the journal (`journal.jsonl`, or `shard-K-of-N.jsonl`) when it
//! finishes; the results (`results.jsonl`, in suite order) and the leaderboard are written
//! when every unit is there.

pub mod check;
pub mod output;
pub mod run;
pub mod score;
pub mod suite;

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use self::suite::{Case, PULSE_FORCE, Pulses, Suite};
use crate::forces::ForceProfile;
use crate::scenario::{ForceSpec, PlantCache, Scenario};
use crate::study::margin::{self, Criterion};
use crate::study::parameters::DefaultRange;
use crate::study::sweep::criteria::DEFAULT_JOINT_SPEED;
use crate::study::sweep::journal::CaseRow;
use crate::study::sweep::{Domain, Shard, run_prepared};

/// The oracle row's label.
pub const ORACLE: &str = "oracle";
/// The law the oracle runs.
pub const ORACLE_LAW: &str = "paper";
/// Relative width of a margin's bracket: the benchmark ranks, it does not pin a boundary to
/// the last digit (as `cosim compare`'s default).
pub const MARGIN_PRECISION: f64 = 1e-2;

/// Why a benchmark cannot run, check or merge.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchmarkError {
    /// The suite file (or a file it names) is wrong; the message names the field or file.
    #[error("{}: {message}", .path.display())]
    Suite {
        /// The suite file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An argument is wrong; the message names the flag and value.
    #[error("{0}")]
    Argument(String),
    /// A scenario of the suite is invalid.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// A results folder cannot be used with this suite (another version, edited files).
    #[error("{}: {message}", .path.display())]
    Results {
        /// The folder or file.
        path: PathBuf,
        /// What differs.
        message: String,
    },
    /// The output folder cannot be used.
    #[error(transparent)]
    Output(#[from] crate::io::output::OutputError),
    /// Reading or writing a file failed.
    #[error("{}: {message}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
}

pub(crate) fn io_err(path: &Path, e: impl std::fmt::Display) -> BenchmarkError {
    BenchmarkError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// One row of the table: a label and the law it runs.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Row {
    /// The label (`oracle`, or the law's name).
    pub label: String,
    /// The registered law run.
    pub law: String,
    /// The controller's model is the plant's (every plant perturbation mirrored).
    pub oracle: bool,
}

impl Row {
    /// The row of `name`: a registered law, or [`ORACLE`].
    ///
    /// # Errors
    /// An unknown name (the message lists the registered laws).
    pub fn named(name: &str) -> Result<Row, BenchmarkError> {
        if name == ORACLE {
            return Ok(Row {
                label: ORACLE.into(),
                law: ORACLE_LAW.into(),
                oracle: true,
            });
        }
        crate::control::laws::find(name)
            .map_err(|e| BenchmarkError::Argument(format!("--controllers: {e}")))?;
        Ok(Row {
            label: name.into(),
            law: name.into(),
            oracle: false,
        })
    }
}

/// What one unit gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnitRow {
    /// `case:ID` or `margin:SCENARIO/CATEGORY/PARAM`.
    pub unit: String,
    /// The row's label.
    pub row: String,
    /// A case: whether it met its category's criteria (`None`: it could not run, not counted).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pass: Option<bool>,
    /// A case: `ok`, `diverged` or `error`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub status: Option<String>,
    /// A case: the criteria it failed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub failed: Vec<String>,
    /// A case: criteria not applied because the law does not realise the target impedance.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub not_applicable: Vec<String>,
    /// A case: |x(end) − x0 − Gd⁻¹ f| (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steady_state_error: Option<f64>,
    /// A case: max |x − x_imp| (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_e: Option<f64>,
    /// A case: when it diverged (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diverged_at: Option<f64>,
    /// Why it failed or could not run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub why: Option<String>,
    /// A margin search's result.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<MarginResult>,
}

/// A margin: from the nominal value toward the category's levels, the last value where the
/// criteria hold and the first where they fail.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MarginResult {
    /// `measured`, `beyond-range` (they hold at the end of the range), `fails-at-nominal`,
    /// `error` (a run could not be made).
    pub status: String,
    /// The nominal value.
    pub nominal: f64,
    /// The end of the search range.
    pub end: f64,
    /// Last value that holds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holds: Option<f64>,
    /// First value that fails.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fails: Option<f64>,
    /// Runs made.
    pub runs: usize,
}

/// What the units are, in suite order.
#[derive(Debug, Clone, PartialEq)]
pub enum Unit {
    /// A case.
    Case(Case),
    /// A margin search: scenario, category and parameter indices.
    Margin {
        /// Its id (`SCENARIO/CATEGORY/PARAM`).
        id: String,
        /// Scenario index.
        scenario: usize,
        /// Category index.
        category: usize,
        /// Parameter index in the category.
        param: usize,
    },
}

impl Unit {
    /// The unit's key in the journal.
    pub fn key(&self) -> String {
        match self {
            Unit::Case(c) => format!("case:{}", c.id),
            Unit::Margin { id, .. } => format!("margin:{id}"),
        }
    }
}

/// Every unit of a suite (margins first, being the longest), without the rows.
pub fn units(suite: &Suite) -> Vec<Unit> {
    let mut out = Vec::new();
    for (si, s) in suite.file.scenarios.iter().enumerate() {
        for (ci, c) in suite.file.categories.iter().enumerate() {
            for (pi, p) in c.params.iter().enumerate() {
                if p.margin {
                    out.push(Unit::Margin {
                        id: format!("{}/{}/{}", s.id, c.id, p.name),
                        scenario: si,
                        category: ci,
                        param: pi,
                    });
                }
            }
        }
    }
    out.extend(suite.cases().into_iter().map(Unit::Case));
    out
}

/// The scenarios of a suite, read once, with their paths.
pub struct Bases {
    scenarios: Vec<(Scenario, PathBuf)>,
    cache: PlantCache,
}

impl std::fmt::Debug for Bases {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bases")
            .field("scenarios", &self.scenarios.len())
            .finish_non_exhaustive()
    }
}

impl Bases {
    /// Reads every scenario of `suite` (the probes of the analysis turned off: no criterion
    /// reads them).
    ///
    /// # Errors
    /// A scenario that does not read or resolve.
    pub fn load(suite: &Suite) -> Result<Bases, BenchmarkError> {
        let mut scenarios = Vec::new();
        for s in &suite.file.scenarios {
            let path = suite.dir().join(&s.file);
            let mut sc = Scenario::from_file(&path)?;
            crate::study::check_no_variants(&sc, &path, "benchmark")
                .map_err(|e| BenchmarkError::Argument(e.0))?;
            sc.analysis.realized_impedance = false;
            sc.analysis.null_space_audit = false;
            sc.clone().resolve(&path, None)?;
            scenarios.push((sc, path));
        }
        Ok(Bases {
            scenarios,
            cache: PlantCache::default(),
        })
    }
}

/// The scenario of `case` for `row`: its parameter (or pulses) applied, its seed, its law, the
/// oracle's mirror.
fn case_scenario(
    suite: &Suite,
    bases: &Bases,
    case: &Case,
    value: Option<f64>,
    row: &Row,
) -> Scenario {
    let mut s = bases.scenarios[case.scenario].0.clone();
    s.controller.kind = row.law.clone();
    s.noise.seed = case.seed;
    if let (Some((name, level)), Some(ci)) = (&case.param, case.category) {
        let v = value.unwrap_or(*level);
        let cat = &suite.file.categories[ci];
        match (name.as_str(), cat.pulses) {
            (PULSE_FORCE, Some(p)) => add_pulses(
                &mut s,
                &p,
                &suite.file.scenarios[case.scenario].links,
                v,
                case.seed,
            ),
            _ => {
                if let Some(p) = crate::study::parameters::find(name) {
                    p.apply(&mut s, v);
                }
            }
        }
    }
    if row.oracle {
        mirror_plant(&mut s);
    }
    s
}

/// The oracle: the controller's model is given every plant perturbation it can represent (dry
/// friction it cannot: the analytic model has none).
fn mirror_plant(s: &mut Scenario) {
    let mut p = s.plant_perturbation.clone();
    p.friction = 0.0;
    s.controller_perturbation = p;
}

/// Adds `p.count` pulses of peak `force` (N; trapezoids of `p.width` s with edges of a quarter
/// of it) on links, at times and in directions drawn with `seed` (ChaCha8).
fn add_pulses(s: &mut Scenario, p: &Pulses, links: &[String], force: f64, seed: u64) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    // Stream 2: the measurement noise uses stream 0 and the motors' noise stream 1 of the
    // same seed.
    rng.set_stream(2);
    for _ in 0..p.count {
        let link = &links[rng.random_range(0..links.len())];
        let start = p.from + rng.random::<f64>() * (p.to - p.width - p.from);
        let angle = rng.random::<f64>() * std::f64::consts::TAU;
        s.forces.push(ForceSpec {
            at: link.clone(),
            profile: ForceProfile::OnOff {
                value: [force * angle.cos(), force * angle.sin()],
                times: vec![start, start + p.width],
                rise: 0.25 * p.width,
            },
        });
    }
}

/// Runs one case for one row and judges it on the category's criteria (the nominal case on
/// every criterion).
fn run_case_unit(
    suite: &Suite,
    bases: &Bases,
    case: &Case,
    value: Option<f64>,
    row: &Row,
) -> (UnitRow, CaseRow) {
    let s = case_scenario(suite, bases, case, value, row);
    let path = &bases.scenarios[case.scenario].1;
    let params: Vec<(String, f64)> = case
        .param
        .iter()
        .map(|(n, v)| (n.clone(), value.unwrap_or(*v)))
        .collect();
    let template = CaseRow {
        case: 0,
        params,
        status: "ok".into(),
        reason: None,
        diverged_at: None,
        metrics: Default::default(),
        cause: None,
    };
    let r = run_prepared(s, path, template, &bases.cache, DEFAULT_JOINT_SPEED);
    let criteria: &[Criterion] = match case.category {
        Some(ci) => &suite.criteria[ci],
        None => &[
            Criterion::Stable,
            Criterion::SteadyState,
            Criterion::Transient,
        ],
    };
    (judge(suite, case, row, criteria, &r), r)
}

fn judge(suite: &Suite, case: &Case, row: &Row, criteria: &[Criterion], r: &CaseRow) -> UnitRow {
    let mut u = UnitRow {
        unit: format!("case:{}", case.id),
        row: row.label.clone(),
        pass: None,
        status: Some(r.status.clone()),
        failed: Vec::new(),
        not_applicable: Vec::new(),
        steady_state_error: r.metrics.steady_state_error,
        max_e: r.metrics.max_e,
        diverged_at: r.diverged_at,
        why: None,
        margin: None,
    };
    let mut whys = Vec::new();
    for c in criteria {
        if !crate::study::compare::criterion_applies(&row.law, *c) {
            u.not_applicable.push(c.name().into());
            continue;
        }
        let tol = match c {
            Criterion::SteadyState => suite.file.criteria.steady_state,
            Criterion::Transient => suite.file.criteria.transient,
            Criterion::Stable => 0.0,
        };
        match margin::verdict(*c, tol, r) {
            Ok(v) if v.holds => {}
            Ok(v) => {
                u.failed.push(c.name().into());
                whys.push(v.why);
            }
            Err(e) => {
                u.why = Some(e.0);
                return u;
            }
        }
        // A diverged run fails every criterion for one reason: say it once.
        if r.status == "diverged" {
            break;
        }
    }
    u.pass = Some(u.failed.is_empty());
    if !whys.is_empty() {
        u.why = Some(whys.join("; "));
    }
    u
}

/// The end of a parameter's search range toward `toward` from `nominal`.
fn range_end(name: &str, nominal: f64, toward: f64) -> Option<f64> {
    let p = crate::study::parameters::find(name)?;
    let up = toward > nominal;
    Some(match p.range()? {
        DefaultRange::Absolute(lo, hi) => {
            if up {
                hi
            } else {
                lo
            }
        }
        DefaultRange::Factor(k) => {
            if up {
                nominal * k
            } else {
                nominal / k
            }
        }
    })
}

/// Bisects the boundary of the category's criteria from the nominal value toward the levels.
fn run_margin_unit(
    suite: &Suite,
    bases: &Bases,
    (scenario, category, param): (usize, usize, usize),
    row: &Row,
) -> UnitRow {
    let cat = &suite.file.categories[category];
    let lp = &cat.params[param];
    let id = format!(
        "{}/{}/{}",
        suite.file.scenarios[scenario].id, cat.id, lp.name
    );
    let base = &bases.scenarios[scenario].0;
    let mut out = UnitRow {
        unit: format!("margin:{id}"),
        row: row.label.clone(),
        pass: None,
        status: None,
        failed: Vec::new(),
        not_applicable: Vec::new(),
        steady_state_error: None,
        max_e: None,
        diverged_at: None,
        why: None,
        margin: None,
    };
    let Some(p) = crate::study::parameters::find(&lp.name) else {
        out.why = Some(format!("{}: not a study parameter", lp.name));
        return out;
    };
    let nominal = match p.nominal(base) {
        Ok(v) => v,
        Err(e) => {
            out.why = Some(format!("{}: {}", lp.name, e.0));
            return out;
        }
    };
    let far = lp.levels.iter().copied().fold(nominal, |a, v| {
        if (v - nominal).abs() > (a - nominal).abs() {
            v
        } else {
            a
        }
    });
    let Some(end) = range_end(&lp.name, nominal, far) else {
        out.why = Some(format!("{}: no search range", lp.name));
        return out;
    };
    let whole = p.domain() == Domain::Whole;
    let case = Case {
        id: format!("{id}/margin"),
        scenario,
        category: Some(category),
        param: Some((lp.name.clone(), nominal)),
        seed: suite::case_seed(
            &suite.file.name,
            suite.file.version,
            &format!("{id}/margin"),
        ),
    };
    let mut runs = 0;
    let mut holds = |v: f64| -> Result<bool, String> {
        runs += 1;
        let (u, _) = run_case_unit(suite, bases, &case, Some(v), row);
        u.pass.ok_or_else(|| u.why.unwrap_or_default())
    };
    let mut result = MarginResult {
        status: "measured".into(),
        nominal,
        end,
        holds: None,
        fails: None,
        runs: 0,
    };
    let outcome = (|| -> Result<(), String> {
        if !holds(nominal)? {
            result.status = "fails-at-nominal".into();
            result.fails = Some(nominal);
            return Ok(());
        }
        if holds(end)? {
            result.status = "beyond-range".into();
            result.holds = Some(end);
            return Ok(());
        }
        let (mut a, mut b) = (nominal, end);
        // At most 200 halvings: a bracket of 1e-2 relative is reached in ~20 from any range.
        for _ in 0..200 {
            let done = if whole {
                (b - a).abs() <= 1.0
            } else {
                (b - a).abs() <= MARGIN_PRECISION * a.abs().max(b.abs())
            };
            if done {
                break;
            }
            let mut m = 0.5 * (a + b);
            if whole {
                m = m.round();
                if m == a || m == b {
                    break;
                }
            }
            if holds(m)? {
                a = m;
            } else {
                b = m;
            }
        }
        result.holds = Some(a);
        result.fails = Some(b);
        Ok(())
    })();
    if let Err(e) = outcome {
        result.status = "error".into();
        out.why = Some(e);
    }
    result.runs = runs;
    out.margin = Some(result);
    out
}

/// Runs one unit for one row.
fn run_unit(suite: &Suite, bases: &Bases, unit: &Unit, row: &Row) -> UnitRow {
    match unit {
        Unit::Case(c) => run_case_unit(suite, bases, c, None, row).0,
        Unit::Margin {
            scenario,
            category,
            param,
            ..
        } => run_margin_unit(suite, bases, (*scenario, *category, *param), row),
    }
}

/// What to run.
#[derive(Debug, Clone)]
pub struct RunRequest {
    /// The suite (a file or its folder).
    pub suite: PathBuf,
    /// The rows (default: the suite's laws and the oracle).
    pub controllers: Option<Vec<String>>,
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
    /// Run only this slice of the units.
    pub shard: Option<Shard>,
    /// Skip the units already in the folder's journal.
    pub resume: bool,
    /// Only the units whose key contains one of these (the CI subset; empty: all).
    pub only: Vec<String>,
}

/// The rows of a request.
///
/// # Errors
/// An unknown law.
pub fn rows(suite: &Suite, names: Option<&[String]>) -> Result<Vec<Row>, BenchmarkError> {
    let default: Vec<String> = suite
        .file
        .controllers
        .iter()
        .cloned()
        .chain([ORACLE.to_string()])
        .collect();
    let names = names.unwrap_or(&default);
    let mut out: Vec<Row> = Vec::new();
    for n in names {
        let r = Row::named(n)?;
        if out.iter().any(|o| o.label == r.label) {
            return Err(BenchmarkError::Argument(format!(
                "--controllers: '{n}' is listed twice"
            )));
        }
        out.push(r);
    }
    Ok(out)
}

/// The work list: every (unit, row) of the request, in suite order, filtered and sharded.
pub fn plan(
    suite: &Suite,
    rows: &[Row],
    only: &[String],
    shard: Option<Shard>,
) -> Vec<(Unit, Row)> {
    let mut all = Vec::new();
    for u in units(suite) {
        let key = u.key();
        if !only.is_empty() && !only.iter().any(|o| key.contains(o.as_str())) {
            continue;
        }
        for r in rows {
            all.push((u.clone(), r.clone()));
        }
    }
    match shard {
        Some(s) => all
            .into_iter()
            .enumerate()
            .filter(|(i, _)| i % s.n == s.k - 1)
            .map(|(_, x)| x)
            .collect(),
        None => all,
    }
}

/// Runs `work` on `threads` threads, calling `done(row)` as each unit finishes (in completion
/// order); returns the rows in `work`'s order.
///
/// # Errors
/// The thread pool cannot be built.
pub fn run_units(
    suite: &Suite,
    bases: &Bases,
    work: &[(Unit, Row)],
    threads: Option<usize>,
    done: &(dyn Fn(&UnitRow) + Sync),
) -> Result<Vec<UnitRow>, BenchmarkError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| BenchmarkError::Argument(format!("--threads: {e}")))?;
    Ok(pool.install(|| {
        work.par_iter()
            .map(|(u, r)| {
                let row = run_unit(suite, bases, u, r);
                done(&row);
                row
            })
            .collect()
    }))
}

/// The description of a results folder (`benchmark-meta.json`): which suite, which rows,
/// which slice, and where the numbers were made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResultsMeta {
    /// The suite's name.
    pub suite: String,
    /// Its version.
    pub version: u32,
    /// SHA-256 of the suite file.
    pub suite_sha256: String,
    /// SHA-256 of every scenario and file it names, by path.
    pub files: BTreeMap<String, String>,
    /// The rows run.
    pub rows: Vec<Row>,
    /// The unit filter (`--only`), if any.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub only: Vec<String>,
    /// The slice, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    /// Where the numbers were made.
    pub provenance: Provenance,
}

/// The program and library that made the numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// cosim's version.
    pub cosim_version: String,
    /// The git commit of the repository holding the suite (`+dirty` with uncommitted changes),
    /// when git can tell.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commit: Option<String>,
    /// MuJoCo's version.
    pub mujoco_version: String,
    /// The MuJoCo library loaded, and its SHA-256: results are compared bit for bit only
    /// when it is the same library.
    pub mujoco_library: Option<String>,
    /// SHA-256 of that library.
    pub mujoco_library_sha256: Option<String>,
}

/// The provenance of this process's numbers.
pub fn provenance(suite_dir: &Path) -> Provenance {
    let lib = std::fs::read_to_string("/proc/self/maps")
        .ok()
        .and_then(|m| {
            m.lines()
                .filter_map(|l| l.split_whitespace().nth(5))
                .find(|p| {
                    Path::new(p)
                        .file_name()
                        .is_some_and(|n| n.to_string_lossy().starts_with("libmujoco"))
                })
                .map(str::to_owned)
        });
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .arg("-C")
            .arg(suite_dir)
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let commit = git(&["rev-parse", "HEAD"]).map(|c| {
        let dirty =
            git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
        if dirty { format!("{c}+dirty") } else { c }
    });
    Provenance {
        cosim_version: env!("CARGO_PKG_VERSION").to_string(),
        commit,
        mujoco_version: crate::mj::version_string(),
        mujoco_library_sha256: lib
            .as_ref()
            .map(|p| crate::io::report::sha256_file(Path::new(p))),
        mujoco_library: lib,
    }
}

/// The meta of a run of `suite` with `rows`.
pub fn meta(suite: &Suite, rows: &[Row], only: &[String], shard: Option<Shard>) -> ResultsMeta {
    let mut files = BTreeMap::new();
    for s in &suite.file.scenarios {
        files.insert(s.file.clone(), s.sha256.clone());
    }
    for f in &suite.file.files {
        files.insert(f.path.clone(), f.sha256.clone());
    }
    ResultsMeta {
        suite: suite.file.name.clone(),
        version: suite.file.version,
        suite_sha256: suite.sha256.clone(),
        files,
        rows: rows.to_vec(),
        only: only.to_vec(),
        shard,
        provenance: provenance(suite.dir()),
    }
}

/// The journal's file name for a slice.
pub fn journal_name(shard: Option<Shard>) -> String {
    match shard {
        Some(s) => format!("shard-{}-of-{}.jsonl", s.k, s.n),
        None => "journal.jsonl".into(),
    }
}

/// Reads a journal (a missing file is empty; a torn last line, from a kill mid-write, is
/// dropped).
///
/// # Errors
/// An unreadable file, or a line before the last that is not a unit row.
pub fn read_journal(path: &Path) -> Result<Vec<UnitRow>, BenchmarkError> {
    let text = match crate::io::files::read_text_bounded(path, 1 << 30) {
        Ok(Some(t)) => t,
        Ok(None) => return Ok(Vec::new()),
        Err(e) => return Err(io_err(path, e)),
    };
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        match serde_json::from_str::<UnitRow>(l) {
            Ok(r) => out.push(r),
            Err(_) if i + 1 == lines.len() && !text.ends_with('\n') => {}
            Err(e) => return Err(io_err(path, format!("line {}: {e}", i + 1))),
        }
    }
    Ok(out)
}

/// An append-only journal, one flushed line per unit.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: Mutex<std::fs::File>,
}

impl Journal {
    /// Opens `path` for appending (created when missing; never through a link).
    ///
    /// # Errors
    /// It cannot be opened.
    pub fn open(path: &Path) -> Result<Journal, BenchmarkError> {
        use std::os::unix::fs::OpenOptionsExt as _;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .create(true)
            .custom_flags(libc::O_NOFOLLOW)
            .open(path)
            .map_err(|e| io_err(path, e))?;
        Ok(Journal {
            path: path.to_path_buf(),
            file: Mutex::new(file),
        })
    }

    /// Appends one row.
    ///
    /// # Errors
    /// The write fails.
    pub fn append(&self, row: &UnitRow) -> Result<(), BenchmarkError> {
        let mut line = serde_json::to_string(row).map_err(|e| io_err(&self.path, e))?;
        line.push('\n');
        let mut f = self
            .file
            .lock()
            .map_err(|_| io_err(&self.path, "a worker panicked"))?;
        f.write_all(line.as_bytes())
            .and_then(|()| f.flush())
            .map_err(|e| io_err(&self.path, e))
    }
}
