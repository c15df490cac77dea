//! Shared test fixtures: chains, a deterministic PRNG, small matrix helpers.

use nalgebra::SMatrix;

use crate::model::{ChainParams, LinkParams, PlanarChain, VecN};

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

pub fn table1() -> PlanarChain<3> {
    PlanarChain::new(&ChainParams::table1()).expect("Table I is valid")
}

/// Four links with COMs off the link axes, joint offsets, armature, damping and a tilted
/// gravity, so that no Table I simplification hides an error in the identities.
pub fn four_link_params() -> ChainParams {
    let link =
        |mass, inertia, com: [f64; 2], next: [f64; 2], offset, armature, damping| LinkParams {
            mass,
            inertia,
            com,
            next,
            offset,
            armature,
            damping,
        };
    ChainParams {
        gravity: [0.8, -9.81],
        links: vec![
            link(5.0, 0.6, [0.45, 0.06], [1.0, 0.04], 0.2, 0.03, 0.4),
            link(3.5, 0.3, [0.35, -0.05], [0.8, -0.06], -0.4, 0.0, 0.2),
            link(2.0, 0.12, [0.3, 0.04], [0.6, 0.1], 0.6, 0.01, 0.0),
            link(1.0, 0.04, [0.2, -0.02], [0.45, 0.0], 0.0, 0.01, 0.3),
        ],
        base: [0.15, -0.1],
    }
}

pub fn four_link() -> PlanarChain<4> {
    PlanarChain::new(&four_link_params()).expect("four-link chain is valid")
}

pub fn max_abs<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
    m.iter().fold(0.0, |a, v| a.max(v.abs()))
}
