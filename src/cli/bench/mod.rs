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
//! - A sweep: the scenario's first force scaled over `sweep_cases` levels, each case resolved
//!   before the clock starts, run on a rayon pool of 1 thread and of all cores.
//! - Set-up cost per case, each timed right after a whole case (as a sweep worker meets it):
//!   `mjData` creation with the model's `<size>` and with MuJoCo's
//!   default size, `mj_resetData`, and a one-tick [`crate::run`] (its whole fixed cost).
//! - Output cost of `cosim run`: the CSV and the figures of the full scenario, written to a
//!   temporary directory.
//!
//! [`run`] returns a [`BenchReport`] ([`report`]); the CLI only prints it.

pub mod micro;
pub mod report;
pub mod spatial;

use micro::{law_ticks, micro_dynamics, micro_tick};

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;

use crate::cosim::{PlantKind, SetupError, run as run_scenario, run_into};
use crate::fixtures::{PLANAR4_Q0, SECTION_IV_Q0, planar4_params, section_iv_controller};
use crate::forces::ForceProfile;
use crate::io::output::{self, OutputError};
use crate::io::report as summary;
use crate::mj::{self, Data, Integrator, MjError};
use crate::model::{ChainParams, PlanarChain, VecN};
use crate::record::stages::{STAGES, clock_read_ns};
use crate::record::{Profiled, Stage};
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

/// The bare loop: data for the model at the scenario's initial state, then `steps` × mj_step.
///
/// With `forces`, the scenario's forces that act on a body are held in `xfrc_applied` at their
/// value at the end of the run (what MuJoCo then does with them inside `mj_step` is part of the
/// physics the full loop asks for, not of the harness). Forces without a body are applied by
/// the harness itself each step and are left out here.
fn bare_loop(r: &Resolved, steps: usize, forces: bool) -> Result<f64, BenchError> {
    let model = &r.model;
    let t = Instant::now();
    let mut data = Data::new(model)?;
    let chain = &r.plant_chain;
    for (l, (&j, &dof)) in chain.joint_ids.iter().zip(&chain.dofs).enumerate() {
        let adr =
            usize::try_from(model.jnt_qposadr()[j]).map_err(|_| other("negative qpos address"))?;
        data.qpos_mut()[adr] = r.q0[l];
        data.qvel_mut()[dof] = r.qd0[l];
    }
    if forces {
        let t_end = steps as f64 * r.physics_dt;
        for f in &r.forces {
            if let Some(b) = f.body {
                let v = f.spec.profile.at(t_end);
                let row = &mut data.xfrc_applied_mut()[b];
                row[0] += v.x;
                row[1] += v.y;
            }
        }
    }
    data.forward()?;
    for _ in 0..steps {
        data.step()?;
    }
    Ok(t.elapsed().as_secs_f64())
}

/// The minimal co-simulation (see [`LoopReport::minimal_us_per_step`]): the real loop
/// ([`crate::run_into`]) with every stage, recording into a [`crate::record::NullSink`].
fn minimal_loop(r: &Resolved) -> Result<f64, BenchError> {
    let mut sink = crate::record::NullSink;
    let (s, out) = seconds(|| run_into(r, PlantKind::Mujoco, &mut sink));
    if let Some(a) = out?.abort {
        return Err(other(format!(
            "{}: the benchmark run stopped at t = {} s: {}",
            r.path.display(),
            a.time,
            a.reason
        )));
    }
    Ok(s)
}

/// The minimal loop with each stage timed in place ([`Profiled`]): µs per physics step of each
/// stage, less one clock read of `clock_ns` per lap.
fn profiled_loop(r: &Resolved, clock_ns: f64) -> Result<[f64; STAGES], BenchError> {
    let mut sink = Profiled::new(crate::record::NullSink);
    let out = run_into(r, PlantKind::Mujoco, &mut sink)?;
    if let Some(a) = out.abort {
        return Err(other(format!(
            "{}: the benchmark run stopped at t = {} s: {}",
            r.path.display(),
            a.time,
            a.reason
        )));
    }
    let steps = r.ticks * r.control_every;
    Ok(sink.per_step_us(steps, clock_ns))
}

