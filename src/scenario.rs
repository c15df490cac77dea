//! Scenario files: everything one co-simulation run needs, as JSON (unknown fields rejected,
//! every field checked, errors naming the file and the field).
//!
//! Paths inside a scenario (the plant model, a controller parameter file) are relative to the
//! scenario file's own directory, so a scenario runs the same from any working directory.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::analytic::ChainParams;
use crate::control::ControllerConfig;
use crate::forces::ForceProfile;
use crate::mj::{Integrator, MjError, Model, ObjKind};
use crate::mjcf::{MjcfChain, from_mjcf};
use crate::perturb::Perturbation;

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
    pub controller: ControllerConfig,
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
    /// Actuator saturation |τ_i| <= limit (N m): one value for every joint or one per joint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_limit: Option<Vec<f64>>,
    /// Seeded Gaussian measurement noise on what the controller sees.
    #[serde(default, skip_serializing_if = "Noise::is_none")]
    pub noise: Noise,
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
    /// On each component of the measured force (N) and, through Jᵀ, the external torque.
    #[serde(default)]
    pub force: f64,
}

impl Noise {
    /// Whether no noise is added.
    pub fn is_none(&self) -> bool {
        self.q == 0.0 && self.qd == 0.0 && self.force == 0.0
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

/// Elbow branch of the inverse kinematics: the sign of the angle from link 1's direction to
/// link 2's (for Table I, the sign of q2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Elbow {
    /// q2 > 0 (counter-clockwise bend), the notes' Section IV start.
    #[default]
    Positive,
    /// q2 < 0.
    Negative,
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
    /// Tip position (m, world), solved by IK with the absolute angles of links 3..n fixed to
    /// `distal_angles` and the elbow branch `elbow`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip: Option<[f64; 2]>,
    /// IK elbow branch (default `positive`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elbow: Option<Elbow>,
    /// Absolute angles (rad, from +x) of the link frames 3..n for the IK; default all 0 (the
    /// distal links along +x).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distal_angles: Option<Vec<f64>>,
}

/// Which measured force feeds the ξ-filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FilterForce {
    /// The force measured at the tip only.
    #[default]
    Tip,
    /// The tip-equivalent of every external force, −J#ᵀ τe (the paper's fe).
    All,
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

/// Why a scenario cannot run; always names the file and the field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file cannot be read.
    #[error("cannot read scenario {}: {error}", .path.display())]
    Io {
        /// Scenario file.
        path: PathBuf,
        /// OS error.
        error: std::io::Error,
    },
    /// JSON syntax, a wrong type, an unknown or missing field.
    #[error("{}: {message}", .path.display())]
    Parse {
        /// Scenario file.
        path: PathBuf,
        /// What serde said, prefixed with the field path.
        message: String,
    },
    /// A value out of range or inconsistent with the model.
    #[error("{}: {field}: {message}", .path.display())]
    Invalid {
        /// Scenario file.
        path: PathBuf,
        /// JSON path of the field.
        field: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// The plant model failed to load or is not a planar chain.
    #[error("{}: plant.model: {message}", .path.display())]
    Model {
        /// Scenario file.
        path: PathBuf,
        /// MuJoCo's or the adapter's message.
        message: String,
    },
}

/// Parses JSON text into `T`, naming the field path of any error.
pub fn parse_json<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, String> {
    let message = |e: serde_json::Error, path: &str| {
        let mut m = if path.is_empty() || path == "." {
            e.to_string()
        } else {
            format!("{path}: {e}")
        };
        if let Some(hint) = crate::analytic::params::json_number_hint(text, &e) {
            m.push_str("; ");
            m.push_str(hint);
        }
        m
    };
    if text.trim().is_empty() {
        return Err("the file is empty; expected a JSON scenario object".to_string());
    }
    let mut de = serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        // A syntax error inside a map ends the path in `?` (no key read yet): drop it.
        let path = e.path().to_string();
        let path = path.trim_end_matches('?').trim_end_matches('.').to_string();
        message(e.into_inner(), &path)
    })?;
    // Trailing text after the object (what `serde_json::from_str` rejects).
    de.end().map_err(|e| message(e, ""))?;
    Ok(value)
}

