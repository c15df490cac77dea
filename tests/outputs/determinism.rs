//! Determinism: the same scenario gives bit-identical outputs run to run, and a sweep gives
//! bit-identical tables with 1 and 2 worker threads. Nothing in a run is random or
//! time-dependent: the controller and MuJoCo are deterministic for a given build, and
//! `summary.json` holds no timestamps, durations or output paths (the CSV-writing and figure
//! timings are printed, not stored), so whole files are compared byte for byte, nothing removed.

use std::path::{Path, PathBuf};

use crate::common::{self, ROOT};

/// `cosim ARGS` in `cwd`, which must succeed.
fn cosim(cwd: &Path, args: &[&str]) {
    common::succeeded(&common::cosim_in(cwd, args));
}

/// Every file under `dir` (relative path, bytes), sorted by path; not the folder's manifest
/// (`.cosim-manifest.json` records the inodes and birth times of the files cosim wrote there:
/// bookkeeping of that folder, not a result).
fn tree(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    fn walk(base: &Path, dir: &Path, out: &mut Vec<(PathBuf, Vec<u8>)>) {
        for e in std::fs::read_dir(dir).expect("read_dir").flatten() {
            let p = e.path();
            if e.file_name() == cosim::io::output::MANIFEST {
                continue;
            }
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                let rel = p.strip_prefix(base).expect("under base").to_path_buf();
                out.push((rel, std::fs::read(&p).expect("read")));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// Byte-for-byte equality of two output trees, except for the files in `journals`: append-only
/// logs written in completion order, which must hold the same lines in any order.
fn assert_same_tree(a: &Path, b: &Path, journals: &[&str]) {
    let (ta, tb) = (tree(a), tree(b));
    let names = |t: &[(PathBuf, Vec<u8>)]| t.iter().map(|(p, _)| p.clone()).collect::<Vec<_>>();
    assert_eq!(names(&ta), names(&tb), "different files");
    for ((p, x), (_, y)) in ta.iter().zip(&tb) {
        if journals.iter().any(|j| p == Path::new(j)) {
            let lines = |b: &[u8]| {
                let mut l: Vec<String> = String::from_utf8_lossy(b)
                    .lines()
                    .map(str::to_string)
                    .collect();
                l.sort();
                l
            };
            assert_eq!(lines(x), lines(y), "{} holds different lines", p.display());
            continue;
        }
        // report.html prints the command that reproduces the run or study, which names its
        // own --out (and, for a sweep, its own --threads): that line alone may differ.
        let (kept_x, kept_y);
        let (x, y) = if p.file_name().is_some_and(|f| f == "report.html") {
            let without_command = |v: &[u8], own: &Path| -> Vec<u8> {
                String::from_utf8_lossy(v)
                    .replace(&own.display().to_string(), "OUT")
                    .lines()
                    .filter(|l| !l.starts_with("<pre class=\"cmd\">cosim sweep"))
                    .collect::<Vec<_>>()
                    .join("\n")
                    .into_bytes()
            };
            kept_x = without_command(x, a);
            kept_y = without_command(y, b);
            (&kept_x[..], &kept_y[..])
        } else {
            (&x[..], &y[..])
        };
        if x != y {
            let line = String::from_utf8_lossy(x)
                .lines()
                .zip(String::from_utf8_lossy(y).lines())
                .position(|(l, m)| l != m);
            panic!("{} differs (first differing line: {line:?})", p.display());
        }
    }
}

fn run_twice(name: &str, extra: &[&str]) {
    let dir = common::fresh_dir("determinism", name);
    let scenario = format!("{ROOT}/scenarios/paper.json");
    let (a, b) = (dir.join("a"), dir.join("b"));
    for out in [&a, &b] {
        let out = out.display().to_string();
        let mut args = vec![
            "run",
            "--scenario",
            &scenario,
            "--out",
            &out,
            "--no-figures",
        ];
        args.extend_from_slice(extra);
        cosim(&dir, &args);
    }
    let files = tree(&a);
    assert!(
        files
            .iter()
            .any(|(p, x)| p == Path::new("timeseries.csv") && x.len() > 100_000),
        "a full 12 s log was written"
    );
    assert!(files.iter().any(|(p, _)| p == Path::new("summary.json")));
    assert_same_tree(&a, &b, &[]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn paper_scenario_is_bit_identical_run_to_run() {
    run_twice("mujoco", &[]);
}

#[test]
fn analytic_plant_is_bit_identical_run_to_run() {
    run_twice("analytic", &["--plant", "analytic"]);
}

#[test]
fn sweep_is_bit_identical_across_thread_counts() {
    let dir = common::fresh_dir("determinism", "sweep");
    let scenario = format!("{ROOT}/scenarios/paper.json");
    let mut outs = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.join(format!("threads-{threads}"));
        let o = out.display().to_string();
        cosim(
            &dir,
            &[
                "sweep",
                "--scenario",
                &scenario,
                "--vary",
                "payload=0:2:3",
                "--threads",
                threads,
                "--out",
                &o,
            ],
        );
        outs.push(out);
    }
    let files = tree(&outs[0]);
    for f in ["sweep.csv", "sweep.json", "cases.jsonl"] {
        assert!(
            files
                .iter()
                .any(|(p, x)| p == Path::new(f) && !x.is_empty()),
            "{f} written"
        );
    }
    // cases.jsonl is the resume journal, appended as cases finish, so its order follows the
    // scheduling; the tables are sorted by case and must match byte for byte.
    assert_same_tree(&outs[0], &outs[1], &["cases.jsonl"]);
    let _ = std::fs::remove_dir_all(&dir);
}
