//! [`ArmModel`]: what a model-based law and the studies ask of "the controller's own model",
//! one trait over the planar chain ([`PlanarChain`], task dimension m = 2) and the spatial
//! chain ([`SpatialChain`], m = 3: the tip position), so that a law written against it runs on
//! either.
//!
//! What the shipped laws (`crate::control`) read of the planar model, and so what the trait
//! gives: the terms of the dynamics `M q̈ + C q̇ + g + b∘q̇ = τ + Jᵀ f` (M, the
//! Christoffel-consistent C, g, b), the task coordinates x, their velocity ẋ = J q̇, the task
//! Jacobian J and its time derivative J̇ (the paper's µx and Cx of (20)–(21) and Cv of (26)
//! need J̇ itself, not only J̇ q̇), all at one state in one pass ([`ArmModel::terms`]); and
//! the cheaper pieces alone: x(q), J(q), and M(q), g(q) in the joint-space supertrait
//! [`JointModel`] (gravity compensation, the observer; `pd-gravity` is written against it and
//! runs on both chains).
//!
//! The task dimension is the const parameter `M`. A 6-D pose task (m = 6) is [`PoseTask`]: the
//! tip position and an orientation error as a rotation vector relative to a reference
//! orientation, with the Jacobian mapped so that the task velocity is exactly `J q̇`.

use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Vector3};

use super::chain::{MatN, PlanarChain, VecN};
use super::spatial::SpatialChain;

/// The model's terms at one state, with an `M`-dimensional task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmTerms<const N: usize, const M: usize> {
    /// Task coordinates x(q) (m for positions).
    pub x: SVector<f64, M>,
    /// Task velocity ẋ = J q̇.
    pub xd: SVector<f64, M>,
    /// Task Jacobian J = ∂x/∂q (M × N), world-aligned.
    pub jacobian: SMatrix<f64, M, N>,
    /// J̇ = dJ/dt along q̇ (so `J̇ q̇` is the classical acceleration of x at q̈ = 0).
    pub jacobian_dot: SMatrix<f64, M, N>,
    /// M(q), armature included; symmetric positive definite.
    pub mass_matrix: MatN<N>,
    /// Christoffel-consistent C(q, q̇) (`Ṁ − 2C` skew).
    pub coriolis: MatN<N>,
    /// g(q): the joint torque that holds the arm still against gravity.
    pub gravity: VecN<N>,
    /// Viscous damping coefficients b (the passive torque is −b∘q̇).
    pub damping: VecN<N>,
}

/// The joint-space part of the controller's model, which a law without a task (joint PD with
/// gravity compensation) needs alone.
pub trait JointModel<const N: usize> {
    /// M(q).
    fn mass_matrix(&self, q: &VecN<N>) -> MatN<N>;
    /// g(q).
    fn gravity_torque(&self, q: &VecN<N>) -> VecN<N>;
}

/// The controller's own model of an arm with `N` joints and an `M`-dimensional task; see the
/// module docs.
pub trait ArmModel<const N: usize, const M: usize>: JointModel<N> {
    /// Every term at (q, q̇) in one pass.
    fn terms(&self, q: &VecN<N>, qd: &VecN<N>) -> ArmTerms<N, M>;
    /// Task coordinates x(q).
    fn task_position(&self, q: &VecN<N>) -> SVector<f64, M>;
    /// Task Jacobian J(q).
    fn task_jacobian(&self, q: &VecN<N>) -> SMatrix<f64, M, N>;
    /// Whether the paper's null-space basis `L = [−Jm⁻¹ Jr; I]` takes Jm = the first M columns
    /// of J by default. True for the planar chain (the paper's own choice); false (the default)
    /// for spatial chains, where the controller picks the best-conditioned columns at the
    /// initial state: on 7-DOF arms whose first three joints meet at the shoulder, the first
    /// three columns of a position task's J are singular at every state.
    fn leading_jm_by_default(&self) -> bool {
        false
    }
}

impl<const N: usize> JointModel<N> for PlanarChain<N> {
    #[inline]
    fn mass_matrix(&self, q: &VecN<N>) -> MatN<N> {
        PlanarChain::mass_matrix(self, q)
    }
    #[inline]
    fn gravity_torque(&self, q: &VecN<N>) -> VecN<N> {
        PlanarChain::gravity_torque(self, q)
    }
}

