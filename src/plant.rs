//! The plant side of the loop: MuJoCo (the real physics engine) or, for comparison, the
//! analytic model integrated with RK4. Both take joint torques and external forces and report
//! joint angles and velocities, so the same controller and loop drive either.

use nalgebra::Vector2;

use crate::analytic::{PlanarChain, State, VecN, rk4_step};
use crate::mj::{Data, MjError, Model};
use crate::mjcf::MjcfChain;
use crate::scenario::{ForceSensor, ResolvedForce};

/// Why a plant step failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlantError {
    /// MuJoCo reported an error or an instability (it then resets its state).
    #[error(transparent)]
    Mj(#[from] MjError),
    /// The analytic plant's mass matrix stopped being positive definite (a NaN state).
    #[error("analytic plant: the mass matrix is not positive definite (non-finite state)")]
    Analytic,
}

/// A simulated arm the loop can drive.
pub trait Plant<const N: usize> {
    /// Joint angles (rad), chain order.
    fn q(&self) -> VecN<N>;
    /// Joint velocities (rad/s), chain order.
    fn qd(&self) -> VecN<N>;
    /// Joint torques (N m) held until changed.
    fn set_torque(&mut self, tau: &VecN<N>);
    /// External forces for the next physics step, one per resolved force, world frame (N).
    ///
    /// # Errors
    /// A MuJoCo error while refreshing kinematics (tip forces without a marker body).
    fn set_forces(
        &mut self,
        forces: &[ResolvedForce],
        values: &[Vector2<f64>],
    ) -> Result<(), PlantError>;
    /// Advances one physics step.
    ///
    /// # Errors
    /// See [`PlantError`].
    fn step(&mut self) -> Result<(), PlantError>;

    /// The tip force on the robot (N, world frame) as a force sensor at the tip measures it at
    /// the current state.
    ///
    /// # Errors
    /// A MuJoCo error while refreshing the sensor.
    fn tip_force_sensor(&mut self, sensor: ForceSensor) -> Result<Vector2<f64>, PlantError>;
}

/// MuJoCo as the plant.
#[derive(Debug)]
pub struct MujocoPlant<'m, const N: usize> {
    data: Data<'m>,
    qpos_adr: [usize; N],
    dofs: [usize; N],
    /// (actuator, 1 / gear) per joint.
    actuators: [(usize, f64); N],
    tip_site: usize,
    tip_body: usize,
}

