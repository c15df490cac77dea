//! A controller written outside the crate, against the public API only: joint-space PD with
//! gravity compensation from the analytic model, run through the public loop on planar3, with
//! the standard outputs. Its closed loop has a predicted equilibrium, which the test checks.

use std::path::{Path, PathBuf};

use nalgebra::Vector2;

use cosim::control::{Controller, Sensed};
use cosim::cosim::{PlantKind, RunOutput, controller_chain, run_with};
use cosim::io::output::{self, Written};
use cosim::io::report;
use cosim::model::{PlanarChain, VecN};
use cosim::record::channels::{Q, TAU, TIP};
use cosim::record::metrics::MetricsSink;
use cosim::record::{Channel, CsvSink, MemorySink, Recorder};
use cosim::scenario::{Resolved, Scenario};

/// τ = g(q) + Kp (q* − q) − Kd q̇, from the controller's own model.
struct PdGravity<const N: usize> {
    model: PlanarChain<N>,
    posture: VecN<N>,
    kp: f64,
    kd: f64,
    error: VecN<N>,
}

/// This controller's own log channel.
static POSTURE_ERROR: Channel = Channel::indexed("pd_err", "rad", "q* − q of the PD law");

#[derive(Debug, thiserror::Error)]
#[error("pd-gravity: non-finite joint state")]
struct PdError;

impl<const N: usize> Controller<N> for PdGravity<N> {
    type Error = PdError;

    fn start(&mut self, q: &VecN<N>, _qd: &VecN<N>) -> Result<(), PdError> {
        self.error = self.posture - q;
        Ok(())
    }

    fn tick(&mut self, s: &Sensed<N>) -> Result<VecN<N>, PdError> {
        if !s.q.iter().chain(s.qd.iter()).all(|v| v.is_finite()) {
            return Err(PdError);
        }
        self.error = self.posture - s.q;
        Ok(self.model.gravity_torque(&s.q) + self.error * self.kp - s.qd * self.kd)
    }

    fn record<W: Recorder>(&self, r: &mut W) {
        r.vector(&POSTURE_ERROR, &self.error);
    }
}

fn paper() -> Resolved {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.json");
    Scenario::from_file(&p).unwrap().resolve(&p, None).unwrap()
}

fn out_dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("cosim-custom-controller-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_pd_controller_from_outside_the_crate_runs_on_planar3_and_writes_the_standard_outputs() {
    let r = paper();
    let q0 = VecN::<3>::from_column_slice(&r.q0);
    // At q0 the eigenvalues of M span about 5 to 320 kg m²: with these gains the slowest mode
    // decays with a time constant of about kd / kp = 0.75 s, so 12 s leaves e^-16 of it.
    let (kp, kd) = (2000.0, 1500.0);
    let mut pd = PdGravity {
        model: controller_chain::<3>(&r).unwrap(),
        posture: q0,
        kp,
        kd,
        error: VecN::zeros(),
    };
    let dir = out_dir();
    let csv = dir.join("timeseries.csv");
    let mut sinks = (
        CsvSink::new(&csv),
        MetricsSink::new(report::metrics_spec(&r)),
        MemorySink::full(),
    );
    let outcome = run_with(&r, PlantKind::Mujoco, &mut pd, &mut sinks).unwrap();
    assert!(outcome.abort.is_none(), "{:?}", outcome.abort);
    let (_, metrics, memory) = sinks;
    let summary = report::summarize_metrics(&r, &metrics, None, PlantKind::Mujoco);
    let out = RunOutput {
        log: memory.into_series(),
        poses: outcome.poses,
        abort: None,
        n: 3,
    };
    let mut written = Written::default();
    output::write_report(&dir, &out, &summary, true, &mut written).unwrap();
    for f in [
        "timeseries.csv",
        "summary.json",
        "errors.png",
        "torques.png",
        "poses.png",
    ] {
        let len = std::fs::metadata(dir.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 0, "{f} is missing or empty");
    }
    let header = std::fs::read_to_string(&csv).unwrap();
    let header = header.lines().next().unwrap();
    assert!(header.contains("pd_err1,pd_err2,pd_err3"), "{header}");
    assert!(
        !header.contains("det_jm"),
        "the paper's channels are not this controller's"
    );
    // The paper's diagnostics do not exist for this controller, and the summary says so.
    assert!(summary.metrics.max_condition.is_none() && summary.metrics.peak_tau_x.is_none());
    assert_eq!(summary.metrics.rows, r.ticks);

    // Equilibrium of the PD loop with exact gravity compensation: Kp (q* − q) = τe =
    // −Jᵀ(q) f, with f the final tip force. The plant's 2e-6 kg of marker bodies are not in
    // the Table I model: their uncompensated gravity torque is ≤ 2e-6 kg · 9.81 · 3.6 m =
    // 7e-5 N m (measured residual 1.5e-5 N m); the transient has decayed by e^-16 at the end.
    let log = &out.log;
    let k = log.len() - 1;
    let q_end = VecN::<3>::from_fn(|i, _| log.component(&Q, i).unwrap()[k]);
    let f = Vector2::new(20.0, 10.0);
    let j = PlanarChain::<3>::new(&r.plant_chain.params)
        .unwrap()
        .kinematics(&q_end, &VecN::zeros())
        .jacobian;
    let residual = (q0 - q_end) * kp + j.transpose() * f;
    println!("equilibrium residual {:.3e} N m", residual.norm());
    assert!(residual.norm() < 1e-4, "{residual}");
    // And the tip moved along the push, as a compliant joint-space law lets it.
    let tip = log.pair(&TIP).unwrap();
    let moved = tip[k] - tip[0];
    assert!(moved.dot(&f) > 0.0, "{moved}");
    assert_eq!(log.count(&TAU).unwrap(), 3);
    std::fs::remove_dir_all(&dir).unwrap();
}
