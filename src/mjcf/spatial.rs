//! Reads a [`SpatialParams`] (the analytic spatial chain) out of MuJoCo's **compiled** model:
//! the arm is the chain of bodies from the world (or an optional fixed base body) down to the
//! tip site's body, each moving link a body with one hinge and every jointless body welded to
//! it (on the path or hanging off it) merged in (mass, COM and full inertia tensor combined
//! exactly).
//!
//! Why the compiled arrays (`body_pos`, `body_quat`, `body_ipos`, `body_iquat`,
//! `body_inertia`, `body_mass`, `jnt_pos`, `jnt_axis`, `dof_armature`, `dof_damping`,
//! `site_pos`, `site_quat`, `qpos0`, `opt.gravity`; all `mjtNum` arrays of `mjModel` in
//! 2.2.2's mjmodel.h) and not the XML: MuJoCo diagonalises a `fullinertia` on compile and the
//! diagonalised tensor reproduces the written one only to ~5e-7 kg m², which would cost the
//! analytic model ~3e-8 of agreement with the plant (spatial-arms.md §1). Quaternions and axes
//! arrive normalised.
//!
//! Refused, with every problem in one message that names the file and the body or joint: a
//! slide, ball or free joint on the path, a body on the path with more than one joint, a base
//! body that moves, no hinge between base and tip. A jointed branch hanging off a link (a
//! gripper's fingers) is merged into that link at its reference position `qpos0` and listed:
//! the analytic chain holds it there, while MuJoCo moves it and its reaction pushes on the
//! link (a mismatch of the size of the branch's mass; `strict` refuses it). Bodies and joints
//! that are not on the arm (a target on slide joints, objects, a table) are allowed and listed
//! in [`SpatialArm::off_chain`] for the pre-run report.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use super::{Actuator, Unmodelled, chain_actuators};
use crate::mj::{JointKind, MjError, Model, ObjKind};
use crate::model::spatial::{SiteParams, SpatialLink, SpatialParams};

/// Why a model's arm cannot be read as a spatial serial chain of hinges.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SpatialMjcfError {
    /// The tip site or base body named does not exist.
    #[error("{source_name}: {error}")]
    Name {
        /// The model's file (or other label).
        source_name: String,
        /// The wrapper's lookup error, listing the names that exist.
        error: MjError,
    },
    /// The path from the base to the tip is not a serial chain of hinges; every problem found.
    #[error("{source_name}: the arm from {base} to site '{tip_site}' is not a serial chain of hinges: {}", .problems.join("; "))]
    NotSerialChain {
        /// The model's file (or other label).
        source_name: String,
        /// "the world" or "base body 'name'".
        base: String,
        /// The tip site's name.
        tip_site: String,
        /// One line per problem, each naming the body or joint.
        problems: Vec<String>,
    },
    /// The parameters read are not a valid analytic model (e.g. a degenerate inertia).
    #[error("{source_name}: the arm read from the MJCF is not a valid analytic model: {message}")]
    Params {
        /// The model's file (or other label).
        source_name: String,
        /// The validation message, naming the field.
        message: String,
    },
}

/// A body or joint MuJoCo simulates that is not part of the arm the controller models.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct OffChain {
    /// "body", "joint" (off the arm) or "branch joint" (a joint of a branch hanging off a
    /// link, held at qpos0 by the controller's model).
    pub kind: &'static str,
    /// Its name (or `#id`).
    pub name: String,
    /// What it is (e.g. "slide joint on body 'target'").
    pub what: String,
}

/// The arm of a model, as the analytic spatial chain sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialArm {
    /// The analytic parameters (link names are the jointed bodies' names).
    pub params: SpatialParams,
    /// Hinge names, base to tip.
    pub joints: Vec<String>,
    /// Hinge ids, base to tip.
    pub joint_ids: Vec<usize>,
    /// Dof index of each hinge, base to tip.
    pub dofs: Vec<usize>,
    /// qpos index of each hinge, base to tip.
    pub qpos: Vec<usize>,
    /// Jointed body of each link, base to tip.
    pub link_bodies: Vec<usize>,
    /// Joint range of each hinge (rad) if it is limited.
    pub ranges: Vec<Option<[f64; 2]>>,
    /// The tip site's id.
    pub tip_site: usize,
    /// Bodies and joints not on the arm, simulated by MuJoCo but unknown to the controller.
    pub off_chain: Vec<OffChain>,
    /// Properties of the arm's joints MuJoCo simulates that the analytic chain lacks (dry
    /// friction, stiffness, limits).
    pub unmodelled: Vec<Unmodelled>,
    /// For each hinge, the actuator that drives it, if it has exactly one the harness can drive.
    pub actuators: Vec<Option<Actuator>>,
    /// Every problem with the actuators (a hinge without one, with two, one on no hinge of
    /// the arm, ...); empty when every hinge has one usable actuator.
    pub actuator_problems: Vec<String>,
    /// Every body the arm's links are made of (the jointed bodies and the bodies welded to
    /// them), with where each sits in its link.
    pub bodies: Vec<ArmBody>,
}

