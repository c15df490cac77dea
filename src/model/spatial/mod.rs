//! The controller's own rigid-body model of a spatial arm: a serial chain of hinges about any
//! axes, independent of MuJoCo (the planar chain of `crate::model::chain` is untouched by it).
//!
//! - [`params`]: the physical parameters ([`SpatialParams`], the JSON parameter-file format of
//!   spatial controller models) and their validation.
//! - [`chain`]: [`SpatialChain`]: poses, 6 × N world-aligned Jacobians and classical J̇ q̇ of
//!   any point, and the terms of `M(q) q̈ + C(q, q̇) q̇ + g(q) + b∘q̇ = τ` with the
//!   Christoffel-consistent C (so `Ṁ − 2C` is skew, which the passivity arguments behind the
//!   paper's (23) and (27) need), recursive Newton-Euler inverse dynamics and forward dynamics.
//! - [`integrate`]: one physics step with the schemes MuJoCo offers, as for the planar chain.
//! - [`ik`]: inverse kinematics of the tip site (position or pose) from a seed, damped least
//!   squares with a null-space pull toward the seed and joint limits.
//!
//! Units are SI, angles in rad; `N` (the number of joints) is a compile-time constant and every
//! evaluation uses stack-allocated nalgebra types.

pub mod chain;
pub mod ik;
pub mod integrate;
pub mod params;

pub use chain::{Mat6N, Pose, SpatialChain, SpatialDynamics};
pub use ik::{IkOptions, IkSolution, IkTarget, SpatialIk, SpatialIkError, rotation_vector};
pub use integrate::{step, step_with_forces};
pub use params::{
    DEFAULT_SPATIAL_GRAVITY, SiteParams, SpatialLink, SpatialParamError, SpatialParams,
};
