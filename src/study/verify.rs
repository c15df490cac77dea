//! `cosim verify` and `cosim inspect`: the analytic model read out of an MJCF chain against
//! MuJoCo's own numbers on random states, plus an open-loop trajectory through MuJoCo and the
//! analytic model with the integrator the model selects (and RK4 as well when it selects
//! another), each side with the same scheme ([`crate::mjcf::analytic_scheme`]).
//!
//! A model file without a body at the tip is checked as the harness runs it: with the zero-mass
//! tip body [`crate::mjcf::load_with_tip_body`] adds, so the tip force takes MuJoCo's
//! `xfrc_applied` path. A model handed to [`verify_model`] directly without one gets the tip
//! force through `mj_applyFT` instead, held over each step on both sides.

use std::path::Path;

use nalgebra::{SVector, Vector2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::mj::{Data, Integrator, MjError, Model, ObjKind};
use crate::mjcf::{
    MjcfChain, MjcfError, TipBodyError, Unmodelled, analytic_scheme, from_mjcf, load_with_tip_body,
};
use crate::model::{ChainParams, PlanarChain, VecN};

mod open_loop;
use open_loop::{Excitation, open_loop};

/// Errors of `verify` / `inspect`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VerifyError {
    /// MuJoCo refused the model or a call.
    #[error(transparent)]
    Mj(#[from] MjError),
    /// The model is not a planar chain.
    // Not named `source`: thiserror would make it the error's source as well, and `{:#}`
    // (anyhow's chain) would then print the reason twice.
    #[error("{path}: {error}")]
    Chain {
        /// Model file.
        path: String,
        /// Why.
        error: MjcfError,
    },
    /// Something about the request is wrong (chain size, state length, actuators).
    #[error("{0}")]
    Invalid(String),
    /// The model has no body at the tip and one could not be added.
    #[error(transparent)]
    TipBody(TipBodyError),
}

impl From<TipBodyError> for VerifyError {
    fn from(e: TipBodyError) -> Self {
        match e {
            TipBodyError::Mj(e) => VerifyError::Mj(e),
            e => VerifyError::TipBody(e),
        }
    }
}

/// Options of `cosim verify`.
#[derive(Debug, Clone)]
pub struct VerifyOptions {
    /// Number of random states.
    pub states: usize,
    /// PRNG seed of the random states.
    pub seed: u64,
    /// End-effector site.
    pub tip_site: String,
    /// Duration of the open-loop trajectory (s).
    pub duration: f64,
    /// A controller parameter file to diff against the MJCF.
    pub controller_params: Option<(String, ChainParams)>,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        VerifyOptions {
            states: 100,
            seed: 1,
            tip_site: "tip".to_string(),
            duration: 2.0,
            controller_params: None,
        }
    }
}

/// One row of the comparison table.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    /// What was compared.
    pub quantity: String,
    /// Largest absolute difference over all states and components.
    pub max_abs: f64,
    /// `max_abs` relative to the largest magnitude of the MuJoCo value.
    pub max_rel: f64,
    /// Pass threshold on `max_abs`.
    pub tolerance: f64,
    /// Unit of `max_abs`.
    pub unit: &'static str,
    /// `max_abs <= tolerance`.
    pub pass: bool,
    /// Why the check could not run, or how its input was sized.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// One row of the parameter diff between a controller parameter file and the MJCF.
#[derive(Debug, Clone, Serialize)]
pub struct ParamDiff {
    /// `link 1`, `joint 2`, ...
    pub item: String,
    /// Parameter name and unit.
    pub parameter: String,
    /// Value in the controller's parameter file.
    pub controller: String,
    /// Value in the MJCF (what MuJoCo simulates).
    pub plant: String,
    /// Whether they differ.
    pub differs: bool,
}

