//! Classification of a study's cases: every criterion named when it fails, thresholds from a
//! criteria file, and divergence with the cause seen in the motion before the loop stopped.

use std::path::{Path, PathBuf};

use nalgebra::Vector2;

use cosim::cosim::{PlantKind, run};
use cosim::mj::Integrator;
use cosim::scenario::Scenario;
use cosim::study::sweep::criteria::{Criteria, TorqueBound};
use cosim::study::sweep::{self, SweepRequest};

use crate::common::{self, temp_path};

/// paper.json for `duration` s with Euler (3.3× faster than RK4 here), no analysis probes.
fn scenario(dir: &Path, duration: f64) -> (PathBuf, Scenario) {
    let (mut s, _) = common::paper(duration);
    s.integrator = Some(Integrator::Euler);
    let p = common::write_scenario(dir, "s.json", &mut s);
    (p, s)
}

fn req(sc: PathBuf, vary: &[&str], out: PathBuf, criteria: Option<Criteria>) -> SweepRequest {
    SweepRequest {
        criteria,
        ..crate::sweep_request(sc, vary, out)
    }
}

#[test]
fn a_divergence_names_the_growth_that_caused_it_not_only_the_singularity_that_stopped_it() {
    let dir = temp_path("criteria", "cause");
    let (sc, _) = scenario(&dir, 4.0);
    // Delay 20 ticks: the loop oscillates and grows until the null-space basis degenerates
    // (`cosim margin --param delay --criterion stable`: 19 ticks hold, 20 do not).
    // Gd = 0.1 N/m: the target leaves the workspace.
    let o = sweep::run_sweep(&req(sc.clone(), &["delay=0,20"], dir.join("d"), None)).unwrap();
    let g = sweep::run_sweep(&req(sc, &["gd=0.1:0.1:1"], dir.join("g"), None)).unwrap();
    assert_eq!(o.rows[0].status, "ok");
    assert!(o.rows[0].cause.is_none());
    let d = &o.rows[1];
    assert_eq!(d.status, "diverged");
    assert!(
        d.reason.as_deref().unwrap().contains("null-space basis"),
        "{d:?}"
    );
    let c = d.cause.as_ref().unwrap();
    assert_eq!(c.kind, "energy-growth", "{c:?}");
    assert!(c.detail.contains("oscillating"), "{}", c.detail);
    let w = g.rows[0].cause.as_ref().unwrap();
    assert_eq!(w.kind, "workspace", "{w:?}");
    let csv = std::fs::read_to_string(dir.join("d/sweep.csv")).unwrap();
    let row = csv.lines().nth(2).unwrap();
    assert!(row.contains(",unstable,stable,energy-growth,"), "{row}");
    let report = std::fs::read_to_string(dir.join("d/report.md")).unwrap();
    assert!(report.contains("unstable (energy-growth)"), "{report}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn each_threshold_of_a_criteria_file_is_checked_and_the_row_says_which_failed() {
    let dir = temp_path("criteria", "thresholds");
    let (sc, mut s) = scenario(&dir, 2.0);
    // The paper's target is overdamped (ζ = 1.12) and the default (consistent) discretisation
    // tracks it without overshoot; the paper's sampled law kicks z when the force ramps in
    // (docs/equations.md §6.3) and overshoots, so every threshold below has something to measure.
    s.controller
        .params
        .insert("discretisation".into(), "sampled".into());
    std::fs::write(&sc, serde_json::to_string_pretty(&s).unwrap()).unwrap();
    // The nominal run: overshoot computed here from its own log, independently of the sweep's
    // accumulator (the tip's travel along d = Gd⁻¹ f past |d|, over |d|).
    let r = run(&s.clone().resolve(&sc, None).unwrap(), PlantKind::Mujoco).unwrap();
    let (x, y) = (r.log.column("x").unwrap(), r.log.column("y").unwrap());
    let x0 = Vector2::from(s.controller.x0);
    let d = s.controller.target.gd.try_inverse().unwrap() * Vector2::new(20.0, 10.0);
    let along = x
        .iter()
        .zip(y)
        .map(|(a, b)| (Vector2::new(*a, b) - x0).dot(&d) / d.norm())
        .fold(f64::NEG_INFINITY, f64::max);
    let overshoot = ((along - d.norm()) / d.norm()).max(0.0);
    // Everything within loose thresholds; then each one tightened below the measured value.
    let loose = Criteria {
        transient: Some(1.0),
        overshoot: Some(0.5),
        settle_time: Some(1.9),
        peak_torque: Some(TorqueBound::Value(1e5)),
        ..Criteria::default()
    };
    let a = sweep::run_sweep(&req(
        sc.clone(),
        &["payload=0:0:1"],
        dir.join("a"),
        Some(loose.clone()),
    ))
    .unwrap();
    let m = &a.rows[0].metrics;
    println!("overshoot {overshoot} (sweep {:?}), {m:?}", m.overshoot);
    // The same rows in the same order: equal to round-off of the dot product.
    assert!(
        (m.overshoot.unwrap() - overshoot).abs() < 1e-12,
        "{:?}",
        m.overshoot
    );
    assert!(overshoot > 0.0);
    let tight = Criteria {
        transient: Some(0.5 * m.max_e.unwrap()),
        overshoot: Some(0.5 * overshoot),
        settle_time: Some(0.5 * m.settle_time.unwrap()),
        peak_torque: Some(TorqueBound::Value(0.5 * m.peak_torque.unwrap())),
        ..Criteria::default()
    };
    let b = sweep::run_sweep(&req(
        sc.clone(),
        &["payload=0:0:1"],
        dir.join("b"),
        Some(tight.clone()),
    ))
    .unwrap();
    assert_eq!(a.rows[0].metrics, b.rows[0].metrics);
    let csv_a = std::fs::read_to_string(dir.join("a/sweep.csv")).unwrap();
    let csv_b = std::fs::read_to_string(dir.join("b/sweep.csv")).unwrap();
    assert!(
        csv_a
            .lines()
            .nth(1)
            .unwrap()
            .contains(",within tolerance,,"),
        "{csv_a}"
    );
    assert!(
        csv_b
            .lines()
            .nth(1)
            .unwrap()
            .contains(",degraded,transient overshoot settle-time peak-torque,"),
        "{csv_b}"
    );
    let report = std::fs::read_to_string(dir.join("b/report.md")).unwrap();
    assert!(
        report.contains("degraded (transient, overshoot, settle-time, peak-torque)"),
        "{report}"
    );

    // The same thresholds carried by the scenario: the same classification without a file; a
    // file overrides them field by field; the scenario's steady_state is the tolerance when
    // --tolerance is not given.
    let row1 = |d: &str| {
        std::fs::read_to_string(dir.join(d).join("sweep.csv"))
            .unwrap()
            .lines()
            .nth(1)
            .unwrap()
            .to_string()
    };
    s.criteria = tight;
    std::fs::write(&sc, serde_json::to_string_pretty(&s).unwrap()).unwrap();
    sweep::run_sweep(&req(sc.clone(), &["payload=0:0:1"], dir.join("c"), None)).unwrap();
    assert!(
        row1("c").contains(",degraded,transient overshoot settle-time peak-torque,"),
        "{}",
        row1("c")
    );
    let only_transient = Criteria {
        overshoot: Some(0.5),
        settle_time: Some(1.9),
        peak_torque: Some(TorqueBound::Value(1e5)),
        ..Criteria::default()
    };
    sweep::run_sweep(&req(
        sc.clone(),
        &["payload=0:0:1"],
        dir.join("d"),
        Some(only_transient),
    ))
    .unwrap();
    assert!(row1("d").contains(",degraded,transient,"), "{}", row1("d"));
    // 1e-6 m is below this 2 s run's nominal steady-state error, 1e-3 m above it (rows e, f).
    s.criteria = Criteria {
        steady_state: Some(1e-6),
        ..Criteria::default()
    };
    std::fs::write(&sc, serde_json::to_string_pretty(&s).unwrap()).unwrap();
    let mut r = req(sc.clone(), &["payload=0:0:1"], dir.join("e"), None);
    r.tolerance = None;
    sweep::run_sweep(&r).unwrap();
    let meta = std::fs::read_to_string(dir.join("e/sweep-meta.json")).unwrap();
    assert!(meta.contains("\"tolerance\": 1e-6"), "{meta}");
    assert!(
        row1("e").contains(",degraded,steady-state,"),
        "{}",
        row1("e")
    );
    r.tolerance = Some(1e-3);
    r.out = dir.join("f");
    sweep::run_sweep(&r).unwrap();
    assert!(row1("f").contains(",within tolerance,,"), "{}", row1("f"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_criteria_file_names_the_field() {
    let dir = temp_path("criteria", "bad");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("c.json");
    std::fs::write(&p, r#"{"overshot": 0.1}"#).unwrap();
    let e = Criteria::from_file(&p).unwrap_err().to_string();
    assert!(e.contains("--criteria") && e.contains("overshot"), "{e}");
    std::fs::write(&p, r#"{"settle_time": -1}"#).unwrap();
    let e = Criteria::from_file(&p).unwrap_err().to_string();
    assert!(
        e.contains("settle_time = -1: expected a finite threshold > 0"),
        "{e}"
    );
    // In a scenario: resolving names the scenario file and the criteria field.
    let (sc, mut s) = scenario(&dir, 1.0);
    s.criteria.transient = Some(0.0);
    std::fs::write(&sc, serde_json::to_string_pretty(&s).unwrap()).unwrap();
    let e = Scenario::from_file(&sc)
        .unwrap()
        .resolve(&sc, None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("s.json") && e.contains("criteria") && e.contains("transient = 0"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
