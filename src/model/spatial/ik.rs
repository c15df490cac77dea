//! Inverse kinematics of a [`SpatialChain`]: joint angles that put the tip site at a position
//! ([`IkTarget::Position`], 3 equations) or at a pose ([`IkTarget::Pose`], 6), found from a
//! seed by damped least squares, with the redundancy pulled toward the seed and the joints kept
//! inside their limits.
//!
//! # The iteration
//! With the task error e(q) (position: `p* − p(q)`, m; pose: that and the rotation vector
//! `log(R* R(q)ᵀ)`, rad, world frame) and the matching rows J of the tip's world-aligned
//! 6 × N Jacobian, each iteration takes
//!
//! `Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e + k (I − J⁺ J)(q_seed − q)`,   `λ² = ½ |e|² + λ₀²`
//!
//! - the damped least-squares step (Levenberg–Marquardt with the damping of Sugihara, "Solvability-
//!   unconcerned inverse kinematics by the Levenberg–Marquardt method", IEEE T-RO 27(5),
//!   2011: large far from the target or near a singularity, down to λ₀² = 1e-12 at it, so the
//!   last iterations are Gauss-Newton and converge quadratically);
//! - a pull of gain k toward the seed in the null space of J (`J⁺ = Jᵀ (J Jᵀ)⁻¹`), which
//!   changes the task error only at second order and keeps the redundant joints near the
//!   seed (a 7-DOF arm has a one-parameter self-motion for a pose, four for a position);
//! - at most `max_step` rad per joint, then each limited joint clamped into its range.
//!
//! The rotation vector's rate is `J_l(φ)⁻¹ ω`, not ω, but `J_l(φ) = I + O(φ)`, so using the
//! angular rows as they are changes only the speed far from the target, not the solution.
//! It converges when |e| (position and rotation components alike, m and rad) is below the
//! tolerance; otherwise [`SpatialIkError::NotConverged`] says how far it got.

use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Vector3};

use super::chain::{SpatialChain, VecN};
use crate::model::spd::SpdFactor;

/// Where the tip site should be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IkTarget {
    /// The tip site's position (world, m); its orientation is free.
    Position(Vector3<f64>),
    /// The tip site's position (world, m) and orientation (rotation from the site frame to
    /// the world, orthonormal).
    Pose {
        /// Position, m.
        position: Vector3<f64>,
        /// Orientation.
        rotation: Matrix3<f64>,
    },
}

/// Settings of the iteration; [`IkOptions::default`] suits arms of metre size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Converged when |e| is below this (m and rad). Default 1e-12.
    pub tolerance: f64,
    /// Iterations before giving up. Default 200.
    pub max_iterations: usize,
    /// Gain k of the null-space pull toward the seed (0: none; at most 1). Default 0.5.
    pub null_gain: f64,
    /// Largest change of one joint per iteration, rad. Default 0.5.
    pub max_step: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            tolerance: 1e-12,
            max_iterations: 200,
            null_gain: 0.5,
            max_step: 0.5,
        }
    }
}

/// A converged solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution<const N: usize> {
    /// The joint angles, rad.
    pub q: VecN<N>,
    /// |e| at q (m and rad).
    pub residual: f64,
    /// Iterations taken.
    pub iterations: usize,
}

/// Why the inverse kinematics gave no solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SpatialIkError {
    /// An input is not finite, or an option out of range.
    #[error("inverse kinematics: {what}")]
    Invalid {
        /// Which input and what was expected.
        what: String,
    },
    /// The iteration stopped before the tolerance: the target is out of reach (or out of the
    /// joint limits' reach) from this seed, or the seed is at a singularity.
    #[error(
        "inverse kinematics did not converge: after {iterations} iterations the tip is still {position_error:.3e} m{} from the target (tolerance {tolerance:e}); the target may be out of reach or outside the joint limits from this seed",
        .orientation_error.map_or(String::new(), |o| format!(" and {o:.3e} rad"))
    )]
    NotConverged {
        /// Iterations taken.
        iterations: usize,
        /// Distance of the tip from the target position at the best iterate, m.
        position_error: f64,
        /// Angle between the tip's and the target orientation at the best iterate, rad (pose
        /// targets only).
        orientation_error: Option<f64>,
        /// The tolerance asked for.
        tolerance: f64,
        /// The best iterate (smallest |e|), rad.
        q: Vec<f64>,
    },
}

/// Damping that remains at the target (λ₀²): keeps `J Jᵀ + λ² I` invertible at a singularity
/// and is far below the squared singular values of a metre-sized arm away from one.
const LAMBDA0_SQ: f64 = 1e-12;

