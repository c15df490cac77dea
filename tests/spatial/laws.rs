//! The laws in m dimensions on the shipped 7-DOF arm (`models/panda7.xml`, its analytic model
//! read from the compiled MJCF), each against the EXACT model on the spatial analytic plant
//! (`sim::SpatialAnalyticPlant`, RK4 at 1 ms, the controller every step, the torque held):
//!
//! - each impedance law (paper, osc-impedance, jt-impedance, computed-torque) with a 3-D tip
//!   position task settles at `x0 + Gd⁻¹ f` under a constant tip force, the prediction of each
//!   law's statics (docs/equations.md; docs/controllers.md);
//! - an elbow push against the paper's law, with the ξ-filter fed the tip force only, holds the
//!   tip at x0 (z → 0 and nothing drives ξ, (21)–(23)) while the arm yields in the null space
//!   to the equilibrium of (27) at rest, `Lᵀ (Kq q̃ − J_pᵀ f) = 0`, and returns to q* after the
//!   release;
//! - the default Jm selection is non-singular on this arm, and a forced singular one (columns
//!   1–3, which meet at the shoulder) is refused naming the columns and |det Jm|.
//!
//! Measured numbers are printed: `cargo test --release --test spatial -- laws::
//! --nocapture`.

use cosim::control::{
    ComputedTorque, ControlError, Controller, ImpedanceController, ImpedanceTarget, JmChoice,
    JmColumns, JtImpedance, NullSpace, OscImpedance, PaperSettings, Sensed, SpatialPositionLaw7,
    TaskLawSettings, TaskSpace,
};
use cosim::model::spatial::SpatialChain;
use cosim::model::{ArmModel, JointModel, PoseTask};
use cosim::sim::{Plant, SpatialAnalyticPlant, SpatialLoad, SpatialPoint};
use nalgebra::{SMatrix, SVector, Vector3};

const DT: f64 = 1e-3;
/// The "ready" keyframe of models/panda7.xml.
const READY: [f64; 7] = [
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];
/// The constant tip force of the settling tests, N (a push with a component on every axis).
const F_TIP: [f64; 3] = [10.0, -6.0, 8.0];
/// The force ramps in over this long, s (a step demands ẍ = Md⁻¹ f at once).
const RAMP: f64 = 0.1;

type V7 = SVector<f64, 7>;

fn q_ready() -> V7 {
    V7::from(READY)
}

fn ramp(t: f64) -> f64 {
    (t / RAMP).min(1.0)
}

/// The test target: Md = 0.5 I kg, Cd = 60 I N s/m, Gd = 400 I N/m. Over-damped on the target
/// (υ = 112.9, ψ = 7.08 1/s), and for jt-impedance, which keeps the arm's own Λ (≈ 1–4 kg
/// here, printed), ζ ≥ 0.7.
fn target() -> ImpedanceTarget<3> {
    ImpedanceTarget::uniform(0.5, 60.0, 400.0)
}

/// Posture gains scaled by M's diagonal at q0 (Kn = 100 M_ii, Dn = 20 M_ii: ω ≈ 10 rad/s,
/// ζ ≈ 1 per joint). The registry's planar defaults (Kn = 100, Dn = 300 N m s/rad) would make
/// the ~5 g m² wrist's held-torque loop unstable at 1 ms (Dn dt / M_77 ≫ 2).
fn posture_gains(chain: &SpatialChain<7>, q0: &V7) -> (SMatrix<f64, 7, 7>, SMatrix<f64, 7, 7>) {
    let m = SMatrix::<f64, 7, 7>::from_diagonal(&JointModel::mass_matrix(chain, q0).diagonal());
    (m * 100.0, m * 20.0)
}

fn gain_of(m: &SMatrix<f64, 7, 7>) -> cosim::control::Gain {
    cosim::control::Gain::Diagonal(m.diagonal().iter().copied().collect())
}

fn task_settings(chain: &SpatialChain<7>, q0: &V7) -> TaskLawSettings<7, 3> {
    let (kn, dn) = posture_gains(chain, q0);
    let mut s = TaskLawSettings::new(target(), ArmModel::<7, 3>::task_position(chain, q0), *q0);
    s.kn = gain_of(&kn);
    s.dn = gain_of(&dn);
    s
}

