//! The stages of a control tick as a profiler sees them: [`Stage`] (one entry per stage, in
//! loop order, with its meaning) and [`Profiled`], a sink that times each one in the real loop.
//!
//! The loop tells its sink when each stage ends ([`RecordSink::lap`]); every sink but
//! [`Profiled`] ignores it (an empty inlined default, so an unprofiled run compiles to the same
//! loop). [`Profiled`] reads the clock at each lap and charges the time since the previous lap
//! to the stage that just ended, so the stages of a tick add up to the whole tick; each lap
//! costs one clock read, which [`Profiled::per_step_us`] subtracts as measured by
//! [`clock_read_ns`].

use std::time::Instant;

use super::{Layout, RecordSink, SinkError};

/// A stage of a control tick, in loop order (see `crate::sim::stepping`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Reading the plant's joint state, the finite check and the plant geometry's kinematics
    /// (x, ẋ, J) that the log and the true interaction need.
    Kinematics,
    /// The external forces at this tick and what they do: the tip force, the other forces and
    /// τe = −Σ J_pᵀ f_p.
    Interaction,
    /// What the controller is told: noise, the force source (exact, sensor, observer).
    Sensing,
    /// The control law's tick.
    Law,
    /// The safety checks after the tick (the ideal response inside the workspace).
    Checks,
    /// Delay, motor error and limits, and the torque handed to the plant.
    Actuation,
    /// The log row: the harness's and the law's channels filled, the impedance error of the
    /// row before, the sink's own work, the pose snapshots.
    Record,
    /// The external forces applied and the plant's physics step(s).
    Physics,
    /// The ideal impedance response advanced beside the plant.
    Ideal,
}

/// Number of [`Stage`]s.
pub const STAGES: usize = 9;

impl Stage {
    /// Every stage, in loop order.
    pub const ALL: [Stage; STAGES] = [
        Stage::Kinematics,
        Stage::Interaction,
        Stage::Sensing,
        Stage::Law,
        Stage::Checks,
        Stage::Actuation,
        Stage::Record,
        Stage::Physics,
        Stage::Ideal,
    ];

    /// Its name in reports (`cosim bench`'s JSON keys).
    pub fn name(self) -> &'static str {
        match self {
            Stage::Kinematics => "kinematics",
            Stage::Interaction => "interaction",
            Stage::Sensing => "sensing",
            Stage::Law => "law",
            Stage::Checks => "checks",
            Stage::Actuation => "actuation",
            Stage::Record => "record",
            Stage::Physics => "physics",
            Stage::Ideal => "ideal",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// Forwards every row to `inner` and times the stages of each tick (see the module docs).
#[derive(Debug)]
pub struct Profiled<S> {
    inner: S,
    last: Instant,
    ns: [u128; STAGES],
    laps: [u64; STAGES],
}

impl<S: RecordSink> Profiled<S> {
    /// Times the stages of the runs recorded into `inner`.
    pub fn new(inner: S) -> Self {
        Profiled {
            inner,
            last: Instant::now(),
            ns: [0; STAGES],
            laps: [0; STAGES],
        }
    }

    /// The sink it forwards to.
    pub fn into_inner(self) -> S {
        self.inner
    }

    /// Microseconds per physics step spent in each stage over the runs so far, `steps` physics
    /// steps in all, less one clock read of `clock_ns` per lap.
    pub fn per_step_us(&self, steps: usize, clock_ns: f64) -> [f64; STAGES] {
        let mut out = [0.0; STAGES];
        for (i, o) in out.iter_mut().enumerate() {
            let net = self.ns[i] as f64 - clock_ns * self.laps[i] as f64;
            *o = net.max(0.0) * 1e-3 / steps.max(1) as f64;
        }
        out
    }

    /// Laps counted per stage (a check that every stage was reached).
    pub fn laps(&self) -> [u64; STAGES] {
        self.laps
    }
}

impl<S: RecordSink> RecordSink for Profiled<S> {
    fn begin(&mut self, layout: &Layout, rows: usize) -> Result<(), SinkError> {
        let r = self.inner.begin(layout, rows);
        self.last = Instant::now();
        r
    }
    #[inline]
    fn row(&mut self, row: &[f64]) -> Result<(), SinkError> {
        self.inner.row(row)
    }
    fn end(&mut self) -> Result<(), SinkError> {
        self.inner.end()
    }
    #[inline]
    fn lap(&mut self, stage: Stage) {
        let now = Instant::now();
        let i = stage.index();
        self.ns[i] += now.duration_since(self.last).as_nanos();
        self.laps[i] += 1;
        self.last = now;
    }
}

/// The cost of one `Instant::now()` here, in ns: the median of 9 batches of 20 000 reads.
pub fn clock_read_ns() -> f64 {
    let mut batches: Vec<f64> = (0..9)
        .map(|_| {
            let n = 20_000;
            let t = Instant::now();
            let mut last = t;
            for _ in 0..n {
                last = std::hint::black_box(Instant::now());
            }
            last.duration_since(t).as_nanos() as f64 / n as f64
        })
        .collect();
    batches.sort_by(f64::total_cmp);
    batches[batches.len() / 2]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cosim::{PlantKind, run_into};
    use crate::record::MemorySink;
    use crate::scenario::Scenario;

    /// Profiling changes no row, reaches every stage as often as the loop runs it, and its
    /// stages add up to the run.
    #[test]
    fn profiling_times_every_stage_and_changes_no_row() {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.json");
        let mut s = Scenario::from_file(&p).unwrap();
        s.duration = 0.05;
        // Two physics steps per tick, so the physics stages are counted apart from the ticks.
        s.control_period = Some(0.002);
        let r = s.resolve(&p, None).unwrap();
        let (ticks, every) = (r.ticks, r.control_every);
        assert_eq!((ticks, every), (25, 2));
        let mut plain = MemorySink::full();
        run_into(&r, PlantKind::Mujoco, &mut plain).unwrap();
        let mut timed = Profiled::new(MemorySink::full());
        let t = Instant::now();
        let out = run_into(&r, PlantKind::Mujoco, &mut timed).unwrap();
        let wall_us = t.elapsed().as_secs_f64() * 1e6;
        assert!(out.abort.is_none());
        let laps = timed.laps();
        let per = timed.per_step_us(ticks * every, 0.0);
        let total_us: f64 = per.iter().sum::<f64>() * (ticks * every) as f64;
        assert_eq!(timed.into_inner().into_series(), plain.into_series());
        for (st, n) in Stage::ALL.iter().zip(laps) {
            // The tick's stages run at every tick and at the final row; the physics and the
            // ideal response at every physics step between ticks.
            let expected = match st {
                Stage::Physics | Stage::Ideal => ticks * every,
                _ => ticks + 1,
            };
            assert_eq!(n as usize, expected, "{}", st.name());
        }
        // The laps cover the loop from `begin` to the last stage: within the whole call
        // (which adds the set-up before and the last row and `end` after).
        assert!(
            total_us > 0.0 && total_us <= wall_us,
            "{total_us} {wall_us}"
        );
    }
}
