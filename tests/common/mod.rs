//! What the test binaries share: where the repository is ([`ROOT`], [`root`], [`PLANAR3`]); the
//! paper scenario as a value to edit ([`paper_json`], [`paper`]), resolved with another law
//! ([`paper_with`]) or as a file to run
//! ([`write_scenario`], [`short_paper`]) and what a run ended at ([`last_tip`], [`last_q`]); the
//! `cosim` binary and what it writes ([`cosim`],
//! [`cosim_in`], [`cosim_ok`], [`cosim_command`], [`succeeded`], [`read_json`]); and the input
//! corpora's case directory ([`Case`]) with [`Run::rejects`], which asserts everything a refused
//! input must give (see `tests/cli/bad_inputs.rs`'s module docs).
//!
//! Every test binary compiles its own copy (`#[path = "../common/mod.rs"] mod common;` in its
//! `main.rs`) and uses a part of it.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use cosim::cosim::RunOutput;
use cosim::model::VecN;
use cosim::record::channels::{Q, TIP};
use cosim::scenario::{Resolved, Scenario};
use nalgebra::Vector2;
use serde_json::{Value, json};

pub const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The shipped Table I arm, `models/planar3.xml`, as an absolute path.
pub const PLANAR3: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/planar3.xml");

/// The `cosim` binary Cargo built for this test run.
pub const COSIM: &str = env!("CARGO_BIN_EXE_cosim");

/// `<temp>/cosim-<module>-<pid>-<name>`: a path of this test process's own, per module and name
/// (neither created nor emptied).
pub fn temp_path(module: &str, name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("cosim-{module}-{}-{name}", std::process::id()))
}

/// [`temp_path`] emptied (left over from an earlier process with this pid) and created.
pub fn fresh_dir(module: &str, name: &str) -> PathBuf {
    let d = temp_path(module, name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// The repository root (Cargo runs the tests there too).
pub fn root() -> &'static Path {
    Path::new(ROOT)
}

/// `scenarios/paper.json` as shipped, and its path (what `resolve` takes to find the model).
pub fn paper_json() -> (Scenario, PathBuf) {
    let p = root().join("scenarios/paper.json");
    let s = Scenario::from_file(&p).expect("scenarios/paper.json parses");
    (s, p)
}

/// The paper scenario cut to `duration` s and without the analysis probes (two more runs that
/// most tests do not look at), as a value to edit, and its path.
pub fn paper(duration: f64) -> (Scenario, PathBuf) {
    let (mut s, p) = paper_json();
    s.duration = duration;
    s.analysis.realized_impedance = false;
    s.analysis.null_space_audit = false;
    (s, p)
}

/// Writes `s` to `dir/name` (creating `dir`) with its plant model made an absolute path into
/// models/, so the file runs from anywhere; `s` keeps the absolute path, so it resolves against
/// the written file. Returns the file's path.
pub fn write_scenario(dir: &Path, name: &str, s: &mut Scenario) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    s.plant.model = root()
        .join("models")
        .join(Path::new(&s.plant.model).file_name().unwrap())
        .display()
        .to_string();
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string_pretty(s).unwrap()).unwrap();
    p
}

/// The paper scenario with the law `kind`, `duration` s long (analysis probes as shipped), with
/// an unmeasured tip `payload` (kg), resolved.
pub fn paper_with(kind: &str, duration: f64, payload: f64) -> Resolved {
    let (mut s, p) = paper_json();
    s.controller.kind = kind.to_owned();
    s.duration = duration;
    s.plant_perturbation.payload = payload;
    s.resolve(&p, None).unwrap()
}

/// The tip position at the end of a run.
pub fn last_tip(out: &RunOutput) -> Vector2<f64> {
    *out.log.pair(&TIP).unwrap().last().unwrap()
}

/// The joint angles of a 3-joint arm at the end of a run.
pub fn last_q(out: &RunOutput) -> VecN<3> {
    let k = out.log.len() - 1;
    VecN::<3>::from_fn(|i, _| out.log.component(&Q, i).unwrap()[k])
}

/// `cosim ARGS` as a command to complete (a working directory, pipes, `spawn`), without
/// `RUST_BACKTRACE`: a panic must show as the plain text the tests look for.
pub fn cosim_command<S: AsRef<OsStr>>(args: impl IntoIterator<Item = S>) -> Command {
    let mut c = Command::new(COSIM);
    c.args(args).env_remove("RUST_BACKTRACE");
    c
}

