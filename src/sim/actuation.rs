//! Actuation: from the torque a controller commands to the torque the plant gets. Owns the
//! transport delay (whole control ticks; the first command is held until the delayed one
//! arrives) and the per-joint saturation.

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
        }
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
    fn a_delay_longer_than_the_run_holds_the_first_torque_with_bounded_memory() {
        let mut a = Actuation::<3>::new(usize::MAX, 4, None);
        assert_eq!(a.line.len(), 5);
        let firsts: Vec<f64> = (0..4)
            .map(|k| a.actuate(k, &VecN::<3>::repeat(k as f64 + 1.0))[0])
            .collect();
        assert_eq!(firsts, [1.0; 4]);
    }
}
