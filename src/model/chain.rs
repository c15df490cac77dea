//! Kinematics and rigid-body dynamics of a planar serial chain of hinges, the controller's own
//! model of the arm. Dynamics (7), with `f` the 2-D world force applied ON the robot at the tip
//! and `b` the viscous joint damping:
//!
//! `M(q) q̈ + C(q, q̇) q̇ + g(q) + b∘q̇ = τ + Jᵀ f`.
//!
//! # Why `C = Σ_i m_i Jc_iᵀ J̇c_i` is the Christoffel matrix
//! Every link's angular velocity is `a_iᵀ q̇` with a constant `a_i`, so the rotational part
//! `Σ I_i a_i a_iᵀ` (and the armature) of `M` is constant and contributes no Christoffel symbols.
//! For one point mass, `M = m Jᵀ J`; write `J_k = ∂x/∂q_k` and `∂_i = ∂/∂q_i`. Then
//! `C_kj = ½ Σ_i (∂_i M_kj + ∂_j M_ki − ∂_k M_ij) q̇_i`. Expanding the products and using the
//! symmetry of second derivatives, `∂_i J_k = ∂_k J_i`, four of the six terms cancel in pairs and
//! the remaining two are equal: `½ Σ_i (...) q̇_i = Σ_i J_kᵀ ∂_i J_j q̇_i = J_kᵀ J̇_j`. Summing
//! over links, `C = Σ_i m_i Jc_iᵀ J̇c_i`, and `Ṁ − 2C = Σ_i m_i (J̇c_iᵀ Jc_i − Jc_iᵀ J̇c_i)` is
//! skew-symmetric, which the passivity arguments behind (23) and (27) need.
//!
//! Everything here works on stack-allocated nalgebra types; no evaluation method allocates.

use nalgebra::{SMatrix, SVector, Vector2};

use super::params::{ChainParams, ParamError};
use super::spd::SpdFactor;

/// Joint-space vector (q, q̇, τ, …).
pub type VecN<const N: usize> = SVector<f64, N>;
/// Joint-space square matrix (M, C).
pub type MatN<const N: usize> = SMatrix<f64, N, N>;
/// Task Jacobian, 2 × N.
pub type Mat2N<const N: usize> = SMatrix<f64, 2, N>;

/// `ez × v`: the velocity of a point at offset `v` on a body turning at 1 rad/s about +z.
#[inline]
fn perp(v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

#[inline]
fn rotate(cos: f64, sin: f64, v: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(cos * v.x - sin * v.y, sin * v.x + cos * v.y)
}

/// Tip kinematics at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics<const N: usize> {
    /// Tip position x, m.
    pub x: Vector2<f64>,
    /// Tip velocity ẋ = J q̇, m/s.
    pub xd: Vector2<f64>,
    /// Tip Jacobian J = ∂x/∂q.
    pub jacobian: Mat2N<N>,
    /// J̇ = dJ/dt along q̇.
    pub jacobian_dot: Mat2N<N>,
}

/// Everything the controller needs from the model at one state, computed in one pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics<const N: usize> {
    /// Tip kinematics.
    pub kin: Kinematics<N>,
    /// M(q), symmetric positive definite.
    pub mass_matrix: MatN<N>,
    /// Christoffel-form C(q, q̇) (see the module documentation).
    pub coriolis: MatN<N>,
    /// g(q): the joint torque that holds the arm still against gravity.
    pub gravity: VecN<N>,
    /// The viscous damping coefficients b_i (the passive torque is −b∘q̇).
    pub damping: VecN<N>,
}

/// The analytic planar chain with `N` hinges; parameters live in fixed-size arrays.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarChain<const N: usize> {
    mass: [f64; N],
    inertia: [f64; N],
    com: [Vector2<f64>; N],
    next: [Vector2<f64>; N],
    offset: [f64; N],
    armature: [f64; N],
    damping: VecN<N>,
    gravity: Vector2<f64>,
    base: Vector2<f64>,
    params: ChainParams,
}

/// World positions at one configuration: joint axes p_i, COMs c_i and the tip p_{N+1}.
#[derive(Clone, Copy)]
struct Points<const N: usize> {
    joint: [Vector2<f64>; N],
    com: [Vector2<f64>; N],
    tip: Vector2<f64>,
}

impl<const N: usize> Points<N> {
    /// p_{i+1}: the far end of link i.
    #[inline]
    fn end(&self, i: usize) -> Vector2<f64> {
        if i + 1 < N {
            self.joint[i + 1]
        } else {
            self.tip
        }
    }
}

