//! The stepping loop: plumbing between the stages. Per control tick: safety (finite state) →
//! the true interaction (from the plant's geometry) → [`Sensing`] → the [`Controller`] →
//! safety (workspace) → [`Actuation`] → recording; then `control_every` physics steps with the
//! external forces evaluated at each step, while the ideal impedance trajectory x_imp advances
//! beside the plant.
//!
//! The loop allocates nothing per tick and does no I/O beyond its [`RecordSink`]: every buffer
//! is sized before the first step. It is generic over the plant, the controller and the sink,
//! so each run is monomorphised (no dynamic dispatch per tick).

use nalgebra::{Matrix2, Vector2};
use serde::Serialize;

use super::actuation::Actuation;
use super::plant::{ForcePoint, Plant, PointForce};
use super::row_log::{LagChannels, Log, LoopRow};
use super::safety::{Workspace, finite_state};
use super::sensing::FilterForce;
use super::sensing::{Sensing, Truth};
use super::snapshots::{SnapshotRecorder, Snapshots};
use crate::control::{Controller, IdealImpedance, ImpedanceTarget, TargetFactorisation};
use crate::forces::ForceProfile;
use crate::model::{PlanarChain, VecN};
use crate::record::channels::{
    F_FILTER, F_MEASURED, F_OTHER, F_RAW, F_SENSOR, F_TIP, IDEAL, IMPEDANCE_ERROR, Q, Q_MEASURED,
    QD, QD_MEASURED, T, TAU, TAU_APPLIED, TAU_EXTERNAL, TAU_EXTERNAL_MEASURED, TIP, TIP_VELOCITY,
    TRACKING_ERROR,
};
use crate::record::{Layout, RecordError, RecordSink, Recorder, SinkError, Stage};

/// Largest number of forces a run may apply (kept on the stack in the loop).
pub const MAX_FORCES: usize = 8;

/// An external force over time: where it acts and its profile (world frame, N, on the robot).
#[derive(Debug, Clone, PartialEq)]
pub struct AppliedForce {
    /// Where it acts.
    pub at: ForcePoint,
    /// Its value over time.
    pub profile: ForceProfile,
}

/// The target impedance (12) every controller is measured against: the loop advances its ideal
/// response x_imp beside the plant and logs e = x − x_imp and w (13).
#[derive(Debug, Clone)]
pub struct Reference {
    /// Md, Cd, Gd.
    pub target: ImpedanceTarget,
    /// Its factorisation (for the exact ideal response).
    pub factors: TargetFactorisation,
    /// The task target x0, m.
    pub x0: Vector2<f64>,
}

/// Everything about a run that is not a stage: timing, forces, the plant's geometry (for the
/// true interaction and the log), the reference and the workspace.
#[derive(Debug, Clone)]
pub struct LoopSetup<'a, const N: usize> {
    /// Physics step, s.
    pub physics_dt: f64,
    /// Physics steps per control tick (≥ 1).
    pub control_every: usize,
    /// Control periods to simulate (the log gets one more row: the final state).
    pub ticks: usize,
    /// External forces (at most [`MAX_FORCES`]; more are ignored).
    pub forces: &'a [AppliedForce],
    /// The plant's geometry (kinematics only): x, ẋ, τe and poses are computed with it.
    pub geometry: &'a PlanarChain<N>,
    /// The target impedance.
    pub reference: &'a Reference,
    /// The plant's workspace.
    pub workspace: Workspace,
    /// When to take [`Snapshot`]s of the arm (s, sorted; see [`super::snapshot_times`]).
    pub snapshots: &'a [f64],
}

/// Why and when a run stopped early.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Abort {
    /// Simulation time of the last good state (s).
    pub time: f64,
    /// What happened.
    pub reason: String,
    /// Joint angles at that time (rad).
    pub q: Vec<f64>,
    /// Joint velocities at that time (rad/s).
    pub qd: Vec<f64>,
}

impl Abort {
    /// The run stopped at `time` for `reason`, the true state then (q, q̇).
    pub(super) fn at<const N: usize>(time: f64, reason: String, q: &VecN<N>, qd: &VecN<N>) -> Self {
        Abort {
            time,
            reason,
            q: q.as_slice().to_vec(),
            qd: qd.as_slice().to_vec(),
        }
    }
}

/// What a run produced besides its rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The arm at the requested moments (the first tick at or after each).
    pub poses: Snapshots,
    /// Set if the run stopped early.
    pub abort: Option<Abort>,
    /// The log's layout.
    pub layout: Layout,
}

