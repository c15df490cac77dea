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
//! The task dimension is the const parameter `M`. A 6-D pose task (m = 6) needs an orientation
//! error whose rate is exactly the task velocity (issue 23); it is not a position, so it is not
//! implemented here: its Jacobian is the full 6 × N [`SpatialChain::dynamics`] gives.

use nalgebra::{SMatrix, SVector};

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
}
