//! The baselines a reviewer asks for next to the paper's law, each computed from the
//! controller's own model and each realising (or, for `pd-gravity`, standing in for) the same
//! target impedance Md γ̈ + Cd γ̇ + Gd γ = f, γ = x − x0. Equations, sources and what each needs
//! measured: `docs/controllers.md`.
//!
//! Each law is written once against [`ArmModel`] with a task of dimension `M` (default 2 on
//! the planar chain; `SpatialChain` gives m = 3, the tip position): the target matrices are
//! M × M, J is M × N, the posture PD acts in the (N − M)-dimensional null space. The planar
//! numbers are those of the laws before they were generalised, bit for bit.
//!
//! Notation: Λ = Mx = (J M⁻¹ Jᵀ)⁻¹, J̄ = J# = M⁻¹ Jᵀ Λ, μ = J̄ᵀ C q̇ − Λ J̇ q̇,
//! Nᵀ = I − Jᵀ J̄ᵀ (the dynamically consistent null-space projector). The model's viscous joint
//! damping b∘q̇ is compensated by every law that compensates the bias forces.

use super::gains::{Definiteness, Gain};
use super::law::{Controller, Sensed, record_task_vector, task_channels};
use super::laws::{LawContext, LawError, LawParam};
use super::target::{IdealImpedance, TargetFactorisation};
use super::task::TaskSpace;
use super::{ControlError, ImpedanceTarget, SingularityPolicy};
use crate::model::{ArmModel, ArmTerms, JointModel, MatN, PlanarChain, VecN};
use crate::record::channels::{CONDITION, TASK_FORCE};
use crate::record::{Channel, Recorder};
use nalgebra::{SMatrix, SVector};

/// Default posture stiffness Kn of the baselines' null-space posture PD, N m/rad (× I): the
/// paper's Section IV Kq.
pub const DEFAULT_KN: f64 = 100.0;
/// Default joint damping Dn of the baselines' null-space posture PD, N m s/rad (× I).
pub const DEFAULT_DN: f64 = 300.0;
/// Default joint stiffness of `pd-gravity`, N m/rad (× I).
pub const DEFAULT_KP_JOINT: f64 = 2000.0;
/// Default joint damping of `pd-gravity`, N m s/rad (× I).
pub const DEFAULT_KD_JOINT: f64 = 1500.0;

/// A joint-space gain, validated for an N-joint arm.
///
/// # Errors
/// [`ControlError::Config`] naming `field`.
pub(crate) fn joint_gain<const N: usize>(
    gain: &Gain,
    field: &str,
    definiteness: Definiteness,
) -> Result<MatN<N>, ControlError> {
    gain.to_matrix::<N>(
        field,
        &format!("for a {N}-joint arm (one per joint)"),
        definiteness,
    )
}

fn check_finite_state<const N: usize, const M: usize>(
    s: &Sensed<N, M>,
) -> Result<(), ControlError> {
    let all = s.q.iter().chain(s.qd.iter()).chain(s.tau_e.iter());
    if all.chain(s.f.iter()).all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ControlError::NonFinite {
            what: "sensed state",
            q: s.q.iter().copied().collect(),
        })
    }
}

/// The parameters the task-space baselines read (their registry entries').
pub const TASK_LAW_PARAMS: [LawParam; 3] = [
    LawParam::gain(
        "kq",
        "N m/rad",
        Some(DEFAULT_KN),
        "posture stiffness Kn of the null-space posture PD, N × N",
    ),
    LawParam::gain(
        "dn",
        "N m s/rad",
        Some(DEFAULT_DN),
        "posture damping Dn of the null-space posture PD, N × N",
    ),
    LawParam::other(
        "singularity",
        "singularity policy of the task-space inverse (default stop)",
    ),
];

/// What the task-space baselines record: their task force and cond(J M⁻¹ Jᵀ).
#[derive(Debug, Clone, Copy, PartialEq)]
struct TaskDiagnostics<const M: usize> {
    force: SVector<f64, M>,
    condition: f64,
}

impl<const M: usize> Default for TaskDiagnostics<M> {
    fn default() -> Self {
        Self {
            force: SVector::zeros(),
            condition: 0.0,
        }
    }
}

