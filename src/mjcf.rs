//! Reads the analytic parameters of a planar chain out of a loaded MJCF model: the adapter that
//! lets `verify` and `--controller-model from-mjcf` build the controller's model from a plant.
//!
//! What counts as a planar chain: every joint is a hinge, all about one axis n (any direction,
//! the same way round: the first hinge's); the jointed bodies form one chain from the world
//! (each one's nearest jointed ancestor is the previous one); every body frame rotates about n
//! only. The chain moves in the plane normal to n, read in the basis of [`Plane`] (task
//! coordinates (x, y) for hinges about +z, (x, z) for hinges about −y as in MuJoCo's own
//! planar examples); gravity enters through its in-plane part (a component along n exerts no
//! torque about parallel hinges). Bodies without a joint are welded to their nearest jointed
//! ancestor and folded into that link (mass, COM and inertia about n combined exactly);
//! jointless bodies attached to the world are environment (a wall, a table) and ignored.
//! Joint damping and armature are carried over; what the analytic model cannot represent
//! (dry friction, joint stiffness, limits) is reported in [`MjcfChain::unmodelled`], and every
//! other plant feature it lacks by [`plant_features`]. Every problem with the joints, their
//! actuators and the site is reported in one message. Loading a plant so that a tip force has
//! a body to act on is [`load_with_tip_body`].
//!
//! Spatial arms (hinges about any axes) are read by [`spatial`] into the spatial chain's
//! parameters; [`load_spatial_plant`] gives a spatial plant model a massless tip body with a
//! 6-axis force-torque sensor.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector2, Vector3};

mod actuators;
mod includes;
pub mod spatial;
mod spatial_tip;
mod tip_body;
mod unknowns;

pub use actuators::{Actuator, chain_actuators, read_actuator};
pub use spatial::{ArmBody, OffChain, SpatialArm, SpatialMjcfError, spatial_from_mjcf};
pub use spatial_tip::{
    AddedTip, FT_SITE_NAME, FtSensor, SpatialPlantModel, add_spatial_tip, load_spatial_plant,
    tip_ft_sensor,
};
pub use tip_body::{PlantModel, TIP_BODY_NAME, TipBodyError, add_tip_body, load_with_tip_body};
pub use unknowns::{Unknown, plant_features, spatial_plant_features};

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

/// The plane a chain moves in: the unit normal n (the first hinge's axis, in every frame of
/// the chain, which only rotate about it) and the in-plane basis (e1, e2) with e2 = n × e1, so
/// a positive joint angle turns counter-clockwise from e1 towards e2 as in the analytic model.
/// e1 is world x projected into the plane (world y if the hinges are about x). Task
/// coordinates (x0, forces, tip positions, figures) are (p · e1, p · e2) of a world point p:
/// for hinges about +z that is (x, y); about −y (MuJoCo's planar examples), (x, z).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Plane {
    /// Unit normal (world frame).
    pub normal: [f64; 3],
    /// First in-plane axis (world frame).
    pub e1: [f64; 3],
    /// Second in-plane axis, n × e1 (world frame).
    pub e2: [f64; 3],
}

impl Plane {
    /// The x-y plane (hinges about +z).
    pub const XY: Plane = Plane {
        normal: [0.0, 0.0, 1.0],
        e1: [1.0, 0.0, 0.0],
        e2: [0.0, 1.0, 0.0],
    };

    /// The plane normal to the unit vector `n`.
    pub fn normal_to(n: [f64; 3]) -> Plane {
        let n = Vector3::from(n);
        let mut e1 = Vector3::x() - n * n.x;
        if e1.norm() < 1e-6 {
            e1 = Vector3::y() - n * n.y;
        }
        let e1 = e1.normalize();
        let e2 = n.cross(&e1);
        Plane {
            normal: n.into(),
            e1: e1.into(),
            e2: e2.into(),
        }
    }

    /// Task coordinates of a world vector (its in-plane part).
    pub fn to_plane(&self, v: [f64; 3]) -> Vector2<f64> {
        let dot = |a: [f64; 3]| a[0] * v[0] + a[1] * v[1] + a[2] * v[2];
        Vector2::new(dot(self.e1), dot(self.e2))
    }