/// The paper's settings: the test target, Kp_ctrl = 100 I N s/m, Kq as the baselines' Kn and
/// Kv = 20 Mv(q0) (the null space ζ ≈ 1 at ω ≈ 10 rad/s, as the posture PD of the baselines).
fn paper_settings(chain: &SpatialChain<7>, q0: &V7) -> PaperSettings<7, 4, 3> {
    let (kq, _) = posture_gains(chain, q0);
    let x0 = ArmModel::<7, 3>::task_position(chain, q0);
    let mut s = PaperSettings::<7, 4, 3>::section_iv(x0, 1.0);
    s.target = target();
    s.kq = kq;
    let t = chain.terms(q0, &V7::zeros());
    let task = TaskSpace::from_terms(&t, q0, &V7::zeros(), &s.policy).expect("regular");
    let (cols, _, _) = JmColumns::best_conditioned(&t.jacobian);
    let null = NullSpace::<7, 4>::from_terms(&t, q0, &V7::zeros(), &task.j_sharp, &s.policy, &cols)
        .expect("regular");
    s.kv = null.mv * 20.0;
    s
}

/// Loads during a run: the tip force (also what the controller measures and, for the paper's
/// law, feeds to its ξ-filter) and a force at a point of a link (measured in τ̂e only).
struct Loads {
    tip: Vector3<f64>,
    /// A moment at the tip, N m (world; the pose task only).
    moment: Vector3<f64>,
    push: Option<(usize, Vector3<f64>, Vector3<f64>)>,
}

impl Loads {
    fn tip(tip: Vector3<f64>) -> Self {
        Self {
            tip,
            moment: Vector3::zeros(),
            push: None,
        }
    }
}

/// The closed loop: every 1 ms the controller ticks on the plant's state with the measured
/// task force `sense(q, loads)` (its `Sensed::f`) and τ̂e = −J_tipᵀ [f; T] − J_pᵀ f_p (load
/// side of (7), the geometric Jacobians), the torque is held, the loads are set and the plant
/// takes one RK4 step. Returns the final state and calls `observe(t, q)` after each step.
fn run_task<const M: usize, C: Controller<7, M>>(
    ctrl: &mut C,
    chain: &SpatialChain<7>,
    q0: &V7,
    duration: f64,
    loads: impl Fn(f64) -> Loads,
    sense: impl Fn(&V7, &Loads) -> SVector<f64, M>,
    mut observe: impl FnMut(f64, &V7),
) -> (V7, V7) {
    let mut plant = SpatialAnalyticPlant::new(chain.clone(), q0, &V7::zeros(), DT);
    ctrl.start(&plant.q(), &plant.qd()).expect("start");
    let steps = (duration / DT).round() as usize;
    for k in 0..steps {
        let t = k as f64 * DT;
        let l = loads(t);
        let (q, qd) = (plant.q(), plant.qd());
        let j6 = chain.tip_jacobian(&q);
        let wrench = SVector::<f64, 6>::new(
            l.tip.x, l.tip.y, l.tip.z, l.moment.x, l.moment.y, l.moment.z,
        );
        let mut tau_e = -(j6.transpose() * wrench);
        let mut set = vec![SpatialLoad {
            at: SpatialPoint::Tip,
            force: l.tip,
            torque: l.moment,
        }];
        if let Some((link, point, force)) = l.push {
            let jp = chain.point_jacobian(link, &point, &q).expect("link");
            tau_e -= jp.fixed_rows::<3>(0).transpose() * force;
            set.push(SpatialLoad {
                at: SpatialPoint::Link { link, point },
                force,
                torque: Vector3::zeros(),
            });
        }
        let sensed = Sensed {
            t,
            dt: DT,
            q,
            qd,
            f: sense(&q, &l),
            tau_e,
        };
        let tau = ctrl
            .tick(&sensed)
            .unwrap_or_else(|e| panic!("tick at t = {t}: {e}"));
        plant.set_torque(&tau);
        plant.set_loads(&set).expect("loads");
        plant.step().expect("step");
        observe(t + DT, &plant.q());
    }
    (plant.q(), plant.qd())
}

