//! The registry of control laws: one [`Law`] entry per law (its name, what it is, the
//! parameters it reads from the scenario's `controller` section, how it is built, whether it
//! realises the target impedance, its predicted static compliance, the arm sizes it runs on).
//! The command line, scenario checks, studies, reports and docs read the entries; nothing else
//! lists the laws. The shipped laws are the lines of [`builtins`]; a user's binary adds its own
//! with [`register`] before handing over to [`crate::cli::main`].
//!
//! A law is built once per run, for the arm size N of the scenario, by its [`LawFactory`], and
//! runs boxed ([`BoxedLaw`]): one virtual call per tick, measured free against the loop's cost
//! (`cosim bench`).

use std::any::Any;
use std::sync::{Arc, LazyLock, RwLock};

use nalgebra::{Matrix2, SMatrix, Vector2};
use serde::{Deserialize, Serialize};

use super::gains::{Definiteness, Gain};
use super::law::{Controller, Sensed};
use super::{ControlError, ImpedanceTarget};
use crate::model::{PlanarChain, VecN};
use crate::record::{Channel, Recorder};

pub mod jt_impedance;
pub mod osc_impedance;
pub mod paper;
pub mod pd_gravity;
pub mod spatial;

pub use spatial::{
    BoxedSpatialLaw, SPATIAL_SIZES, SpatialLawContext, SpatialLawFactory, SpatialSection,
    SpatialSizes, boxed_spatial,
};

/// The shipped laws, in the order help and docs list them: one line per law.
fn builtins() -> Vec<Law> {
    vec![
        paper::law(),
        osc_impedance::law(),
        jt_impedance::law(),
        pd_gravity::law(),
    ]
}

/// Fewest and most joints of a planar arm the harness builds laws for.
pub const JOINTS: std::ops::RangeInclusive<usize> = 2..=6;

/// The scenario's `controller` section as every law sees it: which law runs, the target
/// impedance every law is measured against, and the law's own parameters.
///
/// JSON: `{"kind": "paper", "target": {...}, "x0": [0.4, 2.0], "posture": [...], ...}`; the
/// other fields are the laws' own (`kp_ctrl`, `kv`, `kq` for the paper's law, `kp`, `kd` for
/// computed-torque, ...). A field no registered law reads is refused, naming the chosen law's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerSection {
    /// The law's registered name (`cosim run --help` lists them); default `paper`.
    #[serde(default = "default_kind")]
    pub kind: String,
    /// The impedance target (12): Md, Cd, Gd. Every law is measured against it (x_imp, e, w).
    pub target: ImpedanceTarget,
    /// The fixed task target x0 (12), in the arm's plane, m.
    pub x0: [f64; 2],
    /// Posture q* of the null-space (or joint) posture term, rad; defaults to the initial
    /// configuration.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub posture: Option<Vec<f64>>,
    /// The laws' own fields, as written.
    #[serde(flatten)]
    pub params: serde_json::Map<String, serde_json::Value>,
}

pub(crate) fn default_kind() -> String {
    "paper".to_owned()
}

impl ControllerSection {
    /// Sets a law parameter to `value` (× I for a gain).
    pub fn set_number(&mut self, name: &str, value: f64) {
        self.params
            .insert(name.to_owned(), serde_json::json!(value));
    }
}

/// What a law parameter is, for its checks and for whether a study can vary it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    /// A gain matrix ([`Gain`]: a number × I, a diagonal or rows); a number varies it × I.
    Gain,
    /// A number.
    Number,
    /// Anything else (an object or a name), checked by the law.
    Other,
}

/// The size of a gain parameter on an N-joint arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GainSize {
    /// One per task coordinate (2 × 2).
    Task,
    /// One per joint (N × N).
    Joints,
    /// One per null-space coordinate ((N − 2) × (N − 2)).
    NullSpace,
}

impl GainSize {
    /// The dimension on an N-joint arm, and where it comes from (for messages).
    pub fn of(self, n: usize) -> (usize, String) {
        match self {
            GainSize::Task => (2, "(one per task coordinate x, y)".to_owned()),
            GainSize::Joints => (n, format!("for a {n}-joint arm (one per joint)")),
            GainSize::NullSpace => {
                let r = n.saturating_sub(2);
                (
                    r,
                    format!("for a {n}-joint arm (null space of dimension {r})"),
                )
            }
        }
    }
}