impl<const N: usize> PlanarChain<N> {
    /// Builds the chain after validating `params`; `params.links.len()` must equal `N`.
    pub fn new(params: &ChainParams) -> Result<Self, ParamError> {
        params.validate()?;
        if params.links.len() != N {
            return Err(ParamError::LinkCount {
                links: params.links.len(),
                n: N,
            });
        }
        let l = &params.links;
        Ok(Self {
            mass: std::array::from_fn(|i| l[i].mass),
            inertia: std::array::from_fn(|i| l[i].inertia),
            com: std::array::from_fn(|i| Vector2::from(l[i].com)),
            next: std::array::from_fn(|i| Vector2::from(l[i].next)),
            offset: std::array::from_fn(|i| l[i].offset),
            armature: std::array::from_fn(|i| l[i].armature),
            damping: VecN::from_fn(|i, _| l[i].damping),
            gravity: Vector2::from(params.gravity),
            base: Vector2::from(params.base),
            params: params.clone(),
        })
    }

    /// The parameters the chain was built from.
    pub fn params(&self) -> &ChainParams {
        &self.params
    }

    /// Gravitational acceleration g_vec in the world frame, m/s².
    pub fn gravity(&self) -> Vector2<f64> {
        self.gravity
    }

    fn points(&self, q: &VecN<N>) -> Points<N> {
        let mut theta = 0.0;
        let mut p = self.base;
        let mut joint = [Vector2::zeros(); N];
        let mut com = [Vector2::zeros(); N];
        for i in 0..N {
            theta += q[i] + self.offset[i];
            let (sin, cos) = theta.sin_cos();
            joint[i] = p;
            com[i] = p + rotate(cos, sin, &self.com[i]);
            p += rotate(cos, sin, &self.next[i]);
        }
        Points { joint, com, tip: p }
    }

    /// Point velocities ṗ_i, ċ_i, ẋ: link i turns rigidly at ω_i = Σ_{k≤i} q̇_k.
    fn velocities(&self, pts: &Points<N>, qd: &VecN<N>) -> Points<N> {
        let mut omega = 0.0;
        let mut v = Vector2::zeros();
        let mut joint = [Vector2::zeros(); N];
        let mut com = [Vector2::zeros(); N];
        for i in 0..N {
            omega += qd[i];
            joint[i] = v;
            com[i] = v + perp(pts.com[i] - pts.joint[i]) * omega;
            v += perp(pts.end(i) - pts.joint[i]) * omega;
        }
        Points { joint, com, tip: v }
    }

    /// Columns perp(x − p_j) for j ≤ `last`, zero beyond: the Jacobian of a point x on link
    /// `last`. With velocities in place of positions this is J̇ instead.
    fn point_columns(x: Vector2<f64>, joints: &[Vector2<f64>; N], last: usize) -> Mat2N<N> {
        let mut j = Mat2N::<N>::zeros();
        for (k, p) in joints.iter().enumerate().take(last + 1) {
            j.set_column(k, &perp(x - p));
        }
        j
    }

    fn mass_from(&self, pts: &Points<N>) -> MatN<N> {
        // M_jk = Σ_{i ≥ max(j,k)} [m_i (c_i − p_j)·(c_i − p_k) + I_i]: perp preserves dot products.
        let mut m = MatN::zeros();
        for i in 0..N {
            for j in 0..=i {
                let dj = pts.com[i] - pts.joint[j];
                for k in 0..=j {
                    let dk = pts.com[i] - pts.joint[k];
                    m[(j, k)] += self.mass[i] * dj.dot(&dk) + self.inertia[i];
                }
            }
        }
        for j in 0..N {
            m[(j, j)] += self.armature[j];
            for k in 0..j {
                m[(k, j)] = m[(j, k)];
            }
        }
        m
    }

    fn coriolis_from(&self, pts: &Points<N>, vel: &Points<N>) -> MatN<N> {
        // C_jk = Σ_{i ≥ max(j,k)} m_i (c_i − p_j)·(ċ_i − ṗ_k), i.e. Σ m_i Jc_iᵀ J̇c_i.
        let mut c = MatN::zeros();
        for i in 0..N {
            for j in 0..=i {
                let dj = pts.com[i] - pts.joint[j];
                for k in 0..=i {
                    let vk = vel.com[i] - vel.joint[k];
                    c[(j, k)] += self.mass[i] * dj.dot(&vk);
                }
            }
        }
        c
    }

    fn gravity_from(&self, pts: &Points<N>) -> VecN<N> {
        // g_j = −Σ_{i ≥ j} m_i perp(c_i − p_j)·g_vec = −Σ m_i Jc_iᵀ g_vec.
        let mut g = VecN::zeros();
        for i in 0..N {
            for j in 0..=i {
                g[j] -= self.mass[i] * perp(pts.com[i] - pts.joint[j]).dot(&self.gravity);
            }
        }
        g
    }

    fn kinematics_from(pts: &Points<N>, vel: &Points<N>) -> Kinematics<N> {
        Kinematics {
            x: pts.tip,
            xd: vel.tip,
            jacobian: Self::point_columns(pts.tip, &pts.joint, N - 1),
            jacobian_dot: Self::point_columns(vel.tip, &vel.joint, N - 1),
        }
    }

