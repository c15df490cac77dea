//! `cosim`: a co-simulation harness that runs model-based controllers of a redundant planar arm
//! against MuJoCo 2.2 and shows how they behave when the plant is not what the controller
//! believes. A controller computes its torques from its own analytic model, never from MuJoCo's.
//!
//! # Data flow
//!
//! ```text
//!  scenario/ ──resolve──▶ Resolved ──▶ cosim (glue) ──▶ sim::simulate ──rows──▶ record/ sinks ──▶ io/
//!  (JSON schema,          (model,       builds the       (the loop: plant,       (CSV stream,         (summary,
//!   checks, cache)         chains,       plant, the       sensing, controller,    metrics, figure      figures)
//!                          forces)       controller       actuation, safety)      copy)
//!                                        and stages
//!        mj/ + mjcf.rs ──▶ sim::MujocoPlant          control::Controller ◀── model/ (the analytic chain)
//! ```
//!
//! - [`scenario`]: the JSON schema, its checks against the model and the plant-model cache.
//! - [`mj`] owns every `unsafe` line: the bindgen FFI, the safe [`mj::Model`] / [`mj::Data`]
//!   wrapper and the error/warning handlers. [`mjcf`] reads an analytic parameter set out of a
//!   loaded MJCF planar chain (the adapter beside the wrapper).
//! - [`model`]: the controllers' own rigid-body model (kinematics, dynamics, integrators, IK);
//!   it never touches MuJoCo.
//! - [`control`]: the [`control::Controller`] trait, what controllers share, and one folder per
//!   controller (the paper's in [`control::paper`]).
//! - [`sim`]: the [`sim::Plant`] trait and plants, the stages (sensing, actuation, safety) and
//!   the loop [`sim::simulate`]; [`cosim`] builds them from a resolved scenario.
//! - [`record`]: channels declared and written by the same function, and the sinks rows go to.
//! - [`io`]: the summary, the figures and the files of a run.
//! - [`study`]: verify, perturbations, analysis and sweeps; [`runner`]: `cosim run`;
//!   [`spatial_run`]: `cosim run` on a spatial scenario.
//! - [`forces`]: external force profiles.
//! - [`cli`]: the command line (argument parsing, progress bars, the benchmark); `src/bin/cosim.rs`
//!   is `cli::main`, and a user's binary that registers its own laws is the same.
//!
//! # Your own law
//!
//! [`prelude`] holds what a law needs: implement [`control::Controller`], describe it with a
//! [`control::Law`] entry whose [`control::LawFactory`] builds it from a [`control::LawContext`]
//! (the controller's own model, the initial state, the scenario's `controller` section),
//! [`control::register`] it, and call [`cli::main`] (`examples/computed_torque/`).
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod cli;
pub mod control;
pub mod cosim;
#[doc(hidden)]
pub mod fixtures;
pub mod forces;
pub mod invalid;
pub mod io;
pub mod mj;
pub mod mjcf;
pub mod model;
pub mod prelude;
pub mod record;
pub mod runner;
pub mod scenario;
pub mod sim;
pub mod spatial_run;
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

/// Runs `$body` with the const generic `$N` set to the runtime hinge count `$n` of a spatial
/// arm (1 to 7); anything else evaluates `$other`.
#[macro_export]
macro_rules! with_spatial_size {
    ($n:expr, $N:ident => $body:expr, _ => $other:expr) => {
        match $n {
            1 => {
                const $N: usize = 1;
                $body
            }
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
            7 => {
                const $N: usize = 7;
                $body
            }
            _ => $other,
        }
    };
}
