//! The [`Controller`] trait: what the loop asks of any control law, the paper's or a user's.
//!
//! Each control tick the loop hands the controller a [`Sensed`] snapshot (the measured joint
//! state and the measured interaction, see [`crate::sim::sensing`]) and applies the joint torque
//! it returns, held over the control period. A controller computes from its own model; it never
//! sees the plant. Its diagnostics (the paper's z, ξ, ϑ̃, τx, τn, …) go to the log through
//! [`Controller::record`], declared and written by the same function, so the loop needs to know
//! nothing about them.

use nalgebra::SVector;

use crate::model::VecN;
use crate::record::{Channel, Recorder};

/// What a controller is given at a control tick. Conventions: world frame, SI units; `f` is
/// the force the environment applies on the robot; `tau_e` is on the load side of the dynamics
/// (7), `M q̈ + C q̇ + g + τe = τ`, so a force f at a point p gives τe = −J_pᵀ f.
///
/// `M` is the task dimension (default 2, the planar tip): `f` has one entry per task
/// coordinate (3 for a spatial tip position; for a pose task the force and then the moment
/// mapped to the task coordinates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensed<const N: usize, const M: usize = 2> {
    /// Time at the tick, s.
    pub t: f64,
    /// Control period (the torque is held this long), s.
    pub dt: f64,
    /// Measured joint angles, rad.
    pub q: VecN<N>,
    /// Measured joint velocities, rad/s.
    pub qd: VecN<N>,
    /// The measured force the target impedance responds to (at the tip, or the tip-equivalent of
    /// every external force, as the scenario's `filter_force` says), N.
    pub f: SVector<f64, M>,
    /// The measured external joint torque of all external forces, N m.
    pub tau_e: VecN<N>,
}

/// A control law for an N-joint arm with an M-dimensional task (default 2: the planar arm).
///
/// The loop calls [`Controller::start`] once with the initial state, then [`Controller::tick`]
/// every control period, and after each successful tick [`Controller::record`]. `tick` should
/// not allocate (the loop allocates nothing per step); on error the run stops with the error's
/// message and no torque of that tick is applied.
pub trait Controller<const N: usize, const M: usize = 2> {
    /// Why the controller cannot produce a torque (a singularity, a non-finite value, …).
    type Error: std::error::Error + 'static;

    /// Prepares for a run that starts in state (q, q̇): resets internal state such as filters.
    ///
    /// # Errors
    /// A start the controller cannot work from.
    fn start(&mut self, q: &VecN<N>, qd: &VecN<N>) -> Result<(), Self::Error>;

    /// The joint torque τ (N m) for this tick.
    ///
    /// # Errors
    /// See [`Controller::Error`].
    fn tick(&mut self, sensed: &Sensed<N, M>) -> Result<VecN<N>, Self::Error>;

    /// Writes this controller's own diagnostic channels of the last tick (called after `start`
    /// to declare them, then after every tick). Must write the same channels every time.
    fn record<W: Recorder>(&self, _recorder: &mut W) {}
}

/// Records a task-space vector: on the planar pair channel (`z_x`, `z_y`) for M = 2, on its
/// indexed twin (`z1` … `zM`) for any other task dimension, so that a law written once
/// declares channels of the right width on every arm.
pub fn record_task_vector<W: Recorder, const M: usize>(
    recorder: &mut W,
    pair: &'static Channel,
    indexed: &'static Channel,
    v: &SVector<f64, M>,
) {
    if M == 2 {
        recorder.vector(pair, v);
    } else {
        recorder.vector(indexed, v);
    }
}

/// The indexed twins of the planar task-space pair channels, for M != 2 (`z1` … `zM`).
pub mod task_channels {
    use crate::record::Channel;

    /// Residual z (17), per task coordinate.
    pub static RESIDUAL: Channel = Channel::indexed("z", "m/s", "residual z (17)");
    /// The task-space force τx (21), per task coordinate.
    pub static TASK_FORCE: Channel = Channel::indexed("taux", "N", "task-space force τx (21)");
    /// The ξ-filter state (15), per task coordinate.
    pub static XI: Channel = Channel::indexed("xi", "m/s", "ξ-filter state (15)");
    /// computed-torque's tracking error x_imp − x, per task coordinate.
    pub static TRACKING_ERROR: Channel = Channel::indexed("ct_e", "m", "x_imp − x");
}
