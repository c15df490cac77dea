//! `cosim benchmark run`: the folder taken and locked, the journal resumed or started, the
//! units run in parallel and journaled as they finish, the results and the leaderboard written
//! when the run holds every unit.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::output::{self, owns};
use super::score::Leaderboard;
use super::suite::Suite;
use super::{
    Bases, BenchmarkError, Journal, ResultsMeta, RunRequest, UnitRow, io_err, journal_name, meta,
    plan, read_journal, rows, run_units,
};

/// What a run did.
#[derive(Debug)]
pub struct RunOutcome {
    /// The leaderboard (none for a shard: `merge` makes it).
    pub leaderboard: Option<Leaderboard>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Units found done in the journal (`--resume`).
    pub resumed: usize,
    /// Units run now.
    pub ran: usize,
}

/// Reads a results folder's `benchmark-meta.json`.
///
/// # Errors
/// Missing, unreadable or not a benchmark's.
pub fn read_meta(dir: &Path) -> Result<ResultsMeta, BenchmarkError> {
    let p = dir.join("benchmark-meta.json");
    let text = crate::io::input::read_text(&p).map_err(|e| BenchmarkError::Results {
        path: p.clone(),
        message: format!("{e}; expected the folder of a cosim benchmark run"),
    })?;
    serde_json::from_str(&text).map_err(|e| BenchmarkError::Results {
        path: p.clone(),
        message: format!("not a benchmark's description: {e}"),
    })
}

/// The inputs a run must never overwrite.
fn inputs(suite: &Suite) -> Vec<PathBuf> {
    let mut v = vec![suite.path.clone()];
    v.extend(
        suite
            .file
            .scenarios
            .iter()
            .map(|s| suite.dir().join(&s.file)),
    );
    v.extend(suite.file.files.iter().map(|f| suite.dir().join(&f.path)));
    v
}

/// The units already done: with `--resume` the journal of the same run (refused when the
/// folder holds another suite, rows, `--only` or `--shard`); otherwise none, after removing
/// an earlier benchmark's files (the folder was claimed: cosim wrote them).
fn journal_so_far(
    req: &RunRequest,
    meta: &ResultsMeta,
    jpath: &Path,
) -> Result<Vec<UnitRow>, BenchmarkError> {
    if req.resume {
        let old = read_meta(&req.out)?;
        let same = old.suite_sha256 == meta.suite_sha256
            && old.rows == meta.rows
            && old.only == meta.only
            && old.shard == meta.shard;
        if !same {
            return Err(BenchmarkError::Results {
                path: req.out.join("benchmark-meta.json"),
                message: "--resume: the folder holds a run of another suite, rows, --only or --shard; run without --resume into another --out".into(),
            });
        }
        return read_journal(jpath);
    }
    for e in std::fs::read_dir(&req.out)
        .map_err(|e| io_err(&req.out, e))?
        .flatten()
    {
        let name = e.file_name().to_string_lossy().into_owned();
        if owns(&name) {
            std::fs::remove_file(e.path()).map_err(|err| io_err(&e.path(), err))?;
        }
    }
    Ok(Vec::new())
}

/// Runs the request; `progress(done, total)` is called as units finish.
///
/// # Errors
/// A bad suite, argument or scenario (before anything runs), a folder that cannot be used, a
/// journal of another run under `--resume`, or an I/O error.
pub fn run(
    req: &RunRequest,
    progress: &(dyn Fn(usize, usize) + Sync),
    command: &str,
) -> Result<RunOutcome, BenchmarkError> {
    crate::study::check_threads(req.threads).map_err(|e| BenchmarkError::Argument(e.0))?;
    let suite = Suite::load(&req.suite)?;
    let rows = rows(&suite, req.controllers.as_deref())?;
    let bases = Bases::load(&suite)?;
    let full = plan(&suite, &rows, &req.only, req.shard);
    if full.is_empty() {
        return Err(BenchmarkError::Argument(format!(
            "--only {}: no unit of the suite matches",
            req.only.join(",")
        )));
    }
    let ins = inputs(&suite);
    let in_refs: Vec<&Path> = ins.iter().map(PathBuf::as_path).collect();
    let _lock = crate::io::output::prepare(&req.out, "benchmark", &owns, &in_refs)?;
    let meta = meta(&suite, &rows, &req.only, req.shard);
    let jpath = req.out.join(journal_name(req.shard));
    let done = journal_so_far(req, &meta, &jpath)?;
    let mut files = vec![output::write_meta(&req.out, &meta)?];
    let have: std::collections::BTreeSet<(String, String)> = done
        .iter()
        .map(|r| (r.unit.clone(), r.row.clone()))
        .collect();
    let work: Vec<_> = full
        .iter()
        .filter(|(u, r)| !have.contains(&(u.key(), r.label.clone())))
        .cloned()
        .collect();
    let journal = Journal::open(&jpath)?;
    // Recorded now, not at the end: a run killed mid-way leaves a journal that `--resume`
    // continues and a fresh run may replace.
    crate::io::output::record_written(&jpath);
    let failed: Mutex<Option<BenchmarkError>> = Mutex::new(None);
    let count = std::sync::atomic::AtomicUsize::new(done.len());
    let total = full.len();
    let new = run_units(&suite, &bases, &work, req.threads, &|row| {
        if let Err(e) = journal.append(row)
            && let Ok(mut f) = failed.lock()
        {
            f.get_or_insert(e);
        }
        let n = count.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        progress(n, total);
    })?;
    files.push(jpath);
    if let Some(e) = failed.into_inner().ok().flatten() {
        return Err(e);
    }
    let ran = new.len();
    let resumed = done.len();
    // Every unit of the plan, in plan order, whatever order they finished in.
    let mut by_key: std::collections::BTreeMap<(String, String), UnitRow> = done
        .into_iter()
        .chain(new)
        .map(|r| ((r.unit.clone(), r.row.clone()), r))
        .collect();
    let ordered: Vec<UnitRow> = full
        .iter()
        .filter_map(|(u, r)| by_key.remove(&(u.key(), r.label.clone())))
        .collect();
    if req.shard.is_some() {
        return Ok(RunOutcome {
            leaderboard: None,
            files,
            resumed,
            ran,
        });
    }
    let (l, written) = output::write_results(&req.out, &suite, &meta, &ordered, command)?;
    files.extend(written);
    Ok(RunOutcome {
        leaderboard: Some(l),
        files,
        resumed,
        ran,
    })
}
