//! The scenario file's schema: what a run is made of, as JSON (unknown fields rejected), with
//! its defaults. Range checks against the model happen in [`super::resolve`].

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::error::{ScenarioError, parse_json};
use crate::control::ControllerSection;
use crate::forces::ForceProfile;
use crate::mj::Integrator;
pub use crate::model::Elbow;
pub use crate::sim::FilterForce;
use crate::study::perturb::Perturbation;

/// A scenario as written in JSON. See `scenarios/paper.json` for a complete example.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free text shown in reports.
    #[serde(default)]
    pub description: String,
    /// The MuJoCo plant.
    pub plant: PlantSpec,
    /// The controller's own model: `"from-mjcf"` (read out of the plant MJCF: a matched
    /// model), `"table1"` (the paper's Table I preset), or a path to a parameter JSON file.
    #[serde(default = "default_controller_model")]
    pub controller_model: String,
    /// Initial configuration: joint angles, or a tip position solved by inverse kinematics.
    pub initial: InitialSpec,
    /// Controller gains, impedance target, target position x0, posture, singularity policy.
    pub controller: ControllerSection,
    /// External forces on the arm.
    #[serde(default)]
    pub forces: Vec<ForceSpec>,
    /// Which measured force drives the ξ-filter (15): `"tip"` (default; the force measured at
    /// the end-effector) or `"all"` (the paper's fe = J#ᵀ τe, which lets a push elsewhere on
    /// the arm move the tip as if it acted there). The external torque of all forces enters
    /// (21) in both cases.
    #[serde(default)]
    pub filter_force: FilterForce,
    /// Simulated time (s), > 0.
    pub duration: f64,
    /// Physics time step (s); default: the model's `timestep`.
    #[serde(default)]
    pub physics_dt: Option<f64>,
    /// Control period (s), a whole multiple of the physics step (zero-order hold in between);
    /// default: the physics step.
    #[serde(default)]
    pub control_period: Option<f64>,
    /// Gravity in the plane (the model's gravity, default) or none (a horizontal plane). The
    /// controller model gets the same gravity.
    #[serde(default = "default_true")]
    pub gravity: bool,
    /// Integrator override: `"euler"`, `"rk4"` or `"implicit"`; default: the model's.
    #[serde(default)]
    pub integrator: Option<Integrator>,
    /// Plant parameters changed in memory after loading the MJCF (the plant changed).
    #[serde(default, skip_serializing_if = "Perturbation::is_identity")]
    pub plant_perturbation: Perturbation,
    /// The same changes applied to the controller's own model (the model is wrong).
    #[serde(default, skip_serializing_if = "Perturbation::is_identity")]
    pub controller_perturbation: Perturbation,
    /// Actuation delay: the torque computed at tick k is applied from tick k + delay_ticks on
    /// (before that, the first computed torque is held).
    #[serde(default)]
    pub delay_ticks: usize,
    /// Actuator saturation |τ_i| <= limit (N m): one number for every joint (`300`, or `[300]`)
    /// or a list with one value per joint.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "number_or_list"
    )]
    pub torque_limit: Option<Vec<f64>>,
    /// Classification thresholds for sweeps, margins and comparisons of this scenario
    /// ([`super::criteria`]); a `--criteria` file overrides them field by field.
    #[serde(default, skip_serializing_if = "super::criteria::Criteria::is_empty")]
    pub criteria: super::criteria::Criteria,
    /// Whether the harness knows the actuators' own limits (`ctrlrange` / `forcerange` of the
    /// plant's motors, default true): the actuation stage then clamps to them, so the torque
    /// the controller's observer is told was applied is the one MuJoCo applies. With false,
    /// only MuJoCo clamps: the controller believes its command was applied (the log's
    /// `tauapp` is what MuJoCo applied either way).
    #[serde(default = "default_true")]
    pub actuator_limits_known: bool,
    /// Refuse to run when the plant has features the controller's model lacks (the pre-run
    /// report of what the controller does not know; also `cosim run --strict`).
    #[serde(default)]
    pub strict: bool,
    /// Seeded Gaussian measurement noise on what the controller sees.
    #[serde(default, skip_serializing_if = "Noise::is_none")]
    pub noise: Noise,
    /// Errors of the plant's motors that the controller does not know (a torque-constant error
    /// and torque ripple): the plant gets `gain` × the torque the actuation stage lets through,
    /// plus seeded Gaussian noise, clamped again to the actuation range.
    #[serde(default, skip_serializing_if = "MotorError::is_none")]
    pub motor_error: MotorError,
    /// Where the controller's force measurement comes from.
    #[serde(default)]
    pub measurement: Measurement,
    /// The extra experiments run after the scenario (realized impedance, null-space audit).
    #[serde(default)]
    pub analysis: Analysis,
    /// Variants of the same run with other forces (the force-level comparison of Figs. 6-7):
    /// each is run in its own sub-directory and the runs are compared in one figure.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variants: Vec<Variant>,
}

