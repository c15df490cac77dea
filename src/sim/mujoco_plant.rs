//! [`MujocoPlant`]: MuJoCo as the plant, through the safe wrapper in [`crate::mj`]. MuJoCo ids
//! (bodies, sites, actuators, sensor addresses) stay in here: the loop speaks in links, points
//! and world-frame vectors ([`super::plant::PointForce`]).

use nalgebra::Vector2;

use super::plant::{ForcePoint, Plant, PlantError, PointForce};
use crate::mj::{Data, MjError, Model};
use crate::mjcf::{Actuator, MjcfChain, Plane, tip_marker_body};
use crate::model::VecN;

/// A MuJoCo force sensor at the tip: where its values are and the site whose frame they are in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ForceSensor {
    /// Address of its 3 values in `sensordata`.
    pub adr: usize,
    /// Its site (the values are in this site's frame).
    pub site: usize,
}

/// MuJoCo as the plant.
#[derive(Debug)]
pub struct MujocoPlant<'m, const N: usize> {
    data: Data<'m>,
    qpos_adr: [usize; N],
    dofs: [usize; N],
    /// (actuator, 1 / (gear · gain)) per joint.
    actuators: [(usize, f64); N],
    /// The jointless body whose centre of mass is the tip, if the model has one.
    tip_marker: Option<usize>,
    /// (link, point in the link frame, body) for every arm body: forces at a body's centre of
    /// mass go to `xfrc_applied`, which MuJoCo applies there.
    coms: Vec<(usize, [f64; 2], usize)>,
    sensor: Option<ForceSensor>,
    /// The chain's plane: forces come in its coordinates and go to MuJoCo in the world's.
    plane: Plane,
    /// Each joint's actuator, for the torque MuJoCo applies from a control.
    rules: Vec<Option<Actuator>>,
    /// False with `<flag actuation="disable"/>`: MuJoCo applies no actuator force.
    actuation: bool,
}

impl<'m, const N: usize> MujocoPlant<'m, N> {
    /// Data for `model` in state (q, q̇), controls and applied forces zero.
    ///
    /// # Errors
    /// MuJoCo allocation errors, or a forward pass that fails at the initial state.
    pub fn new(
        model: &'m Model,
        chain: &MjcfChain,
        q: &VecN<N>,
        qd: &VecN<N>,
    ) -> Result<Self, MjError> {
        let mut data = Data::new(model)?;
        let qpos_adr = std::array::from_fn(|l| model.jnt_qposadr()[chain.joint_ids[l]] as usize);
        let dofs = std::array::from_fn(|l| chain.dofs[l]);
        let actuators = std::array::from_fn(|l| match &chain.actuators[l] {
            Some(a) => (a.id, 1.0 / a.torque_per_ctrl()),
            // Scenario resolution refuses such models; keep the type total anyway.
            None => (0, 0.0),
        });
        for l in 0..N {
            data.qpos_mut()[qpos_adr[l]] = q[l];
            data.qvel_mut()[dofs[l]] = qd[l];
        }
        data.forward()?;
        let coms = chain
            .body_com
            .iter()
            .enumerate()
            .filter_map(|(b, c)| c.map(|(l, p)| (l, p, b)))
            .collect();
        Ok(MujocoPlant {
            data,
            qpos_adr,
            dofs,
            actuators,
            tip_marker: tip_marker_body(model, chain),
            coms,
            sensor: None,
            plane: chain.plane,
            rules: chain.actuators.clone(),
            actuation: model.enabled("actuation"),
        })
    }

    /// Reads the tip force from this MuJoCo force sensor (see [`Plant::tip_force_sensor`]).
    pub fn with_sensor(mut self, sensor: Option<ForceSensor>) -> Self {
        self.sensor = sensor;
        self
    }

    /// The MuJoCo data (e.g. for sensors).
    pub fn data(&self) -> &Data<'m> {
        &self.data
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.data.time()
    }
}

