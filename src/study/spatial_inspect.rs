//! `inspect` for spatial arms: every quantity the controller's model gives at one state
//! (M, C, C q̇, g, C q̇ + g, the tip site's pose, its 6 × N Jacobian, its classical J̇ q̇ and
//! Jᵀ w of a tip wrench), from the analytic [`SpatialChain`] read out of the MJCF and, where
//! MuJoCo 2.2.2 computes the quantity, from MuJoCo beside it. MuJoCo has no Coriolis matrix:
//! C is printed from the analytic side only (`cosim verify --spatial` checks it through
//! `Ṁ − 2C` skew and C q̇).
//!
//! The analytic side is the controller's model: the arm read from the MJCF (`from-mjcf`, the
//! default) or a parameter file, so the table shows what a controller with that model
//! believes beside what MuJoCo simulates; the report lists what that model does not know
//! (`crate::scenario::spatial_model`), and `strict` refuses to go on if there is anything.

use std::path::Path;

use nalgebra::{SMatrix, SVector, Vector3, Vector6};
use serde::Serialize;

use super::spatial_verify::{SpatialVerifyError, SpatialVerifyOptions};
use crate::mj::{Data, Model, ObjKind};
use crate::mjcf::{SpatialArm, SpatialMjcfError};
use crate::model::spatial::SpatialChain;

/// One quantity of a spatial `inspect`.
#[derive(Debug, Clone, Serialize)]
pub struct SpatialInspectRow {
    /// Quantity and unit; matrices are row-major.
    pub quantity: String,
    /// MuJoCo's value, where MuJoCo computes the quantity.
    pub mujoco: Option<Vec<f64>>,
    /// The analytic model's value.
    pub analytic: Vec<f64>,
    /// Largest |MuJoCo − analytic|, where both exist.
    pub max_abs_diff: Option<f64>,
}

/// The result of a spatial `inspect`.
#[derive(Debug, Clone, Serialize)]
pub struct SpatialInspectReport {
    /// Model file.
    pub model: String,
    /// The arm's hinges, base to tip.
    pub joints: Vec<String>,
    /// The tip site.
    pub tip_site: String,
    /// Joint angles (rad).
    pub q: Vec<f64>,
    /// Joint velocities (rad/s).
    pub qd: Vec<f64>,
    /// Tip wrench of the Jᵀ w row: force (N) then moment (N m), world frame.
    pub wrench: [f64; 6],
    /// The controller's model on the analytic side: `from-mjcf` or the parameter file.
    pub controller_model: String,
    /// What the controller's model does not know about the plant.
    pub unknowns: Vec<crate::mjcf::Unknown>,
    /// Side-by-side values.
    pub rows: Vec<SpatialInspectRow>,
}

/// The analytic side of a spatial `inspect`.
#[derive(Debug, Clone, Default)]
pub struct ControllerSide {
    /// `from-mjcf` (`None` too) or a parameter file.
    pub model: Option<String>,
    /// The controller's model perturbed.
    pub perturbation: crate::study::spatial_perturb::SpatialPerturbation,
    /// Refuse a plant with features the controller's model lacks.
    pub strict: bool,
}

