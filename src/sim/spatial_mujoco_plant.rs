//! [`SpatialMujocoPlant`]: MuJoCo as a spatial plant ([`SpatialPlant`]), through the safe
//! wrapper in [`crate::mj`]: the arm's hinge chain ([`SpatialArm`], from the world or a fixed
//! base body to the tip site, as `cosim inspect --spatial` reads it) inside a scene that may
//! hold other bodies, which MuJoCo simulates and this plant leaves alone. MuJoCo ids stay in
//! here; the loop speaks in links, points and world-frame wrenches ([`SpatialLoad`]).
//!
//! # Joint torques
//! As the planar [`super::MujocoPlant`]: through each hinge's actuator (`ctrl = τ / (gear ·
//! gain)`; MuJoCo clamps to `ctrlrange` and `forcerange`, and [`Plant::applied_torque`] says
//! what it let through, [`crate::mjcf::Actuator::joint_torque`]) when every hinge has one
//! usable actuator, or through `qfrc_applied` (an ideal torque source, unclamped) when the
//! model has no actuator at all ([`TorqueInput`]). A model with actuators on some hinges only
//! is refused, with every problem named.
//!
//! # Loads
//! Every load goes through `xfrc_applied`, which MuJoCo applies at a body's centre of mass
//! (`xipos`) and re-evaluates at every RK4 stage:
//! - at the tip site, on the massless tip body [`crate::mjcf::load_spatial_plant`] adds (its
//!   centre of mass is the site): exact at every stage, as the analytic plant applies it;
//! - at a point of a link that is the centre of mass of one of the link's bodies: straight
//!   into that body's row, exact likewise;
//! - at any other point p of a link (or at the tip of a model without a tip body): on the
//!   link's jointed body with the moment transferred to its centre of mass c,
//!   `[f; m + (p − c) × f]`, recomputed from MuJoCo's kinematics of the current state before
//!   every physics step. Within a step the moment is held while the RK4 stages move the
//!   body; the analytic plant moves the point with every stage. Under Euler and implicit,
//!   which evaluate forces once at the start of the step, the lever of the current state is
//!   exactly what the analytic plant uses. Under RK4 the lever of the current state would be
//!   a first-order (O(dt)) difference; the lever is taken instead where the body's rotation
//!   ω carries it by mid-step, `r + (dt/2) ω × r`, the mean over RK4's stages (weights 1/6,
//!   1/3, 1/3, 1/6 at s = 0, dt/2, dt/2, dt), which leaves an O(dt²) difference.
//!   `tests/spatial/mujoco_plant.rs` measures both.
//!
//! `xfrc_applied` persists across steps in MuJoCo: this plant owns the rows of the arm's
//! bodies and rewrites them all on every [`SpatialPlant::set_loads`]; rows of bodies off the
//! arm are never touched.
//!
//! # The tip wrench sensor
//! MuJoCo's `<force>` and `<torque>` sensors on a site of a massless, childless body welded to
//! the last link ([`crate::mjcf::FtSensor`]): they report the wrench the parent (the arm)
//! exerts on that body in the site frame, the moment about the site. The body is massless, so
//! that wrench balances what else acts on it: the wrench ON the robot at the tip is its
//! negative, rotated to the world and its moment moved to the tip site,
//! `f = −R f_s`, `m = −R m_s + (p_s − p_tip) × f`.

use nalgebra::{Matrix3, Vector2, Vector3, Vector6};

use super::plant::{Plant, PlantError, PointForce};
use super::spatial_plant::{SpatialLoad, SpatialPlant, SpatialPoint};
use crate::mj::{Data, Integrator, MjError, Model, ObjKind};
use crate::mjcf::{Actuator, FtSensor, SpatialArm, tip_ft_sensor};
use crate::model::VecN;

/// How the plant applies joint torques.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TorqueInput {
    /// Through each hinge's actuator (`ctrl`), with MuJoCo's control and force limits.
    Actuators,
    /// Through `qfrc_applied`: an ideal torque source (the model has no actuators, or
    /// MuJoCo's actuation is disabled: [`SpatialMujocoPlant::with_ideal_torques`]).
    Applied,
}

