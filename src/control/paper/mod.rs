//! The paper's controller: [`ImpedanceController`], the task-space impedance law (21) with the
//! ξ-filter (15) and the residual (17), plus the null-space compliance law (25), combined by
//! (11); [`config`] holds its JSON configuration and validation.
//!
//! # Conventions
//! - Dynamics (7): `M q̈ + C q̇ + g + τe = τ`, with C the Christoffel matrix (`Ṁ = C + Cᵀ`).
//!   The analytic model also has viscous joint damping `b∘q̇`; the controller treats
//!   `h = C q̇ + g + b∘q̇` wherever the paper writes `C q̇ + g`, so the damping is compensated in
//!   both the task part (through `J#ᵀ (b∘q̇)` added to `µx + gx`) and the null-space part
//!   (`Lᵀ h`), and the two parts sum to exactly `b∘q̇` because `Jᵀ J#ᵀ + L#ᵀ Lᵀ = I`.
//! - `f` is the force the environment applies ON the robot tip (world x-y plane, N). For forces
//!   `f_p` at points p of the arm the load torque is `τe = −Σ J_pᵀ f_p`; the paper's
//!   `fe = J#ᵀ τe` is therefore `−f` for a tip force.
//! - m task coordinates (the const `M`, default 2: the planar tip x, y; 3 for a spatial tip
//!   position), N joints, null-space dimension R = N − m. Every type is generic over
//!   `<const N: usize, const R: usize, const M: usize = 2, A = PlanarChain<N>>` with `A` the
//!   controller's model ([`ArmModel`]); constructors reject `R + m != N` with
//!   [`ControlError::Dimensions`] (planar) or [`ControlError::TaskDimensions`], because stable
//!   Rust cannot write `N − M` as a const generic argument. [`SpatialPositionLaw7`] names the
//!   7-joint spatial arm with a position task so that users need not write the numbers.
//! - Jm of the null-space basis: the first m columns on the planar chain (the paper's choice),
//!   the best-conditioned selection at the initial state on other models, or the columns the
//!   settings name ([`JmChoice`]); fixed for the run.
//!
//! # Sign corrections (derived in `docs/equations.md`; they win over the printed equations)
//! - Target (12): `Md γ̈ + Cd γ̇ + Gd γ = f`, `γ = x − x0`: the tip yields along the push and
//!   settles at `x0 + Gd⁻¹ f`.
//! - Filter (15): `ξ̇ + Ψ ξ = −Kf f` (= `Kf fe`). With the printed sign the tip would settle at
//!   `x0 − Gd⁻¹ f`.
//! - (18): `wb = ż + Ψ z` (the paper prints `ż + Υ z`).
//! - Task law (21): `τx = −(Kp_ctrl + Cx) z + µx + gx + Mx ẍr + J#ᵀ τ̂e`: projecting (7) with
//!   `J#ᵀ` gives `+J#ᵀ τe`, so the measured external torque is cancelled with a plus sign.
//! - Null-space law (25): the desired value of `Lᵀ τn` is
//!   `v = Mv ϑ̇d − (Kv + Cv) ϑ̃ − Lᵀ Kq q̃ − Mv L̇# q̇ + Lᵀ h` and `τn = L#ᵀ v`, giving the closed
//!   loop (27) `Mv ϑ̃̇ + (Kv + Cv) ϑ̃ + Lᵀ Kq q̃ = −Lᵀ τe`. Here `ϑd = 0`.
//! - The paper's "Kp" is two things: `Kp = Md⁻¹ Gd` (in [`TargetFactorisation::kp`]) and the
//!   controller gain `diag{100, …}` (here `kp_ctrl`, 2 × 2).
//! - Υ is the larger root of `s² − kd s + kp`: forces the controller does not measure see the
//!   stiffness `Kp_ctrl · Υ`, so the larger root is the stiffer, safer choice.
//! - For a push away from the tip, feed the ξ-filter with the tip force only (`f_filter`) while
//!   `τ̂e` carries all external torque: the tip then holds and the arm yields in the null space.
//!
//! # Singularities and sampling
//! - Under the default [`SingularityPolicy::Stop`] the controller returns
//!   [`ControlError::Singular`] (and no torque) when `cond(J M⁻¹ Jᵀ) > max_condition`, when
//!   `|det Jm| < min_abs_det_jm`, or when det Jm changed sign since the previous tick. The last
//!   test exists because a fast arm crosses det Jm = 0 within one 1 ms tick, which a sampled
//!   threshold misses: the literal Section IV set does so at t ≈ 0.876 s (det Jm = 3.6e-3, then
//!   −3.4e-3 m²) and, unstopped, reaches |τ| > 1e100 N m and NaN by 0.954 s without any sample
//!   ever exceeding cond = 1e4.
//! - [`SingularityPolicy::Damp`] uses damped inverses instead and never stops (bounded torques,
//!   approximate decoupling).
//! - [`Discretisation::Consistent`] (default) builds ẍr from the same ξ update the filter
//!   makes; [`Discretisation::Sampled`] is the paper's law at the sample (ξ̇ from (15)) beside
//!   an exact ξ update, which kicks z when the force changes; [`Discretisation::ForwardEuler`]
//!   and [`Discretisation::StepAverage`] are the other options (config.rs).

pub mod config;

use nalgebra::{SMatrix, SVector};

use self::config::{ControllerConfig, Discretisation};
use crate::control::gains::{Definiteness, Gain};
use crate::control::null_space::{JmColumns, NullSpace};
use crate::control::target::{ImpedanceTarget, TargetFactorisation, task_context};
use crate::control::task::TaskSpace;
use crate::control::{
    ControlError, Singularity, SingularityPolicy, check_dimensions, check_task_dimensions,
};
use crate::model::spatial::SpatialChain;
use crate::model::{ArmModel, MatN, PlanarChain, VecN};

/// Everything one control step computed; `Copy`, on the stack, for logs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput<const N: usize, const R: usize, const M: usize = 2> {
    /// Joint torque τ = Jᵀ τx + Nᵀ τn (11), N m.
    pub tau: VecN<N>,
    /// Task force τx of (21), N.
    pub tau_x: SVector<f64, M>,
    /// Null-space torque τn = L#ᵀ v of (25), N m.
    pub tau_n: VecN<N>,
    /// The task part of τ, Jᵀ τx, N m.
    pub tau_task: VecN<N>,
    /// The null-space part of τ, Nᵀ τn, N m.
    pub tau_null: VecN<N>,
    /// Residual z = γ̇ + Υ γ + ξ (17), m/s.
    pub z: SVector<f64, M>,
    /// Filter state ξ at this step (before the update), m/s.
    pub xi: SVector<f64, M>,
    /// ξ̇ = −Ψ ξ − Kf f (15, sign corrected), m/s².
    pub xi_dot: SVector<f64, M>,
    /// Task coordinates x (the tip position), m.
    pub x: SVector<f64, M>,
    /// Task velocity ẋ = J q̇, m/s.
    pub xd: SVector<f64, M>,
    /// γ = x − x0, m.
    pub gamma: SVector<f64, M>,
    /// ẋr = −Υ γ − ξ (so z = ẋ − ẋr), m/s.
    pub xr_dot: SVector<f64, M>,
    /// The reference acceleration used in (21), m/s²: ẍr = −Υ γ̇ − Δξ/dt with Δξ the filter's
    /// update over the period (−Υ γ̇ − ξ̇ under [`Discretisation::Sampled`] and
    /// [`Discretisation::ForwardEuler`], the step average under [`Discretisation::StepAverage`]).
    pub xr_ddot: SVector<f64, M>,
    /// ϑ̃ = ϑ − ϑd = L# q̇ (ϑd = 0).
    pub theta_tilde: SVector<f64, R>,
    /// q̃ = q − q*, rad.
    pub q_tilde: VecN<N>,
    /// cond(J M⁻¹ Jᵀ).
    pub condition: f64,
    /// det Jm (m² on the planar arm).
    pub det_jm: f64,
    /// Task inertia Mx, kg.
    pub mx: SMatrix<f64, M, M>,
}

