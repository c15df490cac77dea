//! Spatial scenarios through `cosim run` on the shipped 7-DOF arm (models/panda7.xml, MuJoCo
//! with RK4 at 1 ms, the exact controller model `from-mjcf`): the predictions of each law's
//! statics (derived from its equations, computed here from the scenario's numbers, not copied
//! from a run), the elbow push against the null-space compliance, an unmodelled payload, and
//! the field-named errors of vectors that do not fit the arm or the task.
//!
//! Measured numbers are printed: `cargo test --release --test spatial -- run:: --nocapture`. It registers
//! laws of its own (the example's `computed-torque`, a planar-only one) in the process-wide
//! registry; no module of this binary lists the registry.

#[path = "../../examples/computed_torque/law.rs"]
#[allow(dead_code)]
mod ct_law;

use std::path::{Path, PathBuf};

use crate::common::{Case, ROOT};
use serde_json::{Value, json};

/// The "ready" keyframe of models/panda7.xml (the shipped scenarios' start).
const READY: [f64; 7] = [
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];
/// The shipped scenarios' Gd, N/m (per axis).
const GD: f64 = 400.0;
/// g of models/panda7.xml, m/s².
const G: f64 = 9.81;

/// The tip position at READY from the analytic chain of the plant MJCF (the default x0).
fn x0_ready() -> [f64; 3] {
    let model = cosim::mj::Model::from_xml(format!("{ROOT}/models/panda7.xml")).expect("loads");
    let arm = cosim::mjcf::spatial_from_mjcf(&model, "panda7.xml", "flange", None).expect("arm");
    let chain = cosim::model::spatial::SpatialChain::<7>::new(&arm.params).expect("valid");
    let p = chain
        .tip_pose(&nalgebra::SVector::<f64, 7>::from(READY))
        .position;
    [p.x, p.y, p.z]
}

/// A shipped scenario with its model path made absolute, edited by `edit`, in the case dir.
fn scenario(case: &Case, shipped: &str, edit: impl FnOnce(&mut Value)) -> String {
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenarios").join(shipped))
        .expect("shipped scenario");
    let mut v: Value = serde_json::from_str(&text).expect("parses");
    v["plant"]["model"] = json!(format!("{ROOT}/models/panda7.xml"));
    edit(&mut v);
    case.write(shipped, &serde_json::to_string_pretty(&v).expect("json"))
}

/// `cosim run --json` on `file` (more arguments after), its summary.
fn run(case: &Case, file: &str, out: &str, more: &[&str]) -> Value {
    let out = case.path(out);
    let mut args = vec![
        "run",
        "--scenario",
        file,
        "--out",
        &out,
        "--no-figures",
        "--json",
    ];
    args.extend_from_slice(more);
    let r = case.cosim(&args);
    let stdout = String::from_utf8_lossy(&r.output.stdout);
    assert!(
        r.output.status.success(),
        "cosim {args:?}: {:?}\n{}\n{stdout}",
        r.output.status,
        String::from_utf8_lossy(&r.output.stderr)
    );
    serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{e}: {stdout}"))
}

