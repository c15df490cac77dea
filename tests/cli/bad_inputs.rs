//! Bad-input corpus: every input a user touches (MJCF files, controller-model JSON, scenario
//! JSON, command-line arguments), each wrong in one way, fed to the real `cosim` binary.
//!
//! Every case runs in its own temporary working directory (so a `MUJOCO_LOG.TXT` that MuJoCo's
//! default handlers would write there is visible) with absolute paths to inputs written into it,
//! and asserts through [`Run::rejects`]:
//! - exit code 2 (the README's "bad input, nothing is simulated"; clap uses 2 as well);
//! - stderr names the file, the field or value, and what was expected (per-case substrings,
//!   picked from the real messages);
//! - no panic text and no backtrace hint on stdout or stderr;
//! - the message does not repeat itself (an error chain printing the same cause twice);
//! - no `MUJOCO_LOG.TXT` in the working directory;
//! - no `summary.json` / `timeseries.csv` anywhere under it, and nothing on stdout that looks
//!   like a successful run.
//!
//! Groups: MJCF files, controller-model JSON, scenario JSON, command line, and the arguments of
//! `cosim sweep` / `cosim merge`.

use std::path::Path;

use crate::common::{Case, ROOT, Run, planar3_text};
use serde_json::json;

// =============================================================================================
// MJCF files (through `cosim verify --model`, which names the MJCF file itself, and through a
// scenario's plant.model for what only `run` checks).

#[test]
fn mjcf_missing_file() {
    let c = Case::new("mjcf_missing");
    let m = c.path("nope.xml");
    c.cosim(&["verify", "--model", &m])
        .rejects(&["nope.xml", "file not found"]);
}

#[test]
fn mjcf_empty_file() {
    let c = Case::new("mjcf_empty");
    let m = c.write("empty.xml", "\n");
    c.cosim(&["verify", "--model", &m]).rejects(&[
        "empty.xml",
        "the file is empty",
        "expected an MJCF document",
    ]);
}

#[test]
fn mjcf_malformed_xml() {
    let c = Case::new("mjcf_malformed");
    let m = c.write("broken.xml", "<mujoco>\n<worldbody>\n<body>\n</mujoco>\n");
    c.cosim(&["verify", "--model", &m]).rejects(&[
        "broken.xml",
        "XML_ERROR",
        "Line number=3",
        "expected well-formed XML",
    ]);
}

#[test]
fn mjcf_binary_garbage() {
    let c = Case::new("mjcf_binary");
    std::fs::write(c.dir.join("garbage.xml"), [0u8, 159, 146, 150, 1, 2]).expect("write");
    let m = c.path("garbage.xml");
    c.cosim(&["verify", "--model", &m])
        .rejects(&["garbage.xml", "expected an MJCF document"]);
}

#[test]
fn mjcf_wrong_root_element() {
    let c = Case::new("mjcf_root");
    let m = c.write("scene.xml", "<scene><worldbody/></scene>\n");
    c.cosim(&["verify", "--model", &m]).rejects(&[
        "scene.xml",
        "'scene'",
        "expected a <mujoco> (MJCF) or <robot> (URDF) root element",
    ]);
}

#[test]
fn mjcf_model_without_joints() {
    let c = Case::new("mjcf_nojoints");
    let m = c.write("nothing.xml", "<mujoco/>\n");
    c.cosim(&["verify", "--model", &m]).rejects(&[
        "nothing.xml",
        "the model has 0 joint(s)",
        "needs at least 2 hinges",
    ]);
}

#[test]
fn mjcf_inertia_mujoco_rejects() {
    let c = Case::new("mjcf_inertia");
    let m = c.planar3_with(
        "inertia.xml",
        "diaginertia=\"25 25 50\"",
        "diaginertia=\"1 1 50\"",
    );
    c.cosim(&["verify", "--model", &m]).rejects(&[
        "inertia.xml",
        "inertia must satisfy A + B >= C",
        "Object name = link1",
        "line = ",
    ]);
}

#[test]
fn mjcf_range_without_limited() {
    let c = Case::new("mjcf_range");
    // planar3's default class says limited="false"; drop it so the range stands alone.
    let text = planar3_text()
        .replacen(" limited=\"false\"", "", 1)
        .replacen(
            "<joint name=\"joint2\"/>",
            "<joint name=\"joint2\" range=\"-1 1\"/>",
            1,
        );
    let m = c.write("range.xml", &text);
    c.cosim(&["verify", "--model", &m]).rejects(&[
        "range.xml",
        "joint has `range` but not `limited`",
        "Object name = joint2",
        "specify `limited` explicitly",
    ]);
}

#[test]
fn mjcf_no_end_effector_site() {
    let c = Case::new("mjcf_nosite");
    let m = c.planar3_with("nosite.xml", "<site name=\"tip\"", "<site name=\"marker\"");
    c.cosim(&["verify", "--model", &m]).rejects(&[
        "nosite.xml",
        "no site named 'tip'",
        "the model has: marker",
    ]);
}

#[test]
fn mjcf_free_joint() {
    let c = Case::new("mjcf_free");
    let m = c.planar3_with(
        "free.xml",
        "<joint name=\"joint1\"/>",
        "<freejoint name=\"joint1\"/>",
    );
    c.cosim(&["verify", "--model", &m]).rejects(&[
        "free.xml",
        "joint 'joint1' on body 'link1' is a free joint",
        "only hinges about z are supported",
    ]);
}

#[test]
fn mjcf_slide_joint() {
    let c = Case::new("mjcf_slide");
    let m = c.planar3_with(
        "slide.xml",
        "<joint name=\"joint2\"/>",
        "<joint name=\"joint2\" type=\"slide\" axis=\"1 0 0\"/>",
    );
    c.cosim(&["verify", "--model", &m]).rejects(&[
        "slide.xml",
        "joint 'joint2' on body 'link2' is a slide joint",
        "only hinges about z are supported",
    ]);
}

#[test]
fn mjcf_non_planar_axis() {
    let c = Case::new("mjcf_axis");
    let m = c.planar3_with(
        "axis.xml",
        "<joint name=\"joint2\"/>",
        "<joint name=\"joint2\" axis=\"0 1 0\"/>",
    );
    c.cosim(&["verify", "--model", &m]).rejects(&[
        "axis.xml",
        "joint 'joint2' on body 'link2' has axis [0, 1, 0]",
        "expected +z (0 0 1)",
    ]);
}

