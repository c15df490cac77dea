//! A user's law through the registry: `examples/computed_torque/` registers `computed-torque`
//! and hands over to the whole command line. Here its steady state is held to its own closed
//! loop (derived from the law's equation in law.rs, not from a run), it runs through
//! `cosim run` with every standard output named after it, it runs on a 2-joint arm where the
//! paper's law refuses naming itself, and a study of a parameter the law does not read is
//! refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use nalgebra::{Matrix2, Vector2};

use cosim::cosim::{PlantKind, run};
use cosim::model::{PlanarChain, VecN};
use cosim::scenario::Resolved;

use crate::common::{self, ROOT, last_q, last_tip, read_json};
use crate::registered;

/// The paper scenario, 4 s, with the law `kind` (the example law registered) and an
/// unmeasured tip `payload`.
fn paper_with(kind: &str, payload: f64) -> Resolved {
    registered();
    common::paper_with(kind, 4.0, payload)
}

#[test]
fn computed_torque_settles_where_its_closed_loop_says() {
    // With the exact model (paper.json's controller model is Table I, the plant's bit for bit)
    // and the force measured, the law gives ë + Kd ė + Kp e = 0 for e = x_imp − x, and x_imp
    // settles at x0 + Gd⁻¹ f: the tip must end there.
    let r = paper_with("computed-torque", 0.0);
    let out = run(&r, PlantKind::Mujoco).unwrap();
    assert!(out.abort.is_none(), "{:?}", out.abort);
    let x0 = Vector2::from(r.scenario.controller.x0);
    let target = Vector2::new(20.0, 10.0) / 200.0;
    let moved = last_tip(&out) - x0;
    let rel = (moved - target).norm() / target.norm();
    println!("no payload: relative error {rel:.2e}");
    // Measured 3.9e-10 after 4 s: Kp = 400, Kd = 40 is critically damped (e^{-20 t}, e^{-80}
    // by 4 s) and the target's slower root Ψ = 27.6 1/s leaves e^{-110}; what remains is the
    // round-off of the integration. 1e-6 is far below any model error the test must catch
    // (a missing J̇q̇ or Coriolis term leaves 1e-3 and more).
    assert!(rel < 1e-6, "relative error {rel:e}, moved {moved:?}");

    // An unmeasured payload m at the tip: its weight F_w = (0, −m g) is not in f̂, so statics
    // of the law give Λ̂ Kp (x_imp − x) + F_w = 0 (project the joint statics with J#ᵀ, which
    // annihilates the null-space term): x − x_imp = Kp⁻¹ Λ̂⁻¹(q) F_w with Λ̂⁻¹ = J M̂⁻¹ Jᵀ of the
    // controller's model at the final configuration.
    let m = 0.5;
    let r = paper_with("computed-torque", m);
    let out = run(&r, PlantKind::Mujoco).unwrap();
    assert!(out.abort.is_none(), "{:?}", out.abort);
    let q = last_q(&out);
    let ctrl = PlanarChain::<3>::new(&r.controller_params).unwrap();
    let d = ctrl.dynamics(&q, &VecN::zeros());
    let j = d.kin.jacobian;
    let lambda_inv: Matrix2<f64> = j * d.mass_matrix.try_inverse().unwrap() * j.transpose();
    let g = -r.model.gravity()[1];
    let predicted = lambda_inv * Vector2::new(0.0, -m * g) / 400.0;
    let sag = last_tip(&out) - x0 - target;
    let rel = (sag - predicted).norm() / predicted.norm();
    println!("payload {m} kg: sag {sag:?} m, predicted {predicted:?} m, relative {rel:.2e}");
    // The sag is 4.8e-4 m; the prediction is exact statics at the measured q, so what is left
    // is the settling of the slower loops after 4 s: measured 1.8e-6. 1e-4 leaves room and
    // still fails for a compliance off by any factor (Λ for Λ⁻¹, Kp missing, Λ of the plant).
    assert!(
        rel < 1e-4,
        "sag {sag:?} m, predicted {predicted:?} m (relative {rel:e})"
    );
}

