//! Reads the analytic parameters of a planar chain out of a loaded MJCF model: the adapter that
//! lets `verify` and `--controller-model from-mjcf` build the controller's model from a plant.
//!
//! What counts as a planar chain: every joint is a hinge about +z; the jointed bodies form one
//! chain from the world (each one's nearest jointed ancestor is the previous one); every body
//! frame on the chain is rotated about z only. Bodies without a joint are welded to their
//! nearest jointed ancestor and folded into that link (mass, COM and inertia combined exactly);
//! jointless bodies attached to the world are environment (a wall, a table) and ignored.
//! Joint damping and armature are carried over; what the analytic model cannot represent
//! (dry friction, joint stiffness, limits) is reported in [`MjcfChain::unmodelled`].
//! Loading a plant so that a tip force has a body to act on is [`load_with_tip_body`].

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector2, Vector3};

mod actuators;
mod tip_body;
mod unknowns;

pub use actuators::{Actuator, chain_actuators, read_actuator};
pub use tip_body::{PlantModel, TIP_BODY_NAME, TipBodyError, add_tip_body, load_with_tip_body};
pub use unknowns::{Unknown, plant_features};

use crate::mj::{Integrator, JointKind, MjError, Model, ObjKind};
use crate::model::{ChainParams, LinkParams, Scheme};

/// Why a model is not a planar chain the analytic model can represent.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MjcfError {
    /// A name lookup or another wrapper call failed.
    #[error(transparent)]
    Mj(#[from] MjError),
    /// The model's structure is not a planar chain of hinges about z.
    #[error("not a planar chain of hinges about z: {0}")]
    NotPlanarChain(String),
    /// The chain's parameters are not valid analytic parameters.
    #[error("the chain read from the MJCF is not a valid analytic model: {0}")]
    Params(String),
}

/// Something MuJoCo simulates on a joint that the analytic model leaves out.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Unmodelled {
    /// Joint name.
    pub joint: String,
    /// Property ("frictionloss", "stiffness", "range").
    pub property: &'static str,
    /// Its value in the MJCF.
    pub value: f64,
}

/// A planar chain read out of an MJCF model.
#[derive(Debug, Clone, PartialEq)]
pub struct MjcfChain {
    /// The analytic parameters (gravity from the model's option, in-plane part).
    pub params: ChainParams,
    /// Joint names, base to tip.
    pub joints: Vec<String>,
    /// Joint ids, base to tip.
    pub joint_ids: Vec<usize>,
    /// Dof index of each joint, base to tip.
    pub dofs: Vec<usize>,
    /// Jointed body of each link, base to tip.
    pub link_bodies: Vec<usize>,
    /// The end-effector site.
    pub tip_site: usize,
    /// For each joint, the actuator that drives it, if it has exactly one the harness can
    /// drive (see [`actuators`]).
    pub actuators: Vec<Option<Actuator>>,
    /// Every problem with the actuators (a joint without one, with two, a servo or filter the
    /// harness cannot drive); empty when every joint has one usable actuator.
    pub actuator_problems: Vec<String>,
    /// Joint properties MuJoCo simulates that the analytic model lacks.
    pub unmodelled: Vec<Unmodelled>,
    /// For every body on the arm: its link (0-based) and its centre of mass in that link's
    /// frame (m); `None` for the world and for bodies welded to the world.
    pub body_com: Vec<Option<(usize, [f64; 2])>>,
}

impl MjcfChain {
    /// Link and link-frame point of `body`'s centre of mass, if the body is part of the arm.
    pub fn body_com_in_link(&self, body: usize) -> Option<(usize, [f64; 2])> {
        self.body_com.get(body).copied().flatten()
    }
}