/// Marks a `load_plant` error that belongs to `plant.tip_site`.
const TIP_SITE_MARK: &str = "\u{0}tip_site:";

/// Longest run the harness accepts, in control ticks: the log is reserved up front, and 5e7
/// ticks (14 h at 1 ms) of a 3-joint arm already take 19 GB.
pub const MAX_TICKS: usize = 50_000_000;

impl Scenario {
    /// Reads and parses a scenario file (range checks happen in [`Scenario::resolve`]).
    ///
    /// # Errors
    /// [`ScenarioError::Io`] or [`ScenarioError::Parse`].
    pub fn from_file(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|error| ScenarioError::Io {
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
        parse_json(text).map_err(|message| ScenarioError::Parse {
            path: path.to_path_buf(),
            message,
        })
    }
}

/// How a force reaches the plant and the analytic models.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedForce {
    /// Scenario spec.
    pub spec: ForceSpec,
    /// Whether it acts at the end-effector.
    pub at_tip: bool,
    /// MuJoCo body it is applied to (`xfrc_applied` at its COM), if any; `None` for a tip
    /// force on a model without a marker body at the tip (then applied with `mj_applyFT` at the
    /// tip site, refreshed each physics step).
    pub body: Option<usize>,
    /// Link (0-based) and point in the link frame where it acts, for the analytic models.
    pub link_point: (usize, [f64; 2]),
}

/// Plant models shared between the cases of a sweep, keyed by everything that changes a model
/// (file, time step, gravity, integrator, plant perturbation). Models are read-only once built.
#[derive(Debug, Default)]
pub struct PlantCache {
    models: Mutex<HashMap<String, PlantEntry>>,
}

/// A cached plant: the perturbed model, the nominal chain and the perturbed plant chain.
type PlantEntry = (Arc<Model>, MjcfChain, MjcfChain);

impl PlantCache {
    fn get(&self, key: &str) -> Option<PlantEntry> {
        self.models.lock().ok()?.get(key).cloned()
    }

    fn insert(&self, key: String, v: PlantEntry) {
        if let Ok(mut m) = self.models.lock() {
            m.insert(key, v);
        }
    }

    /// Number of distinct plant models built.
    pub fn len(&self) -> usize {
        self.models.lock().map_or(0, |m| m.len())
    }

    /// Whether no model was built yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

pub use crate::sim::ForceSensor;

/// A validated scenario with its model loaded and every default filled in.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The scenario as written.
    pub scenario: Scenario,
    /// Scenario file.
    pub path: PathBuf,
    /// Plant MJCF path (resolved).
    pub model_path: PathBuf,
    /// The plant model, with the scenario's overrides (time step, gravity, integrator) and its
    /// plant perturbation applied; shared read-only.
    pub model: Arc<Model>,
    /// The plant's planar chain.
    pub plant_chain: MjcfChain,
    /// The controller's own model.
    pub controller_params: ChainParams,
    /// Initial joint angles (rad), chain order.
    pub q0: Vec<f64>,
    /// Initial joint velocities (rad/s).
    pub qd0: Vec<f64>,
    /// Physics step (s).
    pub physics_dt: f64,
    /// Physics steps per control period.
    pub control_every: usize,
    /// Number of control ticks.
    pub ticks: usize,
    /// Forces, resolved against the model.
    pub forces: Vec<ResolvedForce>,
    /// Torque limit per joint (N m), if any.
    pub torque_limit: Option<Vec<f64>>,
    /// The force sensor, for `measurement: sensor`.
    pub sensor: Option<ForceSensor>,
}

impl Resolved {
    /// Number of joints.
    pub fn n(&self) -> usize {
        self.q0.len()
    }

    /// Control period (s).
    pub fn control_dt(&self) -> f64 {
        self.physics_dt * self.control_every as f64
    }
}

