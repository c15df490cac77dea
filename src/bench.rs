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
//! - **minimal loop**: the real loop ([`cosim::run_into`]: every stage, the controller, the
//!   forces) recording into a null sink: the full loop less keeping the log.
//! - **full loop**: [`cosim::run`] of the same scenario, cut to the same number of physics steps:
//!   controller tick, external forces, logging, and the run's own set-up (mjData, controller,
//!   log reservation) and post-pass. Parsing the scenario and compiling the model (`resolve`)
//!   happen before the clock starts; they are done once per case, not once per step.
//! - The loops alternate (bare, bare + force, minimal, full, …, for Euler and RK4 in turn) so that
//!   drifting machine load hits them alike; each quantity is reported as the median with its
//!   spread (min, quartiles, max) over the repetitions, and the ratio full / bare is taken per
//!   repetition pair before its median.
//! - Micro-benchmarks of the analytic model (tip x, J, J̇, M, C, g in one
//!   [`PlanarChain::dynamics`] call) and of one [`ImpedanceController::tick`], n = 3 and 4.
//! - A sweep: the scenario's first force scaled over `sweep_cases` levels, each case resolved
//!   before the clock starts, run on a rayon pool of 1 thread and of all cores.
//! - Set-up cost per case, each timed right after a whole case (as a sweep worker meets it):
//!   `mjData` creation with the model's `<size>` and with MuJoCo's
//!   default size, `mj_resetData`, and a one-tick [`cosim::run`] (its whole fixed cost).
//! - Output cost of `cosim run`: the CSV and the figures of the full scenario, written to a
//!   temporary directory.
//!
//! [`run`] returns a [`BenchReport`]; the CLI only prints it.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use crate::control::ImpedanceController;
use crate::cosim::{self, PlantKind, SetupError};
use crate::forces::ForceProfile;
use crate::mj::{self, Data, Integrator, MjError};
use crate::model::{ChainParams, LinkParams, PlanarChain, VecN};
use crate::output::{self, OutputError};
use crate::report;
use crate::scenario::{Resolved, Scenario, ScenarioError};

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

/// Median and spread of repeated measurements (same unit as the quantity).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Smallest.
    pub min: f64,
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Largest.
    pub max: f64,
    /// Number of repetitions.
    pub samples: usize,
}

impl Spread {
    /// Order statistics of `v` (quartiles by linear interpolation); all NaN if `v` is empty.
    pub fn of(v: &[f64]) -> Spread {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        let at = |p: f64| -> f64 {
            if s.is_empty() {
                return f64::NAN;
            }
            let x = p * (s.len() - 1) as f64;
            let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
            s[lo] + (s[hi] - s[lo]) * (x - lo as f64)
        };
        Spread {
            min: at(0.0),
            q1: at(0.25),
            median: at(0.5),
            q3: at(0.75),
            max: at(1.0),
            samples: s.len(),
        }
    }
}

/// Where the numbers were taken.
#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    /// `model name` of /proc/cpuinfo.
    pub cpu: String,
    /// Logical cores available to the process.
    pub logical_cores: usize,
    /// 1-minute load average when the benchmark started (other work on the machine skews the
    /// numbers; above ~0.5 per core they are suspect).
    pub loadavg_1min_at_start: Option<f64>,
    /// The same when it ended: a rise means other work competed with the measurement.
    pub loadavg_1min_at_end: Option<f64>,
    /// MuJoCo library version.
    pub mujoco: String,
}

