//! The command line (`cosim run`, `sweep`, `margin`, `compare`, `merge`, `verify`, `inspect`,
//! `bench`): parse, call the library, print. It lives in the library so that a user's binary that
//! registers its own laws gets the whole command line ([`main`]). Its errors are `anyhow`'s: they
//! are only printed, and the exit code is read from the library's typed errors.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};

mod bench;

/// `outln!` that ends the process quietly when stdout is closed (e.g. piped into `head`),
/// instead of panicking.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout().lock(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
        }
    }};
}
mod benchmark;
mod checks;
mod study;

use clap::{Parser, Subcommand};

use crate::cosim::PlantKind;
use crate::model::ChainParams;

/// `--plant`: the command-line spelling of [`PlantKind`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum PlantArg {
    /// MuJoCo, the physics engine.
    Mujoco,
    /// The analytic model of the plant MJCF, integrated at the physics step with the model's
    /// integrator (RK4, semi-implicit Euler or implicit, as MuJoCo takes them).
    Analytic,
}

/// `--controller NAME`: a registered law's name ([`crate::control::laws`]).
pub(crate) fn law_name(s: &str) -> std::result::Result<String, crate::control::UnknownLaw> {
    crate::control::laws::find(s.trim()).map(|l| l.name.to_owned())
}

/// The registered laws under each subcommand that takes one, before its examples.
fn with_laws(cli: clap::Command) -> clap::Command {
    use crate::study::parameters;
    let laws = format!(
        "Control laws (controller.kind, --controller):\n{}",
        crate::control::laws::help_text()
    );
    let mut cli = cli;
    for sub in ["run", "sweep", "margin", "compare"] {
        let params = match sub {
            "margin" => format!(
                "\n\nDefault ranges (without --range):\n{}",
                parameters::ranges_text()
            ),
            "compare" => format!(
                "\n\nParameters and their reference mismatch (default --params {}):\n{}",
                crate::study::compare::DEFAULT_PARAMS.join(","),
                parameters::references_text()
            ),
            _ => String::new(),
        };
        let laws = laws.clone();
        cli = cli.mut_subcommand(sub, |c| {
            let examples = c
                .get_after_help()
                .map(|h| h.to_string())
                .unwrap_or_default();
            c.after_help(format!("{laws}{params}\n\n{examples}"))
        });
    }
    cli
}

impl From<PlantArg> for PlantKind {
    fn from(p: PlantArg) -> Self {
        match p {
            PlantArg::Mujoco => PlantKind::Mujoco,
            PlantArg::Analytic => PlantKind::Analytic,
        }
    }
}
use self::checks::{fmt_vec, run_spatial_inspect, run_spatial_verify, run_verify};
use crate::io::report::Summary;
use crate::runner::{self, RunRequest, RunSet};
use crate::study::verify::{self, VerifyOptions};

/// Co-simulation of a model-based impedance controller against MuJoCo 2.2.
#[derive(Debug, Parser)]
#[command(name = "cosim", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

const RUN_EXAMPLES: &str = "Examples:
  cosim                                              # = cosim run --scenario scenarios/paper.json --out out/paper
  cosim run --scenario scenarios/elbow-push.json     # writes out/elbow-push/
  cosim run --controller paper,jt-impedance --out out/laws    # two laws side by side
  cosim run --model models/planar4.xml --scenario scenarios/planar4-elbow-push.json --strict
  cosim run --plant analytic --no-animation         # the analytic plant instead of MuJoCo
  cosim run --probe-logs                             # also probe-*.csv: the analysis runs' time series

Paths on the command line are relative to the current directory; paths inside a scenario
(plant.model, a controller_model file) to the scenario file. Exit codes: 0 completed, 1 stopped
early (outputs written, marked aborted), 2 bad input (nothing simulated), 3 simulated but the
outputs could not be written.";

const MERGE_EXAMPLES: &str = "Examples:
  cosim sweep --vary payload=0:2:9 --shard 1/2 --out out/s1
  cosim sweep --vary payload=0:2:9 --shard 2/2 --out out/s2
  cosim merge out/s1 out/s2 --out out/sweep-merged

