//! Control laws. A controller computes joint torques from its own model of the arm (never
//! from MuJoCo's) and implements [`Controller`]; the loop needs nothing else of it.
//!
//! - [`law`]: the [`Controller`] trait every control law implements, and [`Sensed`], what it is
//!   given each tick.
//! - Shared by controllers: [`gains`] (gain matrices as written in JSON), [`target`] (the
//!   impedance target, its factorisation into Υ, Ψ (15) and its ideal response), [`task`]
//!   (task-space quantities Mx, J#, µx, gx, Cx (20)–(23)), [`null_space`] (the basis L, L#, Mv,
//!   Cv, ϑ (3)–(6), (25)), [`singularity`] (what to do where they degenerate) and [`observer`]
//!   (a generalized-momentum estimate of the external torque).
//! - The laws: [`paper`], the transferred-impedance law with null-space compliance of the
//!   reference paper ([`ImpedanceController`]); [`baselines`], the laws a reviewer compares it
//!   with (operational-space impedance, Jacobian-transpose impedance, joint PD with gravity
//!   compensation).
//! - [`laws`]: the registry, one entry per law (the shipped ones and a user's), which the
//!   scenario's `controller.kind`, the command line and the studies read.
//!
//! Conventions and the equations with their sign corrections: `docs/equations.md`.

pub mod baselines;
pub mod gains;
pub mod law;
pub mod laws;
pub(crate) mod linalg;
pub mod null_space;
pub mod observer;
pub mod paper;
pub mod singularity;
pub mod target;
pub mod task;

#[cfg(test)]
mod test_util;

pub use baselines::{ComputedTorque, JtImpedance, OscImpedance, PdGravity, TaskLawSettings};
pub use gains::Gain;
pub use law::{Controller, Sensed};
pub use laws::{
    BoxedLaw, ControllerSection, Law, LawContext, LawError, LawFactory, LawParam, UnknownLaw,
    boxed, register,
};
pub use null_space::{JmColumns, NullSpace};
pub use observer::{MomentumObserver, ObserverGains};
pub use paper::config::{ControllerConfig, Discretisation};
pub use paper::{
    ControlOutput, ImpedanceController, JmChoice, PaperSettings, SpatialPositionLaw6,
    SpatialPositionLaw7,
};
pub use singularity::SingularityPolicy;
pub use target::{AxisFactors, IdealImpedance, ImpedanceTarget, TargetFactorisation};
pub use task::{TaskSpace, task_force_equivalent};

/// Which singularity test stopped the controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Singularity {
    /// `cond(J M⁻¹ Jᵀ)` exceeded `singularity.max_condition`: the task Jacobian is (nearly)
    /// rank-deficient, so `Mx = (J M⁻¹ Jᵀ)⁻¹` blows up.
    Condition,
    /// `|det Jm|` fell below `singularity.min_abs_det_jm`: the null-space basis
    /// `L = [−Jm⁻¹ Jr; I]` degenerates even though J may still have full rank.
    DetJm,
    /// `|det Jm|` fell below `singularity.min_abs_det_jm` for a Jm other than the planar
    /// paper's first two columns (a spatial task, or an explicit column choice).
    DetJmColumns {
        /// The columns of J that form Jm.
        columns: JmLabel,
    },
    /// det Jm changed sign between two ticks: |det Jm| passed through 0 between the samples.
    DetJmSignChange {
        /// det Jm at the previous tick, m² (the error's `value` is the current one).
        previous: f64,
    },
}

