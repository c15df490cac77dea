//! What a sweep case watches beside the metrics, to classify it: the overshoot along the
//! target displacement, the peak torque per joint against the scenario's limit, the peak joint
//! speed, and the joint-speed envelope per 50 ms block over the last 10 s, from which
//! [`Watch::cause`] tells why a run diverged (the loop stops at the first symptom it checks,
//! usually a singularity crossed by a motion that was already unstable).

use std::collections::VecDeque;

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::record::channels::{QD, T, TAU, TIP};
use crate::record::{RecordSink, SinkError, Slot};

/// Length of one block of the speed envelope (s).
pub const BLOCK: f64 = 0.05;
/// Blocks kept (the last 10 s).
const KEPT: usize = 200;
/// The window before the stop in which growth is looked for (s).
const GROWTH_WINDOW: f64 = 2.0;
/// The envelope must grow by at least this factor over the window to count as growth.
const GROWTH_RATIO: f64 = 10.0;
/// Sign changes of a joint speed in the window that make the growth an oscillation (two per
/// period: at least two periods).
const OSCILLATION_SIGN_CHANGES: usize = 4;

/// Why a run diverged, as a category and the evidence.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Cause {
    /// `energy-growth`, `runaway`, `joint-speed`, `engine-warning`, `singularity`, `workspace`,
    /// `non-finite` or `other`.
    pub kind: String,
    /// The evidence, in words.
    pub detail: String,
}

#[derive(Debug, Clone, Copy, Default)]
struct Block {
    t0: f64,
    max_speed: f64,
    sign_changes: usize,
}

#[derive(Debug, Clone, Copy)]
struct Slots {
    t: usize,
    /// The planar tip position (a spatial log has none: its overshoot is not watched).
    x: Option<usize>,
    qd: Slot,
    tau: Slot,
}

/// The watching sink (pair it with the metrics sink: `(metrics, watch)`).
#[derive(Debug, Clone)]
pub struct Watch {
    /// x0 and the target displacement Gd⁻¹ f, when the force settles and is not zero.
    target: Option<(Vector2<f64>, Vector2<f64>)>,
    speed_bound: f64,
    slots: Option<Slots>,
    blocks: VecDeque<Block>,
    cur: Block,
    last_sign: Vec<f64>,
    max_along: f64,
    peak_tau: Vec<f64>,
    max_speed: f64,
    /// First time |q̇|∞ exceeded the bound, and the speed then.
    exceeded: Option<(f64, f64)>,
    last_t: f64,
}

impl Watch {
    /// Watches a run whose tip should settle at x0 + d (`None`: no settling target), with
    /// `speed_bound` (rad/s) the joint speed that counts as a divergence.
    pub fn new(target: Option<(Vector2<f64>, Vector2<f64>)>, speed_bound: f64) -> Watch {
        Watch {
            target: target.filter(|(_, d)| d.norm() > 0.0),
            speed_bound,
            slots: None,
            blocks: VecDeque::with_capacity(KEPT),
            cur: Block::default(),
            last_sign: Vec::new(),
            max_along: f64::NEG_INFINITY,
            peak_tau: Vec::new(),
            max_speed: 0.0,
            exceeded: None,
            last_t: 0.0,
        }
    }

    /// How far the tip went past the target along the target displacement, over |d|
    /// (0 when it never passed it); `None` without a target or rows.
    pub fn overshoot(&self) -> Option<f64> {
        let (_, d) = self.target?;
        self.max_along
            .is_finite()
            .then(|| ((self.max_along - d.norm()) / d.norm()).max(0.0))
    }

    /// max_i peak |τ_i| / limit_i, for a scenario with a torque limit.
    pub fn torque_use(&self, limit: Option<&[f64]>) -> Option<f64> {
        let limit = limit?;
        self.peak_tau
            .iter()
            .zip(limit.iter().cycle())
            .map(|(p, l)| p / l)
            .reduce(f64::max)
    }

    /// The largest |q̇_i| seen (rad/s).
    pub fn max_joint_speed(&self) -> f64 {
        self.max_speed
    }

    /// When |q̇|∞ first exceeded the bound, and the speed then.
    pub fn exceeded(&self) -> Option<(f64, f64)> {
        self.exceeded
    }

    /// Why a run that stopped with `reason` diverged: growth of the joint-speed envelope in the
    /// last 2 s before the stop (an oscillation: `energy-growth`; without one: `runaway`), else
    /// the joint-speed bound passed, else what the loop reported (engine warning, singularity,
    /// workspace, non-finite torque). For a run that completed, `reason` is empty and the
    /// cause is the growth or the speed bound, if any.
    pub fn cause(&self, reason: &str) -> Cause {
        let c = |kind: &str, detail: String| Cause {
            kind: kind.to_string(),
            detail,
        };
        let stopped = short(reason);
        let passed = self.exceeded.map_or_else(String::new, |(t, v)| {
            format!(
                "; |q̇| passed the bound {} rad/s at t = {t:.3} s ({v:.3e} rad/s)",
                self.speed_bound
            )
        });
        if let Some((kind, growth)) = self.growth() {
            return c(kind, format!("{growth}{passed}; then: {stopped}"));
        }
        if let Some((t, v)) = self.exceeded {
            return c(
                "joint-speed",
                format!(
                    "|q̇| reached {v:.3e} rad/s at t = {t:.3} s, above the bound {} rad/s; then: {stopped}",
                    self.speed_bound
                ),
            );
        }
        let lower = reason.to_lowercase();
        // The loop's own diagnosis, most specific first: a target out of reach is reported
        // with the singularity it then runs into.
        let kind = if lower.contains("mujoco warning") || lower.contains("mujoco error") {
            "engine-warning"
        } else if lower.contains("workspace") {
            "workspace"
        } else if lower.contains("singular")
            || lower.contains("null-space basis")
            || lower.contains("cond(")
            || lower.contains("condition")
        {
            "singularity"
        } else if lower.contains("non-finite") || lower.contains("nan") {
            "non-finite"
        } else {
            "other"
        };
        c(kind, stopped)
    }
}

