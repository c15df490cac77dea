//! `cosim bench`: how fast the harness is, measured against its floor, MuJoCo's own `mj_step`.
//!
//! Everything is measured in one process, on one model, side by side:
//!
//! - **bare loop**: `mjData` made for the scenario's model, set to the scenario's initial state,
//!   then `steps` × [`Data::step`] (`mj_step` through the safe wrapper: its error guard and
//!   warning check are a few ns). This is the floor.
//! - **bare loop + force**: the same with the scenario's forces held in `xfrc_applied`, so that
//!   MuJoCo's own work for them inside `mj_step` (mapping them to joint torques, at every RK4
//!   stage) is told apart from the harness.
//! - **minimal loop**: the real loop ([`crate::run_into`]: every stage, the controller, the
//!   forces) recording into a null sink: the full loop less keeping the log.
//! - **full loop**: [`crate::run`] of the same scenario, cut to the same number of physics steps:
//!   controller tick, external forces, logging, and the run's own set-up (mjData, controller,
//!   log reservation) and post-pass. Parsing the scenario and compiling the model (`resolve`)
//!   happen before the clock starts; they are done once per case, not once per step.
//! - The loops alternate (bare, bare + force, minimal, full, …, for Euler and RK4 in turn) so that
//!   drifting machine load hits them alike; each quantity is reported as the median with its
//!   spread (min, quartiles, max) over the repetitions, and the ratio full / bare is taken per
//!   repetition pair before its median.
//! - Micro-benchmarks of the analytic model (tip x, J, J̇, M, C, g in one
//!   [`PlanarChain::dynamics`] call) and of one tick of each controller (the paper's directly,
//!   and every registered law as a run builds and boxes it), n = 3 and 4.
//! - The spatial model set of the shipped 7-DOF arm ([`spatial`]): M, C, g, J and J̇ q̇ at the
//!   flange in one `SpatialChain::<7>::dynamics` call, wall and on-CPU time.
//! - The paper's law on that arm with a 3-D task in the spatial loop ([`spatial_loop`]:
//!   `scenarios/panda7-paper.json`, its stages timed in place, the law's tick among them)
//!   against bare RK4 `mj_step` of the arm, interleaved (target loop ≤ 1.3 × bare).
//! - A sweep: the scenario's first force scaled over `sweep_cases` levels, each case resolved
//!   before the clock starts, run on a rayon pool of 1 thread and of all cores.
//! - Set-up cost per case, each timed right after a whole case (as a sweep worker meets it):
//!   `mjData` creation with the model's `<size>` and with MuJoCo's
//!   default size, `mj_resetData`, and a one-tick [`crate::run`] (its whole fixed cost).
//! - Output cost of `cosim run`: the CSV and the figures of the full scenario, written to a
//!   temporary directory.
//!
//! [`run`] returns a [`BenchReport`] ([`report`]); the CLI only prints it.

mod cases;
mod loops;
pub mod micro;
pub mod report;
pub mod spatial;
pub mod spatial_loop;

use loops::full_loop;
use micro::{law_ticks, micro_dynamics, micro_tick};

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::cosim::{PlantKind, SetupError, run as run_scenario};
use crate::fixtures::{PLANAR4_Q0, SECTION_IV_Q0, planar4_params, section_iv_controller};
use crate::forces::ForceProfile;
use crate::io::output::{self, OutputError};
use crate::io::report as summary;
use crate::mj::{self, Data, Integrator, MjError};
use crate::model::{ChainParams, PlanarChain, VecN};
use crate::scenario::{Resolved, Scenario, ScenarioError};
use report::*;

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// The benchmark scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A run could not start.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// MuJoCo failed in the bare loop or while making data.
    #[error(transparent)]
    Mj(#[from] MjError),
    /// The output measurement could not write its files.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Anything else (a run that stops early, a bad option, the thread pool).
    #[error("{0}")]
    Other(String),
}

/// What to measure and how often.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// The scenario of the full loop and of the sweep (default `scenarios/paper.json`).
    pub scenario: PathBuf,
    /// Physics steps of each bare and full loop.
    pub steps: usize,
    /// Repetitions of each bare and full loop (interleaved).
    pub reps: usize,
    /// Cases of the sweep.
    pub sweep_cases: usize,
    /// Physics steps of each sweep case.
    pub sweep_steps: usize,
    /// Repetitions of the sweep (1 thread and all cores, interleaved).
    pub sweep_reps: usize,
    /// Threads of the parallel sweep; 0 = all cores.
    pub threads: usize,
    /// Calls per repetition of each micro-benchmark.
    pub micro_calls: usize,
}

