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
//!   r = τ_ext exactly; the price is a time constant `dt / ln(1 + K_O dt) ≈ 1/K_O + dt/2`
//!   instead of `1/K_O`.
//!
//! Everything lives on the stack; [`MomentumObserver::update`] does not allocate on its success
//! path.
//!
//! # Which model
//! (O2) needs M, the Christoffel-consistent C, g and b of the controller's model, nothing
//! else: [`MomentumModel`] gives them, for the planar chain ([`PlanarChain`], the default) and
//! the spatial chain ([`SpatialChain`]) alike, from each chain's one-pass `dynamics`. The tip
//! estimates are per chain: a planar tip force ([`MomentumObserver::tip_force_estimate`]) or a
//! spatial tip wrench ([`MomentumObserver::tip_wrench_estimate`]).

use nalgebra::{SMatrix, Vector2, Vector6};

use super::ControlError;
use crate::model::spatial::SpatialChain;
use crate::model::{MatN, PlanarChain, SpdFactor, VecN};

/// The terms of the dynamics `M q̈ + C q̇ + g + b∘q̇ = τ + τ_ext` at one state: what (O1) and
/// (O2) read of the model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MomentumTerms<const N: usize> {
    /// M(q), armature included.
    pub mass_matrix: MatN<N>,
    /// The Christoffel-consistent C(q, q̇) (so that `Ṁ = C + Cᵀ`, which (O1) relies on).
    pub coriolis: MatN<N>,
    /// g(q).
    pub gravity: VecN<N>,
    /// Viscous damping coefficients b.
    pub damping: VecN<N>,
}

/// A model the momentum observer can run on; see the module docs.
pub trait MomentumModel<const N: usize> {
    /// M, C, g and b at (q, q̇).
    fn momentum_terms(&self, q: &VecN<N>, qd: &VecN<N>) -> MomentumTerms<N>;
}

impl<const N: usize> MomentumModel<N> for PlanarChain<N> {
    #[inline]
    fn momentum_terms(&self, q: &VecN<N>, qd: &VecN<N>) -> MomentumTerms<N> {
        let d = self.dynamics(q, qd);
        MomentumTerms {
            mass_matrix: d.mass_matrix,
            coriolis: d.coriolis,
            gravity: d.gravity,
            damping: d.damping,
        }
    }
}