#[test]
fn mjcf_tilted_body() {
    let c = Case::new("mjcf_tilt");
    let m = c.planar3_with(
        "tilt.xml",
        "<body name=\"link2\" pos=\"1.6 0 0\">",
        "<body name=\"link2\" pos=\"1.6 0 0\" quat=\"0.9 0.1 0 0\">",
    );
    c.cosim(&["verify", "--model", &m]).rejects(&[
        "tilt.xml",
        "body 'link2' has orientation quat",
        "the chain must stay in the x-y plane",
    ]);
}

/// A two-joint arm (MJCF with the first two links of planar3 and a tip site at link 2's end).
const TWO_LINKS: &str = r#"<mujoco model="two">
  <compiler angle="radian" autolimits="false"/>
  <option timestep="0.001" gravity="0 -9.81 0"><flag contact="disable"/></option>
  <worldbody>
    <body name="link1">
      <joint name="joint1" type="hinge" axis="0 0 1"/>
      <inertial pos="0.8 0 0" mass="10" diaginertia="25 25 50"/>
      <body name="link2" pos="1.6 0 0">
        <joint name="joint2" type="hinge" axis="0 0 1"/>
        <inertial pos="0.65 0 0" mass="8" diaginertia="25 25 50"/>
        <site name="tip" pos="1.3 0 0"/>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="joint1"/><motor joint="joint2"/></actuator>
</mujoco>
"#;

#[test]
fn mjcf_fewer_joints_than_the_controller_model() {
    let c = Case::new("mjcf_fewer");
    let m = c.write("two.xml", TWO_LINKS);
    let s = c.scenario("scenario.json", |v| v["plant"]["model"] = json!(m));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "controller_model",
        "the controller model has 3 joints",
        "two.xml has 2; they must match",
    ]);
}

#[test]
fn mjcf_more_joints_than_the_controller_model() {
    let c = Case::new("mjcf_more");
    // planar3 with a fourth link between link 3 and the tip site.
    let text = planar3_text()
        .replacen(
            "<site name=\"tip\" pos=\"0.7 0 0\" size=\"0.05\"/>",
            "<body name=\"link4\" pos=\"0.7 0 0\"><joint name=\"joint4\"/>\
             <inertial pos=\"0.25 0 0\" mass=\"1\" diaginertia=\"1 1 1\"/>\
             <site name=\"tip\" pos=\"0.5 0 0\" size=\"0.05\"/></body>",
            1,
        )
        .replacen(
            "<motor name=\"motor3\" joint=\"joint3\"/>",
            "<motor name=\"motor3\" joint=\"joint3\"/><motor name=\"motor4\" joint=\"joint4\"/>",
            1,
        );
    let m = c.write("four.xml", &text);
    let s = c.scenario("scenario.json", |v| v["plant"]["model"] = json!(m));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "controller_model",
        "the controller model has 3 joints",
        "four.xml has 4; they must match",
    ]);
}

#[test]
fn mjcf_joint_without_motor() {
    let c = Case::new("mjcf_nomotor");
    let m = c.planar3_with(
        "nomotor.xml",
        "<motor name=\"motor3\" joint=\"joint3\"/>",
        "",
    );
    let s = c.scenario("scenario.json", |v| v["plant"]["model"] = json!(m));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "plant.model",
        "joint 'joint3' has no <motor> actuator",
        "the controller drives every joint through one",
    ]);
}

#[test]
fn mjcf_non_redundant_arm() {
    let c = Case::new("mjcf_two_from_mjcf");
    let m = c.write("two.xml", TWO_LINKS);
    let s = c.scenario("scenario.json", |v| {
        v["plant"]["model"] = json!(m);
        v["controller_model"] = json!("from-mjcf");
        v["initial"] = json!({"q": [0.5, 0.5]});
    });
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "the arm has 2 joints",
        "paper needs a redundant arm",
    ]);
}

#[test]
fn mjcf_plant_model_missing_relative_to_the_scenario() {
    let c = Case::new("mjcf_plant_missing");
    let s = c.scenario("scenario.json", |v| {
        v["plant"]["model"] = json!("missing.xml")
    });
    let shown = c.path("missing.xml");
    c.run_scenario(&s)
        .rejects(&["scenario.json", "plant.model", &shown, "file not found"]);
}

#[test]
fn mjcf_model_flag_with_a_malformed_file() {
    let c = Case::new("mjcf_model_flag");
    let m = c.write("broken.xml", "<mujoco><worldbody>");
    let s = c.scenario("scenario.json", |_| {});
    let out = c.path("out");
    c.cosim(&["run", "--scenario", &s, "--model", &m, "--out", &out])
        .rejects(&["broken.xml", "XML_ERROR", "expected well-formed XML"]);
}

// =============================================================================================
// Controller-model JSON (`cosim verify --controller-model`, and a scenario's controller_model).

fn verify_controller(c: &Case, params: &str) -> Run {
    let model = format!("{ROOT}/models/planar3.xml");
    c.cosim(&[
        "verify",
        "--model",
        &model,
        "--states",
        "2",
        "--controller-model",
        params,
    ])
}

#[test]
fn controller_model_negative_mass() {
    let c = Case::new("cm_negmass");
    let p = c.params("arm.json", |v| v["links"][1]["mass"] = json!(-8.0));
    verify_controller(&c, &p).rejects(&[
        "--controller-model",
        "arm.json",
        "links[1].mass = -8",
        "expected a finite mass > 0 kg",
    ]);
}

#[test]
fn controller_model_nan_mass() {
    let c = Case::new("cm_nanmass");
    let text = serde_json::to_string_pretty(&cosim::model::ChainParams::table1())
        .expect("serialise")
        .replacen("\"mass\": 8.0", "\"mass\": NaN", 1);
    assert!(text.contains("NaN"));
    let p = c.write("arm.json", &text);
    verify_controller(&c, &p).rejects(&[
        "arm.json",
        "links[1].mass",
        "JSON has no NaN or Infinity: expected a finite number",
        "line ",
    ]);
}

#[test]
fn controller_model_zero_length_link() {
    let c = Case::new("cm_zerolen");
    let p = c.params("arm.json", |v| v["links"][2]["next"] = json!([0.0, 0.0]));
    verify_controller(&c, &p).rejects(&[
        "arm.json",
        "links[2].next = [0, 0]",
        "length must be > 0",
    ]);
}

