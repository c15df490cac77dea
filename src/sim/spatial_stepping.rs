//! The spatial stepping loop, [`simulate_spatial`]: the 3-D counterpart of
//! [`super::simulate`] for an N-joint spatial arm with an M-dimensional task (3: the tip
//! position; 6: the tip pose, [`PoseTask`]). Per control tick: safety (finite state) → the
//! task kinematics of the plant's geometry ([`TaskGeometry`]) → the true interaction of the 3-D
//! loads (τe = −Σ J_pᵀ w_p, (7)) → [`SpatialSensing`] → the [`Controller`] → [`Actuation`] →
//! recording; then `control_every` physics steps with the loads evaluated at each step, while
//! the ideal impedance response x_imp ([`IdealImpedance`]) advances beside the plant.
//!
//! Conventions (world frame, SI): a wrench is `[force (N); moment (N m)]` ON the robot, the
//! moment about the point it acts at; the task force the law's impedance responds to is the tip
//! force for m = 3 and `[F; J_l(φ)ᵀ T]` for the pose task ([`PoseTask::task_wrench`]), mapped
//! with the plant's geometry at the measured q.
//!
//! As the planar loop: nothing allocates per tick (every buffer, the snapshots' included, is
//! sized before the first step), no I/O beyond the [`RecordSink`], and everything generic
//! (monomorphised per plant, law and sink). The planar loop's workspace check (the ideal
//! trajectory leaving the reach) has no spatial counterpart yet.

use nalgebra::{SMatrix, SVector, Vector3, Vector6};

use super::actuation::Actuation;
use super::row_log::{LagChannels, Log, LoopRow};
use super::spatial_plant::{SpatialLoad, SpatialPlant, SpatialPoint};
use super::spatial_sensing::{SpatialSensing, SpatialTruth, WrenchSource};
use super::stepping::{Abort, LoopError};
use crate::control::{Controller, IdealImpedance, ImpedanceTarget, Sensed, TargetFactorisation};
use crate::forces::Envelope;
use crate::model::spatial::SpatialChain;
use crate::model::{ArmModel, PoseTask, VecN};
use crate::record::channels::{Q, QD, T, TAU, TAU_APPLIED, TAU_EXTERNAL, TAU_EXTERNAL_MEASURED};
use crate::record::{Channel, Layout, RecordError, RecordSink, Recorder, Stage};

/// Largest number of loads a spatial run may apply (kept on the stack in the loop).
pub const MAX_LOADS: usize = 8;

/// An external load over time: where it acts, its full force and moment (world, N and N m, on
/// the robot) and the time profile that scales both.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialAppliedLoad {
    /// Where it acts.
    pub at: SpatialPoint,
    /// The force at full scale, N.
    pub force: Vector3<f64>,
    /// The moment at full scale (about the point), N m.
    pub torque: Vector3<f64>,
    /// The scale over time (0 to 1 for the shipped shapes).
    pub profile: Envelope,
}

impl SpatialAppliedLoad {
    /// The load at time `t`.
    #[inline]
    pub fn at(&self, t: f64) -> SpatialLoad {
        let s = self.profile.at(t);
        SpatialLoad {
            at: self.at,
            force: self.force * s,
            torque: self.torque * s,
        }
    }
}

/// The task kinematics of the plant's geometry at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskKinematics<const N: usize, const M: usize> {
    /// Task coordinates x(q).
    pub x: SVector<f64, M>,
    /// Task velocity ẋ = J q̇.
    pub xd: SVector<f64, M>,
    /// The task Jacobian J (M × N).
    pub jacobian: SMatrix<f64, M, N>,
    /// The tip site's geometric 6 × N Jacobian (linear rows first).
    pub tip_jacobian: SMatrix<f64, 6, N>,
}

/// The log's task-space channels of one task dimension (column names per component).
#[derive(Debug)]
pub struct TaskChannels {
    /// Task coordinates x.
    pub x: Channel,
    /// Task velocity ẋ.
    pub xd: Channel,
    /// The ideal response x_imp.
    pub x_imp: Channel,
    /// Tracking error e = x − x_imp.
    pub e: Channel,
    /// Impedance error w (13).
    pub w: Channel,
    /// The measured task force the law's impedance responds to.
    pub f: Channel,
}

