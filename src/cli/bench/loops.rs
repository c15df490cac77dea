//! The loops `cosim bench` times: bare `mj_step`, bare with the scenario's forces, the real loop
//! into a null sink (minimal), the same with each stage timed in place (profiled), and the full
//! `crate::run`; and the report of one integrator from their interleaved repetitions.

use std::path::Path;
use std::time::Instant;

use super::report::{LoopReport, Spread, StageTime};
use super::{BenchError, BenchOptions, other, resolve_with, seconds};
use crate::cosim::{PlantKind, run as run_scenario, run_into};
use crate::mj::{Data, Integrator};
use crate::record::stages::{STAGES, clock_read_ns};
use crate::record::{Profiled, Stage};
use crate::scenario::{Resolved, Scenario};

/// The bare loop: data for the model at the scenario's initial state, then `steps` × mj_step.
///
/// With `forces`, the scenario's forces that act on a body are held in `xfrc_applied` at their
/// value at the end of the run (what MuJoCo then does with them inside `mj_step` is part of the
/// physics the full loop asks for, not of the harness). Forces without a body are applied by
/// the harness itself each step and are left out here.
pub(super) fn bare_loop(r: &Resolved, steps: usize, forces: bool) -> Result<f64, BenchError> {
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
pub(super) fn full_loop(r: &Resolved) -> Result<f64, BenchError> {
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

/// Bare against minimal, profiled and full loops, Euler and RK4, interleaved: their reports and
/// the scenario's joint count.
pub(super) fn loops(
    base: &Scenario,
    path: &Path,
    opts: &BenchOptions,
) -> Result<(LoopReport, LoopReport, usize), BenchError> {
    let integrators = [Integrator::Euler, Integrator::Rk4];
    let targets_ratio = [1.25, 1.10];
    let resolved: Vec<Resolved> = integrators
        .iter()
        .map(|&i| resolve_with(base, path, None, opts.steps, Some(i)))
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
    Ok((euler, rk4, n))
}
