//! `cosim`: the command-line front end. A thin layer: parse, call the library, print.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

use cosim::analytic::ChainParams;
use cosim::verify::{self, VerifyOptions, VerifyReport};

/// Co-simulation of a model-based impedance controller against MuJoCo 2.2.
#[derive(Debug, Parser)]
#[command(name = "cosim", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Compare the analytic model read from an MJCF chain with MuJoCo on random states and an
    /// open-loop trajectory; exits non-zero if anything disagrees.
    Verify {
        /// MJCF model of a planar chain.
        #[arg(long, default_value = "models/planar3.xml")]
        model: PathBuf,
        /// Number of random states.
        #[arg(long, default_value_t = 100)]
        states: usize,
        /// Seed of the random states.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// End-effector site name.
        #[arg(long, default_value = "tip")]
        tip_site: String,
        /// A controller parameter file (JSON) to diff against the MJCF, parameter by parameter.
        #[arg(long)]
        controller_model: Option<PathBuf>,
        /// Print the report as one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Print every verified quantity at one state, from MuJoCo and the analytic model.
    Inspect {
        /// MJCF model of a planar chain.
        #[arg(long, default_value = "models/planar3.xml")]
        model: PathBuf,
        /// Joint angles (rad), comma-separated.
        #[arg(
            long,
            value_delimiter = ',',
            allow_hyphen_values = true,
            required = true
        )]
        q: Vec<f64>,
        /// Joint velocities (rad/s), comma-separated.
        #[arg(
            long,
            value_delimiter = ',',
            allow_hyphen_values = true,
            required = true
        )]
        qd: Vec<f64>,
        /// Tip force for the Jᵀ f row (N), comma-separated.
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true, default_values_t = [10.0, -5.0])]
        force: Vec<f64>,
        /// End-effector site name.
        #[arg(long, default_value = "tip")]
        tip_site: String,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        None => run_verify(
            VerifyOptions::default(),
            PathBuf::from("models/planar3.xml"),
            false,
        ),
        Some(Command::Verify {
            model,
            states,
            seed,
            tip_site,
            controller_model,
            json,
        }) => {
            let controller_params = match controller_model {
                Some(p) => Some((
                    p.display().to_string(),
                    ChainParams::from_json_file(&p).context("--controller-model")?,
                )),
                None => None,
            };
            let opts = VerifyOptions {
                states,
                seed,
                tip_site,
                controller_params,
                ..VerifyOptions::default()
            };
            run_verify(opts, model, json)
        }
        Some(Command::Inspect {
            model,
            q,
            qd,
            force,
            tip_site,
            json,
        }) => {
            if force.len() != 2 {
                anyhow::bail!(
                    "--force: expected 2 comma-separated values (fx,fy in N), got {}",
                    force.len()
                );
            }
            let r = verify::inspect(&model, &tip_site, &q, &qd, [force[0], force[1]])?;
            if json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "{}: q = {:?} rad, q̇ = {:?} rad/s, f = {:?} N",
                    r.model, r.q, r.qd, r.f
                );
                for row in &r.rows {
                    println!("\n{}   (max |Δ| = {:.2e})", row.quantity, row.max_abs_diff);
                    println!("  mujoco   {}", fmt_vec(&row.mujoco));
                    println!("  analytic {}", fmt_vec(&row.analytic));
                }
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn fmt_vec(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:>14.9}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn run_verify(opts: VerifyOptions, model: PathBuf, json: bool) -> Result<ExitCode> {
    let r = verify::verify(&model, &opts)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        print_verify(&r);
    }
    Ok(if r.pass {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn print_verify(r: &VerifyReport) {
    println!(
        "verify {} — MuJoCo {}, {} joints, {} random states (seed {}); trajectory: {} at dt = {} s for {} s (model file selects {})",
        r.model,
        r.mujoco_version,
        r.joints,
        r.states,
        r.seed,
        r.integrator,
        r.timestep,
        r.trajectory_duration,
        r.model_integrator
    );
    println!(
        "{:<34} {:>12} {:>12} {:>10}  {:<6} result",
        "quantity", "max |Δ|", "max rel", "tolerance", "unit"
    );
    for c in &r.checks {
        println!(
            "{:<34} {:>12.3e} {:>12.3e} {:>10.0e}  {:<6} {}",
            c.quantity,
            c.max_abs,
            c.max_rel,
            c.tolerance,
            c.unit,
            if c.pass { "pass" } else { "FAIL" }
        );
    }
    if !r.unmodelled.is_empty() {
        println!("\nMuJoCo simulates what the analytic model lacks:");
        for u in &r.unmodelled {
            println!("  {}: {} = {}", u.joint, u.property, u.value);
        }
    }
    if let Some(name) = &r.controller_model {
        println!("\ncontroller model {name} vs plant {}:", r.model);
        println!(
            "{:<8} {:<24} {:>26} {:>26}",
            "item", "parameter", "controller", "plant"
        );
        for p in &r.param_diff {
            println!(
                "{:<8} {:<24} {:>26} {:>26}{}",
                p.item,
                p.parameter,
                p.controller,
                p.plant,
                if p.differs { "  ≠" } else { "" }
            );
        }
    }
    println!(
        "\n{}",
        if r.pass {
            "all checks passed"
        } else {
            "SOME CHECKS FAILED"
        }
    );
}
