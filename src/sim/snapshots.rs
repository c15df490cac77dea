//! Snapshots of the arm for pictures: where its joints and tip are, and the forces on it, at
//! chosen moments. Owns the choice of those moments ([`snapshot_times`]: an even grid over the
//! run, dense around the moments a force starts or stops changing) and their recording in the
//! loop into buffers sized before the first step ([`SnapshotRecorder`]), so the loop allocates
//! nothing per tick however many snapshots it takes.

use nalgebra::Vector2;

use super::plant::{ForcePoint, PointForce};
use crate::model::{PlanarChain, VecN};

/// The arm at one moment: world points base → joints → tip (m) and each applied force as
/// (world point it acts at, force on the robot) (m, N).
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Simulation time, s.
    pub t: f64,
    /// Base, joints 2…N, tip (world frame, m).
    pub points: Vec<[f64; 2]>,
    /// (where, force on the robot) per applied force (m, N), world frame.
    pub forces: Vec<([f64; 2], [f64; 2])>,
}

/// Evenly spaced snapshots over a run (a 12 s run: one every 50 ms).
pub const EVEN_SNAPSHOTS: usize = 241;
/// Spacing of the dense snapshots after a force edge, s.
pub const DENSE_STEP: f64 = 0.01;
/// How long after a force edge the snapshots stay dense, s.
pub const DENSE_SPAN: f64 = 0.5;
/// Most snapshots a run takes (edges beyond the budget get the even grid only).
pub const MAX_SNAPSHOTS: usize = 1000;

/// The moments to take snapshots at (s, sorted, within [0, duration]): [`EVEN_SNAPSHOTS`]
/// evenly spaced from 0 to `duration`, plus every [`DENSE_STEP`] for [`DENSE_SPAN`] after each
/// `edge` (a force switching on or off, a ramp starting or ending), where the transient is.
pub fn snapshot_times(duration: f64, edges: &[f64]) -> Vec<f64> {
    if !(duration.is_finite() && duration > 0.0) {
        return vec![0.0];
    }
    let mut t: Vec<f64> = (0..EVEN_SNAPSHOTS)
        .map(|k| duration * k as f64 / (EVEN_SNAPSHOTS - 1) as f64)
        .collect();
    let dense = (DENSE_SPAN / DENSE_STEP).round() as usize;
    for &e in edges
        .iter()
        .filter(|e| e.is_finite() && **e >= 0.0 && **e < duration)
    {
        if t.len() + dense > MAX_SNAPSHOTS {
            break;
        }
        t.extend(
            (0..dense)
                .map(|j| e + j as f64 * DENSE_STEP)
                .filter(|&s| s <= duration),
        );
    }
    t.sort_by(f64::total_cmp);
    t.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    t
}

/// Records snapshots in the loop at the first tick at or after each requested time, into flat
/// buffers reserved up front.
#[derive(Debug)]
pub(crate) struct SnapshotRecorder {
    times: Vec<f64>,
    next: usize,
    taken: Vec<f64>,
    points: Vec<[f64; 2]>,
    forces: Vec<([f64; 2], [f64; 2])>,
    per_points: usize,
    per_forces: usize,
}

impl SnapshotRecorder {
    /// For `times` (sorted), an arm of `n` joints and `forces` applied forces.
    pub(crate) fn new(times: &[f64], n: usize, forces: usize) -> Self {
        let k = times.len();
        SnapshotRecorder {
            times: times.to_vec(),
            next: 0,
            taken: Vec::with_capacity(k),
            points: Vec::with_capacity(k * (n + 1)),
            forces: Vec::with_capacity(k * forces),
            per_points: n + 1,
            per_forces: forces,
        }
    }

    /// Takes a snapshot at the tick at time `t` (control period `dtc`) if one is due: the arm's
    /// joint axes and tip at q as the loop already has them
    /// ([`PlanarChain::kinematics_and_joints`]), the points other forces act at from `geometry`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(crate) fn offer<const N: usize>(
        &mut self,
        t: f64,
        dtc: f64,
        geometry: &PlanarChain<N>,
        q: &VecN<N>,
        joints: &[Vector2<f64>; N],
        tip: Vector2<f64>,
        forces: &[PointForce],
    ) {
        if self.next >= self.times.len() || self.times[self.next] > t + 0.5 * dtc {
            return;
        }
        while self.next < self.times.len() && self.times[self.next] <= t + 0.5 * dtc {
            self.next += 1;
        }
        self.taken.push(t);
        for p in joints {
            self.points.push([p.x, p.y]);
        }
        self.points.push([tip.x, tip.y]);
        for f in forces {
            let at: Vector2<f64> = match f.at {
                ForcePoint::Tip => tip,
                ForcePoint::Link { link, point } => geometry.point_position(link, point, q),
            };
            self.forces.push(([at.x, at.y], [f.force.x, f.force.y]));
        }
    }

    /// The snapshots taken.
    pub(crate) fn finish(self) -> Snapshots {
        Snapshots {
            times: self.taken,
            points: self.points,
            forces: self.forces,
            per_points: self.per_points,
            per_forces: self.per_forces,
        }
    }
}

/// The snapshots of a run, stored flat (a fixed handful of buffers whatever their number);
/// [`Snapshots::to_vec`] gives one [`Snapshot`] each.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Snapshots {
    times: Vec<f64>,
    points: Vec<[f64; 2]>,
    forces: Vec<([f64; 2], [f64; 2])>,
    per_points: usize,
    per_forces: usize,
}

impl Snapshots {
    /// How many.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// One [`Snapshot`] per moment, in time order.
    pub fn to_vec(&self) -> Vec<Snapshot> {
        self.times
            .iter()
            .enumerate()
            .map(|(i, &t)| Snapshot {
                t,
                points: self.points[i * self.per_points..(i + 1) * self.per_points].to_vec(),
                forces: self.forces[i * self.per_forces..(i + 1) * self.per_forces].to_vec(),
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn even_grid_plus_dense_after_each_edge() {
        let t = snapshot_times(12.0, &[0.0, 0.05, 1.0, 3.0, 40.0]);
        assert_eq!(t[0], 0.0);
        assert_eq!(*t.last().unwrap(), 12.0);
        assert!(t.windows(2).all(|w| w[1] > w[0]));
        // Between 1.0 and 1.5 s: every 10 ms (the even 50 ms points coincide and are merged).
        let dense = t
            .iter()
            .filter(|&&s| (1.0..1.5 - 1e-9).contains(&s))
            .count();
        assert_eq!(dense, 50);
        // The edge beyond the run adds nothing; 0 and 0.05 overlap.
        assert!(t.len() < EVEN_SNAPSHOTS + 4 * 50);
        assert_eq!(snapshot_times(f64::NAN, &[]), vec![0.0]);
    }
}