/// The inverse kinematics of `chain` with optional joint limits (rad, `[lo, hi]` per joint,
/// e.g. `SpatialArm::ranges`).
#[derive(Debug, Clone)]
pub struct SpatialIk<'c, const N: usize> {
    chain: &'c SpatialChain<N>,
    limits: [Option<[f64; 2]>; N],
    options: IkOptions,
}

impl<'c, const N: usize> SpatialIk<'c, N> {
    /// The inverse kinematics of `chain` without joint limits, default options.
    pub fn new(chain: &'c SpatialChain<N>) -> Self {
        SpatialIk {
            chain,
            limits: [None; N],
            options: IkOptions::default(),
        }
    }

    /// The same with joint limits: `limits[i]` = `Some([lo, hi])` for a limited joint (rad).
    ///
    /// # Errors
    /// [`SpatialIkError::Invalid`] for a wrong count, a non-finite or an empty range.
    pub fn with_limits(mut self, limits: &[Option<[f64; 2]>]) -> Result<Self, SpatialIkError> {
        if limits.len() != N {
            return Err(SpatialIkError::Invalid {
                what: format!("{} joint limits given for {N} joints", limits.len()),
            });
        }
        for (i, l) in limits.iter().enumerate() {
            if let Some([lo, hi]) = *l
                && !(lo.is_finite() && hi.is_finite() && lo <= hi)
            {
                return Err(SpatialIkError::Invalid {
                    what: format!(
                        "joint {} range [{lo}, {hi}]: expected finite lo <= hi (rad)",
                        i + 1
                    ),
                });
            }
            self.limits[i] = *l;
        }
        Ok(self)
    }

    /// The same with other options.
    ///
    /// # Errors
    /// [`SpatialIkError::Invalid`] for a non-positive tolerance or step, or a null gain
    /// outside [0, 1].
    pub fn with_options(mut self, options: IkOptions) -> Result<Self, SpatialIkError> {
        let bad = |what: String| Err(SpatialIkError::Invalid { what });
        if !(options.tolerance.is_finite() && options.tolerance > 0.0) {
            return bad(format!("tolerance {}: expected > 0", options.tolerance));
        }
        if !(options.max_step.is_finite() && options.max_step > 0.0) {
            return bad(format!("max_step {}: expected > 0 rad", options.max_step));
        }
        if !(0.0..=1.0).contains(&options.null_gain) {
            return bad(format!(
                "null_gain {}: expected in [0, 1]",
                options.null_gain
            ));
        }
        self.options = options;
        Ok(self)
    }

    /// Joint angles that put the tip at `target`, starting from (and pulled toward) `seed`.
    ///
    /// # Errors
    /// [`SpatialIkError::Invalid`] for a non-finite target or seed, or a pose target whose
    /// rotation is not orthonormal; [`SpatialIkError::NotConverged`] with how far it got.
    pub fn solve(
        &self,
        target: &IkTarget,
        seed: &VecN<N>,
    ) -> Result<IkSolution<N>, SpatialIkError> {
        if !seed.iter().all(|x| x.is_finite()) {
            return Err(SpatialIkError::Invalid {
                what: format!("seed {:?}: expected finite joint angles", seed.as_slice()),
            });
        }
        match *target {
            IkTarget::Position(p) => {
                finite("target position", p.as_slice())?;
                self.iterate::<3>(seed, |q| {
                    let j = self.chain.tip_jacobian(q);
                    let e = p - self.chain.tip_pose(q).position;
                    (e, j.fixed_rows::<3>(0).into_owned())
                })
            }
            IkTarget::Pose { position, rotation } => {
                finite("target position", position.as_slice())?;
                finite("target rotation", rotation.as_slice())?;
                // Tolerance: a rotation built in double precision is orthonormal to ~1e-15;
                // 1e-9 refuses anything that is not meant to be one.
                let off = (rotation.transpose() * rotation - Matrix3::identity()).amax();
                if off > 1e-9 || rotation.determinant() < 0.0 {
                    return Err(SpatialIkError::Invalid {
                        what: format!(
                            "target rotation is not a rotation (|RᵀR − I| = {off:e}, det {})",
                            rotation.determinant()
                        ),
                    });
                }
                self.iterate::<6>(seed, |q| {
                    let pose = self.chain.tip_pose(q);
                    let ep = position - pose.position;
                    let er = rotation_vector(&(rotation * pose.rotation.transpose()));
                    let e = SVector::<f64, 6>::new(ep.x, ep.y, ep.z, er.x, er.y, er.z);
                    (e, self.chain.tip_jacobian(q))
                })
            }
        }
    }

    fn clamp(&self, q: &mut VecN<N>) {
        for i in 0..N {
            if let Some([lo, hi]) = self.limits[i] {
                q[i] = q[i].clamp(lo, hi);
            }
        }
    }

