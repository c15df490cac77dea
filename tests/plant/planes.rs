//! Any plane: a chain of parallel hinges about any axis is read in its plane
//! (task coordinates (p · e1, p · e2), see `mjcf::Plane`), and the Table I arm drawn as
//! MuJoCo's planar examples are (x-z plane, hinges about −y, gravity −z, links along +z,
//! `<default>` classes, an `<include>`d file: tests/models/table1_xz.xml) runs the paper
//! scenario to the same numbers as models/planar3.xml.

use std::path::Path;

use cosim::cosim::{PlantKind, RunOutput, run};
use cosim::mj::Model;
use cosim::mjcf::from_mjcf;
use cosim::study::verify::{VerifyOptions, verify};

use crate::common::root;

/// The paper scenario with the controller's model read from the plant: the x-z arm's links
/// point along +z at q = 0, so Table I's preset (links along +x at q = 0) is not its model.
fn paper_on(model: &Path, duration: f64) -> RunOutput {
    paper_with(model, duration, "from-mjcf")
}

fn paper_with(model: &Path, duration: f64, controller_model: &str) -> RunOutput {
    let r = crate::paper_on(model, duration, |s| {
        s.controller_model = controller_model.into()
    });
    run(&r.unwrap(), PlantKind::Mujoco).unwrap()
}

#[test]
fn the_table1_arm_in_the_x_z_plane_verifies_at_round_off() {
    let model = root().join("tests/models/table1_xz.xml");
    let opts = VerifyOptions {
        states: 20,
        duration: 0.5,
        ..Default::default()
    };
    let r = verify(&model, &opts).unwrap();
    for c in &r.checks {
        eprintln!("{:<34} {:.3e}", c.quantity, c.max_abs);
    }
    assert!(r.pass);
    // The chain is read in (x, z): gravity −z is −9.81 along e2, links along +z point along e2.
    let m = Model::from_xml(&model).unwrap();
    let c = from_mjcf(&m, "tip").unwrap();
    assert_eq!(c.plane.normal, [0.0, -1.0, 0.0]);
    assert_eq!((c.plane.e1, c.plane.e2), ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]));
    assert_eq!(c.params.gravity, [0.0, -9.81]);
    assert_eq!(c.params.links[0].next, [0.0, 1.6]);
}

#[test]
fn the_paper_scenario_gives_the_same_tip_in_the_x_z_plane_as_planar3() {
    // 2 s (the force ramp, the transient and most of the settling; the README's 12 s run
    // differs by the same order). Both integrate the same ODE
    // with the same scheme; the x-z arm is rotated by 90° in its plane at q = 0 (links along
    // +z), so the joint angles differ by the offsets and MuJoCo's 3-D arithmetic runs in
    // other components: the gap is round-off. Measured 1.4e-15 m max over the run (an
    // offset of π/2 is not exact in binary); 1e-9 m is the required bound.
    let a = paper_on(&root().join("models/planar3.xml"), 2.0);
    let b = paper_on(&root().join("tests/models/table1_xz.xml"), 2.0);
    let col = |o: &RunOutput, c: &str| o.log.column(c).unwrap().to_vec();
    let (xa, ya, xb, yb) = (col(&a, "x"), col(&a, "y"), col(&b, "x"), col(&b, "y"));
    assert_eq!(xa.len(), xb.len());
    let gap = (0..xa.len())
        .map(|i| (xa[i] - xb[i]).hypot(ya[i] - yb[i]))
        .fold(0.0, f64::max);
    let disp = (xa.last().unwrap() - 0.4).hypot(ya.last().unwrap() - 2.0);
    eprintln!("x-z vs x-y: max tip gap {gap:e} m over 2 s (tip displacement {disp:.6} m)");
    assert!(a.abort.is_none() && b.abort.is_none());
    assert!(gap <= 1e-9, "{gap:e}");
}