/// The result of `cosim verify`.
#[derive(Debug, Clone, Serialize)]
pub struct VerifyReport {
    /// Model file.
    pub model: String,
    /// MuJoCo library version.
    pub mujoco_version: String,
    /// Integrator the model selects: the one the open-loop comparison checks first.
    pub integrator: &'static str,
    /// Every integrator the open-loop comparison ran, MuJoCo and the analytic model each with
    /// it: the model's, then RK4 if the model selects another.
    pub integrators_checked: Vec<&'static str>,
    /// Body the tip force acts through (`xfrc_applied` at its centre of mass); `None` when
    /// the model has none and the force went through `mj_applyFT` (only for a model handed to
    /// [`verify_model`] directly).
    pub tip_force_body: Option<String>,
    /// Name of the zero-mass body added at the tip in memory, when the file has none.
    pub tip_body_added: Option<String>,
    /// Time step (s) of the open-loop comparison.
    pub timestep: f64,
    /// Number of joints.
    pub joints: usize,
    /// Number of random states.
    pub states: usize,
    /// PRNG seed.
    pub seed: u64,
    /// Every comparison.
    pub checks: Vec<Check>,
    /// Duration of the open-loop trajectory (s).
    pub trajectory_duration: f64,
    /// Joint properties MuJoCo simulates that the analytic model lacks.
    pub unmodelled: Vec<Unmodelled>,
    /// Every plant feature the analytic model lacks (joint limits, stiffness, friction,
    /// equality constraints, tendons, fluid, contacts, actuator limits).
    pub plant_features: Vec<crate::mjcf::Unknown>,
    /// When a check fails: the plant features the analytic model lacks that can make it fail
    /// (clamping by actuator limits, joint limits, fluid drag, contacts, …).
    pub causes: Vec<String>,
    /// Controller parameter file diffed against the MJCF, if any.
    pub controller_model: Option<String>,
    /// The diff, if a controller parameter file was given.
    pub param_diff: Vec<ParamDiff>,
    /// All checks passed.
    pub pass: bool,
}

/// Tolerance of the per-state comparisons, relative to the largest |value| of each quantity
/// (at least 1 in its unit): the round-off target. Double-precision round-off through
/// a few dozen operations is ~1e-15 relative (planar3: 6.5e-16 relative on M, docs/guide.md).
const ROUNDOFF_TOL: f64 = 1e-9;

/// Tolerance of the 2 s open-loop joint-angle gap between MuJoCo and the analytic model with the
/// same integrator (both at the model time step, same zero-order-hold torques and tip force).
/// Both integrate the same ODE with the same scheme and the same stage evaluations, so the gap
/// is round-off amplified by the chaotic dynamics: measured 8.9e-16 rad on planar3 with RK4
/// (`cosim verify`, the model-sized excitation of `open_loop`; 6.7e-16 rad with the earlier
/// fixed 20/k N m), and with the fixed excitation 6.7e-16 rad on an Euler copy, 1.8e-15 rad on an Euler copy with joint
/// damping and 1.2e-15 rad on an implicit copy (tests/plant/plant_paths.rs). 1e-9 rad
/// leaves six orders of magnitude for more chaotic user chains, while any genuine modelling
/// difference (a parameter off in its 9th digit) moves q by more within 2 s. Relative to the
/// largest |q| of the trajectory (at least 1 rad), as every check's tolerance.
const TRAJECTORY_TOL: f64 = 1e-9;

#[derive(Default)]
struct Acc {
    max_abs: f64,
    max_mag: f64,
}

impl Acc {
    fn add(&mut self, got: &[f64], want: &[f64]) {
        for (g, w) in got.iter().zip(want) {
            let d = (g - w).abs();
            // A NaN difference must fail the check, so it is kept rather than skipped by max().
            if d.is_nan() || d > self.max_abs {
                self.max_abs = d;
            }
            self.max_mag = self.max_mag.max(w.abs());
        }
    }
    /// The check with a tolerance relative to the size of the quantity: `tolerance` times
    /// the largest |MuJoCo value| (at least 1 in its unit), so a 2000 rad trajectory is held
    /// to the same relative round-off as a 2 rad one.
    fn check(&self, quantity: &str, tolerance: f64, unit: &'static str) -> Check {
        let tolerance = tolerance * self.max_mag.max(1.0);
        Check {
            quantity: quantity.to_string(),
            max_abs: self.max_abs,
            max_rel: if self.max_mag > 0.0 {
                self.max_abs / self.max_mag
            } else {
                self.max_abs
            },
            tolerance,
            unit,
            pass: self.max_abs <= tolerance && self.max_abs.is_finite(),
            note: None,
        }
    }
}

fn load_chain(path: &Path, tip_site: &str) -> Result<(Model, MjcfChain), VerifyError> {
    // As a run loads it: with a zero-mass body at the tip if the file has none.
    let model = load_with_tip_body(path, tip_site)?.model;
    let chain = from_mjcf(&model, tip_site).map_err(|error| VerifyError::Chain {
        path: path.display().to_string(),
        error,
    })?;
    Ok((model, chain))
}

