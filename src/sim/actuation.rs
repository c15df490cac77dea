//! Actuation: from the torque a controller commands to the torque the plant gets. Owns the
//! transport delay (whole control ticks; the first command is held until the delayed one
//! arrives), the per-joint saturation, and the motors' own errors the controller does not know
//! (a torque gain and seeded torque noise: [`Motor`]).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::model::VecN;

/// The actuation stage.
#[derive(Debug, Clone)]
pub struct Actuation<const N: usize> {
    /// Delay in ticks, at most the run's length (a longer delay holds the first torque all the
    /// same, so the line never needs more slots than the run has ticks).
    delay: usize,
    line: Vec<VecN<N>>,
    lo: VecN<N>,
    hi: VecN<N>,
    motor: Option<Motor>,
}

/// The motors' errors: the plant gets clamp(gain · τ + n), n ~ N(0, noise²) per joint.
#[derive(Debug, Clone)]
struct Motor {
    gain: f64,
    noise: f64,
    rng: ChaCha8Rng,
}

impl<const N: usize> Actuation<N> {
    /// `delay` ticks of transport delay (bounded by `ticks`, the run's length) and a symmetric
    /// torque limit per joint (N m; `None`: unlimited).
    pub fn new(delay: usize, ticks: usize, limit: Option<&[f64]>) -> Self {
        let delay = delay.min(ticks);
        // No limit is an infinite one: one code path, and no branch on an unset value.
        let limit = match limit {
            Some(l) if l.len() == N => VecN::<N>::from_column_slice(l),
            _ => VecN::<N>::repeat(f64::INFINITY),
        };
        Actuation {
            delay,
            line: vec![VecN::<N>::zeros(); delay + 1],
            lo: -limit,
            hi: limit,
            motor: None,
        }
    }

    /// The same stage with motor errors: the plant gets `gain` × the torque the stage lets
    /// through plus Gaussian noise of standard deviation `noise` (N m) per joint, clamped again
    /// to the range. The noise is drawn from stream 1 of ChaCha8 seeded with `seed` (the
    /// measurement noise uses stream 0), so either noise can be added without changing the
    /// other's draws. No error (gain 1, noise 0) leaves [`Actuation::deliver`] the identity.
    pub fn with_motor_error(mut self, gain: f64, noise: f64, seed: u64) -> Self {
        self.motor = (gain != 1.0 || noise != 0.0).then(|| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(1);
            Motor { gain, noise, rng }
        });
        self
    }

    /// The same stage clamping joint i to `range[i]` = [lo, hi] (N m; the actuators' own
    /// range, possibly asymmetric) instead; `None` or a wrong length: unlimited.
    pub fn with_range(mut self, range: Option<&[[f64; 2]]>) -> Self {
        let (lo, hi) = match range {
            Some(r) if r.len() == N => (
                VecN::<N>::from_fn(|i, _| r[i][0]),
                VecN::<N>::from_fn(|i, _| r[i][1]),
            ),
            _ => (
                VecN::<N>::repeat(f64::NEG_INFINITY),
                VecN::<N>::repeat(f64::INFINITY),
            ),
        };
        self.lo = lo;
        self.hi = hi;
        self
    }

    /// The torque to apply at tick `k` (0-based, consecutive) when `tau` is commanded.
    #[inline]
    pub fn actuate(&mut self, k: usize, tau: &VecN<N>) -> VecN<N> {
        let mut applied = *tau;
        let d = self.delay;
        if d > 0 {
            if k == 0 {
                self.line.iter_mut().for_each(|x| *x = *tau);
            }
            self.line[k % (d + 1)] = *tau;
            applied = self.line[(k + 1) % (d + 1)];
        }
        for i in 0..N {
            applied[i] = applied[i].clamp(self.lo[i], self.hi[i]);
        }
        applied
    }

    /// What the plant's motors deliver when told `applied` (the output of
    /// [`Actuation::actuate`], which is what the controller's side believes was applied).
    #[inline]
    pub fn deliver(&mut self, applied: &VecN<N>) -> VecN<N> {
        let Some(m) = &mut self.motor else {
            return *applied;
        };
        let mut out = *applied * m.gain;
        if m.noise > 0.0 {
            for i in 0..N {
                let z: f64 = m.rng.sample(StandardNormal);
                out[i] += m.noise * z;
            }
        }
        for i in 0..N {
            out[i] = out[i].clamp(self.lo[i], self.hi[i]);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delay_holds_the_first_torque_then_shifts_and_the_limit_clamps() {
        let mut a = Actuation::<3>::new(2, 10, Some(&[5.0, 5.0, 5.0]));
        let tau = |v: f64| VecN::<3>::repeat(v);
        let out: Vec<f64> = (0..5)
            .map(|k| a.actuate(k, &tau(k as f64 + 1.0))[0])
            .collect();
        assert_eq!(out, [1.0, 1.0, 1.0, 2.0, 3.0]);
        assert_eq!(a.actuate(5, &tau(-9.0))[0], 4.0);
        let mut b = Actuation::<3>::new(0, 10, Some(&[5.0, 5.0, 5.0]));
        assert_eq!(b.actuate(0, &tau(-9.0)), tau(-5.0));
        let mut c = Actuation::<3>::new(0, 10, None).with_range(Some(&[[-1.0, 2.0]; 3]));
        assert_eq!(c.actuate(0, &tau(-9.0)), tau(-1.0));
        assert_eq!(c.actuate(1, &tau(9.0)), tau(2.0));
    }

    #[test]
    fn motor_error_scales_adds_seeded_noise_and_clamps_again() {
        let tau = VecN::<3>::new(1.0, -2.0, 40.0);
        // No error: the identity, bit for bit.
        let mut exact = Actuation::<3>::new(0, 10, None).with_motor_error(1.0, 0.0, 7);
        assert_eq!(exact.deliver(&tau), tau);
        // A gain alone scales (and the range clamps the scaled torque).
        let mut g = Actuation::<3>::new(0, 10, Some(&[50.0; 3])).with_motor_error(1.5, 0.0, 7);
        assert_eq!(g.deliver(&tau), VecN::<3>::new(1.5, -3.0, 50.0));
        // Noise: the same seed gives the same draws, another seed others; the sample standard
        // deviation of 30 000 draws is within 3 % of the requested 0.5 N m (its standard error
        // is 0.5/sqrt(2·30 000) = 0.4 %, so 3 % cannot fail by chance).
        let draws = |seed: u64| {
            let mut a = Actuation::<3>::new(0, 10, None).with_motor_error(1.0, 0.5, seed);
            (0..10_000)
                .flat_map(|_| {
                    let d = a.deliver(&VecN::<3>::zeros());
                    [d[0], d[1], d[2]]
                })
                .collect::<Vec<f64>>()
        };
        let (a, b) = (draws(3), draws(3));
        assert_eq!(a, b);
        assert_ne!(a, draws(4));
        let var = a.iter().map(|x| x * x).sum::<f64>() / a.len() as f64;
        assert!((var.sqrt() / 0.5 - 1.0).abs() < 0.03, "std {}", var.sqrt());
    }

    #[test]
    fn a_delay_longer_than_the_run_holds_the_first_torque_with_bounded_memory() {
        let mut a = Actuation::<3>::new(usize::MAX, 4, None);
        assert_eq!(a.line.len(), 5);
        let firsts: Vec<f64> = (0..4)
            .map(|k| a.actuate(k, &VecN::<3>::repeat(k as f64 + 1.0))[0])
            .collect();
        assert_eq!(firsts, [1.0; 4]);
    }
}