    /// Tip position x(q).
    pub fn tip_position(&self, q: &VecN<N>) -> Vector2<f64> {
        self.points(q).tip
    }

    /// Tip Jacobian J(q): column j is perp(x − p_j).
    pub fn jacobian(&self, q: &VecN<N>) -> Mat2N<N> {
        let pts = self.points(q);
        Self::point_columns(pts.tip, &pts.joint, N - 1)
    }

    /// Tip position, velocity, J and J̇.
    pub fn kinematics(&self, q: &VecN<N>, qd: &VecN<N>) -> Kinematics<N> {
        let pts = self.points(q);
        let vel = self.velocities(&pts, qd);
        Self::kinematics_from(&pts, &vel)
    }

    /// [`PlanarChain::kinematics`] and the joint axes of [`PlanarChain::joint_positions`] from
    /// one evaluation of the link points, bit for bit the same as the two calls: the loop logs
    /// the first every tick and draws the second (with the tip, `x`) at its snapshots.
    pub fn kinematics_and_joints(
        &self,
        q: &VecN<N>,
        qd: &VecN<N>,
    ) -> (Kinematics<N>, [Vector2<f64>; N]) {
        let pts = self.points(q);
        let vel = self.velocities(&pts, qd);
        (Self::kinematics_from(&pts, &vel), pts.joint)
    }

    /// Kinematics, M, C, g and b for (7), sharing one evaluation of the link points.
    /// Inlined: a law's [`crate::model::ArmModel::terms`] then builds its terms in place.
    #[inline]
    pub fn dynamics(&self, q: &VecN<N>, qd: &VecN<N>) -> Dynamics<N> {
        let pts = self.points(q);
        let vel = self.velocities(&pts, qd);
        Dynamics {
            kin: Self::kinematics_from(&pts, &vel),
            mass_matrix: self.mass_from(&pts),
            coriolis: self.coriolis_from(&pts, &vel),
            gravity: self.gravity_from(&pts),
            damping: self.damping,
        }
    }

    /// Joint-space inertia M(q) = Σ_i [m_i Jc_iᵀ Jc_i + I_i a_i a_iᵀ] + diag(armature).
    pub fn mass_matrix(&self, q: &VecN<N>) -> MatN<N> {
        self.mass_from(&self.points(q))
    }

    /// Christoffel-form C(q, q̇) = Σ_i m_i Jc_iᵀ J̇c_i (derivation in the module docs).
    pub fn coriolis_matrix(&self, q: &VecN<N>, qd: &VecN<N>) -> MatN<N> {
        let pts = self.points(q);
        let vel = self.velocities(&pts, qd);
        self.coriolis_from(&pts, &vel)
    }

    /// g(q) = −Σ_i m_i Jc_iᵀ g_vec, the torque that holds the arm against gravity.
    pub fn gravity_torque(&self, q: &VecN<N>) -> VecN<N> {
        self.gravity_from(&self.points(q))
    }

    /// Joint axes p_1 … p_N (p_1 = 0), for drawing the arm.
    pub fn joint_positions(&self, q: &VecN<N>) -> [Vector2<f64>; N] {
        self.points(q).joint
    }

    /// Origin p_link and absolute angle θ_link of link `link`.
    fn link_frame(&self, link: usize, q: &VecN<N>) -> (Vector2<f64>, f64) {
        assert!(
            link < N,
            "link index {link} out of range for a chain of {N} links"
        );
        let mut theta = 0.0;
        let mut p = self.base;
        for i in 0..link {
            theta += q[i] + self.offset[i];
            let (sin, cos) = theta.sin_cos();
            p += rotate(cos, sin, &self.next[i]);
        }
        (p, theta + q[link] + self.offset[link])
    }

    /// World position of the point `local` (link frame) fixed on link `link` (0-based).
    ///
    /// # Panics
    /// If `link >= N`; callers validate user-given link indices first.
    pub fn point_position(&self, link: usize, local: Vector2<f64>, q: &VecN<N>) -> Vector2<f64> {
        let (p, theta) = self.link_frame(link, q);
        let (sin, cos) = theta.sin_cos();
        p + rotate(cos, sin, &local)
    }

    /// 2 × N Jacobian of the point `local` fixed on link `link`: columns past `link` are zero.
    /// A force `f` applied there contributes the joint torque `Jᵀ f`.
    ///
    /// # Panics
    /// If `link >= N`; callers validate user-given link indices first.
    pub fn point_jacobian(&self, link: usize, local: Vector2<f64>, q: &VecN<N>) -> Mat2N<N> {
        assert!(
            link < N,
            "link index {link} out of range for a chain of {N} links"
        );
        // One pass over links 0..=link for both the joint axes and the point: the loop runs
        // this every tick, and a second pass would repeat every sin_cos.
        let mut theta = 0.0;
        let mut p = self.base;
        let mut joints = [Vector2::zeros(); N];
        let mut x = p;
        for i in 0..=link {
            theta += q[i] + self.offset[i];
            let (sin, cos) = theta.sin_cos();
            joints[i] = p;
            if i == link {
                x = p + rotate(cos, sin, &local);
            } else {
                p += rotate(cos, sin, &self.next[i]);
            }
        }
        Self::point_columns(x, &joints, link)
    }

