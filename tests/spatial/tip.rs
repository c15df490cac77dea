//! The spatial plant loader (`mjcf::load_spatial_plant`): what it adds to a model without a
//! tip force-torque sensor, that it leaves the arm's analytic parameters bit for bit, that it
//! leaves a model with a usable sensor alone, and a plant on a model without a tip body.
//!
//! Measured numbers are printed (`cargo test --release --test spatial -- tip::
//! --nocapture`).

use crate::common::Case;
use cosim::mj::Model;
use cosim::mjcf::{load_spatial_plant, spatial_from_mjcf};
use cosim::model::spatial::SpatialChain;
use cosim::sim::{
    Plant, SpatialAnalyticPlant, SpatialLoad, SpatialMujocoPlant, SpatialPlant, SpatialPoint,
};
use nalgebra::{SVector, Vector3};

use crate::common::ROOT;

/// The body added at the tip has no mass: the arm read from the edited model is the arm of
/// the file, every parameter bit for bit, and the added sensor sits at the flange.
#[test]
fn the_added_tip_body_leaves_the_arm_bit_for_bit() {
    let path = std::path::PathBuf::from(format!("{ROOT}/models/panda7.xml"));
    let orig = Model::from_xml(&path).expect("loads");
    let before = spatial_from_mjcf(&orig, "panda7.xml", "flange", None).expect("arm");
    let pm = load_spatial_plant(&path, "flange", None).expect("loads");
    let after = spatial_from_mjcf(&pm.model, "panda7.xml", "flange", None).expect("arm");
    assert_eq!(before.params, after.params);
    assert_eq!(pm.model.nsensor(), orig.nsensor() + 2);
    assert_eq!(pm.model.nbody(), orig.nbody() + 1);
}

const SENSED: &str = r#"<mujoco><compiler angle="radian"/><option integrator="RK4"/><worldbody>
  <body name="a"><joint name="j1" axis="0 0 1"/><inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
  <body name="b" pos="0.2 0 0"><joint name="j2" axis="0 1 0"/><inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
  <body name="c" pos="0.2 0 0"><joint name="j3" axis="1 0 0"/><inertial pos="0.1 0 0.05" mass="0.5" diaginertia="0.01 0.02 0.01"/>
  <site name="tip" pos="0.25 0 0"/>
  SENSOR_BODY
  </body></body></body></worldbody>
  <actuator><motor joint="j1"/><motor joint="j2"/><motor joint="j3"/></actuator>
  SENSORS</mujoco>"#;

/// A model whose tip already carries a `<force>`/`<torque>` pair on a massless leaf body is
/// left as it is and the plant reads that pair; a pair on the (massive) last link is not a
/// tip wrench sensor, so the loader adds its own.
#[test]
fn a_usable_sensor_is_kept_and_an_unusable_one_is_not_used() {
    let case = Case::new("spatial-tip-sensor");
    let usable = case.write(
        "usable.xml",
        &SENSED
            .replace(
                "SENSOR_BODY",
                r#"<body name="tool" pos="0.25 0 0"><inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/><site name="ft"/></body>"#,
            )
            .replace(
                "SENSORS",
                r#"<sensor><force site="ft"/><torque site="ft"/></sensor>"#,
            ),
    );
    let pm = load_spatial_plant(std::path::Path::new(&usable), "tip", None).expect("loads");
    assert!(pm.added.is_none());
    let arm = spatial_from_mjcf(&pm.model, "usable.xml", "tip", None).expect("arm");
    let q = SVector::<f64, 3>::new(0.3, -0.4, 0.5);
    let mut plant =
        SpatialMujocoPlant::<3>::new(&pm.model, &arm, &q, &SVector::zeros()).expect("plant");
    let ft = pm.model.id(cosim::mj::ObjKind::Site, "ft").expect("ft");
    assert_eq!(plant.sensor().map(|s| s.site), Some(ft));
    let w = [SpatialLoad {
        at: SpatialPoint::Tip,
        force: Vector3::new(1.0, 2.0, -3.0),
        torque: Vector3::new(0.1, 0.0, 0.2),
    }];
    plant.set_loads(&w).expect("tip");
    let read = plant.tip_wrench_sensor().expect("sensor");
    // Round-off of one frame rotation of a few N (measured ~1e-16).
    assert!(
        (read.fixed_rows::<3>(0) - w[0].force).amax() < 1e-12,
        "{read}"
    );
    assert!(
        (read.fixed_rows::<3>(3) - w[0].torque).amax() < 1e-12,
        "{read}"
    );

    let on_link = case.write(
        "on_link.xml",
        &SENSED.replace("SENSOR_BODY", "").replace(
            "SENSORS",
            r#"<sensor><force site="tip"/><torque site="tip"/></sensor>"#,
        ),
    );
    let pm = load_spatial_plant(std::path::Path::new(&on_link), "tip", None).expect("loads");
    let added = pm
        .added
        .expect("the pair on link c measures c's weight: not usable");
    assert_eq!(pm.model.nsensor(), 4);
    let arm = spatial_from_mjcf(&pm.model, "on_link.xml", "tip", None).expect("arm");
    let plant =
        SpatialMujocoPlant::<3>::new(&pm.model, &arm, &q, &SVector::zeros()).expect("plant");
    let s = pm
        .model
        .id(cosim::mj::ObjKind::Site, &added.site)
        .expect("site");
    assert_eq!(plant.sensor().map(|x| x.site), Some(s));
}

