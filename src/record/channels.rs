//! The channels the loop itself records, whatever the controller. Controllers declare their
//! own next to their law (the paper's are in [`crate::control::paper::channels`]).
//!
//! Conventions (docs/reference/scenario.md): world frame, SI units; `f` is the force on the robot; `τe` is
//! on the load side of (7), so a force f at a point p gives τe = −J_pᵀ f.

use super::Channel;

/// Simulation time at the tick, s.
pub static T: Channel = Channel::scalar("t", "s", "simulation time at the control tick");
/// Joint angles, rad.
pub static Q: Channel = Channel::indexed("q", "rad", "joint angles (true plant state)");
/// Joint velocities, rad/s.
pub static QD: Channel = Channel::indexed("qd", "rad/s", "joint velocities (true plant state)");
/// Tip position x (plant kinematics), m.
pub static TIP: Channel = Channel::pair("x", "x", "y", "m", "tip position x");
/// Tip velocity ẋ, m/s.
pub static TIP_VELOCITY: Channel = Channel::pair("xd", "xd", "yd", "m/s", "tip velocity ẋ");
/// The ideal impedance trajectory x_imp (the target (12) driven by the same force), m.
pub static IDEAL: Channel = Channel::pair(
    "ximp",
    "ximp_x",
    "ximp_y",
    "m",
    "ideal trajectory of the target impedance (12)",
);
/// Tracking error e = x − x_imp, m.
pub static TRACKING_ERROR: Channel =
    Channel::pair("e", "e_x", "e_y", "m", "tracking error e = x − x_imp");
/// Impedance error w = Md γ̈ + Cd γ̇ + Gd γ − f (13), N.
pub static IMPEDANCE_ERROR: Channel = Channel::pair(
    "w",
    "w_x",
    "w_y",
    "N",
    "impedance error w = Md γ̈ + Cd γ̇ + Gd γ − f (13), γ̈ from the next tick's ẋ",
);
/// Commanded joint torque, N m.
pub static TAU: Channel = Channel::indexed("tau", "N m", "joint torque the controller commands");
/// Applied joint torque (after delay and saturation), N m.
pub static TAU_APPLIED: Channel = Channel::indexed(
    "tauapp",
    "N m",
    "joint torque the plant applied (after delay, the torque limit and the actuators' own ctrlrange/forcerange: MuJoCo's qfrc_actuator)",
);
/// True external torque τe = −Σ J_pᵀ f_p, N m.
pub static TAU_EXTERNAL: Channel = Channel::indexed(
    "taue",
    "N m",
    "true external joint torque τe = −Σ J_pᵀ f_p (load side of (7))",
);
/// The external torque the controller is given, N m.
pub static TAU_EXTERNAL_MEASURED: Channel = Channel::indexed(
    "tauem",
    "N m",
    "external joint torque as measured (sensor, observer or exact, with noise)",
);
/// Applied force at the tip, N.
pub static F_TIP: Channel = Channel::pair("f", "f_x", "f_y", "N", "applied force at the tip");
/// Applied forces elsewhere on the arm (summed), N.
pub static F_OTHER: Channel = Channel::pair(
    "fo",
    "fo_x",
    "fo_y",
    "N",
    "applied forces away from the tip (sum)",
);
/// The force the controller's impedance responds to (the ξ-filter's input), N.
pub static F_FILTER: Channel = Channel::pair(
    "ffilt",
    "ffilt_x",
    "ffilt_y",
    "N",
    "measured force driving the impedance (the paper's ξ-filter input)",
);
/// The force acting on the tip as MuJoCo's force sensor measures it (the wall's contact
/// force, and anything else on the sensor body), before noise and low-pass, N. Only runs with
/// a force sensor record it.
pub static F_SENSOR: Channel = Channel::pair(
    "fs",
    "fs_x",
    "fs_y",
    "N",
    "force acting on the tip as MuJoCo's force sensor measures it (contact included), before noise and low-pass",
);
/// Joint angles as the controller measured them (with noise), rad.
pub static Q_MEASURED: Channel = Channel::indexed(
    "qm",
    "rad",
    "joint angles the controller was given (measured, with noise)",
);
/// Joint velocities as the controller measured them (with noise), rad/s.
pub static QD_MEASURED: Channel = Channel::indexed(
    "qdm",
    "rad/s",
    "joint velocities the controller was given (measured, with noise)",
);
/// The tip force as measured: the applied force with noise (exact), the sensor after its
/// low-pass, or the observer's estimate, N.
pub static F_MEASURED: Channel = Channel::pair(
    "fm",
    "fm_x",
    "fm_y",
    "N",
    "tip force as measured (exact + noise, sensor after its low-pass, or observer estimate)",
);
/// The force reading before any low-pass: the sensor's raw value (with noise), N; the same as
/// [`F_MEASURED`] for exact measurement and the observer.
pub static F_RAW: Channel = Channel::pair(
    "fraw",
    "fraw_x",
    "fraw_y",
    "N",
    "tip force reading before the low-pass (raw sensor value with noise)",
);

// Diagnostics a controller may record; the metrics use them when they are there. A controller
// that has such a quantity should record it under these channels.

/// The residual z = γ̇ + Υ γ + ξ (17) of an impedance law, m/s.
pub static RESIDUAL: Channel = Channel::pair("z", "z_x", "z_y", "m/s", "residual z (17)");
/// The task-space force τx of a task-space law (21), N.
pub static TASK_FORCE: Channel =
    Channel::pair("taux", "taux_x", "taux_y", "N", "task-space force τx (21)");
/// The null-space torque τn (25), N m.
pub static NULL_TORQUE: Channel = Channel::indexed("taun", "N m", "null-space torque τn (25)");
/// cond(J M⁻¹ Jᵀ) of the controller's model at the tick.
pub static CONDITION: Channel = Channel::scalar("cond", "1", "cond(J M⁻¹ Jᵀ), controller model");
