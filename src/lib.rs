//! `cosim`: a co-simulation harness that runs a model-based task-space impedance controller with
//! null-space compliance (the redundant planar arm of the reference paper) against MuJoCo 2.2.
//!
//! Data flows one way: scenario → plant + controller → loop → log → outputs.
//!
//! - [`mj`] owns every `unsafe` line: the bindgen FFI, the safe [`mj::Model`] / [`mj::Data`]
//!   wrapper and the error/warning handlers.
//! - [`mjcf`] reads an analytic parameter set out of a loaded MJCF planar chain (the adapter
//!   beside the wrapper).
//! - [`analytic`] is the controller's own rigid-body model; it never touches MuJoCo.
#![deny(unsafe_code)]

pub mod analytic;
pub mod mj;
pub mod mjcf;

