//! The analytic model read out of an MJCF chain agrees with MuJoCo to round-off, on planar3 and
//! on a 4-link chain with offsets, off-axis COMs, armature and damping built here, so nothing is
//! tuned to Table I; and `from_mjcf` refuses what is not a planar chain, naming the culprit.

use std::path::Path;

use cosim::mj::Model;
use cosim::mjcf::{MjcfError, from_mjcf};
use cosim::model::ChainParams;
use cosim::study::verify::{VerifyOptions, verify, verify_model};

use crate::assert_all_pass;
use crate::common::PLANAR3;

/// A 4-link chain unlike Table I: mounted off the origin, rotated bodies, joint anchors away
/// from the body origin, a COM off the link axis, a tilted inertia frame, a welded extra body,
/// a non-zero `ref`, armature and damping, gravity with an x component.
const FOUR_LINK: &str = r#"<mujoco model="four">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" gravity="1.5 -9.81 0" integrator="RK4"><flag contact="disable"/></option>
  <worldbody>
    <body name="base" pos="0.2 -0.1 0">
      <body name="a" pos="0.05 0 0" quat="0.9238795 0 0 0.3826834">
        <joint name="ja" type="hinge" axis="0 0 1" pos="-0.05 0 0" damping="0.2" armature="0.05"/>
        <inertial pos="0.3 0.12 0" mass="3" diaginertia="0.3 0.3 0.4"/>
        <body name="b" pos="0.9 0.05 0" quat="0.9396926 0 0 -0.3420201">
          <joint name="jb" type="hinge" axis="0 0 1" damping="0.1" ref="0.2"/>
          <inertial pos="0.25 -0.08 0" quat="0.9659258 0.2588190 0 0" mass="2" diaginertia="0.2 0.15 0.1"/>
          <body name="weld" pos="0.4 0 0.1"><inertial pos="0.05 0.02 0" mass="0.5" diaginertia="0.01 0.01 0.02"/></body>
          <body name="c" pos="0.7 -0.1 0" quat="0.8253356 0 0 0.5646425">
            <joint name="jc" type="hinge" axis="0 0 1" armature="0.02"/>
            <inertial pos="0.2 0.05 0" mass="1.5" diaginertia="0.1 0.1 0.1"/>
            <body name="d" pos="0.5 0.2 0">
              <joint name="jd" type="hinge" axis="0 0 1" damping="0.3" armature="0.01"/>
              <inertial pos="0.1 -0.04 0" mass="0.8" diaginertia="0.03 0.03 0.03"/>
              <site name="tip" pos="0.3 0 0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="ja"/><motor joint="jb" gear="2"/><motor joint="jc"/><motor joint="jd"/>
  </actuator>
</mujoco>"#;

#[test]
fn planar3_agrees_with_mujoco_to_roundoff() {
    let r = verify(Path::new(PLANAR3), &VerifyOptions::default()).unwrap();
    assert_eq!(r.joints, 3);
    assert_eq!(r.states, 100);
    assert_eq!(r.integrator, "RK4");
    assert_all_pass(&r);
    // The required bar for M, bias, J, J̇q̇ and x is 1e-9 absolute; the measured values are
    // ~1e-13 and below, so a regression to "merely close" would show here.
    for c in &r.checks[..8] {
        assert!(
            c.max_abs < 1e-11,
            "{} only agrees to {}",
            c.quantity,
            c.max_abs
        );
    }
}

#[test]
fn four_link_chain_with_offsets_agrees_with_mujoco() {
    let m = Model::from_xml_str(FOUR_LINK).unwrap();
    let opts = VerifyOptions {
        states: 50,
        seed: 7,
        ..VerifyOptions::default()
    };
    let r = verify_model(m, Path::new("four-link (in memory)"), &opts).unwrap();
    assert_eq!(r.joints, 4);
    assert_all_pass(&r);
}

#[test]
fn from_mjcf_reads_table1_from_planar3() {
    let m = Model::from_xml(PLANAR3).unwrap();
    let c = from_mjcf(&m, "tip").unwrap();
    let t1 = ChainParams::table1();
    assert_eq!(c.joints, ["joint1", "joint2", "joint3"]);
    // The marker bodies (elbow on link 1, ee on link 3) have zero mass: folding them in adds
    // nothing, so the parameters are Table I bit for bit.
    assert_eq!(c.params.links, t1.links);
    assert_eq!(c.params.gravity, [0.0, -9.81]);
    assert!(c.unmodelled.is_empty());
}

fn chain_error(xml: &str) -> String {
    let m = Model::from_xml_str(xml).unwrap();
    let e = from_mjcf(&m, "tip").unwrap_err();
    assert!(
        matches!(e, MjcfError::NotPlanarChain(_) | MjcfError::Mj(_)),
        "{e:?}"
    );
    e.to_string()
}

