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
mod journal;
pub mod output;
pub mod run;
pub mod score;
pub mod suite;
mod units;

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use self::journal::{
    Journal, Provenance, ResultsMeta, journal_name, meta, provenance, read_journal,
};
use self::suite::{Case, Suite};
pub use self::units::Bases;
use self::units::run_unit;
use crate::study::sweep::Shard;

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