#[test]
fn controller_model_missing_link_in_verify() {
    let c = Case::new("cm_missinglink_verify");
    let p = c.params("arm.json", |v| {
        v["links"].as_array_mut().expect("links").pop();
    });
    verify_controller(&c, &p).rejects(&[
        "arm.json has 2 links",
        "planar3.xml has 3 joints",
        "expected one link per joint",
    ]);
}

#[test]
fn controller_model_missing_link_in_a_scenario() {
    let c = Case::new("cm_missinglink_run");
    let p = c.params("arm.json", |v| {
        v["links"].as_array_mut().expect("links").pop();
    });
    let s = c.scenario("scenario.json", |v| v["controller_model"] = json!(p));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "controller_model",
        "the controller model has 2 joints",
        "has 3; they must match",
    ]);
}

#[test]
fn controller_model_single_link() {
    let c = Case::new("cm_onelink");
    let p = c.params("arm.json", |v| {
        v["links"].as_array_mut().expect("links").truncate(1);
    });
    verify_controller(&c, &p).rejects(&["arm.json", "links: expected at least 2 links, got 1"]);
}

#[test]
fn controller_model_unknown_field() {
    let c = Case::new("cm_unknown");
    let p = c.params("arm.json", |v| v["links"][0]["lenght"] = json!(1.6));
    verify_controller(&c, &p).rejects(&[
        "arm.json",
        "links[0].lenght",
        "unknown field `lenght`",
        "expected one of `mass`",
    ]);
}

#[test]
fn controller_model_missing_field() {
    let c = Case::new("cm_missingfield");
    let p = c.params("arm.json", |v| {
        v["links"][0]
            .as_object_mut()
            .expect("link")
            .remove("inertia");
    });
    verify_controller(&c, &p).rejects(&["arm.json", "links[0]", "missing field `inertia`"]);
}

#[test]
fn controller_model_wrong_type() {
    let c = Case::new("cm_wrongtype");
    let p = c.params("arm.json", |v| v["links"][1]["mass"] = json!("8"));
    verify_controller(&c, &p).rejects(&[
        "arm.json",
        "links[1].mass",
        "invalid type: string \"8\", expected f64",
    ]);
}

#[test]
fn controller_model_missing_file() {
    let c = Case::new("cm_missingfile");
    let p = c.path("nope.json");
    verify_controller(&c, &p).rejects(&[
        "--controller-model",
        "cannot read chain parameters from",
        "nope.json",
        "No such file",
    ]);
}

#[test]
fn controller_model_negative_inertia_in_a_scenario() {
    let c = Case::new("cm_neginertia_run");
    let p = c.params("arm.json", |v| v["links"][0]["inertia"] = json!(-1.0));
    let s = c.scenario("scenario.json", |v| v["controller_model"] = json!(p));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "controller_model",
        "arm.json: links[0].inertia = -1",
        "expected a finite inertia about the COM > 0 kg m²",
    ]);
}

// =============================================================================================
// Scenario JSON.

#[test]
fn scenario_missing_file() {
    let c = Case::new("sc_missing");
    let s = c.path("nope.json");
    c.run_scenario(&s)
        .rejects(&["cannot read scenario", "nope.json", "No such file"]);
}

#[test]
fn scenario_empty_file() {
    let c = Case::new("sc_empty");
    let s = c.write("scenario.json", "");
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "the file is empty; expected a JSON scenario object",
    ]);
}

#[test]
fn scenario_syntax_error() {
    let c = Case::new("sc_syntax");
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenarios/paper.json")).unwrap();
    let s = c.write(
        "scenario.json",
        &text.replacen("\"duration\": 12,", "\"duration\" 12,", 1),
    );
    c.run_scenario(&s)
        .rejects(&["scenario.json", "expected `:`", "line "]);
}

#[test]
fn scenario_unknown_field() {
    let c = Case::new("sc_unknown");
    let s = c.scenario("scenario.json", |v| v["durration"] = json!(1.0));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "durration",
        "unknown field `durration`",
        "expected one of `description`",
    ]);
}

#[test]
fn scenario_unknown_nested_field() {
    let c = Case::new("sc_unknown_nested");
    let s = c.scenario("scenario.json", |v| v["controller"]["kp"] = json!(100));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "controller.kp",
        "unknown field",
        "paper reads kind, target, x0, posture, kp_ctrl, kv, kq",
    ]);
}

#[test]
fn scenario_missing_field() {
    let c = Case::new("sc_missingfield");
    let s = c.scenario("scenario.json", |v| {
        v.as_object_mut().expect("object").remove("controller");
    });
    c.run_scenario(&s)
        .rejects(&["scenario.json", "missing field `controller`"]);
}

#[test]
fn scenario_wrong_type() {
    let c = Case::new("sc_wrongtype");
    let s = c.scenario("scenario.json", |v| v["duration"] = json!("12"));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "duration",
        "invalid type: string \"12\", expected f64",
    ]);
}

#[test]
fn scenario_negative_duration() {
    let c = Case::new("sc_negdur");
    let s = c.scenario("scenario.json", |v| v["duration"] = json!(-1.0));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "duration",
        "-1: expected a finite duration > 0 s",
    ]);
}

#[test]
fn scenario_duration_shorter_than_one_period() {
    let c = Case::new("sc_shortdur");
    let s = c.scenario("scenario.json", |v| v["duration"] = json!(0.0004));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "duration",
        "0.0004 s is shorter than one control period (0.001 s)",
    ]);
}

#[test]
fn scenario_absurd_duration() {
    let c = Case::new("sc_hugedur");
    let s = c.scenario("scenario.json", |v| v["duration"] = json!(1e300));
    c.run_scenario(&s)
        .rejects(&["scenario.json", "duration", "1e300"]);
}

#[test]
fn scenario_negative_physics_step() {
    let c = Case::new("sc_negdt");
    let s = c.scenario("scenario.json", |v| v["physics_dt"] = json!(-0.001));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "physics_dt",
        "-0.001: expected a finite time step > 0 s",
    ]);
}

#[test]
fn scenario_negative_control_period() {
    let c = Case::new("sc_negperiod");
    let s = c.scenario("scenario.json", |v| v["control_period"] = json!(-0.002));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "control_period",
        "-0.002: expected a finite period > 0 s",
    ]);
}

#[test]
fn scenario_control_period_not_a_multiple_of_the_physics_step() {
    let c = Case::new("sc_notmultiple");
    let s = c.scenario("scenario.json", |v| v["control_period"] = json!(0.0025));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "control_period",
        "0.0025 s is not a whole multiple of the physics step 0.001 s",
    ]);
}