fn three_link_with(j2: &str, extra: &str) -> String {
    format!(
        r#"<mujoco><compiler autolimits="true"/><worldbody>
  <body name="l1"><joint name="j1" type="hinge" axis="0 0 1"/><inertial pos="0.5 0 0" mass="1" diaginertia="1 1 1"/>
    <body name="l2" pos="1 0 0">{j2}<inertial pos="0.5 0 0" mass="1" diaginertia="1 1 1"/>
      <body name="l3" pos="1 0 0"><joint name="j3" type="hinge" axis="0 0 1"/><inertial pos="0.5 0 0" mass="1" diaginertia="1 1 1"/>
        <site name="tip" pos="1 0 0"/></body>
    </body>
    {extra}
  </body></worldbody></mujoco>"#
    )
}

#[test]
fn slide_joint_is_refused_naming_it() {
    let s = chain_error(&three_link_with(
        r#"<joint name="j2" type="slide" axis="1 0 0"/>"#,
        "",
    ));
    assert!(
        s.contains("'j2'") && s.contains("slide") && s.contains("'l2'"),
        "{s}"
    );
}

#[test]
fn free_joint_is_refused() {
    let xml = r#"<mujoco><worldbody><body name="floating"><freejoint name="free"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/><site name="tip"/></body></worldbody></mujoco>"#;
    let m = Model::from_xml_str(xml).unwrap();
    let s = from_mjcf(&m, "tip").unwrap_err().to_string();
    assert!(s.contains("1 joint"), "{s}");
    let xml2 = three_link_with(r#"<joint name="j2" type="hinge" axis="0 0 1"/>"#, "").replace(
        r#"<joint name="j1" type="hinge" axis="0 0 1"/>"#,
        r#"<freejoint name="j1"/>"#,
    );
    let s = chain_error(&xml2);
    assert!(s.contains("'j1'") && s.contains("free"), "{s}");
}

#[test]
fn tilted_axis_is_refused() {
    let s = chain_error(&three_link_with(
        r#"<joint name="j2" type="hinge" axis="0 1 1"/>"#,
        "",
    ));
    assert!(s.contains("'j2'") && s.contains("expected +z"), "{s}");
}

#[test]
fn tilted_body_is_refused() {
    let xml = three_link_with(r#"<joint name="j2" type="hinge" axis="0 0 1"/>"#, "").replace(
        r#"<body name="l3" pos="1 0 0">"#,
        r#"<body name="l3" pos="1 0 0" euler="0.3 0 0">"#,
    );
    let s = chain_error(&xml);
    assert!(s.contains("'l3'") && s.contains("tilts"), "{s}");
}

#[test]
fn branch_is_refused() {
    let extra = r#"<body name="side" pos="0.5 0 0"><joint name="js" type="hinge" axis="0 0 1"/>
        <inertial pos="0.1 0 0" mass="1" diaginertia="1 1 1"/></body>"#;
    let s = chain_error(&three_link_with(
        r#"<joint name="j2" type="hinge" axis="0 0 1"/>"#,
        extra,
    ));
    assert!(
        s.contains("'side'") && s.contains("branches") && s.contains("'l1'"),
        "{s}"
    );
}

#[test]
fn missing_site_lists_the_sites() {
    let m = Model::from_xml(PLANAR3).unwrap();
    let s = from_mjcf(&m, "hand").unwrap_err().to_string();
    assert!(
        s.contains("no site named 'hand'") && s.contains("tip"),
        "{s}"
    );
}

#[test]
fn site_off_the_last_link_is_refused() {
    let xml = three_link_with(r#"<joint name="j2" type="hinge" axis="0 0 1"/>"#, "")
        .replace(r#"<site name="tip" pos="1 0 0"/>"#, "")
        .replace(
            r#"<inertial pos="0.5 0 0" mass="1" diaginertia="1 1 1"/>
    <body name="l2""#,
            r#"<inertial pos="0.5 0 0" mass="1" diaginertia="1 1 1"/><site name="tip"/>
    <body name="l2""#,
        );
    let s = chain_error(&xml);
    assert!(
        s.contains("site 'tip'") && s.contains("'l1'") && s.contains("last link"),
        "{s}"
    );
}

#[test]
fn friction_is_reported_as_unmodelled() {
    let xml = std::fs::read_to_string(PLANAR3).unwrap().replace(
        r#"<joint name="joint2"/>"#,
        r#"<joint name="joint2" frictionloss="0.7"/>"#,
    );
    let m = Model::from_xml_str(&xml).unwrap();
    let c = from_mjcf(&m, "tip").unwrap();
    assert_eq!(c.unmodelled.len(), 1);
    assert_eq!(
        (
            c.unmodelled[0].joint.as_str(),
            c.unmodelled[0].property,
            c.unmodelled[0].value
        ),
        ("joint2", "frictionloss", 0.7)
    );
}
