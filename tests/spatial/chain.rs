//! The spatial chain read from MuJoCo's compiled model (`mjcf::spatial`) agrees with MuJoCo
//! 2.2.2 to round-off on three arms: the shipped 7-DOF Panda-parameter arm, the shipped 3-DOF
//! yaw-pitch-pitch arm and a 6-DOF test arm with rotated frames, oblique non-unit axes,
//! off-axis joints, `fullinertia`, welded bodies and off-arm bodies; its own identities hold
//! (Christoffel C from finite differences of M, Ṁ − 2C skew, RNEA = M q̈ + C q̇ + g, J and
//! J̇ q̇ against finite differences); its integrators follow MuJoCo's for 2 s; and the reader
//! refuses what is not a serial chain of hinges, all problems in one message.
//!
//! Every comparison prints its measured numbers (`cargo test --release --test spatial -- chain::
//! --nocapture`).

use cosim::mj::{Data, Integrator, Model, ObjKind};
use cosim::mjcf::{SpatialArm, SpatialMjcfError, analytic_scheme, spatial_from_mjcf};
use cosim::model::State;
use cosim::model::spatial::{SpatialChain, SpatialParams, step};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::common::ROOT;

/// The arms: file, tip site, base body.
const PANDA: (&str, &str, Option<&str>) = ("models/panda7.xml", "flange", None);
const SPATIAL3: (&str, &str, Option<&str>) = ("models/spatial3.xml", "tip", None);
const OBLIQUE6: (&str, &str, Option<&str>) = ("tests/models/oblique6.xml", "tip", Some("pedestal"));
const OBLIQUE6_WORLD: (&str, &str, Option<&str>) = ("tests/models/oblique6.xml", "tip", None);

fn load(arm: (&str, &str, Option<&str>)) -> (Model, SpatialArm) {
    crate::load_arm(arm.0, arm.1, arm.2)
}

/// Largest |got − want| and largest |want| over a quantity's samples.
#[derive(Default, Debug, Clone, Copy)]
struct Acc {
    max_abs: f64,
    max_mag: f64,
}

impl Acc {
    fn add(&mut self, got: &[f64], want: &[f64]) {
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(want) {
            let d = (g - w).abs();
            if d.is_nan() || d > self.max_abs {
                self.max_abs = d;
            }
            self.max_mag = self.max_mag.max(w.abs());
        }
    }
    /// max |difference| / max(max |MuJoCo value|, 1): the relative measure of `cosim verify`.
    fn rel(&self) -> f64 {
        self.max_abs / self.max_mag.max(1.0)
    }
}

fn sample<const N: usize>(rng: &mut ChaCha8Rng, arm: &SpatialArm) -> [SVector<f64, N>; 3] {
    let pi = std::f64::consts::PI;
    // Inside the range by 1 % of its width at each end, so that no limit constraint is active.
    let q = SVector::<f64, N>::from_fn(|l, _| match arm.ranges[l] {
        Some([lo, hi]) => {
            let m = 0.01 * (hi - lo);
            rng.random_range(lo + m..hi - m)
        }
        None => rng.random_range(-pi..pi),
    });
    let qd = SVector::<f64, N>::from_fn(|_, _| rng.random_range(-2.0..2.0));
    let qdd = SVector::<f64, N>::from_fn(|_, _| rng.random_range(-5.0..5.0));
    [q, qd, qdd]
}

fn set_state<const N: usize>(d: &mut Data<'_>, arm: &SpatialArm, q: &[f64], qd: &[f64]) {
    for l in 0..N {
        d.qpos_mut()[arm.qpos[l]] = q[l];
        d.qvel_mut()[arm.dofs[l]] = qd[l];
    }
}

#[derive(Debug, Default)]
struct Agreement {
    m: Acc,
    bias: Acc,
    g: Acc,
    pos: Acc,
    rot: Acc,
    jac: Acc,
    jdqd: Acc,
    inverse: Acc,
    qacc: Acc,
}