impl Watch {
    /// Growth of the joint-speed envelope over the last [`GROWTH_WINDOW`] before the last row:
    /// its kind (`energy-growth` when it oscillates, `runaway` when not) and the evidence.
    fn growth(&self) -> Option<(&'static str, String)> {
        let end = self.last_t;
        let window: Vec<&Block> = self
            .blocks
            .iter()
            .filter(|b| b.t0 >= end - GROWTH_WINDOW && b.t0 + BLOCK <= end + 1e-12)
            .collect();
        if window.len() < 6 {
            return None;
        }
        let first = window[..3].iter().map(|b| b.max_speed).fold(0.0, f64::max);
        let last = window[window.len() - 3..]
            .iter()
            .map(|b| b.max_speed)
            .fold(0.0, f64::max);
        let span = window[window.len() - 1].t0 - window[0].t0;
        if !(first > 0.0 && last >= GROWTH_RATIO * first) {
            return None;
        }
        let rate = (last / first).ln() / span.max(BLOCK);
        let changes: usize = window.iter().map(|b| b.sign_changes).sum();
        let (kind, how) = if changes >= OSCILLATION_SIGN_CHANGES {
            (
                "energy-growth",
                format!("oscillating ({changes} joint-speed sign changes)"),
            )
        } else {
            ("runaway", "without oscillating".to_string())
        };
        Some((
            kind,
            format!(
                "the joint-speed envelope grew ×{:.1} in the last {span:.2} s (≈ e^({rate:.2}/s · t)), {how}, from {first:.3e} to {last:.3e} rad/s",
                last / first
            ),
        ))
    }
}

/// The first clause of a stop reason (up to 160 characters).
fn short(reason: &str) -> String {
    let mut s: String = reason.chars().take(160).collect();
    if s.len() < reason.len() {
        s.push('…');
    }
    s
}

impl RecordSink for Watch {
    fn begin(&mut self, layout: &crate::record::Layout, _rows: usize) -> Result<(), SinkError> {
        let s = Slots {
            t: layout.slot(&T)?.offset,
            x: layout.find(&TIP).map(|s| s.offset),
            qd: layout.slot(&QD)?,
            tau: layout.slot(&TAU)?,
        };
        self.last_sign = vec![0.0; s.qd.width];
        self.peak_tau = vec![0.0; s.tau.width];
        self.slots = Some(s);
        Ok(())
    }

    #[inline]
    fn row(&mut self, row: &[f64]) -> Result<(), SinkError> {
        let Some(s) = self.slots else {
            return Ok(());
        };
        let t = row[s.t];
        self.last_t = t;
        if t >= self.cur.t0 + BLOCK {
            if self.blocks.len() == KEPT {
                self.blocks.pop_front();
            }
            self.blocks.push_back(self.cur);
            self.cur = Block {
                t0: self.cur.t0 + BLOCK * ((t - self.cur.t0) / BLOCK).floor(),
                ..Block::default()
            };
        }
        let mut speed: f64 = 0.0;
        for (j, v) in row[s.qd.offset..s.qd.offset + s.qd.width]
            .iter()
            .enumerate()
        {
            speed = speed.max(v.abs());
            // A sign change counts only between speeds that are not round-off around zero.
            if v.abs() > 1e-6 {
                let sign = v.signum();
                if self.last_sign[j] != 0.0 && sign != self.last_sign[j] {
                    self.cur.sign_changes += 1;
                }
                self.last_sign[j] = sign;
            }
        }
        self.cur.max_speed = self.cur.max_speed.max(speed);
        self.max_speed = self.max_speed.max(speed);
        if speed > self.speed_bound && self.exceeded.is_none() {
            self.exceeded = Some((t, speed));
        }
        for (p, v) in self
            .peak_tau
            .iter_mut()
            .zip(&row[s.tau.offset..s.tau.offset + s.tau.width])
        {
            *p = p.max(v.abs());
        }
        if let (Some((x0, d)), Some(xo)) = (self.target, s.x) {
            let x = Vector2::new(row[xo], row[xo + 1]);
            self.max_along = self.max_along.max((x - x0).dot(&d) / d.norm());
        }
        Ok(())
    }

    fn end(&mut self) -> Result<(), SinkError> {
        Ok(())
    }
}