/// A field written as one number or as a list of numbers (read as a list of one or more).
fn number_or_list<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Vec<f64>>, D::Error> {
    struct NumberOrList;
    impl<'de> serde::de::Visitor<'de> for NumberOrList {
        type Value = Vec<f64>;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("a number (every joint) or a list of numbers (one per joint)")
        }
        fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Vec<f64>, E> {
            Ok(vec![v])
        }
        fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Vec<f64>, E> {
            Ok(vec![v as f64])
        }
        fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Vec<f64>, E> {
            Ok(vec![v as f64])
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<f64>, A::Error> {
            let mut v = Vec::new();
            while let Some(x) = seq.next_element::<f64>()? {
                v.push(x);
            }
            Ok(v)
        }
    }
    d.deserialize_any(NumberOrList).map(Some)
}

/// Seeded Gaussian noise (standard deviations) added to the controller's measurements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Noise {
    /// PRNG seed (ChaCha8): the same seed gives the same run.
    #[serde(default)]
    pub seed: u64,
    /// On each joint angle (rad).
    #[serde(default)]
    pub q: f64,
    /// On each joint velocity (rad/s).
    #[serde(default)]
    pub qd: f64,
    /// On each component of the measured force (N) and, through Jᵀ, the external torque, for
    /// `measurement` `exact` and `sensor` (before its low-pass). Refused with the observer,
    /// which measures no force: its estimate sees the noise on q and q̇.
    #[serde(default)]
    pub force: f64,
}

impl Noise {
    /// Whether no noise is added.
    pub fn is_none(&self) -> bool {
        self.q == 0.0 && self.qd == 0.0 && self.force == 0.0
    }
}

/// Errors of the plant's motors (`motor_error`): applied = clamp(gain · τ + n), n ~ N(0, noise²)
/// per joint and tick, drawn from the noise seed's own stream (so adding motor noise does not
/// change the measurement noise's draws).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorError {
    /// Delivered torque over commanded torque (1: exact; > 0).
    #[serde(default = "one")]
    pub gain: f64,
    /// Standard deviation of the torque noise on each joint (N m, >= 0).
    #[serde(default)]
    pub noise: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for MotorError {
    fn default() -> Self {
        MotorError {
            gain: 1.0,
            noise: 0.0,
        }
    }
}

impl MotorError {
    /// Whether the motors deliver exactly what they are told.
    pub fn is_none(&self) -> bool {
        self.gain == 1.0 && self.noise == 0.0
    }
}

/// The force the controller sees.
///
/// JSON: `{"kind": "exact"}` (default: the applied forces, exactly), `{"kind": "sensor",
/// "sensor": "tip_force"}` (a MuJoCo `<force>` sensor on a body at the tip: the contact force of
/// a wall, for example), `{"kind": "observer", "gain": 50}` (a generalized-momentum observer on
/// the controller's analytic model, gain in 1/s: no force sensor at all).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Measurement {
    /// The applied forces, exactly.
    #[default]
    Exact,
    /// A MuJoCo force sensor: the force the tip body's parent exerts on it, in the sensor site's
    /// frame; its negative, rotated to the world, is the force on the robot (the sensor body is
    /// a massless marker).
    Sensor {
        /// Sensor name in the MJCF.
        sensor: String,
        /// Cut-off of a first-order low-pass filter on the reading (Hz); none by default. In
        /// contact with a stiff environment the force the controller cancels through (21) closes
        /// a loop of gain one around the contact stiffness, delayed by a tick: unfiltered, that
        /// loop chatters; a low-pass is what real force-controlled arms do.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        cutoff: Option<f64>,
    },
    /// A generalized-momentum observer on the controller's model.
    Observer {
        /// Observer bandwidth (1/s), > 0.
        gain: f64,
    },
}

