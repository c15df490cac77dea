//! External force profiles: what the environment (or a person) applies on the arm, as a
//! function of time. Forces are 2-D, world frame, in N, acting ON the robot.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::invalid::Invalid;

/// A force as a function of time.
///
/// JSON (tag `kind`):
/// - `{"kind": "constant", "value": [20, 10], "rise": 0.05}`: ramps linearly from 0 over `rise`
///   seconds (default 0: a step at t = 0), then holds;
/// - `{"kind": "on_off", "value": [0, 30], "times": [1, 2, 5, 6], "rise": 0.02}`: on during
///   `[times[0], times[1])`, `[times[2], times[3])`, ... (an odd count leaves it on), each edge
///   a linear ramp of `rise` seconds;
/// - `{"kind": "ramp", "value": [20, 10], "start": 0.5, "duration": 2}`: 0 until `start`,
///   linear to `value` over `duration`, then holds;
/// - `{"kind": "sinusoid", "amplitude": [5, 0], "frequency": 0.5, "phase": 0, "offset": [0, 0],
///   "start": 0}`: `offset + amplitude sin(2π frequency (t − start) + phase)` from `start` on
///   (frequency in Hz, phase in rad).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ForceProfile {
    /// A constant force, optionally ramped in.
    Constant {
        /// Force (N).
        value: [f64; 2],
        /// Rise time (s).
        #[serde(default)]
        rise: f64,
    },
    /// A force switched on and off at given times.
    OnOff {
        /// Force while on (N).
        value: [f64; 2],
        /// Switching times (s), strictly increasing.
        times: Vec<f64>,
        /// Duration of each linear edge (s).
        #[serde(default)]
        rise: f64,
    },
    /// A linear ramp that then holds.
    Ramp {
        /// Final force (N).
        value: [f64; 2],
        /// Start of the ramp (s).
        #[serde(default)]
        start: f64,
        /// Duration of the ramp (s), > 0.
        duration: f64,
    },
    /// A sinusoid.
    Sinusoid {
        /// Amplitude per axis (N).
        amplitude: [f64; 2],
        /// Frequency (Hz), > 0.
        frequency: f64,
        /// Phase (rad).
        #[serde(default)]
        phase: f64,
        /// Constant offset (N).
        #[serde(default)]
        offset: [f64; 2],
        /// Start time (s): zero before.
        #[serde(default)]
        start: f64,
    },
}

/// Linear 0 → 1 edge of duration `rise` starting at `t0`.
fn edge(t: f64, t0: f64, rise: f64) -> f64 {
    if t < t0 {
        0.0
    } else if rise <= 0.0 || t >= t0 + rise {
        1.0
    } else {
        (t - t0) / rise
    }
}

impl ForceProfile {
    /// The force at time `t` (N).
    pub fn at(&self, t: f64) -> Vector2<f64> {
        match self {
            ForceProfile::Constant { value, rise } => Vector2::from(*value) * edge(t, 0.0, *rise),
            ForceProfile::OnOff { value, times, rise } => {
                let mut s = 0.0;
                for (i, &ti) in times.iter().enumerate() {
                    let e = edge(t, ti, *rise);
                    s += if i % 2 == 0 { e } else { -e };
                }
                Vector2::from(*value) * s
            }
            ForceProfile::Ramp {
                value,
                start,
                duration,
            } => Vector2::from(*value) * edge(t, *start, *duration),
            ForceProfile::Sinusoid {
                amplitude,
                frequency,
                phase,
                offset,
                start,
            } => {
                if t < *start {
                    return Vector2::zeros();
                }
                let s = (2.0 * std::f64::consts::PI * frequency * (t - start) + phase).sin();
                Vector2::from(*offset) + Vector2::from(*amplitude) * s
            }
        }
    }

    /// Where the force acts in time: `(on, off)` per window (s), `off` infinite for a force
    /// that stays on (a sinusoid's window starts at `start`).
    pub fn windows(&self) -> Vec<(f64, f64)> {
        match self {
            ForceProfile::Constant { .. } => vec![(0.0, f64::INFINITY)],
            ForceProfile::OnOff { times, .. } => times
                .chunks(2)
                .map(|w| (w[0], w.get(1).copied().unwrap_or(f64::INFINITY)))
                .collect(),
            ForceProfile::Ramp { start, .. } | ForceProfile::Sinusoid { start, .. } => {
                vec![(*start, f64::INFINITY)]
            }
        }
    }