/// One parameter a law reads from the `controller` section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawParam {
    /// JSON field name (a study varies it as `controller.NAME`).
    pub name: &'static str,
    /// SI unit.
    pub unit: &'static str,
    /// What it is, in the paper's vocabulary.
    pub meaning: &'static str,
    /// The default (a gain's is × I); `None`: required, or not a number.
    pub default: Option<f64>,
    /// Gain, number or other.
    pub kind: ParamKind,
    /// A gain's size (ignored for the other kinds).
    pub size: GainSize,
}

impl LawParam {
    /// A joint-space gain matrix parameter (N × N) with a default of `default` × I (`None`:
    /// required); [`LawParam::sized`] for another size.
    pub const fn gain(
        name: &'static str,
        unit: &'static str,
        default: Option<f64>,
        meaning: &'static str,
    ) -> Self {
        LawParam {
            name,
            unit,
            meaning,
            default,
            kind: ParamKind::Gain,
            size: GainSize::Joints,
        }
    }

    /// The same gain with another size.
    pub const fn sized(self, size: GainSize) -> Self {
        LawParam { size, ..self }
    }

    /// A number with a default of `default`.
    pub const fn number(
        name: &'static str,
        unit: &'static str,
        default: f64,
        meaning: &'static str,
    ) -> Self {
        LawParam {
            name,
            unit,
            meaning,
            default: Some(default),
            kind: ParamKind::Number,
            size: GainSize::Joints,
        }
    }

    /// A parameter the law checks itself (an object, a choice).
    pub const fn other(name: &'static str, meaning: &'static str) -> Self {
        LawParam {
            name,
            unit: "",
            meaning,
            default: None,
            kind: ParamKind::Other,
            size: GainSize::Joints,
        }
    }

    /// Whether a study can vary it (a gain or a number).
    pub fn numeric(&self) -> bool {
        self.kind != ParamKind::Other
    }
}

/// What a law is built from: the controller's own model, the initial state, the `controller`
/// section, and the scenario's inverse-kinematics posture of x0 when the law asks for it.
pub struct LawContext<'a, const N: usize> {
    /// The controller's own model of the arm (never the plant's).
    pub model: &'a PlanarChain<N>,
    /// Initial joint angles, rad.
    pub q0: VecN<N>,
    /// Initial joint velocities, rad/s.
    pub qd0: VecN<N>,
    /// The `controller` section.
    pub section: &'a ControllerSection,
    /// The posture that puts the model's tip at x0 on the scenario's IK branch.
    pub ik_posture: &'a dyn Fn() -> Result<VecN<N>, crate::invalid::Invalid>,
    /// The law being built (for messages).
    pub law: &'a Law,
}

impl<const N: usize> std::fmt::Debug for LawContext<'_, N> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LawContext")
            .field("law", &self.law.name)
            .field("q0", &self.q0)
            .field("section", &self.section)
            .finish_non_exhaustive()
    }
}

impl<const N: usize> LawContext<'_, N> {
    /// The impedance target Md, Cd, Gd.
    pub fn target(&self) -> ImpedanceTarget {
        self.section.target
    }

    /// The task target x0, m.
    pub fn x0(&self) -> Vector2<f64> {
        Vector2::from(self.section.x0)
    }

    /// The posture q*: the section's `posture` (checked: N finite angles), else q0.
    ///
    /// # Errors
    /// [`LawError::Param`] naming `posture`.
    pub fn posture(&self) -> Result<VecN<N>, LawError> {
        match &self.section.posture {
            None => Ok(self.q0),
            Some(p) if p.len() != N => Err(self.param_error(
                "posture",
                format!(
                    "expected {N} joint angles for a {N}-joint arm, got {}",
                    p.len()
                ),
            )),
            Some(p) => match p.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                Some((i, v)) => Err(self.param_error(
                    "posture",
                    format!("joint {i} = {v}: expected a finite angle in rad"),
                )),
                None => Ok(VecN::<N>::from_column_slice(p)),
            },
        }
    }

    /// A parameter as written, deserialized (`None` when absent).
    ///
    /// # Errors
    /// [`LawError::Param`] naming the field and serde's reason.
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

    /// A D × D gain parameter (`default` × I when absent), checked for size, symmetry and
    /// `definiteness`; `context` says where D comes from ("one per joint").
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

    /// A joint-space gain (N × N, one per joint).
    ///
    /// # Errors
    /// As [`LawContext::gain`].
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

    /// `error` (from building the law) attributed to this law; a configuration error names
    /// its field of the `controller` section.
    pub fn law_error(&self, error: ControlError) -> LawError {
        self.reader().law_error(error)
    }

    fn param_error(&self, field: &str, message: String) -> LawError {
        self.reader().param_error(field, message)
    }

    fn reader(&self) -> ParamReader<'_> {
        ParamReader {
            law: self.law,
            params: &self.section.params,
        }
    }
}

