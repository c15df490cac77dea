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

pub mod control;
pub mod cosim;
pub mod fixtures;
pub mod forces;
pub mod io;
pub mod mj;
pub mod mjcf;
pub mod model;
pub mod output;
pub mod record;
pub mod report;
pub mod runner;
pub mod scenario;
pub mod sim;
pub mod study;

/// Runs `$body` with the const generic `$N` set to the runtime chain size `$n` (2 to 6 links);
/// anything else evaluates `$other`.
#[macro_export]
macro_rules! with_chain_size {
    ($n:expr, $N:ident => $body:expr, _ => $other:expr) => {
        match $n {
            2 => {
                const $N: usize = 2;
                $body
            }
            3 => {
                const $N: usize = 3;
                $body
            }
            4 => {
                const $N: usize = 4;
                $body
            }
            5 => {
                const $N: usize = 5;
                $body
            }
            6 => {
                const $N: usize = 6;
                $body
            }
            _ => $other,
        }
    };
}
