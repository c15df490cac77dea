//! Sensing and actuation on the 7-DOF arm: the 6-axis tip sensor of MuJoCo through the
//! spatial sensing stage (with its low-pass), seeded noise on q, q̇ and the wrench, the
//! observer as a wrench source, and the joint-space actuation stage at N = 7 clamping as
//! MuJoCo's actuators do.
//!
//! Measured numbers are printed (`cargo test --release --test spatial -- sensing::
//! --nocapture`).

use cosim::control::MomentumObserver;
use cosim::model::spatial::SpatialChain;
use cosim::sim::{
    Actuation, Plant, SpatialLoad, SpatialMujocoPlant, SpatialNoise, SpatialPlant, SpatialPoint,
    SpatialSensing, SpatialTruth, WrenchSource,
};
use nalgebra::{SVector, Vector6};

use crate::panda_plant as panda;
type V7 = SVector<f64, 7>;
const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
const W: [f64; 6] = [12.0, -7.0, 9.0, 0.8, -0.5, 1.1];

fn tip(w: &Vector6<f64>) -> [SpatialLoad; 1] {
    [SpatialLoad {
        at: SpatialPoint::Tip,
        force: w.fixed_rows::<3>(0).into(),
        torque: w.fixed_rows::<3>(3).into(),
    }]
}

fn truth(chain: &SpatialChain<7>, q: &V7, w: &Vector6<f64>) -> SpatialTruth<7> {
    let j = chain.tip_jacobian(q);
    SpatialTruth {
        q: *q,
        qd: V7::zeros(),
        jacobian: j,
        tip_wrench: *w,
        tau_e: -(j.transpose() * w),
    }
}

/// The sensor source passes MuJoCo's reading (the applied wrench to 1e-12, as
/// tests/spatial/mujoco_plant.rs measures) and τe = −Jᵀ ŵ; a 10 Hz low-pass at 1 kHz moves by
/// α = 1 − e^{−2π·10·1e-3} of a step (exact arithmetic of the filter: 1e-12).
#[test]
fn the_sensor_source_reads_mujoco_and_low_passes() {
    let (model, arm, chain) = panda();
    let q0 = V7::from(READY);
    let w = Vector6::from(W);
    let mut plant = SpatialMujocoPlant::<7>::new(&model, &arm, &q0, &V7::zeros()).expect("plant");
    plant.set_loads(&tip(&w)).expect("tip");
    let mut s = SpatialSensing::new(SpatialNoise::default(), WrenchSource::sensor(None, 1e-3));
    let t = truth(&chain, &q0, &w);
    let m = s.sense(1e-3, &t, &mut plant, &V7::zeros()).expect("sense");
    assert!((m.wrench - w).amax() < 1e-12, "{}", m.wrench);
    assert!((m.tau_e - t.tau_e).amax() < 1e-11, "{}", m.tau_e - t.tau_e);
    assert_eq!((m.q, m.qd), (q0, V7::zeros()));

    let mut s = SpatialSensing::new(
        SpatialNoise::default(),
        WrenchSource::sensor(Some(10.0), 1e-3),
    );
    let first = s.sense(1e-3, &t, &mut plant, &V7::zeros()).expect("sense");
    plant.set_loads(&[]).expect("none");
    let second = s.sense(1e-3, &t, &mut plant, &V7::zeros()).expect("sense");
    let alpha = 1.0 - (-2.0 * std::f64::consts::PI * 10.0 * 1e-3_f64).exp();
    assert!((first.wrench - w).amax() < 1e-12);
    assert!(
        (second.wrench - w * (1.0 - alpha)).amax() < 1e-12,
        "{}",
        second.wrench
    );
    // The raw reading is the unfiltered one: the wrench is gone.
    assert!(s.raw_reading().amax() < 1e-12, "{}", s.raw_reading());
}