/// Reads a law's own fields out of its scenario section, with the registered defaults and
/// errors naming the law and the field: what the planar and the spatial build contexts share.
#[derive(Clone, Copy)]
pub(crate) struct ParamReader<'a> {
    /// The law being built.
    pub(crate) law: &'a Law,
    /// The section's law fields, as written.
    pub(crate) params: &'a serde_json::Map<String, serde_json::Value>,
}

impl ParamReader<'_> {
    pub(crate) fn param_error(&self, field: &str, message: String) -> LawError {
        LawError::Param {
            law: self.law.name.to_owned(),
            field: field.to_owned(),
            message,
        }
    }

    pub(crate) fn param<T: serde::de::DeserializeOwned>(
        &self,
        name: &str,
    ) -> Result<Option<T>, LawError> {
        match self.params.get(name) {
            None => Ok(None),
            Some(v) => T::deserialize(v)
                .map(Some)
                .map_err(|e| self.param_error(name, e.to_string())),
        }
    }

    pub(crate) fn number(&self, name: &str) -> Result<f64, LawError> {
        let v = match self.param::<f64>(name)? {
            Some(v) => v,
            None => self
                .law
                .param(name)
                .and_then(|p| p.default)
                .ok_or_else(|| self.param_error(name, "missing; this law requires it".into()))?,
        };
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.param_error(name, format!("{v}: expected a finite number")))
        }
    }

    pub(crate) fn gain<const D: usize>(
        &self,
        name: &str,
        context: &str,
        definiteness: Definiteness,
    ) -> Result<SMatrix<f64, D, D>, LawError> {
        let gain = match self.param::<Gain>(name)? {
            Some(g) => g,
            None => match self.law.param(name).and_then(|p| p.default) {
                Some(d) => Gain::Scalar(d),
                None => {
                    return Err(self.param_error(name, "missing; this law requires it".into()));
                }
            },
        };
        gain.to_matrix::<D>(name, context, definiteness)
            .map_err(|e| self.law_error(e))
    }

    pub(crate) fn law_error(&self, error: ControlError) -> LawError {
        match error {
            ControlError::Config { field, message } => self.param_error(&field, message),
            error => LawError::Control {
                law: self.law.name.to_owned(),
                source: error,
            },
        }
    }
}

/// Why a law cannot be built, or failed at a tick.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LawError {
    /// A parameter of the `controller` section is wrong or missing.
    #[error("controller.{field}: {message} ({law})")]
    Param {
        /// The law.
        law: String,
        /// The field.
        field: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// The arm has a size the law does not run on.
    #[error("{law} needs {needs}; the arm has {n} joints")]
    Joints {
        /// The law.
        law: String,
        /// Its requirement, e.g. "a redundant arm (at least 3 joints)".
        needs: String,
        /// The arm's joints.
        n: usize,
    },
    /// The law's own validation or computation failed.
    #[error("controller {law}: {source}")]
    Control {
        /// The law.
        law: String,
        /// Why.
        source: ControlError,
    },
    /// The law has no spatial form (yet).
    #[error("{law} does not run on spatial arms; the laws that do: {spatial}")]
    NotSpatial {
        /// The law.
        law: String,
        /// The registered laws that run on spatial arms, comma-separated.
        spatial: String,
    },
    /// A user law's own error.
    #[error("{0}")]
    Other(Box<dyn std::error::Error + Send + Sync + 'static>),
}

/// A name that is not registered.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown controller '{name}'; expected one of {}", .known.join(", "))]
pub struct UnknownLaw {
    /// The name given.
    pub name: String,
    /// The registered names.
    pub known: Vec<&'static str>,
}

/// Why a law could not be registered.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RegistryError {
    /// The name is taken.
    #[error("a controller named '{0}' is already registered")]
    Duplicate(String),
    /// The name is not a lower-case word with dashes (it is typed on command lines and in
    /// JSON).
    #[error("controller name '{0}': expected lower-case letters, digits and '-'")]
    BadName(String),
}

