//! Controllers in the closed loop: the paper's law on MuJoCo and on the analytic plant
//! (Section III's closed-loop properties), the baseline laws against what their equations
//! predict (docs/controllers.md), and faults during a run (instability, singularity,
//! non-finite torques) stopping it with the time, the state and the reason.
//!
//! One test binary, one module per theme; `common` is what every test binary shares. The
//! registry is process-wide and `baselines` runs every registered law, so no module here may
//! register one of its own (the user's law lives in the `studies` binary). Run one module with
//! `cargo test --release --test control -- baselines::`.

#[path = "../common/mod.rs"]
mod common;

mod baselines;
mod closed_loop;
mod faults;
