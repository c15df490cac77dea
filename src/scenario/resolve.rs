//! Resolution: a parsed [`Scenario`] checked field by field against its plant model, the
//! model loaded (through the [`PlantCache`] when given), the controller's model built and the
//! initial state solved, giving a [`Resolved`] run. Paths inside a scenario are relative to the
//! scenario file's own directory.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::Vector2;

use super::cache::{LoadError, PlantCache};
use super::{ForceSpec, Measurement, Scenario, ScenarioError};
use crate::mj::{MjError, Model, ObjKind};
use crate::mjcf::MjcfChain;
use crate::model::{ChainParams, inverse_kinematics};
use crate::sim::{ForceSensor, MAX_FORCES};

fn invalid(path: &Path, field: &str, message: String) -> ScenarioError {
    ScenarioError::Invalid {
        path: path.to_path_buf(),
        field: field.to_string(),
        message,
    }
}

/// How a force reaches the plant and the analytic models.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedForce {
    /// Scenario spec.
    pub spec: ForceSpec,
    /// Whether it acts at the end-effector.
    pub at_tip: bool,
    /// MuJoCo body it is applied to (`xfrc_applied` at its COM). Always set for a model loaded
    /// by the scenario: a model without a body at the tip gets a zero-mass one
    /// (`mjcf::load_with_tip_body`); `None` only for a model built otherwise.
    pub body: Option<usize>,
    /// Link (0-based) and point in the link frame where it acts, for the analytic models.
    pub link_point: (usize, [f64; 2]),
}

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
    /// Torque limit per joint (N m), if any: the largest |τ| the plant lets through, from the
    /// scenario's `torque_limit` and the motors' `ctrlrange` / `forcerange`.
    pub torque_limit: Option<Vec<f64>>,
    /// The torque range [lo, hi] per joint (N m) the plant lets through (the scenario's
    /// `torque_limit` intersected with the motors' own range), if any joint is limited.
    pub torque_range: Option<Vec<[f64; 2]>>,
    /// The range the actuation stage clamps to: `torque_range` when the scenario's
    /// `actuator_limits_known`, otherwise only the scenario's `torque_limit`.
    pub actuation_range: Option<Vec<[f64; 2]>>,
    /// The force sensor, for `measurement: sensor`.
    pub sensor: Option<ForceSensor>,
    /// What the controller does not know about the plant (the pre-run report; empty for a
    /// plant the controller's model represents exactly).
    pub unknowns: Vec<crate::mjcf::Unknown>,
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

