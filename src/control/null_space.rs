//! The joint-space decomposition (3)–(6) and the null-space quantities of (24)–(27), for a
//! task of any dimension `M` (default 2).
//!
//! The basis is the smooth choice of docs/equations.md generalised to a column selection: with
//! the M columns of J chosen for Jm ([`JmColumns`]) and the other R = N − M forming Jr,
//! `L = [−Jm⁻¹ Jr; I]` in that column order, with its rows permuted back to joint order
//! (N × R), satisfies `J L = 0` and always has full column rank thanks to its identity block,
//! but it degenerates where `det Jm → 0` (for a planar N = 3 arm with the first two columns:
//! the tip on the line through the base and joint 2), even if J itself has full rank. On the
//! planar arms the selection is the paper's, the first M columns; on 7-DOF arms with a
//! spherical shoulder the first three columns are singular at every state for a position task,
//! so the controller picks the best-conditioned selection at the initial state
//! ([`JmColumns::best_conditioned`]) and keeps it for the run, so that L stays continuous.

use nalgebra::{Matrix2, SMatrix, SVector};

use super::linalg::{det_and_inverse, from2, symmetric_eigen, to2};
use super::task::to_vec;
use super::{ControlError, JmLabel, Singularity, SingularityPolicy, check_task_dimensions};
use crate::model::{ArmTerms, Dynamics, MatN, SpdFactor, VecN};

/// Which M of the N columns of J form Jm in `L = [−Jm⁻¹ Jr; I]`: an ordering of the joints
/// whose first M entries are Jm's columns (in that order, which fixes the sign of det Jm) and
/// whose other R entries, ascending, are Jr's. Column indices are 0-based (column k belongs to
/// joint k + 1); messages print the joint numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JmColumns<const N: usize, const M: usize> {
    order: [usize; N],
}

impl<const N: usize, const M: usize> JmColumns<N, M> {
    /// The paper's choice: Jm = the first M columns.
    pub fn leading() -> Self {
        Self {
            order: std::array::from_fn(|i| i),
        }
    }

    /// Jm = the given columns (0-based, distinct, each < N), in that order.
    ///
    /// # Errors
    /// [`ControlError::Config`] (field `jm_columns`) for a repeated or out-of-range column.
    pub fn new(columns: [usize; M]) -> Result<Self, ControlError> {
        let err = |message: String| ControlError::Config {
            field: "jm_columns".to_owned(),
            message,
        };
        if M > N {
            return Err(err(format!("{M} columns for Jm but J has only {N}")));
        }
        for (i, &c) in columns.iter().enumerate() {
            if c >= N {
                return Err(err(format!(
                    "column {c} (0-based) is out of range: J has columns 0..={} for a {N}-joint arm",
                    N - 1
                )));
            }
            if columns[..i].contains(&c) {
                return Err(err(format!(
                    "column {c} (0-based) is named twice: Jm needs {M} distinct columns"
                )));
            }
        }
        let mut order = [0; N];
        order[..M].copy_from_slice(&columns);
        let mut k = M;
        for c in 0..N {
            if !columns.contains(&c) {
                order[k] = c;
                k += 1;
            }
        }
        Ok(Self { order })
    }

    /// Jm's columns (0-based), in order.
    pub fn columns(&self) -> [usize; M] {
        std::array::from_fn(|i| self.order[i])
    }

    /// Whether this is the paper's choice, the first M columns.
    pub fn is_leading(&self) -> bool {
        self.order.iter().enumerate().all(|(i, &c)| i == c)
    }

    /// The columns for messages.
    pub fn label(&self) -> JmLabel {
        JmLabel::new(&self.order[..M])
    }

    /// The best-conditioned selection at J: over all C(N, M) sets of M columns (ascending),
    /// the one whose Jm has the smallest condition number `σmax / σmin` (the first one on a
    /// tie), with that condition number and its det Jm. Evaluated once, at the initial state,
    /// and kept for the run: switching columns during a run would make L jump.
    pub fn best_conditioned(j: &SMatrix<f64, M, N>) -> (Self, f64, f64) {
        let leading = Self::leading();
        let jm = leading.jm(j);
        let mut best = (leading, jm_condition(&jm), jm_det(&jm));
        let mut cols: [usize; M] = std::array::from_fn(|i| i);
        loop {
            if let Ok(sel) = Self::new(cols) {
                let jm = sel.jm(j);
                let cond = jm_condition(&jm);
                if cond < best.1 {
                    best = (sel, cond, jm_det(&jm));
                }
            }
            // Next combination in lexicographic order.
            let Some(i) = (0..M).rev().find(|&i| cols[i] < N - M + i) else {
                break;
            };
            cols[i] += 1;
            for k in i + 1..M {
                cols[k] = cols[k - 1] + 1;
            }
        }
        best
    }

