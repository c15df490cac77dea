//! `osc-impedance`: operational-space impedance with inertia shaping and force feedback
//! (Khatib 1987; Ott 2008, ch. 3) ([`crate::control::OscImpedance`]); its registry entry.

use nalgebra::Matrix2;

use super::{BoxedLaw, ControllerSection, Law, LawContext, LawError, LawFactory, boxed};
use crate::control::OscImpedance;
use crate::control::baselines::{TASK_LAW_PARAMS, TaskLawSettings};

/// The registry entry.
pub fn law() -> Law {
    Law::new(
        "osc-impedance",
        "operational-space impedance: inertia shaping, force feedback, null-space posture PD",
        Osc,
    )
    .with_spatial(Osc)
    .with_params(&TASK_LAW_PARAMS)
    .with_compliance(compliance)
}

/// Gd⁻¹ Md Λ⁻¹: the unmeasured force passes the inertia shaping Λ Md⁻¹ the law assumes away.
fn compliance(section: &ControllerSection, lambda_inv: &Matrix2<f64>) -> Option<Matrix2<f64>> {
    Some(section.target.gd.try_inverse()? * section.target.md * lambda_inv)
}

struct Osc;

impl<const N: usize> LawFactory<N> for Osc {
    fn build(&self, ctx: &LawContext<'_, N>) -> Result<BoxedLaw<N>, LawError> {
        let settings = TaskLawSettings::from_context(ctx)?;
        let c = OscImpedance::new(ctx.model.clone(), &settings).map_err(|e| ctx.law_error(e))?;
        Ok(boxed(c))
    }
}

impl<const N: usize, const M: usize, A> super::SpatialLawFactory<N, M, A> for Osc
where
    A: crate::model::ArmModel<N, M> + Clone + Send + Sync + 'static,
{
    fn build(
        &self,
        ctx: &super::SpatialLawContext<'_, N, M, A>,
    ) -> Result<super::BoxedSpatialLaw<N, M>, LawError> {
        let settings = super::spatial::task_law_settings(ctx)?;
        let c = OscImpedance::new(ctx.model.clone(), &settings).map_err(|e| ctx.law_error(e))?;
        Ok(super::boxed_spatial(c))
    }
}