/// The full loop: one [`crate::run`], which must complete.
fn full_loop(r: &Resolved) -> Result<f64, BenchError> {
    let (s, out) = seconds(|| run_scenario(r, PlantKind::Mujoco));
    let out = out?;
    if let Some(a) = &out.abort {
        return Err(other(format!(
            "{}: the benchmark run stopped at t = {} s: {}",
            r.path.display(),
            a.time,
            a.reason
        )));
    }
    Ok(s)
}

/// Seconds per run of the bare loop, the bare loop with forces and the full loop; µs per step
/// of each stage of the profiled loop; the clock read's cost.
#[derive(Default)]
struct LoopSamples {
    bare: Vec<f64>,
    bare_force: Vec<f64>,
    minimal: Vec<f64>,
    full: Vec<f64>,
    stages: Vec<[f64; STAGES]>,
    clock_ns: f64,
}

fn loop_report(
    integrator: Integrator,
    r: &Resolved,
    steps: usize,
    samples: &LoopSamples,
    target: f64,
) -> LoopReport {
    let per_step = |v: &[f64]| -> Vec<f64> { v.iter().map(|s| s * 1e6 / steps as f64).collect() };
    let (b, bf, mi, f) = (
        per_step(&samples.bare),
        per_step(&samples.bare_force),
        per_step(&samples.minimal),
        per_step(&samples.full),
    );
    let ratio = |num: &[f64], den: &[f64]| -> Vec<f64> {
        num.iter().zip(den).map(|(n, d)| n / d).collect()
    };
    let diff = |a: &[f64], b: &[f64]| -> f64 {
        let d: Vec<f64> = a.iter().zip(b).map(|(a, b)| a - b).collect();
        Spread::of(&d).median
    };
    let (bs, bfs, ms, fs) = (
        Spread::of(&b),
        Spread::of(&bf),
        Spread::of(&mi),
        Spread::of(&f),
    );
    let (rs, rfs) = (Spread::of(&ratio(&f, &b)), Spread::of(&ratio(&f, &bf)));
    let stage_times: Vec<StageTime> = Stage::ALL
        .iter()
        .enumerate()
        .map(|(i, st)| {
            let v: Vec<f64> = samples.stages.iter().map(|s| s[i]).collect();
            StageTime {
                stage: st.name(),
                us_per_step: Spread::of(&v).median,
            }
        })
        .collect();
    LoopReport {
        integrator,
        physics_dt_s: r.physics_dt,
        steps,
        bare_us_per_step: bs.median,
        full_us_per_step: fs.median,
        full_over_bare: rs.median,
        full_over_bare_best: fs.min / bs.min,
        harness_us_per_step: diff(&f, &b),
        bare_force_us_per_step: bfs.median,
        mujoco_force_us_per_step: diff(&bf, &b),
        rust_us_per_step: diff(&f, &bf),
        minimal_us_per_step: ms.median,
        stages_and_law_us_per_step: diff(&mi, &bf),
        log_and_setup_us_per_step: diff(&f, &mi),
        around_law_us_per_step: stage_times
            .iter()
            .filter(|s| s.stage != Stage::Law.name() && s.stage != Stage::Physics.name())
            .map(|s| s.us_per_step)
            .sum(),
        stages: stage_times,
        clock_read_ns: samples.clock_ns,
        law_tick_alone_us: None,
        minimal_over_bare: Spread::of(&ratio(&mi, &b)).median,
        full_over_bare_force: rfs.median,
        bare_us_per_step_spread: bs,
        bare_force_us_per_step_spread: bfs,
        minimal_us_per_step_spread: ms,
        full_us_per_step_spread: fs,
        full_over_bare_spread: rs,
        full_over_bare_force_spread: rfs,
        target_full_over_bare_max: target,
    }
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

/// The Monte-Carlo row: `opts.sweep_cases` draws of the link masses, each case run by the
/// sweep's own per-case code, against as many bare loops of the same steps on the same pool.
fn monte_carlo(
    base: &Scenario,
    path: &Path,
    opts: &BenchOptions,
    pool: &rayon::ThreadPool,
    threads: usize,
) -> Result<MonteCarloReport, BenchError> {
    use crate::study::sweep::{DistSpec, Sampling};
    let dist = "mass_scale=lognormal:0:0.1";
    let spec: DistSpec = dist.parse().map_err(|e| other(format!("{e}")))?;
    let draws = Sampling::new(opts.sweep_cases, 1, vec![spec])
        .and_then(|s| s.cases())
        .map_err(|e| other(e.0))?;
    let nominal = resolve_with(base, path, None, opts.sweep_steps, None)?;
    let mut s = base.clone();
    s.duration = nominal.ticks as f64 * nominal.control_dt();
    // As a Monte-Carlo sweep runs its cases by default.
    let probes = false;
    s.analysis.realized_impedance = probes;
    s.analysis.null_space_audit = probes;
    let speed_bound = s.criteria.joint_speed_bound();
    let steps = nominal.ticks * nominal.control_every;
    let sample = |cache: &crate::scenario::PlantCache| -> usize {
        pool.install(|| {
            draws
                .par_iter()
                .enumerate()
                .map(|(i, p)| {
                    let row = crate::study::sweep::run_case(&s, path, i, p, cache, speed_bound);
                    usize::from(row.status != "ok")
                })
                .sum()
        })
    };
    let bare = || -> Result<(), BenchError> {
        pool.install(|| {
            draws
                .par_iter()
                .map(|_| bare_loop(&nominal, steps, true).map(|_| ()))
                .collect::<Result<Vec<()>, BenchError>>()
        })?;
        Ok(())
    };
    // A warm-up of each, then interleaved repetitions (each sample with a fresh plant cache, so
    // every repetition builds its perturbed models as a sweep does).
    sample(&Default::default());
    bare()?;
    let (mut mc, mut bs, mut ratio, mut failed) = (vec![], vec![], vec![], 0);
    for _ in 0..opts.sweep_reps.max(1) {
        let cache = crate::scenario::PlantCache::default();
        let (a, f) = seconds(|| sample(&cache));
        let (b, r) = seconds(bare);
        r?;
        failed = f;
        mc.push(a);
        bs.push(b);
        ratio.push(a / b);
    }
    let (mc, bs, ratio) = (
        Spread::of(&mc).median,
        Spread::of(&bs).median,
        Spread::of(&ratio).median,
    );
    Ok(MonteCarloReport {
        cases: draws.len(),
        steps_per_case: steps,
        dist: dist.to_string(),
        threads,
        probes,
        monte_carlo_s: mc,
        bare_s: bs,
        over_bare: ratio,
        cases_per_s: draws.len() as f64 / mc,
        not_completed: failed,
        target_over_bare_max: 1.15,
    })
}

/// Runs every case on `pool`; returns (seconds, aborted cases).
fn sweep_once(pool: &rayon::ThreadPool, cases: &[Resolved]) -> Result<(f64, usize), BenchError> {
    let (s, res) = seconds(|| {
        pool.install(|| {
            cases
                .par_iter()
                // Keep only whether it completed: 64 logs held at once would be ~100 MB.
                .map(|r| run_scenario(r, PlantKind::Mujoco).map(|o| usize::from(o.abort.is_some())))
                .collect::<Result<Vec<usize>, SetupError>>()
        })
    });
    Ok((s, res?.iter().sum()))
}

fn pool(threads: usize) -> Result<rayon::ThreadPool, BenchError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| other(format!("cannot start a pool of {threads} threads: {e}")))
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
/// ~1-2 min through the full loop on the reference machine (README), per repetition.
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

    // --- Bare against full, Euler and RK4, interleaved.
    let integrators = [Integrator::Euler, Integrator::Rk4];
    let targets_ratio = [1.25, 1.10];
    let resolved: Vec<Resolved> = integrators
        .iter()
        .map(|&i| resolve_with(&base, path, None, opts.steps, Some(i)))
        .collect::<Result<_, _>>()?;
    let mut samples = [LoopSamples::default(), LoopSamples::default()];
    // One untimed round first: page in the code, warm the caches and the allocator.
    for r in &resolved {
        bare_loop(r, opts.steps, false)?;
        bare_loop(r, opts.steps, true)?;
        minimal_loop(r)?;
        full_loop(r)?;
    }
    let clock_ns = clock_read_ns();
    for _ in 0..opts.reps {
        for (k, r) in resolved.iter().enumerate() {
            samples[k].bare.push(bare_loop(r, opts.steps, false)?);
            samples[k].bare_force.push(bare_loop(r, opts.steps, true)?);
            samples[k].minimal.push(minimal_loop(r)?);
            samples[k].full.push(full_loop(r)?);
            samples[k].stages.push(profiled_loop(r, clock_ns)?);
        }
    }
    for s in &mut samples {
        s.clock_ns = clock_ns;
    }
    let euler = loop_report(
        integrators[0],
        &resolved[0],
        opts.steps,
        &samples[0],
        targets_ratio[0],
    );
    let rk4 = loop_report(
        integrators[1],
        &resolved[1],
        opts.steps,
        &samples[1],
        targets_ratio[1],
    );
    let n = resolved[0].n();
    drop(resolved);

    // --- Analytic model and controller tick.
    let calls = opts.micro_calls.max(1);
    let micro_reps = opts.reps.max(3);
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

    // --- Sweep.
    let Some(first) = base.forces.first() else {
        return Err(other(format!(
            "{}: the sweep scales the scenario's first force, and it has none",
            path.display()
        )));
    };
    let cases: Vec<Resolved> = (0..opts.sweep_cases)
        .map(|i| {
            let mut s = base.clone();
            // Force levels 0 … 2× the scenario's, evenly spaced.
            let k = 2.0 * i as f64 / (opts.sweep_cases.max(2) - 1) as f64;
            let mut f = first.clone();
            scale_profile(&mut f.profile, k);
            s.forces[0] = f;
            resolve_with(&s, path, None, opts.sweep_steps, None)
        })
        .collect::<Result<_, _>>()?;
    let threads = if opts.threads == 0 {
        machine.logical_cores
    } else {
        opts.threads
    };
    let (pool1, pool_all) = (pool(1)?, pool(threads)?);
    sweep_once(&pool_all, &cases[..cases.len().min(2 * threads)])?;
    let (mut s1, mut sk, mut speed) = (vec![], vec![], vec![]);
    let mut aborted = 0;
    for _ in 0..opts.sweep_reps.max(1) {
        let (a, ab) = sweep_once(&pool1, &cases)?;
        let (b, _) = sweep_once(&pool_all, &cases)?;
        aborted = ab;
        s1.push(cases.len() as f64 / a);
        sk.push(cases.len() as f64 / b);
        speed.push(a / b);
    }
    let sweep_integrator = cases[0].model.integrator();
    drop(cases);
    let (s1, sk, speed) = (Spread::of(&s1), Spread::of(&sk), Spread::of(&speed));
    let case_ms = 1e3 / s1.median;
    let sweep = SweepReport {
        cases: opts.sweep_cases,
        steps_per_case: opts.sweep_steps,
        integrator: sweep_integrator,
        threads,
        cases_per_s_1_thread: s1.median,
        cases_per_s_all_threads: sk.median,
        speedup: speed.median,
        case_ms_1_thread: case_ms,
        us_per_step_1_thread: case_ms * 1e3 / opts.sweep_steps as f64,
        cases_per_s_1_thread_spread: s1,
        cases_per_s_all_threads_spread: sk,
        speedup_spread: speed,
        aborted_cases: aborted,
        target_speedup_min_2_threads: 1.8,
    };

    let monte_carlo = monte_carlo(&base, path, opts, &pool_all, threads)?;

    // --- Set-up per case: shipped <size> against MuJoCo's default.
    let scratch = Scratch::new()?;
    let written = base.clone().resolve(path, None)?;
    let ticks1 = written.control_every;
    let one = resolve_with(&base, path, None, ticks1, None)?;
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
    let one_default = resolve_with(&base, path, Some(&unsized_path), ticks1, None)?;
    let long = resolve_with(&base, path, None, opts.sweep_steps, None)?;
    let long_default = resolve_with(&base, path, Some(&unsized_path), opts.sweep_steps, None)?;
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

    // --- Outputs of `cosim run` on the scenario as written.
    let out_reps = 3;
    let (mut run_s, mut csv_s, mut fig_s) = (vec![], vec![], vec![]);
    let (mut rows, mut columns, mut csv_bytes) = (0, 0, 0);
    for _ in 0..out_reps {
        let (s, out) = seconds(|| run_scenario(&written, PlantKind::Mujoco));
        let out = out?;
        let summary = summary::summarize(&written, &out, PlantKind::Mujoco)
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
    drop(scratch);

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
    if threads == 2 {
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
        sweep,
        monte_carlo,
        setup,
        output,
        targets,
        total_s: started.elapsed().as_secs_f64(),
    })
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
