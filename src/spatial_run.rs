//! Spatial scenario → run → outputs, the spatial counterpart of [`crate::cosim`] and
//! [`crate::runner`]: builds the plant (MuJoCo or the analytic chain), the scenario's law from
//! its registry entry ([`crate::control::Law::build_spatial`]) on the controller's own model,
//! and the stages, hands them to [`simulate_spatial`], and writes `timeseries.csv` (one column
//! per task component), `summary.json` ([`SpatialSummary`]: the final tip against the law's
//! static prediction `x0 + Gd⁻¹ f`, and the files written), `timeseries.png` and the figures of
//! [`crate::io::spatial_output`] (`response.png`; `poses.png` and `animation.gif`: the arm in a
//! front and a top view) and `report.html` ([`crate::io::spatial_html`]).
//!
//! Still planar-only: the analysis probes, variants and `--controller a,b` comparisons.

use std::path::{Path, PathBuf};

use nalgebra::{Rotation3, SVector, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::control::laws::{self, SpatialLawContext};
use crate::control::{ImpedanceTarget, MomentumObserver};
use crate::cosim::{PlantKind, SetupError};
use crate::io::figures::views::ArmFrame;
use crate::io::output::{self, OutputError};
use crate::model::spatial::SpatialChain;
use crate::model::spatial::ik::{IkTarget, SpatialIk};
use crate::model::{ArmModel, PoseTask, VecN};
use crate::record::channels::TAU;
use crate::record::{CsvSink, Layout, MemorySink, RecordSink, SinkError, TimeSeries};
use crate::runner::{RunError, RunRequest};
use crate::scenario::spatial::{
    ActuatorInput, SpatialMeasurement, SpatialResolved, SpatialScenario, SpatialTask,
};
use crate::sim::{
    Abort, Actuation, MAX_LOADS, SpatialAnalyticPlant, SpatialAppliedLoad, SpatialLoopSetup,
    SpatialMujocoPlant, SpatialNoise, SpatialOutcome, SpatialPoint, SpatialReference,
    SpatialSensing, SpatialSnapshots, SpatialStages, TaskGeometry, WrenchSource, simulate_spatial,
    snapshot_times,
};

/// A task model the spatial runner builds for both sides (the plant's geometry and the
/// controller's model): [`SpatialChain`] for m = 3, [`PoseTask`] for m = 6, whose orientation
/// reference is the plant's tip orientation at the initial state on both sides.
pub trait SpatialTaskModel<const N: usize, const M: usize>:
    ArmModel<N, M> + TaskGeometry<N, M> + Clone + Send + Sync + 'static
{
    /// The model on `chain` with the pose reference `reference` (ignored for m = 3).
    fn with_reference(chain: SpatialChain<N>, reference: Rotation3<f64>) -> Self;
}

impl<const N: usize> SpatialTaskModel<N, 3> for SpatialChain<N> {
    fn with_reference(chain: SpatialChain<N>, _reference: Rotation3<f64>) -> Self {
        chain
    }
}

impl<const N: usize> SpatialTaskModel<N, 6> for PoseTask<N> {
    fn with_reference(chain: SpatialChain<N>, reference: Rotation3<f64>) -> Self {
        PoseTask::new(chain, reference)
    }
}

/// The statics of a run: where an impedance law with an exact model settles under the final
/// tip load, against where the tip is at the end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Statics {
    /// The task target x0.
    pub x0: Vec<f64>,
    /// The final task force f of the tip loads (their final values, mapped to the task at the
    /// final state), N (and N m for a pose task).
    pub task_force: Vec<f64>,
    /// Gd⁻¹ f.
    pub displacement: Vec<f64>,
    /// The prediction x0 + Gd⁻¹ f of the target impedance's statics (12).
    pub predicted: Vec<f64>,
    /// The task coordinates at the end of the run.
    pub final_x: Vec<f64>,
    /// |x − (x0 + Gd⁻¹ f)| at the end (m; m and rad mixed for a pose task).
    pub error: f64,
    /// That error over |Gd⁻¹ f|, when the tip is loaded.
    pub relative_error: Option<f64>,
}