    /// The world vector of task coordinates `v`.
    pub fn to_world(&self, v: Vector2<f64>) -> [f64; 3] {
        std::array::from_fn(|i| self.e1[i] * v.x + self.e2[i] * v.y)
    }

    /// A short name for messages: `x-y plane`, `x-z plane`, or the normal.
    pub fn label(&self) -> String {
        let n = self.normal;
        match n.iter().position(|c| c.abs() == 1.0) {
            Some(2) => "x-y plane".into(),
            Some(1) => "x-z plane".into(),
            Some(0) => "y-z plane".into(),
            _ => format!("plane normal to [{}, {}, {}]", n[0], n[1], n[2]),
        }
    }
}

fn axis_label(n: [f64; 3]) -> String {
    let names = ["x", "y", "z"];
    match n.iter().position(|c| c.abs() == 1.0) {
        Some(i) => {
            let sign = if n[i] > 0.0 { "+" } else { "-" };
            let mut v = [0.0_f64; 3];
            v[i] = n[i];
            format!("{sign}{} ({} {} {})", names[i], v[0], v[1], v[2])
        }
        None => format!("[{}, {}, {}]", n[0], n[1], n[2]),
    }
}

/// A planar chain read out of an MJCF model.
#[derive(Debug, Clone, PartialEq)]
pub struct MjcfChain {
    /// The analytic parameters, in the chain's plane coordinates (gravity: the in-plane part
    /// of the model's option).
    pub params: ChainParams,
    /// The plane the chain moves in and its basis (task coordinates ↔ world).
    pub plane: Plane,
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

/// Rotation about the unit axis `n` of a unit quaternion (w, x, y, z), or `None` if it tilts
/// `n`.
fn angle_about(q: [f64; 4], n: Vector3<f64>) -> Option<f64> {
    // Tolerance: MJCF quaternions are normalised by the compiler in double precision, so a
    // genuine rotation about n has a vector part off n at round-off level.
    const TOL: f64 = 1e-9;
    let v = Vector3::new(q[1], q[2], q[3]);
    let along = v.dot(&n);
    if (v - n * along).norm() > TOL {
        return None;
    }
    Some(2.0 * along.atan2(q[0]))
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
    /// A point of the body's frame in the link frame (its in-plane part).
    fn apply(&self, p: [f64; 3], plane: &Plane) -> Vector2<f64> {
        self.origin + rot2(self.angle) * plane.to_plane(p)
    }
}

/// Reads the planar chain of `model` with `tip_site` as end-effector, in five phases: the
/// joints and their plane (`chain_plane`), bodies to links (`chain_links`), each body's
/// frame in its link (`link_frames`), the joint anchors and the tip (`joint_anchors`), and
/// each link's mass properties (`link_params`).
///
/// # Errors
/// [`MjcfError::NotPlanarChain`] naming the offending joint or body, [`MjcfError::Mj`] for an
/// unknown site name, [`MjcfError::Params`] when a link's parameters are degenerate.
pub fn from_mjcf(model: &Model, tip_site: &str) -> Result<MjcfChain, MjcfError> {
    let (normal, plane) = chain_plane(model, tip_site)?;
    let links = chain_links(model)?;
    let frames = link_frames(model, &links, normal, &plane)?;
    let Anchors {
        base,
        next,
        tip_site,
    } = joint_anchors(model, &links, &frames, normal, &plane, tip_site)?;
    let dofs: Vec<usize> = links
        .joint_ids
        .iter()
        .map(|&j| model.jnt_dofadr()[j] as usize)
        .collect();
    let g = plane.to_plane(model.applied_gravity());
    let params = ChainParams {
        gravity: [g.x, g.y],
        base: [base.x, base.y],
        links: link_params(model, &links, &frames, &next, &dofs, normal, &plane),
    };
    params
        .validate()
        .map_err(|e| MjcfError::Params(e.to_string()))?;

    let joints: Vec<String> = links
        .joint_ids
        .iter()
        .map(|&j| joint_name(model, j))
        .collect();
    let (actuators, actuator_problems) = chain_actuators(model, &links.joint_ids, &joints);
    let unmodelled = unmodelled_joint_features(model, &links.joint_ids, &dofs, &joints);
    let ipos = model.body_ipos();
    let body_com = (0..model.nbody())
        .map(|b| match (links.link_of[b], frames.pose[b]) {
            (Some(l), Some(ps)) => {
                let c = ps.apply(ipos[b], &plane);
                Some((l, [c.x, c.y]))
            }
            _ => None,
        })
        .collect();
    Ok(MjcfChain {
        body_com,
        params,
        plane,
        joints,
        joint_ids: links.joint_ids,
        dofs,
        link_bodies: links.link_bodies,
        tip_site,
        actuators,
        actuator_problems,
        unmodelled,
    })
}

/// A body's name, or `#id` for an unnamed one.
fn body_name(model: &Model, b: usize) -> String {
    model
        .name(ObjKind::Body, b)
        .unwrap_or_else(|| format!("#{b}"))
}

/// A joint's name, or `#id` for an unnamed one.
fn joint_name(model: &Model, j: usize) -> String {
    model
        .name(ObjKind::Joint, j)
        .unwrap_or_else(|| format!("#{j}"))
}

fn not_chain(msg: String) -> MjcfError {
    MjcfError::NotPlanarChain(msg)
}

/// Joints and plane: the plane is normal to the first hinge's axis, and every joint must be a
/// hinge about that axis. Every problem with the joints, their actuators and the tip site is
/// collected, so that one message lists them all.
fn chain_plane(model: &Model, tip_site: &str) -> Result<(Vector3<f64>, Plane), MjcfError> {
    let njnt = model.njnt();
    if njnt < 2 {
        return Err(not_chain(format!(
            "the model has {njnt} joint(s); a redundant planar chain needs at least 2 hinges"
        )));
    }
    let first_hinge = (0..njnt).find(|&j| model.joint_kind(j) == JointKind::Hinge);
    let normal = Vector3::from(first_hinge.map_or([0.0, 0.0, 1.0], |j| model.jnt_axis()[j]));
    let plane = Plane::normal_to(normal.into());
    let mut problems = Vec::new();
    for j in 0..njnt {
        let kind = model.joint_kind(j);
        let b = model.jnt_bodyid()[j] as usize;
        if kind != JointKind::Hinge {
            problems.push(format!(
                "joint '{}' on body '{}' is a {} joint; only hinges about z are supported (or \
                 about any one direction every hinge shares)",
                joint_name(model, j),
                body_name(model, b),
                kind.label()
            ));
            continue;
        }
        let axis = model.jnt_axis()[j];
        // Tolerance: the compiler normalises axes; anything but round-off off the first
        // hinge's axis is a real tilt (or a hinge turning the other way).
        if Vector3::from(axis).dot(&normal) < 1.0 - 1e-9 {
            problems.push(format!(
                "joint '{}' on body '{}' has axis [{}, {}, {}]; expected {} like joint '{}' \
                 (every hinge of a planar chain turns about the same axis, the same way)",
                joint_name(model, j),
                body_name(model, b),
                axis[0],
                axis[1],
                axis[2],
                axis_label(normal.into()),
                first_hinge.map_or_else(String::new, |f| joint_name(model, f))
            ));
        }
    }
    if !problems.is_empty() {
        // The other problems a user would meet next: joints without a motor, a missing site.
        for j in 0..njnt {
            if !(0..model.nu()).any(|a| model.actuator_joint(a) == Some(j)) {
                problems.push(format!(
                    "joint '{}' has no <motor> actuator with a non-zero gear; the controller \
                     drives every joint through one",
                    joint_name(model, j)
                ));
            }
        }
        if let Err(e) = model.id(ObjKind::Site, tip_site) {
            problems.push(format!("end-effector site: {e}"));
        }
        return Err(not_chain(problems.join("; ")));
    }
    Ok((normal, plane))
}

/// Bodies to links: which link each body is welded to.
struct ChainLinks {
    /// `link_of[b]`: index of the nearest jointed ancestor-or-self of body b in the chain.
    link_of: Vec<Option<usize>>,
    /// The jointed body of each link, base to tip.
    link_bodies: Vec<usize>,
    /// The hinge of each link.
    joint_ids: Vec<usize>,
}

/// Bodies to links: each jointed body starts a link and must hang from the previous one (no
/// branches); bodies without a joint are welded to their parent's link.
fn chain_links(model: &Model) -> Result<ChainLinks, MjcfError> {
    let nbody = model.nbody();
    let parent = model.body_parentid();
    let jntnum = model.body_jntnum();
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
                        Some(l) if l + 1 < link_bodies.len() => {
                            body_name(model, link_bodies[l + 1])
                        }
                        None if !link_bodies.is_empty() => body_name(model, link_bodies[0]),
                        _ => "another body".to_string(),
                    };
                    return Err(not_chain(format!(
                        "body '{}' branches off the chain: it and '{}' both hang from '{}'",
                        body_name(model, b),
                        other,
                        link_of[p]
                            .map_or("world".to_string(), |l| body_name(model, link_bodies[l]))
                    )));
                }
                link_of[b] = Some(link_bodies.len());
                link_bodies.push(b);
                joint_ids.push(model.body_jntadr()[b] as usize);
            }
            k => {
                return Err(not_chain(format!(
                    "body '{}' has {k} joints; each link must have exactly one hinge",
                    body_name(model, b)
                )));
            }
        }
    }
    Ok(ChainLinks {
        link_of,
        link_bodies,
        joint_ids,
    })
}