/// What the loop needs of the plant's geometry for an M-dimensional task on a spatial chain:
/// the chain (load Jacobians, snapshots), the task kinematics, the task force of a tip wrench
/// and the task's channel names. Implemented by [`SpatialChain`] (m = 3) and [`PoseTask`]
/// (m = 6).
pub trait TaskGeometry<const N: usize, const M: usize> {
    /// The spatial chain.
    fn chain(&self) -> &SpatialChain<N>;
    /// x, ẋ, J and the tip's 6 × N Jacobian at (q, q̇).
    fn task_kinematics(&self, q: &VecN<N>, qd: &VecN<N>) -> TaskKinematics<N, M>;
    /// The task force dual to ẋ of the tip wrench `w = [F; T]` at q.
    fn task_force(&self, q: &VecN<N>, w: &Vector6<f64>) -> SVector<f64, M>;
    /// The log's task channels.
    fn channels(&self) -> &'static TaskChannels;
}

macro_rules! task_channels {
    ($name:ident, $unit:literal, $x:expr, $xd:expr, $ximp:expr, $e:expr, $w:expr, $f:expr) => {
        static $name: TaskChannels = TaskChannels {
            x: Channel::named("task_x", $x, $unit, "task coordinates x (plant kinematics)"),
            xd: Channel::named(
                "task_xd",
                $xd,
                "1/s",
                "task velocity ẋ = J q̇ (x's unit per s)",
            ),
            x_imp: Channel::named(
                "task_ximp",
                $ximp,
                $unit,
                "ideal trajectory of the target impedance (12)",
            ),
            e: Channel::named("task_e", $e, $unit, "tracking error e = x − x_imp"),
            w: Channel::named(
                "task_w",
                $w,
                "N | N m",
                "impedance error w = Md γ̈ + Cd γ̇ + Gd γ − f (13), γ̈ from the next tick's ẋ",
            ),
            f: Channel::named(
                "task_f",
                $f,
                "N | N m",
                "measured task force driving the impedance (the paper's ξ-filter input)",
            ),
        };
    };
}

task_channels!(
    POSITION,
    "m",
    &["x", "y", "z"],
    &["xd", "yd", "zd"],
    &["ximp_x", "ximp_y", "ximp_z"],
    &["e_x", "e_y", "e_z"],
    &["w_x", "w_y", "w_z"],
    &["ffilt_x", "ffilt_y", "ffilt_z"]
);
task_channels!(
    POSE,
    "m | rad",
    &["x", "y", "z", "phi_x", "phi_y", "phi_z"],
    &["xd", "yd", "zd", "phid_x", "phid_y", "phid_z"],
    &[
        "ximp_x",
        "ximp_y",
        "ximp_z",
        "ximp_phi_x",
        "ximp_phi_y",
        "ximp_phi_z"
    ],
    &["e_x", "e_y", "e_z", "e_phi_x", "e_phi_y", "e_phi_z"],
    &["w_x", "w_y", "w_z", "w_phi_x", "w_phi_y", "w_phi_z"],
    &[
        "ffilt_x",
        "ffilt_y",
        "ffilt_z",
        "ffilt_phi_x",
        "ffilt_phi_y",
        "ffilt_phi_z"
    ]
);

/// Applied tip wrench `[F; T]` (sum of the tip loads), N and N m.
pub static TIP_WRENCH: Channel = Channel::named(
    "tip_wrench",
    &["f_x", "f_y", "f_z", "m_x", "m_y", "m_z"],
    "N | N m",
    "applied wrench at the tip [force; moment about the tip site], world frame",
);
/// Applied loads away from the tip, summed (force and moment about each load's point).
pub static OTHER_WRENCH: Channel = Channel::named(
    "other_wrench",
    &["fo_x", "fo_y", "fo_z", "mo_x", "mo_y", "mo_z"],
    "N | N m",
    "applied loads away from the tip (sum of forces; sum of moments about their points)",
);
/// The tip wrench the controller is told (after noise and low-pass; the observer's estimate).
pub static MEASURED_WRENCH: Channel = Channel::named(
    "measured_wrench",
    &["fm_x", "fm_y", "fm_z", "mm_x", "mm_y", "mm_z"],
    "N | N m",
    "measured tip wrench (exact, the 6-axis sensor or the observer, with noise)",
);

