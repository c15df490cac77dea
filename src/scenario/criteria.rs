//! The classification thresholds a scenario carries (its `criteria` object), the same fields a
//! `cosim sweep --criteria FILE.json` file holds; the file's fields take precedence. How a case is
//! classified against them is [`crate::study::sweep::criteria`].
//!
//! ```json
//! "criteria": { "steady_state": 1e-3, "transient": 5e-3, "overshoot": 0.1, "settle_time": 1.0,
//!               "peak_torque": "limit", "joint_speed": 50 }
//! ```
//!
//! - `steady_state`: |x(end) − x0 − Gd⁻¹ f| ≤ this (m); `--tolerance` overrides it, default 1e-3;
//! - `transient`: max |x − x_imp| over the run ≤ this (m);
//! - `overshoot`: how far the tip passes the target along Gd⁻¹ f, over |Gd⁻¹ f|, ≤ this;
//! - `settle_time`: the 2 % settle time ≤ this (s);
//! - `peak_torque`: a number (max |τ_i| ≤ this, N m), or `"limit"` (the commanded torque stays
//!   within the scenario's `torque_limit` on every joint);
//! - `joint_speed`: a run whose |q̇_i| exceeds this (rad/s) is unstable even if it completes
//!   (default [`DEFAULT_JOINT_SPEED`]).

use serde::{Deserialize, Serialize};

/// The default joint-speed bound (rad/s). Measured on paper.json: the fastest joint reaches
/// 1.08 rad/s nominally, 1.94 rad/s with a 19-tick delay (the last stable one) and 7.9 rad/s
/// with mass_scale 60; the runs that diverge pass 40 rad/s 0.2-0.6 s before the loop stops
/// them (delay 20: at 3.23 s, stopped at 3.44 s).
pub const DEFAULT_JOINT_SPEED: f64 = 40.0;

/// A bound on the peak torque.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum TorqueBound {
    /// max |τ_i| ≤ this (N m).
    Value(f64),
    /// `"limit"`: within the scenario's torque limit.
    Named(TorqueLimit),
}

/// The only name a torque bound takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TorqueLimit {
    /// The scenario's `torque_limit`.
    Limit,
}

/// The thresholds beside the steady-state tolerance (see the module documentation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Criteria {
    /// Steady-state error bound (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steady_state: Option<f64>,
    /// max |x − x_imp| (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transient: Option<f64>,
    /// Overshoot over |Gd⁻¹ f|.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub overshoot: Option<f64>,
    /// 2 % settle time (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settle_time: Option<f64>,
    /// Peak torque bound.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub peak_torque: Option<TorqueBound>,
    /// Joint-speed bound (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_speed: Option<f64>,
}

impl Criteria {
    /// Checks every threshold is a finite number > 0; the message names the field.
    ///
    /// # Errors
    /// The first bad field.
    pub fn check(&self) -> Result<(), crate::invalid::Invalid> {
        let peak = match self.peak_torque {
            Some(TorqueBound::Value(v)) => Some(v),
            _ => None,
        };
        for (name, v) in [
            ("steady_state", self.steady_state),
            ("transient", self.transient),
            ("overshoot", self.overshoot),
            ("settle_time", self.settle_time),
            ("peak_torque", peak),
            ("joint_speed", self.joint_speed),
        ] {
            if let Some(v) = v
                && !(v.is_finite() && v > 0.0)
            {
                return Err(crate::invalid::Invalid(format!(
                    "{name} = {v}: expected a finite threshold > 0"
                )));
            }
        }
        Ok(())
    }

    /// The joint-speed bound in force (rad/s).
    pub fn joint_speed_bound(&self) -> f64 {
        self.joint_speed.unwrap_or(DEFAULT_JOINT_SPEED)
    }

    /// Whether no threshold is set.
    pub fn is_empty(&self) -> bool {
        *self == Criteria::default()
    }

    /// These thresholds with every one `over` sets replaced by its value.
    pub fn overridden_by(&self, over: &Criteria) -> Criteria {
        Criteria {
            steady_state: over.steady_state.or(self.steady_state),
            transient: over.transient.or(self.transient),
            overshoot: over.overshoot.or(self.overshoot),
            settle_time: over.settle_time.or(self.settle_time),
            peak_torque: over.peak_torque.or(self.peak_torque),
            joint_speed: over.joint_speed.or(self.joint_speed),
        }
    }
}