/// A jointless body on the last link whose centre of mass is the tip (planar3's `ee`): forces
/// applied to it through `xfrc_applied` act exactly at the end-effector. Its mass does not
/// matter (the shipped markers have none; a payload at the tip qualifies too): only where its
/// centre of mass is.
pub fn tip_marker_body(model: &Model, chain: &MjcfChain) -> Option<usize> {
    let n = chain.params.n();
    let tip = chain.params.links[n - 1].next;
    // Tolerance: the marker's COM and the site are compiled from the same decimal numbers, so
    // they coincide to round-off when the model means them to.
    (1..model.nbody()).find(|&b| {
        model.body_jntnum()[b] == 0
            && matches!(chain.body_com[b], Some((l, p)) if l == n - 1
                && (p[0] - tip[0]).abs() < 1e-12 && (p[1] - tip[1]).abs() < 1e-12)
    })
}

/// The analytic integration scheme that takes the same steps as MuJoCo's `integrator` (see
/// [`crate::model::integrate`]): the analytic plant and `verify` use the one the model selects.
pub fn analytic_scheme(integrator: Integrator) -> Scheme {
    match integrator {
        Integrator::Euler => Scheme::SemiImplicitEuler,
        Integrator::Rk4 => Scheme::Rk4,
        Integrator::Implicit => Scheme::ImplicitVelocity,
    }
}

/// Rotation about z of a unit quaternion (w, x, y, z), or `None` if it tilts the z axis.
fn z_angle(q: [f64; 4]) -> Option<f64> {
    // Tolerance: MJCF quaternions are normalised by the compiler in double precision, so a
    // genuine z rotation has |x|, |y| at round-off level.
    const TOL: f64 = 1e-9;
    if q[1].abs() > TOL || q[2].abs() > TOL {
        return None;
    }
    Some(2.0 * q[3].atan2(q[0]))
}

fn rot2(a: f64) -> nalgebra::Matrix2<f64> {
    let (s, c) = a.sin_cos();
    nalgebra::Matrix2::new(c, -s, s, c)
}

/// A body's pose in its link frame at q = 0: rotation about z and 2-D translation.
#[derive(Debug, Clone, Copy)]
struct Pose {
    angle: f64,
    origin: Vector2<f64>,
}

impl Pose {
    fn apply(&self, p: [f64; 3]) -> Vector2<f64> {
        self.origin + rot2(self.angle) * Vector2::new(p[0], p[1])
    }
}

