//! Model mismatch on spatial arms, the 3-D counterpart of [`super::perturb`]: the same change
//! applied in memory to a loaded plant model ([`SpatialPerturbation::apply_to_model`]) or to
//! the controller's own parameters ([`SpatialPerturbation::apply_to_params`]).
//!
//! Both sides mean the same arm, so reading the perturbed model back with
//! `crate::mjcf::spatial_from_mjcf` gives the perturbed parameters (to round-off; tests/
//! spatial_perturb.rs), with one exception stated where it applies: on a link merged from
//! several bodies (a welded body), `mass_scale` and `inertia_scale` scale each body's own mass
//! and inertia, so the parallel-axis part of the merged inertia follows the masses on the model
//! side and the inertia factor on the parameter side.

use nalgebra::{Matrix3, Rotation3, SymmetricEigen, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::invalid::Invalid;
use crate::mj::Model;
use crate::mjcf::SpatialArm;
use crate::model::spatial::SpatialParams;
use crate::model::spatial::params::inertia_matrix;

fn one() -> f64 {
    1.0
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn is_zero3(v: &[f64; 3]) -> bool {
    *v == [0.0; 3]
}

/// A change of a spatial arm's physical parameters. The default changes nothing.
///
/// JSON: `{"mass_scale": 1.2, "inertia_scale": 1.2, "com_shift": [0.01, 0, -0.02],
/// "payload": 1.0, "damping": 2.0, "friction": 1.0, "armature": 0.5, "gravity_scale": 1.0}`
/// (every field optional).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpatialPerturbation {
    /// Every link's mass × this (> 0).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub mass_scale: f64,
    /// Every link's inertia tensor about its COM × this (> 0).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub inertia_scale: f64,
    /// Added to every link's COM, in the link frame (m).
    #[serde(default, skip_serializing_if = "is_zero3")]
    pub com_shift: [f64; 3],
    /// A point mass rigidly attached at the tip site (kg, >= 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub payload: f64,
    /// Viscous damping added on every joint of the arm (N m s/rad, >= 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub damping: f64,
    /// Dry friction (MuJoCo `frictionloss`) added on every joint of the arm (N m, >= 0; plant
    /// only: the analytic model has none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub friction: f64,
    /// Rotor armature added on every joint of the arm (kg m², >= 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub armature: f64,
    /// Gravity × this (finite).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub gravity_scale: f64,
}

impl Default for SpatialPerturbation {
    fn default() -> Self {
        SpatialPerturbation {
            mass_scale: 1.0,
            inertia_scale: 1.0,
            com_shift: [0.0; 3],
            payload: 0.0,
            damping: 0.0,
            friction: 0.0,
            armature: 0.0,
            gravity_scale: 1.0,
        }
    }
}

/// `m (|d|² I − d dᵀ)`: the parallel-axis term of a mass `m` at offset `d`.
fn parallel_axis(m: f64, d: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m
}

impl SpatialPerturbation {
    /// Whether it changes nothing.
    pub fn is_identity(&self) -> bool {
        *self == SpatialPerturbation::default()
    }

    /// Checks every field; the message names it.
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
                "com_shift = {:?}: expected three finite offsets (m, link frame)",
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

    /// Applies the perturbation to the controller's analytic parameters. The payload is merged
    /// into the last link as a point mass at the tip site (mass, COM and the full inertia
    /// tensor about the new COM combined exactly).
    ///
    /// # Errors
    /// A dry friction, which the analytic model cannot represent.
    pub fn apply_to_params(&self, p: &mut SpatialParams) -> Result<(), Invalid> {
        if self.friction != 0.0 {
            return Err(Invalid(format!(
                "friction = {}: the analytic model has no dry friction; perturb the plant instead",
                self.friction
            )));
        }
        p.gravity = p.gravity.map(|v| v * self.gravity_scale);
        for l in &mut p.links {
            l.mass *= self.mass_scale;
            l.inertia = l.inertia.map(|v| v * self.inertia_scale);
            for (c, s) in l.com.iter_mut().zip(self.com_shift) {
                *c += s;
            }
            l.damping += self.damping;
            l.armature += self.armature;
        }
        if self.payload > 0.0 {
            let tip = Vector3::from(p.tip.pos);
            let last = p
                .links
                .last_mut()
                .ok_or_else(|| Invalid("payload: the chain has no links".to_string()))?;
            let (m, c) = (last.mass, Vector3::from(last.com));
            let mt = m + self.payload;
            let cn = (c * m + tip * self.payload) / mt;
            let i = inertia_matrix(&last.inertia)
                + parallel_axis(m, &(c - cn))
                + parallel_axis(self.payload, &(tip - cn));
            last.mass = mt;
            last.com = cn.into();
            last.inertia = [
                i[(0, 0)],
                i[(1, 1)],
                i[(2, 2)],
                i[(0, 1)],
                i[(0, 2)],
                i[(1, 2)],
            ];
        }
        Ok(())
    }

    /// Applies the perturbation to a loaded plant model in memory; `arm` must have been read
    /// from this model. Every body of the arm (welded ones included) is scaled and its COM
    /// shifted by `com_shift` expressed in its own frame, so each link's merged COM moves by
    /// exactly the shift. The payload is merged into the tip site's body as a point mass at
    /// the site (its principal inertia and axes recomputed). Bodies off the arm are untouched.
    pub fn apply_to_model(&self, model: &mut Model, arm: &SpatialArm) {
        // No shortcut for the identity: × 1.0 and + 0.0 are exact, so a zero perturbation
        // reproduces the nominal model bit for bit.
        let g = model.gravity();
        model.set_gravity(g.map(|v| v * self.gravity_scale));
        let shift = Vector3::from(self.com_shift);
        for ab in &arm.bodies {
            let b = ab.body;
            model.body_mass_mut()[b] *= self.mass_scale;
            let i = &mut model.body_inertia_mut()[b];
            *i = i.map(|v| v * self.inertia_scale);
            let d = ab.rot_in_link.transpose() * shift;
            let c = &mut model.body_ipos_mut()[b];
            c[0] += d.x;
            c[1] += d.y;
            c[2] += d.z;
        }
        for &dof in &arm.dofs {
            model.dof_damping_mut()[dof] += self.damping;
            model.dof_frictionloss_mut()[dof] += self.friction;
            model.dof_armature_mut()[dof] += self.armature;
        }
        if self.payload > 0.0 {
            self.add_payload(model, arm);
        }
    }

    fn add_payload(&self, model: &mut Model, arm: &SpatialArm) {
        let b = model.site_bodyid()[arm.tip_site] as usize;
        let p = Vector3::from(model.site_pos()[arm.tip_site]);
        let (m, c) = (model.body_mass()[b], Vector3::from(model.body_ipos()[b]));
        let q = model.body_iquat()[b];
        let r = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
            .to_rotation_matrix()
            .into_inner();
        let mt = m + self.payload;
        let cn = (c * m + p * self.payload) / mt;
        let full =
            r * Matrix3::from_diagonal(&Vector3::from(model.body_inertia()[b])) * r.transpose()
                + parallel_axis(m, &(c - cn))
                + parallel_axis(self.payload, &(p - cn));
        // MuJoCo keeps principal moments and axes: diagonalise again, with right-handed axes.
        let eig = SymmetricEigen::new(full);
        let mut axes = eig.eigenvectors;
        if axes.determinant() < 0.0 {
            axes.column_mut(2).neg_mut();
        }
        let iq = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(axes));
        model.body_mass_mut()[b] = mt;
        model.body_ipos_mut()[b] = cn.into();
        model.body_inertia_mut()[b] = eig.eigenvalues.into();
        model.body_iquat_mut()[b] = [iq.w, iq.i, iq.j, iq.k];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_names_the_field() {
        let e = SpatialPerturbation {
            com_shift: [0.0, f64::NAN, 0.0],
            ..SpatialPerturbation::default()
        }
        .validate()
        .expect_err("NaN shift")
        .0;
        assert!(e.starts_with("com_shift = [0.0, NaN, 0.0]"), "{e}");
        let e = SpatialPerturbation {
            inertia_scale: -1.0,
            ..SpatialPerturbation::default()
        }
        .validate()
        .expect_err("negative")
        .0;
        assert!(e.starts_with("inertia_scale = -1"), "{e}");
        let json = r#"{"payload": 1.5, "com_shift": [0.01, 0, 0]}"#;
        let p: SpatialPerturbation = serde_json::from_str(json).expect("parses");
        assert_eq!(p.payload, 1.5);
        assert!(serde_json::from_str::<SpatialPerturbation>(r#"{"com_shift": [0, 0]}"#).is_err());
    }
}