/// Bare `mj_step` loop against the full co-simulation loop, for one integrator.
#[derive(Debug, Clone, Serialize)]
pub struct LoopReport {
    /// MuJoCo integrator.
    pub integrator: Integrator,
    /// Physics step, s.
    pub physics_dt_s: f64,
    /// Physics steps per loop.
    pub steps: usize,
    /// Median time per step of the bare loop, µs.
    pub bare_us_per_step: f64,
    /// Median time per step of the full loop, µs.
    pub full_us_per_step: f64,
    /// Median over repetitions of full / bare (each full run against the bare run of the same
    /// repetition).
    pub full_over_bare: f64,
    /// min(full) / min(bare): on a machine shared with other work, interference only ever adds
    /// time, so the fastest repetition of each loop is the least disturbed estimate.
    pub full_over_bare_best: f64,
    /// What the full loop adds per step, µs: the median over repetitions of full − bare (each
    /// difference within one repetition, like every split below, so slow drift cancels).
    pub harness_us_per_step: f64,
    /// Median time per step of the bare loop with the scenario's external forces held in
    /// `xfrc_applied` (MuJoCo then maps them to joint torques inside every `mj_step`, at every
    /// RK4 stage), µs.
    pub bare_force_us_per_step: f64,
    /// Of `harness_us_per_step`, what MuJoCo itself spends applying the forces
    /// (median of bare_force − bare), µs.
    pub mujoco_force_us_per_step: f64,
    /// Of `harness_us_per_step`, what the Rust side costs (full − bare_force): controller,
    /// kinematics, force profiles, logging, per-run set-up and post-pass (median of
    /// full − bare_force), µs.
    pub rust_us_per_step: f64,
    /// Median time per step of the smallest co-simulation: the bare loop with forces plus one
    /// controller tick per control period (read q, q̇, tick, write the torque, set the
    /// forces), no logging, no plant kinematics, no ideal response, µs. The floor of any
    /// harness that runs this controller at this rate.
    pub minimal_us_per_step: f64,
    /// Of `rust_us_per_step`, the controller and the plant I/O (median of
    /// minimal − bare_force), µs.
    pub controller_us_per_step: f64,
    /// Of `rust_us_per_step`, everything else (full − minimal): plant kinematics, logging,
    /// the ideal impedance response, checks, per-run set-up and post-pass (median of
    /// full − minimal), µs.
    pub bookkeeping_us_per_step: f64,
    /// Median over repetitions of minimal / bare: the best ratio any harness of this
    /// controller could reach here.
    pub minimal_over_bare: f64,
    /// Median over repetitions of full / bare_force: the harness against MuJoCo doing the same
    /// physics.
    pub full_over_bare_force: f64,
    /// Spread of the bare loop, µs per step.
    pub bare_us_per_step_spread: Spread,
    /// Spread of the bare loop with forces, µs per step.
    pub bare_force_us_per_step_spread: Spread,
    /// Spread of the minimal loop, µs per step.
    pub minimal_us_per_step_spread: Spread,
    /// Spread of the full loop, µs per step.
    pub full_us_per_step_spread: Spread,
    /// Spread of the ratio.
    pub full_over_bare_spread: Spread,
    /// Spread of full / bare_force.
    pub full_over_bare_force_spread: Spread,
    /// The target: full / bare at most this.
    pub target_full_over_bare_max: f64,
}

/// The analytic model: one [`PlanarChain::dynamics`] call (tip x, ẋ, J, J̇, M, C, g, b).
#[derive(Debug, Clone, Serialize)]
pub struct AnalyticReport {
    /// n = 3 (Table I), ns per evaluation (median).
    pub n3_ns_per_eval: f64,
    /// n = 4, ns per evaluation (median).
    pub n4_ns_per_eval: f64,
    /// Spread, n = 3, ns.
    pub n3_ns_per_eval_spread: Spread,
    /// Spread, n = 4, ns.
    pub n4_ns_per_eval_spread: Spread,
    /// Calls per repetition.
    pub calls_per_rep: usize,
}

/// One [`ImpedanceController::tick`] (analytic model, task space, null space, torques, ξ).
#[derive(Debug, Clone, Serialize)]
pub struct ControllerReport {
    /// n = 3 (Table I, the paper's gains), ns per tick (median).
    pub n3_ns_per_tick: f64,
    /// n = 4, ns per tick (median).
    pub n4_ns_per_tick: f64,
    /// Spread, n = 3, ns.
    pub n3_ns_per_tick_spread: Spread,
    /// Spread, n = 4, ns.
    pub n4_ns_per_tick_spread: Spread,
    /// Calls per repetition.
    pub calls_per_rep: usize,
}