    /// J̇ q̇ of the point `local` on link `link`: its acceleration when q̈ = 0.
    ///
    /// # Panics
    /// If `link >= N`; callers validate user-given link indices first.
    pub fn point_jacobian_dot_qd(
        &self,
        link: usize,
        local: Vector2<f64>,
        q: &VecN<N>,
        qd: &VecN<N>,
    ) -> Vector2<f64> {
        assert!(
            link < N,
            "link index {link} out of range for a chain of {N} links"
        );
        // With every θ̈ = 0 each segment R(θ_i) s_i only has centripetal acceleration −ω_i² R s_i.
        let mut theta = 0.0;
        let mut omega = 0.0;
        let mut a = Vector2::zeros();
        for i in 0..=link {
            theta += q[i] + self.offset[i];
            omega += qd[i];
            let (sin, cos) = theta.sin_cos();
            let segment = if i == link { &local } else { &self.next[i] };
            a -= rotate(cos, sin, segment) * (omega * omega);
        }
        a
    }

    /// Kinetic energy T = ½ q̇ᵀ M q̇ (armature included).
    pub fn kinetic_energy(&self, q: &VecN<N>, qd: &VecN<N>) -> f64 {
        0.5 * qd.dot(&(self.mass_matrix(q) * qd))
    }

    /// Potential energy V = −Σ_i m_i g_vecᵀ c_i (zero with all COMs on the x axis).
    pub fn potential_energy(&self, q: &VecN<N>) -> f64 {
        let pts = self.points(q);
        -(0..N)
            .map(|i| self.mass[i] * self.gravity.dot(&pts.com[i]))
            .sum::<f64>()
    }

    /// Forward dynamics of (7): q̈ = M⁻¹(τ − C q̇ − g − b∘q̇ + Jᵀ f), `f_tip` the force on the tip.
    /// Generalized forces of pushes elsewhere on the arm (`point_jacobian(..)ᵀ f`) go into `tau`.
    /// Returns `None` if the Cholesky factorisation of M fails (non-finite or non-SPD M).
    pub fn forward_dynamics(
        &self,
        q: &VecN<N>,
        qd: &VecN<N>,
        tau: &VecN<N>,
        f_tip: &Vector2<f64>,
    ) -> Option<VecN<N>> {
        let d = self.dynamics(q, qd);
        let rhs = tau - d.coriolis * qd - d.gravity - d.damping.component_mul(qd)
            + d.kin.jacobian.transpose() * f_tip;
        SpdFactor::new(&d.mass_matrix).map(|chol| chol.solve(&rhs))
    }