#[test]
fn scenario_under_damped_impedance() {
    let c = Case::new("sc_underdamped");
    let s = c.scenario("scenario.json", |v| {
        v["controller"]["target"]["cd"] = json!(1)
    });
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "controller.target",
        "the target is under-damped",
        "raise Cd to at least 2·sqrt(Gd·Md) = 8.944",
    ]);
}

#[test]
fn scenario_zero_target_inertia() {
    let c = Case::new("sc_md0");
    let s = c.scenario("scenario.json", |v| {
        v["controller"]["target"]["md"] = json!(0)
    });
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "target.md",
        "0: expected a finite gain > 0",
    ]);
}

#[test]
fn scenario_negative_target_stiffness() {
    let c = Case::new("sc_gdneg");
    let s = c.scenario("scenario.json", |v| {
        v["controller"]["target"]["gd"] = json!(-200)
    });
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "target.gd",
        "-200: expected a finite gain > 0",
    ]);
}

#[test]
fn scenario_zero_task_gain() {
    let c = Case::new("sc_kp0");
    let s = c.scenario("scenario.json", |v| v["controller"]["kp_ctrl"] = json!(0));
    c.run_scenario(&s)
        .rejects(&["scenario.json", "kp_ctrl", "0: expected a finite gain > 0"]);
}

#[test]
fn scenario_unknown_controller_kind() {
    let c = Case::new("sc_kind_ctrl");
    let s = c.scenario("scenario.json", |v| v["controller"]["kind"] = json!("lqr"));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "controller.kind",
        "unknown controller 'lqr'",
        "expected one of paper, osc-impedance, jt-impedance, pd-gravity",
    ]);
}

#[test]
fn scenario_negative_baseline_posture_damping() {
    let c = Case::new("sc_dnneg");
    let s = c.scenario("scenario.json", |v| {
        v["controller"]["kind"] = json!("jt-impedance");
        v["controller"]["dn"] = json!(-300);
    });
    c.run_scenario(&s)
        .rejects(&["scenario.json", "dn", "-300: expected a finite gain >= 0"]);
}

#[test]
fn scenario_pd_gravity_joint_gain_of_the_wrong_size() {
    let c = Case::new("sc_kpj");
    let s = c.scenario("scenario.json", |v| {
        v["controller"]["kind"] = json!("pd-gravity");
        v["controller"]["kp_joint"] = json!([2000, 2000]);
    });
    c.run_scenario(&s)
        .rejects(&["scenario.json", "kp_joint", "3-joint arm"]);
}

#[test]
fn scenario_negative_null_space_damping() {
    let c = Case::new("sc_kvneg");
    let s = c.scenario("scenario.json", |v| v["controller"]["kv"] = json!(-344));
    c.run_scenario(&s)
        .rejects(&["scenario.json", "kv", "-344: expected a finite gain > 0"]);
}

#[test]
fn scenario_negative_posture_stiffness_entry() {
    let c = Case::new("sc_kqneg");
    let s = c.scenario("scenario.json", |v| {
        v["controller"]["kq"] = json!([100, -1, 100]);
    });
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "kq",
        "diagonal entry 1 = -1",
        "the matrix must be positive semi-definite",
    ]);
}

#[test]
fn scenario_zero_damping_factor() {
    let c = Case::new("sc_lambda0");
    let s = c.scenario("scenario.json", |v| {
        v["controller"]["singularity"] = json!({"policy": "damp", "lambda": 0});
    });
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "singularity.lambda",
        "0: expected a finite damping factor > 0",
    ]);
}

#[test]
fn scenario_posture_of_the_wrong_length() {
    let c = Case::new("sc_posture");
    let s = c.scenario("scenario.json", |v| {
        v["controller"]["posture"] = json!([0, 0])
    });
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "posture",
        "expected 3 joint angles for a 3-joint arm, got 2",
    ]);
}

#[test]
fn scenario_singular_initial_configuration() {
    let c = Case::new("sc_stretched");
    let s = c.scenario("scenario.json", |v| v["initial"] = json!({"q": [0, 0, 0]}));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "controller",
        "singular configuration at q = [0, 0, 0] rad",
        "exceeds singularity.max_condition = 1e6",
    ]);
}

#[test]
fn scenario_force_times_out_of_order() {
    let c = Case::new("sc_times");
    let s = c.scenario("scenario.json", |v| {
        v["forces"] = json!([{"at": "tip", "profile": {"kind": "on_off", "value": [1, 0], "times": [2.0, 1.0]}}]);
    });
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "forces[0].profile",
        "times[1] = 1",
        "switching times must be strictly increasing",
    ]);
}

#[test]
fn scenario_negative_force_rise_time() {
    let c = Case::new("sc_rise");
    let s = c.scenario("scenario.json", |v| {
        v["forces"][0]["profile"]["rise"] = json!(-1)
    });
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "forces[0].profile",
        "rise = -1: expected a finite time >= 0 s",
    ]);
}

#[test]
fn scenario_unknown_force_kind() {
    let c = Case::new("sc_kind");
    let s = c.scenario("scenario.json", |v| {
        v["forces"][0]["profile"]["kind"] = json!("square")
    });
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "forces[0].profile.kind",
        "unknown variant `square`",
        "expected one of `constant`",
    ]);
}

#[test]
fn scenario_force_on_an_unknown_body() {
    let c = Case::new("sc_atbody");
    let s = c.scenario("scenario.json", |v| v["forces"][0]["at"] = json!("nowhere"));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "forces[0].at",
        "no body named 'nowhere'",
        "the model has: world, link1, elbow",
    ]);
}

#[test]
fn scenario_more_forces_than_the_loop_holds() {
    // The loop keeps its forces on the stack (sim::MAX_FORCES = 8); a ninth used to be dropped
    // without a word.
    let c = Case::new("sc_nine_forces");
    let s = c.scenario("scenario.json", |v| {
        let f = v["forces"][0].clone();
        v["forces"] = json!(vec![f; 9]);
    });
    c.run_scenario(&s)
        .rejects(&["scenario.json", "forces: 9 forces: at most 8 are supported"]);
}