impl Default for BenchOptions {
    /// About 15 s on the 2-core reference machine when it is otherwise idle.
    fn default() -> Self {
        BenchOptions {
            scenario: PathBuf::from("scenarios/paper.json"),
            steps: 12_000,
            reps: 15,
            sweep_cases: 64,
            sweep_steps: 3_000,
            sweep_reps: 3,
            threads: 0,
            micro_calls: 100_000,
        }
    }
}

fn other(msg: impl Into<String>) -> BenchError {
    BenchError::Other(msg.into())
}

/// Seconds taken by `f`.
fn seconds<T>(f: impl FnOnce() -> T) -> (f64, T) {
    let t = Instant::now();
    let r = f();
    (t.elapsed().as_secs_f64(), r)
}

/// The scenario resolved with `steps` physics steps and, if given, another integrator.
fn resolve_with(
    base: &Scenario,
    path: &Path,
    model: Option<&Path>,
    steps: usize,
    integrator: Option<Integrator>,
) -> Result<Resolved, BenchError> {
    let mut s = base.clone();
    s.variants.clear();
    if let Some(i) = integrator {
        s.integrator = Some(i);
    }
    // Resolve once to learn the physics step (the scenario may take it from the model), then
    // again with the duration that gives exactly `steps` steps.
    let probe = s.clone().resolve(path, model)?;
    s.duration = steps as f64 * probe.physics_dt;
    let r = s.resolve(path, model)?;
    if r.ticks * r.control_every != steps {
        return Err(other(format!(
            "{}: {steps} physics steps is not a whole number of control periods ({} steps each)",
            path.display(),
            r.control_every
        )));
    }
    Ok(r)
}

/// Scales every force value of a profile by `k`.
fn scale_profile(p: &mut ForceProfile, k: f64) {
    let s = |v: &mut [f64; 2]| v.iter_mut().for_each(|x| *x *= k);
    match p {
        ForceProfile::Constant { value, .. }
        | ForceProfile::OnOff { value, .. }
        | ForceProfile::Ramp { value, .. } => s(value),
        ForceProfile::Sinusoid {
            amplitude, offset, ..
        } => {
            s(amplitude);
            s(offset);
        }
    }
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".to_string())
}

fn loadavg() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// The model's XML without its `<size .../>` element (MuJoCo's default sizes), and that element.
fn without_size(xml: &str) -> (String, Option<String>) {
    let mut found = None;
    let kept: Vec<&str> = xml
        .lines()
        .filter(|l| {
            let t = l.trim();
            let is_size = t.starts_with("<size") && t.ends_with("/>");
            if is_size {
                found = Some(t.to_string());
            }
            !is_size
        })
        .collect();
    (kept.join("\n"), found)
}

/// A scratch directory removed on drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new() -> Result<Scratch, BenchError> {
        let p = std::env::temp_dir().join(format!("cosim-bench-{}", std::process::id()));
        std::fs::create_dir_all(&p).map_err(|error| OutputError::Io {
            path: p.clone(),
            error,
        })?;
        Ok(Scratch(p))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        // Best effort: a leftover directory in the temp dir is harmless.
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Most physics steps per loop (`--steps`, `--sweep-steps`): 1e7 steps take ~15 s bare and
/// ~1-2 min through the full loop on the reference machine (docs/results.md, "Performance"), per repetition.
const MAX_STEPS: usize = 10_000_000;
/// Most repetitions (`--reps`): past 1000 the medians stop moving and the benchmark runs
/// for hours.
const MAX_REPS: usize = 1000;

/// Each count within [1, its bound], refused by its flag name before anything runs (a count
/// of 2^64 − 1 would otherwise run forever, or reach the scenario as a duration error).
fn check_counts(opts: &BenchOptions) -> Result<(), BenchError> {
    for (flag, v, most, what) in [
        ("--steps", opts.steps, MAX_STEPS, "physics steps"),
        ("--reps", opts.reps, MAX_REPS, "repetitions"),
        (
            "--sweep-steps",
            opts.sweep_steps,
            MAX_STEPS,
            "physics steps",
        ),
        ("sweep cases", opts.sweep_cases, MAX_REPS, "cases"),
    ] {
        if v == 0 || v > most {
            return Err(other(format!("{flag} {v}: expected 1 to {most} {what}")));
        }
    }
    Ok(())
}