/// On a model loaded without the tip body (plain `Model::from_xml`), a tip wrench goes to the
/// last link's row with its moment transferred (lever carried to mid-step under RK4): a
/// second-order difference from the analytic plant, measured 3.8e-6 rad over 1 s on panda7 at
/// dt = 1 ms (link 7 is the lightest: the wrist amplifies a moment error) and a quarter of that
/// at 0.5 ms (printed). Bounds 1e-5 rad at 1 ms and a ratio between 3 and 5 (second order).
/// There is no sensor to read: `load_spatial_plant` is the loader that gives a model one.
#[test]
fn without_a_tip_body_a_tip_wrench_is_transferred_to_the_last_link() {
    let run = |dt: f64| {
        let mut model = Model::from_xml(format!("{ROOT}/models/panda7.xml")).expect("loads");
        model.set_timestep(dt);
        let arm = spatial_from_mjcf(&model, "panda7.xml", "flange", None).expect("arm");
        let chain = SpatialChain::<7>::new(&arm.params).expect("valid");
        let q0 = SVector::<f64, 7>::from([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]);
        let qd0 = SVector::<f64, 7>::from_element(0.2);
        let mut mj = SpatialMujocoPlant::<7>::new(&model, &arm, &q0, &qd0).expect("plant");
        assert!(!mj.has_tip_body());
        assert!(mj.sensor().is_none());
        let mut an = SpatialAnalyticPlant::new(chain.clone(), &q0, &qd0, dt);
        let w = [SpatialLoad {
            at: SpatialPoint::Tip,
            force: Vector3::new(6.0, -4.0, 5.0),
            torque: Vector3::new(0.3, -0.2, 0.4),
        }];
        SpatialPlant::set_loads(&mut mj, &w).expect("tip");
        SpatialPlant::set_loads(&mut an, &w).expect("tip");
        // Gravity compensation and a PD hold of q0 (ω = 10 rad/s per joint) keep the arm off
        // its joint limits, which MuJoCo enforces and the analytic plant does not.
        let m = chain.mass_matrix(&q0).diagonal();
        let mut worst = 0.0f64;
        for _ in 0..(1.0 / dt).round() as usize {
            let (q, qd) = (an.q(), an.qd());
            let tau = chain.gravity_torque(&q)
                + SVector::<f64, 7>::from_fn(|j, _| {
                    100.0 * m[j] * (q0[j] - q[j]) - 20.0 * m[j] * qd[j]
                });
            mj.set_torque(&tau);
            an.set_torque(&tau);
            mj.step().expect("step");
            an.step().expect("step");
            worst = worst.max((mj.q() - an.q()).amax());
            assert!(
                arm.dofs
                    .iter()
                    .all(|&v| mj.data().qfrc_constraint()[v] == 0.0),
                "a joint limit engaged"
            );
        }
        worst
    };
    let (full, half) = (run(1e-3), run(5e-4));
    println!(
        "panda7 without a tip body, tip wrench transferred, 1 s RK4: max |Δq| = {full:.2e} rad at 1 ms, {half:.2e} rad at 0.5 ms"
    );
    assert!(full < 1e-5, "{full}");
    assert!((3.0..5.0).contains(&(full / half)), "{}", full / half);
}