/// `summary.json` of a spatial run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpatialSummary {
    /// The scenario file.
    pub scenario: String,
    /// Its description.
    pub description: String,
    /// The task.
    pub task: SpatialTask,
    /// Joints.
    pub joints: usize,
    /// Task dimension m.
    pub task_dimension: usize,
    /// The law.
    pub controller: String,
    /// Which plant ran.
    pub plant: PlantKind,
    /// `completed` or `stopped`.
    pub status: String,
    /// Why and when it stopped, if it did.
    pub abort: Option<Abort>,
    /// Simulated time (s) up to the last good state.
    pub simulated_time: f64,
    /// Physics step (s).
    pub physics_dt: f64,
    /// Physics steps per control tick.
    pub control_every: usize,
    /// The timeseries.csv columns.
    pub columns: Vec<String>,
    /// The statics against the law's prediction (none for a run that stopped early: its last
    /// state is not a rest).
    pub statics: Option<Statics>,
    /// RMS of |e| = |x − x_imp| over the run.
    pub rms_e: f64,
    /// Largest |e|.
    pub max_e: f64,
    /// Largest |τ_i| commanded, per joint (N m).
    pub peak_tau: Vec<f64>,
    /// What the controller's model does not know about the plant.
    pub unknowns: Vec<String>,
    /// The command that reproduces the run.
    pub reproduce: String,
    /// The files the run wrote into its directory (names; `summary.json` last, written last).
    pub files: Vec<String>,
}

/// RMS and max of |e| and the peak torques, streamed (a run's summary, a study's case).
#[derive(Debug, Default)]
pub(crate) struct Metrics {
    e: (usize, usize),
    tau: (usize, usize),
    sum_e2: f64,
    max_e: f64,
    rows: usize,
    peak_tau: Vec<f64>,
}

impl Metrics {
    /// RMS of |e| over the rows seen (0 without rows).
    pub(crate) fn rms_e(&self) -> f64 {
        if self.rows > 0 {
            (self.sum_e2 / self.rows as f64).sqrt()
        } else {
            0.0
        }
    }

    /// The largest |e| seen.
    pub(crate) fn max_e(&self) -> f64 {
        self.max_e
    }

    /// The largest |τ_i| commanded on any joint, once a row was seen.
    pub(crate) fn peak_torque(&self) -> Option<f64> {
        self.peak_tau.iter().copied().reduce(f64::max)
    }
}

impl RecordSink for Metrics {
    fn begin(&mut self, layout: &Layout, _rows: usize) -> Result<(), SinkError> {
        let find = |key: &str| {
            layout
                .slots()
                .iter()
                .find(|s| s.channel.key == key)
                .map_or((0, 0), |s| (s.offset, s.width))
        };
        self.e = find("task_e");
        self.tau = find(TAU.key);
        self.peak_tau = vec![0.0; self.tau.1];
        Ok(())
    }
    fn row(&mut self, row: &[f64]) -> Result<(), SinkError> {
        let (o, w) = self.e;
        let e2: f64 = row[o..o + w].iter().map(|v| v * v).sum();
        self.sum_e2 += e2;
        self.max_e = self.max_e.max(e2.sqrt());
        self.rows += 1;
        let (o, w) = self.tau;
        for (p, v) in self.peak_tau.iter_mut().zip(&row[o..o + w]) {
            *p = p.max(v.abs());
        }
        Ok(())
    }
    fn end(&mut self) -> Result<(), SinkError> {
        Ok(())
    }
}

/// What [`run_spatial_into`] returns besides the rows.
#[derive(Debug, Clone)]
pub struct SpatialRun {
    /// The loop's outcome.
    pub outcome: SpatialOutcome,
    /// The statics at the end.
    pub statics: Statics,
    /// The arm at each snapshot in 3-D, with the loads acting then (for the figures).
    pub frames: Vec<ArmFrame>,
    /// Gd⁻¹ of the target, m × m row-major (zeros for a singular Gd).
    pub gd_inverse: Vec<f64>,
    /// The posture q* the law was given (rad).
    pub posture: Vec<f64>,
}

/// The arm of each snapshot as the figures draw it: the base (the chain's origin), the link
/// origins and the tip, and each load (at most [`MAX_LOADS`], as the loop applies them) at the
/// point it acts on, at the snapshot's time.
fn arm_frames<const N: usize>(
    chain: &SpatialChain<N>,
    snapshots: &SpatialSnapshots,
    loads: &[SpatialAppliedLoad],
) -> Vec<ArmFrame> {
    (0..snapshots.times.len())
        .map(|i| {
            let t = snapshots.times[i];
            let pose = snapshots.pose(i);
            let tip = pose.last().copied().unwrap_or_else(Vector3::zeros);
            let q = VecN::<N>::from_column_slice(snapshots.joints(i));
            let mut points = Vec::with_capacity(pose.len() + 1);
            points.push(Vector3::zeros());
            points.extend_from_slice(pose);
            let forces = loads
                .iter()
                .take(MAX_LOADS)
                .map(|l| {
                    let w = l.at(t);
                    let at = match w.at {
                        SpatialPoint::Tip => tip,
                        SpatialPoint::Link { link, point } => {
                            chain.point_position(link, &point, &q).unwrap_or(tip)
                        }
                    };
                    (at, w.force)
                })
                .collect();
            ArmFrame { t, points, forces }
        })
        .collect()
}