/// What can explain the failed checks: a check that could not run, by its reason (an
/// unactuated joint); the inverse dynamics, by the plant features that add forces MuJoCo's
/// inverse dynamics includes (everything but the actuators' limits, which it never sees); the
/// open-loop trajectory, by every feature. The per-state kinematic and dynamic terms (M, C q̇,
/// g, x, J, J̇ q̇, Jᵀ f) depend on none of them, so a failure there is the model's geometry or
/// inertia and names no feature.
fn likely_causes(
    checks: &[Check],
    features: &[crate::mjcf::Unknown],
    chain: &MjcfChain,
) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut add = |c: String| {
        if !out.contains(&c) {
            out.push(c);
        }
    };
    for c in checks.iter().filter(|c| !c.pass) {
        let open_loop = c.quantity.starts_with("open-loop");
        if open_loop && c.max_abs.is_nan() {
            if chain.actuator_problems.is_empty() {
                add(c.note.clone().unwrap_or_default());
            } else {
                chain.actuator_problems.iter().for_each(|p| add(p.clone()));
            }
            continue;
        }
        let relevant = |u: &&crate::mjcf::Unknown| {
            open_loop
                || (c.quantity.starts_with("inverse dynamics") && u.feature != "actuator limits")
        };
        features
            .iter()
            .filter(relevant)
            .for_each(|u| add(u.to_string()));
    }
    out
}

/// Writes joint torques `tau` (chain order) into MuJoCo's controls through each joint's motor.
fn write_torques(d: &mut Data<'_>, chain: &MjcfChain, tau: &[f64]) -> Result<(), VerifyError> {
    for (l, t) in tau.iter().enumerate() {
        match &chain.actuators[l] {
            Some(a) if chain.actuator_problems.is_empty() => {
                d.ctrl_mut()[a.id] = t / a.torque_per_ctrl()
            }
            _ => {
                return Err(VerifyError::Invalid(chain.actuator_problems.join("; ")));
            }
        }
    }
    Ok(())
}

fn set_state(d: &mut Data<'_>, chain: &MjcfChain, q: &[f64], qd: &[f64]) {
    let model = d.model();
    for (l, &j) in chain.joint_ids.iter().enumerate() {
        let qa = model.jnt_qposadr()[j] as usize;
        d.qpos_mut()[qa] = q[l];
        d.qvel_mut()[chain.dofs[l]] = qd[l];
    }
}

/// The tip Jacobian in the chain's plane coordinates (rows e1 · J, e2 · J) from MuJoCo's
/// world-frame 3 × nv translational Jacobian.
fn plane_jacobian<const N: usize>(
    jac: &[f64],
    nv: usize,
    chain: &MjcfChain,
) -> nalgebra::SMatrix<f64, 2, N> {
    nalgebra::SMatrix::<f64, 2, N>::from_fn(|r, c| {
        let dof = chain.dofs[c];
        let col = [jac[dof], jac[nv + dof], jac[2 * nv + dof]];
        chain.plane.to_plane(col)[r]
    })
}

fn dof_vec<const N: usize>(v: &[f64], chain: &MjcfChain) -> VecN<N> {
    VecN::<N>::from_fn(|l, _| v[chain.dofs[l]])
}

/// Runs every comparison; see the module docs.
///
/// # Errors
/// A model MuJoCo refuses, a model that is not a planar chain, or a chain size outside 2..=6.
pub fn verify(path: &Path, opts: &VerifyOptions) -> Result<VerifyReport, VerifyError> {
    let loaded = load_with_tip_body(path, &opts.tip_site)?;
    let mut r = verify_model(loaded.model, path, opts)?;
    r.tip_body_added = loaded.added_tip_body;
    Ok(r)
}

/// Most random states `verify` compares (each takes microseconds; a mistyped count would
/// otherwise run for hours).
pub const MAX_STATES: usize = 1_000_000;

/// Most physics steps of the open-loop trajectory (the default 2 s at 1 ms is 2000 steps);
/// a timestep of 0 or 1e-12 s would otherwise spin forever.
pub const MAX_TRAJECTORY_STEPS: f64 = 1e7;