#[test]
fn scenario_target_out_of_reach() {
    let c = Case::new("sc_reach");
    let s = c.scenario("scenario.json", |v| {
        v["controller"]["x0"] = json!([5.0, 0.0])
    });
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "controller.x0",
        "target [5, 0] is 5.0000 m from the base",
        "out of the arm's reach (3.6000 m)",
    ]);
}

#[test]
fn scenario_initial_tip_out_of_reach() {
    let c = Case::new("sc_tipreach");
    let s = c.scenario("scenario.json", |v| v["initial"]["tip"] = json!([5.0, 0.0]));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "initial.tip",
        "tip [5, 0] is out of reach",
        "links 1-2 reach only [0.3000, 2.9000] m",
    ]);
}

#[test]
fn scenario_initial_q_of_the_wrong_length() {
    let c = Case::new("sc_qlen");
    let s = c.scenario("scenario.json", |v| v["initial"] = json!({"q": [0.1, 0.2]}));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "initial.q",
        "expected 3 joint angles (rad) for this 3-joint arm, got 2",
    ]);
}

#[test]
fn scenario_initial_q_and_tip_both_given() {
    let c = Case::new("sc_qtip");
    let s = c.scenario("scenario.json", |v| {
        v["initial"]["q"] = json!([0.1, 0.2, 0.3])
    });
    c.run_scenario(&s)
        .rejects(&["scenario.json", "initial", "give either q or tip, not both"]);
}

#[test]
fn scenario_nan_literal_duration() {
    let c = Case::new("sc_nan_dur");
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenarios/paper.json")).unwrap();
    let s = c.write(
        "scenario.json",
        &text.replacen("\"duration\": 12", "\"duration\": NaN", 1),
    );
    // serde's "expected value" at the field and line; see the report for the NaN hint.
    c.run_scenario(&s)
        .rejects(&["scenario.json", "duration: expected value at line "]);
}

#[test]
fn scenario_nan_literal_gain() {
    let c = Case::new("sc_nan_gain");
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenarios/paper.json")).unwrap();
    let s = c.write(
        "scenario.json",
        &text.replacen("\"kq\": 100", "\"kq\": NaN", 1),
    );
    c.run_scenario(&s)
        .rejects(&["scenario.json", "controller.kq: expected value at line "]);
}

#[test]
fn scenario_nan_string_gain() {
    let c = Case::new("sc_nan_str");
    let s = c.scenario("scenario.json", |v| {
        v["controller"]["kp_ctrl"] = json!("NaN")
    });
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "controller.kp_ctrl",
        "invalid type: string \"NaN\"",
        "expected a gain: a number, a list of numbers (the diagonal) or a list of rows",
    ]);
}

#[test]
fn scenario_number_out_of_range() {
    let c = Case::new("sc_inf");
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenarios/paper.json")).unwrap();
    let s = c.write(
        "scenario.json",
        &text.replacen("\"physics_dt\": 0.001", "\"physics_dt\": 1e999", 1),
    );
    c.run_scenario(&s)
        .rejects(&["scenario.json", "physics_dt: number out of range"]);
}

#[test]
fn scenario_unknown_integrator() {
    let c = Case::new("sc_integrator");
    let s = c.scenario("scenario.json", |v| v["integrator"] = json!("leapfrog"));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "integrator",
        "unknown variant `leapfrog`",
        "expected one of `euler`, `rk4`, `implicit`",
    ]);
}

#[test]
fn scenario_force_noise_with_the_observer() {
    let c = Case::new("sc_obs_noise");
    let s = c.scenario("scenario.json", |v| {
        v["measurement"] = json!({"kind": "observer", "gain": 50});
        v["noise"] = json!({"force": 0.5});
    });
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "noise.force",
        "0.5: the observer measures no force",
        "expected 0 with measurement kind \"observer\"",
    ]);
}

#[test]
fn scenario_torque_limit_of_the_wrong_kind() {
    let c = Case::new("sc_torque_limit");
    let s = c.scenario("scenario.json", |v| v["torque_limit"] = json!("300"));
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "torque_limit",
        "expected a number (every joint) or a list of numbers (one per joint)",
    ]);
}

#[test]
fn scenario_unknown_tip_site() {
    let c = Case::new("sc_tipsite");
    let s = c.scenario("scenario.json", |v| {
        v["plant"]["tip_site"] = json!("ee_site")
    });
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "no site named 'ee_site'",
        "the model has: tip",
    ]);
}

#[test]
fn scenario_controller_model_file_missing() {
    let c = Case::new("sc_cm_missing");
    let s = c.scenario("scenario.json", |v| {
        v["controller_model"] = json!("nope.json")
    });
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "controller_model",
        "cannot read chain parameters from",
        "nope.json",
    ]);
}

#[test]
fn scenario_duplicate_variant_labels() {
    let c = Case::new("sc_variants");
    let s = c.scenario("scenario.json", |v| {
        v["variants"] = json!([{"label": "a", "forces": []}, {"label": "a", "forces": []}]);
    });
    c.run_scenario(&s).rejects(&[
        "scenario.json",
        "variants[1].label",
        "labels must be non-empty and distinct",
    ]);
}

#[test]
fn scenario_trailing_text() {
    let c = Case::new("sc_trailing");
    let text = std::fs::read_to_string(c.scenario("base.json", |_| {})).unwrap();
    let s = c.write("scenario.json", &format!("{text}\n{{\"duration\": 1}}\n"));
    c.run_scenario(&s)
        .rejects(&["scenario.json", "trailing characters"]);
}

// =============================================================================================
// Command line.

#[test]
fn cli_unknown_subcommand() {
    let c = Case::new("cli_subcommand");
    c.cosim(&["frobnicate"])
        .rejects(&["unrecognized subcommand 'frobnicate'"]);
}

#[test]
fn cli_unknown_flag() {
    let c = Case::new("cli_flag");
    c.cosim(&["run", "--scenaro", "x.json"]).rejects(&[
        "unexpected argument '--scenaro'",
        "a similar argument exists: '--scenario'",
    ]);
}

#[test]
fn cli_non_numeric_states() {
    let c = Case::new("cli_states");
    c.cosim(&["verify", "--states", "abc"])
        .rejects(&["invalid value 'abc' for '--states <STATES>'"]);
}

#[test]
fn cli_zero_states() {
    let c = Case::new("cli_states0");
    let m = format!("{ROOT}/models/planar3.xml");
    c.cosim(&["verify", "--model", &m, "--states", "0"])
        .rejects(&["--states 0", "expected at least 1 random state"]);
}