/// The arm inside a scene: panda7 mounted on a rotated base body, with a free ball in the
/// scene (its 7 qpos come first, so every hinge's qpos and dof address shifts). The plant
/// drives the arm's hinges only and agrees with the analytic plant of the arm read from the
/// base as on the bare arm (measured 5.0e-14 rad over 1 s with a tip wrench and a load at
/// link 3's centre of mass; bound 1e-9 as for the bare arm); the ball falls on its own and
/// its `xfrc_applied` row is never written.
#[test]
fn the_arm_in_a_scene_with_a_base_body_and_a_free_ball() {
    let case = Case::new("spatial-scene");
    let text = std::fs::read_to_string(format!("{ROOT}/models/panda7.xml")).expect("read");
    let text = text
        .replacen(
            r#"<body name="link1""#,
            r#"<body name="ball" pos="1 1 1"><freejoint/><inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/></body><body name="base" pos="0.1 -0.2 0.3" euler="0.2 -0.1 0.5"><body name="link1""#,
            1,
        )
        .replacen("</worldbody>", "</body></worldbody>", 1);
    // The keyframe has the arm's 7 qpos only: the scene has 14.
    let (a, b) = (
        text.find("<keyframe>").expect("keyframe"),
        text.find("</keyframe>").expect("keyframe end") + "</keyframe>".len(),
    );
    let text = format!("{}{}", &text[..a], &text[b..]);
    let path = case.write("scene.xml", &text);
    let pm =
        load_spatial_plant(std::path::Path::new(&path), "flange", Some("base")).expect("loads");
    assert!(pm.added.is_some());
    let arm = spatial_from_mjcf(&pm.model, "scene.xml", "flange", Some("base")).expect("arm");
    assert_eq!(arm.qpos[0], 7, "the ball's free joint comes first");
    let chain = SpatialChain::<7>::new(&arm.params).expect("valid");
    let q0 = SVector::<f64, 7>::from([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]);
    let qd0 = SVector::<f64, 7>::from_element(0.2);
    let mut mj = SpatialMujocoPlant::<7>::new(&pm.model, &arm, &q0, &qd0).expect("plant");
    let mut an = SpatialAnalyticPlant::new(chain.clone(), &q0, &qd0, pm.model.timestep());
    let loads = [
        SpatialLoad {
            at: SpatialPoint::Tip,
            force: Vector3::new(6.0, -4.0, 5.0),
            torque: Vector3::new(0.3, -0.2, 0.4),
        },
        SpatialLoad {
            at: SpatialPoint::Link {
                link: 3,
                point: Vector3::from(arm.params.links[3].com),
            },
            force: Vector3::new(-8.0, 5.0, 3.0),
            torque: Vector3::zeros(),
        },
    ];
    SpatialPlant::set_loads(&mut mj, &loads).expect("loads");
    SpatialPlant::set_loads(&mut an, &loads).expect("loads");
    let m = chain.mass_matrix(&q0).diagonal();
    let mut worst = 0.0f64;
    for _ in 0..1000 {
        let (q, qd) = (an.q(), an.qd());
        let tau = chain.gravity_torque(&q)
            + SVector::<f64, 7>::from_fn(|j, _| {
                100.0 * m[j] * (q0[j] - q[j]) - 20.0 * m[j] * qd[j]
            });
        mj.set_torque(&tau);
        an.set_torque(&tau);
        mj.step().expect("step");
        an.step().expect("step");
        worst = worst.max((mj.q() - an.q()).amax());
    }
    let ball = pm.model.id(cosim::mj::ObjKind::Body, "ball").expect("ball");
    assert_eq!(mj.data().xfrc_applied()[ball], [0.0; 6]);
    // The ball fell freely for 1 s: z = 1 − g/2 (RK4 is exact on a parabola to round-off).
    let z = mj.data().qpos()[2];
    assert!((z - (1.0 - 0.5 * 9.81)).abs() < 1e-9, "{z}");
    println!("panda7 on a base, in a scene with a free ball, 1 s RK4: max |Δq| = {worst:.2e} rad");
    assert!(worst < 1e-9, "{worst}");
}
