//! Shared test fixtures: chains, a deterministic PRNG, small matrix helpers.

use nalgebra::SMatrix;

use crate::model::VecN;

/// xorshift64*: deterministic test states without a dependency.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }

    /// Uniform in [−1, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let bits = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        bits as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    pub fn vec<const N: usize>(&mut self, scale: f64) -> VecN<N> {
        VecN::from_fn(|_, _| scale * self.uniform())
    }
}

/// A random joint state: q in ±3 rad, q̇ in ±2 rad/s.
pub fn random_state<const N: usize>(rng: &mut Rng) -> (VecN<N>, VecN<N>) {
    (rng.vec::<N>(3.0), rng.vec::<N>(2.0))
}

pub use crate::fixtures::{irregular4, table1};

pub fn max_abs<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
    m.iter().fold(0.0, |a, v| a.max(v.abs()))
}