/// Why a [`SpatialMujocoPlant`] could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SpatialPlantSetupError {
    /// MuJoCo failed (allocation, or the forward pass at the initial state).
    #[error(transparent)]
    Mj(#[from] MjError),
    /// The arm has another number of hinges than the plant's `N`.
    #[error("the arm has {got} hinges but the plant was built for N = {n}")]
    Size {
        /// Hinges of the arm.
        got: usize,
        /// The plant's size.
        n: usize,
    },
    /// Some hinges have a usable actuator and some do not: neither input drives them all.
    #[error(
        "the arm's hinges cannot all be driven: {}; expected one <motor> per hinge (or no actuator at all, or the scenario's \"plant\": {{\"actuators\": \"ideal\"}}, for ideal torques through qfrc_applied)",
        .problems.join("; ")
    )]
    Actuators {
        /// Every problem, naming the hinge or actuator.
        problems: Vec<String>,
    },
    /// Ideal torques were asked for while MuJoCo's actuators still act.
    #[error(
        "ideal torques through qfrc_applied need MuJoCo's actuation disabled (the model's {nu} actuator(s) would act as well)"
    )]
    ActuationOn {
        /// The model's actuators.
        nu: usize,
    },
}

/// Loads held without allocating (more only cost an allocation).
const RESERVED_LOADS: usize = 8;

/// A load whose point is not a body's centre of mass: applied to `body` with the moment moved
/// to its centre of mass before every step.
#[derive(Debug, Clone, Copy)]
struct Transferred {
    body: usize,
    /// The point in the body's frame, m.
    local: Vector3<f64>,
    force: Vector3<f64>,
    torque: Vector3<f64>,
}

/// MuJoCo as a spatial plant; see the module docs.
#[derive(Debug)]
pub struct SpatialMujocoPlant<'m, const N: usize> {
    data: Data<'m>,
    qpos_adr: [usize; N],
    dofs: [usize; N],
    input: TorqueInput,
    /// (actuator, 1 / (gear · gain)) per hinge (with [`TorqueInput::Actuators`]).
    actuators: [(usize, f64); N],
    /// Each hinge's actuator, for the torque MuJoCo applies from a control.
    rules: Vec<Option<Actuator>>,
    /// False with `<flag actuation="disable"/>`: MuJoCo applies no actuator force.
    actuation: bool,
    /// The jointed body of each link (its frame is the link frame).
    link_bodies: [usize; N],
    /// Every body of the arm: the `xfrc_applied` rows this plant owns.
    owned: Vec<usize>,
    /// (link, centre of mass in the link frame, body) of every arm body with mass or the tip
    /// body: loads exactly there go straight to the body's row.
    coms: Vec<(usize, Vector3<f64>, usize)>,
    /// The body whose centre of mass is the tip site, if any.
    tip_body: Option<usize>,
    /// The tip site, its body and its position in that body's frame.
    tip_site: usize,
    tip_site_body: usize,
    tip_site_local: Vector3<f64>,
    sensor: Option<FtSensor>,
    /// Loads at a body's centre of mass: (body, `[f; m]`).
    direct: Vec<(usize, [f64; 6])>,
    transferred: Vec<Transferred>,
    /// How far ahead (s) the lever of a transferred moment is taken: dt/2 under RK4 (the mean
    /// over its stages), 0 under Euler and implicit (which evaluate the force once, at the
    /// start of the step, as the analytic plant does).
    lever_lead: f64,
}

/// Tolerance for "this point is that body's centre of mass": both come from the same compiled
/// numbers (the tip body sits on the site bit for bit), so a genuine match is exact to
/// round-off of one frame composition.
const SAME_POINT: f64 = 1e-12;

