//! Analytic forward simulation of a [`SpatialChain`], one physics step at a time, with the joint
//! torque held constant over the step: the same three schemes and the same arithmetic as the
//! planar chain's (`crate::model::integrate`, whose module docs say how each mirrors MuJoCo
//! 2.2.2's `Euler`, `RK4` and `implicit`), so that the analytic plant and MuJoCo agree to
//! round-off on spatial arms too. The implicit scheme's `∂(C q̇)/∂q̇ = 2C` holds because C is the
//! Christoffel-consistent matrix (C q̇ = Σ Γ_ijk q̇_j q̇_k with Γ symmetric in j, k).

use super::chain::{MatN, SpatialChain, VecN};
use crate::model::integrate::{Scheme, State, rk4_stages, solve_pivoted};
use crate::model::spd::SpdFactor;

/// One step of length `dt` with `scheme` under the constant joint torque `tau`. Returns `None`
/// if M (or the scheme's iteration matrix) cannot be factorised at some stage.
pub fn step<const N: usize>(
    chain: &SpatialChain<N>,
    scheme: Scheme,
    s: &State<N>,
    dt: f64,
    tau: &VecN<N>,
) -> Option<State<N>> {
    step_inner(chain, scheme, s, dt, tau, None)
}

/// [`step`] with the external generalized force `ext(q)` of the configuration `q` each stage
/// is evaluated at (e.g. `Jᵀ(q) w` of a tip wrench), as MuJoCo applies `xfrc_applied` at
/// every RK4 stage and as the planar chain's `crate::model::integrate::step` takes it.
pub fn step_with_forces<const N: usize>(
    chain: &SpatialChain<N>,
    scheme: Scheme,
    s: &State<N>,
    dt: f64,
    tau: &VecN<N>,
    ext: &dyn Fn(&VecN<N>) -> VecN<N>,
) -> Option<State<N>> {
    step_inner(chain, scheme, s, dt, tau, Some(ext))
}

fn step_inner<const N: usize>(
    chain: &SpatialChain<N>,
    scheme: Scheme,
    s: &State<N>,
    dt: f64,
    tau: &VecN<N>,
    ext: Option<&dyn Fn(&VecN<N>) -> VecN<N>>,
) -> Option<State<N>> {
    // Without forces the torque is used as given (no `+ 0`), so `step` is bit-identical to
    // what it was before forces existed.
    let total = |q: &VecN<N>| match ext {
        Some(e) => tau + e(q),
        None => *tau,
    };
    match scheme {
        Scheme::Rk4 => rk4_stages(s, dt, |q, qd| chain.forward_dynamics(q, qd, &total(q))),
        Scheme::SemiImplicitEuler | Scheme::ImplicitVelocity => {
            let d = chain.dynamics(&s.q, &s.qd);
            let rhs = total(&s.q) - d.coriolis * s.qd - d.gravity - d.damping.component_mul(&s.qd);
            let mut a: MatN<N> = d.mass_matrix + MatN::<N>::from_diagonal(&(d.damping * dt));
            let qdd = if scheme == Scheme::SemiImplicitEuler {
                SpdFactor::new(&a)?.solve(&rhs)
            } else {
                a += d.coriolis * (2.0 * dt);
                solve_pivoted(a, rhs)?
            };
            let qd = s.qd + qdd * dt;
            Some(State {
                q: s.q + qd * dt,
                qd,
            })
        }
    }
}
