//! MuJoCo as a spatial plant (`sim::SpatialMujocoPlant`) against the analytic spatial plant on
//! the 7-DOF panda7, both driven through the `SpatialPlant` trait: joint torques, a tip wrench
//! and a force on a middle link; and the 6-axis tip sensor reading a known wrench.
//!
//! Measured numbers are printed (`cargo test --release --test spatial -- mujoco_plant::
//! --nocapture`).

use cosim::mj::Model;
use cosim::mjcf::spatial_from_mjcf;
use cosim::sim::{
    Plant, PlantError, SpatialAnalyticPlant, SpatialLoad, SpatialMujocoPlant, SpatialPlant,
    SpatialPlantSetupError, SpatialPoint, TorqueInput,
};
use nalgebra::{SVector, Vector3, Vector6};

use crate::panda_plant as panda;
type V7 = SVector<f64, 7>;

/// The ready pose of panda7's keyframe (away from every joint limit).
const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

/// The loads of the agreement runs: a tip wrench and a force at `mid_point` of link 3 (the
/// fourth link).
fn loads(mid_point: Vector3<f64>) -> [SpatialLoad; 2] {
    [
        SpatialLoad {
            at: SpatialPoint::Tip,
            force: Vector3::new(6.0, -4.0, 5.0),
            torque: Vector3::new(0.3, -0.2, 0.4),
        },
        SpatialLoad {
            at: SpatialPoint::Link {
                link: 3,
                point: mid_point,
            },
            force: Vector3::new(-8.0, 5.0, 3.0),
            torque: Vector3::zeros(),
        },
    ]
}

/// Both plants from READY with q̇0 = 0.2 (−1)^l, `seconds` of gravity compensation, a PD hold
/// of READY (ω = 10 rad/s per joint, so the loads do not run the arm into its limits) and a
/// sinusoid per joint, computed from the analytic plant's state and fed to both; the loads
/// held throughout. Returns the largest |Δq| (rad).
fn agreement(loads: &[SpatialLoad], seconds: f64, dt: f64) -> f64 {
    let (mut model, arm, chain) = panda();
    model.set_timestep(dt);
    let q0 = V7::from(READY);
    let qd0 = V7::from_fn(|l, _| 0.2 * (-1.0f64).powi(l as i32));
    let mut mj = SpatialMujocoPlant::<7>::new(&model, &arm, &q0, &qd0).expect("plant");
    assert_eq!(mj.torque_input(), TorqueInput::Actuators);
    assert!(mj.has_tip_body());
    let mut an = SpatialAnalyticPlant::new(chain.clone(), &q0, &qd0, dt);
    SpatialPlant::set_loads(&mut mj, loads).expect("loads");
    SpatialPlant::set_loads(&mut an, loads).expect("loads");
    let m0 = chain.mass_matrix(&q0).diagonal();
    let mut worst = 0.0f64;
    for k in 0..(seconds / dt).round() as usize {
        let t = k as f64 * dt;
        let (q, qd) = (Plant::q(&an), Plant::qd(&an));
        let g = chain.gravity_torque(&q);
        let tau = V7::from_fn(|l, _| {
            let (kp, kd) = (100.0 * m0[l], 20.0 * m0[l]);
            g[l] + kp * (q0[l] - q[l]) - kd * qd[l]
                + 0.5 * m0[l] * (2.0 * t * (1.0 + l as f64)).sin()
        });
        for p in [&mut mj as &mut dyn SpatialPlant<7>, &mut an] {
            p.set_torque(&tau);
            p.step().expect("step");
        }
        // Every joint torque stays inside panda7's ctrlrange, so MuJoCo applies τ unclamped.
        assert_eq!(mj.applied_torque().expect("actuators"), tau, "t = {t}");
        assert!(
            arm.dofs
                .iter()
                .all(|&v| mj.data().qfrc_constraint()[v] == 0.0),
            "a joint limit engaged at t = {t} s"
        );
        worst = worst.max((Plant::q(&mj) - Plant::q(&an)).amax());
    }
    worst
}