    /// Inverse dynamics of (7) without external force: τ = M q̈ + C q̇ + g + b∘q̇.
    pub fn inverse_dynamics(&self, q: &VecN<N>, qd: &VecN<N>, qdd: &VecN<N>) -> VecN<N> {
        let d = self.dynamics(q, qd);
        d.mass_matrix * qdd + d.coriolis * qd + d.gravity + d.damping.component_mul(qd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::{irregular4, irregular4_params};
    use nalgebra::Cholesky;
    use std::f64::consts::FRAC_PI_2;

    /// xorshift64*: deterministic test states without a dependency.
    struct Rng(u64);
    impl Rng {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let bits = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
            bits as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
        fn vec<const N: usize>(&mut self, scale: f64) -> VecN<N> {
            VecN::from_fn(|_, _| scale * self.uniform())
        }
    }

    fn table1() -> PlanarChain<3> {
        PlanarChain::new(&ChainParams::table1()).expect("Table I is valid")
    }

    fn max_abs<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
        m.iter().fold(0.0, |a, v| a.max(v.abs()))
    }

    fn fd_jacobian<const N: usize>(chain: &PlanarChain<N>, q: &VecN<N>, h: f64) -> Mat2N<N> {
        let mut j = Mat2N::<N>::zeros();
        for k in 0..N {
            let mut e = VecN::zeros();
            e[k] = h;
            j.set_column(
                k,
                &((chain.tip_position(&(q + e)) - chain.tip_position(&(q - e))) / (2.0 * h)),
            );
        }
        j
    }

    /// Ṁ along q̇ by a central difference in time.
    fn fd_mass_dot<const N: usize>(
        chain: &PlanarChain<N>,
        q: &VecN<N>,
        qd: &VecN<N>,
        h: f64,
    ) -> MatN<N> {
        (chain.mass_matrix(&(q + qd * h)) - chain.mass_matrix(&(q - qd * h))) / (2.0 * h)
    }

    #[test]
    fn table1_tip_position_by_hand() {
        let c = table1();
        // A handful of sin/cos and additions of O(1) numbers: round-off is ~1e-15.
        let tol = 1e-12;
        let cases = [
            ([0.0, 0.0, 0.0], [3.6, 0.0]),
            ([FRAC_PI_2, 0.0, 0.0], [0.0, 3.6]),
            ([0.0, FRAC_PI_2, 0.0], [1.6, 2.0]),
            ([0.0, FRAC_PI_2, -FRAC_PI_2], [2.3, 1.3]),
        ];
        for (q, x) in cases {
            let tip = c.tip_position(&VecN::from(q));
            assert!((tip - Vector2::from(x)).norm() < tol, "q = {q:?}: {tip}");
        }
        let joints = c.joint_positions(&VecN::from([0.0, FRAC_PI_2, 0.0]));
        assert_eq!(joints[0], Vector2::zeros());
        assert!((joints[1] - Vector2::new(1.6, 0.0)).norm() < tol);
        assert!((joints[2] - Vector2::new(1.6, 1.3)).norm() < tol);
    }

    #[test]
    fn table1_gravity_torque_and_mass_matrix_at_zero_by_hand() {
        let c = table1();
        let q = VecN::zeros();
        let g = c.gravity_torque(&q);
        let expected = [
            9.81 * (10.0 * 0.8 + 8.0 * (1.6 + 0.65) + 2.0 * (1.6 + 1.3 + 0.35)),
            9.81 * (8.0 * 0.65 + 2.0 * (1.3 + 0.35)),
            9.81 * 2.0 * 0.35,
        ];
        for k in 0..3 {
            // Same arithmetic in another order: a few ulps of ~300.
            assert!((g[k] - expected[k]).abs() < 1e-11, "g = {g}");
        }
        let m = c.mass_matrix(&q);
        let m33 = 2.0 * 0.35 * 0.35 + 50.0;
        let m23 = 2.0 * 1.65 * 0.35 + 50.0;
        let m22 = 8.0 * 0.65 * 0.65 + 50.0 + 2.0 * 1.65 * 1.65 + 50.0;
        let m11 = 10.0 * 0.64 + 8.0 * 2.25 * 2.25 + 2.0 * 3.25 * 3.25 + 150.0;
        for (got, want) in [(m[(2, 2)], m33), (m[(1, 2)], m23), (m[(1, 1)], m22)] {
            // Round-off of sums of O(100) terms.
            assert!((got - want).abs() < 1e-11, "M = {m}");
        }
        assert!((m[(0, 0)] - m11).abs() < 1e-11, "M = {m}");
    }

    fn check_jacobians<const N: usize>(chain: &PlanarChain<N>, rng: &mut Rng) {
        for _ in 0..50 {
            let q = rng.vec::<N>(3.0);
            let qd = rng.vec::<N>(2.0);
            let kin = chain.kinematics(&q, &qd);
            // h = 1e-6: truncation h²|x'''|/6 ~ 1e-12, round-off eps|x|/h ~ 1e-9; 1e-7 has margin.
            let err = max_abs(&(kin.jacobian - fd_jacobian(chain, &q, 1e-6)));
            assert!(err < 1e-7, "J error {err}");
            assert_eq!(kin.jacobian, chain.jacobian(&q));
            assert!((kin.xd - kin.jacobian * qd).norm() < 1e-12);

            let h = 1e-6;
            let jd_fd = (chain.jacobian(&(q + qd * h)) - chain.jacobian(&(q - qd * h))) / (2.0 * h);
            // Same step analysis as J, scaled by |q̇| ~ 2.
            let err = max_abs(&(kin.jacobian_dot - jd_fd));
            assert!(err < 1e-7, "J̇ error {err}");
        }
    }

    #[test]
    fn jacobian_and_jacobian_dot_match_finite_differences() {
        let mut rng = Rng(0x1234_5678_9abc_def1);
        check_jacobians(&table1(), &mut rng);
        check_jacobians(&irregular4(), &mut rng);
    }

    fn check_mass_matrix<const N: usize>(chain: &PlanarChain<N>, rng: &mut Rng) {
        for _ in 0..100 {
            let q = rng.vec::<N>(3.0);
            let m = chain.mass_matrix(&q);
            assert_eq!(m, m.transpose(), "M must be exactly symmetric");
            let chol = Cholesky::new(m).expect("M must be positive definite");
            // Cholesky reproduces M to round-off of its O(100) entries.
            assert!(max_abs(&(chol.l() * chol.l().transpose() - m)) < 1e-10);
        }
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite() {
        let mut rng = Rng(0xdead_beef_cafe_f00d);
        check_mass_matrix(&table1(), &mut rng);
        check_mass_matrix(&irregular4(), &mut rng);
    }

    fn check_skew<const N: usize>(chain: &PlanarChain<N>, rng: &mut Rng) -> f64 {
        let mut worst: f64 = 0.0;
        for _ in 0..50 {
            let q = rng.vec::<N>(3.0);
            let qd = rng.vec::<N>(2.0);
            let s = fd_mass_dot(chain, &q, &qd, 1e-6) - 2.0 * chain.coriolis_matrix(&q, &qd);
            let asym = max_abs(&(s + s.transpose()));
            // Ṁ by central differences at h = 1e-6: round-off eps·|M|/h with |M| ~ 300 gives
            // ~1e-7; 1e-6 relative to max(1, |M|/100) leaves margin for both chains.
            let scale = (max_abs(&chain.mass_matrix(&q)) / 100.0).max(1.0);
            assert!(asym < 1e-6 * scale, "Ṁ − 2C not skew: {asym}");
            worst = worst.max(asym);
        }
        worst
    }

    #[test]
    fn mdot_minus_2c_is_skew_symmetric() {
        let mut rng = Rng(0x0bad_5eed_1234_4321);
        let w3 = check_skew(&table1(), &mut rng);
        let w4 = check_skew(&irregular4(), &mut rng);
        println!("max |S + Sᵀ| with S = Ṁ − 2C: Table I {w3:.2e}, four-link {w4:.2e}");
    }

    fn check_lagrangian_bias<const N: usize>(chain: &PlanarChain<N>, rng: &mut Rng) -> f64 {
        let mut worst: f64 = 0.0;
        for _ in 0..50 {
            let q = rng.vec::<N>(3.0);
            let qd = rng.vec::<N>(2.0);
            // Euler-Lagrange with q̈ = 0 and no gravity: C q̇ = Ṁ q̇ − ∂T/∂q.
            let h = 1e-6;
            let mdot = fd_mass_dot(chain, &q, &qd, h);
            let dtdq = VecN::<N>::from_fn(|k, _| {
                let mut e = VecN::zeros();
                e[k] = h;
                (chain.kinetic_energy(&(q + e), &qd) - chain.kinetic_energy(&(q - e), &qd))
                    / (2.0 * h)
            });
            let bias = mdot * qd - dtdq;
            let err = max_abs(&(chain.coriolis_matrix(&q, &qd) * qd - bias));
            // Central differences of T ~ 1e3 J and M ~ 300: round-off ~1e-16·1e3/1e-6 ~ 1e-7.
            assert!(err < 1e-5, "C q̇ vs Lagrangian bias: {err}");
            worst = worst.max(err);
        }
        worst
    }

    #[test]
    fn coriolis_matches_lagrangian_bias() {
        let mut rng = Rng(0x5151_7272_9393_a4a4);
        let w3 = check_lagrangian_bias(&table1(), &mut rng);
        let w4 = check_lagrangian_bias(&irregular4(), &mut rng);
        println!("max |C q̇ − (Ṁ q̇ − ∂T/∂q)|: Table I {w3:.2e}, four-link {w4:.2e}");
    }

    fn check_gravity_gradient<const N: usize>(chain: &PlanarChain<N>, rng: &mut Rng) {
        for _ in 0..50 {
            let q = rng.vec::<N>(3.0);
            let h = 1e-6;
            let grad = VecN::<N>::from_fn(|k, _| {
                let mut e = VecN::zeros();
                e[k] = h;
                (chain.potential_energy(&(q + e)) - chain.potential_energy(&(q - e))) / (2.0 * h)
            });
            let err = max_abs(&(chain.gravity_torque(&q) - grad));
            // V ~ 500 J: central-difference round-off ~1e-16·500/1e-6 ~ 5e-8.
            assert!(err < 1e-6, "g vs ∇V: {err}");
        }
    }

    #[test]
    fn gravity_torque_is_gradient_of_potential() {
        let mut rng = Rng(0x7777_1111_3333_5555);
        check_gravity_gradient(&table1(), &mut rng);
        check_gravity_gradient(&irregular4(), &mut rng);
    }

    fn check_power_balance<const N: usize>(chain: &PlanarChain<N>, rng: &mut Rng) {
        // dE/dt = q̇ᵀ(τ − b∘q̇) + fᵀ ẋ ties M, C, g, b and the sign of Jᵀ f together.
        for _ in 0..30 {
            let q = rng.vec::<N>(3.0);
            let qd = rng.vec::<N>(2.0);
            let tau = rng.vec::<N>(50.0);
            let f = Vector2::new(30.0 * rng.uniform(), 30.0 * rng.uniform());
            let qdd = chain.forward_dynamics(&q, &qd, &tau, &f).expect("M is SPD");
            let h = 1e-6;
            let energy =
                |q: &VecN<N>, qd: &VecN<N>| chain.kinetic_energy(q, qd) + chain.potential_energy(q);
            let de = (energy(&(q + qd * h), &(qd + qdd * h))
                - energy(&(q - qd * h), &(qd - qdd * h)))
                / (2.0 * h);
            let kin = chain.kinematics(&q, &qd);
            let damping = chain.dynamics(&q, &qd).damping;
            let power = qd.dot(&(tau - damping.component_mul(&qd))) + f.dot(&kin.xd);
            // E ~ 1e3 J: central-difference round-off ~1e-16·1e3/1e-6 ~ 1e-7, O(h²) truncation
            // with q̈ ~ 10 is ~1e-9; 1e-5 leaves margin.
            assert!((de - power).abs() < 1e-5, "dE/dt {de} vs power {power}");
        }
    }

    #[test]
    fn forward_dynamics_satisfies_power_balance() {
        let mut rng = Rng(0x2468_ace0_1357_9bdf);
        check_power_balance(&table1(), &mut rng);
        check_power_balance(&irregular4(), &mut rng);
    }

    fn check_inverse_forward<const N: usize>(chain: &PlanarChain<N>, rng: &mut Rng) {
        for _ in 0..30 {
            let q = rng.vec::<N>(3.0);
            let qd = rng.vec::<N>(2.0);
            let qdd = rng.vec::<N>(5.0);
            let f = Vector2::new(20.0 * rng.uniform(), 20.0 * rng.uniform());
            let tau = chain.inverse_dynamics(&q, &qd, &qdd);
            let back = chain
                .forward_dynamics(&q, &qd, &tau, &Vector2::zeros())
                .expect("M is SPD");
            // One Cholesky solve with cond(M) ≲ 1e3: ~1e-13 relative on q̈ ~ 5.
            assert!(max_abs(&(back - qdd)) < 1e-9, "{back} vs {qdd}");
            // A tip force is the same as adding Jᵀ f to τ.
            let jt_f = chain.jacobian(&q).transpose() * f;
            let a = chain.forward_dynamics(&q, &qd, &tau, &f).expect("SPD");
            let b = chain
                .forward_dynamics(&q, &qd, &(tau + jt_f), &Vector2::zeros())
                .expect("SPD");
            assert!(max_abs(&(a - b)) < 1e-9);
        }
    }

    #[test]
    fn inverse_and_forward_dynamics_agree() {
        let mut rng = Rng(0x1111_2222_3333_4444);
        check_inverse_forward(&table1(), &mut rng);
        check_inverse_forward(&irregular4(), &mut rng);
    }

    #[test]
    fn dynamics_terms_equal_the_separate_methods_bit_for_bit() {
        fn check<const N: usize>(c: &PlanarChain<N>, rng: &mut Rng) {
            for _ in 0..100 {
                let q = rng.vec::<N>(3.0);
                let qd = rng.vec::<N>(2.0);
                let d = c.dynamics(&q, &qd);
                assert_eq!(d.mass_matrix, c.mass_matrix(&q));
                assert_eq!(d.coriolis, c.coriolis_matrix(&q, &qd));
                assert_eq!(d.gravity, c.gravity_torque(&q));
            }
        }
        let mut rng = Rng(0x0f0f_1e1e_2d2d_3c3c);
        check(&table1(), &mut rng);
        check(&irregular4(), &mut rng);
    }

    #[test]
    fn dynamics_matches_the_separate_methods() {
        let c = irregular4();
        let mut rng = Rng(0x9999_8888_7777_6666);
        let q = rng.vec::<4>(3.0);
        let qd = rng.vec::<4>(2.0);
        let d = c.dynamics(&q, &qd);
        assert_eq!(d.kin, c.kinematics(&q, &qd));
        assert_eq!(
            c.kinematics_and_joints(&q, &qd),
            (c.kinematics(&q, &qd), c.joint_positions(&q))
        );
        assert_eq!(c.kinematics(&q, &qd).x, c.tip_position(&q));
        assert_eq!(d.mass_matrix, c.mass_matrix(&q));
        assert_eq!(d.coriolis, c.coriolis_matrix(&q, &qd));
        assert_eq!(d.gravity, c.gravity_torque(&q));
        assert_eq!(d.damping, VecN::from([0.4, 0.2, 0.0, 0.3]));
        assert_eq!(d.kin.x, c.tip_position(&q));
        assert_eq!(c.gravity(), Vector2::new(0.8, -9.81));
        assert_eq!(c.params(), &irregular4_params());
    }

    fn check_points<const N: usize>(chain: &PlanarChain<N>, rng: &mut Rng) {
        let last = N - 1;
        let tip_local = Vector2::from(chain.params().links[last].next);
        for _ in 0..20 {
            let q = rng.vec::<N>(3.0);
            let qd = rng.vec::<N>(2.0);
            let kin = chain.kinematics(&q, &qd);
            // Same operations in a different order: round-off only.
            let tol = 1e-12;
            assert!((chain.point_position(last, tip_local, &q) - kin.x).norm() < tol);
            assert!(max_abs(&(chain.point_jacobian(last, tip_local, &q) - kin.jacobian)) < tol);
            let jdqd = chain.point_jacobian_dot_qd(last, tip_local, &q, &qd);
            assert!((jdqd - kin.jacobian_dot * qd).norm() < 1e-11);

            let joints = chain.joint_positions(&q);
            for (link, p) in joints.iter().enumerate() {
                assert!((chain.point_position(link, Vector2::zeros(), &q) - p).norm() < tol);
            }
            // A point on link 0 only moves with q_1: later columns are exactly zero.
            let local = Vector2::new(0.3 * rng.uniform(), 0.3 * rng.uniform());
            let jp = chain.point_jacobian(0, local, &q);
            assert!(jp.columns(1, N - 1).iter().all(|&v| v == 0.0));
            // Middle link against finite differences.
            let link = N / 2;
            let h = 1e-6;
            for k in 0..N {
                let mut e = VecN::zeros();
                e[k] = h;
                let col = (chain.point_position(link, local, &(q + e))
                    - chain.point_position(link, local, &(q - e)))
                    / (2.0 * h);
                // Same step analysis as the tip Jacobian.
                let jac = chain.point_jacobian(link, local, &q);
                assert!((jac.column(k) - col).norm() < 1e-7);
            }
        }
    }

    #[test]
    fn point_methods_agree_with_tip_kinematics() {
        let mut rng = Rng(0xabcd_ef01_2345_6789);
        check_points(&table1(), &mut rng);
        check_points(&irregular4(), &mut rng);
    }

    #[test]
    fn joint_offsets_shift_the_joint_angles() {
        let mut p = ChainParams::table1();
        p.links[1].offset = 0.4;
        let shifted = PlanarChain::<3>::new(&p).expect("valid");
        let base = table1();
        let q = VecN::from([0.3, -0.2, 0.9]);
        let q_plus = q + VecN::from([0.0, 0.4, 0.0]);
        assert!((shifted.tip_position(&q) - base.tip_position(&q_plus)).norm() < 1e-14);
        assert!(max_abs(&(shifted.mass_matrix(&q) - base.mass_matrix(&q_plus))) < 1e-11);
    }

    #[test]
    #[should_panic(expected = "link index 3 out of range")]
    fn point_jacobian_panics_on_bad_link() {
        table1().point_jacobian(3, Vector2::zeros(), &VecN::zeros());
    }

    #[test]
    fn wrong_link_count_is_rejected() {
        let err = PlanarChain::<4>::new(&ChainParams::table1()).expect_err("3 links, N = 4");
        assert_eq!(err.to_string(), "controller model has 3 links but N = 4");
        let mut bad = ChainParams::table1();
        bad.links[0].mass = f64::NAN;
        let msg = PlanarChain::<3>::new(&bad)
            .expect_err("NaN mass")
            .to_string();
        assert!(msg.contains("links[0].mass = NaN"), "{msg}");
    }

    #[test]
    fn forward_dynamics_rejects_non_finite_state() {
        let c = table1();
        let q = VecN::from([f64::NAN, 0.0, 0.0]);
        let z = VecN::zeros();
        assert!(c.forward_dynamics(&q, &z, &z, &Vector2::zeros()).is_none());
    }

    /// `cargo test --release -- --ignored --nocapture dynamics_timing` prints ns per evaluation.
    #[test]
    #[ignore = "timing only; run in release"]
    fn dynamics_timing() {
        let c = table1();
        let mut q = VecN::from([0.3, -0.2, 0.9]);
        let qd = VecN::from([0.1, 0.2, -0.3]);
        let n = 2_000_000;
        let start = std::time::Instant::now();
        let mut acc = 0.0;
        for i in 0..n {
            q[0] = i as f64 * 1e-7;
            let d = std::hint::black_box(&c).dynamics(std::hint::black_box(&q), &qd);
            acc += d.mass_matrix[(0, 0)] + d.coriolis[(1, 2)] + d.kin.jacobian_dot[(0, 1)];
        }
        let per = start.elapsed().as_nanos() as f64 / n as f64;
        std::hint::black_box(acc);
        let start = std::time::Instant::now();
        let tau = VecN::zeros();
        for i in 0..n {
            q[0] = i as f64 * 1e-7;
            let a = std::hint::black_box(&c).forward_dynamics(
                std::hint::black_box(&q),
                &qd,
                &tau,
                &Vector2::zeros(),
            );
            acc += a.map_or(0.0, |a| a[0]);
        }
        let per_fd = start.elapsed().as_nanos() as f64 / n as f64;
        std::hint::black_box(acc);
        println!("N = 3: dynamics {per:.1} ns, forward_dynamics {per_fd:.1} ns");
    }
}