impl<const M: usize> TaskDiagnostics<M> {
    fn record<W: Recorder>(&self, r: &mut W) {
        record_task_vector(r, &TASK_FORCE, &task_channels::TASK_FORCE, &self.force);
        r.scalar(&CONDITION, self.condition);
    }
}

/// The parts every task-space baseline shares: the model, the target, the posture PD.
#[derive(Debug, Clone)]
struct TaskLaw<const N: usize, const M: usize, A> {
    model: A,
    target: ImpedanceTarget<M>,
    x0: SVector<f64, M>,
    posture: VecN<N>,
    kn: MatN<N>,
    dn: MatN<N>,
    policy: SingularityPolicy,
    last: TaskDiagnostics<M>,
}

impl<const N: usize, const M: usize, A: ArmModel<N, M>> TaskLaw<N, M, A> {
    /// Nᵀ (Kn (q* − q) − Dn q̇): the posture PD through the dynamically consistent projector
    /// Nᵀ = I − Jᵀ J#ᵀ, so that it adds no task force (J#ᵀ Nᵀ = 0).
    fn null_torque(
        &self,
        task: &TaskSpace<N, M>,
        j: &SMatrix<f64, M, N>,
        s: &Sensed<N, M>,
    ) -> VecN<N> {
        let nt = MatN::<N>::identity() - j.transpose() * task.j_sharp.transpose();
        nt * (self.kn * (self.posture - s.q) - self.dn * s.qd)
    }

    /// The model's terms and task quantities at the sensed state.
    #[inline]
    fn evaluate(
        &self,
        s: &Sensed<N, M>,
    ) -> Result<(ArmTerms<N, M>, TaskSpace<N, M>), ControlError> {
        check_finite_state(s)?;
        let d = self.model.terms(&s.q, &s.qd);
        let task = TaskSpace::from_terms(&d, &s.q, &s.qd, &self.policy)?;
        Ok((d, task))
    }
}

/// `osc-impedance` (Khatib 1987; Ott 2008, ch. 3):
/// `τ = Jᵀ [Λ Md⁻¹ (−Cd ẋ − Gd γ) + (Λ Md⁻¹ − I) f̂ + μ] + g + b∘q̇ + Nᵀ [Kn (q* − q) − Dn q̇]`.
/// With the exact model and f̂ = f the task closed loop is the target impedance itself.
#[derive(Debug, Clone)]
pub struct OscImpedance<const N: usize, const M: usize = 2, A = PlanarChain<N>> {
    law: TaskLaw<N, M, A>,
    md_inv: SMatrix<f64, M, M>,
}

/// `jt-impedance`: `τ = g + C q̇ + b∘q̇ − Jᵀ (Gd γ + Cd ẋ) + Nᵀ [Kn (q* − q) − Dn q̇]`, with the
/// dynamically consistent Nᵀ = I − Jᵀ J̄ᵀ (the Franka example uses (J Jᵀ)⁻¹ J instead; the
/// statics are the same). No force is measured and the arm keeps its own inertia Λ.
#[derive(Debug, Clone)]
pub struct JtImpedance<const N: usize, const M: usize = 2, A = PlanarChain<N>> {
    law: TaskLaw<N, M, A>,
}

/// What the task-space baselines are configured with: the target impedance, the posture PD and
/// the singularity policy. [`TaskLawSettings::from_context`] reads it out of a scenario's
/// `controller` section, with the defaults in one place.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskLawSettings<const N: usize, const M: usize = 2> {
    /// Md, Cd, Gd.
    pub target: ImpedanceTarget<M>,
    /// The task target x0, m.
    pub x0: SVector<f64, M>,
    /// The posture q* of the null-space PD, rad.
    pub posture: VecN<N>,
    /// Posture stiffness Kn (N × N, N m/rad); the scenario's `kq`.
    pub kn: Gain,
    /// Posture damping Dn (N × N, N m s/rad); the scenario's `dn`.
    pub dn: Gain,
    /// Singularity handling of the task-space inverse.
    pub policy: SingularityPolicy,
}

