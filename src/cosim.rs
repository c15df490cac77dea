//! Scenario → run: builds the plant, the scenario's law (found in the registry,
//! [`crate::control::laws`]) and the stages from a resolved scenario and hands them to the loop
//! ([`crate::sim::simulate`]). A controller built by hand goes through [`run_with`].

use nalgebra::Vector2;
use serde::Serialize;

use crate::control::laws::{self, LawContext, LawError, UnknownLaw};
use crate::control::{ControlError, Controller, MomentumObserver};
use crate::model::{Elbow, inverse_kinematics};
use crate::model::{PlanarChain, VecN};
use crate::record::{MemorySink, RecordSink, TimeSeries};
use crate::scenario::{Measurement, Resolved};
use crate::sim::{
    Actuation, AnalyticPlant, AppliedForce, ForcePoint, ForceSource, LoopError, LoopSetup,
    MujocoPlant, NoiseLevels, Outcome, Reference, Sensing, Snapshots, Stages, Workspace, simulate,
    snapshot_times,
};

pub use crate::sim::{Abort, MAX_FORCES};

/// Which plant the loop drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PlantKind {
    /// MuJoCo, the physics engine.
    Mujoco,
    /// The analytic model of the plant MJCF, integrated at the physics step with the scheme the
    /// model's `integrator` selects.
    Analytic,
}

/// Why a run could not start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// The controller rejected its configuration or the initial state.
    // The cause is part of the message (not `source()`), so `{:#}` does not print it twice.
    #[error("{}: controller: {error}", .path.display())]
    Controller {
        /// Scenario file.
        path: std::path::PathBuf,
        /// Why.
        error: ControlError,
    },
    /// A user's controller refused the initial state.
    #[error("{}: controller: {message}", .path.display())]
    Start {
        /// Scenario file.
        path: std::path::PathBuf,
        /// Its message.
        message: String,
    },
    /// The scenario's law is not registered.
    #[error("{}: controller.kind: {error}", .path.display())]
    UnknownLaw {
        /// Scenario file.
        path: std::path::PathBuf,
        /// The name and the registered ones.
        error: UnknownLaw,
    },
    /// The law refused its parameters or the arm.
    // As `Controller`: the cause is part of the message.
    #[error("{}: {error}", .path.display())]
    Law {
        /// Scenario file.
        path: std::path::PathBuf,
        /// Why.
        error: LawError,
    },
    /// The arm has a size no law is built for.
    #[error(
        "{}: the arm has {n} joints; the harness runs planar arms with 2 to 6 joints",
        .path.display()
    )]
    Joints {
        /// Scenario file.
        path: std::path::PathBuf,
        /// Joints.
        n: usize,
    },
    /// The plant or a model could not be built at the initial state.
    #[error("{}: {message}", .path.display())]
    Plant {
        /// Scenario file.
        path: std::path::PathBuf,
        /// Why.
        message: String,
    },
    /// The log's channels are inconsistent, or a sink failed.
    #[error("{}: {message}", .path.display())]
    Record {
        /// Scenario file.
        path: std::path::PathBuf,
        /// Why.
        message: String,
    },
    /// A sink failed during the loop (a full disk, …): the run simulated, but what it
    /// recorded is incomplete. The message names the file.
    #[error("{0}")]
    Sink(crate::record::SinkError),
}

impl SetupError {
    /// Whether the run had started simulating when it failed (a sink failed mid-run), so
    /// something was simulated but not recorded.
    pub fn simulated(&self) -> bool {
        matches!(self, SetupError::Sink(_))
    }
}

/// A finished (or stopped) run held in memory: the log, the arm's poses for the stroboscopic
/// picture, and the abort record if it stopped early.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// One row per control tick (or the envelope of a decimated copy).
    pub log: TimeSeries,
    /// The arm and its forces at moments through the run, dense after each force edge
    /// ([`crate::sim::snapshot_times`]).
    pub poses: Snapshots,
    /// Set if the run stopped early.
    pub abort: Option<Abort>,
    /// Joints.
    pub n: usize,
}

/// Runs the scenario's law (`controller.kind`) on the chosen plant and keeps the whole log in
/// memory.
///
/// # Errors
/// [`SetupError`] when the run cannot start; problems during the run end it with an
/// [`Abort`] instead.
pub fn run(resolved: &Resolved, plant: PlantKind) -> Result<RunOutput, SetupError> {
    let mut sink = MemorySink::full();
    let out = run_into(resolved, plant, &mut sink)?;
    Ok(RunOutput {
        log: sink.into_series(),
        poses: out.poses,
        abort: out.abort,
        n: resolved.n(),
    })
}