fn setup_error(r: &SpatialResolved, message: String) -> SetupError {
    SetupError::Plant {
        path: r.path.clone(),
        message,
    }
}

/// Runs the scenario's law on the chosen plant, every row to `sink`.
///
/// # Errors
/// [`SetupError`] when the run cannot start (the law refuses its parameters or the arm, the
/// plant cannot be built) or the sink fails; problems during the run end it with an [`Abort`].
pub fn run_spatial_into<S: RecordSink>(
    r: &SpatialResolved,
    plant: PlantKind,
    sink: &mut S,
) -> Result<SpatialRun, SetupError> {
    match (r.n(), r.m()) {
        (7, 3) => run_nm::<7, 3, SpatialChain<7>, S>(r, plant, sink),
        (7, 6) => run_nm::<7, 6, PoseTask<7>, S>(r, plant, sink),
        (6, 3) => run_nm::<6, 3, SpatialChain<6>, S>(r, plant, sink),
        (n, _) => Err(SetupError::Joints {
            path: r.path.clone(),
            n,
        }),
    }
}

/// The joint posture that puts the model's task at x0 (IK seeded and pulled toward q0).
fn ik_posture<const N: usize, const M: usize>(
    chain: &SpatialChain<N>,
    reference: &Rotation3<f64>,
    x0: &SVector<f64, M>,
    q0: &VecN<N>,
) -> Result<VecN<N>, crate::invalid::Invalid> {
    let position = Vector3::new(x0[0], x0[1], x0[2]);
    let target = if M == 6 {
        let phi = Vector3::new(x0[3], x0[4], x0[5]);
        IkTarget::Pose {
            position,
            rotation: (Rotation3::from_scaled_axis(phi) * reference).into_inner(),
        }
    } else {
        IkTarget::Position(position)
    };
    SpatialIk::new(chain)
        .solve(&target, q0)
        .map(|s| s.q)
        .map_err(|e| crate::invalid::Invalid(e.to_string()))
}

