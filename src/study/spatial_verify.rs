//! `verify` for spatial arms: the analytic [`SpatialChain`] read out of an MJCF arm
//! ([`crate::mjcf::spatial`]) against MuJoCo's own numbers at random states within the joint
//! ranges (M, C q̇ + g, g, site pose, 6 × N Jacobian, classical J̇ q̇, inverse and forward
//! dynamics), its own identities (Ṁ − 2C skew by central differences of M), and 2 s open-loop
//! trajectories per integrator (MuJoCo's three) against the analytic step of the same scheme.
//!
//! Torques reach MuJoCo through `qfrc_applied` with its actuation disabled in memory: the checks
//! are about the arm, and a position servo at ctrl = 0 would pull every joint toward 0.
//!
//! The library entry point for `cosim verify --spatial`. Rows are the planar verify's [`Check`]s, tolerances relative to max(|MuJoCo|, 1).

use std::path::Path;

use nalgebra::{Matrix3, SMatrix, SVector, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::verify::Check;
use crate::mj::{Data, Integrator, MjError, Model, ObjKind};
use crate::mjcf::{OffChain, SpatialArm, SpatialMjcfError, Unmodelled, analytic_scheme};
use crate::model::State;
use crate::model::spatial::{SpatialChain, step};

/// Per-state tolerance, relative: measured ≤ 8e-15 on the shipped arms (tests/spatial/chain.rs);
/// two double-precision codes differ by summation order only.
const ROUNDOFF_TOL: f64 = 1e-12;
/// Ṁ − 2C skew by central differences at h = 1e-6: truncation ~1e-12 and round-off ~ε|M|/h ≈
/// 2e-10 relative; measured ≤ 1.3e-9; a wrong Coriolis matrix is off by ~1e-1.
const FD_TOL: f64 = 1e-7;
/// Open-loop trajectories, relative to max(|q|, 1): measured ≤ 2.7e-11 rad over 2 s (panda7
/// from its "ready" keyframe; ≤ 5e-13 on the other arms), round-off amplified by the light
/// wrist; a parameter off in its 9th digit moves q by more.
const TRAJECTORY_TOL: f64 = 1e-9;

/// Options of a spatial verify.
#[derive(Debug, Clone)]
pub struct SpatialVerifyOptions {
    /// Number of random states.
    pub states: usize,
    /// PRNG seed of the random states.
    pub seed: u64,
    /// End-effector site.
    pub tip_site: String,
    /// The fixed body the arm starts from (the world if `None`).
    pub base_body: Option<String>,
    /// Duration of each open-loop trajectory (s).
    pub duration: f64,
}

impl Default for SpatialVerifyOptions {
    fn default() -> Self {
        SpatialVerifyOptions {
            states: 100,
            seed: 1,
            tip_site: "tip".to_string(),
            base_body: None,
            duration: 2.0,
        }
    }
}

/// Why a spatial verify could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SpatialVerifyError {
    /// MuJoCo refused the model or a wrapper call failed.
    #[error(transparent)]
    Mj(#[from] MjError),
    /// The model's arm is not a serial chain of hinges.
    #[error(transparent)]
    Arm(#[from] SpatialMjcfError),
    /// The arm has more joints than the compiled chain sizes.
    #[error("{model}: the arm has {n} hinges; spatial verify handles 1 to 7")]
    Size {
        /// Model file.
        model: String,
        /// Hinges on the arm.
        n: usize,
    },
    /// A state vector (`--q`, `--qd`) does not have one value per hinge.
    #[error(
        "{field}: expected {expected} comma-separated values (one per hinge of the arm in {model}: {joints}), got {got}"
    )]
    StateLength {
        /// The field (`--q`, `--qd`).
        field: &'static str,
        /// Model file.
        model: String,
        /// Hinges on the arm.
        expected: usize,
        /// The hinges' names, base to tip.
        joints: String,
        /// Values given.
        got: usize,
    },
    /// The controller's model cannot be used, or `strict` refuses what it does not know.
    #[error(transparent)]
    ControllerModel(#[from] crate::scenario::spatial_model::SpatialModelError),
    /// An input or a computed quantity is not finite.
    #[error("inspect: {what} is not finite")]
    NotFinite {
        /// What, and where.
        what: String,
    },
}

/// The result of a spatial verify.
#[derive(Debug, Clone, Serialize)]
pub struct SpatialVerifyReport {
    /// Model file.
    pub model: String,
    /// MuJoCo library version.
    pub mujoco_version: String,
    /// The arm's hinges, base to tip.
    pub joints: Vec<String>,
    /// Integrator the model selects.
    pub integrator: &'static str,
    /// Time step (s) of the open-loop comparisons.
    pub timestep: f64,
    /// Number of random states.
    pub states: usize,
    /// PRNG seed.
    pub seed: u64,
    /// Every comparison.
    pub checks: Vec<Check>,
    /// Bodies and joints MuJoCo simulates that the arm's model does not include.
    pub off_chain: Vec<OffChain>,
    /// Joint properties MuJoCo simulates that the analytic chain lacks.
    pub unmodelled: Vec<Unmodelled>,
    /// All checks passed.
    pub pass: bool,
}

#[derive(Default, Clone, Copy)]
struct Acc {
    max_abs: f64,
    max_mag: f64,
}

impl Acc {
    fn add(&mut self, got: &[f64], want: &[f64]) {
        for (g, w) in got.iter().zip(want) {
            let d = (g - w).abs();
            if d.is_nan() || d > self.max_abs {
                self.max_abs = d;
            }
            self.max_mag = self.max_mag.max(w.abs());
        }
    }
    fn check(&self, quantity: &str, tolerance: f64, unit: &'static str) -> Check {
        let tolerance = tolerance * self.max_mag.max(1.0);
        Check {
            quantity: quantity.to_string(),
            max_abs: self.max_abs,
            max_rel: self.max_abs / self.max_mag.max(1.0),
            tolerance,
            unit,
            pass: self.max_abs <= tolerance && self.max_abs.is_finite(),
            note: None,
        }
    }
}

/// Verifies the arm of the MJCF file at `path`; see the module docs.
///
/// # Errors
/// A model MuJoCo refuses, an arm that is not a serial chain of hinges, more than 7 hinges.
pub fn verify_spatial(
    path: &Path,
    opts: &SpatialVerifyOptions,
) -> Result<SpatialVerifyReport, SpatialVerifyError> {
    let mut model = Model::from_xml(path)?;
    // Every check drives the arm through qfrc_applied; MuJoCo's actuators are the controller's
    // side, not the arm's dynamics. A motor at ctrl = 0 applies nothing anyway, but a position
    // servo (MuJoCo Menagerie's arms) at ctrl = 0 pulls every joint toward 0.
    model.set_enabled("actuation", false);
    let shown = path.display().to_string();
    let arm =
        crate::mjcf::spatial_from_mjcf(&model, &shown, &opts.tip_site, opts.base_body.as_deref())?;
    let n = arm.params.n();
    let checks = crate::with_spatial_size!(n, N => checks::<N>(&mut model, &arm, &shown, opts),
        _ => Err(SpatialVerifyError::Size { model: shown.clone(), n }))?;
    Ok(SpatialVerifyReport {
        model: shown,
        mujoco_version: crate::mj::version_string(),
        joints: arm.joints.clone(),
        integrator: model.integrator().label(),
        timestep: model.timestep(),
        states: opts.states,
        seed: opts.seed,
        pass: checks.iter().all(|c| c.pass),
        checks,
        off_chain: arm.off_chain,
        unmodelled: arm.unmodelled,
    })
}

fn set_state<const N: usize>(d: &mut Data<'_>, arm: &SpatialArm, q: &[f64], qd: &[f64]) {
    for l in 0..N {
        d.qpos_mut()[arm.qpos[l]] = q[l];
        d.qvel_mut()[arm.dofs[l]] = qd[l];
    }
}

fn checks<const N: usize>(
    model: &mut Model,
    arm: &SpatialArm,
    shown: &str,
    opts: &SpatialVerifyOptions,
) -> Result<Vec<Check>, SpatialVerifyError> {
    let chain = SpatialChain::<N>::new(&arm.params).map_err(|e| SpatialMjcfError::Params {
        source_name: shown.to_owned(),
        message: e.to_string(),
    })?;
    let mut checks = state_checks::<N>(model, arm, &chain, opts)?;
    let own = model.integrator();
    let mut order = vec![own];
    order.extend(
        [Integrator::Rk4, Integrator::Euler, Integrator::Implicit]
            .into_iter()
            .filter(|&i| i != own),
    );
    for i in order {
        model.set_integrator(i);
        checks.push(open_loop::<N>(model, arm, &chain, i, opts.duration)?);
    }
    model.set_integrator(own);
    Ok(checks)
}

/// The per-state comparisons and the skew identity.
fn state_checks<const N: usize>(
    model: &Model,
    arm: &SpatialArm,
    chain: &SpatialChain<N>,
    opts: &SpatialVerifyOptions,
) -> Result<Vec<Check>, SpatialVerifyError> {
    let mut d = Data::new(model)?;
    let nv = model.nv();
    let (mut mm, mut jp, mut jr) = (vec![0.0; nv * nv], vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
    let grav = model.gravity();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let pi = std::f64::consts::PI;
    let site = arm.tip_site;
    let mut acc = [Acc::default(); 10];
    let mut constrained = 0;
    for _ in 0..opts.states {
        // Inside each limited range by 1 % of its width, so no limit constraint is active;
        // (−π, π) for unlimited joints.
        let q = SVector::<f64, N>::from_fn(|l, _| match arm.ranges[l] {
            Some([lo, hi]) => rng.random_range(lo + 0.01 * (hi - lo)..hi - 0.01 * (hi - lo)),
            None => rng.random_range(-pi..pi),
        });
        let qd = SVector::<f64, N>::from_fn(|_, _| rng.random_range(-2.0..2.0));
        let qdd = SVector::<f64, N>::from_fn(|_, _| rng.random_range(-5.0..5.0));
        let tau = SVector::<f64, N>::from_fn(|_, _| rng.random_range(-10.0..10.0));
        let dy = chain.dynamics(&q, &qd);
        let dofv = |v: &[f64]| SVector::<f64, N>::from_fn(|l, _| v[arm.dofs[l]]);

        d.reset();
        set_state::<N>(&mut d, arm, q.as_slice(), &[0.0; N]);
        d.forward()?;
        acc[2].add(dy.gravity.as_slice(), dofv(d.qfrc_bias()).as_slice());
        set_state::<N>(&mut d, arm, q.as_slice(), qd.as_slice());
        d.forward()?;
        let bias = dy.coriolis * qd + dy.gravity;
        acc[1].add(bias.as_slice(), dofv(d.qfrc_bias()).as_slice());
        d.mass_matrix_into(&mut mm)?;
        let m_mj = SMatrix::<f64, N, N>::from_fn(|r, c| mm[arm.dofs[r] * nv + arm.dofs[c]]);
        acc[0].add(dy.mass_matrix.as_slice(), m_mj.as_slice());
        acc[3].add(dy.tip.position.as_slice(), &d.site_xpos()[site]);
        let x = d.site_xmat()[site];
        let r_mj = Matrix3::new(x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8]);
        acc[4].add(dy.tip.rotation.as_slice(), r_mj.as_slice());
        d.jac_site_full_into(site, &mut jp, &mut jr)?;
        let j_mj = SMatrix::<f64, 6, N>::from_fn(|r, c| {
            let dof = arm.dofs[c];
            if r < 3 {
                jp[r * nv + dof]
            } else {
                jr[(r - 3) * nv + dof]
            }
        });
        acc[5].add(dy.jacobian.as_slice(), j_mj.as_slice());
        // Classical J̇ q̇: the site's acceleration at q̈ = 0; MuJoCo's cacc carries −gravity.
        d.qacc_mut().iter_mut().for_each(|v| *v = 0.0);
        d.rne_post_constraint()?;
        let a = d.object_acceleration(ObjKind::Site, site, false)?;
        let jdqd = Vector6::new(
            a[3] + grav[0],
            a[4] + grav[1],
            a[5] + grav[2],
            a[0],
            a[1],
            a[2],
        );
        acc[6].add(dy.jacobian_dot_qd.as_slice(), jdqd.as_slice());
        for l in 0..N {
            d.qacc_mut()[arm.dofs[l]] = qdd[l];
        }
        d.inverse()?;
        let inv = chain.inverse_dynamics(&q, &qd, &qdd) + dy.damping.component_mul(&qd);
        acc[7].add(inv.as_slice(), dofv(d.qfrc_inverse()).as_slice());
        for l in 0..N {
            d.qfrc_applied_mut()[arm.dofs[l]] = tau[l];
        }
        d.forward()?;
        // MuJoCo's constraint forces on the arm (a contact, a limit, an equality: none is in
        // the analytic chain) or a jointed branch moving (a gripper's fingers) explain a
        // dynamics difference; counted for the rows' note.
        if arm.dofs.iter().any(|&v| d.qfrc_constraint()[v] != 0.0) {
            constrained += 1;
        }
        let qacc = chain
            .forward_dynamics(&q, &qd, &tau)
            .unwrap_or(SVector::from_element(f64::NAN));
        acc[8].add(qacc.as_slice(), dofv(d.qacc()).as_slice());
        d.qfrc_applied_mut().iter_mut().for_each(|v| *v = 0.0);
        // Ṁ − 2C skew, Ṁ by central differences along q̇.
        let h = 1e-6;
        let mdot =
            (chain.mass_matrix(&(q + qd * h)) - chain.mass_matrix(&(q - qd * h))) / (2.0 * h);
        let s = mdot - dy.coriolis * 2.0;
        acc[9].add(
            (s + s.transpose()).as_slice(),
            SMatrix::<f64, N, N>::zeros().as_slice(),
        );
        acc[9].max_mag = acc[9].max_mag.max(mdot.amax());
    }
    let mut inverse = acc[7].check("inverse dynamics vs qfrc_inverse", ROUNDOFF_TOL, "N m");
    let mut forward = acc[8].check("forward dynamics q̈ vs qacc", ROUNDOFF_TOL, "rad/s²");
    let branches = arm.off_chain.iter().any(|o| o.kind == "branch joint");
    for c in [&mut inverse, &mut forward].into_iter().filter(|c| !c.pass) {
        let mut why = Vec::new();
        if constrained > 0 {
            why.push(format!(
                "at {constrained} of {} states MuJoCo's constraint forces (contacts, limits, equalities; not in the analytic chain) act on the arm",
                opts.states
            ));
        }
        if branches {
            why.push(
                "a jointed branch (listed below) moves in MuJoCo and is held in the analytic chain"
                    .to_owned(),
            );
        }
        c.note = (!why.is_empty()).then(|| why.join("; "));
    }
    Ok(vec![
        acc[0].check(
            "mass matrix M(q) (armature included)",
            ROUNDOFF_TOL,
            "kg m²",
        ),
        acc[1].check("C(q,q̇) q̇ + g(q) vs qfrc_bias", ROUNDOFF_TOL, "N m"),
        acc[2].check("gravity g(q)", ROUNDOFF_TOL, "N m"),
        acc[3].check("tip site position", ROUNDOFF_TOL, "m"),
        acc[4].check("tip site rotation", ROUNDOFF_TOL, "1"),
        acc[5].check("6×N tip Jacobian (mj_jacSite)", ROUNDOFF_TOL, "m, 1"),
        acc[6].check("classical J̇ q̇ of the tip", ROUNDOFF_TOL, "m/s², rad/s²"),
        inverse,
        forward,
        acc[9].check("Ṁ − 2C skew (central differences of M)", FD_TOL, "kg m²/s"),
    ])
}

/// One open-loop trajectory with `integrator` (see tests/spatial/chain.rs for the excitation): the
/// torque sequence is the analytic state's gravity torque plus a sinusoid per joint of
/// 0.5 rad/s² at the initial pose, fed to both sides through `qfrc_applied` (so no actuator
/// limit clamps it). The start is the model's first keyframe if it has one (a pose the
/// author chose, e.g. panda7's "ready"), else the middle of each joint's range (0 if
/// unlimited), with ±0.2 rad/s.
fn open_loop<const N: usize>(
    model: &Model,
    arm: &SpatialArm,
    chain: &SpatialChain<N>,
    integrator: Integrator,
    duration: f64,
) -> Result<Check, SpatialVerifyError> {
    let name = format!("open-loop q(t), {duration} s {}", integrator.label());
    let mut d = Data::new(model)?;
    let q0 = SVector::<f64, N>::from_fn(|l, _| match model.key_qpos(0) {
        Some(key) => key[arm.qpos[l]],
        None => arm.ranges[l].map_or(0.0, |[lo, hi]| 0.5 * (lo + hi)),
    });
    let qd0 = SVector::<f64, N>::from_fn(|l, _| 0.2 * (-1.0f64).powi(l as i32));
    set_state::<N>(&mut d, arm, q0.as_slice(), qd0.as_slice());
    let m0 = chain.mass_matrix(&q0).diagonal();
    let dt = model.timestep();
    let scheme = analytic_scheme(integrator);
    let mut s = State { q: q0, qd: qd0 };
    let mut acc = Acc::default();
    let mut note = None;
    let steps = (duration / dt).round() as usize;
    for k in 0..steps {
        let t = k as f64 * dt;
        let g = chain.gravity_torque(&s.q);
        let tau = SVector::<f64, N>::from_fn(|l, _| {
            g[l] + 0.5 * m0[l] * (2.0 * t * (1.0 + l as f64)).sin()
        });
        for l in 0..N {
            d.qfrc_applied_mut()[arm.dofs[l]] = tau[l];
        }
        d.step()?;
        let Some(next) = step(chain, scheme, &s, dt, &tau) else {
            note = Some(format!("the analytic step failed at t = {t} s (M not SPD)"));
            acc.max_abs = f64::NAN;
            break;
        };
        s = next;
        let q_mj = SVector::<f64, N>::from_fn(|l, _| d.qpos()[arm.qpos[l]]);
        acc.add(s.q.as_slice(), q_mj.as_slice());
        if arm.dofs.iter().any(|&v| d.qfrc_constraint()[v] != 0.0) {
            note = Some(format!(
                "stopped at t = {t:.3} s: a joint limit engaged (MuJoCo's constraint force is \
                 not in the analytic chain)"
            ));
            acc.max_abs = f64::NAN;
            break;
        }
    }
    let mut c = acc.check(&name, TRAJECTORY_TOL, "rad");
    c.note = note;
    Ok(c)
}
