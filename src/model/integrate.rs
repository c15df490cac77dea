//! Analytic forward simulation of (7), one physics step at a time, with the joint torque held
//! constant over the step (zero-order hold, as a sampled controller applies it) and external
//! point forces re-evaluated wherever the integrator evaluates the dynamics (as MuJoCo applies
//! `xfrc_applied` at every RK4 stage).
//!
//! Three schemes, the ones MuJoCo 2.2 offers (`<option integrator>`), each written to take the
//! same arithmetic steps as MuJoCo's so that the analytic plant and MuJoCo agree to round-off:
//! - [`Scheme::Rk4`]: classic fourth-order Runge-Kutta on (q, q̇) (MuJoCo's `mj_RungeKutta`,
//!   whose damping is explicit at every stage).
//! - [`Scheme::SemiImplicitEuler`]: MuJoCo's `Euler`. q̇ is advanced first and q with the new
//!   q̇; joint damping b is implicit: (M + h·diag(b)) q̈ = τ + τe − C q̇ − g − b∘q̇, then
//!   q̇' = q̇ + h q̈, q' = q + h q̇'. (That is M (q̇' − q̇)/h = … − b∘q̇': the damping torque of
//!   the new velocity.) Checked against MuJoCo 2.2.2 numerically, not assumed (`cosim
//!   verify`'s 2 s open loop, tests/plant/plant_paths.rs): this step is 6.7e-16 rad from MuJoCo on
//!   planar3 and 1.8e-15 rad with damping 2 N m s/rad; explicit Euler (q advanced with the old
//!   q̇) is 4.4e-3 rad off, and explicit damping 1.2e-4 rad.
//! - [`Scheme::ImplicitVelocity`]: MuJoCo's `implicit`. Every velocity-dependent force is
//!   linearised: (M − h·∂f/∂q̇) q̈ = f, with f = τ + τe − C q̇ − g − b∘q̇ and ∂f/∂q̇ = −diag(b) −
//!   ∂(C q̇)/∂q̇ = −diag(b) − 2C (C in Christoffel form: C q̇ = Σ Γ_ijk q̇_j q̇_k with Γ symmetric
//!   in j, k, so its derivative is 2 Σ_k Γ_ilk q̇_k = 2 C). Then q̇' = q̇ + h q̈, q' = q + h q̇'.
//!   2.2.2's `implicit` does include the Coriolis derivative (`mjd_rne_vel`; 2.3's
//!   `implicitfast` drops it): with it this step is 1.2e-15 rad from MuJoCo over 2 s, without
//!   it 7.5e-4 rad.

use nalgebra::Vector2;

use super::chain::{MatN, PlanarChain, VecN};
use super::spd::SpdFactor;

/// Joint state of the chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State<const N: usize> {
    /// Joint angles q, rad.
    pub q: VecN<N>,
    /// Joint rates q̇, rad/s.
    pub qd: VecN<N>,
}

/// How one physics step advances (q, q̇); see the module docs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheme {
    /// Classic fourth-order Runge-Kutta (MuJoCo's `RK4`).
    Rk4,
    /// Semi-implicit Euler with implicit joint damping (MuJoCo's `Euler`).
    SemiImplicitEuler,
    /// Euler implicit in every velocity-dependent force (MuJoCo's `implicit`).
    ImplicitVelocity,
}