    /// Jm: the chosen columns of `j`.
    #[inline]
    pub fn jm(&self, j: &SMatrix<f64, M, N>) -> SMatrix<f64, M, M> {
        SMatrix::from_fn(|r, c| j[(r, self.order[c])])
    }

    /// The R columns of `j` that form Jr.
    #[inline]
    fn jr<const R: usize>(&self, j: &SMatrix<f64, M, N>) -> SMatrix<f64, M, R> {
        SMatrix::from_fn(|r, c| j[(r, self.order[M + c])])
    }
}

/// det Jm (closed form for M = 2, LU otherwise).
#[inline]
fn jm_det<const M: usize>(jm: &SMatrix<f64, M, M>) -> f64 {
    if M == 2 {
        jm[(0, 0)] * jm[(1, 1)] - jm[(0, 1)] * jm[(1, 0)]
    } else {
        det_and_inverse(jm).0
    }
}

/// σmax / σmin of Jm (∞ when singular).
fn jm_condition<const M: usize>(jm: &SMatrix<f64, M, M>) -> f64 {
    let (values, _) = symmetric_eigen(&(jm.transpose() * jm));
    let (max, min) = (values.max(), values.min());
    if max > 0.0 && min > 0.0 && max.is_finite() {
        (max / min).sqrt()
    } else {
        f64::INFINITY
    }
}

/// The null-space quantities at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NullSpace<const N: usize, const R: usize> {
    /// L = [−Jm⁻¹ Jr; I] of (3), rows in joint order, N × R, `J L = 0`.
    pub l: SMatrix<f64, N, R>,
    /// L̇ = [Jm⁻¹ J̇m Jm⁻¹ Jr − Jm⁻¹ J̇r; 0] (rows as in L).
    pub l_dot: SMatrix<f64, N, R>,
    /// Mv = Lᵀ M L of (25), R × R, kg m² (for N = 3).
    pub mv: SMatrix<f64, R, R>,
    /// Ṁv = L̇ᵀ M L + Lᵀ Ṁ L + Lᵀ M L̇ with Ṁ = C + Cᵀ.
    pub mv_dot: SMatrix<f64, R, R>,
    /// L# = Mv⁻¹ Lᵀ M of (4), R × N, the inertia-weighted inverse of L.
    pub l_sharp: SMatrix<f64, R, N>,
    /// L̇# = −Mv⁻¹ Ṁv L# + Mv⁻¹ (L̇ᵀ M + Lᵀ Ṁ) of (6).
    pub l_sharp_dot: SMatrix<f64, R, N>,
    /// Mv L̇# (the product (25) needs, without the round trip through Mv⁻¹).
    pub mv_l_sharp_dot: SMatrix<f64, R, N>,
    /// Cv = (Lᵀ C − Mv L̇#) L of (25); `Ṁv − 2 Cv` is skew-symmetric.
    pub cv: SMatrix<f64, R, R>,
    /// ϑ = L# q̇ of (4), the null-space velocity.
    pub theta: SVector<f64, R>,
    /// N = I − J# J of (2); with exact inverses `N = L L#`.
    pub projector: MatN<N>,
    /// det Jm (m² for the planar tip, m^M for a position task).
    pub det_jm: f64,
}

