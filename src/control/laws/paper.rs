//! `paper`: the reference paper's transferred-impedance law with null-space compliance,
//! (13)–(27) ([`crate::control::ImpedanceController`]); its registry entry.

use nalgebra::Matrix2;

use super::{
    BoxedLaw, ControllerSection, GainSize, Law, LawContext, LawError, LawFactory, LawParam, boxed,
};
use crate::control::gains::{Definiteness, Gain};
use crate::control::{ControllerConfig, ImpedanceController};

/// The registry entry.
pub fn law() -> Law {
    Law::new(
        "paper",
        "the paper's transferred-impedance law with null-space compliance, (13)-(27)",
        Paper,
    )
    .with_spatial(Paper)
    .with_params(&[
        LawParam::gain("kp_ctrl", "N s/m", None, "controller gain Kp of (21), 2 × 2")
            .sized(GainSize::Task),
        LawParam::gain("kv", "N m s", None, "null-space damping Kv of (25), R × R")
            .sized(GainSize::NullSpace),
        LawParam::gain("kq", "N m/rad", None, "posture stiffness Kq of (25), N × N"),
        LawParam::other(
            "singularity",
            "singularity policy: {\"policy\": \"stop\"} (default) or {\"policy\": \"damp\", \"lambda\": 0.05}",
        ),
        LawParam::other(
            "jm_columns",
            "spatial arms: the m columns of J (0-based) forming Jm of L = [−Jm⁻¹ Jr; I]; default the best-conditioned selection at q0",
        ),
        LawParam::other(
            "discretisation",
            "how (21) is sampled: consistent (default), sampled, forward_euler, step_average",
        ),
    ])
    .needs(
        3,
        "a redundant arm (the null-space basis L = [−Jm⁻¹ Jr; I] of (3) needs R = N − 2 >= 1)",
    )
    .with_compliance(compliance)
}

/// (Kp_ctrl Υ)⁻¹ (docs/equations.md §3.4: a payload's sag is m g / (Kp_ctrl Υ)).
fn compliance(section: &ControllerSection, _lambda_inv: &Matrix2<f64>) -> Option<Matrix2<f64>> {
    let kp: Gain = serde_json::from_value(section.params.get("kp_ctrl")?.clone()).ok()?;
    let kp = kp
        .to_matrix::<2>("kp_ctrl", "", Definiteness::Positive)
        .ok()?;
    (kp * section.target.factorise().ok()?.upsilon()).try_inverse()
}

struct Paper;

/// `jm_columns` is for spatial arms: a planar arm's Jm is the paper's (the first two columns).
fn planar_jm(section: &ControllerSection) -> Result<(), LawError> {
    if section.params.contains_key("jm_columns") {
        return Err(LawError::Param {
            law: "paper".to_owned(),
            field: "jm_columns".to_owned(),
            message: "for spatial arms only; on a planar arm Jm is the first two columns of J (the paper's choice)".to_owned(),
        });
    }
    Ok(())
}

/// One impl per arm size: the law's second size is R = N − 2.
macro_rules! sizes {
    ($($n:literal => $r:literal),*) => {$(
        impl LawFactory<$n> for Paper {
            fn build(&self, ctx: &LawContext<'_, $n>) -> Result<BoxedLaw<$n>, LawError> {
                planar_jm(ctx.section)?;
                let config = ControllerConfig::from_section(ctx.section).map_err(|e| ctx.law_error(e))?;
                let c = ImpedanceController::<$n, $r>::new(ctx.model.clone(), config, &ctx.q0, &ctx.qd0)
                    .map_err(|e| ctx.law_error(e))?;
                Ok(boxed(c))
            }
        }
    )*};
}
sizes!(3 => 1, 4 => 2, 5 => 3, 6 => 4);

impl LawFactory<2> for Paper {
    fn build(&self, ctx: &LawContext<'_, 2>) -> Result<BoxedLaw<2>, LawError> {
        // Law::build refuses the size first; this is the same refusal.
        ctx.law.check_joints(2)?;
        Err(LawError::Joints {
            law: ctx.law.name.to_owned(),
            needs: "a redundant arm".to_owned(),
            n: 2,
        })
    }
}

/// The paper's settings from a spatial section: `kp_ctrl` (m × m), `kv` ((N − m) × (N − m))
/// and `kq` (N × N) required, as on planar arms; `singularity`, `discretisation` and
/// `jm_columns` optional.
fn spatial_settings<const N: usize, const R: usize, const M: usize, A>(
    ctx: &super::SpatialLawContext<'_, N, M, A>,
) -> Result<crate::control::PaperSettings<N, R, M>, LawError> {
    use crate::control::{JmChoice, JmColumns};
    let jm_columns = match ctx.param::<Vec<usize>>("jm_columns")? {
        None => JmChoice::Default,
        Some(c) => {
            let cols: [usize; M] = c.as_slice().try_into().map_err(|_| LawError::Param {
                law: ctx.law.name.to_owned(),
                field: "jm_columns".to_owned(),
                message: format!(
                    "expected {M} column indices (0-based, one per task coordinate), got {}",
                    c.len()
                ),
            })?;
            JmChoice::Columns(JmColumns::new(cols).map_err(|e| ctx.law_error(e))?)
        }
    };
    Ok(crate::control::PaperSettings {
        target: ctx.target,
        kp_ctrl: ctx.task_gain("kp_ctrl", Definiteness::Positive)?,
        kv: ctx.gain::<R>(
            "kv",
            &format!("for a {N}-joint arm with a {M}-D task (null space of dimension {R})"),
            Definiteness::Positive,
        )?,
        kq: ctx.joint_gain("kq", Definiteness::SemiPositive)?,
        x0: ctx.x0,
        posture: Some(ctx.posture),
        policy: ctx.param("singularity")?.unwrap_or_default(),
        discretisation: ctx.param("discretisation")?.unwrap_or_default(),
        jm_columns,
    })
}

/// One impl per spatial size: R = N − m.
macro_rules! spatial_sizes {
    ($($n:literal, $m:literal, $a:ty => $r:literal);*) => {$(
        impl super::SpatialLawFactory<$n, $m, $a> for Paper {
            fn build(
                &self,
                ctx: &super::SpatialLawContext<'_, $n, $m, $a>,
            ) -> Result<super::BoxedSpatialLaw<$n, $m>, LawError> {
                let settings = spatial_settings::<$n, $r, $m, $a>(ctx)?;
                let c = ImpedanceController::<$n, $r, $m, $a>::with_settings(
                    ctx.model.clone(),
                    settings,
                    &ctx.q0,
                    &ctx.qd0,
                )
                .map_err(|e| ctx.law_error(e))?;
                Ok(super::boxed_spatial(c))
            }
        }
    )*};
}
spatial_sizes!(
    7, 3, crate::model::spatial::SpatialChain<7> => 4;
    7, 6, crate::model::PoseTask<7> => 1;
    6, 3, crate::model::spatial::SpatialChain<6> => 3
);