/// A body of the arm: one of the bodies a link is merged from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmBody {
    /// Body id.
    pub body: usize,
    /// The link (0-based, base to tip) it belongs to.
    pub link: usize,
    /// Rotation of the body frame in the link frame (identity for the jointed body).
    pub rot_in_link: Matrix3<f64>,
    /// Origin of the body frame in the link frame, m.
    pub pos_in_link: Vector3<f64>,
}

fn rot(q: [f64; 4]) -> Matrix3<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
        .to_rotation_matrix()
        .into_inner()
}

fn quat_of(r: &Matrix3<f64>) -> [f64; 4] {
    let q = UnitQuaternion::from_matrix(r);
    [q.w, q.i, q.j, q.k]
}

/// A rigid transform `x ↦ p + R x`.
#[derive(Debug, Clone, Copy)]
struct Tf {
    r: Matrix3<f64>,
    p: Vector3<f64>,
}

impl Tf {
    const IDENTITY: Tf = Tf {
        r: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        p: Vector3::new(0.0, 0.0, 0.0),
    };
    /// `self ∘ (pos, quat)`: a child frame placed by `pos`, `quat` in this one.
    fn then(&self, pos: [f64; 3], quat: [f64; 4]) -> Tf {
        Tf {
            r: self.r * rot(quat),
            p: self.p + self.r * Vector3::from(pos),
        }
    }
}

/// Reads the arm of `model` from the world (or `base_body`) to `tip_site`; `source_name`
/// (the file) heads every error.
///
/// # Errors
/// [`SpatialMjcfError::Name`] for an unknown site or body, [`SpatialMjcfError::NotSerialChain`]
/// listing every structural problem, [`SpatialMjcfError::Params`] for degenerate parameters.
pub fn spatial_from_mjcf(
    model: &Model,
    source_name: &str,
    tip_site: &str,
    base_body: Option<&str>,
) -> Result<SpatialArm, SpatialMjcfError> {
    let name_err = |error| SpatialMjcfError::Name {
        source_name: source_name.to_owned(),
        error,
    };
    let site = model.id(ObjKind::Site, tip_site).map_err(name_err)?;
    let base = match base_body {
        Some(b) => model.id(ObjKind::Body, b).map_err(name_err)?,
        None => 0,
    };
    let names = Names(model);
    let refused = |problems| SpatialMjcfError::NotSerialChain {
        source_name: source_name.to_owned(),
        base: if base == 0 {
            "the world".to_string()
        } else {
            format!("base body '{}'", names.body(base))
        },
        tip_site: tip_site.to_owned(),
        problems,
    };
    let tip_body = model.site_bodyid()[site] as usize;
    let path = path_to_tip(model, base, tip_body).ok_or_else(|| {
        refused(vec![format!(
            "site '{tip_site}' is on body '{}', which does not hang below base body '{}'",
            names.body(tip_body),
            names.body(base)
        )])
    })?;
    let mut problems = base_moves(&names, base);
    let mut links = path_links(&names, &path, &mut problems);
    if links.link_bodies.is_empty() && problems.is_empty() {
        problems.push(format!(
            "no hinge between {} and body '{}' of site '{tip_site}'",
            names.body(base),
            names.body(tip_body)
        ));
    }
    let off_chain = off_path_bodies(&names, base, &path, &mut links);
    if !problems.is_empty() {
        return Err(refused(problems));
    }
    let PathLinks {
        link_of,
        link_bodies,
        joint_ids,
    } = links;
    let (params, in_link) =
        read_params(model, &path, base, &link_bodies, &joint_ids, &link_of, site);
    let bodies = (1..model.nbody())
        .filter_map(|b| {
            let (link, t) = (link_of[b]?, in_link[b]?);
            Some(ArmBody {
                body: b,
                link,
                rot_in_link: t.r,
                pos_in_link: t.p,
            })
        })
        .collect();
    params.validate().map_err(|e| SpatialMjcfError::Params {
        source_name: source_name.to_owned(),
        message: e.to_string(),
    })?;
    let joints: Vec<String> = joint_ids.iter().map(|&j| names.joint(j)).collect();
    let dofs: Vec<usize> = joint_ids
        .iter()
        .map(|&j| model.jnt_dofadr()[j] as usize)
        .collect();
    let qpos = joint_ids
        .iter()
        .map(|&j| model.jnt_qposadr()[j] as usize)
        .collect();
    let ranges = joint_ids
        .iter()
        .map(|&j| (model.jnt_limited()[j] != 0).then(|| model.jnt_range()[j]))
        .collect();
    let (actuators, actuator_problems) = chain_actuators(model, &joint_ids, &joints);
    let unmodelled = unmodelled_joint_properties(model, &joint_ids, &joints, &dofs);
    Ok(SpatialArm {
        params,
        joints,
        unmodelled,
        actuators,
        actuator_problems,
        joint_ids,
        dofs,
        qpos,
        link_bodies,
        ranges,
        tip_site: site,
        off_chain,
        bodies,
    })
}

