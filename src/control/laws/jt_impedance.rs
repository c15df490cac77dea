//! `jt-impedance`: Jacobian-transpose impedance, no inertia shaping, no force measurement
//! ([`crate::control::JtImpedance`]); its registry entry.

use nalgebra::Matrix2;

use super::{BoxedLaw, ControllerSection, Law, LawContext, LawError, LawFactory, boxed};
use crate::control::JtImpedance;
use crate::control::baselines::{TASK_LAW_PARAMS, TaskLawSettings};

/// The registry entry.
pub fn law() -> Law {
    Law::new(
        "jt-impedance",
        "Jacobian-transpose impedance: no inertia shaping, no force measurement",
        Jt,
    )
    .with_spatial(Jt)
    .with_params(&TASK_LAW_PARAMS)
    .with_compliance(compliance)
}

/// Gd⁻¹: the stiffness Jᵀ Gd γ alone resists a static force.
fn compliance(section: &ControllerSection, _lambda_inv: &Matrix2<f64>) -> Option<Matrix2<f64>> {
    section.target.gd.try_inverse()
}

struct Jt;

impl<const N: usize> LawFactory<N> for Jt {
    fn build(&self, ctx: &LawContext<'_, N>) -> Result<BoxedLaw<N>, LawError> {
        let settings = TaskLawSettings::from_context(ctx)?;
        let c = JtImpedance::new(ctx.model.clone(), &settings).map_err(|e| ctx.law_error(e))?;
        Ok(boxed(c))
    }
}

impl<const N: usize, const M: usize, A> super::SpatialLawFactory<N, M, A> for Jt
where
    A: crate::model::ArmModel<N, M> + Clone + Send + Sync + 'static,
{
    fn build(
        &self,
        ctx: &super::SpatialLawContext<'_, N, M, A>,
    ) -> Result<super::BoxedSpatialLaw<N, M>, LawError> {
        let settings = super::spatial::task_law_settings(ctx)?;
        let c = JtImpedance::new(ctx.model.clone(), &settings).map_err(|e| ctx.law_error(e))?;
        Ok(super::boxed_spatial(c))
    }
}