/// The sweep: many independent cases, 1 thread against all cores.
#[derive(Debug, Clone, Serialize)]
pub struct SweepReport {
    /// Cases per sweep.
    pub cases: usize,
    /// Physics steps per case.
    pub steps_per_case: usize,
    /// Integrator of the cases (the scenario's).
    pub integrator: Integrator,
    /// Threads of the parallel sweep.
    pub threads: usize,
    /// Cases per second with 1 thread (median).
    pub cases_per_s_1_thread: f64,
    /// Cases per second with `threads` threads (median).
    pub cases_per_s_all_threads: f64,
    /// Median of the per-repetition speed-ups (all threads / 1 thread).
    pub speedup: f64,
    /// One case on 1 thread, ms (median).
    pub case_ms_1_thread: f64,
    /// The same per physics step, µs.
    pub us_per_step_1_thread: f64,
    /// Spread of cases/s with 1 thread.
    pub cases_per_s_1_thread_spread: Spread,
    /// Spread of cases/s with all threads.
    pub cases_per_s_all_threads_spread: Spread,
    /// Spread of the speed-up.
    pub speedup_spread: Spread,
    /// Cases that stopped early (0 expected; they still count as cases).
    pub aborted_cases: usize,
    /// The target: speed-up at least this with 2 threads.
    pub target_speedup_min_2_threads: f64,
}

/// Fixed cost of one case.
#[derive(Debug, Clone, Serialize)]
pub struct SetupReport {
    /// The model's `<size>` element, as written (None if it has none).
    pub size_element: Option<String>,
    /// `mj_makeData` with the model as shipped, right after a whole sweep case, µs (median).
    pub data_make_us_sized: f64,
    /// The same with the `<size>` element removed (MuJoCo 2.2's default stack), µs (median).
    pub data_make_us_default: f64,
    /// `mj_resetData` on existing data (the alternative to making data per case), µs (median).
    pub data_reset_us: f64,
    /// A one-tick [`cosim::run`] right after a whole sweep case: all its fixed cost (mjData,
    /// controller, log, post-pass) plus one step, shipped model, µs (median).
    pub run_fixed_us_sized: f64,
    /// The same with MuJoCo's default `<size>`, µs (median).
    pub run_fixed_us_default: f64,
    /// `run_fixed_us_sized` as a fraction of one sweep case on 1 thread.
    pub fixed_share_of_sweep_case: f64,
    /// `run_fixed_us_default` as a fraction of the same case.
    pub fixed_share_of_sweep_case_default_size: f64,
    /// Spread of `data_make_us_sized`.
    pub data_make_us_sized_spread: Spread,
    /// Spread of `data_make_us_default`.
    pub data_make_us_default_spread: Spread,
}

/// What writing the outputs of `cosim run` costs, against the simulation itself.
#[derive(Debug, Clone, Serialize)]
pub struct OutputReport {
    /// Rows of the CSV (control ticks of the scenario as written).
    pub rows: usize,
    /// Columns of the CSV.
    pub columns: usize,
    /// The run ([`cosim::run`]) of the scenario as written, ms (median).
    pub run_ms: f64,
    /// Writing `timeseries.csv`, ms (median; as measured by [`output::write_run`]).
    pub csv_ms: f64,
    /// Drawing the three figures, ms (median).
    pub figures_ms: f64,
    /// Size of the CSV, MB.
    pub csv_mb: f64,
    /// Repetitions.
    pub reps: usize,
}

/// One of the targets.
#[derive(Debug, Clone, Serialize)]
pub struct Target {
    /// What is compared.
    pub quantity: String,
    /// The limit, with its comparison.
    pub limit: String,
    /// The measured median.
    pub measured: f64,
    /// Whether the target holds in this run.
    pub holds: bool,
}