/// Analytic vs MuJoCo at `states` random states within the joint ranges.
fn against_mujoco<const N: usize>(arm: (&str, &str, Option<&str>), states: usize) -> Agreement {
    let (model, read) = load(arm);
    let chain = SpatialChain::<N>::new(&read.params).expect("valid parameters");
    let mut d = Data::new(&model).expect("data");
    let nv = model.nv();
    let mut mm = vec![0.0; nv * nv];
    let (mut jp, mut jr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
    let grav = model.gravity();
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let mut a = Agreement::default();
    let site = read.tip_site;
    for _ in 0..states {
        let [q, qd, qdd] = sample::<N>(&mut rng, &read);
        let dy = chain.dynamics(&q, &qd);
        let dofv = |v: &[f64]| SVector::<f64, N>::from_fn(|l, _| v[read.dofs[l]]);

        d.reset();
        set_state::<N>(&mut d, &read, q.as_slice(), &[0.0; N]);
        d.forward().expect("forward");
        let g_mj = dofv(d.qfrc_bias());
        a.g.add(dy.gravity.as_slice(), g_mj.as_slice());

        set_state::<N>(&mut d, &read, q.as_slice(), qd.as_slice());
        d.forward().expect("forward");
        let bias = dy.coriolis * qd + dy.gravity;
        a.bias.add(bias.as_slice(), dofv(d.qfrc_bias()).as_slice());
        d.mass_matrix_into(&mut mm).expect("fullM");
        let m_mj = SMatrix::<f64, N, N>::from_fn(|r, c| mm[read.dofs[r] * nv + read.dofs[c]]);
        a.m.add(dy.mass_matrix.as_slice(), m_mj.as_slice());

        a.pos.add(dy.tip.position.as_slice(), &d.site_xpos()[site]);
        let x = d.site_xmat()[site];
        let r_mj = Matrix3::new(x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8]);
        a.rot.add(dy.tip.rotation.as_slice(), r_mj.as_slice());
        d.jac_site_full_into(site, &mut jp, &mut jr)
            .expect("jacSite");
        let j_mj = SMatrix::<f64, 6, N>::from_fn(|r, c| {
            let dof = read.dofs[c];
            if r < 3 {
                jp[r * nv + dof]
            } else {
                jr[(r - 3) * nv + dof]
            }
        });
        a.jac.add(dy.jacobian.as_slice(), j_mj.as_slice());

        // Classical J̇ q̇: the site's acceleration at q̈ = 0; MuJoCo's cacc carries −gravity.
        d.qacc_mut().iter_mut().for_each(|v| *v = 0.0);
        d.rne_post_constraint().expect("rnePostConstraint");
        let acc = d
            .object_acceleration(ObjKind::Site, site, false)
            .expect("acc");
        let jdqd_mj = Vector6::new(
            acc[3] + grav[0],
            acc[4] + grav[1],
            acc[5] + grav[2],
            acc[0],
            acc[1],
            acc[2],
        );
        a.jdqd
            .add(dy.jacobian_dot_qd.as_slice(), jdqd_mj.as_slice());

        // Inverse dynamics: MuJoCo's qfrc_inverse = M q̈ + C q̇ + g − passive (= + b∘q̇).
        for l in 0..N {
            d.qacc_mut()[read.dofs[l]] = qdd[l];
        }
        d.inverse().expect("inverse");
        let inv = chain.inverse_dynamics(&q, &qd, &qdd) + dy.damping.component_mul(&qd);
        a.inverse
            .add(inv.as_slice(), dofv(d.qfrc_inverse()).as_slice());

        // Forward dynamics under a torque inside every motor's range.
        let tau = SVector::<f64, N>::from_fn(|_, _| rng.random_range(-10.0..10.0));
        for l in 0..N {
            d.qfrc_applied_mut()[read.dofs[l]] = tau[l];
        }
        d.forward().expect("forward");
        let qacc = chain.forward_dynamics(&q, &qd, &tau).expect("SPD");
        a.qacc.add(qacc.as_slice(), dofv(d.qacc()).as_slice());
        d.qfrc_applied_mut().iter_mut().for_each(|v| *v = 0.0);
    }
    println!("{} ({} states):", arm.0, states);
    for (name, acc) in [
        ("M (armature)", a.m),
        ("C q̇ + g", a.bias),
        ("g", a.g),
        ("site position", a.pos),
        ("site rotation", a.rot),
        ("6×N Jacobian", a.jac),
        ("classical J̇ q̇", a.jdqd),
        ("RNEA + b q̇ vs qfrc_inverse", a.inverse),
        ("forward dynamics q̈ vs qacc", a.qacc),
    ] {
        println!(
            "  {name:28} max abs {:.2e}, relative {:.2e} (max |MuJoCo| {:.3e})",
            acc.max_abs,
            acc.rel(),
            acc.max_mag
        );
    }
    a
}

