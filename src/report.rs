//! Metrics of a run and the `summary.json` that makes it reproducible.

use nalgebra::Vector2;
use serde::Serialize;

use crate::cosim::{Abort, PlantKind, RunOutput};
use crate::scenario::{Resolved, Scenario};

/// The tip's steady state against the target impedance's prediction.
#[derive(Debug, Clone, Serialize)]
pub struct SteadyState {
    /// Final value of the force driving the impedance (N).
    pub force: [f64; 2],
    /// Gd⁻¹ f (m): what the target impedance (12) predicts.
    pub predicted_displacement: [f64; 2],
    /// x(end) − x0 (m).
    pub measured_displacement: [f64; 2],
    /// |measured − predicted| / |predicted| (or the absolute error in m when f = 0).
    pub relative_error: f64,
}

/// What a run did, in numbers.
#[derive(Debug, Clone, Serialize)]
pub struct Metrics {
    /// Logged control ticks.
    pub rows: usize,
    /// Simulated time covered by the log (s).
    pub simulated_time: f64,
    /// The start-up window excluded from the "after transient" metrics (s).
    pub transient: f64,
    /// RMS of |e| = |x − x_imp| over the run (m).
    pub rms_e: f64,
    /// max |e| over the run (m).
    pub max_e: f64,
    /// max |e| after the transient (m); `None` if the run stopped before it ended.
    pub max_e_after_transient: Option<f64>,
    /// e at the last tick (m).
    pub final_e: [f64; 2],
    /// RMS of |w| over the run (N).
    pub rms_w: f64,
    /// max |w| after the transient (N); `None` if the run stopped before it ended.
    pub max_w_after_transient: Option<f64>,
    /// w at the last tick (N).
    pub final_w: [f64; 2],
    /// max |z| after the transient (m/s); `None` if the run stopped before it ended.
    pub max_z_after_transient: Option<f64>,
    /// Steady-state displacement against Gd⁻¹ f, when the tip force settles.
    pub steady_state: Option<SteadyState>,
    /// Time after which |x − x(end)| stays within 2 % of the total tip displacement
    /// (or 1e-5 m when the tip barely moves) (s).
    pub settle_time: Option<f64>,
    /// max |τ_i| per joint (N m).
    pub peak_tau: Vec<f64>,
    /// max |τx| per task axis (N).
    pub peak_tau_x: [f64; 2],
    /// max |τn_i| per joint (N m).
    pub peak_tau_n: Vec<f64>,
    /// max |q − q(0)| per joint over the run (rad): how far the null space moved.
    pub max_joint_excursion: Vec<f64>,
    /// |q(end) − q*| per joint (rad), q* = the posture.
    pub final_posture_error: Vec<f64>,
    /// Largest cond(J M⁻¹ Jᵀ) seen.
    pub max_condition: f64,
}

/// Everything needed to reproduce a run.
#[derive(Debug, Clone, Serialize)]
pub struct Reproduce {
    /// Scenario file.
    pub scenario_file: String,
    /// The scenario as parsed (every default explicit).
    pub scenario: Scenario,
    /// Plant MJCF actually loaded.
    pub model_file: String,
    /// SHA-256 of the MJCF file.
    pub model_sha256: String,
    /// MuJoCo version.
    pub mujoco_version: String,
    /// Integrator `mj_step` used.
    pub integrator: &'static str,
    /// Physics step (s).
    pub physics_dt: f64,
    /// Control period (s).
    pub control_period: f64,
    /// Physics steps per control tick.
    pub control_every: usize,
    /// Initial joint angles (rad), after IK.
    pub q0: Vec<f64>,
    /// Initial joint velocities (rad/s).
    pub qd0: Vec<f64>,
    /// Controller model parameters used.
    pub controller_params: crate::analytic::ChainParams,
    /// Plant: MuJoCo or the analytic model.
    pub plant: PlantKind,
}

/// The content of `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// `completed` or `aborted`.
    pub status: &'static str,
    /// Why the run stopped early.
    pub abort: Option<Abort>,
    /// Scenario description.
    pub description: String,
    /// The numbers.
    pub metrics: Metrics,
    /// Realized impedance and null-space audit (extra experiments on the same configuration).
    pub analysis: Option<crate::analysis::AnalysisReport>,
    /// How to run it again.
    pub reproduce: Reproduce,
}

fn sha256_file(path: &std::path::Path) -> String {
    use sha2::{Digest, Sha256};
    match std::fs::read(path) {
        Ok(bytes) => format!("{:x}", Sha256::digest(&bytes)),
        Err(e) => format!("unreadable: {e}"),
    }
}

fn col(out: &RunOutput, name: &str) -> Vec<f64> {
    out.log.column(name).unwrap_or_default()
}

fn pair(out: &RunOutput, a: &str, b: &str) -> Vec<Vector2<f64>> {
    col(out, a)
        .into_iter()
        .zip(col(out, b))
        .map(|(x, y)| Vector2::new(x, y))
        .collect()
}

fn rms(v: &[Vector2<f64>]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    (v.iter().map(|x| x.norm_squared()).sum::<f64>() / v.len() as f64).sqrt()
}

fn max_norm(v: &[Vector2<f64>]) -> f64 {
    v.iter().map(|x| x.norm()).fold(0.0, f64::max)
}