/// Everything `cosim bench` measured.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Where.
    pub machine: Machine,
    /// The scenario file.
    pub scenario: String,
    /// Repetitions of the bare and full loops.
    pub reps: usize,
    /// Euler.
    pub euler: LoopReport,
    /// RK4.
    pub rk4: LoopReport,
    /// Analytic model.
    pub analytic: AnalyticReport,
    /// Controller tick.
    pub controller: ControllerReport,
    /// Sweep.
    pub sweep: SweepReport,
    /// Set-up per case.
    pub setup: SetupReport,
    /// CSV and figures.
    pub output: OutputReport,
    /// The targets and whether each holds.
    pub targets: Vec<Target>,
    /// Wall time of the whole benchmark, s.
    pub total_s: f64,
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
/// ([`cosim::run_into`]) with every stage, recording into a [`crate::record::NullSink`].
fn minimal_loop(r: &Resolved) -> Result<f64, BenchError> {
    let mut sink = crate::record::NullSink;
    let (s, out) = seconds(|| cosim::run_into(r, PlantKind::Mujoco, &mut sink));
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

/// The full loop: one [`cosim::run`], which must complete.
fn full_loop(r: &Resolved) -> Result<f64, BenchError> {
    let (s, out) = seconds(|| cosim::run(r, PlantKind::Mujoco));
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

/// Seconds per run of the bare loop, the bare loop with forces and the full loop.
#[derive(Default)]
struct LoopSamples {
    bare: Vec<f64>,
    bare_force: Vec<f64>,
    minimal: Vec<f64>,
    full: Vec<f64>,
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
        controller_us_per_step: diff(&mi, &bf),
        bookkeeping_us_per_step: diff(&f, &mi),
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

/// A 4-link chain (the shipped `models/planar4.json` arm) for the n = 4 micro-benchmarks.
pub fn four_link_params() -> ChainParams {
    let link = |mass, inertia, l: f64| LinkParams {
        mass,
        inertia,
        com: [l / 2.0, 0.0],
        next: [l, 0.0],
        offset: 0.0,
        armature: 0.0,
        damping: 0.0,
    };
    ChainParams {
        gravity: [0.0, -9.81],
        base: [0.0, 0.0],
        links: vec![
            link(8.0, 0.96, 1.2),
            link(6.0, 0.5, 1.0),
            link(4.0, 0.21, 0.8),
            link(2.0, 0.06, 0.6),
        ],
    }
}

/// Initial states of the micro-benchmarks: Table I at the paper's start, the 4-link arm bent.
pub const Q3: [f64; 3] = [1.022148, 1.609267, -2.631415];
/// See [`Q3`].
pub const Q4: [f64; 4] = [0.9, 1.2, -1.0, -0.8];

/// A controller for the `N`-link chain at `q0`, at rest, with the paper's gains and its target
/// at the initial tip position.
///
/// # Errors
/// The controller's own (e.g. a singular start).
pub fn micro_controller<const N: usize, const R: usize>(
    params: &ChainParams,
    q0: &VecN<N>,
) -> Result<ImpedanceController<N, R>, BenchError> {
    let chain = PlanarChain::<N>::new(params).map_err(|e| other(e.to_string()))?;
    let x0 = chain.tip_position(q0);
    let config = crate::control::ControllerConfig::section_iv(x0);
    ImpedanceController::<N, R>::new(chain, config, q0, &VecN::zeros())
        .map_err(|e| other(format!("micro-benchmark controller: {e}")))
}

/// ns per call of `f(i)` over `calls` calls.
fn ns_per_call(calls: usize, mut f: impl FnMut(usize)) -> f64 {
    let t = Instant::now();
    for i in 0..calls {
        f(i);
    }
    t.elapsed().as_nanos() as f64 / calls as f64
}

/// A joint state near `q0` that changes every call (so nothing can be hoisted out of the loop)
/// and repeats every 64 calls (so the state stays where the benchmark put it).
#[inline]
fn wiggle<const N: usize>(q0: &VecN<N>, i: usize) -> VecN<N> {
    let mut q = *q0;
    q[0] += (i & 63) as f64 * 1e-5;
    q
}

fn micro_dynamics<const N: usize>(
    chain: &PlanarChain<N>,
    q0: &VecN<N>,
    calls: usize,
) -> impl FnMut() -> f64 {
    let qd = VecN::<N>::from_fn(|i, _| 0.1 * (i as f64 + 1.0));
    move || {
        ns_per_call(calls, |i| {
            let q = wiggle(q0, i);
            black_box(black_box(chain).dynamics(black_box(&q), black_box(&qd)));
        })
    }
}

fn micro_tick<const N: usize, const R: usize>(
    ctrl: &mut ImpedanceController<N, R>,
    q0: &VecN<N>,
    calls: usize,
) -> Result<f64, BenchError> {
    let qd = VecN::<N>::zeros();
    let f = nalgebra::Vector2::new(20.0, 10.0);
    let tau_e = VecN::<N>::zeros();
    let mut failed = None;
    let ns = ns_per_call(calls, |i| {
        let q = wiggle(q0, i);
        match ctrl.tick(black_box(&q), black_box(&qd), &f, &tau_e, 1e-3) {
            Ok(o) => {
                black_box(o);
            }
            Err(e) => failed = Some(e),
        }
    });
    match failed {
        None => Ok(ns),
        Some(e) => Err(other(format!("micro-benchmark tick failed: {e}"))),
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

/// Runs every case on `pool`; returns (seconds, aborted cases).
fn sweep_once(pool: &rayon::ThreadPool, cases: &[Resolved]) -> Result<(f64, usize), BenchError> {
    let (s, res) = seconds(|| {
        pool.install(|| {
            cases
                .par_iter()
                // Keep only whether it completed: 64 logs held at once would be ~100 MB.
                .map(|r| cosim::run(r, PlantKind::Mujoco).map(|o| usize::from(o.abort.is_some())))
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

/// Runs the whole benchmark.
///
/// # Errors
/// [`BenchError`]: a scenario that does not resolve or does not complete, MuJoCo errors, or
/// files that cannot be written.
pub fn run(opts: &BenchOptions) -> Result<BenchReport, BenchError> {
    let started = Instant::now();
    if opts.steps == 0 || opts.reps == 0 || opts.sweep_cases == 0 || opts.sweep_steps == 0 {
        return Err(other(
            "steps, reps, sweep cases and sweep steps must be at least 1",
        ));
    }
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
    for _ in 0..opts.reps {
        for (k, r) in resolved.iter().enumerate() {
            samples[k].bare.push(bare_loop(r, opts.steps, false)?);
            samples[k].bare_force.push(bare_loop(r, opts.steps, true)?);
            samples[k].minimal.push(minimal_loop(r)?);
            samples[k].full.push(full_loop(r)?);
        }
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
    drop(resolved);

    // --- Analytic model and controller tick.
    let calls = opts.micro_calls.max(1);
    let micro_reps = opts.reps.max(3);
    let p3 = ChainParams::table1();
    let p4 = four_link_params();
    let c3 = PlanarChain::<3>::new(&p3).map_err(|e| other(e.to_string()))?;
    let c4 = PlanarChain::<4>::new(&p4).map_err(|e| other(e.to_string()))?;
    let (q3, q4) = (VecN::<3>::from(Q3), VecN::<4>::from(Q4));
    let mut ctrl3 = micro_controller::<3, 1>(&p3, &q3)?;
    let mut ctrl4 = micro_controller::<4, 2>(&p4, &q4)?;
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
        n3_ns_per_tick: t3.median,
        n4_ns_per_tick: t4.median,
        n3_ns_per_tick_spread: t3,
        n4_ns_per_tick_spread: t4,
        calls_per_rep: calls,
    };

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
        let (s, out) = seconds(|| cosim::run(&written, PlantKind::Mujoco));
        let out = out?;
        let summary = report::summarize(&written, &out, PlantKind::Mujoco)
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
    if threads == 2 {
        targets.push(target(
            "sweep.speedup (2 threads)",
            ">= 1.8",
            sweep.speedup,
            sweep.speedup >= 1.8,
        ));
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
        sweep,
        setup,
        output,
        targets,
        total_s: started.elapsed().as_secs_f64(),
    })
}

impl BenchReport {
    /// The plain-text table `cosim bench` prints.
    pub fn table(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        let m = &self.machine;
        let load = |l: Option<f64>| l.map_or_else(|| "n/a".to_string(), |l| format!("{l:.2}"));
        let _ = writeln!(
            s,
            "cosim bench — {} ({} logical cores, 1-min load {} at start, {} at end), MuJoCo {}, scenario {}",
            m.cpu,
            m.logical_cores,
            load(m.loadavg_1min_at_start),
            load(m.loadavg_1min_at_end),
            m.mujoco,
            self.scenario
        );
        let _ = writeln!(
            s,
            "median [min … max] over {} interleaved repetitions; full loop = cosim::run (controller, forces, logging, per-run set-up), scenario parsing and model compilation excluded",
            self.reps
        );
        let _ = writeln!(
            s,
            "\n{:<44} {:>12}  {:<22} unit",
            "quantity", "median", "[min … max]"
        );
        let row = |s: &mut String, name: &str, v: f64, sp: Option<&Spread>, unit: &str| {
            let range = sp.map_or_else(String::new, |p| {
                format!("[{} … {}]", fmt(p.min), fmt(p.max))
            });
            let _ = writeln!(s, "{name:<44} {:>12}  {range:<22} {unit}", fmt(v));
        };
        for l in [&self.euler, &self.rk4] {
            let name = format!("{:?}", l.integrator).to_lowercase();
            let _ = writeln!(s, "{name} (dt = {} s, {} steps)", l.physics_dt_s, l.steps);
            row(
                &mut s,
                "  bare mj_step loop",
                l.bare_us_per_step,
                Some(&l.bare_us_per_step_spread),
                "µs/step",
            );
            row(
                &mut s,
                "  bare loop + the scenario's xfrc_applied",
                l.bare_force_us_per_step,
                Some(&l.bare_force_us_per_step_spread),
                "µs/step",
            );
            row(
                &mut s,
                "  minimal loop (+ controller, no logging)",
                l.minimal_us_per_step,
                Some(&l.minimal_us_per_step_spread),
                "µs/step",
            );
            row(
                &mut s,
                "  full co-simulation loop",
                l.full_us_per_step,
                Some(&l.full_us_per_step_spread),
                "µs/step",
            );
            row(
                &mut s,
                "  full − bare (paired, see below)",
                l.harness_us_per_step,
                None,
                "µs/step",
            );
            row(
                &mut s,
                "    ↳ MuJoCo applying the force",
                l.mujoco_force_us_per_step,
                None,
                "µs/step",
            );
            row(
                &mut s,
                "    ↳ controller tick + plant I/O",
                l.controller_us_per_step,
                None,
                "µs/step",
            );
            row(
                &mut s,
                "    ↳ logging, kinematics, checks, set-up",
                l.bookkeeping_us_per_step,
                None,
                "µs/step",
            );
            row(
                &mut s,
                &format!("  full / bare (target ≤ {})", l.target_full_over_bare_max),
                l.full_over_bare,
                Some(&l.full_over_bare_spread),
                "×",
            );
            row(
                &mut s,
                "  full / bare, fastest repetition of each",
                l.full_over_bare_best,
                None,
                "×",
            );
            row(
                &mut s,
                "  full / (bare + force)",
                l.full_over_bare_force,
                Some(&l.full_over_bare_force_spread),
                "×",
            );
            row(
                &mut s,
                "  minimal / bare (floor of any harness)",
                l.minimal_over_bare,
                None,
                "×",
            );
        }
        let a = &self.analytic;
        let _ = writeln!(s, "analytic model (x, ẋ, J, J̇, M, C, g in one call)");
        row(
            &mut s,
            "  n = 3 (target ≤ 300)",
            a.n3_ns_per_eval,
            Some(&a.n3_ns_per_eval_spread),
            "ns/eval",
        );
        row(
            &mut s,
            "  n = 4",
            a.n4_ns_per_eval,
            Some(&a.n4_ns_per_eval_spread),
            "ns/eval",
        );
        let c = &self.controller;
        let _ = writeln!(s, "controller tick (model + task + null space + τ)");
        row(
            &mut s,
            "  n = 3",
            c.n3_ns_per_tick,
            Some(&c.n3_ns_per_tick_spread),
            "ns/tick",
        );
        row(
            &mut s,
            "  n = 4",
            c.n4_ns_per_tick,
            Some(&c.n4_ns_per_tick_spread),
            "ns/tick",
        );
        let w = &self.sweep;
        let _ = writeln!(
            s,
            "sweep ({} cases × {} steps, {:?}, force level 0 … 2×)",
            w.cases, w.steps_per_case, w.integrator
        );
        row(
            &mut s,
            "  1 thread",
            w.cases_per_s_1_thread,
            Some(&w.cases_per_s_1_thread_spread),
            "cases/s",
        );
        row(
            &mut s,
            &format!("  {} threads", w.threads),
            w.cases_per_s_all_threads,
            Some(&w.cases_per_s_all_threads_spread),
            "cases/s",
        );
        row(
            &mut s,
            &format!(
                "  speed-up (target ≥ {} with 2)",
                w.target_speedup_min_2_threads
            ),
            w.speedup,
            Some(&w.speedup_spread),
            "×",
        );
        row(
            &mut s,
            "  one case, 1 thread",
            w.case_ms_1_thread,
            None,
            "ms",
        );
        let u = &self.setup;
        let _ = writeln!(
            s,
            "set-up per case ({} as shipped vs MuJoCo's default size)",
            u.size_element.as_deref().unwrap_or("no <size>")
        );
        row(
            &mut s,
            "  mj_makeData after a case, shipped",
            u.data_make_us_sized,
            Some(&u.data_make_us_sized_spread),
            "µs",
        );
        row(
            &mut s,
            "  mj_makeData after a case, default size",
            u.data_make_us_default,
            Some(&u.data_make_us_default_spread),
            "µs",
        );
        row(&mut s, "  mj_resetData", u.data_reset_us, None, "µs");
        row(
            &mut s,
            "  one-tick cosim::run after a case, shipped",
            u.run_fixed_us_sized,
            None,
            "µs",
        );
        row(
            &mut s,
            "  one-tick cosim::run after a case, default",
            u.run_fixed_us_default,
            None,
            "µs",
        );
        row(
            &mut s,
            "  fixed cost / sweep case, shipped",
            100.0 * u.fixed_share_of_sweep_case,
            None,
            "%",
        );
        row(
            &mut s,
            "  fixed cost / sweep case, default size",
            100.0 * u.fixed_share_of_sweep_case_default_size,
            None,
            "%",
        );
        let o = &self.output;
        let _ = writeln!(
            s,
            "cosim run outputs ({} rows × {} columns, {:.1} MB CSV)",
            o.rows, o.columns, o.csv_mb
        );
        row(&mut s, "  the run itself", o.run_ms, None, "ms");
        row(&mut s, "  write timeseries.csv", o.csv_ms, None, "ms");
        row(&mut s, "  draw the 3 figures", o.figures_ms, None, "ms");
        let _ = writeln!(s, "\ntargets");
        for t in &self.targets {
            let _ = writeln!(
                s,
                "  {:<42} {:>12}  {:<22} {}",
                t.quantity,
                fmt(t.measured),
                t.limit,
                if t.holds { "holds" } else { "MISSED" }
            );
        }
        let _ = writeln!(
            s,
            "  {:<42} {:>12}  {:<22} cargo test --release --test alloc",
            "heap allocations per step", "0", "= 0"
        );
        let _ = write!(s, "\n(total {:.1} s)", self.total_s);
        s
    }
}

/// 4 significant digits, no exponent for the magnitudes printed here.
fn fmt(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    let decimals = if a >= 1000.0 {
        0
    } else if a >= 100.0 {
        1
    } else if a >= 10.0 {
        2
    } else {
        3
    };
    format!("{x:.decimals$}")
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
