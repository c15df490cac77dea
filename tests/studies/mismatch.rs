//! Model mismatch: perturbations, swappable plants, the observer, and sweeps.

use std::path::{Path, PathBuf};

use nalgebra::Vector2;

use cosim::cosim::{PlantKind, run};
use cosim::scenario::{Measurement, Resolved, Scenario};
use cosim::study::sweep::{self, Shard, SweepRequest, Vary};

use crate::common::{last_tip, paper, read_json, root, temp_path, write_scenario};

fn resolve(s: Scenario, p: &Path) -> Resolved {
    s.resolve(p, None).unwrap()
}

#[test]
fn zero_perturbation_reproduces_the_nominal_run_exactly() {
    let (s, p) = paper(2.0);
    let a = run(&resolve(s.clone(), &p), PlantKind::Mujoco).unwrap();
    let mut z = s;
    // Every field explicit and neutral: the perturbation code runs (no identity shortcut).
    z.plant_perturbation.mass_scale = 1.0;
    z.plant_perturbation.payload = 0.0;
    z.plant_perturbation.com_shift = [0.0, 0.0];
    z.controller_perturbation.inertia_scale = 1.0;
    let b = run(&resolve(z, &p), PlantKind::Mujoco).unwrap();
    assert_eq!(a.log, b.log, "bit-identical logs");
}

#[test]
fn payload_sag_matches_the_notes_prediction_and_grows_with_the_payload() {
    let mut last = 0.0;
    for payload in [0.5, 1.0, 2.0] {
        let (mut s, p) = paper(8.0);
        s.plant_perturbation.payload = payload;
        let r = resolve(s, &p);
        let out = run(&r, PlantKind::Mujoco).unwrap();
        let x0 = Vector2::from(r.scenario.controller.x0);
        let ideal = x0 + Vector2::new(20.0, 10.0) / 200.0;
        let err = last_tip(&out) - ideal;
        // docs/equations.md: unmeasured forces see the stiffness Kp_ctrl·Υ = 100 · 72.36 N/m, so a payload
        // m sags by m g / (Kp_ctrl Υ) (1.36 mm for 1 kg).
        let upsilon = 50.0 + (50.0f64 * 50.0 - 2000.0).sqrt();
        let predicted = payload * 9.81 / (100.0 * upsilon);
        println!(
            "payload {payload} kg: sag {:.4e} m (x error {:.2e}), predicted {predicted:.4e} m",
            -err.y, err.x
        );
        // Required: 5 %. Measured agreement 0.1 %: the sag is along −y to 1e-6 relative.
        assert!(
            (-err.y - predicted).abs() < 0.05 * predicted,
            "{} vs {predicted}",
            -err.y
        );
        assert!(err.norm() > last);
        last = err.norm();
    }
}

#[test]
fn friction_leaves_a_bounded_error() {
    let (mut s, p) = paper(12.0);
    s.plant_perturbation.friction = 1.0;
    let r = resolve(s, &p);
    let out = run(&r, PlantKind::Mujoco).unwrap();
    assert!(out.abort.is_none());
    let x = out.log.column("x").unwrap();
    let y = out.log.column("y").unwrap();
    let ideal = Vector2::from(r.scenario.controller.x0) + Vector2::new(0.1, 0.05);
    let err_at = |i: usize| (Vector2::new(x[i], y[i]) - ideal).norm();
    let (e6, e12) = (err_at(6000), err_at(x.len() - 1));
    println!("friction 1 N m: steady-state error {e6:.3e} m at 6 s, {e12:.3e} m at 12 s");
    // Dry friction holds the arm anywhere its torque cannot break away from: the error is
    // non-zero (measured 1.4e-4 m) but bounded and no longer changing.
    assert!(e12 > 1e-6 && e12 < 1e-3, "{e12}");
    assert!((e12 - e6).abs() < 1e-5, "{e6} → {e12}");
}