/// max |v| over the rows from `from` on, if there are any.
fn max_norm_from(v: &[Vector2<f64>], from: usize) -> Option<f64> {
    (from < v.len()).then(|| max_norm(&v[from..]))
}

fn last2(v: &[Vector2<f64>]) -> [f64; 2] {
    v.last().map_or([0.0; 2], |x| [x.x, x.y])
}

/// Computes the metrics and the reproduction record of a run.
pub fn summarize(resolved: &Resolved, out: &RunOutput, plant: PlantKind) -> Summary {
    let n = out.n;
    let t = col(out, "t");
    let rows = t.len();
    let dtc = resolved.control_dt();
    // Rounded to the microsecond so reports print 0.005, not 0.005000000000000001.
    let transient = ((0.1 * resolved.scenario.duration).min(1.0) * 1e6).round() / 1e6;
    let after = t.iter().position(|&ti| ti >= transient).unwrap_or(rows);
    let e = pair(out, "e_x", "e_y");
    let w = pair(out, "w_x", "w_y");
    let z = pair(out, "z_x", "z_y");
    let x = pair(out, "x", "y");
    let x0 = Vector2::from(resolved.scenario.controller.x0);
    let target = &resolved.scenario.controller.target;

    let f_final: Option<Vector2<f64>> = resolved
        .forces
        .iter()
        .filter(|f| f.at_tip || resolved.scenario.filter_force == crate::scenario::FilterForce::All)
        .map(|f| f.spec.profile.final_value())
        .try_fold(Vector2::zeros(), |acc, v| v.map(|v| acc + v));
    let steady_state = match (f_final, x.last(), &out.abort) {
        (Some(f), Some(xe), None) => target.gd.try_inverse().map(|gi| {
            let pred = gi * f;
            let meas = xe - x0;
            let err = (meas - pred).norm();
            SteadyState {
                force: [f.x, f.y],
                predicted_displacement: [pred.x, pred.y],
                measured_displacement: [meas.x, meas.y],
                relative_error: if pred.norm() > 0.0 {
                    err / pred.norm()
                } else {
                    err
                },
            }
        }),
        _ => None,
    };
    let settle_time = x.last().and_then(|xe| {
        let total = (xe - x[0]).norm();
        let band = if total > 1e-4 { 0.02 * total } else { 1e-5 };
        let last_out = x.iter().rposition(|xi| (xi - xe).norm() > band);
        match last_out {
            None => Some(0.0),
            Some(i) if i + 1 < rows => Some(t[i + 1]),
            Some(_) => None,
        }
    });
    let peak = |prefix: &str| -> Vec<f64> {
        (1..=n)
            .map(|i| {
                col(out, &format!("{prefix}{i}"))
                    .iter()
                    .fold(0.0, |a: f64, v| a.max(v.abs()))
            })
            .collect()
    };
    let tx = pair(out, "taux_x", "taux_y");
    let peak_tau_x = [
        tx.iter().fold(0.0, |a: f64, v| a.max(v.x.abs())),
        tx.iter().fold(0.0, |a: f64, v| a.max(v.y.abs())),
    ];
    let posture: Vec<f64> = resolved
        .scenario
        .controller
        .posture
        .clone()
        .unwrap_or_else(|| resolved.q0.clone());
    let qs: Vec<Vec<f64>> = (1..=n).map(|i| col(out, &format!("q{i}"))).collect();
    let max_joint_excursion = qs
        .iter()
        .enumerate()
        .map(|(i, q)| {
            q.iter()
                .fold(0.0, |a: f64, v| a.max((v - resolved.q0[i]).abs()))
        })
        .collect();
    let final_posture_error = qs
        .iter()
        .enumerate()
        .map(|(i, q)| q.last().map_or(0.0, |v| (v - posture[i]).abs()))
        .collect();
    let metrics = Metrics {
        rows,
        simulated_time: rows as f64 * dtc,
        transient,
        rms_e: rms(&e),
        max_e: max_norm(&e),
        max_e_after_transient: max_norm_from(&e, after),
        final_e: last2(&e),
        rms_w: rms(&w),
        max_w_after_transient: max_norm_from(&w, after),
        final_w: last2(&w),
        max_z_after_transient: max_norm_from(&z, after),
        steady_state,
        settle_time,
        peak_tau: peak("tau"),
        peak_tau_x,
        peak_tau_n: peak("taun"),
        max_joint_excursion,
        final_posture_error,
        max_condition: col(out, "cond").iter().fold(0.0, |a: f64, v| a.max(*v)),
    };
    Summary {
        status: if out.abort.is_some() {
            "aborted"
        } else {
            "completed"
        },
        abort: out.abort.clone(),
        description: resolved.scenario.description.clone(),
        metrics,
        analysis: None,
        reproduce: Reproduce {
            scenario_file: resolved.path.display().to_string(),
            scenario: resolved.scenario.clone(),
            model_file: resolved.model_path.display().to_string(),
            model_sha256: sha256_file(&resolved.model_path),
            mujoco_version: crate::mj::version_string(),
            integrator: match plant {
                PlantKind::Mujoco => resolved.model.integrator().label(),
                PlantKind::Analytic => "RK4 (analytic)",
            },
            physics_dt: resolved.physics_dt,
            control_period: dtc,
            control_every: resolved.control_every,
            q0: resolved.q0.clone(),
            qd0: resolved.qd0.clone(),
            controller_params: resolved.controller_params.clone(),
            plant,
        },
    }
}