/// `(Jm⁻¹, d/dt Jm⁻¹)`, or the damped pair `(P⁻¹ Jmᵀ, d/dt (P⁻¹ Jmᵀ))`, `P = Jmᵀ Jm + λ² I`
/// (2 × 2 closed form).
fn jm_inverse_and_rate_2x2(
    jm: &Matrix2<f64>,
    jm_dot: &Matrix2<f64>,
    det: f64,
    lambda_squared: f64,
) -> Option<(Matrix2<f64>, Matrix2<f64>)> {
    if lambda_squared == 0.0 {
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let inv = Matrix2::new(jm[(1, 1)], -jm[(0, 1)], -jm[(1, 0)], jm[(0, 0)]) / det;
        // d(A⁻¹) = −A⁻¹ Ȧ A⁻¹.
        Some((inv, -inv * jm_dot * inv))
    } else {
        let p = jm.transpose() * jm + Matrix2::identity() * lambda_squared;
        let det_p = p[(0, 0)] * p[(1, 1)] - p[(0, 1)] * p[(1, 0)];
        if !(det_p > 0.0 && det_p.is_finite()) {
            return None;
        }
        let p_inv = Matrix2::new(p[(1, 1)], -p[(0, 1)], -p[(1, 0)], p[(0, 0)]) / det_p;
        let pinv = p_inv * jm.transpose();
        let p_dot = jm_dot.transpose() * jm + jm.transpose() * jm_dot;
        // d(P⁻¹ Jmᵀ) = −P⁻¹ Ṗ P⁻¹ Jmᵀ + P⁻¹ J̇mᵀ: the exact rate, so L̇ stays the derivative of L.
        Some((pinv, p_inv * (jm_dot.transpose() - p_dot * pinv)))
    }
}

/// [`jm_inverse_and_rate_2x2`] for any M (LU for the exact inverse, Cholesky for P).
fn jm_inverse_and_rate<const M: usize>(
    jm: &SMatrix<f64, M, M>,
    jm_dot: &SMatrix<f64, M, M>,
    det: f64,
    lambda_squared: f64,
) -> Option<(SMatrix<f64, M, M>, SMatrix<f64, M, M>)> {
    if M == 2 {
        let (a, b) = jm_inverse_and_rate_2x2(&to2(jm), &to2(jm_dot), det, lambda_squared)?;
        return Some((from2(&a), from2(&b)));
    }
    if lambda_squared == 0.0 {
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let inv = det_and_inverse(jm).1?;
        Some((inv, -inv * jm_dot * inv))
    } else {
        let p = jm.transpose() * jm + SMatrix::<f64, M, M>::identity() * lambda_squared;
        let p_inv = SpdFactor::new(&p)?.solve(&SMatrix::<f64, M, M>::identity());
        let pinv = p_inv * jm.transpose();
        let p_dot = jm_dot.transpose() * jm + jm.transpose() * jm_dot;
        Some((pinv, p_inv * (jm_dot.transpose() - p_dot * pinv)))
    }
}

impl<const N: usize, const R: usize> NullSpace<N, R> {
    /// Evaluates L, L̇, Mv, Ṁv, L#, L̇#, Cv, ϑ and N from `d = chain.dynamics(q, q̇)` of the
    /// planar chain and the dynamically consistent inverse J# (from [`super::TaskSpace`]), with
    /// the paper's Jm (the first two columns); see [`NullSpace::from_terms`].
    pub fn new(
        d: &Dynamics<N>,
        q: &VecN<N>,
        qd: &VecN<N>,
        j_sharp: &SMatrix<f64, N, 2>,
        policy: &SingularityPolicy,
    ) -> Result<Self, ControlError> {
        Self::from_parts(
            &d.kin.jacobian,
            &d.kin.jacobian_dot,
            &d.mass_matrix,
            &d.coriolis,
            q,
            qd,
            j_sharp,
            policy,
            &JmColumns::leading(),
        )
    }