/// [`run_task`] for the position task: the measured task force is the tip force.
fn run<C: Controller<7, 3>>(
    ctrl: &mut C,
    chain: &SpatialChain<7>,
    q0: &V7,
    duration: f64,
    loads: impl Fn(f64) -> Loads,
    observe: impl FnMut(f64, &V7),
) -> (V7, V7) {
    run_task(ctrl, chain, q0, duration, loads, |_, l| l.tip, observe)
}

/// Runs `ctrl` for 4 s under the ramped constant tip force and returns the relative settling
/// error |x − (x0 + Gd⁻¹ f)| / |Gd⁻¹ f| at the end and the tip speed there.
fn settle<C: Controller<7, 3>>(name: &str, ctrl: &mut C, chain: &SpatialChain<7>) -> f64 {
    let q0 = q_ready();
    let x0 = ArmModel::<7, 3>::task_position(chain, &q0);
    let f = Vector3::from(F_TIP);
    let (q, qd) = run(
        ctrl,
        chain,
        &q0,
        4.0,
        |t| Loads::tip(f * ramp(t)),
        |_, _| {},
    );
    let predicted = target()
        .factorise()
        .expect("valid")
        .steady_state_displacement(&f);
    let x = ArmModel::<7, 3>::task_position(chain, &q);
    let rel = (x - x0 - predicted).norm() / predicted.norm();
    let speed = (ArmModel::<7, 3>::task_jacobian(chain, &q) * qd).norm();
    println!(
        "{name:>16}: |x − (x0 + Gd⁻¹ f)| / |Gd⁻¹ f| = {rel:.2e} (|Gd⁻¹ f| = {:.4} m), \
         |ẋ| = {speed:.1e} m/s, |q − q0| = {:.3} rad after 4 s",
        predicted.norm(),
        (q - q0).amax()
    );
    rel
}

/// The prediction of each law's statics is exact with the exact model (at rest: the paper's
/// z = 0 and ξ = −Ψ⁻¹ Kf f give Υ γ = Ψ⁻¹ Kf f, i.e. Gd γ = f; osc-impedance's closed loop is
/// the target itself; jt-impedance's J#ᵀ projection of its statics gives Gd γ = f exactly,
/// since J#ᵀ Nᵀ = 0; computed-torque tracks x_imp, which settles there). What remains after
/// 4 s is the slowest transient: the target's ψ = 7.08 1/s gives e^{−7.08·3.9} ≈ 1e-12, the
/// posture PD (ω ≈ 10 rad/s, ζ ≈ 1) couples into the tip only through the held torque's O(dt)
/// lag; measured 7.6e-13 to 4.3e-12 (printed). Bound 1e-6 relative (required); a model
/// error shows up far above it (e.g. an unmeasured 1 % of f gives 1e-2 for jt-impedance).
#[test]
fn each_impedance_law_settles_at_x0_plus_gd_inverse_f_on_panda7() {
    let chain = crate::panda().2;
    let q0 = q_ready();
    let t = chain.terms(&q0, &V7::zeros());
    let task = TaskSpace::from_terms(&t, &q0, &V7::zeros(), &Default::default()).expect("regular");
    println!(
        "panda7 at ready: eig Λ = {:?} kg",
        task.mx.symmetric_eigenvalues().as_slice()
    );
    let settings = task_settings(&chain, &q0);
    let mut results = Vec::new();
    let mut paper: SpatialPositionLaw7 = ImpedanceController::with_settings(
        chain.clone(),
        paper_settings(&chain, &q0),
        &q0,
        &V7::zeros(),
    )
    .expect("regular start");
    results.push(("paper", settle("paper", &mut paper, &chain)));
    let mut osc = OscImpedance::new(chain.clone(), &settings).expect("valid");
    results.push(("osc-impedance", settle("osc-impedance", &mut osc, &chain)));
    let mut jt = JtImpedance::new(chain.clone(), &settings).expect("valid");
    results.push(("jt-impedance", settle("jt-impedance", &mut jt, &chain)));
    let mut ct = ComputedTorque::new(chain.clone(), &settings, 400.0, 40.0).expect("valid");
    results.push((
        "computed-torque",
        settle("computed-torque", &mut ct, &chain),
    ));
    for (name, rel) in results {
        assert!(rel < 1e-6, "{name}: relative settling error {rel:.3e}");
    }
}

