//! `cosim benchmark check` (recompute committed results and name every unit that differs) and
//! `cosim benchmark merge` (join result folders of one suite into one leaderboard).
//!
//! **How results are compared.** With the same MuJoCo library (its SHA-256 in the results'
//! provenance) a unit must be identical, bit for bit: the loop is deterministic and no result
//! depends on the thread count or the order units ran in. With another library (another build
//! of MuJoCo, another machine's libm) the floating-point round-off differs, so numbers are
//! compared to [`FOREIGN_RELATIVE`] relative and every verdict (pass, status, criteria failed,
//! a margin's status) must agree; a verdict that flips on such a machine is reported as a
//! difference: it sits on a threshold, which is worth knowing.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::output::owns;
use super::run::read_meta;
use super::score::Leaderboard;
use super::suite::Suite;
use super::{
    Bases, BenchmarkError, ResultsMeta, Row, UnitRow, io_err, plan, read_journal, run_units,
};

/// Relative tolerance on numbers when the MuJoCo library differs from the recorded one: the
/// same scenario on two builds differs by round-off that a closed loop amplifies over 12 000
/// steps; 1e-6 is far above that on a stable run and far below any physical effect a
/// criterion measures (its thresholds are 1e-3 m).
pub const FOREIGN_RELATIVE: f64 = 1e-6;

/// What a check found.
#[derive(Debug)]
pub struct CheckOutcome {
    /// Units compared.
    pub compared: usize,
    /// Whether numbers were compared bit for bit (the same MuJoCo library).
    pub exact: bool,
    /// Each difference: unit, row and what differs.
    pub differences: Vec<String>,
}

/// Reads a folder's results: `results.jsonl` when present, else every journal in it.
fn read_results(dir: &Path) -> Result<Vec<UnitRow>, BenchmarkError> {
    let results = dir.join("results.jsonl");
    if results.exists() {
        return read_journal(&results);
    }
    let mut out = Vec::new();
    let mut names: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| io_err(dir, e))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name().is_some_and(|n| {
                let n = n.to_string_lossy();
                n.ends_with(".jsonl") && owns(&n)
            })
        })
        .collect();
    names.sort();
    for p in names {
        out.extend(read_journal(&p)?);
    }
    Ok(out)
}

/// Refuses `meta` when it is not a run of `suite`, naming what differs.
fn same_suite(dir: &Path, suite: &Suite, meta: &ResultsMeta) -> Result<(), BenchmarkError> {
    let refuse = |message: String| {
        Err(BenchmarkError::Results {
            path: dir.join("benchmark-meta.json"),
            message,
        })
    };
    if meta.suite != suite.file.name || meta.version != suite.file.version {
        return refuse(format!(
            "results of suite {} v{}, not of {} v{}",
            meta.suite, meta.version, suite.file.name, suite.file.version
        ));
    }
    if meta.suite_sha256 != suite.sha256 {
        return refuse(format!(
            "results of a suite file with SHA-256 {}; {} has {}: the suite was edited",
            meta.suite_sha256,
            suite.path.display(),
            suite.sha256
        ));
    }
    let ours = super::meta(suite, &[], &[], None).files;
    for (path, hash) in &ours {
        match meta.files.get(path) {
            Some(h) if h == hash => {}
            Some(h) => {
                return refuse(format!(
                    "{path}: the results were made with SHA-256 {h}, the suite's is {hash}"
                ));
            }
            None => return refuse(format!("{path}: not in the results' file list")),
        }
    }
    Ok(())
}

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= FOREIGN_RELATIVE * a.abs().max(b.abs())
}

fn close_opt(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => close(a, b),
        (None, None) => true,
        _ => false,
    }
}

