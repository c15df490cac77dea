//! Task-space quantities of the tip from the analytic model, for the task dynamics (20)
//! `τx = Mx ẍ + µx + gx + J#ᵀ τe` (sign as in docs/equations.md) and the closed loop (23),
//! for a task of any dimension `M` (default 2, the planar tip; 3 for a spatial tip position).

use nalgebra::{Matrix2, SMatrix, SVector, Vector2};

use super::linalg::{from2, spd_condition, to2};
use super::{ControlError, Singularity, SingularityPolicy};
use crate::model::{ArmModel, ArmTerms, Dynamics, MatN, SpdFactor, VecN};

/// The task quantities at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskSpace<const N: usize, const M: usize = 2> {
    /// Λ⁻¹ = J M⁻¹ Jᵀ (M × M, symmetrised), 1/kg.
    pub lambda_inv: SMatrix<f64, M, M>,
    /// cond(Λ⁻¹): ratio of its eigenvalues (∞ if the smaller one is not > 0).
    pub condition: f64,
    /// Mx = Λ = (J M⁻¹ Jᵀ)⁻¹ of (20), kg; under the Damp policy (J M⁻¹ Jᵀ + λ² I)⁻¹.
    pub mx: SMatrix<f64, M, M>,
    /// J# = M⁻¹ Jᵀ Mx (N × M), the dynamically consistent inverse of (9).
    pub j_sharp: SMatrix<f64, N, M>,
    /// µx = J#ᵀ C q̇ − Mx J̇ q̇ of (20), N.
    pub mu_x: SVector<f64, M>,
    /// gx = J#ᵀ g of (20), N.
    pub g_x: SVector<f64, M>,
    /// Cx = (J#ᵀ C − Mx J̇) J# of (21), N s/m; `Ṁx − 2 Cx` is skew-symmetric (with the
    /// Christoffel C and exact inverses), which (29)–(31) use.
    pub c_x: SMatrix<f64, M, M>,
}

/// Condition number of a symmetric 2 × 2 matrix that should be positive definite: λmax / λmin,
/// or ∞ if λmin is not > 0 (or anything is NaN). λmin = det / λmax avoids the cancellation in
/// `mean − radius`.
pub fn condition_2x2(a: &Matrix2<f64>) -> f64 {
    let (p, b, c) = (a[(0, 0)], 0.5 * (a[(0, 1)] + a[(1, 0)]), a[(1, 1)]);
    let mean = 0.5 * (p + c);
    let h = 0.5 * (p - c);
    // Not `hypot`: libm's overflow-safe hypot costs ~20 ns, 5 % of a tick, and entries of
    // J M⁻¹ Jᵀ (1/kg) are nowhere near 1e154, where squaring would overflow.
    let radius = (h * h + b * b).sqrt();
    let max = mean + radius;
    // λmax / λmin with λmin = det / λmax, in one division.
    let det = p * c - b * b;
    if max > 0.0 && det > 0.0 {
        max * max / det
    } else {
        f64::INFINITY
    }
}

/// Condition number of a symmetric M × M matrix that should be positive definite: the closed
/// form [`condition_2x2`] for M = 2, the Jacobi eigenvalues otherwise.
#[inline]
pub fn condition_spd<const M: usize>(a: &SMatrix<f64, M, M>) -> f64 {
    if M == 2 {
        condition_2x2(&to2(a))
    } else {
        spd_condition(a)
    }
}

/// Inverse of a symmetric positive definite 2 × 2 matrix, `None` unless det > 0.
#[inline]
fn spd_inverse_2x2(a: &Matrix2<f64>) -> Option<Matrix2<f64>> {
    let b = 0.5 * (a[(0, 1)] + a[(1, 0)]);
    let det = a[(0, 0)] * a[(1, 1)] - b * b;
    if det > 0.0 && det.is_finite() {
        Some(Matrix2::new(a[(1, 1)], -b, -b, a[(0, 0)]) / det)
    } else {
        None
    }
}

/// Inverse of a symmetric positive definite M × M matrix (closed form for M = 2, Cholesky
/// otherwise, symmetrised), `None` unless it is positive definite with a finite inverse.
#[inline]
fn spd_inverse<const M: usize>(a: &SMatrix<f64, M, M>) -> Option<SMatrix<f64, M, M>> {
    if M == 2 {
        return spd_inverse_2x2(&to2(a)).map(|m| from2(&m));
    }
    let inv = SpdFactor::new(a)?.solve(&SMatrix::<f64, M, M>::identity());
    let inv = (inv + inv.transpose()) * 0.5;
    inv.iter().all(|v| v.is_finite()).then_some(inv)
}

