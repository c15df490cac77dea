//! The paper's controller in the co-simulation loop: closed-loop properties of Section III
//! measured on MuJoCo (and on the analytic plant), with the scenarios shipped in scenarios/.

use std::path::PathBuf;

use nalgebra::{Matrix2, Vector2, Vector3};

use cosim::cosim::{PlantKind, RunOutput, run};
use cosim::model::{ChainParams, PlanarChain};
use cosim::runner::resolve_all;
use cosim::scenario::{Resolved, Scenario};

use crate::common::{read_json, root};

fn scenario_path(name: &str) -> PathBuf {
    root().join("scenarios").join(name)
}

fn resolve(name: &str) -> Resolved {
    let p = scenario_path(name);
    Scenario::from_file(&p).unwrap().resolve(&p, None).unwrap()
}

fn col(out: &RunOutput, name: &str) -> Vec<f64> {
    out.log
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

fn pairs(out: &RunOutput, a: &str, b: &str) -> Vec<Vector2<f64>> {
    col(out, a)
        .into_iter()
        .zip(col(out, b))
        .map(|(x, y)| Vector2::new(x, y))
        .collect()
}

fn index_at(out: &RunOutput, t: f64) -> usize {
    col(out, "t")
        .iter()
        .position(|&ti| ti >= t - 1e-12)
        .unwrap()
}

#[test]
fn paper_scenario_follows_the_ideal_impedance() {
    let r = resolve("paper.json");
    let out = run(&r, PlantKind::Mujoco).unwrap();
    assert!(out.abort.is_none(), "{:?}", out.abort);
    let e = pairs(&out, "e_x", "e_y");
    let w = pairs(&out, "w_x", "w_y");
    let after = index_at(&out, 1.0);
    let max_e = e[after..].iter().map(|v| v.norm()).fold(0.0, f64::max);
    let max_e_all = e.iter().map(|v| v.norm()).fold(0.0, f64::max);
    println!("max |x - x_imp|: {max_e_all:.3e} m overall, {max_e:.3e} m after 1 s");
    // Required: |x − x_imp| < 1e-3 m after the transient. Measured 8.0e-5 m after 1 s: the
    // residue of the O(dt) sampling lag at the force ramp (docs/equations.md), decaying as (23).
    assert!(max_e < 1e-3, "{max_e}");
    // The transient itself stays at the sampling level (~1.4 mm at 1 ms, docs/equations.md §6.1).
    assert!(max_e_all < 3e-3, "{max_e_all}");
    // w decays towards 0: measured 1.4e-2 N after 1 s and 3.6e-7 N at the end.
    let w_late = w[index_at(&out, 10.0)..]
        .iter()
        .map(|v| v.norm())
        .fold(0.0, f64::max);
    let w_1s = w[after].norm();
    println!("|w|: {w_1s:.3e} N at 1 s, max {w_late:.3e} N after 10 s");
    assert!(w_late < 1e-5 && w_late < 1e-3 * w_1s, "{w_late} vs {w_1s}");
}

/// (23): Mx ż = −(Kp_ctrl + Cx) z. After the force has settled the arm is nearly at rest
/// (Cx ∝ q̇ → 0), so z(t2) = exp(−Mx⁻¹ Kp_ctrl (t2 − t1)) z(t1) with Mx of the controller's model.
#[test]
fn residual_z_decays_as_equation_23_predicts() {
    let r = resolve("paper.json");
    let out = run(&r, PlantKind::Mujoco).unwrap();
    let z = pairs(&out, "z_x", "z_y");
    let (t1, t2) = (0.5, 1.5);
    let (i1, i2) = (index_at(&out, t1), index_at(&out, t2));
    let q = Vector3::new(
        col(&out, "q1")[i1],
        col(&out, "q2")[i1],
        col(&out, "q3")[i1],
    );
    let chain = PlanarChain::<3>::new(&ChainParams::table1()).unwrap();
    let m = chain.mass_matrix(&q);
    let j = chain.jacobian(&q);
    let mx_inv = j * m.try_inverse().unwrap() * j.transpose();
    let a = -(mx_inv * Matrix2::identity() * 100.0) * (t2 - t1);
    let predicted = a.exp() * z[i1];
    let rel = (z[i2] - predicted).norm() / predicted.norm();
    println!(
        "z({t1}) = {:.3e}, z({t2}) = {:.3e} measured, {:.3e} predicted; relative gap {rel:.3}",
        z[i1].norm(),
        z[i2].norm(),
        predicted.norm()
    );
    // The decay spans a factor ~20; the residual 10 % comes from the configuration change over
    // the window (Mx is taken at t1) and the remaining Cx z term: measured 1.6 %.
    assert!(rel < 0.1, "{rel}");
    assert!(z[i2].norm() < 0.2 * z[i1].norm());
}

#[test]
fn steady_state_displacement_equals_gd_inverse_f_at_every_force_level() {
    let runs = resolve_all(&scenario_path("force-levels.json"), None).unwrap();
    assert!(runs.len() >= 3);
    for (label, r) in &runs {
        let out = run(r, PlantKind::Mujoco).unwrap();
        assert!(out.abort.is_none(), "{label:?}: {:?}", out.abort);
        let f = r.forces[0].spec.profile.final_value().unwrap();
        let predicted = f / 200.0;
        let x = pairs(&out, "x", "y");
        let measured = x.last().unwrap() - Vector2::from(r.scenario.controller.x0);
        let rel = (measured - predicted).norm() / predicted.norm();
        println!(
            "{label:?}: measured {measured:?} vs Gd⁻¹f {predicted:?}: relative error {rel:.2e}"
        );
        // Required: 1 %. Measured 1.0e-11 to 1.8e-10: the matched model is the plant exactly
        // (planar3's markers have zero mass; 1.6e-8 when they weighed 1e-6 kg); what is left
        // is the transient at 12 s.
        assert!(rel < 0.01, "{rel}");
    }
}

#[test]
fn elbow_push_moves_the_null_space_not_the_tip_and_the_posture_returns() {
    let r = resolve("elbow-push.json");
    let out = run(&r, PlantKind::Mujoco).unwrap();
    assert!(out.abort.is_none(), "{:?}", out.abort);
    let x = pairs(&out, "x", "y");
    let x0 = Vector2::from(r.scenario.controller.x0);
    let tip_drift = x.iter().map(|v| (v - x0).norm()).fold(0.0, f64::max);
    let q0 = Vector3::from_column_slice(&r.q0);
    let qs: Vec<Vector3<f64>> = (0..out.log.len())
        .map(|i| Vector3::new(col(&out, "q1")[i], col(&out, "q2")[i], col(&out, "q3")[i]))
        .collect();
    let during = qs[..index_at(&out, 3.0)]
        .iter()
        .map(|q| (q - q0).amax())
        .fold(0.0, f64::max);
    let after = (qs.last().unwrap() - q0).amax();
    println!(
        "tip drift {tip_drift:.3e} m; joint motion during the push {during:.4} rad; |q − q*| at the end {after:.2e} rad"
    );
    // Required: joints move visibly, the tip < 1e-3 m (measured ~1e-7 m), and q returns to
    // q* (measured 6.5e-6 rad 11 s after release with Kq = 100 I, Kv = 344).
    assert!(during > 0.01, "{during}");
    assert!(tip_drift < 1e-3, "{tip_drift}");
    assert!(after < 1e-3, "{after}");
}

#[test]
fn mujoco_and_analytic_plants_agree() {
    let r = resolve("paper.json");
    let a = run(&r, PlantKind::Mujoco).unwrap();
    let b = run(&r, PlantKind::Analytic).unwrap();
    let xa = pairs(&a, "x", "y");
    let xb = pairs(&b, "x", "y");
    let gap = xa
        .iter()
        .zip(&xb)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max);
    println!("max tip gap MuJoCo vs analytic plant over 12 s: {gap:.3e} m");
    // Both are RK4 at 1 ms of the same chain under the same ZOH torques, so they differ by
    // round-off grown through the closed loop: measured 1.1e-15 m. 1e-9 m would still flag any
    // modelling difference. (tests/plant/plant_paths.rs does the same with Euler and without markers.)
    assert!(gap < 1e-9, "{gap}");
}

