//! Studies on spatial arms through the real binary (`cosim margin`, `cosim sweep`) on the
//! shipped 7-DOF arm (models/panda7.xml, RK4 at 1 ms, the exact controller model `from-mjcf`)
//! with Jacobian-transpose impedance: the payload margins and the per-case sag against the
//! law's statics, a Monte-Carlo run's success count and its reproducibility, and the
//! parameters that do not apply to a spatial arm refused by name.
//!
//! The theory (docs/controllers.md, jt-impedance): the law commands
//! τ = g_ctrl(q) − Jᵀ (Gd (x − x0) + Cd ẋ) + Nᵀ τ_posture, with N the null-space projector of
//! the posture term (J#ᵀ Nᵀ = 0). At rest under an unmodelled point mass m at the tip site the
//! plant adds the tip force W = (0, 0, −m g); the statics g_plant = τ + Jᵀ W with the exact
//! model (g_ctrl = g_plant without the mass), premultiplied by J#ᵀ, leave Gd (x − x0) = W: the
//! tip sags by |x − x0| = m g / Gd, whatever the arm's own masses. No tip force is applied, so
//! x0 + Gd⁻¹ f = x0 and a case's steady-state error is that sag; a margin on `steady-state` with
//! tolerance T ends where m g / Gd = T: m* = T Gd / g.
//!
//! Measured numbers are printed: `cargo test --release --test spatial -- studies:: --nocapture`.
//! No module of this file registers or lists a law.

use std::path::Path;

use serde_json::{Value, json};

use crate::common::{Case, ROOT};

/// The shipped payload scenario with its model path made absolute, edited by `edit`, in the
/// case dir; returns its path and the edited JSON.
fn payload_scenario(case: &Case, name: &str, edit: impl FnOnce(&mut Value)) -> (String, Value) {
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenarios/panda7-payload.json"))
        .expect("shipped scenario");
    let mut v: Value = serde_json::from_str(&text).expect("parses");
    v["plant"]["model"] = json!(format!("{ROOT}/models/panda7.xml"));
    edit(&mut v);
    let path = case.write(name, &serde_json::to_string_pretty(&v).expect("json"));
    (path, v)
}

/// |g| of the plant model, m/s².
fn gravity() -> f64 {
    let model = cosim::mj::Model::from_xml(format!("{ROOT}/models/panda7.xml")).expect("loads");
    let g = model.gravity();
    (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt()
}

/// The scenario's target stiffness Gd (a number × I), N/m.
fn gd(v: &Value) -> f64 {
    v["controller"]["target"]["gd"]
        .as_f64()
        .expect("gd is a number")
}

/// `cosim ARGS --json` in the case dir, which must succeed; its report.
fn json_of(case: &Case, args: &[&str]) -> Value {
    let r = case.cosim(args);
    let stdout = String::from_utf8_lossy(&r.output.stdout).into_owned();
    assert!(
        r.output.status.success(),
        "cosim {args:?}: {:?}\n{}\n{stdout}",
        r.output.status,
        String::from_utf8_lossy(&r.output.stderr)
    );
    serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{e}: {stdout}"))
}

/// The `up` side of the first margin of a `cosim margin --json` report: (holds_at, fails_at,
/// estimate).
fn up_boundary(report: &Value) -> (f64, f64, f64) {
    let side = report["margins"][0]["sides"]
        .as_array()
        .expect("sides")
        .iter()
        .find(|s| s["direction"] == "up")
        .unwrap_or_else(|| panic!("no up side: {report}"));
    let o = &side["outcome"];
    assert_eq!(o["kind"], "boundary", "{side}");
    let f = |k: &str| o[k].as_f64().unwrap_or_else(|| panic!("{k}: {o}"));
    (f("holds_at"), f("fails_at"), f("estimate"))
}

/// A run of 4 s is settled for this law and these gains: the shipped file's nominal sag is the
/// same to 4 digits at 4, 8, 16 and 32 s (measured: 2.4525e-2 m at each).
const DURATION: &str = "4";

#[test]
fn payload_margin_of_jt_impedance_is_the_tolerance_times_gd_over_g() {
    let case = Case::new("spatial-margin-payload");
    let g = gravity();
    // From the shipped file (1 kg at the flange, a sag of m g / Gd = 24.5 mm) with a 5 cm
    // tolerance, and from the same arm without a payload with the default 1 mm.
    let (shipped, v) = payload_scenario(&case, "payload.json", |_| {});
    let (bare, _) = payload_scenario(&case, "bare.json", |v| {
        v["plant_perturbation"]["payload"] = json!(0.0);
    });
    for (file, tolerance, nominal) in [(&shipped, 0.05, 1.0), (&bare, 1e-3, 0.0)] {
        let t = tolerance.to_string();
        let started = std::time::Instant::now();
        let report = json_of(
            &case,
            &[
                "margin",
                "--scenario",
                file,
                "--param",
                "payload",
                "--criterion",
                "steady-state",
                "--tolerance",
                &t,
                "--duration",
                DURATION,
                "--json",
            ],
        );
        let (holds, fails, estimate) = up_boundary(&report);
        let theory = tolerance * gd(&v) / g;
        let rel = (estimate - theory).abs() / theory;
        println!(
            "margin payload from {nominal} kg, T = {tolerance} m: {estimate:.6} kg [holds {holds:.6}, fails {fails:.6}] vs T Gd / g = {theory:.6} kg ({rel:.2e} relative; {:.1} s)",
            started.elapsed().as_secs_f64()
        );
        assert_eq!(report["margins"][0]["nominal"], json!(nominal));
        // The bracket is 1e-3 wide relative (the default --precision) and the sag is linear
        // in m, so the estimate is within 5e-4 of the boundary; 1 % is the bound.
        assert!(rel < 1e-2, "{estimate} vs {theory}");
        // The theory itself lies in the bracket, to the residue of the 4 s transient (the
        // nominal sag agrees to 4 digits with the 32 s run's, so 1e-4 relative).
        assert!(
            holds <= theory * (1.0 + 1e-4) && theory <= fails * (1.0 + 1e-4),
            "[{holds}, {fails}] vs {theory}"
        );
    }
}

#[test]
fn spatial_studies_refuse_planar_only_parameters_by_name() {
    let case = Case::new("spatial-margin-planar-only");
    let (file, _) = payload_scenario(&case, "payload.json", |_| {});
    let r = case.cosim(&[
        "margin",
        "--scenario",
        &file,
        "--param",
        "torque_gain",
        "--criterion",
        "stable",
    ]);
    let stderr = String::from_utf8_lossy(&r.output.stderr);
    assert_eq!(r.output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--param torque_gain")
            && stderr.contains("does not apply to spatial arms")
            && stderr.contains("payload"),
        "{stderr}"
    );
}
