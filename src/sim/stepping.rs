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
use crate::record::{Declare, Fill, Layout, RecordError, RecordSink, Recorder, SinkError, Stage};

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
    fn at<const N: usize>(time: f64, reason: String, q: &VecN<N>, qd: &VecN<N>) -> Self {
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

impl<const N: usize> HarnessRow<N> {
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

/// Writes the loop's own channels ([`HarnessRow::record`]) at consecutive columns from the
/// first: where [`Declare`] put them, since it gives each channel the columns after the
/// previous one's, in call order, and the loop's channels are a fixed list (the force sensor's
/// is there or not for the whole run). So the loop's part of the row needs no per-channel
/// check against the layout, unlike a controller's ([`Fill`]); [`HarnessColumns::complete`] checks
/// that the writes ended at the last column.
struct HarnessColumns<'a> {
    row: &'a mut [f64],
    at: usize,
}

impl<'a> HarnessColumns<'a> {
    fn new(row: &'a mut [f64]) -> Self {
        HarnessColumns { row, at: 0 }
    }

    /// Every column written, none beyond.
    fn complete(&self) -> bool {
        self.at == self.row.len()
    }
}

impl Recorder for HarnessColumns<'_> {
    #[inline]
    fn record(&mut self, _channel: &'static crate::record::Channel, values: &[f64]) {
        let end = self.at + values.len();
        if let Some(columns) = self.row.get_mut(self.at..end) {
            columns.copy_from_slice(values);
        }
        self.at = end;
    }
}

/// The recording stage's one-row lag: w = Md γ̈ + Cd γ̇ + Gd γ − f (13) needs γ̈, taken as the
/// forward difference of the logged tip velocity to the next tick (backward at the last row), so
/// each row goes to the sink when the next one exists.
#[derive(Debug)]
struct ImpedanceError {
    md: Matrix2<f64>,
    cd: Matrix2<f64>,
    gd: Matrix2<f64>,
    x0: Vector2<f64>,
    dtc: f64,
    x: usize,
    xd: usize,
    w: usize,
    f: usize,
    held: Vec<f64>,
    has_held: bool,
    /// ẋ of the row before the held one.
    xd_before: Option<Vector2<f64>>,
}

impl ImpedanceError {
    fn new(reference: &Reference, dtc: f64, layout: &Layout) -> Result<Self, RecordError> {
        Ok(ImpedanceError {
            md: reference.target.md,
            cd: reference.target.cd,
            gd: reference.target.gd,
            x0: reference.x0,
            dtc,
            x: layout.slot(&TIP)?.offset,
            xd: layout.slot(&TIP_VELOCITY)?.offset,
            w: layout.slot(&IMPEDANCE_ERROR)?.offset,
            f: layout.slot(&F_FILTER)?.offset,
            held: vec![0.0; layout.width()],
            has_held: false,
            xd_before: None,
        })
    }

    fn pair(row: &[f64], o: usize) -> Vector2<f64> {
        Vector2::new(row[o], row[o + 1])
    }

    fn fill_held(&mut self, xdd: Vector2<f64>) {
        let r = &self.held;
        let xd = Self::pair(r, self.xd);
        let gamma = Self::pair(r, self.x) - self.x0;
        let f = Self::pair(r, self.f);
        let w = self.md * xdd + self.cd * xd + self.gd * gamma - f;
        self.held[self.w] = w.x;
        self.held[self.w + 1] = w.y;
    }

    /// Sends the held row (its w from `row`'s ẋ) and holds `row` in its place. The buffers are
    /// swapped, not copied: the loop writes every slot of the row before each push (its own
    /// channels, and the controller's, checked by [`Fill::finish_all`]).
    #[inline]
    fn push<S: RecordSink>(&mut self, row: &mut Vec<f64>, sink: &mut S) -> Result<(), SinkError> {
        if self.has_held {
            let xd = Self::pair(&self.held, self.xd);
            let xdd = (Self::pair(row, self.xd) - xd) / self.dtc;
            self.fill_held(xdd);
            sink.row(&self.held)?;
            self.xd_before = Some(xd);
        }
        std::mem::swap(&mut self.held, row);
        self.has_held = true;
        Ok(())
    }