impl<const N: usize> JointModel<N> for SpatialChain<N> {
    #[inline]
    fn mass_matrix(&self, q: &VecN<N>) -> MatN<N> {
        SpatialChain::mass_matrix(self, q)
    }
    #[inline]
    fn gravity_torque(&self, q: &VecN<N>) -> VecN<N> {
        SpatialChain::gravity_torque(self, q)
    }
}

/// The planar chain's tip in its plane: the terms are exactly `PlanarChain::dynamics`'s.
impl<const N: usize> ArmModel<N, 2> for PlanarChain<N> {
    #[inline]
    fn terms(&self, q: &VecN<N>, qd: &VecN<N>) -> ArmTerms<N, 2> {
        let d = self.dynamics(q, qd);
        ArmTerms {
            x: d.kin.x,
            xd: d.kin.xd,
            jacobian: d.kin.jacobian,
            jacobian_dot: d.kin.jacobian_dot,
            mass_matrix: d.mass_matrix,
            coriolis: d.coriolis,
            gravity: d.gravity,
            damping: d.damping,
        }
    }
    #[inline]
    fn task_position(&self, q: &VecN<N>) -> SVector<f64, 2> {
        self.tip_position(q)
    }
    #[inline]
    fn task_jacobian(&self, q: &VecN<N>) -> SMatrix<f64, 2, N> {
        self.jacobian(q)
    }
    fn leading_jm_by_default(&self) -> bool {
        true
    }
}

/// The spatial chain's tip-site position (m = 3): the linear rows of its 6 × N Jacobian.
impl<const N: usize> ArmModel<N, 3> for SpatialChain<N> {
    fn terms(&self, q: &VecN<N>, qd: &VecN<N>) -> ArmTerms<N, 3> {
        let (d, jd) = self.dynamics_with_jacobian_dot(q, qd);
        let jacobian: SMatrix<f64, 3, N> = d.jacobian.fixed_rows::<3>(0).into_owned();
        ArmTerms {
            x: d.tip.position,
            xd: jacobian * qd,
            jacobian,
            jacobian_dot: jd.fixed_rows::<3>(0).into_owned(),
            mass_matrix: d.mass_matrix,
            coriolis: d.coriolis,
            gravity: d.gravity,
            damping: d.damping,
        }
    }
    fn task_position(&self, q: &VecN<N>) -> SVector<f64, 3> {
        self.tip_pose(q).position
    }
    fn task_jacobian(&self, q: &VecN<N>) -> SMatrix<f64, 3, N> {
        self.tip_jacobian(q).fixed_rows::<3>(0).into_owned()
    }
}

/// The tip pose of a spatial chain as a 6-D task (m = 6): `x = (p, φ)` with p the tip-site
/// position (world, m) and `φ = log(R R_refᵀ)` the orientation error of the tip rotation R
/// relative to the reference `R_ref`, as a rotation vector in world axes (rad, |φ| < π).
///
/// The task velocity is exactly `ẋ = J q̇`: with ω the tip's angular velocity (the angular rows
/// Jω of the geometric Jacobian), `d/dt exp([φ]×) = [ω]× exp([φ]×)` gives `ω = J_l(φ) φ̇`, J_l
/// the left Jacobian of SO(3), so
///
/// `J = [Jv; J_l(φ)⁻¹ Jω]`,  `J̇ = [J̇v; J_l(φ)⁻¹ J̇ω + (d/dt J_l(φ)⁻¹) Jω]`,
///
/// with `J_l⁻¹(φ) = I − ½[φ]× + c(θ)[φ]×²`, `c(θ) = 1/θ² − (1 + cos θ)/(2 θ sin θ)`, θ = |φ|
/// (a series below θ = 1e-2). The task force dual to φ̇ is `J_l(φ)ᵀ` times the moment
/// ([`PoseTask::task_wrench`]), so that `Jᵀ f = Jvᵀ F + Jωᵀ T` is the generalized force of
/// the wrench [F; T]. The chart breaks down at |φ| = π, where J_l⁻¹ is unbounded: keep the
/// reference near the working orientation.
#[derive(Debug, Clone)]
pub struct PoseTask<const N: usize> {
    chain: SpatialChain<N>,
    reference: Matrix3<f64>,
}