/// The shared bound for every quantity compared with MuJoCo at one state: 1e-12 relative to
/// max(|MuJoCo's value|, 1), as `cosim verify` uses. Measured on these arms (200 states each,
/// relative): M ≤ 2.5e-15, C q̇ + g ≤ 1.8e-15, g ≤ 1.8e-15, site position ≤ 7.8e-16, site
/// rotation ≤ 2.6e-15, J ≤ 2.3e-15, J̇ q̇ ≤ 1.7e-15, RNEA ≤ 1.6e-15, q̈ ≤ 7.7e-15 (the numbers
/// print with --nocapture). Two independent codes in double precision differ by summation
/// order only; 1e-12 leaves two orders of magnitude above the worst (q̈, which divides by M's
/// smallest eigenvalue) while any genuine modelling error (a parameter off in its 9th digit,
/// a sign, a missing term, `fullinertia` read from the XML instead of the compiled arrays:
/// ~3e-8) is far above it.
const ROUNDOFF: f64 = 1e-12;

fn assert_agreement(a: &Agreement, what: &str) {
    for (name, acc) in [
        ("M", a.m),
        ("C q̇ + g", a.bias),
        ("g", a.g),
        ("site position", a.pos),
        ("site rotation", a.rot),
        ("J", a.jac),
        ("J̇ q̇", a.jdqd),
        ("inverse dynamics", a.inverse),
        ("q̈", a.qacc),
    ] {
        assert!(
            acc.rel() <= ROUNDOFF && acc.max_mag > 0.0,
            "{what}: {name} differs from MuJoCo by {:.3e} relative",
            acc.rel()
        );
    }
}

#[test]
fn panda7_agrees_with_mujoco() {
    let a = against_mujoco::<7>(PANDA, 200);
    assert_agreement(&a, "panda7");
}

#[test]
fn spatial3_agrees_with_mujoco() {
    let a = against_mujoco::<3>(SPATIAL3, 200);
    assert_agreement(&a, "spatial3");
}

#[test]
fn oblique6_agrees_with_mujoco_from_its_base_body_and_from_the_world() {
    let a = against_mujoco::<6>(OBLIQUE6, 200);
    assert_agreement(&a, "oblique6 (base 'pedestal')");
    let a = against_mujoco::<6>(OBLIQUE6_WORLD, 200);
    assert_agreement(&a, "oblique6 (from the world)");
}

/// C from the Christoffel symbols of finite-difference derivatives of M:
/// C_kj = ½ Σ_i (∂_i M_kj + ∂_j M_ki − ∂_k M_ij) q̇_i.
fn christoffel_fd<const N: usize>(
    c: &SpatialChain<N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    h: f64,
) -> SMatrix<f64, N, N> {
    let dm: [SMatrix<f64, N, N>; N] = std::array::from_fn(|i| {
        let mut e = SVector::<f64, N>::zeros();
        e[i] = h;
        (c.mass_matrix(&(q + e)) - c.mass_matrix(&(q - e))) / (2.0 * h)
    });
    SMatrix::<f64, N, N>::from_fn(|k, j| {
        0.5 * (0..N)
            .map(|i| (dm[i][(k, j)] + dm[j][(k, i)] - dm[k][(i, j)]) * qd[i])
            .sum::<f64>()
    })
}

