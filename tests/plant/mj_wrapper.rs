//! The safe MuJoCo wrapper: loading, errors instead of exits, name lookups, slices, and the
//! force-application conventions the harness relies on.

use cosim::mj::{Data, MjError, Model, ObjKind};

use crate::common::PLANAR3;

fn planar3() -> Model {
    Model::from_xml(PLANAR3).expect("models/planar3.xml loads")
}

#[test]
fn planar3_has_the_documented_structure() {
    let m = planar3();
    assert_eq!((m.nq(), m.nv(), m.nu()), (3, 3, 3));
    assert_eq!(m.timestep(), 0.001);
    assert_eq!(m.gravity(), [0.0, -9.81, 0.0]);
    for name in ["link1", "link2", "link3", "ee", "elbow"] {
        m.id(ObjKind::Body, name).unwrap();
    }
    m.id(ObjKind::Site, "tip").unwrap();
    let masses = m.body_mass();
    assert_eq!(masses[m.id(ObjKind::Body, "link1").unwrap()], 10.0);
    assert_eq!(masses[m.id(ObjKind::Body, "link2").unwrap()], 8.0);
    assert_eq!(masses[m.id(ObjKind::Body, "link3").unwrap()], 2.0);
}

#[test]
fn missing_file_is_an_error_naming_the_path() {
    let e = Model::from_xml("models/does-not-exist.xml").unwrap_err();
    let s = e.to_string();
    assert!(
        s.contains("models/does-not-exist.xml") && s.contains("not found"),
        "{s}"
    );
}

#[test]
fn malformed_xml_returns_mujocos_text_with_line() {
    let e = Model::from_xml_str("<mujoco>\n<worldbody>\n<body>\n</mujoco>").unwrap_err();
    let s = e.to_string();
    assert!(matches!(e, MjError::Load { .. }), "{e:?}");
    assert!(
        s.contains("XML") && s.to_lowercase().contains("line number=3"),
        "{s}"
    );
}

#[test]
fn inertia_mujoco_rejects_is_reported_with_object_and_line() {
    let xml = r#"<mujoco>
  <worldbody>
    <body name="bad">
      <joint type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 50"/>
    </body>
  </worldbody>
</mujoco>"#;
    let s = Model::from_xml_str(xml).unwrap_err().to_string();
    assert!(
        s.contains("A + B >= C") && s.contains("bad") && s.contains("line = 3"),
        "{s}"
    );
}

#[test]
fn range_without_limited_is_a_compile_error_in_2_2() {
    let xml = r#"<mujoco><worldbody><body><joint type="hinge" range="-1 1"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody></mujoco>"#;
    let s = Model::from_xml_str(xml).unwrap_err().to_string();
    assert!(s.contains("limited"), "{s}");
}

#[test]
fn unknown_names_list_the_ones_that_exist() {
    let m = planar3();
    let s = m.id(ObjKind::Site, "ee_site").unwrap_err().to_string();
    assert!(s.contains("ee_site") && s.contains("tip"), "{s}");
    let s = m.id(ObjKind::Joint, "shoulder").unwrap_err().to_string();
    assert!(s.contains("joint1, joint2, joint3"), "{s}");
    let s = m.id(ObjKind::Body, "hand").unwrap_err().to_string();
    assert!(s.contains("world, link1, elbow, link2, link3, ee"), "{s}");
}

#[test]
fn engine_error_becomes_a_rust_error_and_poisons_the_data() {
    // mj_objectVelocity does not support joints: MuJoCo calls mju_error, whose default prints
    // and exits the process.
    let m = planar3();
    let mut d = Data::new(&m).unwrap();
    d.forward().unwrap();
    let e = d.object_velocity(ObjKind::Joint, 0, false).unwrap_err();
    assert!(
        matches!(&e, MjError::Engine(msg) if msg.contains("object type")),
        "{e:?}"
    );
    assert_eq!(d.step().unwrap_err(), MjError::Poisoned);
    d.reset();
    d.step().unwrap();
    // Nothing was written to the working directory by MuJoCo's default handlers.
    assert!(!std::path::Path::new("MUJOCO_LOG.TXT").exists());
}