/// `[v]×`.
#[inline]
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// c(θ) of J_l⁻¹ and its derivative c'(θ).
#[inline]
fn jl_inverse_coefficient(theta: f64) -> (f64, f64) {
    if theta < 1e-2 {
        // Taylor series; the next terms are O(θ⁶) and O(θ⁵), < 1e-15 here.
        let t2 = theta * theta;
        (
            1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0,
            theta / 360.0 + t2 * theta / 7560.0,
        )
    } else {
        let half_cot = 0.5 / (0.5 * theta).tan();
        let csc2 = 1.0 / (0.5 * theta).sin().powi(2);
        (
            1.0 / (theta * theta) - half_cot / theta,
            -2.0 / theta.powi(3) + csc2 / (4.0 * theta) + half_cot / (theta * theta),
        )
    }
}

/// The rotation vector of a rotation matrix, accurate to round-off also near the identity:
/// `v = vee(E − Eᵀ)/2 = sin θ · axis`, `θ = atan2(|v|, (tr E − 1)/2)`, `φ = (θ / |v|) v` (the
/// trace form `acos((tr E − 1)/2)` alone loses half the digits near θ = 0, ~1e-8 rad). Near
/// θ = π, where v vanishes, nalgebra's axis from the symmetric part takes over (|φ| → π is
/// the edge of the chart anyway).
fn log_so3(e: &Matrix3<f64>) -> Vector3<f64> {
    let v = Vector3::new(
        e[(2, 1)] - e[(1, 2)],
        e[(0, 2)] - e[(2, 0)],
        e[(1, 0)] - e[(0, 1)],
    ) * 0.5;
    let cos = 0.5 * (e.trace() - 1.0);
    let sin = v.norm();
    if cos > -0.99 {
        if sin == 0.0 {
            return Vector3::zeros();
        }
        v * (sin.atan2(cos) / sin)
    } else {
        Rotation3::from_matrix_unchecked(*e).scaled_axis()
    }
}

/// `J_l(φ)⁻¹`.
fn jl_inverse(phi: &Vector3<f64>) -> Matrix3<f64> {
    let a = skew(phi);
    let (c, _) = jl_inverse_coefficient(phi.norm());
    Matrix3::identity() - a * 0.5 + a * a * c
}

/// `J_l(φ)` (for the task wrench).
fn jl(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta = phi.norm();
    let a = skew(phi);
    let (b1, b2) = if theta < 1e-4 {
        (
            0.5 - theta * theta / 24.0,
            1.0 / 6.0 - theta * theta / 120.0,
        )
    } else {
        (
            (1.0 - theta.cos()) / (theta * theta),
            (theta - theta.sin()) / theta.powi(3),
        )
    };
    Matrix3::identity() + a * b1 + a * a * b2
}

/// `d/dt J_l(φ)⁻¹` along φ̇.
fn jl_inverse_rate(phi: &Vector3<f64>, phi_dot: &Vector3<f64>) -> Matrix3<f64> {
    let theta = phi.norm();
    let (c, dc) = jl_inverse_coefficient(theta);
    let a = skew(phi);
    let ad = skew(phi_dot);
    // θ̇ = φᵀ φ̇ / θ; c'(θ) θ̇ = (c'(θ)/θ) φᵀ φ̇, and c'(θ)/θ → 1/360 as θ → 0.
    let dc_over_theta = if theta < 1e-2 {
        1.0 / 360.0 + theta * theta / 7560.0
    } else {
        dc / theta
    };
    -ad * 0.5 + a * a * (dc_over_theta * phi.dot(phi_dot)) + (ad * a + a * ad) * c
}

impl<const N: usize> PoseTask<N> {
    /// The pose task of `chain` relative to the reference orientation `reference` (world).
    pub fn new(chain: SpatialChain<N>, reference: Rotation3<f64>) -> Self {
        Self {
            chain,
            reference: reference.into_inner(),
        }
    }

    /// The pose task whose reference is the tip orientation at `q` (so φ(q) = 0).
    pub fn at(chain: SpatialChain<N>, q: &VecN<N>) -> Self {
        let reference = chain.tip_pose(q).rotation;
        Self { chain, reference }
    }

    /// The chain.
    pub fn chain(&self) -> &SpatialChain<N> {
        &self.chain
    }

    /// The reference orientation R_ref (world).
    pub fn reference(&self) -> Rotation3<f64> {
        Rotation3::from_matrix_unchecked(self.reference)
    }

    /// φ = log(R R_refᵀ) for the tip rotation R, rad.
    fn error(&self, rotation: &Matrix3<f64>) -> Vector3<f64> {
        log_so3(&(rotation * self.reference.transpose()))
    }

