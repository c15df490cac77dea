//! [`MetricsSink`]: the numbers a summary or a sweep needs, accumulated row by row, so a run
//! does not have to keep its log. Every metric is computed exactly as it would be over the whole
//! log (same operations, same order), so streamed and in-memory runs agree bit for bit.
//!
//! What it keeps per row: the time and the tip position (24 B), because the settle time is
//! measured against the tip's final position, which is known only at the end.

use nalgebra::Vector2;
use serde::Serialize;

use super::channels::{
    CONDITION, IMPEDANCE_ERROR, NULL_TORQUE, Q, RESIDUAL, T, TASK_FORCE, TAU, TIP, TRACKING_ERROR,
};
use super::sinks::{RecordSink, SinkError};
use super::{Channel, Layout, Slot, TimeSeries};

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

/// What a run did, in numbers. Metrics of a controller's own channels (z, τx, τn, the
/// condition number) are `None` for a controller that does not record them.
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
    /// max |z| after the transient (m/s); `None` if the run stopped before it ended or the
    /// controller records no residual z.
    pub max_z_after_transient: Option<f64>,
    /// Steady-state displacement against Gd⁻¹ f, when the tip force settles.
    pub steady_state: Option<SteadyState>,
    /// Time after which |x − x(end)| stays within 2 % of the total tip displacement
    /// (or 1e-5 m when the tip barely moves) (s).
    pub settle_time: Option<f64>,
    /// max |τ_i| per joint (N m).
    pub peak_tau: Vec<f64>,
    /// max |τx| per task axis (N), if the controller records τx.
    pub peak_tau_x: Option<[f64; 2]>,
    /// max |τn_i| per joint (N m), if the controller records τn.
    pub peak_tau_n: Option<Vec<f64>>,
    /// max |q − q(0)| per joint over the run (rad): how far the null space moved.
    pub max_joint_excursion: Vec<f64>,
    /// |q(end) − q*| per joint (rad), q* = the posture.
    pub final_posture_error: Vec<f64>,
    /// Largest cond(J M⁻¹ Jᵀ) seen, if the controller records it.
    pub max_condition: Option<f64>,
}

/// What the accumulator needs to know about the run.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricsSpec {
    /// Control period (s).
    pub control_dt: f64,
    /// Start-up window excluded from the "after transient" metrics (s).
    pub transient: f64,
    /// Initial joint angles (rad), for the excursion.
    pub q0: Vec<f64>,
    /// The posture q* (rad), for the final posture error.
    pub posture: Vec<f64>,
}

#[derive(Debug, Clone, Copy)]
struct Slots {
    t: usize,
    x: usize,
    e: usize,
    w: usize,
    q: Slot,
    tau: Slot,
    z: Option<usize>,
    tau_x: Option<usize>,
    tau_n: Option<Slot>,
    cond: Option<usize>,
}

/// Accumulates [`Metrics`] from rows.
#[derive(Debug, Clone)]
pub struct MetricsSink {
    spec: MetricsSpec,
    slots: Option<Slots>,
    rows: usize,
    sum_e2: f64,
    max_e: f64,
    max_e_after: Option<f64>,
    sum_w2: f64,
    max_w_after: Option<f64>,
    max_z_after: Option<f64>,
    peak_tau: Vec<f64>,
    peak_tau_x: [f64; 2],
    peak_tau_n: Vec<f64>,
    excursion: Vec<f64>,
    max_cond: f64,
    last: Vec<f64>,
    /// (t, x, y) per row for the settle time.
    track: Vec<[f64; 3]>,
}

fn offset(layout: &Layout, c: &Channel) -> Result<usize, SinkError> {
    Ok(layout.slot(c)?.offset)
}

fn pair(row: &[f64], o: usize) -> Vector2<f64> {
    Vector2::new(row[o], row[o + 1])
}

fn fold_max(acc: Option<f64>, v: f64) -> Option<f64> {
    Some(acc.unwrap_or(0.0).max(v))
}

impl MetricsSink {
    /// An accumulator for a run described by `spec`.
    pub fn new(spec: MetricsSpec) -> Self {
        MetricsSink {
            spec,
            slots: None,
            rows: 0,
            sum_e2: 0.0,
            max_e: 0.0,
            max_e_after: None,
            sum_w2: 0.0,
            max_w_after: None,
            max_z_after: None,
            peak_tau: Vec::new(),
            peak_tau_x: [0.0; 2],
            peak_tau_n: Vec::new(),
            excursion: Vec::new(),
            max_cond: 0.0,
            last: Vec::new(),
            track: Vec::new(),
        }
    }

    /// Replays an in-memory log (the same numbers a streamed run gets).
    ///
    /// # Errors
    /// A channel the metrics need is missing.
    pub fn of_series(spec: MetricsSpec, series: &TimeSeries) -> Result<Self, SinkError> {
        let mut m = Self::new(spec);
        m.begin(series.layout(), series.len())?;
        for r in series.rows() {
            m.row(r)?;
        }
        m.end()?;
        Ok(m)
    }

    /// The tip position at the last row.
    pub fn final_tip(&self) -> Option<Vector2<f64>> {
        self.track.last().map(|p| Vector2::new(p[1], p[2]))
    }

    /// The joint angles at the last row (empty before any row).
    pub fn final_q(&self) -> Vec<f64> {
        match (self.slots, self.rows) {
            (Some(s), r) if r > 0 => self.last[s.q.offset..s.q.offset + s.q.width].to_vec(),
            _ => Vec::new(),
        }
    }