/// The body whose `xfrc_applied` acts at `at`: the tip marker, or the body whose centre of
/// mass is that point of the link (`coms`: link, point, body).
fn body_at(
    coms: &[(usize, [f64; 2], usize)],
    tip_marker: Option<usize>,
    at: &ForcePoint,
) -> Option<usize> {
    match at {
        ForcePoint::Tip => tip_marker,
        ForcePoint::Link { link, point } => coms
            .iter()
            .find(|(l, p, _)| l == link && p[0] == point.x && p[1] == point.y)
            .map(|c| c.2),
    }
}

impl<const N: usize> Plant<N> for MujocoPlant<'_, N> {
    fn q(&self) -> VecN<N> {
        let qpos = self.data.qpos();
        VecN::<N>::from_fn(|l, _| qpos[self.qpos_adr[l]])
    }

    fn qd(&self) -> VecN<N> {
        let qvel = self.data.qvel();
        VecN::<N>::from_fn(|l, _| qvel[self.dofs[l]])
    }

    fn set_torque(&mut self, tau: &VecN<N>) {
        let ctrl = self.data.ctrl_mut();
        for l in 0..N {
            let (a, inv_gear) = self.actuators[l];
            ctrl[a] = tau[l] * inv_gear;
        }
    }

    fn applied_torque(&mut self) -> Result<VecN<N>, PlantError> {
        // What MuJoCo's actuation stage makes of the controls just written (ctrl clamped to
        // ctrlrange, force to forcerange, times the gear): qfrc_actuator, bit for bit
        // (tests/plant/actuators.rs); mj_step applies it from the same ctrl at every stage.
        // With actuation disabled mj_fwdActuation zeroes qfrc_actuator: nothing is applied.
        if !self.actuation {
            return Ok(VecN::<N>::zeros());
        }
        let ctrl = self.data.ctrl();
        Ok(VecN::<N>::from_fn(|l, _| {
            self.rules[l]
                .as_ref()
                .map_or(0.0, |a| a.joint_torque(ctrl[self.actuators[l].0]))
        }))
    }

    fn set_forces(&mut self, forces: &[PointForce]) -> Result<(), PlantError> {
        // xfrc_applied persists across steps; this plant owns it, so clear every body it may
        // have written. Every force goes through xfrc_applied, which MuJoCo applies at the
        // body's centre of mass at every RK4 stage, as the analytic plant does; a tip force
        // therefore needs a body at the tip, which `mjcf::load_with_tip_body` (the scenario's
        // loader) adds when the file has none. There is no second path through mj_applyFT:
        // it would hold the generalized force of q_k over the step, a different discretisation
        // (issue 10).
        // One view of the array for the whole call (this runs at every physics step).
        let xfrc = self.data.xfrc_applied_mut();
        for &(_, _, b) in &self.coms {
            xfrc[b] = [0.0; 6];
        }
        if let Some(b) = self.tip_marker {
            xfrc[b] = [0.0; 6];
        }
        for f in forces {
            let b = body_at(&self.coms, self.tip_marker, &f.at)
                .ok_or(PlantError::NoBodyAt { at: f.at })?;
            let w = self.plane.to_world(f.force);
            let row = &mut xfrc[b];
            row[0] += w[0];
            row[1] += w[1];
            row[2] += w[2];
        }
        Ok(())
    }

    fn step(&mut self) -> Result<(), PlantError> {
        Ok(self.data.step()?)
    }

    fn tip_force_sensor(&mut self) -> Result<Vector2<f64>, PlantError> {
        let sensor = self.sensor.ok_or(PlantError::NoSensor)?;
        // After mj_step the sensors describe the state before the step (or the last RK4 stage):
        // recompute everything at the current state, with the torques of the previous tick, the
        // way a real sensor samples. This does not change the integrator `step` uses.
        self.data.forward()?;
        let s = &self.data.sensordata()[sensor.adr..sensor.adr + 3];
        let r = self.data.site_xmat()[sensor.site];
        // Force of the parent on the sensor body, in the site frame (row-major R: world ← site).
        let world = [
            r[0] * s[0] + r[1] * s[1] + r[2] * s[2],
            r[3] * s[0] + r[4] * s[1] + r[5] * s[2],
            r[6] * s[0] + r[7] * s[1] + r[8] * s[2],
        ];
        // The sensor body is a massless marker in static balance, so the contact force on the
        // robot is the opposite of what its parent holds it with.
        Ok(-self.plane.to_plane(world))
    }
}