fn run_nm<const N: usize, const M: usize, A: SpatialTaskModel<N, M>, S: RecordSink>(
    r: &SpatialResolved,
    plant: PlantKind,
    sink: &mut S,
) -> Result<SpatialRun, SetupError> {
    let fail = |m: String| setup_error(r, m);
    let sc = &r.scenario;
    let q0 = VecN::<N>::from_column_slice(&r.q0);
    let qd0 = VecN::<N>::from_column_slice(&r.qd0);
    let plant_chain = SpatialChain::<N>::new(&r.arm.params).map_err(|e| fail(e.to_string()))?;
    let ctrl_chain =
        SpatialChain::<N>::new(&r.controller_params).map_err(|e| fail(e.to_string()))?;
    let pose_ref = Rotation3::from_matrix_unchecked(plant_chain.tip_pose(&q0).rotation);
    let geometry = A::with_reference(plant_chain.clone(), pose_ref);
    let model = A::with_reference(ctrl_chain.clone(), pose_ref);

    let section = &sc.controller;
    let target = ImpedanceTarget::<M>::deserialize(&section.target)
        .map_err(|e| fail(format!("controller.target: {e}")))?;
    let x0 = match &section.x0 {
        Some(x0) => SVector::<f64, M>::from_column_slice(x0),
        None => ArmModel::<N, M>::task_position(&geometry, &q0),
    };
    let posture = section
        .posture
        .as_ref()
        .map_or(q0, |p| VecN::<N>::from_column_slice(p));
    let law = laws::find(&section.kind).map_err(|error| SetupError::UnknownLaw {
        path: r.path.clone(),
        error,
    })?;
    let ik = || ik_posture::<N, M>(&ctrl_chain, &pose_ref, &x0, &q0);
    let ctx = SpatialLawContext {
        model: &model,
        q0,
        qd0,
        section,
        target,
        x0,
        posture,
        ik_posture: &ik,
        law: &law,
    };
    let mut controller = law
        .build_spatial::<N, M, A>(&ctx)
        .map_err(|error| SetupError::Law {
            path: r.path.clone(),
            error,
        })?;
    let factors = target.factorise().map_err(|error| SetupError::Controller {
        path: r.path.clone(),
        error,
    })?;
    let reference = SpatialReference {
        target,
        factors,
        x0,
    };
    let edges: Vec<f64> = r.loads.iter().flat_map(|l| l.profile.edges()).collect();
    let duration = r.ticks as f64 * r.control_dt();
    let snapshots = snapshot_times(duration, &edges);
    let setup = SpatialLoopSetup {
        physics_dt: r.physics_dt,
        control_every: r.control_every,
        ticks: r.ticks,
        loads: &r.loads,
        geometry: &geometry,
        snapshots: &snapshots,
    };
    let dtc = r.control_dt();
    let source = match &sc.measurement {
        SpatialMeasurement::Exact => WrenchSource::Exact,
        SpatialMeasurement::Sensor { cutoff } => WrenchSource::sensor(*cutoff, dtc),
        SpatialMeasurement::Observer { gain } => WrenchSource::Observer(Box::new(
            MomentumObserver::new(ctrl_chain.clone(), *gain, &q0, &qd0)
                .map_err(|e| fail(format!("measurement: observer: {e}")))?,
        )),
    };
    let nz = sc.noise;
    let noise = SpatialNoise {
        seed: nz.seed,
        q: nz.q,
        qd: nz.qd,
        force: nz.force,
        torque: nz.torque,
    };
    let limit: Option<Vec<f64>> = sc.torque_limit.as_ref().map(|l| {
        if l.len() == 1 {
            vec![l[0]; N]
        } else {
            l.clone()
        }
    });
    let mut stages = SpatialStages {
        sensing: SpatialSensing::new(noise, source),
        actuation: Actuation::new(sc.delay_ticks, r.ticks, limit.as_deref()),
    };
    let map = |e: crate::sim::LoopError<laws::LawError>| match e {
        crate::sim::LoopError::Start(e) => SetupError::Start {
            path: r.path.clone(),
            message: e.to_string(),
        },
        crate::sim::LoopError::Sink(e) => SetupError::Sink(e),
        e => SetupError::Record {
            path: r.path.clone(),
            message: e.to_string(),
        },
    };
    let (outcome, q_end) = match plant {
        PlantKind::Mujoco => {
            let mut p = match r.scenario.plant.actuators {
                ActuatorInput::Model => SpatialMujocoPlant::<N>::new(&r.model, &r.arm, &q0, &qd0),
                ActuatorInput::Ideal => {
                    SpatialMujocoPlant::<N>::with_ideal_torques(&r.model, &r.arm, &q0, &qd0)
                }
            }
            .map_err(|e| fail(e.to_string()))?;
            let out = simulate_spatial(
                &setup,
                &reference,
                &mut p,
                &mut controller,
                &mut stages,
                sink,
            )
            .map_err(map)?;
            (out, crate::sim::Plant::q(&p))
        }
        PlantKind::Analytic => {
            let scheme = crate::mjcf::analytic_scheme(r.model.integrator());
            let mut p = SpatialAnalyticPlant::new(plant_chain.clone(), &q0, &qd0, r.physics_dt)
                .with_scheme(scheme);
            let out = simulate_spatial(
                &setup,
                &reference,
                &mut p,
                &mut controller,
                &mut stages,
                sink,
            )
            .map_err(map)?;
            (out, crate::sim::Plant::q(&p))
        }
    };
    let statics = statics::<N, M, A>(r, &geometry, &reference, &q_end, duration);
    let frames = arm_frames(&plant_chain, &outcome.poses, &r.loads);
    let gd_inverse = reference
        .target
        .gd
        .try_inverse()
        .unwrap_or_else(nalgebra::SMatrix::zeros)
        .transpose()
        .as_slice()
        .to_vec();
    Ok(SpatialRun {
        outcome,
        statics,
        frames,
        gd_inverse,
        posture: posture.as_slice().to_vec(),
    })
}

