//! Micro-benchmarks of one [`ImpedanceController::tick`]: the analytic model, the task-space
//! and null-space quantities, the torque and the ξ update, n = 3 (Table I, the paper's gains)
//! and n = 4.
//!
//! `cargo bench --bench controller`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector2;

use cosim::fixtures::{
    PLANAR4_Q0 as Q4, SECTION_IV_Q0 as Q3, planar4_params as four_link_params,
    section_iv_controller as micro_controller,
};
use cosim::model::{ChainParams, VecN};

fn tick<const N: usize, const R: usize>(
    c: &mut Criterion,
    name: &str,
    params: &ChainParams,
    q: [f64; N],
) {
    let q = VecN::<N>::from(q);
    let mut ctrl = micro_controller::<N, R>(params, &q).expect("valid benchmark controller");
    let qd = VecN::<N>::zeros();
    let f = Vector2::new(20.0, 10.0);
    let tau_e = VecN::<N>::zeros();
    c.bench_function(name, |b| {
        b.iter(|| {
            ctrl.tick(black_box(&q), black_box(&qd), &f, &tau_e, 1e-3)
                .expect("the benchmark state is regular")
        })
    });
}

fn controller(c: &mut Criterion) {
    tick::<3, 1>(
        c,
        "ImpedanceController::<3, 1>::tick",
        &ChainParams::table1(),
        Q3,
    );
    tick::<4, 2>(
        c,
        "ImpedanceController::<4, 2>::tick",
        &four_link_params(),
        Q4,
    );
}

criterion_group!(benches, controller);
criterion_main!(benches);