/// The elbow push: 20 N on the elbow (the origin of link 4's frame, joint 4) from 0.2 s to
/// 3.2 s, ramped; no tip force, so the ξ-filter sees nothing while τ̂e carries the push.
/// Predictions of (21)–(27) with exact measurement: z ≡ 0 and ξ ≡ 0, so γ ≡ 0 in continuous
/// time (the tip holds x0); at rest under the push, (27) leaves `Lᵀ (Kq q̃ − J_pᵀ f) = 0`
/// (`−Lᵀ τe = Lᵀ J_pᵀ f`); after the release q returns to q*.
#[test]
fn elbow_push_moves_the_null_space_and_the_tip_holds_on_panda7() {
    let chain = crate::panda().2;
    let q0 = q_ready();
    let settings = paper_settings(&chain, &q0);
    let kq = settings.kq;
    let mut ctrl: SpatialPositionLaw7 =
        ImpedanceController::with_settings(chain.clone(), settings, &q0, &V7::zeros())
            .expect("regular start");
    let x0 = ctrl.x0();
    let (link, point) = (3usize, Vector3::zeros());
    let push = Vector3::new(0.0, 20.0, 0.0);
    let on = |t: f64| {
        if (0.2..3.2).contains(&t) {
            ((t - 0.2) / RAMP).min(1.0)
        } else {
            0.0
        }
    };
    let mut max_tip: f64 = 0.0;
    let mut max_joint: f64 = 0.0;
    let mut q_push = V7::zeros();
    let (q_end, _) = run(
        &mut ctrl,
        &chain,
        &q0,
        6.0,
        |t| Loads {
            push: Some((link, point, push * on(t))),
            ..Loads::tip(Vector3::zeros())
        },
        |t, q| {
            max_tip = max_tip.max((ArmModel::<7, 3>::task_position(&chain, q) - x0).norm());
            max_joint = max_joint.max((q - q0).amax());
            if (t - 3.15).abs() < 0.5 * DT {
                q_push = *q;
            }
        },
    );
    // The equilibrium of (27) under the push, at t = 3.15 s, 2.85 s after it is fully on. The
    // slowest null-space mode decays at ≈ 7.5 1/s (measured: the residual was 8.5e-7 of the
    // scale 1.85 s after the onset), so ~e^{−21} ≈ 1e-9 of it is left.
    let t = chain.terms(&q_push, &V7::zeros());
    let task = TaskSpace::from_terms(&t, &q_push, &V7::zeros(), &Default::default()).expect("ok");
    let null = NullSpace::<7, 4>::from_terms(
        &t,
        &q_push,
        &V7::zeros(),
        &task.j_sharp,
        &Default::default(),
        ctrl.jm_columns(),
    )
    .expect("ok");
    let jp = chain.point_jacobian(link, &point, &q_push).expect("link");
    let push_torque = jp.fixed_rows::<3>(0).transpose() * push;
    let residual = null.l.transpose() * (kq * (q_push - q0) - push_torque);
    let scale = (null.l.transpose() * push_torque).norm();
    let returned = (q_end - q0).amax();
    println!(
        "elbow push 20 N: max |q − q*| {max_joint:.4} rad, max |x − x0| {max_tip:.2e} m, \
         |Lᵀ(Kq q̃ − J_pᵀ f)| = {:.2e} of |Lᵀ J_pᵀ f| = {scale:.3} N m, |q − q*| {returned:.1e} rad \
         2.8 s after the release",
        residual.norm()
    );
    // The arm yields: the push's null-space torque (printed) over Kq moves the joints by
    // centiradians.
    assert!(max_joint > 1e-2, "{max_joint}");
    // The tip holds: exactly in continuous time; the 1 ms hold lags the push's ramp by O(dt)
    // in z, and (23) removes it at Kp_ctrl / Mx ≈ 23–64 1/s (eig Λ 1.6–4.3 kg). Measured
    // 8.7e-8 m; bound 1e-6 m, while the push moves the joints by ~0.07 rad (~7 cm at the
    // elbow): a fed-through push (the paper's literal fe) would move the tip by centimetres.
    assert!(max_tip < 1e-6, "{max_tip}");
    // (27) at rest: what is left is the decay of the slowest null mode (~1e-9 relative, see
    // above) and round-off; bound 1e-7 of the push's null-space torque.
    assert!(residual.norm() < 1e-7 * scale, "{residual}");
    // Back to q*: 2.8 s after the release the null-space modes are at ~e^{−28}.
    assert!(returned < 1e-6, "{returned}");
}