impl<const N: usize> TaskGeometry<N, 3> for SpatialChain<N> {
    fn chain(&self) -> &SpatialChain<N> {
        self
    }
    #[inline]
    fn task_kinematics(&self, q: &VecN<N>, qd: &VecN<N>) -> TaskKinematics<N, 3> {
        let tip_jacobian = self.tip_jacobian(q);
        let jacobian: SMatrix<f64, 3, N> = tip_jacobian.fixed_rows::<3>(0).into_owned();
        TaskKinematics {
            x: self.tip_pose(q).position,
            xd: jacobian * qd,
            jacobian,
            tip_jacobian,
        }
    }
    #[inline]
    fn task_force(&self, _q: &VecN<N>, w: &Vector6<f64>) -> SVector<f64, 3> {
        w.fixed_rows::<3>(0).into_owned()
    }
    fn channels(&self) -> &'static TaskChannels {
        &POSITION
    }
}

impl<const N: usize> TaskGeometry<N, 6> for PoseTask<N> {
    fn chain(&self) -> &SpatialChain<N> {
        PoseTask::chain(self)
    }
    #[inline]
    fn task_kinematics(&self, q: &VecN<N>, qd: &VecN<N>) -> TaskKinematics<N, 6> {
        let jacobian = ArmModel::<N, 6>::task_jacobian(self, q);
        TaskKinematics {
            x: ArmModel::<N, 6>::task_position(self, q),
            xd: jacobian * qd,
            jacobian,
            tip_jacobian: PoseTask::chain(self).tip_jacobian(q),
        }
    }
    #[inline]
    fn task_force(&self, q: &VecN<N>, w: &Vector6<f64>) -> SVector<f64, 6> {
        let f: Vector3<f64> = w.fixed_rows::<3>(0).into_owned();
        let m: Vector3<f64> = w.fixed_rows::<3>(3).into_owned();
        self.task_wrench(q, &f, &m)
    }
    fn channels(&self) -> &'static TaskChannels {
        &POSE
    }
}

/// The target impedance (12) in m dimensions every law is measured against.
#[derive(Debug, Clone)]
pub struct SpatialReference<const M: usize> {
    /// Md, Cd, Gd.
    pub target: ImpedanceTarget<M>,
    /// Its factorisation.
    pub factors: TargetFactorisation<M>,
    /// The task target x0.
    pub x0: SVector<f64, M>,
}

/// Everything about a spatial run that is not a stage.
#[derive(Debug, Clone)]
pub struct SpatialLoopSetup<'a, G> {
    /// Physics step, s.
    pub physics_dt: f64,
    /// Physics steps per control tick (≥ 1).
    pub control_every: usize,
    /// Control periods to simulate (the log gets one more row: the final state).
    pub ticks: usize,
    /// External loads (at most [`MAX_LOADS`]; more are ignored).
    pub loads: &'a [SpatialAppliedLoad],
    /// The plant's geometry with the task (kinematics only).
    pub geometry: &'a G,
    /// When to take snapshots of the arm (s, sorted).
    pub snapshots: &'a [f64],
}

/// The stages of a spatial run besides the plant and the controller.
#[derive(Debug, Clone)]
pub struct SpatialStages<const N: usize> {
    /// What the controller is told.
    pub sensing: SpatialSensing<N>,
    /// What the plant gets.
    pub actuation: Actuation<N>,
}

/// The arm in 3-D at chosen moments: per snapshot the time, N + 1 points (the origin of each
/// link's frame, base to tip, then the tip site), world frame, m, and the joint angles (so that
/// the points other loads act at can be found afterwards).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SpatialSnapshots {
    /// Time of each snapshot, s.
    pub times: Vec<f64>,
    /// Points per snapshot (N + 1).
    pub points_per_pose: usize,
    /// The points, `points_per_pose` per snapshot, in order.
    pub points: Vec<Vector3<f64>>,
    /// The joint angles, N per snapshot, in order (rad).
    pub q: Vec<f64>,
}

