//! Outputs that never lie: a run interrupted while its CSV is written, or stopped
//! by a full disk, leaves no `summary.json` saying "completed" (not even an earlier run's);
//! a new run or sweep removes an earlier one's files from its directory; a lock left by a
//! process that is gone is taken over. Through the real binary, in temporary directories.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use crate::common::{self, Case};
use serde_json::json;

/// The case's short scenario (0.05 s) without the analysis probe runs, `duration` replaced.
fn scenario(c: &Case, name: &str, duration: f64) -> String {
    c.scenario(name, |v| {
        v["duration"] = json!(duration);
        common::quick(v);
    })
}

fn run_ok(c: &Case, args: &[&str]) {
    common::succeeds(&c.cosim(args));
}

#[test]
fn sigint_during_the_csv_write_leaves_no_completed_summary() {
    let c = Case::new("i_sigint");
    let out = c.path("out");
    // First a finished run: its summary.json says "completed".
    let short = scenario(&c, "short.json", 0.05);
    run_ok(
        &c,
        &["run", "--scenario", &short, "--out", &out, "--no-figures"],
    );
    let summary = c.dir.join("out/summary.json");
    assert!(
        std::fs::read_to_string(&summary)
            .expect("summary")
            .contains("\"completed\"")
    );
    // Then a long one into the same directory (600 s: 600 000 rows, several seconds: a 50 000 s
    // run wrote 3.5e5 rows in 4 s here), interrupted once its CSV is being written.
    let long = scenario(&c, "long.json", 600.0);
    let mut child =
        common::cosim_command(["run", "--scenario", &long, "--out", &out, "--no-figures"])
            .current_dir(&c.dir)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("cosim starts");
    // The CSV's temporary: `.timeseries.csv.PID-N.partial` (io::files::temporary_beside).
    let partial = || {
        std::fs::read_dir(c.dir.join("out")).is_ok_and(|d| {
            d.flatten().any(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.starts_with(".timeseries.csv.") && n.ends_with(".partial")
            })
        })
    };
    let t0 = Instant::now();
    while !partial() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no timeseries.csv temporary after 60 s"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    // The previous run's summary is gone before the first row is written.
    assert!(
        !summary.exists(),
        "an earlier run's summary.json sits beside a run in progress"
    );
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(kill.success());
    let status = child.wait().expect("cosim ends");
    assert!(
        !status.success(),
        "the 600 s run finished before SIGINT: lengthen it"
    );
    assert!(!summary.exists(), "summary.json after SIGINT");
    assert!(
        !c.dir.join("out/timeseries.csv").exists(),
        "a torn timeseries.csv under its final name"
    );
    // A lock left by the interrupted run is taken over by the next one.
    run_ok(
        &c,
        &["run", "--scenario", &short, "--out", &out, "--no-figures"],
    );
    assert!(summary.exists());
    assert!(
        !c.dir.join("out/.cosim.lock").exists(),
        "the lock outlived the run"
    );
    // The killed run's temporary is removed by the next run (its process is gone).
    assert!(!partial(), "the interrupted run's temporary is left");
}

/// A full disk during the run: exit code 3 ("simulated, but the outputs could not be
/// written"), no summary.json. Needs a 64 kB tmpfs (the 0.5 s run's CSV is about 400 kB);
/// where mounting is not allowed the test says so and passes without checking.
#[test]
fn a_full_disk_exits_3_and_leaves_no_summary() {
    let c = Case::new("i_full");
    let mnt = c.dir.join("mnt");
    std::fs::create_dir_all(&mnt).expect("mnt");
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
        .arg(&mnt)
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!("a_full_disk_exits_3_and_leaves_no_summary: skipped, cannot mount a tmpfs here");
        return;
    }
    let s = scenario(&c, "s.json", 0.5);
    let out = mnt.join("out").display().to_string();
    let r = c.cosim(&["run", "--scenario", &s, "--out", &out, "--no-figures"]);
    let stderr = String::from_utf8_lossy(&r.output.stderr).into_owned();
    let has_summary = mnt.join("out/summary.json").exists();
    let has_csv = mnt.join("out/timeseries.csv").exists();
    let _ = Command::new("umount").arg(&mnt).status();
    assert_eq!(r.output.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("simulated, but the outputs could not be written")
            && stderr.contains("No space left on device"),
        "{stderr}"
    );
    assert!(!has_summary && !has_csv, "outputs left on a full disk");
}

