//! Analytic forward simulation of (7): classic fourth-order Runge-Kutta on (q, q̇), with the
//! joint torque and the tip force held constant over the step (zero-order hold, as a sampled
//! controller applies them).

use nalgebra::Vector2;

use super::chain::{PlanarChain, VecN};

/// Joint state of the chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State<const N: usize> {
    /// Joint angles q, rad.
    pub q: VecN<N>,
    /// Joint rates q̇, rad/s.
    pub qd: VecN<N>,
}

/// One RK4 step of length `dt` under constant `tau` (which already includes `Jᵀ f` of forces on
/// points other than the tip) and constant tip force `f_tip` (the force ON the robot).
/// Returns `None` if M is not positive definite (Cholesky fails) at any stage.
pub fn rk4_step<const N: usize>(
    chain: &PlanarChain<N>,
    s: &State<N>,
    dt: f64,
    tau: &VecN<N>,
    f_tip: &Vector2<f64>,
) -> Option<State<N>> {
    let acc = |q: &VecN<N>, qd: &VecN<N>| chain.forward_dynamics(q, qd, tau, f_tip);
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
