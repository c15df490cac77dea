//! What a plant MJCF simulates that the analytic planar chain cannot represent, read from the
//! compiled model: joint limits, stiffness and dry friction, equality constraints (welds,
//! joint couplings), tendons, a fluid medium, possible contacts and the actuators' own limits.
//! The pre-run report of a run adds what depends on the controller's model (damping, armature,
//! gravity it lacks) in [`crate::scenario`]; `verify` lists these as they are.

use crate::mj::{Model, ObjKind};

use super::MjcfChain;

/// One plant feature the controller's model does not have.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Unknown {
    /// What kind of feature: `joint limits`, `joint stiffness`, `dry friction`, `equality
    /// constraint`, `tendon`, `fluid`, `contacts`, `actuation disabled`, `sensors disabled`,
    /// `actuator limits`, `damping`, `armature`, `gravity`.
    pub feature: &'static str,
    /// Where: the joint, actuator, constraint or tendon name, or `model`.
    pub item: String,
    /// What MuJoCo does, with values and units.
    pub detail: String,
}

impl std::fmt::Display for Unknown {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({}): {}", self.feature, self.item, self.detail)
    }
}

fn named(model: &Model, kind: ObjKind, id: usize) -> String {
    model
        .name(kind, id)
        .unwrap_or_else(|| format!("{} #{id}", kind.label()))
}

/// What [`features`] needs to know of the arm, planar or spatial.
struct ArmView<'a> {
    joint_ids: &'a [usize],
    joints: &'a [String],
    dofs: &'a [usize],
    actuators: &'a [Option<super::Actuator>],
    on_arm: &'a dyn Fn(usize) -> bool,
}

/// Every feature of `model` (read as `chain`) that the analytic model lacks, in the order
/// joints, constraints, tendons, medium, contacts, actuators.
pub fn plant_features(model: &Model, chain: &MjcfChain) -> Vec<Unknown> {
    let on_arm = |b: usize| chain.body_com.get(b).is_some_and(Option::is_some);
    features(
        model,
        &ArmView {
            joint_ids: &chain.joint_ids,
            joints: &chain.joints,
            dofs: &chain.dofs,
            actuators: &chain.actuators,
            on_arm: &on_arm,
        },
    )
}

/// [`plant_features`] for a spatial arm, then every body and joint off the arm (MuJoCo
/// simulates them; the controller's model has none of them): feature `off-arm body` or
/// `off-arm joint`, and `jointed branch` for a joint of a branch of the arm (a gripper's
/// finger) that the controller's model holds at its reference position.
pub fn spatial_plant_features(model: &Model, arm: &super::SpatialArm) -> Vec<Unknown> {
    let on_arm = |b: usize| arm.bodies.iter().any(|ab| ab.body == b);
    let mut out = features(
        model,
        &ArmView {
            joint_ids: &arm.joint_ids,
            joints: &arm.joints,
            dofs: &arm.dofs,
            actuators: &arm.actuators,
            on_arm: &on_arm,
        },
    );
    for o in &arm.off_chain {
        out.push(Unknown {
            feature: match o.kind {
                "joint" => "off-arm joint",
                "branch joint" => "jointed branch",
                _ => "off-arm body",
            },
            item: o.name.clone(),
            detail: format!("{}: MuJoCo simulates it", o.what),
        });
    }
    out
}

