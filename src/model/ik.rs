//! Inverse kinematics of the planar chain: joint angles that put the tip at a given position,
//! with the distal links (3..N) pointing in given directions and a chosen elbow branch. It
//! works from the chain's geometry (each link's `next` vector, any direction in its frame, and
//! its `offset`), not from links laid along +x.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::ChainParams;

/// Elbow branch of the inverse kinematics: the sign of the angle from link 1's direction to
/// link 2's (for Table I, the sign of q2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Elbow {
    /// q2 > 0 (counter-clockwise bend), the Section IV start.
    #[default]
    Positive,
    /// q2 < 0.
    Negative,
}

/// Why no joint angles put the tip there.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IkError {
    /// The wrist (joint 3) would be farther from the base than links 1-2 reach, or nearer.
    #[error(
        "tip [{}, {}] is out of reach with these distal angles: the wrist (joint 3) would be {wrist:.4} m from the base, but links 1-2 reach only [{:.4}, {:.4}] m",
        tip[0], tip[1], reach[0], reach[1]
    )]
    OutOfReach {
        /// The tip asked for, m.
        tip: [f64; 2],
        /// Distance of the wrist from the base, m.
        wrist: f64,
        /// Nearest and farthest wrist distance links 1-2 reach, m.
        reach: [f64; 2],
    },
}

/// Solves the planar IK for the tip position with the distal links' directions fixed:
/// `distal_angles[k]` is the direction (rad from the plane's first axis, counter-clockwise) of
/// link k + 3's segment from its joint to the next joint (or the tip). For links laid along
/// their frame's x axis (Table I) that is the absolute link angle θ.
///
/// # Errors
/// [`IkError::OutOfReach`] with the wrist distance and the reach of links 1-2.
pub fn inverse_kinematics(
    params: &ChainParams,
    tip: [f64; 2],
    distal_angles: &[f64],
    elbow: Elbow,
) -> Result<Vec<f64>, IkError> {
    let n = params.n();
    let links = &params.links;
    let rot = |a: f64, v: [f64; 2]| {
        let (s, c) = a.sin_cos();
        Vector2::new(c * v[0] - s * v[1], s * v[0] + c * v[1])
    };
    let mut wrist = Vector2::from(tip) - Vector2::from(params.base);
    let dir = |v: [f64; 2]| v[1].atan2(v[0]);
    for (k, &a) in distal_angles.iter().enumerate() {
        let len = Vector2::from(links[k + 2].next).norm();
        wrist -= rot(a, [len, 0.0]);
    }
    let (a, b) = (Vector2::from(links[0].next), Vector2::from(links[1].next));
    let (la, lb) = (a.norm(), b.norm());
    let d = wrist.norm();
    let (lo, hi) = ((la - lb).abs(), la + lb);
    if d > hi || d < lo {
        return Err(IkError::OutOfReach {
            tip,
            wrist: d,
            reach: [lo, hi],
        });
    }
    let cos_d = ((d * d - la * la - lb * lb) / (2.0 * la * lb)).clamp(-1.0, 1.0);
    let delta = match elbow {
        Elbow::Positive => cos_d.acos(),
        Elbow::Negative => -cos_d.acos(),
    };
    // Segment directions φ1, φ2 = φ1 + δ; link frame angles θ_i = φ_i − (angle of next_i).
    let phi1 = wrist.y.atan2(wrist.x) - (lb * delta.sin()).atan2(la + lb * delta.cos());
    let theta1 = phi1 - a.y.atan2(a.x);
    let theta2 = phi1 + delta - b.y.atan2(b.x);
    let mut thetas = vec![theta1, theta2];
    thetas.extend(
        distal_angles
            .iter()
            .enumerate()
            .map(|(k, &a)| a - dir(links[k + 2].next)),
    );
    let mut q = Vec::with_capacity(n);
    let mut prev = 0.0;
    for (i, th) in thetas.iter().enumerate() {
        let qi = th - prev - links[i].offset;
        // Wrap into (−π, π] so the reported angles are the natural ones.
        q.push(
            (qi + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                - std::f64::consts::PI,
        );
        prev = *th;
    }
    Ok(q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{PlanarChain, VecN};

    #[test]
    fn the_section_iv_start_puts_the_tip_at_x0_and_out_of_reach_is_named() {
        let p = ChainParams::table1();
        let q = inverse_kinematics(&p, [0.4, 2.0], &[0.0], Elbow::Positive).unwrap();
        let tip = PlanarChain::<3>::new(&p)
            .unwrap()
            .tip_position(&VecN::<3>::from_column_slice(&q));
        // Round-off of atan2/acos on metre-sized links: measured 4e-16 m.
        assert!((tip - Vector2::new(0.4, 2.0)).norm() < 1e-12, "{tip}");
        assert!(q[1] > 0.0);
        let e = inverse_kinematics(&p, [9.0, 0.0], &[0.0], Elbow::Negative).unwrap_err();
        assert!(
            e.to_string().starts_with("tip [9, 0] is out of reach"),
            "{e}"
        );
    }
}