/// `cosim ARGS` run to completion in the test's working directory (the repository root).
pub fn cosim<S: AsRef<OsStr>>(args: impl IntoIterator<Item = S>) -> Output {
    cosim_command(args).output().expect("cosim runs")
}

/// `cosim ARGS` run to completion in `dir`.
pub fn cosim_in<S: AsRef<OsStr>>(
    dir: impl AsRef<Path>,
    args: impl IntoIterator<Item = S>,
) -> Output {
    cosim_command(args)
        .current_dir(dir)
        .output()
        .expect("cosim runs")
}

/// `cosim ARGS` that must succeed; returns its stdout.
pub fn cosim_ok<S: AsRef<OsStr>>(args: impl IntoIterator<Item = S>) -> String {
    let args: Vec<S> = args.into_iter().collect();
    let line: Vec<String> = args
        .iter()
        .map(|a| a.as_ref().to_string_lossy().into_owned())
        .collect();
    let o = cosim(&args);
    assert!(
        o.status.success(),
        "cosim {} exited {:?}\n--- stderr:\n{}",
        line.join(" "),
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).expect("stdout is UTF-8")
}

/// Asserts that a finished `cosim` succeeded (its stderr and stdout in the message if not);
/// returns its stdout.
pub fn succeeded(o: &Output) -> String {
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "cosim exited {:?}\n--- stderr:\n{}\n--- stdout:\n{stdout}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    stdout
}