/// Reads the planar chain of `model` with `tip_site` as end-effector.
///
/// # Errors
/// [`MjcfError::NotPlanarChain`] naming the offending joint or body, [`MjcfError::Mj`] for an
/// unknown site name, [`MjcfError::Params`] when a link's parameters are degenerate.
pub fn from_mjcf(model: &Model, tip_site: &str) -> Result<MjcfChain, MjcfError> {
    let body_name = |b: usize| {
        model
            .name(ObjKind::Body, b)
            .unwrap_or_else(|| format!("#{b}"))
    };
    let joint_name = |j: usize| {
        model
            .name(ObjKind::Joint, j)
            .unwrap_or_else(|| format!("#{j}"))
    };
    let not_chain = |msg: String| MjcfError::NotPlanarChain(msg);

    let njnt = model.njnt();
    if njnt < 2 {
        return Err(not_chain(format!(
            "the model has {njnt} joint(s); a redundant planar chain needs at least 2 hinges"
        )));
    }
    for j in 0..njnt {
        let kind = model.joint_kind(j);
        let b = model.jnt_bodyid()[j] as usize;
        if kind != JointKind::Hinge {
            return Err(not_chain(format!(
                "joint '{}' on body '{}' is a {} joint; only hinges about z are supported",
                joint_name(j),
                body_name(b),
                kind.label()
            )));
        }
        let axis = model.jnt_axis()[j];
        // Tolerance: the compiler normalises axes; anything but round-off off z is a real tilt.
        if axis[2] < 1.0 - 1e-9 {
            return Err(not_chain(format!(
                "joint '{}' on body '{}' has axis [{}, {}, {}]; expected +z (0 0 1)",
                joint_name(j),
                body_name(b),
                axis[0],
                axis[1],
                axis[2]
            )));
        }
    }

    let nbody = model.nbody();
    let parent = model.body_parentid();
    let jntnum = model.body_jntnum();
    // link_of[b]: index of the nearest jointed ancestor-or-self of body b in the chain.
    let mut link_of: Vec<Option<usize>> = vec![None; nbody];
    let mut link_bodies: Vec<usize> = Vec::new();
    let mut joint_ids: Vec<usize> = Vec::new();
    for b in 1..nbody {
        let p = parent[b] as usize;
        match jntnum[b] {
            0 => link_of[b] = link_of[p],
            1 => {
                let expected_parent = link_bodies.len().checked_sub(1);
                if link_of[p] != expected_parent {
                    let other = match link_of[p] {
                        Some(l) if l + 1 < link_bodies.len() => body_name(link_bodies[l + 1]),
                        None if !link_bodies.is_empty() => body_name(link_bodies[0]),
                        _ => "another body".to_string(),
                    };
                    return Err(not_chain(format!(
                        "body '{}' branches off the chain: it and '{}' both hang from '{}'",
                        body_name(b),
                        other,
                        link_of[p].map_or("world".to_string(), |l| body_name(link_bodies[l]))
                    )));
                }
                link_of[b] = Some(link_bodies.len());
                link_bodies.push(b);
                joint_ids.push(model.body_jntadr()[b] as usize);
            }
            k => {
                return Err(not_chain(format!(
                    "body '{}' has {k} joints; each link must have exactly one hinge",
                    body_name(b)
                )));
            }
        }
    }
    let n = link_bodies.len();

    // Poses of every body in its link frame (at q = 0), and each link's angle offset.
    let body_pos = model.body_pos();
    let body_quat = model.body_quat();
    let jnt_pos = model.jnt_pos();
    // Bodies on a link: pose in the link frame. Bodies before the first link (welded to the
    // world): pose in the world frame, which places the chain's base.
    let mut pose: Vec<Option<Pose>> = vec![None; nbody];
    pose[0] = Some(Pose {
        angle: 0.0,
        origin: Vector2::zeros(),
    });
    let mut offsets = vec![0.0; n];
    let qpos0 = model.qpos0();
    let qposadr = model.jnt_qposadr();
    for b in 1..nbody {
        let p = parent[b] as usize;
        let a = z_angle(body_quat[b]).ok_or_else(|| {
            not_chain(format!(
                "body '{}' has orientation quat {:?}, which tilts the z axis; the chain must stay in the x-y plane",
                body_name(b),
                body_quat[b]
            ))
        })?;
        if jntnum[b] == 1 {
            let l = link_of[b].expect("jointed bodies are links");
            let j = joint_ids[l];
            // A hinge rotates its body by qpos - qpos0 (MJCF `ref`).
            let parent_angle = pose[p].map_or(0.0, |pp| pp.angle);
            offsets[l] = parent_angle + a - qpos0[qposadr[j] as usize];
            let anchor = jnt_pos[j];
            pose[b] = Some(Pose {
                angle: 0.0,
                origin: -Vector2::new(anchor[0], anchor[1]),
            });
        } else {
            if let Some(pp) = pose[p] {
                pose[b] = Some(Pose {
                    angle: pp.angle + a,
                    origin: pp.apply(body_pos[b]),
                });
            }
        }
    }

    // Next joint (in the previous link's frame) for links 1..n-1, tip for the last; the first
    // joint's anchor in the world is the base.
    let mut next = vec![Vector2::zeros(); n];
    let mut base = Vector2::zeros();
    for l in 0..n {
        let b = link_bodies[l];
        let p = parent[b] as usize;
        let pp = pose[p].expect("parent of a link lies on the previous link");
        let anchor = jnt_pos[joint_ids[l]];
        // The joint anchor is at body_pos + R(quat) * jnt_pos in the parent body frame.
        let a = z_angle(body_quat[b]).unwrap_or(0.0);
        let anchor_in_parent = Vector2::new(body_pos[b][0], body_pos[b][1])
            + rot2(a) * Vector2::new(anchor[0], anchor[1]);
        let p_anchor = pp.apply([anchor_in_parent.x, anchor_in_parent.y, 0.0]);
        if l == 0 {
            base = p_anchor;
        } else {
            next[l - 1] = p_anchor;
        }
    }
    let tip_site = model.id(ObjKind::Site, tip_site)?;
    let site_body = model.site_bodyid()[tip_site] as usize;
    if link_of[site_body] != Some(n - 1) {
        return Err(not_chain(format!(
            "end-effector site '{}' is on body '{}', which is not part of the last link '{}'",
            model.name(ObjKind::Site, tip_site).unwrap_or_default(),
            body_name(site_body),
            body_name(link_bodies[n - 1])
        )));
    }
    next[n - 1] = pose[site_body]
        .expect("site body is on the last link")
        .apply(model.site_pos()[tip_site]);

    // Mass properties of each link: all bodies welded to it, combined.
    let mass = model.body_mass();
    let ipos = model.body_ipos();
    let iquat = model.body_iquat();
    let inertia = model.body_inertia();
    let mut m_sum = vec![0.0; n];
    let mut mc_sum = vec![Vector2::zeros(); n];
    for b in 1..nbody {
        if let (Some(l), Some(ps)) = (link_of[b], pose[b]) {
            m_sum[l] += mass[b];
            mc_sum[l] += mass[b] * ps.apply(ipos[b]);
        }
    }
    let mut links = Vec::with_capacity(n);
    let dofs: Vec<usize> = joint_ids
        .iter()
        .map(|&j| model.jnt_dofadr()[j] as usize)
        .collect();
    for l in 0..n {
        let com = if m_sum[l] > 0.0 {
            mc_sum[l] / m_sum[l]
        } else {
            Vector2::zeros()
        };
        let mut izz = 0.0;
        for b in 1..nbody {
            if let (Some(lb), Some(ps)) = (link_of[b], pose[b]) {
                if lb != l {
                    continue;
                }
                // zz component of the body's inertia in the link frame: the principal frame is
                // rotated by iquat inside the body, and the body by a z rotation in the link.
                let q = iquat[b];
                let r = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
                    .to_rotation_matrix()
                    .into_inner();
                let i_body = r * Matrix3::from_diagonal(&Vector3::from(inertia[b])) * r.transpose();
                let d = ps.apply(ipos[b]) - com;
                izz += i_body[(2, 2)] + mass[b] * d.norm_squared();
            }
        }
        let dof = dofs[l];
        links.push(LinkParams {
            mass: m_sum[l],
            inertia: izz,
            com: [com.x, com.y],
            next: [next[l].x, next[l].y],
            offset: offsets[l],
            armature: model.dof_armature()[dof],
            damping: model.dof_damping()[dof],
        });
    }
    let g = model.gravity();
    let params = ChainParams {
        gravity: [g[0], g[1]],
        base: [base.x, base.y],
        links,
    };
    params
        .validate()
        .map_err(|e| MjcfError::Params(e.to_string()))?;

    let joints: Vec<String> = joint_ids.iter().map(|&j| joint_name(j)).collect();
    let (actuators, actuator_problems) = chain_actuators(model, &joint_ids, &joints);
    let mut unmodelled = Vec::new();
    for (l, &j) in joint_ids.iter().enumerate() {
        let dof = dofs[l];
        let fl = model.dof_frictionloss()[dof];
        if fl != 0.0 {
            unmodelled.push(Unmodelled {
                joint: joints[l].clone(),
                property: "frictionloss",
                value: fl,
            });
        }
        let k = model.jnt_stiffness()[j];
        if k != 0.0 {
            unmodelled.push(Unmodelled {
                joint: joints[l].clone(),
                property: "stiffness",
                value: k,
            });
        }
        if model.jnt_limited()[j] != 0 {
            unmodelled.push(Unmodelled {
                joint: joints[l].clone(),
                property: "range (limited)",
                value: 1.0,
            });
        }
    }
    let body_com = (0..nbody)
        .map(|b| match (link_of[b], pose[b]) {
            (Some(l), Some(ps)) => {
                let c = ps.apply(ipos[b]);
                Some((l, [c.x, c.y]))
            }
            _ => None,
        })
        .collect();
    Ok(MjcfChain {
        body_com,
        params,
        joints,
        joint_ids,
        dofs,
        link_bodies,
        tip_site,
        actuators,
        actuator_problems,
        unmodelled,
    })
}