/// Why a run could not start, or could not record.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LoopError<E: std::error::Error + 'static> {
    /// The controller refused the initial state.
    #[error("{0}")]
    Start(E),
    /// The channels could not be declared, or a controller wrote others than it declared.
    #[error("record: {0}")]
    Record(#[from] RecordError),
    /// A sink failed (a full disk, …): the rows it got are not a complete result.
    #[error("{0}")]
    Sink(#[from] SinkError),
}

/// What the loop itself logs at a tick.
#[derive(Debug, Clone, Copy)]
struct HarnessRow<const N: usize> {
    t: f64,
    q: VecN<N>,
    qd: VecN<N>,
    x: Vector2<f64>,
    xd: Vector2<f64>,
    x_imp: Vector2<f64>,
    tau: VecN<N>,
    tau_applied: VecN<N>,
    tau_e: VecN<N>,
    tau_e_measured: VecN<N>,
    f_tip: Vector2<f64>,
    f_other: Vector2<f64>,
    f_filter: Vector2<f64>,
    q_measured: VecN<N>,
    qd_measured: VecN<N>,
    f_measured: Vector2<f64>,
    f_raw: Vector2<f64>,
    /// With a force sensor: the force acting on the tip (fixed for the run: declared or not).
    f_sensor: Option<Vector2<f64>>,
}

impl<const N: usize> LoopRow for HarnessRow<N> {
    /// Declares and writes the harness channels (one function for both).
    fn record<W: Recorder>(&self, w: &mut W) {
        w.scalar(&T, self.t);
        w.vector(&Q, &self.q);
        w.vector(&QD, &self.qd);
        w.vector(&TIP, &self.x);
        w.vector(&TIP_VELOCITY, &self.xd);
        w.vector(&IDEAL, &self.x_imp);
        w.vector(&TRACKING_ERROR, &(self.x - self.x_imp));
        // Filled in one tick later (it needs the next ẋ), see `ImpedanceError`.
        w.record(&IMPEDANCE_ERROR, &[0.0, 0.0]);
        w.vector(&TAU, &self.tau);
        w.vector(&TAU_APPLIED, &self.tau_applied);
        w.vector(&TAU_EXTERNAL, &self.tau_e);
        w.vector(&TAU_EXTERNAL_MEASURED, &self.tau_e_measured);
        w.vector(&F_TIP, &self.f_tip);
        w.vector(&F_OTHER, &self.f_other);
        w.vector(&F_FILTER, &self.f_filter);
        w.vector(&Q_MEASURED, &self.q_measured);
        w.vector(&QD_MEASURED, &self.qd_measured);
        w.vector(&F_MEASURED, &self.f_measured);
        w.vector(&F_RAW, &self.f_raw);
        if let Some(f) = &self.f_sensor {
            w.vector(&F_SENSOR, f);
        }
    }
}

/// The true interaction at a tick: the tip force, the sum of the other forces, and their load
/// torque τe = −Σ J_pᵀ f_p ((7) puts τe on the load side), with the tip's Jacobian `j_tip`
/// already at hand and the other points' computed here.
#[inline]
fn interaction<const N: usize>(
    geometry: &PlanarChain<N>,
    q: &VecN<N>,
    j_tip: &nalgebra::SMatrix<f64, 2, N>,
    values: &[PointForce],
) -> (Vector2<f64>, Vector2<f64>, VecN<N>) {
    let (mut f_tip, mut f_other, mut tau_e) =
        (Vector2::zeros(), Vector2::zeros(), VecN::<N>::zeros());
    for v in values {
        let jp = match v.at {
            ForcePoint::Tip => *j_tip,
            ForcePoint::Link { link, point } => geometry.point_jacobian(link, point, q),
        };
        tau_e -= jp.transpose() * v.force;
        match v.at {
            ForcePoint::Tip => f_tip += v.force,
            ForcePoint::Link { .. } => f_other += v.force,
        }
    }
    (f_tip, f_other, tau_e)
}

/// The stages a run is made of besides the plant and the controller.
#[derive(Debug, Clone)]
pub struct Stages<const N: usize> {
    /// What the controller is told.
    pub sensing: Sensing<N>,
    /// What the plant gets.
    pub actuation: Actuation<N>,
}

/// The external forces' values at the current time: evaluated at each tick and at each physics
/// step after it, kept on the stack (at most [`MAX_FORCES`]).
struct ForceValues<'a> {
    specs: &'a [AppliedForce],
    values: [PointForce; MAX_FORCES],
}

