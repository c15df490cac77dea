//! [`MetricsSink`]: the numbers a summary or a sweep needs, accumulated row by row, so a run
//! does not have to keep its log. Every metric is computed exactly as it would be over the whole
//! log (same operations, same order), so streamed and in-memory runs agree bit for bit.
//!
//! Memory is bounded whatever the run's length. The settle time is measured against the tip's
//! final position, known only at the end, so [`SettleTracker`] keeps the tip track at full
//! resolution for the first and the last [`SETTLE_EXACT_TICKS`] ticks and, in between, a
//! bounding box per block of [`SETTLE_BLOCK_TICKS`] ticks. The settle time is exact when it falls
//! in the kept ends (every run of up to twice that length); otherwise it is the end of the block
//! that may hold the last excursion, and the metrics say so (`settle_time_resolution`).

use nalgebra::Vector2;
use serde::Serialize;

use super::channels::{
    CONDITION, IMPEDANCE_ERROR, NULL_TORQUE, Q, RESIDUAL, T, TASK_FORCE, TAU, TAU_APPLIED, TIP,
    TRACKING_ERROR,
};
use super::sinks::{RecordSink, SinkError};
use super::{Channel, Layout, Slot, TimeSeries};

/// The tip's steady state against the target impedance's prediction.
#[derive(Debug, Clone, Serialize)]
pub struct SteadyState {
    /// Final value of the force driving the impedance (N).
    pub force: [f64; 2],
    /// Where that force comes from: `applied` (the scenario's tip forces) or `sensor` (the
    /// force acting at the tip as MuJoCo's force sensor measures it, contact included; x_imp
    /// and e are then measured against it too).
    pub force_source: &'static str,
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
    /// Logged control ticks (a completed run logs its final state too: duration / period + 1).
    pub rows: usize,
    /// Simulated time covered by the log: the time of its last row (s).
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
    /// Set when the settle time could only be bracketed (a long run whose tip last left the
    /// band in its middle part): the settle time is then an upper bound within this many
    /// seconds of the true one (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub settle_time_resolution: Option<f64>,
    /// max |τ_i| per joint of the torque the controller commanded (N m).
    pub peak_tau: Vec<f64>,
    /// max |τ_i| per joint of the torque the plant got, after delay and saturation (N m).
    pub peak_tau_applied: Vec<f64>,
    /// Per joint, the fraction of ticks in which the applied torque sat at the torque limit
    /// (the command was clipped); `None` when the run has no limit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub saturated_fraction: Option<Vec<f64>>,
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

/// The unit of every [`Metrics`] field, by its key in `summary.json` (`1`: a pure number).
pub const METRIC_UNITS: &[(&str, &str)] = &[
    ("rows", "1"),
    ("simulated_time", "s"),
    ("transient", "s"),
    ("rms_e", "m"),
    ("max_e", "m"),
    ("max_e_after_transient", "m"),
    ("final_e", "m"),
    ("rms_w", "N"),
    ("max_w_after_transient", "N"),
    ("final_w", "N"),
    ("max_z_after_transient", "m/s"),
    ("steady_state.force", "N"),
    ("steady_state.force_source", "-"),
    ("steady_state.predicted_displacement", "m"),
    ("steady_state.measured_displacement", "m"),
    ("steady_state.relative_error", "1"),
    ("settle_time", "s"),
    ("settle_time_resolution", "s"),
    ("peak_tau", "N m"),
    ("peak_tau_applied", "N m"),
    ("saturated_fraction", "1"),
    ("peak_tau_x", "N"),
    ("peak_tau_n", "N m"),
    ("max_joint_excursion", "rad"),
    ("final_posture_error", "rad"),
    ("max_condition", "1"),
];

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
    /// The torque range [lo, hi] per joint (N m) the plant lets through (the scenario's
    /// `torque_limit` and the actuators' `ctrlrange` / `forcerange`), for the saturated
    /// fraction; `None`: unlimited.
    pub torque_range: Option<Vec<[f64; 2]>>,
}