fn identities<const N: usize>(arm: (&str, &str, Option<&str>)) {
    let (_model, read) = load(arm);
    let chain = SpatialChain::<N>::new(&read.params).expect("valid");
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let h = 1e-6;
    let (mut christ, mut skew, mut rnea) = (Acc::default(), Acc::default(), Acc::default());
    let (mut jfd, mut jdfd, mut energy) = (Acc::default(), Acc::default(), Acc::default());
    for _ in 0..50 {
        let [q, qd, qdd] = sample::<N>(&mut rng, &read);
        let d = chain.dynamics(&q, &qd);
        christ.add(
            d.coriolis.as_slice(),
            christoffel_fd(&chain, &q, &qd, h).as_slice(),
        );
        let mdot =
            (chain.mass_matrix(&(q + qd * h)) - chain.mass_matrix(&(q - qd * h))) / (2.0 * h);
        let s = mdot - d.coriolis * 2.0;
        skew.add(
            (s + s.transpose()).as_slice(),
            SMatrix::<f64, N, N>::zeros().as_slice(),
        );
        skew.max_mag = skew.max_mag.max(mdot.amax());
        let tau = chain.inverse_dynamics(&q, &qd, &qdd);
        rnea.add(
            tau.as_slice(),
            (d.mass_matrix * qdd + d.coriolis * qd + d.gravity).as_slice(),
        );
        // J: the site's position and rotation under ±h along each joint.
        let mut j = SMatrix::<f64, 6, N>::zeros();
        for c in 0..N {
            let mut e = SVector::<f64, N>::zeros();
            e[c] = h;
            let (p1, p0) = (chain.tip_pose(&(q + e)), chain.tip_pose(&(q - e)));
            let v = (p1.position - p0.position) / (2.0 * h);
            // R(q+h) R(q−h)ᵀ ≈ I + 2h [ω]×.
            let w = p1.rotation * p0.rotation.transpose();
            let om = Vector3::new(
                w[(2, 1)] - w[(1, 2)],
                w[(0, 2)] - w[(2, 0)],
                w[(1, 0)] - w[(0, 1)],
            ) / (4.0 * h);
            j.fixed_view_mut::<3, 1>(0, c).copy_from(&v);
            j.fixed_view_mut::<3, 1>(3, c).copy_from(&om);
        }
        jfd.add(d.jacobian.as_slice(), j.as_slice());
        // J̇ q̇ = d/dt (J q̇) along q(t) = q + t q̇.
        let jd = (chain.tip_jacobian(&(q + qd * h)) - chain.tip_jacobian(&(q - qd * h))) * qd
            / (2.0 * h);
        jdfd.add(d.jacobian_dot_qd.as_slice(), jd.as_slice());
        // Energy balance dE/dt = q̇ᵀ(τ − b∘q̇) with τ from RNEA at q̈: checks M, C, g together.
        let e = |s: f64| {
            let (qs, qds) = (q + qd * s + qdd * (0.5 * s * s), qd + qdd * s);
            chain.kinetic_energy(&qs, &qds) + chain.potential_energy(&qs)
        };
        let de = (e(h) - e(-h)) / (2.0 * h);
        energy.add(&[de], &[qd.dot(&tau)]);
    }
    println!("{} identities (50 states, h = {h:e}):", arm.0);
    for (name, acc) in [
        ("C vs Christoffel symbols of FD M", christ),
        ("(Ṁ − 2C) + (Ṁ − 2C)ᵀ", skew),
        ("RNEA vs M q̈ + C q̇ + g", rnea),
        ("J vs FD of the site pose", jfd),
        ("J̇ q̇ vs FD of J q̇", jdfd),
        ("dE/dt vs q̇ᵀ τ", energy),
    ] {
        println!(
            "  {name:34} max abs {:.2e}, relative {:.2e}",
            acc.max_abs,
            acc.rel()
        );
    }
    // Central differences at h = 1e-6: truncation ~h² |∂³| ≈ 1e-12 and round-off
    // ~ε |M| / h ≈ 2e-10 relative. Measured (relative) on these arms: Christoffel ≤ 6.3e-10,
    // skew ≤ 1.3e-9, J ≤ 3.0e-10, J̇ q̇ ≤ 1.2e-10, energy ≤ 2.2e-10. 1e-7 keeps a factor ~80
    // over the worst while a wrong C fails by far: with the tempting B = [ω]× I (same C q̇,
    // which still matches MuJoCo's qfrc_bias to 6e-16) the Christoffel check measured 9.8e-2
    // on panda7.
    for (name, acc) in [
        ("Christoffel", christ),
        ("skew", skew),
        ("J", jfd),
        ("J̇ q̇", jdfd),
        ("energy", energy),
    ] {
        assert!(acc.rel() < 1e-7, "{}: {name} {:.3e}", arm.0, acc.rel());
    }
    // RNEA and M q̈ + C q̇ + g are two exact evaluations: round-off only (as against MuJoCo).
    assert!(rnea.rel() < ROUNDOFF, "{}: RNEA {:.3e}", arm.0, rnea.rel());
}