impl<'a> ForceValues<'a> {
    /// `specs` holds at most [`MAX_FORCES`] forces.
    fn new(specs: &'a [AppliedForce]) -> Self {
        let mut values = [PointForce {
            at: ForcePoint::Tip,
            force: Vector2::zeros(),
        }; MAX_FORCES];
        for (v, f) in values.iter_mut().zip(specs) {
            v.at = f.at;
        }
        ForceValues { specs, values }
    }

    /// Every force at time `t`.
    #[inline]
    fn eval(&mut self, t: f64) {
        for (v, f) in self.values.iter_mut().zip(self.specs) {
            v.force = f.profile.at(t);
        }
    }

    /// The values of the last [`ForceValues::eval`].
    #[inline]
    fn values(&self) -> &[PointForce] {
        &self.values[..self.specs.len()]
    }

    /// The sum of the forces at the tip.
    #[inline]
    fn at_tip(&self) -> Vector2<f64> {
        self.values()
            .iter()
            .filter(|v| v.at == ForcePoint::Tip)
            .map(|v| v.force)
            .sum()
    }
}

/// What a control tick leaves for the physics steps after it: the true state it saw (for an
/// abort's record) and the filtered force the controller was told.
struct Ticked<const N: usize> {
    q: VecN<N>,
    qd: VecN<N>,
    f_filter: Vector2<f64>,
}

/// What the loop carries from tick to tick besides the plant, the controller, the stages and
/// the sink.
struct PlanarLoop<'s, 'a, const N: usize> {
    setup: &'s LoopSetup<'a, N>,
    /// Control period, s.
    dtc: f64,
    /// Gd⁻¹ (zeros if singular), for explaining a controller's error.
    gd_inv: Matrix2<f64>,
    forces: ForceValues<'a>,
    ideal: IdealImpedance,
    /// What the actuation stage delivered at the previous tick (the observer's input).
    tau_applied: VecN<N>,
    log: Log<2>,
    poses: SnapshotRecorder,
}

impl<'s, 'a, const N: usize> PlanarLoop<'s, 'a, N> {
    /// The loop at the plant's initial state (q0, q̇0), which the controller has accepted: the
    /// ideal response starts at the tip's x and ẋ, the channels are declared.
    fn new<C: Controller<N>>(
        setup: &'s LoopSetup<'a, N>,
        q0: VecN<N>,
        qd0: VecN<N>,
        controller: &C,
        stages: &Stages<N>,
    ) -> Result<Self, RecordError> {
        let forces = &setup.forces[..setup.forces.len().min(MAX_FORCES)];
        let dtc = setup.physics_dt * setup.control_every as f64;
        let reference = setup.reference;
        let gd_inv = reference
            .target
            .gd
            .try_inverse()
            .unwrap_or_else(Matrix2::zeros);
        let k0 = setup.geometry.kinematics(&q0, &qd0);
        let ideal = IdealImpedance::new(&reference.factors, reference.x0, k0.x, k0.xd);
        let first = HarnessRow {
            t: 0.0,
            q: q0,
            qd: qd0,
            x: k0.x,
            xd: k0.xd,
            x_imp: ideal.x,
            tau: VecN::zeros(),
            tau_applied: VecN::zeros(),
            tau_e: VecN::zeros(),
            tau_e_measured: VecN::zeros(),
            f_tip: Vector2::zeros(),
            f_other: Vector2::zeros(),
            f_filter: Vector2::zeros(),
            q_measured: q0,
            qd_measured: qd0,
            f_measured: Vector2::zeros(),
            f_raw: Vector2::zeros(),
            f_sensor: stages.sensing.tip_force_acting(),
        };
        Ok(PlanarLoop {
            setup,
            dtc,
            gd_inv,
            forces: ForceValues::new(forces),
            ideal,
            tau_applied: VecN::zeros(),
            log: Log::declare(
                &first,
                controller,
                &reference.target,
                reference.x0,
                dtc,
                LagChannels {
                    x: &TIP,
                    xd: &TIP_VELOCITY,
                    w: &IMPEDANCE_ERROR,
                    f: &F_FILTER,
                },
            )?,
            poses: SnapshotRecorder::new(setup.snapshots, N, forces.len()),
        })
    }