/// [`Statics`] at the final state `q` (at time `t_end`).
fn statics<const N: usize, const M: usize, A: SpatialTaskModel<N, M>>(
    r: &SpatialResolved,
    geometry: &A,
    reference: &SpatialReference<M>,
    q: &VecN<N>,
    t_end: f64,
) -> Statics {
    let tip: Vector6<f64> = r
        .loads
        .iter()
        .filter(|l| l.at == SpatialPoint::Tip)
        .map(|l| {
            // The loads' values at the end (a profile still ramping: where it is there).
            let s = l.profile.at(t_end);
            let (f, m) = (l.force * s, l.torque * s);
            Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z)
        })
        .sum();
    let f = TaskGeometry::<N, M>::task_force(geometry, q, &tip);
    let gd_inv = reference
        .target
        .gd
        .try_inverse()
        .unwrap_or_else(nalgebra::SMatrix::zeros);
    let displacement = gd_inv * f;
    let predicted = reference.x0 + displacement;
    let x = ArmModel::<N, M>::task_position(geometry, q);
    let error = (x - predicted).norm();
    let v = |s: &SVector<f64, M>| s.as_slice().to_vec();
    Statics {
        x0: v(&reference.x0),
        task_force: v(&f),
        displacement: v(&displacement),
        predicted: v(&predicted),
        final_x: v(&x),
        error,
        relative_error: (displacement.norm() > 0.0).then(|| error / displacement.norm()),
    }
}

/// Rows kept in memory for the figure (an envelope beyond).
const FIGURE_ROWS: usize = 20_000;

/// What [`execute_spatial`] wrote.
#[derive(Debug, Clone)]
pub struct SpatialRunRecord {
    /// The summary (also `summary.json`).
    pub summary: SpatialSummary,
    /// The output directory.
    pub dir: PathBuf,
    /// The files written.
    pub files: Vec<PathBuf>,
}

/// `cosim run` on a spatial scenario: resolves it (with the request's model, controller
/// model, strict, a single `--controller`), runs it and writes its outputs into `req.out`.
///
/// # Errors
/// [`RunError`]: an invalid scenario, a run that cannot start, outputs that cannot be written.
pub fn execute_spatial(req: &RunRequest) -> Result<SpatialRunRecord, RunError> {
    let mut s = SpatialScenario::from_file(&req.scenario)?;
    match req.controllers.as_slice() {
        [] => {}
        [kind] => s.controller.kind = kind.clone(),
        _ => {
            return Err(RunError::Unsupported(format!(
                "{}: --controller with several laws compares planar runs only so far; run one law at a time on a spatial scenario",
                req.scenario.display()
            )));
        }
    }
    if let Some(site) = &req.tip_site {
        s.plant.tip_site = site.clone();
    }
    if let Some(cm) = &req.controller_model {
        s.controller_model = match cm.as_str() {
            "from-mjcf" => cm.clone(),
            file => std::path::absolute(file)
                .map_or_else(|_| file.to_string(), |p| p.display().to_string()),
        };
    }
    s.strict |= req.strict;
    let r = s.resolve(&req.scenario, req.model.as_deref())?;
    let inputs: Vec<&Path> = vec![&req.scenario, &r.model_path];
    let owns = |name: &str| output::RUN_FILES.contains(&name);
    let _lock = output::prepare(&req.out, "run", &owns, &inputs)?;
    output::remove_run_files(&req.out)?;
    let dir = req.out.clone();
    let csv_path = dir.join("timeseries.csv");
    let mut sinks = (
        CsvSink::new(&csv_path),
        Metrics::default(),
        MemorySink::decimated(if req.figures { FIGURE_ROWS } else { 4 }),
    );
    let run = run_spatial_into(&r, req.plant, &mut sinks).map_err(|e| {
        if e.simulated() {
            RunError::NotWritten(e.to_string())
        } else {
            e.into()
        }
    })?;
    let (_, metrics, figure_copy) = sinks;
    let log = figure_copy.into_series();
    let mut files = vec![csv_path];
    let not_written = |e: OutputError| RunError::NotWritten(e.to_string());
    let mut summary = summarize(req, &r, &run, &metrics);
    if req.figures {
        let p = dir.join("timeseries.png");
        output::draw_atomically(&p, |tmp| {
            crate::io::figures::spatial::spatial_timeseries_figure(
                &log,
                &run.statics.x0,
                &format!(
                    "{} on {} ({:?} task, m = {}): {}",
                    summary.controller,
                    r.model_path.display(),
                    r.scenario.task,
                    r.m(),
                    summary.status
                ),
                tmp,
            )
            .map_err(|e| OutputError::Plot(e.to_string()))
        })
        .map_err(not_written)?;
        files.push(p);
        let figures = crate::io::spatial_output::SpatialFigures {
            log: &log,
            run: &run,
            x0: position(&run.statics.x0),
            predicted: Some(position(&run.statics.predicted)),
            windows: windows(&r),
            title: format!("{}, {}", file_name(&req.scenario), summary.controller),
            status: if summary.abort.is_some() {
                " (STOPPED)"
            } else {
                ""
            },
            animation: req.animation,
        };
        crate::io::spatial_output::write_spatial_figures(&dir, &figures, &mut files)
            .map_err(not_written)?;
    }
    files.push(
        crate::io::spatial_html::write_spatial_report(
            &dir,
            &summary,
            &r.scenario,
            &run.outcome.layout.column_docs(),
        )
        .map_err(not_written)?,
    );
    let s = dir.join("summary.json");
    summary.files = files
        .iter()
        .chain(std::iter::once(&s))
        .filter_map(|p| p.file_name())
        .map(|f| f.to_string_lossy().into_owned())
        .collect();
    let text =
        serde_json::to_string_pretty(&summary).map_err(|e| RunError::NotWritten(e.to_string()))?;
    crate::io::files::write_atomically(&s, (text + "\n").as_bytes())
        .map_err(|e| RunError::NotWritten(format!("{}: {e}", s.display())))?;
    files.push(s);
    Ok(SpatialRunRecord {
        summary,
        dir,
        files,
    })
}