impl SpatialSnapshots {
    /// The points of snapshot `i`.
    pub fn pose(&self, i: usize) -> &[Vector3<f64>] {
        &self.points[i * self.points_per_pose..(i + 1) * self.points_per_pose]
    }

    /// The joint angles of snapshot `i` (rad).
    pub fn joints(&self, i: usize) -> &[f64] {
        let n = self.points_per_pose.saturating_sub(1);
        &self.q[i * n..(i + 1) * n]
    }
}

/// What a spatial run produced besides its rows.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialOutcome {
    /// The arm at the requested moments (the first tick at or after each).
    pub poses: SpatialSnapshots,
    /// Set if the run stopped early.
    pub abort: Option<Abort>,
    /// The log's layout.
    pub layout: Layout,
}

/// What the loop logs at a tick.
#[derive(Debug, Clone, Copy)]
struct Row<const N: usize, const M: usize> {
    /// The task's channel names.
    channels: &'static TaskChannels,
    t: f64,
    q: VecN<N>,
    qd: VecN<N>,
    x: SVector<f64, M>,
    xd: SVector<f64, M>,
    x_imp: SVector<f64, M>,
    f: SVector<f64, M>,
    tau: VecN<N>,
    tau_applied: VecN<N>,
    tau_e: VecN<N>,
    tau_e_measured: VecN<N>,
    tip: Vector6<f64>,
    other: Vector6<f64>,
    measured: Vector6<f64>,
}

impl<const N: usize, const M: usize> LoopRow for Row<N, M> {
    fn record<W: Recorder>(&self, w: &mut W) {
        let c = self.channels;
        w.scalar(&T, self.t);
        w.vector(&Q, &self.q);
        w.vector(&QD, &self.qd);
        w.vector(&c.x, &self.x);
        w.vector(&c.xd, &self.xd);
        w.vector(&c.x_imp, &self.x_imp);
        w.vector(&c.e, &(self.x - self.x_imp));
        // Filled in one tick later (it needs the next ẋ), see `ImpedanceError`.
        w.vector(&c.w, &SVector::<f64, M>::zeros());
        w.vector(&c.f, &self.f);
        w.vector(&TAU, &self.tau);
        w.vector(&TAU_APPLIED, &self.tau_applied);
        w.vector(&TAU_EXTERNAL, &self.tau_e);
        w.vector(&TAU_EXTERNAL_MEASURED, &self.tau_e_measured);
        w.vector(&TIP_WRENCH, &self.tip);
        w.vector(&OTHER_WRENCH, &self.other);
        w.vector(&MEASURED_WRENCH, &self.measured);
    }
}

/// The true interaction: the applied tip wrench, the sum of the other loads, and their load
/// torque τe = −Σ J_pᵀ w_p ((7), the 6 × N Jacobian of each point; the tip's at hand).
#[inline]
fn interaction<const N: usize>(
    chain: &SpatialChain<N>,
    q: &VecN<N>,
    j_tip: &SMatrix<f64, 6, N>,
    loads: &[SpatialLoad],
) -> (Vector6<f64>, Vector6<f64>, VecN<N>) {
    let (mut tip, mut other, mut tau_e) = (Vector6::zeros(), Vector6::zeros(), VecN::<N>::zeros());
    for l in loads {
        let w = Vector6::new(
            l.force.x, l.force.y, l.force.z, l.torque.x, l.torque.y, l.torque.z,
        );
        match l.at {
            SpatialPoint::Tip => {
                tau_e -= j_tip.transpose() * w;
                tip += w;
            }
            SpatialPoint::Link { link, point } => {
                // A link past the last one is refused by the plant at the first step.
                if let Some(j) = chain.point_jacobian(link, &point, q) {
                    tau_e -= j.transpose() * w;
                }
                other += w;
            }
        }
    }
    (tip, other, tau_e)
}

/// Snapshots taken into buffers reserved up front (no allocation in the loop).
struct SnapshotTaker<'a> {
    times: &'a [f64],
    next: usize,
    out: SpatialSnapshots,
}

