//! A controller of your own, against the public API: joint-space PD with gravity compensation
//! from the controller's analytic model, run on the paper scenario, with the standard outputs.
//!
//!     cargo run --release --example custom_controller [OUT_DIR]    # default out/custom-controller
//!
//! The three steps are the same for any law: implement `Controller<N>` (start, tick, and the
//! channels it records), build it from the scenario's model, hand it to `run_with` with the
//! sinks you want.

use std::path::{Path, PathBuf};

use cosim::control::{Controller, Sensed};
use cosim::cosim::{PlantKind, RunOutput, controller_chain, run_with};
use cosim::io::output::{self, Written};
use cosim::io::report;
use cosim::model::{PlanarChain, VecN};
use cosim::record::metrics::MetricsSink;
use cosim::record::{Channel, CsvSink, MemorySink, Recorder};
use cosim::runner::FIGURE_ROWS;
use cosim::scenario::Scenario;

/// τ = g(q) + Kp (q* − q) − Kd q̇, all from the controller's own model.
struct PdGravity<const N: usize> {
    model: PlanarChain<N>,
    posture: VecN<N>,
    kp: f64,
    kd: f64,
    error: VecN<N>,
}

/// The controller's own log channel: one column per joint, `pd_err1..N`.
static POSTURE_ERROR: Channel = Channel::indexed("pd_err", "rad", "q* − q of the PD law");

#[derive(Debug, thiserror::Error)]
#[error("pd-gravity: the sensed state is not finite")]
struct NotFinite;

impl<const N: usize> Controller<N> for PdGravity<N> {
    type Error = NotFinite;

    fn start(&mut self, q: &VecN<N>, _qd: &VecN<N>) -> Result<(), NotFinite> {
        self.error = self.posture - q;
        Ok(())
    }

    fn tick(&mut self, s: &Sensed<N>) -> Result<VecN<N>, NotFinite> {
        if !s.q.iter().chain(s.qd.iter()).all(|v| v.is_finite()) {
            return Err(NotFinite);
        }
        self.error = self.posture - s.q;
        Ok(self.model.gravity_torque(&s.q) + self.error * self.kp - s.qd * self.kd)
    }

    fn record<W: Recorder>(&self, r: &mut W) {
        r.vector(&POSTURE_ERROR, &self.error);
    }
}

fn main() -> anyhow::Result<()> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenario = root.join("scenarios/paper.json");
    let out_dir = std::env::args()
        .nth(1)
        .map_or_else(|| root.join("out/custom-controller"), PathBuf::from);
    let resolved = Scenario::from_file(&scenario)?.resolve(&scenario, None)?;
    output::ensure_writable_dir(&out_dir)?;

    // The law, on the controller's own model (the scenario's `controller_model`), held at q0.
    let mut pd = PdGravity::<3> {
        model: controller_chain::<3>(&resolved)?,
        posture: VecN::<3>::from_column_slice(&resolved.q0),
        kp: 2000.0,
        kd: 1500.0,
        error: VecN::zeros(),
    };

    // Rows stream to the CSV, the metrics and a bounded copy for the figures.
    let mut sinks = (
        CsvSink::new(&out_dir.join("timeseries.csv")),
        MetricsSink::new(report::metrics_spec(&resolved)),
        MemorySink::decimated(FIGURE_ROWS),
    );
    let outcome = run_with(&resolved, PlantKind::Mujoco, &mut pd, &mut sinks)?;
    let (_, metrics, figures) = sinks;
    let summary = report::summarize_metrics(
        &resolved,
        &metrics,
        outcome.abort.as_ref(),
        PlantKind::Mujoco,
    );
    let run = RunOutput {
        log: figures.into_series(),
        poses: outcome.poses,
        abort: outcome.abort,
        n: 3,
    };
    output::write_report(&out_dir, &run, &summary, true, &mut Written::default())?;

    let m = &summary.metrics;
    println!("{}: {}", out_dir.display(), summary.status);
    println!(
        "  RMS |x - x_imp| {:.3e} m, peak |tau| {:?} N m",
        m.rms_e, m.peak_tau
    );
    if let Some(s) = &m.steady_state {
        println!(
            "  tip moved {:?} m where the target impedance asks for {:?} m",
            s.measured_displacement, s.predicted_displacement
        );
    }
    if let Some(a) = &run.abort {
        anyhow::bail!("the run stopped at t = {} s: {}", a.time, a.reason);
    }
    Ok(())
}
