//! `cosim verify` and `cosim inspect`'s printed reports: the planar and the spatial verify, one
//! table of checks.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;

use crate::study::verify::{self, VerifyOptions, VerifyReport};

pub(super) fn fmt_vec(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:>14.9}"))
        .collect::<Vec<_>>()
        .join(" ")
}

pub(super) fn run_verify(opts: VerifyOptions, model: PathBuf, json: bool) -> Result<ExitCode> {
    let r = verify::verify(&model, &opts)?;
    if json {
        outln!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        print_verify(&r);
    }
    Ok(if r.pass {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

pub(super) fn run_spatial_verify(
    model: &std::path::Path,
    opts: &crate::study::spatial_verify::SpatialVerifyOptions,
    json: bool,
) -> Result<ExitCode> {
    if opts.states > verify::MAX_STATES {
        anyhow::bail!(
            "--states {}: at most {} random states",
            opts.states,
            verify::MAX_STATES
        );
    }
    let r = crate::study::spatial_verify::verify_spatial(model, opts)?;
    if json {
        outln!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        outln!(
            "verify {} (spatial) — MuJoCo {}, {} hinges ({}), {} random states (seed {}); trajectories at dt = {} s (the model selects {})",
            r.model,
            r.mujoco_version,
            r.joints.len(),
            r.joints.join(", "),
            r.states,
            r.seed,
            r.timestep,
            r.integrator
        );
        print_checks(&r.checks);
        if !r.off_chain.is_empty() || !r.unmodelled.is_empty() {
            outln!("\nMuJoCo simulates what the arm's analytic model does not include:");
            for o in &r.off_chain {
                outln!("  - {} '{}': {}", o.kind, o.name, o.what);
            }
            for u in &r.unmodelled {
                outln!("  - joint '{}': {} = {}", u.joint, u.property, u.value);
            }
        }
        outln!(
            "\n{}",
            if r.pass {
                "all checks passed"
            } else {
                "SOME CHECKS FAILED"
            }
        );
    }
    Ok(if r.pass {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn print_checks(checks: &[verify::Check]) {
    outln!(
        "{:<34} {:>12} {:>12} {:>10}  {:<6} result",
        "quantity",
        "max |Δ|",
        "max rel",
        "tolerance",
        "unit"
    );
    for c in checks {
        outln!(
            "{:<34} {:>12.3e} {:>12.3e} {:>10.0e}  {:<6} {}",
            c.quantity,
            c.max_abs,
            c.max_rel,
            c.tolerance,
            c.unit,
            if c.pass { "pass" } else { "FAIL" }
        );
        if let Some(note) = &c.note {
            outln!("    ({note})");
        }
    }
}

fn print_verify(r: &VerifyReport) {
    outln!(
        "verify {} — MuJoCo {}, {} joints, {} random states (seed {}); trajectory: {} at dt = {} s for {} s (the model selects {}){}",
        r.model,
        r.mujoco_version,
        r.joints,
        r.states,
        r.seed,
        r.integrators_checked.join(" and "),
        r.timestep,
        r.trajectory_duration,
        r.integrator,
        match &r.tip_body_added {
            Some(b) =>
                format!("; tip force through zero-mass body '{b}' added at the tip in memory"),
            None => String::new(),
        }
    );
    print_checks(&r.checks);
    if !r.causes.is_empty() {
        outln!("\nA check failed; likely causes:");
        for c in &r.causes {
            outln!("  - {c}");
        }
    }
    if !r.plant_features.is_empty() && r.causes.is_empty() {
        outln!("\nMuJoCo simulates what the analytic model lacks:");
        for u in &r.plant_features {
            outln!("  - {u}");
        }
    }
    if let Some(name) = &r.controller_model {
        outln!("\ncontroller model {name} vs plant {}:", r.model);
        outln!(
            "{:<8} {:<24} {:>26} {:>26}",
            "item",
            "parameter",
            "controller",
            "plant"
        );
        for p in &r.param_diff {
            outln!(
                "{:<8} {:<24} {:>26} {:>26}{}",
                p.item,
                p.parameter,
                p.controller,
                p.plant,
                if p.differs { "  ≠" } else { "" }
            );
        }
    }
    outln!(
        "\n{}",
        if r.pass {
            "all checks passed"
        } else {
            "SOME CHECKS FAILED"
        }
    );
}

/// `cosim inspect --spatial`: the spatial inspect report, printed or as JSON.
pub(super) fn run_spatial_inspect(
    model: &std::path::Path,
    (tip_site, base_body): (String, Option<String>),
    controller: &crate::study::spatial_inspect::ControllerSide,
    (q, qd): (&[f64], &[f64]),
    force: Option<Vec<f64>>,
    json: bool,
) -> Result<ExitCode> {
    let force = force.unwrap_or_else(|| vec![10.0, -5.0, 0.0]);
    let wrench = match force.len() {
        3 => [force[0], force[1], force[2], 0.0, 0.0, 0.0],
        6 => [force[0], force[1], force[2], force[3], force[4], force[5]],
        n => anyhow::bail!(
            "--force: expected 3 comma-separated values (fx,fy,fz in N) or 6 (fx,fy,fz,mx,my,mz in N and N m) on a spatial arm, got {n}"
        ),
    };
    let opts = crate::study::spatial_verify::SpatialVerifyOptions {
        tip_site,
        base_body,
        ..Default::default()
    };
    let r =
        crate::study::spatial_inspect::inspect_spatial(model, &opts, controller, q, qd, wrench)?;
    if json {
        outln!("{}", serde_json::to_string_pretty(&r)?);
        return Ok(ExitCode::SUCCESS);
    }
    outln!(
        "{} (spatial, {} hinges: {}; tip site '{}'): q = {:?} rad, q̇ = {:?} rad/s, w = {:?} (N, N m)",
        r.model,
        r.joints.len(),
        r.joints.join(", "),
        r.tip_site,
        r.q,
        r.qd,
        r.wrench
    );
    outln!("controller's model (analytic side): {}", r.controller_model);
    if !r.unknowns.is_empty() {
        outln!("MuJoCo simulates what the controller's model does not know:");
        for u in &r.unknowns {
            outln!("  - {u}");
        }
    }
    for row in &r.rows {
        match (&row.mujoco, row.max_abs_diff) {
            (Some(m), Some(d)) => {
                outln!("\n{}   (max |Δ| = {d:.2e})", row.quantity);
                outln!("  mujoco   {}", fmt_vec(m));
            }
            _ => outln!("\n{}", row.quantity),
        }
        outln!("  analytic {}", fmt_vec(&row.analytic));
    }
    Ok(ExitCode::SUCCESS)
}