/// `mj_applyFT` takes jacp (3·nv), jacr (3·nv) and J'f (nv) from the data's MuJoCo stack, 21
/// numbers for the arm. One number short, `mj_stackAlloc` calls `mju_error("Stack overflow")`,
/// whose default handler exits the process; the wrapper must return it as an engine error and
/// poison the data instead.
///
/// The stack is cut on the compiled model: `<size nstack="20"/>` in the MJCF cannot get there,
/// because MuJoCo 2.2.2's compiler runs the engine on a data of that size and itself fails
/// below 114 numbers for planar3 ("Error: engine error: Stack overflow", a load error).
#[test]
fn apply_ft_stack_overflow_is_an_engine_error_and_poisons_the_data() {
    let overflow = MjError::Engine("Stack overflow".to_string());
    let mut m = planar3();
    assert_eq!(m.stack_size(), 20_000, "<size nstack> of planar3.xml");
    m.set_stack_size(20);
    assert_eq!(m.stack_size(), 20);
    let mut d = Data::new(&m).expect("mj_makeData needs no stack");
    let link2 = m.id(ObjKind::Body, "link2").unwrap();
    let ft = |d: &mut Data<'_>| d.apply_ft(link2, [1.0, 0.0, 0.0], [3.0, -4.0, 0.0], [0.0; 3]);
    assert_eq!(ft(&mut d), Err(overflow.clone()));
    // The overflow comes before the sum: nothing was added.
    assert_eq!(d.qfrc_applied(), &[0.0; 3]);
    assert_eq!(ft(&mut d), Err(MjError::Poisoned));
    assert_eq!(d.step(), Err(MjError::Poisoned));
    d.reset();
    // The flag is cleared, so MuJoCo runs again and overflows again: the engine error, not the
    // poison, and no unwinding out of the wrapper.
    assert_eq!(ft(&mut d), Err(overflow));
    assert_eq!(ft(&mut d), Err(MjError::Poisoned));

    drop(d);

    // With exactly the 21 numbers it needs, the same call succeeds and does not poison.
    m.set_stack_size(21);
    let mut d = Data::new(&m).unwrap();
    d.kinematics()
        .expect("the position stage fits in 21 numbers");
    ft(&mut d).expect("21 stack numbers are enough for mj_applyFT on 3 dofs");
    ft(&mut d).expect("the stack mark was restored");
    let mut jac = vec![0.0; 9];
    d.jac_point_into(link2, [1.0, 0.0, 0.0], &mut jac).unwrap();
    for i in 0..3 {
        let jtf = jac[i] * 3.0 - jac[3 + i] * 4.0;
        // Joint 3 is outboard of link2 and carries none of it.
        assert_eq!(jtf == 0.0, i == 2, "dof {i}: {jtf}");
        assert!((d.qfrc_applied()[i] - 2.0 * jtf).abs() < 1e-12, "dof {i}");
    }
    // A full forward pass needs more than that: the guard catches it inside mj_forward too.
    assert_eq!(
        d.forward(),
        Err(MjError::Engine("Stack overflow".to_string()))
    );
    assert_eq!(
        d.apply_ft(0, [0.0; 3], [0.0; 3], [0.0; 3]),
        Err(MjError::Poisoned)
    );
}