/// Builds a law for an N-joint arm. Implement it for every N with one generic impl
/// (`impl<const N: usize> LawFactory<N> for MyLaw`), or per size when the law's types need a
/// second size (the paper's R = N − 2).
pub trait LawFactory<const N: usize>: Send + Sync + 'static {
    /// The law for this run.
    ///
    /// # Errors
    /// [`LawError`] for parameters the law refuses.
    fn build(&self, ctx: &LawContext<'_, N>) -> Result<BoxedLaw<N>, LawError>;
}

/// Every size in [`JOINTS`]: what [`Law::new`] needs of a factory.
pub trait AnySize:
    LawFactory<2> + LawFactory<3> + LawFactory<4> + LawFactory<5> + LawFactory<6>
{
}
impl<F> AnySize for F where
    F: LawFactory<2> + LawFactory<3> + LawFactory<4> + LawFactory<5> + LawFactory<6>
{
}

/// A law as the loop runs it: boxed once per run.
pub type BoxedLaw<const N: usize> = Box<dyn DynController<N>>;

/// Boxes a [`Controller`] for a factory to return.
pub fn boxed<const N: usize, C>(controller: C) -> BoxedLaw<N>
where
    C: Controller<N> + Send + 'static,
    C::Error: Send + Sync,
{
    Box::new(controller)
}

/// [`Controller`] with its error and recorder erased, so laws of different types share one
/// entry point. Every `Controller` is one (M: the task dimension, 2 for planar arms).
pub trait DynController<const N: usize, const M: usize = 2>: Send {
    /// [`Controller::start`].
    ///
    /// # Errors
    /// The law's error, boxed.
    fn start_dyn(&mut self, q: &VecN<N>, qd: &VecN<N>) -> Result<(), LawError>;
    /// [`Controller::tick`].
    ///
    /// # Errors
    /// The law's error, boxed.
    fn tick_dyn(&mut self, sensed: &Sensed<N, M>) -> Result<VecN<N>, LawError>;
    /// [`Controller::record`].
    fn record_dyn(&self, recorder: &mut dyn Recorder);
}

impl<const N: usize, const M: usize, C> DynController<N, M> for C
where
    C: Controller<N, M> + Send,
    C::Error: Send + Sync,
{
    fn start_dyn(&mut self, q: &VecN<N>, qd: &VecN<N>) -> Result<(), LawError> {
        self.start(q, qd).map_err(|e| LawError::Other(Box::new(e)))
    }
    #[inline]
    fn tick_dyn(&mut self, sensed: &Sensed<N, M>) -> Result<VecN<N>, LawError> {
        self.tick(sensed).map_err(|e| LawError::Other(Box::new(e)))
    }
    #[inline]
    fn record_dyn(&self, recorder: &mut dyn Recorder) {
        self.record(&mut DynRecorder(recorder));
    }
}

/// A `&mut dyn Recorder` as a sized [`Recorder`].
struct DynRecorder<'a>(&'a mut dyn Recorder);

impl Recorder for DynRecorder<'_> {
    #[inline]
    fn record(&mut self, channel: &'static Channel, values: &[f64]) {
        self.0.record(channel, values);
    }
}

impl<const N: usize, const M: usize> Controller<N, M> for Box<dyn DynController<N, M>> {
    type Error = LawError;

    fn start(&mut self, q: &VecN<N>, qd: &VecN<N>) -> Result<(), LawError> {
        self.as_mut().start_dyn(q, qd)
    }
    #[inline]
    fn tick(&mut self, sensed: &Sensed<N, M>) -> Result<VecN<N>, LawError> {
        self.as_mut().tick_dyn(sensed)
    }
    #[inline]
    fn record<W: Recorder>(&self, recorder: &mut W) {
        self.as_ref().record_dyn(recorder);
    }
}

/// The static compliance C_s of a law: the steady-state tip error under an unmeasured static
/// task force f_u is C_s f_u. Given the section and Λ⁻¹ = J M⁻¹ Jᵀ of the controller's model at
/// the final configuration.
pub type Compliance = fn(&ControllerSection, &Matrix2<f64>) -> Option<Matrix2<f64>>;

