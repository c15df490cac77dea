//! What a controller does where the task Jacobian or the null-space basis degenerates:
//! [`SingularityPolicy`] (stop with a named cause, or damp), shared by the task-space and
//! null-space computations.

use serde::{Deserialize, Serialize};

use super::ControlError;

/// Default `singularity.max_condition`: the largest accepted `cond(J M⁻¹ Jᵀ)`.
pub const DEFAULT_MAX_CONDITION: f64 = 1e6;
/// Default `singularity.min_abs_det_jm`: the smallest accepted `|det Jm|`, m².
pub const DEFAULT_MIN_ABS_DET_JM: f64 = 1e-6;

fn default_max_condition() -> f64 {
    DEFAULT_MAX_CONDITION
}

fn default_min_abs_det_jm() -> f64 {
    DEFAULT_MIN_ABS_DET_JM
}

/// What the controller does where the task Jacobian or the null-space basis degenerates.
///
/// JSON: `{"policy": "stop"}` (optionally with `max_condition`, `min_abs_det_jm`) or
/// `{"policy": "damp", "lambda": 0.05}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "policy", rename_all = "snake_case", deny_unknown_fields)]
pub enum SingularityPolicy {
    /// Return [`ControlError::Singular`] (and no torque) when `cond(J M⁻¹ Jᵀ) > max_condition`
    /// or `|det Jm| < min_abs_det_jm`. Exact inverses are used everywhere else, so every
    /// decoupling identity holds to round-off.
    Stop {
        /// Largest accepted `cond(J M⁻¹ Jᵀ)` (ratio of its eigenvalues), >= 1.
        #[serde(default = "default_max_condition")]
        max_condition: f64,
        /// Smallest accepted `|det Jm|`, m², >= 0.
        #[serde(default = "default_min_abs_det_jm")]
        min_abs_det_jm: f64,
    },
    /// Damped inverses that stay bounded through singularities:
    /// `Mx = (J M⁻¹ Jᵀ + λ² I)⁻¹` and `Jm⁻¹ → (Jmᵀ Jm + λ² I)⁻¹ Jmᵀ` in L (with L̇ its exact
    /// derivative). The same number λ is used in both, in SI units (λ² is compared with the
    /// eigenvalues of J M⁻¹ Jᵀ, in 1/kg, and of Jmᵀ Jm, in m²). The price: `J J# ≠ I` and
    /// `J L ≠ 0`, by a relative O(λ²/σ²) where the smallest such eigenvalue σ² ≫ λ², and by
    /// O(1) along the lost direction at the singularity itself; the task and null-space loops
    /// are then no longer decoupled and (23), (27) hold only approximately. A safety fallback
    /// that keeps torques bounded, not an accurate controller near a singularity.
    Damp {
        /// Damping factor λ > 0 (with λ² > 0 representable).
        lambda: f64,
    },
}

impl Default for SingularityPolicy {
    fn default() -> Self {
        Self::Stop {
            max_condition: DEFAULT_MAX_CONDITION,
            min_abs_det_jm: DEFAULT_MIN_ABS_DET_JM,
        }
    }
}

impl SingularityPolicy {
    /// λ² of the Damp policy, 0 for Stop.
    #[inline]
    pub fn lambda_squared(&self) -> f64 {
        match self {
            Self::Stop { .. } => 0.0,
            Self::Damp { lambda } => lambda * lambda,
        }
    }

    /// Checks the limits; the error names the field.
    pub fn validate(&self) -> Result<(), ControlError> {
        let err = |field: &str, message: String| ControlError::Config {
            field: format!("singularity.{field}"),
            message,
        };
        match *self {
            Self::Stop {
                max_condition,
                min_abs_det_jm,
            } => {
                if !(max_condition.is_finite() && max_condition >= 1.0) {
                    return Err(err(
                        "max_condition",
                        format!(
                            "{max_condition}: expected a finite condition number >= 1 \
                             (a condition number is never below 1)"
                        ),
                    ));
                }
                if !(min_abs_det_jm.is_finite() && min_abs_det_jm >= 0.0) {
                    return Err(err(
                        "min_abs_det_jm",
                        format!("{min_abs_det_jm}: expected a finite |det Jm| >= 0 m²"),
                    ));
                }
            }
            Self::Damp { lambda } => {
                let l2 = lambda * lambda;
                if !(lambda.is_finite() && lambda > 0.0 && l2.is_normal()) {
                    // 1e300 in full is 301 digits: far from 1, the exponent form.
                    let shown = if lambda == 0.0 || (1e-4..1e6).contains(&lambda.abs()) {
                        format!("{lambda}")
                    } else {
                        format!("{lambda:e}")
                    };
                    return Err(err(
                        "lambda",
                        format!(
                            "{shown}: expected a finite damping factor > 0 whose square is a \
                             normal f64 (use the Stop policy for exact inverses)"
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}
