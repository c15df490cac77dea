//! The baselines a reviewer asks for next to the paper's law, each computed from the
//! controller's own model and each realising (or, for `pd-gravity`, standing in for) the same
//! target impedance Md γ̈ + Cd γ̇ + Gd γ = f, γ = x − x0. Equations, sources and what each needs
//! measured: `docs/controllers.md`.
//!
//! Notation: Λ = Mx = (J M⁻¹ Jᵀ)⁻¹, J̄ = J# = M⁻¹ Jᵀ Λ, μ = J̄ᵀ C q̇ − Λ J̇ q̇,
//! Nᵀ = I − Jᵀ J̄ᵀ (the dynamically consistent null-space projector). The model's viscous joint
//! damping b∘q̇ is compensated by every law that compensates the bias forces.

use super::gains::{Definiteness, Gain};
use super::law::{Controller, Sensed};
use super::laws::{LawContext, LawError, LawParam};
use super::task::TaskSpace;
use super::{ControlError, ImpedanceTarget, SingularityPolicy};
use crate::model::{JointModel, MatN, PlanarChain, VecN};
use crate::record::Recorder;
use crate::record::channels::{CONDITION, TASK_FORCE};
use nalgebra::{Matrix2, Vector2};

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

fn check_finite_state<const N: usize>(s: &Sensed<N>) -> Result<(), ControlError> {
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
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct TaskDiagnostics {
    force: Vector2<f64>,
    condition: f64,
}

impl TaskDiagnostics {
    fn record<W: Recorder>(&self, r: &mut W) {
        r.vector(&TASK_FORCE, &self.force);
        r.scalar(&CONDITION, self.condition);
    }
}

/// The parts every task-space baseline shares: the model, the target, the posture PD.
#[derive(Debug, Clone)]
struct TaskLaw<const N: usize> {
    model: PlanarChain<N>,
    target: ImpedanceTarget,
    x0: Vector2<f64>,
    posture: VecN<N>,
    kn: MatN<N>,
    dn: MatN<N>,
    policy: SingularityPolicy,
    last: TaskDiagnostics,
}

impl<const N: usize> TaskLaw<N> {
    /// Nᵀ (Kn (q* − q) − Dn q̇): the posture PD through the dynamically consistent projector.
    fn null_torque(
        &self,
        task: &TaskSpace<N>,
        j: &nalgebra::SMatrix<f64, 2, N>,
        s: &Sensed<N>,
    ) -> VecN<N> {
        let nt = MatN::<N>::identity() - j.transpose() * task.j_sharp.transpose();
        nt * (self.kn * (self.posture - s.q) - self.dn * s.qd)
    }
}

/// `osc-impedance` (Khatib 1987; Ott 2008, ch. 3):
/// `τ = Jᵀ [Λ Md⁻¹ (−Cd ẋ − Gd γ) + (Λ Md⁻¹ − I) f̂ + μ] + g + b∘q̇ + Nᵀ [Kn (q* − q) − Dn q̇]`.
/// With the exact model and f̂ = f the task closed loop is the target impedance itself.
#[derive(Debug, Clone)]
pub struct OscImpedance<const N: usize> {
    law: TaskLaw<N>,
    md_inv: Matrix2<f64>,
}

/// `jt-impedance`: `τ = g + C q̇ + b∘q̇ − Jᵀ (Gd γ + Cd ẋ) + Nᵀ [Kn (q* − q) − Dn q̇]`, with the
/// dynamically consistent Nᵀ = I − Jᵀ J̄ᵀ (the Franka example uses (J Jᵀ)⁻¹ J instead; the
/// statics are the same). No force is measured and the arm keeps its own inertia Λ.
#[derive(Debug, Clone)]
pub struct JtImpedance<const N: usize> {
    law: TaskLaw<N>,
}

/// What the task-space baselines are configured with: the target impedance, the posture PD and
/// the singularity policy. [`TaskLawSettings::from_config`] reads it out of a scenario's
/// `controller` section, with the defaults in one place.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskLawSettings<const N: usize> {
    /// Md, Cd, Gd.
    pub target: ImpedanceTarget,
    /// The task target x0, m.
    pub x0: Vector2<f64>,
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

    fn law(&self, model: PlanarChain<N>) -> Result<TaskLaw<N>, ControlError> {
        self.target.factorise()?;
        self.policy.validate()?;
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

impl<const N: usize> OscImpedance<N> {
    /// The law on `model` with these settings.
    ///
    /// # Errors
    /// A target that does not factorise, gains of the wrong size or sign.
    pub fn new(model: PlanarChain<N>, settings: &TaskLawSettings<N>) -> Result<Self, ControlError> {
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

impl<const N: usize> JtImpedance<N> {
    /// As [`OscImpedance::new`]; Md is not used (the arm keeps its own inertia).
    ///
    /// # Errors
    /// As [`OscImpedance::new`].
    pub fn new(model: PlanarChain<N>, settings: &TaskLawSettings<N>) -> Result<Self, ControlError> {
        Ok(JtImpedance {
            law: settings.law(model)?,
        })
    }
}

impl<const N: usize> Controller<N> for OscImpedance<N> {
    type Error = ControlError;

    fn start(&mut self, _q: &VecN<N>, _qd: &VecN<N>) -> Result<(), ControlError> {
        self.law.last = TaskDiagnostics::default();
        Ok(())
    }

    fn tick(&mut self, s: &Sensed<N>) -> Result<VecN<N>, ControlError> {
        check_finite_state(s)?;
        let l = &self.law;
        let d = l.model.dynamics(&s.q, &s.qd);
        let task = TaskSpace::new(&d, &s.q, &s.qd, &l.policy)?;
        let gamma = d.kin.x - l.x0;
        let shaping = task.mx * self.md_inv;
        let force = shaping * (-l.target.cd * d.kin.xd - l.target.gd * gamma)
            + (shaping - Matrix2::identity()) * s.f
            + task.mu_x;
        let tau = d.kin.jacobian.transpose() * force
            + d.gravity
            + d.damping.component_mul(&s.qd)
            + l.null_torque(&task, &d.kin.jacobian, s);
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

impl<const N: usize> Controller<N> for JtImpedance<N> {
    type Error = ControlError;

    fn start(&mut self, _q: &VecN<N>, _qd: &VecN<N>) -> Result<(), ControlError> {
        self.law.last = TaskDiagnostics::default();
        Ok(())
    }

    fn tick(&mut self, s: &Sensed<N>) -> Result<VecN<N>, ControlError> {
        check_finite_state(s)?;
        let l = &self.law;
        let d = l.model.dynamics(&s.q, &s.qd);
        let task = TaskSpace::new(&d, &s.q, &s.qd, &l.policy)?;
        let gamma = d.kin.x - l.x0;
        let force = -(l.target.gd * gamma + l.target.cd * d.kin.xd);
        let tau = d.gravity
            + d.coriolis * s.qd
            + d.damping.component_mul(&s.qd)
            + d.kin.jacobian.transpose() * force
            + l.null_torque(&task, &d.kin.jacobian, s);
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

/// `pd-gravity`: `τ = g + Kp_j (q_d − q) − Kd_j q̇` toward q_d, the inverse-kinematics posture of
/// x0. Not an impedance law: the tip's static compliance is J Kp_j⁻¹ Jᵀ at q_d.
///
/// Written once against [`JointModel`]: the registry builds it on the planar chain (the
/// default `A`), and it runs as well on a [`crate::model::spatial::SpatialChain`].
#[derive(Debug, Clone)]
pub struct PdGravity<const N: usize, A: JointModel<N> = PlanarChain<N>> {
    model: A,
    q_d: VecN<N>,
    kp: MatN<N>,
    kd: MatN<N>,
}

impl<const N: usize, A: JointModel<N>> PdGravity<N, A> {
    /// The law on `model` toward `q_d` with joint gains Kp_j (positive definite) and Kd_j
    /// (checked by the caller, e.g. [`LawContext::joint_gain`]).
    ///
    /// # Errors
    /// A non-finite `q_d`.
    pub fn new(model: A, q_d: VecN<N>, kp: MatN<N>, kd: MatN<N>) -> Result<Self, ControlError> {
        if !q_d.iter().all(|v| v.is_finite()) {
            return Err(ControlError::NonFinite {
                what: "pd-gravity target posture",
                q: q_d.iter().copied().collect(),
            });
        }
        Ok(PdGravity { model, q_d, kp, kd })
    }

    /// The target posture q_d, rad.
    pub fn target_posture(&self) -> &VecN<N> {
        &self.q_d
    }
}

impl<const N: usize, A: JointModel<N>> Controller<N> for PdGravity<N, A> {
    type Error = ControlError;

    fn start(&mut self, _q: &VecN<N>, _qd: &VecN<N>) -> Result<(), ControlError> {
        Ok(())
    }

    fn tick(&mut self, s: &Sensed<N>) -> Result<VecN<N>, ControlError> {
        check_finite_state(s)?;
        Ok(self.model.gravity_torque(&s.q) + self.kp * (self.q_d - s.q) - self.kd * s.qd)
    }
}