#[test]
fn literal_paper_parameters_stop_when_the_target_leaves_the_workspace() {
    let r = resolve("paper-literal.json");
    let out = run(&r, PlantKind::Mujoco).unwrap();
    let a = out.abort.expect("the literal run must stop");
    println!("stopped at t = {} s: {}", a.time, a.reason);
    assert!(a.reason.contains("left the workspace"), "{}", a.reason);
    // docs/equations.md: the target trajectory leaves the workspace at t ≈ 0.89 s.
    assert!((a.time - 0.89).abs() < 0.02, "{}", a.time);
    assert!(out.log.rows().all(|row| row.iter().all(|v| v.is_finite())));
}

fn scenario_error(edit: impl Fn(&mut serde_json::Value)) -> String {
    let p = scenario_path("paper.json");
    let mut v = read_json(&p);
    edit(&mut v);
    let text = serde_json::to_string(&v).unwrap();
    let result = Scenario::from_json(&text, &p).and_then(|s| s.resolve(&p, None));
    match result {
        Ok(r) => match run(&r, PlantKind::Mujoco) {
            Ok(out) => panic!("expected an error, the run gave abort {:?}", out.abort),
            Err(e) => e.to_string(),
        },
        Err(e) => e.to_string(),
    }
}

#[test]
fn underdamped_impedance_is_rejected_saying_why() {
    let e = scenario_error(|v| v["controller"]["target"]["cd"] = 1.0.into());
    println!("{e}");
    assert!(
        e.contains("paper.json") && e.contains("under-damped"),
        "{e}"
    );
}