impl<'m, const N: usize> SpatialMujocoPlant<'m, N> {
    /// Data for `model` (whose arm `arm` is, read by [`crate::mjcf::spatial_from_mjcf`] from
    /// this same model) in state (q, q̇), torques and loads zero; every other joint of the scene
    /// at its default (`qpos0`, at rest).
    ///
    /// # Errors
    /// [`SpatialPlantSetupError`].
    pub fn new(
        model: &'m Model,
        arm: &SpatialArm,
        q: &VecN<N>,
        qd: &VecN<N>,
    ) -> Result<Self, SpatialPlantSetupError> {
        let input = if arm.actuator_problems.is_empty() && arm.actuators.iter().all(Option::is_some)
        {
            TorqueInput::Actuators
        } else if model.nu() == 0 {
            TorqueInput::Applied
        } else {
            return Err(SpatialPlantSetupError::Actuators {
                problems: arm.actuator_problems.clone(),
            });
        };
        Self::build(model, arm, q, qd, input)
    }

    /// As [`SpatialMujocoPlant::new`], the torques applied as an ideal source through
    /// `qfrc_applied` whatever actuators the model has: for a model whose actuators the harness
    /// cannot drive (the position servos of MuJoCo Menagerie's arms), once MuJoCo's actuation
    /// is disabled in memory (`Model::set_enabled("actuation", false)`), so that the servos
    /// apply nothing.
    ///
    /// # Errors
    /// [`SpatialPlantSetupError::ActuationOn`] when the model has actuators and actuation is
    /// on; otherwise as [`SpatialMujocoPlant::new`].
    pub fn with_ideal_torques(
        model: &'m Model,
        arm: &SpatialArm,
        q: &VecN<N>,
        qd: &VecN<N>,
    ) -> Result<Self, SpatialPlantSetupError> {
        if model.nu() > 0 && model.enabled("actuation") {
            return Err(SpatialPlantSetupError::ActuationOn { nu: model.nu() });
        }
        Self::build(model, arm, q, qd, TorqueInput::Applied)
    }

    fn build(
        model: &'m Model,
        arm: &SpatialArm,
        q: &VecN<N>,
        qd: &VecN<N>,
        input: TorqueInput,
    ) -> Result<Self, SpatialPlantSetupError> {
        let got = arm.params.links.len();
        if got != N || arm.qpos.len() != N || arm.dofs.len() != N {
            return Err(SpatialPlantSetupError::Size { got, n: N });
        }
        let mut data = Data::new(model)?;
        let qpos_adr: [usize; N] = std::array::from_fn(|l| arm.qpos[l]);
        let dofs: [usize; N] = std::array::from_fn(|l| arm.dofs[l]);
        let actuators = std::array::from_fn(|l| match &arm.actuators[l] {
            Some(a) => (a.id, 1.0 / a.torque_per_ctrl()),
            None => (0, 0.0),
        });
        for l in 0..N {
            data.qpos_mut()[qpos_adr[l]] = q[l];
            data.qvel_mut()[dofs[l]] = qd[l];
        }
        data.forward()?;
        let last = N - 1;
        let tip = Vector3::from(arm.params.tip.pos);
        let com_in_link = |b: &crate::mjcf::ArmBody| {
            b.pos_in_link + b.rot_in_link * Vector3::from(model.body_ipos()[b.body])
        };
        let tip_body = arm
            .bodies
            .iter()
            .find(|b| {
                b.link == last
                    && model.body_jntnum()[b.body] == 0
                    && (com_in_link(b) - tip).amax() < SAME_POINT
            })
            .map(|b| b.body);
        let coms = arm
            .bodies
            .iter()
            .filter(|b| model.body_mass()[b.body] > 0.0 || Some(b.body) == tip_body)
            .map(|b| (b.link, com_in_link(b), b.body))
            .collect();
        let tip_site_body = model.site_bodyid()[arm.tip_site] as usize;
        let sensor = tip_ft_sensor(model, arm).filter(|_| model.enabled("sensor"));
        Ok(SpatialMujocoPlant {
            data,
            qpos_adr,
            dofs,
            input,
            actuators,
            rules: arm.actuators.clone(),
            actuation: model.enabled("actuation"),
            link_bodies: std::array::from_fn(|l| arm.link_bodies[l]),
            owned: arm.bodies.iter().map(|b| b.body).collect(),
            coms,
            tip_body,
            tip_site: arm.tip_site,
            tip_site_body,
            tip_site_local: Vector3::from(model.site_pos()[arm.tip_site]),
            sensor,
            direct: Vec::with_capacity(RESERVED_LOADS),
            transferred: Vec::with_capacity(RESERVED_LOADS),
            lever_lead: if model.integrator() == Integrator::Rk4 {
                0.5 * model.timestep()
            } else {
                0.0
            },
        })
    }