#[test]
fn paper_json_as_written_runs_the_x_z_arm_with_links_along_x_to_planar3s_numbers() {
    // scenarios/paper.json unchanged (controller model: the Table I preset) on the x-z arm
    // whose links lie along +x: hinges about −y read as (x, z) with e1 = x exactly, so every
    // number the analytic side uses is planar3's, and MuJoCo's products with the zero
    // components are exact. Measured: 0 m over 2 s (and over the README's 12 s run).
    let a = paper_with(&root().join("models/planar3.xml"), 2.0, "table1");
    let b = paper_with(&root().join("tests/models/table1_xz_x.xml"), 2.0, "table1");
    let gap = max_tip_gap(&a, &b);
    eprintln!("paper.json, x-z (links along x) vs planar3: max tip gap {gap:e} m");
    assert!(gap <= 1e-9, "{gap:e}");
}

fn max_tip_gap(a: &RunOutput, b: &RunOutput) -> f64 {
    let col = |o: &RunOutput, c: &str| o.log.column(c).unwrap().to_vec();
    let (xa, ya, xb, yb) = (col(a, "x"), col(a, "y"), col(b, "x"), col(b, "y"));
    assert_eq!(xa.len(), xb.len());
    assert!(a.abort.is_none() && b.abort.is_none());
    (0..xa.len())
        .map(|i| (xa[i] - xb[i]).hypot(ya[i] - yb[i]))
        .fold(0.0, f64::max)
}

const TWO_LINK: &str = r#"<mujoco><compiler angle="radian"/>
  <option gravity="GRAVITY"/>
  <worldbody><body name="l1"><joint name="j1" axis="AXIS1"/>
    <inertial pos="0.5 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
    <body name="l2" pos="1 0 0"><joint name="j2" axis="AXIS2"/>
      <inertial pos="0.5 0 0" mass="1" diaginertia="0.1 0.1 0.1"/><site name="tip" pos="1 0 0"/>
    </body></body></worldbody>
  <actuator><motor joint="j1"/><motor joint="j2"/></actuator></mujoco>"#;

fn two_link(axis1: &str, axis2: &str, gravity: &str) -> Model {
    let xml = TWO_LINK
        .replace("AXIS1", axis1)
        .replace("AXIS2", axis2)
        .replace("GRAVITY", gravity);
    Model::from_xml_str(&xml).unwrap()
}

#[test]
fn gravity_normal_to_the_plane_has_no_in_plane_part_and_any_axis_works() {
    // Hinges about +x: e1 = world y (x is the normal), e2 = x × y = z.
    let p = cosim::mjcf::Plane::normal_to([1.0, 0.0, 0.0]);
    assert_eq!((p.e1, p.e2), ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]));
    // Links along x with hinges about x have no length in the plane: refused as degenerate
    // rather than silently wrong.
    assert!(from_mjcf(&two_link("1 0 0", "1 0 0", "0 0 -9.81"), "tip").is_err());
    // Hinges about −y with gravity along y (normal to the plane): no in-plane gravity.
    let c = from_mjcf(&two_link("0 -1 0", "0 -1 0", "0 9.81 0"), "tip").unwrap();
    assert_eq!(c.params.gravity, [0.0, 0.0]);
    assert_eq!(c.params.links[0].next, [1.0, 0.0]);
}

#[test]
fn hinges_that_are_not_parallel_or_turn_the_other_way_are_refused_with_every_problem() {
    let e = from_mjcf(&two_link("0 -1 0", "0 1 0", "0 0 -9.81"), "tip")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("joint 'j2'") && e.contains("expected -y (0 -1 0) like joint 'j1'"),
        "{e}"
    );
    // Several problems: all in one message (a tilted hinge, a site that does not exist).
    let e = from_mjcf(&two_link("0 0 1", "0 1 1", "0 0 -9.81"), "nosuchsite")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("joint 'j2'") && e.contains("expected +z (0 0 1)"),
        "{e}"
    );
    assert!(
        e.contains("end-effector site") && e.contains("nosuchsite"),
        "{e}"
    );
}