#[test]
fn identities_hold_on_every_arm() {
    identities::<7>(PANDA);
    identities::<3>(SPATIAL3);
    identities::<6>(OBLIQUE6);
}

/// Open loop, 2 s at the model's time step: MuJoCo with `integrator` against the analytic
/// step of the same scheme, both from the same state under the same zero-order-hold torque
/// sequence. The sequence is computed along the analytic trajectory (its gravity torque plus a
/// sinusoid per joint of `amplitude` rad/s² at the initial pose), so that the arm neither falls
/// into its joint limits nor stands still; to MuJoCo it is a fixed input (nothing of MuJoCo's
/// state feeds back). Returns the largest |Δq| relative to max(|q|, 1).
fn open_loop<const N: usize>(
    arm: (&str, &str, Option<&str>),
    integrator: Integrator,
    q0: [f64; N],
    amplitude: f64,
) -> f64 {
    let (mut model, read) = load(arm);
    model.set_integrator(integrator);
    let chain = SpatialChain::<N>::new(&read.params).expect("valid");
    let scheme = analytic_scheme(integrator);
    let mut d = Data::new(&model).expect("data");
    let q0 = SVector::<f64, N>::from(q0);
    let qd0 = SVector::<f64, N>::from_fn(|l, _| 0.2 * (-1.0f64).powi(l as i32));
    set_state::<N>(&mut d, &read, q0.as_slice(), qd0.as_slice());
    // The sinusoid is scaled by M's diagonal at q0 so that it asks about `amplitude` rad/s² of
    // every joint, light wrist or heavy shoulder alike.
    let m0 = chain.mass_matrix(&q0).diagonal();
    let dt = model.timestep();
    let mut s = State { q: q0, qd: qd0 };
    let mut acc = Acc::default();
    for k in 0..2000 {
        let t = k as f64 * dt;
        let g = chain.gravity_torque(&s.q);
        let tau = SVector::<f64, N>::from_fn(|l, _| {
            g[l] + amplitude * m0[l] * (2.0 * t * (1.0 + l as f64)).sin()
        });
        for l in 0..N {
            d.qfrc_applied_mut()[read.dofs[l]] = tau[l];
        }
        d.step().expect("MuJoCo step");
        s = step(&chain, scheme, &s, dt, &tau).expect("analytic step");
        let q_mj = SVector::<f64, N>::from_fn(|l, _| d.qpos()[read.qpos[l]]);
        acc.add(s.q.as_slice(), q_mj.as_slice());
        // A joint limit engaging would make MuJoCo add constraint forces the analytic model
        // does not have: the comparison must stay inside the ranges.
        assert!(
            read.dofs.iter().all(|&v| d.qfrc_constraint()[v] == 0.0),
            "{}: a joint limit engaged at t = {t} s: q = {:?}, qfrc_constraint = {:?}",
            arm.0,
            s.q.as_slice(),
            d.qfrc_constraint()
        );
    }
    println!(
        "{} open loop 2 s, {}: max |Δq| {:.2e} rad, relative {:.2e}",
        arm.0,
        integrator.label(),
        acc.max_abs,
        acc.rel()
    );
    acc.rel()
}