#[inline]
pub(crate) fn to_vec<const N: usize>(q: &VecN<N>) -> Vec<f64> {
    q.iter().copied().collect()
}

impl<const N: usize> TaskSpace<N, 2> {
    /// Evaluates Λ⁻¹, its condition number, Mx, J#, µx, gx, Cx from `d = chain.dynamics(q, q̇)`
    /// of the planar chain; see [`TaskSpace::from_terms`].
    pub fn new(
        d: &Dynamics<N>,
        q: &VecN<N>,
        qd: &VecN<N>,
        policy: &SingularityPolicy,
    ) -> Result<Self, ControlError> {
        Self::from_parts(
            &d.kin.jacobian,
            &d.kin.jacobian_dot,
            &d.mass_matrix,
            &d.coriolis,
            &d.gravity,
            q,
            qd,
            policy,
        )
    }
}

impl<const N: usize, const M: usize> TaskSpace<N, M> {
    /// Evaluates Λ⁻¹, its condition number, Mx, J#, µx, gx, Cx from the model's terms at
    /// (q, q̇) ([`ArmModel::terms`]). M⁻¹ enters only through one Cholesky solve `M⁻¹ Jᵀ`.
    ///
    /// Under [`SingularityPolicy::Stop`] a condition number above `max_condition` is
    /// [`ControlError::Singular`]; under `Damp` Mx is the damped inverse. `q` is only used in
    /// error messages.
    pub fn from_terms(
        t: &ArmTerms<N, M>,
        q: &VecN<N>,
        qd: &VecN<N>,
        policy: &SingularityPolicy,
    ) -> Result<Self, ControlError> {
        Self::from_parts(
            &t.jacobian,
            &t.jacobian_dot,
            &t.mass_matrix,
            &t.coriolis,
            &t.gravity,
            q,
            qd,
            policy,
        )
    }

    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn from_parts(
        j: &SMatrix<f64, M, N>,
        jd: &SMatrix<f64, M, N>,
        mass: &MatN<N>,
        coriolis: &MatN<N>,
        gravity: &VecN<N>,
        q: &VecN<N>,
        qd: &VecN<N>,
        policy: &SingularityPolicy,
    ) -> Result<Self, ControlError> {
        let chol = SpdFactor::new(mass).ok_or_else(|| ControlError::NotPositiveDefinite {
            what: "M(q)",
            q: to_vec(q),
        })?;
        let minv_jt = chol.solve(&j.transpose());
        let li = j * minv_jt;
        let lambda_inv = (li + li.transpose()) * 0.5;
        let condition = condition_spd(&lambda_inv);
        let limit = match *policy {
            SingularityPolicy::Stop { max_condition, .. } => max_condition,
            SingularityPolicy::Damp { .. } => f64::INFINITY,
        };
        let singular = || ControlError::Singular {
            what: Singularity::Condition,
            value: condition,
            limit,
            q: to_vec(q),
        };
        let exceeded = condition.is_nan() || condition > limit;
        if exceeded && matches!(policy, SingularityPolicy::Stop { .. }) {
            return Err(singular());
        }
        let damped = lambda_inv + SMatrix::<f64, M, M>::identity() * policy.lambda_squared();
        let mx = spd_inverse(&damped).ok_or_else(singular)?;
        let j_sharp = minv_jt * mx;
        let jst = j_sharp.transpose();
        Ok(Self {
            lambda_inv,
            condition,
            mx,
            j_sharp,
            mu_x: jst * (coriolis * qd) - mx * (jd * qd),
            g_x: jst * gravity,
            c_x: (jst * coriolis - mx * jd) * j_sharp,
        })
    }

    /// N = I − J# J (2), the null-space projector; `Nᵀ` filters τn in (11).
    #[inline]
    pub fn null_projector(&self, jacobian: &SMatrix<f64, M, N>) -> MatN<N> {
        MatN::<N>::identity() - self.j_sharp * jacobian
    }
}

