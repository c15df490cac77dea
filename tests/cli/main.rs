//! The command line and its inputs: the bad-input corpus (every input a user touches, each
//! wrong in one way), hostile inputs (numbers too large to hold, files that are not files,
//! journals that no longer match), hostile studies (disable flags, studies that would
//! present a wrong answer as valid), all through the real `cosim` binary and judged by
//! `common::Run::rejects`; `cosim --help`, which must list what the registry holds; and the
//! documentation's commands and links (`docs`).
//!
//! One test binary, one module per theme; `common` is what every test binary shares. Every
//! case works in its own temporary directory (`common::Case`, named after the case), so the
//! modules run side by side. The registry is process-wide and `cli_help` compares it with the
//! binary's help, so no module here may register a law of its own. Run one module with
//! `cargo test --release --test cli -- hostile_inputs::`.

#[path = "../common/mod.rs"]
mod common;

mod bad_inputs;
mod cli_help;
mod docs;
mod hostile_inputs;
mod hostile_studies;