The shards must come from the same scenario content, grid (or draws) and controller; --out may
not be one of them.";

const VERIFY_EXAMPLES: &str = "Examples:
  cosim verify --spatial --model models/panda7.xml --tip-site flange   # a 7-DOF arm
  cosim verify                                       # models/planar3.xml, 200 random states
  cosim verify --model models/planar4.xml --states 1000 --seed 7
  cosim verify --model models/planar4.xml --controller-model models/planar4.json --json";

const INSPECT_EXAMPLES: &str = "Examples:
  cosim inspect --q 1.022148,1.609267,-2.631415 --qd 0,0,0
  cosim inspect --model models/planar4.xml --q 0.3,0.5,-0.4,0.2 --qd 0.1,0,0,0 --force 10,-5 --json
  cosim inspect --spatial --model models/panda7.xml --tip-site flange --q 0,-0.785,0,-2.356,0,1.571,0.785 --qd 0.1,0,0,0,0,0,0 --json
  cosim inspect --spatial --model tests/models/oblique6.xml --base-body pedestal --q 0.2,0.1,-0.3,0.4,0.2,-0.1 --qd 0,0,0,0,0,0 --strict";

const BENCH_EXAMPLES: &str = "Examples:
  cosim bench
  cosim bench --json > bench.json";

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scenario: a controller (the paper's by default) against MuJoCo or the analytic
    /// plant, writing report.html, the time series, summary.json, the figures and the
    /// animation. Plain `cosim` runs scenarios/paper.json.
    #[command(after_help = RUN_EXAMPLES)]
    Run {
        /// Scenario JSON file.
        #[arg(long, default_value = "scenarios/paper.json")]
        scenario: PathBuf,
        /// Plant MJCF replacing the scenario's `plant.model`.
        #[arg(long)]
        model: Option<PathBuf>,
        /// The controller's model: `from-mjcf` (read out of the plant), `table1`, or a parameter
        /// JSON file; replaces the scenario's `controller_model`.
        #[arg(long)]
        controller_model: Option<String>,
        /// Output directory (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// The plant: MuJoCo, or the analytic model integrated with the model's integrator.
        #[arg(long, value_enum, default_value = "mujoco")]
        plant: PlantArg,
        /// The control law, replacing the scenario's `controller.kind` (docs/controllers.md);
        /// several, comma-separated, run side by side (out/<kind>/ each, compared in
        /// controllers.csv and controllers.png)
        #[arg(long, value_delimiter = ',', value_parser = law_name)]
        controller: Vec<String>,
        /// Skip the figures (and the animation).
        #[arg(long)]
        no_figures: bool,
        /// Skip the arm animation (animation.gif).
        #[arg(long)]
        no_animation: bool,
        /// Also write the analysis probe runs (realized impedance, null-space audit) as time
        /// series: probe-realized-impedance.csv, probe-null-space-audit.csv.
        #[arg(long)]
        probe_logs: bool,
        /// Print the summary as JSON on stdout.
        #[arg(long)]
        json: bool,
        /// Refuse to run a plant with features the controller's model lacks (the pre-run
        /// report becomes an error, exit 2; the scenario field "strict": true does the same).
        #[arg(long)]
        strict: bool,
        /// End-effector site name, replacing the scenario's `plant.tip_site` (as `verify`
        /// and `inspect` take it).
        #[arg(long)]
        tip_site: Option<String>,
    },
    /// Run a grid of variations of a scenario in parallel (plant perturbations, force level,
    /// gains, control period, noise, delay), or a Monte-Carlo sample of random mismatches, and
    /// write the table, a figure and a report.
    #[command(after_help = study::SWEEP_EXAMPLES)]
    Sweep(study::SweepArgs),
    /// Search along one parameter (bracketing outward from its nominal value, then bisection)
    /// for where a criterion stops holding: the steady-state error or the max transient error
    /// within a tolerance, or stability. Prints each margin with its bracket and run count.
    #[command(after_help = study::MARGIN_EXAMPLES)]
    Margin(study::MarginArgs),
    /// The leaderboard of control laws: each law's margin on each parameter (on the criterion
    /// and on stability) and its Monte-Carlo success rate, in one table, a report and a figure.
    #[command(after_help = study::COMPARE_EXAMPLES)]
    Compare(study::CompareArgs),
    /// Join the output directories of a sharded sweep into the table the unsharded sweep writes.
    #[command(after_help = MERGE_EXAMPLES)]
    Merge {
        /// Shard output directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory of the merged table.
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
    },
    /// The versioned robustness benchmark: run a suite, check committed results, merge folders.
    #[command(subcommand, after_help = benchmark::BENCHMARK_EXAMPLES)]
    Benchmark(benchmark::BenchmarkCommand),
    /// Compare the analytic model read from an MJCF chain with MuJoCo on random states and an
    /// open-loop trajectory; exits non-zero if anything disagrees.
    #[command(after_help = VERIFY_EXAMPLES)]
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
        /// The arm is a spatial serial chain (a 6- or 7-DOF arm, any hinge axes), read out of
        /// the scene from the base (the world, or --base-body) to --tip-site.
        #[arg(long)]
        spatial: bool,
        /// With --spatial: the fixed body the arm starts from.
        #[arg(long, requires = "spatial")]
        base_body: Option<String>,
        /// Print the report as one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Print every verified quantity at one state, from MuJoCo and the analytic model.
    #[command(after_help = INSPECT_EXAMPLES)]
    Inspect {
        /// MJCF model of a planar chain.
        #[arg(long, default_value = "models/planar3.xml")]
        model: PathBuf,
        /// Joint angles (rad), comma-separated.
        #[arg(
            long,
            value_delimiter = ',',
            allow_hyphen_values = true,
            required = true,
            value_parser = finite
        )]
        q: Vec<f64>,
        /// Joint velocities (rad/s), comma-separated.
        #[arg(
            long,
            value_delimiter = ',',
            allow_hyphen_values = true,
            required = true,
            value_parser = finite
        )]
        qd: Vec<f64>,
        /// Tip force for the Jᵀ f row, comma-separated: fx,fy (N) on a planar chain [default:
        /// 10,-5]; with --spatial fx,fy,fz (N) or a wrench fx,fy,fz,mx,my,mz (N, N m), world
        /// frame [default: 10,-5,0].
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = finite)]
        force: Option<Vec<f64>>,
        /// End-effector site name.
        #[arg(long, default_value = "tip")]
        tip_site: String,
        /// The arm is a spatial serial chain (a 6- or 7-DOF arm, any hinge axes), read out of
        /// the scene from the base (the world, or --base-body) to --tip-site, as for verify.
        #[arg(long)]
        spatial: bool,
        /// With --spatial: the fixed body the arm starts from.
        #[arg(long, requires = "spatial")]
        base_body: Option<String>,
        /// With --spatial: the controller's model on the analytic side, `from-mjcf` (default:
        /// the arm read out of --model) or a spatial parameter JSON file.
        #[arg(long, requires = "spatial")]
        controller_model: Option<String>,
        /// With --spatial: refuse (exit 2) when the plant has features the controller's model
        /// lacks (the report's list), as `run --strict` does.
        #[arg(long, requires = "spatial")]
        strict: bool,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Measure the harness against bare `mj_step` (Euler and RK4), the analytic model, the
    /// controller tick, a parallel sweep, set-up and output costs; prints a table with units.
    #[command(after_help = BENCH_EXAMPLES)]
    Bench {
        /// Print one JSON object instead (keys name the quantity and its unit).
        #[arg(long)]
        json: bool,
        /// Physics steps of each bare and full loop.
        #[arg(long, default_value_t = bench::BenchOptions::default().steps)]
        steps: usize,
        /// Interleaved repetitions of each bare and full loop.
        #[arg(long, default_value_t = bench::BenchOptions::default().reps)]
        reps: usize,
        /// Physics steps of each of the 64 sweep cases.
        #[arg(long, default_value_t = bench::BenchOptions::default().sweep_steps)]
        sweep_steps: usize,
        /// The scenario of the full loop and the sweep.
        #[arg(long, default_value = "scenarios/paper.json")]
        scenario: PathBuf,
    },
}