/// Frames: the pose of every body in its link's frame at q = 0, and each link's angle offset.
struct LinkFrames {
    /// Bodies on a link: pose in the link frame. Bodies before the first link (welded to the
    /// world): pose in the world frame, which places the chain's base.
    pose: Vec<Option<Pose>>,
    /// Each link's angle at q = 0 (rad), from its parent's frame and the hinge's `ref`.
    offsets: Vec<f64>,
}

/// Frames: every body's pose in its link's frame (at q = 0), and each link's angle offset; a
/// body orientation that tilts the hinge axis out of the plane is refused.
fn link_frames(
    model: &Model,
    links: &ChainLinks,
    normal: Vector3<f64>,
    plane: &Plane,
) -> Result<LinkFrames, MjcfError> {
    let nbody = model.nbody();
    let parent = model.body_parentid();
    let jntnum = model.body_jntnum();
    let body_pos = model.body_pos();
    let body_quat = model.body_quat();
    let jnt_pos = model.jnt_pos();
    let mut pose: Vec<Option<Pose>> = vec![None; nbody];
    pose[0] = Some(Pose {
        angle: 0.0,
        origin: Vector2::zeros(),
    });
    let mut offsets = vec![0.0; links.link_bodies.len()];
    let qpos0 = model.qpos0();
    let qposadr = model.jnt_qposadr();
    for b in 1..nbody {
        let p = parent[b] as usize;
        let a = angle_about(body_quat[b], normal).ok_or_else(|| {
            not_chain(format!(
                "body '{}' has orientation quat {:?}, which tilts the hinge axis {}; the chain must stay in the {}",
                body_name(model, b),
                body_quat[b],
                axis_label(normal.into()),
                plane.label()
            ))
        })?;
        if jntnum[b] == 1 {
            let l = links.link_of[b].expect("jointed bodies are links");
            let j = links.joint_ids[l];
            // A hinge rotates its body by qpos - qpos0 (MJCF `ref`).
            let parent_angle = pose[p].map_or(0.0, |pp| pp.angle);
            offsets[l] = parent_angle + a - qpos0[qposadr[j] as usize];
            let anchor = jnt_pos[j];
            pose[b] = Some(Pose {
                angle: 0.0,
                origin: -plane.to_plane(anchor),
            });
        } else if let Some(pp) = pose[p] {
            pose[b] = Some(Pose {
                angle: pp.angle + a,
                origin: pp.apply(body_pos[b], plane),
            });
        }
    }
    Ok(LinkFrames { pose, offsets })
}

