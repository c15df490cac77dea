//! The mismatch plant models shipped in models/: each loads in MuJoCo 2.2.2,
//! `verify` passes wherever the analytic model can represent the plant, `from_mjcf` reads the
//! parameters each file's header documents, and the wall model's force sensor measures the
//! contact force with the documented sign and frame.
//!
//! Run with `--nocapture` to see the measured numbers quoted in the model headers.

use std::path::PathBuf;

use cosim::mj::{Data, Model, ObjKind};
use cosim::mjcf::{MjcfChain, from_mjcf};
use cosim::model::{ChainParams, PlanarChain, VecN};
use cosim::study::verify::{VerifyOptions, verify, verify_model};
use nalgebra::{Matrix3, Vector2, Vector3};

use crate::common::root;
use crate::{assert_all_pass, print_report};

fn model_path(name: &str) -> PathBuf {
    root().join("models").join(name)
}

fn load(name: &str) -> (Model, MjcfChain) {
    let model = Model::from_xml(model_path(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let chain = from_mjcf(&model, "tip").unwrap_or_else(|e| panic!("{name}: {e}"));
    (model, chain)
}

/// Tolerance on parameters read back from the MJCF (relative to max(1, |value|)). The marker
/// bodies have zero mass and fold in as nothing, so only the round-off of combining welded
/// bodies (COM = Σ m c / Σ m, parallel-axis Izz) is left: measured up to 1.4e-16 over
/// these models. (With the former 1e-6 kg markers this had to be 2e-6.) 1e-12 is far below any
/// parameter a model changes on purpose.
const READ_TOL: f64 = 1e-12;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

fn assert_params_close(got: &ChainParams, want: &ChainParams, what: &str) {
    assert_eq!(got.links.len(), want.links.len(), "{what}: link count");
    let worst = got
        .links
        .iter()
        .zip(&want.links)
        .flat_map(|(g, w)| {
            [
                (g.mass, w.mass),
                (g.inertia, w.inertia),
                (g.com[0], w.com[0]),
                (g.com[1], w.com[1]),
                (g.next[0], w.next[0]),
                (g.next[1], w.next[1]),
            ]
        })
        .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
        .fold(0.0, f64::max);
    println!("{what}: parameters read back within {worst:.1e} (relative)");
    assert_eq!(got.gravity, want.gravity, "{what}: gravity");
    for k in 0..2 {
        assert!(close(got.base[k], want.base[k], 1e-12), "{what}: base");
    }
    for (i, (g, w)) in got.links.iter().zip(&want.links).enumerate() {
        let fields = [
            ("mass", g.mass, w.mass),
            ("inertia", g.inertia, w.inertia),
            ("com.x", g.com[0], w.com[0]),
            ("com.y", g.com[1], w.com[1]),
            ("next.x", g.next[0], w.next[0]),
            ("next.y", g.next[1], w.next[1]),
            ("offset", g.offset, w.offset),
            ("armature", g.armature, w.armature),
            ("damping", g.damping, w.damping),
        ];
        for (name, a, b) in fields {
            assert!(
                close(a, b, READ_TOL),
                "{what}: links[{i}].{name} = {a}, expected {b}"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Models the analytic model represents: verify passes, parameters as documented.

#[test]
fn payload_model_verifies_and_folds_the_payload_into_link3() {
    assert_all_pass(
        &verify(
            &model_path("planar3_payload.xml"),
            &VerifyOptions::default(),
        )
        .expect("verify"),
    );
    let (model, chain) = load("planar3_payload.xml");
    // Table I plus the 1 kg payload (COM at the tip) on link 3; the markers add nothing.
    let mut want = ChainParams::table1();
    let l3 = &mut want.links[2];
    let (m2, c2) = (2.0, 0.35);
    let (mp, cp) = (1.0, 0.7);
    l3.mass = m2 + mp;
    l3.com[0] = (m2 * c2 + mp * cp) / l3.mass;
    l3.inertia = 50.0 + 1e-3 + m2 * (c2 - l3.com[0]).powi(2) + mp * (cp - l3.com[0]).powi(2);
    println!(
        "payload: link 3 read as m = {} kg, com = {:?} m, Izz = {} kg m²",
        chain.params.links[2].mass, chain.params.links[2].com, chain.params.links[2].inertia
    );
    assert_params_close(&chain.params, &want, "planar3_payload");
    // The force point is still the zero-mass `ee` marker, not the payload (both sit at the tip).
    let ee = model.id(ObjKind::Body, "ee").expect("ee");
    assert_eq!(cosim::mjcf::tip_marker_body(&model, &chain), Some(ee));
    assert!(chain.unmodelled.is_empty());
}

#[test]
fn mass_error_model_verifies_with_heavier_links_and_shifted_coms() {
    assert_all_pass(
        &verify(
            &model_path("planar3_mass_error.xml"),
            &VerifyOptions::default(),
        )
        .expect("verify"),
    );
    let (_, chain) = load("planar3_mass_error.xml");
    let table1 = ChainParams::table1();
    let mut want = table1.clone();
    for (i, l) in want.links.iter_mut().enumerate() {
        l.mass *= 1.2;
        l.inertia *= 1.2;
        l.com = [table1.links[i].com[0] + 0.05, 0.02];
    }
    // The markers (at joint 2 on link 1, at the tip on link 3) have zero mass: nothing to add.
    let masses: Vec<f64> = chain.params.links.iter().map(|l| l.mass).collect();
    println!("mass_error: masses read {masses:?} kg (Table I × 1.2 = [12, 9.6, 2.4])");
    assert_params_close(&chain.params, &want, "planar3_mass_error");
    assert!(chain.unmodelled.is_empty());
}

#[test]
fn planar4_verifies_and_matches_its_parameter_file() {
    let json = model_path("planar4.json");
    let file = ChainParams::from_json_file(&json).expect("planar4.json");
    let opts = VerifyOptions {
        controller_params: Some((json.display().to_string(), file.clone())),
        ..VerifyOptions::default()
    };
    let r = verify(&model_path("planar4.xml"), &opts).expect("verify");
    assert_all_pass(&r);
    assert_eq!(r.joints, 4);
    let (model, chain) = load("planar4.xml");
    assert_params_close(&chain.params, &file, "planar4.json vs planar4.xml");
    // Markers where planar3 has them: ee at the tip (on link 4), elbow at joint 2 (on link 1).
    let ee = model.id(ObjKind::Body, "ee").expect("ee");
    assert_eq!(cosim::mjcf::tip_marker_body(&model, &chain), Some(ee));
    let elbow = model.id(ObjKind::Body, "elbow").expect("elbow");
    assert_eq!(chain.body_com_in_link(elbow), Some((0, [1.2, 0.0])));
    PlanarChain::<4>::new(&file).expect("a valid 4-link chain");
    // The file's own values, as the header documents them.
    let m: Vec<f64> = file.links.iter().map(|l| l.mass).collect();
    let l: Vec<f64> = file.links.iter().map(|l| l.next[0]).collect();
    assert_eq!(m, [8.0, 6.0, 4.0, 2.0]);
    assert_eq!(l, [1.2, 1.0, 0.8, 0.6]);
}

// ---------------------------------------------------------------------------------------------
// Friction: damping and armature are modelled, frictionloss is not (and acts).

#[test]
fn friction_model_verifies_apart_from_the_unmodelled_frictionloss() {
    let path = model_path("planar3_friction.xml");
    let r = verify(&path, &VerifyOptions::default()).expect("verify runs");
    print_report(&r);
    let (_, chain) = load("planar3_friction.xml");
    for l in &chain.params.links {
        assert_eq!(
            (l.damping, l.armature),
            (2.0, 0.5),
            "damping and armature are read"
        );
    }
    let fl: Vec<(&str, &str, f64)> = r
        .unmodelled
        .iter()
        .map(|u| (u.joint.as_str(), u.property, u.value))
        .collect();
    assert_eq!(
        fl,
        [
            ("joint1", "frictionloss", 1.0),
            ("joint2", "frictionloss", 1.0),
            ("joint3", "frictionloss", 1.0)
        ]
    );
    // Dry friction only enters through constraint forces, so the quantities that do not involve
    // the constraint solver (M, C q̇, g, kinematics, Jᵀ f from qfrc_smooth) still match.
    let constraint_free = [
        "mass matrix M(q)",
        "Coriolis C(q,q̇) q̇",
        "gravity g(q)",
        "tip position x(q)",
        "tip Jacobian J(q)",
        "J̇(q,q̇) q̇",
        "Jᵀ f (tip force)",
    ];
    for c in &r.checks {
        if constraint_free.contains(&c.quantity.as_str()) {
            assert!(c.pass, "{}: {}", c.quantity, c.max_abs);
        }
    }
    assert!(
        !r.pass,
        "frictionloss must show in inverse dynamics and the trajectory"
    );
    // Everything else in the file is representable: without frictionloss verify passes.
    let mut model = Model::from_xml(&path).expect("load");
    model
        .dof_frictionloss_mut()
        .iter_mut()
        .for_each(|f| *f = 0.0);
    let r0 = verify_model(model, &path, &VerifyOptions::default()).expect("verify");
    assert_all_pass(&r0);
    assert!(r0.unmodelled.is_empty());
}

/// Holds the arm with analytic gravity compensation plus `extra` for `seconds` from the
/// Section IV start; returns (|q(T) − q(0)|∞, qfrc_constraint at the end).
fn hold_with_extra_torque(model: &Model, extra: [f64; 3], seconds: f64) -> (f64, [f64; 3]) {
    let chain = from_mjcf(model, "tip").expect("chain");
    let analytic = PlanarChain::<3>::new(&chain.params).expect("valid");
    let mut d = Data::new(model).expect("data");
    let q0 = VecN::<3>::from([1.022148, 1.609267, -2.631415]);
    d.qpos_mut().copy_from_slice(q0.as_slice());
    let steps = (seconds / model.timestep()).round() as usize;
    for _ in 0..steps {
        let q = VecN::<3>::from_column_slice(d.qpos());
        let tau = analytic.gravity_torque(&q) + VecN::<3>::from(extra);
        d.ctrl_mut().copy_from_slice(tau.as_slice());
        d.step().expect("step");
    }
    let q = VecN::<3>::from_column_slice(d.qpos());
    let c = d.qfrc_constraint();
    ((q - q0).amax(), [c[0], c[1], c[2]])
}

#[test]
fn frictionloss_acts_with_contacts_disabled() {
    let path = model_path("planar3_friction.xml");
    let model = Model::from_xml(&path).expect("load");
    let mut frictionless = Model::from_xml(&path).expect("load");
    frictionless
        .dof_frictionloss_mut()
        .iter_mut()
        .for_each(|f| *f = 0.0);
    let below = [0.0, 0.0, 0.5];
    let above = [0.0, 0.0, 3.0];
    let (stuck, c_stuck) = hold_with_extra_torque(&model, below, 1.0);
    let (free, _) = hold_with_extra_torque(&frictionless, below, 1.0);
    let (slips, c_slip) = hold_with_extra_torque(&model, above, 1.0);
    println!(
        "frictionloss 1 N m, 1 s from rest: +0.5 N m on joint 3 moves q by {stuck:.3e} rad \
         (qfrc_constraint {c_stuck:?}); without frictionloss {free:.3e} rad; +3 N m: {slips:.3e} \
         rad (qfrc_constraint {c_slip:?})"
    );
    // Sub-threshold: the soft friction constraint creeps at (1−d)/d · M⁻¹ f / b ~ 1e-5 rad/s
    // (solreffriction 0.02 s, d ≈ 0.9; measured 2.0e-5 rad in 1 s); 1e-4 rad is above that and
    // far below the frictionless motion (measured 8.8e-3 rad).
    assert!(
        stuck < 1e-4,
        "a 0.5 N m load must not overcome 1 N m of dry friction: {stuck}"
    );
    assert!(
        free > 1e-3,
        "without frictionloss 0.5 N m moves the arm: {free}"
    );
    assert!(
        slips > 1e-3,
        "3 N m overcomes 1 N m of dry friction: {slips}"
    );
    // The friction torque balances the load on joint 3 (measured −0.49996 N m: the creep's
    // inertial and damping terms are < 1e-4 N m); 5e-3 N m is 1 % of the load.
    assert!((c_stuck[2] + 0.5).abs() < 5e-3, "{c_stuck:?}");
    // Above the threshold it saturates at the frictionloss value.
    assert!((c_slip[2] + 1.0).abs() < 1e-3, "{c_slip:?}");
}

// ---------------------------------------------------------------------------------------------
// The wall: contacts on, only tip sphere ↔ wall; force sensor sign and frame.

const WALL: &str = "planar3_wall.xml";
/// The wall's face, m (world x).
const WALL_FACE: f64 = 0.46;
/// Radius of the tip sphere, m.
const SPHERE_RADIUS: f64 = 0.01;
/// The plane the tip (site) reaches at contact: wall face 0.46 m minus the sphere radius 0.01 m.
const X_CONTACT: f64 = WALL_FACE - SPHERE_RADIUS;

#[test]
fn wall_model_reads_the_arm_and_ignores_the_wall() {
    let (model, chain) = load(WALL);
    let (_, plain) = load("planar3.xml");
    // The wall body is environment: the chain is planar3's, bit for bit.
    assert_eq!(chain.params, plain.params);
    assert_eq!(chain.joints, plain.joints);
    let wall = model.id(ObjKind::Body, "wall").expect("wall body");
    assert_eq!(chain.body_com_in_link(wall), None);
    let ee = model.id(ObjKind::Body, "ee").expect("ee");
    assert_eq!(cosim::mjcf::tip_marker_body(&model, &chain), Some(ee));
    // Only the tip sphere and the wall can collide: MuJoCo tests
    // (contype1 & conaffinity2) | (contype2 & conaffinity1) for every pair.
    let (ct, ca) = (model.geom_contype(), model.geom_conaffinity());
    let mut pairs = Vec::new();
    for a in 0..model.ngeom() {
        for b in a + 1..model.ngeom() {
            if (ct[a] & ca[b]) | (ct[b] & ca[a]) != 0 {
                pairs.push((model.name(ObjKind::Geom, a), model.name(ObjKind::Geom, b)));
            }
        }
    }
    assert_eq!(
        pairs,
        [(Some("tip_sphere".to_string()), Some("wall".to_string()))]
    );
    // verify still passes: no random state or trajectory sample of verify puts the sphere into
    // the wall (a contact force would show in the inverse dynamics and the trajectory).
    let r = verify(&model_path(WALL), &VerifyOptions::default()).expect("verify");
    assert_all_pass(&r);
    // The Section IV start is free of the wall, 5 cm short of contact.
    let mut d = Data::new(&model).expect("data");
    d.qpos_mut()
        .copy_from_slice(&[1.022148, 1.609267, -2.631415]);
    d.forward().expect("forward");
    assert_eq!(d.ncon(), 0);
    let tip = d.site_xpos()[chain.tip_site];
    // q0 is quoted to 6 decimals: the tip is at [0.4, 2.0] to ~1e-5 m.
    assert!(
        (tip[0] - 0.4).abs() < 1e-5 && (tip[1] - 2.0).abs() < 1e-5,
        "{tip:?}"
    );
    assert!((X_CONTACT - tip[0] - 0.05).abs() < 1e-5);
}

/// q with the tip at `tip` and link 3 at absolute angle `phi` (elbow with q2 > 0).
fn ik(tip: Vector2<f64>, phi: f64) -> VecN<3> {
    let (l1, l2, l3) = (1.6, 1.3, 0.7);
    let w = tip - l3 * Vector2::new(phi.cos(), phi.sin());
    let c2 = (w.norm_squared() - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    let q2 = c2.clamp(-1.0, 1.0).acos();
    let q1 = w.y.atan2(w.x) - (l2 * q2.sin()).atan2(l1 + l2 * q2.cos());
    VecN::<3>::from([q1, q2, phi - q1 - q2])
}

struct Push {
    /// Contact force ON the robot from the sensor, world frame: −R_ft · sensordata (N).
    sensor_world: Vector3<f64>,
    /// The raw reading, site frame (N).
    sensor_site: Vector3<f64>,
    /// Tip x at rest (m).
    tip: Vector2<f64>,
    /// Link 3's angle at rest (rad).
    phi: f64,
    /// |q̇| at the end (rad/s).
    qd_end: f64,
    /// Tip velocity at the end (m/s): the contact's creep.
    tip_velocity: Vector2<f64>,
    /// Contacts at the end.
    ncon: usize,
    /// The contact force ON the robot that balances the final state exactly:
    /// `J_cᵀ f_c = M q̈ + C q̇ + g − τ` with J_c the Jacobian of the contact point (least squares).
    balance: Vector2<f64>,
}

/// Pushes the tip on the wall with the robot torque τ = g(q) + Jᵀ p − D q̇ (p: the force the
/// robot exerts ON the wall, world frame; D q̇ only damps the approach and vanishes at rest)
/// from rest at `q0` for `seconds`.
fn push(q0: VecN<3>, p: Vector2<f64>, seconds: f64) -> Push {
    let model = Model::from_xml(model_path(WALL)).expect("load");
    let chain = from_mjcf(&model, "tip").expect("chain");
    let analytic = PlanarChain::<3>::new(&chain.params).expect("valid");
    let ft = model.id(ObjKind::Site, "ft").expect("ft site");
    let mut d = Data::new(&model).expect("data");
    d.qpos_mut().copy_from_slice(q0.as_slice());
    // Damping: with M ~ 50..300 kg m² a few hundred N m s/rad settles the approach and the
    // neutral null-space motion (rotation about the contact point) within ~1 s.
    let damping = 200.0;
    let steps = (seconds / model.timestep()).round() as usize;
    let mut tau = VecN::<3>::zeros();
    for _ in 0..steps {
        let q = VecN::<3>::from_column_slice(d.qpos());
        let qd = VecN::<3>::from_column_slice(d.qvel());
        tau = analytic.gravity_torque(&q) + analytic.jacobian(&q).transpose() * p - qd * damping;
        d.ctrl_mut().copy_from_slice(tau.as_slice());
        d.step().expect("step");
    }
    // mj_step leaves sensordata of the state before the step: refresh it for the final state
    // (with the last torque still in ctrl, so q̈ and the sensor belong to the same instant).
    d.forward().expect("forward");
    let q = VecN::<3>::from_column_slice(d.qpos());
    let qd = VecN::<3>::from_column_slice(d.qvel());
    let qdd = VecN::<3>::from_column_slice(d.qacc());
    // MuJoCo puts the contact point midway between the sphere surface (tip + r along +x) and
    // the wall face; as a point of link 3 it is offset from the tip by R(−φ) (c − tip).
    let tip = analytic.tip_position(&q);
    let c = Vector2::new((tip.x + SPHERE_RADIUS + WALL_FACE) / 2.0, tip.y);
    let phi = q.sum();
    let (sin, cos) = phi.sin_cos();
    let dc = c - tip;
    let local = Vector2::new(0.7 + cos * dc.x + sin * dc.y, -sin * dc.x + cos * dc.y);
    let jc = analytic.point_jacobian(2, local, &q);
    let rhs = analytic.inverse_dynamics(&q, &qd, &qdd) - tau;
    let balance = (jc * jc.transpose())
        .try_inverse()
        .expect("J_c has full rank away from singularities")
        * (jc * rhs);
    let s = d.sensor_by_name("tip_force").expect("sensor");
    let sensor_site = Vector3::new(s[0], s[1], s[2]);
    let r = Matrix3::from_row_slice(&d.site_xmat()[ft]);
    Push {
        balance,
        sensor_world: -(r * sensor_site),
        sensor_site,
        tip,
        phi,
        qd_end: VecN::<3>::from_column_slice(d.qvel()).norm(),
        tip_velocity: analytic.jacobian(&q) * VecN::<3>::from_column_slice(d.qvel()),
        ncon: d.ncon(),
    }
}

#[test]
fn wall_force_sensor_measures_the_contact_force() {
    let section4 = VecN::<3>::from([1.022148, 1.609267, -2.631415]);
    let tilted = ik(Vector2::new(X_CONTACT - 0.002, 2.0), 0.6);
    let cases = [
        (
            "Section IV start, 5 cm gap, normal push",
            section4,
            Vector2::new(20.0, 0.0),
        ),
        (
            "touching, link 3 at 0.6 rad, push with tangential part",
            tilted,
            Vector2::new(20.0, 8.0),
        ),
        (
            "touching, link 3 at 0.6 rad, push down the wall",
            tilted,
            Vector2::new(30.0, -12.0),
        ),
    ];
    for (what, q0, p) in cases {
        let r = push(q0, p, 5.0);
        let expected = -p;
        let f = Vector2::new(r.sensor_world.x, r.sensor_world.y);
        let rel = (f - expected).norm() / expected.norm();
        let rel_balance = (f - r.balance).norm() / r.balance.norm();
        let penetration = r.tip.x - X_CONTACT;
        println!(
            "{what}: robot pushes p = {p:?} N; sensor (site frame) {:?}; −R·sensor = {:?} N \
             (expected −p = {expected:?}); relative error {rel:.2e}; exact static balance \
             {:?} N, relative error {rel_balance:.2e}; link 3 at {:.3} rad; \
             penetration {:.3e} m (contact stiffness ≈ {:.3e} N/m); |q̇| {:.1e} rad/s; tip \
             velocity {:?} m/s; ncon {}",
            r.sensor_site.as_slice(),
            r.sensor_world.as_slice(),
            r.balance.as_slice(),
            r.phi,
            penetration,
            p.x / penetration,
            r.qd_end,
            r.tip_velocity.as_slice(),
            r.ncon,
        );
        assert_eq!(r.ncon, 1, "{what}: one contact at rest");
        if r.phi.abs() > 0.3 {
            // The rotation is exercised: the raw (site-frame) reading is far from the world force.
            let raw = Vector2::new(-r.sensor_site.x, -r.sensor_site.y);
            assert!(
                (raw - expected).norm() > 0.1 * expected.norm(),
                "{what}: {raw}"
            );
        }
        // Sign and frame, tightly: against the contact force that balances the final state of
        // the rigid-body dynamics. The sensor body `ee` is massless, so it is in exact balance
        // and the two agree to round-off: measured 6.4e-16, 1.0e-15, 2.5e-16 (relative) for the
        // three pushes (5e-7 when `ee` carried 1e-6 kg, whose m (a − g) the sensor included).
        assert!(
            rel_balance < 1e-12,
            "{what}: sensor {f} vs static balance {}",
            r.balance
        );
        // Against the commanded push: the sphere's contact point is r = 1 cm from the tip, so a
        // tangential force has a moment r f_t about the tip that τ = g + Jᵀ p does not balance:
        // the sphere rolls along the wall (no rolling friction with condim 3) and the damping
        // torque D q̇ of that slow rotation shifts the force (measured 0.25 % with 8 N
        // tangential, 3e-6 without). "A few %" is the requirement; 1 % is what we hold it to.
        assert!(rel < 1e-2, "{what}: sensor {f} vs contact force {expected}");
        assert!(r.sensor_world.z.abs() < 1e-6 * expected.norm().max(1.0) + 1e-6);
        // The no-slip solver holds the contact still along the wall: measured ≲ 5e-6 m/s (without
        // noslip_iterations 3.4e-4 m/s at 8 N tangential), so 2e-5 m/s separates the two.
        assert!(
            r.tip_velocity.norm() < 2e-5,
            "{what}: tip creeps at {}",
            r.tip_velocity
        );
        // The tip rests at the wall: penetration of the soft contact, not a gap.
        assert!(
            penetration > 0.0 && penetration < 1e-3,
            "{what}: penetration {penetration}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The momentum observer on a MuJoCo plant: the unmodelled payload is what it measures.

#[test]
fn observer_with_the_table1_model_measures_the_payload_weight() {
    use cosim::control::MomentumObserver;
    let model = Model::from_xml(model_path("planar3_payload.xml")).expect("load");
    let table1 = PlanarChain::<3>::new(&ChainParams::table1()).expect("valid");
    let mut d = Data::new(&model).expect("data");
    let q0 = VecN::<3>::from([1.022148, 1.609267, -2.631415]);
    d.qpos_mut().copy_from_slice(q0.as_slice());
    let mut obs = MomentumObserver::new(table1.clone(), 50.0, &q0, &VecN::zeros()).expect("valid");
    let dt = model.timestep();
    let m = table1.mass_matrix(&q0);
    // A critically damped PD hold (ω = 10 rad/s per joint) on Table I gravity compensation: the
    // payload's weight deflects the arm a little and the hold settles within ~2 s.
    let omega = 10.0;
    for _ in 0..3000 {
        let q = VecN::<3>::from_column_slice(d.qpos());
        let qd = VecN::<3>::from_column_slice(d.qvel());
        let tau = table1.gravity_torque(&q)
            + VecN::<3>::from_fn(|i, _| {
                m[(i, i)] * (omega * omega * (q0[i] - q[i]) - 2.0 * omega * qd[i])
            });
        d.ctrl_mut().copy_from_slice(tau.as_slice());
        d.step().expect("step");
        let q = VecN::<3>::from_column_slice(d.qpos());
        let qd = VecN::<3>::from_column_slice(d.qvel());
        obs.update(&q, &qd, &tau, dt).expect("finite");
    }
    let q = VecN::<3>::from_column_slice(d.qpos());
    let f = obs.tip_force_estimate(&q).expect("regular");
    println!(
        "observer (Table I model) on planar3_payload at rest: f̂ = {:?} N (payload weight [0, -9.81])",
        f.as_slice()
    );
    // At rest r = g_plant − g_model = Jᵀ (m_p g) exactly for a payload at the tip (the markers
    // have zero mass, so Table I lacks nothing else); what is left is the hold's residual
    // motion after 3 s (~1e-9 rad/s): measured |f̂ − m_p g| = 8e-8 N. 1e-3 N bounds it.
    assert!((f - Vector2::new(0.0, -9.81)).norm() < 1e-3, "{f}");
}