impl<'m, const N: usize> MujocoPlant<'m, N> {
    /// Data for `model` in state (q, q̇), controls and applied forces zero.
    ///
    /// # Errors
    /// MuJoCo allocation errors, a chain without a motor on every joint, or a forward pass
    /// that fails at the initial state.
    pub fn new(
        model: &'m Model,
        chain: &MjcfChain,
        q: &VecN<N>,
        qd: &VecN<N>,
    ) -> Result<Self, MjError> {
        let mut data = Data::new(model)?;
        let qpos_adr = std::array::from_fn(|l| model.jnt_qposadr()[chain.joint_ids[l]] as usize);
        let dofs = std::array::from_fn(|l| chain.dofs[l]);
        let actuators = std::array::from_fn(|l| match chain.actuators[l] {
            Some((a, gear)) => (a, 1.0 / gear),
            // Resolve() refuses such models; keep the type total anyway.
            None => (0, 0.0),
        });
        for l in 0..N {
            data.qpos_mut()[qpos_adr[l]] = q[l];
            data.qvel_mut()[dofs[l]] = qd[l];
        }
        data.forward()?;
        Ok(MujocoPlant {
            data,
            qpos_adr,
            dofs,
            actuators,
            tip_site: chain.tip_site,
            tip_body: model.site_bodyid()[chain.tip_site] as usize,
        })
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

    fn set_forces(
        &mut self,
        forces: &[ResolvedForce],
        values: &[Vector2<f64>],
    ) -> Result<(), PlantError> {
        // xfrc_applied and qfrc_applied persist across steps: clear what this loop owns first.
        for f in forces {
            if let Some(b) = f.body {
                self.data.xfrc_applied_mut()[b] = [0.0; 6];
            }
        }
        let mut needs_ft = false;
        for (f, v) in forces.iter().zip(values) {
            match f.body {
                Some(b) => {
                    let row = &mut self.data.xfrc_applied_mut()[b];
                    row[0] += v.x;
                    row[1] += v.y;
                }
                None => needs_ft = true,
            }
        }
        if needs_ft {
            // No marker body at the tip: apply the force at the tip site as a generalized force,
            // which needs the tip's position at the current state (after mj_step the derived
            // quantities describe the state before the step). Held constant over the step.
            self.data.kinematics()?;
            self.data
                .qfrc_applied_mut()
                .iter_mut()
                .for_each(|x| *x = 0.0);
            let p = self.data.site_xpos()[self.tip_site];
            for (f, v) in forces.iter().zip(values) {
                if f.body.is_none() {
                    self.data
                        .apply_ft(self.tip_body, p, [v.x, v.y, 0.0], [0.0; 3])?;
                }
            }
        }
        Ok(())
    }

    fn step(&mut self) -> Result<(), PlantError> {
        Ok(self.data.step()?)
    }

    fn tip_force_sensor(&mut self, sensor: ForceSensor) -> Result<Vector2<f64>, PlantError> {
        // After mj_step the sensors describe the state before the step (or the last RK4 stage):
        // recompute everything at the current state, with the torques of the previous tick, the
        // way a real sensor samples. This does not change the integrator `step` uses.
        self.data.forward()?;
        let s = &self.data.sensordata()[sensor.adr..sensor.adr + 3];
        let r = self.data.site_xmat()[sensor.site];
        // Force of the parent on the sensor body, in the site frame (row-major R: world ← site).
        let fx = r[0] * s[0] + r[1] * s[1] + r[2] * s[2];
        let fy = r[3] * s[0] + r[4] * s[1] + r[5] * s[2];
        // The sensor body is a massless marker in static balance, so the contact force on the
        // robot is the opposite of what its parent holds it with.
        Ok(-Vector2::new(fx, fy))
    }
}

/// The analytic model as the plant (RK4 at the physics step). Forces at the tip act at every
/// RK4 stage (as MuJoCo applies `xfrc_applied`); forces elsewhere enter as a generalized force
/// frozen over the step. It lacks whatever the analytic model lacks (dry friction, contacts).
#[derive(Debug, Clone)]
pub struct AnalyticPlant<const N: usize> {
    chain: PlanarChain<N>,
    state: State<N>,
    tau: VecN<N>,
    tau_ext: VecN<N>,
    f_tip: Vector2<f64>,
    dt: f64,
}

impl<const N: usize> AnalyticPlant<N> {
    /// The analytic plant in state (q, q̇).
    pub fn new(chain: PlanarChain<N>, q: &VecN<N>, qd: &VecN<N>, dt: f64) -> Self {
        AnalyticPlant {
            chain,
            state: State { q: *q, qd: *qd },
            tau: VecN::<N>::zeros(),
            tau_ext: VecN::<N>::zeros(),
            f_tip: Vector2::zeros(),
            dt,
        }
    }
}

impl<const N: usize> Plant<N> for AnalyticPlant<N> {
    fn q(&self) -> VecN<N> {
        self.state.q
    }

    fn qd(&self) -> VecN<N> {
        self.state.qd
    }

    fn set_torque(&mut self, tau: &VecN<N>) {
        self.tau = *tau;
    }

    fn set_forces(
        &mut self,
        forces: &[ResolvedForce],
        values: &[Vector2<f64>],
    ) -> Result<(), PlantError> {
        self.f_tip = Vector2::zeros();
        self.tau_ext = VecN::<N>::zeros();
        for (f, v) in forces.iter().zip(values) {
            if f.at_tip {
                self.f_tip += v;
            } else {
                let (link, p) = f.link_point;
                let j = self
                    .chain
                    .point_jacobian(link, Vector2::from(p), &self.state.q);
                self.tau_ext += j.transpose() * v;
            }
        }
        Ok(())
    }

    fn tip_force_sensor(&mut self, _sensor: ForceSensor) -> Result<Vector2<f64>, PlantError> {
        // No contacts on the analytic plant: the only tip force is the applied one.
        Ok(self.f_tip)
    }

    fn step(&mut self) -> Result<(), PlantError> {
        let tau = self.tau + self.tau_ext;
        self.state = rk4_step(&self.chain, &self.state, self.dt, &tau, &self.f_tip)
            .ok_or(PlantError::Analytic)?;
        Ok(())
    }
}