/// Where the links join: the chain's base in the world, each link's next joint (the tip for
/// the last) in its frame, and the tip site's id.
struct Anchors {
    base: Vector2<f64>,
    next: Vec<Vector2<f64>>,
    tip_site: usize,
}

/// The tip: the base (the first joint's anchor in the world), the next joint of links
/// 1..n-1 in the previous link's frame, and the tip site for the last link, which must lie on
/// the last link; with the site's id.
fn joint_anchors(
    model: &Model,
    links: &ChainLinks,
    frames: &LinkFrames,
    normal: Vector3<f64>,
    plane: &Plane,
    tip_site: &str,
) -> Result<Anchors, MjcfError> {
    let n = links.link_bodies.len();
    let parent = model.body_parentid();
    let body_pos = model.body_pos();
    let body_quat = model.body_quat();
    let jnt_pos = model.jnt_pos();
    let mut next = vec![Vector2::zeros(); n];
    let mut base = Vector2::zeros();
    for l in 0..n {
        let b = links.link_bodies[l];
        let p = parent[b] as usize;
        let pp = frames.pose[p].expect("parent of a link lies on the previous link");
        let anchor = jnt_pos[links.joint_ids[l]];
        // The joint anchor is at body_pos + R(quat) * jnt_pos in the parent body frame.
        let a = angle_about(body_quat[b], normal).unwrap_or(0.0);
        let anchor_in_parent = plane.to_plane(body_pos[b]) + rot2(a) * plane.to_plane(anchor);
        let p_anchor = pp.origin + rot2(pp.angle) * anchor_in_parent;
        if l == 0 {
            base = p_anchor;
        } else {
            next[l - 1] = p_anchor;
        }
    }
    let tip_site = model.id(ObjKind::Site, tip_site)?;
    let site_body = model.site_bodyid()[tip_site] as usize;
    if links.link_of[site_body] != Some(n - 1) {
        return Err(not_chain(format!(
            "end-effector site '{}' is on body '{}', which is not part of the last link '{}'",
            model.name(ObjKind::Site, tip_site).unwrap_or_default(),
            body_name(model, site_body),
            body_name(model, links.link_bodies[n - 1])
        )));
    }
    next[n - 1] = frames.pose[site_body]
        .expect("site body is on the last link")
        .apply(model.site_pos()[tip_site], plane);
    Ok(Anchors {
        base,
        next,
        tip_site,
    })
}

