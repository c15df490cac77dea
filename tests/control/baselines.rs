//! The baseline controllers on planar3: each impedance law reaches the target's static
//! displacement Gd⁻¹ f, and each sags under an unmeasured payload by what its equations predict
//! and under a push on the elbow (docs/controllers.md derives every prediction).

use nalgebra::{Matrix2, Vector2};

use cosim::cosim::{PlantKind, run};
use cosim::fixtures::table1;
use cosim::model::VecN;
use cosim::scenario::{Resolved, Scenario};

use crate::common::{self, last_q, last_tip, paper_with};

const F: Vector2<f64> = Vector2::new(20.0, 10.0);

/// Gd⁻¹ f of paper.json (Gd = 200 I), m.
fn target_displacement() -> Vector2<f64> {
    F / 200.0
}

#[test]
fn impedance_baselines_settle_at_the_targets_displacement() {
    // jt-impedance keeps the arm's own inertia (Λ ≈ 25-33 kg): with Cd = 10 N s/m its task loop
    // has ζ ≈ 0.07 and decays as e^{-Cd t / (2Λ)}, e^{-9} after 60 s; osc-impedance realises
    // Md = 0.1 kg and settles in 0.2 s.
    for (kind, duration) in [("osc-impedance", 12.0), ("jt-impedance", 60.0)] {
        let r = paper_with(kind, duration, 0.0);
        let out = run(&r, PlantKind::Mujoco).unwrap();
        assert!(out.abort.is_none(), "{kind:?}: {:?}", out.abort);
        let moved = last_tip(&out) - Vector2::from(r.scenario.controller.x0);
        let rel = (moved - target_displacement()).norm() / target_displacement().norm();
        println!("{}: relative error {rel:.3e}", kind);
        // The required bar is 1 %. Measured: osc 1.4e-11 (the settle after 60 s; the plant is
        // Table I exactly, its markers have zero mass), jt 1.8e-5 (the residue of its ringing).
        assert!(rel < 1e-2, "{kind:?}: {rel}");
    }
}

#[test]
fn an_unmeasured_payload_sags_each_law_by_its_prediction() {
    let payload = 1.0;
    let d = Vector2::new(0.0, -9.81 * payload);
    let x0 = Vector2::new(0.4, 2.0);
    // jt-impedance measures no force: at rest Gd γ = f + d, so the payload sags Gd⁻¹ d = m g/Gd
    // = 49.05 mm.
    let jt = run(
        &paper_with("jt-impedance", 60.0, payload),
        PlantKind::Mujoco,
    )
    .unwrap();
    let sag = last_tip(&jt) - x0 - target_displacement();
    println!("jt-impedance sag {sag:?} m, predicted {:?}", d / 200.0);
    // Residue of the ringing after 60 s (as above) and the 1 kg of unmodelled tip inertia:
    // measured 8e-6 m of 49 mm.
    assert!((sag - d / 200.0).norm() < 1e-4, "{sag}");

    // osc-impedance feeds back the measured tip force, which does not contain d: at rest
    // Λ Md⁻¹ (f − Gd γ) = −d, so γ = Gd⁻¹ (f + Md Λ⁻¹ d) with Λ the model's at the final pose.
    let osc = run(
        &paper_with("osc-impedance", 12.0, payload),
        PlantKind::Mujoco,
    )
    .unwrap();
    let q = last_q(&osc);
    let dynamics = table1().dynamics(&q, &VecN::zeros());
    let minv = dynamics.mass_matrix.try_inverse().unwrap();
    let j = dynamics.kin.jacobian;
    let lambda_inv: Matrix2<f64> = j * minv * j.transpose();
    let predicted = (Matrix2::identity() * 0.1 / 200.0) * lambda_inv * d;
    let sag = last_tip(&osc) - x0 - target_displacement();
    println!("osc-impedance sag {sag:?} m, predicted {predicted:?}");
    // The prediction is 0.19 mm; measured agreement 2.8e-11 m (the settle after 12 s), so 1 %
    // of the prediction is a bar that could fail.
    assert!(
        (sag - predicted).norm() < 1e-2 * predicted.norm(),
        "{sag} vs {predicted}"
    );
}

