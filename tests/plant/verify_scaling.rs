//! A `verify` that scales to the model: the open-loop excitation is sized
//! from the model's inertia and its actuators' limits, tolerances are relative to each
//! quantity's size, and a failure on a plant with features the analytic model lacks names them.

use cosim::study::verify::{VerifyOptions, verify};

use crate::common::root;
use crate::planar3_replaced;

fn opts() -> VerifyOptions {
    VerifyOptions {
        states: 10,
        ..Default::default()
    }
}

#[test]
fn a_small_arm_in_the_x_z_plane_verifies_without_being_spun() {
    // Link inertias ~1e-3 kg m², ctrlrange ±0.5 N m: the old fixed 20 N m excitation spun such
    // an arm through thousands of radians. Sized from M_ii (2 rad/s²), joint 1 capped at half
    // its range, the trajectory stays within 1 rad (the tolerance stays 1e-9 · max(1, |q|)).
    let r = verify(&root().join("tests/models/small_xz.xml"), &opts()).unwrap();
    for c in &r.checks {
        eprintln!(
            "{:<34} {:.3e} tol {:.1e} {:?}",
            c.quantity, c.max_abs, c.tolerance, c.note
        );
    }
    assert!(r.pass);
    let q = r
        .checks
        .iter()
        .find(|c| c.quantity.starts_with("open-loop q"))
        .unwrap();
    assert_eq!(
        q.tolerance, 1e-9,
        "max |q| over the trajectory exceeded 1 rad"
    );
    let note = q.note.as_deref().unwrap();
    assert!(
        note.contains("capped at half the actuators' range (joint 1 at 0.25 N m)"),
        "{note}"
    );
}

#[test]
fn planar3_with_ctrlrange_50_verifies_and_names_the_limits() {
    let m = planar3_replaced(
        "c50",
        r#"<motor gear="1" ctrllimited="false"/>"#,
        r#"<motor gear="1" ctrllimited="true" ctrlrange="-50 50"/>"#,
    );
    let r = verify(&m, &opts()).unwrap();
    assert!(r.pass, "{:#?}", r.checks);
    let f: Vec<&str> = r.plant_features.iter().map(|u| u.feature).collect();
    assert_eq!(f, ["actuator limits"; 3]);
    let q = r
        .checks
        .iter()
        .find(|c| c.quantity.starts_with("open-loop q"))
        .unwrap();
    assert!(
        q.note.as_deref().unwrap().contains("joint 1 at 25 N m"),
        "{:?}",
        q.note
    );
}

#[test]
fn a_fluid_medium_fails_the_dynamics_checks_and_is_named_as_the_cause() {
    let m = planar3_replaced(
        "fluid",
        r#"<option timestep="0.001""#,
        r#"<option density="1.2" timestep="0.001""#,
    );
    let r = verify(&m, &opts()).unwrap();
    assert!(!r.pass);
    // Every check still prints (10 rows), and the cause is named.
    assert_eq!(r.checks.len(), 10);
    assert_eq!(r.causes.len(), 1);
    assert!(
        r.causes[0].starts_with("fluid (model): a medium of density 1.2"),
        "{:?}",
        r.causes
    );
    // Kinematics is untouched by the fluid: those checks still pass.
    assert!(
        r.checks
            .iter()
            .find(|c| c.quantity == "tip Jacobian J(q)")
            .unwrap()
            .pass
    );
}