impl<const N: usize> TaskLawSettings<N> {
    /// From a scenario's `controller` section: `posture` (default q0), `kq` (default
    /// [`DEFAULT_KN`] × I), `dn` (default [`DEFAULT_DN`] × I), `singularity` (default Stop).
    ///
    /// # Errors
    /// A field that does not parse, named.
    pub fn from_context(ctx: &LawContext<'_, N>) -> Result<Self, LawError> {
        Ok(TaskLawSettings {
            target: ctx.target(),
            x0: ctx.x0(),
            posture: ctx.posture()?,
            kn: ctx.param::<Gain>("kq")?.unwrap_or(Gain::Scalar(DEFAULT_KN)),
            dn: ctx.param::<Gain>("dn")?.unwrap_or(Gain::Scalar(DEFAULT_DN)),
            policy: ctx.param("singularity")?.unwrap_or_default(),
        })
    }
}

impl<const N: usize, const M: usize> TaskLawSettings<N, M> {
    /// The defaults of the registry entries with this target, x0 and posture: Kn =
    /// [`DEFAULT_KN`] × I, Dn = [`DEFAULT_DN`] × I, the Stop policy.
    pub fn new(target: ImpedanceTarget<M>, x0: SVector<f64, M>, posture: VecN<N>) -> Self {
        Self {
            target,
            x0,
            posture,
            kn: Gain::Scalar(DEFAULT_KN),
            dn: Gain::Scalar(DEFAULT_DN),
            policy: SingularityPolicy::default(),
        }
    }

    fn law<A>(&self, model: A) -> Result<TaskLaw<N, M, A>, ControlError> {
        self.target.factorise()?;
        self.policy.validate()?;
        if !self
            .x0
            .iter()
            .chain(self.posture.iter())
            .all(|v| v.is_finite())
        {
            return Err(ControlError::Config {
                field: "x0".to_owned(),
                message: "expected a finite target x0 and posture".to_owned(),
            });
        }
        Ok(TaskLaw {
            model,
            target: self.target,
            x0: self.x0,
            posture: self.posture,
            kn: joint_gain::<N>(&self.kn, "kq", Definiteness::SemiPositive)?,
            dn: joint_gain::<N>(&self.dn, "dn", Definiteness::SemiPositive)?,
            policy: self.policy,
            last: TaskDiagnostics::default(),
        })
    }
}

impl<const N: usize, const M: usize, A: ArmModel<N, M>> OscImpedance<N, M, A> {
    /// The law on `model` with these settings.
    ///
    /// # Errors
    /// A target that does not factorise, gains of the wrong size or sign.
    pub fn new(model: A, settings: &TaskLawSettings<N, M>) -> Result<Self, ControlError> {
        let md_inv = settings
            .target
            .md
            .try_inverse()
            .ok_or_else(|| ControlError::Target {
                message: "Md is singular".into(),
            })?;
        Ok(OscImpedance {
            law: settings.law(model)?,
            md_inv,
        })
    }
}

impl<const N: usize, const M: usize, A: ArmModel<N, M>> JtImpedance<N, M, A> {
    /// As [`OscImpedance::new`]; Md is not used (the arm keeps its own inertia).
    ///
    /// # Errors
    /// As [`OscImpedance::new`].
    pub fn new(model: A, settings: &TaskLawSettings<N, M>) -> Result<Self, ControlError> {
        Ok(JtImpedance {
            law: settings.law(model)?,
        })
    }
}

impl<const N: usize, const M: usize, A: ArmModel<N, M>> Controller<N, M> for OscImpedance<N, M, A> {
    type Error = ControlError;

    fn start(&mut self, _q: &VecN<N>, _qd: &VecN<N>) -> Result<(), ControlError> {
        self.law.last = TaskDiagnostics::default();
        Ok(())
    }

    fn tick(&mut self, s: &Sensed<N, M>) -> Result<VecN<N>, ControlError> {
        let l = &self.law;
        let (d, task) = l.evaluate(s)?;
        let gamma = d.x - l.x0;
        let shaping = task.mx * self.md_inv;
        let force = shaping * (-l.target.cd * d.xd - l.target.gd * gamma)
            + (shaping - SMatrix::<f64, M, M>::identity()) * s.f
            + task.mu_x;
        let tau = d.jacobian.transpose() * force
            + d.gravity
            + d.damping.component_mul(&s.qd)
            + l.null_torque(&task, &d.jacobian, s);
        self.law.last = TaskDiagnostics {
            force,
            condition: task.condition,
        };
        Ok(tau)
    }

