//! The spatial side of the registry: how a [`Law`] entry builds its law for a spatial arm
//! (N = 7 or 6 joints) with a 3-D tip position task (m = 3, on [`SpatialChain`]) or a 6-D
//! pose task (m = 6, on [`PoseTask`]). One entry per law still: an entry gains a spatial
//! factory with [`Law::with_spatial`]; an entry without one says so by name when asked
//! ([`LawError::NotSpatial`]).
//!
//! The spatial `controller` section ([`SpatialSection`]) is the planar one with vectors of the
//! task's length (x0: 3 or 6 values) and gains sized by the task (m × m), the null space
//! ((N − m) × (N − m)) and the joints (N × N).

use std::any::Any;
use std::sync::Arc;

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::{Law, LawError};
use crate::control::gains::{Definiteness, Gain};
use crate::control::law::Controller;
use crate::control::{ControlError, ImpedanceTarget};
use crate::model::spatial::SpatialChain;
use crate::model::{PoseTask, VecN};

/// The (joints, task dimension) pairs the registry builds spatial laws for.
pub const SPATIAL_SIZES: [(usize, usize); 3] = [(7, 3), (7, 6), (6, 3)];

/// The `controller` section of a spatial scenario: which law runs, the target impedance, the
/// task target and the law's own fields.
///
/// JSON: `{"kind": "osc-impedance", "target": {"md": 0.5, "cd": 60, "gd": 400}, "x0": [0.3,
/// 0, 0.5], "kq": [...], ...}`. `target`'s gains are m × m (a number × I, m diagonal values
/// or m rows); x0 has m values (position, m; for the pose task then the orientation φ, rad,
/// relative to the tip's orientation at the initial state); `posture` N angles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpatialSection {
    /// The law's registered name; default `paper`.
    #[serde(default = "super::default_kind")]
    pub kind: String,
    /// The impedance target (12), checked once the task dimension is known.
    pub target: serde_json::Value,
    /// The task target x0 (m values); default the task coordinates at the initial state.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x0: Option<Vec<f64>>,
    /// The posture q* of the null-space (or joint) posture term, rad; default q0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub posture: Option<Vec<f64>>,
    /// The laws' own fields, as written.
    #[serde(flatten)]
    pub params: serde_json::Map<String, serde_json::Value>,
}

/// What a spatial law is built from.
pub struct SpatialLawContext<'a, const N: usize, const M: usize, A> {
    /// The controller's own model with the task (never the plant's).
    pub model: &'a A,
    /// Initial joint angles, rad.
    pub q0: VecN<N>,
    /// Initial joint velocities, rad/s.
    pub qd0: VecN<N>,
    /// The section.
    pub section: &'a SpatialSection,
    /// The target impedance, checked.
    pub target: ImpedanceTarget<M>,
    /// The task target x0.
    pub x0: SVector<f64, M>,
    /// The posture q* (the section's, else q0), checked.
    pub posture: VecN<N>,
    /// The joint posture that puts the controller model's task at x0 (spatial IK seeded at
    /// the initial state), for laws that need one.
    pub ik_posture: &'a dyn Fn() -> Result<VecN<N>, crate::invalid::Invalid>,
    /// The law being built.
    pub law: &'a Law,
}

impl<const N: usize, const M: usize, A> std::fmt::Debug for SpatialLawContext<'_, N, M, A> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpatialLawContext")
            .field("law", &self.law.name)
            .field("q0", &self.q0)
            .finish_non_exhaustive()
    }
}

impl<const N: usize, const M: usize, A> SpatialLawContext<'_, N, M, A> {
    fn reader(&self) -> super::ParamReader<'_> {
        super::ParamReader {
            law: self.law,
            params: &self.section.params,
        }
    }

    /// A parameter as written, deserialized (`None` when absent).
    ///
    /// # Errors
    /// [`LawError::Param`] naming the field.
    pub fn param<T: serde::de::DeserializeOwned>(&self, name: &str) -> Result<Option<T>, LawError> {
        self.reader().param(name)
    }

    /// A number parameter (its registered default when absent), checked finite.
    ///
    /// # Errors
    /// [`LawError::Param`] naming the field.
    pub fn number(&self, name: &str) -> Result<f64, LawError> {
        self.reader().number(name)
    }

    /// A D × D gain (`context` says where D comes from), its registered default × I when
    /// absent.
    ///
    /// # Errors
    /// [`LawError::Param`] naming the field; a missing required gain.
    pub fn gain<const D: usize>(
        &self,
        name: &str,
        context: &str,
        definiteness: Definiteness,
    ) -> Result<SMatrix<f64, D, D>, LawError> {
        self.reader().gain(name, context, definiteness)
    }

    /// A joint-space gain (N × N).
    ///
    /// # Errors
    /// As [`SpatialLawContext::gain`].
    pub fn joint_gain(
        &self,
        name: &str,
        definiteness: Definiteness,
    ) -> Result<SMatrix<f64, N, N>, LawError> {
        self.gain::<N>(
            name,
            &format!("for a {N}-joint arm (one per joint)"),
            definiteness,
        )
    }

    /// A task-space gain (m × m).
    ///
    /// # Errors
    /// As [`SpatialLawContext::gain`].
    pub fn task_gain(
        &self,
        name: &str,
        definiteness: Definiteness,
    ) -> Result<SMatrix<f64, M, M>, LawError> {
        self.gain::<M>(name, &crate::control::target::task_context(M), definiteness)
    }

    /// `error` from building the law, attributed to it; a configuration error names its field.
    pub fn law_error(&self, error: ControlError) -> LawError {
        self.reader().law_error(error)
    }
}