/// One control law: what the registry knows of it.
pub struct Law {
    /// Registered name (JSON `kind`, `--controller`).
    pub name: &'static str,
    /// One line: what the law is.
    pub summary: &'static str,
    /// The parameters it reads beside `target`, `x0` and `posture`.
    pub params: Vec<LawParam>,
    /// Whether it realises the scenario's target impedance (else the impedance criteria do
    /// not apply to it, only stability).
    pub realises_target: bool,
    /// Fewest joints it runs on, and why (`None`: any arm in [`JOINTS`]).
    pub needs: Option<(usize, &'static str)>,
    /// Its predicted static compliance, where it has one.
    pub compliance: Option<Compliance>,
    /// `Arc<dyn LawFactory<N>>` at index N.
    factories: Vec<Option<Box<dyn Any + Send + Sync>>>,
    /// The spatial factories ([`Law::with_spatial`]); empty: planar only.
    spatial: spatial::SpatialFactories,
}

impl std::fmt::Debug for Law {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Law")
            .field("name", &self.name)
            .field("summary", &self.summary)
            .field("params", &self.params)
            .field("realises_target", &self.realises_target)
            .field("needs", &self.needs)
            .finish_non_exhaustive()
    }
}

impl Law {
    /// A law named `name` built by `factory`; it realises the target impedance, runs on any
    /// arm, reads no parameters and has no predicted compliance until the builder methods say
    /// otherwise.
    pub fn new<F: AnySize>(name: &'static str, summary: &'static str, factory: F) -> Self {
        let f = Arc::new(factory);
        let mut factories: Vec<Option<Box<dyn Any + Send + Sync>>> = Vec::new();
        factories.resize_with(*JOINTS.end() + 1, || None);
        factories[2] = Some(Box::new(f.clone() as Arc<dyn LawFactory<2>>));
        factories[3] = Some(Box::new(f.clone() as Arc<dyn LawFactory<3>>));
        factories[4] = Some(Box::new(f.clone() as Arc<dyn LawFactory<4>>));
        factories[5] = Some(Box::new(f.clone() as Arc<dyn LawFactory<5>>));
        factories[6] = Some(Box::new(f as Arc<dyn LawFactory<6>>));
        Law {
            name,
            summary,
            params: Vec::new(),
            realises_target: true,
            needs: None,
            compliance: None,
            factories,
            spatial: Vec::new(),
        }
    }

    /// The parameters it reads.
    pub fn with_params(mut self, params: &[LawParam]) -> Self {
        self.params = params.to_vec();
        self
    }

    /// It does not realise the target impedance (a joint-space law).
    pub fn not_an_impedance_law(mut self) -> Self {
        self.realises_target = false;
        self
    }

    /// It needs at least `joints` joints, for the reason `why`.
    pub fn needs(mut self, joints: usize, why: &'static str) -> Self {
        self.needs = Some((joints, why));
        self
    }

    /// Its predicted static compliance.
    pub fn with_compliance(mut self, compliance: Compliance) -> Self {
        self.compliance = Some(compliance);
        self
    }

    /// The parameter `name`, if the law reads it.
    pub fn param(&self, name: &str) -> Option<&LawParam> {
        self.params.iter().find(|p| p.name == name)
    }

    /// Whether it runs on an arm with `n` joints.
    ///
    /// # Errors
    /// [`LawError::Joints`] naming the law and what it needs.
    pub fn check_joints(&self, n: usize) -> Result<(), LawError> {
        let (min, why) = self.needs.unwrap_or((*JOINTS.start(), "a planar arm"));
        if n < min || !JOINTS.contains(&n) {
            return Err(LawError::Joints {
                law: self.name.to_owned(),
                needs: format!("{why}: {min} to {} joints", JOINTS.end()),
                n,
            });
        }
        Ok(())
    }

    /// Checks the section's fields: each is `target`, `x0`, `posture`, `kind` or a parameter of
    /// some registered law (a field only another law reads is for that law, in a comparison);
    /// the law's parameters without a default are present.
    ///
    /// # Errors
    /// [`LawError::Param`] naming the field and the law's known ones.
    pub fn check_section(&self, section: &ControllerSection) -> Result<(), LawError> {
        self.check_params(&section.params)
    }

    /// [`Law::check_section`] on a section's law fields (`params`, without `kind`, `target`,
    /// `x0`, `posture`), planar or spatial.
    ///
    /// # Errors
    /// As [`Law::check_section`].
    pub fn check_params(
        &self,
        params: &serde_json::Map<String, serde_json::Value>,
    ) -> Result<(), LawError> {
        let known = || {
            let mut k: Vec<&str> = vec!["kind", "target", "x0", "posture"];
            k.extend(self.params.iter().map(|p| p.name));
            k.join(", ")
        };
        let everyone = all();
        for field in params.keys() {
            if !everyone.iter().any(|l| l.param(field).is_some()) {
                return Err(LawError::Param {
                    law: self.name.to_owned(),
                    field: field.clone(),
                    message: format!("unknown field; {} reads {}", self.name, known()),
                });
            }
        }
        for p in &self.params {
            let required = p.kind == ParamKind::Gain && p.default.is_none();
            if required && !params.contains_key(p.name) {
                return Err(LawError::Param {
                    law: self.name.to_owned(),
                    field: p.name.to_owned(),
                    message: format!("missing; {} requires it ({})", self.name, p.meaning),
                });
            }
        }
        Ok(())
    }

