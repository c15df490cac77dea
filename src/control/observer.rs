//! A generalized-momentum observer: an estimate of the external joint torque from the joint
//! state and the applied torque alone, for a robot without a force sensor.
//!
//! # Equations
//! With the dynamics (7) of the analytic model written for the external generalized force ON
//! the robot, `τ_ext = −τe = Σ J_pᵀ f_p`,
//!
//! `M q̈ + C q̇ + g + b∘q̇ = τ + τ_ext`,
//!
//! the generalized momentum `p = M(q) q̇` obeys, because `Ṁ = C + Cᵀ` for the Christoffel C the
//! analytic model uses,
//!
//! `ṗ = τ + τ_ext + Cᵀ q̇ − g − b∘q̇`                                            (O1)
//!
//! without q̈. The observer residual
//!
//! `r(t) = K_O [ p(t) − p(0) − ∫₀ᵗ (τ + Cᵀ q̇ − g − b∘q̇ + r) ds ]`               (O2)
//!
//! then follows `ṙ = K_O (τ_ext − r)` (differentiate (O2) and substitute (O1)): each component
//! of r is τ_ext through a first-order low-pass of bandwidth `K_O,i` (rad/s, i.e. 1/s), with no
//! acceleration measurement and no inverse of M. It converges to τ_ext for whatever acts on the
//! arm that the model leaves out: contact and push forces, but also an unmodelled payload,
//! mass-parameter errors and dry friction, which all appear in r as "external" torque (the
//! bias the model-mismatch report shows).
//!
//! # Discretisation of (O2) (one [`MomentumObserver::update`] per control period)
//! Over the period `[t_{k−1}, t_k]` of length `dt`:
//! - τ is the torque actually applied during the period (zero-order hold), integrated exactly:
//!   `dt · τ`;
//! - the model terms `β(q, q̇) = Cᵀ q̇ − g − b∘q̇` by the trapezoidal rule,
//!   `dt · ½ (β_{k−1} + β_k)` (second-order accurate, from the two measured states);
//! - the feedback term r by backward Euler, `dt · r_k`, which makes the recursion
//!   `r_k = K_O (p_k − p_0 − I_{k−1} − dt (τ + β̄)) / (1 + K_O dt)`,
//!   `I_k = I_{k−1} + dt (τ + β̄ + r_k)`
//!   (per component) unconditionally stable and free of overshoot for any `K_O dt > 0`; the
//!   explicit choice would go unstable at `K_O dt > 2`. For a constant τ_ext the fixed point is
//!   r = τ_ext exactly; the price is a lag of about `1/K_O + dt` instead of `1/K_O`.
//!
//! Everything lives on the stack; [`MomentumObserver::update`] does not allocate on its success
//! path.

use nalgebra::{Cholesky, Matrix2, Vector2};

use super::ControlError;
use crate::analytic::{PlanarChain, VecN};

/// Observer bandwidths `K_O = diag{k_1 … k_N}`, 1/s (rad/s), one per joint. Build it from one
/// number (the same gain on every joint) or from an array.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverGains<const N: usize>(pub [f64; N]);

impl<const N: usize> From<f64> for ObserverGains<N> {
    fn from(k: f64) -> Self {
        Self([k; N])
    }
}

impl<const N: usize> From<[f64; N]> for ObserverGains<N> {
    fn from(k: [f64; N]) -> Self {
        Self(k)
    }
}

/// The generalized-momentum observer (O2) on the analytic model; see the
/// [module documentation](self) for the equations and the discretisation.
#[derive(Debug, Clone)]
pub struct MomentumObserver<const N: usize> {
    chain: PlanarChain<N>,
    /// K_O, 1/s.
    gains: VecN<N>,
    /// p(0) = M(q0) q̇0, N m s.
    p0: VecN<N>,
    /// I_k = ∫₀^{t_k} (τ + β + r) ds, N m s.
    integral: VecN<N>,
    /// β at the last update, N m.
    beta_prev: VecN<N>,
    /// The residual r_k ≈ τ_ext, N m.
    r: VecN<N>,
    /// The configuration of the last update, rad (for error messages).
    q_prev: VecN<N>,
}

fn check_finite<const N: usize>(
    what: &'static str,
    v: &VecN<N>,
    q: &VecN<N>,
) -> Result<(), ControlError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(ControlError::NonFinite {
            what,
            q: q.as_slice().to_vec(),
        })
    }
}

