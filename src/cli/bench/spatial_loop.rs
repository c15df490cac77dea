//! The spatial loop row of `cosim bench`: the paper's law on the shipped 7-DOF arm with a 3-D
//! position task (`scenarios/panda7-paper.json`: models/panda7.xml, RK4 at 1 ms, the law built
//! from its registry entry exactly as `cosim run` builds it, [`crate::spatial_run`]) in the
//! spatial loop into a null sink (every stage, the law), against bare RK4 `mj_step` of the same
//! arm from the same state; each stage of the loop, the law's tick among them, timed in place
//! ([`Profiled`]). The three loops are interleaved like the planar ones and reported as medians.
//! Target (issue 23): loop ≤ 1.3 × bare RK4.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use super::report::{Spread, StageTime};
use super::{BenchError, other};
use crate::cosim::PlantKind;
use crate::model::VecN;
use crate::model::spatial::SpatialChain;
use crate::record::stages::{STAGES, clock_read_ns};
use crate::record::{NullSink, Profiled, Stage};
use crate::scenario::spatial::{SpatialResolved, SpatialScenario};
use crate::sim::{Plant, SpatialMujocoPlant};
use crate::spatial_run::run_spatial_into;

/// The spatial scenario the row runs (relative to the working directory, like the planar
/// default `scenarios/paper.json`).
pub const SCENARIO: &str = "scenarios/panda7-paper.json";

/// The target: the spatial loop at most this many times bare RK4.
pub const TARGET_LOOP_OVER_BARE: f64 = 1.3;

/// The spatial loop against bare RK4 on the 7-DOF arm.
#[derive(Debug, Clone, Serialize)]
pub struct SpatialLoopReport {
    /// The scenario.
    pub scenario: String,
    /// Its law.
    pub law: String,
    /// Hinges and task dimension.
    pub joints: usize,
    /// Task dimension m.
    pub task_dim: usize,
    /// Physics steps per loop.
    pub steps: usize,
    /// Bare `mj_step` (the arm's RK4) from the scenario's start, µs per step (median).
    pub bare_rk4_us_per_step: f64,
    /// Spread of the bare loop.
    pub bare_rk4_us_per_step_spread: Spread,
    /// The spatial loop (every stage, the law) into a null sink, set-up included, µs per step.
    pub loop_us_per_step: f64,
    /// Spread of the loop.
    pub loop_us_per_step_spread: Spread,
    /// Loop over bare (median of the interleaved pairs).
    pub loop_over_bare: f64,
    /// Spread of the ratio.
    pub loop_over_bare_spread: Spread,
    /// The law's tick timed in place in the loop (the `law` stage), µs per step.
    pub law_tick_in_loop_us: f64,
    /// `mj_step` timed in place in the loop (the `physics` stage), µs per step: the bare loop
    /// starts at the same state but nothing holds the arm, which falls under gravity (its
    /// limited joints then cost MuJoCo other work per step than the held arm does), so the
    /// ratio to this is the second reading of the same target.
    pub physics_in_loop_us: f64,
    /// The loop over its own `mj_step` time in place.
    pub loop_over_physics_in_loop: f64,
    /// Every stage in place, µs per step (less one clock read per lap).
    pub stages: Vec<StageTime>,
    /// The target ratio.
    pub target_loop_over_bare_max: f64,
    /// Whether the ratio is within it.
    pub holds: bool,
}

fn resolve(path: &Path, steps: usize) -> Result<SpatialResolved, BenchError> {
    let mut s = SpatialScenario::from_file(path)?;
    let r = s.clone().resolve(path, None)?;
    s.duration = steps as f64 * r.physics_dt;
    Ok(s.resolve(path, None)?)
}

/// Bare RK4 steps of the arm from the scenario's start (the plant built before the clock),
/// held by the constant gravity torque of the start: an arm left to fall would run into its
/// joint limits, and MuJoCo's constraint solver would make each bare step dearer than the
/// controlled arm's (measured 30.0 against 21.9 µs per step in place).
fn bare(r: &SpatialResolved, steps: usize) -> Result<f64, BenchError> {
    let q0 = VecN::<7>::from_column_slice(&r.q0);
    let qd0 = VecN::<7>::from_column_slice(&r.qd0);
    let chain = SpatialChain::<7>::new(&r.arm.params).map_err(|e| other(e.to_string()))?;
    let mut p = SpatialMujocoPlant::<7>::new(&r.model, &r.arm, &q0, &qd0)
        .map_err(|e| other(e.to_string()))?;
    Plant::set_torque(&mut p, &chain.gravity_torque(&q0));
    let t = Instant::now();
    for _ in 0..steps {
        Plant::step(&mut p).map_err(|e| other(e.to_string()))?;
    }
    Ok(t.elapsed().as_secs_f64())
}