impl<'a> SnapshotTaker<'a> {
    fn new(times: &'a [f64], n: usize) -> Self {
        SnapshotTaker {
            times,
            next: 0,
            out: SpatialSnapshots {
                times: Vec::with_capacity(times.len()),
                points_per_pose: n + 1,
                points: Vec::with_capacity(times.len() * (n + 1)),
                q: Vec::with_capacity(times.len() * n),
            },
        }
    }

    /// Takes one snapshot at tick time `t` if the next requested moment has come (every
    /// requested moment up to `t` is served by this one tick).
    fn offer<const N: usize>(&mut self, t: f64, dtc: f64, chain: &SpatialChain<N>, q: &VecN<N>) {
        if self.next >= self.times.len() || self.times[self.next] > t + 0.5 * dtc {
            return;
        }
        while self.next < self.times.len() && self.times[self.next] <= t + 0.5 * dtc {
            self.next += 1;
        }
        self.out.times.push(t);
        for link in 0..N {
            if let Some(p) = chain.link_pose(link, q) {
                self.out.points.push(p.position);
            }
        }
        self.out.points.push(chain.tip_pose(q).position);
        self.out.q.extend_from_slice(q.as_slice());
    }
}

/// The loads' values at the current time: evaluated at each tick and at each physics step after
/// it, kept on the stack (at most [`MAX_LOADS`]).
struct LoadValues<'a> {
    specs: &'a [SpatialAppliedLoad],
    values: [SpatialLoad; MAX_LOADS],
}

impl<'a> LoadValues<'a> {
    /// `specs` holds at most [`MAX_LOADS`] loads.
    fn new(specs: &'a [SpatialAppliedLoad]) -> Self {
        let values = [SpatialLoad {
            at: SpatialPoint::Tip,
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
        }; MAX_LOADS];
        LoadValues { specs, values }
    }

    /// Every load at time `t`.
    #[inline]
    fn eval(&mut self, t: f64) {
        for (l, s) in self.values.iter_mut().zip(self.specs) {
            *l = s.at(t);
        }
    }

    /// The values of the last [`LoadValues::eval`].
    #[inline]
    fn values(&self) -> &[SpatialLoad] {
        &self.values[..self.specs.len()]
    }

    /// The wrench `[F; T]` of the loads at the tip.
    #[inline]
    fn tip_wrench(&self) -> Vector6<f64> {
        self.values()
            .iter()
            .filter(|l| l.at == SpatialPoint::Tip)
            .map(|l| {
                Vector6::new(
                    l.force.x, l.force.y, l.force.z, l.torque.x, l.torque.y, l.torque.z,
                )
            })
            .sum()
    }
}

/// What a control tick leaves for the physics steps after it: the true state it saw (for an
/// abort's record and the task map of the tip wrench).
struct Ticked<const N: usize> {
    q: VecN<N>,
    qd: VecN<N>,
}

/// What the spatial loop carries from tick to tick besides the plant, the controller, the
/// stages and the sink.
struct SpatialLoop<'s, 'a, const N: usize, const M: usize, G> {
    setup: &'s SpatialLoopSetup<'a, G>,
    /// Control period, s.
    dtc: f64,
    loads: LoadValues<'a>,
    ideal: IdealImpedance<M>,
    /// What the actuation stage delivered at the previous tick (the observer's input).
    tau_applied: VecN<N>,
    /// Whether the 6-axis sensor's reading drives the ideal response.
    sensor_drives_ideal: bool,
    log: Log<M>,
    poses: SnapshotTaker<'s>,
}