#[test]
fn cli_unknown_plant() {
    let c = Case::new("cli_plant");
    c.cosim(&["run", "--plant", "quantum"]).rejects(&[
        "invalid value 'quantum' for '--plant <PLANT>'",
        "possible values: mujoco, analytic",
    ]);
}

#[test]
fn cli_output_directory_under_a_regular_file() {
    let c = Case::new("cli_out");
    let file = c.write("afile", "not a directory\n");
    let s = c.scenario("scenario.json", |_| {});
    let out = format!("{file}/out");
    c.cosim(&["run", "--scenario", &s, "--out", &out, "--no-figures"])
        .rejects(&[&format!("cannot write {out}"), "Not a directory"]);
}

#[test]
fn cli_scenario_is_a_directory() {
    let c = Case::new("cli_scdir");
    let d = c.path("");
    c.run_scenario(&d).rejects(&[
        "cannot read scenario",
        "not a regular file (it is a directory)",
    ]);
}

#[test]
fn cli_inspect_wrong_number_of_angles() {
    let c = Case::new("cli_inspect_q");
    let m = format!("{ROOT}/models/planar3.xml");
    c.cosim(&["inspect", "--model", &m, "--q", "1,2", "--qd", "0,0,0"])
        .rejects(&[
            "--q: expected 3 comma-separated values",
            "planar3.xml",
            "got 2",
        ]);
}

#[test]
fn cli_inspect_nan_angle() {
    let c = Case::new("cli_inspect_nan");
    let m = format!("{ROOT}/models/planar3.xml");
    c.cosim(&["inspect", "--model", &m, "--q", "1,nan,2", "--qd", "0,0,0"])
        .rejects(&["--q <Q>", "NaN is not a finite number"]);
}

#[test]
fn cli_inspect_one_force_component() {
    let c = Case::new("cli_inspect_force");
    let m = format!("{ROOT}/models/planar3.xml");
    c.cosim(&[
        "inspect", "--model", &m, "--q", "1,2,3", "--qd", "0,0,0", "--force", "1",
    ])
    .rejects(&["--force: expected 2 comma-separated values (fx,fy in N), got 1"]);
}

#[test]
fn cli_verify_unknown_tip_site() {
    let c = Case::new("cli_tipsite");
    let m = format!("{ROOT}/models/planar3.xml");
    c.cosim(&["verify", "--model", &m, "--tip-site", "nope"])
        .rejects(&["planar3.xml", "no site named 'nope'", "the model has: tip"]);
}

// =============================================================================================
// `cosim sweep` and `cosim merge` arguments, with the documented syntax
// `cosim sweep --scenario scenarios/paper.json --vary payload=0:2:9 --shard 1/2 --out DIR`.

const VARY_SYNTAX: &str = "expected NAME=LO:HI:N, e.g. payload=0:2:9";
const SHARD_SYNTAX: &str = "expected K/N with 1 <= K <= N, e.g. 1/4";

fn sweep(c: &Case, extra: &[&str]) -> Run {
    let s = format!("{ROOT}/scenarios/paper.json");
    let out = c.path("out");
    let mut args = vec!["sweep", "--scenario", &s, "--out", &out];
    args.extend_from_slice(extra);
    c.cosim(&args)
}

#[test]
fn sweep_vary_without_equals() {
    let c = Case::new("sw_vary_noeq");
    sweep(&c, &["--vary", "payload"]).rejects(&["--vary 'payload': no '='", VARY_SYNTAX]);
}

#[test]
fn sweep_vary_with_two_fields() {
    let c = Case::new("sw_vary_fields");
    sweep(&c, &["--vary", "payload=0:2"]).rejects(&[
        "--vary 'payload=0:2': the range needs three ':'-separated fields",
        VARY_SYNTAX,
    ]);
}

#[test]
fn sweep_vary_non_numeric_bound() {
    let c = Case::new("sw_vary_word");
    sweep(&c, &["--vary", "payload=zero:2:9"]).rejects(&[
        "--vary 'payload=zero:2:9': LO 'zero' is not a finite number",
        VARY_SYNTAX,
    ]);
}

#[test]
fn sweep_vary_nan_bound() {
    let c = Case::new("sw_vary_nan");
    sweep(&c, &["--vary", "payload=nan:2:9"])
        .rejects(&["LO 'nan' is not a finite number", VARY_SYNTAX]);
}

#[test]
fn sweep_vary_zero_points() {
    let c = Case::new("sw_vary_n0");
    sweep(&c, &["--vary", "payload=0:2:0"]).rejects(&[
        "--vary 'payload=0:2:0': N = 0 gives an empty range",
        VARY_SYNTAX,
    ]);
}

#[test]
fn sweep_vary_reversed_range() {
    let c = Case::new("sw_vary_rev");
    sweep(&c, &["--vary", "payload=2:0:9"]).rejects(&[
        "--vary 'payload=2:0:9': HI = 0 is below LO = 2",
        VARY_SYNTAX,
    ]);
}

#[test]
fn sweep_vary_unknown_parameter() {
    let c = Case::new("sw_vary_name");
    sweep(&c, &["--vary", "bogus=0:2:9"]).rejects(&[
        "--vary 'bogus=0:2:9': unknown parameter 'bogus'",
        "known: payload, mass_scale",
    ]);
}

#[test]
fn sweep_vary_given_twice() {
    let c = Case::new("sw_vary_twice");
    sweep(&c, &["--vary", "payload=0:2:9", "--vary", "payload=0:1:2"])
        .rejects(&["--vary payload is given twice"]);
}

#[test]
fn sweep_shard_beyond_count() {
    let c = Case::new("sw_shard32");
    sweep(&c, &["--vary", "payload=0:2:9", "--shard", "3/2"])
        .rejects(&["--shard '3/2': shard 3 of 2 is out of range", SHARD_SYNTAX]);
}

#[test]
fn sweep_shard_zero() {
    let c = Case::new("sw_shard02");
    sweep(&c, &["--vary", "payload=0:2:9", "--shard", "0/2"])
        .rejects(&["--shard '0/2': shard 0 of 2 is out of range", SHARD_SYNTAX]);
}

#[test]
fn sweep_shard_syntax() {
    let c = Case::new("sw_shard_syntax");
    sweep(&c, &["--vary", "payload=0:2:9", "--shard", "half"])
        .rejects(&["--shard 'half': no '/'", SHARD_SYNTAX]);
}

