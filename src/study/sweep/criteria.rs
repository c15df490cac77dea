//! How a sweep case is classified: `within tolerance` when every criterion holds, `degraded`
//! (with the criteria that failed), `unstable` (diverged, or faster than the joint-speed bound)
//! or `error`. The steady-state tolerance is `--tolerance`; the other thresholds come from a
//! criteria file (`cosim sweep --criteria FILE.json`), each optional:
//!
//! ```json
//! { "transient": 5e-3, "overshoot": 0.1, "settle_time": 1.0, "peak_torque": "limit", "joint_speed": 50 }
//! ```
//!
//! - `transient`: max |x − x_imp| over the run ≤ this (m);
//! - `overshoot`: how far the tip passes the target along Gd⁻¹ f, over |Gd⁻¹ f|, ≤ this;
//! - `settle_time`: the 2 % settle time ≤ this (s);
//! - `peak_torque`: a number (max |τ_i| ≤ this, N m), or `"limit"` (the commanded torque stays
//!   within the scenario's `torque_limit` on every joint);
//! - `joint_speed`: a run whose |q̇_i| exceeds this (rad/s) is unstable even if it completes
//!   (default [`DEFAULT_JOINT_SPEED`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::journal::CaseRow;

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

/// A criteria file that cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("--criteria {path}: {message}")]
pub struct CriteriaError {
    /// The file.
    pub path: String,
    /// What is wrong (names the field).
    pub message: String,
}

impl Criteria {
    /// Reads and checks a criteria file.
    ///
    /// # Errors
    /// Unreadable, not JSON, unknown fields, or a threshold that is not a finite number > 0.
    pub fn from_file(path: &Path) -> Result<Criteria, CriteriaError> {
        let err = |message: String| CriteriaError {
            path: path.display().to_string(),
            message,
        };
        let text = crate::io::input::read_text(path).map_err(|e| err(e.to_string()))?;
        let de = &mut serde_json::Deserializer::from_str(&text);
        let c: Criteria = serde_path_to_error::deserialize(de).map_err(|e| {
            err(format!(
                "{} at {}; expected an object with any of transient (m), overshoot, settle_time (s), peak_torque (N m or \"limit\"), joint_speed (rad/s)",
                e.inner(),
                e.path()
            ))
        })?;
        c.check().map_err(|e| err(e.0))?;
        Ok(c)
    }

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
}

/// A case's class and the criteria it failed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Classified {
    /// `within tolerance`, `degraded`, `unstable` or `error`.
    pub class: &'static str,
    /// The criteria that failed: `stable`, `joint-speed`, `steady-state`, `transient`,
    /// `overshoot`, `settle-time`, `peak-torque`.
    pub failed: Vec<&'static str>,
}

/// Classifies one row against the steady-state `tolerance` and `criteria`.
pub fn classify(row: &CaseRow, tolerance: f64, criteria: &Criteria) -> Classified {
    let m = &row.metrics;
    match row.status.as_str() {
        "ok" => {}
        "diverged" => {
            return Classified {
                class: "unstable",
                failed: vec!["stable"],
            };
        }
        _ => {
            return Classified {
                class: "error",
                failed: Vec::new(),
            };
        }
    }
    if m.max_joint_speed
        .is_some_and(|v| v > criteria.joint_speed_bound())
    {
        return Classified {
            class: "unstable",
            failed: vec!["joint-speed"],
        };
    }
    let over = |v: Option<f64>, bound: Option<f64>| match bound {
        Some(b) => v.is_none_or(|v| v > b),
        None => false,
    };
    let mut failed = Vec::new();
    if m.steady_state_error.is_none_or(|e| e > tolerance) {
        failed.push("steady-state");
    }
    if over(m.max_e, criteria.transient) {
        failed.push("transient");
    }
    if over(m.overshoot, criteria.overshoot) {
        failed.push("overshoot");
    }
    if over(m.settle_time, criteria.settle_time) {
        failed.push("settle-time");
    }
    match criteria.peak_torque {
        Some(TorqueBound::Value(b)) if over(m.peak_torque, Some(b)) => failed.push("peak-torque"),
        Some(TorqueBound::Named(TorqueLimit::Limit)) if m.torque_use.is_some_and(|u| u > 1.0) => {
            failed.push("peak-torque")
        }
        _ => {}
    }
    Classified {
        class: if failed.is_empty() {
            "within tolerance"
        } else {
            "degraded"
        },
        failed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::sweep::journal::CaseMetrics;

    fn row(status: &str, m: CaseMetrics) -> CaseRow {
        CaseRow {
            case: 0,
            params: vec![],
            status: status.into(),
            reason: None,
            diverged_at: None,
            metrics: m,
            cause: None,
        }
    }

    #[test]
    fn each_criterion_is_named_when_it_fails() {
        let good = CaseMetrics {
            steady_state_error: Some(1e-4),
            max_e: Some(2e-3),
            overshoot: Some(0.02),
            settle_time: Some(0.2),
            peak_torque: Some(1800.0),
            torque_use: Some(0.9),
            max_joint_speed: Some(0.5),
            ..CaseMetrics::default()
        };
        let c = Criteria {
            transient: Some(1e-3),
            overshoot: Some(0.01),
            settle_time: Some(0.1),
            peak_torque: Some(TorqueBound::Named(TorqueLimit::Limit)),
            joint_speed: None,
        };
        let k = classify(&row("ok", good.clone()), 1e-3, &c);
        assert_eq!(k.class, "degraded");
        assert_eq!(k.failed, ["transient", "overshoot", "settle-time"]);
        let k = classify(&row("ok", good.clone()), 1e-3, &Criteria::default());
        assert_eq!((k.class, k.failed.len()), ("within tolerance", 0));
        let mut fast = good.clone();
        fast.max_joint_speed = Some(100.0);
        assert_eq!(
            classify(&row("ok", fast), 1e-3, &Criteria::default()).failed,
            ["joint-speed"]
        );
        let mut sat = good.clone();
        sat.torque_use = Some(1.2);
        assert_eq!(
            classify(&row("ok", sat), 1e-3, &c).failed.last(),
            Some(&"peak-torque")
        );
        assert_eq!(
            classify(&row("diverged", good.clone()), 1e-3, &c).class,
            "unstable"
        );
        assert_eq!(classify(&row("error", good), 1e-3, &c).class, "error");
        let bad = Criteria {
            overshoot: Some(-1.0),
            ..Criteria::default()
        };
        assert!(bad.check().unwrap_err().0.contains("overshoot = -1"));
        let parsed: Criteria =
            serde_json::from_str(r#"{"peak_torque": "limit", "transient": 0.005}"#).unwrap();
        assert_eq!(
            parsed.peak_torque,
            Some(TorqueBound::Named(TorqueLimit::Limit))
        );
        assert!(serde_json::from_str::<Criteria>(r#"{"overshot": 0.1}"#).is_err());
    }
}