impl<const N: usize> MomentumModel<N> for SpatialChain<N> {
    #[inline]
    fn momentum_terms(&self, q: &VecN<N>, qd: &VecN<N>) -> MomentumTerms<N> {
        let d = self.dynamics(q, qd);
        MomentumTerms {
            mass_matrix: d.mass_matrix,
            coriolis: d.coriolis,
            gravity: d.gravity,
            damping: d.damping,
        }
    }
}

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
pub struct MomentumObserver<const N: usize, A = PlanarChain<N>> {
    chain: A,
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

impl<const N: usize, A: MomentumModel<N>> MomentumObserver<N, A> {
    /// Starts the observer at the measured state `(q0, q̇0)` with r(0) = 0: the arm is assumed
    /// free at t = 0, or r rises to the external torque with the time constants `1/K_O,i`.
    ///
    /// `gains`: K_O in 1/s, a number (every joint) or `[f64; N]`; each finite and > 0.
    ///
    /// # Errors
    /// [`ControlError::Config`] (field `observer.gains`) for a non-finite or non-positive gain,
    /// [`ControlError::NonFinite`] for a non-finite initial state.
    pub fn new(
        chain: A,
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
        let d = chain.momentum_terms(q0, qd0);
        let p0 = d.mass_matrix * qd0;
        let beta0 = d.coriolis.transpose() * qd0 - d.gravity - d.damping.component_mul(qd0);
        Ok(Self {
            chain,
            gains: VecN::from(k),
            p0,
            integral: VecN::zeros(),
            beta_prev: beta0,
            r: VecN::zeros(),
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
        let d = self.chain.momentum_terms(q, qd);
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

    /// The bandwidths K_O, 1/s.
    pub fn gains(&self) -> VecN<N> {
        self.gains
    }

    /// The analytic model the observer uses.
    pub fn chain(&self) -> &A {
        &self.chain
    }
}

impl<const N: usize> MomentumObserver<N, PlanarChain<N>> {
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
        super::task::tip_force_equivalent(&self.chain, q, &self.r)
    }
}

impl<const N: usize> MomentumObserver<N, SpatialChain<N>> {
    /// The tip wrench ON the robot that explains r, `ŵ = J#ᵀ r = (J M⁻¹ Jᵀ)⁻¹ J M⁻¹ r` with
    /// the tip's 6 × N Jacobian (world-aligned, linear rows first) at `q`: `[force (N); moment
    /// about the tip site (N m)]`, world frame. Exact (in the limit r = τ_ext) when the only
    /// external load is a wrench at the tip, `J#ᵀ Jᵀ w = w`; needs N ≥ 6 and J of full rank.
    ///
    /// # Errors
    /// [`ControlError::NotPositiveDefinite`] when M or `J M⁻¹ Jᵀ` cannot be factorised (a
    /// kinematic singularity, or fewer than 6 joints), [`ControlError::NonFinite`] for a
    /// non-finite q.
    pub fn tip_wrench_estimate(&self, q: &VecN<N>) -> Result<Vector6<f64>, ControlError> {
        check_finite("input q", q, q)?;
        let j = self.chain.tip_jacobian(q);
        let m = SpdFactor::new(&self.chain.mass_matrix(q)).ok_or(
            ControlError::NotPositiveDefinite {
                what: "M (observer tip wrench)",
                q: q.as_slice().to_vec(),
            },
        )?;
        let minv_jt: SMatrix<f64, N, 6> = m.solve(&j.transpose());
        let lambda_inv = j * minv_jt;
        let f = SpdFactor::new(&lambda_inv).ok_or(ControlError::NotPositiveDefinite {
            what: "J M⁻¹ Jᵀ (observer tip wrench)",
            q: q.as_slice().to_vec(),
        })?;
        Ok(f.solve(&(minv_jt.transpose() * self.r)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_util::{irregular4, table1};
    use crate::model::{ChainParams, State, rk4_step};

    /// The control period of the harness, s.
    const DT: f64 = 1e-3;
    /// The Section IV start (tip at [0.4, 2], link 3 along +x).
    const Q0_TABLE1: [f64; 3] = [1.022148, 1.609267, -2.631415];
    /// The paper's Section IV force, N (ON the robot at the tip).
    const F: [f64; 2] = [20.0, 10.0];

    /// The torque profile: gravity compensation with the plant's g, a PD hold of the start
    /// posture (so the tip force does not run the arm away) and, if `moving`, a sinusoid per
    /// joint that keeps the arm swinging by ~0.1 rad. Computed at the tick, held over the period.
    ///
    /// The hold is scaled to the chain: per joint kp = ω² M_ii(q_hold), kd = 2 ω M_ii with
    /// ω = 10 rad/s (critically damped per joint, settles in ~1 s; kd dt / M_ii = 0.02 keeps
    /// the sampled PD far from its stability limit of 2).
    fn torque<const N: usize>(
        plant: &PlanarChain<N>,
        s: &State<N>,
        q_hold: &VecN<N>,
        t: f64,
        moving: bool,
    ) -> VecN<N> {
        let omega = 10.0;
        let m = plant.mass_matrix(q_hold);
        VecN::<N>::from_fn(|i, _| {
            let (kp, kd) = (omega * omega * m[(i, i)], 2.0 * omega * m[(i, i)]);
            let k = i as f64 + 1.0;
            let wiggle = if moving {
                0.1 * kp * (2.0 * k * t).sin()
            } else {
                0.0
            };
            kp * (q_hold[i] - s.q[i]) - kd * s.qd[i] + wiggle
        }) + plant.gravity_torque(&s.q)
    }

    struct Trace<const N: usize> {
        /// (t, r, true τ_ext = Jᵀ(q) f, f̂) after every update.
        rows: Vec<(f64, VecN<N>, VecN<N>, Vector2<f64>)>,
        /// The final state.
        last: State<N>,
    }

    impl<const N: usize> Trace<N> {
        /// Largest |r − τ_ext|∞ relative to the largest |τ_ext|∞, and largest |f̂ − f| over
        /// t >= `from`.
        fn errors_after(&self, from: f64, f: &Vector2<f64>) -> (f64, f64) {
            let scale = self.rows.iter().fold(0.0f64, |a, r| a.max(r.2.amax()));
            let mut e_tau = 0.0f64;
            let mut e_f = 0.0f64;
            for (t, r, ext, fh) in &self.rows {
                if *t >= from {
                    e_tau = e_tau.max((r - ext).amax() / scale);
                    e_f = e_f.max((fh - f).norm());
                }
            }
            (e_tau, e_f)
        }
    }

    /// Simulates `plant` (analytic RK4, the torque and tip force held over each 1 ms period)
    /// with the observer on `model`, starting at rest at `q0` with r(0) = 0; the force acts from
    /// t = 0 (a step).
    fn run<const N: usize>(
        plant: &PlanarChain<N>,
        model: PlanarChain<N>,
        gains: impl Into<ObserverGains<N>>,
        q0: VecN<N>,
        f: Vector2<f64>,
        seconds: f64,
        moving: bool,
    ) -> Trace<N> {
        let mut s = State {
            q: q0,
            qd: VecN::zeros(),
        };
        let mut obs = MomentumObserver::new(model, gains, &s.q, &s.qd).expect("valid observer");
        let steps = (seconds / DT).round() as usize;
        let mut rows = Vec::with_capacity(steps);
        for k in 0..steps {
            let tau = torque(plant, &s, &q0, k as f64 * DT, moving);
            s = rk4_step(plant, &s, DT, &tau, &f).expect("M is SPD");
            let r = obs.update(&s.q, &s.qd, &tau, DT).expect("finite");
            let ext = plant.jacobian(&s.q).transpose() * f;
            let fh = obs
                .tip_force_estimate(&s.q)
                .expect("away from singularities");
            rows.push(((k + 1) as f64 * DT, r, ext, fh));
        }
        Trace { rows, last: s }
    }

    #[test]
    fn converges_to_the_tip_force_on_the_exact_model() {
        let k = 50.0;
        let f = Vector2::from(F);
        let q0 = VecN::<3>::from(Q0_TABLE1);
        let settle = 5.0 / k;
        for moving in [false, true] {
            let trace = run(&table1(), table1(), k, q0, f, 3.0, moving);
            let (e_tau, e_f) = trace.errors_after(settle, &f);
            let (late_tau, late_f) = trace.errors_after(2.5, &f);
            println!(
                "Table I, K_O = {k}/s, {}: after 5/K_O = {settle} s max |r − Jᵀf|/max|Jᵀf| = \
                 {e_tau:.2e}, max |f̂ − f| = {e_f:.3e} N; after 2.5 s {late_tau:.2e}, {late_f:.3e} N",
                if moving { "swinging arm" } else { "held arm" }
            );
            // After 5 time constants the step response is within e⁻⁵ ≈ 0.7 % (backward Euler at
            // K dt = 0.05: (1 + K dt)^−100 = 0.76 %); a swinging arm adds the lag of a
            // first-order filter, |d(Jᵀf)/dt| / K_O (printed). 1 % / 2 % bound both.
            let bound = if moving { 2e-2 } else { 1e-2 };
            assert!(e_tau < bound, "moving = {moving}: {e_tau}");
            // |f| = 22.4 N; the same bounds in force terms (J#ᵀ has gain ~1/|J| ~ 0.4 /m).
            assert!(e_f < bound * 22.4 * 2.0, "moving = {moving}: {e_f}");
            if !moving {
                // Once the hold has settled (~1e-8 rad/s at 2.5 s), r equals Jᵀf to the
                // discretisation error of (O2) and the residual motion.
                assert!(late_tau < 1e-6, "{late_tau}");
                assert!(late_f < 1e-5, "{late_f}");
            }
        }
    }

    #[test]
    fn converges_on_a_four_link_chain_with_damping_and_armature() {
        // four_link has damping b, armature and off-axis COMs: every term of β = Cᵀq̇ − g − b∘q̇.
        let k = [40.0, 50.0, 60.0, 80.0];
        let f = Vector2::from(F);
        let q0 = VecN::<4>::from([0.3, 0.8, -0.6, 0.9]);
        let trace = run(&irregular4(), irregular4(), k, q0, f, 3.0, true);
        let (e_tau, e_f) = trace.errors_after(5.0 / 40.0, &f);
        println!(
            "four-link, K_O = {k:?}/s, swinging arm: after 5/min K_O max |r − Jᵀf|/max|Jᵀf| = \
             {e_tau:.2e}, max |f̂ − f| = {e_f:.3e} N"
        );
        // As above: the first-order lag of a swinging arm, e⁻⁵ transient; 2 % has margin.
        assert!(e_tau < 2e-2, "{e_tau}");
    }

    #[test]
    fn residual_stays_near_zero_without_external_force() {
        // A swinging arm with no external force: r measures only the discretisation error of
        // (O2). A sign error in Cᵀq̇ (or C in place of Cᵀ) shows here as an O(|C q̇|) residual.
        let q0 = VecN::<3>::from(Q0_TABLE1);
        let trace = run(&table1(), table1(), 50.0, q0, Vector2::zeros(), 3.0, true);
        let worst = trace.rows.iter().fold(0.0f64, |a, r| a.max(r.1.amax()));
        println!("no external force, swinging arm: max |r| = {worst:.3e} N m");
        // Trapezoidal β over a 1 ms period: O(dt² |β̈|) per step, filtered by K_O; measured
        // 1.8e-5 N m, against 2.3 N m with C in place of Cᵀ. 1e-2 N m separates the two.
        assert!(worst < 1e-2, "{worst}");
    }

    #[test]
    fn step_response_is_first_order_with_bandwidth_k() {
        let k = 20.0;
        let f = Vector2::from(F);
        let q0 = VecN::<3>::from(Q0_TABLE1);
        let trace = run(&table1(), table1(), k, q0, f, 0.3, false);
        // At t = 1/K_O the continuous response is 1 − e⁻¹ = 63.2 %; backward Euler at K dt = 0.02
        // gives 1 − (1 + K dt)^−50 = 62.8 %.
        let (_, r, ext, _) = trace.rows[(1.0 / k / DT).round() as usize - 1];
        let ratio = r.dot(&ext) / ext.norm_squared();
        let discrete = 1.0 - (1.0 + k * DT).powi(-50);
        println!(
            "step response at t = 1/K_O: r/τ_ext = {ratio:.4} (discrete {discrete:.4}, continuous 0.6321)"
        );
        // The held arm moves by ~1e-3 rad under the step, so τ_ext changes by ~0.1 %: 5e-3.
        assert!((ratio - discrete).abs() < 5e-3, "{ratio}");
    }

    #[test]
    fn a_wrong_model_shows_as_a_bias() {
        // Plant: Table I. Observer model: every mass × 1.2 (COMs and inertias as Table I).
        let mut wrong = ChainParams::table1();
        for l in &mut wrong.links {
            l.mass *= 1.2;
        }
        let wrong = PlanarChain::<3>::new(&wrong).expect("valid");
        let plant = table1();
        let f = Vector2::from(F);
        let q0 = VecN::<3>::from(Q0_TABLE1);
        let k = 50.0;
        for moving in [false, true] {
            let trace = run(&plant, wrong.clone(), k, q0, f, 3.0, moving);
            let (e_tau, e_f) = trace.errors_after(1.0, &f);
            let (_, r, ext, fh) = trace.rows[trace.rows.len() - 1];
            println!(
                "masses × 1.2 in the observer, {}: after 1 s max |r − Jᵀf|/max|Jᵀf| = {e_tau:.3}, \
                 max |f̂ − f| = {e_f:.2} N; at 3 s r − Jᵀf = {:?} N m, f̂ = {:?} N (true {:?})",
                if moving { "swinging arm" } else { "held arm" },
                (r - ext).as_slice(),
                fh.as_slice(),
                f.as_slice()
            );
            if !moving {
                // At rest ṗ = 0, so r → τ_ext + g_model − g_plant = Jᵀf + 0.2 g_plant(q): the
                // model expects 20 % more weight and explains the missing load as a lift.
                let predicted = plant.gravity_torque(&trace.last.q) * 0.2;
                let fh_pred = {
                    let obs =
                        MomentumObserver::new(wrong.clone(), k, &trace.last.q, &VecN::zeros())
                            .expect("valid");
                    let mut o = obs;
                    o.r = predicted;
                    o.tip_force_estimate(&trace.last.q).expect("regular")
                };
                println!(
                    "  predicted bias 0.2 g_plant(q) = {:?} N m, J#ᵀ of it (wrong model's M) = \
                     {:?} N; measured f̂ − f = {:?} N",
                    predicted.as_slice(),
                    fh_pred.as_slice(),
                    (fh - f).as_slice()
                );
                // The arm is at rest after 3 s (PD hold, ~1e-6 rad/s): the remaining difference is
                // the observer's discretisation, far below 1e-4 of the bias.
                assert!(
                    (r - ext - predicted).amax() < 1e-4 * predicted.amax(),
                    "{} vs {predicted}",
                    r - ext
                );
            }
            // The bias is the point: a 20 % mass error is not small against a 22 N force.
            assert!(
                e_f > 1.0,
                "a 20 % mass error must show in the estimate: {e_f}"
            );
        }
    }

    #[test]
    fn large_gains_stay_stable() {
        // K dt = 10: an explicit update would diverge (|1 − K dt| > 1); backward Euler is a
        // well-damped filter with r_k = (r_{k−1} + K dt τ_ext)/(1 + K dt).
        let f = Vector2::from(F);
        let q0 = VecN::<3>::from(Q0_TABLE1);
        let trace = run(&table1(), table1(), 1e4, q0, f, 0.5, true);
        let (e_tau, _) = trace.errors_after(0.01, &f);
        println!(
            "K_O = 1e4/s (K dt = 10), swinging arm: max |r − Jᵀf|/max|Jᵀf| after 10 ms = {e_tau:.2e}"
        );
        // Nearly no lag (1/K_O + dt ≈ 1.1 ms): the error is the discretisation of (O2), ~1e-4.
        assert!(e_tau < 1e-3, "{e_tau}");
    }

    #[test]
    fn invalid_gains_and_inputs_are_rejected() {
        let q0 = VecN::<3>::from(Q0_TABLE1);
        let z = VecN::<3>::zeros();
        for bad in [0.0, -5.0, f64::NAN, f64::INFINITY] {
            let e =
                MomentumObserver::new(table1(), [50.0, bad, 50.0], &q0, &z).expect_err("bad gain");
            assert!(
                e.to_string().starts_with(&format!(
                    "observer.gains: gain 2 of 3 is {bad}: expected a finite observer bandwidth > 0"
                )),
                "{e}"
            );
        }
        let e = MomentumObserver::new(table1(), -1.0, &q0, &z).expect_err("scalar");
        assert!(matches!(e, ControlError::Config { .. }), "{e:?}");
        let mut obs = MomentumObserver::new(table1(), 50.0, &q0, &z).expect("valid");
        for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
            let e = obs.update(&q0, &z, &z, dt).expect_err("bad dt");
            assert!(matches!(e, ControlError::InvalidPeriod { .. }), "{e:?}");
        }
        let nan = VecN::<3>::from([0.0, f64::NAN, 0.0]);
        let e = obs.update(&q0, &nan, &z, DT).expect_err("NaN q̇");
        assert!(e.to_string().starts_with("non-finite input q̇"), "{e}");
        let e = obs.update(&q0, &z, &nan, DT).expect_err("NaN τ");
        assert!(
            e.to_string().starts_with("non-finite applied torque τ"),
            "{e}"
        );
        // Nothing advanced on error.
        assert_eq!(obs.tau_ext_estimate(), VecN::<3>::zeros());
        let e = MomentumObserver::new(table1(), 50.0, &nan, &z).expect_err("NaN q0");
        assert!(matches!(e, ControlError::NonFinite { .. }), "{e:?}");
    }

    #[test]
    fn conventions_of_the_estimates() {
        let q0 = VecN::<3>::from(Q0_TABLE1);
        let f = Vector2::from(F);
        let (obs, s) = {
            let mut s = State {
                q: q0,
                qd: VecN::zeros(),
            };
            let plant = table1();
            let mut obs = MomentumObserver::new(table1(), 200.0, &s.q, &s.qd).expect("valid");
            for k in 0..2500 {
                let tau = torque(&plant, &s, &q0, k as f64 * DT, false);
                s = rk4_step(&plant, &s, DT, &tau, &f).expect("SPD");
                obs.update(&s.q, &s.qd, &tau, DT).expect("finite");
            }
            (obs, s)
        };
        // τe (the paper's load torque) is −τ_ext; for a tip force τe = −Jᵀ f.
        assert_eq!(obs.tau_e_estimate(), -obs.tau_ext_estimate());
        let jt_f = table1().jacobian(&s.q).transpose() * f;
        assert!((obs.tau_ext_estimate() - jt_f).amax() < 1e-6 * jt_f.amax());
        // The tip force estimate is J#ᵀ r = f (force ON the robot, world frame).
        let fh = obs.tip_force_estimate(&s.q).expect("regular");
        assert!((fh - f).norm() < 1e-5, "{fh}");
        assert_eq!(obs.gains(), VecN::<3>::from([200.0; 3]));
    }
}