/// Why the controller could not be built or could not produce a torque. Every variant displays
/// as one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// The const generics do not describe a redundant planar arm.
    #[error(
        "controller sizes: N = {n} joints and R = {r} null-space coordinates; need N >= 3 and R = N - 2"
    )]
    Dimensions {
        /// Joints (const generic N).
        n: usize,
        /// Null-space dimension (const generic R).
        r: usize,
    },
    /// The const generics do not describe a redundant arm for an m-dimensional task.
    #[error(
        "controller sizes: N = {n} joints, an m = {m} task and R = {r} null-space coordinates; \
         need 1 <= m <= 8, N > m and R = N - m"
    )]
    TaskDimensions {
        /// Joints (const generic N).
        n: usize,
        /// Task dimension (const generic M).
        m: usize,
        /// Null-space dimension (const generic R).
        r: usize,
    },
    /// The Jm block chosen for the null-space basis is singular at the initial state.
    #[error("{0}")]
    JmSingularAtStart(Box<JmSingular>),
    /// A configuration field is out of range or has the wrong size.
    #[error("{field}: {message}")]
    Config {
        /// The field path, e.g. `kv` or `singularity.lambda`.
        field: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// The impedance target cannot be factorised into real positive Υ, Ψ (15).
    #[error("impedance target: {message}")]
    Target {
        /// Which matrices or which axis, and why.
        message: String,
    },
    /// The Stop policy found a (near-)singular configuration.
    #[error("{}", singular_message(*what, *value, *limit, q))]
    Singular {
        /// Which test failed.
        what: Singularity,
        /// The condition number or |det Jm| that failed the test.
        value: f64,
        /// The configured limit.
        limit: f64,
        /// The configuration, rad.
        q: Vec<f64>,
    },
    /// An input, or a computed torque, is not finite.
    #[error("non-finite {what} at q = {} rad", fmt_vec(q))]
    NonFinite {
        /// Which quantity (e.g. `input q̇`, `joint torque τ`).
        what: &'static str,
        /// The configuration, rad (may itself hold the non-finite values).
        q: Vec<f64>,
    },
    /// A force given to [`IdealImpedance::step`] is not finite.
    #[error("non-finite force f = [{}] N", join_plain(f))]
    NonFiniteForce {
        /// The force, N (one entry per task coordinate).
        f: Vec<f64>,
    },
    /// A matrix that must be symmetric positive definite is not (the model is broken).
    #[error(
        "{what} is not positive definite at q = {} rad (Cholesky failed)",
        fmt_vec(q)
    )]
    NotPositiveDefinite {
        /// Which matrix (`M(q)` or `Mv = Lᵀ M L`).
        what: &'static str,
        /// The configuration, rad.
        q: Vec<f64>,
    },
    /// The control or simulation period is not a finite positive number.
    #[error("dt = {dt}: expected a finite period > 0 s")]
    InvalidPeriod {
        /// The offending period, s.
        dt: f64,
    },
}

fn singular_message(what: Singularity, value: f64, limit: f64, q: &[f64]) -> String {
    let q = fmt_vec(q);
    match what {
        Singularity::Condition => format!(
            "singular configuration at q = {q} rad: cond(J M⁻¹ Jᵀ) = {} exceeds \
             singularity.max_condition = {} (Stop policy; the Damp policy passes through)",
            fmt_sig(value, 4),
            fmt_sig(limit, 4)
        ),
        Singularity::DetJm => format!(
            "degenerate null-space basis at q = {q} rad: |det Jm| = {} m² is below \
             singularity.min_abs_det_jm = {} (L = [−Jm⁻¹ Jr; I] needs the first two columns of J \
             invertible; Stop policy)",
            fmt_sig(value, 4),
            fmt_sig(limit, 4)
        ),
        Singularity::DetJmColumns { columns } => format!(
            "degenerate null-space basis at q = {q} rad: |det Jm| = {} is below \
             singularity.min_abs_det_jm = {} (L = [−Jm⁻¹ Jr; I] needs Jm = columns {columns} of \
             J invertible; Stop policy)",
            fmt_sig(value, 4),
            fmt_sig(limit, 4)
        ),
        Singularity::DetJmSignChange { previous } => format!(
            "degenerate null-space basis crossed at q = {q} rad: det Jm changed sign from {} to \
             {} m² since the previous tick, so |det Jm| passed below \
             singularity.min_abs_det_jm = {} between the samples (Stop policy)",
            fmt_sig(previous, 4),
            fmt_sig(value, 4),
            fmt_sig(limit, 4)
        ),
    }
}

/// Up to eight column indices of J, shown as joint numbers: `(1, 2, 4)` for the 0-based
/// columns 0, 1, 3. `Copy`, so that [`Singularity`] stays `Copy`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JmLabel {
    columns: [u8; 8],
    len: u8,
}

impl JmLabel {
    /// The label of these 0-based columns (the first eight; each saturated at 255).
    pub fn new(columns: &[usize]) -> Self {
        let mut c = [0u8; 8];
        let len = columns.len().min(8);
        for (d, s) in c.iter_mut().zip(columns) {
            *d = u8::try_from(*s).unwrap_or(u8::MAX);
        }
        Self {
            columns: c,
            len: len as u8,
        }
    }

    /// The 0-based columns.
    pub fn columns(&self) -> Vec<usize> {
        self.columns[..self.len as usize]
            .iter()
            .map(|&c| usize::from(c))
            .collect()
    }
}

