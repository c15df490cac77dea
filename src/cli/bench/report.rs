//! What `cosim bench` measured ([`BenchReport`] and its parts, each number with its unit) and
//! the table it prints.

use serde::Serialize;

use crate::mj::Integrator;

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
    /// Median time per step of the real loop recording into a null sink: every stage (plant
    /// kinematics, sensing, the controller tick, the ideal response, checks, actuation, the
    /// channels filled), nothing kept, µs.
    pub minimal_us_per_step: f64,
    /// Of `rust_us_per_step`, the loop itself: every stage, the law's tick included (median of
    /// minimal − bare_force), µs.
    pub stages_and_law_us_per_step: f64,
    /// Of `rust_us_per_step`, keeping the log in memory and the per-run set-up (median of
    /// full − minimal), µs.
    pub log_and_setup_us_per_step: f64,
    /// Each stage of the real loop timed in place (the minimal loop recording through
    /// `record::Profiled`): the median over repetitions of each stage's µs per step, less one
    /// clock read per lap (`clock_read_ns`), in loop order.
    pub stages: Vec<StageTime>,
    /// The stages other than the law and the physics, summed, µs per step: what the harness
    /// adds around the law (the target: less than the law's own tick).
    pub around_law_us_per_step: f64,
    /// The cost of one clock read (`Instant::now`) on this machine, ns, subtracted once per
    /// stage and tick above.
    pub clock_read_ns: f64,
    /// The scenario's law's tick measured alone (the registry micro-benchmark below, on a
    /// 3- or 4-link arm), µs, beside its `law` stage in the loop.
    pub law_tick_alone_us: Option<f64>,
    /// Median over repetitions of minimal / bare: the loop's cost without any record kept.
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

/// A Monte-Carlo sample (`cosim sweep --samples`, the cases as the study runs them: a perturbed
/// plant built per draw, the law, metrics and classification; no journal) against bare
/// `mj_step` loops of the same number of steps per case, both on every thread.
#[derive(Debug, Clone, Serialize)]
pub struct MonteCarloReport {
    /// Cases drawn.
    pub cases: usize,
    /// Physics steps per case.
    pub steps_per_case: usize,
    /// The draws (`--dist`).
    pub dist: String,
    /// Threads.
    pub threads: usize,
    /// Whether the scenario's analysis probes ran (a Monte-Carlo sweep's default: no).
    pub probes: bool,
    /// Seconds for the sample (median of the repetitions).
    pub monte_carlo_s: f64,
    /// Seconds for as many bare loops of as many steps (with the scenario's forces held in
    /// `xfrc_applied`), same threads.
    pub bare_s: f64,
    /// monte_carlo_s / bare_s (median over repetitions, each against its own bare run).
    pub over_bare: f64,
    /// Cases per second on every thread.
    pub cases_per_s: f64,
    /// Cases that did not complete (diverged or could not run).
    pub not_completed: usize,
    /// The target: over_bare at most this (for the 12 s paper scenario, issue 27).
    pub target_over_bare_max: f64,
}

/// One stage of the loop, timed in place.
#[derive(Debug, Clone, Serialize)]
pub struct StageTime {
    /// `record::Stage::name`.
    pub stage: &'static str,
    /// Median µs per physics step.
    pub us_per_step: f64,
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
    /// Every registered law's tick, built through the registry and boxed as a run holds it
    /// (the same start, target and gains; the paper's beside its direct tick above shows what
    /// the box costs).
    pub laws: Vec<KindTick>,
}