    fn iterate<const M: usize>(
        &self,
        seed: &VecN<N>,
        error: impl Fn(&VecN<N>) -> (SVector<f64, M>, SMatrix<f64, M, N>),
    ) -> Result<IkSolution<N>, SpatialIkError> {
        let o = self.options;
        let mut q = *seed;
        self.clamp(&mut q);
        let (mut best_q, mut best_e) = (q, error(&q).0);
        let mut taken = 0;
        for it in 0..=o.max_iterations {
            taken = it;
            let (e, j) = error(&q);
            if e.norm() < best_e.norm() || it == 0 {
                (best_q, best_e) = (q, e);
            }
            if e.norm() < o.tolerance {
                return Ok(IkSolution {
                    q,
                    residual: e.norm(),
                    iterations: it,
                });
            }
            if it == o.max_iterations {
                break;
            }
            let jjt = j * j.transpose();
            let lambda_sq = 0.5 * e.norm_squared() + LAMBDA0_SQ;
            let damped = jjt + SMatrix::<f64, M, M>::identity() * lambda_sq;
            let Some(f) = SpdFactor::new(&damped) else {
                break;
            };
            let mut dq = j.transpose() * f.solve(&e);
            if o.null_gain > 0.0 {
                let pull = (seed - q) * o.null_gain;
                // I − J⁺J with J⁺ = Jᵀ (J Jᵀ)⁻¹, unregularised: a regularised projector leaks
                // λ₀²/σ² of the pull into the task every iteration, which the task step then
                // undoes, a fight that stalls above the tolerance (measured 2e-12 m at
                // σ_min = 0.016 with λ₀² = 1e-12). Skipped where J J ᵀ is singular.
                if let Some(fr) = SpdFactor::new(&jjt) {
                    dq += pull - j.transpose() * fr.solve(&(j * pull));
                }
            }
            let biggest = dq.amax();
            if biggest > o.max_step {
                dq *= o.max_step / biggest;
            }
            let mut next = q + dq;
            self.clamp(&mut next);
            // Stalled (at a limit, or at the least-squares point of an unreachable target).
            if (next - q).amax() < 1e-15 {
                break;
            }
            q = next;
        }
        let (position_error, orientation_error) = if M == 6 {
            (
                best_e.fixed_rows::<3>(0).norm(),
                Some(best_e.fixed_rows::<3>(3).norm()),
            )
        } else {
            (best_e.norm(), None)
        };
        Err(SpatialIkError::NotConverged {
            iterations: taken,
            position_error,
            orientation_error,
            tolerance: o.tolerance,
            q: best_q.as_slice().to_vec(),
        })
    }
}

fn finite(what: &str, v: &[f64]) -> Result<(), SpatialIkError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(SpatialIkError::Invalid {
            what: format!("{what} {v:?}: expected finite values"),
        })
    }
}

/// The rotation vector φ (axis × angle, |φ| ≤ π) of the rotation matrix `r`, accurate to
/// round-off down to zero angle.
///
/// Why not nalgebra's `scaled_axis` alone: it takes the angle from `acos((tr R − 1)/2)`, which
/// returns exactly 0 below ~1e-8 rad (1 − θ²/2 rounds to 1), so an iteration on it stalls at a
/// ~1e-9 rad error it cannot see. Here the angle is `atan2(|v|, (tr R − 1)/2)` with v the axial
/// vector of the skew part (|v| = sin θ), exact at small angles; near π, where v vanishes, the
/// axis comes from nalgebra's symmetric-part formula.
pub fn rotation_vector(r: &Matrix3<f64>) -> Vector3<f64> {
    let v = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let (sin, cos) = (v.norm(), (r.trace() - 1.0) * 0.5);
    if cos > -0.9 {
        let theta = sin.atan2(cos);
        // θ / sin θ → 1 (series 1 + θ²/6 below 1e-4 rad, where it is exact in double).
        let scale = if theta < 1e-4 {
            1.0 + theta * theta / 6.0
        } else {
            theta / sin
        };
        v * scale
    } else {
        Rotation3::from_matrix_unchecked(*r).scaled_axis()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rotation_vector_is_exact_from_tiny_angles_to_near_pi() {
        let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
        for angle in [1e-12, 1e-9, 1e-6, 0.3, 2.0, 3.0, 3.1] {
            let r = Rotation3::from_scaled_axis(axis * angle).into_inner();
            let phi = rotation_vector(&r);
            // Round-off of building R (~1e-16 per entry) relative to the angle, and absolute
            // near π where the axis comes from the symmetric part (measured ≤ 3e-16 / 1e-8).
            let tol = if angle > 3.0 {
                1e-7
            } else {
                1e-15 * angle.max(1e-3) * 10.0
            };
            assert!((phi - axis * angle).norm() < tol, "{angle}: {phi}");
        }
    }
}
