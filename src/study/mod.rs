//! Studies: runs of one scenario arranged to answer a question.
//!
//! - [`verify`]: the analytic model against MuJoCo, term by term and open-loop.
//! - [`spatial_verify`]: the same for spatial arms (the spatial chain of `model::spatial`);
//!   [`spatial_inspect`]: every quantity at one state.
//! - [`perturb`]: in-memory changes of the plant or of the controller's model (the mismatch);
//!   [`spatial_perturb`]: the same in 3-D for spatial arms.
//! - [`analysis`]: the realized impedance and the null-space audit (extra probe runs).
//! - [`sweep`]: a grid of variations run in parallel, journaled, merged and reported.
//! - [`margin`]: how far one parameter can move before a criterion stops holding.
//! - [`compare`]: the leaderboard of control laws (margins and Monte-Carlo success).
//! - [`benchmark`]: the versioned robustness suite and its leaderboard.
//! - [`parameters`]: the registry of what a study can vary; `base`: the planar or spatial
//!   scenario a margin search or a sweep varies, and one case run on it.

pub mod analysis;
pub(crate) mod base;
pub mod benchmark;
pub mod compare;
pub mod margin;
pub mod margin_report;
pub mod parameters;
pub mod perturb;
pub mod spatial_inspect;
pub mod spatial_perturb;
pub mod spatial_verify;
pub mod sweep;
pub mod verify;

/// Most worker threads a study may ask for, per core: beyond a few per core threads only
/// contend (each case is CPU-bound), and a mistyped count (`--threads 18446744073709551615`)
/// would otherwise try to spawn them all.
pub const THREADS_PER_CORE: usize = 8;

/// Refuses a scenario with `variants` for a study that runs one scenario per case (`study`:
/// `sweep`, `margin`, `compare`): its cases run the scenario's own forces, so the variants
/// would be dropped without a word (issue 21: on force-levels.json every margin run had no
/// force at all).
///
/// # Errors
/// [`crate::invalid::Invalid`] naming the file, the count and what to do instead.
pub fn check_no_variants(
    scenario: &crate::scenario::Scenario,
    path: &std::path::Path,
    study: &str,
) -> Result<(), crate::invalid::Invalid> {
    if scenario.variants.is_empty() {
        return Ok(());
    }
    Err(crate::invalid::Invalid(format!(
        "{}: the scenario has {} variants; a {study} runs one scenario per case (remove `variants`, or give each variant's forces as its own scenario)",
        path.display(),
        scenario.variants.len()
    )))
}

/// Checks a `--threads` count against the machine: at least 1, at most
/// [`THREADS_PER_CORE`] × the cores.
///
/// # Errors
/// [`crate::invalid::Invalid`] naming the value and the allowed range.
pub fn check_threads(threads: Option<usize>) -> Result<(), crate::invalid::Invalid> {
    let Some(t) = threads else { return Ok(()) };
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let most = THREADS_PER_CORE * cores;
    if t == 0 || t > most {
        return Err(crate::invalid::Invalid(format!(
            "--threads {t}: expected 1 to {most} worker threads ({THREADS_PER_CORE} per core, {cores} cores)"
        )));
    }
    Ok(())
}
