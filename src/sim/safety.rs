//! Safety checks: what stops a run, with the reason in words. A non-finite joint state, and an
//! ideal impedance trajectory that leaves the arm's workspace (which also explains a controller
//! error when the target itself is out of reach). Engine warnings and instabilities come from
//! the plant ([`super::plant::PlantError`]).

use nalgebra::{Matrix2, Vector2};

use crate::model::{ChainParams, VecN};

/// The annulus the tip can reach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    /// Base position (joint 1's axis), m.
    pub base: Vector2<f64>,
    /// Outer radius (sum of link lengths), m.
    pub reach: f64,
    /// Inner radius (0 unless the longest link exceeds the others together), m.
    pub inner: f64,
}

impl Workspace {
    /// The workspace of a chain.
    pub fn of(params: &ChainParams) -> Self {
        let lengths = params.links.iter().map(|l| Vector2::from(l.next).norm());
        let reach: f64 = lengths.clone().sum();
        let longest = lengths.fold(0.0, f64::max);
        Workspace {
            base: Vector2::from(params.base),
            reach,
            inner: (2.0 * longest - reach).max(0.0),
        }
    }

    /// An error message when the ideal trajectory x_imp is outside the workspace.
    pub fn check_ideal(&self, x_imp: &Vector2<f64>) -> Option<String> {
        let (reach, inner) = (self.reach, self.inner);
        let rimp = (x_imp - self.base).norm();
        (rimp > reach || rimp < inner).then(|| {
            format!(
                "the ideal impedance trajectory left the workspace: x_imp = [{:.3}, {:.3}] m is {rimp:.3} m from the base, the arm reaches [{inner:.3}, {reach:.3}] m (the target x0 + Gd⁻¹ f is beyond reach)",
                x_imp.x, x_imp.y
            )
        })
    }

    /// Why a controller failed, in words: a target beyond reach drags the arm to its workspace
    /// boundary, where the controller meets a singularity first, so name that cause and keep the
    /// controller's message as the detail.
    pub fn explain_controller_error(
        &self,
        error: &dyn std::fmt::Display,
        x0: &Vector2<f64>,
        gd_inv: &Matrix2<f64>,
        f: &Vector2<f64>,
        x_imp: &Vector2<f64>,
    ) -> String {
        let eq = x0 + gd_inv * f;
        let req = (eq - self.base).norm();
        if req > self.reach {
            format!(
                "the impedance target left the workspace: its equilibrium x0 + Gd⁻¹ f = [{}, {}] m is {} m from the base, beyond the arm's reach of {reach:.3} m; the ideal trajectory x_imp was {rimp:.3} m from the base when the controller stopped: {error}",
                metres(eq.x),
                metres(eq.y),
                metres(req),
                reach = self.reach,
                rimp = (x_imp - self.base).norm()
            )
        } else {
            format!("controller: {error}")
        }
    }
}

/// Whether a joint state is finite.
#[inline]
pub fn finite_state<const N: usize>(q: &VecN<N>, qd: &VecN<N>) -> bool {
    q.iter().all(|v| v.is_finite()) && qd.iter().all(|v| v.is_finite())
}

/// A length for a message: fixed-point normally, scientific when absurdly large (a 1e307 N
/// force would otherwise print 300 digits).
fn metres(v: f64) -> String {
    if v.abs() < 1e6 {
        format!("{v:.3}")
    } else {
        format!("{v:.3e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table1_reaches_3_6_m_and_an_out_of_reach_target_is_named() {
        let w = Workspace::of(&ChainParams::table1());
        assert!((w.reach - 3.6).abs() < 1e-12 && w.inner == 0.0, "{w:?}");
        assert!(w.check_ideal(&Vector2::new(0.4, 2.0)).is_none());
        let m = w.check_ideal(&Vector2::new(4.0, 0.0)).unwrap();
        assert!(m.contains("4.000 m from the base"), "{m}");
        let why = w.explain_controller_error(
            &"singular",
            &Vector2::new(0.4, 2.0),
            &(Matrix2::identity() * 10.0),
            &Vector2::new(20.0, 10.0),
            &Vector2::new(1.0, 2.0),
        );
        assert!(why.starts_with("the impedance target left the workspace: its equilibrium x0 + Gd⁻¹ f = [200.400, 102.000] m"), "{why}");
        assert!(why.ends_with(": singular"), "{why}");
    }
}