#[test]
fn sweep_zero_threads() {
    let c = Case::new("sw_threads0");
    sweep(&c, &["--vary", "payload=0:2:9", "--threads", "0"])
        .rejects(&["--threads 0: expected 1 to", "worker threads"]);
}

#[test]
fn sweep_output_directory_under_a_regular_file() {
    let c = Case::new("sw_out");
    let file = c.write("afile", "x\n");
    let s = format!("{ROOT}/scenarios/paper.json");
    let out = format!("{file}/out");
    c.cosim(&[
        "sweep",
        "--scenario",
        &s,
        "--vary",
        "payload=0:2:3",
        "--out",
        &out,
    ])
    .rejects(&[&format!("cannot write {out}"), "Not a directory"]);
}

#[test]
fn merge_of_a_directory_that_is_not_a_sweep() {
    let c = Case::new("mg_notsweep");
    std::fs::create_dir_all(c.dir.join("plain")).expect("mkdir");
    let d = c.path("plain");
    let out = c.path("merged");
    c.cosim(&["merge", &d, "--out", &out]).rejects(&[
        "plain/sweep-meta.json",
        "No such file",
        "is this a sweep output directory?",
    ]);
}

#[test]
fn merge_with_a_shard_missing() {
    let c = Case::new("mg_missing");
    // One shard of a two-case sweep of a 0.05 s scenario; merging it alone leaves a case out.
    let s = c.scenario("scenario.json", |_| {});
    let shard = c.path("shard1");
    crate::common::succeeds(&c.cosim(&[
        "sweep",
        "--scenario",
        &s,
        "--vary",
        "payload=0:2:2",
        "--shard",
        "1/2",
        "--out",
        &shard,
    ]));
    let out = c.path("merged");
    c.cosim(&["merge", &shard, "--out", &out]).rejects(&[
        "merge: 1 of 2 cases are missing",
        "run the missing shards or --resume them",
    ]);
}

// =============================================================================================
// `cosim sweep` Monte-Carlo arguments: `--samples N --seed S --dist NAME=KIND:A:B`.

const DIST_SYNTAX: &str = "expected NAME=uniform:LO:HI, NAME=uniform-int:LO:HI";

#[test]
fn sweep_dist_unknown_distribution() {
    let c = Case::new("mc_kind");
    sweep(&c, &["--samples", "10", "--dist", "mass_scale=gamma:1:2"]).rejects(&[
        "--dist 'mass_scale=gamma:1:2': unknown distribution 'gamma'",
        DIST_SYNTAX,
    ]);
}

#[test]
fn sweep_dist_zero_sigma() {
    let c = Case::new("mc_sigma");
    sweep(&c, &["--samples", "10", "--dist", "com_shift_x=normal:0:0"])
        .rejects(&["--dist 'com_shift_x=normal:0:0': SIGMA = 0: expected > 0"]);
}

#[test]
fn sweep_dist_support_leaves_the_domain() {
    let c = Case::new("mc_domain");
    sweep(
        &c,
        &["--samples", "10", "--dist", "mass_scale=normal:1:0.1"],
    )
    .rejects(&[
        "mass_scale must be > 0",
        "never clamped",
        "lognormal:MU:SIGMA",
    ]);
}

#[test]
fn sweep_dist_zero_samples() {
    let c = Case::new("mc_n0");
    sweep(&c, &["--samples", "0", "--dist", "payload=uniform:0:1"])
        .rejects(&["--samples 0: expected a number of cases from 1 to 100000"]);
}

#[test]
fn sweep_dist_absurd_samples() {
    let c = Case::new("mc_nbig");
    sweep(
        &c,
        &["--samples", "1000000000", "--dist", "payload=uniform:0:1"],
    )
    .rejects(&["--samples 1000000000: expected a number of cases from 1 to 100000"]);
}

#[test]
fn sweep_dist_without_samples() {
    let c = Case::new("mc_nosamples");
    sweep(&c, &["--dist", "payload=uniform:0:1"]).rejects(&["--dist needs --samples N"]);
}

#[test]
fn sweep_dist_with_vary() {
    let c = Case::new("mc_vary");
    sweep(
        &c,
        &[
            "--samples",
            "10",
            "--dist",
            "payload=uniform:0:1",
            "--vary",
            "kq=50:100:2",
        ],
    )
    .rejects(&["--vary cannot be combined with --samples/--dist"]);
}

// =============================================================================================
// `cosim margin` arguments: `--param NAME [--range LO:HI] --criterion C [--tolerance T]`.

fn margin(c: &Case, extra: &[&str]) -> Run {
    let s = format!("{ROOT}/scenarios/paper.json");
    let mut args = vec!["margin", "--scenario", &s];
    args.extend_from_slice(extra);
    c.cosim(&args)
}

#[test]
fn margin_unknown_parameter() {
    let c = Case::new("mg_param");
    margin(&c, &["--param", "stiffness", "--criterion", "stable"])
        .rejects(&["--param stiffness: unknown parameter", "payload"]);
}

#[test]
fn margin_range_without_colon() {
    let c = Case::new("mg_range");
    margin(
        &c,
        &[
            "--param",
            "payload",
            "--range",
            "0-2",
            "--criterion",
            "steady-state",
        ],
    )
    .rejects(&["--range '0-2': no ':'; expected LO:HI, e.g. 0:2"]);
}

#[test]
fn margin_range_outside_the_domain() {
    let c = Case::new("mg_domain");
    margin(
        &c,
        &[
            "--param",
            "mass_scale",
            "--range",
            "-1:2",
            "--criterion",
            "stable",
        ],
    )
    .rejects(&["--range -1:2 for --param mass_scale: -1 is outside mass_scale's domain (> 0)"]);
}

#[test]
fn margin_tolerance_for_stable() {
    let c = Case::new("mg_tol");
    margin(
        &c,
        &[
            "--param",
            "payload",
            "--criterion",
            "stable",
            "--tolerance",
            "1e-3",
        ],
    )
    .rejects(&["--tolerance 0.001: the criterion 'stable' has no tolerance"]);
}

#[test]
fn margin_negative_tolerance() {
    let c = Case::new("mg_negtol");
    margin(
        &c,
        &[
            "--param",
            "payload",
            "--criterion",
            "transient",
            "--tolerance=-1",
        ],
    )
    .rejects(&["--tolerance -1: expected a finite error > 0 m"]);
}

