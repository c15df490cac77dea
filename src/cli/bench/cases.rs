//! The studies `cosim bench` times: a grid sweep on 1 thread and on all (the scenario's first
//! force scaled), and a Monte-Carlo sample through the sweep's own per-case code against bare
//! `mj_step` loops of the same steps.

use std::path::Path;

use rayon::prelude::*;

use super::loops::bare_loop;
use super::report::{MonteCarloReport, Spread, SweepReport};
use super::{BenchError, BenchOptions, other, resolve_with, scale_profile, seconds};
use crate::cosim::{PlantKind, SetupError, run as run_scenario};
use crate::scenario::{Resolved, Scenario};

/// The Monte-Carlo row: `opts.sweep_cases` draws of the link masses, each case run by the
/// sweep's own per-case code, against as many bare loops of the same steps on the same pool.
pub(super) fn monte_carlo(
    base: &Scenario,
    path: &Path,
    opts: &BenchOptions,
    threads: usize,
) -> Result<MonteCarloReport, BenchError> {
    use crate::study::sweep::{DistSpec, Sampling};
    let pool = &pool(threads)?;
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

/// The grid sweep on 1 thread and on `threads`: the scenario's first force scaled 0 … 2×.
pub(super) fn sweep_report(
    base: &Scenario,
    path: &Path,
    opts: &BenchOptions,
    threads: usize,
) -> Result<SweepReport, BenchError> {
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
    Ok(sweep)
}