#[test]
fn singular_start_is_rejected_with_the_condition_number() {
    let e = scenario_error(|v| {
        v["initial"] = serde_json::json!({"q": [0.0, 0.0, 0.0]});
        v["controller"]["x0"] = serde_json::json!([3.5, 0.0]);
    });
    println!("{e}");
    assert!(
        e.contains("paper.json") && e.to_lowercase().contains("singular"),
        "{e}"
    );
}

#[test]
fn malformed_and_unknown_fields_are_named() {
    let p = scenario_path("paper.json");
    let e = Scenario::from_json("{ \"plant\": ", &p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("paper.json") && e.contains("EOF"), "{e}");
    let e = scenario_error(|v| v["controller"]["kp"] = 1.0.into());
    assert!(
        e.contains("controller.kp: unknown field") && e.contains("paper reads"),
        "{e}"
    );
    let e = scenario_error(|v| v["duration"] = "long".into());
    assert!(e.contains("duration") && e.contains("invalid type"), "{e}");
}

#[test]
fn negative_period_and_non_multiple_period_are_rejected() {
    let e = scenario_error(|v| v["physics_dt"] = (-0.001).into());
    assert!(e.contains("physics_dt") && e.contains("> 0"), "{e}");
    let e = scenario_error(|v| v["control_period"] = 0.0025.into());
    assert!(
        e.contains("control_period") && e.contains("whole multiple"),
        "{e}"
    );
}

