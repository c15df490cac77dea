//! 3-D perturbations of spatial arms (`study::spatial_perturb`) and the controller's model of a
//! spatial arm (`scenario::spatial_model`): each perturbation changes exactly the parameters it
//! names; the plant side (written into MuJoCo's model in memory) and the parameter side mean
//! the same arm (the perturbed model read back equals the perturbed parameters, and MuJoCo's
//! M and g of the perturbed model equal the perturbed analytic chain's); a tip payload changes
//! g by m_p g J_pᵀ and M by m_p J_pᵀ J_p; the pre-run report lists what the controller's model
//! lacks and `strict` refuses it in one message.
//!
//! Measured numbers are printed (`cargo test --release --test spatial -- perturb::
//! --nocapture`).

use cosim::mj::{Data, Model};
use cosim::mjcf::spatial_from_mjcf;
use cosim::model::spatial::{SpatialChain, SpatialLink, SpatialParams};
use cosim::scenario::spatial_model::{
    SpatialModelError, refuse_if_strict, spatial_controller_params, spatial_controller_unknowns,
};
use cosim::study::spatial_perturb::SpatialPerturbation;
use nalgebra::{SMatrix, SVector, Vector3};

use crate::common::ROOT;
use crate::{load, panda};

/// A fresh copy of a model to perturb (the wrapper has no mj_copyModel).
fn fresh(file: &str) -> Model {
    Model::from_xml(format!("{ROOT}/{file}")).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// Largest |a − b| over every number of two parameter sets, relative to max(|b|, 1).
fn params_gap(a: &SpatialParams, b: &SpatialParams) -> f64 {
    let nums = |p: &SpatialParams| -> Vec<f64> {
        let mut v: Vec<f64> = p.gravity.to_vec();
        for l in &p.links {
            v.extend(l.pos);
            v.extend(l.quat);
            v.extend(l.joint_pos);
            v.extend(l.axis);
            v.extend([l.reference, l.mass, l.armature, l.damping]);
            v.extend(l.com);
            v.extend(l.inertia);
        }
        v.extend(p.tip.pos);
        v.extend(p.tip.quat);
        v
    };
    let (x, y) = (nums(a), nums(b));
    assert_eq!(x.len(), y.len());
    x.iter()
        .zip(&y)
        .map(|(p, q)| (p - q).abs() / q.abs().max(1.0))
        .fold(0.0, f64::max)
}

/// Which fields of which links differ (bitwise) between two parameter sets.
fn changed(a: &SpatialParams, b: &SpatialParams) -> Vec<String> {
    let mut out = Vec::new();
    if a.gravity != b.gravity {
        out.push("gravity".to_string());
    }
    for (i, (x, y)) in a.links.iter().zip(&b.links).enumerate() {
        let fields: [(&str, bool); 8] = [
            ("pos", x.pos != y.pos),
            ("quat", x.quat != y.quat),
            ("axis", x.axis != y.axis),
            ("mass", x.mass != y.mass),
            ("com", x.com != y.com),
            ("inertia", x.inertia != y.inertia),
            ("armature", x.armature != y.armature),
            ("damping", x.damping != y.damping),
        ];
        for (f, d) in fields {
            if d {
                out.push(format!("links[{i}].{f}"));
            }
        }
    }
    if a.tip != b.tip {
        out.push("tip".to_string());
    }
    out
}

fn all_links(n: usize, fields: &[&str]) -> Vec<String> {
    (0..n)
        .flat_map(|i| fields.iter().map(move |f| format!("links[{i}].{f}")))
        .collect()
}

fn each_perturbation() -> Vec<(&'static str, SpatialPerturbation, Vec<String>)> {
    let d = SpatialPerturbation::default;
    vec![
        (
            "mass_scale",
            SpatialPerturbation {
                mass_scale: 1.3,
                ..d()
            },
            all_links(7, &["mass"]),
        ),
        (
            "inertia_scale",
            SpatialPerturbation {
                inertia_scale: 0.7,
                ..d()
            },
            all_links(7, &["inertia"]),
        ),
        (
            "com_shift",
            SpatialPerturbation {
                com_shift: [0.01, -0.02, 0.015],
                ..d()
            },
            all_links(7, &["com"]),
        ),
        (
            "payload",
            SpatialPerturbation {
                payload: 1.5,
                ..d()
            },
            vec![
                "links[6].mass".into(),
                "links[6].com".into(),
                "links[6].inertia".into(),
            ],
        ),
        (
            "damping",
            SpatialPerturbation {
                damping: 0.8,
                ..d()
            },
            all_links(7, &["damping"]),
        ),
        (
            "armature",
            SpatialPerturbation {
                armature: 0.05,
                ..d()
            },
            all_links(7, &["armature"]),
        ),
        (
            "gravity_scale",
            SpatialPerturbation {
                gravity_scale: 0.5,
                ..d()
            },
            vec!["gravity".into()],
        ),
    ]
}

/// Each perturbation on panda7 (no welded bodies): the parameter side changes exactly the
/// fields it names, and the model side read back gives the same parameters. Bound 1e-12
/// relative: the reader recombines the model's arrays in floating point (the payload's
/// re-diagonalised inertia goes through an eigen-decomposition and back); measured ≤ 5.6e-17,
/// and the smallest change tested (armature 0.05) is 10 orders larger.
#[test]
fn each_perturbation_changes_what_it_names_on_both_sides() {
    let (_model, arm, _) = panda();
    for (name, p, expected) in each_perturbation() {
        p.validate().expect("valid");
        let mut params = arm.params.clone();
        p.apply_to_params(&mut params).expect("applies");
        assert_eq!(changed(&params, &arm.params), expected, "{name}");
        let mut m = fresh("models/panda7.xml");
        p.apply_to_model(&mut m, &arm);
        let back = spatial_from_mjcf(&m, "panda7.xml", "flange", None).expect("still an arm");
        let gap = params_gap(&back.params, &params);
        println!("{name}: perturbed model read back vs perturbed parameters {gap:.1e}");
        assert!(gap <= 1e-12, "{name}: {gap}");
    }
    // The identity changes nothing, bit for bit, on both sides.
    let id = SpatialPerturbation::default();
    assert!(id.is_identity());
    let mut params = arm.params.clone();
    id.apply_to_params(&mut params).expect("applies");
    assert_eq!(params, arm.params);
    let mut m = fresh("models/panda7.xml");
    id.apply_to_model(&mut m, &arm);
    let back = spatial_from_mjcf(&m, "panda7.xml", "flange", None).expect("arm");
    assert_eq!(back.params, arm.params);
}

/// spatial3's last link is merged from two bodies (the welded `wrist_mass`): a COM shift moves
/// the merged COM by exactly the shift (every body shifted in its own frame), and the payload
/// merges as a point mass at the tip on both sides. Same bound and reason as above.
#[test]
fn com_shift_and_payload_agree_on_a_link_merged_from_welded_bodies() {
    let (_model, arm) = load("models/spatial3.xml", "tip");
    let welded = arm.bodies.iter().filter(|b| b.link == 2).count();
    assert_eq!(welded, 2, "link 3 of spatial3 is merged from two bodies");
    for p in [
        SpatialPerturbation {
            com_shift: [0.02, 0.01, -0.03],
            ..SpatialPerturbation::default()
        },
        SpatialPerturbation {
            payload: 0.7,
            ..SpatialPerturbation::default()
        },
    ] {
        let mut params = arm.params.clone();
        p.apply_to_params(&mut params).expect("applies");
        let mut m = fresh("models/spatial3.xml");
        p.apply_to_model(&mut m, &arm);
        let back = spatial_from_mjcf(&m, "spatial3.xml", "tip", None).expect("arm");
        let gap = params_gap(&back.params, &params);
        println!("spatial3 {p:?}: read back vs parameters {gap:.1e}");
        assert!(gap <= 1e-12, "{gap}");
    }
}

/// A tip payload m_p on panda7: the analytic g changes by −m_p J_pᵀ g_vec (J_p the tip site's
/// linear Jacobian) and M by m_p J_pᵀ J_p, exactly as a point mass at the site; MuJoCo's M and
/// qfrc_bias (q̇ = 0) of the perturbed model equal the perturbed chain's. Bounds 1e-12
/// relative (round-off of two summation orders; measured ≤ 1.1e-15); the payload's own effect
/// is ~m_p g |J| ≈ 10 N m, 13 orders above.
#[test]
fn a_tip_payload_changes_g_by_m_g_jt_and_m_by_m_jt_j() {
    let (_model, arm, _) = panda();
    let mp = 1.5;
    let p = SpatialPerturbation {
        payload: mp,
        ..SpatialPerturbation::default()
    };
    let mut params = arm.params.clone();
    p.apply_to_params(&mut params).expect("applies");
    let nominal = SpatialChain::<7>::new(&arm.params).expect("valid");
    let loaded = SpatialChain::<7>::new(&params).expect("valid");
    let mut m = fresh("models/panda7.xml");
    p.apply_to_model(&mut m, &arm);
    let mut d = Data::new(&m).expect("data");
    let g_vec = Vector3::from(arm.params.gravity);
    let nv = m.nv();
    let mut mm = vec![0.0; nv * nv];
    let (mut worst_g, mut worst_m, mut worst_mj) = (0.0f64, 0.0f64, 0.0f64);
    for q in [
        [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
        [0.5, 0.3, -0.4, -1.2, 0.8, 2.0, -0.6],
        [-1.0, 1.1, 0.7, -2.5, -1.5, 0.5, 1.9],
    ] {
        let q = SVector::<f64, 7>::from(q);
        let jp: SMatrix<f64, 3, 7> = nominal.tip_jacobian(&q).fixed_rows::<3>(0).into_owned();
        let dg = loaded.gravity_torque(&q) - nominal.gravity_torque(&q);
        let want_dg = -(jp.transpose() * g_vec) * mp;
        worst_g = worst_g.max((dg - want_dg).amax() / want_dg.amax().max(1.0));
        let dm = loaded.mass_matrix(&q) - nominal.mass_matrix(&q);
        let want_dm = jp.transpose() * jp * mp;
        worst_m = worst_m.max((dm - want_dm).amax() / want_dm.amax().max(1.0));
        d.reset();
        for l in 0..7 {
            d.qpos_mut()[arm.qpos[l]] = q[l];
        }
        d.forward().expect("forward");
        let bias = SVector::<f64, 7>::from_fn(|l, _| d.qfrc_bias()[arm.dofs[l]]);
        let g = loaded.gravity_torque(&q);
        d.mass_matrix_into(&mut mm).expect("M");
        let m_mj = SMatrix::<f64, 7, 7>::from_fn(|r, c| mm[arm.dofs[r] * nv + arm.dofs[c]]);
        let m_an = loaded.mass_matrix(&q);
        worst_mj = worst_mj
            .max((bias - g).amax() / g.amax().max(1.0))
            .max((m_mj - m_an).amax() / m_an.amax().max(1.0));
    }
    println!(
        "payload {mp} kg: Δg vs m g Jᵀ {worst_g:.1e}, ΔM vs m JᵀJ {worst_m:.1e}, MuJoCo vs perturbed chain {worst_mj:.1e}"
    );
    assert!(worst_g <= 1e-12 && worst_m <= 1e-12 && worst_mj <= 1e-12);
}

#[test]
fn friction_is_plant_only_and_reported_and_strict_refuses_it() {
    let (_model, arm) = load("models/spatial3.xml", "tip");
    let p = SpatialPerturbation {
        friction: 0.5,
        ..SpatialPerturbation::default()
    };
    let mut params = arm.params.clone();
    let e = p
        .apply_to_params(&mut params)
        .expect_err("no dry friction")
        .0;
    assert!(
        e.contains("friction = 0.5") && e.contains("no dry friction"),
        "{e}"
    );
    let mut m = fresh("models/spatial3.xml");
    p.apply_to_model(&mut m, &arm);
    let arm_f = spatial_from_mjcf(&m, "spatial3.xml", "tip", None).expect("arm");
    let unknowns = spatial_controller_unknowns(&m, &arm_f, &arm_f.params);
    let friction: Vec<_> = unknowns
        .iter()
        .filter(|u| u.feature == "dry friction")
        .map(|u| u.item.as_str())
        .collect();
    assert_eq!(friction, ["yaw", "shoulder", "elbow"], "{unknowns:?}");
    let e = refuse_if_strict(&unknowns, true).expect_err("strict");
    let msg = e.to_string();
    assert!(
        msg.starts_with("strict: the plant has") && msg.contains("dry friction (elbow)"),
        "{msg}"
    );
    refuse_if_strict(&unknowns, false).expect("not strict");
}

/// The controller's model from a parameter file: it may differ from the plant (here: damping
/// the plant has and the file lacks, which the report names per joint), a file with a wrong
/// number of links is refused naming both files and the hinges, and `from-mjcf` is the arm.
#[test]
fn the_controller_model_comes_from_the_mjcf_or_a_parameter_file() {
    let (model, arm) = load("models/spatial3.xml", "tip");
    let dir = std::env::temp_dir().join(format!("cosim-spatial-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let none = SpatialPerturbation::default();
    let from = spatial_controller_params("from-mjcf", &dir, &arm, "spatial3.xml".as_ref(), &none)
        .expect("from-mjcf");
    assert_eq!(from, arm.params);
    assert!(
        spatial_controller_unknowns(&model, &arm, &from)
            .iter()
            .all(|u| u.feature != "damping" && u.feature != "armature")
    );
    let mut undamped = arm.params.clone();
    undamped.links.iter_mut().for_each(|l| l.damping = 0.0);
    std::fs::write(
        dir.join("undamped.json"),
        serde_json::to_string(&undamped).expect("json"),
    )
    .expect("write");
    let c = spatial_controller_params("undamped.json", &dir, &arm, "spatial3.xml".as_ref(), &none)
        .expect("file");
    assert_eq!(c, undamped);
    let damping: Vec<_> = spatial_controller_unknowns(&model, &arm, &c)
        .into_iter()
        .filter(|u| u.feature == "damping")
        .map(|u| u.item)
        .collect();
    assert_eq!(damping, ["yaw", "shoulder", "elbow"]);
    let mut short = undamped.clone();
    let _: SpatialLink = short.links.pop().expect("a link");
    std::fs::write(
        dir.join("short.json"),
        serde_json::to_string(&short).expect("json"),
    )
    .expect("write");
    let e = spatial_controller_params("short.json", &dir, &arm, "spatial3.xml".as_ref(), &none)
        .expect_err("2 links for 3 hinges");
    assert!(matches!(
        e,
        SpatialModelError::LinkCount {
            links: 2,
            joints: 3,
            ..
        }
    ));
    let msg = e.to_string();
    assert!(
        msg.contains("short.json has 2 links") && msg.contains("yaw, shoulder, elbow"),
        "{msg}"
    );
    let e = spatial_controller_params("missing.json", &dir, &arm, "spatial3.xml".as_ref(), &none)
        .expect_err("no file");
    assert!(
        e.to_string().starts_with("controller_model: cannot read"),
        "{e}"
    );
    // A controller perturbation applies to the file's parameters.
    let heavier = SpatialPerturbation {
        mass_scale: 2.0,
        ..SpatialPerturbation::default()
    };
    let c = spatial_controller_params("from-mjcf", &dir, &arm, "spatial3.xml".as_ref(), &heavier)
        .expect("perturbed");
    assert_eq!(c.links[1].mass, 2.0 * arm.params.links[1].mass);
    let _ = std::fs::remove_dir_all(&dir);
}