impl std::fmt::Display for JmLabel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let joints: Vec<String> = self.columns[..self.len as usize]
            .iter()
            .map(|&c| (usize::from(c) + 1).to_string())
            .collect();
        write!(f, "({}) (joints counted from 1)", joints.join(", "))
    }
}

/// The details of [`ControlError::JmSingularAtStart`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "null-space basis L = [−Jm⁻¹ Jr; I] with Jm = columns {columns} of J is singular at the \
     start q0 = {} rad: |det Jm| = {} is below singularity.min_abs_det_jm = {}{}",
    fmt_vec(q), fmt_sig(*det, 4), fmt_sig(*limit, 4), best_hint(best)
)]
pub struct JmSingular {
    /// The chosen columns.
    pub columns: JmLabel,
    /// |det Jm| at q0.
    pub det: f64,
    /// The configured limit.
    pub limit: f64,
    /// q0, rad.
    pub q: Vec<f64>,
    /// The best-conditioned selection at q0 and its |det Jm|, for the hint.
    pub best: Option<(JmLabel, f64)>,
}

fn best_hint(best: &Option<(JmLabel, f64)>) -> String {
    match best {
        Some((columns, det)) => format!(
            "; the best-conditioned choice there is columns {columns} with |det Jm| = {} \
             (the default on spatial arms)",
            fmt_sig(*det, 4)
        ),
        None => String::new(),
    }
}

/// `x` with `sig` significant digits, trailing zeros trimmed; exponent form outside
/// [1e-3, 1e6). For error messages, where `{}` would print 17 digits.
pub(crate) fn fmt_sig(x: f64, sig: usize) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".to_owned();
    }
    let sig = sig.max(1);
    let exponent = x.abs().log10().floor() as i32;
    if (-3..6).contains(&exponent) {
        let decimals = (sig as i32 - 1 - exponent).max(0) as usize;
        trim_zeros(&format!("{x:.decimals$}"))
    } else {
        let text = format!("{x:.prec$e}", prec = sig - 1);
        match text.split_once('e') {
            Some((mantissa, exp)) => format!("{}e{exp}", trim_zeros(mantissa)),
            None => text,
        }
    }
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s.to_owned()
    }
}

/// `a, b, c` with `{}` (shortest round-trip) formatting.
fn join_plain(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
    parts.join(", ")
}

/// `[a, b, c]` with 6 significant digits each.
pub(crate) fn fmt_vec(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|&x| fmt_sig(x, 6)).collect();
    format!("[{}]", parts.join(", "))
}

/// The R + 2 = N, N >= 3 check shared by every constructor.
#[inline]
pub(crate) fn check_dimensions<const N: usize, const R: usize>() -> Result<(), ControlError> {
    if N >= 3 && R + 2 == N {
        Ok(())
    } else {
        Err(ControlError::Dimensions { n: N, r: R })
    }
}

/// The sizes of a law with an M-dimensional task: 1 <= M <= 8, N > M and R + M = N (for
/// M = 2 the planar error, [`check_dimensions`]).
#[inline]
pub(crate) fn check_task_dimensions<const N: usize, const M: usize, const R: usize>()
-> Result<(), ControlError> {
    if M == 2 {
        return check_dimensions::<N, R>();
    }
    if (1..=8).contains(&M) && N > M && R + M == N {
        Ok(())
    } else {
        Err(ControlError::TaskDimensions { n: N, m: M, r: R })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_formatting() {
        assert_eq!(fmt_sig(8.94427191, 3), "8.94");
        assert_eq!(fmt_sig(2500.0, 4), "2500");
        assert_eq!(fmt_sig(0.1, 4), "0.1");
        assert_eq!(fmt_sig(1e6, 4), "1e6");
        assert_eq!(fmt_sig(1.23456e-7, 3), "1.23e-7");
        assert_eq!(fmt_sig(f64::INFINITY, 3), "inf");
        assert_eq!(fmt_sig(-0.0, 3), "0");
        assert_eq!(
            fmt_vec(&[1.022148, -2.631415, 0.0]),
            "[1.02215, -2.63142, 0]"
        );
    }

    #[test]
    fn dimension_check() {
        assert!(check_dimensions::<3, 1>().is_ok());
        assert!(check_dimensions::<4, 2>().is_ok());
        let e = check_dimensions::<4, 1>().expect_err("R = 1 with N = 4");
        assert_eq!(
            e.to_string(),
            "controller sizes: N = 4 joints and R = 1 null-space coordinates; need N >= 3 and R = N - 2"
        );
        assert!(check_dimensions::<2, 0>().is_err());
    }
}