/// Longest run the harness accepts, in control ticks (14 h at 1 ms). Memory does not depend on
/// it (rows are streamed), but the CSV does: about 820 B per tick for a 3-joint arm.
pub const MAX_TICKS: usize = 50_000_000;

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
        let base_dir = path.parent().unwrap_or(Path::new("."));
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(invalid(
                path,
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
                    path,
                    "physics_dt",
                    format!("{dt}: expected a finite time step > 0 s"),
                ));
            }
        }
        self.plant_perturbation
            .validate()
            .map_err(|m| invalid(path, "plant_perturbation", m.0))?;
        self.controller_perturbation
            .validate()
            .map_err(|m| invalid(path, "controller_perturbation", m.0))?;
        // The law and its fields, before the plant is loaded.
        let law = crate::control::laws::find(&self.controller.kind)
            .map_err(|e| invalid(path, "controller.kind", e.to_string()))?;
        law.check_section(&self.controller).map_err(|e| match e {
            crate::control::LawError::Param { field, message, .. } => {
                invalid(path, &format!("controller.{field}"), message)
            }
            e => invalid(path, "controller", e.to_string()),
        })?;

        // The nominal chain (before any perturbation) is what "from-mjcf" gives the controller.
        let (model, nominal, plant_chain) =
            self.load_plant(&model_path, cache).map_err(|e| match e {
                LoadError::TipSite(m) => invalid(
                    path,
                    "plant.tip_site",
                    format!("{}: {m}", model_path.display()),
                ),
                e => model_err(&e),
            })?;
        let physics_dt = model.timestep();
        if !(physics_dt.is_finite() && physics_dt > 0.0) {
            return Err(invalid(
                path,
                "physics_dt",
                format!(
                    "{physics_dt} (the model's timestep): expected a finite time step > 0 s; set physics_dt or <option timestep> in {}",
                    model_path.display()
                ),
            ));
        }
        let (control_every, ticks) = self.timing(path, physics_dt)?;
        if self.delay_ticks >= ticks {
            return Err(invalid(
                path,
                "delay_ticks",
                format!(
                    "{} ticks is not shorter than the run ({ticks} control ticks): no delayed torque would ever arrive; expected 0 to {}",
                    self.delay_ticks,
                    ticks - 1
                ),
            ));
        }
        let n = plant_chain.params.n();
        // The plant's problems are listed together, as `verify` lists them: the actuators',
        // then an initial posture outside the joint limits and, with strict, what the
        // controller's model lacks (each checked below, collected while an actuator is wrong).
        let mut plant_problems = plant_chain.actuator_problems.clone();

        let controller_params = self.controller_params(path, base_dir, &nominal, n, &model_path)?;
        let scenario_limit = self.torque_limit(path, n)?;
        let scenario_range: Option<Vec<[f64; 2]>> = scenario_limit
            .as_ref()
            .map(|l| l.iter().map(|&x| [-x, x]).collect());
        let torque_range = intersect_ranges(
            scenario_range.clone(),
            plant_chain
                .actuators
                .iter()
                .map(|a| a.as_ref().and_then(|a| a.torque_range()))
                .collect(),
        );
        let torque_limit = torque_range
            .as_ref()
            .map(|r| r.iter().map(|[lo, hi]| lo.abs().max(hi.abs())).collect());
        let actuation_range = if self.actuator_limits_known {
            torque_range.clone()
        } else {
            scenario_range
        };
        self.criteria
            .check()
            .map_err(|e| invalid(path, "criteria", e.0))?;
        self.check_noise_and_probe(path)?;
        let sensor = self.force_sensor(path, &model)?;
        let (q0, qd0) = self.initial_state(path, &plant_chain)?;
        if let Err(e) = self.check_joint_limits(path, &model, &plant_chain, &q0) {
            if plant_problems.is_empty() {
                return Err(e);
            }
            plant_problems.push(problem_text(e));
        }
        self.check_target(path, &plant_chain)?;
        let forces = self.resolve_forces(path, &model, &plant_chain)?;
        let unknowns = super::unknowns::controller_unknowns(
            &model,
            &plant_chain,
            &controller_params,
            self.actuator_limits_known,
        );
        if self.strict && !unknowns.is_empty() {
            let list: Vec<String> = unknowns.iter().map(ToString::to_string).collect();
            let e = invalid(
                path,
                "strict",
                format!(
                    "the plant has {} feature(s) the controller's model lacks: {}; expected none with strict (remove them from the model, give the controller a model \
                     that has them, or run without --strict / \"strict\": true)",
                    unknowns.len(),
                    list.join("; ")
                ),
            );
            if plant_problems.is_empty() {
                return Err(e);
            }
            plant_problems.push(problem_text(e));
        }
        if !plant_problems.is_empty() {
            return Err(model_err(&plant_problems.join("; ")));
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
            torque_range,
            actuation_range,
            sensor,
            unknowns,
        })
    }

    /// The control period as whole physics steps, and the run's length in control ticks.
    fn timing(&self, path: &Path, physics_dt: f64) -> Result<(usize, usize), ScenarioError> {
        let control_period = self.control_period.unwrap_or(physics_dt);
        if !(control_period.is_finite() && control_period > 0.0) {
            return Err(invalid(
                path,
                "control_period",
                format!("{control_period}: expected a finite period > 0 s"),
            ));
        }
        let ratio = control_period / physics_dt;
        let control_every = ratio.round();
        if control_every < 1.0 || (ratio - control_every).abs() > 1e-9 * ratio.max(1.0) {
            return Err(invalid(
                path,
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
                path,
                "duration",
                format!(
                    "{:e} s is {ticks_f:e} control ticks of {control_period} s; at most {MAX_TICKS} are supported (the CSV has one row per tick)",
                    self.duration
                ),
            ));
        }
        let ticks = ticks_f as usize;
        if ticks == 0 {
            return Err(invalid(
                path,
                "duration",
                format!(
                    "{} s is shorter than one control period ({control_period} s)",
                    self.duration
                ),
            ));
        }
        Ok((control_every, ticks))
    }

    /// The controller's own model (`controller_model`), with the nominal gravity and the
    /// controller perturbation.
    fn controller_params(
        &self,
        path: &Path,
        base_dir: &Path,
        nominal: &MjcfChain,
        n: usize,
        model_path: &Path,
    ) -> Result<ChainParams, ScenarioError> {
        let mut controller_params = match self.controller_model.as_str() {
            "from-mjcf" => nominal.params.clone(),
            "table1" => ChainParams::table1(),
            file => {
                let p = base_dir.join(file);
                ChainParams::from_json_file(&p)
                    .map_err(|e| invalid(path, "controller_model", e.to_string()))?
            }
        };
        if controller_params.n() != n {
            return Err(invalid(
                path,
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
            .map_err(|m| invalid(path, "controller_perturbation", m.0))?;
        controller_params
            .validate()
            .map_err(|e| invalid(path, "controller_perturbation", e.to_string()))?;

        Ok(controller_params)
    }

    /// One torque limit per joint, if any.
    fn torque_limit(&self, path: &Path, n: usize) -> Result<Option<Vec<f64>>, ScenarioError> {
        let torque_limit = match &self.torque_limit {
            None => None,
            Some(v) => {
                let lim = match v.len() {
                    1 => vec![v[0]; n],
                    k if k == n => v.clone(),
                    k => {
                        return Err(invalid(
                            path,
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
                        path,
                        &format!("torque_limit[{i}]"),
                        format!("{x}: expected a finite limit > 0 N m"),
                    ));
                }
                Some(lim)
            }
        };
        Ok(torque_limit)
    }

    /// Noise levels and the analysis probe force.
    fn check_noise_and_probe(&self, path: &Path) -> Result<(), ScenarioError> {
        for (name, v) in [
            ("noise.q", self.noise.q),
            ("noise.qd", self.noise.qd),
            ("noise.force", self.noise.force),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(
                    path,
                    name,
                    format!("{v}: expected a finite standard deviation >= 0"),
                ));
            }
        }
        if !(self.motor_error.gain.is_finite() && self.motor_error.gain > 0.0) {
            return Err(invalid(
                path,
                "motor_error.gain",
                format!(
                    "{}: expected a finite torque gain > 0 (delivered over commanded torque)",
                    self.motor_error.gain
                ),
            ));
        }
        if !(self.motor_error.noise.is_finite() && self.motor_error.noise >= 0.0) {
            return Err(invalid(
                path,
                "motor_error.noise",
                format!(
                    "{}: expected a finite standard deviation >= 0 (N m)",
                    self.motor_error.noise
                ),
            ));
        }
        if self.noise.force != 0.0 && matches!(self.measurement, Measurement::Observer { .. }) {
            return Err(invalid(
                path,
                "noise.force",
                format!(
                    "{}: the observer measures no force (it estimates it from q, q̇ and the \
                     applied torque, so noise.q and noise.qd reach it); expected 0 with \
                     measurement kind \"observer\"",
                    self.noise.force
                ),
            ));
        }
        if !(self.analysis.probe_force.is_finite() && self.analysis.probe_force > 0.0) {
            return Err(invalid(
                path,
                "analysis.probe_force",
                format!(
                    "{}: expected a finite force > 0 N",
                    self.analysis.probe_force
                ),
            ));
        }
        Ok(())
    }

    /// The force sensor `measurement: sensor` names, resolved against the model.
    fn force_sensor(
        &self,
        path: &Path,
        model: &Model,
    ) -> Result<Option<ForceSensor>, ScenarioError> {
        let sensor = match &self.measurement {
            Measurement::Exact => None,
            Measurement::Observer { gain } => {
                if !(gain.is_finite() && *gain > 0.0) {
                    return Err(invalid(
                        path,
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
                            path,
                            "measurement.cutoff",
                            format!("{c}: expected a cut-off frequency > 0 Hz"),
                        ));
                    }
                }
                let id = model
                    .id(ObjKind::Sensor, sensor)
                    .map_err(|e| invalid(path, "measurement.sensor", e.to_string()))?;
                if model.sensor_type()[id] != Model::SENSOR_FORCE {
                    return Err(invalid(
                        path,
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

        Ok(sensor)
    }

    /// The initial joint angles (given, or by inverse kinematics of the tip) and velocities.
    fn initial_state(
        &self,
        path: &Path,
        plant_chain: &MjcfChain,
    ) -> Result<(Vec<f64>, Vec<f64>), ScenarioError> {
        let n = plant_chain.params.n();
        let init = &self.initial;
        let q0 = match (&init.q, &init.tip) {
            (Some(_), Some(_)) => {
                return Err(invalid(
                    path,
                    "initial",
                    "give either q or tip, not both".to_string(),
                ));
            }
            (None, None) => {
                return Err(invalid(
                    path,
                    "initial",
                    "expected q (joint angles) or tip (a position for IK)".to_string(),
                ));
            }
            (Some(q), None) => {
                if q.len() != n {
                    return Err(invalid(
                        path,
                        "initial.q",
                        format!(
                            "expected {n} joint angles (rad) for this {n}-joint arm, got {}",
                            q.len()
                        ),
                    ));
                }
                if let Some((i, v)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                    return Err(invalid(
                        path,
                        &format!("initial.q[{i}]"),
                        format!("{v}: expected a finite angle (rad)"),
                    ));
                }
                if init.elbow.is_some() || init.distal_angles.is_some() {
                    return Err(invalid(
                        path,
                        "initial",
                        "elbow and distal_angles only apply with tip".to_string(),
                    ));
                }
                q.clone()
            }
            (None, Some(tip)) => {
                if !tip.iter().all(|v| v.is_finite()) {
                    return Err(invalid(
                        path,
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
                        path,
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
                .map_err(|m| invalid(path, "initial.tip", m.to_string()))?
            }
        };
        let qd0 = match &init.qd {
            None => vec![0.0; n],
            Some(qd) if qd.len() != n => {
                return Err(invalid(
                    path,
                    "initial.qd",
                    format!("expected {n} joint velocities (rad/s), got {}", qd.len()),
                ));
            }
            Some(qd) => {
                if let Some((i, v)) = qd.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                    return Err(invalid(
                        path,
                        &format!("initial.qd[{i}]"),
                        format!("{v}: expected a finite velocity (rad/s)"),
                    ));
                }
                qd.clone()
            }
        };

        Ok((q0, qd0))
    }

    /// The initial posture must lie within the plant's joint limits (MuJoCo would push the
    /// joint back with a limit force at the first step).
    fn check_joint_limits(
        &self,
        path: &Path,
        model: &Model,
        plant_chain: &MjcfChain,
        q0: &[f64],
    ) -> Result<(), ScenarioError> {
        if !model.enabled("limit") {
            return Ok(());
        }
        let field = if self.initial.q.is_some() {
            "initial.q"
        } else {
            "initial.tip"
        };
        let mut bad = Vec::new();
        for (l, &j) in plant_chain.joint_ids.iter().enumerate() {
            let [lo, hi] = model.jnt_range()[j];
            if model.jnt_limited()[j] != 0 && !(lo..=hi).contains(&q0[l]) {
                bad.push(format!(
                    "joint '{}' starts at q[{l}] = {} rad, outside its range [{lo}, {hi}] rad",
                    plant_chain.joints[l], q0[l]
                ));
            }
        }
        if bad.is_empty() {
            Ok(())
        } else {
            Err(invalid(
                path,
                field,
                format!(
                    "{}; expected an initial posture within the joint limits",
                    bad.join("; ")
                ),
            ))
        }
    }

    /// The task target x0 must be finite and strictly inside the arm's reach.
    fn check_target(&self, path: &Path, plant_chain: &MjcfChain) -> Result<(), ScenarioError> {
        let x0 = self.controller.x0;
        if !x0.iter().all(|v| v.is_finite()) {
            return Err(invalid(
                path,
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
                path,
                "controller.x0",
                format!(
                    "target [{}, {}] is {r0:.4} m from the base, out of the arm's reach ({reach:.4} m)",
                    x0[0], x0[1]
                ),
            ));
        }

        Ok(())
    }

    /// Each force checked and resolved against the model.
    fn resolve_forces(
        &self,
        path: &Path,
        model: &Model,
        plant_chain: &MjcfChain,
    ) -> Result<Vec<ResolvedForce>, ScenarioError> {
        if self.forces.len() > MAX_FORCES {
            return Err(invalid(
                path,
                "forces",
                format!(
                    "{} forces: at most {MAX_FORCES} are supported",
                    self.forces.len()
                ),
            ));
        }
        let mut forces = Vec::with_capacity(self.forces.len());
        for (i, f) in self.forces.iter().enumerate() {
            let field = format!("forces[{i}]");
            f.profile
                .validate()
                .map_err(|m| invalid(path, &format!("{field}.profile"), m.0))?;
            // The force is sampled once per physics step: at or above half that rate a
            // sinusoid aliases into a slower one that the scenario does not describe.
            let nyquist = 0.5 / model.timestep();
            if let crate::forces::ForceProfile::Sinusoid { frequency, .. } = &f.profile
                && *frequency >= nyquist
            {
                return Err(invalid(
                    path,
                    &format!("{field}.profile.frequency"),
                    format!(
                        "{frequency} Hz: expected a frequency below {nyquist} Hz, half the physics rate (dt = {} s); faster, the sampled force aliases",
                        model.timestep()
                    ),
                ));
            }
            forces.push(
                resolve_force(model, plant_chain, f)
                    .map_err(|m| invalid(path, &format!("{field}.at"), m.to_string()))?,
            );
        }

        Ok(forces)
    }
}

/// A scenario error as one item of the plant's list: its field and message (the file is named
/// once, by the list).
fn problem_text(e: ScenarioError) -> String {
    match e {
        ScenarioError::Invalid { field, message, .. } => format!("{field}: {message}"),
        e => e.to_string(),
    }
}

/// The per-joint intersection of the scenario's symmetric limits and the motors' own ranges;
/// `None` when neither limits any joint.
fn intersect_ranges(
    scenario: Option<Vec<[f64; 2]>>,
    model: Vec<Option<[f64; 2]>>,
) -> Option<Vec<[f64; 2]>> {
    if scenario.is_none() && model.iter().all(Option::is_none) {
        return None;
    }
    let unlimited = [f64::NEG_INFINITY, f64::INFINITY];
    Some(
        model
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let s = scenario.as_ref().map_or(unlimited, |s| s[i]);
                let m = m.unwrap_or(unlimited);
                [s[0].max(m[0]), s[1].min(m[1])]
            })
            .collect(),
    )
}

/// Why a force's `at` does not name a point of the arm.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
enum ForceAtError {
    /// No such body.
    #[error("'{name}': {error}")]
    NoBody {
        /// The name given.
        name: String,
        /// MuJoCo's lookup error (lists the bodies there are).
        error: MjError,
    },
    /// The body does not move with any link.
    #[error("body '{name}' is not part of the arm (it does not move with any link)")]
    NotOnArm {
        /// The name given.
        name: String,
    },
}

fn resolve_force(
    model: &Model,
    chain: &MjcfChain,
    spec: &ForceSpec,
) -> Result<ResolvedForce, ForceAtError> {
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
        .map_err(|error| ForceAtError::NoBody {
            name: spec.at.clone(),
            error,
        })?;
    match chain.body_com_in_link(id) {
        Some((link, p)) => Ok(ResolvedForce {
            spec: spec.clone(),
            at_tip: false,
            body: Some(id),
            link_point: (link, p),
        }),
        None => Err(ForceAtError::NotOnArm {
            name: spec.at.clone(),
        }),
    }
}