/// Runs the whole benchmark.
///
/// # Errors
/// [`BenchError`]: a scenario that does not resolve or does not complete, MuJoCo errors, or
/// files that cannot be written.
pub fn run(opts: &BenchOptions) -> Result<BenchReport, BenchError> {
    let started = Instant::now();
    check_counts(opts)?;
    let machine = Machine {
        cpu: cpu_model(),
        logical_cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        loadavg_1min_at_start: loadavg(),
        loadavg_1min_at_end: None,
        mujoco: mj::version_string(),
    };
    let path = opts.scenario.as_path();
    let base = Scenario::from_file(path)?;

    let (euler, rk4, n) = loops::loops(&base, path, opts)?;
    let micro_reps = opts.reps.max(3);
    let calls = opts.micro_calls.max(1);
    let (analytic, controller) = micro_reports(calls, micro_reps)?;
    // The scenario's law alone, beside its stage in the loop.
    let alone = controller
        .laws
        .iter()
        .find(|t| t.kind == base.controller.kind)
        .and_then(|t| match n {
            3 => Some(t.n3_ns_per_tick * 1e-3),
            4 => Some(t.n4_ns_per_tick * 1e-3),
            _ => None,
        });
    let (mut euler, mut rk4) = (euler, rk4);
    euler.law_tick_alone_us = alone;
    rk4.law_tick_alone_us = alone;

    let spatial = spatial::spatial_row(calls, micro_reps)?;
    // Run from the repository (as the planar default scenario is found); skipped elsewhere.
    let spatial_path = Path::new(spatial_loop::SCENARIO);
    let spatial_loop = if spatial_path.is_file() {
        Some(spatial_loop::spatial_loop(
            spatial_path,
            opts.steps,
            opts.reps,
        )?)
    } else {
        None
    };
    let threads = if opts.threads == 0 {
        machine.logical_cores
    } else {
        opts.threads
    };
    let sweep = cases::sweep_report(&base, path, opts, threads)?;
    let monte_carlo = cases::monte_carlo(&base, path, opts, threads)?;
    let scratch = Scratch::new()?;
    let setup = setup_report(
        &base,
        path,
        opts,
        micro_reps,
        sweep.case_ms_1_thread,
        &scratch,
    )?;
    let written = base.clone().resolve(path, None)?;
    let output = output_report(&written, &scratch)?;
    drop(scratch);
    let mut targets = targets(&euler, &rk4, &analytic, &spatial, &sweep, &monte_carlo);
    if let Some(l) = &spatial_loop {
        targets.push(Target {
            quantity: "spatial_loop.loop_over_bare (7-DOF, 3-D task, RK4)".to_string(),
            limit: format!("<= {}", spatial_loop::TARGET_LOOP_OVER_BARE),
            measured: l.loop_over_bare,
            holds: l.holds,
        });
    }
    let mut machine = machine;
    machine.loadavg_1min_at_end = loadavg();
    Ok(BenchReport {
        machine,
        scenario: path.display().to_string(),
        reps: opts.reps,
        euler,
        rk4,
        analytic,
        controller,
        spatial,
        spatial_loop,
        sweep,
        monte_carlo,
        setup,
        output,
        targets,
        total_s: started.elapsed().as_secs_f64(),
    })
}

/// The analytic model and the controller tick alone (`calls` per repetition, `reps`
/// repetitions).
fn micro_reports(
    calls: usize,
    reps: usize,
) -> Result<(AnalyticReport, ControllerReport), BenchError> {
    let micro_reps = reps;
    let p3 = ChainParams::table1();
    let p4 = planar4_params();
    let c3 = PlanarChain::<3>::new(&p3).map_err(|e| other(e.to_string()))?;
    let c4 = PlanarChain::<4>::new(&p4).map_err(|e| other(e.to_string()))?;
    let (q3, q4) = (VecN::<3>::from(SECTION_IV_Q0), VecN::<4>::from(PLANAR4_Q0));
    let mut ctrl3 = section_iv_controller::<3, 1>(&p3, &q3)
        .map_err(|e| other(format!("micro-benchmark controller: {e}")))?;
    let mut ctrl4 = section_iv_controller::<4, 2>(&p4, &q4)
        .map_err(|e| other(format!("micro-benchmark controller: {e}")))?;
    let mut dyn3 = micro_dynamics(&c3, &q3, calls);
    let mut dyn4 = micro_dynamics(&c4, &q4, calls);
    let (mut a3, mut a4, mut t3, mut t4) = (vec![], vec![], vec![], vec![]);
    dyn3();
    dyn4();
    micro_tick(&mut ctrl3, &q3, calls)?;
    micro_tick(&mut ctrl4, &q4, calls)?;
    for _ in 0..micro_reps {
        a3.push(dyn3());
        a4.push(dyn4());
        t3.push(micro_tick(&mut ctrl3, &q3, calls)?);
        t4.push(micro_tick(&mut ctrl4, &q4, calls)?);
    }
    let (a3, a4, t3, t4) = (
        Spread::of(&a3),
        Spread::of(&a4),
        Spread::of(&t3),
        Spread::of(&t4),
    );
    let analytic = AnalyticReport {
        n3_ns_per_eval: a3.median,
        n4_ns_per_eval: a4.median,
        n3_ns_per_eval_spread: a3,
        n4_ns_per_eval_spread: a4,
        calls_per_rep: calls,
    };
    let controller = ControllerReport {
        laws: law_ticks(&p3, &p4, &q3, &q4, calls, micro_reps)?,
        n3_ns_per_tick: t3.median,
        n4_ns_per_tick: t4.median,
        n3_ns_per_tick_spread: t3,
        n4_ns_per_tick_spread: t4,
        calls_per_rep: calls,
    };
    Ok((analytic, controller))
}

