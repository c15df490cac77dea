//! Writes a run to disk: `summary.json` and the figures after the loop finished, and the CSV time
//! series of a run held in memory (a streamed run's CSV is written by its sink during the loop).

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::cosim::RunOutput;
use crate::io::report::Summary;

/// Why outputs could not be written; names the path.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// Creating or writing a file or directory failed.
    #[error("cannot write {}: {error}", .path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The OS error.
        error: std::io::Error,
    },
    /// CSV serialisation failed.
    #[error("cannot write {}: {message}", .path.display())]
    Csv {
        /// The path.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// A figure could not be drawn.
    #[error("{0}")]
    Plot(String),
    /// Another process writes to the directory.
    #[error(transparent)]
    Lock(#[from] LockError),
    /// The folder holds a file cosim must not replace (an input, a user's file, another
    /// command's outputs).
    #[error("{0}")]
    Refused(String),
}

/// What was written and how long each part took.
#[derive(Debug, Clone, Serialize, Default)]
pub struct Written {
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Time to write the CSV (s).
    pub csv_seconds: f64,
    /// Time to draw all figures (s).
    pub figures_seconds: f64,
}

pub use crate::io::files::write_atomically;

/// The lock file that keeps two cosim processes out of one output directory.
pub const LOCK_FILE: &str = ".cosim.lock";

/// Why an output directory cannot be locked.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LockError {
    /// Another live process holds the lock.
    #[error(
        "{}: another cosim {holder} is writing to this directory (lock file {}); wait for it to finish or use another --out",
        .dir.display(), .lock.display()
    )]
    Held {
        /// The directory.
        dir: PathBuf,
        /// The lock file.
        lock: PathBuf,
        /// What the lock file says of its holder (`sweep (pid 123)`).
        holder: String,
    },
    /// The lock file could not be created.
    #[error("cannot lock {}: {error}", .lock.display())]
    Io {
        /// The lock file.
        lock: PathBuf,
        /// The OS error.
        error: std::io::Error,
    },
}

/// An output directory held by this process until dropped: `<dir>/.cosim.lock` holds
/// `<what> <pid> <start>`, `<start>` the process's start time (field 22 of `/proc/<pid>/stat`,
/// in clock ticks since boot). A lock whose process is gone (killed, interrupted) is taken
/// over, and so is one whose pid now belongs to another process (a different start time); the
/// check reads `/proc/<pid>`, so on a system without `/proc` every old lock counts as stale.
/// The lock file is created with `O_EXCL | O_NOFOLLOW` and read back only as a regular file of
/// at most [`crate::io::files::LOCK_LIMIT`] bytes.
#[derive(Debug)]
pub struct DirLock {
    path: PathBuf,
}

/// The start time of process `pid` (clock ticks after boot, field 22 of `/proc/<pid>/stat`), or
/// `None` when there is no such process.
pub fn process_start(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // Field 2, the command name, is in parentheses and may hold spaces or parentheses: count
    // from the last ')' (field 3 is the first after it).
    let rest = &stat[stat.rfind(')')? + 1..];
    rest.split_whitespace().nth(22 - 3)?.parse().ok()
}