/// [`verify`] on a model already loaded (e.g. from an XML string); `path` names it in reports.
///
/// # Errors
/// As [`verify`].
pub fn verify_model(
    model: Model,
    path: &Path,
    opts: &VerifyOptions,
) -> Result<VerifyReport, VerifyError> {
    if opts.states == 0 {
        return Err(VerifyError::Invalid(
            "--states 0: expected at least 1 random state (with none, the per-state checks \
             would pass without comparing anything)"
                .to_string(),
        ));
    }
    if opts.states > MAX_STATES {
        return Err(VerifyError::Invalid(format!(
            "--states {}: expected at most {MAX_STATES} random states (the default 100 already \
             covers the state space; more only takes longer)",
            opts.states
        )));
    }
    // The open-loop trajectory takes duration / timestep steps: a zero step would never end.
    let dt = model.timestep();
    let steps = opts.duration / dt;
    if !(dt.is_finite() && dt > 0.0 && steps <= MAX_TRAJECTORY_STEPS) {
        return Err(VerifyError::Invalid(format!(
            "{}: timestep {dt} s: expected a finite time step > 0 s giving at most \
             {MAX_TRAJECTORY_STEPS:e} steps over the {} s open-loop trajectory (<option timestep> \
             in the MJCF)",
            path.display(),
            opts.duration
        )));
    }
    let chain = from_mjcf(&model, &opts.tip_site).map_err(|error| VerifyError::Chain {
        path: path.display().to_string(),
        error,
    })?;
    let n = chain.params.n();
    if let Some((name, p)) = &opts.controller_params
        && p.n() != n
    {
        return Err(VerifyError::Invalid(format!(
            "controller model {name} has {} links but the plant {} has {n} joints; expected one \
             link per joint (the controller drives every joint of the plant)",
            p.n(),
            path.display()
        )));
    }
    crate::with_chain_size!(n, N => verify_n::<N>(path, model, chain, opts), _ => Err(VerifyError::Invalid(format!(
        "{}: the chain has {n} joints; verify supports 2 to 6", path.display()))))
}

fn verify_n<const N: usize>(
    path: &Path,
    mut model: Model,
    chain: MjcfChain,
    opts: &VerifyOptions,
) -> Result<VerifyReport, VerifyError> {
    let analytic = PlanarChain::<N>::new(&chain.params)
        .map_err(|e| VerifyError::Invalid(format!("{}: {e}", path.display())))?;
    let model_integrator = model.integrator();
    let nv = model.nv();
    if nv != N {
        return Err(VerifyError::Invalid(format!(
            "{}: the model has {nv} dofs but the chain {N} hinges",
            path.display()
        )));
    }
    let ee_body = crate::mjcf::tip_marker_body(&model, &chain);
    let mut checks = random_state_checks::<N>(&model, &chain, &analytic, ee_body, opts)?;
    // The model's own integrator first (what a run uses), RK4 as well if it selects another.
    let mut integrators = vec![model_integrator];
    if model_integrator != Integrator::Rk4 {
        integrators.push(Integrator::Rk4);
    }
    for &i in &integrators {
        model.set_integrator(i);
        checks.extend(trajectory_checks::<N>(
            &model, &chain, &analytic, ee_body, i, opts,
        ));
    }
    model.set_integrator(model_integrator);
    let (controller_model, param_diff) = match &opts.controller_params {
        Some((name, p)) => (Some(name.clone()), param_diff(p, &chain, &model)),
        None => (None, Vec::new()),
    };
    let pass = checks.iter().all(|c| c.pass);
    let plant_features = crate::mjcf::plant_features(&model, &chain);
    let causes = likely_causes(&checks, &plant_features, &chain);
    Ok(VerifyReport {
        model: path.display().to_string(),
        mujoco_version: crate::mj::version_string(),
        integrator: model_integrator.label(),
        integrators_checked: integrators.iter().map(|i| i.label()).collect(),
        tip_force_body: ee_body.and_then(|b| model.name(ObjKind::Body, b)),
        tip_body_added: None,
        timestep: model.timestep(),
        joints: N,
        states: opts.states,
        seed: opts.seed,
        checks,
        trajectory_duration: opts.duration,
        unmodelled: chain.unmodelled.clone(),
        plant_features,
        causes,
        controller_model,
        param_diff,
        pass,
    })
}

