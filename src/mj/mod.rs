//! The FFI boundary: every `unsafe` line of the crate lives in this module.
//!
//! - `sys`: raw bindgen output over Debian's MuJoCo 2.2.2 headers (private).
//! - [`Model`]: an owned, compiled `mjModel`; loaded from a file or from an XML string through
//!   MuJoCo's virtual file system.
//! - [`Data`]: an owned `mjData` that borrows its model, so data can never outlive it.
//! - `handlers`: MuJoCo's error and warning hooks, routed into [`MjError`].
//!
//! # Lifetimes
//! A [`Data`] borrows its [`Model`], so the borrow checker rejects every program in which data
//! could outlive its model (and with it any use-after-free or double free of the pair). Each
//! `compile_fail` example below differs from its part of this compiling program only in where
//! the model lives or when it is dropped, so it fails for that reason and no other (stable
//! rustdoc does not check the error codes given):
//!
//! ```
//! use cosim::mj::{Data, Model};
//! // 1. Drop the data, then the model.
//! let model = Model::from_xml_str("<mujoco/>").unwrap();
//! let data = Data::new(&model).unwrap();
//! let _ = data.time();
//! drop(data);
//! drop(model);
//! // 2. Return data that borrows a model the caller owns.
//! fn make(model: &Model) -> Data<'_> {
//!     Data::new(model).unwrap()
//! }
//! let model = Model::from_xml_str("<mujoco/>").unwrap();
//! let _ = make(&model).time();
//! // 3. Keep data in an outer variable while its model lives in a scope as long.
//! let model = Model::from_xml_str("<mujoco/>").unwrap();
//! let data;
//! {
//!     data = Data::new(&model).unwrap();
//! }
//! let _ = data.time();
//! ```
//!
//! 1. Dropping (or moving) the model while data still borrows it:
//!
//! ```compile_fail,E0505
//! use cosim::mj::{Data, Model};
//! let model = Model::from_xml_str("<mujoco/>").unwrap();
//! let data = Data::new(&model).unwrap();
//! let _ = data.time();
//! drop(model); // error[E0505]: cannot move out of `model` because it is borrowed
//! drop(data);
//! ```
//!
//! 2. Returning data made from a model that dies with the function:
//!
//! ```compile_fail,E0515
//! use cosim::mj::{Data, Model};
//! fn make() -> Data<'static> {
//!     let model = Model::from_xml_str("<mujoco/>").unwrap();
//!     Data::new(&model).unwrap() // error[E0515]: returns a value referencing a local
//! }
//! let _ = make().time();
//! ```
//!
//! 3. Keeping data in a longer-lived place than its model (the model's line moved into the
//!    block):
//!
//! ```compile_fail,E0597
//! use cosim::mj::{Data, Model};
//! let data;
//! {
//!     let model = Model::from_xml_str("<mujoco/>").unwrap();
//!     data = Data::new(&model).unwrap(); // error[E0597]: `model` does not live long enough
//! }
//! let _ = data.time();
//! ```
//!
//! # Threads
//! [`Model`] is `Send + Sync`: every MuJoCo entry point takes `const mjModel*`, and the methods
//! that change a model take `&mut self`, so a model shared between threads is read-only.
//! [`Data`] is `Send` but not `Sync`: MuJoCo uses the data's internal stack even in query calls,
//! so one data belongs to one thread at a time. Give each worker its own data.
//!
//! # Errors
//! MuJoCo's default error handler prints and calls `exit()`, and its instability check
//! (`mjWARN_BADQACC` and friends) silently resets the data. Both are intercepted: an engine
//! error unwinds out of the C call and is caught at the wrapper boundary as
//! [`MjError::Engine`] (the data is then marked poisoned until [`Data::reset`]), and any warning
//! raised during a step or forward pass becomes [`MjError::Warning`] with MuJoCo's text and the
//! simulation time at which it happened.
//!
//! ## Which methods check the poison flag
//! A poisoned [`Data`] refuses, with [`MjError::Poisoned`] and before looking at its arguments,
//! every method that calls into MuJoCo: [`Data::step`], [`Data::step1`], [`Data::step2`],
//! [`Data::forward`], [`Data::inverse`], [`Data::kinematics`],
//! [`Data::kinematics_and_velocities`], [`Data::rne_post_constraint`],
//! [`Data::mass_matrix_into`], [`Data::jac_site_into`],
//! [`Data::jac_site_full_into`], [`Data::jac_point_into`],
//! [`Data::apply_ft`], [`Data::object_velocity`] and [`Data::object_acceleration`]. Each of them
//! except `mass_matrix_into` (whose `mj_fullM` is not given the data and has no error path)
//! runs its MuJoCo call under the error guard, so an engine error in any of them, such as
//! `mj_applyFT` overflowing a small `<size nstack>`, is returned as [`MjError::Engine`] and
//! poisons the data. Computing on a poisoned state would use MuJoCo's leaked stack mark and
//! half-written derived quantities, so it is refused.
//!
//! Methods that only read or write the data's memory from Rust do not check: the slice accessors
//! ([`Data::qpos`], [`Data::xfrc_applied_mut`], ... and [`Data::sensor`] /
//! [`Data::sensor_by_name`], which are slices of `sensordata`), [`Data::time`],
//! [`Data::set_time`] and [`Data::ncon`]. The arrays stay allocated and valid as memory, so
//! reading a poisoned state's numbers (for example to report them) is harmless; they are simply
//! not a consistent state. [`Data::reset`] (`mj_resetData`, which has no error path) clears the
//! flag.
#![allow(unsafe_code)]