/// With every load at a body's centre of mass (the tip body at the flange; link 3's own centre
/// of mass) MuJoCo's `xfrc_applied` acts where the analytic plant's Jᵀ w does at every RK4
/// stage: the two agree as without loads (3.3e-12 rad over 2 s, tests/spatial/analytic_plant.rs).
/// Measured 5.5e-13 rad over 1.5 s; bound 1e-9, `cosim verify`'s trajectory bound.
#[test]
fn loads_at_centres_of_mass_agree_with_the_analytic_plant_to_round_off() {
    let (_, arm, _) = panda();
    let com3 = Vector3::from(arm.params.links[3].com);
    let worst = agreement(&loads(com3), 1.5, 1e-3);
    println!("panda7, tip wrench + force at link 3's COM, 1.5 s RK4: max |Δq| = {worst:.2e} rad");
    assert!(worst < 1e-9, "{worst}");
}

/// A force at a point of link 3 that is no body's centre of mass goes to the body's row with
/// the moment moved to its centre of mass, held over each step while RK4's stages move the
/// body (the analytic plant moves the point with every stage). With the lever of the state at
/// the start of each step the two plants drifted 2.4e-3 rad apart over 1.5 s (measured, a
/// first-order difference); with the lever carried to mid-step by the body's rotation (the
/// mean over RK4's stages, see `sim::spatial_mujoco_plant`) it is a second-order one:
/// measured 1.24e-5 rad at dt = 1 ms and 3.08e-6 rad at 0.5 ms (ratio 4.0, printed). Bounds:
/// 3e-5 rad at 1 ms, and the ratio between 3 and 5 (second order; first order would give 2).
#[test]
fn a_force_off_the_centre_of_mass_costs_a_second_order_difference() {
    let (_, arm, _) = panda();
    let off = Vector3::from(arm.params.links[3].com) + Vector3::new(0.05, -0.04, 0.08);
    let worst = agreement(&loads(off), 1.5, 1e-3);
    let half = agreement(&loads(off), 1.5, 5e-4);
    println!(
        "panda7, tip wrench + force 0.1 m off link 3's COM, 1.5 s RK4: max |Δq| = {worst:.2e} rad at dt = 1 ms, {half:.2e} rad at 0.5 ms"
    );
    assert!(worst < 3e-5, "{worst}");
    let order = worst / half;
    assert!((3.0..5.0).contains(&order), "{order}");
    // The difference is the transferred moment's: with the tip wrench alone the two agree to
    // round-off again.
    let without = agreement(&loads(off)[..1], 1.5, 1e-3);
    assert!(without < 1e-9, "{without}");
}

/// The arm held still by τ = g(q) − Jᵀ w under a tip wrench w (the analytic model is exact,
/// so MuJoCo's q̈ is round-off): the sensor reads w, world frame, ON the robot, moment about
/// the flange. The sensor body is massless, so the reading does not depend on the arm's
/// motion: the same holds on a swinging arm. Measured 3.6e-15 N / N m (still) and 1.2e-14
/// (swinging); bound 1e-12 (round-off of rotating sums of a few N through 8 frames).
#[test]
fn the_tip_sensor_reads_a_known_wrench_on_the_robot_in_the_world_frame() {
    let (model, arm, chain) = panda();
    let q0 = V7::from(READY);
    let w = Vector6::new(12.0, -7.0, 9.0, 0.8, -0.5, 1.1);
    let mut mj = SpatialMujocoPlant::<7>::new(&model, &arm, &q0, &V7::zeros()).expect("plant");
    let s = mj.sensor().expect("the loader added a force-torque sensor");
    assert_ne!(s.site, arm.tip_site);
    let tip = [SpatialLoad {
        at: SpatialPoint::Tip,
        force: w.fixed_rows::<3>(0).into(),
        torque: w.fixed_rows::<3>(3).into(),
    }];
    mj.set_loads(&tip).expect("tip");
    let hold = chain.gravity_torque(&q0) - chain.tip_jacobian(&q0).transpose() * w;
    mj.set_torque(&hold);
    let mut still = 0.0f64;
    for _ in 0..200 {
        mj.step().expect("step");
        still = still.max((mj.tip_wrench_sensor().expect("sensor") - w).amax());
    }
    let drift = (Plant::q(&mj) - q0).amax();
    println!("held arm: sensor − w = {still:.1e}, drift of q over 0.2 s {drift:.1e} rad");
    // The hold is exact (τ = g − Jᵀ w with MuJoCo's own parameters): q̈ ~ 1e-13, drift ~ 1e-15.
    // A sign error in the load path would accelerate the arm by ~|2 Jᵀ w| / M: ~1 rad in 0.2 s.
    assert!(drift < 1e-9, "{drift}");
    assert!(still < 1e-12, "{still}");

    // Swinging, plus a force on link 2 that the tip sensor must not see.
    let mut mj =
        SpatialMujocoPlant::<7>::new(&model, &arm, &q0, &V7::from_element(0.3)).expect("plant");
    let mut both = tip.to_vec();
    both.push(SpatialLoad {
        at: SpatialPoint::Link {
            link: 2,
            point: Vector3::new(0.02, 0.0, -0.05),
        },
        force: Vector3::new(20.0, 0.0, -10.0),
        torque: Vector3::new(0.0, 1.0, 0.0),
    });
    mj.set_loads(&both).expect("loads");
    let mut swinging = 0.0f64;
    for _ in 0..200 {
        mj.set_torque(&chain.gravity_torque(&Plant::q(&mj)));
        mj.step().expect("step");
        swinging = swinging.max((mj.tip_wrench_sensor().expect("sensor") - w).amax());
    }
    let moved = (Plant::q(&mj) - q0).amax();
    println!("swinging arm (moved {moved:.2} rad): sensor − w = {swinging:.1e}");
    assert!(moved > 0.03, "{moved}");
    assert!(swinging < 1e-12, "{swinging}");
}

