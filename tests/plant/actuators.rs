//! Actuators as MuJoCo applies them: `ctrlrange` / `forcerange` (also
//! inherited from a `<default>` class) become the run's torque limit, the logged applied torque
//! is MuJoCo's `qfrc_actuator`, the summary reports saturation, a `<general>` with a fixed gain
//! is modelled exactly, and servos or filters are refused with the reason, all in one message.

use std::path::Path;

use cosim::cosim::{PlantKind, RunOutput, run};
use cosim::io::report::summarize;
use cosim::scenario::{Resolved, Scenario};

use crate::common::{self, root};
use crate::planar3_edited;

/// The paper scenario on `model`, `duration` s, without the analysis probes.
fn paper_on(model: &Path, duration: f64, edit: impl FnOnce(&mut Scenario)) -> Resolved {
    crate::paper_on(model, duration, edit).unwrap()
}

fn peak(out: &RunOutput, col: &str) -> f64 {
    out.log
        .column(col)
        .unwrap()
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()))
}

const CTRL50: &str = r#"<motor gear="1" ctrllimited="true" ctrlrange="-50 50"/>"#;

fn with_ctrlrange_default(t: String) -> String {
    // The limit is inherited from the <default> class: the actuators themselves say nothing.
    t.replace(r#"<motor gear="1" ctrllimited="false"/>"#, CTRL50)
}

#[test]
fn an_inherited_ctrlrange_is_the_torque_limit_and_the_log_is_what_mujoco_applied() {
    let model = planar3_edited("ctrl50", with_ctrlrange_default);
    // 0.3 s covers the force ramp (50 ms) and the first swing, where the unlimited paper run
    // commands 1842 N m (README): far beyond ±50.
    for known in [true, false] {
        let r = paper_on(&model, 0.3, |s| s.actuator_limits_known = known);
        assert_eq!(r.torque_range, Some(vec![[-50.0, 50.0]; 3]));
        assert_eq!(r.torque_limit, Some(vec![50.0; 3]));
        // Unknown to the harness: only MuJoCo clamps, so the log's ±50 is MuJoCo's doing.
        let harness_clamps = if known {
            Some(vec![[-50.0, 50.0]; 3])
        } else {
            None
        };
        assert_eq!(r.actuation_range, harness_clamps);
        let out = run(&r, PlantKind::Mujoco).unwrap();
        let sum = summarize(&r, &out, PlantKind::Mujoco).unwrap();
        let m = &sum.metrics;
        let commanded = (1..=3)
            .map(|i| peak(&out, &format!("tau{i}")))
            .fold(0.0, f64::max);
        let applied: Vec<f64> = (1..=3).map(|i| peak(&out, &format!("tauapp{i}"))).collect();
        let sat = m.saturated_fraction.clone().unwrap();
        eprintln!(
            "ctrlrange ±50, known {known}: commanded peak {commanded:.1}, applied {applied:?}, \
             saturated {sat:?}, abort {:?}",
            out.abort.as_ref().map(|a| &a.reason)
        );
        assert!(commanded > 50.0, "the limit must be reached: {commanded}");
        // MuJoCo applies ctrl clamped to ±50 with gear 1: exactly ±50 at most.
        assert!(applied.iter().all(|&a| a <= 50.0), "{applied:?}");
        assert!(sat.iter().any(|&f| f > 0.0), "{sat:?}");
        assert!(sat.iter().all(|&f| (0.0..=1.0).contains(&f)), "{sat:?}");
    }
}

#[test]
fn the_logged_applied_torque_is_mujocos_qfrc_actuator_bit_for_bit() {
    // The plant computes MuJoCo's rule (clamp ctrl, × gain, clamp force, × gear) itself, so
    // that MuJoCo's own check of ctrl keeps firing in the step; here MuJoCo's actuation stage
    // (in mj_forward) is run on the same controls and must give the same numbers exactly.
    let model = planar3_edited("exact", |t| {
        with_ctrlrange_default(t).replace(
            r#"<motor name="motor2" joint="joint2"/>"#,
            r#"<general name="motor2" joint="joint2" gainprm="3" gear="0.7" forcelimited="true" forcerange="-20 10"/>"#,
        )
    });
    let m = cosim::mj::Model::from_xml(&model).unwrap();
    let chain = cosim::mjcf::from_mjcf(&m, "tip").unwrap();
    let mut d = cosim::mj::Data::new(&m).unwrap();
    for tau in [[-80.0, 33.3, 7.0], [49.9, -123.0, -60.0], [0.1, 5.0, 51.0]] {
        for (l, a) in chain.actuators.iter().enumerate() {
            let a = a.as_ref().unwrap();
            d.ctrl_mut()[a.id] = tau[l] * (1.0 / a.torque_per_ctrl());
        }
        d.forward().unwrap();
        for (l, a) in chain.actuators.iter().enumerate() {
            let a = a.as_ref().unwrap();
            let mine = a.joint_torque(d.ctrl()[a.id]);
            let mujoco = d.qfrc_actuator()[chain.dofs[l]];
            assert_eq!(mine, mujoco, "joint {l}, τ {tau:?}");
        }
    }
}

#[test]
fn forcerange_and_gear_combine_into_the_joint_torque_range() {
    // forcerange ±20 on the actuator force, gear 2 on joint 1: ±40 N m at the joint; the
    // harness sends τ / (gear · gain).
    let model = planar3_edited("force20", |t| {
        t.replace(
            r#"<motor name="motor1" joint="joint1"/>"#,
            r#"<motor name="motor1" joint="joint1" gear="2" forcelimited="true" forcerange="-20 20"/>"#,
        )
    });
    let r = paper_on(&model, 0.3, |s| s.actuator_limits_known = false);
    let inf = f64::INFINITY;
    assert_eq!(
        r.torque_range,
        Some(vec![[-40.0, 40.0], [-inf, inf], [-inf, inf]])
    );
    let out = run(&r, PlantKind::Mujoco).unwrap();
    let a1 = peak(&out, "tauapp1");
    eprintln!("forcerange ±20 gear 2: peak applied joint 1 {a1}");
    // MuJoCo clamps the force to ±20 and multiplies by gear 2: ±40 exactly.
    assert!(a1 <= 40.0 && a1 > 39.0, "{a1}");
}

#[test]
fn a_general_actuator_with_a_fixed_gain_is_modelled_exactly() {
    // gainprm="2": MuJoCo applies 2 u; the harness sends τ / 2, so the run is planar3's. The
    // only difference is the rounding of (τ / 2) · 2, which is exact in binary: 0 difference.
    let model = planar3_edited("gain2", |t| {
        t.replace(
            r#"<motor name="motor2" joint="joint2"/>"#,
            r#"<general name="motor2" joint="joint2" gainprm="2"/>"#,
        )
    });
    let nominal = run(
        &paper_on(&root().join("models/planar3.xml"), 0.5, |_| {}),
        PlantKind::Mujoco,
    )
    .unwrap();
    let gain2 = run(&paper_on(&model, 0.5, |_| {}), PlantKind::Mujoco).unwrap();
    let last = |o: &RunOutput, c: &str| *o.log.column(c).unwrap().last().unwrap();
    let d =
        (last(&nominal, "x") - last(&gain2, "x")).hypot(last(&nominal, "y") - last(&gain2, "y"));
    eprintln!("gain 2 vs motor: tip difference {d:e} m");
    assert_eq!(d, 0.0);
}

#[test]
fn servos_filters_and_missing_motors_are_refused_together_with_their_reasons() {
    let model = planar3_edited("servos", |t| {
        t.replace(
            r#"<motor name="motor2" joint="joint2"/>"#,
            r#"<position name="servo2" joint="joint2" kp="100"/>"#,
        )
        .replace(
            r#"<motor name="motor3" joint="joint3"/>"#,
            r#"<general name="filter3" joint="joint3" dyntype="filter" dynprm="0.01"/>"#,
        )
        .replace(r#"<motor name="motor1" joint="joint1"/>"#, "")
    });
    let p = root().join("scenarios/paper.json");
    let s = Scenario::from_file(&p).unwrap();
    let e = s.resolve(&p, Some(&model)).unwrap_err().to_string();
    eprintln!("{e}");
    for part in [
        "joint 'joint1' has no <motor> actuator",
        "'servo2' has a bias",
        "'filter3' has activation dynamics",
    ] {
        assert!(e.contains(part), "missing «{part}» in: {e}");
    }
}

/// `motor_error.gain` k: the plant gets k τ, so at the steady state the motors fall short by
/// (k − 1) τ_final, an unmeasured joint torque on the robot. The paper's law answers an
/// unmeasured static load with its compliance (Kp_ctrl Υ)⁻¹ to the load's tip equivalent
/// J#ᵀ τ (`docs/equations.md` §3.4, the registry entry's `compliance`), so the tip must settle
/// at x0 + Gd⁻¹ f + (Kp_ctrl Υ)⁻¹ J#ᵀ (k − 1) τ_final.
#[test]
fn a_torque_gain_error_sags_the_tip_by_the_laws_compliance_to_the_missing_torque() {
    use cosim::model::{PlanarChain, VecN};
    use cosim::record::channels::{Q, TAU, TIP};
    use nalgebra::Vector2;
    let (mut s, p) = common::paper_json();
    let k = 0.98;
    s.motor_error.gain = k;
    s.analysis.realized_impedance = false;
    s.analysis.null_space_audit = false;
    let r = s.resolve(&p, None).unwrap();
    let out = run(&r, PlantKind::Mujoco).unwrap();
    assert!(out.abort.is_none(), "{:?}", out.abort);
    let last = out.log.len() - 1;
    let col = |c, i| out.log.component(c, i).unwrap()[last];
    let q = VecN::<3>::from_fn(|i, _| col(&Q, i));
    let tau = VecN::<3>::from_fn(|i, _| col(&TAU, i));
    let ctrl = PlanarChain::<3>::new(&r.controller_params).unwrap();
    let f_u = cosim::control::task::tip_force_equivalent(&ctrl, &q, &(tau * (k - 1.0))).unwrap();
    let d = ctrl.dynamics(&q, &VecN::zeros());
    let j = d.kin.jacobian;
    let lambda_inv = j * d.mass_matrix.try_inverse().unwrap() * j.transpose();
    let compliance = cosim::control::laws::find("paper")
        .unwrap()
        .compliance
        .unwrap();
    let predicted = compliance(&r.scenario.controller, &lambda_inv).unwrap() * f_u;
    let x0 = Vector2::from(r.scenario.controller.x0);
    let tip = *out.log.pair(&TIP).unwrap().last().unwrap();
    let sag = tip - x0 - Vector2::new(20.0, 10.0) / 200.0;
    let rel = (sag - predicted).norm() / predicted.norm();
    println!("torque gain {k}: sag {sag:?} m, predicted {predicted:?} m, relative {rel:.2e}");
    // The prediction is the law's exact statics at the final state; what is left is the 12 s
    // run's settling against a sag of 2.4e-4 m: measured 1.6e-7 relative. 1e-4 leaves room and
    // still fails for a compliance off by any factor or a gain the controller's side saw.
    assert!(
        rel < 1e-4,
        "sag {sag:?}, predicted {predicted:?} (relative {rel:e})"
    );
}