    /// The task-space force dual to ẋ of a wrench on the tip, force F (N) and moment T
    /// (N m) about the tip, world frame: `[F; J_l(φ)ᵀ T]`. `J(q)ᵀ` of it is the generalized
    /// force of the wrench.
    pub fn task_wrench(
        &self,
        q: &VecN<N>,
        force: &Vector3<f64>,
        moment: &Vector3<f64>,
    ) -> SVector<f64, 6> {
        let phi = self.error(&self.chain.tip_pose(q).rotation);
        let m = jl(&phi).transpose() * moment;
        SVector::<f64, 6>::new(force.x, force.y, force.z, m.x, m.y, m.z)
    }

    /// `x = (p, φ)` and `J = [Jv; J_l(φ)⁻¹ Jω]` from the tip pose and the geometric Jacobian.
    fn map(
        &self,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
        jacobian: &SMatrix<f64, 6, N>,
    ) -> (
        SVector<f64, 6>,
        SMatrix<f64, 6, N>,
        Vector3<f64>,
        Matrix3<f64>,
    ) {
        let phi = self.error(rotation);
        let jli = jl_inverse(&phi);
        let mut j = *jacobian;
        let angular = jli * jacobian.fixed_rows::<3>(3);
        j.fixed_rows_mut::<3>(3).copy_from(&angular);
        let x = SVector::<f64, 6>::new(position.x, position.y, position.z, phi.x, phi.y, phi.z);
        (x, j, phi, jli)
    }
}

impl<const N: usize> JointModel<N> for PoseTask<N> {
    #[inline]
    fn mass_matrix(&self, q: &VecN<N>) -> MatN<N> {
        SpatialChain::mass_matrix(&self.chain, q)
    }
    #[inline]
    fn gravity_torque(&self, q: &VecN<N>) -> VecN<N> {
        SpatialChain::gravity_torque(&self.chain, q)
    }
}