/// A full disk while the figures are drawn (96 kB: the 0.05 s run's 50 kB CSV fits, errors.png
/// does not): exit 3, the figure's path named once, no truncated PNG, no summary.
#[test]
fn a_disk_that_fills_during_the_figures_leaves_no_truncated_png() {
    let c = Case::new("i_full_png");
    let mnt = c.dir.join("mnt");
    std::fs::create_dir_all(&mnt).expect("mnt");
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=96k", "tmpfs"])
        .arg(&mnt)
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!("a_disk_that_fills_during_the_figures...: skipped, cannot mount a tmpfs here");
        return;
    }
    let s = scenario(&c, "s.json", 0.05);
    let out = mnt.join("out").display().to_string();
    let r = c.cosim(&["run", "--scenario", &s, "--out", &out, "--no-animation"]);
    let stderr = String::from_utf8_lossy(&r.output.stderr).into_owned();
    let left: Vec<String> = std::fs::read_dir(mnt.join("out"))
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    let _ = Command::new("umount").arg(&mnt).status();
    assert_eq!(r.output.status.code(), Some(3), "{stderr}");
    assert_eq!(stderr.matches("errors.png").count(), 1, "{stderr}");
    assert!(stderr.contains("No space left on device"), "{stderr}");
    assert!(
        left.iter()
            .all(|f| !f.ends_with(".png") && f != "summary.json"),
        "left: {left:?}"
    );
}

#[test]
fn a_new_run_removes_an_earlier_runs_files() {
    let c = Case::new("i_stale_run");
    let out = c.path("out");
    let s = scenario(&c, "s.json", 0.05);
    // Earlier runs: one with figures (errors.png, animation.gif), then one comparing two
    // controllers (controllers.csv; it removes the first one's figures); then a file of the
    // user's own beside them.
    run_ok(&c, &["run", "--scenario", &s, "--out", &out]);
    assert!(c.dir.join("out/errors.png").exists() && c.dir.join("out/animation.gif").exists());
    run_ok(
        &c,
        &[
            "run",
            "--scenario",
            &s,
            "--out",
            &out,
            "--controller",
            "paper,jt-impedance",
            "--no-figures",
        ],
    );
    assert!(c.dir.join("out/controllers.csv").exists() && !c.dir.join("out/errors.png").exists());
    std::fs::write(c.dir.join("out/notes.txt"), "mine").expect("notes");
    run_ok(
        &c,
        &["run", "--scenario", &s, "--out", &out, "--no-figures"],
    );
    for f in ["errors.png", "animation.gif", "controllers.csv"] {
        assert!(!c.dir.join("out").join(f).exists(), "stale {f} kept");
    }
    // Files cosim does not write are not its to remove.
    assert!(c.dir.join("out/notes.txt").exists());
}

#[test]
fn a_new_sweep_removes_an_earlier_sweeps_table_and_journals() {
    let c = Case::new("i_stale_sweep");
    let out = c.path("out");
    let s = scenario(&c, "s.json", 0.05);
    run_ok(
        &c,
        &[
            "sweep",
            "--scenario",
            &s,
            "--out",
            &out,
            "--vary",
            "payload=0:1:2",
        ],
    );
    assert!(c.dir.join("out/sweep.csv").exists());
    // A shard of a 3-way split of another grid, into the same folder.
    run_ok(
        &c,
        &[
            "sweep",
            "--scenario",
            &s,
            "--out",
            &out,
            "--vary",
            "kq=50:100:3",
            "--shard",
            "1/3",
        ],
    );
    assert!(c.dir.join("out/shard-1-of-3.jsonl").exists());
    // A shard writes no table: the old one must not stay beside the new journal.
    run_ok(
        &c,
        &[
            "sweep",
            "--scenario",
            &s,
            "--out",
            &out,
            "--vary",
            "kq=50:100:2",
            "--shard",
            "1/2",
        ],
    );
    for f in [
        "sweep.csv",
        "sweep.json",
        "report.md",
        "cases.jsonl",
        "shard-1-of-3.jsonl",
    ] {
        assert!(!c.dir.join("out").join(f).exists(), "stale {f} kept");
    }
    assert!(c.dir.join("out/shard-1-of-2.jsonl").exists());
    let meta = std::fs::read_to_string(c.dir.join("out/sweep-meta.json")).expect("meta");
    assert!(meta.contains("\"kq\""), "{meta}");
}

#[test]
fn a_lock_of_a_process_that_is_gone_is_taken_over() {
    let c = Case::new("i_stale_lock");
    let out = c.path("out");
    let s = scenario(&c, "s.json", 0.05);
    // The pid of a process that has exited (reaped: /proc/<pid> is gone).
    let mut dead = Command::new("true").spawn().expect("true");
    let pid = dead.id();
    dead.wait().expect("true ends");
    assert!(!Path::new(&format!("/proc/{pid}")).exists());
    std::fs::create_dir_all(c.dir.join("out")).expect("out");
    std::fs::write(c.dir.join("out/.cosim.lock"), format!("sweep {pid}\n")).expect("lock");
    run_ok(
        &c,
        &["run", "--scenario", &s, "--out", &out, "--no-figures"],
    );
    assert!(c.dir.join("out/summary.json").exists());
    assert!(!c.dir.join("out/.cosim.lock").exists());
}