/// The per-state checks: `opts.states` random states (seeded), each quantity of the analytic
/// model against MuJoCo's at that state.
fn random_state_checks<const N: usize>(
    model: &Model,
    chain: &MjcfChain,
    analytic: &PlanarChain<N>,
    ee_body: Option<usize>,
    opts: &VerifyOptions,
) -> Result<Vec<Check>, VerifyError> {
    let mut d = Data::new(model)?;
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut acc = StateAccs::new(model.nv());
    let pi = std::f64::consts::PI;
    // States MuJoCo can reach: a limited joint inside its range (outside, the limit's
    // constraint force enters the inverse dynamics and a correct model "fails"), others in
    // (−π, π).
    let q_range: Vec<(f64, f64)> = chain
        .joint_ids
        .iter()
        .map(|&j| {
            if model.jnt_limited()[j] != 0 && model.constraint_enabled("limit") {
                let [lo, hi] = model.jnt_range()[j];
                (lo, hi)
            } else {
                (-pi, pi)
            }
        })
        .collect();
    for _ in 0..opts.states {
        let q = SVector::<f64, N>::from_fn(|l, _| {
            let (lo, hi) = q_range[l];
            if lo < hi {
                rng.random_range(lo..hi)
            } else {
                lo
            }
        });
        let qd = SVector::<f64, N>::from_fn(|_, _| rng.random_range(-2.0..2.0));
        let qdd = SVector::<f64, N>::from_fn(|_, _| rng.random_range(-5.0..5.0));
        let f = Vector2::new(rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0));
        acc.compare_at(&mut d, chain, analytic, ee_body, (&q, &qd, &qdd), f)?;
    }
    Ok(acc.checks())
}

/// What the per-state checks accumulate: one [`Acc`] per quantity, and MuJoCo's buffers.
struct StateAccs {
    m: Acc,
    cqd: Acc,
    g: Acc,
    x: Acc,
    j: Acc,
    jdqd: Acc,
    jtf: Acc,
    inv: Acc,
    mm: Vec<f64>,
    jac: Vec<f64>,
}

impl StateAccs {
    fn new(nv: usize) -> Self {
        StateAccs {
            m: Acc::default(),
            cqd: Acc::default(),
            g: Acc::default(),
            x: Acc::default(),
            j: Acc::default(),
            jdqd: Acc::default(),
            jtf: Acc::default(),
            inv: Acc::default(),
            mm: vec![0.0; nv * nv],
            jac: vec![0.0; 3 * nv],
        }
    }

    /// Every quantity at one state (q, q̇, q̈) and tip force `f`, from both sides.
    fn compare_at<const N: usize>(
        &mut self,
        d: &mut Data<'_>,
        chain: &MjcfChain,
        analytic: &PlanarChain<N>,
        ee_body: Option<usize>,
        (q, qd, qdd): (&SVector<f64, N>, &SVector<f64, N>, &SVector<f64, N>),
        f: Vector2<f64>,
    ) -> Result<(), VerifyError> {
        let model = d.model();
        let nv = model.nv();
        let tip_body = model.site_bodyid()[chain.tip_site] as usize;
        let g3 = model.applied_gravity();
        let dynm = analytic.dynamics(q, qd);

        d.reset();
        set_state(d, chain, q.as_slice(), &[0.0; N]);
        d.forward()?;
        let g_mj = dof_vec::<N>(d.qfrc_bias(), chain);
        self.g.add(dynm.gravity.as_slice(), g_mj.as_slice());

        set_state(d, chain, q.as_slice(), qd.as_slice());
        d.forward()?;
        let bias = dof_vec::<N>(d.qfrc_bias(), chain);
        let cqd = dynm.coriolis * qd;
        self.cqd.add(cqd.as_slice(), (bias - g_mj).as_slice());

        d.mass_matrix_into(&mut self.mm)?;
        let mm = &self.mm;
        let m_mj =
            nalgebra::SMatrix::<f64, N, N>::from_fn(|r, c| mm[chain.dofs[r] * nv + chain.dofs[c]]);
        self.m.add(dynm.mass_matrix.as_slice(), m_mj.as_slice());

        let x_mj = d.site_xpos()[chain.tip_site];
        self.x
            .add(dynm.kin.x.as_slice(), chain.plane.to_plane(x_mj).as_slice());
        d.jac_site_into(chain.tip_site, &mut self.jac)?;
        let j_mj = plane_jacobian::<N>(&self.jac, nv, chain);
        self.j.add(dynm.kin.jacobian.as_slice(), j_mj.as_slice());

        // J̇ q̇ is the tip's acceleration when q̈ = 0; MuJoCo's cacc carries the −gravity offset.
        d.qacc_mut().iter_mut().for_each(|a| *a = 0.0);
        d.rne_post_constraint()?;
        let a = d.object_acceleration(ObjKind::Site, chain.tip_site, false)?;
        let jdqd_mj = chain
            .plane
            .to_plane([a[3] + g3[0], a[4] + g3[1], a[5] + g3[2]]);
        let jdqd = dynm.kin.jacobian_dot * qd;
        self.jdqd.add(jdqd.as_slice(), jdqd_mj.as_slice());

        // Jᵀ f: the change of MuJoCo's net generalized force when f acts at the tip.
        let base = dof_vec::<N>(d.qfrc_smooth(), chain);
        let fw = chain.plane.to_world(f);
        match ee_body {
            Some(b) => d.xfrc_applied_mut()[b] = [fw[0], fw[1], fw[2], 0.0, 0.0, 0.0],
            None => d.apply_ft(tip_body, x_mj, fw, [0.0; 3])?,
        }
        d.forward()?;
        let jtf_mj = dof_vec::<N>(d.qfrc_smooth(), chain) - base;
        let jtf = dynm.kin.jacobian.transpose() * f;
        self.jtf.add(jtf.as_slice(), jtf_mj.as_slice());
        d.xfrc_applied_mut().iter_mut().for_each(|r| *r = [0.0; 6]);
        d.qfrc_applied_mut().iter_mut().for_each(|r| *r = 0.0);

        for (l, v) in qdd.iter().enumerate() {
            d.qacc_mut()[chain.dofs[l]] = *v;
        }
        d.inverse()?;
        let inv_mj = dof_vec::<N>(d.qfrc_inverse(), chain);
        let inv = analytic.inverse_dynamics(q, qd, qdd);
        self.inv.add(inv.as_slice(), inv_mj.as_slice());
        Ok(())
    }

