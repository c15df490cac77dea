//! Models and MuJoCo agreement: the analytic planar model read out of MJCF (`mjcf`, `model`)
//! against MuJoCo 2.2.2 (`mj`), the safe wrapper itself, the plant models shipped in models/,
//! plants in any plane and with actuators, the pre-run report of what the controller's model
//! lacks, `verify`, and randomised properties of the model, the controller and the scenario
//! parser. These are the numbers every closed-loop result rests on: if the analytic model and
//! MuJoCo disagree here, nothing downstream means anything.
//!
//! One test binary, one module per theme (each module's header says what it tests and why);
//! `common` is what every test binary shares. Run one module with
//! `cargo test --release --test plant -- actuators::`.

#[path = "../common/mod.rs"]
mod common;

mod actuators;
mod analytic_vs_mujoco;
mod mj_wrapper;
mod models;
mod planes;
mod plant_paths;
mod plant_report;
mod properties;
mod verify_scaling;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use cosim::scenario::{Resolved, Scenario, ScenarioError};
use cosim::study::verify::VerifyReport;

/// planar3.xml with `edit` applied to its text (the edit must change it), written to a
/// directory of its own (`<temp>/cosim-arm-<pid>-<n>-<name>`, `n` counting the calls in this
/// process, so two tests never share a file); returns the file's path.
fn planar3_edited(name: &str, edit: impl FnOnce(String) -> String) -> PathBuf {
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let text = common::planar3_text();
    let edited = edit(text.clone());
    assert_ne!(edited, text, "{name}: the edit must change the model");
    let n = CALLS.fetch_add(1, Ordering::Relaxed);
    let d = common::temp_path("arm", &format!("{n}-{name}"));
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join("arm.xml");
    std::fs::write(&p, edited).unwrap();
    p
}

/// planar3.xml with every `from` (which must occur) replaced by `to`, as [`planar3_edited`].
fn planar3_replaced(name: &str, from: &str, to: &str) -> PathBuf {
    planar3_edited(name, |t| {
        assert!(t.contains(from), "planar3.xml has no {from:?}");
        t.replace(from, to)
    })
}

/// The paper scenario on `model`, `duration` s, without the analysis probes, with `edit`,
/// resolved.
fn paper_on(
    model: &Path,
    duration: f64,
    edit: impl FnOnce(&mut Scenario),
) -> Result<Resolved, ScenarioError> {
    let (mut s, p) = common::paper(duration);
    edit(&mut s);
    s.resolve(&p, Some(model))
}

/// Prints a `verify` report, a row per check, and what the analytic model leaves out.
fn print_report(r: &VerifyReport) {
    println!("verify {}:", r.model);
    for c in &r.checks {
        println!(
            "  {:<34} max|Δ| {:.3e} (tol {:.0e}) {}",
            c.quantity,
            c.max_abs,
            c.tolerance,
            if c.pass { "pass" } else { "FAIL" }
        );
    }
    for u in &r.unmodelled {
        println!("  unmodelled: {} {} = {}", u.joint, u.property, u.value);
    }
}

/// Prints a `verify` report and asserts that every check passed.
fn assert_all_pass(r: &VerifyReport) {
    print_report(r);
    for c in &r.checks {
        assert!(
            c.pass,
            "{}: {}: {} > {}",
            r.model, c.quantity, c.max_abs, c.tolerance
        );
    }
    assert!(r.pass);
}
