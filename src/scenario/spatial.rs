//! Spatial scenarios: a run on a spatial arm (6 or 7 hinges about any axes) with a 3-D tip
//! position task or a 6-D tip pose task, as JSON ([`SpatialScenario`]; unknown fields
//! rejected), checked field by field against the plant MJCF into a [`SpatialResolved`] run.
//!
//! A scenario is spatial when it has the top-level field `task` ([`SpatialScenario::task`]);
//! without it the file is a planar scenario ([`super::Scenario`]), read exactly as before.
//! Every vector is checked against the arm and the task: a length that does not fit is an
//! error naming the field, the expected length and what the values are. docs/spatial.md is
//! the user's page.

use std::path::{Path, PathBuf};

use nalgebra::{Rotation3, SVector, Vector3};
use serde::{Deserialize, Serialize};

use super::ScenarioError;
use super::error::parse_json;
use crate::control::ImpedanceTarget;
use crate::control::laws::{self, SpatialSection};
use crate::forces::Envelope;
use crate::mj::{Model, ObjKind};
use crate::mjcf::{SpatialArm, Unknown};
use crate::model::spatial::SpatialParams;
use crate::sim::{MAX_LOADS, SpatialAppliedLoad, SpatialPoint};
use crate::study::spatial_perturb::SpatialPerturbation;

/// The task of a spatial scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpatialTask {
    /// The tip site's position (m = 3: x, y, z in m, world frame).
    Position,
    /// The tip site's pose (m = 6: the position, then the orientation error φ as a rotation
    /// vector in world axes, rad, relative to the tip orientation at the initial state;
    /// [`crate::model::PoseTask`]).
    Pose,
}

impl SpatialTask {
    /// Its name in a scenario file (`position`, `pose`).
    pub fn label(self) -> &'static str {
        match self {
            SpatialTask::Position => "position",
            SpatialTask::Pose => "pose",
        }
    }

    /// The task dimension m.
    pub fn dimension(self) -> usize {
        match self {
            SpatialTask::Position => 3,
            SpatialTask::Pose => 6,
        }
    }

    /// What the m values of a task vector are (for messages).
    pub fn components(self) -> &'static str {
        match self {
            SpatialTask::Position => "the tip position x, y, z in m",
            SpatialTask::Pose => {
                "the tip position x, y, z in m, then the orientation φx, φy, φz in rad"
            }
        }
    }
}

/// A spatial scenario as written in JSON; see `scenarios/panda7-paper.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpatialScenario {
    /// Free text shown in reports.
    #[serde(default)]
    pub description: String,
    /// The task, `"position"` (m = 3) or `"pose"` (m = 6). This field is what makes a scenario
    /// spatial: a file without it is a planar scenario (the arm in its plane, m = 2), with
    /// it every task vector (x0, the tip start) has m values and forces are 3-D.
    pub task: SpatialTask,
    /// The MuJoCo plant.
    pub plant: SpatialPlantSpec,
    /// The controller's own model: `"from-mjcf"` (the plant's arm read out of its MJCF) or a
    /// spatial parameter file (relative to the scenario).
    #[serde(default = "from_mjcf")]
    pub controller_model: String,
    /// The initial state: joint angles, or a tip position (and orientation) solved by IK.
    pub initial: SpatialInitial,
    /// The law, its target impedance, x0 and its own fields ([`SpatialSection`]).
    pub controller: SpatialSection,
    /// External loads on the arm (at most 8).
    #[serde(default)]
    pub forces: Vec<SpatialForceSpec>,
    /// Simulated time (s), > 0.
    pub duration: f64,
    /// Physics time step (s); default: the model's `timestep`.
    #[serde(default)]
    pub physics_dt: Option<f64>,
    /// Control period (s), a whole multiple of the physics step; default: the physics step.
    #[serde(default)]
    pub control_period: Option<f64>,
    /// Actuation delay in control ticks.
    #[serde(default)]
    pub delay_ticks: usize,
    /// Symmetric torque limit |τ_i| ≤ limit (N m): one number for every joint or one per
    /// joint. (MuJoCo's motors clamp to their own `ctrlrange` besides.)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_limit: Option<Vec<f64>>,
    /// Seeded Gaussian measurement noise.
    #[serde(default)]
    pub noise: SpatialNoiseSpec,
    /// Where the measured tip wrench comes from.
    #[serde(default)]
    pub measurement: SpatialMeasurement,
    /// Plant parameters changed in memory after loading the MJCF (e.g. a `payload` in kg at
    /// the tip the controller does not know).
    #[serde(default, skip_serializing_if = "SpatialPerturbation::is_identity")]
    pub plant_perturbation: SpatialPerturbation,
    /// The same changes applied to the controller's own model.
    #[serde(default, skip_serializing_if = "SpatialPerturbation::is_identity")]
    pub controller_perturbation: SpatialPerturbation,
    /// Refuse to run when the plant has features the controller's model lacks.
    #[serde(default)]
    pub strict: bool,
}

