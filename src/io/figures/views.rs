//! Orthographic views of a spatial arm: what the 3-D figures (`poses.png`, `animation.gif` of a
//! spatial run) draw and how a world point lands on the page. Owns the two projections
//! ([`Projection::front`]: the vertical plane through the base and the target x0;
//! [`Projection::top`]: the x-y plane seen from above), the arm at one moment in 3-D
//! ([`ArmFrame`]) and its projection to the planar [`Snapshot`] the animation draws.

use nalgebra::Vector3;

use crate::sim::Snapshot;

/// The arm at one moment, world frame (m, N): base, each link frame's origin and the tip; each
/// applied load as (the point it acts at, its force on the robot).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmFrame {
    /// Simulation time, s.
    pub t: f64,
    /// The base, the N link origins, the tip (m).
    pub points: Vec<Vector3<f64>>,
    /// (where, force on the robot) per applied load (m, N).
    pub forces: Vec<(Vector3<f64>, Vector3<f64>)>,
}

impl ArmFrame {
    /// The tip (the last point).
    pub fn tip(&self) -> Option<Vector3<f64>> {
        self.points.last().copied()
    }
}

/// Which of the two views.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewKind {
    /// The vertical plane through the base and x0.
    Front,
    /// The x-y plane, seen from above.
    Top,
}

/// An orthographic projection: a world point p goes to `[(p − o)·u, (p − o)·v]` for two
/// orthonormal in-plane axes u, v; what lies along u × v is not seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Which view.
    pub kind: ViewKind,
    /// The origin o (m).
    pub origin: Vector3<f64>,
    /// The page's horizontal axis (unit).
    pub u: Vector3<f64>,
    /// The page's vertical axis (unit).
    pub v: Vector3<f64>,
}

impl Projection {
    /// The front view: the vertical plane through `base` and `x0`, seen from the side so that
    /// x0 lies to the right of the base. The page's horizontal axis is the horizontal direction
    /// from the base to x0 (the world x axis when x0 is straight above or below the base), its
    /// coordinate the horizontal distance from the base along it; the vertical axis is world z
    /// (its coordinate the world height z).
    pub fn front(base: &Vector3<f64>, x0: &Vector3<f64>) -> Projection {
        let d = Vector3::new(x0.x - base.x, x0.y - base.y, 0.0);
        let u = if d.norm() > 1e-9 {
            d.normalize()
        } else {
            Vector3::x()
        };
        Projection {
            kind: ViewKind::Front,
            origin: Vector3::new(base.x, base.y, 0.0),
            u,
            v: Vector3::z(),
        }
    }

    /// The top view: world x to the right, world y up the page.
    pub fn top() -> Projection {
        Projection {
            kind: ViewKind::Top,
            origin: Vector3::zeros(),
            u: Vector3::x(),
            v: Vector3::y(),
        }
    }

    /// Where world point `p` lands (m).
    pub fn point(&self, p: &Vector3<f64>) -> [f64; 2] {
        let d = p - self.origin;
        [d.dot(&self.u), d.dot(&self.v)]
    }

    /// The in-view part of a direction (a force, a displacement).
    pub fn direction(&self, d: &Vector3<f64>) -> [f64; 2] {
        [d.dot(&self.u), d.dot(&self.v)]
    }

    /// The direction the view does not show (u × v): the viewer looks along −normal.
    pub fn normal(&self) -> Vector3<f64> {
        self.u.cross(&self.v)
    }

    /// The view's name, for captions.
    pub fn name(&self) -> &'static str {
        match self.kind {
            ViewKind::Front => "front view: the vertical plane through the base and x0",
            ViewKind::Top => "top view: the x-y plane from above",
        }
    }

    /// Axis labels of the whole-arm view (m).
    pub fn axis_labels(&self) -> (&'static str, &'static str) {
        match self.kind {
            ViewKind::Front => ("horizontal distance from the base toward x0 (m)", "z (m)"),
            ViewKind::Top => ("x (m)", "y (m)"),
        }
    }

    /// Axis labels of the tip zoom (mm from x0).
    pub fn zoom_labels(&self) -> (&'static str, &'static str) {
        match self.kind {
            ViewKind::Front => ("Δ toward x0 (mm from x0)", "Δz (mm from x0)"),
            ViewKind::Top => ("Δx (mm from x0)", "Δy (mm from x0)"),
        }
    }

    /// `frame` as the planar snapshot of this view (points and forces projected).
    pub fn snapshot(&self, frame: &ArmFrame) -> Snapshot {
        Snapshot {
            t: frame.t,
            points: frame.points.iter().map(|p| self.point(p)).collect(),
            forces: frame
                .forces
                .iter()
                .map(|(at, f)| (self.point(at), self.direction(f)))
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_plane_holds_base_and_target_and_the_views_are_orthonormal() {
        let base = Vector3::new(0.1, -0.2, 0.3);
        let x0 = Vector3::new(0.6, 0.4, 0.5);
        let f = Projection::front(&base, &x0);
        let n = f.normal();
        // Both in the plane: no component along its normal (to rounding).
        assert!((base - f.origin).dot(&n).abs() < 1e-15);
        assert!((x0 - f.origin).dot(&n).abs() < 1e-15);
        // x0 to the right of the base, at its horizontal distance; heights are world z.
        let (b, t) = (f.point(&base), f.point(&x0));
        assert!(b[0].abs() < 1e-15 && (b[1] - 0.3).abs() < 1e-15);
        assert!((t[0] - (0.5f64.powi(2) + 0.6f64.powi(2)).sqrt()).abs() < 1e-15);
        assert!((t[1] - 0.5).abs() < 1e-15);
        for p in [f, Projection::top()] {
            assert!((p.u.norm() - 1.0).abs() < 1e-15 && (p.v.norm() - 1.0).abs() < 1e-15);
            assert!(p.u.dot(&p.v).abs() < 1e-15);
        }
        // Straight above the base: the world x axis.
        let up = Projection::front(&base, &(base + Vector3::z()));
        assert_eq!(up.u, Vector3::x());
        assert_eq!(Projection::top().point(&x0), [0.6, 0.4]);
    }
}