/// A command-line number that must be finite: clap's own `f64` parser accepts `nan` and `inf`.
pub(crate) fn finite(s: &str) -> std::result::Result<f64, crate::invalid::Invalid> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(crate::invalid::Invalid(format!(
            "{v} is not a finite number"
        ))),
        Err(e) => Err(crate::invalid::Invalid(format!(
            "'{s}' is not a number ({e})"
        ))),
    }
}

/// Exit code of a command that simulated but could not write its outputs (a full disk, …):
/// 2 stays "bad input, nothing simulated" (docs/reference/cli.md, "Exit codes").
const EXIT_NOT_WRITTEN: u8 = 3;

/// Parses the command line, runs the subcommand and maps its outcome to the exit code (0
/// completed, 1 stopped early or a check failed, 2 bad input, 3 simulated but not written).
/// Laws registered before the call are on the command line.
pub fn main() -> ExitCode {
    use clap::{CommandFactory, FromArgMatches};
    let matches = with_laws(Cli::command()).get_matches();
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            let simulated = e
                .downcast_ref::<runner::RunError>()
                .is_some_and(runner::RunError::simulated)
                || e.downcast_ref::<crate::study::sweep::SweepError>()
                    .is_some_and(crate::study::sweep::SweepError::simulated);
            ExitCode::from(if simulated { EXIT_NOT_WRITTEN } else { 2 })
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        None => run_scenario(
            PathBuf::from("scenarios/paper.json"),
            None,
            RunRequest {
                scenario: PathBuf::new(),
                model: None,
                controller_model: None,
                out: PathBuf::new(),
                plant: PlantKind::Mujoco,
                controllers: Vec::new(),
                figures: true,
                animation: true,
                probe_logs: false,
                strict: false,
                tip_site: None,
            },
            false,
        ),
        Some(Command::Run {
            scenario,
            model,
            controller_model,
            out,
            plant,
            controller,
            no_figures,
            no_animation,
            probe_logs,
            json,
            strict,
            tip_site,
        }) => run_scenario(
            scenario,
            out,
            RunRequest {
                scenario: PathBuf::new(),
                model,
                controller_model,
                out: PathBuf::new(),
                plant: plant.into(),
                controllers: controller,
                figures: !no_figures,
                animation: !no_figures && !no_animation,
                probe_logs,
                strict,
                tip_site,
            },
            json,
        ),
        Some(Command::Sweep(args)) => study::sweep(args),
        Some(Command::Margin(args)) => study::margin(args),
        Some(Command::Compare(args)) => study::compare(args),
        Some(Command::Merge { dirs, out }) => study::merge(&dirs, &out),
        Some(Command::Benchmark(cmd)) => benchmark::benchmark(cmd, &study::invocation()),
        Some(Command::Verify {
            model,
            states,
            seed,
            tip_site,
            controller_model,
            spatial,
            base_body,
            json,
        }) => {
            if spatial {
                if controller_model.is_some() {
                    anyhow::bail!(
                        "--controller-model: a parameter diff is for planar chains; spatial arms are verified against their own MJCF"
                    );
                }
                let opts = crate::study::spatial_verify::SpatialVerifyOptions {
                    states,
                    seed,
                    tip_site,
                    base_body,
                    ..Default::default()
                };
                return run_spatial_verify(&model, &opts, json);
            }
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
            spatial,
            base_body,
            controller_model,
            strict,
            json,
        }) => {
            if spatial {
                let controller = crate::study::spatial_inspect::ControllerSide {
                    model: controller_model,
                    strict,
                    ..Default::default()
                };
                return run_spatial_inspect(
                    &model,
                    (tip_site, base_body),
                    &controller,
                    (&q, &qd),
                    force,
                    json,
                );
            }
            let force = force.unwrap_or_else(|| vec![10.0, -5.0]);
            if force.len() != 2 {
                anyhow::bail!(
                    "--force: expected 2 comma-separated values (fx,fy in N), got {}",
                    force.len()
                );
            }
            let r = verify::inspect(&model, &tip_site, &q, &qd, [force[0], force[1]])?;
            // Huge angles or speeds overflow a quantity to inf or NaN: a table with a NaN row
            // beside "max |Δ| = 0" would read as agreement.
            if let Some(row) = r.rows.iter().find(|row| {
                row.mujoco
                    .iter()
                    .chain(&row.analytic)
                    .chain([&row.max_abs_diff])
                    .any(|x| !x.is_finite())
            }) {
                anyhow::bail!(
                    "inspect: {} is not finite at q = {q:?} rad, q̇ = {qd:?} rad/s (the inputs are too large for double precision); expected angles and speeds of a physical state",
                    row.quantity
                );
            }
            if json {
                outln!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                outln!(
                    "{}: q = {:?} rad, q̇ = {:?} rad/s, f = {:?} N",
                    r.model,
                    r.q,
                    r.qd,
                    r.f
                );
                for row in &r.rows {
                    outln!("\n{}   (max |Δ| = {:.2e})", row.quantity, row.max_abs_diff);
                    outln!("  mujoco   {}", fmt_vec(&row.mujoco));
                    outln!("  analytic {}", fmt_vec(&row.analytic));
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Bench {
            json,
            steps,
            reps,
            sweep_steps,
            scenario,
        }) => {
            let opts = bench::BenchOptions {
                scenario,
                steps,
                reps,
                sweep_steps,
                ..bench::BenchOptions::default()
            };
            let r = bench::run(&opts)?;
            if json {
                outln!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                outln!("{}", r.table());
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// Runs `scenario` with the options in `req` (whose `scenario` and `out` are filled in here:
/// the default output directory is `out/<scenario stem>`).
fn run_scenario(
    scenario: PathBuf,
    out: Option<PathBuf>,
    mut req: RunRequest,
    json: bool,
) -> Result<ExitCode> {
    let plant = req.plant;
    let out = out.unwrap_or_else(|| {
        // The stem names a directory under out/: a file called `...json` (stem "..") must not
        // put the run in the working directory.
        let stem = scenario
            .file_stem()
            .map(|s| crate::scenario::slug(&s.to_string_lossy()))
            .filter(|s| !s.is_empty() && !s.chars().all(|c| c == '.'))
            .unwrap_or_else(|| "run".into());
        let suffix = if plant == PlantKind::Analytic {
            "-analytic"
        } else {
            ""
        };
        PathBuf::from("out").join(format!("{stem}{suffix}"))
    });
    req.scenario = scenario;
    req.out = out;
    // Each law runs into out/<kind>/: a law given twice would run twice into one folder.
    for (i, k) in req.controllers.iter().enumerate() {
        if req.controllers[..i].contains(k) {
            anyhow::bail!(
                "--controller {}: {} is given twice; expected each law once (they run side by side, one folder each)",
                req.controllers.join(","),
                k
            );
        }
    }
    if crate::scenario::spatial::is_spatial_file(&req.scenario)? {
        return run_spatial_scenario(&req, json);
    }
    let resolved = runner::resolve_request(&req)?;
    print_unknowns(&resolved, json);
    let set = runner::execute_resolved(&req, resolved)?;
    if json {
        let summaries: Vec<&Summary> = set.runs.iter().map(|r| &r.summary).collect();
        if summaries.len() == 1 {
            outln!("{}", serde_json::to_string_pretty(summaries[0])?);
        } else {
            outln!("{}", serde_json::to_string_pretty(&summaries)?);
        }
    } else {
        print_runs(&set);
    }
    Ok(if set.any_aborted() {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// `cosim run` on a spatial scenario (a top-level `task`): one law, its outputs, a short report.
fn run_spatial_scenario(req: &RunRequest, json: bool) -> Result<ExitCode> {
    let rec = crate::spatial_run::execute_spatial(req)?;
    let s = &rec.summary;
    if json {
        outln!("{}", serde_json::to_string_pretty(s)?);
    } else {
        outln!(
            "{} — spatial arm, {} joints, {} task (m = {}), plant {} at dt = {} s, control every {} step(s)",
            s.scenario,
            s.joints,
            s.task.label(),
            s.task_dimension,
            match s.plant {
                PlantKind::Mujoco => "MuJoCo",
                PlantKind::Analytic => "analytic",
            },
            s.physics_dt,
            s.control_every
        );
        outln!("controller {}", s.controller);
        for u in &s.unknowns {
            outln!("  the controller does not know: {u}");
        }
        match &s.abort {
            Some(a) => outln!(
                "STOPPED at t = {:.4} s: {}\n  q = {:?}\n  q̇ = {:?}",
                a.time,
                a.reason,
                a.q,
                a.qd
            ),
            None => outln!("completed {:.3} s", s.simulated_time),
        }
        if let Some(st) = &s.statics {
            outln!(
                "final x = {}; x0 + Gd⁻¹ f = {} (f = {}): |x − (x0 + Gd⁻¹ f)| = {:.3e}{}",
                fmt_vec(&st.final_x),
                fmt_vec(&st.predicted),
                fmt_vec(&st.task_force),
                st.error,
                st.relative_error
                    .map_or_else(String::new, |r| format!(" ({r:.3e} of |Gd⁻¹ f|)"))
            );
        }
        outln!("rms |e| = {:.3e}, max |e| = {:.3e}", s.rms_e, s.max_e);
        for f in &rec.files {
            outln!("wrote {}", crate::io::display::shell_quote(f.as_os_str()));
        }
    }
    Ok(if s.abort.is_some() {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(
        || "n/a (stopped before)".to_string(),
        |x| format!("{x:.3e}"),
    )
}

fn list(v: &[f64], f: impl Fn(f64) -> String) -> String {
    format!(
        "[{}]",
        v.iter().map(|x| f(*x)).collect::<Vec<_>>().join(", ")
    )
}

fn v2(v: [f64; 2], prec: usize) -> String {
    format!("[{:.prec$}, {:.prec$}]", v[0], v[1])
}

/// The pre-run report: what the controller does not know about the plant, once per distinct
/// list (variants of one scenario share it). On stderr with --json, so stdout stays JSON.
fn print_unknowns(resolved: &[(Option<String>, crate::scenario::Resolved)], json: bool) {
    let mut shown: Vec<&Vec<crate::mjcf::Unknown>> = Vec::new();
    for (label, r) in resolved {
        if r.unknowns.is_empty() || shown.contains(&&r.unknowns) {
            continue;
        }
        shown.push(&r.unknowns);
        let mut text = format!(
            "What the controller does not know about the plant{} ({} item(s); --strict refuses them):",
            label.as_ref().map_or(String::new(), |l| format!(" [{l}]")),
            r.unknowns.len()
        );
        for u in &r.unknowns {
            text += &format!("\n  - {u}");
        }
        if json {
            eprintln!("{text}");
        } else {
            outln!("{text}\n");
        }
    }
}

fn print_runs(set: &RunSet) {
    for r in &set.runs {
        let s = &r.summary;
        let m = &s.metrics;
        let rep = &s.reproduce;
        if let Some(l) = &r.label {
            outln!("\n== {l}");
        }
        outln!(
            "{} — plant {:?} ({} at dt = {} s, control every {} step(s)), MuJoCo {}",
            rep.scenario_file,
            rep.plant,
            rep.integrator,
            rep.physics_dt,
            rep.control_every,
            rep.mujoco_version
        );
        outln!(
            "controller {}: {}{}",
            s.controller.kind,
            s.controller.summary,
            if s.controller.ignored_fields.is_empty() {
                String::new()
            } else {
                format!(
                    " (ignores the other laws' {})",
                    s.controller.ignored_fields.join(", ")
                )
            }
        );
        match &s.abort {
            Some(a) => outln!(
                "STOPPED at t = {:.4} s: {}\n  q = {:?}\n  q̇ = {:?}",
                a.time,
                a.reason,
                a.q,
                a.qd
            ),
            None => outln!(
                "completed {:.3} s ({} rows: every control tick and the final state)",
                m.simulated_time,
                m.rows
            ),
        }
        outln!("  {:<44} {}", "quantity", "value");
        let row = |k: &str, v: String| outln!("  {k:<44} {v}");
        if let Some(ss) = &m.steady_state {
            row(
                "steady-state displacement x(end) − x0 (m)",
                v2(ss.measured_displacement, 6),
            );
            let label = if ss.force_source == "sensor" {
                "target Gd⁻¹ f, f acting (sensor) (m)"
            } else {
                "target Gd⁻¹ f (m)"
            };
            row(label, v2(ss.predicted_displacement, 6));
            row("relative error", format!("{:.3e}", ss.relative_error));
        }
        row("RMS |e| = |x − x_imp| (m)", format!("{:.3e}", m.rms_e));
        row(
            &format!("max |e| after {} s (m)", m.transient),
            opt(m.max_e_after_transient),
        );
        row(
            "final e (m)",
            format!("[{:.3e}, {:.3e}]", m.final_e[0], m.final_e[1]),
        );
        row(
            &format!("max |w| after {} s (N)", m.transient),
            opt(m.max_w_after_transient),
        );
        row(
            "final w (N)",
            format!("[{:.3e}, {:.3e}]", m.final_w[0], m.final_w[1]),
        );
        // z (17) is the paper law's residual: other laws log no z_x column.
        let has_z = s.columns.iter().any(|c| c.name == "z_x");
        row(
            &format!("max |z| after {} s (m/s)", m.transient),
            if has_z {
                opt(m.max_z_after_transient)
            } else {
                "n/a (law has no z)".to_string()
            },
        );
        if let Some(t) = m.settle_time {
            row("settle time (2 % band) (s)", format!("{t:.3}"));
        }
        row(
            "peak |τ| commanded per joint (N m)",
            list(&m.peak_tau, |x| format!("{x:.1}")),
        );
        if m.peak_tau_applied != m.peak_tau {
            row(
                "peak |τ| applied per joint (N m)",
                list(&m.peak_tau_applied, |x| format!("{x:.1}")),
            );
        }
        if let Some(f) = &m.saturated_fraction {
            row(
                "ticks at the torque limit per joint (%)",
                list(f, |x| format!("{:.1}", 100.0 * x)),
            );
        }
        row(
            "max joint excursion |q − q(0)| (rad)",
            list(&m.max_joint_excursion, |x| format!("{x:.4}")),
        );
        row(
            "final posture error |q − q*| (rad)",
            list(&m.final_posture_error, |x| format!("{x:.2e}")),
        );
        if let Some(c) = m.max_condition {
            row("max cond(J M⁻¹ Jᵀ)", format!("{c:.1}"));
        }
        if let Some(a) = &s.analysis {
            if let Some(ri) = &a.realized_impedance {
                row(
                    "realized stiffness x, y (N/m) [Gd]",
                    format!(
                        "{:.2}, {:.2} [{}, {}]",
                        ri.stiffness[0],
                        ri.stiffness[1],
                        ri.commanded_stiffness[0],
                        ri.commanded_stiffness[1]
                    ),
                );
                row(
                    "realized damping x, y (N s/m) [Cd]",
                    format!(
                        "{:.2}, {:.2} [{}, {}]",
                        ri.damping[0],
                        ri.damping[1],
                        ri.commanded_damping[0],
                        ri.commanded_damping[1]
                    ),
                );
                if let Some(f) = ri.saturated_fraction {
                    row(
                        "realized-impedance probe at the torque limit (% of ticks)",
                        format!("{:.1}", 100.0 * f),
                    );
                }
            }
            if let Some(au) = &a.null_space_audit {
                row(
                    "null-space audit: posture drift, no force (rad)",
                    format!("{:.3e}", au.posture_drift),
                );
                row(
                    &format!(
                        "null-space audit: tip drift under a {} N push on '{}' (m)",
                        au.push, au.body
                    ),
                    format!(
                        "{:.3e} (null-space motion {:.3e} rad)",
                        au.tip_drift, au.null_motion
                    ),
                );
            }
            for n in &a.notes {
                row("analysis note", n.clone());
            }
        }
        outln!(
            "  wrote {} (CSV {:.3} s, figures {:.3} s)",
            r.dir.display(),
            r.written.csv_seconds,
            r.written.figures_seconds
        );
    }
    if let Some(c) = &set.comparison {
        outln!("\ncomparison: {}", c.display());
    }
}