impl<const N: usize> MomentumObserver<N> {
    /// Starts the observer at the measured state `(q0, q̇0)` with r(0) = 0: the arm is assumed
    /// free at t = 0, or r rises to the external torque with the time constants `1/K_O,i`.
    ///
    /// `gains`: K_O in 1/s, a number (every joint) or `[f64; N]`; each finite and > 0.
    ///
    /// # Errors
    /// [`ControlError::Config`] (field `observer.gains`) for a non-finite or non-positive gain,
    /// [`ControlError::NonFinite`] for a non-finite initial state.
    pub fn new(
        chain: PlanarChain<N>,
        gains: impl Into<ObserverGains<N>>,
        q0: &VecN<N>,
        qd0: &VecN<N>,
    ) -> Result<Self, ControlError> {
        let ObserverGains(k) = gains.into();
        if let Some((i, v)) = k
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v > 0.0))
        {
            return Err(ControlError::Config {
                field: "observer.gains".to_owned(),
                message: format!(
                    "gain {} of {N} is {v}: expected a finite observer bandwidth > 0 (1/s)",
                    i + 1
                ),
            });
        }
        check_finite("initial q", q0, q0)?;
        check_finite("initial q̇", qd0, q0)?;
        let d = chain.dynamics(q0, qd0);
        let p0 = d.mass_matrix * qd0;
        let beta0 = d.coriolis.transpose() * qd0 - d.gravity - d.damping.component_mul(qd0);
        Ok(Self {
            chain,
            gains: VecN::from(k),
            p0,
            integral: VecN::zeros(),
            beta_prev: beta0,
            r: VecN::zeros(),
            q_prev: *q0,
        })
    }

    /// Advances (O2) by one period and returns the new residual r_k ≈ τ_ext (N m).
    ///
    /// - `q`, `qd`: the state measured at the end of the period, rad and rad/s.
    /// - `tau_applied`: the joint torque that was held over the period just finished (the
    ///   torque commanded at the previous tick, not the one about to be computed), N m.
    /// - `dt`: the period, s.
    ///
    /// On error nothing is advanced.
    ///
    /// # Errors
    /// [`ControlError::InvalidPeriod`] for a non-finite or non-positive `dt`,
    /// [`ControlError::NonFinite`] for a non-finite input.
    pub fn update(
        &mut self,
        q: &VecN<N>,
        qd: &VecN<N>,
        tau_applied: &VecN<N>,
        dt: f64,
    ) -> Result<VecN<N>, ControlError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ControlError::InvalidPeriod { dt });
        }
        check_finite("input q", q, q)?;
        check_finite("input q̇", qd, q)?;
        check_finite("applied torque τ", tau_applied, q)?;
        let d = self.chain.dynamics(q, qd);
        let p = d.mass_matrix * qd;
        let beta = d.coriolis.transpose() * qd - d.gravity - d.damping.component_mul(qd);
        // Model terms over the period: τ exact (held), β trapezoidal; r backward Euler below.
        let model_increment = (tau_applied + (self.beta_prev + beta) * 0.5) * dt;
        let open = p - self.p0 - self.integral - model_increment;
        let r = VecN::<N>::from_fn(|i, _| {
            let k = self.gains[i];
            k * open[i] / (1.0 + k * dt)
        });
        check_finite("observer residual r", &r, q)?;
        self.integral += model_increment + r * dt;
        self.beta_prev = beta;
        self.r = r;
        self.q_prev = *q;
        Ok(r)
    }

    /// The current estimate of τ_ext = Σ J_pᵀ f_p, the external generalized force ON the robot
    /// (N m): the residual r.
    pub fn tau_ext_estimate(&self) -> VecN<N> {
        self.r
    }

    /// The current estimate of the paper's load torque τe = −τ_ext (7), N m: what
    /// [`super::ImpedanceController::tick`] takes as `tau_e`.
    pub fn tau_e_estimate(&self) -> VecN<N> {
        -self.r
    }

    /// The tip force ON the robot that explains r, `f̂ = J#ᵀ r` with the dynamically consistent
    /// `J# = M⁻¹ Jᵀ (J M⁻¹ Jᵀ)⁻¹`, evaluated at `q` (N, world x-y). Exact (in the limit r = τ_ext)
    /// when the only external force is at the tip: `J#ᵀ Jᵀ f = f`. For pushes elsewhere it is
    /// the tip force with the same task-space effect, not the push. This is what
    /// [`super::ImpedanceController::tick`] takes as `f_filter`.
    ///
    /// # Errors
    /// [`ControlError::NotPositiveDefinite`] when M or `J M⁻¹ Jᵀ` cannot be factorised (a
    /// kinematic singularity), [`ControlError::NonFinite`] for a non-finite q.
    pub fn tip_force_estimate(&self, q: &VecN<N>) -> Result<Vector2<f64>, ControlError> {
        check_finite("input q", q, q)?;
        let not_pd = |what| ControlError::NotPositiveDefinite {
            what,
            q: q.as_slice().to_vec(),
        };
        let m = self.chain.mass_matrix(q);
        let j = self.chain.jacobian(q);
        let chol_m = Cholesky::new(m).ok_or_else(|| not_pd("M(q)"))?;
        // M⁻¹ Jᵀ (N × 2), then Λ⁻¹ = J M⁻¹ Jᵀ; J#ᵀ r = Λ J M⁻¹ r = (M⁻¹ Jᵀ)ᵀ … solved via Λ⁻¹.
        let minv_jt = chol_m.solve(&j.transpose());
        let lambda_inv: Matrix2<f64> = j * minv_jt;
        let chol_l = Cholesky::new(lambda_inv).ok_or_else(|| not_pd("J M⁻¹ Jᵀ"))?;
        // J#ᵀ r = (J M⁻¹ Jᵀ)⁻¹ J M⁻¹ r, and J M⁻¹ r = (M⁻¹ Jᵀ)ᵀ r since M is symmetric.
        let f = chol_l.solve(&(minv_jt.transpose() * self.r));
        if f.iter().all(|v| v.is_finite()) {
            Ok(f)
        } else {
            Err(ControlError::NonFinite {
                what: "tip force estimate J#ᵀ r",
                q: q.as_slice().to_vec(),
            })
        }
    }

    /// The bandwidths K_O, 1/s.
    pub fn gains(&self) -> VecN<N> {
        self.gains
    }

    /// The analytic model the observer uses.
    pub fn chain(&self) -> &PlanarChain<N> {
        &self.chain
    }
}