    /// The moments the force starts or stops changing (s): each switch and the end of its edge,
    /// a ramp's start and end; where the transients are.
    pub fn edges(&self) -> Vec<f64> {
        match self {
            ForceProfile::Constant { rise, .. } => vec![0.0, *rise],
            ForceProfile::OnOff { times, rise, .. } => {
                times.iter().flat_map(|&t| [t, t + rise]).collect()
            }
            ForceProfile::Ramp {
                start, duration, ..
            } => vec![*start, start + duration],
            ForceProfile::Sinusoid { start, .. } => vec![*start],
        }
    }

    /// The value the profile settles to, if it settles (for the steady-state comparison).
    pub fn final_value(&self) -> Option<Vector2<f64>> {
        match self {
            ForceProfile::Constant { value, .. } | ForceProfile::Ramp { value, .. } => {
                Some(Vector2::from(*value))
            }
            ForceProfile::OnOff { value, times, .. } => Some(if times.len() % 2 == 1 {
                Vector2::from(*value)
            } else {
                Vector2::zeros()
            }),
            ForceProfile::Sinusoid { .. } => None,
        }
    }

    /// Checks every number.
    ///
    /// # Errors
    /// A message naming the field (relative to the profile), its value and what was expected.
    pub fn validate(&self) -> Result<(), Invalid> {
        let finite2 = |name: &str, v: &[f64; 2]| {
            if v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(Invalid(format!(
                    "{name} = {v:?}: expected two finite numbers (N)"
                )))
            }
        };
        let nonneg = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(Invalid(format!(
                    "{name} = {v}: expected a finite time >= 0 s"
                )))
            }
        };
        match self {
            ForceProfile::Constant { value, rise } => {
                finite2("value", value)?;
                nonneg("rise", *rise)
            }
            ForceProfile::OnOff { value, times, rise } => {
                finite2("value", value)?;
                nonneg("rise", *rise)?;
                if times.is_empty() {
                    return Err(Invalid(
                        "times: expected at least one switching time".to_string(),
                    ));
                }
                for (i, t) in times.iter().enumerate() {
                    nonneg(&format!("times[{i}]"), *t)?;
                    if i > 0 && *t <= times[i - 1] {
                        return Err(Invalid(format!(
                            "times[{i}] = {t}: switching times must be strictly increasing (times[{}] = {})",
                            i - 1,
                            times[i - 1]
                        )));
                    }
                    if i > 0 && *t - times[i - 1] < *rise {
                        return Err(Invalid(format!(
                            "times[{i}] = {t}: closer to times[{}] = {} than the rise time {rise} s",
                            i - 1,
                            times[i - 1]
                        )));
                    }
                }
                Ok(())
            }
            ForceProfile::Ramp {
                value,
                start,
                duration,
            } => {
                finite2("value", value)?;
                nonneg("start", *start)?;
                if !(duration.is_finite() && *duration > 0.0) {
                    return Err(Invalid(format!(
                        "duration = {duration}: expected a ramp time > 0 s"
                    )));
                }
                Ok(())
            }
            ForceProfile::Sinusoid {
                amplitude,
                frequency,
                phase,
                offset,
                start,
            } => {
                finite2("amplitude", amplitude)?;
                finite2("offset", offset)?;
                nonneg("start", *start)?;
                if !(frequency.is_finite() && *frequency > 0.0) {
                    return Err(Invalid(format!(
                        "frequency = {frequency}: expected a frequency > 0 Hz"
                    )));
                }
                if !phase.is_finite() {
                    return Err(Invalid(format!(
                        "phase = {phase}: expected a finite angle (rad)"
                    )));
                }
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_evaluate_as_documented() {
        let c = ForceProfile::Constant {
            value: [20.0, 10.0],
            rise: 0.1,
        };
        assert_eq!(c.at(0.05), Vector2::new(10.0, 5.0));
        assert_eq!(c.at(1.0), Vector2::new(20.0, 10.0));
        let o = ForceProfile::OnOff {
            value: [0.0, 30.0],
            times: vec![1.0, 2.0],
            rise: 0.0,
        };
        assert_eq!(o.at(0.5).y, 0.0);
        assert_eq!(o.at(1.5).y, 30.0);
        assert_eq!(o.at(2.5).y, 0.0);
        assert_eq!(o.final_value(), Some(Vector2::zeros()));
        let r = ForceProfile::Ramp {
            value: [4.0, 0.0],
            start: 1.0,
            duration: 2.0,
        };
        assert_eq!(r.at(2.0).x, 2.0);
        let s = ForceProfile::Sinusoid {
            amplitude: [1.0, 0.0],
            frequency: 0.25,
            phase: 0.0,
            offset: [0.0, 3.0],
            start: 0.0,
        };
        assert!((s.at(1.0).x - 1.0).abs() < 1e-15);
        assert_eq!(s.at(1.0).y, 3.0);
    }

    #[test]
    fn out_of_order_times_are_rejected_naming_the_field() {
        let o = ForceProfile::OnOff {
            value: [1.0, 0.0],
            times: vec![2.0, 1.0],
            rise: 0.0,
        };
        let e = o.validate().unwrap_err().0;
        assert!(
            e.contains("times[1] = 1") && e.contains("strictly increasing"),
            "{e}"
        );
    }
}

/// The time shape of a spatial load: a scale s(t) (0 to 1) multiplying its force and moment,
/// the shapes of [`ForceProfile`] without their value.
///
/// JSON (tag `kind`): `{"kind": "constant", "rise": 0.1}` (0 → 1 over `rise` s from t = 0),
/// `{"kind": "on_off", "times": [1, 3], "rise": 0.1}` (on during `[times[0], times[1])`, ...,
/// each edge a ramp of `rise` s), `{"kind": "ramp", "start": 0.5, "duration": 2}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Envelope {
    /// On from t = 0, ramped in over `rise`.
    Constant {
        /// Rise time (s).
        #[serde(default)]
        rise: f64,
    },
    /// Switched on and off at `times`.
    OnOff {
        /// Switching times (s), strictly increasing.
        times: Vec<f64>,
        /// Duration of each linear edge (s).
        #[serde(default)]
        rise: f64,
    },
    /// A linear ramp from `start` over `duration`, then held.
    Ramp {
        /// Start (s).
        #[serde(default)]
        start: f64,
        /// Duration (s), > 0.
        duration: f64,
    },
}