mod data;
mod handlers;
mod model;
pub(crate) mod sys;

pub use data::Data;
pub use model::{Integrator, JointKind, Model, ObjKind};

/// Errors raised by the MuJoCo wrapper.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MjError {
    /// The shared library and the headers the crate was built against differ.
    #[error(
        "MuJoCo library version {library} does not match the headers the harness was built with ({header}); rebuild against the installed libmujoco-dev"
    )]
    VersionMismatch {
        /// `mj_version()`.
        library: i32,
        /// `mjVERSION_HEADER`.
        header: i32,
    },
    /// The XML could not be read, parsed or compiled; `message` is MuJoCo's own text (with line).
    #[error("cannot load MJCF model {source_name}: {message}")]
    Load {
        /// The file path or in-memory name.
        source_name: String,
        /// MuJoCo's error text.
        message: String,
    },
    /// A named body, site, joint, ... does not exist.
    #[error("no {kind} named '{name}' in the model; the model has: {}", if available.is_empty() { "none".to_string() } else { available.join(", ") })]
    NameNotFound {
        /// Object kind ("body", "site", ...).
        kind: &'static str,
        /// The name asked for.
        name: String,
        /// The names of that kind that do exist.
        available: Vec<String>,
    },
    /// An object id is outside `0..count`.
    #[error("{kind} id {id} is out of range (the model has {count})")]
    IdOutOfRange {
        /// Object kind.
        kind: &'static str,
        /// The id given.
        id: usize,
        /// Number of objects of that kind.
        count: usize,
    },
    /// A buffer passed to the wrapper has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    LengthMismatch {
        /// Which buffer.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// MuJoCo called `mju_error`; the data may be inconsistent and is poisoned until reset.
    #[error("MuJoCo error: {0}")]
    Engine(String),
    /// MuJoCo raised a warning during a call (for example a NaN/Inf/huge value in qacc, after which
    /// MuJoCo resets the data); the run cannot continue faithfully.
    #[error("MuJoCo warning at t = {time:.4} s ({kind}): {message}")]
    Warning {
        /// Warning kind (`BADQACC`, ...).
        kind: &'static str,
        /// Simulation time when the failing call started.
        time: f64,
        /// MuJoCo's warning text.
        message: String,
    },
    /// A previous engine error left this data inconsistent.
    #[error(
        "this MuJoCo data was poisoned by an earlier engine error; call reset() before using it"
    )]
    Poisoned,
}

/// `mj_versionString()`, e.g. "2.2.2".
pub fn version_string() -> String {
    model::version_string()
}