/// The fixed cost of a case: `mjData` made with the shipped `<size>` and with MuJoCo's default,
/// against a sweep case of `case_ms`.
fn setup_report(
    base: &Scenario,
    path: &Path,
    opts: &BenchOptions,
    reps: usize,
    case_ms: f64,
    scratch: &Scratch,
) -> Result<SetupReport, BenchError> {
    let micro_reps = reps;
    let ticks1 = base.clone().resolve(path, None)?.control_every;
    let one = resolve_with(base, path, None, ticks1, None)?;
    let xml = std::fs::read_to_string(&one.model_path).map_err(|error| OutputError::Io {
        path: one.model_path.clone(),
        error,
    })?;
    let (unsized_xml, size_element) = without_size(&xml);
    // The shipped models reference no asset files, so the copy can live in the scratch dir.
    let unsized_path = scratch.0.join("model-default-size.xml");
    std::fs::write(&unsized_path, &unsized_xml).map_err(|error| OutputError::Io {
        path: unsized_path.clone(),
        error,
    })?;
    let one_default = resolve_with(base, path, Some(&unsized_path), ticks1, None)?;
    let long = resolve_with(base, path, None, opts.sweep_steps, None)?;
    let long_default = resolve_with(base, path, Some(&unsized_path), opts.sweep_steps, None)?;
    // Each fixed cost is timed right after a whole case, as a sweep worker meets it: the
    // previous case's log and mjData were just freed, so what the allocator hands out next
    // may have to be faulted in again. A tight loop of makes alone would reuse warm memory
    // and look cheaper than it is.
    let make = |r: &Resolved, before: &Resolved| -> Result<f64, BenchError> {
        full_loop(before)?;
        let (s, d) = seconds(|| Data::new(&r.model));
        drop(d?);
        Ok(s * 1e6)
    };
    let fixed = |r: &Resolved, before: &Resolved| -> Result<f64, BenchError> {
        full_loop(before)?;
        Ok(full_loop(r)? * 1e6)
    };
    let (mut ms, mut md, mut fs, mut fd, mut rs) = (vec![], vec![], vec![], vec![], vec![]);
    let mut data = Data::new(&one.model)?;
    for _ in 0..micro_reps {
        ms.push(make(&one, &long)?);
        md.push(make(&one_default, &long_default)?);
        fs.push(fixed(&one, &long)?);
        fd.push(fixed(&one_default, &long_default)?);
        const RESETS: usize = 200;
        let (s, ()) = seconds(|| {
            for _ in 0..RESETS {
                data.reset();
            }
        });
        rs.push(s * 1e6 / RESETS as f64);
    }
    drop(data);
    drop((long, long_default));
    let (ms, md) = (Spread::of(&ms), Spread::of(&md));
    let (fs, fd) = (Spread::of(&fs).median, Spread::of(&fd).median);
    let case_us = case_ms * 1e3;
    let setup = SetupReport {
        size_element,
        data_make_us_sized: ms.median,
        data_make_us_default: md.median,
        data_reset_us: Spread::of(&rs).median,
        run_fixed_us_sized: fs,
        run_fixed_us_default: fd,
        fixed_share_of_sweep_case: fs / case_us,
        fixed_share_of_sweep_case_default_size: fd / case_us,
        data_make_us_sized_spread: ms,
        data_make_us_default_spread: md,
    };
    drop((one, one_default));
    Ok(setup)
}