#[test]
fn sweep_criteria_unknown_field() {
    let c = Case::new("sw_criteria");
    let f = c.write("criteria.json", r#"{"overshot": 0.1}"#);
    sweep(&c, &["--vary", "payload=0:1:2", "--criteria", &f]).rejects(&[
        "--criteria",
        "unknown field `overshot`",
        "expected an object with any of steady_state (m), transient (m), overshoot",
    ]);
}

// =============================================================================================
// `cosim compare` arguments: `--controllers a,b --params p,q [--samples N] [--dist ...]`.

fn compare(c: &Case, extra: &[&str]) -> Run {
    let s = format!("{ROOT}/scenarios/paper.json");
    let out = c.path("out");
    let mut args = vec!["compare", "--scenario", &s, "--out", &out];
    args.extend_from_slice(extra);
    c.cosim(&args)
}

#[test]
fn compare_unknown_controller() {
    let c = Case::new("cmp_ctrl");
    compare(&c, &["--controllers", "paper,lqr"]).rejects(&[
        "--controllers: unknown controller 'lqr'",
        "paper, osc-impedance, jt-impedance, pd-gravity",
    ]);
}

#[test]
fn compare_empty_controller_list() {
    let c = Case::new("cmp_noctrl");
    compare(&c, &["--controllers", ""]).rejects(&["--controllers: the list is empty"]);
}

#[test]
fn compare_unknown_parameter() {
    let c = Case::new("cmp_param");
    compare(&c, &["--params", "payload,stiffness"]).rejects(&[
        "--params: unknown or not comparable parameter 'stiffness'",
        "payload, mass_scale",
    ]);
}

#[test]
fn compare_empty_parameter_list() {
    let c = Case::new("cmp_noparam");
    compare(&c, &["--params", ","]).rejects(&["--params: the list is empty"]);
}

#[test]
fn compare_parameter_given_twice() {
    let c = Case::new("cmp_twice");
    compare(&c, &["--params", "delay,delay"]).rejects(&["--params: delay is given twice"]);
}

#[test]
fn compare_zero_samples() {
    let c = Case::new("cmp_samples");
    compare(&c, &["--samples", "0"])
        .rejects(&["--samples 0: expected 1 to 100000 Monte-Carlo cases per law"]);
}

#[test]
fn compare_dist_of_a_parameter_not_compared() {
    let c = Case::new("cmp_dist");
    compare(
        &c,
        &["--params", "payload", "--dist", "delay=uniform-int:0:3"],
    )
    .rejects(&["--dist delay: not among --params (payload)"]);
}

#[test]
fn compare_tolerance_for_stable() {
    let c = Case::new("cmp_tol");
    compare(&c, &["--criterion", "stable", "--tolerance", "1e-3"])
        .rejects(&["--tolerance 0.001: the criterion 'stable' has no tolerance"]);
}

// ---- plants as users write them (actuators, the pre-run report, joint limits) ----

#[test]
fn mjcf_weld_refused_with_strict() {
    let c = Case::new("i11_weld_strict");
    let m = c.planar3_with(
        "weld.xml",
        "</worldbody>",
        "</worldbody><equality><weld name=\"pin\" body1=\"link3\"/></equality>",
    );
    let s = c.scenario("scenario.json", |v| v["plant"]["model"] = json!(m));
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
        "scenario.json",
        "strict",
        "equality constraint (pin): weld between link3 and the world",
    ]);
}

#[test]
fn scenario_strict_refuses_a_joint_equality() {
    let c = Case::new("i11_eq_strict");
    let m = c.planar3_with(
        "couple.xml",
        "</worldbody>",
        "</worldbody><equality><joint name=\"couple\" joint1=\"joint2\" joint2=\"joint1\"/></equality>",
    );
    let s = c.scenario("scenario.json", |v| {
        v["plant"]["model"] = json!(m);
        v["strict"] = json!(true);
    });
    c.run_scenario(&s).rejects(&[
        "strict",
        "equality constraint (couple): joint between joint2 and joint1",
    ]);
}

#[test]
fn mjcf_position_servo_refused_with_the_reason() {
    let c = Case::new("i11_servo");
    let m = c.planar3_with(
        "servo.xml",
        "<motor name=\"motor2\" joint=\"joint2\"/>",
        "<position name=\"servo2\" joint=\"joint2\" kp=\"100\"/>",
    );
    let s = c.scenario("scenario.json", |v| v["plant"]["model"] = json!(m));
    c.run_scenario(&s).rejects(&[
        "plant.model",
        "joint 'joint2': actuator 'servo2' has a bias",
        "expected a <motor>",
    ]);
}

#[test]
fn mjcf_filter_actuator_refused_with_the_reason() {
    let c = Case::new("i11_filter");
    let m = c.planar3_with(
        "filter.xml",
        "<motor name=\"motor3\" joint=\"joint3\"/>",
        "<general name=\"f3\" joint=\"joint3\" dyntype=\"filter\" dynprm=\"0.05\"/>",
    );
    let s = c.scenario("scenario.json", |v| v["plant"]["model"] = json!(m));
    c.run_scenario(&s)
        .rejects(&["actuator 'f3' has activation dynamics"]);
}

#[test]
fn mjcf_two_motors_on_one_joint() {
    let c = Case::new("i11_two_motors");
    let m = c.planar3_with(
        "two.xml",
        "<motor name=\"motor3\" joint=\"joint3\"/>",
        "<motor name=\"motor3\" joint=\"joint3\"/><motor name=\"extra\" joint=\"joint3\"/>",
    );
    let s = c.scenario("scenario.json", |v| v["plant"]["model"] = json!(m));
    c.run_scenario(&s).rejects(&[
        "joint 'joint3' is driven by 2 actuators (motor3, extra); expected exactly one",
    ]);
}

#[test]
fn scenario_initial_q_outside_the_joint_limits() {
    let c = Case::new("i11_q0_limits");
    let m = c.planar3_with(
        "limits.xml",
        "<joint name=\"joint3\"/>",
        "<joint name=\"joint3\" limited=\"true\" range=\"-0.5 0.5\"/>",
    );
    let s = c.scenario("scenario.json", |v| {
        v["plant"]["model"] = json!(m);
        v["initial"] = json!({ "q": [0.5, 1.0, 1.2] });
    });
    c.run_scenario(&s).rejects(&[
        "initial.q",
        "joint 'joint3' starts at q[2] = 1.2 rad, outside its range [-0.5, 0.5] rad",
    ]);
}