    /// How joint torques reach the joints.
    pub fn torque_input(&self) -> TorqueInput {
        self.input
    }

    /// The tip force-torque sensor read by [`SpatialPlant::tip_wrench_sensor`], if the model
    /// has one (and sensors are enabled).
    pub fn sensor(&self) -> Option<FtSensor> {
        self.sensor
    }

    /// Whether tip loads act on a body whose centre of mass is the tip (exact at every RK4
    /// stage) rather than through a transferred moment.
    pub fn has_tip_body(&self) -> bool {
        self.tip_body.is_some()
    }

    /// The MuJoCo data (e.g. for other bodies of the scene).
    pub fn data(&self) -> &Data<'m> {
        &self.data
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.data.time()
    }

    /// The body whose centre of mass is the link point (link frame), if there is one.
    fn body_at(&self, link: usize, point: &Vector3<f64>) -> Option<usize> {
        self.coms
            .iter()
            .find(|(l, c, _)| *l == link && (c - point).amax() < SAME_POINT)
            .map(|c| c.2)
    }

    /// Rewrites every owned `xfrc_applied` row from the loads; the transferred moments from
    /// MuJoCo's kinematics of the current state (refreshed here).
    fn write_rows(&mut self) -> Result<(), MjError> {
        if !self.transferred.is_empty() {
            // After mj_step the poses describe the last RK4 stage, not the current state.
            if self.lever_lead > 0.0 {
                self.data.kinematics_and_velocities()?;
            } else {
                self.data.kinematics()?;
            }
        }
        let rows = self.data.xfrc_applied_mut();
        for &b in &self.owned {
            rows[b] = [0.0; 6];
        }
        for &(b, w) in &self.direct {
            for (r, v) in rows[b].iter_mut().zip(w) {
                *r += v;
            }
        }
        for k in 0..self.transferred.len() {
            let t = self.transferred[k];
            let r = self.data.xmat()[t.body];
            let rot = Matrix3::from_row_slice(&r);
            let p = Vector3::from(self.data.xpos()[t.body]) + rot * t.local;
            let c = Vector3::from(self.data.xipos()[t.body]);
            let mut lever = p - c;
            if self.lever_lead > 0.0 {
                let v = self.data.object_velocity(ObjKind::Body, t.body, false)?;
                lever += Vector3::new(v[0], v[1], v[2]).cross(&lever) * self.lever_lead;
            }
            let m = t.torque + lever.cross(&t.force);
            let row = &mut self.data.xfrc_applied_mut()[t.body];
            for i in 0..3 {
                row[i] += t.force[i];
                row[i + 3] += m[i];
            }
        }
        Ok(())
    }
}