fn from_mjcf() -> String {
    "from-mjcf".to_owned()
}

fn tip() -> String {
    "tip".to_owned()
}

/// The plant of a spatial scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpatialPlantSpec {
    /// MJCF file, relative to the scenario file.
    pub model: String,
    /// The tip site (default `tip`; `flange` on models/panda7.xml).
    #[serde(default = "tip")]
    pub tip_site: String,
    /// The body the arm is mounted on (default: the world).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_body: Option<String>,
    /// How the law's torques reach the joints (default `model`).
    #[serde(default, skip_serializing_if = "ActuatorInput::is_model")]
    pub actuators: ActuatorInput,
}

/// How the law's joint torques reach a spatial plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ActuatorInput {
    /// Through the model's actuators (one `<motor>` per hinge, with MuJoCo's control and force
    /// limits), or through `qfrc_applied` when the model has no actuator.
    #[default]
    Model,
    /// MuJoCo's actuation disabled in memory and the torques applied as an ideal source
    /// through `qfrc_applied`: for arms whose actuators are position servos (MuJoCo
    /// Menagerie's), which would otherwise add their own feedback. `torque_limit` defaults to
    /// each hinge actuator's `forcerange` times its gear.
    Ideal,
}

impl ActuatorInput {
    fn is_model(&self) -> bool {
        *self == ActuatorInput::Model
    }
}

/// The initial state: exactly one of `q` and `tip`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SpatialInitial {
    /// Joint angles (rad), one per hinge base to tip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q: Option<Vec<f64>>,
    /// Joint velocities (rad/s); default zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qd: Option<Vec<f64>>,
    /// The tip site's start: 3 values (position, m, world; orientation free) or 6 (then the
    /// orientation as a rotation vector in world axes, rad), solved by the spatial IK within
    /// the joint ranges.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip: Option<Vec<f64>>,
    /// The IK's seed (rad, one per hinge) and the posture it pulls toward; default the model's
    /// first keyframe, else all zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<Vec<f64>>,
}

/// One external load: a 3-D force and an optional moment, scaled by a time profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpatialForceSpec {
    /// Where it acts: `"tip"` (the tip site) or the name of a link body of the arm.
    #[serde(default = "tip")]
    pub at: String,
    /// For a link: the point in that link body's frame (m); default its origin (the joint).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<Vec<f64>>,
    /// The force at full scale, world frame, ON the robot (N): 3 values.
    pub force: Vec<f64>,
    /// The moment about the point at full scale, world frame (N m): 3 values; default none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque: Option<Vec<f64>>,
    /// The scale over time (default: a step at t = 0).
    #[serde(default)]
    pub profile: Envelope,
}

/// Measurement noise (standard deviations) and its seed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SpatialNoiseSpec {
    /// PRNG seed (ChaCha8).
    #[serde(default)]
    pub seed: u64,
    /// On each joint angle, rad.
    #[serde(default)]
    pub q: f64,
    /// On each joint velocity, rad/s.
    #[serde(default)]
    pub qd: f64,
    /// On each force component, N.
    #[serde(default)]
    pub force: f64,
    /// On each moment component, N m.
    #[serde(default)]
    pub torque: f64,
}

/// Where the measured tip wrench comes from.
///
/// JSON: `{"kind": "exact"}` (default: the applied tip loads), `{"kind": "sensor", "cutoff":
/// 50}` (the plant's 6-axis force-torque sensor at the tip site, optional low-pass in Hz: a
/// wall's contact force included), `{"kind": "observer", "gain": 50}` (a momentum observer on
/// the controller's model, 1/s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SpatialMeasurement {
    /// The applied tip loads, exactly.
    #[default]
    Exact,
    /// The 6-axis tip sensor.
    Sensor {
        /// Low-pass cut-off (Hz); none by default.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        cutoff: Option<f64>,
    },
    /// A momentum observer.
    Observer {
        /// Bandwidth (1/s), > 0.
        gain: f64,
    },
}