    fn checks(self) -> Vec<Check> {
        vec![
            self.m.check("mass matrix M(q)", ROUNDOFF_TOL, "kg m²"),
            self.cqd.check("Coriolis C(q,q̇) q̇", ROUNDOFF_TOL, "N m"),
            self.g.check("gravity g(q)", ROUNDOFF_TOL, "N m"),
            self.x.check("tip position x(q)", ROUNDOFF_TOL, "m"),
            self.j.check("tip Jacobian J(q)", ROUNDOFF_TOL, "m"),
            self.jdqd.check("J̇(q,q̇) q̇", ROUNDOFF_TOL, "m/s²"),
            self.jtf.check("Jᵀ f (tip force)", ROUNDOFF_TOL, "N m"),
            self.inv
                .check("inverse dynamics τ(q,q̇,q̈)", ROUNDOFF_TOL, "N m"),
        ]
    }
}

/// The open-loop trajectory checks with `integrator` (the model set to it): q(t) and the tip,
/// or two failed checks saying why the trajectory could not run.
fn trajectory_checks<const N: usize>(
    model: &Model,
    chain: &MjcfChain,
    analytic: &PlanarChain<N>,
    ee_body: Option<usize>,
    integrator: Integrator,
    opts: &VerifyOptions,
) -> Vec<Check> {
    let excitation = Excitation::of::<N>(analytic, chain);
    let scheme = analytic_scheme(integrator);
    let names = [
        format!("open-loop q(t), {} s {}", opts.duration, integrator.label()),
        format!(
            "open-loop tip x(t), {} s {}",
            opts.duration,
            integrator.label()
        ),
    ];
    match open_loop::<N>(
        model,
        chain,
        analytic,
        ee_body,
        opts.duration,
        scheme,
        &excitation,
    ) {
        Ok((traj_q, traj_x)) => {
            let mut cq = traj_q.check(&names[0], TRAJECTORY_TOL, "rad");
            cq.note = Some(excitation.note.clone());
            vec![cq, traj_x.check(&names[1], TRAJECTORY_TOL, "m")]
        }
        // The other checks still print: this one says why it could not run.
        Err(e) => names
            .iter()
            .zip(["rad", "m"])
            .map(|(name, unit)| Check {
                quantity: name.clone(),
                max_abs: f64::NAN,
                max_rel: f64::NAN,
                tolerance: TRAJECTORY_TOL,
                unit,
                pass: false,
                note: Some(format!("could not run: {e}")),
            })
            .collect(),
    }
}

fn fmt_num(v: f64) -> String {
    format!("{v:.6}")
}

