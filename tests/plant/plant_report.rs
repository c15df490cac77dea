//! The pre-run report of what the controller does not know about the plant:
//! every feature the controller's model lacks is named before the run, goes to
//! `summary.json`, is listed by `verify`, and `strict` refuses it; an initial posture outside
//! the joint limits is refused before anything runs.

use std::path::Path;

use cosim::cosim::{PlantKind, run};
use cosim::io::report::summarize;
use cosim::scenario::{Resolved, Scenario, ScenarioError};
use cosim::study::verify::{VerifyOptions, verify};

use crate::common::root;
use crate::planar3_edited;

/// The paper scenario on `model`, 0.05 s, with `edit`, resolved.
fn resolve_on(model: &Path, edit: impl FnOnce(&mut Scenario)) -> Result<Resolved, ScenarioError> {
    crate::paper_on(model, 0.05, edit)
}

fn features(r: &Resolved) -> Vec<&'static str> {
    r.unknowns.iter().map(|u| u.feature).collect()
}

fn with_weld(t: String) -> String {
    t.replace(
        "</worldbody>",
        r#"</worldbody>
  <equality><weld name="pin" body1="link3"/><joint name="couple" joint1="joint2" joint2="joint1"/></equality>"#,
    )
}

#[test]
fn the_shipped_table1_arm_has_nothing_to_report() {
    // planar3 is Table I exactly (no limits, friction, contacts or actuator limits), so the
    // report must stay empty: it names real gaps only.
    let r = resolve_on(&root().join("models/planar3.xml"), |_| {}).unwrap();
    assert!(r.unknowns.is_empty(), "{:?}", r.unknowns);
}

#[test]
fn a_weld_and_a_joint_equality_are_named_before_the_run_and_strict_refuses_them() {
    let model = planar3_edited("weld", with_weld);
    let r = resolve_on(&model, |_| {}).unwrap();
    assert_eq!(features(&r), ["equality constraint", "equality constraint"]);
    let text: Vec<String> = r.unknowns.iter().map(ToString::to_string).collect();
    assert!(text[0].contains("pin") && text[0].contains("weld between link3 and the world"));
    assert!(text[1].contains("couple") && text[1].contains("joint between joint2 and joint1"));
    // It runs (as reported: "completed", max e 3.67 m) and summary.json carries the report.
    let out = run(&r, PlantKind::Mujoco).unwrap();
    let sum = summarize(&r, &out, PlantKind::Mujoco).unwrap();
    assert_eq!(sum.unknown_to_controller, r.unknowns);
    let json = serde_json::to_value(&sum).unwrap();
    assert_eq!(
        json["unknown_to_controller"][0]["feature"],
        "equality constraint"
    );
    // strict: one error naming every item.
    let e = resolve_on(&model, |s| s.strict = true)
        .unwrap_err()
        .to_string();
    for part in ["strict", "2 feature(s)", "pin", "couple"] {
        assert!(e.contains(part), "missing «{part}» in {e}");
    }
}

#[test]
fn limits_stiffness_fluid_contacts_and_actuator_limits_are_all_named() {
    let model = planar3_edited("many", |t| {
        t.replace(
            r#"<joint name="joint2"/>"#,
            r#"<joint name="joint2" limited="true" range="-2 2" stiffness="3"/>"#,
        )
        .replace(
            r#"<option timestep="0.001""#,
            r#"<option density="1.2" timestep="0.001""#,
        )
        .replace(r#"<flag contact="disable"/>"#, "")
        .replace(
            r#"<geom type="capsule" size="0.04" contype="0" conaffinity="0""#,
            r#"<geom type="capsule" size="0.04" contype="1" conaffinity="1""#,
        )
        .replace(
            r#"<motor name="motor3" joint="joint3"/>"#,
            r#"<motor name="motor3" joint="joint3" ctrllimited="true" ctrlrange="-50 50"/>"#,
        )
        .replace(
            "</worldbody>",
            r#"</worldbody>
  <tendon><fixed name="t12"><joint joint="joint1" coef="1"/><joint joint="joint2" coef="-1"/></fixed></tendon>"#,
        )
    });
    let r = resolve_on(&model, |_| {}).unwrap();
    assert_eq!(
        features(&r),
        [
            "joint limits",
            "joint stiffness",
            "tendon",
            "fluid",
            "contacts",
            "actuator limits"
        ],
        "{:#?}",
        r.unknowns
    );
    // Links 1 and 3 are not parent and child, so their capsules can touch; adjacent links
    // are filtered (filterparent), as MuJoCo does.
    let contacts = r.unknowns.iter().find(|u| u.feature == "contacts").unwrap();
    assert!(contacts.detail.starts_with("1 geom pair(s)"), "{contacts}");
    // verify lists the same plant features (without the controller-side ones).
    let opts = VerifyOptions {
        states: 2,
        duration: 0.01,
        ..Default::default()
    };
    let v = verify(&model, &opts).unwrap();
    let vf: Vec<&str> = v.plant_features.iter().map(|u| u.feature).collect();
    assert_eq!(vf, features(&r));
}

#[test]
fn a_controller_model_without_the_plants_damping_is_named_with_both_values() {
    let r = resolve_on(&root().join("models/planar3_friction.xml"), |_| {}).unwrap();
    let f = features(&r);
    assert!(f.contains(&"dry friction") && f.contains(&"damping") && f.contains(&"armature"));
    // With the controller's model read from the MJCF, damping and armature are known.
    let r = resolve_on(&root().join("models/planar3_friction.xml"), |s| {
        s.controller_model = "from-mjcf".into()
    })
    .unwrap();
    assert!(
        features(&r).iter().all(|f| *f == "dry friction"),
        "{:?}",
        r.unknowns
    );
}

#[test]
fn an_initial_posture_outside_the_joint_limits_is_refused_naming_the_joint_and_range() {
    let model = planar3_edited("limits", |t| {
        t.replace(
            r#"<joint name="joint3"/>"#,
            r#"<joint name="joint3" limited="true" range="-0.5 0.5"/>"#,
        )
    });
    let e = resolve_on(&model, |s| {
        s.initial.tip = None;
        s.initial.elbow = None;
        s.initial.distal_angles = None;
        s.initial.q = Some(vec![0.5, 1.0, 1.2]);
    })
    .unwrap_err()
    .to_string();
    for part in ["initial.q", "joint 'joint3'", "1.2", "[-0.5, 0.5]"] {
        assert!(e.contains(part), "missing «{part}» in {e}");
    }
}