type DataCall = Box<dyn Fn(&mut Data<'_>) -> Result<(), MjError>>;

/// Every `Data` method that calls into MuJoCo, with valid arguments for planar3.
fn checked_calls(m: &Model) -> Vec<(&'static str, DataCall)> {
    let nv = m.nv();
    let link2 = m.id(ObjKind::Body, "link2").unwrap();
    let tip = m.id(ObjKind::Site, "tip").unwrap();
    vec![
        ("step", Box::new(|d: &mut Data<'_>| d.step())),
        ("step1", Box::new(|d: &mut Data<'_>| d.step1())),
        ("step2", Box::new(|d: &mut Data<'_>| d.step2())),
        ("forward", Box::new(|d: &mut Data<'_>| d.forward())),
        ("inverse", Box::new(|d: &mut Data<'_>| d.inverse())),
        ("kinematics", Box::new(|d: &mut Data<'_>| d.kinematics())),
        (
            "rne_post_constraint",
            Box::new(|d: &mut Data<'_>| d.rne_post_constraint()),
        ),
        (
            "mass_matrix_into",
            Box::new(move |d: &mut Data<'_>| d.mass_matrix_into(&mut vec![0.0; nv * nv])),
        ),
        (
            "jac_site_into",
            Box::new(move |d: &mut Data<'_>| d.jac_site_into(tip, &mut vec![0.0; 3 * nv])),
        ),
        (
            "jac_point_into",
            Box::new(move |d: &mut Data<'_>| {
                d.jac_point_into(link2, [1.0, 0.5, 0.0], &mut vec![0.0; 3 * nv])
            }),
        ),
        (
            "apply_ft",
            Box::new(move |d: &mut Data<'_>| {
                d.apply_ft(link2, [1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0; 3])
            }),
        ),
        (
            "object_velocity",
            Box::new(move |d: &mut Data<'_>| {
                d.object_velocity(ObjKind::Site, tip, false).map(drop)
            }),
        ),
        (
            "object_acceleration",
            Box::new(move |d: &mut Data<'_>| {
                d.object_acceleration(ObjKind::Body, link2, true).map(drop)
            }),
        ),
    ]
}

#[test]
fn every_checked_method_refuses_a_poisoned_data_and_works_after_reset() {
    let m = planar3();
    let mut d = Data::new(&m).unwrap();
    d.qpos_mut().copy_from_slice(&[0.4, -0.7, 1.1]);
    d.forward().unwrap();
    // Poison it: mj_objectVelocity does not take joints.
    let e = d.object_velocity(ObjKind::Joint, 0, false).unwrap_err();
    assert_eq!(
        e,
        MjError::Engine("Invalid object type 3 in mj_objectVelocity".to_string())
    );
    let (time, qpos) = (d.time(), d.qpos().to_vec());
    let calls = checked_calls(&m);
    assert_eq!(calls.len(), 13);
    for (name, call) in &calls {
        assert_eq!(call(&mut d), Err(MjError::Poisoned), "{name}");
    }
    // Refused before anything ran or was validated: no step taken, nothing added or written,
    // and bad arguments get the poison error too.
    assert_eq!((d.time(), d.qpos()), (time, &qpos[..]));
    assert_eq!(d.qfrc_applied(), &[0.0; 3]);
    let mut buf = vec![7.0; 9];
    assert_eq!(d.mass_matrix_into(&mut buf), Err(MjError::Poisoned));
    assert_eq!(d.jac_site_into(0, &mut buf), Err(MjError::Poisoned));
    assert_eq!(buf, vec![7.0; 9]);
    assert_eq!(d.jac_site_into(99, &mut buf), Err(MjError::Poisoned));
    assert_eq!(d.mass_matrix_into(&mut [0.0; 2]), Err(MjError::Poisoned));
    assert_eq!(
        d.apply_ft(99, [0.0; 3], [0.0; 3], [0.0; 3]),
        Err(MjError::Poisoned)
    );
    assert_eq!(
        d.object_acceleration(ObjKind::Joint, 0, false),
        Err(MjError::Poisoned)
    );
    // Slice accessors are not checked: the numbers stay readable (and writable).
    assert_eq!(d.qpos(), &qpos[..]);
    d.ctrl_mut()[0] = 1.0;

    d.reset();
    assert_eq!((d.time(), d.ctrl()), (0.0, &[0.0; 3][..]));
    for (name, call) in &calls {
        call(&mut d).unwrap_or_else(|e| panic!("{name} after reset: {e:?}"));
    }
    assert!(d.time() > 0.0, "step and step2 advanced time");
    assert!(d.qfrc_applied().iter().any(|&x| x != 0.0), "apply_ft added");
    d.mass_matrix_into(&mut buf).unwrap();
    assert!(
        (0..3).all(|i| buf[4 * i] > 0.0),
        "M has a positive diagonal: {buf:?}"
    );
}

#[test]
fn instability_reset_is_reported_not_silent() {
    let m = planar3();
    let mut d = Data::new(&m).unwrap();
    for _ in 0..5 {
        d.step().unwrap();
    }
    let t = d.time();
    d.qvel_mut()[1] = f64::INFINITY;
    match d.step().unwrap_err() {
        MjError::Warning {
            kind,
            time,
            message,
        } => {
            assert_eq!(kind, "BADQVEL");
            assert_eq!(time, t);
            assert!(message.contains("QVEL"), "{message}");
        }
        e => panic!("unexpected {e:?}"),
    }
}

#[test]
fn slices_have_model_sizes() {
    let m = planar3();
    let mut d = Data::new(&m).unwrap();
    assert_eq!(d.qpos().len(), 3);
    assert_eq!(d.ctrl_mut().len(), 3);
    assert_eq!(d.xfrc_applied().len(), m.nbody());
    assert_eq!(d.sensordata().len(), 0);
    let mut wrong = vec![0.0; 8];
    let e = d.mass_matrix_into(&mut wrong).unwrap_err();
    assert!(matches!(
        e,
        MjError::LengthMismatch {
            expected: 9,
            got: 8,
            ..
        }
    ));
    let e = d.jac_site_into(7, &mut [0.0; 9]).unwrap_err();
    assert!(
        matches!(
            e,
            MjError::IdOutOfRange {
                id: 7,
                count: 1,
                ..
            }
        ),
        "{e:?}"
    );
}

/// xfrc_applied acts at a body's centre of mass. The `ee` body carries an explicit inertial at
/// its own origin, the tip: so a force on it must produce exactly Jᵀ f with J the tip site's
/// Jacobian. Compared through qfrc_smooth, which is linear in the applied force.
#[test]
fn xfrc_on_ee_body_equals_tip_jacobian_transpose_force() {
    let m = planar3();
    let mut d = Data::new(&m).unwrap();
    let ee = m.id(ObjKind::Body, "ee").unwrap();
    let tip = m.id(ObjKind::Site, "tip").unwrap();
    let elbow = m.id(ObjKind::Body, "elbow").unwrap();
    for (k, q) in [
        [0.3, 0.5, -0.2],
        [1.022148, 1.609267, -2.631415],
        [-2.0, 0.1, 2.9],
    ]
    .iter()
    .enumerate()
    {
        d.qpos_mut().copy_from_slice(q);
        d.qvel_mut().copy_from_slice(&[0.2, -0.1, 0.4]);
        d.xfrc_applied_mut().iter_mut().for_each(|r| *r = [0.0; 6]);
        d.forward().unwrap();
        let base = d.qfrc_smooth().to_vec();
        let f = [20.0 + k as f64, -10.0, 0.0];
        d.xfrc_applied_mut()[ee] = [f[0], f[1], f[2], 0.0, 0.0, 0.0];
        d.forward().unwrap();
        let mut jac = vec![0.0; 9];
        d.jac_site_into(tip, &mut jac).unwrap();
        assert_eq!(d.xipos()[ee], d.site_xpos()[tip], "ee COM is the tip");
        for i in 0..3 {
            let jtf = jac[i] * f[0] + jac[3 + i] * f[1];
            let got = d.qfrc_smooth()[i] - base[i];
            // Round-off: both sides are sums of O(100) N m terms in double precision.
            assert!((got - jtf).abs() < 1e-9, "dof {i}: {got} vs {jtf}");
        }
        // The elbow body's COM is joint 2's axis.
        let j2 = m.id(ObjKind::Body, "link2").unwrap();
        assert_eq!(d.xipos()[elbow], d.xpos()[j2]);
    }
}

#[test]
fn apply_ft_matches_jacobian_transpose() {
    let m = planar3();
    let mut d = Data::new(&m).unwrap();
    d.qpos_mut().copy_from_slice(&[0.4, -0.7, 1.1]);
    d.forward().unwrap();
    let link2 = m.id(ObjKind::Body, "link2").unwrap();
    let p = d.xipos()[link2];
    d.apply_ft(link2, p, [3.0, -4.0, 0.0], [0.0; 3]).unwrap();
    let mut jac = vec![0.0; 9];
    d.jac_point_into(link2, p, &mut jac).unwrap();
    for i in 0..3 {
        let jtf = jac[i] * 3.0 - jac[3 + i] * 4.0;
        assert!((d.qfrc_applied()[i] - jtf).abs() < 1e-12);
    }
}

#[test]
fn models_and_data_can_be_made_and_dropped_many_times() {
    let m = planar3();
    for _ in 0..1000 {
        let mut d = Data::new(&m).unwrap();
        d.step().unwrap();
    }
    for _ in 0..50 {
        let m = Model::from_xml(PLANAR3).unwrap();
        drop(m);
    }
}

#[test]
fn model_is_send_sync_and_data_is_send() {
    fn send<T: Send>() {}
    fn sync<T: Sync>() {}
    send::<Model>();
    sync::<Model>();
    send::<Data<'static>>();
}

#[test]
fn one_model_steps_in_parallel_threads_identically() {
    let m = planar3();
    let run = |m: &Model| {
        let mut d = Data::new(m).unwrap();
        d.qpos_mut().copy_from_slice(&[0.5, 0.5, 0.5]);
        for _ in 0..2000 {
            d.step().unwrap();
        }
        d.qpos().to_vec()
    };
    let seq = run(&m);
    let par: Vec<Vec<f64>> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..2).map(|_| s.spawn(|| run(&m))).collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(par.iter().all(|p| *p == seq));
}

#[test]
fn version_is_2_2_2() {
    assert_eq!(cosim::mj::version_string(), "2.2.2");
}

#[test]
fn an_in_memory_copy_compiles_as_if_it_were_the_file() {
    // Model::from_xml_str_as: includes resolve relative to the named file's directory, on
    // disk, and errors name that file (what the tip-body loader relies on).
    let dir = std::env::temp_dir().join(format!("cosim-vfs-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("parts")).unwrap();
    std::fs::write(
        dir.join("parts/arm.xml"),
        r#"<mujoco><worldbody><body name="b"><joint type="hinge"/><geom size="0.1"/></body></worldbody></mujoco>"#,
    )
    .unwrap();
    let path = dir.join("model.xml");
    let m = Model::from_xml_str_as(r#"<mujoco><include file="parts/arm.xml"/></mujoco>"#, &path)
        .unwrap();
    assert_eq!(m.id(ObjKind::Body, "b").unwrap(), 1);
    // The in-memory text is what is compiled, not a file of that name (there is none).
    assert!(!path.exists());
    let e = Model::from_xml_str_as("<mujoco><worldbody><body>", &path).unwrap_err();
    assert!(
        matches!(&e, MjError::Load { source_name, .. } if source_name == &path.display().to_string()),
        "{e:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