fn vec_of(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The paper's experiment in 3-D (scenarios/panda7-paper.json: the tip force f = [10, −6, 8] N
/// ramped in over 0.1 s, Gd = 400 I N/m): each impedance law with the exact model settles at
/// `x0 + Gd⁻¹ f` (the paper's at rest: z = 0 and ξ = −Ψ⁻¹ Kf f give Gd γ = f; osc-impedance's
/// closed loop is the target; jt-impedance's J#ᵀ-projected statics give Gd γ = f since
/// J#ᵀ Nᵀ = 0; computed-torque tracks x_imp, which settles there). The prediction is computed
/// here from the scenario's numbers and the chain's tip at the start. After 4 s the slowest
/// transient (the target's ψ = 7.08 1/s; jt-impedance's own Λ γ̈ + Cd γ̇ + Gd γ = 0 mode at
/// ≈ Gd / Cd = 6.7 1/s) is down to ~1e-11; measured on MuJoCo 7.7e-13 to 4.3e-12 of |Gd⁻¹ f|
/// (printed). Bound 1e-6 relative, the issue's: an unmeasured 1 % of f would give 1e-2.
#[test]
fn each_impedance_law_settles_at_x0_plus_gd_inverse_f_on_mujoco() {
    let case = Case::new("spatial-settle");
    let file = scenario(&case, "panda7-paper.json", |_| {});
    let x0 = x0_ready();
    let f = [10.0, -6.0, 8.0];
    let predicted: Vec<f64> = (0..3).map(|i| x0[i] + f[i] / GD).collect();
    let scale = f.iter().map(|v| (v / GD) * (v / GD)).sum::<f64>().sqrt();
    let mut worst: f64 = 0.0;
    for law in ["paper", "osc-impedance", "jt-impedance"] {
        let s = run(&case, &file, law, &["--controller", law]);
        assert_eq!(s["status"], "completed", "{law}: {s}");
        let x = vec_of(&s["statics"]["final_x"]);
        let rel = distance(&x, &predicted) / scale;
        println!("{law:>16}: |x − (x0 + Gd⁻¹ f)| / |Gd⁻¹ f| = {rel:.2e} (MuJoCo, 4 s)");
        assert!(
            rel < 1e-6,
            "{law}: {rel:e}, x = {x:?}, predicted {predicted:?}"
        );
        // The summary's own prediction is the same.
        assert!(distance(&vec_of(&s["statics"]["predicted"]), &predicted) < 1e-12);
        worst = worst.max(rel);
    }
    // computed-torque, the example's user law, registered in this process: its spatial form
    // through the same registry entry, run by the library's `cosim run`.
    let _ = cosim::control::register(ct_law::law());
    let out = case.dir.join("computed-torque");
    let req = cosim::runner::RunRequest {
        scenario: PathBuf::from(&file),
        model: None,
        controller_model: None,
        out,
        plant: cosim::cosim::PlantKind::Mujoco,
        controllers: vec!["computed-torque".into()],
        figures: false,
        animation: false,
        probe_logs: false,
        strict: false,
        tip_site: None,
    };
    let rec = cosim::spatial_run::execute_spatial(&req).expect("computed-torque runs");
    let statics = rec.summary.statics.as_ref().expect("completed");
    let rel = distance(&statics.final_x, &predicted) / scale;
    println!(
        "{:>16}: |x − (x0 + Gd⁻¹ f)| / |Gd⁻¹ f| = {rel:.2e}",
        "computed-torque"
    );
    assert!(rel < 1e-6, "computed-torque: {rel:e}");
    assert!(
        rec.files.iter().any(|p| p.ends_with("timeseries.csv"))
            && rec.files.iter().any(|p| p.ends_with("summary.json"))
    );
    assert!(worst.is_finite());
}

/// The pose task (m = 6) through a scenario: the paper's law (R = 1) and osc-impedance under a
/// tip wrench (F = [10, −6, 8] N, T = [0.5, −0.3, 0.4] N m) settle where `Gd γ = f`, with
/// `f = [F; J_l(φ)ᵀ T]` at the final state (the summary's task force; the rotational part
/// depends on φ, so the prediction is implicit). Rotation target Md = 0.02 kg m², Cd = 2.4,
/// Gd = 16 (the same roots on every axis). Residual measured on MuJoCo (printed); bound 1e-6
/// of |f| after 4 s, as for the position task (tests/spatial_laws.rs measured 7.9e-13 to
/// 1.5e-10 on the analytic plant).
#[test]
fn the_pose_task_settles_where_gd_gamma_equals_f() {
    let case = Case::new("spatial-pose");
    let gd = [GD, GD, GD, 16.0, 16.0, 16.0];
    let file = scenario(&case, "panda7-paper.json", |v| {
        v["task"] = json!("pose");
        v["controller"]["target"] = json!({
            "md": [0.5, 0.5, 0.5, 0.02, 0.02, 0.02],
            "cd": [60, 60, 60, 2.4, 2.4, 2.4],
            "gd": gd,
        });
        v["controller"]["kp_ctrl"] = json!([100, 100, 100, 1, 1, 1]);
        // 20 Mv(q0) of the pose task's one-dimensional null space (Mv = 0.3023 kg m² at ready).
        v["controller"]["kv"] = json!(6.05);
        v["forces"][0]["torque"] = json!([0.5, -0.3, 0.4]);
    });
    for law in ["paper", "osc-impedance"] {
        let s = run(&case, &file, law, &["--controller", law]);
        assert_eq!(s["status"], "completed", "{law}: {s}");
        let st = &s["statics"];
        let (x, x0, f) = (
            vec_of(&st["final_x"]),
            vec_of(&st["x0"]),
            vec_of(&st["task_force"]),
        );
        assert_eq!((x.len(), f.len()), (6, 6));
        let residual: Vec<f64> = (0..6).map(|i| gd[i] * (x[i] - x0[i]) - f[i]).collect();
        let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
        let rel = norm(&residual) / norm(&f);
        println!("{law:>16} (pose): |Gd γ − f| / |f| = {rel:.2e}");
        assert!(rel < 1e-6, "{law}: {rel:e}");
        // The moment turned the tip: φ is not zero.
        assert!(x[3..].iter().map(|a| a.abs()).fold(0.0, f64::max) > 1e-3);
    }
}

/// The columns of `name` in a CSV file, by header.
fn csv_columns(path: &Path, names: &[&str]) -> Vec<Vec<f64>> {
    let mut r = csv::Reader::from_path(path).expect("csv");
    let headers = r.headers().expect("headers").clone();
    let idx: Vec<usize> = names
        .iter()
        .map(|n| {
            headers
                .iter()
                .position(|h| h == *n)
                .unwrap_or_else(|| panic!("no column {n}"))
        })
        .collect();
    let mut out = vec![Vec::new(); names.len()];
    for rec in r.records() {
        let rec = rec.expect("row");
        for (k, &i) in idx.iter().enumerate() {
            out[k].push(rec[i].parse::<f64>().expect("number"));
        }
    }
    out
}

/// The elbow push (scenarios/panda7-elbow-push.json: 20 N along +y on link4's origin from
/// 0.2 s to 3.2 s, no tip force) against the paper's law. With the tip force measured exactly
/// (zero) nothing drives ξ and z → 0 by (21)–(23), so the law predicts x ≡ x0 in continuous
/// time; the 1 ms hold lags the push's ramp by O(dt) in z, which (23) removes at Kp_ctrl / Mx
/// ≈ 23–64 1/s. Measured on MuJoCo: max |x − x0| 8.7e-8 m (printed; 8.7e-8 also on the
/// analytic plant, tests/spatial_laws.rs); bound 1e-6 m, while the push moves the joints by
/// centiradians (a push fed through to the ξ-filter would move the tip by centimetres). After
/// the release the null-space modes decay toward q*: measured 1.2e-3 rad 0.8 s after it, 1.7 %
/// of the largest displacement (0.070 rad; the slowest mode at ≈ 5 1/s); bound 5 %, while a
/// law that did not return would keep ~100 %.
#[test]
fn the_elbow_push_moves_the_null_space_and_the_tip_holds() {
    let case = Case::new("spatial-elbow");
    let file = scenario(&case, "panda7-elbow-push.json", |_| {});
    let s = run(&case, &file, "out", &[]);
    assert_eq!(s["status"], "completed", "{s}");
    let cols = csv_columns(
        &case.dir.join("out/timeseries.csv"),
        &[
            "x", "y", "z", "q1", "q2", "q3", "q4", "q5", "q6", "q7", "taue4", "fo_y",
        ],
    );
    let x0 = x0_ready();
    let rows = cols[0].len();
    let (mut max_tip, mut max_joint): (f64, f64) = (0.0, 0.0);
    for (r, _) in cols[0].iter().enumerate() {
        let x = [cols[0][r], cols[1][r], cols[2][r]];
        max_tip = max_tip.max(distance(&x, &x0));
        let dq = (0..7)
            .map(|j| (cols[3 + j][r] - READY[j]).abs())
            .fold(0.0, f64::max);
        max_joint = max_joint.max(dq);
    }
    let last = (0..7)
        .map(|j| (cols[3 + j][rows - 1] - READY[j]).abs())
        .fold(0.0, f64::max);
    let peak_push = cols[11].iter().fold(0.0_f64, |a, v| a.max(*v));
    println!(
        "elbow push 20 N: max |x − x0| = {max_tip:.2e} m, max |q − q*| = {max_joint:.4} rad, \
         |q − q*| = {last:.1e} rad 0.8 s after the release"
    );
    assert!(
        (peak_push - 20.0).abs() < 1e-12,
        "the push acted: {peak_push}"
    );
    assert!(max_joint > 1e-2, "the null space moved: {max_joint}");
    assert!(max_tip < 1e-6, "the tip held: {max_tip}");
    assert!(
        last < 0.05 * max_joint,
        "back toward q*: {last} of {max_joint}"
    );
}

/// An unmodelled 1 kg payload at the flange (scenarios/panda7-payload.json): jt-impedance's
/// statics projected with J#ᵀ give Gd γ = W (W = m g, J#ᵀ Nᵀ = 0), so the tip sags by
/// m g / Gd = 24.525 mm along −z exactly; the paper's law rejects it through (21) and sags by
/// (Kp_ctrl Υ)⁻¹ m g = 9.81 / (100 · 112.915) = 0.0869 mm (Υ the larger root of
/// s² − 120 s + 800; docs/equations.md §3.4). Slowest transients after 4 s: ~1e-11 (as above);
/// measured relative errors printed; bound 1e-6.
#[test]
fn an_unmodelled_payload_sags_as_each_law_predicts() {
    let case = Case::new("spatial-payload");
    let file = scenario(&case, "panda7-payload.json", |_| {});
    let x0 = x0_ready();
    let upsilon = 0.5 * (120.0 + (120.0_f64 * 120.0 - 4.0 * 800.0).sqrt());
    for (law, compliance) in [
        ("jt-impedance", 1.0 / GD),
        ("paper", 1.0 / (100.0 * upsilon)),
    ] {
        let s = run(&case, &file, law, &["--controller", law]);
        assert_eq!(s["status"], "completed", "{law}: {s}");
        let x = vec_of(&s["statics"]["final_x"]);
        let predicted = [x0[0], x0[1], x0[2] - compliance * 1.0 * G];
        let rel = distance(&x, &predicted) / (compliance * G);
        println!(
            "{law:>16}: sag {:.4} mm, predicted {:.4} mm, relative error {rel:.2e}",
            (x0[2] - x[2]) * 1e3,
            compliance * G * 1e3
        );
        assert!(rel < 1e-6, "{law}: {rel:e}");
    }
}

/// Vectors that do not fit the arm or the task are refused before anything runs, naming the
/// field, the expected length and what the values are; a planar command refuses a spatial file
/// by name.
#[test]
fn vectors_that_do_not_fit_are_refused_by_field() {
    let case = Case::new("spatial-bad");
    let bad = |name: &str, edit: &dyn Fn(&mut Value)| {
        scenario(&case, "panda7-paper.json", |v| edit(v));
        let text = std::fs::read_to_string(case.dir.join("panda7-paper.json")).expect("written");
        case.write(name, &text)
    };
    type Edit = Box<dyn Fn(&mut Value)>;
    let cases: Vec<(&str, Edit, Vec<&str>)> = vec![
        (
            "x0.json",
            Box::new(|v| v["controller"]["x0"] = json!([0.3, 0.0])),
            vec!["controller.x0: expected 3 values (the tip position x, y, z in m), got 2"],
        ),
        (
            "x0-pose.json",
            Box::new(|v| {
                v["task"] = json!("pose");
                v["controller"]["x0"] = json!([0.3, 0.0, 0.5]);
            }),
            vec![
                "controller.x0: expected 6 values (the tip position x, y, z in m, then the orientation φx, φy, φz in rad), got 3",
            ],
        ),
        (
            "q.json",
            Box::new(|v| v["initial"]["q"] = json!([0.0, 0.5])),
            vec![
                "initial.q: expected 7 values (rad, one per hinge: joint1, joint2, joint3, joint4, joint5, joint6, joint7), got 2",
            ],
        ),
        (
            "force.json",
            Box::new(|v| v["forces"][0]["force"] = json!([10, -6])),
            vec!["forces[0].force: expected 3 values (fx, fy, fz in N, world), got 2"],
        ),
        (
            "torque.json",
            Box::new(|v| v["forces"][0]["torque"] = json!([0.1])),
            vec!["forces[0].torque: expected 3 values (mx, my, mz in N m, world), got 1"],
        ),
        (
            "point.json",
            Box::new(|v| {
                v["forces"][0]["at"] = json!("link4");
                v["forces"][0]["point"] = json!([0.0, 0.1]);
            }),
            vec!["forces[0].point: expected 3 values (x, y, z in m, in link4's frame), got 2"],
        ),
        (
            "link.json",
            Box::new(|v| v["forces"][0]["at"] = json!("elbow")),
            vec!["forces[0].at: 'elbow': expected \"tip\" or a link body of the arm (link1, link2"],
        ),
        (
            "tip.json",
            Box::new(|v| {
                v["initial"] = json!({"tip": [0.3, 0.0]});
            }),
            vec!["initial.tip: expected 3 values (the tip position x, y, z in m) or 6"],
        ),
        (
            "target.json",
            Box::new(|v| v["controller"]["target"]["gd"] = json!([400, 400])),
            vec![
                "controller.target",
                "gd",
                "(one per task coordinate x, y, z)",
            ],
        ),
        (
            "kv.json",
            Box::new(|v| v["controller"]["kv"] = json!([1, 1, 1])),
            vec!["controller.kv", "null space of dimension 4"],
        ),
    ];
    for (name, edit, needles) in cases {
        let file = bad(name, &*edit);
        case.run_scenario(&file).rejects(&needles);
    }
    // The paper's `jm_columns` is for spatial arms; a planar scenario naming it is refused.
    let planar = case.scenario("planar-jm.json", |v| {
        v["controller"]["jm_columns"] = json!([0, 1]);
    });
    case.run_scenario(&planar)
        .rejects(&["controller.jm_columns: for spatial arms only"]);
    // A planar-only command on a spatial file names what it is (the studies take it:
    // studies.rs).
    let file = scenario(&case, "panda7-paper.json", |_| {});
    case.cosim(&[
        "bench",
        "--scenario",
        &file,
        "--steps",
        "1000",
        "--reps",
        "3",
        "--sweep-steps",
        "100",
    ])
    .rejects(&["task: a spatial scenario"]);
}

/// The wall (scenarios/panda7-wall.json, models/panda7_wall.xml: the wall's face at
/// x = 0.33 m, a 0.01 m contact sphere at the flange, which starts at x = 0.30689 m):
/// jt-impedance pushing 20 N along +x would settle 50 mm out free (x0 + Gd⁻¹ f); the wall
/// stops the sphere's centre at x = 0.32 m plus MuJoCo's soft-contact penetration (default
/// solref 0.02 s: measured 0.19 mm under the ≈ 14.7 N the wall carries, printed). Asserted:
/// the tip rests at the wall within 1 mm of penetration (it cannot be 36 mm further, where the
/// free law would put it), and the unmeasured contact force its statics imply,
/// f − Gd (x − x0) along x, presses on the wall (> 0).
#[test]
fn the_wall_stops_the_tip_where_jt_impedance_would_pass_it() {
    let case = Case::new("spatial-wall");
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenarios/panda7-wall.json"))
        .expect("shipped");
    let mut v: Value = serde_json::from_str(&text).expect("parses");
    v["plant"]["model"] = json!(format!("{ROOT}/models/panda7_wall.xml"));
    let file = case.write("wall.json", &v.to_string());
    let s = run(&case, &file, "out", &[]);
    assert_eq!(s["status"], "completed", "{s}");
    let x = vec_of(&s["statics"]["final_x"]);
    let x0 = x0_ready();
    let penetration = x[0] - (0.33 - 0.01);
    let contact = 20.0 - GD * (x[0] - x0[0]);
    println!(
        "wall: tip at x = {:.5} m (free prediction {:.5}), penetration {:.2} mm, contact force {contact:.2} N",
        x[0],
        x0[0] + 20.0 / GD,
        penetration * 1e3
    );
    assert!((0.0..1e-3).contains(&penetration), "{penetration}");
    assert!(contact > 10.0, "{contact}");
}

/// A run that goes unstable says when and why: the planar arms' default posture gains
/// (Kn = 100, Dn = 300 N m s/rad) on panda7's ~5 g m² wrist make the held-torque loop unstable
/// at 1 ms (Dn dt / M_77 ≈ 60 ≫ 2). On the analytic plant (no motor range to clamp it) the
/// state diverges within milliseconds: the run stops with the reason, exit code 1, the rows up
/// to then in timeseries.csv, and no static prediction claimed for a state that is not a rest.
#[test]
fn an_unstable_spatial_run_stops_saying_when_and_why() {
    let case = Case::new("spatial-unstable");
    let file = scenario(&case, "panda7-paper.json", |v| {
        v["controller"]["kind"] = json!("osc-impedance");
        let c = v["controller"].as_object_mut().expect("object");
        c.remove("kq");
        c.remove("dn");
    });
    let out = case.path("out");
    let r = case.cosim(&[
        "run",
        "--scenario",
        &file,
        "--out",
        &out,
        "--no-figures",
        "--json",
        "--plant",
        "analytic",
    ]);
    assert_eq!(r.output.status.code(), Some(1), "{r:?}", r = r.output);
    let s: Value = serde_json::from_slice(&r.output.stdout).expect("summary");
    assert_eq!(s["status"], "stopped", "{s}");
    let a = &s["abort"];
    let t = a["time"].as_f64().expect("time");
    let reason = a["reason"].as_str().expect("reason");
    println!("unstable: stopped at t = {t} s: {reason}");
    assert!(t > 0.0 && t < 0.5, "{t}");
    assert!(
        reason.contains("non-finite") || reason.contains("not positive definite"),
        "{reason}"
    );
    assert!(s["statics"].is_null(), "{s}");
    let rows = std::fs::read_to_string(case.dir.join("out/timeseries.csv"))
        .expect("csv")
        .lines()
        .count();
    assert!(rows > 1, "{rows}");
}

/// A registered law without a spatial factory is refused on a spatial scenario by name,
/// listing the laws that do run there (one registry: the same entries).
#[test]
fn a_planar_only_law_says_so_by_name() {
    use cosim::prelude::*;
    struct PlanarOnly;
    impl<const N: usize> LawFactory<N> for PlanarOnly {
        fn build(&self, ctx: &LawContext<'_, N>) -> Result<BoxedLaw<N>, LawError> {
            Err(LawError::Param {
                law: ctx.law.name.to_owned(),
                field: "kind".to_owned(),
                message: "never built in this test".to_owned(),
            })
        }
    }
    let _ = cosim::control::register(Law::new(
        "planar-only-test",
        "a planar law without a spatial form",
        PlanarOnly,
    ));
    let law = cosim::control::laws::find("planar-only-test").expect("registered");
    assert!(!law.runs_spatially());
    for name in ["paper", "osc-impedance", "jt-impedance", "pd-gravity"] {
        assert!(
            cosim::control::laws::find(name)
                .expect("shipped")
                .runs_spatially(),
            "{name}"
        );
    }
    let case = Case::new("spatial-planar-only");
    let file = scenario(&case, "panda7-paper.json", |v| {
        v["controller"]["kind"] = json!("planar-only-test");
    });
    let err = cosim::scenario::spatial::SpatialScenario::from_file(Path::new(&file))
        .expect("parses")
        .resolve(Path::new(&file), None)
        .expect_err("not spatial");
    let msg = err.to_string();
    println!("{msg}");
    assert!(
        msg.contains("controller.kind: planar-only-test does not run on spatial arms; the laws that do: paper, osc-impedance, jt-impedance, pd-gravity"),
        "{msg}"
    );
}