/// A JSON file `cosim` wrote (`summary.json`, `sweep.json`, `margin.json`, ...) or an input,
/// parsed; panics naming the file.
pub fn read_json(path: impl AsRef<Path>) -> Value {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Writes `scenarios/paper.json` shortened to `duration` s into `dir/name` (the model path made
/// absolute so the copy runs from anywhere), with `edit` applied to its JSON; returns its path.
pub fn short_paper(
    dir: &Path,
    name: &str,
    duration: f64,
    edit: impl FnOnce(&mut Value),
) -> PathBuf {
    let mut v = read_json(root().join("scenarios/paper.json"));
    v["duration"] = json!(duration);
    v["plant"]["model"] = json!(Path::new(ROOT).join("models/planar3.xml"));
    edit(&mut v);
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, v.to_string()).unwrap();
    p
}

/// The JSON edit that turns off the scenario's two analysis probe runs (for
/// [`Case::scenario`], [`short_paper`]): a study's cases then run the scenario alone.
pub fn quick(v: &mut Value) {
    v["analysis"] = json!({"realized_impedance": false, "null_space_audit": false});
}

/// `cosim sweep --scenario s --out out extra...` in the case directory, expected to succeed.
pub fn sweep_ok(c: &Case, s: &str, out: &str, extra: &[&str]) {
    let mut args = vec!["sweep", "--scenario", s, "--out", out];
    args.extend_from_slice(extra);
    succeeds(&c.cosim(&args));
}

/// Asserts that a case's `cosim` succeeded (exit 0), with the command line, stderr and stdout
/// in the message if not.
pub fn succeeds(r: &Run) {
    assert_eq!(
        r.output.status.code(),
        Some(0),
        "cosim {}\n--- stderr:\n{}\n--- stdout:\n{}",
        r.args.join(" "),
        String::from_utf8_lossy(&r.output.stderr),
        String::from_utf8_lossy(&r.output.stdout)
    );
}

/// The text of `models/planar3.xml`, to edit.
pub fn planar3_text() -> String {
    std::fs::read_to_string(PLANAR3).expect("planar3.xml")
}

/// A temporary working directory for one case, removed when the case passes (kept on failure
/// for inspection).
pub struct Case {
    pub dir: PathBuf,
}

impl Case {
    pub fn new(name: &str) -> Case {
        let dir = std::env::temp_dir().join(format!("cosim-bad-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        Case { dir }
    }

    /// Absolute path (as a string) of `name` inside the case directory.
    pub fn path(&self, name: &str) -> String {
        self.dir.join(name).display().to_string()
    }

    /// Writes `text` to `name`; returns its absolute path.
    pub fn write(&self, name: &str, text: &str) -> String {
        std::fs::write(self.dir.join(name), text).expect("write input");
        self.path(name)
    }

    /// planar3.xml with `from` replaced by `to` (which must occur), written to `name`.
    pub fn planar3_with(&self, name: &str, from: &str, to: &str) -> String {
        let text = planar3_text();
        assert!(text.contains(from), "planar3.xml has no {from:?}");
        self.write(name, &text.replacen(from, to, 1))
    }

    /// scenarios/paper.json with the model path made absolute and a 0.05 s duration (so that
    /// a case the harness wrongly accepted would finish quickly), mutated by `f`.
    pub fn scenario(&self, name: &str, f: impl FnOnce(&mut Value)) -> String {
        let mut v = read_json(root().join("scenarios/paper.json"));
        v["plant"]["model"] = json!(format!("{ROOT}/models/planar3.xml"));
        v["duration"] = json!(0.05);
        f(&mut v);
        self.write(name, &serde_json::to_string_pretty(&v).expect("serialise"))
    }

    /// The Table I parameter set as JSON, mutated by `f`, written to `name`.
    pub fn params(&self, name: &str, f: impl FnOnce(&mut Value)) -> String {
        let mut v = serde_json::to_value(cosim::model::ChainParams::table1()).expect("table1");
        f(&mut v);
        self.write(name, &serde_json::to_string_pretty(&v).expect("serialise"))
    }

    /// `cosim run --scenario <file> --out <case>/out --no-figures`.
    pub fn run_scenario(&self, scenario: &str) -> Run {
        let out = self.path("out");
        self.cosim(&["run", "--scenario", scenario, "--out", &out, "--no-figures"])
    }

    pub fn cosim(&self, args: &[&str]) -> Run {
        let output = cosim_in(&self.dir, args);
        Run {
            dir: self.dir.clone(),
            args: args.iter().map(|s| s.to_string()).collect(),
            output,
            repeat_ok: false,
        }
    }
}

impl Drop for Case {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// One finished invocation of the binary.
pub struct Run {
    pub dir: PathBuf,
    pub args: Vec<String>,
    pub output: Output,
    pub repeat_ok: bool,
}

/// The first substring of at least `min` characters that occurs twice (non-overlapping) in `s`.
pub fn repeated_clause(s: &str, min: usize) -> Option<String> {
    let chars: Vec<char> = s.chars().collect();
    for i in 0..chars.len().saturating_sub(min) {
        let needle: String = chars[i..i + min].iter().collect();
        let rest: String = chars[i + min..].iter().collect();
        if rest.contains(&needle) {
            return Some(needle);
        }
    }
    None
}

pub fn files_named(dir: &Path, names: &[&str], found: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            files_named(&p, names, found);
        } else if p.file_name().is_some_and(|n| names.iter().any(|m| n == *m)) {
            found.push(p);
        }
    }
}

impl Run {
    /// Asserts everything the corpus demands of a rejected input (module docs) and that stderr
    /// contains each of `needles`.
    pub fn rejects(self, needles: &[&str]) {
        let stdout = String::from_utf8_lossy(&self.output.stdout).into_owned();
        let stderr = String::from_utf8_lossy(&self.output.stderr).into_owned();
        let ctx = format!(
            "cosim {}\n--- exit {:?}\n--- stderr:\n{stderr}\n--- stdout:\n{stdout}",
            self.args.join(" "),
            self.output.status.code()
        );
        assert_eq!(self.output.status.code(), Some(2), "exit code\n{ctx}");
        assert!(
            stderr.starts_with("error: "),
            "stderr starts with error:\n{ctx}"
        );
        for n in needles {
            assert!(stderr.contains(n), "stderr lacks {n:?}\n{ctx}");
        }
        for bad in ["panicked", "RUST_BACKTRACE", "stack backtrace"] {
            assert!(
                !stderr.contains(bad) && !stdout.contains(bad),
                "{bad:?} in output\n{ctx}"
            );
        }
        for success in ["completed", "STOPPED", "wrote ", "all checks passed"] {
            assert!(
                !stdout.contains(success),
                "stdout looks like a run ({success:?})\n{ctx}"
            );
        }
        if !self.repeat_ok {
            // The case directory is shortened first: a message may name two files in it. Then
            // 40 characters: longer than any phrase a good message repeats (unit names,
            // "expected a finite"), shorter than any clause an error chain would duplicate.
            let first = stderr.lines().next().unwrap_or_default();
            let first = first.replace(&self.dir.display().to_string(), "<dir>");
            if let Some(c) = repeated_clause(&first, 40) {
                panic!("message repeats {c:?}\n{ctx}");
            }
        }
        assert!(
            !self.dir.join("MUJOCO_LOG.TXT").exists(),
            "MuJoCo wrote MUJOCO_LOG.TXT\n{ctx}"
        );
        let mut found = Vec::new();
        files_named(&self.dir, &["summary.json", "timeseries.csv"], &mut found);
        assert!(found.is_empty(), "outputs written: {found:?}\n{ctx}");
    }
}
