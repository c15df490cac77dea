//! The generalized-momentum observer (`control::MomentumObserver`, (O2)) on the 7-DOF spatial
//! chain: on the analytic spatial plant with a constant tip wrench w, τ̂e converges to −Jᵀ w
//! (the project's convention, τe = −J_pᵀ f for a load ON the robot) with the first-order time
//! constant its gain predicts, and the tip wrench estimate recovers w.
//!
//! Measured numbers are printed (`cargo test --release --test spatial -- observer::
//! --nocapture`).

use cosim::control::MomentumObserver;
use cosim::sim::{Plant, SpatialAnalyticPlant, SpatialLoad, SpatialPlant, SpatialPoint};
use nalgebra::{SVector, Vector6};

type V7 = SVector<f64, 7>;
const DT: f64 = 1e-3;
const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

/// One row per tick: (t, τ̂e, −Jᵀ(q) w, ŵ).
type Row = (f64, V7, V7, Vector6<f64>);

/// The plant at rest at READY with the tip wrench `w` from t = 0, held by gravity compensation
/// and a PD hold of READY (kp = ω² M_ii, kd = 2 ω M_ii, ω = 10 rad/s: critically damped per
/// joint; without feed-forward of w, so the arm deflects and settles) plus, if `swing`, a
/// sinusoid per joint; with `feed_forward` instead τ = g(q) − Jᵀ(q) w, which holds the arm
/// exactly still (q̈ = 0, the observer is not told about w). The observer (gain `k`) is on the
/// exact model, updated each 1 ms period with the torque held over it.
fn run(w: Vector6<f64>, k: f64, seconds: f64, swing: bool, feed_forward: bool) -> Vec<Row> {
    let chain = crate::panda().2;
    let q0 = V7::from(READY);
    let mut plant = SpatialAnalyticPlant::new(chain.clone(), &q0, &V7::zeros(), DT);
    plant
        .set_loads(&[SpatialLoad {
            at: SpatialPoint::Tip,
            force: w.fixed_rows::<3>(0).into(),
            torque: w.fixed_rows::<3>(3).into(),
        }])
        .expect("tip");
    let mut obs = MomentumObserver::new(chain.clone(), k, &q0, &V7::zeros()).expect("valid");
    let m = chain.mass_matrix(&q0).diagonal();
    let mut rows = Vec::new();
    for i in 0..(seconds / DT).round() as usize {
        let t = i as f64 * DT;
        let (q, qd) = (plant.q(), plant.qd());
        let tau = if feed_forward {
            chain.gravity_torque(&q) - chain.tip_jacobian(&q).transpose() * w
        } else {
            chain.gravity_torque(&q)
                + V7::from_fn(|j, _| {
                    let wiggle = if swing {
                        0.5 * m[j] * (2.0 * t * (1.0 + j as f64)).sin()
                    } else {
                        0.0
                    };
                    100.0 * m[j] * (q0[j] - q[j]) - 20.0 * m[j] * qd[j] + wiggle
                })
        };
        plant.set_torque(&tau);
        plant.step().expect("step");
        let (q, qd) = (plant.q(), plant.qd());
        obs.update(&q, &qd, &tau, DT).expect("finite");
        let want = -(chain.tip_jacobian(&q).transpose() * plant.tip_wrench_sensor().expect("w"));
        let wh = obs.tip_wrench_estimate(&q).expect("regular at READY");
        rows.push(((i + 1) as f64 * DT, obs.tau_e_estimate(), want, wh));
    }
    rows
}

const W: [f64; 6] = [10.0, -6.0, 8.0, 0.6, -0.4, 0.5];