    /// The metrics (the steady state is left to the caller, who knows the forces).
    pub fn metrics(&self) -> Metrics {
        let rows = self.rows;
        let rms = |s: f64| {
            if rows == 0 {
                0.0
            } else {
                (s / rows as f64).sqrt()
            }
        };
        let last_pair = |o: Option<usize>| match (o, rows) {
            (Some(o), r) if r > 0 => [self.last[o], self.last[o + 1]],
            _ => [0.0; 2],
        };
        let s = self.slots;
        let final_posture_error = match s {
            Some(s) if rows > 0 => (0..s.q.width)
                .map(|i| (self.last[s.q.offset + i] - self.spec.posture[i]).abs())
                .collect(),
            Some(s) => vec![0.0; s.q.width],
            None => Vec::new(),
        };
        Metrics {
            rows,
            simulated_time: rows as f64 * self.spec.control_dt,
            transient: self.spec.transient,
            rms_e: rms(self.sum_e2),
            max_e: self.max_e,
            max_e_after_transient: self.max_e_after,
            final_e: last_pair(s.map(|s| s.e)),
            rms_w: rms(self.sum_w2),
            max_w_after_transient: self.max_w_after,
            final_w: last_pair(s.map(|s| s.w)),
            max_z_after_transient: self.max_z_after,
            steady_state: None,
            settle_time: self.settle_time(),
            peak_tau: self.peak_tau.clone(),
            peak_tau_x: s.and_then(|s| s.tau_x).map(|_| self.peak_tau_x),
            peak_tau_n: s.and_then(|s| s.tau_n).map(|_| self.peak_tau_n.clone()),
            max_joint_excursion: self.excursion.clone(),
            final_posture_error,
            max_condition: s.and_then(|s| s.cond).map(|_| self.max_cond),
        }
    }

    fn settle_time(&self) -> Option<f64> {
        let xe = self.final_tip()?;
        let first = self.track.first()?;
        let total = (xe - Vector2::new(first[1], first[2])).norm();
        let band = if total > 1e-4 { 0.02 * total } else { 1e-5 };
        let last_out = self
            .track
            .iter()
            .rposition(|p| (Vector2::new(p[1], p[2]) - xe).norm() > band);
        match last_out {
            None => Some(0.0),
            Some(i) if i + 1 < self.track.len() => Some(self.track[i + 1][0]),
            Some(_) => None,
        }
    }
}

impl RecordSink for MetricsSink {
    fn begin(&mut self, layout: &Layout, rows: usize) -> Result<(), SinkError> {
        let q = layout.slot(&Q)?;
        let tau = layout.slot(&TAU)?;
        let s = Slots {
            t: offset(layout, &T)?,
            x: offset(layout, &TIP)?,
            e: offset(layout, &TRACKING_ERROR)?,
            w: offset(layout, &IMPEDANCE_ERROR)?,
            q,
            tau,
            z: layout.find(&RESIDUAL).map(|s| s.offset),
            tau_x: layout.find(&TASK_FORCE).map(|s| s.offset),
            tau_n: layout.find(&NULL_TORQUE),
            cond: layout.find(&CONDITION).map(|s| s.offset),
        };
        self.peak_tau = vec![0.0; tau.width];
        self.peak_tau_n = vec![0.0; s.tau_n.map_or(0, |s| s.width)];
        self.excursion = vec![0.0; q.width];
        self.last = vec![0.0; layout.width()];
        self.track = Vec::with_capacity(rows);
        self.spec.q0.resize(q.width, 0.0);
        self.spec.posture.resize(q.width, 0.0);
        self.slots = Some(s);
        Ok(())
    }

    #[inline]
    fn row(&mut self, row: &[f64]) -> Result<(), SinkError> {
        let Some(s) = self.slots else {
            return Ok(());
        };
        let after = row[s.t] >= self.spec.transient;
        let e = pair(row, s.e).norm_squared();
        let w = pair(row, s.w).norm_squared();
        self.sum_e2 += e;
        self.sum_w2 += w;
        let (e, w) = (e.sqrt(), w.sqrt());
        self.max_e = self.max_e.max(e);
        if after {
            self.max_e_after = fold_max(self.max_e_after, e);
            self.max_w_after = fold_max(self.max_w_after, w);
            if let Some(z) = s.z {
                self.max_z_after = fold_max(self.max_z_after, pair(row, z).norm());
            }
        }
        for (i, p) in self.peak_tau.iter_mut().enumerate() {
            *p = p.max(row[s.tau.offset + i].abs());
        }
        if let Some(o) = s.tau_x {
            self.peak_tau_x[0] = self.peak_tau_x[0].max(row[o].abs());
            self.peak_tau_x[1] = self.peak_tau_x[1].max(row[o + 1].abs());
        }
        if let Some(tn) = s.tau_n {
            for (i, p) in self.peak_tau_n.iter_mut().enumerate() {
                *p = p.max(row[tn.offset + i].abs());
            }
        }
        for (i, x) in self.excursion.iter_mut().enumerate() {
            *x = x.max((row[s.q.offset + i] - self.spec.q0[i]).abs());
        }
        if let Some(c) = s.cond {
            self.max_cond = self.max_cond.max(row[c]);
        }
        self.last.copy_from_slice(row);
        // Reserved in `begin` for the run's rows; a longer feed grows it (not the loop's case).
        self.track.push([row[s.t], row[s.x], row[s.x + 1]]);
        self.rows += 1;
        Ok(())
    }

    fn end(&mut self) -> Result<(), SinkError> {
        Ok(())
    }
}