    fn record<W: Recorder>(&self, r: &mut W) {
        self.law.last.record(r);
    }
}

impl<const N: usize, const M: usize, A: ArmModel<N, M>> Controller<N, M> for JtImpedance<N, M, A> {
    type Error = ControlError;

    fn start(&mut self, _q: &VecN<N>, _qd: &VecN<N>) -> Result<(), ControlError> {
        self.law.last = TaskDiagnostics::default();
        Ok(())
    }

    fn tick(&mut self, s: &Sensed<N, M>) -> Result<VecN<N>, ControlError> {
        let l = &self.law;
        let (d, task) = l.evaluate(s)?;
        let gamma = d.x - l.x0;
        let force = -(l.target.gd * gamma + l.target.cd * d.xd);
        let tau = d.gravity
            + d.coriolis * s.qd
            + d.damping.component_mul(&s.qd)
            + d.jacobian.transpose() * force
            + l.null_torque(&task, &d.jacobian, s);
        self.law.last = TaskDiagnostics {
            force,
            condition: task.condition,
        };
        Ok(tau)
    }

    fn record<W: Recorder>(&self, r: &mut W) {
        self.law.last.record(r);
    }
}

/// `computed-torque` in m dimensions: task-space inverse dynamics that tracks the target's
/// ideal response x_imp (driven by the measured force, as the impedance laws are):
///
///   `τ = Jᵀ [Λ (ẍ_imp + Kp (x_imp − x) + Kd (ẋ_imp − ẋ) − J̇ q̇) − f̂] + C q̇ + g + b∘q̇
///        + Nᵀ (Kn (q* − q) − Dn q̇)`.
///
/// With the exact model and f̂ = f, `ẍ = ẍ_imp + Kp e + Kd ė`, so e = x_imp − x obeys
/// `ë + Kd ė + Kp e = 0` and x follows the target (12). The same law as the registry's
/// example entry `examples/computed_torque/` (planar), written once against [`ArmModel`].
#[derive(Debug, Clone)]
pub struct ComputedTorque<const N: usize, const M: usize = 2, A = PlanarChain<N>> {
    law: TaskLaw<N, M, A>,
    ideal: IdealImpedance<M>,
    factors: TargetFactorisation<M>,
    kp: f64,
    kd: f64,
    e: SVector<f64, M>,
}

/// The tracking error x_imp − x of [`ComputedTorque`], m.
pub static TRACKING_ERROR: Channel = Channel::pair("ct_e", "ct_ex", "ct_ey", "m", "x_imp − x");

impl<const N: usize, const M: usize, A: ArmModel<N, M>> ComputedTorque<N, M, A> {
    /// The law on `model` with these settings and the tracking gains Kp (1/s², × I) and Kd
    /// (1/s, × I), each finite and > 0.
    ///
    /// # Errors
    /// As [`OscImpedance::new`]; [`ControlError::Config`] for a gain that is not finite and > 0.
    pub fn new(
        model: A,
        settings: &TaskLawSettings<N, M>,
        kp: f64,
        kd: f64,
    ) -> Result<Self, ControlError> {
        for (field, v) in [("kp", kp), ("kd", kd)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ControlError::Config {
                    field: field.to_owned(),
                    message: format!("{v}: expected a finite gain > 0"),
                });
            }
        }
        let factors = settings.target.factorise()?;
        Ok(ComputedTorque {
            law: settings.law(model)?,
            ideal: IdealImpedance::at_rest(&factors, settings.x0),
            factors,
            kp,
            kd,
            e: SVector::zeros(),
        })
    }

    /// The ideal response x_imp the law tracks.
    pub fn ideal(&self) -> &IdealImpedance<M> {
        &self.ideal
    }
}