/// The default Jm on panda7 for the 3-D position task: not columns 1–3 (joints 1–3 meet at
/// the shoulder, so their columns span only a plane at the tip: |det| ~ 1e-17, round-off of
/// the ~0.5 m lever arms), but a well-conditioned set, and J L = 0 with it. Forcing columns
/// 1–3 is refused at construction, naming the columns, |det Jm| and the best choice.
#[test]
fn the_default_jm_is_regular_on_panda7_and_a_singular_choice_is_named() {
    let chain = crate::panda().2;
    let q0 = q_ready();
    let t = chain.terms(&q0, &V7::zeros());
    let j = t.jacobian;
    let (best, cond, det) = JmColumns::<7, 3>::best_conditioned(&j);
    let leading = JmColumns::<7, 3>::leading();
    let det123 = leading.jm(&j).determinant();
    println!(
        "panda7 at ready: best Jm columns {} (cond {cond:.2}, |det| {:.4}); columns 1-3 |det| {:.1e}",
        best.label(),
        det.abs(),
        det123.abs()
    );
    assert_ne!(best.columns(), [0, 1, 2]);
    // A regular block by a wide margin over the default min_abs_det_jm = 1e-6.
    assert!(det.abs() > 1e-3, "{det}");
    // Columns 1–3 are singular to round-off of entries ~0.5 m: |det| ≲ 1e-15.
    assert!(det123.abs() < 1e-12, "{det123}");
    let ctrl: SpatialPositionLaw7 = ImpedanceController::with_settings(
        chain.clone(),
        paper_settings(&chain, &q0),
        &q0,
        &V7::zeros(),
    )
    .expect("the default selection is regular");
    assert_eq!(ctrl.jm_columns(), &best);
    let task = TaskSpace::from_terms(&t, &q0, &V7::zeros(), &Default::default()).expect("ok");
    let null = NullSpace::<7, 4>::from_terms(
        &t,
        &q0,
        &V7::zeros(),
        &task.j_sharp,
        &Default::default(),
        &best,
    )
    .expect("ok");
    // J L = 0 and L# L = I to round-off of O(1) products (~1e-15); cond(Jm) is printed.
    assert!((j * null.l).amax() < 1e-12);
    assert!((null.l_sharp * null.l - SMatrix::<f64, 4, 4>::identity()).amax() < 1e-12);

    let mut forced = paper_settings(&chain, &q0);
    forced.jm_columns = JmChoice::Columns(JmColumns::new([0, 1, 2]).expect("valid columns"));
    let err = ImpedanceController::with_settings(chain.clone(), forced, &q0, &V7::zeros())
        .expect_err("columns 1-3 are singular");
    let msg = err.to_string();
    println!("{msg}");
    assert!(matches!(err, ControlError::JmSingularAtStart(_)), "{err:?}");
    assert!(msg.contains("Jm = columns (1, 2, 3)"), "{msg}");
    assert!(
        msg.contains("|det Jm| = ") && msg.contains("min_abs_det_jm = 1e-6"),
        "{msg}"
    );
    assert!(
        msg.contains(&format!(
            "best-conditioned choice there is columns {}",
            best.label()
        )),
        "{msg}"
    );
    // Bad column lists are named.
    let e = JmColumns::<7, 3>::new([0, 1, 7]).expect_err("out of range");
    assert!(
        e.to_string()
            .starts_with("jm_columns: column 7 (0-based) is out of range"),
        "{e}"
    );
    let e = JmColumns::<7, 3>::new([0, 1, 1]).expect_err("repeated");
    assert!(e.to_string().contains("named twice"), "{e}");
    // Sizes that do not add up are refused.
    let e = ImpedanceController::<7, 3, 3, SpatialChain<7>>::with_settings(
        chain,
        PaperSettings::section_iv(SVector::zeros(), 1.0),
        &q0,
        &V7::zeros(),
    )
    .expect_err("R = 3 for N = 7, m = 3");
    assert!(
        matches!(e, ControlError::TaskDimensions { n: 7, m: 3, r: 3 }),
        "{e:?}"
    );
}

