//! Studies on spatial arms through the real binary (`cosim margin`, `cosim sweep`, `cosim
//! compare`) on the shipped 7-DOF arm (models/panda7.xml, RK4 at 1 ms, the exact controller
//! model `from-mjcf`), mostly with Jacobian-transpose impedance: the payload margins and the
//! per-case sag against the law's statics, a Monte-Carlo run's success count and its
//! reproducibility, the leaderboard of the spatial laws, and the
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

/// `sweep.csv` of a finished sweep: one map of column to value per case, in case order.
fn table(dir: &str) -> Vec<std::collections::BTreeMap<String, String>> {
    let text = std::fs::read_to_string(Path::new(dir).join("sweep.csv")).expect("sweep.csv");
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(str::to_owned)
        .collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(str::to_owned))
                .collect()
        })
        .collect()
}

fn number(row: &std::collections::BTreeMap<String, String>, column: &str) -> f64 {
    row[column]
        .parse()
        .unwrap_or_else(|e| panic!("{column} = {:?}: {e}", row[column]))
}

#[test]
fn payload_sweep_sags_m_g_over_gd_in_every_case() {
    let case = Case::new("spatial-sweep-payload");
    let (file, v) = payload_scenario(&case, "payload.json", |_| {});
    let out = case.path("sweep");
    let started = std::time::Instant::now();
    let r = case.cosim(&[
        "sweep",
        "--scenario",
        &file,
        "--vary",
        "payload=0:2:5",
        "--out",
        &out,
    ]);
    crate::common::succeeded(&r.output);
    let g = gravity();
    let rows = table(&out);
    assert_eq!(rows.len(), 5);
    for row in &rows {
        let m = number(row, "payload");
        let sag = number(row, "steady_state_error_m");
        let theory = m * g / gd(&v);
        println!("payload {m} kg: steady-state error {sag:.9e} m vs m g / Gd = {theory:.9e} m");
        assert_eq!(row["status"], "ok");
        // Measured: 1.1e-18 m at 0 kg (round-off of the exact model), at most 4.7e-9
        // relative beyond (the 4 s run's residual transient, which shrinks with time); the
        // bound is 1e-7 relative plus 1e-15 m of round-off.
        assert!(
            (sag - theory).abs() <= 1e-7 * theory + 1e-15,
            "payload {m}: {sag} vs {theory}"
        );
        // The planar-only columns stay empty.
        assert_eq!(row["stiffness_x_N_per_m"], "", "{row:?}");
    }
    assert!(Path::new(&out).join("sweep.png").is_file());
    assert!(Path::new(&out).join("report.html").is_file());
    println!("payload sweep: {:.1} s", started.elapsed().as_secs_f64());
}

#[test]
fn monte_carlo_on_a_spatial_arm_counts_the_draws_below_the_margin_and_repeats_with_its_seed() {
    let case = Case::new("spatial-montecarlo");
    let (file, v) = payload_scenario(&case, "payload.json", |_| {});
    let started = std::time::Instant::now();
    let mc = |seed: &str, out: &str| {
        let out = case.path(out);
        let r = case.cosim(&[
            "sweep",
            "--scenario",
            &file,
            "--samples",
            "24",
            "--seed",
            seed,
            "--dist",
            "payload=uniform:0:0.08",
            "--out",
            &out,
        ]);
        let stdout = crate::common::succeeded(&r.output);
        (out, stdout)
    };
    let (a, stdout) = mc("7", "a");
    let (b, _) = mc("7", "b");
    let (c, _) = mc("8", "c");
    let csv = |d: &str| std::fs::read_to_string(Path::new(d).join("sweep.csv")).expect("csv");
    assert_eq!(csv(&a), csv(&b), "the same seed gives the same table");
    assert_ne!(csv(&a), csv(&c), "another seed draws other payloads");
    // A case is within the 1 mm tolerance exactly when its sag m g / Gd is (the margin above:
    // m* = 1e-3 Gd / g = 0.0408 kg, inside the drawn 0..0.08 kg).
    let limit = 1e-3 * gd(&v) / gravity();
    let rows = table(&a);
    let below = rows.iter().filter(|r| number(r, "payload") < limit).count();
    let within = rows
        .iter()
        .filter(|r| r["class"] == "within tolerance")
        .count();
    println!(
        "Monte-Carlo 24 cases, payload ~ U(0, 0.08) kg: {within} within 1 mm, {below} draws below T Gd / g = {limit:.6} kg ({:.1} s for three runs)",
        started.elapsed().as_secs_f64()
    );
    assert_eq!(within, below);
    assert!(0 < within && within < 24, "{within}");
    assert!(
        stdout.contains(&format!("({within}/24)")),
        "the printed fraction counts them: {stdout}"
    );
}

#[test]
fn a_spatial_sweep_refuses_a_planar_only_parameter_before_running() {
    let case = Case::new("spatial-sweep-planar-only");
    let (file, _) = payload_scenario(&case, "payload.json", |_| {});
    let out = case.path("sweep");
    let r = case.cosim(&[
        "sweep",
        "--scenario",
        &file,
        "--vary",
        "torque_noise=0:1:3",
        "--out",
        &out,
    ]);
    let stderr = String::from_utf8_lossy(&r.output.stderr);
    assert_eq!(r.output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--vary torque_noise") && stderr.contains("does not apply to spatial arms"),
        "{stderr}"
    );
    assert!(!Path::new(&out).join("cases.jsonl").exists());
}