/// Mass properties: each link's mass, centre of mass and inertia about the plane's normal,
/// combining every body welded to it, with its joint's armature and damping.
fn link_params(
    model: &Model,
    links: &ChainLinks,
    frames: &LinkFrames,
    next: &[Vector2<f64>],
    dofs: &[usize],
    normal: Vector3<f64>,
    plane: &Plane,
) -> Vec<LinkParams> {
    let n = links.link_bodies.len();
    let nbody = model.nbody();
    let mass = model.body_mass();
    let ipos = model.body_ipos();
    let iquat = model.body_iquat();
    let inertia = model.body_inertia();
    let mut m_sum = vec![0.0; n];
    let mut mc_sum = vec![Vector2::zeros(); n];
    for b in 1..nbody {
        if let (Some(l), Some(ps)) = (links.link_of[b], frames.pose[b]) {
            m_sum[l] += mass[b];
            mc_sum[l] += mass[b] * ps.apply(ipos[b], plane);
        }
    }
    let mut out = Vec::with_capacity(n);
    for l in 0..n {
        let com = if m_sum[l] > 0.0 {
            mc_sum[l] / m_sum[l]
        } else {
            Vector2::zeros()
        };
        let mut izz = 0.0;
        for b in 1..nbody {
            if let (Some(lb), Some(ps)) = (links.link_of[b], frames.pose[b]) {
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
                let d = ps.apply(ipos[b], plane) - com;
                izz += normal.dot(&(i_body * normal)) + mass[b] * d.norm_squared();
            }
        }
        let dof = dofs[l];
        out.push(LinkParams {
            mass: m_sum[l],
            inertia: izz,
            com: [com.x, com.y],
            next: [next[l].x, next[l].y],
            offset: frames.offsets[l],
            armature: model.dof_armature()[dof],
            // Joint damping is a passive force: `<flag passive="disable"/>` removes it.
            damping: if model.enabled("passive") {
                model.dof_damping()[dof]
            } else {
                0.0
            },
        });
    }
    out
}

/// What MuJoCo simulates at the chain's joints that the analytic model lacks: dry friction,
/// joint stiffness, limits.
fn unmodelled_joint_features(
    model: &Model,
    joint_ids: &[usize],
    dofs: &[usize],
    joints: &[String],
) -> Vec<Unmodelled> {
    let mut unmodelled = Vec::new();
    for (l, &j) in joint_ids.iter().enumerate() {
        let fl = model.dof_frictionloss()[dofs[l]];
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
    unmodelled
}
