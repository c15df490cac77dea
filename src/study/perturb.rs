//! Model mismatch without editing XML: plant parameters changed in memory after loading, and the
//! same perturbations applied to the controller's own model, so "the plant changed" and "the
//! model is wrong" are each one scenario field (`plant_perturbation`, `controller_perturbation`).

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::invalid::Invalid;
use crate::mj::Model;
use crate::mjcf::{MjcfChain, tip_marker_body};
use crate::model::ChainParams;

fn one() -> f64 {
    1.0
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn is_zero2(v: &[f64; 2]) -> bool {
    *v == [0.0, 0.0]
}

/// A change of the arm's physical parameters. The default changes nothing.
///
/// JSON: `{"mass_scale": 1.2, "inertia_scale": 1.2, "com_shift": [0.05, 0.02], "payload": 1.0,
/// "damping": 2.0, "friction": 1.0, "armature": 0.5, "gravity_scale": 1.0}` (every field
/// optional).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Perturbation {
    /// Every link's mass × this (> 0).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub mass_scale: f64,
    /// Every link's rotational inertia × this (> 0).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub inertia_scale: f64,
    /// Added to every link's COM, in the link frame (m).
    #[serde(default, skip_serializing_if = "is_zero2")]
    pub com_shift: [f64; 2],
    /// A point mass rigidly attached at the tip (kg, >= 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub payload: f64,
    /// Viscous damping added on every joint (N m s/rad, >= 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub damping: f64,
    /// Dry friction (MuJoCo `frictionloss`) added on every joint (N m, >= 0; plant only: the
    /// analytic model has none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub friction: f64,
    /// Rotor armature added on every joint (kg m², >= 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub armature: f64,
    /// Gravity × this (finite).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub gravity_scale: f64,
}

impl Default for Perturbation {
    fn default() -> Self {
        Perturbation {
            mass_scale: 1.0,
            inertia_scale: 1.0,
            com_shift: [0.0, 0.0],
            payload: 0.0,
            damping: 0.0,
            friction: 0.0,
            armature: 0.0,
            gravity_scale: 1.0,
        }
    }
}

impl Perturbation {
    /// Whether it changes nothing.
    pub fn is_identity(&self) -> bool {
        *self == Perturbation::default()
    }

