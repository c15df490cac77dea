//! `computed-torque`: task-space inverse dynamics that tracks the target's ideal response x_imp
//! (driven by the measured force, as the impedance laws are), from the controller's own model:
//!
//!   τ = Jᵀ [Λ (ẍ_imp + Kp (x_imp − x) + Kd (ẋ_imp − ẋ) − J̇ q̇) − f̂] + C q̇ + g + b∘q̇
//!       + Nᵀ (Kn (q* − q) − Dn q̇),
//!
//! Nᵀ = I − Jᵀ J#ᵀ the dynamically consistent projector. With a perfect model ẍ = ẍ_imp +
//! Kp e + Kd ė, so e = x_imp − x obeys ë + Kd ė + Kp e = 0; an unmeasured static force f_u
//! leaves x − x_imp = Kp⁻¹ Λ⁻¹ f_u (the entry's compliance).

use cosim::prelude::*;
use nalgebra::Vector2;

/// The registry entry: parameters, compliance, factory.
pub fn law() -> Law {
    Law::new(
        "computed-torque",
        "task-space computed torque tracking x_imp (example law)",
        Factory,
    )
    .with_spatial(Factory)
    .with_params(&[
        LawParam::number("kp", "1/s²", 400.0, "tracking stiffness Kp (× I)"),
        LawParam::number("kd", "1/s", 40.0, "tracking damping Kd (× I)"),
        LawParam::gain("kq", "N m/rad", Some(100.0), "posture stiffness Kn, N × N"),
        LawParam::gain("dn", "N m s/rad", Some(300.0), "posture damping Dn, N × N"),
        LawParam::other("singularity", "singularity policy of Λ (default stop)"),
    ])
    // Kp⁻¹ Λ⁻¹.
    .with_compliance(|section, lambda_inv| {
        let kp = section.params.get("kp").map_or(Some(400.0), |v| v.as_f64());
        Some(lambda_inv / kp?)
    })
}

struct Factory;

impl<const N: usize> LawFactory<N> for Factory {
    fn build(&self, ctx: &LawContext<'_, N>) -> Result<BoxedLaw<N>, LawError> {
        let target = ctx.target().factorise().map_err(|e| ctx.law_error(e))?;
        Ok(boxed(ComputedTorque {
            model: ctx.model.clone(),
            ideal: IdealImpedance::at_rest(&target, ctx.x0()),
            target,
            gains: [ctx.number("kp")?, ctx.number("kd")?],
            kn: ctx.joint_gain("kq", Definiteness::SemiPositive)?,
            dn: ctx.joint_gain("dn", Definiteness::SemiPositive)?,
            posture: ctx.posture()?,
            policy: ctx.param("singularity")?.unwrap_or_default(),
            e: Vector2::zeros(),
        }))
    }
}

/// On spatial arms the library's m-dimensional form of the same law
/// ([`cosim::control::ComputedTorque`]), with the same parameters.
impl<const N: usize, const M: usize, A> SpatialLawFactory<N, M, A> for Factory
where
    A: ArmModel<N, M> + Clone + Send + Sync + 'static,
{
    fn build(
        &self,
        ctx: &SpatialLawContext<'_, N, M, A>,
    ) -> Result<BoxedSpatialLaw<N, M>, LawError> {
        let settings = cosim::control::laws::spatial::task_law_settings(ctx)?;
        let c = cosim::control::ComputedTorque::new(
            ctx.model.clone(),
            &settings,
            ctx.number("kp")?,
            ctx.number("kd")?,
        )
        .map_err(|e| ctx.law_error(e))?;
        Ok(boxed_spatial(c))
    }
}

/// The law's state: its model, x_imp, the target's Kf = Md⁻¹, Kd, Kp (14) and its gains.
pub struct ComputedTorque<const N: usize> {
    model: PlanarChain<N>,
    ideal: IdealImpedance,
    target: TargetFactorisation,
    gains: [f64; 2],
    kn: MatN<N>,
    dn: MatN<N>,
    posture: VecN<N>,
    policy: SingularityPolicy,
    e: Vector2<f64>,
}

static TRACKING_ERROR: Channel = Channel::pair("ct_e", "ct_ex", "ct_ey", "m", "x_imp − x");

impl<const N: usize> Controller<N> for ComputedTorque<N> {
    type Error = ControlError;

    fn start(&mut self, q: &VecN<N>, qd: &VecN<N>) -> Result<(), ControlError> {
        let kin = self.model.dynamics(q, qd).kin;
        (self.ideal.x, self.ideal.xd) = (kin.x, kin.xd);
        Ok(())
    }

    fn tick(&mut self, s: &Sensed<N>) -> Result<VecN<N>, ControlError> {
        let d = self.model.dynamics(&s.q, &s.qd);
        let task = TaskSpace::new(&d, &s.q, &s.qd, &self.policy)?;
        let (x_imp, xd_imp, j, t) = (self.ideal.x, self.ideal.xd, d.kin.jacobian, &self.target);
        let xdd_imp = t.kf() * s.f - t.kd() * xd_imp - t.kp() * (x_imp - self.ideal.x0());
        self.e = x_imp - d.kin.x;
        let [kp, kd] = self.gains;
        let a = xdd_imp + kp * self.e + kd * (xd_imp - d.kin.xd) - d.kin.jacobian_dot * s.qd;
        let nt = MatN::<N>::identity() - j.transpose() * task.j_sharp.transpose();
        let tau = j.transpose() * (task.mx * a - s.f)
            + d.coriolis * s.qd
            + d.gravity
            + d.damping.component_mul(&s.qd)
            + nt * (self.kn * (self.posture - s.q) - self.dn * s.qd);
        self.ideal.step(&s.f, s.dt)?;
        Ok(tau)
    }

    fn record<W: Recorder>(&self, r: &mut W) {
        r.vector(&TRACKING_ERROR, &self.e);
    }
}
