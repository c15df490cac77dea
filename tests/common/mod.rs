//! What the input corpora (`tests/bad_inputs.rs`, `tests/hostile_inputs.rs`) share: a
//! temporary working directory per case ([`Case`]) that writes inputs into it and runs the real
//! `cosim` binary there, and [`Run::rejects`], which asserts everything a refused input must
//! give (see `tests/bad_inputs.rs`'s module docs); and [`short_paper`], the paper scenario
//! shortened for tests that run the binary on it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::{Value, json};

pub const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Writes `scenarios/paper.json` shortened to `duration` s into `dir/name` (the model path made
/// absolute so the copy runs from anywhere), with `edit` applied to its JSON; returns its path.
pub fn short_paper(
    dir: &Path,
    name: &str,
    duration: f64,
    edit: impl FnOnce(&mut Value),
) -> PathBuf {
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenarios/paper.json")).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["duration"] = json!(duration);
    v["plant"]["model"] = json!(Path::new(ROOT).join("models/planar3.xml"));
    edit(&mut v);
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, v.to_string()).unwrap();
    p
}

pub fn planar3_text() -> String {
    std::fs::read_to_string(Path::new(ROOT).join("models/planar3.xml")).expect("planar3.xml")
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
        let text =
            std::fs::read_to_string(Path::new(ROOT).join("scenarios/paper.json")).expect("paper");
        let mut v: Value = serde_json::from_str(&text).expect("paper.json parses");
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
        let output = Command::new(env!("CARGO_BIN_EXE_cosim"))
            .args(args)
            .current_dir(&self.dir)
            .env_remove("RUST_BACKTRACE")
            .output()
            .expect("cosim runs");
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