/// Every quantity at the state (q, q̇) of the arm of `path` (from `opts.base_body` to
/// `opts.tip_site`), and Jᵀ w of the tip wrench `wrench` (`[f; m]`, world frame); the
/// analytic side is `controller`'s model.
///
/// # Errors
/// As [`super::spatial_verify::verify_spatial`], plus [`SpatialVerifyError::StateLength`] when
/// `q` or `qd` does not have one value per hinge and [`SpatialVerifyError::NotFinite`] when a
/// value or a quantity is not finite, [`SpatialVerifyError::ControllerModel`] for a controller
/// model that cannot be used or, with `strict`, a plant it does not fully know.
pub fn inspect_spatial(
    path: &Path,
    opts: &SpatialVerifyOptions,
    controller: &ControllerSide,
    q: &[f64],
    qd: &[f64],
    wrench: [f64; 6],
) -> Result<SpatialInspectReport, SpatialVerifyError> {
    let model = Model::from_xml(path)?;
    let shown = path.display().to_string();
    let arm =
        crate::mjcf::spatial_from_mjcf(&model, &shown, &opts.tip_site, opts.base_body.as_deref())?;
    let n = arm.params.n();
    for (field, v) in [("--q", q), ("--qd", qd)] {
        if v.len() != n {
            return Err(SpatialVerifyError::StateLength {
                field,
                model: shown,
                expected: n,
                joints: arm.joints.join(", "),
                got: v.len(),
            });
        }
        if let Some(&x) = v.iter().find(|x| !x.is_finite()) {
            return Err(SpatialVerifyError::NotFinite {
                what: format!("{field} value {x}"),
            });
        }
    }
    let spec = controller.model.as_deref().unwrap_or("from-mjcf");
    // A parameter file is relative to the working directory, as every command-line path.
    let params = crate::scenario::spatial_model::spatial_controller_params(
        spec,
        Path::new(""),
        &arm,
        path,
        &controller.perturbation,
    )?;
    let unknowns =
        crate::scenario::spatial_model::spatial_controller_unknowns(&model, &arm, &params);
    crate::scenario::spatial_model::refuse_if_strict(&unknowns, controller.strict)?;
    let rows = crate::with_spatial_size!(n, N => rows::<N>(&model, &arm, &params, &shown, q, qd, &wrench),
        _ => Err(SpatialVerifyError::Size { model: shown.clone(), n }))?;
    // Huge angles or speeds overflow a quantity: a NaN row beside "max |Δ| = 0" would read as
    // agreement.
    if let Some(r) = rows.iter().find(|r| {
        r.analytic
            .iter()
            .chain(r.mujoco.iter().flatten())
            .any(|x| !x.is_finite())
    }) {
        return Err(SpatialVerifyError::NotFinite {
            what: format!(
                "{} at q = {q:?} rad, q̇ = {qd:?} rad/s (too large for double precision; expected a physical state)",
                r.quantity
            ),
        });
    }
    Ok(SpatialInspectReport {
        model: shown,
        joints: arm.joints.clone(),
        tip_site: opts.tip_site.clone(),
        q: q.to_vec(),
        qd: qd.to_vec(),
        wrench,
        controller_model: spec.to_string(),
        unknowns,
        rows,
    })
}

fn row(quantity: &str, mujoco: Option<&[f64]>, analytic: &[f64]) -> SpatialInspectRow {
    let max_abs_diff = mujoco.map(|m| {
        m.iter()
            .zip(analytic)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    });
    SpatialInspectRow {
        quantity: quantity.to_string(),
        mujoco: mujoco.map(<[f64]>::to_vec),
        analytic: analytic.to_vec(),
        max_abs_diff,
    }
}

/// Row-major entries of a matrix (nalgebra stores columns).
fn row_major<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