fn param_diff(p: &ChainParams, chain: &MjcfChain, model: &Model) -> Vec<ParamDiff> {
    let mut rows = Vec::new();
    let mut row = |item: String, parameter: &str, c: String, m: String| {
        let differs = c != m;
        rows.push(ParamDiff {
            item,
            parameter: parameter.to_string(),
            controller: c,
            plant: m,
            differs,
        });
    };
    let plant = &chain.params;
    let n = p.links.len().max(plant.links.len());
    row(
        "chain".into(),
        "links",
        p.links.len().to_string(),
        plant.links.len().to_string(),
    );
    row(
        "chain".into(),
        "gravity (m/s²)",
        format!("{:?}", p.gravity),
        format!("{:?}", plant.gravity),
    );
    for i in 0..n {
        let (a, b) = (p.links.get(i), plant.links.get(i));
        let item = format!("link {}", i + 1);
        let show = |l: Option<&crate::model::LinkParams>,
                    f: &dyn Fn(&crate::model::LinkParams) -> String| {
            l.map_or_else(|| "—".to_string(), f)
        };
        let len = |l: &crate::model::LinkParams| fmt_num(Vector2::from(l.next).norm());
        row(item.clone(), "length (m)", show(a, &len), show(b, &len));
        let mass = |l: &crate::model::LinkParams| fmt_num(l.mass);
        row(item.clone(), "mass (kg)", show(a, &mass), show(b, &mass));
        let com = |l: &crate::model::LinkParams| {
            format!("[{}, {}]", fmt_num(l.com[0]), fmt_num(l.com[1]))
        };
        row(
            item.clone(),
            "COM (m, link frame)",
            show(a, &com),
            show(b, &com),
        );
        let inertia = |l: &crate::model::LinkParams| fmt_num(l.inertia);
        row(
            item.clone(),
            "inertia Izz (kg m²)",
            show(a, &inertia),
            show(b, &inertia),
        );
        let jitem = format!("joint {}", i + 1);
        let damping = |l: &crate::model::LinkParams| fmt_num(l.damping);
        row(
            jitem.clone(),
            "damping (N m s/rad)",
            show(a, &damping),
            show(b, &damping),
        );
        let armature = |l: &crate::model::LinkParams| fmt_num(l.armature);
        row(
            jitem.clone(),
            "armature (kg m²)",
            show(a, &armature),
            show(b, &armature),
        );
        if i < chain.dofs.len() {
            let fl = model.dof_frictionloss()[chain.dofs[i]];
            // The analytic model has no dry friction: it differs only where the plant has some.
            let controller = if fl == 0.0 {
                fmt_num(0.0)
            } else {
                "— (not modelled)".to_string()
            };
            row(jitem, "frictionloss (N m)", controller, fmt_num(fl));
        }
    }
    rows
}

/// One quantity of `cosim inspect`, from both sides.
#[derive(Debug, Clone, Serialize)]
pub struct InspectRow {
    /// Quantity.
    pub quantity: String,
    /// MuJoCo's value (row-major for matrices).
    pub mujoco: Vec<f64>,
    /// The analytic model's value.
    pub analytic: Vec<f64>,
    /// Largest absolute difference.
    pub max_abs_diff: f64,
}

/// The result of `cosim inspect`.
#[derive(Debug, Clone, Serialize)]
pub struct InspectReport {
    /// Model file.
    pub model: String,
    /// Joint angles (rad).
    pub q: Vec<f64>,
    /// Joint velocities (rad/s).
    pub qd: Vec<f64>,
    /// Tip force used for the Jᵀ f row (N).
    pub f: [f64; 2],
    /// Side-by-side values.
    pub rows: Vec<InspectRow>,
}

/// Every verified quantity at one state, from MuJoCo and from the analytic model.
///
/// # Errors
/// As [`verify`], plus a state whose length is not the number of joints.
pub fn inspect(
    path: &Path,
    tip_site: &str,
    q: &[f64],
    qd: &[f64],
    f: [f64; 2],
) -> Result<InspectReport, VerifyError> {
    let (model, chain) = load_chain(path, tip_site)?;
    let n = chain.params.n();
    for (name, v) in [("--q", q), ("--qd", qd)] {
        if v.len() != n {
            return Err(VerifyError::Invalid(format!(
                "{name}: expected {n} comma-separated values (one per joint of {}), got {}",
                path.display(),
                v.len()
            )));
        }
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(VerifyError::Invalid(format!(
                "{name}: value {x} is not a finite number"
            )));
        }
    }
    crate::with_chain_size!(n, N => inspect_n::<N>(path, &model, &chain, q, qd, f), _ => Err(VerifyError::Invalid(format!(
        "{}: the chain has {n} joints; inspect supports 2 to 6", path.display()))))
}