#[derive(Debug, Clone, Copy)]
struct Slots {
    t: usize,
    x: usize,
    e: usize,
    w: usize,
    q: Slot,
    tau: Slot,
    tau_applied: Slot,
    z: Option<usize>,
    tau_x: Option<usize>,
    tau_n: Option<Slot>,
    cond: Option<usize>,
    f_sensor: Option<usize>,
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
    peak_tau_applied: Vec<f64>,
    saturated_ticks: Vec<usize>,
    peak_tau_x: [f64; 2],
    peak_tau_n: Vec<f64>,
    excursion: Vec<f64>,
    max_cond: f64,
    last: Vec<f64>,
    settle: SettleTracker,
    columns: Vec<super::ColumnDoc>,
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
            peak_tau_applied: Vec::new(),
            saturated_ticks: Vec::new(),
            peak_tau_x: [0.0; 2],
            peak_tau_n: Vec::new(),
            excursion: Vec::new(),
            max_cond: 0.0,
            last: Vec::new(),
            settle: SettleTracker::default(),
            columns: Vec::new(),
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

    /// The log's columns with units (empty before the first row is declared).
    pub fn columns(&self) -> &[super::ColumnDoc] {
        &self.columns
    }

    /// The tip position at the last row.
    pub fn final_tip(&self) -> Option<Vector2<f64>> {
        self.settle.last().map(|p| Vector2::new(p[1], p[2]))
    }

    /// The force acting on the tip at the last row as the force sensor measured it (`None`
    /// for a run without a sensor, or before any row).
    pub fn final_tip_force_acting(&self) -> Option<Vector2<f64>> {
        match self.slots {
            Some(s) if self.rows > 0 => s.f_sensor.map(|o| pair(&self.last, o)),
            _ => None,
        }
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
        let settle = self.settle.settle_time();
        let final_posture_error = match s {
            Some(s) if rows > 0 => (0..s.q.width)
                .map(|i| (self.last[s.q.offset + i] - self.spec.posture[i]).abs())
                .collect(),
            Some(s) => vec![0.0; s.q.width],
            None => Vec::new(),
        };
        Metrics {
            rows,
            simulated_time: match s {
                Some(s) if rows > 0 => self.last[s.t],
                _ => 0.0,
            },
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
            settle_time: settle.map(|s| s.0),
            settle_time_resolution: settle.and_then(|s| s.1),
            peak_tau: self.peak_tau.clone(),
            peak_tau_applied: self.peak_tau_applied.clone(),
            saturated_fraction: self.spec.torque_range.as_ref().map(|_| {
                self.saturated_ticks
                    .iter()
                    .map(|&n| {
                        if rows == 0 {
                            0.0
                        } else {
                            n as f64 / rows as f64
                        }
                    })
                    .collect()
            }),
            peak_tau_x: s.and_then(|s| s.tau_x).map(|_| self.peak_tau_x),
            peak_tau_n: s.and_then(|s| s.tau_n).map(|_| self.peak_tau_n.clone()),
            max_joint_excursion: self.excursion.clone(),
            final_posture_error,
            // No row, no condition number: 0.0 would read as a measured, perfect conditioning.
            max_condition: s
                .and_then(|s| s.cond)
                .filter(|_| rows > 0)
                .map(|_| self.max_cond),
        }
    }
}

impl RecordSink for MetricsSink {
    fn begin(&mut self, layout: &Layout, rows: usize) -> Result<(), SinkError> {
        self.columns = layout.column_docs();
        let q = layout.slot(&Q)?;
        let tau = layout.slot(&TAU)?;
        let tau_applied = layout.slot(&TAU_APPLIED)?;
        let s = Slots {
            t: offset(layout, &T)?,
            x: offset(layout, &TIP)?,
            e: offset(layout, &TRACKING_ERROR)?,
            w: offset(layout, &IMPEDANCE_ERROR)?,
            q,
            tau,
            tau_applied,
            z: layout.find(&RESIDUAL).map(|s| s.offset),
            tau_x: layout.find(&TASK_FORCE).map(|s| s.offset),
            tau_n: layout.find(&NULL_TORQUE),
            cond: layout.find(&CONDITION).map(|s| s.offset),
            f_sensor: layout.find(&super::channels::F_SENSOR).map(|s| s.offset),
        };
        self.peak_tau = vec![0.0; tau.width];
        self.peak_tau_applied = vec![0.0; tau_applied.width];
        self.saturated_ticks = vec![0; tau_applied.width];
        if let Some(l) = &mut self.spec.torque_range {
            l.resize(tau_applied.width, [f64::NEG_INFINITY, f64::INFINITY]);
        }
        self.peak_tau_n = vec![0.0; s.tau_n.map_or(0, |s| s.width)];
        self.excursion = vec![0.0; q.width];
        self.last = vec![0.0; layout.width()];
        self.settle = SettleTracker::with_capacity(rows);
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
        for (i, p) in self.peak_tau_applied.iter_mut().enumerate() {
            let applied = row[s.tau_applied.offset + i];
            *p = p.max(applied.abs());
            // A clipped tick sits on the limit: exactly when the actuation stage clamps, and
            // to a few ulps when MuJoCo clamps the control (its torque is gear · (gain · u)
            // with u = τ / (gear · gain), rounded twice); 1e-12 relative covers that and is
            // far below any torque that is genuinely inside the range.
            if let Some(r) = &self.spec.torque_range {
                let [lo, hi] = r[i];
                let tol = 1e-12 * lo.abs().max(hi.abs());
                if applied >= hi - tol || applied <= lo + tol {
                    self.saturated_ticks[i] += 1;
                }
            }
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
        self.settle.push([row[s.t], row[s.x], row[s.x + 1]]);
        self.rows += 1;
        Ok(())
    }

    fn end(&mut self) -> Result<(), SinkError> {
        Ok(())
    }
}

/// Ticks kept at full resolution at each end of the tip track.
pub const SETTLE_EXACT_TICKS: usize = 1 << 18;
/// Ticks per bounding box in the middle of the tip track.
pub const SETTLE_BLOCK_TICKS: usize = 1 << 10;

/// A bounding box of the tip over consecutive ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Block {
    t_first: f64,
    lo: [f64; 2],
    hi: [f64; 2],
    count: usize,
}