#[test]
fn controller_model_with_other_joint_count_is_rejected() {
    let dir = std::env::temp_dir().join(format!("cosim-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut p = ChainParams::table1();
    p.links.push(p.links[2].clone());
    let file = dir.join("four.json");
    std::fs::write(&file, serde_json::to_string(&p).unwrap()).unwrap();
    let e = scenario_error(|v| v["controller_model"] = file.display().to_string().into());
    assert!(
        e.contains("controller_model") && e.contains("4 joints") && e.contains("has 3"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn control_period_as_a_multiple_of_the_physics_step_still_converges() {
    let p = scenario_path("paper.json");
    let mut s = Scenario::from_file(&p).unwrap();
    s.control_period = Some(0.002);
    let r = s.resolve(&p, None).unwrap();
    assert_eq!(r.control_every, 2);
    let out = run(&r, PlantKind::Mujoco).unwrap();
    assert!(out.abort.is_none());
    let x = pairs(&out, "x", "y");
    let d = x.last().unwrap() - Vector2::from(r.scenario.controller.x0);
    assert!(
        (d - Vector2::new(0.1, 0.05)).norm() < 1e-3 * 0.1118,
        "{d:?}"
    );
}

fn resolve_edited(edit: impl Fn(&mut serde_json::Value)) -> Resolved {
    let p = scenario_path("paper.json");
    let mut v = read_json(&p);
    edit(&mut v);
    let text = serde_json::to_string(&v).unwrap();
    Scenario::from_json(&text, &p)
        .unwrap()
        .resolve(&p, None)
        .unwrap()
}

#[test]
fn the_observer_sees_nothing_at_the_first_tick() {
    // The force ramps in from 0, so at t = 0 nothing acts on the arm and an observer that starts
    // from r(0) = 0 must give the torque of exact measurement: the gravity torque, bit for bit
    // (the same law on the same inputs). Before the fix its first update integrated a period
    // [−dt, 0] that never happened and commanded [1599, 9, 529] N m.
    let short = |kind: &'static str| {
        resolve_edited(move |v| {
            v["duration"] = serde_json::json!(0.01);
            if kind == "observer" {
                v["measurement"] = serde_json::json!({"kind": "observer", "gain": 50});
            }
        })
    };
    let exact = run(&short("exact"), PlantKind::Mujoco).unwrap();
    let observed = run(&short("observer"), PlantKind::Mujoco).unwrap();
    let first = |o: &RunOutput| -> Vec<f64> {
        ["tau1", "tau2", "tau3"]
            .iter()
            .map(|c| col(o, c)[0])
            .collect()
    };
    let (a, b) = (first(&exact), first(&observed));
    println!("first torque: exact {a:?}, observer {b:?}");
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() <= 1e-6, "{a:?} vs {b:?}");
    }
    // And it is the gravity torque of Table I at q0 (docs/equations.md: [63, −60, 7] N m).
    assert!(
        (a[0] - 62.88).abs() < 0.01 && (a[1] + 59.91).abs() < 0.01,
        "{a:?}"
    );
}

#[test]
fn every_metric_and_every_column_carries_its_unit() {
    let r = resolve_edited(|v| {
        v["duration"] = serde_json::json!(0.2);
        v["torque_limit"] = serde_json::json!(5000);
    });
    let out = run(&r, PlantKind::Mujoco).unwrap();
    let s = cosim::io::report::summarize(&r, &out, PlantKind::Mujoco).unwrap();
    let json = serde_json::to_value(&s).unwrap();
    let units = json["metric_units"].as_object().unwrap();
    for (k, v) in json["metrics"].as_object().unwrap() {
        if let Some(inner) = v.as_object() {
            for k2 in inner.keys() {
                assert!(
                    units.contains_key(&format!("{k}.{k2}")),
                    "no unit for {k}.{k2}"
                );
            }
        } else {
            assert!(units.contains_key(k), "no unit for metric {k}");
        }
    }
    let names: Vec<String> = s.columns.iter().map(|c| c.name.clone()).collect();
    assert_eq!(names, out.log.layout().column_names());
    assert!(
        s.columns
            .iter()
            .all(|c| !c.unit.is_empty() && !c.description.is_empty())
    );
    let x = s.columns.iter().find(|c| c.name == "x").unwrap();
    assert_eq!(x.unit, "m");
}