/// Trajectories agree within 1e-9 relative (the planar `cosim verify` bound). Measured max
/// |Δq| over 2 s: RK4 3.3e-12 rad (panda7), 2.0e-14 (spatial3), 3.3e-13 (oblique6); Euler
/// 6.6e-12, 2.1e-14, 8.4e-13; implicit 1.8e-11, 2.7e-14, 7.0e-13. The Panda's larger numbers
/// are round-off amplified by its light wrist (q̈ up to 3e3 rad/s² at random states). 1e-9
/// leaves ~50× over the worst; a parameter off in its 9th digit moves q by more within 2 s,
/// and a scheme other than MuJoCo's by far more (measured on planar3, src/model/integrate.rs:
/// explicit Euler 4.4e-3 rad, explicit damping 1.2e-4, implicit without the Coriolis
/// derivative 7.5e-4).
#[test]
fn open_loop_trajectories_follow_mujoco_for_every_integrator() {
    let ready = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    for i in [Integrator::Rk4, Integrator::Euler, Integrator::Implicit] {
        assert!(open_loop::<7>(PANDA, i, ready, 0.5) < 1e-9);
        assert!(open_loop::<3>(SPATIAL3, i, [0.3, 0.4, -0.6], 0.5) < 1e-9);
        assert!(open_loop::<6>(OBLIQUE6, i, [0.2, 0.1, -0.3, 0.4, 0.2, -0.1], 0.5) < 1e-9);
    }
}

#[test]
fn parameters_survive_a_json_round_trip_bit_for_bit() {
    let (_m, read) = load(PANDA);
    let text = serde_json::to_string_pretty(&read.params).expect("serialises");
    let back = SpatialParams::from_json_str(&text, "panda7.json").expect("parses");
    assert_eq!(back, read.params);
    let (a, b) = (
        SpatialChain::<7>::new(&read.params).expect("valid"),
        SpatialChain::<7>::new(&back).expect("valid"),
    );
    let q = SVector::<f64, 7>::from([0.1, -0.7, 0.2, -2.0, 0.3, 1.5, 0.6]);
    assert_eq!(a.mass_matrix(&q), b.mass_matrix(&q));
}

#[test]
fn the_reader_lists_what_is_not_on_the_arm_and_merges_welded_bodies() {
    let (model, read) = load(OBLIQUE6);
    assert_eq!(read.joints, ["j1", "j2", "j3", "j4", "j5", "j6"]);
    let listed: Vec<(&str, &str)> = read
        .off_chain
        .iter()
        .map(|o| (o.kind, o.name.as_str()))
        .collect();
    assert_eq!(
        listed,
        [
            ("body", "target"),
            ("joint", "target_x"),
            ("joint", "target_y"),
            ("body", "box"),
            ("joint", "box_free"),
        ]
    );
    // Actuators that drive no hinge of the arm would be a problem; here every hinge has one.
    assert!(
        read.actuator_problems.is_empty(),
        "{:?}",
        read.actuator_problems
    );
    assert!(read.actuators.iter().all(Option::is_some));
    let limited: Vec<&str> = read
        .unmodelled
        .iter()
        .filter(|u| u.property == "range (limited)")
        .map(|u| u.joint.as_str())
        .collect();
    assert_eq!(limited, read.joints);
    // link 2 carries its counterweight and link 3 the spacer (welded, mass merged).
    let m = model.body_mass();
    let id = |n: &str| model.id(ObjKind::Body, n).expect("body");
    assert_eq!(
        read.params.links[1].mass,
        m[id("link2")] + m[id("counterweight")]
    );
    assert_eq!(read.params.links[2].mass, m[id("link3")] + m[id("spacer")]);
}