/// What differs between a committed unit and a recomputed one (`None`: nothing).
fn difference(old: &UnitRow, new: &UnitRow, exact: bool) -> Option<String> {
    if exact {
        if old == new {
            return None;
        }
        let o = serde_json::to_string(old).unwrap_or_default();
        let n = serde_json::to_string(new).unwrap_or_default();
        return Some(format!("committed {o}\n    recomputed {n}"));
    }
    let verdicts = old.pass == new.pass
        && old.status == new.status
        && old.failed == new.failed
        && old.margin.as_ref().map(|m| &m.status) == new.margin.as_ref().map(|m| &m.status);
    let numbers = close_opt(old.steady_state_error, new.steady_state_error)
        && close_opt(old.max_e, new.max_e)
        && close_opt(old.diverged_at, new.diverged_at)
        && match (&old.margin, &new.margin) {
            (Some(a), Some(b)) => close_opt(a.holds, b.holds) && close_opt(a.fails, b.fails),
            (None, None) => true,
            _ => false,
        };
    (!(verdicts && numbers)).then(|| {
        format!(
            "committed {}\n    recomputed {} (relative tolerance {FOREIGN_RELATIVE}: another MuJoCo library)",
            serde_json::to_string(old).unwrap_or_default(),
            serde_json::to_string(new).unwrap_or_default()
        )
    })
}

