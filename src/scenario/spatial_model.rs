//! The controller's own model of a spatial arm and the pre-run report of what it does not know,
//! the spatial counterparts of `controller_model` and [`super::unknowns`] for planar chains:
//!
//! - [`spatial_controller_params`]: `"from-mjcf"` (the arm read out of the plant) or a
//!   [`SpatialParams`] JSON file, with the plant's nominal gravity and a
//!   [`SpatialPerturbation`] of the controller's model applied;
//! - [`spatial_controller_unknowns`]: every plant feature the analytic chain lacks (joint
//!   limits, stiffness, dry friction, contacts, actuator limits, ...; `mjcf::unknowns`), every
//!   body and joint off the arm, and what the controller's parameters lack against the plant's
//!   (damping, armature, gravity);
//! - [`refuse_if_strict`]: `--strict` turns that report into one error naming every item.

use std::path::Path;

use crate::mj::Model;
use crate::mjcf::{SpatialArm, Unknown, spatial_plant_features};
use crate::model::spatial::{SpatialParamError, SpatialParams};
use crate::study::spatial_perturb::SpatialPerturbation;

/// Why the controller's model of a spatial arm cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SpatialModelError {
    /// The parameter file could not be read or is invalid (the message names the file and
    /// the field; kept in the message, not as a source, so that a printed chain does not say it
    /// twice).
    #[error("controller_model: {0}")]
    Params(SpatialParamError),
    /// The controller's model has a different number of links than the plant's arm.
    #[error(
        "controller_model: {source_name} has {links} links but the arm of {model} has {joints} hinges ({names}); they must match"
    )]
    LinkCount {
        /// The controller model's file.
        source_name: String,
        /// Its links.
        links: usize,
        /// The plant model file.
        model: String,
        /// Hinges on the plant's arm.
        joints: usize,
        /// Their names.
        names: String,
    },
    /// The controller perturbation is out of range or cannot apply to an analytic model.
    #[error("controller_perturbation: {0}")]
    Perturbation(String),
    /// `--strict` and the plant has features the controller's model lacks.
    #[error(
        "strict: the plant has {} feature(s) the controller's model lacks: {}; expected none with --strict (remove them from the model, give the controller a model that has them, or run without --strict)",
        .0.len(),
        .0.iter().map(ToString::to_string).collect::<Vec<_>>().join("; ")
    )]
    Strict(Vec<Unknown>),
}

/// The controller's model: `spec` is `"from-mjcf"` (the plant's arm) or a parameter file
/// (relative to `base_dir`). The controller knows the plant's nominal gravity (as for planar
/// chains), then `perturbation` is applied.
///
/// # Errors
/// See [`SpatialModelError`].
pub fn spatial_controller_params(
    spec: &str,
    base_dir: &Path,
    plant: &SpatialArm,
    model_path: &Path,
    perturbation: &SpatialPerturbation,
) -> Result<SpatialParams, SpatialModelError> {
    let mut params = match spec {
        "from-mjcf" => plant.params.clone(),
        file => {
            let path = base_dir.join(file);
            let p = SpatialParams::from_json_file(&path).map_err(SpatialModelError::Params)?;
            if p.n() != plant.params.n() {
                return Err(SpatialModelError::LinkCount {
                    source_name: path.display().to_string(),
                    links: p.n(),
                    model: model_path.display().to_string(),
                    joints: plant.params.n(),
                    names: plant.joints.join(", "),
                });
            }
            p
        }
    };
    params.gravity = plant.params.gravity;
    perturbation
        .validate()
        .and_then(|()| perturbation.apply_to_params(&mut params))
        .map_err(|e| SpatialModelError::Perturbation(e.0))?;
    params
        .validate()
        .map_err(|e| SpatialModelError::Perturbation(e.to_string()))?;
    Ok(params)
}

/// Whether two parameter values are the same number for the report (as for planar chains:
/// relative 1e-12, the file and the MJCF written from the same decimals).
fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}

/// The pre-run report of a spatial arm `plant` (read from `model`) driven by a controller
/// whose model is `controller`; see the module docs for what it lists.
pub fn spatial_controller_unknowns(
    model: &Model,
    plant: &SpatialArm,
    controller: &SpatialParams,
) -> Vec<Unknown> {
    let mut out = spatial_plant_features(model, plant);
    for (l, (p, c)) in plant.params.links.iter().zip(&controller.links).enumerate() {
        let joint = plant.joints.get(l).cloned().unwrap_or_default();
        if !same(p.damping, c.damping) {
            out.push(Unknown {
                feature: "damping",
                item: joint.clone(),
                detail: format!(
                    "the plant's joint damping is {} N m s/rad, the controller's model has {}",
                    p.damping, c.damping
                ),
            });
        }
        if !same(p.armature, c.armature) {
            out.push(Unknown {
                feature: "armature",
                item: joint,
                detail: format!(
                    "the plant's armature is {} kg m², the controller's model has {}",
                    p.armature, c.armature
                ),
            });
        }
    }
    let (gp, gc) = (plant.params.gravity, controller.gravity);
    if !(0..3).all(|k| same(gp[k], gc[k])) {
        out.push(Unknown {
            feature: "gravity",
            item: "model".to_string(),
            detail: format!(
                "the plant's gravity is {gp:?} m/s²{}, the controller's model has {gc:?}",
                if model.enabled("gravity") {
                    ""
                } else {
                    " (<flag gravity=\"disable\"/>: MuJoCo applies none)"
                }
            ),
        });
    }
    out
}

/// With `strict`, an error listing every item of the report, if there is one.
///
/// # Errors
/// [`SpatialModelError::Strict`].
pub fn refuse_if_strict(unknowns: &[Unknown], strict: bool) -> Result<(), SpatialModelError> {
    if strict && !unknowns.is_empty() {
        return Err(SpatialModelError::Strict(unknowns.to_vec()));
    }
    Ok(())
}