const BAD_ARM: &str = r#"<mujoco model="bad">
  <compiler angle="radian"/>
  <worldbody>
    <body name="a">
      <joint name="ja" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
      <body name="b" pos="0.5 0 0">
        <joint name="slider" type="slide" axis="1 0 0"/>
        <inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
        <body name="finger" pos="0.1 0.1 0">
          <joint name="finger_ball" type="ball"/>
          <inertial pos="0 0 0" mass="0.1" diaginertia="0.01 0.01 0.01"/>
        </body>
        <body name="c" pos="0.5 0 0">
          <joint name="jc1" type="hinge" axis="0 1 0"/>
          <joint name="jc2" type="hinge" axis="1 0 0"/>
          <inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
          <site name="tip" pos="0.3 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>"#;

#[test]
fn the_reader_refuses_what_is_not_a_serial_chain_of_hinges_in_one_message() {
    let model = Model::from_xml_str(BAD_ARM).expect("loads");
    let e = spatial_from_mjcf(&model, "bad.xml", "tip", None).expect_err("refused");
    let m = e.to_string();
    println!("{m}");
    // The ball-jointed 'finger' hanging off 'b' is a branch of the arm (as a gripper's
    // fingers): not a problem, merged at qpos0 and listed (tests/spatial/menagerie.rs).
    assert!(
        matches!(e, SpatialMjcfError::NotSerialChain { ref problems, .. } if problems.len() == 2),
        "{m}"
    );
    for needle in [
        "bad.xml: the arm from the world to site 'tip'",
        "joint 'slider' on body 'b' is a slide joint",
        "body 'c' has 2 joints ('jc1', 'jc2')",
    ] {
        assert!(m.contains(needle), "missing {needle:?} in: {m}");
    }
    assert!(!m.contains("finger"), "{m}");
    let m = spatial_from_mjcf(&model, "bad.xml", "nope", None)
        .expect_err("no site")
        .to_string();
    assert!(
        m.starts_with("bad.xml: no site named 'nope'") && m.contains("tip"),
        "{m}"
    );
    let m = spatial_from_mjcf(&model, "bad.xml", "tip", Some("finger"))
        .expect_err("tip not below the base")
        .to_string();
    assert!(m.contains("does not hang below base body 'finger'"), "{m}");
}

#[test]
fn spatial_verify_passes_on_the_shipped_arms_and_reports_every_quantity() {
    use cosim::study::spatial_verify::{SpatialVerifyOptions, verify_spatial};
    for (file, tip, base) in [PANDA, SPATIAL3, OBLIQUE6] {
        let opts = SpatialVerifyOptions {
            states: 30,
            tip_site: tip.to_string(),
            base_body: base.map(str::to_string),
            ..SpatialVerifyOptions::default()
        };
        let r = verify_spatial(std::path::Path::new(&format!("{ROOT}/{file}")), &opts)
            .unwrap_or_else(|e| panic!("{e}"));
        for c in &r.checks {
            println!(
                "{file}: {:45} max abs {:.2e} {} (tolerance {:.1e}) {}",
                c.quantity,
                c.max_abs,
                c.unit,
                c.tolerance,
                if c.pass { "ok" } else { "FAIL" }
            );
            if let Some(n) = &c.note {
                println!("    note: {n}");
            }
        }
        // 10 per-state rows and one open loop per integrator.
        assert_eq!(r.checks.len(), 13, "{file}");
        assert!(
            r.pass,
            "{file}: {:?}",
            r.checks.iter().filter(|c| !c.pass).collect::<Vec<_>>()
        );
    }
}