    /// Checks every field; the message names it (relative to the perturbation).
    ///
    /// # Errors
    /// The first field out of range.
    pub fn validate(&self) -> Result<(), Invalid> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Invalid(format!(
                    "{name} = {v}: expected a finite factor > 0"
                )))
            }
        };
        let nonneg = |name: &str, v: f64, unit: &str| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(Invalid(format!(
                    "{name} = {v}: expected a finite value >= 0 {unit}"
                )))
            }
        };
        positive("mass_scale", self.mass_scale)?;
        positive("inertia_scale", self.inertia_scale)?;
        if !self.com_shift.iter().all(|v| v.is_finite()) {
            return Err(Invalid(format!(
                "com_shift = {:?}: expected two finite offsets (m)",
                self.com_shift
            )));
        }
        nonneg("payload", self.payload, "kg")?;
        nonneg("damping", self.damping, "N m s/rad")?;
        nonneg("friction", self.friction, "N m")?;
        nonneg("armature", self.armature, "kg m²")?;
        if !self.gravity_scale.is_finite() {
            return Err(Invalid(format!(
                "gravity_scale = {}: expected a finite factor",
                self.gravity_scale
            )));
        }
        Ok(())
    }

    /// Applies the perturbation to a loaded plant model in memory. The chain must have been read
    /// from this model. A payload goes onto the tip marker body when the model has one (planar3's
    /// `ee`, whose COM is the tip: an exact point mass), otherwise it is folded into the last
    /// link's body (mass, COM and inertia combined).
    pub fn apply_to_model(&self, model: &mut Model, chain: &MjcfChain) {
        // No shortcut for the identity: × 1.0 and + 0.0 are exact in IEEE arithmetic, so a zero
        // perturbation goes through this code and still reproduces the nominal run bit for bit.
        let g = model.gravity();
        model.set_gravity(g.map(|v| v * self.gravity_scale));
        for &b in &chain.link_bodies {
            model.body_mass_mut()[b] *= self.mass_scale;
            let i = &mut model.body_inertia_mut()[b];
            *i = i.map(|v| v * self.inertia_scale);
            // The shift is in the chain's plane (every frame of the chain shares its basis).
            let d = chain
                .plane
                .to_world(nalgebra::Vector2::from(self.com_shift));
            let c = &mut model.body_ipos_mut()[b];
            c[0] += d[0];
            c[1] += d[1];
            c[2] += d[2];
        }
        for &dof in &chain.dofs {
            model.dof_damping_mut()[dof] += self.damping;
            model.dof_frictionloss_mut()[dof] += self.friction;
            model.dof_armature_mut()[dof] += self.armature;
        }
        if self.payload > 0.0 {
            match tip_marker_body(model, chain) {
                Some(b) => model.body_mass_mut()[b] += self.payload,
                None => {
                    let n = chain.params.n();
                    let b = chain.link_bodies[n - 1];
                    let tip = chain.params.links[n - 1].next;
                    let (m, ipos) = (model.body_mass()[b], model.body_ipos()[b]);
                    // The last link body's frame differs from the link frame by the joint
                    // anchor only; the tip in the body frame is tip + anchor.
                    let anchor = chain_anchor(model, chain, n - 1);
                    let p = [tip[0] + anchor[0], tip[1] + anchor[1]];
                    let mt = m + self.payload;
                    let c = [
                        (m * ipos[0] + self.payload * p[0]) / mt,
                        (m * ipos[1] + self.payload * p[1]) / mt,
                        ipos[2],
                    ];
                    let d2 = (p[0] - ipos[0]).powi(2) + (p[1] - ipos[1]).powi(2);
                    // Parallel axis about the new COM; the same on all three principal moments
                    // keeps A + B >= C, and only Izz acts on a planar arm.
                    let extra = m * self.payload / mt * d2;
                    model.body_mass_mut()[b] = mt;
                    model.body_ipos_mut()[b] = c;
                    let i = &mut model.body_inertia_mut()[b];
                    *i = i.map(|v| v + extra);
                }
            }
        }
    }

    /// Applies the perturbation to the controller's analytic parameters.
    ///
    /// # Errors
    /// A dry friction, which the analytic model cannot represent.
    pub fn apply_to_params(&self, p: &mut ChainParams) -> Result<(), Invalid> {
        if self.friction != 0.0 {
            return Err(Invalid(format!(
                "friction = {}: the analytic model has no dry friction; perturb the plant instead",
                self.friction
            )));
        }
        p.gravity = p.gravity.map(|v| v * self.gravity_scale);
        for l in &mut p.links {
            l.mass *= self.mass_scale;
            l.inertia *= self.inertia_scale;
            l.com[0] += self.com_shift[0];
            l.com[1] += self.com_shift[1];
            l.damping += self.damping;
            l.armature += self.armature;
        }
        if self.payload > 0.0 {
            let last = p
                .links
                .last_mut()
                .ok_or_else(|| Invalid("payload: the chain has no links".to_string()))?;
            let (m, c, tip) = (last.mass, Vector2::from(last.com), Vector2::from(last.next));
            let mt = m + self.payload;
            let cn = (c * m + tip * self.payload) / mt;
            last.inertia += m * (c - cn).norm_squared() + self.payload * (tip - cn).norm_squared();
            last.mass = mt;
            last.com = [cn.x, cn.y];
        }
        Ok(())
    }
}

/// Joint anchor of link `l` in its body frame.
fn chain_anchor(model: &Model, chain: &MjcfChain, l: usize) -> [f64; 2] {
    let a = model.jnt_pos()[chain.joint_ids[l]];
    [a[0], a[1]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn payload_on_params_is_an_exact_point_mass_at_the_tip() {
        let mut p = ChainParams::table1();
        let q = Perturbation {
            payload: 1.0,
            ..Perturbation::default()
        };
        q.apply_to_params(&mut p).unwrap();
        let l = &p.links[2];
        assert_eq!(l.mass, 3.0);
        assert!((l.com[0] - (2.0 * 0.35 + 0.7) / 3.0).abs() < 1e-15);
        // Izz about the new COM: 50 + 2·(0.35−c)² + 1·(0.7−c)².
        let c = l.com[0];
        assert!((l.inertia - (50.0 + 2.0 * (0.35 - c).powi(2) + (0.7 - c).powi(2))).abs() < 1e-12);
    }

    #[test]
    fn friction_on_the_controller_model_is_refused() {
        let mut p = ChainParams::table1();
        let e = Perturbation {
            friction: 1.0,
            ..Perturbation::default()
        }
        .apply_to_params(&mut p)
        .unwrap_err()
        .0;
        assert!(
            e.contains("friction") && e.contains("no dry friction"),
            "{e}"
        );
    }

    #[test]
    fn validation_names_the_field() {
        let e = Perturbation {
            mass_scale: 0.0,
            ..Perturbation::default()
        }
        .validate()
        .unwrap_err()
        .0;
        assert!(e.starts_with("mass_scale = 0"), "{e}");
        let e = Perturbation {
            payload: -1.0,
            ..Perturbation::default()
        }
        .validate()
        .unwrap_err()
        .0;
        assert!(e.starts_with("payload = -1"), "{e}");
    }
}
