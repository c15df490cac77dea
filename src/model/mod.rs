//! The controller's own rigid-body model of the arm: a planar serial chain of hinges (all axes
//! along +z, world plane x-y), independent of MuJoCo.
//!
//! - [`params`]: the physical parameters (Table I, or a JSON file) and their validation.
//! - [`chain`]: kinematics (x, J, J̇ of the tip and of any point on a link) and the terms of the
//!   dynamics (7), `M(q) q̈ + C(q, q̇) q̇ + g(q) + b∘q̇ = τ + Jᵀ f`, with `f` the force applied ON
//!   the robot at the tip and C in Christoffel form so that `Ṁ − 2C` is skew-symmetric.
//! - [`integrate`]: forward simulation of the same model with the schemes MuJoCo offers (RK4,
//!   semi-implicit Euler, implicit), for the analytic plant and checks against MuJoCo.
//! - [`ik`]: inverse kinematics of the tip with fixed distal angles and an elbow branch.
//! - [`spatial`]: the spatial (3-D) serial chain of hinges about any axes, its parameters and
//!   integrators.
//! - [`arm`]: [`ArmModel`], one trait over both chains for what a model-based law asks of the
//!   controller's model, with the task dimension as a parameter (2 planar, 3 spatial position).
//! - [`spd`]: a fixed-size Cholesky factorisation for M and the controller's small SPD matrices.
//!
//! Units are SI, angles in rad; `N` (the number of joints) is a compile-time constant so every
//! evaluation uses stack-allocated nalgebra types.

pub mod arm;
pub mod chain;
pub mod ik;
pub mod integrate;
pub mod params;
pub mod spatial;
pub mod spd;

pub use arm::{ArmModel, ArmTerms, JointModel, PoseTask};
pub use chain::{Dynamics, Kinematics, Mat2N, MatN, PlanarChain, VecN};
pub use ik::{Elbow, IkError, inverse_kinematics};
pub use integrate::{Scheme, State, rk4_step, step};
pub use params::{ChainParams, LinkParams, ParamError};
pub use spd::SpdFactor;