#[test]
fn cosim_verify_spatial_checks_the_shipped_7_dof_arm() {
    let run = |args: &[&str]| crate::common::cosim_in(ROOT, args);
    let o = run(&[
        "verify",
        "--spatial",
        "--model",
        "models/panda7.xml",
        "--tip-site",
        "flange",
        "--states",
        "20",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["pass"], true, "{r}");
    assert_eq!(r["joints"].as_array().map(Vec::len), Some(7), "{r}");
    // A planar-only option is refused, not ignored (exit 2, named).
    let o = run(&[
        "verify",
        "--spatial",
        "--model",
        "models/panda7.xml",
        "--tip-site",
        "flange",
        "--controller-model",
        "models/planar4.json",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--controller-model"));
}

/// `cosim inspect --spatial --json`: every quantity MuJoCo computes agrees with the analytic
/// side within 1e-12 relative (the per-state bound above; measured ≤ 8.9e-15 N m on panda7 at
/// the state below), C is the chain's own Christoffel matrix (MuJoCo has none), and bad
/// state vectors and forces are refused with the field named (exit 2).
#[test]
fn cosim_inspect_spatial_prints_every_quantity_beside_mujoco() {
    let run = |args: &[&str]| crate::common::cosim_in(ROOT, args);
    let q = [0.1, -0.6, 0.2, -2.0, 0.3, 1.4, 0.5];
    let qd = [0.1, -0.2, 0.3, 0.1, 0.2, -0.1, 0.4];
    let list = |v: &[f64]| v.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
    let (qs, qds) = (list(&q), list(&qd));
    let base = [
        "inspect",
        "--spatial",
        "--model",
        "models/panda7.xml",
        "--tip-site",
        "flange",
    ];
    let with = |extra: &[&str]| {
        let mut a: Vec<&str> = base.to_vec();
        a.extend_from_slice(extra);
        run(&a)
    };
    let o = with(&[
        "--q",
        &qs,
        "--qd",
        &qds,
        "--force",
        "1,2,3,0.1,0.2,0.3",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = r["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 10, "{r}");
    let (_model, read) = load(PANDA);
    let chain = SpatialChain::<7>::new(&read.params).expect("valid");
    let c = chain.coriolis_matrix(&SVector::from(q), &SVector::from(qd));
    for row in rows {
        let name = row["quantity"].as_str().unwrap_or_default();
        let analytic: Vec<f64> = serde_json::from_value(row["analytic"].clone()).unwrap();
        match row["mujoco"].as_array() {
            Some(m) => {
                let mag = m
                    .iter()
                    .filter_map(serde_json::Value::as_f64)
                    .fold(1.0f64, |a, b| a.max(b.abs()));
                let diff = row["max_abs_diff"].as_f64().expect("diff");
                println!("inspect {name}: max |Δ| {diff:.2e}");
                assert!(diff <= 1e-12 * mag, "{name}: {diff}");
                assert_eq!(m.len(), analytic.len(), "{name}");
            }
            None => {
                assert!(name.starts_with("C(q,q̇) (N m s"), "{name}");
                // Row-major: entry (r, c) at r·7 + c.
                for (k, v) in analytic.iter().enumerate() {
                    assert_eq!(*v, c[(k / 7, k % 7)], "C[{k}]");
                }
            }
        }
    }
    let o = with(&["--q", "0,1,2", "--qd", &qds]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("--q: expected 7") && e.contains("got 3") && e.contains("joint7"),
        "{e}"
    );
    let o = with(&["--q", &qs, "--qd", "0,0"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--qd: expected 7"));
    let o = with(&["--q", &qs, "--qd", &qds, "--force", "1,2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force: expected 3"));
    // The report of what the controller's model does not know, and --strict refusing it.
    let scene = [
        "inspect",
        "--spatial",
        "--model",
        "tests/models/oblique6.xml",
        "--base-body",
        "pedestal",
        "--q",
        "0.2,0.1,-0.3,0.4,0.2,-0.1",
        "--qd",
        "0,0,0,0,0,0",
    ];
    let o = run(&[&scene[..], &["--json"]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["controller_model"], "from-mjcf");
    let features: Vec<&str> = r["unknowns"]
        .as_array()
        .expect("unknowns")
        .iter()
        .filter_map(|u| u["feature"].as_str())
        .collect();
    assert!(
        features.contains(&"off-arm joint") && features.contains(&"off-arm body"),
        "{features:?}"
    );
    let o = run(&[&scene[..], &["--strict"]].concat());
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("strict: the plant has") && e.contains("off-arm joint (target_x)"),
        "{e}"
    );
    let o = run(&[&scene[..], &["--controller-model", "models/planar4.json"]].concat());
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("controller_model: models/planar4.json") && e.contains("gravity"),
        "{e}"
    );
}