/// The tip force with the same task-space effect as the generalized force `tau_ext` (ON the
/// robot, N m): `J#ᵀ τ_ext` with the dynamically consistent `J# = M⁻¹ Jᵀ (J M⁻¹ Jᵀ)⁻¹` of
/// `chain` at `q` (N, world x-y). Exact for a pure tip force, `J#ᵀ Jᵀ f = f`; for pushes
/// elsewhere it is the paper's fe (with its sign convention, `fe = −J#ᵀ τ_ext`).
///
/// # Errors
/// [`ControlError::NotPositiveDefinite`] when M or `J M⁻¹ Jᵀ` cannot be factorised (a
/// kinematic singularity), [`ControlError::NonFinite`] for a non-finite input or result.
pub fn tip_force_equivalent<const N: usize>(
    chain: &crate::model::PlanarChain<N>,
    q: &VecN<N>,
    tau_ext: &VecN<N>,
) -> Result<Vector2<f64>, ControlError> {
    task_force_equivalent::<N, 2, _>(chain, q, tau_ext)
}

/// [`tip_force_equivalent`] for any [`ArmModel`]: the task force `J#ᵀ τ_ext` (M entries).
///
/// # Errors
/// As [`tip_force_equivalent`].
pub fn task_force_equivalent<const N: usize, const M: usize, A: ArmModel<N, M>>(
    model: &A,
    q: &VecN<N>,
    tau_ext: &VecN<N>,
) -> Result<SVector<f64, M>, ControlError> {
    let non_finite = |what| ControlError::NonFinite {
        what,
        q: q.as_slice().to_vec(),
    };
    if !q.iter().chain(tau_ext.iter()).all(|v| v.is_finite()) {
        return Err(non_finite("input q or τ_ext"));
    }
    let not_pd = |what| ControlError::NotPositiveDefinite {
        what,
        q: q.as_slice().to_vec(),
    };
    let m = model.mass_matrix(q);
    let j = model.task_jacobian(q);
    let chol_m = nalgebra::Cholesky::new(m).ok_or_else(|| not_pd("M(q)"))?;
    let minv_jt = chol_m.solve(&j.transpose());
    let lambda_inv: SMatrix<f64, M, M> = j * minv_jt;
    let chol_l = nalgebra::Cholesky::new(lambda_inv).ok_or_else(|| not_pd("J M⁻¹ Jᵀ"))?;
    // J#ᵀ τ = (J M⁻¹ Jᵀ)⁻¹ J M⁻¹ τ, and J M⁻¹ τ = (M⁻¹ Jᵀ)ᵀ τ since M is symmetric.
    let f = chol_l.solve(&(minv_jt.transpose() * tau_ext));
    if f.iter().all(|v| v.is_finite()) {
        Ok(f)
    } else {
        Err(non_finite("tip force J#ᵀ τ_ext"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_util::{Rng, irregular4, max_abs, random_state, table1};

    #[test]
    fn condition_number_of_2x2() {
        assert_eq!(condition_2x2(&Matrix2::new(4.0, 0.0, 0.0, 1.0)), 4.0);
        let (s, c) = 0.4f64.sin_cos();
        let v = Matrix2::new(c, -s, s, c);
        let a = v * Matrix2::new(1e-3, 0.0, 0.0, 10.0) * v.transpose();
        // Eigenvalue ratio 1e4 recovered to round-off of the rotation (~1e-16 · 1e4 relative).
        assert!((condition_2x2(&a) / 1e4 - 1.0).abs() < 1e-10);
        assert_eq!(
            condition_2x2(&Matrix2::new(1.0, 0.0, 0.0, 0.0)),
            f64::INFINITY
        );
        assert_eq!(
            condition_2x2(&Matrix2::new(1.0, 2.0, 2.0, 1.0)),
            f64::INFINITY
        );
        assert_eq!(
            condition_2x2(&Matrix2::from_element(f64::NAN)),
            f64::INFINITY
        );
    }

    fn check_task<const N: usize>(chain: &crate::model::PlanarChain<N>, rng: &mut Rng) -> f64 {
        let policy = SingularityPolicy::default();
        let mut worst_skew: f64 = 0.0;
        let mut done = 0;
        while done < 40 {
            let (q, qd) = random_state::<N>(rng);
            let d = chain.dynamics(&q, &qd);
            let Ok(t) = TaskSpace::new(&d, &q, &qd, &policy) else {
                continue;
            };
            if t.condition > 1e3 {
                // Near-singular states amplify round-off in every identity; skip them.
                continue;
            }
            done += 1;
            let m = d.mass_matrix;
            let minv = m.try_inverse().expect("M is SPD");
            let j = d.kin.jacobian;
            let mx_direct = (j * minv * j.transpose()).try_inverse().expect("full rank");
            let scale = max_abs(&mx_direct).max(1.0);
            // Two different inversions of matrices with cond ≤ 1e3: agree to ~1e-13·cond.
            assert!(max_abs(&(t.mx - mx_direct)) < 1e-9 * scale);
            // (20): µx + gx is what J#ᵀ (C q̇ + g) − Mx J̇ q̇ gives; check against the direct formula.
            let mu = t.j_sharp.transpose() * d.coriolis * qd - t.mx * d.kin.jacobian_dot * qd;
            assert!((t.mu_x - mu).amax() < 1e-9 * scale.max(t.mu_x.amax()));
            // Ṁx by central differences along q̇; Ṁx − 2Cx must be skew.
            let h = 1e-6;
            let mx_at = |q: &VecN<N>| {
                let d = chain.dynamics(q, &VecN::zeros());
                TaskSpace::new(&d, q, &VecN::zeros(), &policy)
                    .expect("neighbour is regular")
                    .mx
            };
            let mx_dot = (mx_at(&(q + qd * h)) - mx_at(&(q - qd * h))) / (2.0 * h);
            let s = mx_dot - t.c_x * 2.0;
            let skew = max_abs(&(s + s.transpose())) / max_abs(&mx_dot).max(1.0);
            worst_skew = worst_skew.max(skew);
            // Central differences of Mx (~scale, cond ≤ 1e3) at h = 1e-6: truncation h² ~ 1e-12,
            // round-off ~1e-16·cond/h ~ 1e-7 relative; 1e-5 leaves margin.
            assert!(skew < 1e-5, "Ṁx − 2Cx not skew: {skew:.3e} at q = {q}");
        }
        worst_skew
    }

    #[test]
    fn mx_dot_minus_2cx_is_skew_symmetric() {
        let mut rng = Rng::new(0x5eed_0001);
        let w3 = check_task(&table1(), &mut rng);
        let w4 = check_task(&irregular4(), &mut rng);
        println!("max |S + Sᵀ|/|Ṁx| with S = Ṁx − 2Cx: Table I {w3:.2e}, four-link {w4:.2e}");
    }

    #[test]
    fn a_non_christoffel_c_breaks_the_skew_property() {
        // C' = (C q̇) q̇ᵀ / |q̇|² gives the same C' q̇ = C q̇ (so the same dynamics) but is not the
        // Christoffel matrix: Ṁx − 2Cx' is then clearly not skew (docs/equations.md), which shows that
        // the test above can fail.
        let chain = table1();
        let policy = SingularityPolicy::default();
        let q = VecN::<3>::from([0.5, 1.1, -0.7]);
        let qd = VecN::<3>::from([0.8, -0.6, 1.3]);
        let mut d = chain.dynamics(&q, &qd);
        let cqd = d.coriolis * qd;
        d.coriolis = cqd * qd.transpose() / qd.norm_squared();
        let t = TaskSpace::new(&d, &q, &qd, &policy).expect("regular");
        let h = 1e-6;
        let mx_at = |q: &VecN<3>| {
            let d = chain.dynamics(q, &VecN::zeros());
            TaskSpace::new(&d, q, &VecN::zeros(), &policy)
                .expect("regular")
                .mx
        };
        let mx_dot = (mx_at(&(q + qd * h)) - mx_at(&(q - qd * h))) / (2.0 * h);
        let s = mx_dot - t.c_x * 2.0;
        let skew = max_abs(&(s + s.transpose())) / max_abs(&mx_dot);
        assert!(skew > 1e-3, "expected a clear violation, got {skew:.3e}");
    }

    #[test]
    fn stretched_arm_is_singular_under_stop_and_finite_under_damp() {
        let chain = table1();
        let q = VecN::<3>::zeros();
        let qd = VecN::<3>::zeros();
        let d = chain.dynamics(&q, &qd);
        let err =
            TaskSpace::new(&d, &q, &qd, &SingularityPolicy::default()).expect_err("stretched arm");
        assert!(matches!(
            err,
            ControlError::Singular {
                what: Singularity::Condition,
                ..
            }
        ));
        let t =
            TaskSpace::new(&d, &q, &qd, &SingularityPolicy::Damp { lambda: 0.05 }).expect("damped");
        assert_eq!(t.condition, f64::INFINITY);
        assert!(t.mx.iter().all(|v| v.is_finite()) && t.j_sharp.iter().all(|v| v.is_finite()));
    }
}