fn features(model: &Model, chain: &ArmView<'_>) -> Vec<Unknown> {
    let mut out = Vec::new();
    let mut push = |feature, item: String, detail: String| {
        out.push(Unknown {
            feature,
            item,
            detail,
        })
    };
    for (l, &j) in chain.joint_ids.iter().enumerate() {
        let name = chain.joints[l].clone();
        let dof = chain.dofs[l];
        if model.jnt_limited()[j] != 0 && model.constraint_enabled("limit") {
            let [lo, hi] = model.jnt_range()[j];
            push(
                "joint limits",
                name.clone(),
                format!("range [{lo}, {hi}] rad: MuJoCo stops the joint there"),
            );
        }
        let k = model.jnt_stiffness()[j];
        if k != 0.0 && model.enabled("passive") {
            push(
                "joint stiffness",
                name.clone(),
                format!("stiffness {k} N m/rad pulls the joint towards its spring reference"),
            );
        }
        let fl = model.dof_frictionloss()[dof];
        if fl != 0.0 && model.constraint_enabled("frictionloss") {
            push(
                "dry friction",
                name,
                format!("frictionloss {fl} N m resists every motion"),
            );
        }
    }
    if model.constraint_enabled("equality") {
        for e in 0..model.neq() {
            let kind = usize::try_from(model.eq_type()[e])
                .ok()
                .and_then(|t| Model::EQ_LABELS.get(t))
                .copied()
                .unwrap_or("equality");
            let obj = |id: i32| {
                let k = if matches!(kind, "joint") {
                    ObjKind::Joint
                } else if matches!(kind, "tendon") {
                    ObjKind::Tendon
                } else {
                    ObjKind::Body
                };
                match usize::try_from(id) {
                    Ok(i) if !(k == ObjKind::Body && i == 0) => named(model, k, i),
                    _ => "the world".to_string(),
                }
            };
            let active = if model.eq_active()[e] != 0 {
                "active"
            } else {
                "inactive at the start"
            };
            push(
                "equality constraint",
                named(model, ObjKind::Equality, e),
                format!(
                    "{kind} between {} and {} ({active}): MuJoCo holds it with constraint forces",
                    obj(model.eq_obj1id()[e]),
                    obj(model.eq_obj2id()[e])
                ),
            );
        }
    }
    for t in 0..model.ntendon() {
        push(
            "tendon",
            named(model, ObjKind::Tendon, t),
            format!(
                "a tendon over {} objects (its stiffness, damping, friction and limits act on the joints)",
                model.tendon_num()[t]
            ),
        );
    }
    let (rho, mu, wind) = (model.density(), model.viscosity(), model.wind());
    if (rho != 0.0 || mu != 0.0) && model.enabled("passive") {
        push(
            "fluid",
            "model".to_string(),
            format!(
                "a medium of density {rho} kg/m³ and viscosity {mu} Pa s (wind {wind:?} m/s) drags every moving body"
            ),
        );
    }
    if model.constraint_enabled("contact") {
        let pairs = contact_pairs(model, chain);
        if let Some((g1, g2)) = pairs.first() {
            push(
                "contacts",
                "model".to_string(),
                format!(
                    "{} geom pair(s) can touch (e.g. '{}' and '{}'): MuJoCo adds contact forces when they do",
                    pairs.len(),
                    named(model, ObjKind::Geom, *g1),
                    named(model, ObjKind::Geom, *g2)
                ),
            );
        }
        if model.npair() > 0 {
            push(
                "contacts",
                "model".to_string(),
                format!(
                    "{} explicit <contact><pair>(s): MuJoCo adds contact forces when they touch",
                    model.npair()
                ),
            );
        }
    }
    disabled_features(model, &mut push);
    for a in chain.actuators.iter().flatten() {
        if let Some([lo, hi]) = a.torque_range()
            && model.enabled("actuation")
        {
            push(
                "actuator limits",
                a.name.clone(),
                format!(
                    "{} lets only [{lo}, {hi}] N m through to the joint",
                    a.limit_source()
                ),
            );
        }
    }
    out
}

/// The disable flags (`<option><flag .../></option>`, 2.2.2's `mjtDisableBit`) no controller's
/// model can share: `actuation` (MuJoCo applies no actuator force, so no commanded torque
/// reaches the joints) and `sensor` (sensors are not computed: a force sensor reads 0). The
/// others change what the model means and are read into it instead: `gravity` and `passive`
/// zero the plant's gravity and joint damping (the run's report compares them with the
/// controller's, [`crate::scenario`]), and `constraint`, `limit`, `equality`,
/// `frictionloss`, `contact`, `clampctrl` and `filterparent` drop the features above they
/// turn off. `warmstart` and `refsafe` change only how the solver works.
fn disabled_features(model: &Model, push: &mut impl FnMut(&'static str, String, String)) {
    if !model.enabled("actuation") {
        push(
            "actuation disabled",
            "model".to_string(),
            "<flag actuation=\"disable\"/>: MuJoCo applies no actuator force, so none of the controller's torque reaches the joints (the log's tauapp is 0)".to_string(),
        );
    }
    if !model.enabled("sensor") && model.nsensor() > 0 {
        push(
            "sensors disabled",
            "model".to_string(),
            format!(
                "<flag sensor=\"disable\"/>: MuJoCo computes none of the model's {} sensor(s), so a force sensor reads 0",
                model.nsensor()
            ),
        );
    }
}

/// Geom pairs MuJoCo's collision filter lets through where at least one geom moves with the
/// arm: pairs whose contype/conaffinity bits match on bodies that are
/// not welded together, not parent and child (unless `filterparent` is off) and not excluded.
fn contact_pairs(model: &Model, chain: &ArmView<'_>) -> Vec<(usize, usize)> {
    let weld = model.body_weldid();
    let parent = model.body_parentid();
    let body = model.geom_bodyid();
    let (ct, ca) = (model.geom_contype(), model.geom_conaffinity());
    let filter_parent = model.enabled("filterparent");
    let excluded = model.exclude_signature();
    let on_arm = chain.on_arm;
    let mut pairs = Vec::new();
    let ng = model.ngeom();
    for g1 in 0..ng {
        for g2 in g1 + 1..ng {
            let (b1, b2) = (body[g1] as usize, body[g2] as usize);
            if !(on_arm(b1) || on_arm(b2)) {
                continue;
            }
            let (w1, w2) = (weld[b1] as usize, weld[b2] as usize);
            if w1 == w2 {
                continue;
            }
            if (ct[g1] & ca[g2]) == 0 && (ct[g2] & ca[g1]) == 0 {
                continue;
            }
            let wp1 = weld[parent[w1] as usize] as usize;
            let wp2 = weld[parent[w2] as usize] as usize;
            // MuJoCo does not filter the world as a parent.
            if filter_parent && ((wp1 == w2 && w2 != 0) || (wp2 == w1 && w1 != 0)) {
                continue;
            }
            let sig = |a: usize, b: usize| (((a + 1) << 16) + b + 1) as i32;
            if excluded.contains(&sig(w1.min(w2), w1.max(w2)))
                || excluded.contains(&sig(b1.min(b2), b1.max(b2)))
            {
                continue;
            }
            pairs.push((g1, g2));
        }
    }
    pairs
}