/// Runs the scenario's law (`controller.kind`) on the chosen plant, every row to `sink`.
///
/// # Errors
/// As [`run`], and a sink that fails.
pub fn run_into<S: RecordSink>(
    resolved: &Resolved,
    plant: PlantKind,
    sink: &mut S,
) -> Result<Outcome, SetupError> {
    crate::with_chain_size!(resolved.n(), N => scenario_law::<N, S>(resolved, plant, sink), _ => Err(SetupError::Joints {
        path: resolved.path.clone(),
        n: resolved.n(),
    }))
}

/// Builds the scenario's law for an N-joint arm and runs it.
fn scenario_law<const N: usize, S: RecordSink>(
    resolved: &Resolved,
    plant: PlantKind,
    sink: &mut S,
) -> Result<Outcome, SetupError> {
    let mut c = build_law::<N>(resolved)?;
    run_with(resolved, plant, &mut c, sink)
}

/// The scenario's law (`controller.kind`) built for an N-joint arm on the controller's own
/// model.
///
/// # Errors
/// [`SetupError::UnknownLaw`], [`SetupError::Law`] for parameters or an arm it refuses.
pub fn build_law<const N: usize>(resolved: &Resolved) -> Result<laws::BoxedLaw<N>, SetupError> {
    let section = &resolved.scenario.controller;
    let law = laws::find(&section.kind).map_err(|error| SetupError::UnknownLaw {
        path: resolved.path.clone(),
        error,
    })?;
    let refused = |error| SetupError::Law {
        path: resolved.path.clone(),
        error,
    };
    law.check_joints(resolved.n()).map_err(refused)?;
    // Again here: a study or `--controller` may set the kind after the scenario resolved.
    law.check_section(section).map_err(refused)?;
    laws::check_shapes(section, N).map_err(refused)?;
    let chain = controller_chain::<N>(resolved)?;
    let q0 = VecN::<N>::from_column_slice(&resolved.q0);
    let ik = || ik_posture::<N>(resolved, &q0);
    let ctx = LawContext {
        model: &chain,
        q0,
        qd0: VecN::<N>::from_column_slice(&resolved.qd0),
        section,
        ik_posture: &ik,
        law: &law,
    };
    law.build::<N>(&ctx).map_err(refused)
}

/// The posture that puts the controller model's tip at x0, on the scenario's IK branch: the
/// `initial` section's elbow and distal angles when it places the tip, otherwise the elbow
/// branch and the distal segment directions of q0 (for links along +x: the sign of q2 and the
/// absolute link angles).
fn ik_posture<const N: usize>(
    resolved: &Resolved,
    q0: &VecN<N>,
) -> Result<VecN<N>, crate::invalid::Invalid> {
    let params = &resolved.controller_params;
    let init = &resolved.scenario.initial;
    let (distal, elbow) = match &init.tip {
        Some(_) => (
            init.distal_angles
                .clone()
                .unwrap_or_else(|| vec![0.0; N.saturating_sub(2)]),
            init.elbow.unwrap_or_default(),
        ),
        None => {
            // The IK takes segment directions (joint to next joint), not link-frame angles:
            // φ_i = θ_i + angle of next_i, θ_i = Σ (q_j + offset_j). They differ whenever a link
            // does not point along its frame's +x (issue 21: the target was 2.74 m out).
            let mut theta = 0.0;
            let phi: Vec<f64> = (0..N)
                .map(|i| {
                    theta += q0[i] + params.links[i].offset;
                    let next = params.links[i].next;
                    theta + next[1].atan2(next[0])
                })
                .collect();
            // The branch is the sign of the bend from segment 1 to segment 2 (q2 for Table I).
            let bend = (phi[1] - phi[0] + std::f64::consts::PI)
                .rem_euclid(2.0 * std::f64::consts::PI)
                - std::f64::consts::PI;
            let elbow = if bend >= 0.0 {
                Elbow::Positive
            } else {
                Elbow::Negative
            };
            (phi[2..].to_vec(), elbow)
        }
    };
    let q = inverse_kinematics(params, resolved.scenario.controller.x0, &distal, elbow)
        .map_err(|e| crate::invalid::Invalid(e.to_string()))?;
    Ok(VecN::<N>::from_column_slice(&q))
}

/// The controller's own model of the arm (the scenario's `controller_model`), as a chain.
///
/// # Errors
/// [`SetupError::Plant`] when the parameters do not make an N-link chain.
pub fn controller_chain<const N: usize>(resolved: &Resolved) -> Result<PlanarChain<N>, SetupError> {
    PlanarChain::<N>::new(&resolved.controller_params).map_err(|e| SetupError::Plant {
        path: resolved.path.clone(),
        message: e.to_string(),
    })
}