/// Per-period coefficients, per impedance axis, for a period `dt`:
/// - the exact zero-order-hold update of the ξ-filter (15), `ξ⁺ = a ξ + b f` with
///   `a = e^{−ψ dt}`, `b = −kf (1 − e^{−ψ dt}) / ψ`;
/// - `c = 1 / (1 + υ dt / 2)` for [`Discretisation::StepAverage`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct StepCoefficients<const M: usize> {
    dt: f64,
    decay: [f64; M],
    gain: [f64; M],
    average: [f64; M],
}

impl<const M: usize> StepCoefficients<M> {
    fn new(factors: &TargetFactorisation<M>, dt: f64) -> Self {
        let axes = factors.axes();
        let coeff = |i: usize| {
            let a = &axes[i];
            // expm1 keeps (1 − e^{−ψ dt}) accurate for ψ dt ≪ 1.
            let one_minus = -(-a.psi * dt).exp_m1();
            (
                (-a.psi * dt).exp(),
                -a.kf * one_minus / a.psi,
                1.0 / (1.0 + 0.5 * a.upsilon * dt),
            )
        };
        let c: [(f64, f64, f64); M] = std::array::from_fn(coeff);
        Self {
            dt,
            decay: std::array::from_fn(|i| c[i].0),
            gain: std::array::from_fn(|i| c[i].1),
            average: std::array::from_fn(|i| c[i].2),
        }
    }
}

/// Which columns of J form Jm in the null-space basis `L = [−Jm⁻¹ Jr; I]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JmChoice<const N: usize, const M: usize> {
    /// The model's default: the first M columns on the planar chain (the paper's choice,
    /// [`ArmModel::leading_jm_by_default`]), the best-conditioned selection at q0 otherwise.
    #[default]
    Default,
    /// The first M columns.
    Leading,
    /// The selection with the smallest condition number of Jm at the initial state
    /// ([`JmColumns::best_conditioned`]), kept for the run.
    BestConditioned,
    /// These columns.
    Columns(JmColumns<N, M>),
}

/// The paper law's settings in fixed-size form for any task dimension: what
/// [`ImpedanceController::with_settings`] takes (the planar JSON configuration is
/// [`ControllerConfig`], which [`ImpedanceController::new`] takes).
#[derive(Debug, Clone, PartialEq)]
pub struct PaperSettings<const N: usize, const R: usize, const M: usize = 2> {
    /// The impedance target (12).
    pub target: ImpedanceTarget<M>,
    /// The controller gain Kp_ctrl of (21), M × M symmetric positive definite, N s/m.
    pub kp_ctrl: SMatrix<f64, M, M>,
    /// Null-space damping Kv of (25), R × R symmetric positive definite.
    pub kv: SMatrix<f64, R, R>,
    /// Posture stiffness Kq of (25), N × N symmetric positive semi-definite, N m/rad.
    pub kq: MatN<N>,
    /// The fixed task target x0 (12), m.
    pub x0: SVector<f64, M>,
    /// Posture q* of (25), rad; `None`: the initial configuration.
    pub posture: Option<VecN<N>>,
    /// Singularity handling.
    pub policy: SingularityPolicy,
    /// How (21) is sampled.
    pub discretisation: Discretisation,
    /// Which columns of J form Jm.
    pub jm_columns: JmChoice<N, M>,
}

impl<const N: usize, const R: usize, const M: usize> PaperSettings<N, R, M> {
    /// The consistent Section IV gains in m dimensions: Md = 0.1 I, Cd = 10 I, Gd = 200 I,
    /// Kp_ctrl = 100 I, Kq = 100 I, with the given Kv (× I; the paper's 344 suits Table I's
    /// Mv ≈ 223 kg m², a 7-DOF arm's Mv is a few kg m²), target x0, Stop policy, default Jm.
    pub fn section_iv(x0: SVector<f64, M>, kv: f64) -> Self {
        Self {
            target: ImpedanceTarget::uniform(0.1, 10.0, 200.0),
            kp_ctrl: SMatrix::identity() * 100.0,
            kv: SMatrix::identity() * kv,
            kq: MatN::identity() * 100.0,
            x0,
            posture: None,
            policy: SingularityPolicy::default(),
            discretisation: Discretisation::Consistent,
            jm_columns: JmChoice::Default,
        }
    }
}

/// A typed matrix through the JSON gains' checks (size, finiteness, symmetry, definiteness),
/// so that typed settings are validated exactly like parsed ones.
fn checked<const D: usize>(
    m: &SMatrix<f64, D, D>,
    field: &str,
    context: &str,
    definiteness: Definiteness,
) -> Result<SMatrix<f64, D, D>, ControlError> {
    let rows = (0..D)
        .map(|i| (0..D).map(|j| m[(i, j)]).collect())
        .collect();
    Gain::Full(rows).to_matrix::<D>(field, context, definiteness)
}

/// The controller of Section III on the analytic model, with the sign corrections of docs/equations.md
/// (see the [module documentation](self)).
///
/// `N` joints, an `M`-dimensional task (default 2), `R = N − M` null-space coordinates
/// (checked by the constructors), on the model `A` (default the planar chain).
/// [`ImpedanceController::tick`] allocates nothing on the success path: every quantity is a
/// fixed-size nalgebra matrix on the stack (the error path builds a message).
#[derive(Debug, Clone)]
pub struct ImpedanceController<
    const N: usize,
    const R: usize,
    const M: usize = 2,
    A = PlanarChain<N>,
> {
    chain: A,
    config: Option<ControllerConfig>,
    factors: TargetFactorisation<M>,
    kp_ctrl: SMatrix<f64, M, M>,
    kv: SMatrix<f64, R, R>,
    kq: MatN<N>,
    x0: SVector<f64, M>,
    posture: VecN<N>,
    policy: SingularityPolicy,
    discretisation: Discretisation,
    columns: JmColumns<N, M>,
    xi: SVector<f64, M>,
    /// det Jm at the last successful tick (or at construction), for the sign-change test.
    last_det_jm: f64,
    step: StepCoefficients<M>,
    /// The last tick's output, for the log.
    last: Option<ControlOutput<N, R, M>>,
}

/// The paper's law on a 7-joint spatial arm (Panda, iiwa kind) with the 3-D tip-position task
/// (m = 3, R = 4).
pub type SpatialPositionLaw7 = ImpedanceController<7, 4, 3, SpatialChain<7>>;
/// The paper's law on a 6-joint spatial arm with the 3-D tip-position task (m = 3, R = 3).
pub type SpatialPositionLaw6 = ImpedanceController<6, 3, 3, SpatialChain<6>>;

/// The period assumed when a step is evaluated in [`ImpedanceController::new`], s.
const NOMINAL_DT: f64 = 1e-3;

#[inline]
fn check_finite<const D: usize>(
    what: &'static str,
    v: &SVector<f64, D>,
    q: &[f64],
) -> Result<(), ControlError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(ControlError::NonFinite {
            what,
            q: q.to_vec(),
        })
    }
}

