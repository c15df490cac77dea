//! Spatial inverse kinematics (`model::spatial::SpatialIk`) on the 7-DOF panda7: round trips
//! q → tip pose → IK from a perturbed seed → tip pose, inside the joint limits, and the error
//! for a target out of reach.
//!
//! Measured numbers are printed (`cargo test --release --test spatial -- ik::
//! --nocapture`).

use cosim::mjcf::SpatialArm;
use cosim::model::spatial::{IkTarget, SpatialIk, SpatialIkError, rotation_vector};
use nalgebra::{SVector, Vector3};

use crate::panda;
type V7 = SVector<f64, 7>;

/// Poses inside panda7's joint ranges: the ready keyframe and four others spread over the
/// workspace (joint 4 stays in its negative range, joint 6 in [−0.02, 3.75]).
const POSES: [[f64; 7]; 5] = [
    [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
    [0.6, 0.3, -0.4, -1.8, 0.5, 2.2, -0.3],
    [-1.2, -0.2, 0.9, -2.6, -0.7, 1.2, 1.5],
    [2.0, 0.8, -1.5, -1.0, 1.9, 0.6, -2.0],
    [-0.3, 1.2, 0.2, -0.5, -1.4, 3.0, 0.4],
];

/// A seed 0.1–0.2 rad off every joint (alternating signs), clamped into the ranges.
fn seed(q: &V7, arm: &SpatialArm) -> V7 {
    V7::from_fn(|i, _| {
        let s = q[i] + if i % 2 == 0 { 0.15 } else { -0.1 };
        arm.ranges[i].map_or(s, |[lo, hi]| s.clamp(lo, hi))
    })
}

fn within_limits(q: &V7, arm: &SpatialArm) -> bool {
    (0..7).all(|i| arm.ranges[i].is_none_or(|[lo, hi]| (lo..=hi).contains(&q[i])))
}

/// Bound 1e-10 m / rad (required): the iteration stops as soon as |e| < 1e-12 (its
/// tolerance; the last Gauss-Newton steps converge quadratically), measured ≤ 9.9e-13 m and
/// ≤ 5.9e-13 rad over the five poses in ≤ 19 iterations (printed).
#[test]
fn pose_and_position_round_trips_from_a_perturbed_seed() {
    let (_, arm, chain) = panda();
    let ik = SpatialIk::new(&chain)
        .with_limits(&arm.ranges)
        .expect("ranges");
    let (mut worst_p, mut worst_r, mut most_it) = (0.0f64, 0.0f64, 0);
    for q in POSES {
        let q = V7::from(q);
        assert!(within_limits(&q, &arm));
        let want = chain.tip_pose(&q);
        let target = IkTarget::Pose {
            position: want.position,
            rotation: want.rotation,
        };
        let sol = ik.solve(&target, &seed(&q, &arm)).expect("reachable");
        let got = chain.tip_pose(&sol.q);
        let (ep, er) = (
            (got.position - want.position).norm(),
            rotation_vector(&(got.rotation * want.rotation.transpose())).norm(),
        );
        assert!(ep < 1e-10 && er < 1e-10, "{q}: {ep:e} m, {er:e} rad");
        assert!(within_limits(&sol.q, &arm), "{}", sol.q);
        // The seed is 0.15 rad off a solution and the pull keeps the self-motion near it:
        // the solution found is the one the seed was perturbed from, to ~the seed offset.
        assert!((sol.q - q).amax() < 0.3, "{} vs {q}", sol.q);
        let pos = ik
            .solve(&IkTarget::Position(want.position), &seed(&q, &arm))
            .expect("reachable");
        let ep3 = (chain.tip_pose(&pos.q).position - want.position).norm();
        assert!(ep3 < 1e-10, "{ep3:e}");
        assert!(within_limits(&pos.q, &arm));
        worst_p = worst_p.max(ep).max(ep3);
        worst_r = worst_r.max(er);
        most_it = most_it.max(sol.iterations).max(pos.iterations);
    }
    println!(
        "panda7 IK round trips: max position error {worst_p:.1e} m, max rotation error \
         {worst_r:.1e} rad, at most {most_it} iterations"
    );
}

/// A target 3 m from the base (panda7 reaches ~1.2 m) stops with the distance it got to; a
/// non-finite target and a non-rotation are refused by name.
#[test]
fn an_unreachable_target_says_how_far_it_got() {
    let (_, arm, chain) = panda();
    let ik = SpatialIk::new(&chain)
        .with_limits(&arm.ranges)
        .expect("ranges");
    let q0 = V7::from(POSES[0]);
    let e = ik
        .solve(&IkTarget::Position(Vector3::new(3.0, 0.0, 0.5)), &q0)
        .expect_err("out of reach");
    let SpatialIkError::NotConverged {
        position_error,
        iterations,
        ..
    } = &e
    else {
        panic!("{e}");
    };
    println!("unreachable: {e}");
    // The arm's reach from the shoulder (0.333 m up) is < 1.2 m, so the tip stays ≥ 1.7 m away.
    assert!(*position_error > 1.7 && *position_error < 3.0, "{e}");
    assert!(*iterations > 0);
    assert!(
        e.to_string()
            .starts_with("inverse kinematics did not converge"),
        "{e}"
    );
    let e = ik
        .solve(&IkTarget::Position(Vector3::new(f64::NAN, 0.0, 0.0)), &q0)
        .expect_err("NaN");
    assert!(e.to_string().contains("target position"), "{e}");
    let e = ik
        .solve(
            &IkTarget::Pose {
                position: Vector3::zeros(),
                rotation: nalgebra::Matrix3::identity() * 2.0,
            },
            &q0,
        )
        .expect_err("not a rotation");
    assert!(e.to_string().contains("not a rotation"), "{e}");
    let e = SpatialIk::new(&chain)
        .with_limits(&arm.ranges[..3])
        .expect_err("3 of 7");
    assert!(
        e.to_string().contains("3 joint limits given for 7 joints"),
        "{e}"
    );
}
