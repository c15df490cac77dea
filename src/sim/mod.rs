//! The simulation: a [`Plant`] and a [`Controller`](crate::control::Controller) joined by
//! stages, stepped by [`simulate`].
//!
//! ```text
//!            ┌──────────────── stepping::simulate (one control tick) ────────────────┐
//!  plant ──▶ safety::finite_state ──▶ sensing::Sensing ──▶ Controller::tick ──▶       │
//!    ▲        (true q, q̇, forces)     (noise, sensor/      (its own model)             │
//!    │                                  observer, ξ input)                             │
//!    │       safety::Workspace ──▶ actuation::Actuation ──▶ record (channels → sink) ──┘
//!    └──────────── Plant::set_torque, set_forces, step × control_every ◀──────────────┘
//! ```
//!
//! - [`plant`]: the [`Plant`] trait, force points, and [`AnalyticPlant`].
//! - [`mujoco_plant`]: [`MujocoPlant`], the only plant that knows MuJoCo ids.
//! - [`spatial_plant`]: the [`SpatialPlant`] trait (what a spatial loop drives) and
//!   [`SpatialAnalyticPlant`], the analytic spatial chain as a plant, with 3-D loads.
//! - [`spatial_mujoco_plant`]: [`SpatialMujocoPlant`], MuJoCo as a spatial plant (3-D loads,
//!   a 6-axis force-torque sensor at the tip).
//! - [`spatial_sensing`]: [`SpatialSensing`], noise and the tip wrench source (exact, the
//!   6-axis sensor, the observer) on a spatial arm.
//! - [`sensing`], [`actuation`], [`safety`]: one stage each.
//! - [`stepping`]: the loop, [`simulate`].
//! - [`spatial_stepping`]: the spatial loop, [`simulate_spatial`] (3-D loads, an m = 3 or 6
//!   task).
//! - [`snapshots`]: the arm and its forces at chosen moments, for pictures and the animation.

pub mod actuation;
pub mod mujoco_plant;
pub mod plant;
mod row_log;
pub mod safety;
pub mod sensing;
pub mod snapshots;
pub mod spatial_mujoco_plant;
pub mod spatial_plant;
pub mod spatial_sensing;
pub mod spatial_stepping;
pub mod stepping;

pub use actuation::Actuation;
pub use mujoco_plant::{ForceSensor, MujocoPlant};
pub use plant::{AnalyticPlant, ForcePoint, Plant, PlantError, PointForce};
pub use safety::Workspace;
pub use sensing::{FilterForce, ForceSource, NoiseLevels, Sensing};
pub use snapshots::{Snapshot, Snapshots, snapshot_times};
pub use spatial_mujoco_plant::{SpatialMujocoPlant, SpatialPlantSetupError, TorqueInput};
pub use spatial_plant::{SpatialAnalyticPlant, SpatialLoad, SpatialPlant, SpatialPoint};
pub use spatial_sensing::{
    SpatialMeasurement, SpatialNoise, SpatialSenseError, SpatialSensing, SpatialTruth, WrenchSource,
};
pub use spatial_stepping::{
    MAX_LOADS, SpatialAppliedLoad, SpatialLoopSetup, SpatialOutcome, SpatialReference,
    SpatialSnapshots, SpatialStages, TaskChannels, TaskGeometry, TaskKinematics, simulate_spatial,
};
pub use stepping::{
    Abort, AppliedForce, LoopError, LoopSetup, MAX_FORCES, Outcome, Reference, Stages, simulate,
};