#[test]
fn planar4_holds_its_task_under_an_elbow_push() {
    let p = root().join("scenarios/planar4-elbow-push.json");
    let mut s = Scenario::from_file(&p).unwrap();
    s.analysis.realized_impedance = false;
    s.analysis.null_space_audit = false;
    let r = resolve(s, &p);
    assert_eq!(r.n(), 4);
    let out = run(&r, PlantKind::Mujoco).unwrap();
    assert!(out.abort.is_none(), "{:?}", out.abort);
    let x0 = Vector2::from(r.scenario.controller.x0);
    let x = out.log.column("x").unwrap();
    let y = out.log.column("y").unwrap();
    let drift = x
        .iter()
        .zip(&y)
        .map(|(a, b)| (Vector2::new(*a, *b) - x0).norm())
        .fold(0.0, f64::max);
    let moved = (1..=4)
        .map(|i| {
            out.log
                .column(&format!("q{i}"))
                .unwrap()
                .iter()
                .map(|q| (q - r.q0[i - 1]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    let back = (1..=4)
        .map(|i| (out.log.column(&format!("q{i}")).unwrap().last().unwrap() - r.q0[i - 1]).abs())
        .fold(0.0, f64::max);
    println!(
        "planar4: tip drift {drift:.3e} m, joints moved {moved:.4} rad, posture error at the end {back:.2e} rad"
    );
    // The same bars as planar3's elbow push: measured 1.3e-7 m, 0.136 rad, 3e-6 rad.
    assert!(drift < 1e-3 && moved > 0.01 && back < 1e-3);
}

#[test]
fn momentum_observer_converges_to_the_applied_external_torque() {
    let (mut s, p) = paper(4.0);
    s.measurement = Measurement::Observer { gain: 50.0 };
    let r = resolve(s, &p);
    let out = run(&r, PlantKind::Mujoco).unwrap();
    assert!(out.abort.is_none(), "{:?}", out.abort);
    let t = out.log.column("t").unwrap();
    let from = t.iter().position(|&x| x >= 1.0).unwrap();
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for i in 1..=3 {
        let truth = out.log.column(&format!("taue{i}")).unwrap();
        let est = out.log.column(&format!("tauem{i}")).unwrap();
        for k in from..t.len() {
            worst = worst.max((est[k] - truth[k]).abs());
            scale = scale.max(truth[k].abs());
        }
    }
    println!(
        "observer (K_O = 50/s): max |τ̂e − τe| after 1 s = {worst:.3e} N m (|τe| up to {scale:.1} N m)"
    );
    // Matched model (Table I vs planar3, 2e-6 kg apart): after 50 time constants the estimate
    // stays within 2e-4 of the torque scale (measured 7.0e-3 N m against |τe| up to 36 N m: the
    // residual lag of a first-order filter on a torque that changes as the arm moves).
    assert!(worst < 1e-3 * scale, "{worst} vs {scale}");
    let x0 = Vector2::from(r.scenario.controller.x0);
    let d = last_tip(&out) - x0;
    assert!((d - Vector2::new(0.1, 0.05)).norm() < 1e-3, "{d:?}");
}

fn sweep_req(
    scenario: PathBuf,
    vary: &[&str],
    out: PathBuf,
    threads: usize,
    shard: Option<Shard>,
) -> SweepRequest {
    SweepRequest {
        threads: Some(threads),
        shard,
        ..crate::sweep_request(scenario, vary, out)
    }
}

#[test]
fn sweeps_are_identical_across_thread_counts_and_shards_merge_to_the_whole() {
    let dir = temp_path("mismatch", "threads");
    let (mut s, _) = paper(1.0);
    let sc = write_scenario(&dir, "short.json", &mut s);
    let vary = ["payload=0:1:3", "kq=50:100:2"];
    let a = sweep::run_sweep(&sweep_req(sc.clone(), &vary, dir.join("t1"), 1, None)).unwrap();
    let b = sweep::run_sweep(&sweep_req(sc.clone(), &vary, dir.join("t2"), 2, None)).unwrap();
    assert_eq!(a.rows.len(), 6);
    assert_eq!(a.rows, b.rows);
    let csv1 = std::fs::read(dir.join("t1/sweep.csv")).unwrap();
    assert_eq!(csv1, std::fs::read(dir.join("t2/sweep.csv")).unwrap());
    for k in 1..=2 {
        sweep::run_sweep(&sweep_req(
            sc.clone(),
            &vary,
            dir.join(format!("s{k}")),
            1,
            Some(Shard { k, n: 2 }),
        ))
        .unwrap();
    }
    let m = sweep::merge(&[dir.join("s1"), dir.join("s2")], &dir.join("merged")).unwrap();
    assert_eq!(m.rows, a.rows);
    assert_eq!(csv1, std::fs::read(dir.join("merged/sweep.csv")).unwrap());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_diverging_case_is_a_row_marked_diverged_and_the_rest_completes() {
    let dir = temp_path("mismatch", "diverge");
    let (mut s, _) = paper(2.0);
    let sc = write_scenario(&dir, "short.json", &mut s);
    // Gd = 0.1 N/m is the paper's literal stiffness: the target leaves the workspace.
    let o = sweep::run_sweep(&sweep_req(sc, &["gd=0.1:200:3"], dir.join("o"), 2, None)).unwrap();
    let status: Vec<&str> = o.rows.iter().map(|r| r.status.as_str()).collect();
    println!("{status:?}: {:?}", o.rows[0].reason);
    assert_eq!(status, ["diverged", "ok", "ok"]);
    assert!(o.rows[0].reason.as_deref().unwrap().contains("workspace"));
    assert!(o.rows[0].diverged_at.unwrap() < 2.0);
    let report = std::fs::read_to_string(dir.join("o/report.md")).unwrap();
    assert!(report.contains("**unstable**: 1"), "{report}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Width and height of a PNG, from its IHDR chunk.
fn png_size(path: &std::path::Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    let be = |i: usize| u32::from_be_bytes(b[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

#[test]
fn a_third_parameter_is_drawn_as_facets_not_a_silent_slice() {
    let dir = temp_path("mismatch", "facets");
    let (mut s, _) = paper(1.0);
    let sc = write_scenario(&dir, "short.json", &mut s);
    let vary = ["payload=0:1:2", "kq=50:100:2", "delay=0,5,10"];
    sweep::run_sweep(&sweep_req(sc, &vary, dir.join("o"), 2, None)).unwrap();
    // Three delays: three 560 × 440 px panels in 2 columns × 2 rows, beside a 270 px colour
    // bar (io::figures::heatmap's layout). A single slice would be the 1200 px one-panel map.
    let (w, h) = png_size(&dir.join("o/sweep.png"));
    assert_eq!(w, 2 * 560 + 270, "{w} × {h}");
    assert!(h > 2 * 440, "{w} × {h}");
    // Two numeric parameters alone: one panel.
    sweep::run_sweep(&sweep_req(
        dir.join("short.json"),
        &vary[..2],
        dir.join("two"),
        2,
        None,
    ))
    .unwrap();
    assert_eq!(png_size(&dir.join("two/sweep.png")).0, 1200);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn resume_skips_finished_cases_and_gives_the_same_table() {
    let dir = temp_path("mismatch", "resume");
    let (mut s, _) = paper(1.0);
    let sc = write_scenario(&dir, "short.json", &mut s);
    let vary = ["payload=0:1:4"];
    let full = sweep::run_sweep(&sweep_req(sc.clone(), &vary, dir.join("full"), 2, None)).unwrap();
    // Simulate an interruption: keep two finished rows and half of a third line.
    let part = dir.join("part");
    sweep::run_sweep(&sweep_req(sc.clone(), &vary, part.clone(), 2, None)).unwrap();
    let text = std::fs::read_to_string(part.join("cases.jsonl")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    std::fs::write(
        part.join("cases.jsonl"),
        format!(
            "{}\n{}\n{}",
            lines[0],
            lines[1],
            &lines[2][..lines[2].len() / 2]
        ),
    )
    .unwrap();
    let mut req = sweep_req(sc, &vary, part.clone(), 2, None);
    req.resume = true;
    let resumed = sweep::run_sweep(&req).unwrap();
    assert_eq!(resumed.resumed, 2);
    assert_eq!(resumed.rows, full.rows);
    assert_eq!(
        std::fs::read(part.join("sweep.csv")).unwrap(),
        std::fs::read(dir.join("full/sweep.csv")).unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_sweep_arguments_are_clear() {
    let e = "stiffness=0:1:3".parse::<Vary>().unwrap_err().to_string();
    assert!(
        e.contains("unknown parameter 'stiffness'") && e.contains("payload"),
        "{e}"
    );
    let e = "payload=0:1:0".parse::<Vary>().unwrap_err().to_string();
    assert!(e.contains("empty range"), "{e}");
    let e = "payload=1:0:3".parse::<Vary>().unwrap_err().to_string();
    assert!(e.contains("empty range"), "{e}");
    let e = "payload=0-1-3".parse::<Vary>().unwrap_err().to_string();
    assert!(e.contains("NAME=LO:HI:N"), "{e}");
    let e = "delay=-1:2:4".parse::<Vary>().unwrap_err().to_string();
    assert!(e.contains("delay") && e.contains(">= 0"), "{e}");
    let e = "3/2".parse::<Shard>().unwrap_err().to_string();
    assert!(e.contains("out of range") && e.contains("3/2"), "{e}");
    let e = "0/2".parse::<Shard>().unwrap_err().to_string();
    assert!(e.contains("out of range"), "{e}");
}

#[test]
fn negative_delay_in_a_scenario_names_the_field() {
    let p = root().join("scenarios/paper.json");
    let mut v = read_json(&p);
    v["delay_ticks"] = (-1).into();
    let e = Scenario::from_json(&v.to_string(), &p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("delay_ticks") && e.contains("-1"), "{e}");
}

#[test]
fn a_plant_with_other_joint_count_than_the_controller_model_is_refused() {
    let (mut s, p) = paper(1.0);
    s.plant.model = "../models/planar4.xml".to_string();
    let e = s.resolve(&p, None).unwrap_err().to_string();
    assert!(
        e.contains("controller_model") && e.contains("3 joints") && e.contains("has 4"),
        "{e}"
    );
}

#[test]
fn delay_and_torque_limits_act_on_the_applied_torque() {
    let (mut s, p) = paper(1.0);
    s.delay_ticks = 3;
    s.torque_limit = Some(vec![500.0]);
    let out = run(&resolve(s, &p), PlantKind::Mujoco).unwrap();
    let tau = out.log.column("tau1").unwrap();
    let app = out.log.column("tauapp1").unwrap();
    for k in 3..tau.len() {
        assert_eq!(app[k], tau[k - 3].clamp(-500.0, 500.0), "tick {k}");
    }
    assert!(app.iter().all(|v| v.abs() <= 500.0));
    assert!(
        tau.iter().any(|v| v.abs() > 500.0),
        "the limit is active in this run"
    );
}

#[test]
fn a_single_torque_limit_saturates_every_joint_and_the_summary_says_so() {
    // `"torque_limit": 300` (one number, as the README writes it) limits every joint; the
    // paper run commands up to 1867 N m on joint 1, so the limit is active.
    let p = root().join("scenarios/paper.json");
    let mut v = read_json(&p);
    v["duration"] = serde_json::json!(1.0);
    v["torque_limit"] = serde_json::json!(300);
    let s = Scenario::from_json(&serde_json::to_string(&v).unwrap(), &p).unwrap();
    assert_eq!(s.torque_limit, Some(vec![300.0]));
    let r = resolve(s, &p);
    assert_eq!(r.torque_limit, Some(vec![300.0; 3]));
    let out = run(&r, PlantKind::Mujoco).unwrap();
    let summary = cosim::io::report::summarize(&r, &out, PlantKind::Mujoco).unwrap();
    let m = &summary.metrics;
    println!(
        "torque_limit 300: peak commanded {:?}, applied {:?}, saturated {:?}, abort {:?}",
        m.peak_tau, m.peak_tau_applied, m.saturated_fraction, out.abort
    );
    assert!(m.peak_tau_applied.iter().all(|&v| v <= 300.0));
    assert!(m.peak_tau[0] > 300.0, "the limit is active");
    // The fraction counts the ticks the clamp acted on, recounted here from the log.
    let app = out.log.column("tauapp1").unwrap();
    let clipped = app.iter().filter(|v| v.abs() >= 300.0).count();
    let fraction = m.saturated_fraction.as_ref().expect("a limit is set");
    assert_eq!(fraction[0], clipped as f64 / app.len() as f64);
    assert!(clipped > 0);
}

#[test]
fn what_the_controller_saw_is_logged_beside_the_truth() {
    // Noise on q and q̇ and a tip force sensor with a 10 Hz low-pass: the log must carry the
    // measured q, q̇ (truth + noise), the raw sensor reading and its low-passed value.
    let p = root().join("scenarios/wall.json");
    let mut s = Scenario::from_file(&p).unwrap();
    s.duration = 0.5;
    s.noise.q = 1e-4;
    s.noise.qd = 1e-3;
    s.noise.force = 0.5;
    let r = resolve(s, &p);
    let out = run(&r, PlantKind::Mujoco).unwrap();
    let col = |c: &str| out.log.column(c).unwrap();
    let dq: Vec<f64> = col("qm1")
        .iter()
        .zip(col("q1"))
        .map(|(m, t)| m - t)
        .collect();
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    // 501 samples of N(0, 1e-4): the sample RMS is within ±10 % of σ at ~3.5 sigma.
    assert!((rms(&dq) / 1e-4 - 1.0).abs() < 0.1, "{}", rms(&dq));
    let dqd: Vec<f64> = col("qdm2")
        .iter()
        .zip(col("qd2"))
        .map(|(m, t)| m - t)
        .collect();
    assert!((rms(&dqd) / 1e-3 - 1.0).abs() < 0.1, "{}", rms(&dqd));
    // The low-pass is fm = fm_prev + α (fraw − fm_prev), α = 1 − e^{−2π·10 Hz·1 ms}, from the
    // logged columns alone (to round-off of one update, values ~10 N).
    let (raw, low) = (col("fraw_x"), col("fm_x"));
    let alpha = 1.0 - (-2.0 * std::f64::consts::PI * 10.0 * 1e-3f64).exp();
    for k in 1..raw.len() {
        let predicted = low[k - 1] + (raw[k] - low[k - 1]) * alpha;
        assert!((low[k] - predicted).abs() < 1e-12, "tick {k}");
    }
    // The raw reading is noisier than its low-passed value.
    let steps = |v: &[f64]| rms(&v.windows(2).map(|w| w[1] - w[0]).collect::<Vec<_>>());
    assert!(steps(&raw) > 5.0 * steps(&low));
    // With filter_force "tip" the ξ-filter is fed the measured tip force.
    assert_eq!(col("ffilt_x"), low);
}

#[test]
fn wall_contact_settles_at_the_force_balance_of_the_target_impedance() {
    let p = root().join("scenarios/wall.json");
    let r = Scenario::from_file(&p).unwrap().resolve(&p, None).unwrap();
    let out = run(&r, PlantKind::Mujoco).unwrap();
    assert!(out.abort.is_none(), "{:?}", out.abort);
    let x = *out.log.column("x").unwrap().last().unwrap();
    let fx = *out.log.column("ffilt_x").unwrap().last().unwrap();
    let fy = *out.log.column("ffilt_y").unwrap().last().unwrap();
    let x0 = r.scenario.controller.x0[0];
    // The wall's contact plane for the tip is x = 0.45 m (models/planar3_wall.xml); the target
    // impedance then balances Gd (x − x0) = f with f the sensed contact force.
    let predicted = 200.0 * (x - x0);
    println!(
        "wall: tip x = {x:.6} m, sensed force [{fx:.4}, {fy:.4}] N, Gd (x − x0) = {predicted:.4} N"
    );
    // Tip at the wall within the contact's penetration (~1e-5 m for 10 N, the model's header).
    assert!((x - 0.45).abs() < 1e-4, "{x}");
    // Force balance to 0.1 %: measured 2e-4 N of 10 N (the low-pass has settled).
    assert!(
        (fx - predicted).abs() < 1e-3 * predicted.abs(),
        "{fx} vs {predicted}"
    );
    assert!((fx + 10.0).abs() < 0.05, "{fx}");

    // The true contact force is logged as MuJoCo's sensor measures it (before the low-pass),
    // and the ideal response x_imp is driven by it: once settled, e = x − x_imp is the ideal
    // filter's own lag behind a force that no longer changes, and the summary's steady state is
    // measured against Gd⁻¹ f with f the force acting.
    let fs = *out.log.column("fs_x").unwrap().last().unwrap();
    assert!((fs - fx).abs() < 1e-3 * fx.abs(), "{fs} vs filtered {fx}");
    let ex = out.log.column("e_x").unwrap();
    let late = ex[ex.len() - 1000..]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    // Measured 2.8e-9 m over the last second (x_imp − x settles with the contact's 1e-6 m/N compliance
    // and the 10 Hz low-pass; before, e was the whole 5 cm the wall stops the tip short by).
    println!("wall: max |e_x| over the last second {late:.3e} m");
    assert!(late < 1e-5, "{late}");
    let s = cosim::io::report::summarize(&r, &out, PlantKind::Mujoco).unwrap();
    let ss = s.metrics.steady_state.unwrap();
    assert_eq!(ss.force_source, "sensor");
    // Measured 2.8e-5 (it was 5.0e-2 against the zero applied force).
    assert!(ss.relative_error < 1e-3, "{}", ss.relative_error);
}
