//! [`SpatialAnalyticPlant`]: the analytic spatial chain ([`SpatialChain`]) as a plant, the
//! spatial counterpart of [`super::AnalyticPlant`]: joint torques in, joint state out,
//! integrated at the physics step with the scheme the plant MJCF selects (RK4, MuJoCo's
//! semi-implicit Euler or its implicit Euler; `crate::model::spatial::integrate`).
//!
//! External loads are 3-D [`SpatialLoad`]s (a force and a moment at the tip or at a point of a
//! link), set with [`SpatialAnalyticPlant::set_loads`]; each acts through the 6 × N Jacobian of
//! its point wherever each stage of the scheme puts it, as MuJoCo applies `xfrc_applied` at
//! every RK4 stage. The [`Plant`] trait's planar forces have no plane to live in on a spatial
//! arm: `set_forces` with a force and `tip_force_sensor` are refused with
//! [`PlantError::NotPlanar`] (the loop gains 3-D forces with the spatial scenarios, issue 23).
//!
//! [`SpatialPlant`] is what a spatial loop drives: the joint-space half of [`Plant`] plus 3-D
//! loads and a 6-axis tip wrench sensor. It is implemented here by [`SpatialAnalyticPlant`] and
//! by MuJoCo in [`super::spatial_mujoco_plant`].

use nalgebra::{Vector2, Vector3, Vector6};

use super::plant::{Plant, PlantError, PointForce};
use crate::model::spatial::{SpatialChain, step_with_forces};
use crate::model::{Scheme, State, VecN};

/// Where on a spatial arm a load acts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpatialPoint {
    /// The tip site.
    Tip,
    /// A point fixed to a link: `link` (0-based, base to tip) and the point in that link's
    /// frame (m).
    Link {
        /// Link index.
        link: usize,
        /// Point in the link frame, m.
        point: Vector3<f64>,
    },
}

/// A load the environment applies on a spatial arm: where, the world-frame force (N) and the
/// world-frame moment (N m) about that point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialLoad {
    /// Where it acts.
    pub at: SpatialPoint,
    /// Force on the robot, world frame, N.
    pub force: Vector3<f64>,
    /// Moment on the robot about the point, world frame, N m.
    pub torque: Vector3<f64>,
}

/// A simulated spatial arm a loop can drive: the joint-space methods of [`Plant`] (q, q̇,
/// `set_torque`, `applied_torque`, `step`; its planar `set_forces` with a force and
/// `tip_force_sensor` are refused with [`PlantError::NotPlanar`]), 3-D loads and a 6-axis
/// wrench sensor at the tip site.
///
/// Conventions (world frame, SI): a wrench is `[force (N); moment (N m)]`, the moment taken
/// about the point the load acts at, the same row order as the 6 × N Jacobians of
/// [`SpatialChain`] (linear rows first), so that a wrench `w` ON the robot at a point with
/// Jacobian `J` adds `Jᵀ w` to the joint torques, and the paper's load torque is
/// `τe = −Jᵀ w` (7).
pub trait SpatialPlant<const N: usize>: Plant<N> {
    /// The loads acting during the next physics steps (replacing the previous ones; nothing
    /// allocates for up to 8 loads).
    ///
    /// # Errors
    /// [`PlantError::NoLink`] for a link past the last one; a plant-specific failure.
    fn set_loads(&mut self, loads: &[SpatialLoad]) -> Result<(), PlantError>;

    /// The wrench the environment applies ON the robot at the tip site, `[force (N); moment
    /// about the tip site (N m)]` in the world frame, as a 6-axis force-torque sensor between
    /// the last link and a weightless tool reads it at the current state (loads elsewhere on
    /// the arm are not in it).
    ///
    /// # Errors
    /// [`PlantError::NoSensor`] when the plant has none; a failure refreshing it.
    fn tip_wrench_sensor(&mut self) -> Result<Vector6<f64>, PlantError>;
}

/// Loads [`SpatialAnalyticPlant`] holds without allocating (more only cost an allocation).
const RESERVED_LOADS: usize = 8;

/// The analytic spatial chain as the plant; see the module docs. It lacks whatever the
/// analytic chain lacks (dry friction, joint limits, contacts, off-arm bodies).
#[derive(Debug, Clone)]
pub struct SpatialAnalyticPlant<const N: usize> {
    chain: SpatialChain<N>,
    scheme: Scheme,
    state: State<N>,
    tau: VecN<N>,
    /// Tip wrench `[force; moment]`, world frame.
    tip: Vector6<f64>,
    /// Loads on points of links: (link, point in its frame, `[force; moment]`). Capacity
    /// reserved up front, so `set_loads` does not allocate per tick.
    link_loads: Vec<(usize, Vector3<f64>, Vector6<f64>)>,
    dt: f64,
}