/// `cargo test` builds the examples next to the test binaries' `deps/` directory.
fn example() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().and_then(|d| d.parent()).unwrap();
    dir.join("examples").join("computed_torque")
}

fn cli(args: &[&str]) -> Output {
    Command::new(example())
        .args(args)
        .current_dir(ROOT)
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// paper.json shortened to `duration` s, with `edit`, in `dir`.
fn scenario(dir: &Path, duration: f64, edit: impl FnOnce(&mut serde_json::Value)) -> String {
    common::short_paper(dir, "scenario.json", duration, edit)
        .display()
        .to_string()
}

#[test]
fn a_users_law_gets_every_standard_output_under_its_name() {
    let dir = common::fresh_dir("ct", "run");
    let sc = scenario(&dir, 6.0, |_| {});
    let out = dir.join("out");
    let o = cli(&[
        "run",
        "--scenario",
        &sc,
        "--controller",
        "computed-torque",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    for f in [
        "timeseries.csv",
        "summary.json",
        "report.html",
        "errors.png",
        "torques.png",
        "poses.png",
        "response.png",
        "animation.gif",
    ] {
        let len = std::fs::metadata(out.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 0, "{f} is missing or empty");
    }
    let summary = read_json(out.join("summary.json"));
    assert_eq!(
        summary["controller"]["kind"], "computed-torque",
        "{summary}"
    );
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        page.contains("computed-torque"),
        "report.html does not name the law"
    );
    // Its own channel is in the log beside the harness's.
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.contains("ct_ex"), "{header}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn two_joint_arms_run_laws_that_need_no_redundancy() {
    let dir = common::fresh_dir("ct", "planar2");
    let model = Path::new(ROOT).join("tests/models/planar2.xml");
    let sc = scenario(&dir, 2.0, |v| {
        v["plant"]["model"] = serde_json::json!(model);
        v["controller_model"] = serde_json::json!("from-mjcf");
        v["initial"] = serde_json::json!({ "tip": [0.4, 2.0], "elbow": "positive" });
    });
    for law in ["computed-torque", "pd-gravity", "osc-impedance"] {
        let out = dir.join(law);
        let o = cli(&[
            "run",
            "--scenario",
            &sc,
            "--controller",
            law,
            "--out",
            out.to_str().unwrap(),
            "--no-figures",
        ]);
        assert!(o.status.success(), "{law}: {}", text(&o));
    }
    // The paper's law needs a null space: it refuses, naming itself and why (exit 2).
    let o = cli(&[
        "run",
        "--scenario",
        &sc,
        "--controller",
        "paper",
        "--out",
        dir.join("paper").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(
        t.contains("paper needs a redundant arm") && t.contains("the arm has 2 joints"),
        "{t}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_parameter_the_law_does_not_read_is_refused() {
    let dir = common::fresh_dir("ct", "ignored");
    let sc = scenario(&dir, 0.2, |_| {});
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    let o = cli(&[
        "sweep",
        "--scenario",
        &sc,
        "--controller",
        "osc-impedance",
        "--vary",
        "kp_ctrl=50,100,200",
        "--out",
        out,
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(
        t.contains("osc-impedance does not read controller.kp_ctrl"),
        "{t}"
    );
    let o = cli(&[
        "margin",
        "--scenario",
        &sc,
        "--param",
        "controller.kp",
        "--criterion",
        "stable",
        "--out",
        out,
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("paper does not read controller.kp"),
        "{}",
        text(&o)
    );
    // A field no registered law reads is a typo: refused naming the law's fields.
    let sc = scenario(&dir, 0.2, |v| {
        v["controller"]["kp_ctr"] = serde_json::json!(100)
    });
    let o = cli(&["run", "--scenario", &sc, "--out", out, "--no-figures"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(
        t.contains("controller.kp_ctr")
            && t.contains("paper reads kind, target, x0, posture, kp_ctrl"),
        "{t}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