#[test]
fn pd_gravity_settles_where_its_joint_stiffness_balances_the_force() {
    let r = paper_with("pd-gravity", 12.0, 0.0);
    let out = run(&r, PlantKind::Mujoco).unwrap();
    assert!(out.abort.is_none(), "{:?}", out.abort);
    // paper.json starts at the IK posture of x0, so q_d = q0: Kp_j (q_d − q) = −Jᵀ f at rest,
    // with the default Kp_j = 2000 I.
    let q_d = VecN::<3>::from_column_slice(&r.q0);
    let q = last_q(&out);
    let j = table1().kinematics(&q, &VecN::zeros()).jacobian;
    let residual = (q_d - q) * 2000.0 + j.transpose() * F;
    println!(
        "pd-gravity equilibrium residual {:.3e} N m",
        residual.norm()
    );
    // Measured 1.4e-6 N m: the PD loop's settle (the plant's markers have zero mass, so no
    // gravity is left uncompensated; with the former 1e-6 kg markers up to 7e-5 N m was).
    assert!(residual.norm() < 1e-4, "{residual}");
    // Not an impedance: the tip does not move by Gd⁻¹ f.
    let moved = last_tip(&out) - Vector2::from(r.scenario.controller.x0);
    assert!((moved - target_displacement()).norm() > 0.1 * target_displacement().norm());
}

#[test]
fn every_kind_runs_paper_json_and_names_itself() {
    for kind in cosim::control::laws::names() {
        let r = paper_with(kind, 0.5, 0.0);
        let out = run(&r, PlantKind::Mujoco).unwrap();
        assert!(out.abort.is_none(), "{kind}: {:?}", out.abort);
        let json = serde_json::to_string(&r.scenario.controller.kind).unwrap();
        assert_eq!(json, format!("\"{kind}\""));
    }
}

/// The elbow-push scenario with `kind`, the 30 N push held from 1 s to the end of a 60 s run.
fn held_elbow_push(kind: &str) -> Resolved {
    let p = common::root().join("scenarios/elbow-push.json");
    let mut s = Scenario::from_file(&p).unwrap();
    s.controller.kind = kind.to_owned();
    s.duration = 60.0;
    s.forces[0].profile = cosim::forces::ForceProfile::OnOff {
        value: [30.0, 0.0],
        times: vec![1.0],
        rise: 0.05,
    };
    s.resolve(&p, None).unwrap()
}

#[test]
fn an_elbow_push_moves_the_tip_as_each_law_predicts_while_the_null_space_yields() {
    let push = Vector2::new(30.0, 0.0);
    for kind in ["osc-impedance", "jt-impedance"] {
        let r = held_elbow_push(kind);
        let out = run(&r, PlantKind::Mujoco).unwrap();
        assert!(out.abort.is_none(), "{kind:?}: {:?}", out.abort);
        let q = last_q(&out);
        // At rest J̄ᵀ of the balance Jᵀ F + Nᵀ P = −J_pᵀ f gives F = −f_eq, f_eq = J̄ᵀ J_pᵀ f
        // (J̄ᵀ Nᵀ = 0): the push's tip-equivalent, which neither law measures. jt: F = −Gd γ,
        // so γ = Gd⁻¹ f_eq; osc: γ = Gd⁻¹ Md Λ⁻¹ f_eq (docs/controllers.md).
        let chain = table1();
        let d = chain.dynamics(&q, &VecN::zeros());
        let minv = d.mass_matrix.try_inverse().unwrap();
        let j = d.kin.jacobian;
        let lambda_inv: Matrix2<f64> = j * minv * j.transpose();
        let lambda = lambda_inv.try_inverse().unwrap();
        let j_bar = minv * j.transpose() * lambda;
        let elbow = Vector2::from(chain.params().links[0].next);
        let jp = chain.point_jacobian(0, elbow, &q);
        let f_eq = j_bar.transpose() * jp.transpose() * push;
        let predicted = match kind {
            "jt-impedance" => f_eq / 200.0,
            _ => (Matrix2::identity() * 0.1 / 200.0) * lambda_inv * f_eq,
        };
        let moved = last_tip(&out) - Vector2::from(r.scenario.controller.x0);
        let q0 = VecN::<3>::from_column_slice(&r.q0);
        println!(
            "{}: tip moved {moved:?} m, predicted {predicted:?}; joints moved {:.4} rad",
            kind,
            (q - q0).amax()
        );
        // Measured agreement: jt 3.7e-5 m of 0.116 m, osc 8e-16 m of 0.39 mm (the ringing left
        // after 60 s); 1 % of the prediction is a bar either could fail.
        assert!(
            (moved - predicted).norm() < 1e-2 * predicted.norm(),
            "{kind:?}: {moved} vs {predicted}"
        );
        // Both yield in the null space (0.08 rad); only osc-impedance, whose inertia shaping
        // divides the unmeasured push by Λ Md⁻¹, also nearly holds the tip (0.39 mm).
        assert!((q - q0).amax() > 0.05, "{kind:?}");
        if kind == "osc-impedance" {
            assert!(moved.norm() < 1e-3, "{moved}");
        }
    }
}

