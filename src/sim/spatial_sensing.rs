//! Sensing on a spatial arm: what a controller is told each tick, the 3-D counterpart of
//! [`super::sensing`]. Owns the measurement noise (white Gaussian on q, q̇ and each of the six
//! wrench components, seeded, ChaCha8 stream 0 as the planar stage) and the wrench source: the
//! applied tip wrench exactly, the plant's 6-axis tip sensor ([`SpatialPlant::tip_wrench_sensor`])
//! with an optional first-order low-pass, or a momentum observer on the controller's spatial
//! model ([`MomentumObserver`] on [`SpatialChain`]).
//!
//! Conventions as [`SpatialPlant`]'s: a wrench is `[force (N); moment about the tip site
//! (N m)]`, world frame, ON the robot; the load torque is `τe = −Σ J_pᵀ w_p` (7). Nothing here
//! allocates per tick.

use nalgebra::{SMatrix, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::plant::PlantError;
use super::spatial_plant::SpatialPlant;
use crate::control::{ControlError, MomentumObserver};
use crate::model::VecN;
use crate::model::spatial::SpatialChain;

/// Standard deviations of white Gaussian measurement noise, and the seed of its generator.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpatialNoise {
    /// PRNG seed (ChaCha8, stream 0).
    pub seed: u64,
    /// On each joint angle, rad.
    pub q: f64,
    /// On each joint velocity, rad/s.
    pub qd: f64,
    /// On each force component, N.
    pub force: f64,
    /// On each moment component, N m.
    pub torque: f64,
}

/// Where the measured tip wrench comes from.
#[derive(Debug, Clone)]
pub enum WrenchSource<const N: usize> {
    /// The applied tip wrench, exactly (plus noise).
    Exact,
    /// The plant's 6-axis tip sensor, low-passed with `alpha` per tick (1: unfiltered).
    Sensor {
        /// Smoothing factor of the first-order filter per tick.
        alpha: f64,
    },
    /// A generalized-momentum observer on the controller's spatial model.
    Observer(Box<MomentumObserver<N, SpatialChain<N>>>),
}

impl<const N: usize> WrenchSource<N> {
    /// A sensor with a first-order low-pass of cut-off `cutoff` Hz (none: unfiltered), exact for
    /// a reading held over the control period `dtc`.
    pub fn sensor(cutoff: Option<f64>, dtc: f64) -> Self {
        let alpha = cutoff.map_or(1.0, |c| 1.0 - (-2.0 * std::f64::consts::PI * c * dtc).exp());
        WrenchSource::Sensor { alpha }
    }
}

/// What really acts on the plant at the tick (from the plant's model of its geometry).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialTruth<const N: usize> {
    /// Joint angles, rad.
    pub q: VecN<N>,
    /// Joint velocities, rad/s.
    pub qd: VecN<N>,
    /// The tip's 6 × N Jacobian at q (world-aligned, linear rows first).
    pub jacobian: SMatrix<f64, 6, N>,
    /// The applied tip wrench, `[f; m]`, world frame.
    pub tip_wrench: Vector6<f64>,
    /// True load torque τe = −Σ J_pᵀ w_p over every load, N m.
    pub tau_e: VecN<N>,
}

/// The controller's view of one tick on a spatial arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialMeasurement<const N: usize> {
    /// Measured joint angles, rad.
    pub q: VecN<N>,
    /// Measured joint velocities, rad/s.
    pub qd: VecN<N>,
    /// Measured tip wrench `[f; m]` (after the low-pass), world frame, ON the robot.
    pub wrench: Vector6<f64>,
    /// The load torque τe the source implies: −Jᵀ ŵ (exact: the true τe with the noise's
    /// share), or −r of the observer.
    pub tau_e: VecN<N>,
}