/// Solves the planar IK for the tip position with the distal link angles fixed.
///
/// # Errors
/// A message saying why the tip is out of reach.
pub fn inverse_kinematics(
    params: &ChainParams,
    tip: [f64; 2],
    distal_angles: &[f64],
    elbow: Elbow,
) -> Result<Vec<f64>, String> {
    let n = params.n();
    let links = &params.links;
    let rot = |a: f64, v: [f64; 2]| {
        let (s, c) = a.sin_cos();
        Vector2::new(c * v[0] - s * v[1], s * v[0] + c * v[1])
    };
    let mut wrist = Vector2::from(tip) - Vector2::from(params.base);
    for (k, &a) in distal_angles.iter().enumerate() {
        wrist -= rot(a, links[k + 2].next);
    }
    let (a, b) = (Vector2::from(links[0].next), Vector2::from(links[1].next));
    let (la, lb) = (a.norm(), b.norm());
    let d = wrist.norm();
    let (lo, hi) = ((la - lb).abs(), la + lb);
    if d > hi || d < lo {
        return Err(format!(
            "tip [{}, {}] is out of reach with these distal angles: the wrist (joint 3) would be {:.4} m from the base, but links 1-2 reach only [{:.4}, {:.4}] m",
            tip[0], tip[1], d, lo, hi
        ));
    }
    let cos_d = ((d * d - la * la - lb * lb) / (2.0 * la * lb)).clamp(-1.0, 1.0);
    let delta = match elbow {
        Elbow::Positive => cos_d.acos(),
        Elbow::Negative => -cos_d.acos(),
    };
    // Segment directions φ1, φ2 = φ1 + δ; link frame angles θ_i = φ_i − (angle of next_i).
    let phi1 = wrist.y.atan2(wrist.x) - (lb * delta.sin()).atan2(la + lb * delta.cos());
    let theta1 = phi1 - a.y.atan2(a.x);
    let theta2 = phi1 + delta - b.y.atan2(b.x);
    let mut thetas = vec![theta1, theta2];
    thetas.extend_from_slice(distal_angles);
    let mut q = Vec::with_capacity(n);
    let mut prev = 0.0;
    for (i, th) in thetas.iter().enumerate() {
        let qi = th - prev - links[i].offset;
        // Wrap into (−π, π] so the reported angles are the natural ones.
        q.push(
            (qi + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                - std::f64::consts::PI,
        );
        prev = *th;
    }
    Ok(q)
}

impl Scenario {
    /// Validates every field, loads the plant, builds the controller model and the initial
    /// state. `model_override` replaces `plant.model` (the CLI's `--model`, relative to the
    /// working directory).
    ///
    /// # Errors
    /// A [`ScenarioError`] naming the file and the field.
    pub fn resolve(
        self,
        path: &Path,
        model_override: Option<&Path>,
    ) -> Result<Resolved, ScenarioError> {
        self.resolve_cached(path, model_override, None)
    }

    /// Loads the plant model with the scenario's overrides (time step, gravity, integrator) and
    /// its plant perturbation applied, through `cache` when given. Returns the model, the
    /// nominal chain (as the MJCF file describes it) and the perturbed plant chain.
    fn load_plant(
        &self,
        model_path: &Path,
        cache: Option<&PlantCache>,
    ) -> Result<PlantEntry, String> {
        let key = serde_json::json!({
            "model": model_path,
            "physics_dt": self.physics_dt,
            "gravity": self.gravity,
            "integrator": self.integrator,
            "perturbation": self.plant_perturbation,
            "tip_site": self.plant.tip_site,
        })
        .to_string();
        if let Some(hit) = cache.and_then(|c| c.get(&key)) {
            return Ok(hit);
        }
        let mut model = Model::from_xml(model_path).map_err(|e| e.to_string())?;
        if let Some(dt) = self.physics_dt {
            model.set_timestep(dt);
        }
        if !self.gravity {
            model.set_gravity([0.0; 3]);
        }
        if let Some(i) = self.integrator {
            model.set_integrator(i);
        }
        // A missing end-effector site is the scenario's `plant.tip_site`, not the model's fault.
        if let Err(e) = model.id(ObjKind::Site, &self.plant.tip_site) {
            return Err(format!("{TIP_SITE_MARK}{e}"));
        }
        let nominal = from_mjcf(&model, &self.plant.tip_site).map_err(|e| e.to_string())?;
        self.plant_perturbation.apply_to_model(&mut model, &nominal);
        let plant = from_mjcf(&model, &self.plant.tip_site).map_err(|e| e.to_string())?;
        let entry = (Arc::new(model), nominal, plant);
        if let Some(c) = cache {
            c.insert(key, entry.clone());
        }
        Ok(entry)
    }

    /// [`Scenario::resolve`] sharing plant models through `cache`: cases of a sweep that only
    /// differ in what the controller or the forces do share one read-only model.
    ///
    /// # Errors
    /// As [`Scenario::resolve`].
    pub fn resolve_cached(
        self,
        path: &Path,
        model_override: Option<&Path>,
        cache: Option<&PlantCache>,
    ) -> Result<Resolved, ScenarioError> {
        let invalid = |field: &str, message: String| ScenarioError::Invalid {
            path: path.to_path_buf(),
            field: field.to_string(),
            message,
        };
        let base_dir = path.parent().unwrap_or(Path::new("."));
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(invalid(
                "duration",
                format!("{}: expected a finite duration > 0 s", self.duration),
            ));
        }
        let model_path = match model_override {
            Some(p) => p.to_path_buf(),
            None => base_dir.join(&self.plant.model),
        };
        let model_err = |e: &dyn std::fmt::Display| ScenarioError::Model {
            path: path.to_path_buf(),
            message: {
                let m = e.to_string();
                let shown = model_path.display().to_string();
                if m.contains(&shown) {
                    m
                } else {
                    format!("{shown}: {m}")
                }
            },
        };
        let physics_dt_spec = self.physics_dt;
        if let Some(dt) = physics_dt_spec
            && !(dt.is_finite() && dt > 0.0)
        {
            {
                return Err(invalid(
                    "physics_dt",
                    format!("{dt}: expected a finite time step > 0 s"),
                ));
            }
        }
        self.plant_perturbation
            .validate()
            .map_err(|m| invalid("plant_perturbation", m))?;
        self.controller_perturbation
            .validate()
            .map_err(|m| invalid("controller_perturbation", m))?;

        // The nominal chain (before any perturbation) is what "from-mjcf" gives the controller.
        let (model, nominal, plant_chain) =
            self.load_plant(&model_path, cache).map_err(|e| {
                match e.strip_prefix(TIP_SITE_MARK) {
                    Some(m) => invalid("plant.tip_site", format!("{}: {m}", model_path.display())),
                    None => model_err(&e),
                }
            })?;
        let physics_dt = model.timestep();
        let control_period = self.control_period.unwrap_or(physics_dt);
        if !(control_period.is_finite() && control_period > 0.0) {
            return Err(invalid(
                "control_period",
                format!("{control_period}: expected a finite period > 0 s"),
            ));
        }
        let ratio = control_period / physics_dt;
        let control_every = ratio.round();
        if control_every < 1.0 || (ratio - control_every).abs() > 1e-9 * ratio.max(1.0) {
            return Err(invalid(
                "control_period",
                format!(
                    "{control_period} s is not a whole multiple of the physics step {physics_dt} s (ratio {ratio})"
                ),
            ));
        }
        let control_every = control_every as usize;
        let ticks_f = (self.duration / control_period).round();
        if ticks_f > MAX_TICKS as f64 {
            return Err(invalid(
                "duration",
                format!(
                    "{:e} s is {ticks_f:e} control ticks of {control_period} s; at most {MAX_TICKS} are supported (the log is reserved in memory before the run)",
                    self.duration
                ),
            ));
        }
        let ticks = ticks_f as usize;
        if ticks == 0 {
            return Err(invalid(
                "duration",
                format!(
                    "{} s is shorter than one control period ({control_period} s)",
                    self.duration
                ),
            ));
        }
        let n = plant_chain.params.n();
        for (l, a) in plant_chain.actuators.iter().enumerate() {
            match a {
                Some((_, g)) if *g != 0.0 => {}
                _ => {
                    return Err(model_err(&format!(
                        "joint '{}' has no <motor> actuator with a non-zero gear; the controller drives every joint through one",
                        plant_chain.joints[l]
                    )));
                }
            }
        }

        let mut controller_params = match self.controller_model.as_str() {
            "from-mjcf" => nominal.params.clone(),
            "table1" => ChainParams::table1(),
            file => {
                let p = base_dir.join(file);
                ChainParams::from_json_file(&p)
                    .map_err(|e| invalid("controller_model", e.to_string()))?
            }
        };
        if controller_params.n() != n {
            return Err(invalid(
                "controller_model",
                format!(
                    "the controller model has {} joints but the plant {} has {n}; they must match",
                    controller_params.n(),
                    model_path.display()
                ),
            ));
        }
        // The controller knows the nominal gravity of the plant (none in a horizontal plane).
        controller_params.gravity = nominal.params.gravity;
        self.controller_perturbation
            .apply_to_params(&mut controller_params)
            .map_err(|m| invalid("controller_perturbation", m))?;
        controller_params
            .validate()
            .map_err(|e| invalid("controller_perturbation", e.to_string()))?;

        let torque_limit = match &self.torque_limit {
            None => None,
            Some(v) => {
                let lim = match v.len() {
                    1 => vec![v[0]; n],
                    k if k == n => v.clone(),
                    k => {
                        return Err(invalid(
                            "torque_limit",
                            format!(
                                "expected 1 value (every joint) or {n} (one per joint), got {k}"
                            ),
                        ));
                    }
                };
                if let Some((i, x)) = lim
                    .iter()
                    .enumerate()
                    .find(|(_, x)| !(x.is_finite() && **x > 0.0))
                {
                    return Err(invalid(
                        &format!("torque_limit[{i}]"),
                        format!("{x}: expected a finite limit > 0 N m"),
                    ));
                }
                Some(lim)
            }
        };
        for (name, v) in [
            ("noise.q", self.noise.q),
            ("noise.qd", self.noise.qd),
            ("noise.force", self.noise.force),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(
                    name,
                    format!("{v}: expected a finite standard deviation >= 0"),
                ));
            }
        }
        if !(self.analysis.probe_force.is_finite() && self.analysis.probe_force > 0.0) {
            return Err(invalid(
                "analysis.probe_force",
                format!(
                    "{}: expected a finite force > 0 N",
                    self.analysis.probe_force
                ),
            ));
        }
        let sensor = match &self.measurement {
            Measurement::Exact => None,
            Measurement::Observer { gain } => {
                if !(gain.is_finite() && *gain > 0.0) {
                    return Err(invalid(
                        "measurement.gain",
                        format!("{gain}: expected an observer bandwidth > 0 1/s"),
                    ));
                }
                None
            }
            Measurement::Sensor { sensor, cutoff } => {
                if let Some(c) = cutoff
                    && !(c.is_finite() && *c > 0.0)
                {
                    {
                        return Err(invalid(
                            "measurement.cutoff",
                            format!("{c}: expected a cut-off frequency > 0 Hz"),
                        ));
                    }
                }
                let id = model
                    .id(ObjKind::Sensor, sensor)
                    .map_err(|e| invalid("measurement.sensor", e.to_string()))?;
                if model.sensor_type()[id] != Model::SENSOR_FORCE {
                    return Err(invalid(
                        "measurement.sensor",
                        format!("'{sensor}' is not a <force> sensor"),
                    ));
                }
                let site = model.sensor_objid()[id] as usize;
                Some(ForceSensor {
                    adr: model.sensor_adr()[id] as usize,
                    site,
                })
            }
        };

        let init = &self.initial;
        let q0 = match (&init.q, &init.tip) {
            (Some(_), Some(_)) => {
                return Err(invalid(
                    "initial",
                    "give either q or tip, not both".to_string(),
                ));
            }
            (None, None) => {
                return Err(invalid(
                    "initial",
                    "expected q (joint angles) or tip (a position for IK)".to_string(),
                ));
            }
            (Some(q), None) => {
                if q.len() != n {
                    return Err(invalid(
                        "initial.q",
                        format!(
                            "expected {n} joint angles (rad) for this {n}-joint arm, got {}",
                            q.len()
                        ),
                    ));
                }
                if let Some((i, v)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                    return Err(invalid(
                        &format!("initial.q[{i}]"),
                        format!("{v}: expected a finite angle (rad)"),
                    ));
                }
                if init.elbow.is_some() || init.distal_angles.is_some() {
                    return Err(invalid(
                        "initial",
                        "elbow and distal_angles only apply with tip".to_string(),
                    ));
                }
                q.clone()
            }
            (None, Some(tip)) => {
                if !tip.iter().all(|v| v.is_finite()) {
                    return Err(invalid(
                        "initial.tip",
                        format!("{tip:?}: expected a finite position (m)"),
                    ));
                }
                let distal = init
                    .distal_angles
                    .clone()
                    .unwrap_or_else(|| vec![0.0; n - 2]);
                if distal.len() != n - 2 {
                    return Err(invalid(
                        "initial.distal_angles",
                        format!(
                            "expected {} angles (links 3..{n}), got {}",
                            n - 2,
                            distal.len()
                        ),
                    ));
                }
                inverse_kinematics(
                    &plant_chain.params,
                    *tip,
                    &distal,
                    init.elbow.unwrap_or_default(),
                )
                .map_err(|m| invalid("initial.tip", m))?
            }
        };
        let qd0 = match &init.qd {
            None => vec![0.0; n],
            Some(qd) if qd.len() != n => {
                return Err(invalid(
                    "initial.qd",
                    format!("expected {n} joint velocities (rad/s), got {}", qd.len()),
                ));
            }
            Some(qd) => {
                if let Some((i, v)) = qd.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                    return Err(invalid(
                        &format!("initial.qd[{i}]"),
                        format!("{v}: expected a finite velocity (rad/s)"),
                    ));
                }
                qd.clone()
            }
        };

        let x0 = self.controller.x0;
        if !x0.iter().all(|v| v.is_finite()) {
            return Err(invalid(
                "controller.x0",
                format!("{x0:?}: expected a finite position (m)"),
            ));
        }
        let reach: f64 = plant_chain
            .params
            .links
            .iter()
            .map(|l| Vector2::from(l.next).norm())
            .sum();
        let r0 = (Vector2::from(x0) - Vector2::from(plant_chain.params.base)).norm();
        if r0 >= reach {
            return Err(invalid(
                "controller.x0",
                format!(
                    "target [{}, {}] is {r0:.4} m from the base, out of the arm's reach ({reach:.4} m)",
                    x0[0], x0[1]
                ),
            ));
        }

        let mut forces = Vec::with_capacity(self.forces.len());
        for (i, f) in self.forces.iter().enumerate() {
            let field = format!("forces[{i}]");
            f.profile
                .validate()
                .map_err(|m| invalid(&format!("{field}.profile"), m))?;
            forces.push(
                resolve_force(&model, &plant_chain, f)
                    .map_err(|m| invalid(&format!("{field}.at"), m))?,
            );
        }

        Ok(Resolved {
            scenario: self,
            path: path.to_path_buf(),
            model_path,
            model,
            plant_chain,
            controller_params,
            q0,
            qd0,
            physics_dt,
            control_every,
            ticks,
            forces,
            torque_limit,
            sensor,
        })
    }
}

fn resolve_force(
    model: &Model,
    chain: &MjcfChain,
    spec: &ForceSpec,
) -> Result<ResolvedForce, String> {
    let n = chain.params.n();
    if spec.at == "tip" {
        let body = crate::mjcf::tip_marker_body(model, chain);
        let tip = chain.params.links[n - 1].next;
        return Ok(ResolvedForce {
            spec: spec.clone(),
            at_tip: true,
            body,
            link_point: (n - 1, tip),
        });
    }
    let id = model
        .id(ObjKind::Body, &spec.at)
        .map_err(|e: MjError| format!("'{}': {e}", spec.at))?;
    match chain.body_com_in_link(id) {
        Some((link, p)) => Ok(ResolvedForce {
            spec: spec.clone(),
            at_tip: false,
            body: Some(id),
            link_point: (link, p),
        }),
        None => Err(format!(
            "body '{}' is not part of the arm (it does not move with any link)",
            spec.at
        )),
    }
}