impl<'s, 'a, const N: usize, const M: usize, G: TaskGeometry<N, M>> SpatialLoop<'s, 'a, N, M, G> {
    /// The loop at the plant's initial state (q0, q̇0), which the controller has accepted: the
    /// ideal response starts at the task's x and ẋ, the channels are declared.
    fn new<C: Controller<N, M>>(
        setup: &'s SpatialLoopSetup<'a, G>,
        reference: &SpatialReference<M>,
        (q0, qd0): (VecN<N>, VecN<N>),
        controller: &C,
        sensing: &SpatialSensing<N>,
    ) -> Result<Self, RecordError> {
        let specs = &setup.loads[..setup.loads.len().min(MAX_LOADS)];
        let dtc = setup.physics_dt * setup.control_every as f64;
        let channels = setup.geometry.channels();
        let k0 = setup.geometry.task_kinematics(&q0, &qd0);
        let ideal = IdealImpedance::new(&reference.factors, reference.x0, k0.x, k0.xd);
        let first = Row::<N, M> {
            channels,
            t: 0.0,
            q: q0,
            qd: qd0,
            x: k0.x,
            xd: k0.xd,
            x_imp: ideal.x,
            f: SVector::zeros(),
            tau: VecN::zeros(),
            tau_applied: VecN::zeros(),
            tau_e: VecN::zeros(),
            tau_e_measured: VecN::zeros(),
            tip: Vector6::zeros(),
            other: Vector6::zeros(),
            measured: Vector6::zeros(),
        };
        let lag = LagChannels {
            x: &channels.x,
            xd: &channels.xd,
            w: &channels.w,
            f: &channels.f,
        };
        Ok(SpatialLoop {
            setup,
            dtc,
            loads: LoadValues::new(specs),
            ideal,
            tau_applied: VecN::zeros(),
            sensor_drives_ideal: matches!(sensing.source(), WrenchSource::Sensor { .. }),
            log: Log::declare(
                &first,
                controller,
                &reference.target,
                reference.x0,
                dtc,
                lag,
            )?,
            poses: SnapshotTaker::new(setup.snapshots, N),
        })
    }

    /// Control tick `k`: the state checked, the task kinematics, the true interaction,
    /// sensing, the law, actuation and the row. `Ok(Err(abort))` if the run stops here.
    #[inline(always)]
    fn control_tick<P: SpatialPlant<N>, C: Controller<N, M>, S: RecordSink>(
        &mut self,
        k: usize,
        plant: &mut P,
        controller: &mut C,
        stages: &mut SpatialStages<N>,
        sink: &mut S,
    ) -> Result<Result<Ticked<N>, Abort>, LoopError<C::Error>> {
        let (geometry, dtc) = (self.setup.geometry, self.dtc);
        let chain = geometry.chain();
        let t = k as f64 * dtc;
        let q = plant.q();
        let qd = plant.qd();
        let stop = |reason: String| Ok(Err(Abort::at(t, reason, &q, &qd)));
        if !super::safety::finite_state(&q, &qd) {
            return stop("non-finite joint state".to_string());
        }
        let kin = geometry.task_kinematics(&q, &qd);
        sink.lap(Stage::Kinematics);
        self.loads.eval(t);
        let (tip, other, tau_e) = interaction(chain, &q, &kin.tip_jacobian, self.loads.values());
        let truth = SpatialTruth {
            q,
            qd,
            jacobian: kin.tip_jacobian,
            tip_wrench: tip,
            tau_e,
        };
        sink.lap(Stage::Interaction);
        let measured = match stages.sensing.sense(dtc, &truth, plant, &self.tau_applied) {
            Ok(m) => m,
            Err(e) => return stop(e.to_string()),
        };
        let sensed = Sensed {
            t,
            dt: dtc,
            q: measured.q,
            qd: measured.qd,
            f: geometry.task_force(&measured.q, &measured.wrench),
            tau_e: measured.tau_e,
        };
        sink.lap(Stage::Sensing);
        let tau = match controller.tick(&sensed) {
            Ok(tau) => tau,
            Err(e) => return stop(format!("controller: {e}")),
        };
        sink.lap(Stage::Law);
        let applied = stages.actuation.actuate(k, &tau);
        plant.set_torque(&stages.actuation.deliver(&applied));
        self.tau_applied = applied;
        let plant_applied = match plant.applied_torque() {
            Ok(t) => t,
            Err(e) => return stop(format!("plant: {e}")),
        };
        sink.lap(Stage::Actuation);

        let row = Row {
            channels: geometry.channels(),
            t,
            q,
            qd,
            x: kin.x,
            xd: kin.xd,
            x_imp: self.ideal.x,
            f: sensed.f,
            tau,
            tau_applied: plant_applied,
            tau_e,
            tau_e_measured: measured.tau_e,
            tip,
            other,
            measured: measured.wrench,
        };
        self.log.write(&row, controller, sink)?;
        self.poses.offer(t, dtc, chain, &q);
        sink.lap(Stage::Record);
        Ok(Ok(Ticked { q, qd }))
    }