/// What `cosim run`'s outputs cost on the scenario as written.
fn output_report(written: &Resolved, scratch: &Scratch) -> Result<OutputReport, BenchError> {
    let out_reps = 3;
    let (mut run_s, mut csv_s, mut fig_s) = (vec![], vec![], vec![]);
    let (mut rows, mut columns, mut csv_bytes) = (0, 0, 0);
    for _ in 0..out_reps {
        let (s, out) = seconds(|| run_scenario(written, PlantKind::Mujoco));
        let out = out?;
        let summary = summary::summarize(written, &out, PlantKind::Mujoco)
            .map_err(|e| other(e.to_string()))?;
        let w = output::write_run(&scratch.0, &out, &summary, true)?;
        run_s.push(s * 1e3);
        csv_s.push(w.csv_seconds * 1e3);
        fig_s.push(w.figures_seconds * 1e3);
        rows = out.log.len();
        columns = out.log.width();
        csv_bytes = std::fs::metadata(scratch.0.join("timeseries.csv")).map_or(0, |m| m.len());
    }
    let output = OutputReport {
        rows,
        columns,
        run_ms: Spread::of(&run_s).median,
        csv_ms: Spread::of(&csv_s).median,
        figures_ms: Spread::of(&fig_s).median,
        csv_mb: csv_bytes as f64 / 1e6,
        reps: out_reps,
    };
    Ok(output)
}

/// The targets against this run.
fn targets(
    euler: &LoopReport,
    rk4: &LoopReport,
    analytic: &AnalyticReport,
    spatial: &spatial::SpatialBenchReport,
    sweep: &SweepReport,
    monte_carlo: &MonteCarloReport,
) -> Vec<Target> {
    let target = |quantity: &str, limit: &str, measured: f64, holds: bool| Target {
        quantity: quantity.to_string(),
        limit: limit.to_string(),
        measured,
        holds,
    };
    let mut targets = vec![
        target(
            "euler.full_over_bare",
            "<= 1.25",
            euler.full_over_bare,
            euler.full_over_bare <= 1.25,
        ),
        target(
            "rk4.full_over_bare",
            "<= 1.10",
            rk4.full_over_bare,
            rk4.full_over_bare <= 1.10,
        ),
        target(
            "analytic.n3_ns_per_eval",
            "<= 300",
            analytic.n3_ns_per_eval,
            analytic.n3_ns_per_eval <= 300.0,
        ),
    ];
    targets.push(target(
        "spatial.cpu_ns_per_eval (7-DOF M, C, g, J, J̇q̇)",
        "<= 2500",
        spatial.cpu_ns_per_eval.unwrap_or(spatial.ns_per_eval),
        spatial.holds,
    ));
    if sweep.threads == 2 {
        targets.push(target(
            "sweep.speedup (2 threads)",
            ">= 1.8",
            sweep.speedup,
            sweep.speedup >= 1.8,
        ));
    }
    targets.push(target(
        "monte_carlo.over_bare",
        "<= 1.15",
        monte_carlo.over_bare,
        monte_carlo.over_bare <= monte_carlo.target_over_bare_max,
    ));
    targets
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_quartiles() {
        let s = Spread::of(&[5.0, 1.0, 3.0, 2.0, 4.0]);
        assert_eq!(
            (s.min, s.q1, s.median, s.q3, s.max),
            (1.0, 2.0, 3.0, 4.0, 5.0)
        );
        assert_eq!(Spread::of(&[1.0, 2.0]).median, 1.5);
        assert!(Spread::of(&[]).median.is_nan());
    }

    #[test]
    fn size_element_is_removed() {
        let xml = "<mujoco>\n  <!-- <size nstack> in a comment stays -->\n  <size nstack=\"20000\"/>\n</mujoco>";
        let (rest, found) = without_size(xml);
        assert_eq!(found.as_deref(), Some("<size nstack=\"20000\"/>"));
        assert!(!rest.contains("nstack=\""), "{rest}");
        assert!(rest.contains("in a comment stays"));
    }

    #[test]
    fn profiles_scale() {
        let mut p = ForceProfile::Constant {
            value: [20.0, 10.0],
            rise: 0.05,
        };
        scale_profile(&mut p, 0.5);
        assert_eq!(p.at(1.0), nalgebra::Vector2::new(10.0, 5.0));
    }
}