/// Why sensing failed at a tick.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SpatialSenseError {
    /// The tip sensor could not be read.
    #[error("tip force-torque sensor: {0}")]
    Sensor(#[source] PlantError),
    /// The observer failed.
    #[error("observer: {0}")]
    Observer(#[source] ControlError),
}

/// The spatial sensing stage.
#[derive(Debug, Clone)]
pub struct SpatialSensing<const N: usize> {
    noise: SpatialNoise,
    rng: ChaCha8Rng,
    source: WrenchSource<N>,
    low_passed: Option<Vector6<f64>>,
    /// Whether a tick has been sensed: the observer's first update needs a period behind it.
    started: bool,
    /// The last tick's raw wrench reading (with noise, before the low-pass).
    raw: Vector6<f64>,
}

impl<const N: usize> SpatialSensing<N> {
    /// A sensing stage with this noise and wrench source.
    pub fn new(noise: SpatialNoise, source: WrenchSource<N>) -> Self {
        SpatialSensing {
            rng: ChaCha8Rng::seed_from_u64(noise.seed),
            noise,
            source,
            low_passed: None,
            started: false,
            raw: Vector6::zeros(),
        }
    }

    /// Where the measured wrench comes from.
    pub fn source(&self) -> &WrenchSource<N> {
        &self.source
    }

    /// The last tick's raw wrench reading (noise included, before the low-pass).
    pub fn raw_reading(&self) -> Vector6<f64> {
        self.raw
    }

    fn gauss(&mut self, sigma: f64) -> f64 {
        sigma * self.rng.sample::<f64, _>(StandardNormal)
    }

    /// The controller's view of the tick. `tau_applied` is the torque applied over the previous
    /// period (the observer's input). Noise is drawn q, q̇ per joint, then the six wrench
    /// components, and only when some level is non-zero (a noiseless run draws nothing).
    ///
    /// # Errors
    /// [`SpatialSenseError`].
    pub fn sense<P: SpatialPlant<N>>(
        &mut self,
        dtc: f64,
        truth: &SpatialTruth<N>,
        plant: &mut P,
        tau_applied: &VecN<N>,
    ) -> Result<SpatialMeasurement<N>, SpatialSenseError> {
        let (mut q, mut qd) = (truth.q, truth.qd);
        let mut n_w = Vector6::zeros();
        let n = self.noise;
        if n.q != 0.0 || n.qd != 0.0 || n.force != 0.0 || n.torque != 0.0 {
            for i in 0..N {
                q[i] += self.gauss(n.q);
                qd[i] += self.gauss(n.qd);
            }
            for k in 0..6 {
                n_w[k] = self.gauss(if k < 3 { n.force } else { n.torque });
            }
        }
        let (raw, wrench, tau_e) = match &mut self.source {
            WrenchSource::Sensor { alpha } => {
                let acting = plant
                    .tip_wrench_sensor()
                    .map_err(SpatialSenseError::Sensor)?;
                let raw = acting + n_w;
                let w = match self.low_passed {
                    Some(prev) => prev + (raw - prev) * *alpha,
                    None => raw,
                };
                self.low_passed = Some(w);
                (raw, w, -(truth.jacobian.transpose() * w))
            }
            WrenchSource::Observer(obs) => {
                // As the planar stage: r(0) = 0 at the first tick, the first update at the next.
                let r = if self.started {
                    obs.update(&q, &qd, tau_applied, dtc)
                        .map_err(SpatialSenseError::Observer)?
                } else {
                    obs.tau_ext_estimate()
                };
                let w = obs
                    .tip_wrench_estimate(&q)
                    .map_err(SpatialSenseError::Observer)?;
                (w, w, -r)
            }
            WrenchSource::Exact => {
                let w = truth.tip_wrench + n_w;
                (w, w, truth.tau_e - truth.jacobian.transpose() * n_w)
            }
        };
        self.raw = raw;
        self.started = true;
        Ok(SpatialMeasurement {
            q,
            qd,
            wrench,
            tau_e,
        })
    }
}
