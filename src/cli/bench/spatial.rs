//! The spatial row of `cosim bench`: the 7-DOF model set on the shipped arm (models/panda7.xml,
//! built into the binary so the row does not depend on the working directory), one
//! `SpatialChain::<7>::dynamics` call at the flange site: pose, 6 × 7 J, classical J̇ q̇, M,
//! the Christoffel C, g (issue 22: "≤ 2.5 µs for M, C, g, J and J̇ q̇ together", pinocchio's C++
//! equivalent ~5 µs on the reference machine).
//!
//! Two clocks: wall time per call (median and spread over the repetitions, as every row of the
//! bench) and this thread's on-CPU time per call from `/proc/thread-self/schedstat` (what the
//! target is judged on: on a machine shared with other builds the wall clock also counts the
//! time the thread waits for a core). Kept in its own file with one call from [`super::run`]
//! and one from the table, so the main table can change without touching it.

use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Instant;

use serde::Serialize;

use super::report::Spread;
use super::{BenchError, other};
use crate::mj::Model;
use crate::mjcf::spatial_from_mjcf;
use crate::model::VecN;
use crate::model::spatial::SpatialChain;

/// The shipped 7-DOF arm, as compiled into the binary.
const PANDA7: &str = include_str!("../../../models/panda7.xml");

/// The target of issue 22 for the 7-DOF model set, ns per evaluation.
pub const TARGET_NS: f64 = 2500.0;

/// The spatial model set's cost.
#[derive(Debug, Clone, Serialize)]
pub struct SpatialBenchReport {
    /// The arm.
    pub model: &'static str,
    /// Its tip site.
    pub tip_site: &'static str,
    /// Hinges.
    pub joints: usize,
    /// What one evaluation computes.
    pub computes: &'static str,
    /// Wall time per evaluation, ns (median over the repetitions).
    pub ns_per_eval: f64,
    /// Spread of the wall time, ns.
    pub ns_per_eval_spread: Spread,
    /// On-CPU time per evaluation, ns (median), where the kernel reports it.
    pub cpu_ns_per_eval: Option<f64>,
    /// Calls per repetition.
    pub calls_per_rep: usize,
    /// The target, ns per evaluation.
    pub target_ns_per_eval: f64,
    /// Whether the on-CPU time (the wall time where there is none) is within the target.
    pub holds: bool,
}

/// This thread's on-CPU time so far (ns), or `None` where the kernel does not say.
fn on_cpu_ns() -> Option<u64> {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// Times the 7-DOF model set: `reps` repetitions (after one untimed) of `calls` calls, at a
/// state that changes every call (and repeats every 64) so nothing is hoisted out of the loop.
///
/// # Errors
/// The built-in model failing to load or to read as an arm (a broken build).
pub(super) fn spatial_row(calls: usize, reps: usize) -> Result<SpatialBenchReport, BenchError> {
    let model = Model::from_xml_str(PANDA7)?;
    let arm = spatial_from_mjcf(&model, "models/panda7.xml", "flange", None)
        .map_err(|e| other(e.to_string()))?;
    let chain = SpatialChain::<7>::new(&arm.params).map_err(|e| other(e.to_string()))?;
    let q0 = VecN::<7>::from([0.1, -0.785, 0.2, -2.356, 0.3, 1.571, 0.785]);
    let qd = VecN::<7>::from([0.3, -0.2, 0.1, 0.4, -0.5, 0.6, -0.7]);
    let calls = calls.max(1);
    let once = || {
        let (t, c0) = (Instant::now(), on_cpu_ns());
        for i in 0..calls {
            let mut q = q0;
            q[0] += (i & 63) as f64 * 1e-5;
            black_box(black_box(&chain).dynamics(black_box(&q), black_box(&qd)));
        }
        let wall = t.elapsed().as_nanos() as f64 / calls as f64;
        let cpu = c0
            .zip(on_cpu_ns())
            .map(|(a, b)| b.saturating_sub(a) as f64 / calls as f64);
        (wall, cpu)
    };
    once();
    let (mut wall, mut cpu) = (Vec::new(), Vec::new());
    for _ in 0..reps.max(1) {
        let (w, c) = once();
        wall.push(w);
        cpu.extend(c);
    }
    let wall = Spread::of(&wall);
    let cpu_ns = (!cpu.is_empty()).then(|| Spread::of(&cpu).median);
    let judged = cpu_ns.unwrap_or(wall.median);
    Ok(SpatialBenchReport {
        model: "models/panda7.xml",
        tip_site: "flange",
        joints: 7,
        computes: "SpatialChain::<7>::dynamics: tip pose, 6×7 J, classical J̇q̇, M, C, g",
        ns_per_eval: wall.median,
        ns_per_eval_spread: wall,
        cpu_ns_per_eval: cpu_ns,
        calls_per_rep: calls,
        target_ns_per_eval: TARGET_NS,
        holds: judged <= TARGET_NS,
    })
}

/// The row of the printed table.
pub(super) fn table_rows(s: &mut String, r: &SpatialBenchReport) {
    let _ = writeln!(
        s,
        "spatial model set, {} (M, C, g, J, J̇q̇ at '{}', {} DOF)",
        r.model, r.tip_site, r.joints
    );
    let p = &r.ns_per_eval_spread;
    let _ = writeln!(
        s,
        "{:<44} {:>12.0}  {:<22} ns/eval",
        "  wall",
        r.ns_per_eval,
        format!("[{:.0} … {:.0}]", p.min, p.max)
    );
    let cpu = r
        .cpu_ns_per_eval
        .map_or_else(|| "n/a".to_string(), |c| format!("{c:.0}"));
    let _ = writeln!(
        s,
        "{:<44} {cpu:>12}  {:<22} ns/eval",
        format!("  on-CPU (target ≤ {:.0})", r.target_ns_per_eval),
        ""
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spatial_row_times_the_7_dof_model_set() {
        let r = spatial_row(200, 3).expect("panda7 is built in");
        assert_eq!(r.joints, 7);
        assert!(r.ns_per_eval.is_finite() && r.ns_per_eval > 0.0, "{r:?}");
        assert_eq!(r.ns_per_eval_spread.samples, 3);
        let mut s = String::new();
        table_rows(&mut s, &r);
        assert!(
            s.contains("spatial model set") && s.contains("ns/eval"),
            "{s}"
        );
        let json = serde_json::to_value(&r).expect("serialises");
        assert!(json["ns_per_eval"].as_f64().is_some() && json["holds"].is_boolean());
    }
}