impl<const N: usize> SpatialAnalyticPlant<N> {
    /// The plant in state (q, q̇) with physics step `dt` (s), integrated with RK4.
    pub fn new(chain: SpatialChain<N>, q: &VecN<N>, qd: &VecN<N>, dt: f64) -> Self {
        SpatialAnalyticPlant {
            chain,
            scheme: Scheme::Rk4,
            state: State { q: *q, qd: *qd },
            tau: VecN::<N>::zeros(),
            tip: Vector6::zeros(),
            link_loads: Vec::with_capacity(RESERVED_LOADS),
            dt,
        }
    }

    /// The same plant integrated with `scheme` (the one the plant model selects, see
    /// `crate::mjcf::analytic_scheme`).
    pub fn with_scheme(mut self, scheme: Scheme) -> Self {
        self.scheme = scheme;
        self
    }

    /// The integration scheme.
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }

    /// The chain it integrates.
    pub fn chain(&self) -> &SpatialChain<N> {
        &self.chain
    }

    /// The loads acting during the next physics steps (replacing the previous ones).
    ///
    /// # Errors
    /// [`PlantError::NoLink`] for a link past the last one.
    pub fn set_loads(&mut self, loads: &[SpatialLoad]) -> Result<(), PlantError> {
        self.tip = Vector6::zeros();
        self.link_loads.clear();
        for l in loads {
            let w = Vector6::new(
                l.force.x, l.force.y, l.force.z, l.torque.x, l.torque.y, l.torque.z,
            );
            match l.at {
                SpatialPoint::Tip => self.tip += w,
                SpatialPoint::Link { link, point } => {
                    if link >= N {
                        return Err(PlantError::NoLink { link, links: N });
                    }
                    self.link_loads.push((link, point, w));
                }
            }
        }
        Ok(())
    }

    /// The tip wrench `[force; moment]` (world frame) the loads put on the tip: what an ideal
    /// 6-axis sensor at the tip reads on this contact-free plant.
    pub fn tip_wrench(&self) -> Vector6<f64> {
        self.tip
    }
}

impl<const N: usize> SpatialPlant<N> for SpatialAnalyticPlant<N> {
    fn set_loads(&mut self, loads: &[SpatialLoad]) -> Result<(), PlantError> {
        SpatialAnalyticPlant::set_loads(self, loads)
    }

    fn tip_wrench_sensor(&mut self) -> Result<Vector6<f64>, PlantError> {
        // No contacts on the analytic plant: the only tip wrench is the applied one.
        Ok(self.tip)
    }
}

impl<const N: usize> Plant<N> for SpatialAnalyticPlant<N> {
    fn q(&self) -> VecN<N> {
        self.state.q
    }

    fn qd(&self) -> VecN<N> {
        self.state.qd
    }

    fn set_torque(&mut self, tau: &VecN<N>) {
        self.tau = *tau;
    }

    fn applied_torque(&mut self) -> Result<VecN<N>, PlantError> {
        // Ideal actuators: the plant applies what it is given.
        Ok(self.tau)
    }

    fn set_forces(&mut self, forces: &[PointForce]) -> Result<(), PlantError> {
        match forces.first() {
            None => self.set_loads(&[]),
            Some(f) => Err(PlantError::NotPlanar { at: Some(f.at) }),
        }
    }

    fn step(&mut self) -> Result<(), PlantError> {
        let (chain, tip, links) = (&self.chain, self.tip, &self.link_loads);
        let free = tip == Vector6::zeros() && links.is_empty();
        // The generalized force of every load at the configuration of each stage.
        let ext = |q: &VecN<N>| {
            let mut t = chain.tip_jacobian(q).transpose() * tip;
            for &(link, point, w) in links {
                if let Some(j) = chain.point_jacobian(link, &point, q) {
                    t += j.transpose() * w;
                }
            }
            t
        };
        let next = if free {
            crate::model::spatial::step(chain, self.scheme, &self.state, self.dt, &self.tau)
        } else {
            step_with_forces(chain, self.scheme, &self.state, self.dt, &self.tau, &ext)
        };
        self.state = next.ok_or(PlantError::Analytic)?;
        Ok(())
    }

    fn tip_force_sensor(&mut self) -> Result<Vector2<f64>, PlantError> {
        Err(PlantError::NotPlanar { at: None })
    }
}