/// Step response: τ̂e / (−Jᵀw) follows the backward-Euler recursion of (O2),
/// 1 − (1 + K dt)^−k, i.e. a first-order lag with time constant dt / ln(1 + K dt) (51.0 ms
/// at K = 20/s: 1/K + dt/2 to first order). The 63.2 % crossing is measured by linear
/// interpolation between ticks on an arm held exactly still (the feed-forward), where the
/// recursion is exact: bound ±1 ms (one tick) on the crossing, and 1e-9 on the ratio tick by
/// tick (round-off of the momentum sums; measured in the printed line).
#[test]
fn the_estimate_is_a_first_order_lag_with_the_time_constant_of_its_gain() {
    let k = 20.0;
    let w = Vector6::from(W);
    let rows = run(w, k, 0.3, false, true);
    let ratio = |r: &Row| r.1.dot(&r.2) / r.2.norm_squared();
    let level = 1.0 - (-1.0f64).exp();
    let i = rows
        .iter()
        .position(|r| ratio(r) >= level)
        .expect("crosses 63 %");
    let (a, b) = (&rows[i - 1], &rows[i]);
    let t63 = a.0 + (level - ratio(a)) / (ratio(b) - ratio(a)) * DT;
    let predicted = DT / (1.0 + k * DT).ln();
    // And tick by tick against the recursion.
    let worst = rows
        .iter()
        .enumerate()
        .map(|(n, r)| (ratio(r) - (1.0 - (1.0 + k * DT).powi(-(n as i32 + 1)))).abs())
        .fold(0.0f64, f64::max);
    println!(
        "panda7 observer, K = {k}/s: 63.2 % at t = {:.2} ms (predicted dt/ln(1 + K dt) = {:.2} ms, 1/K = {:.1} ms); max |ratio − recursion| = {worst:.1e}",
        t63 * 1e3,
        predicted * 1e3,
        1e3 / k
    );
    assert!((t63 - predicted).abs() < DT, "{t63} vs {predicted}");
    assert!(worst < 1e-9, "{worst}");
}

/// On an arm that deflects under w and settles (the PD hold) or keeps swinging: after 5 time
/// constants within 2 % of the largest |Jᵀw| (e⁻⁵-like 0.76 % of backward Euler at K dt =
/// 0.05, plus the first-order lag behind Jᵀw changing while the arm moves; measured 1.14 %
/// held, 1.15 % swinging, printed), as on the planar arm. Converged (held, 2.5–3 s):
/// τ̂e = −Jᵀw and ŵ = w to the discretisation of (O2) and the residual motion (measured
/// 3.5e-7 relative and 1.7e-6 N / N m); bounds 1e-6 and 1e-5, as for the planar observer.
#[test]
fn the_estimate_converges_to_minus_j_transpose_w_and_recovers_the_wrench() {
    let k = 50.0;
    let w = Vector6::from(W);
    for swing in [false, true] {
        let rows = run(w, k, 3.0, swing, false);
        let scale = rows.iter().fold(0.0f64, |a, r| a.max(r.2.amax()));
        let err_after = |from: f64| {
            rows.iter()
                .filter(|r| r.0 >= from)
                .fold((0.0f64, 0.0f64), |(e, f), r| {
                    (e.max((r.1 - r.2).amax() / scale), f.max((r.3 - w).amax()))
                })
        };
        let (e5, f5) = err_after(5.0 / k);
        let (late, late_w) = err_after(2.5);
        println!(
            "panda7 observer, K = {k}/s, {}: after 5/K max |τ̂e + Jᵀw| / max|Jᵀw| = {e5:.2e} (|ŵ − w| {f5:.2e}); after 2.5 s {late:.2e} ({late_w:.2e})",
            if swing { "swinging" } else { "held" }
        );
        assert!(e5 < 2e-2, "{e5}");
        if !swing {
            assert!(late < 1e-6, "{late}");
            assert!(late_w < 1e-5, "{late_w}");
        }
    }
    // Without a load, on a swinging arm, r measures only (O2)'s discretisation: a C in place
    // of Cᵀ (or a sign error) shows as an O(|C q̇|) residual.
    let rows = run(Vector6::zeros(), k, 2.0, true, false);
    let worst = rows.iter().fold(0.0f64, |a, r| a.max(r.1.amax()));
    println!("no load, swinging: max |τ̂e| = {worst:.2e} N m");
    // Measured 2.4e-7 N m; bound 1e-4 N m, far below the O(1 N m) a C in place of Cᵀ leaves
    // (2.3 N m on the planar Table I arm, control::observer tests).
    assert!(worst < 1e-4, "{worst}");
}