impl<const N: usize, const R: usize> ImpedanceController<N, R> {
    /// Validates `config` for this arm, takes the posture q* (default: `q_initial`), and sets
    /// `ξ(0) = −γ̇(0) − Υ γ(0)` so that the residual (17) starts at z(0) = 0. Jm is the first
    /// two columns of J, as in the paper.
    ///
    /// Also evaluates the control law once at the initial state, so a start the Stop policy
    /// rejects (e.g. the stretched arm) is an error here rather than at the first tick.
    pub fn new(
        chain: PlanarChain<N>,
        config: ControllerConfig,
        q_initial: &VecN<N>,
        qd_initial: &VecN<N>,
    ) -> Result<Self, ControlError> {
        check_dimensions::<N, R>()?;
        let v = config.validate::<N, R>()?;
        check_finite("initial q", q_initial, q_initial.as_slice())?;
        let mut controller = Self {
            chain,
            config: Some(config),
            step: StepCoefficients::new(&v.factors, NOMINAL_DT),
            factors: v.factors,
            kp_ctrl: v.kp_ctrl,
            kv: v.kv,
            kq: v.kq,
            x0: v.x0,
            posture: v.posture.unwrap_or(*q_initial),
            policy: v.policy,
            discretisation: v.discretisation,
            columns: JmColumns::leading(),
            xi: SVector::zeros(),
            last_det_jm: 0.0,
            last: None,
        };
        controller.restart(q_initial, qd_initial)?;
        Ok(controller)
    }

    /// The JSON configuration the controller was built from.
    pub fn config(&self) -> Option<&ControllerConfig> {
        self.config.as_ref()
    }
}