    fn finish<S: RecordSink>(&mut self, sink: &mut S) -> Result<(), SinkError> {
        if self.has_held {
            let xd = Self::pair(&self.held, self.xd);
            let xdd = match self.xd_before {
                Some(prev) => (xd - prev) / self.dtc,
                None => Vector2::zeros(),
            };
            self.fill_held(xdd);
            sink.row(&self.held)?;
            self.has_held = false;
        }
        Ok(())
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
    let forces = &setup.forces[..setup.forces.len().min(MAX_FORCES)];
    let (dt, every, ticks) = (setup.physics_dt, setup.control_every, setup.ticks);
    let dtc = dt * every as f64;
    let geometry = setup.geometry;
    let reference = setup.reference;
    let gd_inv = reference
        .target
        .gd
        .try_inverse()
        .unwrap_or_else(Matrix2::zeros);

    let q0 = plant.q();
    let qd0 = plant.qd();
    controller.start(&q0, &qd0).map_err(LoopError::Start)?;
    let k0 = geometry.kinematics(&q0, &qd0);
    let mut ideal = IdealImpedance::new(&reference.factors, reference.x0, k0.x, k0.xd);

    // Declare the channels: the harness's, then the controller's, by the functions that write them.
    let mut row_values = HarnessRow {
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
    let mut declare = Declare::new();
    row_values.record(&mut declare);
    let harness_slots = declare.len();
    let harness_width = declare.width();
    controller.record(&mut declare);
    let layout = declare.finish()?;
    let mut row = vec![0.0; layout.width()];
    let mut lag = ImpedanceError::new(reference, dtc, &layout)?;
    sink.begin(&layout, ticks + 1)?;

    let mut poses = SnapshotRecorder::new(setup.snapshots, N, forces.len());
    let mut values = [PointForce {
        at: ForcePoint::Tip,
        force: Vector2::zeros(),
    }; MAX_FORCES];
    for (v, f) in values.iter_mut().zip(forces) {
        v.at = f.at;
    }
    let values = &mut values[..forces.len()];
    let eval = |values: &mut [PointForce], t: f64| {
        for (v, f) in values.iter_mut().zip(forces) {
            v.force = f.profile.at(t);
        }
    };
    let mut tau_applied = VecN::<N>::zeros();
    let mut abort = None;

    // Ticks 0..=ticks: the last one logs the final state at t = ticks · dtc (what the
    // controller would command there is logged too, and never applied).
    'ticks: for k in 0..=ticks {
        let t = k as f64 * dtc;
        let q = plant.q();
        let qd = plant.qd();
        if !finite_state(&q, &qd) {
            abort = Some(Abort::at(t, "non-finite joint state".to_string(), &q, &qd));
            break;
        }
        let (kin, joints) = geometry.kinematics_and_joints(&q, &qd);
        sink.lap(Stage::Kinematics);
        eval(values, t);
        let (f_tip, f_other, tau_e) = interaction(geometry, &q, &kin.jacobian, values);
        let truth = Truth {
            q,
            qd,
            jacobian: kin.jacobian,
            f_tip,
            tau_e,
        };
        sink.lap(Stage::Interaction);
        let sensed = match stages.sensing.sense(t, dtc, &truth, plant, &tau_applied) {
            Ok(s) => s,
            Err(e) => {
                abort = Some(Abort::at(t, e.to_string(), &q, &qd));
                break;
            }
        };
        sink.lap(Stage::Sensing);
        let tau = match controller.tick(&sensed) {
            Ok(tau) => tau,
            Err(e) => {
                let reason = setup.workspace.explain_controller_error(
                    &e,
                    &reference.x0,
                    &gd_inv,
                    &sensed.f,
                    &ideal.x,
                );
                abort = Some(Abort::at(t, reason, &q, &qd));
                break;
            }
        };
        sink.lap(Stage::Law);
        if let Some(reason) = setup.workspace.check_ideal(&ideal.x) {
            abort = Some(Abort::at(t, reason, &q, &qd));
            break;
        }
        sink.lap(Stage::Checks);
        let applied = stages.actuation.actuate(k, &tau);
        plant.set_torque(&stages.actuation.deliver(&applied));
        // What the controller's side believes it applied (the observer's input) is the
        // actuation stage's output; the log records what the plant's actuators let through.
        tau_applied = applied;
        let plant_applied = match plant.applied_torque() {
            Ok(t) => t,
            Err(e) => {
                abort = Some(Abort::at(t, format!("plant: {e}"), &q, &qd));
                break;
            }
        };
        sink.lap(Stage::Actuation);

        row_values = HarnessRow {
            t,
            q,
            qd,
            x: kin.x,
            xd: kin.xd,
            x_imp: ideal.x,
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
        let mut columns = HarnessColumns::new(&mut row[..harness_width]);
        row_values.record(&mut columns);
        if !columns.complete() {
            // Not reached (the loop's channels are a fixed list): the checked fill says what
            // changed.
            let mut fill = Fill::new(&layout, 0, &mut row);
            row_values.record(&mut fill);
            fill.finish_all()?;
        }
        let mut fill = Fill::new(&layout, harness_slots, &mut row);
        controller.record(&mut fill);
        fill.finish_all()?;
        lag.push(&mut row, sink)?;
        poses.offer(t, dtc, geometry, &q, &joints, kin.x, values);
        sink.lap(Stage::Record);
        if k == ticks {
            break;
        }

        for s in 0..every {
            let ts = t + s as f64 * dt;
            if s > 0 {
                eval(values, ts);
            }
            if let Err(e) = plant.set_forces(values).and_then(|_| plant.step()) {
                abort = Some(Abort::at(ts, format!("plant: {e}"), &q, &qd));
                break 'ticks;
            }
            sink.lap(Stage::Physics);
            // The ideal response is driven by the force actually acting at the tip: with a force
            // sensor that is what it measures (a wall's contact force included), held over the
            // control period like the sensor's reading; otherwise the applied tip forces.
            let f_ideal = match (stages.sensing.filter(), stages.sensing.tip_force_acting()) {
                (FilterForce::Tip, Some(acting)) => acting,
                (FilterForce::Tip, None) => values
                    .iter()
                    .filter(|v| v.at == ForcePoint::Tip)
                    .map(|v| v.force)
                    .sum(),
                (FilterForce::All, _) => sensed.f,
            };
            if let Err(e) = ideal.step(&f_ideal, dt) {
                abort = Some(Abort::at(ts, format!("ideal impedance: {e}"), &q, &qd));
                break 'ticks;
            }
            sink.lap(Stage::Ideal);
        }
    }
    lag.finish(sink)?;
    sink.end()?;
    Ok(Outcome {
        poses: poses.finish(),
        abort,
        layout,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::VecN;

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