/// The pose task target: translation as [`target`], rotation Md = 0.02 kg m², Cd = 2.4 N m s/rad,
/// Gd = 16 N m/rad (the same kd = 120, kp = 800 1/s², so the same roots υ, ψ on every axis).
fn pose_target() -> ImpedanceTarget<6> {
    ImpedanceTarget::from_diagonals(
        [0.5, 0.5, 0.5, 0.02, 0.02, 0.02],
        [60.0, 60.0, 60.0, 2.4, 2.4, 2.4],
        [400.0, 400.0, 400.0, 16.0, 16.0, 16.0],
    )
}

/// The 6-D pose task (m = 6, R = 1) on panda7: under a constant tip wrench (force F, moment T)
/// each impedance law settles where its statics say, `Gd γ = f` with the task force
/// `f = [F; J_l(φ)ᵀ T]` evaluated at the final state (the rotational part depends on φ, so the
/// prediction is implicit; [`PoseTask::task_wrench`]). Tolerance as in the position test: the
/// slowest transient ψ = 7.08 1/s is gone after 4 s (measured 7.9e-13 to 1.5e-10, printed;
/// jt-impedance see below); bound 1e-6 of |f|. Jm of the paper's law is the best-conditioned
/// six of the seven columns at q0 (printed).
#[test]
fn each_impedance_law_holds_a_6d_pose_task_on_panda7() {
    let chain = crate::panda().2;
    let q0 = q_ready();
    let task = PoseTask::at(chain.clone(), &q0);
    let x0 = task.task_position(&q0);
    let (kn, dn) = posture_gains(&chain, &q0);
    let mut settings = TaskLawSettings::new(pose_target(), x0, q0);
    settings.kn = gain_of(&kn);
    settings.dn = gain_of(&dn);
    // The paper's law: Kp_ctrl 100 N s/m on translation and 1 N m s/rad on rotation (Mx's
    // rotational block is ~1e-2 kg m²: z decays at Kp_ctrl / Mx ≈ 10–100 1/s on every axis),
    // Kv = 20 Mv(q0) (R = 1), Jm the best-conditioned 6 of the 7 columns.
    let mut paper = PaperSettings::<7, 1, 6>::section_iv(x0, 1.0);
    paper.target = pose_target();
    paper.kp_ctrl =
        SMatrix::<f64, 6, 6>::from_diagonal(&SVector::from([100.0, 100.0, 100.0, 1.0, 1.0, 1.0]));
    paper.kq = kn;
    let t = task.terms(&q0, &V7::zeros());
    let ts = TaskSpace::from_terms(&t, &q0, &V7::zeros(), &paper.policy).expect("regular");
    let (cols, cond, det) = JmColumns::best_conditioned(&t.jacobian);
    let first6 = JmColumns::<7, 6>::leading().jm(&t.jacobian).determinant();
    println!(
        "pose task at ready: Jm columns {} (cond {cond:.1}, |det| {:.2e}); first six |det| {:.1e}",
        cols.label(),
        det.abs(),
        first6.abs()
    );
    let null =
        NullSpace::<7, 1>::from_terms(&t, &q0, &V7::zeros(), &ts.j_sharp, &paper.policy, &cols)
            .expect("regular");
    paper.kv = null.mv * 20.0;
    let (force, moment) = (Vector3::from(F_TIP), Vector3::new(0.5, -0.3, 0.4));
    let settle6 = |name: &str, ctrl: &mut dyn FnMut() -> (V7, V7)| {
        let (q, qd) = ctrl();
        let x = task.task_position(&q);
        let f = task.task_wrench(&q, &force, &moment);
        let gd = pose_target().gd;
        let residual = (gd * (x - x0) - f).norm() / f.norm();
        let speed = (task.task_jacobian(&q) * qd).norm();
        println!(
            "{name:>16} (pose): |Gd γ − f| / |f| = {residual:.2e}, |γ| = {:.4}, |ẋ| = {speed:.1e}",
            (x - x0).norm()
        );
        residual
    };
    let loads = |t: f64| Loads {
        moment: moment * ramp(t),
        ..Loads::tip(force * ramp(t))
    };
    let sense = |q: &V7, l: &Loads| task.task_wrench(q, &l.tip, &l.moment);
    let mut results = Vec::new();
    let mut c: ImpedanceController<7, 1, 6, PoseTask<7>> =
        ImpedanceController::with_settings(task.clone(), paper, &q0, &V7::zeros())
            .expect("regular start");
    results.push((
        "paper",
        settle6("paper", &mut || {
            run_task(&mut c, &chain, &q0, 4.0, loads, sense, |_, _| {})
        }),
    ));
    let mut osc = OscImpedance::new(task.clone(), &settings).expect("valid");
    results.push((
        "osc-impedance",
        settle6("osc-impedance", &mut || {
            run_task(&mut osc, &chain, &q0, 4.0, loads, sense, |_, _| {})
        }),
    ));
    // jt-impedance keeps the arm's own Λ (its translation and rotation blocks coupled), so
    // its closed loop Λ γ̈ + Cd γ̇ + Gd γ = 0 has a slower mode: measured residual 8.8e-5 after
    // 4 s and 1.6e-12 after 12 s (≈ 2.2 1/s; tripling Dn changes nothing, so it is not the
    // posture PD). It runs 12 s.
    let mut jt = JtImpedance::new(task.clone(), &settings).expect("valid");
    results.push((
        "jt-impedance",
        settle6("jt-impedance", &mut || {
            run_task(&mut jt, &chain, &q0, 12.0, loads, sense, |_, _| {})
        }),
    ));
    let mut ct = ComputedTorque::new(task.clone(), &settings, 400.0, 40.0).expect("valid");
    results.push((
        "computed-torque",
        settle6("computed-torque", &mut || {
            run_task(&mut ct, &chain, &q0, 4.0, loads, sense, |_, _| {})
        }),
    ));
    for (name, r) in results {
        assert!(r < 1e-6, "{name}: {r:.3e}");
    }
}