impl Block {
    fn new(p: &[f64; 3]) -> Self {
        Block {
            t_first: p[0],
            lo: [p[1], p[2]],
            hi: [p[1], p[2]],
            count: 1,
        }
    }

    fn extend(&mut self, p: &[f64; 3]) {
        for i in 0..2 {
            self.lo[i] = self.lo[i].min(p[i + 1]);
            self.hi[i] = self.hi[i].max(p[i + 1]);
        }
        self.count += 1;
    }

    /// The largest distance from `c` to a point of the box.
    fn farthest(&self, c: &Vector2<f64>) -> f64 {
        let dx = (c.x - self.lo[0]).abs().max((c.x - self.hi[0]).abs());
        let dy = (c.y - self.lo[1]).abs().max((c.y - self.hi[1]).abs());
        Vector2::new(dx, dy).norm()
    }
}

/// The tip track the settle time needs, in bounded memory (see the module documentation).
#[derive(Debug, Clone, Default)]
pub struct SettleTracker {
    head: Vec<[f64; 3]>,
    /// The last ticks, a ring: `tail[tail_start]` is the oldest once full.
    tail: Vec<[f64; 3]>,
    tail_start: usize,
    blocks: Vec<Block>,
    open: Option<Block>,
}

impl SettleTracker {
    /// A tracker with memory reserved for a run of `rows` ticks.
    pub fn with_capacity(rows: usize) -> Self {
        let head = rows.min(SETTLE_EXACT_TICKS);
        let tail = rows
            .saturating_sub(SETTLE_EXACT_TICKS)
            .min(SETTLE_EXACT_TICKS);
        let middle = rows.saturating_sub(2 * SETTLE_EXACT_TICKS);
        SettleTracker {
            head: Vec::with_capacity(head),
            tail: Vec::with_capacity(tail),
            tail_start: 0,
            blocks: Vec::with_capacity(middle.div_ceil(SETTLE_BLOCK_TICKS)),
            open: None,
        }
    }

    /// One tick: (t, x, y).
    #[inline]
    pub fn push(&mut self, p: [f64; 3]) {
        if self.head.len() < SETTLE_EXACT_TICKS {
            self.head.push(p);
            return;
        }
        if self.tail.len() < SETTLE_EXACT_TICKS {
            self.tail.push(p);
            return;
        }
        let evicted = std::mem::replace(&mut self.tail[self.tail_start], p);
        self.tail_start = (self.tail_start + 1) % SETTLE_EXACT_TICKS;
        match self.open.as_mut() {
            Some(b) => b.extend(&evicted),
            None => self.open = Some(Block::new(&evicted)),
        }
        if let Some(b) = self.open.filter(|b| b.count == SETTLE_BLOCK_TICKS) {
            self.blocks.push(b);
            self.open = None;
        }
    }

    fn first(&self) -> Option<&[f64; 3]> {
        self.head.first()
    }

