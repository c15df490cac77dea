//! Outputs and reliability: outputs that never lie (interrupted runs, full disks, stale
//! locks), outputs an input cannot turn against the user (pages, links, FIFOs, overwrites),
//! bit-identical results run to run and across thread counts, the probe runs' own time series,
//! and `report.html` in a real browser with the network denied.
//!
//! One test binary, one module per theme; `common` is what every test binary shares. Every
//! case works in its own temporary directory, so the modules run side by side. Run one module
//! with `cargo test --release --test outputs -- interrupted::`.

#[path = "../common/mod.rs"]
mod common;

mod determinism;
mod hostile_outputs;
mod interrupted;
mod probe_logs;
mod report_browser;