/// A spatial scenario checked against its model, every default filled in.
#[derive(Debug)]
pub struct SpatialResolved {
    /// The scenario as written.
    pub scenario: SpatialScenario,
    /// Scenario file.
    pub path: PathBuf,
    /// Plant MJCF (resolved).
    pub model_path: PathBuf,
    /// The plant model with the scenario's overrides and plant perturbation applied.
    pub model: Model,
    /// The plant's arm (after the plant perturbation): the loop's geometry.
    pub arm: SpatialArm,
    /// The controller's own model.
    pub controller_params: SpatialParams,
    /// Initial joint angles (rad).
    pub q0: Vec<f64>,
    /// Initial joint velocities (rad/s).
    pub qd0: Vec<f64>,
    /// Physics step (s).
    pub physics_dt: f64,
    /// Physics steps per control period.
    pub control_every: usize,
    /// Control ticks.
    pub ticks: usize,
    /// The loads.
    pub loads: Vec<SpatialAppliedLoad>,
    /// What the controller does not know about the plant (the pre-run report).
    pub unknowns: Vec<Unknown>,
}

impl SpatialResolved {
    /// Number of joints.
    pub fn n(&self) -> usize {
        self.q0.len()
    }

    /// The task dimension.
    pub fn m(&self) -> usize {
        self.scenario.task.dimension()
    }

    /// Control period (s).
    pub fn control_dt(&self) -> f64 {
        self.physics_dt * self.control_every as f64
    }
}

/// Whether scenario JSON `text` is spatial: a top-level object with the field `task`.
pub fn is_spatial(text: &str) -> bool {
    serde_json::from_str::<serde_json::Value>(text)
        .ok()
        .and_then(|v| v.as_object().map(|o| o.contains_key("task")))
        .unwrap_or(false)
}

/// Whether the scenario file at `path` is spatial (see [`is_spatial`]).
///
/// # Errors
/// [`ScenarioError::Io`].
pub fn is_spatial_file(path: &Path) -> Result<bool, ScenarioError> {
    let text = crate::io::input::read_text(path).map_err(|error| ScenarioError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    Ok(is_spatial(&text))
}

fn invalid(path: &Path, field: &str, message: String) -> ScenarioError {
    ScenarioError::Invalid {
        path: path.to_path_buf(),
        field: field.to_owned(),
        message,
    }
}

/// `v` has `expected` finite values, else an error naming `field` and what they are.
fn check_vector(
    path: &Path,
    field: &str,
    v: &[f64],
    expected: usize,
    what: &str,
) -> Result<(), ScenarioError> {
    if v.len() != expected {
        return Err(invalid(
            path,
            field,
            format!("expected {expected} values ({what}), got {}", v.len()),
        ));
    }
    if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(invalid(
            path,
            &format!("{field}[{i}]"),
            format!("{x}: expected a finite number"),
        ));
    }
    Ok(())
}

impl SpatialScenario {
    /// Reads and parses a spatial scenario file.
    ///
    /// # Errors
    /// [`ScenarioError::Io`] or [`ScenarioError::Parse`].
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let text = crate::io::input::read_text(path).map_err(|error| ScenarioError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        parse_json(&text, path)
    }

    /// Checks every field against the plant model and the task, loads the model, builds the
    /// controller's model and solves the initial state. `model_override` replaces
    /// `plant.model`.
    ///
    /// # Errors
    /// A [`ScenarioError`] naming the file and the field.
    pub fn resolve(
        mut self,
        path: &Path,
        model_override: Option<&Path>,
    ) -> Result<SpatialResolved, ScenarioError> {
        let base_dir = path.parent().unwrap_or(Path::new("."));
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(invalid(
                path,
                "duration",
                format!("{}: expected a finite duration > 0 s", self.duration),
            ));
        }
        let law = laws::find(&self.controller.kind)
            .map_err(|e| invalid(path, "controller.kind", e.to_string()))?;
        if !law.runs_spatially() {
            let spatial: Vec<&str> = laws::all()
                .iter()
                .filter(|l| l.runs_spatially())
                .map(|l| l.name)
                .collect();
            return Err(invalid(
                path,
                "controller.kind",
                format!(
                    "{} does not run on spatial arms; the laws that do: {}",
                    law.name,
                    spatial.join(", ")
                ),
            ));
        }
        law.check_params(&self.controller.params)
            .map_err(|e| match e {
                laws::LawError::Param { field, message, .. } => {
                    invalid(path, &format!("controller.{field}"), message)
                }
                e => invalid(path, "controller", e.to_string()),
            })?;
        self.plant_perturbation
            .validate()
            .map_err(|m| invalid(path, "plant_perturbation", m.0))?;
        self.controller_perturbation
            .validate()
            .map_err(|m| invalid(path, "controller_perturbation", m.0))?;