/// Body and joint names for messages (`#id` for an unnamed one, `world` for body 0).
struct Names<'m>(&'m Model);

impl Names<'_> {
    fn body(&self, b: usize) -> String {
        if b == 0 {
            "world".to_string()
        } else {
            self.0
                .name(ObjKind::Body, b)
                .unwrap_or_else(|| format!("#{b}"))
        }
    }

    fn joint(&self, j: usize) -> String {
        self.0
            .name(ObjKind::Joint, j)
            .unwrap_or_else(|| format!("#{j}"))
    }

    /// The joints of body `b`, as `(id, kind label, name)`.
    fn joints_of(&self, b: usize) -> Vec<(usize, &'static str, String)> {
        let (adr, num) = (self.0.body_jntadr()[b], self.0.body_jntnum()[b]);
        (adr..adr + num)
            .map(|j| {
                let j = j as usize;
                (j, self.0.joint_kind(j).label(), self.joint(j))
            })
            .collect()
    }
}

/// The bodies from `base` (excluded) down to `tip_body`, base first; `None` when the tip
/// body does not hang below the base.
fn path_to_tip(model: &Model, base: usize, tip_body: usize) -> Option<Vec<usize>> {
    let parent = model.body_parentid();
    let mut path = Vec::new();
    let mut b = tip_body;
    while b != base {
        if b == 0 {
            return None;
        }
        path.push(b);
        b = parent[b] as usize;
    }
    path.reverse();
    Some(path)
}

/// The base must not move: one problem per joint on it or above it.
fn base_moves(names: &Names<'_>, base: usize) -> Vec<String> {
    let parent = names.0.body_parentid();
    let mut problems = Vec::new();
    let mut a = base;
    while a != 0 {
        for (_, kind, joint) in names.joints_of(a) {
            problems.push(format!(
                "base body '{}' moves: its ancestor-or-self '{}' has {kind} joint '{joint}'; \
                 the base of the arm must be fixed to the world",
                names.body(base),
                names.body(a),
            ));
        }
        a = parent[a] as usize;
    }
    problems
}

/// The links along the path: which link each body moves with, each link's jointed body and
/// hinge.
struct PathLinks {
    /// The link (index into `link_bodies`) each body moves with, for bodies on the arm.
    link_of: Vec<Option<usize>>,
    /// The jointed body of each link, base to tip.
    link_bodies: Vec<usize>,
    /// The hinge of each link, base to tip.
    joint_ids: Vec<usize>,
}