impl DirLock {
    /// Locks `dir` (which must exist) for `what` (`sweep`, `run`, `merge`).
    ///
    /// # Errors
    /// [`LockError::Held`] naming the other process, or the I/O error (a lock file that is a
    /// link, a FIFO or a device is refused, not opened).
    pub fn acquire(dir: &Path, what: &str) -> Result<DirLock, LockError> {
        use std::io::Write as _;
        let path = dir.join(LOCK_FILE);
        let me = std::process::id();
        let io = |error| LockError::Io {
            lock: path.clone(),
            error,
        };
        // Two attempts: the second after removing a stale lock.
        for _ in 0..2 {
            match crate::io::files::create_new(&path) {
                Ok(mut f) => {
                    let start = process_start(me).unwrap_or(0);
                    writeln!(f, "{what} {me} {start}").map_err(io)?;
                    return Ok(DirLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let bytes = crate::io::files::read_bounded(&path, crate::io::files::LOCK_LIMIT)
                        .map_err(io)?
                        .unwrap_or_default();
                    let text = String::from_utf8_lossy(&bytes);
                    let mut words = text.split_whitespace();
                    let holder_what = words.next().unwrap_or("process").to_string();
                    let pid = words.next().and_then(|p| p.parse::<u32>().ok());
                    // A lock of an older cosim has no start time: the pid alone decides.
                    let start = words.next().and_then(|s| s.parse::<u64>().ok());
                    let alive = pid.is_some_and(|p| {
                        p != me
                            && match (start, process_start(p)) {
                                (_, None) => false,
                                (None, Some(_)) => true,
                                (Some(s), Some(now)) => s == now,
                            }
                    });
                    if alive {
                        return Err(LockError::Held {
                            dir: dir.to_path_buf(),
                            lock: path.clone(),
                            holder: format!("{holder_what} (pid {})", pid.unwrap_or_default()),
                        });
                    }
                    match std::fs::remove_file(&path) {
                        Ok(()) => {}
                        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                        Err(e) => return Err(io(e)),
                    }
                }
                Err(e) => return Err(io(e)),
            }
        }
        Err(io(std::io::Error::other(
            "another process took the lock while a stale one was removed",
        )))
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Makes sure `dir` exists and is writable, before any simulation starts.
///
/// # Errors
/// [`OutputError::Io`] naming the directory.
pub fn ensure_writable_dir(dir: &Path) -> Result<(), OutputError> {
    let io = |error| OutputError::Io {
        path: dir.to_path_buf(),
        error,
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    // A fresh name, created with O_EXCL | O_NOFOLLOW: a link planted at the probe's name is
    // never written through.
    let (probe, f) =
        crate::io::files::temporary_beside(&dir.join(".cosim-write-probe")).map_err(io)?;
    drop(f);
    std::fs::remove_file(&probe).map_err(io)
}

/// Writes an in-memory log as CSV, the same format as a streamed run's
/// ([`crate::record::CsvSink`]: header = column names, SI units as documented in docs/reference/outputs.md).
///
/// # Errors
/// [`OutputError`] naming the file.
pub fn write_csv(path: &Path, out: &RunOutput) -> Result<(), OutputError> {
    crate::record::sinks::write_series_csv(path, &out.log).map_err(|e| OutputError::Csv {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// Writes `summary.json`.
///
/// # Errors
/// [`OutputError::Io`] naming the file.
pub fn write_summary(path: &Path, summary: &Summary) -> Result<(), OutputError> {
    let text = serde_json::to_string_pretty(summary).map_err(|e| OutputError::Csv {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    write_atomically(path, (text + "\n").as_bytes()).map_err(|error| OutputError::Io {
        path: path.to_path_buf(),
        error,
    })
}

/// Every file a run writes into its directory (and, for variants or several controllers, into
/// `--out`): what [`remove_run_files`] removes before a new run, so no file of an earlier run
/// sits beside the new one's.
pub const RUN_FILES: [&str; 14] = [
    "summary.json",
    "timeseries.csv",
    "timeseries.png",
    "probe-realized-impedance.csv",
    "probe-null-space-audit.csv",
    "errors.png",
    "response.png",
    "torques.png",
    "poses.png",
    "animation.gif",
    "report.html",
    "controllers.csv",
    "controllers.png",
    "force_levels.png",
];

/// Removes the files of an earlier run ([`RUN_FILES`]) from `dir`; other files (and
/// sub-directories) are left alone.
///
/// # Errors
/// [`OutputError::Io`] naming a file that exists but cannot be removed.
pub fn remove_run_files(dir: &Path) -> Result<(), OutputError> {
    for name in RUN_FILES {
        let p = dir.join(name);
        match std::fs::remove_file(&p) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(error) => return Err(OutputError::Io { path: p, error }),
        }
    }
    Ok(())
}

/// Draws a figure file through `draw`. Every figure writer of [`crate::io::figures`] encodes
/// the picture in memory and writes it with [`write_atomically`] (a fresh temporary renamed to
/// `path` when complete): a full disk or an interruption leaves no truncated picture under the
/// final name, and no link at either name is written through. This is the one entry point the
/// outputs use for figures, so that stays true of each.
///
/// # Errors
/// `draw`'s error.
pub fn draw_atomically(
    path: &Path,
    draw: impl FnOnce(&Path) -> Result<(), OutputError>,
) -> Result<(), OutputError> {
    draw(path)
}

/// Writes `animation.gif`: the arm over the run with its tip trace, x0, the ideal tip x_imp
/// (from the log, at each snapshot's time) and the forces.
///
/// # Errors
/// [`OutputError::Plot`] naming the file.
pub fn write_animation(
    dir: &Path,
    out: &RunOutput,
    summary: &Summary,
    written: &mut Written,
) -> Result<(), OutputError> {
    if out.poses.is_empty() {
        return Ok(());
    }
    let t0 = Instant::now();
    let snapshots = out.poses.to_vec();
    let ideal = ideal_at_snapshots(out, &snapshots);
    let title = format!(
        "{}, {}{}",
        scenario_name(summary),
        summary.controller.kind,
        if out.abort.is_some() {
            " (ABORTED)"
        } else {
            ""
        }
    );
    let scene = crate::io::figures::AnimationScene {
        title: &title,
        x0: summary.reproduce.scenario.controller.x0,
        ideal: ideal.as_deref(),
    };
    let p = dir.join("animation.gif");
    draw_atomically(&p, |tmp| {
        crate::io::figures::arm_animation(&snapshots, &scene, tmp)
            .map_err(|e| OutputError::Plot(e.to_string()))
    })?;
    written.files.push(p);
    written.figures_seconds += t0.elapsed().as_secs_f64();
    Ok(())
}

/// x_imp at each snapshot: the log row at the snapshot's time (the last row at or before it).
fn ideal_at_snapshots(
    out: &RunOutput,
    snapshots: &[crate::sim::Snapshot],
) -> Option<Vec<[f64; 2]>> {
    use crate::record::channels::{IDEAL, T};
    let t = out.log.scalar(&T).ok()?;
    let x = out.log.pair(&IDEAL).ok()?;
    Some(
        snapshots
            .iter()
            .map(|s| {
                let i = t.partition_point(|&ti| ti <= s.t + 1e-9).saturating_sub(1);
                x.get(i).map_or([f64::NAN; 2], |p| [p.x, p.y])
            })
            .collect(),
    )
}

/// What the torque figure shows: the law's task force τx and null-space torque τn where it
/// records them, and the joint torque τ.
fn torque_channels(log: &crate::record::TimeSeries) -> String {
    use crate::record::channels::{NULL_TORQUE, TASK_FORCE};
    let mut names = Vec::new();
    if log.layout().find(&TASK_FORCE).is_some() {
        names.push("task force τx");
    }
    if log.layout().find(&NULL_TORQUE).is_some() {
        names.push("null-space torque τn");
    }
    names.push("joint torque τ");
    names.join(", ")
}

/// The scenario's file name (the description can be a paragraph).
fn scenario_name(summary: &Summary) -> String {
    Path::new(&summary.reproduce.scenario_file)
        .file_name()
        .map_or_else(
            || "cosim run".to_string(),
            |f| f.to_string_lossy().into_owned(),
        )
}

/// Where the figures zoom: the half second after the run's first force edge (a force switching
/// on, a ramp starting), where the transient and the peak torques are; none for a run without
/// forces.
fn transient_window(summary: &Summary) -> Option<(f64, f64)> {
    let first = summary
        .reproduce
        .scenario
        .forces
        .iter()
        .flat_map(|f| f.profile.edges())
        .filter(|t| t.is_finite())
        .reduce(f64::min)?;
    Some((first, first + crate::sim::snapshots::DENSE_SPAN))
}

/// Every force window `(on, off)` of the run (s), sorted.
fn force_windows(summary: &Summary) -> Vec<(f64, f64)> {
    let mut w: Vec<(f64, f64)> = summary
        .reproduce
        .scenario
        .forces
        .iter()
        .flat_map(|f| f.profile.windows())
        .collect();
    w.sort_by(|a, b| a.0.total_cmp(&b.0));
    w
}

/// Writes the CSV, the summary and (unless `figures` is false) the run's figures into `dir`.
///
/// # Errors
/// The first [`OutputError`].
pub fn write_run(
    dir: &Path,
    out: &RunOutput,
    summary: &Summary,
    figures: bool,
) -> Result<Written, OutputError> {
    let mut written = Written::default();
    let t0 = Instant::now();
    let csv = dir.join("timeseries.csv");
    write_csv(&csv, out)?;
    written.csv_seconds = t0.elapsed().as_secs_f64();
    written.files.push(csv);
    write_report(dir, out, summary, figures, &mut written)?;
    Ok(written)
}

/// Writes (unless `figures` is false) the figures of a run, then its summary: the summary is
/// written last, so it never describes files that are not there yet.
///
/// # Errors
/// The first [`OutputError`].
pub fn write_report(
    dir: &Path,
    out: &RunOutput,
    summary: &Summary,
    figures: bool,
    written: &mut Written,
) -> Result<(), OutputError> {
    write_figures(dir, out, summary, figures, written)?;
    let s = dir.join("summary.json");
    write_summary(&s, summary)?;
    written.files.push(s);
    Ok(())
}

/// Writes (unless `figures` is false) the figures of a run whose CSV is already written
/// (streamed by the loop); `out.log` may be a decimated copy. Each is drawn under a temporary
/// name and renamed ([`draw_atomically`]).
///
/// # Errors
/// The first [`OutputError`].
pub fn write_figures(
    dir: &Path,
    out: &RunOutput,
    summary: &Summary,
    figures: bool,
    written: &mut Written,
) -> Result<(), OutputError> {
    if figures && !out.log.is_empty() {
        let t1 = Instant::now();
        // The description can be a paragraph; the scenario's file name and the law fit a
        // figure title.
        let title = format!("{}, {}", scenario_name(summary), summary.controller.kind);
        let status = if out.abort.is_some() {
            " (ABORTED)"
        } else {
            ""
        };
        let plot = |e: crate::io::figures::PlotError| OutputError::Plot(e.to_string());
        let p = dir.join("errors.png");
        let zoom = transient_window(summary);
        draw_atomically(&p, |tmp| {
            crate::io::figures::errors_figure_zoomed(
                &out.log,
                &format!("{title}: tracking error e and impedance error w{status}"),
                zoom,
                tmp,
            )
            .map_err(plot)
        })?;
        written.files.push(p);
        let p = dir.join("torques.png");
        draw_atomically(&p, |tmp| {
            crate::io::figures::torques_figure_zoomed(
                &out.log,
                &format!("{title}: {}{status}", torque_channels(&out.log)),
                zoom,
                tmp,
            )
            .map_err(plot)
        })?;
        written.files.push(p);
        let x0 = summary.reproduce.scenario.controller.x0;
        let windows = force_windows(summary);
        let p = dir.join("response.png");
        let controller = &summary.reproduce.scenario.controller;
        let spec = crate::io::figures::ResponseSpec {
            x0,
            gd: controller.target.gd,
            posture: controller
                .posture
                .clone()
                .unwrap_or_else(|| summary.reproduce.q0.clone()),
            windows: windows.clone(),
            settle_time: summary.metrics.settle_time,
            zoom,
        };
        draw_atomically(&p, |tmp| {
            crate::io::figures::response_figure(
                &out.log,
                &spec,
                &format!("{title}: desired vs actual, forces, null space{status}"),
                tmp,
            )
            .map_err(plot)
        })?;
        written.files.push(p);
        let p = dir.join("poses.png");
        let snapshots = out.poses.to_vec();
        let poses: Vec<(f64, Vec<[f64; 2]>)> =
            crate::io::figures::pose_moments(&snapshots, &windows, summary.metrics.settle_time)
                .into_iter()
                .map(|i| (snapshots[i].t, snapshots[i].points.clone()))
                .collect();
        draw_atomically(&p, |tmp| {
            crate::io::figures::poses_figure(
                &poses,
                Some(x0),
                &format!("{title}: arm poses{status}"),
                tmp,
            )
            .map_err(plot)
        })?;
        written.files.push(p);
        written.figures_seconds = t1.elapsed().as_secs_f64();
    }
    Ok(())
}

/// The manifest of an output folder: which kind of command writes it and the files it wrote
/// there (by inode), so a later command removes or replaces only cosim's own files.
pub const MANIFEST: &str = ".cosim-manifest.json";

#[derive(Debug, Default, Serialize, serde::Deserialize)]
struct Manifest {
    /// `run`, `sweep`, `compare`, `margin`.
    kind: String,
    /// File name → identity of the file cosim wrote under it ([`identity`]).
    files: std::collections::BTreeMap<String, String>,
}

fn read_manifest(dir: &Path) -> Result<Option<Manifest>, OutputError> {
    let p = dir.join(MANIFEST);
    let io = |error| OutputError::Io {
        path: p.clone(),
        error,
    };
    let Some(text) =
        crate::io::files::read_text_bounded(&p, crate::io::files::META_LIMIT).map_err(io)?
    else {
        return Ok(None);
    };
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| io(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))
}

fn write_manifest(dir: &Path, m: &Manifest) -> std::io::Result<()> {
    use std::io::Write as _;
    let path = dir.join(MANIFEST);
    let (tmp, mut f) = crate::io::files::temporary_beside(&path)?;
    let text = serde_json::to_string_pretty(m).unwrap_or_default() + "\n";
    let r = f
        .write_all(text.as_bytes())
        .and_then(|()| std::fs::rename(&tmp, &path));
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    r
}

/// Which file is at `p`: its inode and, where the file system records it, its birth time (an
/// inode number is reused at once for the next file created: the birth time tells them
/// apart). `None` when nothing or no regular file is there (cosim writes regular files only).
fn identity(p: &Path) -> Option<String> {
    use std::os::unix::fs::MetadataExt as _;
    let m = std::fs::symlink_metadata(p).ok()?;
    if !m.file_type().is_file() {
        return None;
    }
    let born = m
        .created()
        .ok()
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_nanos());
    Some(format!("{}:{born}", m.ino()))
}

/// Records `path`, just written, in its folder's manifest (when the folder has one: it was
/// claimed by [`claim`]). Best effort: a file left out is refused by the next command, not
/// overwritten.
pub fn record_written(path: &Path) {
    let (Some(dir), Some(name)) = (path.parent(), path.file_name()) else {
        return;
    };
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let name = name.to_string_lossy();
    if name == MANIFEST {
        return;
    }
    if let (Ok(Some(mut m)), Some(id)) = (read_manifest(dir), identity(path)) {
        m.files.insert(name.into_owned(), id);
        let _ = write_manifest(dir, &m);
    }
}

/// Takes `dir` for a command of `kind` that writes (or removes) the names `owns` accepts:
/// refuses, before anything runs,
/// - a file at one of those names that is one of `inputs` (the scenario, model, criteria, a
///   journal being merged): cosim would replace its own input;
/// - a file at one of those names that cosim did not write there (not in the folder's
///   manifest, [`MANIFEST`]: a user's own `report.md`, a planted link or FIFO);
/// - a folder holding another kind's outputs (a compare into a sweep's folder would replace
///   its report and embed its figure);
///
/// then records `kind` in the manifest. `dir` must exist; the caller holds its lock.
///
/// # Errors
/// [`OutputError::Refused`] saying which file and why, or the I/O error.
pub fn claim(
    dir: &Path,
    kind: &str,
    owns: &dyn Fn(&str) -> bool,
    inputs: &[&Path],
) -> Result<(), OutputError> {
    use std::os::unix::fs::MetadataExt as _;
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |error| OutputError::Io { path, error }
    };
    let inputs: Vec<(u64, u64, &Path)> = inputs
        .iter()
        .filter_map(|p| std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino(), *p)))
        .collect();
    let manifest = read_manifest(dir)?;
    let recorded = |name: &str, id: &Option<String>| {
        id.is_some()
            && manifest
                .as_ref()
                .is_some_and(|m| m.files.get(name) == id.as_ref())
    };
    let refuse = |message: String| Err(OutputError::Refused(message));
    let mut others = Vec::new();
    for e in std::fs::read_dir(dir).map_err(io(dir))?.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if stale_temporary(&name, owns) {
            // Left by a cosim that was killed while writing: never a result.
            let _ = std::fs::remove_file(e.path());
            continue;
        }
        let Ok(meta) = std::fs::symlink_metadata(e.path()) else {
            continue;
        };
        let id = identity(&e.path());
        if id.is_some()
            && manifest
                .as_ref()
                .is_some_and(|m| m.kind != kind && m.files.get(&name) == id.as_ref())
        {
            others.push(name.clone());
        }
        if !owns(&name) {
            continue;
        }
        if let Some((_, _, input)) = inputs
            .iter()
            .find(|(dev, ino, _)| *dev == meta.dev() && *ino == meta.ino())
        {
            return refuse(format!(
                "{}: this {kind} would replace its own input {}; give another --out",
                e.path().display(),
                input.display()
            ));
        }
        if !recorded(&name, &id) {
            return refuse(format!(
                "{}: a {} that cosim did not write there (no {MANIFEST} of this folder records it); a {kind} would replace or remove it: move it away or give another --out",
                e.path().display(),
                if meta.file_type().is_file() {
                    "file"
                } else if meta.file_type().is_symlink() {
                    "symbolic link"
                } else {
                    crate::io::input::describe(&meta.file_type())
                }
            ));
        }
    }
    if let Some(m) = manifest.as_ref().filter(|_| !others.is_empty()) {
        others.sort();
        return refuse(format!(
            "{}: it holds the outputs of a cosim {} ({}); give this {kind} its own --out",
            dir.display(),
            m.kind,
            others.join(", ")
        ));
    }
    let mut m = manifest.unwrap_or_default();
    m.kind = kind.to_string();
    m.files
        .retain(|name, id| identity(&dir.join(name)).as_ref() == Some(id));
    write_manifest(dir, &m).map_err(io(&dir.join(MANIFEST)))
}

/// Whether `name` is a temporary of [`crate::io::files::temporary_beside`]
/// (`.NAME.PID-N.partial`) for a name `owns` accepts, left by a process that is gone.
fn stale_temporary(name: &str, owns: &dyn Fn(&str) -> bool) -> bool {
    let Some(inner) = name
        .strip_prefix('.')
        .and_then(|n| n.strip_suffix(".partial"))
    else {
        return false;
    };
    let Some((base, tag)) = inner.rsplit_once('.') else {
        return false;
    };
    let Some(pid) = tag.split_once('-').and_then(|(p, _)| p.parse::<u32>().ok()) else {
        return false;
    };
    (owns(base) || base == MANIFEST)
        && pid != std::process::id()
        && !Path::new(&format!("/proc/{pid}")).exists()
}

/// Everything before a command of `kind` simulates into `dir`: the folder created and checked
/// writable ([`ensure_writable_dir`]; a regular file there is refused), locked for the whole
/// command (the returned [`DirLock`]), and claimed ([`claim`]).
///
/// # Errors
/// As [`ensure_writable_dir`], [`DirLock::acquire`] and [`claim`].
pub fn prepare(
    dir: &Path,
    kind: &str,
    owns: &dyn Fn(&str) -> bool,
    inputs: &[&Path],
) -> Result<DirLock, OutputError> {
    ensure_writable_dir(dir)?;
    let lock = DirLock::acquire(dir, kind)?;
    claim(dir, kind, owns, inputs)?;
    Ok(lock)
}