impl<const N: usize, const M: usize, A: ArmModel<N, M>> Controller<N, M>
    for ComputedTorque<N, M, A>
{
    type Error = ControlError;

    fn start(&mut self, q: &VecN<N>, qd: &VecN<N>) -> Result<(), ControlError> {
        let t = self.law.model.terms(q, qd);
        (self.ideal.x, self.ideal.xd) = (t.x, t.xd);
        self.e = SVector::zeros();
        Ok(())
    }

    fn tick(&mut self, s: &Sensed<N, M>) -> Result<VecN<N>, ControlError> {
        let (d, task) = self.law.evaluate(s)?;
        let (x_imp, xd_imp, f) = (self.ideal.x, self.ideal.xd, &self.factors);
        let xdd_imp = f.kf() * s.f - f.kd() * xd_imp - f.kp() * (x_imp - self.ideal.x0());
        self.e = x_imp - d.x;
        let a = xdd_imp + self.e * self.kp + (xd_imp - d.xd) * self.kd - d.jacobian_dot * s.qd;
        let tau = d.jacobian.transpose() * (task.mx * a - s.f)
            + d.coriolis * s.qd
            + d.gravity
            + d.damping.component_mul(&s.qd)
            + self.law.null_torque(&task, &d.jacobian, s);
        self.ideal.step(&s.f, s.dt)?;
        self.law.last = TaskDiagnostics {
            force: task.mx * a - s.f,
            condition: task.condition,
        };
        Ok(tau)
    }

    fn record<W: Recorder>(&self, r: &mut W) {
        record_task_vector(r, &TRACKING_ERROR, &task_channels::TRACKING_ERROR, &self.e);
    }
}

/// `pd-gravity`: `τ = g + Kp_j (q_d − q) − Kd_j q̇` toward q_d, the inverse-kinematics posture of
/// x0. Not an impedance law: the tip's static compliance is J Kp_j⁻¹ Jᵀ at q_d.
///
/// Written once against [`JointModel`]: the registry builds it on the planar chain (the
/// default `A`), and it runs as well on a [`crate::model::spatial::SpatialChain`]. `M` is only
/// the task dimension of the [`Sensed`] it is given (it reads no task quantity); build it with
/// [`PdGravity::new`] for the planar loop (M = 2) or [`PdGravity::for_task`] for another.
#[derive(Debug, Clone)]
pub struct PdGravity<const N: usize, A: JointModel<N> = PlanarChain<N>, const M: usize = 2> {
    model: A,
    q_d: VecN<N>,
    kp: MatN<N>,
    kd: MatN<N>,
    task: std::marker::PhantomData<[f64; M]>,
}

impl<const N: usize, A: JointModel<N>> PdGravity<N, A> {
    /// The law on `model` toward `q_d` with joint gains Kp_j (positive definite) and Kd_j
    /// (checked by the caller, e.g. [`LawContext::joint_gain`]).
    ///
    /// # Errors
    /// A non-finite `q_d`.
    pub fn new(model: A, q_d: VecN<N>, kp: MatN<N>, kd: MatN<N>) -> Result<Self, ControlError> {
        Self::for_task(model, q_d, kp, kd)
    }
}

impl<const N: usize, A: JointModel<N>, const M: usize> PdGravity<N, A, M> {
    /// As [`PdGravity::new`], for a loop whose [`Sensed`] carries an M-dimensional force.
    ///
    /// # Errors
    /// A non-finite `q_d`.
    pub fn for_task(
        model: A,
        q_d: VecN<N>,
        kp: MatN<N>,
        kd: MatN<N>,
    ) -> Result<Self, ControlError> {
        if !q_d.iter().all(|v| v.is_finite()) {
            return Err(ControlError::NonFinite {
                what: "pd-gravity target posture",
                q: q_d.iter().copied().collect(),
            });
        }
        Ok(PdGravity {
            model,
            q_d,
            kp,
            kd,
            task: std::marker::PhantomData,
        })
    }

    /// The target posture q_d, rad.
    pub fn target_posture(&self) -> &VecN<N> {
        &self.q_d
    }
}

impl<const N: usize, const M: usize, A: JointModel<N>> Controller<N, M> for PdGravity<N, A, M> {
    type Error = ControlError;

    fn start(&mut self, _q: &VecN<N>, _qd: &VecN<N>) -> Result<(), ControlError> {
        Ok(())
    }

    fn tick(&mut self, s: &Sensed<N, M>) -> Result<VecN<N>, ControlError> {
        check_finite_state(s)?;
        Ok(self.model.gravity_torque(&s.q) + self.kp * (self.q_d - s.q) - self.kd * s.qd)
    }
}
