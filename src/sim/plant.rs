//! The [`Plant`] trait (what the loop drives) and [`AnalyticPlant`], the analytic model as a
//! plant. The MuJoCo plant is in [`super::mujoco_plant`]; a new plant implements [`Plant`] and
//! needs nothing from MuJoCo or the scenario.

use nalgebra::Vector2;

use crate::mj::MjError;
use crate::model::{PlanarChain, Scheme, State, VecN, step};

/// Where on the arm a force acts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForcePoint {
    /// The end-effector.
    Tip,
    /// A point fixed to a link: `link` (0-based, base to tip) and the point in that link's
    /// frame (m).
    Link {
        /// Link index.
        link: usize,
        /// Point in the link frame, m.
        point: Vector2<f64>,
    },
}

/// A force the environment applies on the robot: where, and the world-frame vector (N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointForce {
    /// Where it acts.
    pub at: ForcePoint,
    /// The force on the robot, world frame, N.
    pub force: Vector2<f64>,
}

/// Why a plant step failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlantError {
    /// MuJoCo reported an error or an instability (it then resets its state).
    #[error(transparent)]
    Mj(#[from] MjError),
    /// The analytic plant's mass matrix stopped being positive definite (a NaN state).
    #[error("analytic plant: the mass matrix is not positive definite (non-finite state)")]
    Analytic,
    /// The plant cannot apply a force at this point (MuJoCo: no body has its centre of mass
    /// there; a scenario's forces always name a body or the tip, and the scenario loader adds
    /// a body at the tip when the model has none, see `mjcf::load_with_tip_body`).
    #[error(
        "the plant cannot apply a force at {at:?}: no body has its centre of mass there (load the model with mjcf::load_with_tip_body to get one at the tip)"
    )]
    NoBodyAt {
        /// The point.
        at: ForcePoint,
    },
    /// The plant has no tip force sensor to read.
    #[error("the plant has no force sensor at the tip")]
    NoSensor,
    /// A spatial plant was given a planar force (`at`) or asked for a planar sensor reading
    /// (`None`): a spatial arm has no plane; its loads are 3-D (`SpatialAnalyticPlant::set_loads`).
    #[error(
        "the plant is a spatial arm: planar forces and sensor readings ({at:?}) have no plane on it; expected 3-D loads (SpatialAnalyticPlant::set_loads)"
    )]
    NotPlanar {
        /// The planar force's point, or `None` for the planar force sensor.
        at: Option<ForcePoint>,
    },
    /// A load names a link the arm does not have.
    #[error("a load acts on link {link} but the arm has links 0 to {}", .links - 1)]
    NoLink {
        /// The link named.
        link: usize,
        /// Links on the arm.
        links: usize,
    },
}

/// A simulated arm the loop can drive: joint torques and external forces in, joint state and
/// sensor readings out.
pub trait Plant<const N: usize> {
    /// Joint angles (rad), base to tip.
    fn q(&self) -> VecN<N>;
    /// Joint velocities (rad/s), base to tip.
    fn qd(&self) -> VecN<N>;
    /// Joint torques (N m) held until changed.
    fn set_torque(&mut self, tau: &VecN<N>);
    /// The joint torques (N m) the plant applies for the torques last set: what its actuators
    /// let through (MuJoCo clamps to `ctrlrange` / `forcerange`), which the log records.
    ///
    /// # Errors
    /// A failure evaluating the actuators.
    fn applied_torque(&mut self) -> Result<VecN<N>, PlantError>;
    /// The external forces acting during the next physics step (replacing the previous ones).
    ///
    /// # Errors
    /// A failure preparing them (e.g. MuJoCo refreshing kinematics).
    fn set_forces(&mut self, forces: &[PointForce]) -> Result<(), PlantError>;
    /// Advances one physics step.
    ///
    /// # Errors
    /// See [`PlantError`].
    fn step(&mut self) -> Result<(), PlantError>;

    /// The force on the robot's tip (N, world frame) as a force sensor at the tip reads it at
    /// the current state.
    ///
    /// # Errors
    /// [`PlantError::NoSensor`] when the plant has none; a failure refreshing it.
    fn tip_force_sensor(&mut self) -> Result<Vector2<f64>, PlantError>;
}

/// The analytic model as the plant, integrated at the physics step with the scheme the plant
/// MJCF selects (RK4, MuJoCo's semi-implicit Euler or its implicit Euler; see
/// [`crate::model::integrate`]). Every external force acts at its point wherever each stage of
/// the scheme puts it (as MuJoCo applies `xfrc_applied` at the body's centre of mass at every
/// RK4 stage). It lacks whatever the analytic model lacks (dry friction, contacts).
#[derive(Debug, Clone)]
pub struct AnalyticPlant<const N: usize> {
    chain: PlanarChain<N>,
    scheme: Scheme,
    state: State<N>,
    tau: VecN<N>,
    f_tip: Vector2<f64>,
    /// Forces on points of links: (link, point in its frame, world force). Capacity reserved
    /// up front, so `set_forces` does not allocate per tick.
    link_forces: Vec<(usize, Vector2<f64>, Vector2<f64>)>,
    dt: f64,
}

/// Forces [`AnalyticPlant`] holds without allocating (the loop applies at most
/// `crate::sim::MAX_FORCES`; more only cost an allocation).
const RESERVED_FORCES: usize = 8;

impl<const N: usize> AnalyticPlant<N> {
    /// The analytic plant in state (q, q̇) with physics step `dt` (s), integrated with RK4.
    pub fn new(chain: PlanarChain<N>, q: &VecN<N>, qd: &VecN<N>, dt: f64) -> Self {
        AnalyticPlant {
            chain,
            scheme: Scheme::Rk4,
            state: State { q: *q, qd: *qd },
            tau: VecN::<N>::zeros(),
            f_tip: Vector2::zeros(),
            link_forces: Vec::with_capacity(RESERVED_FORCES),
            dt,
        }
    }

    /// The same plant integrated with `scheme` (the one the plant model selects).
    pub fn with_scheme(mut self, scheme: Scheme) -> Self {
        self.scheme = scheme;
        self
    }

    /// The integration scheme.
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }
}

impl<const N: usize> Plant<N> for AnalyticPlant<N> {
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
        // The analytic plant has ideal actuators: it applies what it is given.
        Ok(self.tau)
    }

    fn set_forces(&mut self, forces: &[PointForce]) -> Result<(), PlantError> {
        self.f_tip = Vector2::zeros();
        self.link_forces.clear();
        for f in forces {
            match f.at {
                ForcePoint::Tip => self.f_tip += f.force,
                ForcePoint::Link { link, point } => {
                    if link >= N {
                        return Err(PlantError::NoBodyAt { at: f.at });
                    }
                    self.link_forces.push((link, point, f.force));
                }
            }
        }
        Ok(())
    }

    fn tip_force_sensor(&mut self) -> Result<Vector2<f64>, PlantError> {
        // No contacts on the analytic plant: the only tip force is the applied one.
        Ok(self.f_tip)
    }

    fn step(&mut self) -> Result<(), PlantError> {
        let (chain, f_tip, links) = (&self.chain, self.f_tip, &self.link_forces);
        // The generalized force of every point force at the configuration of each stage.
        let ext = |q: &VecN<N>| {
            let mut t = chain.jacobian(q).transpose() * f_tip;
            for &(link, point, f) in links {
                t += chain.point_jacobian(link, point, q).transpose() * f;
            }
            t
        };
        self.state = step(chain, self.scheme, &self.state, self.dt, &self.tau, &ext)
            .ok_or(PlantError::Analytic)?;
        Ok(())
    }
}