/// One run of the spatial loop into `sink`, which must complete.
fn run<S: crate::record::RecordSink>(r: &SpatialResolved, sink: &mut S) -> Result<(), BenchError> {
    let out = run_spatial_into(r, PlantKind::Mujoco, sink)?;
    match out.outcome.abort {
        Some(a) => Err(other(format!(
            "{}: the benchmark run stopped at t = {} s: {}",
            r.path.display(),
            a.time,
            a.reason
        ))),
        None => Ok(()),
    }
}

/// Times the spatial loop and bare RK4 on the 7-DOF arm: `reps` interleaved repetitions
/// (after one untimed round) of `steps` physics steps each.
///
/// # Errors
/// The scenario failing to load or to run to its end.
pub(super) fn spatial_loop(
    path: &Path,
    steps: usize,
    reps: usize,
) -> Result<SpatialLoopReport, BenchError> {
    let r = resolve(path, steps)?;
    if r.n() != 7 || r.m() != 3 {
        return Err(other(format!(
            "{}: the spatial loop row wants a 7-joint arm with a 3-D task, not n = {}, m = {}",
            path.display(),
            r.n(),
            r.m()
        )));
    }
    let steps = r.ticks * r.control_every;
    bare(&r, steps)?;
    run(&r, &mut NullSink)?;
    let clock_ns = clock_read_ns();
    let (mut b, mut l, mut st) = (Vec::new(), Vec::new(), Vec::<[f64; STAGES]>::new());
    for _ in 0..reps.max(1) {
        b.push(bare(&r, steps)? * 1e6 / steps as f64);
        let t = Instant::now();
        run(&r, &mut NullSink)?;
        l.push(t.elapsed().as_secs_f64() * 1e6 / steps as f64);
        let mut prof = Profiled::new(NullSink);
        run(&r, &mut prof)?;
        st.push(prof.per_step_us(steps, clock_ns));
    }
    let ratio: Vec<f64> = l.iter().zip(&b).map(|(l, b)| l / b).collect();
    let stages: Vec<StageTime> = Stage::ALL
        .iter()
        .enumerate()
        .map(|(i, s)| StageTime {
            stage: s.name(),
            us_per_step: Spread::of(&st.iter().map(|v| v[i]).collect::<Vec<_>>()).median,
        })
        .collect();
    let stage = |name: &str| {
        stages
            .iter()
            .find(|s| s.stage == name)
            .map_or(0.0, |s| s.us_per_step)
    };
    let (law, physics) = (stage(Stage::Law.name()), stage(Stage::Physics.name()));
    let (bs, ls, rs) = (Spread::of(&b), Spread::of(&l), Spread::of(&ratio));
    Ok(SpatialLoopReport {
        scenario: path.display().to_string(),
        law: r.scenario.controller.kind.clone(),
        joints: r.n(),
        task_dim: r.m(),
        steps,
        bare_rk4_us_per_step: bs.median,
        bare_rk4_us_per_step_spread: bs,
        loop_us_per_step: ls.median,
        loop_us_per_step_spread: ls,
        loop_over_bare: rs.median,
        loop_over_bare_spread: rs,
        law_tick_in_loop_us: law,
        physics_in_loop_us: physics,
        loop_over_physics_in_loop: ls.median / physics,
        stages,
        target_loop_over_bare_max: TARGET_LOOP_OVER_BARE,
        holds: rs.median <= TARGET_LOOP_OVER_BARE,
    })
}

/// The rows of the printed table.
pub(super) fn table_rows(s: &mut String, r: &SpatialLoopReport) {
    let _ = writeln!(
        s,
        "spatial loop, {} ({} law, {} DOF, {}-D task, RK4, {} steps)",
        r.scenario, r.law, r.joints, r.task_dim, r.steps
    );
    let line = |s: &mut String, name: &str, v: f64, p: &Spread, unit: &str| {
        let _ = writeln!(
            s,
            "{:<44} {:>12.3}  {:<22} {unit}",
            name,
            v,
            format!("[{:.3} … {:.3}]", p.min, p.max)
        );
    };
    line(
        s,
        "  bare RK4 mj_step",
        r.bare_rk4_us_per_step,
        &r.bare_rk4_us_per_step_spread,
        "µs/step",
    );
    line(
        s,
        "  spatial loop (null sink)",
        r.loop_us_per_step,
        &r.loop_us_per_step_spread,
        "µs/step",
    );
    line(
        s,
        &format!(
            "  loop / bare (target ≤ {:.2})",
            r.target_loop_over_bare_max
        ),
        r.loop_over_bare,
        &r.loop_over_bare_spread,
        "",
    );
    let _ = writeln!(
        s,
        "{:<44} {:>12.3}  {:<22} (its mj_step in place {:.3} µs/step)",
        "  loop / its own mj_step in place", r.loop_over_physics_in_loop, "", r.physics_in_loop_us
    );
    let stages: Vec<String> = r
        .stages
        .iter()
        .map(|t| format!("{} {:.3}", t.stage, t.us_per_step))
        .collect();
    let _ = writeln!(s, "  stages in place, µs/step: {}", stages.join(", "));
}
