//! Scenario files: everything one co-simulation run needs, as JSON (unknown fields rejected,
//! every field checked, errors naming the file and the field).
//!
//! - [`schema`]: the JSON schema ([`Scenario`] and its parts) and its defaults.
//! - [`error`]: [`ScenarioError`] and the JSON parsing that names the field path.
//! - [`resolve`]: checking a scenario against its model and building a [`Resolved`] run.
//! - [`cache`]: [`PlantCache`], plant models shared read-only between the cases of a sweep.
//! - [`unknowns`]: the pre-run report of what the controller does not know about the plant.
//! - [`spatial`]: spatial scenarios (a top-level `task`: 3-D position or 6-D pose on a 6- or
//!   7-joint arm) and their resolution.
//! - [`spatial_model`]: the controller's model of a spatial arm (`from-mjcf` or a parameter
//!   file) and its pre-run report, `strict` refusing it.
//!
//! Paths inside a scenario (the plant model, a controller parameter file) are relative to the
//! scenario file's own directory, so a scenario runs the same from any working directory.

pub mod cache;
pub mod criteria;
pub mod error;
pub mod resolve;
pub mod schema;
pub mod spatial;
pub mod spatial_model;
pub mod unknowns;

pub use cache::PlantCache;
pub use error::{ScenarioError, parse_json};
pub use resolve::{MAX_TICKS, Resolved, ResolvedForce};
pub use schema::*;
