//! Hostile studies: MuJoCo's disable flags, studies that would present a wrong answer as
//! valid, arguments that would run forever or twice, and what new users tripped over. Beside
//! `hostile_inputs` (inputs a run cannot hold) and `outputs::hostile_outputs` (outputs turned
//! against the user). Every case runs the real `cosim` binary in its own temporary directory ([`common::Case`]); refusals are judged
//! by `Run::rejects` (exit 2, the message naming the field or value, no panic, no outputs).
//! Runs that must succeed use the 0.05 s scenario of `Case::scenario`.

use crate::common;
use crate::common::{Case, Run, quick, read_json, succeeds, sweep_ok};
use serde_json::json;

/// planar3.xml with `<flag contact="disable"/>` extended by `flags` (MJCF attributes).
fn planar3_flags(c: &Case, name: &str, flags: &str) -> String {
    c.planar3_with(
        name,
        r#"<flag contact="disable"/>"#,
        &format!(r#"<flag contact="disable" {flags}/>"#),
    )
}

/// The short scenario on `model`.
fn scenario_on(c: &Case, name: &str, model: &str) -> String {
    let m = model.to_string();
    c.scenario(name, move |v| v["plant"]["model"] = json!(m))
}

fn stdout(r: &Run) -> String {
    String::from_utf8_lossy(&r.output.stdout).into_owned()
}

fn stderr(r: &Run) -> String {
    String::from_utf8_lossy(&r.output.stderr).into_owned()
}

/// The `summary.json` of a run into `<case>/out`.
fn summary(c: &Case) -> serde_json::Value {
    read_json(c.dir.join("out/summary.json"))
}

fn features(sum: &serde_json::Value) -> Vec<String> {
    sum["unknown_to_controller"]
        .as_array()
        .expect("unknown_to_controller")
        .iter()
        .map(|u| u["feature"].as_str().unwrap_or_default().to_string())
        .collect()
}

// =============================================================================================
// Class 4: MuJoCo's disable flags (2.2.2 `mjtDisableBit`) in the plant features and --strict.

#[test]
fn gravity_disabled_reaches_the_plant_and_the_controller_model() {
    // The controller is given the plant's nominal gravity (scenario docs): with
    // <flag gravity="disable"/> that is none, as MuJoCo applies none. Formerly both
    // read opt.gravity, so the law compensated 9.81 m/s² that MuJoCo never applied, and
    // nothing said so.
    let c = Case::new("s_flag_gravity");
    let m = planar3_flags(&c, "arm.xml", r#"gravity="disable""#);
    let s = scenario_on(&c, "s.json", &m);
    let out = c.path("out");
    let r = c.cosim(&[
        "run",
        "--scenario",
        &s,
        "--out",
        &out,
        "--no-figures",
        "--strict",
    ]);
    succeeds(&r);
    let sum = summary(&c);
    assert_eq!(
        sum["reproduce"]["plant_params"]["gravity"],
        json!([0.0, 0.0])
    );
    assert_eq!(
        sum["reproduce"]["controller_params"]["gravity"],
        json!([0.0, 0.0])
    );
    assert!(features(&sum).is_empty(), "{}", stdout(&r));
}

#[test]
fn strict_refuses_passive_disabled_against_a_controller_model_with_damping() {
    // Plant and controller model both say damping 5 N m s/rad at joint 1, but <flag passive="disable"/>
    // means MuJoCo applies none: the controller's damping is not the plant's. (Formerly
    // the plant's damping was read as 5 and nothing was reported.)
    let c = Case::new("s_flag_passive_strict");
    let damped = c.planar3_with("damped.xml", r#"damping="0""#, r#"damping="5""#);
    let text = std::fs::read_to_string(&damped).unwrap();
    let off = c.write(
        "off.xml",
        &text.replacen(
            r#"<flag contact="disable"/>"#,
            r#"<flag contact="disable" passive="disable"/>"#,
            1,
        ),
    );
    // Joint 1 only: one item, so the message does not repeat a clause per joint.
    let params = c.params("ctrl.json", |v| v["links"][0]["damping"] = json!(5.0));
    let s = c.scenario("s.json", |v| {
        v["plant"]["model"] = json!(off);
        v["controller_model"] = json!(params);
    });
    let out = c.path("out");
    c.cosim(&[
        "run",
        "--scenario",
        &s,
        "--out",
        &out,
        "--no-figures",
        "--strict",
    ])
    .rejects(&[
        "damping (joint1)",
        "the plant's joint damping is 0 N m s/rad",
        r#"<flag passive="disable"/>"#,
        "the controller's model has 5",
    ]);
}

#[test]
fn strict_refuses_actuation_disabled() {
    let c = Case::new("s_flag_actuation");
    let m = planar3_flags(&c, "arm.xml", r#"actuation="disable""#);
    let s = scenario_on(&c, "s.json", &m);
    let out = c.path("out");
    c.cosim(&[
        "run",
        "--scenario",
        &s,
        "--out",
        &out,
        "--no-figures",
        "--strict",
    ])
    .rejects(&[
        "actuation disabled (model)",
        "MuJoCo applies no actuator force",
    ]);
}

#[test]
fn with_actuation_disabled_the_log_shows_no_applied_torque() {
    // Without --strict the run goes ahead, reports the flag, and logs what MuJoCo applied:
    // nothing (mj_fwdActuation zeroes qfrc_actuator), while tau keeps what was commanded.
    let c = Case::new("s_flag_actuation_log");
    let m = planar3_flags(&c, "arm.xml", r#"actuation="disable""#);
    let s = c.scenario("s.json", |v| {
        v["plant"]["model"] = json!(m);
        quick(v);
    });
    let r = c.run_scenario(&s);
    // The arm falls under gravity with no torque: the run may stop (exit 1) or complete.
    assert!(
        matches!(r.output.status.code(), Some(0 | 1)),
        "{}",
        stderr(&r)
    );
    assert!(stdout(&r).contains("actuation disabled"), "{}", stdout(&r));
    assert!(features(&summary(&c)).contains(&"actuation disabled".to_string()));
    let csv = std::fs::read_to_string(c.dir.join("out/timeseries.csv")).expect("csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (app, cmd) = (col("tauapp1"), col("tau1"));
    let mut rows = 0;
    let mut commanded = 0.0_f64;
    for l in lines {
        let f: Vec<f64> = l
            .split(',')
            .map(|x| x.parse().unwrap_or(f64::NAN))
            .collect();
        assert_eq!(f[app], 0.0, "tauapp1 must be exactly 0: {l}");
        commanded = commanded.max(f[cmd].abs());
        rows += 1;
    }
    assert!(rows > 10);
    // The paper law holds the arm against gravity: it commands hundreds of N m at joint 1.
    assert!(commanded > 100.0, "{commanded}");
}

#[test]
fn passive_disabled_removes_the_plant_damping_from_the_report() {
    // damping 5 on every joint: reported against the Table I controller (damping 0) when
    // MuJoCo applies it, not when <flag passive="disable"/> removes passive forces.
    let c = Case::new("s_flag_passive");
    let damped = c.planar3_with("damped.xml", r#"damping="0""#, r#"damping="5""#);
    let text = std::fs::read_to_string(&damped).unwrap();
    let off = c.write(
        "off.xml",
        &text.replacen(
            r#"<flag contact="disable"/>"#,
            r#"<flag contact="disable" passive="disable"/>"#,
            1,
        ),
    );
    let s_on = scenario_on(&c, "on.json", &damped);
    let s_off = scenario_on(&c, "off.json", &off);
    let out = c.path("out");
    let on = c.cosim(&["run", "--scenario", &s_on, "--out", &out, "--no-figures"]);
    succeeds(&on);
    assert!(features(&summary(&c)).contains(&"damping".to_string()));
    let r = c.cosim(&[
        "run",
        "--scenario",
        &s_off,
        "--out",
        &out,
        "--no-figures",
        "--strict",
    ]);
    succeeds(&r);
    assert!(features(&summary(&c)).is_empty(), "{}", stdout(&r));
}

#[test]
fn constraint_disabled_drops_the_joint_limits_from_the_report() {
    // <flag constraint="disable"/> turns off every constraint, limits included: a limited
    // joint is no longer stopped, so there is nothing to report (and --strict runs).
    let c = Case::new("s_flag_constraint");
    let m = c.planar3_with(
        "lim.xml",
        r#"<joint name="joint3"/>"#,
        r#"<joint name="joint3" limited="true" range="-3 3"/>"#,
    );
    let text = std::fs::read_to_string(&m).unwrap();
    let off = c.write(
        "off.xml",
        &text.replacen(
            r#"<flag contact="disable"/>"#,
            r#"<flag contact="disable" constraint="disable"/>"#,
            1,
        ),
    );
    let s = scenario_on(&c, "lim.json", &m);
    let s_off = scenario_on(&c, "off.json", &off);
    let out = c.path("out");
    c.cosim(&[
        "run",
        "--scenario",
        &s,
        "--out",
        &out,
        "--no-figures",
        "--strict",
    ])
    .rejects(&["joint limits (joint3)"]);
    let r = c.cosim(&[
        "run",
        "--scenario",
        &s_off,
        "--out",
        &out,
        "--no-figures",
        "--strict",
    ]);
    succeeds(&r);
}

// =============================================================================================
// Class 5: studies that would present a wrong answer as valid.

/// The short scenario with two force variants.
fn with_variants(v: &mut serde_json::Value) {
    quick(v);
    let f = v["forces"].clone();
    v["forces"] = json!([]);
    v["variants"] = json!([{"label": "a", "forces": f}, {"label": "b", "forces": f}]);
}

#[test]
fn margin_of_a_scenario_with_variants() {
    let c = Case::new("s_margin_variants");
    let s = c.scenario("s.json", with_variants);
    c.cosim(&[
        "margin",
        "--scenario",
        &s,
        "--param",
        "payload",
        "--criterion",
        "stable",
    ])
    .rejects(&[
        "s.json: the scenario has 2 variants; a margin search runs one scenario per case",
        "remove `variants`",
    ]);
}

#[test]
fn compare_of_a_scenario_with_variants() {
    let c = Case::new("s_compare_variants");
    let s = c.scenario("s.json", with_variants);
    c.cosim(&[
        "compare",
        "--scenario",
        &s,
        "--controllers",
        "paper,jt-impedance",
        "--params",
        "payload",
        "--samples",
        "2",
    ])
    .rejects(&["s.json: the scenario has 2 variants; a comparison runs one scenario per case"]);
}

#[test]
fn margin_precision_it_cannot_reach() {
    let c = Case::new("s_margin_1e-300");
    let s = c.scenario("s.json", quick);
    c.cosim(&[
        "margin",
        "--scenario",
        &s,
        "--param",
        "payload",
        "--criterion",
        "stable",
        "--precision",
        "1e-300",
    ])
    .rejects(&[
        "--precision 1e-300",
        "cannot bracket a boundary that closely",
        "expected 1e-12 to 1",
    ]);
}

#[test]
fn compare_precision_it_cannot_reach() {
    let c = Case::new("s_compare_1e-300");
    let s = c.scenario("s.json", quick);
    c.cosim(&[
        "compare",
        "--scenario",
        &s,
        "--params",
        "payload",
        "--precision",
        "1e-300",
    ])
    .rejects(&["--precision 1e-300", "expected 1e-12 to 1"]);
}

#[test]
fn resume_after_the_criteria_file_was_edited() {
    let c = Case::new("s_res_criteria");
    let s = c.scenario("s.json", quick);
    let crit = c.write("crit.json", r#"{"transient": 0.5, "joint_speed": 50}"#);
    let out = c.path("out");
    let args = ["--vary", "payload=0:1:2", "--criteria", &crit];
    sweep_ok(&c, &s, &out, &args);
    c.write("crit.json", r#"{"transient": 0.01, "joint_speed": 50}"#);
    let mut resume = vec!["sweep", "--scenario", &s, "--out", &out];
    resume.extend_from_slice(&args);
    resume.push("--resume");
    c.cosim(&resume).rejects(&[
        "--resume:",
        "describes another sweep than this one: the criteria differ (transient 0.5 vs 0.01)",
    ]);
}

#[test]
fn merge_shards_judged_under_different_criteria() {
    let c = Case::new("s_merge_criteria");
    let s = c.scenario("s.json", quick);
    let (a, b) = (c.path("a"), c.path("b"));
    let g = ["--vary", "payload=0:1:2"];
    sweep_ok(
        &c,
        &s,
        &a,
        &[g[0], g[1], "--shard", "1/2", "--tolerance", "1e-3"],
    );
    sweep_ok(
        &c,
        &s,
        &b,
        &[g[0], g[1], "--shard", "2/2", "--tolerance", "2e-3"],
    );
    let out = c.path("merged");
    c.cosim(&["merge", &a, &b, "--out", &out]).rejects(&[
        "belongs to another sweep than",
        "the criteria differ (tolerance 0.001 vs 0.002 m)",
    ]);
}

/// Two shards of payload=0:1:3 in `a` (1/2: cases 0, 2) and `b` (2/2: case 1).
fn two_shards(c: &Case) -> (String, String) {
    let s = c.scenario("s.json", quick);
    let (a, b) = (c.path("a"), c.path("b"));
    sweep_ok(c, &s, &a, &["--vary", "payload=0:1:3", "--shard", "1/2"]);
    sweep_ok(c, &s, &b, &["--vary", "payload=0:1:3", "--shard", "2/2"]);
    (a, b)
}

/// Appends `row` (one journal line edited by `edit`) to shard `dir`'s journal, taking line 1
/// of `from`'s journal as the template.
fn forge(
    from: &str,
    from_shard: &str,
    dir: &str,
    shard: &str,
    edit: impl FnOnce(&mut serde_json::Value),
) {
    let src = std::path::Path::new(from).join(format!("shard-{from_shard}.jsonl"));
    let text = std::fs::read_to_string(src).expect("journal");
    let mut row: serde_json::Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    edit(&mut row);
    let dst = std::path::Path::new(dir).join(format!("shard-{shard}.jsonl"));
    let mut j = std::fs::read_to_string(&dst).expect("journal");
    j.push_str(&format!("{row}\n"));
    std::fs::write(dst, j).unwrap();
}

#[test]
fn merge_a_forged_row_outside_the_grid() {
    let c = Case::new("s_merge_outside");
    let (a, b) = two_shards(&c);
    forge(&a, "1-of-2", &a, "1-of-2", |r| r["case"] = json!(99));
    let out = c.path("merged");
    c.cosim(&["merge", &a, &b, "--out", &out])
        .rejects(&["shard-1-of-2.jsonl line 3: case 99 is outside the grid of 3 cases (0 to 2)"]);
}

#[test]
fn merge_a_row_in_the_wrong_shard() {
    let c = Case::new("s_merge_wrong_shard");
    let (a, b) = two_shards(&c);
    // A row of shard 1/2 (case 0 or 2, whichever finished first), copied into shard 2/2's.
    forge(&a, "1-of-2", &b, "2-of-2", |_| {});
    let out = c.path("merged");
    c.cosim(&["merge", &a, &b, "--out", &out]).rejects(&[
        "shard-2-of-2.jsonl line 2: case",
        "does not belong to shard 2/2",
    ]);
}

#[test]
fn merge_a_duplicate_row() {
    let c = Case::new("s_merge_duplicate");
    let (a, b) = two_shards(&c);
    forge(&a, "1-of-2", &a, "1-of-2", |_| {});
    let out = c.path("merged");
    c.cosim(&["merge", &a, &b, "--out", &out])
        .rejects(&["shard-1-of-2.jsonl line 3: case", "is already in the merge"]);
}

#[test]
fn merge_a_row_whose_parameters_are_not_its_case() {
    let c = Case::new("s_merge_params");
    let (a, b) = two_shards(&c);
    let p = std::path::Path::new(&a).join("shard-1-of-2.jsonl");
    let text = std::fs::read_to_string(&p).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut row: serde_json::Value = serde_json::from_str(&lines[0]).unwrap();
    row["params"] = json!([["payload", 7.5]]);
    lines[0] = row.to_string();
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
    let out = c.path("merged");
    c.cosim(&["merge", &a, &b, "--out", &out]).rejects(&[
        "shard-1-of-2.jsonl line 1: case",
        "has parameters [(\"payload\", 7.5)], but the grid's case",
    ]);
}

#[test]
fn sweep_peak_torque_limit_without_a_torque_limit() {
    let c = Case::new("s_peak_limit");
    let s = c.scenario("s.json", quick);
    let crit = c.write("crit.json", r#"{"peak_torque": "limit"}"#);
    let out = c.path("out");
    c.cosim(&[
        "sweep",
        "--scenario",
        &s,
        "--out",
        &out,
        "--vary",
        "payload=0:1:2",
        "--criteria",
        &crit,
    ])
    .rejects(&[
        "\"peak_torque\": \"limit\" cannot be judged: the scenario has no torque limit",
        "give a bound in N m",
    ]);
}

#[test]
fn sweep_peak_torque_limit_with_a_torque_limit_runs() {
    // The control case: with a torque_limit the criterion is measurable and the sweep runs.
    let c = Case::new("s_peak_limit_ok");
    let s = c.scenario("s.json", |v| {
        quick(v);
        v["torque_limit"] = json!(5000);
    });
    let crit = c.write("crit.json", r#"{"peak_torque": "limit"}"#);
    let out = c.path("out");
    sweep_ok(
        &c,
        &s,
        &out,
        &["--vary", "payload=0:1:2", "--criteria", &crit],
    );
}

#[test]
fn montecarlo_whose_delays_all_exceed_the_run() {
    // 0.05 s = 50 control ticks; every drawn delay is 60 to 70 ticks.
    let c = Case::new("s_mc_delays");
    let s = c.scenario("s.json", quick);
    let out = c.path("out");
    c.cosim(&[
        "sweep",
        "--scenario",
        &s,
        "--out",
        &out,
        "--samples",
        "4",
        "--dist",
        "delay=uniform-int:60:70",
    ])
    .rejects(&[
        "--dist delay: 4 of 4 drawn delays are not shorter than the run (50 control ticks",
        "expected draws from 0 to 49",
    ]);
}

// =============================================================================================
// Class 7 (part): counts that run forever, a law given twice, ragged ignored gains.

#[test]
fn bench_reps_u64_max() {
    let c = Case::new("s_bench_reps");
    let s = c.scenario("s.json", quick);
    c.cosim(&["bench", "--scenario", &s, "--reps", "18446744073709551615"])
        .rejects(&["--reps 18446744073709551615: expected 1 to 1000 repetitions"]);
}

#[test]
fn bench_steps_u64_max_is_a_bench_argument_error() {
    let c = Case::new("s_bench_steps");
    let s = c.scenario("s.json", quick);
    let r = c.cosim(&["bench", "--scenario", &s, "--steps", "18446744073709551615"]);
    assert!(!stderr(&r).contains("duration"), "{}", stderr(&r));
    r.rejects(&["--steps 18446744073709551615: expected 1 to 10000000 physics steps"]);
}

#[test]
fn run_the_same_controller_twice() {
    let c = Case::new("s_run_paper_paper");
    let s = c.scenario("s.json", quick);
    let out = c.path("out");
    c.cosim(&[
        "run",
        "--scenario",
        &s,
        "--out",
        &out,
        "--controller",
        "paper,jt-impedance,paper",
    ])
    .rejects(&["--controller paper,jt-impedance,paper: paper is given twice"]);
}

#[test]
fn a_ragged_gain_the_law_ignores() {
    // pd-gravity uses only kp_joint and kd_joint; a kv of rows [1, 0] and [0] is still a typo.
    let c = Case::new("s_ragged_kv");
    let s = c.scenario("s.json", |v| {
        quick(v);
        v["controller"]["kind"] = json!("pd-gravity");
        v["controller"]["kv"] = json!([[1.0, 0.0], [0.0]]);
    });
    c.run_scenario(&s).rejects(&[
        "kv",
        "expected a 1×1 matrix (1 rows of 1) for a 3-joint arm",
    ]);
}

#[test]
fn a_ragged_joint_gain_under_the_paper_law() {
    let c = Case::new("s_ragged_kp_joint");
    let s = c.scenario("s.json", |v| {
        quick(v);
        v["controller"]["kp_joint"] = json!([[1.0, 0.0, 0.0], [0.0, 1.0], [0.0, 0.0, 1.0]]);
    });
    c.run_scenario(&s)
        .rejects(&["kp_joint", "row 1 has 2 values: expected a 3×3 matrix"]);
}

#[test]
fn vary_a_one_value_list() {
    // `--vary payload=1` is the list [1]: one case.
    let c = Case::new("s_vary_one");
    let s = c.scenario("s.json", quick);
    let out = c.path("out");
    sweep_ok(&c, &s, &out, &["--vary", "payload=1"]);
    let json = read_json(c.dir.join("out/sweep.json"));
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0]["params"], json!([["payload", 1.0]]));
}

// =============================================================================================
// New-user findings.

#[test]
fn a_completed_run_of_a_law_without_z_says_so() {
    let c = Case::new("s_no_z");
    let s = c.scenario("s.json", quick);
    let out = c.path("out");
    let r = c.cosim(&[
        "run",
        "--scenario",
        &s,
        "--out",
        &out,
        "--no-figures",
        "--controller",
        "jt-impedance",
    ]);
    succeeds(&r);
    let line = stdout(&r)
        .lines()
        .find(|l| l.contains("max |z|"))
        .expect("a max |z| line")
        .to_string();
    assert!(line.contains("n/a (law has no z)"), "{line}");
    assert!(!stdout(&r).contains("stopped before"), "{}", stdout(&r));
}

/// planar3.xml with every link laid along its frame's +y instead of +x (the same arm, each
/// link frame turned by −90°): `next`, the centres of mass and the tip all along y.
fn planar3_along_y(c: &Case, name: &str) -> String {
    let mut t = common::planar3_text();
    for x in ["1.6", "1.3", "0.7", "0.8", "0.65", "0.35"] {
        t = t
            .replace(&format!("\"0 0 0 {x} 0 0\""), &format!("\"0 0 0 0 {x} 0\""))
            .replace(&format!("pos=\"{x} 0 0\""), &format!("pos=\"0 {x} 0\""));
    }
    assert!(!t.contains("1.6 0 0"), "every link turned");
    c.write(name, &t)
}

#[test]
fn pd_gravity_targets_x0_when_the_links_point_along_y() {
    // The Section IV start on the arm with links along +y: q1 is the Table I q1 − π/2 (the
    // segment directions, hence the tip [0.4, 2.0] = x0, are the same). pd-gravity's target
    // posture is the IK of x0 with link 3's segment direction from q0, so it is q0 itself (to
    // the 1e-6 rad the q0 decimals carry) and, with no force and exact gravity compensation,
    // the arm stays put. Formerly the glue passed link 3's frame angle (−π/2) as its
    // segment direction: a target with link 3 pointing down, and the arm swung away.
    let c = Case::new("s_pd_along_y");
    let m = planar3_along_y(&c, "arm_y.xml");
    let q1 = 1.022148 - std::f64::consts::FRAC_PI_2;
    let s = c.scenario("s.json", |v| {
        quick(v);
        v["plant"]["model"] = json!(m);
        v["controller_model"] = json!("from-mjcf");
        v["controller"]["kind"] = json!("pd-gravity");
        v["initial"] = json!({"q": [q1, 1.609267, -2.631415]});
        v["forces"] = json!([]);
        v["duration"] = json!(0.2);
    });
    let r = c.run_scenario(&s);
    succeeds(&r);
    let sum = summary(&c);
    let exc: Vec<f64> = sum["metrics"]["max_joint_excursion"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    println!("max joint excursion {exc:?} rad");
    // Measured 7.7e-8 rad; 1e-6 rad is the resolution of the q0 decimals (the target is q0 to
    // that), while the old target swung the arm by radians.
    assert!(exc.iter().all(|e| *e < 1e-6), "{exc:?}");
}

#[test]
fn compare_refuses_a_law_that_cannot_start_before_computing_the_others() {
    // pd-gravity has no posture at x0 = [2.5, 1] with link 3 pointing along −x (its direction
    // in initial.q): the wrist would be 3.34 m out, beyond links 1-2's 2.9 m. compare used to
    // search the other laws first, then print the message twice (a chained source).
    let c = Case::new("s_compare_pd_reach");
    let s = c.scenario("s.json", |v| {
        quick(v);
        v["initial"] = json!({"q": [0.0, 0.5, 2.6]});
        v["controller"]["x0"] = json!([2.5, 1.0]);
    });
    let out = c.path("out");
    c.cosim(&[
        "compare",
        "--scenario",
        &s,
        "--params",
        "payload",
        "--samples",
        "2",
        "--out",
        &out,
    ])
    .rejects(&[
        "pd-gravity:",
        "the posture at x0: tip [2.5, 1] is out of reach",
        "would be 3.3435 m from the base",
    ]);
    assert!(!c.dir.join("out/leaderboard.json").exists());
}

/// `cosim verify --model m --json`: (exit code, report).
fn verify_json(c: &Case, model: &str) -> (Option<i32>, serde_json::Value) {
    let r = c.cosim(&["verify", "--model", model, "--json"]);
    let v = serde_json::from_str(&stdout(&r))
        .unwrap_or_else(|e| panic!("{e}\n{}\n{}", stdout(&r), stderr(&r)));
    (r.output.status.code(), v)
}

fn check<'a>(report: &'a serde_json::Value, prefix: &str) -> &'a serde_json::Value {
    report["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["quantity"].as_str().unwrap().starts_with(prefix))
        .unwrap_or_else(|| panic!("no check {prefix}: {report}"))
}

#[test]
fn verify_samples_a_limited_joint_inside_its_range() {
    // joint2 limited to ±1 rad: states with |q2| > 1 put the limit's constraint force into
    // MuJoCo's inverse dynamics, and the correct model "failed" (formerly: 1.04e4 N m on a
    // reacher with ±3 rad joints). Sampled inside the range the check is round-off again.
    let c = Case::new("s_verify_range");
    let m = c.planar3_with(
        "lim.xml",
        r#"<joint name="joint2"/>"#,
        r#"<joint name="joint2" limited="true" range="-1 1"/>"#,
    );
    let (_, v) = verify_json(&c, &m);
    let inv = check(&v, "inverse dynamics");
    assert_eq!(inv["pass"], json!(true), "{inv}");
    for name in ["mass matrix", "gravity", "tip Jacobian"] {
        assert_eq!(check(&v, name)["pass"], json!(true), "{name}");
    }
}

#[test]
fn verify_names_an_unactuated_joint_not_contacts_or_actuator_limits() {
    // No motor on joint3, contacts possible and a ctrlrange on motor1: the open-loop check
    // cannot run for want of an actuator, which is what the likely causes must say (formerly
    // they listed every plant feature instead: contacts and actuator limits).
    let c = Case::new("s_verify_unactuated");
    let t = common::planar3_text()
        .replacen(r#"<motor name="motor3" joint="joint3"/>"#, "", 1)
        .replacen(r#"<flag contact="disable"/>"#, "", 1)
        .replacen(
            r#"contype="0" conaffinity="0""#,
            r#"contype="1" conaffinity="1""#,
            1,
        )
        .replacen(
            r#"<motor name="motor1" joint="joint1"/>"#,
            r#"<motor name="motor1" joint="joint1" ctrllimited="true" ctrlrange="-5000 5000"/>"#,
            1,
        );
    let m = c.write("unact.xml", &t);
    let (code, v) = verify_json(&c, &m);
    assert_eq!(code, Some(1), "{v}");
    let features: Vec<&str> = v["plant_features"]
        .as_array()
        .unwrap()
        .iter()
        .map(|u| u["feature"].as_str().unwrap())
        .collect();
    assert!(features.contains(&"contacts") && features.contains(&"actuator limits"));
    let causes: Vec<&str> = v["causes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert!(
        causes
            .iter()
            .any(|c| c.contains("joint 'joint3' has no <motor>")),
        "{causes:?}"
    );
    // The actuators' limits cannot explain a check that never ran nor the inverse dynamics
    // (which has no actuators); contacts only the inverse dynamics, if that failed (links 1
    // and 3 touch in some random states).
    assert!(
        causes.iter().all(|c| !c.starts_with("actuator limits")),
        "{causes:?}"
    );
    let inverse_failed = check(&v, "inverse dynamics")["pass"] == json!(false);
    assert_eq!(
        causes.iter().any(|c| c.starts_with("contacts")),
        inverse_failed,
        "{causes:?}"
    );
}

#[test]
fn the_realized_impedance_probe_reports_its_saturation() {
    // torque_limit 300 N m: the probe's 20 ms force steps ask for ~5 kN m (measured 5191 N m)
    // and sit on the limit on 3.9 % of its ticks; that must be reported, with a warning, and
    // not only the main run's own fraction.
    let c = Case::new("s_probe_saturation");
    let s = c.scenario("s.json", |v| {
        v["analysis"] = json!({"realized_impedance": true, "null_space_audit": false});
        v["torque_limit"] = json!(300);
    });
    let r = c.run_scenario(&s);
    succeeds(&r);
    let ri = &summary(&c)["analysis"]["realized_impedance"];
    let f = ri["saturated_fraction"]
        .as_f64()
        .unwrap_or_else(|| panic!("{ri}"));
    // Measured 0.039: the bounds only ask that saturation is seen and is a minority of the
    // 8 s probe; the printed 3.9 % below is a golden value (regenerate: `cosim run` on this
    // scenario prints it under "realized-impedance probe at the torque limit").
    assert!(f > 0.01 && f < 0.2, "{f}");
    assert!(ri["peak_commanded_torque"].as_f64().unwrap() > 300.0);
    let out = stdout(&r);
    assert!(
        out.contains("realized-impedance probe at the torque limit (% of ticks) 3.9"),
        "{out}"
    );
    assert!(
        out.contains("the probe saturated the actuators on 3.9 % of its ticks"),
        "{out}"
    );
}

#[test]
fn run_lists_every_plant_problem_at_once() {
    // A position servo on joint2, no motor on joint3, and joint2 limited to ±1 rad where the
    // scenario starts it at 1.609 rad: run used to name the actuators only, then (once they
    // were fixed) the posture, then (with --strict) the limit, one per attempt.
    let c = Case::new("s_run_all_problems");
    let t = common::planar3_text()
        .replacen(r#"<motor name="motor3" joint="joint3"/>"#, "", 1)
        .replacen(
            r#"<motor name="motor2" joint="joint2"/>"#,
            r#"<position name="motor2" joint="joint2" kp="10"/>"#,
            1,
        )
        .replacen(
            r#"<joint name="joint2"/>"#,
            r#"<joint name="joint2" limited="true" range="-1 1"/>"#,
            1,
        );
    let m = c.write("arm.xml", &t);
    let s = scenario_on(&c, "s.json", &m);
    let out = c.path("out");
    let r = c.cosim(&[
        "run",
        "--scenario",
        &s,
        "--out",
        &out,
        "--no-figures",
        "--strict",
    ]);
    let e = stderr(&r);
    for needle in [
        "actuator 'motor2' has a bias",
        "joint 'joint3' has no <motor> actuator",
        "joint 'joint2' starts at q[1] = 1.609",
        "strict: the plant has 1 feature(s) the controller's model lacks: joint limits (joint2)",
    ] {
        assert!(e.contains(needle), "lacks {needle:?}: {e}");
    }
    // Listed after the file once, not once per item.
    r.rejects(&["arm.xml"]);
}

#[test]
fn run_takes_the_tip_site_as_verify_does() {
    let c = Case::new("s_run_tip_site");
    let m = c.planar3_with(
        "arm.xml",
        r#"<site name="tip" pos="0.7 0 0""#,
        r#"<site name="hand" pos="0.7 0 0""#,
    );
    let s = scenario_on(&c, "s.json", &m);
    let out = c.path("out");
    // The scenario's default site "tip" is not there ...
    c.cosim(&["run", "--scenario", &s, "--out", &out, "--no-figures"])
        .rejects(&["plant.tip_site", "tip"]);
    // ... and --tip-site names the one that is, as in verify.
    let r = c.cosim(&[
        "run",
        "--scenario",
        &s,
        "--out",
        &out,
        "--no-figures",
        "--tip-site",
        "hand",
    ]);
    succeeds(&r);
    assert_eq!(
        summary(&c)["reproduce"]["scenario"]["plant"]["tip_site"],
        json!("hand")
    );
    // The page's Reproduce command keeps the flag.
    let page = std::fs::read_to_string(c.dir.join("out/report.html")).expect("report.html");
    assert!(page.contains("--tip-site hand"));
}
