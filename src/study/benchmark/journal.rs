//! What a results folder holds beside its units: its description (`benchmark-meta.json`: the
//! suite, its hashes, the rows, the slice and where the numbers were made) and the journal, one
//! flushed line per finished unit.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use super::suite::Suite;
use super::{BenchmarkError, Row, UnitRow, io_err};
use crate::study::sweep::Shard;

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