fn inspect_n<const N: usize>(
    path: &Path,
    model: &Model,
    chain: &MjcfChain,
    q: &[f64],
    qd: &[f64],
    f: [f64; 2],
) -> Result<InspectReport, VerifyError> {
    let analytic = PlanarChain::<N>::new(&chain.params)
        .map_err(|e| VerifyError::Invalid(format!("{}: {e}", path.display())))?;
    let qv = VecN::<N>::from_column_slice(q);
    let qdv = VecN::<N>::from_column_slice(qd);
    let fv = Vector2::from(f);
    let dynm = analytic.dynamics(&qv, &qdv);
    let nv = model.nv();
    let mut d = Data::new(model)?;
    let ee_body = crate::mjcf::tip_marker_body(model, chain);
    let mut rows = Vec::new();
    let mut push = |quantity: &str, mujoco: Vec<f64>, analytic: Vec<f64>| {
        let max_abs_diff = mujoco
            .iter()
            .zip(&analytic)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        rows.push(InspectRow {
            quantity: quantity.to_string(),
            mujoco,
            analytic,
            max_abs_diff,
        });
    };
    d.reset();
    set_state(&mut d, chain, q, &[0.0; N]);
    d.forward()?;
    let g_mj = dof_vec::<N>(d.qfrc_bias(), chain);
    set_state(&mut d, chain, q, qd);
    d.forward()?;
    let bias = dof_vec::<N>(d.qfrc_bias(), chain);
    let mut mm = vec![0.0; nv * nv];
    d.mass_matrix_into(&mut mm)?;
    let m_rows: Vec<f64> = (0..N)
        .flat_map(|r| (0..N).map(move |c| (r, c)))
        .map(|(r, c)| mm[chain.dofs[r] * nv + chain.dofs[c]])
        .collect();
    let m_an: Vec<f64> = (0..N)
        .flat_map(|r| (0..N).map(move |c| (r, c)))
        .map(|(r, c)| dynm.mass_matrix[(r, c)])
        .collect();
    push("M(q) (kg m², row-major)", m_rows, m_an);
    push(
        "C(q,q̇) q̇ (N m)",
        (bias - g_mj).as_slice().to_vec(),
        (dynm.coriolis * qdv).as_slice().to_vec(),
    );
    push(
        "g(q) (N m)",
        g_mj.as_slice().to_vec(),
        dynm.gravity.as_slice().to_vec(),
    );
    let x = d.site_xpos()[chain.tip_site];
    push(
        "tip x (m)",
        chain.plane.to_plane(x).as_slice().to_vec(),
        dynm.kin.x.as_slice().to_vec(),
    );
    let v = d.object_velocity(ObjKind::Site, chain.tip_site, false)?;
    push(
        "tip ẋ (m/s)",
        chain.plane.to_plane([v[3], v[4], v[5]]).as_slice().to_vec(),
        dynm.kin.xd.as_slice().to_vec(),
    );
    let mut jac = vec![0.0; 3 * nv];
    d.jac_site_into(chain.tip_site, &mut jac)?;
    let jp = plane_jacobian::<N>(&jac, nv, chain);
    let j_mj: Vec<f64> = (0..2)
        .flat_map(|r| (0..N).map(move |c| (r, c)))
        .map(|(r, c)| jp[(r, c)])
        .collect();
    let j_an: Vec<f64> = (0..2)
        .flat_map(|r| (0..N).map(move |c| (r, c)))
        .map(|(r, c)| dynm.kin.jacobian[(r, c)])
        .collect();
    push("J(q) (m, row-major)", j_mj, j_an);
    d.qacc_mut().iter_mut().for_each(|a| *a = 0.0);
    d.rne_post_constraint()?;
    let a = d.object_acceleration(ObjKind::Site, chain.tip_site, false)?;
    let g3 = model.applied_gravity();
    push(
        "J̇ q̇ (m/s²)",
        chain
            .plane
            .to_plane([a[3] + g3[0], a[4] + g3[1], a[5] + g3[2]])
            .as_slice()
            .to_vec(),
        (dynm.kin.jacobian_dot * qdv).as_slice().to_vec(),
    );
    let base = dof_vec::<N>(d.qfrc_smooth(), chain);
    let tip_body = model.site_bodyid()[chain.tip_site] as usize;
    let fw = chain.plane.to_world(fv);
    match ee_body {
        Some(b) => d.xfrc_applied_mut()[b] = [fw[0], fw[1], fw[2], 0.0, 0.0, 0.0],
        None => d.apply_ft(tip_body, x, fw, [0.0; 3])?,
    }
    d.forward()?;
    let jtf = dof_vec::<N>(d.qfrc_smooth(), chain) - base;
    push(
        "Jᵀ f (N m)",
        jtf.as_slice().to_vec(),
        (dynm.kin.jacobian.transpose() * fv).as_slice().to_vec(),
    );
    Ok(InspectReport {
        model: path.display().to_string(),
        q: q.to_vec(),
        qd: qd.to_vec(),
        f,
        rows,
    })
}