impl<const N: usize, const R: usize, const M: usize, A: ArmModel<N, M>>
    ImpedanceController<N, R, M, A>
{
    /// The law on any [`ArmModel`] with an M-dimensional task: validates `settings` (the gains
    /// as the JSON ones are, the target's factorisation, the policy), chooses Jm's columns at
    /// the initial state ([`JmChoice`]), takes the posture q* (default: `q_initial`) and sets
    /// `ξ(0) = −γ̇(0) − Υ γ(0)` so that z(0) = 0.
    ///
    /// # Errors
    /// [`ControlError::TaskDimensions`] (or `Dimensions` for m = 2) for sizes with
    /// `R + M != N`; [`ControlError::Config`] naming a gain; [`ControlError::Target`];
    /// [`ControlError::JmSingularAtStart`] when the chosen Jm (explicit, or the best one)
    /// has `|det Jm| < singularity.min_abs_det_jm` at q0 under the Stop policy, naming the
    /// columns, |det Jm| and the best-conditioned choice; any error of the law at q0.
    pub fn with_settings(
        chain: A,
        settings: PaperSettings<N, R, M>,
        q_initial: &VecN<N>,
        qd_initial: &VecN<N>,
    ) -> Result<Self, ControlError> {
        check_task_dimensions::<N, M, R>()?;
        let s = settings;
        let factors = s.target.factorise()?;
        let kp_ctrl = checked(
            &s.kp_ctrl,
            "kp_ctrl",
            &task_context(M),
            Definiteness::Positive,
        )?;
        let kv = checked(
            &s.kv,
            "kv",
            &format!("for a {N}-joint arm (null space of dimension {R})"),
            Definiteness::Positive,
        )?;
        let kq = checked(
            &s.kq,
            "kq",
            &format!("for a {N}-joint arm (one per joint)"),
            Definiteness::SemiPositive,
        )?;
        if !s.x0.iter().all(|v| v.is_finite()) {
            return Err(ControlError::Config {
                field: "x0".to_owned(),
                message: format!(
                    "{}: expected a finite target position in m",
                    crate::control::fmt_vec(s.x0.as_slice())
                ),
            });
        }
        if let Some(p) = &s.posture {
            check_finite("posture q*", p, p.as_slice())?;
        }
        s.policy.validate()?;
        check_finite("initial q", q_initial, q_initial.as_slice())?;
        let columns = Self::choose_columns(&chain, &s.jm_columns, &s.policy, q_initial)?;
        let mut controller = Self {
            chain,
            config: None,
            step: StepCoefficients::new(&factors, NOMINAL_DT),
            factors,
            kp_ctrl,
            kv,
            kq,
            x0: s.x0,
            posture: s.posture.unwrap_or(*q_initial),
            policy: s.policy,
            discretisation: s.discretisation,
            columns,
            xi: SVector::zeros(),
            last_det_jm: 0.0,
            last: None,
        };
        controller.restart(q_initial, qd_initial)?;
        Ok(controller)
    }

    /// Resolves the Jm choice at q0 and checks |det Jm| there (Stop policy).
    fn choose_columns(
        chain: &A,
        choice: &JmChoice<N, M>,
        policy: &SingularityPolicy,
        q0: &VecN<N>,
    ) -> Result<JmColumns<N, M>, ControlError> {
        let j = chain.task_jacobian(q0);
        let (best, _, best_det) = JmColumns::best_conditioned(&j);
        let columns = match choice {
            JmChoice::Default if chain.leading_jm_by_default() => JmColumns::leading(),
            JmChoice::Leading => JmColumns::leading(),
            JmChoice::Default | JmChoice::BestConditioned => best,
            JmChoice::Columns(c) => *c,
        };
        // The planar paper's choice keeps its own error (the law's DetJm at q0, below).
        if M == 2 && columns.is_leading() {
            return Ok(columns);
        }
        if let SingularityPolicy::Stop { min_abs_det_jm, .. } = *policy {
            let det = crate::control::linalg::det_and_inverse(&columns.jm(&j)).0;
            if det.is_nan() || det.abs() < min_abs_det_jm || det == 0.0 {
                return Err(ControlError::JmSingularAtStart(Box::new(
                    crate::control::JmSingular {
                        columns: columns.label(),
                        det: det.abs(),
                        limit: min_abs_det_jm,
                        q: q0.iter().copied().collect(),
                        best: (best != columns).then(|| (best.label(), best_det.abs())),
                    },
                )));
            }
        }
        Ok(columns)
    }

    /// Sets `ξ = −γ̇ − Υ γ` (so z = 0) at (q, q̇) and evaluates the law there once: a start the
    /// Stop policy rejects is an error here, and det Jm is known for the first sign-change test.
    fn restart(&mut self, q: &VecN<N>, qd: &VecN<N>) -> Result<(), ControlError> {
        check_finite("initial q", q, q.as_slice())?;
        check_finite("initial q̇", qd, q.as_slice())?;
        let t = self.chain.terms(q, qd);
        self.xi = -t.xd - self.factors.upsilon() * (t.x - self.x0);
        let (out, _) = self.law(q, qd, &SVector::zeros(), &VecN::zeros(), &self.step)?;
        self.last_det_jm = out.det_jm;
        self.last = Some(out);
        Ok(())
    }

    /// One control step at the measured state: evaluates the law (see
    /// [`ImpedanceController::evaluate`]) and then advances ξ over the period `dt` with the
    /// exact zero-order-hold solution of (15), `ξ⁺ = e^{−Ψ dt} ξ − Ψ⁻¹ (I − e^{−Ψ dt}) Kf f`
    /// (per impedance axis).
    ///
    /// - `f_filter`: the measured force ON the tip that drives the ξ-filter (15). For a push
    ///   elsewhere on the arm feed only the tip force here (docs/equations.md), so the tip holds and the
    ///   arm yields in the null space.
    /// - `tau_e`: the measured external joint torque τ̂e of all external forces, with the load
    ///   convention of (7): `τe = −Σ J_pᵀ f_p`. It enters (21) as `+J#ᵀ τ̂e`.
    ///
    /// Under the Stop policy a sign change of det Jm since the previous tick is also
    /// [`ControlError::Singular`]: det Jm is continuous in q, so |det Jm| went below any
    /// `min_abs_det_jm` between the two samples even though neither sample shows it (at 1 ms a
    /// fast arm crosses the degenerate set within one step).
    ///
    /// On error nothing is advanced and no torque should be applied.
    #[inline]
    pub fn tick(
        &mut self,
        q: &VecN<N>,
        qd: &VecN<N>,
        f_filter: &SVector<f64, M>,
        tau_e: &VecN<N>,
        dt: f64,
    ) -> Result<ControlOutput<N, R, M>, ControlError> {
        self.advance(q, qd, f_filter, tau_e, dt).copied()
    }

    /// [`Self::tick`], the output kept in `self.last` and lent from there (the loop's
    /// [`crate::control::Controller::tick`] needs only τ of it: no second copy of the output).
    #[inline]
    fn advance(
        &mut self,
        q: &VecN<N>,
        qd: &VecN<N>,
        f_filter: &SVector<f64, M>,
        tau_e: &VecN<N>,
        dt: f64,
    ) -> Result<&ControlOutput<N, R, M>, ControlError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ControlError::InvalidPeriod { dt });
        }
        if self.step.dt != dt {
            self.step = StepCoefficients::new(&self.factors, dt);
        }
        let (out, xi_next) = self.law(q, qd, f_filter, tau_e, &self.step)?;
        if let SingularityPolicy::Stop { min_abs_det_jm, .. } = self.policy
            && out.det_jm * self.last_det_jm < 0.0
        {
            return Err(ControlError::Singular {
                what: Singularity::DetJmSignChange {
                    previous: self.last_det_jm,
                },
                value: out.det_jm,
                limit: min_abs_det_jm,
                q: q.as_slice().to_vec(),
            });
        }
        self.last_det_jm = out.det_jm;
        self.xi = xi_next;
        Ok(self.last.insert(out))
    }

    /// The control law at one state, as [`Self::tick`] with period `dt` would compute it, but
    /// without advancing ξ (a dry run; no sign-change test):
    ///
    /// - γ = x − x0, γ̇ = ẋ (ẋ0 = ẍ0 = 0); z = γ̇ + Υ γ + ξ (17); ξ̇ = −Ψ ξ − Kf f (15);
    ///   ẋr = −Υ γ − ξ, ẍr = −Υ γ̇ − ξ̇ (or its step average, [`Discretisation`]);
    /// - τx = −(Kp_ctrl + Cx) z + µx + gx + J#ᵀ (b∘q̇) + Mx ẍr + J#ᵀ τ̂e (21), where the
    ///   `J#ᵀ (b∘q̇)` term compensates the model's viscous joint damping;
    /// - v = −(Kv + Cv) ϑ̃ − Lᵀ Kq q̃ − Mv L̇# q̇ + Lᵀ h with h = C q̇ + g + b∘q̇ (ϑd = 0),
    ///   τn = L#ᵀ v (25);
    /// - τ = Jᵀ τx + Nᵀ τn (11).
    pub fn evaluate(
        &self,
        q: &VecN<N>,
        qd: &VecN<N>,
        f_filter: &SVector<f64, M>,
        tau_e: &VecN<N>,
        dt: f64,
    ) -> Result<ControlOutput<N, R, M>, ControlError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ControlError::InvalidPeriod { dt });
        }
        let step = if self.step.dt == dt {
            self.step
        } else {
            StepCoefficients::new(&self.factors, dt)
        };
        self.law(q, qd, f_filter, tau_e, &step).map(|(out, _)| out)
    }

    /// The law and the next ξ.
    #[inline]
    fn law(
        &self,
        q: &VecN<N>,
        qd: &VecN<N>,
        f_filter: &SVector<f64, M>,
        tau_e: &VecN<N>,
        step: &StepCoefficients<M>,
    ) -> Result<(ControlOutput<N, R, M>, SVector<f64, M>), ControlError> {
        let qs = q.as_slice();
        check_finite("input q", q, qs)?;
        check_finite("input q̇", qd, qs)?;
        check_finite("input f_filter", f_filter, qs)?;
        check_finite("input τ̂e", tau_e, qs)?;
        let d = self.chain.terms(q, qd);
        let task = TaskSpace::from_terms(&d, q, qd, &self.policy)?;
        let null =
            NullSpace::<N, R>::from_terms(&d, q, qd, &task.j_sharp, &self.policy, &self.columns)?;

        let upsilon = self.factors.upsilon();
        let (x, xd) = (d.x, d.xd);
        let gamma = x - self.x0;
        let z = xd + upsilon * gamma + self.xi;
        let xi_dot = -self.factors.psi() * self.xi - self.factors.kf() * f_filter;
        let xr_dot = -upsilon * gamma - self.xi;

        // ξ over the period and the ẍr that goes with it, per impedance axis: the exact ZOH of
        // (15) (or forward Euler), and the ẍr of each discretisation.
        let mut xi_next = SVector::<f64, M>::zeros();
        let mut xr_ddot = SVector::<f64, M>::zeros();
        for (i, a) in self.factors.axes().iter().enumerate() {
            let u = a.direction;
            let xi_i = u.dot(&self.xi);
            let sampled = -a.upsilon * u.dot(&xd) - u.dot(&xi_dot);
            let (xi_next_i, xr_ddot_i) = match self.discretisation {
                Discretisation::ForwardEuler => (xi_i + step.dt * u.dot(&xi_dot), sampled),
                d => {
                    let zoh = step.decay[i] * xi_i + step.gain[i] * u.dot(f_filter);
                    let consistent = -a.upsilon * u.dot(&xd) - (zoh - xi_i) / step.dt;
                    let acc = match d {
                        Discretisation::Sampled => sampled,
                        Discretisation::StepAverage => step.average[i] * consistent,
                        _ => consistent,
                    };
                    (zoh, acc)
                }
            };
            xi_next += u * xi_next_i;
            xr_ddot += u * xr_ddot_i;
        }

        let damping_torque = d.damping.component_mul(qd);
        let jst = task.j_sharp.transpose();
        let tau_x = -(self.kp_ctrl + task.c_x) * z
            + task.mu_x
            + task.g_x
            + task.mx * xr_ddot
            + jst * (tau_e + damping_torque);

        let h = d.coriolis * qd + d.gravity + damping_torque;
        let theta_tilde = null.theta;
        let q_tilde = q - self.posture;
        let lt = null.l.transpose();
        let v = -(self.kv + null.cv) * theta_tilde
            - lt * (self.kq * q_tilde)
            - null.mv_l_sharp_dot * qd
            + lt * h;
        let tau_n = null.l_sharp.transpose() * v;

        let tau_task = d.jacobian.transpose() * tau_x;
        let tau_null = null.projector.transpose() * tau_n;
        let tau = tau_task + tau_null;
        check_finite("joint torque τ", &tau, qs)?;
        let out = ControlOutput {
            tau,
            tau_x,
            tau_n,
            tau_task,
            tau_null,
            z,
            xi: self.xi,
            xi_dot,
            x,
            xd,
            gamma,
            xr_dot,
            xr_ddot,
            theta_tilde,
            q_tilde,
            condition: task.condition,
            det_jm: null.det_jm,
            mx: task.mx,
        };
        Ok((out, xi_next))
    }

    /// The residual z = ẋ + Υ (x − x0) + ξ (17) at a state, with the current ξ.
    pub fn residual(&self, q: &VecN<N>, qd: &VecN<N>) -> SVector<f64, M> {
        let t = self.chain.terms(q, qd);
        t.xd + self.factors.upsilon() * (t.x - self.x0) + self.xi
    }

    /// The target factorisation: Υ, Ψ (15), Kd, Kp, Kf (14), the impedance axes.
    pub fn factorisation(&self) -> &TargetFactorisation<M> {
        &self.factors
    }

    /// Υ of (15), 1/s.
    pub fn upsilon(&self) -> SMatrix<f64, M, M> {
        self.factors.upsilon()
    }

    /// Ψ of (15), 1/s.
    pub fn psi(&self) -> SMatrix<f64, M, M> {
        self.factors.psi()
    }

    /// The posture q* of (25), rad.
    pub fn posture(&self) -> &VecN<N> {
        &self.posture
    }

    /// The task target x0, m.
    pub fn x0(&self) -> SVector<f64, M> {
        self.x0
    }

    /// The filter state ξ, m/s.
    pub fn xi(&self) -> SVector<f64, M> {
        self.xi
    }

    /// The controller gain Kp_ctrl of (21), validated, N s/m.
    pub fn kp_ctrl(&self) -> SMatrix<f64, M, M> {
        self.kp_ctrl
    }

    /// The columns of J that form Jm, fixed at construction.
    pub fn jm_columns(&self) -> &JmColumns<N, M> {
        &self.columns
    }

    /// The controller's model of the arm.
    pub fn chain(&self) -> &A {
        &self.chain
    }
}