    /// Evaluates L, L̇, Mv, Ṁv, L#, L̇#, Cv, ϑ and N from the model's terms at (q, q̇), the
    /// dynamically consistent inverse J# (from [`super::TaskSpace`]) and the Jm columns.
    ///
    /// Under [`SingularityPolicy::Stop`] `|det Jm| < min_abs_det_jm` (or NaN) is
    /// [`ControlError::Singular`]; under `Damp` Jm⁻¹ is replaced by `(Jmᵀ Jm + λ² I)⁻¹ Jmᵀ` and
    /// L̇ is its exact derivative. `q` is only used in error messages.
    pub fn from_terms<const M: usize>(
        t: &ArmTerms<N, M>,
        q: &VecN<N>,
        qd: &VecN<N>,
        j_sharp: &SMatrix<f64, N, M>,
        policy: &SingularityPolicy,
        columns: &JmColumns<N, M>,
    ) -> Result<Self, ControlError> {
        Self::from_parts(
            &t.jacobian,
            &t.jacobian_dot,
            &t.mass_matrix,
            &t.coriolis,
            q,
            qd,
            j_sharp,
            policy,
            columns,
        )
    }

    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn from_parts<const M: usize>(
        j: &SMatrix<f64, M, N>,
        jd: &SMatrix<f64, M, N>,
        m: &MatN<N>,
        c: &MatN<N>,
        q: &VecN<N>,
        qd: &VecN<N>,
        j_sharp: &SMatrix<f64, N, M>,
        policy: &SingularityPolicy,
        columns: &JmColumns<N, M>,
    ) -> Result<Self, ControlError> {
        check_task_dimensions::<N, M, R>()?;
        let jm = columns.jm(j);
        let jm_dot = columns.jm(jd);
        let jr: SMatrix<f64, M, R> = columns.jr(j);
        let jr_dot: SMatrix<f64, M, R> = columns.jr(jd);
        let det_jm = jm_det(&jm);

        let min_abs_det = match *policy {
            SingularityPolicy::Stop { min_abs_det_jm, .. } => min_abs_det_jm,
            SingularityPolicy::Damp { .. } => 0.0,
        };
        let singular = || ControlError::Singular {
            what: if M == 2 && columns.is_leading() {
                Singularity::DetJm
            } else {
                Singularity::DetJmColumns {
                    columns: columns.label(),
                }
            },
            value: det_jm.abs(),
            limit: min_abs_det,
            q: to_vec(q),
        };
        let too_small = det_jm.is_nan() || det_jm.abs() < min_abs_det;
        if matches!(policy, SingularityPolicy::Stop { .. }) && too_small {
            return Err(singular());
        }
        let (jm_inv, jm_inv_dot) =
            jm_inverse_and_rate(&jm, &jm_dot, det_jm, policy.lambda_squared())
                .ok_or_else(singular)?;

        // [−Jm⁻¹ Jr; I] in the selection's column order, then each row k back to joint
        // order[k] (the identity permutation for the paper's choice).
        let top = -jm_inv * jr;
        let top_dot = -(jm_inv_dot * jr) - jm_inv * jr_dot;
        let mut l = SMatrix::<f64, N, R>::zeros();
        let mut l_dot = SMatrix::<f64, N, R>::zeros();
        for k in 0..M {
            let row = columns.order[k];
            l.set_row(row, &top.row(k));
            l_dot.set_row(row, &top_dot.row(k));
        }
        for k in 0..R {
            l[(columns.order[M + k], k)] = 1.0;
        }

        // Ṁ = C + Cᵀ holds for the Christoffel C of the analytic model.
        let m_dot = c + c.transpose();
        let lt = l.transpose();
        let lt_m = lt * m;
        let mv_raw = lt_m * l;
        let mv = (mv_raw + mv_raw.transpose()) * 0.5;
        let lt_m_ldot = lt_m * l_dot;
        let mv_dot = lt_m_ldot.transpose() + lt_m_ldot + lt * m_dot * l;
        let chol = SpdFactor::new(&mv).ok_or_else(|| ControlError::NotPositiveDefinite {
            what: "Mv = Lᵀ M L",
            q: to_vec(q),
        })?;
        let l_sharp = chol.solve(&lt_m);
        let mv_l_sharp_dot = l_dot.transpose() * m + lt * m_dot - mv_dot * l_sharp;
        let l_sharp_dot = chol.solve(&mv_l_sharp_dot);
        Ok(Self {
            l,
            l_dot,
            mv,
            mv_dot,
            l_sharp,
            l_sharp_dot,
            mv_l_sharp_dot,
            cv: lt * c * l - mv_l_sharp_dot * l,
            theta: l_sharp * qd,
            projector: MatN::<N>::identity() - j_sharp * j,
            det_jm,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::TaskSpace;
    use crate::control::test_util::{Rng, irregular4, max_abs, random_state, table1};
    use crate::model::PlanarChain;

    struct Worst {
        identity: f64,
        l_dot: f64,
        l_sharp_dot: f64,
        skew_v: f64,
    }

    fn eval<const N: usize, const R: usize>(
        chain: &PlanarChain<N>,
        q: &VecN<N>,
        qd: &VecN<N>,
        policy: &SingularityPolicy,
    ) -> Result<(TaskSpace<N>, NullSpace<N, R>), ControlError> {
        let d = chain.dynamics(q, qd);
        let t = TaskSpace::new(&d, q, qd, policy)?;
        let n = NullSpace::<N, R>::new(&d, q, qd, &t.j_sharp, policy)?;
        Ok((t, n))
    }

    fn check<const N: usize, const R: usize>(chain: &PlanarChain<N>, rng: &mut Rng) -> Worst {
        let policy = SingularityPolicy::default();
        let mut w = Worst {
            identity: 0.0,
            l_dot: 0.0,
            l_sharp_dot: 0.0,
            skew_v: 0.0,
        };
        let mut done = 0;
        while done < 40 {
            let (q, qd) = random_state::<N>(rng);
            let Ok((t, n)) = eval::<N, R>(chain, &q, &qd, &policy) else {
                continue;
            };
            // Well-conditioned states only: every identity loses digits ∝ cond and 1/|det Jm|.
            if t.condition > 1e3 || n.det_jm.abs() < 0.05 {
                continue;
            }
            done += 1;
            let j = chain.jacobian(&q);
            let js = t.j_sharp;
            let (l, ls, np) = (n.l, n.l_sharp, n.projector);
            let eye2 = Matrix2::<f64>::identity();
            let residuals = [
                max_abs(&(j * js - eye2)),
                max_abs(&(j * l)),
                max_abs(&(ls * l - SMatrix::<f64, R, R>::identity())),
                max_abs(&(ls * js)),
                max_abs(&(np - l * ls)),
                max_abs(&(js.transpose() * np.transpose())),
                max_abs(&(l.transpose() * j.transpose())),
                max_abs(&(l.transpose() * np.transpose() - l.transpose())),
                max_abs(
                    &(j.transpose() * js.transpose() + ls.transpose() * l.transpose()
                        - MatN::<N>::identity()),
                ),
            ];
            let worst_identity = residuals.iter().fold(0.0f64, |a, &b| a.max(b));
            // Products of O(1..100) matrices with cond ≤ 1e3 and |det Jm| ≥ 0.05: round-off
            // ~1e-16 · 1e3 · 100 = 1e-11; 1e-9 has margin.
            assert!(worst_identity < 1e-9, "identities {residuals:?} at q = {q}");
            w.identity = w.identity.max(worst_identity);

            // L̇ and L̇# against central differences along q̇ (both depend on q only).
            let h = 1e-6;
            let at = |q: &VecN<N>| {
                eval::<N, R>(chain, q, &VecN::zeros(), &policy)
                    .expect("neighbour is regular")
                    .1
            };
            let (plus, minus) = (at(&(q + qd * h)), at(&(q - qd * h)));
            let l_dot_fd = (plus.l - minus.l) / (2.0 * h);
            let ls_dot_fd = (plus.l_sharp - minus.l_sharp) / (2.0 * h);
            let mv_dot_fd = (plus.mv - minus.mv) / (2.0 * h);
            let e_l = max_abs(&(n.l_dot - l_dot_fd)) / max_abs(&n.l_dot).max(1.0);
            let e_ls = max_abs(&(n.l_sharp_dot - ls_dot_fd)) / max_abs(&n.l_sharp_dot).max(1.0);
            let e_mv = max_abs(&(n.mv_dot - mv_dot_fd)) / max_abs(&n.mv_dot).max(1.0);
            // h = 1e-6: truncation ~h² ≈ 1e-12, round-off ~1e-16·|X|/h ≈ 1e-10·|X| (|X| ≤ ~100
            // for Mv); 1e-6 relative has margin.
            assert!(
                e_l < 1e-6 && e_ls < 1e-6 && e_mv < 1e-6,
                "{e_l} {e_ls} {e_mv}"
            );
            w.l_dot = w.l_dot.max(e_l);
            w.l_sharp_dot = w.l_sharp_dot.max(e_ls);

            let s = mv_dot_fd - n.cv * 2.0;
            let skew = max_abs(&(s + s.transpose())) / max_abs(&mv_dot_fd).max(1.0);
            // Same finite-difference error as Ṁv above.
            assert!(skew < 1e-6, "Ṁv − 2Cv not skew: {skew}");
            w.skew_v = w.skew_v.max(skew);

            // Cv = Lᵀ C L + Lᵀ M L̇ follows from L̇# L = −L# L̇: an independent check of Cv.
            let d = chain.dynamics(&q, &qd);
            let cv_alt = l.transpose() * d.coriolis * l + l.transpose() * d.mass_matrix * n.l_dot;
            assert!(max_abs(&(n.cv - cv_alt)) < 1e-9 * max_abs(&n.cv).max(1.0));
            // ϑ reproduces the null part of q̇: q̇ = J# ẋ + L ϑ (5).
            let xd = j * qd;
            assert!((js * xd + l * n.theta - qd).amax() < 1e-10);
        }
        w
    }

    #[test]
    fn decoupling_identities_and_derivatives_table1() {
        let w = check::<3, 1>(&table1(), &mut Rng::new(0xfeed_0003));
        println!(
            "Table I: identities {:.1e}, L̇ {:.1e}, L̇# {:.1e}, Ṁv−2Cv {:.1e}",
            w.identity, w.l_dot, w.l_sharp_dot, w.skew_v
        );
    }

    #[test]
    fn decoupling_identities_and_derivatives_four_link() {
        let w = check::<4, 2>(&irregular4(), &mut Rng::new(0xfeed_0004));
        println!(
            "four-link: identities {:.1e}, L̇ {:.1e}, L̇# {:.1e}, Ṁv−2Cv {:.1e}",
            w.identity, w.l_dot, w.l_sharp_dot, w.skew_v
        );
    }

    #[test]
    fn small_det_jm_is_singular_under_stop() {
        // Table I with q1 = 0: det Jm = 0 iff the tip is on the x axis (the base–joint 2 line).
        // Bend link 2 up by a and bring link 3 back down to the axis; link 3's column of J
        // then has an x component, so J keeps full rank while Jm is singular.
        let chain = table1();
        let l2 = 1.3f64;
        let l3 = 0.7f64;
        // Put the tip back on the x axis (the base–p2 line for q1 = 0): l2 sin a + l3 sin b = 0.
        let a = 0.5f64;
        let b = -(l2 * a.sin() / l3).asin();
        let q = VecN::<3>::from([0.0, a, b - a]);
        let tip = chain.tip_position(&q);
        assert!(tip.y.abs() < 1e-12, "{tip}");
        let d = chain.dynamics(&q, &VecN::zeros());
        let policy = SingularityPolicy::default();
        let t = TaskSpace::new(&d, &q, &VecN::zeros(), &policy).expect("J has full rank");
        assert!(t.condition < 1e3, "J is fine: cond {}", t.condition);
        let err = NullSpace::<3, 1>::new(&d, &q, &VecN::zeros(), &t.j_sharp, &policy)
            .expect_err("det Jm = 0");
        let msg = err.to_string();
        assert!(
            matches!(
                err,
                ControlError::Singular {
                    what: Singularity::DetJm,
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(
            msg.contains("|det Jm| = ") && msg.contains("min_abs_det_jm = 1e-6"),
            "{msg}"
        );
        // Damped: finite, and L̇ is the exact derivative of the damped L.
        let damp = SingularityPolicy::Damp { lambda: 0.1 };
        let qd = VecN::<3>::from([0.3, -0.2, 0.5]);
        let (_, n) = eval::<3, 1>(&chain, &q, &qd, &damp).expect("damped");
        assert!(n.l.iter().chain(n.cv.iter()).all(|v| v.is_finite()));
        let h = 1e-6;
        let at = |q: &VecN<3>| {
            eval::<3, 1>(&chain, q, &VecN::zeros(), &damp)
                .expect("damped")
                .1
        };
        let fd = (at(&(q + qd * h)).l - at(&(q - qd * h)).l) / (2.0 * h);
        // Same finite-difference budget as the regular case.
        assert!(max_abs(&(n.l_dot - fd)) < 1e-6 * max_abs(&fd).max(1.0));
        // The price of damping: at det Jm = 0 itself, J L = (I − Jm Jm⁺) Jr keeps the part of Jr
        // along the lost direction, O(|Jr|): null-space torque leaks into the task.
        let jl = max_abs(&(d.kin.jacobian * n.l));
        assert!(jl.is_finite() && jl > 0.1, "J L = {jl}");
        // Away from it (σ² ≫ λ² = 0.01), J L is O(λ²/σ²) relative.
        let q_far = VecN::<3>::from([0.0, 1.2, -0.9]);
        let d_far = chain.dynamics(&q_far, &VecN::zeros());
        let (_, n_far) = eval::<3, 1>(&chain, &q_far, &VecN::zeros(), &damp).expect("damped");
        let jl_far = max_abs(&(d_far.kin.jacobian * n_far.l));
        assert!(
            jl_far < 0.02 * max_abs(&d_far.kin.jacobian),
            "J L = {jl_far}, det Jm = {}",
            n_far.det_jm
        );
    }
}