/// Runs any controller on the scenario's plant, forces, sensing and actuation, every row to
/// `sink`. The scenario's `controller` section still defines the target impedance (Md, Cd, Gd,
/// x0) the run is measured against (x_imp, e, w).
///
/// # Errors
/// [`SetupError`] when the plant cannot be built, the controller refuses the initial state,
/// the channels are inconsistent or the sink fails.
pub fn run_with<const N: usize, C: Controller<N>, S: RecordSink>(
    resolved: &Resolved,
    plant: PlantKind,
    controller: &mut C,
    sink: &mut S,
) -> Result<Outcome, SetupError> {
    let path = &resolved.path;
    let fail = |message: String| SetupError::Plant {
        path: path.clone(),
        message,
    };
    if resolved.n() != N {
        return Err(SetupError::Joints {
            path: path.clone(),
            n: resolved.n(),
        });
    }
    let q0 = VecN::<N>::from_column_slice(&resolved.q0);
    let qd0 = VecN::<N>::from_column_slice(&resolved.qd0);
    let geometry =
        PlanarChain::<N>::new(&resolved.plant_chain.params).map_err(|e| fail(e.to_string()))?;
    let ctrl_chain = controller_chain::<N>(resolved)?;
    let sc = &resolved.scenario;
    let target = sc.controller.target;
    let factors = target.factorise().map_err(|error| SetupError::Controller {
        path: path.clone(),
        error,
    })?;
    let reference = Reference {
        target,
        factors,
        x0: Vector2::from(sc.controller.x0),
    };
    let forces: Vec<AppliedForce> = resolved
        .forces
        .iter()
        .map(|f| AppliedForce {
            at: if f.at_tip {
                ForcePoint::Tip
            } else {
                ForcePoint::Link {
                    link: f.link_point.0,
                    point: Vector2::from(f.link_point.1),
                }
            },
            profile: f.spec.profile.clone(),
        })
        .collect();
    let edges: Vec<f64> = forces.iter().flat_map(|f| f.profile.edges()).collect();
    let snapshots = snapshot_times(resolved.ticks as f64 * resolved.control_dt(), &edges);
    let setup = LoopSetup {
        physics_dt: resolved.physics_dt,
        control_every: resolved.control_every,
        ticks: resolved.ticks,
        forces: &forces,
        geometry: &geometry,
        reference: &reference,
        workspace: Workspace::of(&resolved.plant_chain.params),
        snapshots: &snapshots,
    };
    let dtc = resolved.control_dt();
    let source = match (&sc.measurement, resolved.sensor) {
        (Measurement::Sensor { cutoff, .. }, Some(_)) => ForceSource::sensor(*cutoff, dtc),
        (Measurement::Observer { gain }, _) => {
            match MomentumObserver::new(ctrl_chain.clone(), *gain, &q0, &qd0) {
                Ok(o) => ForceSource::Observer(Box::new(o)),
                Err(e) => {
                    // As any failure during the run: the run stops at t = 0 with the reason.
                    sink.end().map_err(|e| SetupError::Record {
                        path: path.clone(),
                        message: e.to_string(),
                    })?;
                    return Ok(Outcome {
                        poses: Snapshots::default(),
                        abort: Some(Abort {
                            time: 0.0,
                            reason: format!("observer: {e}"),
                            q: resolved.q0.clone(),
                            qd: resolved.qd0.clone(),
                        }),
                        layout: Default::default(),
                    });
                }
            }
        }
        _ => ForceSource::Exact,
    };
    let noise = NoiseLevels {
        seed: sc.noise.seed,
        q: sc.noise.q,
        qd: sc.noise.qd,
        force: sc.noise.force,
    };
    let mut stages = Stages {
        sensing: Sensing::new(noise, source, sc.filter_force, ctrl_chain),
        actuation: Actuation::new(sc.delay_ticks, resolved.ticks, None)
            .with_range(resolved.actuation_range.as_deref())
            .with_motor_error(sc.motor_error.gain, sc.motor_error.noise, sc.noise.seed),
    };
    let record = |e: &dyn std::fmt::Display| SetupError::Record {
        path: path.clone(),
        message: e.to_string(),
    };
    let map = |e: LoopError<C::Error>| match e {
        LoopError::Start(e) => SetupError::Start {
            path: path.clone(),
            message: e.to_string(),
        },
        LoopError::Sink(e) => SetupError::Sink(e),
        e => record(&e),
    };
    match plant {
        PlantKind::Mujoco => {
            let mut p = MujocoPlant::<N>::new(&resolved.model, &resolved.plant_chain, &q0, &qd0)
                .map_err(|e| fail(e.to_string()))?
                .with_sensor(resolved.sensor);
            simulate(&setup, &mut p, controller, &mut stages, sink).map_err(map)
        }
        PlantKind::Analytic => {
            // The scheme the plant model selects, so both plants take the same steps.
            let scheme = crate::mjcf::analytic_scheme(resolved.model.integrator());
            let mut p = AnalyticPlant::new(geometry.clone(), &q0, &qd0, resolved.physics_dt)
                .with_scheme(scheme);
            simulate(&setup, &mut p, controller, &mut stages, sink).map_err(map)
        }
    }
}