/// A spatial law as the loop runs it: boxed once per run.
pub type BoxedSpatialLaw<const N: usize, const M: usize> = Box<dyn super::DynController<N, M>>;

/// Boxes a spatial [`Controller`] for a factory to return.
pub fn boxed_spatial<const N: usize, const M: usize, C>(controller: C) -> BoxedSpatialLaw<N, M>
where
    C: Controller<N, M> + Send + 'static,
    C::Error: Send + Sync,
{
    Box::new(controller)
}

/// Builds a law for an N-joint spatial arm with an M-dimensional task on the model `A`
/// ([`SpatialChain`] for m = 3, [`PoseTask`] for m = 6).
pub trait SpatialLawFactory<const N: usize, const M: usize, A>: Send + Sync + 'static {
    /// The law for this run.
    ///
    /// # Errors
    /// [`LawError`] for parameters the law refuses.
    fn build(
        &self,
        ctx: &SpatialLawContext<'_, N, M, A>,
    ) -> Result<BoxedSpatialLaw<N, M>, LawError>;
}

/// Every size in [`SPATIAL_SIZES`]: what [`Law::with_spatial`] needs of a factory.
pub trait SpatialSizes:
    SpatialLawFactory<7, 3, SpatialChain<7>>
    + SpatialLawFactory<7, 6, PoseTask<7>>
    + SpatialLawFactory<6, 3, SpatialChain<6>>
{
}
impl<F> SpatialSizes for F where
    F: SpatialLawFactory<7, 3, SpatialChain<7>>
        + SpatialLawFactory<7, 6, PoseTask<7>>
        + SpatialLawFactory<6, 3, SpatialChain<6>>
{
}

/// The spatial factories of an entry, `Arc<dyn SpatialLawFactory<N, M, A>>` per size.
pub(super) type SpatialFactories = Vec<((usize, usize), Box<dyn Any + Send + Sync>)>;

/// The factories of `factory` for every size in [`SPATIAL_SIZES`].
pub(super) fn factories<F: SpatialSizes>(factory: F) -> SpatialFactories {
    let f = Arc::new(factory);
    vec![
        (
            (7, 3),
            Box::new(f.clone() as Arc<dyn SpatialLawFactory<7, 3, SpatialChain<7>>>),
        ),
        (
            (7, 6),
            Box::new(f.clone() as Arc<dyn SpatialLawFactory<7, 6, PoseTask<7>>>),
        ),
        (
            (6, 3),
            Box::new(f as Arc<dyn SpatialLawFactory<6, 3, SpatialChain<6>>>),
        ),
    ]
}

impl Law {
    /// The same entry, also buildable on spatial arms by `factory`.
    pub fn with_spatial<F: SpatialSizes>(mut self, factory: F) -> Self {
        self.spatial = factories(factory);
        self
    }

    /// Whether the law runs on spatial arms.
    pub fn runs_spatially(&self) -> bool {
        !self.spatial.is_empty()
    }

    /// Builds the law for an N-joint spatial arm with an M-dimensional task.
    ///
    /// # Errors
    /// [`LawError::NotSpatial`] naming the law when it has no spatial factory;
    /// [`LawError::Joints`] for a size it is not built for; the factory's errors.
    pub fn build_spatial<const N: usize, const M: usize, A: 'static>(
        &self,
        ctx: &SpatialLawContext<'_, N, M, A>,
    ) -> Result<BoxedSpatialLaw<N, M>, LawError> {
        if !self.runs_spatially() {
            return Err(LawError::NotSpatial {
                law: self.name.to_owned(),
                spatial: super::all()
                    .iter()
                    .filter(|l| l.runs_spatially())
                    .map(|l| l.name)
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        }
        let factory = self
            .spatial
            .iter()
            .find(|(size, _)| *size == (N, M))
            .and_then(|(_, f)| f.downcast_ref::<Arc<dyn SpatialLawFactory<N, M, A>>>())
            .ok_or_else(|| LawError::Joints {
                law: self.name.to_owned(),
                needs: format!(
                    "a spatial arm and task of (joints, task dimension) {}",
                    SPATIAL_SIZES
                        .iter()
                        .map(|(n, m)| format!("({n}, {m})"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                n: N,
            })?;
        factory.build(ctx)
    }
}

/// The task-space baselines' settings from a spatial section: target, x0, posture, `kq`
/// (default [`crate::control::baselines::DEFAULT_KN`] × I), `dn` (default
/// [`crate::control::baselines::DEFAULT_DN`] × I), `singularity` (default stop).
///
/// # Errors
/// A field that does not parse, named.
pub fn task_law_settings<const N: usize, const M: usize, A>(
    ctx: &SpatialLawContext<'_, N, M, A>,
) -> Result<crate::control::TaskLawSettings<N, M>, LawError> {
    use crate::control::baselines::{DEFAULT_DN, DEFAULT_KN};
    Ok(crate::control::TaskLawSettings {
        target: ctx.target,
        x0: ctx.x0,
        posture: ctx.posture,
        kn: ctx.param::<Gain>("kq")?.unwrap_or(Gain::Scalar(DEFAULT_KN)),
        dn: ctx.param::<Gain>("dn")?.unwrap_or(Gain::Scalar(DEFAULT_DN)),
        policy: ctx.param("singularity")?.unwrap_or_default(),
    })
}