        let model_path = match model_override {
            Some(p) => p.to_path_buf(),
            None => base_dir.join(&self.plant.model),
        };
        let shown = model_path.display().to_string();
        let model_err = |m: String| ScenarioError::Model {
            path: path.to_path_buf(),
            message: if m.contains(&shown) {
                m
            } else {
                format!("{shown}: {m}")
            },
        };
        let base = self.plant.base_body.as_deref();
        let site = self.plant.tip_site.as_str();
        let mut model = crate::mjcf::load_spatial_plant(&model_path, site, base)
            .map_err(|e| model_err(e.to_string()))?
            .model;
        if self.plant.actuators == ActuatorInput::Ideal {
            // The servos must apply nothing: the torques go through qfrc_applied.
            model.set_enabled("actuation", false);
        }
        if model.id(ObjKind::Site, site).is_err() {
            return Err(invalid(
                path,
                "plant.tip_site",
                format!(
                    "{shown} has no site '{site}'; its sites: {}",
                    model.names(ObjKind::Site).join(", ")
                ),
            ));
        }
        let nominal = crate::mjcf::spatial_from_mjcf(&model, &shown, site, base)
            .map_err(|e| model_err(e.to_string()))?;
        let n = nominal.params.n();
        let m = self.task.dimension();
        if !laws::SPATIAL_SIZES.contains(&(n, m)) {
            return Err(invalid(
                path,
                "task",
                format!(
                    "a {:?} task (m = {m}) on the {n}-joint arm of {shown}: spatial scenarios run (joints, m) = (7, 3), (7, 6) or (6, 3)",
                    self.task
                ),
            ));
        }
        if let Some(dt) = self.physics_dt {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(invalid(
                    path,
                    "physics_dt",
                    format!("{dt}: expected a finite time step > 0 s"),
                ));
            }
            model.set_timestep(dt);
        }
        self.plant_perturbation.apply_to_model(&mut model, &nominal);
        let arm = crate::mjcf::spatial_from_mjcf(&model, &shown, site, base)
            .map_err(|e| model_err(e.to_string()))?;
        let controller_params = super::spatial_model::spatial_controller_params(
            &self.controller_model,
            base_dir,
            &nominal,
            &model_path,
            &self.controller_perturbation,
        )
        .map_err(|e| invalid(path, "controller_model", e.to_string()))?;
        let mut unknowns =
            super::spatial_model::spatial_controller_unknowns(&model, &arm, &controller_params);
        if self.plant.actuators == ActuatorInput::Ideal {
            // Disabled on purpose: the torques reach the joints through qfrc_applied.
            unknowns.retain(|u| u.feature != "actuation disabled");
        }
        super::spatial_model::refuse_if_strict(&unknowns, self.strict)
            .map_err(|e| invalid(path, "strict", e.to_string()))?;

        let physics_dt = model.timestep();
        let (control_every, ticks) = self.timing(path, physics_dt)?;
        let (q0, qd0) = self.initial_state(path, &model, &arm)?;
        let loads = self.loads(path, &model, &arm)?;
        self.check_controller(path, n)?;
        if self.torque_limit.is_none() && self.plant.actuators == ActuatorInput::Ideal {
            self.torque_limit = servo_force_limits(&arm);
        }
        if let Some(l) = &self.torque_limit {
            let ok = l.iter().all(|v| v.is_finite() && *v > 0.0);
            if !(l.len() == 1 || l.len() == n) || !ok {
                return Err(invalid(
                    path,
                    "torque_limit",
                    format!(
                        "{l:?}: expected one positive number (every joint) or {n} (one per joint), N m"
                    ),
                ));
            }
        }
        if let SpatialMeasurement::Observer { gain } = self.measurement
            && !(gain.is_finite() && gain > 0.0)
        {
            return Err(invalid(
                path,
                "measurement.gain",
                format!("{gain}: expected a finite bandwidth > 0 1/s"),
            ));
        }
        let nz = self.noise;
        if [nz.q, nz.qd, nz.force, nz.torque]
            .iter()
            .any(|v| !(v.is_finite() && *v >= 0.0))
        {
            return Err(invalid(
                path,
                "noise",
                "expected finite standard deviations >= 0".to_owned(),
            ));
        }
        Ok(SpatialResolved {
            scenario: self,
            path: path.to_path_buf(),
            model_path,
            model,
            arm,
            controller_params,
            q0,
            qd0,
            physics_dt,
            control_every,
            ticks,
            loads,
            unknowns,
        })
    }

    fn timing(&self, path: &Path, physics_dt: f64) -> Result<(usize, usize), ScenarioError> {
        let period = self.control_period.unwrap_or(physics_dt);
        if !(period.is_finite() && period > 0.0) {
            return Err(invalid(
                path,
                "control_period",
                format!("{period}: expected a finite period > 0 s"),
            ));
        }
        let ratio = period / physics_dt;
        let every = ratio.round();
        if every < 1.0 || (ratio - every).abs() > 1e-9 * ratio.max(1.0) {
            return Err(invalid(
                path,
                "control_period",
                format!(
                    "{period} s is not a whole multiple of the physics step {physics_dt} s (ratio {ratio})"
                ),
            ));
        }
        let ticks = (self.duration / period).round();
        if ticks < 1.0 || ticks > super::MAX_TICKS as f64 {
            return Err(invalid(
                path,
                "duration",
                format!(
                    "{} s is {ticks} control ticks of {period} s; expected 1 to {}",
                    self.duration,
                    super::MAX_TICKS
                ),
            ));
        }
        Ok((every as usize, ticks as usize))
    }

    /// q0 from `initial.q`, or by IK of `initial.tip` on the plant's arm within its ranges.
    fn initial_state(
        &self,
        path: &Path,
        model: &Model,
        arm: &SpatialArm,
    ) -> Result<(Vec<f64>, Vec<f64>), ScenarioError> {
        let n = arm.params.n();
        let joints = format!("one per hinge: {}", arm.joints.join(", "));
        let init = &self.initial;
        let qd0 = match &init.qd {
            Some(qd) => {
                check_vector(path, "initial.qd", qd, n, &format!("rad/s, {joints}"))?;
                qd.clone()
            }
            None => vec![0.0; n],
        };
        let q0 = match (&init.q, &init.tip) {
            (Some(q), None) => {
                check_vector(path, "initial.q", q, n, &format!("rad, {joints}"))?;
                if init.seed.is_some() {
                    return Err(invalid(
                        path,
                        "initial.seed",
                        "a seed is for the IK of initial.tip; with initial.q there is none"
                            .to_owned(),
                    ));
                }
                q.clone()
            }
            (None, Some(tip)) => {
                let seed = match &init.seed {
                    Some(s) => {
                        check_vector(path, "initial.seed", s, n, &format!("rad, {joints}"))?;
                        s.clone()
                    }
                    None => model
                        .key_qpos(0)
                        .map(|k| arm.qpos.iter().map(|&i| k[i]).collect())
                        .unwrap_or_else(|| vec![0.0; n]),
                };
                solve_tip(path, arm, tip, &seed)?
            }
            _ => {
                return Err(invalid(
                    path,
                    "initial",
                    "expected exactly one of q (joint angles) and tip (a tip position, or pose, solved by IK)".to_owned(),
                ));
            }
        };
        Ok((q0, qd0))
    }

    fn loads(
        &self,
        path: &Path,
        model: &Model,
        arm: &SpatialArm,
    ) -> Result<Vec<SpatialAppliedLoad>, ScenarioError> {
        if self.forces.len() > MAX_LOADS {
            return Err(invalid(
                path,
                "forces",
                format!(
                    "{} loads: at most {MAX_LOADS} are supported",
                    self.forces.len()
                ),
            ));
        }
        let links: Vec<String> = arm
            .link_bodies
            .iter()
            .map(|&b| model.name(ObjKind::Body, b).unwrap_or_default())
            .collect();
        self.forces
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let field = |s: &str| format!("forces[{i}].{s}");
                check_vector(path, &field("force"), &f.force, 3, "fx, fy, fz in N, world")?;
                let torque = match &f.torque {
                    Some(t) => {
                        check_vector(path, &field("torque"), t, 3, "mx, my, mz in N m, world")?;
                        Vector3::from_column_slice(t)
                    }
                    None => Vector3::zeros(),
                };
                f.profile
                    .validate()
                    .map_err(|m| invalid(path, &field("profile"), m.0))?;
                let at = if f.at == "tip" {
                    if f.point.is_some() {
                        return Err(invalid(
                            path,
                            &field("point"),
                            "a point is for a load on a link; at the tip it acts at the tip site"
                                .to_owned(),
                        ));
                    }
                    SpatialPoint::Tip
                } else {
                    let link = links.iter().position(|l| *l == f.at).ok_or_else(|| {
                        invalid(
                            path,
                            &field("at"),
                            format!(
                                "'{}': expected \"tip\" or a link body of the arm ({})",
                                f.at,
                                links.join(", ")
                            ),
                        )
                    })?;
                    let point = match &f.point {
                        Some(p) => {
                            check_vector(
                                path,
                                &field("point"),
                                p,
                                3,
                                &format!("x, y, z in m, in {}'s frame", f.at),
                            )?;
                            Vector3::from_column_slice(p)
                        }
                        None => Vector3::zeros(),
                    };
                    SpatialPoint::Link { link, point }
                };
                Ok(SpatialAppliedLoad {
                    at,
                    force: Vector3::from_column_slice(&f.force),
                    torque,
                    profile: f.profile.clone(),
                })
            })
            .collect()
    }

    /// The section's vectors against the task and the arm, and its target.
    fn check_controller(&self, path: &Path, n: usize) -> Result<(), ScenarioError> {
        let c = &self.controller;
        let m = self.task.dimension();
        if let Some(x0) = &c.x0 {
            check_vector(path, "controller.x0", x0, m, self.task.components())?;
        }
        if let Some(p) = &c.posture {
            check_vector(path, "controller.posture", p, n, "rad, one per hinge")?;
        }
        let target = |e: String| invalid(path, "controller.target", e);
        match m {
            3 => ImpedanceTarget::<3>::deserialize(&c.target)
                .map(|_| ())
                .map_err(|e| target(e.to_string())),
            _ => ImpedanceTarget::<6>::deserialize(&c.target)
                .map(|_| ())
                .map_err(|e| target(e.to_string())),
        }
    }
}