/// Noise is seeded (the same seed draws the same numbers) and has the standard deviations
/// asked for: over 4000 draws the sample deviation of a Gaussian is within 1/√(2n) = 1.1 % of
/// σ (one standard error); bound 6 % (over 5 standard errors), on every component.
#[test]
fn noise_is_seeded_with_the_levels_asked_for() {
    let (model, arm, chain) = panda();
    let q0 = V7::from(READY);
    let w = Vector6::from(W);
    let mut plant = SpatialMujocoPlant::<7>::new(&model, &arm, &q0, &V7::zeros()).expect("plant");
    let noise = SpatialNoise {
        seed: 11,
        q: 1e-3,
        qd: 2e-3,
        force: 0.5,
        torque: 0.05,
    };
    let t = truth(&chain, &q0, &w);
    let draw = |plant: &mut SpatialMujocoPlant<'_, 7>, n: usize| {
        let mut s = SpatialSensing::new(noise, WrenchSource::Exact);
        (0..n)
            .map(|_| s.sense(1e-3, &t, plant, &V7::zeros()).expect("exact"))
            .collect::<Vec<_>>()
    };
    let (a, b) = (draw(&mut plant, 3), draw(&mut plant, 3));
    assert_eq!(a, b);
    let many = draw(&mut plant, 4000);
    let sd = |f: &dyn Fn(&cosim::sim::SpatialMeasurement<7>) -> f64| {
        let n = many.len() as f64;
        let mean = many.iter().map(f).sum::<f64>() / n;
        (many.iter().map(|m| (f(m) - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    };
    let mut worst = 0.0f64;
    for k in 0..6 {
        let want = if k < 3 { noise.force } else { noise.torque };
        worst = worst.max((sd(&|m| m.wrench[k]) / want - 1.0).abs());
    }
    for i in 0..7 {
        worst = worst.max((sd(&|m| m.q[i]) / noise.q - 1.0).abs());
        worst = worst.max((sd(&|m| m.qd[i]) / noise.qd - 1.0).abs());
    }
    println!("noise: worst relative error of the sample deviation {worst:.3}");
    assert!(worst < 0.06, "{worst}");
}

/// The observer as a wrench source: nothing at the first tick (no period behind it), then
/// the backward-Euler step response 1 − (1 + K dt)^−k on the arm held still by
/// τ = g − Jᵀ w in MuJoCo (the exact model: q̈ is round-off). Measured 3.7e-15 relative over
/// 0.2 s (printed); bound 1e-12, round-off of the momentum sums of ~10 N m.
#[test]
fn the_observer_source_estimates_the_wrench_on_mujoco() {
    let (model, arm, chain) = panda();
    let q0 = V7::from(READY);
    let w = Vector6::from(W);
    let mut plant = SpatialMujocoPlant::<7>::new(&model, &arm, &q0, &V7::zeros()).expect("plant");
    plant.set_loads(&tip(&w)).expect("tip");
    let (k, dt) = (50.0, 1e-3);
    let obs = MomentumObserver::new(chain.clone(), k, &q0, &V7::zeros()).expect("valid");
    let mut s = SpatialSensing::new(
        SpatialNoise::default(),
        WrenchSource::Observer(Box::new(obs)),
    );
    let hold = chain.gravity_torque(&q0) - chain.tip_jacobian(&q0).transpose() * w;
    let first = s
        .sense(dt, &truth(&chain, &q0, &w), &mut plant, &hold)
        .expect("t = 0");
    assert_eq!(first.wrench, Vector6::zeros());
    plant.set_torque(&hold);
    let mut worst = 0.0f64;
    for n in 1..=200 {
        plant.step().expect("step");
        let q = plant.q();
        let mut t = truth(&chain, &q, &w);
        t.qd = plant.qd();
        let m = s.sense(dt, &t, &mut plant, &hold).expect("observer");
        let step = 1.0 - (1.0 + k * dt).powi(-n);
        worst = worst.max((m.wrench - w * step).amax() / w.amax());
    }
    println!("observer on MuJoCo, held arm: max |ŵ − w (1 − (1 + K dt)^−k)| / |w| = {worst:.1e}");
    assert!(worst < 1e-12, "{worst}");
}

/// The joint-space actuation stage works at N = 7 as it is: given panda7's actuator ranges
/// (±87 N m on joints 1–4, ±12 on 5–7) it clamps exactly as MuJoCo's actuators do, bit for
/// bit.
#[test]
fn actuation_clamps_seven_joints_as_mujoco_does() {
    let (model, arm, _) = panda();
    let ranges: Vec<[f64; 2]> = arm
        .actuators
        .iter()
        .map(|a| a.as_ref().and_then(|a| a.torque_range()).expect("limited"))
        .collect();
    let mut act = Actuation::<7>::new(0, 10, None).with_range(Some(&ranges));
    let tau = V7::from([100.0, -90.0, 50.0, -200.0, 11.0, -13.0, 40.0]);
    let applied = act.actuate(0, &tau);
    assert_eq!(
        applied,
        V7::from([87.0, -87.0, 50.0, -87.0, 11.0, -12.0, 12.0])
    );
    let mut plant =
        SpatialMujocoPlant::<7>::new(&model, &arm, &V7::from(READY), &V7::zeros()).expect("plant");
    plant.set_torque(&tau);
    assert_eq!(plant.applied_torque().expect("actuators"), applied);
    // And MuJoCo's own actuation stage agrees after a step.
    plant.step().expect("step");
    let f = plant.data().qfrc_actuator();
    assert_eq!(V7::from_fn(|l, _| f[arm.dofs[l]]), applied);
}