#[test]
fn a_sweep_compares_controllers_as_a_categorical_parameter() {
    use cosim::study::sweep::{self, SweepRequest, Vary};
    let dir = std::env::temp_dir().join(format!("cosim-sweep-kinds-{}", std::process::id()));
    // paper.json, 60 s (jt-impedance rings for tens of seconds), no analysis probes.
    let (mut s, _) = common::paper(60.0);
    let sc = common::write_scenario(&dir, "long.json", &mut s);
    let req = SweepRequest {
        scenario: sc,
        vary: ["controller=paper,jt-impedance", "payload=0,1"]
            .iter()
            .map(|v| v.parse::<Vary>().unwrap())
            .collect(),
        sampling: None,
        criteria: None,
        threads: Some(2),
        shard: None,
        out: dir.join("out"),
        resume: false,
        tolerance: Some(1e-3),
        controller: None,
        probes: None,
    };
    let o = sweep::run_sweep(&req).unwrap();
    assert_eq!(o.rows.len(), 4);
    let csv = std::fs::read_to_string(dir.join("out/sweep.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(header[..4], ["case", "controller", "payload", "status"]);
    let at = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (err_col, pred_col) = (at("steady_state_error_m"), at("predicted_error_m"));
    let cell = |kind: &str, payload: &str, col: usize| -> f64 {
        let row = csv
            .lines()
            .find(|l| l.split(',').nth(1) == Some(kind) && l.split(',').nth(2) == Some(payload))
            .unwrap_or_else(|| panic!("no row {kind} {payload} in {csv}"));
        row.split(',').nth(col).unwrap().parse().unwrap()
    };
    let err = |kind: &str, payload: &str| cell(kind, payload, err_col);
    // The payload sags each law as predicted: m g/(Kp_ctrl Υ) = 1.356 mm, m g/Gd = 49.05 mm,
    // and the table's own prediction is the right one for each law.
    let (paper, jt) = (err("paper", "1"), err("jt-impedance", "1"));
    let (paper_p, jt_p) = (
        cell("paper", "1", pred_col),
        cell("jt-impedance", "1", pred_col),
    );
    assert!((paper_p - 1.3557e-3).abs() < 1e-3 * 1.3557e-3, "{paper_p}");
    assert!((jt_p - 4.905e-2).abs() < 1e-3 * 4.905e-2, "{jt_p}");
    println!("steady-state error with 1 kg: paper {paper:.4e} m, jt-impedance {jt:.4e} m");
    assert!((paper - 1.3557e-3).abs() < 1e-2 * 1.3557e-3, "{paper}");
    assert!((jt - 4.905e-2).abs() < 1e-2 * 4.905e-2, "{jt}");
    assert!(std::fs::metadata(dir.join("out/sweep.png")).unwrap().len() > 0);
    assert!(
        std::fs::read_to_string(dir.join("out/report.md"))
            .unwrap()
            .contains("jt-impedance")
    );
    // Lists and names are checked like ranges.
    let e = "controller=paper,lqr"
        .parse::<Vary>()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("unknown controller 'lqr'") && e.contains("osc-impedance"),
        "{e}"
    );
    let e = "payload=0,1,1".parse::<Vary>().unwrap_err().to_string();
    assert!(e.contains("listed twice"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn run_compares_several_controllers_side_by_side() {
    let root = common::root();
    let dir = std::env::temp_dir().join(format!("cosim-run-kinds-{}", std::process::id()));
    let (mut s, _) = common::paper(1.0);
    let sc = common::write_scenario(&dir, "short.json", &mut s);
    let out = common::cosim_command(["run", "--controller", "paper,pd-gravity", "--scenario"])
        .arg(&sc)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    common::succeeded(&out);
    let table = std::fs::read_to_string(dir.join("out/controllers.csv")).unwrap();
    let kinds: Vec<&str> = table
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(kinds, ["paper", "pd-gravity"]);
    for f in [
        "controllers.png",
        "paper/summary.json",
        "pd-gravity/timeseries.csv",
    ] {
        assert!(dir.join("out").join(f).exists(), "{f}");
    }
    // Variants and several controllers at once would need a grid of directories: refused.
    let out = common::cosim_command(["run", "--controller", "paper,jt-impedance", "--scenario"])
        .arg(root.join("scenarios/force-levels.json"))
        .arg("--out")
        .arg(dir.join("levels"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("force-levels.json") && err.contains("4 variants"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