/// One baseline's tick, median over the repetitions.
#[derive(Debug, Clone, Serialize)]
pub struct KindTick {
    /// Its `controller.kind`.
    pub kind: &'static str,
    /// n = 3, ns per tick.
    pub n3_ns_per_tick: f64,
    /// n = 4, ns per tick.
    pub n4_ns_per_tick: f64,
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
    /// A one-tick [`crate::run`] right after a whole sweep case: all its fixed cost (mjData,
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
    /// The run ([`crate::run`]) of the scenario as written, ms (median).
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
    /// The 7-DOF spatial model set.
    pub spatial: super::spatial::SpatialBenchReport,
    /// The paper's law on the 7-DOF arm in the spatial loop against bare RK4 (`None` when
    /// `scenarios/panda7-paper.json` is not found from the working directory).
    pub spatial_loop: Option<super::spatial_loop::SpatialLoopReport>,
    /// Sweep.
    pub sweep: SweepReport,
    /// A Monte-Carlo sample through the study's own per-case code against bare MuJoCo.
    pub monte_carlo: MonteCarloReport,
    /// Set-up per case.
    pub setup: SetupReport,
    /// CSV and figures.
    pub output: OutputReport,
    /// The targets and whether each holds.
    pub targets: Vec<Target>,
    /// Wall time of the whole benchmark, s.
    pub total_s: f64,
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
            "median [min … max] over {} interleaved repetitions; full loop = crate::run (controller, forces, logging, per-run set-up), scenario parsing and model compilation excluded",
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
                "  minimal loop (every stage, null sink)",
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
                "    ↳ stages and the law's tick",
                l.stages_and_law_us_per_step,
                None,
                "µs/step",
            );
            row(
                &mut s,
                "    ↳ keeping the log, set-up",
                l.log_and_setup_us_per_step,
                None,
                "µs/step",
            );
            let _ = writeln!(
                s,
                "  each stage in the loop (timed in place, one clock read of {:.1} ns taken off each)",
                l.clock_read_ns
            );
            for st in &l.stages {
                row(
                    &mut s,
                    &format!("    {}", st.stage),
                    st.us_per_step,
                    None,
                    "µs/step",
                );
            }
            row(
                &mut s,
                "    around the law (all but law, physics)",
                l.around_law_us_per_step,
                None,
                "µs/step",
            );
            if let Some(t) = l.law_tick_alone_us {
                row(
                    &mut s,
                    "    the law's tick alone (micro)",
                    t,
                    None,
                    "µs/tick",
                );
            }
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
                "  minimal / bare (the loop, no record)",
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
        super::spatial::table_rows(&mut s, &self.spatial);
        match &self.spatial_loop {
            Some(l) => super::spatial_loop::table_rows(&mut s, l),
            None => {
                let _ = writeln!(
                    s,
                    "spatial loop: skipped ({} not found from the working directory)",
                    super::spatial_loop::SCENARIO
                );
            }
        }
        let c = &self.controller;
        let _ = writeln!(s, "paper controller tick (model + task + null space + τ)");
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
        for b in &c.laws {
            let _ = writeln!(
                s,
                "{} tick, registered and boxed (median over the repetitions)",
                b.kind
            );
            row(&mut s, "  n = 3", b.n3_ns_per_tick, None, "ns/tick");
            row(&mut s, "  n = 4", b.n4_ns_per_tick, None, "ns/tick");
        }
        let m = &self.monte_carlo;
        let _ = writeln!(
            s,
            "Monte-Carlo ({} cases × {} steps, {}, {} threads, probes {})",
            m.cases,
            m.steps_per_case,
            m.dist,
            m.threads,
            if m.probes { "on" } else { "off" }
        );
        row(&mut s, "  the sample", m.monte_carlo_s, None, "s");
        row(
            &mut s,
            "  bare mj_step loops, same steps",
            m.bare_s,
            None,
            "s",
        );
        row(
            &mut s,
            &format!("  sample / bare (target ≤ {})", m.target_over_bare_max),
            m.over_bare,
            None,
            "×",
        );
        row(&mut s, "  throughput", m.cases_per_s, None, "cases/s");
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
            "  one-tick crate::run after a case, shipped",
            u.run_fixed_us_sized,
            None,
            "µs",
        );
        row(
            &mut s,
            "  one-tick crate::run after a case, default",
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
