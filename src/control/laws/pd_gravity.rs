//! `pd-gravity`: joint-space PD with gravity compensation toward the inverse-kinematics
//! posture of x0 ([`crate::control::PdGravity`]); its registry entry. Not an impedance law.

use super::{BoxedLaw, Law, LawContext, LawError, LawFactory, LawParam, boxed};
use crate::control::PdGravity;
use crate::control::baselines::{DEFAULT_KD_JOINT, DEFAULT_KP_JOINT};
use crate::control::gains::Definiteness;

/// The registry entry.
pub fn law() -> Law {
    Law::new(
        "pd-gravity",
        "joint PD with gravity compensation toward the IK posture of x0 (not an impedance law)",
        Pd,
    )
    .with_spatial(Pd)
    .with_params(&[
        LawParam::gain(
            "kp_joint",
            "N m/rad",
            Some(DEFAULT_KP_JOINT),
            "joint stiffness Kp_j, N × N",
        ),
        LawParam::gain(
            "kd_joint",
            "N m s/rad",
            Some(DEFAULT_KD_JOINT),
            "joint damping Kd_j, N × N",
        ),
    ])
    .not_an_impedance_law()
}

struct Pd;

impl<const N: usize> LawFactory<N> for Pd {
    fn build(&self, ctx: &LawContext<'_, N>) -> Result<BoxedLaw<N>, LawError> {
        let q_d = (ctx.ik_posture)().map_err(|message| LawError::Param {
            law: ctx.law.name.to_owned(),
            field: "x0".to_owned(),
            message: format!("the posture at x0: {message}"),
        })?;
        let kp = ctx.joint_gain("kp_joint", Definiteness::Positive)?;
        let kd = ctx.joint_gain("kd_joint", Definiteness::SemiPositive)?;
        let c = PdGravity::new(ctx.model.clone(), q_d, kp, kd).map_err(|e| ctx.law_error(e))?;
        Ok(boxed(c))
    }
}

impl<const N: usize, const M: usize, A> super::SpatialLawFactory<N, M, A> for Pd
where
    A: crate::model::JointModel<N> + Clone + Send + Sync + 'static,
{
    fn build(
        &self,
        ctx: &super::SpatialLawContext<'_, N, M, A>,
    ) -> Result<super::BoxedSpatialLaw<N, M>, LawError> {
        let q_d = (ctx.ik_posture)().map_err(|message| LawError::Param {
            law: ctx.law.name.to_owned(),
            field: "x0".to_owned(),
            message: format!("the posture at x0: {message}"),
        })?;
        let kp = ctx.joint_gain("kp_joint", Definiteness::Positive)?;
        let kd = ctx.joint_gain("kd_joint", Definiteness::SemiPositive)?;
        let c = PdGravity::<N, A, M>::for_task(ctx.model.clone(), q_d, kp, kd)
            .map_err(|e| ctx.law_error(e))?;
        Ok(super::boxed_spatial(c))
    }
}
