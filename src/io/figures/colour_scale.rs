//! Colour scales for heat maps: which scale a set of values gets, how a value maps to a colour,
//! and the sentence that states the scale on the figure.
//!
//! The rules keep a colour bar from inventing a trend: values that differ by less than their
//! resolution (round-off of their magnitude, or a floor the caller names) share one colour and
//! the figure says why; non-negative values start at zero unless they span two decades or more,
//! when the scale is logarithmic; signed values get a scale symmetric about zero; a tolerance,
//! when there is one, is always inside the scale so the colours can be read against it.

use plotters::style::RGBColor;

use super::{interpolate, log_ticks, nice_ticks, sci, value_label};

/// Non-negative values spanning at least this ratio (max / min) get a log scale.
const LOG_RATIO: f64 = 100.0;
/// A spread within this many machine epsilons of the largest magnitude is round-off: values
/// computed along different paths from the same inputs differ by a few hundred ulp at most.
const ROUNDOFF_EPS: f64 = 1e3;

/// Differences below which a metric is not resolved, and why (a phrase for the figure).
#[derive(Debug, Clone, Copy)]
pub struct Resolution<'a> {
    /// Absolute, in the metric's unit.
    pub value: f64,
    /// Why differences below `value` are noise, e.g. "10⁻⁶ of the tolerance".
    pub why: &'a str,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum ColourScale {
    /// Linear from `lo` to `hi` (viridis).
    Linear { lo: f64, hi: f64 },
    /// Logarithmic from `lo` to `hi`, both > 0 (viridis).
    Log { lo: f64, hi: f64 },
    /// Symmetric about zero, −`max` … `max` (a diverging blue–grey–red ramp).
    Symmetric { max: f64 },
}

/// A chosen scale and, when some values are not resolved, the note that says so.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Scaled {
    pub scale: ColourScale,
    pub unresolved: Option<String>,
}

impl ColourScale {
    /// Chooses the scale for `values` (non-finite ones ignored) with `unit` for the note.
    pub fn choose(
        values: &[f64],
        tolerance: Option<f64>,
        resolution: Option<Resolution<'_>>,
        unit: &str,
    ) -> Scaled {
        let finite = || values.iter().copied().filter(|v| v.is_finite());
        let (Some(lo), Some(hi)) = (
            finite().min_by(f64::total_cmp),
            finite().max_by(f64::total_cmp),
        ) else {
            let (lo, hi) = (0.0, tolerance.filter(|t| *t > 0.0).unwrap_or(1.0));
            return Scaled {
                scale: ColourScale::Linear { lo, hi },
                unresolved: None,
            };
        };
        let tol = tolerance.filter(|t| t.is_finite());
        let mag = lo.abs().max(hi.abs());
        let spread = hi - lo;
        let roundoff = ROUNDOFF_EPS * f64::EPSILON * mag;
        let floor = resolution.filter(|r| r.value > roundoff);
        let several = finite().nth(1).is_some();
        let unresolved = if !several {
            None
        } else if spread <= roundoff {
            Some(format!(
                "all values lie within {} {unit} of each other: round-off of their size {} {unit}, \
                 so they share one colour",
                sci(spread),
                sci(mag)
            ))
        } else {
            floor.filter(|r| spread < r.value).map(|r| {
                format!(
                    "all values lie within {} {unit} of each other, below the resolution {} {unit} ({}): \
                     differences are noise, so they share one colour",
                    sci(spread),
                    sci(r.value),
                    r.why
                )
            })
        };
        let with_tol = |lo: f64, hi: f64| match tol {
            Some(t) => (lo.min(t), hi.max(t)),
            None => (lo, hi),
        };
        let mut note = unresolved;
        // On a log scale, values below the resolution would take most of the bar: they share
        // its bottom colour instead.
        let bottom = lo.max(floor.map_or(0.0, |r| r.value));
        let scale = if note.is_some() {
            // One colour for all: a scale from zero (or from −|v|) to the values.
            let (lo, hi) = if lo >= 0.0 {
                with_tol(0.0, hi)
            } else {
                (lo.min(-mag), hi.max(0.0))
            };
            ColourScale::Linear {
                lo,
                hi: if hi > lo { hi } else { lo + 1.0 },
            }
        } else if lo < 0.0 && hi > 0.0 {
            ColourScale::Symmetric {
                max: tol.map_or(mag, |t| mag.max(t.abs())),
            }
        } else if lo >= 0.0 && bottom > 0.0 && hi / bottom >= LOG_RATIO {
            if let Some(r) = floor.filter(|r| lo < r.value) {
                note = Some(format!(
                    "values below the resolution {} {unit} ({}) share the bottom colour",
                    sci(r.value),
                    r.why
                ));
            }
            let (lo, hi) = with_tol(bottom, hi);
            ColourScale::Log { lo, hi }
        } else if lo >= 0.0 {
            let (lo, hi) = with_tol(0.0, hi);
            ColourScale::Linear {
                lo,
                hi: if hi > lo { hi } else { 1.0 },
            }
        } else {
            ColourScale::Linear { lo, hi: 0.0 }
        };
        Scaled {
            scale,
            unresolved: note,
        }
    }