impl Default for Envelope {
    fn default() -> Self {
        Envelope::Constant { rise: 0.0 }
    }
}

impl Envelope {
    /// The planar profile of the same shape with value [1, 0] (its checks and edges).
    fn unit(&self) -> ForceProfile {
        let value = [1.0, 0.0];
        match self {
            Envelope::Constant { rise } => ForceProfile::Constant { value, rise: *rise },
            Envelope::OnOff { times, rise } => ForceProfile::OnOff {
                value,
                times: times.clone(),
                rise: *rise,
            },
            Envelope::Ramp { start, duration } => ForceProfile::Ramp {
                value,
                start: *start,
                duration: *duration,
            },
        }
    }

    /// The scale at time `t`.
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        match self {
            Envelope::Constant { rise } => edge(t, 0.0, *rise),
            Envelope::OnOff { times, rise } => {
                let mut s = 0.0;
                for (i, &ti) in times.iter().enumerate() {
                    let e = edge(t, ti, *rise);
                    s += if i % 2 == 0 { e } else { -e };
                }
                s
            }
            Envelope::Ramp { start, duration } => edge(t, *start, *duration),
        }
    }

    /// The scale it settles to (1 on, 0 off).
    pub fn final_value(&self) -> f64 {
        self.unit().final_value().map_or(0.0, |v| v.x)
    }

    /// Where its transients are (s); see [`ForceProfile::edges`].
    pub fn edges(&self) -> Vec<f64> {
        self.unit().edges()
    }

    /// When it acts: `(on, off)` per window (s); see [`ForceProfile::windows`].
    pub fn windows(&self) -> Vec<(f64, f64)> {
        self.unit().windows()
    }

    /// Checks every number.
    ///
    /// # Errors
    /// A message naming the field (relative to the profile), its value and what was expected.
    pub fn validate(&self) -> Result<(), Invalid> {
        self.unit().validate()
    }
}