/// The paper controller's own log channels (the shared ones are in
/// [`crate::record::channels`]).
pub mod channels {
    use crate::record::Channel;

    /// The ξ-filter state (15) at the tick, before the update, m/s.
    pub static XI: Channel = Channel::pair("xi", "xi_x", "xi_y", "m/s", "ξ-filter state (15)");
    /// ϑ̃ = L# q̇, the null-space velocity error (25), per null-space coordinate.
    pub static THETA_TILDE: Channel =
        Channel::indexed("theta", "rad/s", "null-space velocity ϑ̃ = L# q̇ (25)");
    /// det Jm, the null-space basis' determinant, m².
    pub static DET_JM: Channel = Channel::scalar("det_jm", "m^2", "det Jm of L = [−Jm⁻¹ Jr; I]");
}

impl<const N: usize, const R: usize, const M: usize, A: ArmModel<N, M>>
    crate::control::Controller<N, M> for ImpedanceController<N, R, M, A>
{
    type Error = ControlError;

    fn start(&mut self, q: &VecN<N>, qd: &VecN<N>) -> Result<(), ControlError> {
        self.restart(q, qd)
    }

    #[inline]
    fn tick(&mut self, s: &crate::control::Sensed<N, M>) -> Result<VecN<N>, ControlError> {
        self.advance(&s.q, &s.qd, &s.f, &s.tau_e, s.dt)
            .map(|o| o.tau)
    }

    fn record<W: crate::record::Recorder>(&self, r: &mut W) {
        use crate::record::channels::{CONDITION, NULL_TORQUE, RESIDUAL, TASK_FORCE};
        let Some(o) = self.last.as_ref() else {
            return;
        };
        use crate::control::law::{record_task_vector, task_channels};
        record_task_vector(r, &RESIDUAL, &task_channels::RESIDUAL, &o.z);
        record_task_vector(r, &channels::XI, &task_channels::XI, &o.xi);
        r.vector(&channels::THETA_TILDE, &o.theta_tilde);
        record_task_vector(r, &TASK_FORCE, &task_channels::TASK_FORCE, &o.tau_x);
        r.vector(&NULL_TORQUE, &o.tau_n);
        r.scalar(&CONDITION, o.condition);
        r.scalar(&channels::DET_JM, o.det_jm);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Gain;
    use crate::control::paper::config::Discretisation;
    use crate::control::test_util::{irregular4, table1};
    use crate::control::{IdealImpedance, ImpedanceTarget, Singularity};
    use crate::model::{State, rk4_step};
    use nalgebra::Vector2;

    const DT: f64 = 1e-3;
    /// Section IV start: at rest, link 3 along +x, tip at ≈ [0.4, 2.0].
    const Q0: [f64; 3] = [1.022148, 1.609267, -2.631415];

    /// A push on the arm other than at the tip: `force` (world frame, N) at `local` on `link`.
    #[derive(Clone, Copy)]
    struct PointPush {
        link: usize,
        local: Vector2<f64>,
        force: Vector2<f64>,
    }

    /// Forces at time t: the tip force (also what the plant's `f_tip` gets), an optional push
    /// elsewhere, and the force fed to the ξ-filter.
    struct Forces {
        tip: Vector2<f64>,
        push: Option<PointPush>,
        filter: Vector2<f64>,
        /// Whether the controller is told about the forces (τ̂e); false = unmeasured.
        measured: bool,
    }

    /// Closed loop on the analytic plant: RK4 at `DT`, controller every step (ZOH torque).
    /// `observe` sees (t, state, output, x_imp) before each step.
    fn simulate<const N: usize, const R: usize>(
        chain: &PlanarChain<N>,
        ctrl: &mut ImpedanceController<N, R>,
        q0: VecN<N>,
        duration: f64,
        forces: impl Fn(f64) -> Forces,
        mut observe: impl FnMut(f64, &State<N>, &ControlOutput<N, R>, &IdealImpedance),
    ) -> State<N> {
        let mut s = State {
            q: q0,
            qd: VecN::zeros(),
        };
        let mut imp = IdealImpedance::at_rest(ctrl.factorisation(), ctrl.x0());
        let steps = (duration / DT).round() as usize;
        for k in 0..steps {
            let t = k as f64 * DT;
            let f = forces(t);
            let j = chain.jacobian(&s.q);
            // Load-side convention of (7): τe = −Σ J_pᵀ f_p.
            let mut tau_e = -j.transpose() * f.tip;
            let mut tau_push = VecN::<N>::zeros();
            if let Some(p) = f.push {
                tau_push = chain.point_jacobian(p.link, p.local, &s.q).transpose() * p.force;
                tau_e -= tau_push;
            }
            if !f.measured {
                tau_e = VecN::zeros();
            }
            let out = ctrl
                .tick(&s.q, &s.qd, &f.filter, &tau_e, DT)
                .unwrap_or_else(|e| panic!("t = {t:.3}: {e}"));
            observe(t, &s, &out, &imp);
            s = rk4_step(chain, &s, DT, &(out.tau + tau_push), &f.tip).expect("M is SPD");
            imp.step(&f.tip, DT).expect("valid step");
        }
        s
    }

    /// The force ramped linearly over the first 0.05 s: a step would demand ẍ = Md⁻¹ f =
    /// 200 m/s² at t = 0 (docs/equations.md), and the O(dt) sampling error of the loop with it.
    fn ramp(t: f64, f: Vector2<f64>) -> Vector2<f64> {
        f * (t / 0.05).min(1.0)
    }

    fn section_iv_controller(q0: &VecN<3>) -> ImpedanceController<3, 1> {
        let chain = table1();
        let config = ControllerConfig::section_iv(chain.tip_position(q0));
        ImpedanceController::new(chain, config, q0, &VecN::zeros()).expect("regular start")
    }

    struct TipRun {
        rel_error: f64,
        max_dev_after_1s: f64,
        max_dev: f64,
        max_z: f64,
        final_z: f64,
    }

    fn tip_force_run<const N: usize, const R: usize>(
        chain: &PlanarChain<N>,
        ctrl: &mut ImpedanceController<N, R>,
        q0: VecN<N>,
    ) -> TipRun {
        let f = Vector2::new(20.0, 10.0);
        let mut r = TipRun {
            rel_error: 0.0,
            max_dev_after_1s: 0.0,
            max_dev: 0.0,
            max_z: 0.0,
            final_z: 0.0,
        };
        let end = simulate(
            chain,
            ctrl,
            q0,
            5.0,
            |t| Forces {
                tip: ramp(t, f),
                push: None,
                filter: ramp(t, f),
                measured: true,
            },
            |t, _, out, imp| {
                let dev = (out.x - imp.x).norm();
                r.max_dev = r.max_dev.max(dev);
                if t >= 1.0 {
                    r.max_dev_after_1s = r.max_dev_after_1s.max(dev);
                }
                r.max_z = r.max_z.max(out.z.norm());
                r.final_z = out.z.norm();
            },
        );
        let expected = ctrl.factorisation().steady_state_displacement(&f);
        let displacement = chain.tip_position(&end.q) - ctrl.x0();
        r.rel_error = (displacement - expected).norm() / expected.norm();
        r
    }

    fn report(label: &str, r: &TipRun) {
        println!(
            "{label}: steady-state error {:.2e} % of Gd⁻¹f, max |x − x_imp| {:.2e} m \
             (after 1 s {:.2e} m), max |z| {:.2e} m/s, final |z| {:.2e} m/s",
            100.0 * r.rel_error,
            r.max_dev,
            r.max_dev_after_1s,
            r.max_z,
            r.final_z
        );
    }

    #[test]
    fn table1_tip_force_reaches_the_target_impedance() {
        let q0 = VecN::from(Q0);
        let chain = table1();
        let tip0 = chain.tip_position(&q0);
        // The start docs/equations.md gives: tip at [0.4, 2.0] to the 6 decimals of q0.
        assert!((tip0 - Vector2::new(0.4, 2.0)).norm() < 1e-5, "{tip0}");
        let mut ctrl = section_iv_controller(&q0);
        let r = tip_force_run(&chain, &mut ctrl, q0);
        report(
            "Table I, f = [20, 10] N ramped over 0.05 s, 5 s, consistent (21)",
            &r,
        );
        // The brief's bound is 1 %; the loop on its own model converges far tighter.
        assert!(r.rel_error < 1e-2, "steady-state error {}", r.rel_error);
        // Sampling budget: the torque held over a period uses ẍr = −Υ ẋ − Δξ/dt from its start
        // while −Υ ẋ moves on by −Υ ẍ dt, so z drifts by ≈ (dt/2) Υ Δẋ: with Υ = 72.4 /s and
        // |ẋ| ≲ 1.3 m/s that is ≈ 0.047 m/s (measured max |z| 0.048). (23) decays it with
        // Mx/Kp_ctrl ≤ 0.34 s: |z(1 s)| ≲ 0.048·e^{−0.95/0.34} ≈ 3e-3 m/s and
        // |x − x_imp| ≲ |z|/υ ≈ 4e-5 m; measured 9.8e-6 m, and the bound is 1.5e-5 m.
        assert!(r.max_z < 0.06, "max |z| {}", r.max_z);
        assert!(r.max_dev_after_1s < 1.5e-5, "{}", r.max_dev_after_1s);
        // z decays: 5 s = 15 time constants after the kick.
        assert!(r.final_z < 1e-5 * r.max_z, "z {}", r.final_z);
    }

    fn run_with(d: Discretisation) -> TipRun {
        let q0 = VecN::from(Q0);
        let chain = table1();
        let mut config = ControllerConfig::section_iv(chain.tip_position(&q0));
        config.discretisation = d;
        let mut ctrl: ImpedanceController<3, 1> =
            ImpedanceController::new(chain.clone(), config, &q0, &VecN::zeros()).expect("regular");
        let r = tip_force_run(&chain, &mut ctrl, q0);
        report(&format!("Table I, f = [20, 10] N, {d:?}"), &r);
        r
    }

    #[test]
    fn the_sampled_law_kicks_z_by_its_inconsistent_xi_update() {
        // Sampled builds ẍr with ξ̇ₖ from (15) but advances ξ exactly: each step leaves
        // ≈ (dt²/2) Ψ ξ̇ unaccounted, which adds up to ≈ (dt/2) Kf Δf in z while f changes
        // (Kf = Md⁻¹ here): (dt/2)·|[20, 10]|/0.1 = 0.112 m/s, built during the 0.05 s ramp
        // while ẋ is still small, so it sets max |z| (measured 0.110 m/s, 2 % off; 10 % leaves
        // room for the held torque's part, which peaks later in another direction). The
        // consistent law keeps only the held torque's (dt/2) Υ |ẋ| (0.048 m/s), and after 1 s
        // max |x − x_imp| is 9.8e-6 against 8.0e-5 m.
        let sampled = run_with(Discretisation::Sampled);
        let consistent = run_with(Discretisation::Consistent);
        let euler = run_with(Discretisation::ForwardEuler);
        let kick = 0.5e-3 * Vector2::<f64>::new(20.0, 10.0).norm() / 0.1;
        assert!(
            (sampled.max_z - kick).abs() < 0.1 * kick,
            "sampled max |z| {} vs predicted {kick}",
            sampled.max_z
        );
        assert!(consistent.max_z < 0.5 * sampled.max_z);
        assert!(sampled.max_dev_after_1s > 5.0 * consistent.max_dev_after_1s);
        // Forward-Euler ξ is consistent with its ẍr too: the same z to within 1 % (measured
        // 4.81e-2 vs 4.78e-2 m/s) and the same |x − x_imp| after 1 s (9.81e-6 vs 9.83e-6 m),
        // but ξ itself is first order, so the transient peak of |x − x_imp| is larger
        // (measured 1.05e-3 vs 5.8e-4 m).
        assert!((euler.max_z - consistent.max_z).abs() < 1e-2 * consistent.max_z);
        assert!(euler.max_dev > consistent.max_dev);
    }

    #[test]
    fn table1_tip_force_step_average_discretisation() {
        let q0 = VecN::from(Q0);
        let chain = table1();
        let mut config = ControllerConfig::section_iv(chain.tip_position(&q0));
        config.discretisation = Discretisation::StepAverage;
        let mut ctrl: ImpedanceController<3, 1> =
            ImpedanceController::new(chain.clone(), config, &q0, &VecN::zeros()).expect("regular");
        let r = tip_force_run(&chain, &mut ctrl, q0);
        report("Table I, same run, step-average ẍr", &r);
        assert!(r.rel_error < 1e-2, "steady-state error {}", r.rel_error);
        // The O(dt) kick is gone; what is left is O(dt²) (state dependence of M, C within a
        // step): measured 7.6e-6 m peak, 8e-8 m after 1 s. 10× margins.
        assert!(
            r.max_dev < 1e-4 && r.max_dev_after_1s < 1e-6,
            "{}",
            r.max_dev_after_1s
        );
        assert!(r.max_z < 1e-2, "max |z| {}", r.max_z);
    }

    #[test]
    fn four_link_tip_force_reaches_the_target_impedance() {
        let chain = irregular4();
        let q0 = VecN::<4>::from([0.9, 0.7, 0.6, -0.8]);
        let d = chain.dynamics(&q0, &VecN::zeros());
        let policy = SingularityPolicy::default();
        let t = TaskSpace::new(&d, &q0, &VecN::zeros(), &policy).expect("regular");
        let n =
            NullSpace::<4, 2>::new(&d, &q0, &VecN::zeros(), &t.j_sharp, &policy).expect("regular");
        println!(
            "four-link q0: cond {:.1}, det Jm {:.3}, diag Mv {:?}, diag Mx {:?}",
            t.condition,
            n.det_jm,
            n.mv.diagonal().as_slice(),
            t.mx.diagonal().as_slice()
        );
        let mut config = ControllerConfig::section_iv(chain.tip_position(&q0));
        // Mv ≈ 0.35..1.3 kg m² here (≈ 223 on Table I): Kv = 20 keeps the null space near
        // critical damping with Kq = 100.
        config.kv = Gain::diagonal(&[20.0, 20.0]);
        let mut ctrl: ImpedanceController<4, 2> =
            ImpedanceController::new(chain.clone(), config, &q0, &VecN::zeros())
                .expect("regular start");
        let r = tip_force_run(&chain, &mut ctrl, q0);
        report(
            "four-link (damping, offsets, base, tilted gravity), 5 s, sampled (21)",
            &r,
        );
        assert!(r.rel_error < 1e-2, "steady-state error {}", r.rel_error);
        // Mx ≈ 0.6..2 kg here (vs 25..33 on Table I): z decays ~20× faster, so |x − x_imp|
        // after 1 s is tiny (measured 3e-9 m); the Table I bound is a loose upper limit.
        assert!(r.max_dev_after_1s < 1.5e-4, "{}", r.max_dev_after_1s);
        assert!(r.final_z < 1e-5 * r.max_z, "z {}", r.final_z);
    }

    #[test]
    fn elbow_push_moves_the_null_space_and_not_the_tip() {
        let q0 = VecN::from(Q0);
        let chain = table1();
        let mut ctrl = section_iv_controller(&q0);
        let x0 = ctrl.x0();
        // 30 N on joint 2 (link 0's `next` point), perpendicular to link 0, for 1 s.
        let (s1, c1) = q0[0].sin_cos();
        let push = PointPush {
            link: 0,
            local: Vector2::new(1.6, 0.0),
            force: Vector2::new(-s1, c1) * 30.0,
        };
        let mut max_tip_drift: f64 = 0.0;
        let mut max_joint_motion: f64 = 0.0;
        let mut return_error_at = [(0.0, 0.0); 3];
        let end = simulate(
            &chain,
            &mut ctrl,
            q0,
            11.0,
            |t| Forces {
                tip: Vector2::zeros(),
                push: (t < 1.0).then_some(push),
                filter: Vector2::zeros(),
                measured: true,
            },
            |t, s, out, _| {
                max_tip_drift = max_tip_drift.max((out.x - x0).norm());
                max_joint_motion = max_joint_motion.max((s.q - q0).amax());
                for (i, at) in [2.0, 6.0, 10.0].iter().enumerate() {
                    if (t - at).abs() < 0.5 * DT {
                        return_error_at[i] = (*at, (s.q - q0).amax());
                    }
                }
            },
        );
        let final_error = (end.q - q0).amax();
        println!(
            "elbow push 30 N for 1 s: max joint motion {max_joint_motion:.4} rad, max tip drift \
             {max_tip_drift:.2e} m, |q − q*| at (t, err) {return_error_at:?}, at 11 s {final_error:.2e} rad"
        );
        assert!(max_joint_motion > 0.01, "{max_joint_motion}");
        assert!(max_tip_drift < 1e-3, "{max_tip_drift}");
        // 10 s after the release.
        assert!(final_error < 1e-2, "{final_error}");
    }

    #[test]
    fn elbow_push_fed_to_the_filter_moves_the_tip() {
        // The paper's fe = J#ᵀ τe fed to the filter: the push looks like a tip force
        // (docs/equations.md: ~0.15 m); here fe is fed as f_filter = −J#ᵀ τ̂e.
        let q0 = VecN::from(Q0);
        let chain = table1();
        let mut ctrl = section_iv_controller(&q0);
        let x0 = ctrl.x0();
        let (s1, c1) = q0[0].sin_cos();
        let force = Vector2::new(-s1, c1) * 30.0;
        let mut s = State {
            q: q0,
            qd: VecN::zeros(),
        };
        let mut max_drift: f64 = 0.0;
        for _ in 0..1000 {
            let jp = chain.point_jacobian(0, Vector2::new(1.6, 0.0), &s.q);
            let tau_push = jp.transpose() * force;
            let tau_e = -tau_push;
            let d = chain.dynamics(&s.q, &s.qd);
            let t = TaskSpace::new(&d, &s.q, &s.qd, &SingularityPolicy::default()).expect("ok");
            let f_equiv = -(t.j_sharp.transpose() * tau_e);
            let out = ctrl
                .tick(&s.q, &s.qd, &f_equiv, &tau_e, DT)
                .expect("regular");
            s = rk4_step(&chain, &s, DT, &(out.tau + tau_push), &Vector2::zeros()).expect("SPD");
            max_drift = max_drift.max((out.x - x0).norm());
        }
        println!("elbow push fed to the ξ-filter: tip drift {max_drift:.3} m after 1 s");
        assert!(max_drift > 0.05, "{max_drift}");
    }

    #[test]
    fn unmeasured_tip_force_sees_kp_ctrl_times_upsilon() {
        // docs/equations.md §3.4: at rest Kp_ctrl z = f_u and ξ → 0, so γ = (Kp_ctrl Υ)⁻¹ f_u.
        let q0 = VecN::from(Q0);
        let chain = table1();
        let mut ctrl = section_iv_controller(&q0);
        let f = Vector2::new(0.0, -9.81);
        let end = simulate(
            &chain,
            &mut ctrl,
            q0,
            5.0,
            |t| Forces {
                tip: ramp(t, f),
                push: None,
                filter: Vector2::zeros(),
                measured: false,
            },
            |_, _, _, _| {},
        );
        let stiffness = ctrl.kp_ctrl() * ctrl.upsilon();
        let predicted = stiffness.try_inverse().expect("SPD") * f;
        let sag = chain.tip_position(&end.q) - ctrl.x0();
        println!(
            "unmeasured 1 kg payload: sag {:.4e} m, predicted {:.4e} m (stiffness {:.0} N/m)",
            sag.y,
            predicted.y,
            stiffness[(1, 1)]
        );
        // The slowest mode is the z decay Mx/Kp_ctrl ≲ 0.5 s: after 5 s it is gone to ~1e-4.
        assert!(
            (sag - predicted).norm() < 1e-3 * predicted.norm(),
            "{sag} vs {predicted}"
        );
    }

    #[test]
    fn z_starts_at_zero() {
        let chain = table1();
        let q0 = VecN::from(Q0);
        let qd0 = VecN::from([0.3, -0.5, 0.8]);
        // x0 away from the start and a moving start: ξ(0) must absorb both.
        let config = ControllerConfig::section_iv(Vector2::new(0.5, 1.9));
        let mut ctrl: ImpedanceController<3, 1> =
            ImpedanceController::new(chain, config, &q0, &qd0).expect("regular");
        let z = ctrl.residual(&q0, &qd0);
        // ξ(0) = −γ̇ − Υγ and z = γ̇ + Υγ + ξ with the same numbers: cancels to ~ulp(72·0.1).
        assert!(z.amax() < 1e-13, "z(0) = {z}");
        let out = ctrl
            .tick(&q0, &qd0, &Vector2::zeros(), &VecN::zeros(), DT)
            .expect("regular");
        assert!(out.z.amax() < 1e-13, "z(0) = {}", out.z);
        assert_eq!(ctrl.posture(), &q0);
    }

    #[test]
    fn singular_start_is_an_error_under_stop_and_finite_under_damp() {
        let chain = table1();
        let q = VecN::<3>::zeros();
        let config = ControllerConfig::section_iv(chain.tip_position(&q));
        let err = ImpedanceController::<3, 1>::new(chain.clone(), config.clone(), &q, &q)
            .expect_err("stretched arm");
        let msg = err.to_string();
        println!("{msg}");
        assert!(matches!(
            err,
            ControlError::Singular {
                what: Singularity::Condition,
                ..
            }
        ));
        assert!(
            msg.starts_with("singular configuration at q = [0, 0, 0] rad: cond(J M⁻¹ Jᵀ) = inf"),
            "{msg}"
        );
        // Nearly stretched: a finite condition number in the message.
        let q_near = VecN::<3>::from([0.0, 1e-4, 0.0]);
        let msg = ImpedanceController::<3, 1>::new(chain.clone(), config.clone(), &q_near, &q)
            .expect_err("nearly stretched")
            .to_string();
        println!("{msg}");
        assert!(
            msg.contains("cond(J M⁻¹ Jᵀ) = ") && !msg.contains("= inf"),
            "{msg}"
        );
        assert!(
            msg.contains("exceeds singularity.max_condition = 1e6"),
            "{msg}"
        );

        let mut damped = config;
        damped.singularity = SingularityPolicy::Damp { lambda: 0.05 };
        let mut ctrl = ImpedanceController::<3, 1>::new(chain.clone(), damped, &q, &q)
            .expect("Damp accepts the stretched arm");
        // A few closed-loop steps through the singularity with a tip force: torques stay finite.
        let mut s = State { q, qd: q };
        let f = Vector2::new(0.0, 10.0);
        for _ in 0..200 {
            let tau_e = -chain.jacobian(&s.q).transpose() * f;
            let out = ctrl.tick(&s.q, &s.qd, &f, &tau_e, DT).expect("damped tick");
            assert!(out.tau.iter().all(|v| v.is_finite()));
            s = rk4_step(&chain, &s, DT, &out.tau, &f).expect("SPD");
        }
        assert!(s.q.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn literal_paper_gains_stop_with_a_clear_message() {
        // Section IV as printed: Gd = 0.1 I sends the target to x0 + [200, 100] m, far out of
        // the 3.6 m reach. The Stop policy must end the run with an error, never NaN.
        let chain = table1();
        let q0 = VecN::from(Q0);
        let mut config = ControllerConfig::section_iv(chain.tip_position(&q0));
        config.target = ImpedanceTarget::isotropic(0.1, 10.0, 0.1);
        config.kv = Gain::Scalar(10.0);
        config.kq = Gain::Scalar(10.0);
        let mut ctrl: ImpedanceController<3, 1> =
            ImpedanceController::new(chain.clone(), config, &q0, &VecN::zeros()).expect("regular");
        let f = Vector2::new(20.0, 10.0);
        let mut s = State {
            q: q0,
            qd: VecN::zeros(),
        };
        let mut stopped = None;
        for k in 0..12_000 {
            let t = k as f64 * DT;
            let tau_e = -chain.jacobian(&s.q).transpose() * f;
            match ctrl.tick(&s.q, &s.qd, &f, &tau_e, DT) {
                Ok(out) => {
                    assert!(out.tau.iter().all(|v| v.is_finite()));
                    match rk4_step(&chain, &s, DT, &out.tau, &f) {
                        Some(next) => s = next,
                        None => panic!("plant failed at t = {t}"),
                    }
                }
                Err(e) => {
                    stopped = Some((t, e));
                    break;
                }
            }
        }
        let (t, e) = stopped.expect("the literal set must stop");
        println!("literal Section IV set stopped at t = {t:.3} s: {e}");
        assert!(matches!(
            e,
            ControlError::Singular { .. } | ControlError::NonFinite { .. }
        ));
    }

    #[test]
    fn wrong_sizes_and_bad_inputs() {
        let chain = irregular4();
        let q = VecN::<4>::from([0.9, 0.7, 0.6, -0.8]);
        let config = ControllerConfig::section_iv(chain.tip_position(&q));
        let err = ImpedanceController::<4, 1>::new(chain, config, &q, &VecN::zeros())
            .expect_err("R must be 2");
        assert!(matches!(err, ControlError::Dimensions { n: 4, r: 1 }));

        let q0 = VecN::from(Q0);
        let mut ctrl = section_iv_controller(&q0);
        let z = VecN::<3>::zeros();
        let f = Vector2::zeros();
        assert!(matches!(
            ctrl.tick(&q0, &z, &f, &z, 0.0),
            Err(ControlError::InvalidPeriod { .. })
        ));
        let mut bad = q0;
        bad[1] = f64::NAN;
        let msg = ctrl
            .tick(&bad, &z, &f, &z, DT)
            .expect_err("NaN q")
            .to_string();
        assert!(
            msg.starts_with("non-finite input q at q = [1.02215, NaN, -2.63142]"),
            "{msg}"
        );
        let msg = ctrl
            .tick(&q0, &z, &Vector2::new(f64::INFINITY, 0.0), &z, DT)
            .expect_err("inf f")
            .to_string();
        assert!(msg.starts_with("non-finite input f_filter"), "{msg}");
        // A failed tick does not advance ξ.
        let xi = ctrl.xi();
        let _ = ctrl.tick(&bad, &z, &Vector2::new(5.0, 0.0), &z, DT);
        assert_eq!(ctrl.xi(), xi);
    }

    #[test]
    fn xi_filter_matches_its_exact_solution_for_any_dt() {
        // ξ̇ = −Ψ ξ − Kf f with constant f from ξ(0): ξ(t) = ξ_ss + e^{−ψt}(ξ(0) − ξ_ss),
        // ξ_ss = −Ψ⁻¹ Kf f. The ZOH update is exact, so dt = 1 ms and dt = 7 ms agree.
        let q0 = VecN::from(Q0);
        let f = Vector2::new(20.0, 10.0);
        let z = VecN::<3>::zeros();
        let mut results = Vec::new();
        for (dt, steps) in [(1e-3, 70), (7e-3, 10)] {
            let mut ctrl = section_iv_controller(&q0);
            let xi0 = ctrl.xi();
            for _ in 0..steps {
                ctrl.tick(&q0, &z, &f, &z, dt).expect("regular");
            }
            let a = ctrl.factorisation().axes()[0];
            let xi_ss = -f * (a.kf / a.psi);
            let exact = xi_ss + (xi0 - xi_ss) * (-a.psi * 0.07).exp();
            // 70 updates of O(10) numbers: round-off ~1e-14.
            assert!(
                (ctrl.xi() - exact).amax() < 1e-12,
                "{} vs {exact}",
                ctrl.xi()
            );
            results.push(ctrl.xi());
        }
        assert!((results[0] - results[1]).amax() < 1e-12);
    }

    /// `cargo test --release --lib -- --ignored --nocapture tick_timing` prints ns per tick.
    #[test]
    #[ignore = "timing only; run in release"]
    fn tick_timing() {
        fn time<const N: usize, const R: usize>(
            ctrl: &mut ImpedanceController<N, R>,
            q0: VecN<N>,
        ) -> f64 {
            let n = 1_000_000;
            let qd = VecN::<N>::from_fn(|i, _| 0.1 * (i as f64 + 1.0));
            let f = Vector2::new(20.0, 10.0);
            let tau_e = VecN::<N>::from_fn(|i, _| -(i as f64));
            let mut q = q0;
            let mut acc = 0.0;
            let start = std::time::Instant::now();
            for i in 0..n {
                q[0] = q0[0] + (i % 1000) as f64 * 1e-6;
                let out = std::hint::black_box(&mut *ctrl)
                    .tick(std::hint::black_box(&q), &qd, &f, &tau_e, DT)
                    .expect("regular");
                acc += out.tau[0];
            }
            std::hint::black_box(acc);
            start.elapsed().as_nanos() as f64 / n as f64
        }
        let q0 = VecN::from(Q0);
        let t3 = time(&mut section_iv_controller(&q0), q0);
        let chain = irregular4();
        let q4 = VecN::<4>::from([0.9, 0.7, 0.6, -0.8]);
        let mut config = ControllerConfig::section_iv(chain.tip_position(&q4));
        config.kv = Gain::Scalar(20.0);
        let mut c4: ImpedanceController<4, 2> =
            ImpedanceController::new(chain, config, &q4, &VecN::zeros()).expect("regular");
        let t4 = time(&mut c4, q4);
        println!("tick: N = 3 {t3:.0} ns, N = 4 {t4:.0} ns");
    }
}