fn rows<const N: usize>(
    model: &Model,
    arm: &SpatialArm,
    params: &crate::model::spatial::SpatialParams,
    shown: &str,
    q: &[f64],
    qd: &[f64],
    wrench: &[f64; 6],
) -> Result<Vec<SpatialInspectRow>, SpatialVerifyError> {
    let chain = SpatialChain::<N>::new(params).map_err(|e| SpatialMjcfError::Params {
        source_name: shown.to_owned(),
        message: e.to_string(),
    })?;
    let (qv, qdv) = (
        SVector::<f64, N>::from_column_slice(q),
        SVector::<f64, N>::from_column_slice(qd),
    );
    let dy = chain.dynamics(&qv, &qdv);
    let nv = model.nv();
    let mut d = Data::new(model)?;
    let dofv = |v: &[f64]| SVector::<f64, N>::from_fn(|l, _| v[arm.dofs[l]]);
    let set = |d: &mut Data<'_>, qd: &[f64]| {
        for l in 0..N {
            d.qpos_mut()[arm.qpos[l]] = q[l];
            d.qvel_mut()[arm.dofs[l]] = qd[l];
        }
    };
    set(&mut d, &[0.0; N]);
    d.forward()?;
    let g_mj = dofv(d.qfrc_bias());
    set(&mut d, qd);
    d.forward()?;
    let bias_mj = dofv(d.qfrc_bias());
    let mut mm = vec![0.0; nv * nv];
    d.mass_matrix_into(&mut mm)?;
    let m_mj = SMatrix::<f64, N, N>::from_fn(|r, c| mm[arm.dofs[r] * nv + arm.dofs[c]]);
    let site = arm.tip_site;
    let x_mj = d.site_xpos()[site];
    let r_mj = d.site_xmat()[site];
    let (mut jp, mut jr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
    d.jac_site_full_into(site, &mut jp, &mut jr)?;
    let j_mj = SMatrix::<f64, 6, N>::from_fn(|r, c| {
        let dof = arm.dofs[c];
        if r < 3 {
            jp[r * nv + dof]
        } else {
            jr[(r - 3) * nv + dof]
        }
    });
    // Classical J̇ q̇: the site's acceleration at q̈ = 0; MuJoCo's cacc carries −gravity.
    d.qacc_mut().iter_mut().for_each(|v| *v = 0.0);
    d.rne_post_constraint()?;
    let a = d.object_acceleration(ObjKind::Site, site, false)?;
    let g3 = model.applied_gravity();
    let jdqd_mj = [a[3] + g3[0], a[4] + g3[1], a[5] + g3[2], a[0], a[1], a[2]];
    // Jᵀ w: MuJoCo's mj_applyFT at the site's position on its body.
    d.qfrc_applied_mut().iter_mut().for_each(|v| *v = 0.0);
    let body = model.site_bodyid()[site] as usize;
    d.apply_ft(
        body,
        x_mj,
        [wrench[0], wrench[1], wrench[2]],
        [wrench[3], wrench[4], wrench[5]],
    )?;
    let jtw_mj = dofv(d.qfrc_applied());
    let w = Vector6::from_column_slice(wrench);
    let cqd = dy.coriolis * qdv;
    let pos: Vector3<f64> = dy.tip.position;
    Ok(vec![
        row(
            "M(q) (kg m², row-major, armature included)",
            Some(&row_major(&m_mj)),
            &row_major(&dy.mass_matrix),
        ),
        row(
            "C(q,q̇) (N m s, row-major; Christoffel-consistent; MuJoCo computes no C)",
            None,
            &row_major(&dy.coriolis),
        ),
        row(
            "C(q,q̇) q̇ (N m)",
            Some((bias_mj - g_mj).as_slice()),
            cqd.as_slice(),
        ),
        row("g(q) (N m)", Some(g_mj.as_slice()), dy.gravity.as_slice()),
        row(
            "C(q,q̇) q̇ + g(q) (N m, MuJoCo's qfrc_bias)",
            Some(bias_mj.as_slice()),
            (cqd + dy.gravity).as_slice(),
        ),
        row("tip site position (m, world)", Some(&x_mj), pos.as_slice()),
        row(
            "tip site rotation (row-major, site axes in world columns)",
            Some(&r_mj),
            &row_major(&dy.tip.rotation),
        ),
        row(
            "tip Jacobian 6×N (row-major: linear m/rad rows, then angular)",
            Some(&row_major(&j_mj)),
            &row_major(&dy.jacobian),
        ),
        row(
            "classical J̇ q̇ of the tip (m/s², then rad/s²)",
            Some(&jdqd_mj),
            dy.jacobian_dot_qd.as_slice(),
        ),
        row(
            "Jᵀ w of the tip wrench (N m)",
            Some(jtw_mj.as_slice()),
            (dy.jacobian.transpose() * w).as_slice(),
        ),
    ])
}
