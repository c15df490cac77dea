//! Monte-Carlo sweeps: seeded draws give the same table on 1 and 2 threads,
//! from merged shards and after a resume; the report gives the fractions with their Wilson
//! intervals; its cases run the scenario's analysis probes only when asked.

use std::path::{Path, PathBuf};

use cosim::study::sweep::{self, DistSpec, Sampling, Shard, SweepRequest};

use crate::common::{self, read_json, temp_path};

/// The paper scenario cut to 0.3 s (the paper law settles in 0.18 s; a case then takes ~2 ms,
/// so 200 cases run in well under a second) without the analysis probes.
fn short_scenario(dir: &Path) -> PathBuf {
    let (mut s, _) = common::paper(0.3);
    common::write_scenario(dir, "short.json", &mut s)
}

fn sampling(seed: u64) -> Sampling {
    let dists: Vec<DistSpec> = [
        "mass_scale=lognormal:0:0.1",
        "com_shift_x=normal:0:0.02",
        "delay=uniform-int:0:3",
    ]
    .iter()
    .map(|d| d.parse().unwrap())
    .collect();
    Sampling::new(200, seed, dists).unwrap()
}

fn req(scenario: &Path, out: PathBuf, threads: usize, shard: Option<Shard>) -> SweepRequest {
    SweepRequest {
        sampling: Some(sampling(11)),
        threads: Some(threads),
        shard,
        ..crate::sweep_request(scenario.to_path_buf(), &[], out)
    }
}