    /// The newest tick.
    pub fn last(&self) -> Option<&[f64; 3]> {
        if self.tail.is_empty() {
            self.head.last()
        } else {
            let n = self.tail.len();
            Some(&self.tail[(self.tail_start + n - 1) % n])
        }
    }

    /// The time after which |x − x(end)| stays within 2 % of the total tip displacement (or
    /// 1e-5 m when the tip barely moves), and, when it could only be bracketed, the bracket's
    /// width. `None` when the tip is still outside the band at the last tick.
    pub fn settle_time(&self) -> Option<(f64, Option<f64>)> {
        let xe = self.last().map(|p| Vector2::new(p[1], p[2]))?;
        let first = self.first()?;
        let total = (xe - Vector2::new(first[1], first[2])).norm();
        let band = if total > 1e-4 { 0.02 * total } else { 1e-5 };
        let out = |p: &[f64; 3]| (Vector2::new(p[1], p[2]) - xe).norm() > band;
        // Newest to oldest; `next_t` is the time of the tick after the one being looked at.
        let mut next_t: Option<f64> = None;
        let n = self.tail.len();
        for i in (0..n).rev() {
            let p = &self.tail[(self.tail_start + i) % n];
            if out(p) {
                return next_t.map(|t| (t, None));
            }
            next_t = Some(p[0]);
        }
        for b in self.open.iter().chain(self.blocks.iter().rev()) {
            if b.farthest(&xe) > band {
                // The last excursion is somewhere in this block: the tip has settled by the
                // tick after it, at the latest.
                let width = next_t.map(|t| t - b.t_first);
                return next_t.map(|t| (t, width));
            }
            next_t = Some(b.t_first);
        }
        for p in self.head.iter().rev() {
            if out(p) {
                return next_t.map(|t| (t, None));
            }
            next_t = Some(p[0]);
        }
        Some((0.0, None))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The settle time over a whole track, as the definition reads.
    fn naive(track: &[[f64; 3]]) -> Option<f64> {
        let xe = Vector2::new(track.last()?[1], track.last()?[2]);
        let total = (xe - Vector2::new(track[0][1], track[0][2])).norm();
        let band = if total > 1e-4 { 0.02 * total } else { 1e-5 };
        match track
            .iter()
            .rposition(|p| (Vector2::new(p[1], p[2]) - xe).norm() > band)
        {
            None => Some(0.0),
            Some(i) if i + 1 < track.len() => Some(track[i + 1][0]),
            Some(_) => None,
        }
    }

    /// A tip moving 1 m, settled except for one excursion at tick `bump`.
    fn track(rows: usize, bump: usize) -> Vec<[f64; 3]> {
        (0..rows)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let x = if k == 0 { 0.0 } else { 1.0 };
                let y = if k == bump { 0.5 } else { 0.0 };
                [t, x, y]
            })
            .collect()
    }

    #[test]
    fn settle_time_is_exact_at_both_ends_and_bracketed_in_between() {
        let rows = 3 * SETTLE_EXACT_TICKS + 12_345;
        for (bump, exact) in [
            (10, true),
            (SETTLE_EXACT_TICKS + 5000, false),
            (rows - 100, true),
            (rows - 1, true),
        ] {
            let tr = track(rows, bump);
            let mut s = SettleTracker::with_capacity(rows);
            tr.iter().for_each(|p| s.push(*p));
            assert_eq!(s.last(), tr.last());
            let want = naive(&tr);
            let got = s.settle_time();
            if exact {
                assert_eq!(got.map(|g| g.0), want, "bump at {bump}");
                assert!(got.is_none_or(|g| g.1.is_none()));
            } else {
                let (t, width) = got.unwrap();
                let width = width.unwrap();
                let want = want.unwrap();
                // An upper bound within one block of the truth.
                assert!(
                    t >= want && t - want <= width + 1e-9,
                    "{t} vs {want} ± {width}"
                );
                assert!(width <= (SETTLE_BLOCK_TICKS as f64 + 1.0) * 1e-3, "{width}");
            }
        }
        // Memory: the ends and one box per block, not the run.
        let s = {
            let mut s = SettleTracker::with_capacity(rows);
            track(rows, 0).iter().for_each(|p| s.push(*p));
            s
        };
        assert_eq!(s.head.len() + s.tail.len(), 2 * SETTLE_EXACT_TICKS);
        assert!(s.blocks.len() <= rows / SETTLE_BLOCK_TICKS);
    }
}