impl<const N: usize> SpatialPlant<N> for SpatialMujocoPlant<'_, N> {
    fn set_loads(&mut self, loads: &[SpatialLoad]) -> Result<(), PlantError> {
        self.direct.clear();
        self.transferred.clear();
        for l in loads {
            let w = [
                l.force.x, l.force.y, l.force.z, l.torque.x, l.torque.y, l.torque.z,
            ];
            let (body, local) = match l.at {
                SpatialPoint::Tip => match self.tip_body {
                    Some(b) => {
                        self.direct.push((b, w));
                        continue;
                    }
                    None => (self.tip_site_body, self.tip_site_local),
                },
                SpatialPoint::Link { link, point } => {
                    if link >= N {
                        return Err(PlantError::NoLink { link, links: N });
                    }
                    if let Some(b) = self.body_at(link, &point) {
                        self.direct.push((b, w));
                        continue;
                    }
                    (self.link_bodies[link], point)
                }
            };
            self.transferred.push(Transferred {
                body,
                local,
                force: l.force,
                torque: l.torque,
            });
        }
        Ok(self.write_rows()?)
    }

    fn tip_wrench_sensor(&mut self) -> Result<Vector6<f64>, PlantError> {
        let s = self.sensor.ok_or(PlantError::NoSensor)?;
        // After mj_step the sensors describe the state before the step (or the last RK4
        // stage): recompute at the current state, with the torques and loads of the previous
        // tick, the way a real sensor samples. This does not change what `step` integrates.
        self.data.forward()?;
        let d = &self.data;
        let rot = Matrix3::from_row_slice(&d.site_xmat()[s.site]);
        let read = |adr: usize| Vector3::from_column_slice(&d.sensordata()[adr..adr + 3]);
        let force = -(rot * read(s.force_adr));
        let at_sensor = -(rot * read(s.torque_adr));
        let lever =
            Vector3::from(d.site_xpos()[s.site]) - Vector3::from(d.site_xpos()[self.tip_site]);
        let moment = at_sensor + lever.cross(&force);
        Ok(Vector6::new(
            force.x, force.y, force.z, moment.x, moment.y, moment.z,
        ))
    }
}

impl<const N: usize> Plant<N> for SpatialMujocoPlant<'_, N> {
    fn q(&self) -> VecN<N> {
        let qpos = self.data.qpos();
        VecN::<N>::from_fn(|l, _| qpos[self.qpos_adr[l]])
    }

    fn qd(&self) -> VecN<N> {
        let qvel = self.data.qvel();
        VecN::<N>::from_fn(|l, _| qvel[self.dofs[l]])
    }

    fn set_torque(&mut self, tau: &VecN<N>) {
        match self.input {
            TorqueInput::Actuators => {
                let ctrl = self.data.ctrl_mut();
                for l in 0..N {
                    let (a, inv_gear) = self.actuators[l];
                    ctrl[a] = tau[l] * inv_gear;
                }
            }
            TorqueInput::Applied => {
                let q = self.data.qfrc_applied_mut();
                for l in 0..N {
                    q[self.dofs[l]] = tau[l];
                }
            }
        }
    }

    fn applied_torque(&mut self) -> Result<VecN<N>, PlantError> {
        match self.input {
            TorqueInput::Applied => {
                let q = self.data.qfrc_applied();
                Ok(VecN::<N>::from_fn(|l, _| q[self.dofs[l]]))
            }
            // As the planar plant: what MuJoCo's actuation stage makes of the controls (ctrl
            // clamped to ctrlrange, force to forcerange, times the gear); nothing with
            // actuation disabled.
            TorqueInput::Actuators if !self.actuation => Ok(VecN::<N>::zeros()),
            TorqueInput::Actuators => {
                let ctrl = self.data.ctrl();
                Ok(VecN::<N>::from_fn(|l, _| {
                    self.rules[l]
                        .as_ref()
                        .map_or(0.0, |a| a.joint_torque(ctrl[self.actuators[l].0]))
                }))
            }
        }
    }

    fn set_forces(&mut self, forces: &[PointForce]) -> Result<(), PlantError> {
        match forces.first() {
            None => SpatialPlant::set_loads(self, &[]),
            Some(f) => Err(PlantError::NotPlanar { at: Some(f.at) }),
        }
    }

    fn step(&mut self) -> Result<(), PlantError> {
        if !self.transferred.is_empty() {
            self.write_rows()?;
        }
        Ok(self.data.step()?)
    }

    fn tip_force_sensor(&mut self) -> Result<Vector2<f64>, PlantError> {
        Err(PlantError::NotPlanar { at: None })
    }
}