/// The null-space law (25) is covariant under a change of basis L → L T (docs/equations.md
/// §10.2): `Mv' ϑ̇' + Cv' ϑ' = Tᵀ (Mv ϑ̇ + Cv ϑ)` for `ϑ' = T⁻¹ ϑ`, and `L#ᵀ Lᵀ = Nᵀ` does
/// not depend on the basis, so with Kv → 0 (the only term written in ϑ coordinates) the
/// torque must not depend on which columns form Jm. Checked at moving states on panda7 for
/// three selections: any slip in the row permutation of L, in L̇ or in Cv breaks it.
/// Kv = 1e-12 I contributes ~1e-12 |ϑ| N m; measured agreement in the print (round-off of
/// |τ| ~ 50 N m through Jm⁻¹ with cond ≤ ~10: ~1e-12 relative); bound 1e-9 relative.
#[test]
fn the_paper_torque_does_not_depend_on_the_jm_columns_when_kv_vanishes() {
    let chain = crate::panda().2;
    let q0 = q_ready();
    let mut worst: f64 = 0.0;
    let build = |cols: [usize; 3]| {
        let mut s = paper_settings(&chain, &q0);
        s.kv = SMatrix::<f64, 4, 4>::identity() * 1e-12;
        s.jm_columns = JmChoice::Columns(JmColumns::new(cols).expect("valid"));
        let c: SpatialPositionLaw7 =
            ImpedanceController::with_settings(chain.clone(), s, &q0, &V7::zeros())
                .expect("regular");
        c
    };
    let laws = [build([0, 1, 3]), build([1, 2, 3]), build([0, 3, 5])];
    for k in 0..20 {
        let a = k as f64;
        let q = q0 + V7::from_fn(|i, _| 0.2 * (0.7 * a + 1.3 * i as f64).sin());
        let qd = V7::from_fn(|i, _| 0.8 * (1.1 * a - 0.9 * i as f64).cos());
        let f = Vector3::new(3.0, -1.0, 2.0);
        let tau_e = -(ArmModel::<7, 3>::task_jacobian(&chain, &q).transpose() * f);
        let taus: Vec<V7> = laws
            .iter()
            .map(|c| c.evaluate(&q, &qd, &f, &tau_e, DT).expect("regular").tau)
            .collect();
        for t in &taus[1..] {
            worst = worst.max((t - taus[0]).amax() / taus[0].amax());
        }
    }
    println!("τ with Jm columns (1,2,4) vs (2,3,4) and (1,4,6), Kv → 0: {worst:.1e} relative");
    assert!(worst < 1e-9, "{worst}");
    // The check can fail: with Kv = 10 I, written in each basis' own ϑ, the torques differ.
    let with_kv = |cols: [usize; 3]| {
        let mut s = paper_settings(&chain, &q0);
        s.kv = SMatrix::<f64, 4, 4>::identity() * 10.0;
        s.jm_columns = JmChoice::Columns(JmColumns::new(cols).expect("valid"));
        let c: SpatialPositionLaw7 =
            ImpedanceController::with_settings(chain.clone(), s, &q0, &V7::zeros())
                .expect("regular");
        c
    };
    let qd = V7::from_fn(|i, _| 0.5 - 0.1 * i as f64);
    let (a, b) = (with_kv([0, 1, 3]), with_kv([1, 2, 3]));
    let f = Vector3::zeros();
    let ta = a
        .evaluate(&q0, &qd, &f, &V7::zeros(), DT)
        .expect("regular")
        .tau;
    let tb = b
        .evaluate(&q0, &qd, &f, &V7::zeros(), DT)
        .expect("regular")
        .tau;
    let d = (ta - tb).amax() / ta.amax();
    println!("the same with Kv = 10 I: {d:.1e} relative");
    assert!(d > 1e-6, "{d}");
}