/// One step of length `dt` with `scheme`, under constant `tau` and the external generalized
/// force `ext(q)` of the configuration `q` each stage is evaluated at (e.g. `Jᵀ(q) f` of a tip
/// force; a constant generalized force ignores its argument). Returns `None` if M (or the
/// scheme's iteration matrix) cannot be factorised at some stage.
pub fn step<const N: usize>(
    chain: &PlanarChain<N>,
    scheme: Scheme,
    s: &State<N>,
    dt: f64,
    tau: &VecN<N>,
    ext: &dyn Fn(&VecN<N>) -> VecN<N>,
) -> Option<State<N>> {
    match scheme {
        Scheme::Rk4 => rk4(chain, s, dt, tau, ext),
        Scheme::SemiImplicitEuler | Scheme::ImplicitVelocity => {
            let d = chain.dynamics(&s.q, &s.qd);
            let rhs =
                tau + ext(&s.q) - d.coriolis * s.qd - d.gravity - d.damping.component_mul(&s.qd);
            let mut a: MatN<N> = d.mass_matrix + MatN::<N>::from_diagonal(&(d.damping * dt));
            let qdd = if scheme == Scheme::SemiImplicitEuler {
                // M + h·diag(b) stays symmetric positive definite.
                SpdFactor::new(&a)?.solve(&rhs)
            } else {
                // M + h·diag(b) + 2h·C is not symmetric: LU with partial pivoting.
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

/// Solves `a x = b` by Gaussian elimination with partial pivoting (on the stack: nalgebra's LU
/// needs type-level dimensions). `None` for a singular or non-finite system.
pub(crate) fn solve_pivoted<const N: usize>(mut a: MatN<N>, mut b: VecN<N>) -> Option<VecN<N>> {
    for k in 0..N {
        let p = (k..N).max_by(|&i, &j| a[(i, k)].abs().total_cmp(&a[(j, k)].abs()))?;
        if a[(p, k)] == 0.0 || !a[(p, k)].is_finite() {
            return None;
        }
        a.swap_rows(k, p);
        b.swap_rows(k, p);
        for i in k + 1..N {
            let m = a[(i, k)] / a[(k, k)];
            for j in k..N {
                a[(i, j)] -= m * a[(k, j)];
            }
            b[i] -= m * b[k];
        }
    }
    for k in (0..N).rev() {
        let mut v = b[k];
        for j in k + 1..N {
            v -= a[(k, j)] * b[j];
        }
        b[k] = v / a[(k, k)];
    }
    b.iter().all(|v| v.is_finite()).then_some(b)
}

fn rk4<const N: usize>(
    chain: &PlanarChain<N>,
    s: &State<N>,
    dt: f64,
    tau: &VecN<N>,
    ext: &dyn Fn(&VecN<N>) -> VecN<N>,
) -> Option<State<N>> {
    let zero = Vector2::zeros();
    rk4_stages(s, dt, |q, qd| {
        chain.forward_dynamics(q, qd, &(tau + ext(q)), &zero)
    })
}

/// One RK4 step of length `dt` under constant `tau` (which already includes `Jᵀ f` of forces on
/// points other than the tip) and constant tip force `f_tip` (the force ON the robot), applied
/// at the tip wherever each stage puts it. Returns `None` if M is not positive definite
/// (Cholesky fails) at any stage.
pub fn rk4_step<const N: usize>(
    chain: &PlanarChain<N>,
    s: &State<N>,
    dt: f64,
    tau: &VecN<N>,
    f_tip: &Vector2<f64>,
) -> Option<State<N>> {
    rk4_stages(s, dt, |q, qd| chain.forward_dynamics(q, qd, tau, f_tip))
}

/// The classical RK4 stages for q̈ = `acc(q, q̇)`; `None` as soon as a stage's `acc` is.
pub(crate) fn rk4_stages<const N: usize>(
    s: &State<N>,
    dt: f64,
    acc: impl Fn(&VecN<N>, &VecN<N>) -> Option<VecN<N>>,
) -> Option<State<N>> {
    let half = 0.5 * dt;

    let a1 = acc(&s.q, &s.qd)?;
    let v2 = s.qd + a1 * half;
    let a2 = acc(&(s.q + s.qd * half), &v2)?;
    let v3 = s.qd + a2 * half;
    let a3 = acc(&(s.q + v2 * half), &v3)?;
    let v4 = s.qd + a3 * dt;
    let a4 = acc(&(s.q + v3 * dt), &v4)?;

    let sixth = dt / 6.0;
    Some(State {
        q: s.q + (s.qd + (v2 + v3) * 2.0 + v4) * sixth,
        qd: s.qd + (a1 + (a2 + a3) * 2.0 + a4) * sixth,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::ChainParams;

    fn energy<const N: usize>(c: &PlanarChain<N>, s: &State<N>) -> f64 {
        c.kinetic_energy(&s.q, &s.qd) + c.potential_energy(&s.q)
    }

    /// Integrates 2 s at dt = 1 ms and returns the largest |E(t) − E(0)| / E(0).
    fn energy_drift<const N: usize>(c: &PlanarChain<N>, s0: State<N>) -> f64 {
        let e0 = energy(c, &s0);
        let zero = VecN::zeros();
        let mut s = s0;
        let mut worst: f64 = 0.0;
        for _ in 0..2000 {
            s = rk4_step(c, &s, 1e-3, &zero, &Vector2::zeros()).expect("M is SPD");
            worst = worst.max((energy(c, &s) - e0).abs() / e0.abs());
        }
        worst
    }

    #[test]
    fn rk4_conserves_energy_without_gravity_torque_or_damping() {
        let c =
            PlanarChain::<3>::new(&ChainParams::table1().with_gravity([0.0, 0.0])).expect("valid");
        let s0 = State {
            q: VecN::from([0.3, 1.2, -0.8]),
            qd: VecN::from([1.5, -2.0, 3.0]),
        };
        let drift = energy_drift(&c, s0);
        println!("RK4, Table I, g = 0, 2 s at dt = 1 ms: max relative energy drift {drift:.3e}");
        // Measured 3.1e-15 (round-off level: RK4's O(dt⁴) error is tiny at these rates); with C
        // dropped from the model the drift is 2.9e-2, so 1e-10 has margin both ways.
        assert!(drift < 1e-10, "relative energy drift {drift}");
    }

    #[test]
    fn rk4_conserves_energy_with_gravity() {
        let c = PlanarChain::<3>::new(&ChainParams::table1()).expect("valid");
        // E = T + V with V measured from the x axis: start high so that E(0) is well away from 0.
        let s0 = State {
            q: VecN::from([1.2, 0.3, -0.4]),
            qd: VecN::from([0.5, -0.5, 1.0]),
        };
        let drift = energy_drift(&c, s0);
        println!("RK4, Table I, g = -9.81 y, 2 s at dt = 1 ms: max relative drift {drift:.3e}");
        // Measured 2.6e-14; without C the drift is 1.5e-2. Same bound as the zero-gravity case.
        assert!(drift < 1e-10, "relative energy drift {drift}");
    }

    #[test]
    fn rk4_matches_a_held_static_pose() {
        // τ = g(q) and f = 0 hold the arm still: one step must not move it (to round-off).
        let c = PlanarChain::<3>::new(&ChainParams::table1()).expect("valid");
        let q = VecN::from([1.022148, 1.609267, -2.631415]);
        let s = State {
            q,
            qd: VecN::zeros(),
        };
        let next = rk4_step(&c, &s, 1e-3, &c.gravity_torque(&q), &Vector2::zeros()).expect("SPD");
        assert!((next.q - q).amax() < 1e-15 && next.qd.amax() < 1e-12);
    }

    #[test]
    fn generic_rk4_step_is_rk4_step_with_the_tip_force_at_every_stage() {
        let c = PlanarChain::<3>::new(&ChainParams::table1()).expect("valid");
        let s = State {
            q: VecN::from([0.4, 0.9, -1.1]),
            qd: VecN::from([0.5, -1.0, 2.0]),
        };
        let (tau, f) = (VecN::from([300.0, 50.0, -5.0]), Vector2::new(20.0, 10.0));
        let a = rk4_step(&c, &s, 1e-3, &tau, &f).expect("SPD");
        let b = step(&c, Scheme::Rk4, &s, 1e-3, &tau, &|q| {
            c.jacobian(q).transpose() * f
        })
        .expect("SPD");
        let (dq, dqd) = ((a.q - b.q).amax(), (a.qd - b.qd).amax());
        println!("rk4_step vs step(Rk4): q {dq:.1e} rad, q̇ {dqd:.1e} rad/s");
        // Same stages; only the order of the sums differs (τ + Jᵀf first), which here changes
        // nothing: measured 0 rad and 0 rad/s. The bounds allow round-off of a different sum
        // order on q̇ ≈ 1..10 (a few ulps) without hiding a missing stage (O(dt) = 1e-3).
        assert!(dq < 1e-14 && dqd < 1e-12);
    }

    #[test]
    fn the_euler_schemes_converge_at_first_order_and_hold_a_static_pose() {
        let mut p = ChainParams::table1();
        p.links[0].damping = 2.0;
        p.links[2].damping = 5.0;
        let c = PlanarChain::<3>::new(&p).expect("valid");
        let tau = VecN::from([300.0, 50.0, -5.0]);
        let s0 = State {
            q: VecN::from([0.4, 0.9, -1.1]),
            qd: VecN::from([0.5, -1.0, 2.0]),
        };
        let none = |_: &VecN<3>| VecN::<3>::zeros();
        let run = |scheme, steps: usize| {
            let dt = 0.2 / steps as f64;
            let mut s = s0;
            for _ in 0..steps {
                s = step(&c, scheme, &s, dt, &tau, &none).expect("factorises");
            }
            s
        };
        let reference = run(Scheme::Rk4, 400);
        for scheme in [Scheme::SemiImplicitEuler, Scheme::ImplicitVelocity] {
            let e1 = (run(scheme, 200).q - reference.q).amax();
            let e2 = (run(scheme, 400).q - reference.q).amax();
            let ratio = e1 / e2;
            println!("{scheme:?}: error ratio for halving dt {ratio:.2} ({e1:.2e}, {e2:.2e})");
            // First order gives 2 asymptotically; measured 2.0 for both.
            assert!((1.8..2.2).contains(&ratio), "{scheme:?}: {ratio}");
        }
        let q = VecN::from([1.022148, 1.609267, -2.631415]);
        let rest = State {
            q,
            qd: VecN::zeros(),
        };
        for scheme in [Scheme::SemiImplicitEuler, Scheme::ImplicitVelocity] {
            let next = step(&c, scheme, &rest, 1e-3, &c.gravity_torque(&q), &none).expect("ok");
            assert!(
                (next.q - q).amax() < 1e-15 && next.qd.amax() < 1e-12,
                "{scheme:?}"
            );
        }
    }

    #[test]
    fn rk4_converges_at_fourth_order() {
        // Integrate 0.2 s with a tip force and torque at dt and dt/2 against a dt/16 reference:
        // the error ratio should be ~2⁴ = 16.
        let mut p = ChainParams::table1();
        p.links[0].damping = 2.0;
        let c = PlanarChain::<3>::new(&p).expect("valid");
        let tau = VecN::from([300.0, 50.0, -5.0]);
        let f = Vector2::new(20.0, 10.0);
        let s0 = State {
            q: VecN::from([0.4, 0.9, -1.1]),
            qd: VecN::from([0.5, -1.0, 2.0]),
        };
        let run = |steps: usize| {
            let dt = 0.2 / steps as f64;
            let mut s = s0;
            for _ in 0..steps {
                s = rk4_step(&c, &s, dt, &tau, &f).expect("SPD");
            }
            s
        };
        let reference = run(320);
        let e1 = (run(20).q - reference.q).amax();
        let e2 = (run(40).q - reference.q).amax();
        let ratio = e1 / e2;
        println!("RK4 error ratio for halving dt: {ratio:.2} (e1 = {e1:.2e}, e2 = {e2:.2e})");
        // Fourth order gives 16 asymptotically; 12..20 allows for higher-order terms.
        assert!((12.0..20.0).contains(&ratio), "ratio {ratio}");
    }
}