    /// Control tick `k`: the state checked, the true interaction, sensing, the law, the
    /// workspace check, actuation and the row. `Ok(Err(abort))` if the run stops here.
    #[inline(always)]
    fn control_tick<P: Plant<N>, C: Controller<N>, S: RecordSink>(
        &mut self,
        k: usize,
        plant: &mut P,
        controller: &mut C,
        stages: &mut Stages<N>,
        sink: &mut S,
    ) -> Result<Result<Ticked<N>, Abort>, LoopError<C::Error>> {
        let (setup, dtc) = (self.setup, self.dtc);
        let (geometry, reference) = (setup.geometry, setup.reference);
        let t = k as f64 * dtc;
        let q = plant.q();
        let qd = plant.qd();
        let stop = |reason: String| Ok(Err(Abort::at(t, reason, &q, &qd)));
        if !finite_state(&q, &qd) {
            return stop("non-finite joint state".to_string());
        }
        let (kin, joints) = geometry.kinematics_and_joints(&q, &qd);
        sink.lap(Stage::Kinematics);
        self.forces.eval(t);
        let values = self.forces.values();
        let (f_tip, f_other, tau_e) = interaction(geometry, &q, &kin.jacobian, values);
        let truth = Truth {
            q,
            qd,
            jacobian: kin.jacobian,
            f_tip,
            tau_e,
        };
        sink.lap(Stage::Interaction);
        let sensed = match stages
            .sensing
            .sense(t, dtc, &truth, plant, &self.tau_applied)
        {
            Ok(s) => s,
            Err(e) => return stop(e.to_string()),
        };
        sink.lap(Stage::Sensing);
        let tau = match controller.tick(&sensed) {
            Ok(tau) => tau,
            Err(e) => {
                return stop(setup.workspace.explain_controller_error(
                    &e,
                    &reference.x0,
                    &self.gd_inv,
                    &sensed.f,
                    &self.ideal.x,
                ));
            }
        };
        sink.lap(Stage::Law);
        if let Some(reason) = setup.workspace.check_ideal(&self.ideal.x) {
            return stop(reason);
        }
        sink.lap(Stage::Checks);
        let applied = stages.actuation.actuate(k, &tau);
        plant.set_torque(&stages.actuation.deliver(&applied));
        // What the controller's side believes it applied (the observer's input) is the
        // actuation stage's output; the log records what the plant's actuators let through.
        self.tau_applied = applied;
        let plant_applied = match plant.applied_torque() {
            Ok(t) => t,
            Err(e) => return stop(format!("plant: {e}")),
        };
        sink.lap(Stage::Actuation);

        let row = HarnessRow {
            t,
            q,
            qd,
            x: kin.x,
            xd: kin.xd,
            x_imp: self.ideal.x,
            tau,
            tau_applied: plant_applied,
            tau_e,
            tau_e_measured: sensed.tau_e,
            f_tip,
            f_other,
            f_filter: sensed.f,
            q_measured: sensed.q,
            qd_measured: sensed.qd,
            f_measured: stages.sensing.reading().1,
            f_raw: stages.sensing.reading().0,
            f_sensor: stages.sensing.tip_force_acting(),
        };
        self.log.write(&row, controller, sink)?;
        self.poses
            .offer(t, dtc, geometry, &q, &joints, kin.x, self.forces.values());
        sink.lap(Stage::Record);
        Ok(Ok(Ticked {
            q,
            qd,
            f_filter: sensed.f,
        }))
    }

    /// The `control_every` physics steps after the tick at `t`: the forces at each step's
    /// time (the tick's own values at the first), the plant stepped, the ideal response
    /// advanced. `Some(abort)` if the run stops here.
    #[inline(always)]
    fn physics_steps<P: Plant<N>, S: RecordSink>(
        &mut self,
        t: f64,
        ticked: &Ticked<N>,
        plant: &mut P,
        sensing: &Sensing<N>,
        sink: &mut S,
    ) -> Option<Abort> {
        let dt = self.setup.physics_dt;
        for s in 0..self.setup.control_every {
            let ts = t + s as f64 * dt;
            if s > 0 {
                self.forces.eval(ts);
            }
            let stop = |reason: String| Some(Abort::at(ts, reason, &ticked.q, &ticked.qd));
            if let Err(e) = plant
                .set_forces(self.forces.values())
                .and_then(|_| plant.step())
            {
                return stop(format!("plant: {e}"));
            }
            sink.lap(Stage::Physics);
            // The ideal response is driven by the force actually acting at the tip: with a force
            // sensor that is what it measures (a wall's contact force included), held over the
            // control period like the sensor's reading; otherwise the applied tip forces.
            let f_ideal = match (sensing.filter(), sensing.tip_force_acting()) {
                (FilterForce::Tip, Some(acting)) => acting,
                (FilterForce::Tip, None) => self.forces.at_tip(),
                (FilterForce::All, _) => ticked.f_filter,
            };
            if let Err(e) = self.ideal.step(&f_ideal, dt) {
                return stop(format!("ideal impedance: {e}"));
            }
            sink.lap(Stage::Ideal);
        }
        None
    }
}