/// The IK of a tip start: 3 values (position) or 6 (position and rotation vector).
fn solve_tip(
    path: &Path,
    arm: &SpatialArm,
    tip: &[f64],
    seed: &[f64],
) -> Result<Vec<f64>, ScenarioError> {
    use crate::model::spatial::SpatialChain;
    use crate::model::spatial::ik::{IkTarget, SpatialIk};
    if tip.len() != 3 && tip.len() != 6 {
        return Err(invalid(
            path,
            "initial.tip",
            format!(
                "expected 3 values (the tip position x, y, z in m) or 6 (then the orientation as a rotation vector in rad), got {}",
                tip.len()
            ),
        ));
    }
    check_vector(path, "initial.tip", tip, tip.len(), "m, rad")?;
    let position = Vector3::new(tip[0], tip[1], tip[2]);
    let target = if tip.len() == 6 {
        IkTarget::Pose {
            position,
            rotation: Rotation3::from_scaled_axis(Vector3::new(tip[3], tip[4], tip[5]))
                .into_inner(),
        }
    } else {
        IkTarget::Position(position)
    };
    macro_rules! solve {
        ($n:literal) => {{
            let chain = SpatialChain::<$n>::new(&arm.params)
                .map_err(|e| invalid(path, "plant.model", e.to_string()))?;
            let ik = SpatialIk::new(&chain)
                .with_limits(&arm.ranges)
                .map_err(|e| invalid(path, "initial.tip", e.to_string()))?;
            ik.solve(&target, &SVector::<f64, $n>::from_column_slice(seed))
                .map(|s| s.q.as_slice().to_vec())
                .map_err(|e| invalid(path, "initial.tip", e.to_string()))
        }};
    }
    match arm.params.n() {
        7 => solve!(7),
        6 => solve!(6),
        n => Err(invalid(
            path,
            "plant.model",
            format!("{n} hinges: spatial scenarios run arms of 6 or 7 joints"),
        )),
    }
}

/// Each hinge's torque limit from its actuator's `forcerange` times its gear (the smaller of
/// the two bounds' magnitudes), for ideal torques on an arm of position servos; `None` unless
/// every hinge has a force-limited actuator.
fn servo_force_limits(arm: &SpatialArm) -> Option<Vec<f64>> {
    arm.actuators
        .iter()
        .map(|a| {
            let a = a.as_ref()?;
            let [lo, hi] = a.force_range?;
            Some((a.gear * lo.abs().min(hi.abs())).abs())
        })
        .collect::<Option<Vec<f64>>>()
        .filter(|l| l.iter().all(|v| v.is_finite() && *v > 0.0))
}