    /// The fields of the section this law does not read (they are other laws').
    pub fn ignored_fields(&self, section: &ControllerSection) -> Vec<String> {
        section
            .params
            .keys()
            .filter(|k| self.param(k).is_none())
            .cloned()
            .collect()
    }

    /// Builds the law for an N-joint arm.
    ///
    /// # Errors
    /// [`LawError::Joints`] for an arm it does not run on; the factory's errors.
    pub fn build<const N: usize>(&self, ctx: &LawContext<'_, N>) -> Result<BoxedLaw<N>, LawError> {
        self.check_joints(N)?;
        let factory = self
            .factories
            .get(N)
            .and_then(Option::as_ref)
            .and_then(|f| f.downcast_ref::<Arc<dyn LawFactory<N>>>())
            .ok_or_else(|| LawError::Joints {
                law: self.name.to_owned(),
                needs: format!("{} to {} joints", JOINTS.start(), JOINTS.end()),
                n: N,
            })?;
        factory.build(ctx)
    }
}

/// Checks the shape of every gain in the section for an N-joint arm, whichever law reads it
/// (a ragged or mis-sized gain of another law is an error in the file, not something to ignore).
///
/// # Errors
/// [`LawError::Param`] naming the field.
pub fn check_shapes(section: &ControllerSection, n: usize) -> Result<(), LawError> {
    let everyone = all();
    for (field, value) in &section.params {
        let Some((law, p)) = everyone.iter().find_map(|l| {
            l.param(field)
                .filter(|p| p.kind == ParamKind::Gain)
                .map(|p| (l.name, *p))
        }) else {
            continue;
        };
        let param_error = |message: String| LawError::Param {
            law: law.to_owned(),
            field: field.clone(),
            message,
        };
        let gain: Gain =
            serde_json::from_value(value.clone()).map_err(|e| param_error(e.to_string()))?;
        let (d, context) = p.size.of(n);
        gain.check_shape(field, d, &context).map_err(|e| match e {
            ControlError::Config { message, .. } => param_error(message),
            e => param_error(e.to_string()),
        })?;
    }
    Ok(())
}

static REGISTRY: LazyLock<RwLock<Vec<Arc<Law>>>> =
    LazyLock::new(|| RwLock::new(builtins().into_iter().map(Arc::new).collect()));

/// Registers a law beside the shipped ones, for every command and study of this process.
///
/// # Errors
/// [`RegistryError`] for a taken or malformed name.
pub fn register(law: Law) -> Result<(), RegistryError> {
    let ok = !law.name.is_empty()
        && law
            .name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-');
    if !ok {
        return Err(RegistryError::BadName(law.name.to_owned()));
    }
    let mut laws = REGISTRY.write().unwrap_or_else(|e| e.into_inner());
    if laws.iter().any(|l| l.name == law.name) {
        return Err(RegistryError::Duplicate(law.name.to_owned()));
    }
    laws.push(Arc::new(law));
    Ok(())
}

/// Every registered law, the shipped ones first.
pub fn all() -> Vec<Arc<Law>> {
    REGISTRY.read().unwrap_or_else(|e| e.into_inner()).clone()
}

/// Every registered name, in [`all`]'s order.
pub fn names() -> Vec<&'static str> {
    all().iter().map(|l| l.name).collect()
}

/// The law registered as `name`.
///
/// # Errors
/// [`UnknownLaw`] listing the registered names.
pub fn find(name: &str) -> Result<Arc<Law>, UnknownLaw> {
    all()
        .into_iter()
        .find(|l| l.name == name)
        .ok_or_else(|| UnknownLaw {
            name: name.to_owned(),
            known: names(),
        })
}

/// The laws as help text: `name  summary` per line.
pub fn help_text() -> String {
    all()
        .iter()
        .map(|l| format!("  {:<16} {}", l.name, l.summary))
        .collect::<Vec<_>>()
        .join("\n")
}