/// Recomputes the units of `results` (default: the suite folder's `results/`) matching `only`
/// and compares them with the committed ones.
///
/// # Errors
/// A bad suite, results of another suite, or a committed unit missing.
pub fn check(
    suite_path: &Path,
    results: Option<&Path>,
    only: &[String],
    threads: Option<usize>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<CheckOutcome, BenchmarkError> {
    crate::study::check_threads(threads).map_err(|e| BenchmarkError::Argument(e.0))?;
    let suite = Suite::load(suite_path)?;
    let dir = results.map_or_else(|| suite.dir().join("results"), Path::to_path_buf);
    let meta = read_meta(&dir)?;
    same_suite(&dir, &suite, &meta)?;
    let committed: BTreeMap<(String, String), UnitRow> = read_results(&dir)?
        .into_iter()
        .map(|r| ((r.unit.clone(), r.row.clone()), r))
        .collect();
    let work = plan(&suite, &meta.rows, only, None);
    if work.is_empty() {
        return Err(BenchmarkError::Argument(format!(
            "--only {}: no unit of the suite matches",
            only.join(",")
        )));
    }
    for (u, r) in &work {
        if !committed.contains_key(&(u.key(), r.label.clone())) {
            return Err(BenchmarkError::Results {
                path: dir.join("results.jsonl"),
                message: format!("{} for {}: not in the committed results", u.key(), r.label),
            });
        }
    }
    let here = super::provenance(suite.dir());
    let exact = here.mujoco_library_sha256.is_some()
        && here.mujoco_library_sha256 == meta.provenance.mujoco_library_sha256;
    let bases = Bases::load(&suite)?;
    let count = std::sync::atomic::AtomicUsize::new(0);
    let total = work.len();
    let new = run_units(&suite, &bases, &work, threads, &|_| {
        let n = count.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        progress(n, total);
    })?;
    let mut differences = Vec::new();
    for row in &new {
        if let Some(old) = committed.get(&(row.unit.clone(), row.row.clone()))
            && let Some(d) = difference(old, row, exact)
        {
            differences.push(format!("{} ({}): {d}", row.unit, row.row));
        }
    }
    Ok(CheckOutcome {
        compared: new.len(),
        exact,
        differences,
    })
}

/// The units of result folders of one suite, with where each came from, their rows and their
/// common `--only`.
type Gathered = (
    Vec<Row>,
    BTreeMap<(String, String), (UnitRow, PathBuf)>,
    Vec<String>,
);

/// Reads `dirs`, refusing a folder of another suite, another `--only`, a row that runs another
/// law, or a unit that differs from the same unit in another folder.
fn gather(suite: &Suite, dirs: &[PathBuf]) -> Result<Gathered, BenchmarkError> {
    let mut rows: Vec<Row> = Vec::new();
    let mut units: BTreeMap<(String, String), (UnitRow, PathBuf)> = BTreeMap::new();
    let mut only: Option<Vec<String>> = None;
    for d in dirs {
        let meta = read_meta(d)?;
        same_suite(d, suite, &meta)?;
        match &only {
            None => only = Some(meta.only.clone()),
            Some(o) if *o != meta.only => {
                return Err(BenchmarkError::Results {
                    path: d.join("benchmark-meta.json"),
                    message: format!(
                        "ran the units --only {:?}, the first folder {:?}: they are not parts of one table",
                        meta.only, o
                    ),
                });
            }
            _ => {}
        }
        for r in &meta.rows {
            match rows.iter().find(|x| x.label == r.label) {
                Some(x) if x != r => {
                    return Err(BenchmarkError::Results {
                        path: d.join("benchmark-meta.json"),
                        message: format!(
                            "row {} runs {} here, {} elsewhere",
                            r.label, r.law, x.law
                        ),
                    });
                }
                Some(_) => {}
                None => rows.push(r.clone()),
            }
        }
        for u in read_results(d)? {
            let key = (u.unit.clone(), u.row.clone());
            if let Some((other, from)) = units.get(&key) {
                if *other != u {
                    return Err(BenchmarkError::Results {
                        path: d.to_path_buf(),
                        message: format!(
                            "{} ({}) differs from the same unit in {}",
                            u.unit,
                            u.row,
                            from.display()
                        ),
                    });
                }
                continue;
            }
            units.insert(key, (u, d.clone()));
        }
    }
    Ok((rows, units, only.unwrap_or_default()))
}

/// Joins result folders of `suite` (shards of one run, runs of other rows such as a user's
/// law) into one leaderboard in `out`.
///
/// # Errors
/// A folder of another suite or with edited files (naming what differs), two folders that
/// disagree on a unit, a row with units missing, or an I/O error.
pub fn merge(
    suite_path: &Path,
    dirs: &[PathBuf],
    out: &Path,
    command: &str,
) -> Result<(Leaderboard, Vec<PathBuf>), BenchmarkError> {
    let suite = Suite::load(suite_path)?;
    if dirs.is_empty() {
        return Err(BenchmarkError::Argument(
            "benchmark merge: expected at least one results folder".into(),
        ));
    }
    let (rows, mut units, only) = gather(&suite, dirs)?;
    let full = plan(&suite, &rows, &only, None);
    let mut ordered = Vec::new();
    let mut missing = BTreeMap::<String, usize>::new();
    for (u, r) in &full {
        match units.remove(&(u.key(), r.label.clone())) {
            Some((row, _)) => ordered.push(row),
            None => *missing.entry(r.label.clone()).or_default() += 1,
        }
    }
    if !missing.is_empty() {
        let list: Vec<String> = missing
            .iter()
            .map(|(r, n)| format!("{r}: {n} units"))
            .collect();
        return Err(BenchmarkError::Argument(format!(
            "benchmark merge: units are missing ({}); merge every shard of each run",
            list.join(", ")
        )));
    }
    let inputs: Vec<PathBuf> = dirs
        .iter()
        .flat_map(|d| {
            ["results.jsonl", "benchmark-meta.json", "journal.jsonl"]
                .iter()
                .map(move |n| d.join(n))
        })
        .collect();
    let in_refs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    let _lock = crate::io::output::prepare(out, "benchmark", &owns, &in_refs)?;
    let mut meta = super::meta(&suite, &rows, &only, None);
    // The numbers were made where the first folder's were; this process only joined them.
    meta.provenance = read_meta(&dirs[0])?.provenance;
    let mut files = vec![super::output::write_meta(out, &meta)?];
    let (l, written) = super::output::write_results(out, &suite, &meta, &ordered, command)?;
    files.extend(written);
    Ok((l, files))
}