fn default_true_bool() -> bool {
    true
}

fn default_probe_force() -> f64 {
    10.0
}

/// The extra experiments of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Analysis {
    /// Identify the stiffness and damping the arm shows under force steps at the tip.
    #[serde(default = "default_true_bool")]
    pub realized_impedance: bool,
    /// Push the elbow and measure how far the tip drifts while the null space moves, and how far
    /// the posture drifts without any force.
    #[serde(default = "default_true_bool")]
    pub null_space_audit: bool,
    /// Magnitude of the probe forces (N).
    #[serde(default = "default_probe_force")]
    pub probe_force: f64,
}

impl Analysis {
    /// Whether any probe is asked for.
    pub fn any(&self) -> bool {
        self.realized_impedance || self.null_space_audit
    }
}

impl Default for Analysis {
    fn default() -> Self {
        Analysis {
            realized_impedance: true,
            null_space_audit: true,
            probe_force: default_probe_force(),
        }
    }
}

/// One variant of a scenario: a label and the forces that replace the scenario's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Shown in legends and used (slugified) as the sub-directory name.
    pub label: String,
    /// The forces of this variant.
    pub forces: Vec<ForceSpec>,
}

impl Variant {
    /// File-system-safe form of the label.
    pub fn slug(&self) -> String {
        slug(&self.label)
    }
}

/// File-system-safe form of a label: ASCII letters, digits, `-` and `.`; runs of anything else
/// become one `_`.
pub fn slug(label: &str) -> String {
    let mut s = String::with_capacity(label.len());
    for c in label.chars() {
        if c.is_ascii_alphanumeric() || c == '-' || c == '.' {
            s.push(c);
        } else if !s.ends_with('_') {
            s.push('_');
        }
    }
    s.trim_matches('_').to_string()
}

fn default_controller_model() -> String {
    "from-mjcf".to_string()
}

fn default_true() -> bool {
    true
}

fn default_tip_site() -> String {
    "tip".to_string()
}

/// The plant model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// MJCF file, relative to the scenario file.
    pub model: String,
    /// End-effector site.
    #[serde(default = "default_tip_site")]
    pub tip_site: String,
}

/// Initial configuration: exactly one of `q` or `tip`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// Joint angles (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q: Option<Vec<f64>>,
    /// Joint velocities (rad/s); default zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qd: Option<Vec<f64>>,
    /// Tip position (m, in the chain's plane coordinates: world (x, y) for hinges about +z,
    /// see `mjcf::Plane`), solved by IK with the directions of links 3..n fixed to
    /// `distal_angles` and the elbow branch `elbow`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip: Option<[f64; 2]>,
    /// IK elbow branch (default `positive`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elbow: Option<Elbow>,
    /// Directions (rad, from the plane's first axis, +x for the x-y plane) of links 3..n for
    /// the IK: the direction of each link's segment from its joint to the next (for links laid
    /// along their frame's x axis, the absolute link angle); default all 0 (the distal links
    /// along the first axis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distal_angles: Option<Vec<f64>>,
}

/// One external force.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceSpec {
    /// Where it acts: `"tip"` (the end-effector) or the name of a body, at whose centre of mass
    /// it acts (MuJoCo's `xfrc_applied` convention; planar3 has the marker bodies `ee` and
    /// `elbow`).
    #[serde(default = "default_at")]
    pub at: String,
    /// The force over time.
    pub profile: ForceProfile,
}

fn default_at() -> String {
    "tip".to_string()
}

impl Scenario {
    /// Reads and parses a scenario file (range checks happen in [`Scenario::resolve`]).
    ///
    /// # Errors
    /// [`ScenarioError::Io`] or [`ScenarioError::Parse`].
    pub fn from_file(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = crate::io::input::read_text(path).map_err(|error| ScenarioError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        Scenario::from_json(&text, path)
    }

    /// Parses scenario JSON; `path` names it in errors.
    ///
    /// # Errors
    /// [`ScenarioError::Parse`].
    pub fn from_json(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        if super::spatial::is_spatial(text) {
            return Err(ScenarioError::Invalid {
                path: path.to_path_buf(),
                field: "task".to_owned(),
                message: "a spatial scenario (docs/spatial.md): `cosim run` runs it; this command runs planar scenarios only so far".to_owned(),
            });
        }
        parse_json(text, path)
    }
}