/// Each path body is a link (one hinge) or welded to the previous one (no joint); anything
/// else is a problem naming the body and joint.
fn path_links(names: &Names<'_>, path: &[usize], problems: &mut Vec<String>) -> PathLinks {
    let mut links = PathLinks {
        link_of: vec![None; names.0.nbody()],
        link_bodies: Vec::new(),
        joint_ids: Vec::new(),
    };
    for &b in path {
        let joints = names.joints_of(b);
        match joints.as_slice() {
            [] => links.link_of[b] = links.link_bodies.len().checked_sub(1),
            [(j, kind, joint)] => {
                if names.0.joint_kind(*j) != JointKind::Hinge {
                    problems.push(format!(
                        "joint '{joint}' on body '{}' is a {kind} joint; the arm must be hinges only",
                        names.body(b),
                    ));
                }
                links.link_of[b] = Some(links.link_bodies.len());
                links.link_bodies.push(b);
                links.joint_ids.push(*j);
            }
            many => problems.push(format!(
                "body '{}' has {} joints ({}); each link of the arm must have exactly one hinge",
                names.body(b),
                many.len(),
                many.iter()
                    .map(|(_, _, n)| format!("'{n}'"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        }
    }
    links
}

/// Sorts the bodies off the path (in topological order, parents first): welded to a link
/// (merged into it); a jointed branch of the arm, such as a gripper's fingers (merged into the
/// link at its reference position qpos0, and listed: the controller's model holds it there,
/// while MuJoCo moves it and its reaction pushes on the link); or not on the arm at all
/// (listed). Returns the listed ones.
fn off_path_bodies(
    names: &Names<'_>,
    base: usize,
    path: &[usize],
    links: &mut PathLinks,
) -> Vec<OffChain> {
    let (link_of, link_bodies) = (&mut links.link_of, &links.link_bodies);
    let model = names.0;
    let (parent, nbody) = (model.body_parentid(), model.nbody());
    let mut skip = vec![false; nbody];
    for &b in path {
        skip[b] = true;
    }
    let mut a = base;
    while a != 0 {
        skip[a] = true;
        a = parent[a] as usize;
    }
    let mut off_chain = Vec::new();
    for b in (1..nbody).filter(|&b| !skip[b]) {
        let p = parent[b] as usize;
        let joints = names.joints_of(b);
        match link_of[p] {
            Some(l) => {
                link_of[b] = Some(l);
                let link = names.body(link_bodies[l]);
                for (_, kind, joint) in joints {
                    off_chain.push(OffChain {
                        kind: "branch joint",
                        name: joint,
                        what: format!(
                            "{kind} joint on body '{}', a branch of the arm at body '{}': the controller's model holds it at its reference position (qpos0), with the branch's mass in link '{link}'",
                            names.body(b),
                            names.body(p),
                        ),
                    });
                }
            }
            None => {
                off_chain.push(OffChain {
                    kind: "body",
                    name: names.body(b),
                    what: format!("body hanging from '{}', not on the arm", names.body(p)),
                });
                for (_, kind, joint) in joints {
                    off_chain.push(OffChain {
                        kind: "joint",
                        name: joint,
                        what: format!("{kind} joint on body '{}', not on the arm", names.body(b)),
                    });
                }
            }
        }
    }
    off_chain
}

/// Properties of the arm's joints MuJoCo simulates that the analytic chain lacks.
fn unmodelled_joint_properties(
    model: &Model,
    joint_ids: &[usize],
    joints: &[String],
    dofs: &[usize],
) -> Vec<Unmodelled> {
    let mut unmodelled = Vec::new();
    for (l, &j) in joint_ids.iter().enumerate() {
        for (property, value) in [
            ("frictionloss", model.dof_frictionloss()[dofs[l]]),
            ("stiffness", model.jnt_stiffness()[j]),
            ("range (limited)", f64::from(model.jnt_limited()[j] != 0)),
        ] {
            if value != 0.0 {
                unmodelled.push(Unmodelled {
                    joint: joints[l].clone(),
                    property,
                    value,
                });
            }
        }
    }
    unmodelled
}

/// The numbers, once the structure is known to be a serial chain of hinges, and each arm
/// body's frame in its link's frame.
fn read_params(
    model: &Model,
    path: &[usize],
    base: usize,
    link_bodies: &[usize],
    joint_ids: &[usize],
    link_of: &[Option<usize>],
    site: usize,
) -> (SpatialParams, Vec<Option<Tf>>) {
    let parent = model.body_parentid();
    let (body_pos, body_quat) = (model.body_pos(), model.body_quat());
    let nbody = model.nbody();
    let n = link_bodies.len();
    // Frame of the base in the world (jointless all the way up).
    let mut chain_up = Vec::new();
    let mut a = base;
    while a != 0 {
        chain_up.push(a);
        a = parent[a] as usize;
    }
    let mut base_tf = Tf::IDENTITY;
    for &b in chain_up.iter().rev() {
        base_tf = base_tf.then(body_pos[b], body_quat[b]);
    }
    // in_link[b]: body b's frame in its link's frame (after the link's hinge turns). For the
    // jointed body itself that is the identity; a link's placement in the previous link's
    // frame (or the world) is the path of welded bodies to it.
    let mut in_link: Vec<Option<Tf>> = vec![None; nbody];
    let mut placement = vec![Tf::IDENTITY; n];
    let mut prev = base_tf; // the frame the next link is placed in, relative to the previous link
    for &b in path {
        if model.body_jntnum()[b] == 1 {
            let l = link_of[b].expect("a jointed path body is a link");
            placement[l] = prev.then(body_pos[b], body_quat[b]);
            in_link[b] = Some(Tf::IDENTITY);
            prev = Tf::IDENTITY;
        } else {
            prev = prev.then(body_pos[b], body_quat[b]);
            if link_of[b].is_some() {
                in_link[b] = Some(prev);
            }
        }
    }
    // Welded bodies off the path (parents come first).
    for b in 1..nbody {
        if in_link[b].is_none() && link_of[b].is_some() {
            let p = parent[b] as usize;
            if let Some(tp) = in_link[p] {
                in_link[b] = Some(tp.then(body_pos[b], body_quat[b]));
            }
        }
    }
    let (mass, ipos, iquat, inertia) = (
        model.body_mass(),
        model.body_ipos(),
        model.body_iquat(),
        model.body_inertia(),
    );
    let mut links = Vec::with_capacity(n);
    for l in 0..n {
        let members: Vec<(usize, Tf)> = (1..nbody)
            .filter(|&b| link_of[b] == Some(l))
            .filter_map(|b| in_link[b].map(|t| (b, t)))
            .collect();
        let m_sum: f64 = members.iter().map(|&(b, _)| mass[b]).sum();
        let com_of = |b: usize, t: &Tf| t.p + t.r * Vector3::from(ipos[b]);
        let com = if m_sum > 0.0 {
            members
                .iter()
                .map(|(b, t)| com_of(*b, t) * mass[*b])
                .sum::<Vector3<f64>>()
                / m_sum
        } else {
            // No mass: the jointed body's own ipos (any point would do).
            Vector3::from(ipos[link_bodies[l]])
        };
        let mut i_sum = Matrix3::zeros();
        for (b, t) in &members {
            // Principal frame in the link: body rotation then iquat.
            let r = t.r * rot(iquat[*b]);
            i_sum += r * Matrix3::from_diagonal(&Vector3::from(inertia[*b])) * r.transpose();
            let d = com_of(*b, t) - com;
            i_sum += (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * mass[*b];
        }
        let j = joint_ids[l];
        let dof = model.jnt_dofadr()[j] as usize;
        let tf = placement[l];
        links.push(SpatialLink {
            name: model
                .name(ObjKind::Body, link_bodies[l])
                .unwrap_or_default(),
            pos: tf.p.into(),
            quat: quat_of(&tf.r),
            joint_pos: model.jnt_pos()[j],
            axis: model.jnt_axis()[j],
            reference: model.qpos0()[model.jnt_qposadr()[j] as usize],
            mass: m_sum,
            com: com.into(),
            inertia: [
                i_sum[(0, 0)],
                i_sum[(1, 1)],
                i_sum[(2, 2)],
                i_sum[(0, 1)],
                i_sum[(0, 2)],
                i_sum[(1, 2)],
            ],
            armature: model.dof_armature()[dof],
            damping: model.dof_damping()[dof],
        });
    }
    let sb = model.site_bodyid()[site] as usize;
    let site_tf = in_link[sb]
        .unwrap_or(Tf::IDENTITY)
        .then(model.site_pos()[site], model.site_quat()[site]);
    let params = SpatialParams {
        gravity: model.gravity(),
        links,
        tip: SiteParams {
            pos: site_tf.p.into(),
            quat: quat_of(&site_tf.r),
        },
    };
    (params, in_link)
}