/// The tip pose (m = 6); see [`PoseTask`].
impl<const N: usize> ArmModel<N, 6> for PoseTask<N> {
    fn terms(&self, q: &VecN<N>, qd: &VecN<N>) -> ArmTerms<N, 6> {
        let (d, jd) = self.chain.dynamics_with_jacobian_dot(q, qd);
        let (x, jacobian, phi, jli) = self.map(&d.tip.position, &d.tip.rotation, &d.jacobian);
        let xd = jacobian * qd;
        let phi_dot: Vector3<f64> = xd.fixed_rows::<3>(3).into_owned();
        let jw = d.jacobian.fixed_rows::<3>(3);
        let mut jacobian_dot = jd;
        let angular = jli * jd.fixed_rows::<3>(3) + jl_inverse_rate(&phi, &phi_dot) * jw;
        jacobian_dot.fixed_rows_mut::<3>(3).copy_from(&angular);
        ArmTerms {
            x,
            xd,
            jacobian,
            jacobian_dot,
            mass_matrix: d.mass_matrix,
            coriolis: d.coriolis,
            gravity: d.gravity,
            damping: d.damping,
        }
    }
    fn task_position(&self, q: &VecN<N>) -> SVector<f64, 6> {
        let pose = self.chain.tip_pose(q);
        let phi = self.error(&pose.rotation);
        let p = pose.position;
        SVector::<f64, 6>::new(p.x, p.y, p.z, phi.x, phi.y, phi.z)
    }
    fn task_jacobian(&self, q: &VecN<N>) -> SMatrix<f64, 6, N> {
        let pose = self.chain.tip_pose(q);
        self.map(&pose.position, &pose.rotation, &self.chain.tip_jacobian(q))
            .1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ChainParams;
    use crate::model::spatial::{SiteParams, SpatialLink, SpatialParams};

    /// A law written once: the operational-space gravity and task force `Jᵀ(Kp (x* − x) − Kd ẋ)
    /// + g` through the trait, for any N and M.
    fn pd_gravity<const N: usize, const M: usize>(
        model: &impl ArmModel<N, M>,
        q: &VecN<N>,
        qd: &VecN<N>,
        target: &SVector<f64, M>,
    ) -> VecN<N> {
        let t = model.terms(q, qd);
        t.jacobian.transpose() * ((target - t.x) * 100.0 - t.xd * 20.0) + t.gravity
    }

    fn spatial3() -> SpatialParams {
        let link = |pos: [f64; 3], axis: [f64; 3]| SpatialLink {
            name: String::new(),
            pos,
            quat: [0.9, 0.1, -0.2, 0.3],
            joint_pos: [0.01, -0.02, 0.0],
            axis,
            reference: 0.1,
            mass: 1.2,
            com: [0.1, 0.02, 0.05],
            inertia: [0.02, 0.015, 0.01, 0.001, -0.002, 0.0005],
            armature: 0.01,
            damping: 0.2,
        };
        SpatialParams {
            gravity: [0.0, 0.0, -9.81],
            links: vec![
                link([0.0, 0.0, 0.1], [0.0, 0.0, 1.0]),
                link([0.0, 0.08, 0.15], [0.0, 1.0, 0.2]),
                link([0.4, -0.05, 0.0], [0.3, 1.0, 0.0]),
            ],
            tip: SiteParams {
                pos: [0.3, 0.0, 0.0],
                quat: [1.0, 0.0, 0.0, 0.0],
            },
        }
    }

    #[test]
    fn the_planar_terms_are_the_planar_dynamics_bit_for_bit() {
        let chain = PlanarChain::<3>::new(&ChainParams::table1()).expect("valid");
        let (q, qd) = (
            VecN::<3>::new(0.4, 1.1, -0.7),
            VecN::<3>::new(0.3, -0.5, 0.8),
        );
        let t = ArmModel::<3, 2>::terms(&chain, &q, &qd);
        let d = chain.dynamics(&q, &qd);
        assert_eq!(t.x, d.kin.x);
        assert_eq!(t.xd, d.kin.xd);
        assert_eq!(t.jacobian, d.kin.jacobian);
        assert_eq!(t.jacobian_dot, d.kin.jacobian_dot);
        assert_eq!(t.mass_matrix, d.mass_matrix);
        assert_eq!(t.coriolis, d.coriolis);
        assert_eq!(t.gravity, d.gravity);
        assert_eq!(t.damping, d.damping);
        assert_eq!(
            ArmModel::<3, 2>::task_position(&chain, &q),
            chain.tip_position(&q)
        );
        assert_eq!(
            ArmModel::<3, 2>::task_jacobian(&chain, &q),
            chain.jacobian(&q)
        );
        assert_eq!(
            JointModel::<3>::mass_matrix(&chain, &q),
            chain.mass_matrix(&q)
        );
        assert_eq!(
            JointModel::<3>::gravity_torque(&chain, &q),
            chain.gravity_torque(&q)
        );
        // The law written once gives the planar torque computed by hand.
        let target = nalgebra::Vector2::new(1.0, 2.0);
        let by_hand =
            d.kin.jacobian.transpose() * ((target - d.kin.x) * 100.0 - d.kin.xd * 20.0) + d.gravity;
        assert_eq!(pd_gravity(&chain, &q, &qd, &target), by_hand);
    }

    /// The spatial position task: J̇ q̇ is the chain's classical J̇ q̇ (two summation orders of
    /// the same terms: measured 2.8e-17; bound 1e-13 relative), J̇ matches central differences
    /// of J along q̇ (h = 1e-6: truncation ~h² and round-off ~ε/h ≈ 2e-10; measured 1.0e-10;
    /// bound 1e-7, far below the O(|q̇|²) size of J̇'s entries), ẋ = J q̇ matches differences
    /// of x, and the pieces equal the full terms bit for bit.
    #[test]
    fn the_spatial_position_task_is_consistent_with_the_chain_and_with_differences() {
        let chain = SpatialChain::<3>::new(&spatial3()).expect("valid");
        let (q, qd) = (
            VecN::<3>::new(0.3, -0.8, 1.2),
            VecN::<3>::new(0.7, -0.4, 0.9),
        );
        let t = ArmModel::<3, 3>::terms(&chain, &q, &qd);
        let d = chain.dynamics(&q, &qd);
        assert_eq!(t.mass_matrix, d.mass_matrix);
        assert_eq!(t.coriolis, d.coriolis);
        assert_eq!(t.gravity, d.gravity);
        assert_eq!(t.x, d.tip.position);
        assert_eq!(t.x, ArmModel::<3, 3>::task_position(&chain, &q));
        assert_eq!(t.jacobian, ArmModel::<3, 3>::task_jacobian(&chain, &q));
        let jdqd = t.jacobian_dot * qd;
        let err = (jdqd - d.jacobian_dot_qd.fixed_rows::<3>(0)).amax();
        println!("J̇ q̇ vs classical: {err:.1e}");
        assert!(err <= 1e-13 * d.jacobian_dot_qd.amax().max(1.0), "{err}");
        // The angular rows too, through the 6 × N J̇.
        let jd6 = chain.tip_jacobian_dot(&q, &qd);
        assert!((jd6 * qd - d.jacobian_dot_qd).amax() <= 1e-13 * d.jacobian_dot_qd.amax().max(1.0));
        let h = 1e-6;
        let fd =
            (chain.tip_jacobian(&(q + qd * h)) - chain.tip_jacobian(&(q - qd * h))) / (2.0 * h);
        let err = (fd - jd6).amax();
        println!("J̇ vs central differences of J: {err:.1e}");
        assert!(err < 1e-7, "{err}");
        let xfd = (ArmModel::<3, 3>::task_position(&chain, &(q + qd * h))
            - ArmModel::<3, 3>::task_position(&chain, &(q - qd * h)))
            / (2.0 * h);
        assert!((xfd - t.xd).amax() < 1e-7);
        let target = SVector::<f64, 3>::new(0.5, 0.1, 0.4);
        let tau = pd_gravity(&chain, &q, &qd, &target);
        let by_hand = t.jacobian.transpose() * ((target - t.x) * 100.0 - t.xd * 20.0) + t.gravity;
        assert_eq!(tau, by_hand);
    }

    /// The pose task: ẋ = J q̇ matches central differences of x(q) along q̇, and J̇ matches
    /// central differences of J along q̇, at small and large orientation errors (|φ| from
    /// 1e-3, the series branch, to 2.5 rad). h = 1e-6: truncation ~h² times third
    /// derivatives, round-off ~ε/h ≈ 2e-10 (J_l⁻¹ grows like 1/(π − θ)); measured ≤ 1.5e-10
    /// (printed; with the trace-only log map it was 3.9e-8 at 1e-3 rad); bound 1e-8. The task wrench's Jᵀ f is the generalized force of the wrench.
    #[test]
    fn the_pose_task_velocity_and_jacobian_rate_match_differences() {
        let chain = SpatialChain::<3>::new(&spatial3()).expect("valid");
        let (q, qd) = (
            VecN::<3>::new(0.3, -0.8, 1.2),
            VecN::<3>::new(0.7, -0.4, 0.9),
        );
        let r_tip = Rotation3::from_matrix_unchecked(chain.tip_pose(&q).rotation);
        let mut worst: f64 = 0.0;
        for angle in [0.0, 1e-3, 5e-3, 0.3, 1.5, 2.5] {
            let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
            let offset = Rotation3::from_scaled_axis(axis * angle);
            let task = PoseTask::new(chain.clone(), offset.inverse() * r_tip);
            let t = task.terms(&q, &qd);
            let phi = t.x.fixed_rows::<3>(3).norm();
            // The log map against the rotation it inverts: round-off of O(1) products.
            assert!((phi - angle).abs() < 1e-14, "|φ| = {phi} for {angle}");
            assert_eq!(t.x, task.task_position(&q));
            assert!((t.jacobian - task.task_jacobian(&q)).amax() < 1e-15);
            let h = 1e-6;
            let xfd =
                (task.task_position(&(q + qd * h)) - task.task_position(&(q - qd * h))) / (2.0 * h);
            let e_x = (xfd - t.xd).amax();
            let jfd =
                (task.task_jacobian(&(q + qd * h)) - task.task_jacobian(&(q - qd * h))) / (2.0 * h);
            let e_j = (jfd - t.jacobian_dot).amax();
            println!("pose task |φ| = {angle}: ẋ vs differences {e_x:.1e}, J̇ {e_j:.1e}");
            assert!(e_x < 1e-8 && e_j < 1e-8, "{e_x} {e_j} at {angle}");
            worst = worst.max(e_x).max(e_j);
            let (force, moment) = (Vector3::new(1.0, -2.0, 0.5), Vector3::new(0.3, 0.1, -0.4));
            let f = task.task_wrench(&q, &force, &moment);
            let j6 = chain.tip_jacobian(&q);
            let mut w = SVector::<f64, 6>::zeros();
            w.fixed_rows_mut::<3>(0).copy_from(&force);
            w.fixed_rows_mut::<3>(3).copy_from(&moment);
            // J_l⁻ᵀ J_lᵀ = I to round-off (~1e-15 for O(1) entries).
            assert!((t.jacobian.transpose() * f - j6.transpose() * w).amax() < 1e-12);
        }
        println!("pose task worst difference {worst:.1e}");
    }
}