/// A law with a 3-D or 6-D task declares its task-space channels with the task's width (the
/// planar pair channels hold two values only): the spatial laws' channels lay out without
/// error, z and τx with m columns.
#[test]
fn the_m_dimensional_laws_declare_channels_of_the_task_width() {
    use cosim::record::Declare;
    let chain = crate::panda().2;
    let q0 = q_ready();
    let mut paper: SpatialPositionLaw7 = ImpedanceController::with_settings(
        chain.clone(),
        paper_settings(&chain, &q0),
        &q0,
        &V7::zeros(),
    )
    .expect("regular start");
    Controller::start(&mut paper, &q0, &V7::zeros()).expect("start");
    let mut d = Declare::new();
    paper.record(&mut d);
    let layout = d.finish().expect("the paper law's channels lay out");
    let names = layout.column_names();
    println!("paper (m = 3) columns: {names:?}");
    for c in ["z1", "z3", "xi3", "taux3", "theta4", "det_jm"] {
        assert!(names.iter().any(|n| n == c), "{c} missing from {names:?}");
    }
    let task = PoseTask::at(chain.clone(), &q0);
    let settings = TaskLawSettings::new(pose_target(), task.task_position(&q0), q0);
    let mut osc = OscImpedance::new(task, &settings).expect("valid");
    Controller::start(&mut osc, &q0, &V7::zeros()).expect("start");
    let mut d = Declare::new();
    osc.record(&mut d);
    let names = d.finish().expect("osc's channels lay out").column_names();
    assert!(names.iter().any(|n| n == "taux6"), "{names:?}");
}