/// Planar forces are refused, a link past the last one is named, and a model with a motor on
/// one hinge of two is refused with the hinge named.
#[test]
fn bad_inputs_are_refused_by_name() {
    let (model, arm, _) = panda();
    let q0 = V7::from(READY);
    let mut mj = SpatialMujocoPlant::<7>::new(&model, &arm, &q0, &V7::zeros()).expect("plant");
    assert!(matches!(
        mj.tip_force_sensor(),
        Err(PlantError::NotPlanar { at: None })
    ));
    let e = mj
        .set_loads(&[SpatialLoad {
            at: SpatialPoint::Link {
                link: 7,
                point: Vector3::zeros(),
            },
            force: Vector3::x(),
            torque: Vector3::zeros(),
        }])
        .expect_err("link 7 of 7");
    assert_eq!(
        e.to_string(),
        "a load acts on link 7 but the arm has links 0 to 6"
    );
    let e = SpatialMujocoPlant::<3>::new(&model, &arm, &SVector::zeros(), &SVector::zeros())
        .expect_err("N = 3");
    assert_eq!(
        e.to_string(),
        "the arm has 7 hinges but the plant was built for N = 3"
    );

    let two = |motors: &str| {
        format!(
            r#"<mujoco><compiler angle="radian"/><worldbody>
            <body name="a"><joint name="j1" axis="0 0 1"/><inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
            <body name="b" pos="0.2 0 0"><joint name="j2" axis="0 1 0"/><inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
            <site name="tip" pos="0.2 0 0"/></body></body></worldbody>{motors}</mujoco>"#
        )
    };
    let m = Model::from_xml_str(&two(r#"<actuator><motor joint="j1"/></actuator>"#)).expect("xml");
    let a = spatial_from_mjcf(&m, "two.xml", "tip", None).expect("arm");
    let e = SpatialMujocoPlant::<2>::new(&m, &a, &SVector::zeros(), &SVector::zeros())
        .expect_err("one motor of two");
    assert!(matches!(e, SpatialPlantSetupError::Actuators { .. }), "{e}");
    assert!(e.to_string().contains("j2"), "{e}");
    // No actuator at all: ideal torques through qfrc_applied, and no sensor to read.
    let m = Model::from_xml_str(&two("")).expect("xml");
    let a = spatial_from_mjcf(&m, "two.xml", "tip", None).expect("arm");
    let mut p = SpatialMujocoPlant::<2>::new(&m, &a, &SVector::zeros(), &SVector::zeros())
        .expect("no motors");
    assert_eq!(p.torque_input(), TorqueInput::Applied);
    let tau = SVector::<f64, 2>::new(1e3, -2e3);
    p.set_torque(&tau);
    assert_eq!(p.applied_torque().expect("applied"), tau);
    assert!(matches!(p.tip_wrench_sensor(), Err(PlantError::NoSensor)));
}
