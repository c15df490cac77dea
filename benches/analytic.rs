//! Micro-benchmarks of the controller's analytic model: one [`PlanarChain::dynamics`] call
//! (tip x, ẋ, J, J̇, M, C, g, b), n = 3 (Table I) and n = 4.
//!
//! `cargo bench --bench analytic`; `cosim bench` reports the same quantity side by side with
//! the co-simulation loop.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};

use cosim::fixtures::{PLANAR4_Q0 as Q4, SECTION_IV_Q0 as Q3, planar4_params as four_link_params};
use cosim::model::{ChainParams, PlanarChain, VecN};

fn dynamics<const N: usize>(c: &mut Criterion, name: &str, params: &ChainParams, q: [f64; N]) {
    let chain = PlanarChain::<N>::new(params).expect("valid benchmark chain");
    let q = VecN::<N>::from(q);
    let qd = VecN::<N>::from_fn(|i, _| 0.1 * (i as f64 + 1.0));
    c.bench_function(name, |b| {
        b.iter(|| black_box(&chain).dynamics(black_box(&q), black_box(&qd)))
    });
}

fn analytic(c: &mut Criterion) {
    dynamics::<3>(c, "PlanarChain::<3>::dynamics", &ChainParams::table1(), Q3);
    dynamics::<4>(c, "PlanarChain::<4>::dynamics", &four_link_params(), Q4);
}

criterion_group!(benches, analytic);
criterion_main!(benches);