    /// Where `z` lies along the colour bar, 0 (bottom) … 1 (top), clamped.
    pub fn frac(&self, z: f64) -> f64 {
        let f = match *self {
            ColourScale::Linear { lo, hi } => (z - lo) / (hi - lo),
            ColourScale::Log { lo, hi } if z > 0.0 => (z / lo).ln() / (hi / lo).ln(),
            ColourScale::Log { .. } => 0.0,
            ColourScale::Symmetric { max } => (z + max) / (2.0 * max),
        };
        if f.is_finite() {
            f.clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// The colour of `z`.
    pub fn colour(&self, z: f64) -> RGBColor {
        let f = self.frac(z);
        match self {
            ColourScale::Symmetric { .. } => diverging(f),
            _ => viridis(f),
        }
    }

    /// Colour-bar ticks.
    pub fn ticks(&self) -> Vec<f64> {
        match *self {
            ColourScale::Linear { lo, hi } => nice_ticks(lo, hi, 8),
            ColourScale::Log { lo, hi } => log_ticks(lo, hi),
            ColourScale::Symmetric { max } => nice_ticks(-max, max, 8),
        }
    }

    /// The scale in words, e.g. "log scale, 1e-9 … 3.4e-3 m".
    pub fn describe(&self, unit: &str) -> String {
        match *self {
            ColourScale::Linear { lo, hi } => format!(
                "linear scale, {} … {} {unit}",
                value_label(lo),
                value_label(hi)
            ),
            ColourScale::Log { lo, hi } => format!(
                "log scale, {} … {} {unit}",
                value_label(lo),
                value_label(hi)
            ),
            ColourScale::Symmetric { max } => format!(
                "linear scale symmetric about 0, ±{} {unit}",
                value_label(max)
            ),
        }
    }
}

/// Viridis (matplotlib), sampled at nine points: perceptually uniform and still ordered in
/// grey-scale print.
pub(super) fn viridis(f: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 9] = [
        (0.000, [68.0, 1.0, 84.0]),
        (0.125, [71.0, 44.0, 122.0]),
        (0.250, [59.0, 81.0, 139.0]),
        (0.375, [44.0, 113.0, 142.0]),
        (0.500, [33.0, 144.0, 141.0]),
        (0.625, [39.0, 173.0, 129.0]),
        (0.750, [92.0, 200.0, 99.0]),
        (0.875, [170.0, 220.0, 50.0]),
        (1.000, [253.0, 231.0, 37.0]),
    ];
    interpolate(&STOPS, f)
}

/// A diverging ramp (Moreland's cool-warm end points): blue below zero, light grey at zero,
/// red above, equally bright at equal distances from zero.
fn diverging(f: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 3] = [
        (0.0, [59.0, 76.0, 192.0]),
        (0.5, [221.0, 221.0, 221.0]),
        (1.0, [180.0, 4.0, 38.0]),
    ];
    interpolate(&STOPS, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn choose(v: &[f64], tol: Option<f64>, res: Option<Resolution<'_>>) -> Scaled {
        ColourScale::choose(v, tol, res, "m")
    }

    #[test]
    fn noise_below_the_resolution_shares_one_colour_and_is_named() {
        // The case: a heat map stretched over 1.79e-9 … 1.97e-9 m.
        let v = [1.79e-9, 1.85e-9, 1.97e-9, 1.9e-9];
        let res = Resolution {
            value: 1e-9,
            why: "10⁻⁶ of the tolerance",
        };
        let s = choose(&v, Some(1e-3), Some(res));
        let note = s.unresolved.expect("spread 1.8e-10 < 1e-9 is unresolved");
        assert!(note.contains("below the resolution"), "{note}");
        assert_eq!(s.scale, ColourScale::Linear { lo: 0.0, hi: 1e-3 });
        // Every value within 2e-6 of the bottom of the bar: one colour.
        for z in v {
            assert!(s.scale.frac(z) < 2e-6, "{}", s.scale.frac(z));
        }
    }

    #[test]
    fn round_off_is_named_without_a_resolution() {
        let a = 0.1 + 0.2;
        let v = [a, 0.3, a, 0.3];
        let s = choose(&v, None, None);
        let note = s.unresolved.expect("one ulp apart is round-off");
        assert!(note.contains("round-off"), "{note}");
        // A real difference of 1e-6 relative is not round-off.
        assert!(
            choose(&[0.3, 0.3 * (1.0 + 1e-6)], None, None)
                .unresolved
                .is_none()
        );
    }

    #[test]
    fn scales_follow_the_values() {
        // Two decades or more, all positive: log, widened to hold the tolerance.
        let s = choose(&[1e-6, 1e-5, 2e-4], Some(1e-3), None);
        assert_eq!(s.scale, ColourScale::Log { lo: 1e-6, hi: 1e-3 });
        assert!((s.scale.frac(1e-3) - 1.0).abs() < 1e-12);
        assert!((s.scale.frac(1e-5) - 1.0 / 3.0).abs() < 1e-12);
        // Values below the resolution do not stretch a log scale: the bar starts at it.
        let res = Resolution {
            value: 1e-9,
            why: "test",
        };
        let s = choose(&[7.5e-12, 1.9e-10, 6.8e-4, 2.0e-3], Some(1e-3), Some(res));
        assert_eq!(s.scale, ColourScale::Log { lo: 1e-9, hi: 2e-3 });
        assert!(s.unresolved.unwrap().contains("bottom colour"));
        assert_eq!(s.scale.frac(7.5e-12), 0.0);
        // Zeros with a resolution: still a log scale from the resolution.
        let s = choose(&[0.0, 1e-5, 1e-3], None, Some(res));
        assert_eq!(s.scale, ColourScale::Log { lo: 1e-9, hi: 1e-3 });
        // Less than two decades: linear from zero.
        let s = choose(&[2e-4, 5e-4, 3e-3], Some(1e-3), None);
        assert_eq!(s.scale, ColourScale::Linear { lo: 0.0, hi: 3e-3 });
        // Signed: symmetric about zero, zero in the middle.
        let s = choose(&[-2e-3, 1e-3, 5e-4], None, None);
        assert_eq!(s.scale, ColourScale::Symmetric { max: 2e-3 });
        assert_eq!(s.scale.frac(0.0), 0.5);
        assert_eq!(s.scale.colour(0.0), RGBColor(221, 221, 221));
        assert!(s.scale.describe("m").contains("symmetric"));
        // One value alone is not "noise".
        let res = Resolution {
            value: 1e-9,
            why: "test",
        };
        assert!(choose(&[1e-4], Some(1e-3), Some(res)).unresolved.is_none());
        // Nothing finite: a default scale, no note.
        let s = choose(&[f64::NAN], Some(1e-3), None);
        assert_eq!(s.scale, ColourScale::Linear { lo: 0.0, hi: 1e-3 });
        assert!(s.unresolved.is_none());
    }
}