/// One law's entry of a `leaderboard.json`.
fn entry<'a>(board: &'a Value, law: &str) -> &'a Value {
    board["entries"]
        .as_array()
        .expect("entries")
        .iter()
        .find(|e| e["controller"] == law)
        .unwrap_or_else(|| panic!("no {law} in the leaderboard"))
}

/// The criterion's `up` payload bracket of a leaderboard entry: (holds_at, fails_at).
fn payload_bracket(e: &Value) -> (f64, f64) {
    let m = e["margins"]
        .as_array()
        .expect("margins")
        .iter()
        .find(|m| m["param"] == "payload")
        .expect("a payload margin");
    let o = &m["up"]["outcome"];
    assert_eq!(o["kind"], "boundary", "{m}");
    (
        o["holds_at"].as_f64().expect("holds_at"),
        o["fails_at"].as_f64().expect("fails_at"),
    )
}

/// `cosim compare` on the paper's 3-D experiment, shortened (2 s runs: every impedance law here
/// is settled to within 1e-4 of the 1 mm tolerance by then, the 4 s file's nominal errors being
/// below 1e-11 m; 16 Monte-Carlo cases; the payload alone), so that it takes seconds rather
/// than the minutes of the full leaderboard. Theory: the paper's law resists an unmeasured
/// force with its inner stiffness Kp_ctrl Υ (docs/equations.md §3.4), so its payload margin is
/// T Kp_ctrl Υ / g; jt-impedance's is T Gd / g (module docs); pd-gravity does not implement the
/// target impedance and ranks after both. The Monte-Carlo success of jt-impedance counts the
/// draws below its margin (the same draws as `cosim sweep` with the same seed and --dist).
#[test]
fn compare_ranks_the_spatial_laws_with_margins_from_their_statics() {
    let case = Case::new("spatial-compare");
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenarios/panda7-paper.json"))
        .expect("shipped scenario");
    let mut v: Value = serde_json::from_str(&text).expect("parses");
    v["plant"]["model"] = json!(format!("{ROOT}/models/panda7.xml"));
    let file = case.write("paper.json", &v.to_string());
    let started = std::time::Instant::now();
    let (samples, seed, dist) = ("16", "3", "payload=uniform:0:0.08");
    let r = case.cosim(&[
        "compare",
        "--scenario",
        &file,
        "--controllers",
        "paper,jt-impedance,pd-gravity",
        "--params",
        "payload",
        "--dist",
        dist,
        "--samples",
        samples,
        "--seed",
        seed,
        "--duration",
        "2",
        "--out",
        &case.path("cmp"),
    ]);
    crate::common::succeeded(&r.output);
    let elapsed = started.elapsed().as_secs_f64();
    let board = crate::common::read_json(Path::new(&case.path("cmp")).join("leaderboard.json"));
    let g = gravity();
    let target: cosim::control::ImpedanceTarget<3> =
        serde_json::from_value(v["controller"]["target"].clone()).expect("target");
    let upsilon = target.factorise().expect("over-damped").upsilon()[(0, 0)];
    let kp = v["controller"]["kp_ctrl"].as_f64().expect("kp_ctrl");
    let tolerance = 1e-3;
    for (law, theory) in [
        ("paper", tolerance * kp * upsilon / g),
        ("jt-impedance", tolerance * gd(&v) / g),
    ] {
        let (holds, fails) = payload_bracket(entry(&board, law));
        println!(
            "compare {law}: payload margin [holds {holds:.6}, fails {fails:.6}] kg vs theory {theory:.6} kg"
        );
        // The leaderboard brackets to 1e-2 relative; the 2 s runs' residual transient is below
        // 1e-4 of the tolerance, so the theory lies inside the bracket to that.
        assert!(
            holds <= theory * (1.0 + 1e-4) && theory <= fails * (1.0 + 1e-4),
            "{law}: [{holds}, {fails}] vs {theory}"
        );
        assert!((0.5 * (holds + fails) - theory).abs() < 1e-2 * theory);
    }
    let rank = |law: &str| entry(&board, law)["rank"].as_u64().expect("rank");
    assert_eq!(
        (rank("paper"), rank("jt-impedance"), rank("pd-gravity")),
        (1, 2, 3)
    );
    assert_eq!(entry(&board, "pd-gravity")["criterion_applies"], false);
    // The same draws through cosim sweep.
    let out = case.path("draws");
    let r = case.cosim(&[
        "sweep",
        "--scenario",
        &file,
        "--samples",
        samples,
        "--seed",
        seed,
        "--dist",
        dist,
        "--out",
        &out,
    ]);
    crate::common::succeeded(&r.output);
    let draws: Vec<f64> = table(&out).iter().map(|r| number(r, "payload")).collect();
    // A case is within 1 mm exactly when its sag m g / Gd is (the 2 s runs settle to 1e-4 of
    // the tolerance: a draw that close to the boundary has a chance of 1e-4 · 16 / 2).
    let limit = tolerance * gd(&v) / g;
    let below = draws.iter().filter(|m| **m <= limit).count();
    let success = &entry(&board, "jt-impedance")["success"];
    println!(
        "compare jt-impedance Monte-Carlo: {}/{} within 1 mm, {below} draws below T Gd / g; paper {}/{} ({elapsed:.1} s)",
        success["k"],
        success["n"],
        entry(&board, "paper")["success"]["k"],
        entry(&board, "paper")["success"]["n"]
    );
    assert_eq!(success["k"].as_u64(), Some(below as u64));
    assert_eq!(entry(&board, "paper")["success"]["k"].as_u64(), Some(16));
}