/// Runs the loop: `controller` drives `plant` for `setup.ticks` control ticks; every row goes to
/// `sink`, `setup.ticks + 1` of them for a completed run (the last one is the final state, at
/// t = ticks · control period). A run that goes wrong (non-finite state, a controller error, the plant's error, the
/// ideal trajectory leaving the workspace) stops early with an [`Abort`]; the rows up to then are
/// in the sink and `sink.end()` is called either way.
///
/// # Errors
/// [`LoopError`]: the controller refused to start, the channels are inconsistent, or the sink
/// failed.
pub fn simulate<const N: usize, P, C, S>(
    setup: &LoopSetup<'_, N>,
    plant: &mut P,
    controller: &mut C,
    stages: &mut Stages<N>,
    sink: &mut S,
) -> Result<Outcome, LoopError<C::Error>>
where
    P: Plant<N>,
    C: Controller<N>,
    S: RecordSink,
{
    let q0 = plant.q();
    let qd0 = plant.qd();
    controller.start(&q0, &qd0).map_err(LoopError::Start)?;
    let mut run = PlanarLoop::new(setup, q0, qd0, controller, stages)?;
    sink.begin(&run.log.layout, setup.ticks + 1)?;

    // Ticks 0..=ticks: the last one logs the final state at t = ticks · dtc (what the
    // controller would command there is logged too, and never applied).
    let mut abort = None;
    for k in 0..=setup.ticks {
        let ticked = match run.control_tick(k, plant, controller, stages, sink)? {
            Ok(ticked) => ticked,
            Err(a) => {
                abort = Some(a);
                break;
            }
        };
        if k == setup.ticks {
            break;
        }
        let t = k as f64 * run.dtc;
        if let Some(a) = run.physics_steps(t, &ticked, plant, &stages.sensing, sink) {
            abort = Some(a);
            break;
        }
    }
    run.log.lag.finish(sink)?;
    sink.end()?;
    Ok(Outcome {
        poses: run.poses.finish(),
        abort,
        layout: run.log.layout,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::VecN;
    use crate::record::{Declare, Fill};
    use crate::sim::row_log::HarnessColumns;

    /// The loop's own channels land in the same columns through [`HarnessColumns`] as through
    /// the checked [`Fill`], with and without the force sensor's channel.
    #[test]
    fn harness_columns_write_where_the_layout_declared() {
        let mut k = 0.0;
        let mut next = || {
            k += 1.0;
            k
        };
        let mut v2 = || Vector2::new(next(), next());
        let pairs: Vec<Vector2<f64>> = (0..12).map(|_| v2()).collect();
        let v3 = |i: f64| VecN::<3>::new(100.0 + i, 200.0 + i, 300.0 + i);
        for sensor in [None, Some(Vector2::new(-1.0, -2.0))] {
            let h = HarnessRow::<3> {
                t: 0.5,
                q: v3(1.0),
                qd: v3(2.0),
                x: pairs[0],
                xd: pairs[1],
                x_imp: pairs[2],
                tau: v3(3.0),
                tau_applied: v3(4.0),
                tau_e: v3(5.0),
                tau_e_measured: v3(6.0),
                f_tip: pairs[3],
                f_other: pairs[4],
                f_filter: pairs[5],
                q_measured: v3(7.0),
                qd_measured: v3(8.0),
                f_measured: pairs[6],
                f_raw: pairs[7],
                f_sensor: sensor,
            };
            let mut declare = Declare::new();
            h.record(&mut declare);
            let width = declare.width();
            let layout = declare.finish().unwrap();
            assert_eq!(width, layout.width());
            let mut checked = vec![f64::NAN; width];
            let mut fill = Fill::new(&layout, 0, &mut checked);
            h.record(&mut fill);
            fill.finish_all().unwrap();
            let mut direct = vec![f64::NAN; width];
            let mut columns = HarnessColumns::new(&mut direct);
            h.record(&mut columns);
            assert!(columns.complete());
            assert_eq!(direct, checked);
            // One column short: not complete.
            let mut short = vec![0.0; width - 1];
            let mut columns = HarnessColumns::new(&mut short);
            h.record(&mut columns);
            assert!(!columns.complete());
        }
    }
}