    /// The `control_every` physics steps after the tick at `t`: the loads at each step's time
    /// (the tick's own values at the first), the plant stepped, the ideal response advanced.
    /// `Some(abort)` if the run stops here.
    #[inline(always)]
    fn physics_steps<P: SpatialPlant<N>, S: RecordSink>(
        &mut self,
        t: f64,
        ticked: &Ticked<N>,
        plant: &mut P,
        sink: &mut S,
    ) -> Option<Abort> {
        let (geometry, dt) = (self.setup.geometry, self.setup.physics_dt);
        let (q, qd) = (&ticked.q, &ticked.qd);
        // The ideal response is driven by the tip wrench acting: with the 6-axis sensor what it
        // reads at the tick (a wall's contact included), held over the period; otherwise the
        // applied tip loads at each physics step. Mapped to the task at the tick's true q.
        let held = if self.sensor_drives_ideal {
            match plant.tip_wrench_sensor() {
                Ok(w) => Some(geometry.task_force(q, &w)),
                Err(e) => return Some(Abort::at(t, format!("tip sensor: {e}"), q, qd)),
            }
        } else {
            None
        };
        for s in 0..self.setup.control_every {
            let ts = t + s as f64 * dt;
            if s > 0 {
                self.loads.eval(ts);
            }
            let stop = |reason: String| Some(Abort::at(ts, reason, q, qd));
            if let Err(e) = plant
                .set_loads(self.loads.values())
                .and_then(|()| plant.step())
            {
                return stop(format!("plant: {e}"));
            }
            sink.lap(Stage::Physics);
            let f_ideal = held.unwrap_or_else(|| geometry.task_force(q, &self.loads.tip_wrench()));
            if let Err(e) = self.ideal.step(&f_ideal, dt) {
                return stop(format!("ideal impedance: {e}"));
            }
            sink.lap(Stage::Ideal);
        }
        None
    }
}

/// Runs the spatial loop: `controller` drives `plant` for `setup.ticks` control ticks; every
/// row goes to `sink`, `setup.ticks + 1` of them for a completed run (the last is the final
/// state). A non-finite state, a sensing, controller, plant or ideal-response error stops the
/// run early with an [`Abort`] saying when and why; the rows up to then are in the sink and
/// `sink.end()` is called either way.
///
/// # Errors
/// [`LoopError`]: the controller refused to start, the channels are inconsistent, or the sink
/// failed.
pub fn simulate_spatial<const N: usize, const M: usize, G, P, C, S>(
    setup: &SpatialLoopSetup<'_, G>,
    reference: &SpatialReference<M>,
    plant: &mut P,
    controller: &mut C,
    stages: &mut SpatialStages<N>,
    sink: &mut S,
) -> Result<SpatialOutcome, LoopError<C::Error>>
where
    G: TaskGeometry<N, M>,
    P: SpatialPlant<N>,
    C: Controller<N, M>,
    S: RecordSink,
{
    let q0 = plant.q();
    let qd0 = plant.qd();
    controller.start(&q0, &qd0).map_err(LoopError::Start)?;
    let mut run = SpatialLoop::new(setup, reference, (q0, qd0), controller, &stages.sensing)?;
    sink.begin(&run.log.layout, setup.ticks + 1)?;

    let mut stopped = None;
    for k in 0..=setup.ticks {
        let ticked = match run.control_tick(k, plant, controller, stages, sink)? {
            Ok(ticked) => ticked,
            Err(a) => {
                stopped = Some(a);
                break;
            }
        };
        if k == setup.ticks {
            break;
        }
        let t = k as f64 * run.dtc;
        if let Some(a) = run.physics_steps(t, &ticked, plant, sink) {
            stopped = Some(a);
            break;
        }
    }
    run.log.lag.finish(sink)?;
    sink.end()?;
    Ok(SpatialOutcome {
        poses: run.poses.out,
        abort: stopped,
        layout: run.log.layout,
    })
}
