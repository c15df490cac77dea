//! The micro-benchmarks: one evaluation of the analytic model and one tick of each controller,
//! at a state that changes every call so nothing is hoisted out of the timing loop.

use std::hint::black_box;
use std::time::Instant;

use cosim::control::baselines::TaskLawSettings;
use cosim::control::{
    Controller, ControllerConfig, ControllerKind, JtImpedance, OscImpedance, PdGravity, Sensed,
};
use cosim::model::{ChainParams, PlanarChain, VecN};

use super::report::{KindTick, Spread};
use super::{BenchError, other};

/// ns per call of `f(i)` over `calls` calls.
fn ns_per_call(calls: usize, mut f: impl FnMut(usize)) -> f64 {
    let t = Instant::now();
    for i in 0..calls {
        f(i);
    }
    t.elapsed().as_nanos() as f64 / calls as f64
}

/// A joint state near `q0` that changes every call (so nothing can be hoisted out of the loop)
/// and repeats every 64 calls (so the state stays where the benchmark put it).
#[inline]
fn wiggle<const N: usize>(q0: &VecN<N>, i: usize) -> VecN<N> {
    let mut q = *q0;
    q[0] += (i & 63) as f64 * 1e-5;
    q
}

pub(super) fn micro_dynamics<const N: usize>(
    chain: &PlanarChain<N>,
    q0: &VecN<N>,
    calls: usize,
) -> impl FnMut() -> f64 {
    let qd = VecN::<N>::from_fn(|i, _| 0.1 * (i as f64 + 1.0));
    move || {
        ns_per_call(calls, |i| {
            let q = wiggle(q0, i);
            black_box(black_box(chain).dynamics(black_box(&q), black_box(&qd)));
        })
    }
}

pub(super) fn micro_tick<const N: usize, C: Controller<N>>(
    ctrl: &mut C,
    q0: &VecN<N>,
    calls: usize,
) -> Result<f64, BenchError> {
    let mut sensed = Sensed {
        t: 0.0,
        dt: 1e-3,
        q: *q0,
        qd: VecN::<N>::zeros(),
        f: nalgebra::Vector2::new(20.0, 10.0),
        tau_e: VecN::<N>::zeros(),
    };
    let mut failed = None;
    let ns = ns_per_call(calls, |i| {
        sensed.q = wiggle(q0, i);
        match ctrl.tick(black_box(&sensed)) {
            Ok(tau) => {
                black_box(tau);
            }
            Err(e) => failed = Some(e.to_string()),
        }
    });
    match failed {
        None => Ok(ns),
        Some(e) => Err(other(format!("micro-benchmark tick failed: {e}"))),
    }
}

/// The baselines with the Section IV target and gains at rest at `q0` on `params`.
fn baselines<const N: usize>(
    params: &ChainParams,
    q0: &VecN<N>,
) -> Result<(OscImpedance<N>, JtImpedance<N>, PdGravity<N>), BenchError> {
    let fail = |e: &dyn std::fmt::Display| other(format!("micro-benchmark baseline: {e}"));
    let chain = PlanarChain::<N>::new(params).map_err(|e| fail(&e))?;
    let c = ControllerConfig::section_iv(chain.tip_position(q0));
    let settings = TaskLawSettings::from_config(&c, *q0);
    let osc = OscImpedance::new(chain.clone(), &settings).map_err(|e| fail(&e))?;
    let jt = JtImpedance::new(chain.clone(), &settings).map_err(|e| fail(&e))?;
    let pd = PdGravity::from_config(chain, &c, *q0).map_err(|e| fail(&e))?;
    Ok((osc, jt, pd))
}

/// Median ns per tick of each baseline, n = 3 and 4, over `reps` repetitions of `calls` calls.
pub(super) fn baseline_ticks(
    p3: &ChainParams,
    p4: &ChainParams,
    q3: &VecN<3>,
    q4: &VecN<4>,
    calls: usize,
    reps: usize,
) -> Result<Vec<KindTick>, BenchError> {
    let (mut o3, mut j3, mut d3) = baselines::<3>(p3, q3)?;
    let (mut o4, mut j4, mut d4) = baselines::<4>(p4, q4)?;
    let mut samples = [[vec![], vec![]], [vec![], vec![]], [vec![], vec![]]];
    for rep in 0..=reps {
        let t = [
            [
                micro_tick(&mut o3, q3, calls)?,
                micro_tick(&mut o4, q4, calls)?,
            ],
            [
                micro_tick(&mut j3, q3, calls)?,
                micro_tick(&mut j4, q4, calls)?,
            ],
            [
                micro_tick(&mut d3, q3, calls)?,
                micro_tick(&mut d4, q4, calls)?,
            ],
        ];
        // The first round warms the caches and is not counted.
        if rep > 0 {
            for (s, t) in samples.iter_mut().zip(t) {
                s[0].push(t[0]);
                s[1].push(t[1]);
            }
        }
    }
    let kinds = [
        ControllerKind::OscImpedance,
        ControllerKind::JtImpedance,
        ControllerKind::PdGravity,
    ];
    Ok(kinds
        .iter()
        .zip(samples)
        .map(|(k, s)| KindTick {
            kind: k.name(),
            n3_ns_per_tick: Spread::of(&s[0]).median,
            n4_ns_per_tick: Spread::of(&s[1]).median,
        })
        .collect())
}