/// The first three task coordinates (the tip position; m = 3 and 6 both start with it).
fn position(v: &[f64]) -> Vector3<f64> {
    crate::io::spatial_output::position(v).unwrap_or_else(|| Vector3::repeat(f64::NAN))
}

/// When the loads act (s), sorted.
fn windows(r: &SpatialResolved) -> Vec<(f64, f64)> {
    let mut w: Vec<(f64, f64)> = r.loads.iter().flat_map(|l| l.profile.windows()).collect();
    w.sort_by(|a, b| a.0.total_cmp(&b.0));
    w
}

/// The scenario's file name, for titles.
fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |f| crate::io::display::visible(&f.to_string_lossy()),
    )
}

fn summarize(
    req: &RunRequest,
    r: &SpatialResolved,
    run: &SpatialRun,
    metrics: &Metrics,
) -> SpatialSummary {
    let sc = &r.scenario;
    let abort = run.outcome.abort.clone();
    let simulated_time = abort
        .as_ref()
        .map_or(r.ticks as f64 * r.control_dt(), |a| a.time);
    let path = |p: &Path| crate::io::display::shell_quote(p.as_os_str());
    let mut reproduce = format!("cosim run --scenario {}", path(&req.scenario));
    if let Some(m) = &req.model {
        reproduce += &format!(" --model {}", path(m));
    }
    if req.plant == PlantKind::Analytic {
        reproduce += " --plant analytic";
    }
    if !req.controllers.is_empty() {
        reproduce += &format!(" --controller {}", sc.controller.kind);
    }
    reproduce += &format!(" --out {}", path(&req.out));
    SpatialSummary {
        scenario: req.scenario.display().to_string(),
        description: sc.description.clone(),
        task: sc.task,
        joints: r.n(),
        task_dimension: r.m(),
        controller: sc.controller.kind.clone(),
        plant: req.plant,
        status: if abort.is_some() {
            "stopped"
        } else {
            "completed"
        }
        .to_owned(),
        abort,
        simulated_time,
        physics_dt: r.physics_dt,
        control_every: r.control_every,
        columns: run.outcome.layout.column_names(),
        statics: run.outcome.abort.is_none().then(|| run.statics.clone()),
        rms_e: metrics.rms_e(),
        max_e: metrics.max_e,
        peak_tau: metrics.peak_tau.clone(),
        unknowns: r.unknowns.iter().map(ToString::to_string).collect(),
        reproduce,
        files: Vec::new(),
    }
}

/// The log of a spatial run kept in memory (for tests and callers without files).
///
/// # Errors
/// As [`run_spatial_into`].
pub fn run_spatial(
    r: &SpatialResolved,
    plant: PlantKind,
) -> Result<(TimeSeries, SpatialRun), SetupError> {
    let mut sink = MemorySink::full();
    let run = run_spatial_into(r, plant, &mut sink)?;
    Ok((sink.into_series(), run))
}