#[test]
fn a_seeded_monte_carlo_is_the_same_on_1_and_2_threads_from_shards_and_after_resume() {
    let dir = temp_path("mc", "same");
    let sc = short_scenario(&dir);
    let one = sweep::run_sweep(&req(&sc, dir.join("t1"), 1, None)).unwrap();
    let two = sweep::run_sweep(&req(&sc, dir.join("t2"), 2, None)).unwrap();
    assert_eq!(one.rows.len(), 200);
    assert_eq!(one.rows, two.rows);
    let csv = std::fs::read(dir.join("t1/sweep.csv")).unwrap();
    assert_eq!(csv, std::fs::read(dir.join("t2/sweep.csv")).unwrap());
    // The drawn values are columns of the table, in --dist order.
    let text = String::from_utf8(csv.clone()).unwrap();
    assert!(
        text.starts_with("case,mass_scale,com_shift_x,delay,status,"),
        "{}",
        &text[..80]
    );
    for k in 1..=2 {
        sweep::run_sweep(&req(
            &sc,
            dir.join(format!("s{k}")),
            1,
            Some(Shard { k, n: 2 }),
        ))
        .unwrap();
    }
    let merged = sweep::merge(&[dir.join("s1"), dir.join("s2")], &dir.join("merged")).unwrap();
    assert_eq!(merged.rows, one.rows);
    assert_eq!(csv, std::fs::read(dir.join("merged/sweep.csv")).unwrap());
    assert_eq!(merged.summary, one.summary);

    // An interruption after 50 finished cases: --resume draws the remaining 150 alike.
    let part = dir.join("part");
    sweep::run_sweep(&req(&sc, part.clone(), 2, None)).unwrap();
    let jsonl = std::fs::read_to_string(part.join("cases.jsonl")).unwrap();
    let kept: Vec<&str> = jsonl.lines().take(50).collect();
    std::fs::write(part.join("cases.jsonl"), kept.join("\n") + "\n").unwrap();
    let mut r = req(&sc, part.clone(), 2, None);
    r.resume = true;
    let resumed = sweep::run_sweep(&r).unwrap();
    assert_eq!(resumed.resumed, 50);
    assert_eq!(resumed.rows, one.rows);
    assert_eq!(csv, std::fs::read(part.join("sweep.csv")).unwrap());

    // Resuming or merging with other draws is refused.
    let mut other = req(&sc, part.clone(), 2, None);
    other.resume = true;
    other.sampling = Some(sampling(12));
    let e = sweep::run_sweep(&other).unwrap_err().to_string();
    assert!(
        e.contains("describes another sweep") && e.contains("seed 11"),
        "{e}"
    );
    let mut o12 = req(&sc, dir.join("seed12"), 2, Some(Shard { k: 2, n: 2 }));
    o12.sampling = Some(sampling(12));
    sweep::run_sweep(&o12).unwrap();
    let e = sweep::merge(&[dir.join("s1"), dir.join("seed12")], &dir.join("m2"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("another sweep"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_report_gives_the_success_fraction_with_its_wilson_interval() {
    let dir = temp_path("mc", "report");
    let sc = short_scenario(&dir);
    let o = sweep::run_sweep(&req(&sc, dir.join("o"), 2, None)).unwrap();
    let s = o.summary.expect("a Monte-Carlo sweep has a summary");
    // Recount from the rows: the summary's k is the number of completed cases within 1 mm.
    let within = o
        .rows
        .iter()
        .filter(|r| r.status == "ok" && r.metrics.steady_state_error.unwrap() <= 1e-3)
        .count();
    let w = s.within_tolerance.unwrap();
    assert_eq!((w.k, w.n), (within, 200));
    // Some of these draws stay within 1 mm and some do not (mass_scale's 10 % spread moves the
    // tip by up to ~3 mm), so the interval is a proper one, inside (0, 1) around k/n.
    assert!(0 < within && within < 200, "{within}");
    let (lo, hi) = sweep::montecarlo::wilson(within, 200, sweep::montecarlo::Z95).unwrap();
    assert_eq!((w.low, w.high), (lo, hi));
    assert!(lo < w.value && w.value < hi);
    assert_eq!(s.stable.unwrap().n, 200);
    let worst = &s.worst[0];
    let max_err = o
        .rows
        .iter()
        .filter_map(|r| r.metrics.steady_state_error)
        .fold(0.0, f64::max);
    assert_eq!(worst.steady_state_error, Some(max_err));
    let sse = s
        .spreads
        .iter()
        .find(|q| q.metric == "steady_state_error_m")
        .unwrap();
    assert_eq!(sse.max, max_err);
    assert!(sse.min <= sse.q05 && sse.q05 <= sse.q50 && sse.q50 <= sse.q95 && sse.q95 <= sse.max);
    let report = std::fs::read_to_string(dir.join("o/report.md")).unwrap();
    let line = format!("| steady-state error ≤ 0.001 m | {} |", w.display());
    assert!(report.contains(&line), "{report}");
    let json = read_json(dir.join("o/sweep.json"));
    assert_eq!(json["summary"]["within_tolerance"]["k"], within);
    assert_eq!(json["meta"]["sampling"]["seed"], 11);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_grid_and_draws_together_are_refused() {
    let dir = temp_path("mc", "both");
    let sc = short_scenario(&dir);
    let mut r = req(&sc, dir.join("o"), 1, None);
    r.vary = vec!["payload=0:1:2".parse().unwrap()];
    let e = sweep::run_sweep(&r).unwrap_err().to_string();
    assert!(e.contains("--vary and --dist cannot be combined"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn monte_carlo_cases_skip_the_scenarios_probes_unless_asked_and_a_resume_notices() {
    let dir = temp_path("mc", "probes");
    std::fs::create_dir_all(&dir).unwrap();
    // The short paper scenario with its analysis probes on (paper.json's default).
    let (mut s, _) = common::paper_json();
    s.duration = 0.3;
    assert!(s.analysis.any());
    let sc = common::write_scenario(&dir, "probes.json", &mut s);
    let draws = |out: &str, probes: Option<bool>| SweepRequest {
        sampling: Some(
            Sampling::new(3, 5, vec!["mass_scale=lognormal:0:0.1".parse().unwrap()]).unwrap(),
        ),
        probes,
        ..req(&sc, dir.join(out), 2, None)
    };
    let skipped = sweep::run_sweep(&draws("default", None)).unwrap();
    let run = sweep::run_sweep(&draws("asked", Some(true))).unwrap();
    assert_eq!(skipped.rows.len(), 3);
    for (a, b) in skipped.rows.iter().zip(&run.rows) {
        assert_eq!(a.status, "ok");
        // Skipped: the probe columns are empty; asked: filled (the realized stiffness of the
        // paper law is the target's Gd = 200 N/m within the probe's accuracy, see
        // src/study/analysis.rs; here only that it was measured).
        assert!(a.metrics.stiffness_x.is_none() && a.metrics.posture_drift.is_none());
        assert!(
            b.metrics.stiffness_x.is_some_and(|k| k > 100.0) && b.metrics.posture_drift.is_some()
        );
        // The case itself is the same run either way: every other number is equal bit for bit.
        assert_eq!(a.metrics.rms_e, b.metrics.rms_e);
        assert_eq!(a.metrics.steady_state_error, b.metrics.steady_state_error);
        assert_eq!(a.metrics.peak_torque, b.metrics.peak_torque);
    }
    let md = std::fs::read_to_string(dir.join("default/report.md")).unwrap();
    assert!(
        md.contains("analysis probes (realized impedance, null-space audit) were not run"),
        "{md}"
    );
    assert!(
        !std::fs::read_to_string(dir.join("asked/report.md"))
            .unwrap()
            .contains("were not run")
    );
    // Resuming the skipped sweep with the probes asked for would mix rows without and with
    // them: refused, naming the difference.
    let e = sweep::run_sweep(&SweepRequest {
        resume: true,
        ..draws("default", Some(true))
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("analysis probes were skipped then and are run now"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
