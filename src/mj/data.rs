//! [`Data`]: an owned `mjData` tied to its [`Model`].
//!
//! # The error guard and the poison flag
//! Every MuJoCo call that is handed this `mjData` runs inside `Data::guarded`: it refuses a
//! poisoned data with [`MjError::Poisoned`], catches an engine error (`mju_error` unwinding from
//! `handlers::on_error`) as [`MjError::Engine`], poisons the data (the unwind skipped MuJoCo's
//! `mjFREESTACK`, so `pstack` is left raised and the outputs half written), and turns warnings
//! into [`MjError::Warning`]. The two calls outside it are `mj_resetData` in [`Data::reset`],
//! which has no error path and is the way out of the poisoned state, and `mj_fullM` in
//! [`Data::mass_matrix_into`], which is not given the data at all (only the model and `qM`)
//! and has no error path; that method checks the poison flag itself. Which methods check and
//! why the slice accessors do not is listed in the `crate::mj` docs, under "Errors".

use std::ptr::NonNull;

use super::model::{Model, ObjKind};
use super::{MjError, handlers, sys};

/// Simulation state and workspace for one model. Borrowing the model makes it impossible for the
/// data to outlive it.
#[derive(Debug)]
pub struct Data<'m> {
    raw: NonNull<sys::mjData>,
    model: &'m Model,
    poisoned: bool,
}

// SAFETY: the data is exclusively owned, it only refers to its model (which is `Sync`), and
// MuJoCo keeps no thread-affine state in it; moving it to another thread is sound. It is not
// `Sync`: even read-only MuJoCo queries use the data's internal stack.
unsafe impl Send for Data<'_> {}

impl Drop for Data<'_> {
    fn drop(&mut self) {
        // SAFETY: `raw` came from `mj_makeData`, is owned by this value alone and freed once.
        unsafe { sys::mj_deleteData(self.raw.as_ptr()) }
    }
}

const WARNING_NAMES: [&str; sys::mjNWARNING as usize] = [
    "INERTIA",
    "CONTACTFULL",
    "CNSTRFULL",
    "VGEOMFULL",
    "BADQPOS",
    "BADQVEL",
    "BADQACC",
    "BADCTRL",
];

/// Slices over `mjData` arrays; each length is written once, next to the field.
macro_rules! data_arrays {
    ($( $(#[$doc:meta])* $field:ident, $field_mut:ident : $elem:ty, $count:ident; )*) => {
        impl Data<'_> {
            $(
                $(#[$doc])*
                pub fn $field(&self) -> &[$elem] {
                    let n = self.model.$count();
                    // SAFETY: `mj_makeData` allocates `$field` with `$count` rows of the layout
                    // `$elem`, and it lives as long as the data borrowed here.
                    unsafe { std::slice::from_raw_parts(self.d().$field as *const $elem, n) }
                }
                /// Mutable view of the same array.
                pub fn $field_mut(&mut self) -> &mut [$elem] {
                    let n = self.model.$count();
                    // SAFETY: as above; `&mut self` makes the access exclusive.
                    unsafe { std::slice::from_raw_parts_mut(self.d_mut().$field as *mut $elem, n) }
                }
            )*
        }
    };
}

data_arrays! {
    /// Joint positions (rad for hinges).
    qpos, qpos_mut: f64, nq;
    /// Joint velocities (rad/s).
    qvel, qvel_mut: f64, nv;
    /// Joint accelerations (rad/s²); input of [`Data::inverse`].
    qacc, qacc_mut: f64, nv;
    /// Actuator controls (N m for the shipped torque motors).
    ctrl, ctrl_mut: f64, nu;
    /// Applied generalized forces (N m); persists across steps.
    qfrc_applied, qfrc_applied_mut: f64, nv;
    /// Applied Cartesian force and torque per body, `[fx, fy, fz, tx, ty, tz]` in the world
    /// frame, acting at the body's centre of mass (`xipos`); persists across steps.
    xfrc_applied, xfrc_applied_mut: [f64; 6], nbody;
    /// Bias forces C(q, q̇) q̇ + g(q) (N m), from the velocity stage.
    qfrc_bias, qfrc_bias_mut: f64, nv;
    /// Passive forces (damping, springs) (N m).
    qfrc_passive, qfrc_passive_mut: f64, nv;
    /// Actuator forces in joint space (N m): what the actuators apply, after MuJoCo clamps
    /// `ctrl` to `ctrlrange` and the force to `forcerange`.
    qfrc_actuator, qfrc_actuator_mut: f64, nv;
    /// Actuator forces in actuation space (before the gear), after clamping.
    actuator_force, actuator_force_mut: f64, nu;
    /// Net unconstrained force: passive − bias + applied + actuator + Jᵀ xfrc (N m).
    qfrc_smooth, qfrc_smooth_mut: f64, nv;
    /// Constraint forces (contacts, friction loss, limits) (N m).
    qfrc_constraint, qfrc_constraint_mut: f64, nv;
    /// Output of [`Data::inverse`] (N m).
    qfrc_inverse, qfrc_inverse_mut: f64, nv;
    /// Sensor outputs.
    sensordata, sensordata_mut: f64, nsensordata;
    /// Body frame origins (m, world).
    xpos, xpos_mut: [f64; 3], nbody;
    /// Body centres of mass (m, world).
    xipos, xipos_mut: [f64; 3], nbody;
    /// Body frame orientations: rotation from the body frame to the world, row-major 3 × 3
    /// (`world = R · body`).
    xmat, xmat_mut: [f64; 9], nbody;
    /// Site positions (m, world).
    site_xpos, site_xpos_mut: [f64; 3], nsite;
    /// Site orientations: rotation from the site frame to the world, row-major 3 × 3
    /// (`world = R · site`).
    site_xmat, site_xmat_mut: [f64; 9], nsite;
}

impl Data<'_> {
    /// The outputs of sensor `sensor` (its `sensor_dim` values of `sensordata`, in the units and
    /// frame of its type: a force sensor gives the force the parent body exerts on the site's
    /// body, in the site frame, N). Valid after the stage that computes the sensor (a force
    /// sensor: the acceleration stage of [`Data::forward`] or [`Data::step`], which leaves the
    /// value of the state before the step).
    ///
    /// # Errors
    /// [`MjError::IdOutOfRange`].
    pub fn sensor(&self, sensor: usize) -> Result<&[f64], MjError> {
        self.model.check_id(ObjKind::Sensor, sensor)?;
        // The compiler lays sensors out back to back, so adr + dim <= nsensordata; `get` keeps
        // that an invariant checked here rather than a panic.
        let adr = self.model.sensor_adr()[sensor] as usize;
        let dim = self.model.sensor_dim()[sensor] as usize;
        let n = self.model.nsensordata();
        self.sensordata()
            .get(adr..adr + dim)
            .ok_or(MjError::LengthMismatch {
                what: "sensordata (sensor_adr + sensor_dim beyond nsensordata)",
                expected: adr + dim,
                got: n,
            })
    }

    /// [`Data::sensor`] by name.
    ///
    /// # Errors
    /// [`MjError::NameNotFound`] listing the model's sensors.
    pub fn sensor_by_name(&self, name: &str) -> Result<&[f64], MjError> {
        let id = self.model.id(ObjKind::Sensor, name)?;
        self.sensor(id)
    }
}

impl<'m> Data<'m> {
    /// Allocates data for `model`, in the model's default state (`qpos0`, zero velocity).
    ///
    /// # Errors
    /// [`MjError::Engine`] when MuJoCo cannot allocate.
    pub fn new(model: &'m Model) -> Result<Data<'m>, MjError> {
        // SAFETY: the model is valid; an allocation failure is reported through `mju_error`,
        // which the guard turns into an error.
        let raw = handlers::guard(|| unsafe { sys::mj_makeData(model.raw()) })?;
        let raw = NonNull::new(raw)
            .ok_or_else(|| MjError::Engine("mj_makeData returned no data".to_string()))?;
        Ok(Data {
            raw,
            model,
            poisoned: false,
        })
    }

    /// The model this data belongs to.
    pub fn model(&self) -> &'m Model {
        self.model
    }

    fn d(&self) -> &sys::mjData {
        // SAFETY: `raw` is valid for the lifetime of `self`.
        unsafe { self.raw.as_ref() }
    }

    fn d_mut(&mut self) -> &mut sys::mjData {
        // SAFETY: `raw` is valid and `&mut self` makes the access exclusive.
        unsafe { self.raw.as_mut() }
    }

    /// Number of contacts MuJoCo detected in the last position stage (`ncon`).
    pub fn ncon(&self) -> usize {
        usize::try_from(self.d().ncon).unwrap_or(0)
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.d().time
    }

    /// Sets the simulation time (s).
    pub fn set_time(&mut self, t: f64) {
        self.d_mut().time = t;
    }

    /// Resets to the model's default state (`mj_resetData`): time 0, `qpos0`, zero velocity,
    /// inputs cleared. Clears a poisoned state.
    pub fn reset(&mut self) {
        // SAFETY: model and data are valid and belong together; reset cannot fail.
        unsafe { sys::mj_resetData(self.model.raw(), self.raw.as_ptr()) };
        self.poisoned = false;
    }

    /// Runs one MuJoCo entry point with the error guard, the poison flag and the warning check.
    fn call(
        &mut self,
        f: unsafe extern "C-unwind" fn(*const sys::mjModel, *mut sys::mjData),
    ) -> Result<(), MjError> {
        let (m, d) = (self.model.raw(), self.raw.as_ptr());
        // SAFETY: `m` and `d` are valid and belong together (the data was made from this model,
        // which it borrows). An engine error unwinds out of `f` and is caught by the guard.
        self.guarded(|| unsafe { f(m, d) })
    }

    /// [`MjError::Poisoned`] if an earlier engine error left this data inconsistent. Methods
    /// that validate arguments call it first, so a poisoned data refuses with the same error
    /// whatever the arguments.
    fn check_poisoned(&self) -> Result<(), MjError> {
        if self.poisoned {
            Err(MjError::Poisoned)
        } else {
            Ok(())
        }
    }

    /// Runs `f` (a MuJoCo call on this data) under the error guard, then checks warnings. A
    /// poisoned data is refused before `f` runs; an engine error inside `f` poisons it.
    fn guarded<R>(&mut self, f: impl FnOnce() -> R) -> Result<R, MjError> {
        self.check_poisoned()?;
        let time = self.time();
        match handlers::guard(f) {
            Ok(r) => {
                self.check_warnings(time)?;
                Ok(r)
            }
            Err(e) => {
                // The C stack mark was not restored on the way out: the data must be reset.
                self.poisoned = true;
                Err(e)
            }
        }
    }

    /// Velocity of an object, `[angular(3), linear(3)]`, at the object's position, in the world
    /// orientation (`flg_local = 0`) or the object's own (`mj_objectVelocity`). Valid kinds are
    /// bodies (at the COM) and sites; any other kind is an engine error.
    ///
    /// # Errors
    /// [`MjError::IdOutOfRange`], [`MjError::Engine`] for an unsupported kind (the data is then
    /// poisoned), or [`MjError::Poisoned`].
    pub fn object_velocity(
        &mut self,
        kind: ObjKind,
        id: usize,
        local: bool,
    ) -> Result<[f64; 6], MjError> {
        self.object_query(sys::mj_objectVelocity, kind, id, local)
    }

    /// `mj_objectVelocity` / `mj_objectAcceleration`: the shared checks and call.
    fn object_query(
        &mut self,
        f: unsafe extern "C-unwind" fn(
            *const sys::mjModel,
            *const sys::mjData,
            i32,
            i32,
            *mut f64,
            i32,
        ),
        kind: ObjKind,
        id: usize,
        local: bool,
    ) -> Result<[f64; 6], MjError> {
        self.check_poisoned()?;
        self.model.check_id(kind, id)?;
        let (m, d) = (self.model.raw(), self.raw.as_ptr());
        let mut res = [0.0; 6];
        let out = res.as_mut_ptr();
        // SAFETY: the id is checked against its kind's count, `out` points at 6 doubles on our
        // stack; a kind MuJoCo does not support raises `mju_error`, which the guard catches.
        self.guarded(|| unsafe { f(m, d, kind.raw(), id as i32, out, local as i32) })?;
        Ok(res)
    }

    fn check_warnings(&mut self, time: f64) -> Result<(), MjError> {
        let mut raised = None;
        for (i, w) in self.d_mut().warning.iter_mut().enumerate() {
            if w.number > 0 {
                raised.get_or_insert(i);
                w.number = 0;
            }
        }
        match raised {
            None => Ok(()),
            Some(i) => Err(MjError::Warning {
                kind: WARNING_NAMES[i],
                time,
                message: handlers::take_warning()
                    .unwrap_or_else(|| format!("warning {} raised", WARNING_NAMES[i])),
            }),
        }
    }

    /// Advances the simulation by one time step with the model's integrator (`mj_step`).
    ///
    /// # Errors
    /// [`MjError::Warning`] when MuJoCo flags the state as unstable (it has then reset the data:
    /// nothing after the error is the continuation of the run), [`MjError::Engine`], or
    /// [`MjError::Poisoned`].
    pub fn step(&mut self) -> Result<(), MjError> {
        self.call(sys::mj_step)
    }

    /// First half of a step: position and velocity stages, their sensors (`mj_step1`).
    ///
    /// # Errors
    /// As [`Data::step`].
    pub fn step1(&mut self) -> Result<(), MjError> {
        self.call(sys::mj_step1)
    }

    /// Second half of a step: always integrates with Euler, whatever the model says
    /// (`mj_step2`).
    ///
    /// # Errors
    /// As [`Data::step`].
    pub fn step2(&mut self) -> Result<(), MjError> {
        self.call(sys::mj_step2)
    }

    /// Computes all derived quantities for the current state without integrating (`mj_forward`).
    ///
    /// # Errors
    /// As [`Data::step`].
    pub fn forward(&mut self) -> Result<(), MjError> {
        self.call(sys::mj_forward)
    }

    /// Inverse dynamics for the current `qpos`, `qvel` and `qacc`, into `qfrc_inverse`
    /// (`mj_inverse`).
    ///
    /// # Errors
    /// As [`Data::step`].
    pub fn inverse(&mut self) -> Result<(), MjError> {
        self.call(sys::mj_inverse)
    }

    /// Dense joint-space mass matrix M(q), row-major `nv × nv` (`mj_fullM` of `qM`). Needs the
    /// position stage of the current state ([`Data::forward`]).
    ///
    /// # Errors
    /// [`MjError::LengthMismatch`] if `dst.len() != nv²`, or [`MjError::Poisoned`].
    pub fn mass_matrix_into(&self, dst: &mut [f64]) -> Result<(), MjError> {
        self.check_poisoned()?;
        let nv = self.model.nv();
        if dst.len() != nv * nv {
            return Err(MjError::LengthMismatch {
                what: "mass matrix buffer",
                expected: nv * nv,
                got: dst.len(),
            });
        }
        // SAFETY: `dst` holds nv² doubles (checked), `qM` is the model-sized sparse inertia of
        // this data; `mj_fullM` only reads the model and `qM`. It is not given the data, uses no
        // MuJoCo stack and has no `mju_error` path in 2.2.2, so it needs no guard (and no
        // `&mut self`); the poison flag is checked above.
        unsafe { sys::mj_fullM(self.model.raw(), dst.as_mut_ptr(), self.d().qM) };
        Ok(())
    }

    fn check_jac(&self, jacp: &[f64]) -> Result<(), MjError> {
        let n = 3 * self.model.nv();
        if jacp.len() != n {
            return Err(MjError::LengthMismatch {
                what: "translational Jacobian buffer (3 × nv, row-major)",
                expected: n,
                got: jacp.len(),
            });
        }
        Ok(())
    }

    /// Translational Jacobian of a site, row-major `3 × nv` (`mj_jacSite`). Needs the position
    /// stage of the current state.
    ///
    /// # Errors
    /// [`MjError::IdOutOfRange`], [`MjError::LengthMismatch`] or [`MjError::Poisoned`].
    pub fn jac_site_into(&mut self, site: usize, jacp: &mut [f64]) -> Result<(), MjError> {
        self.check_poisoned()?;
        self.model.check_id(ObjKind::Site, site)?;
        self.check_jac(jacp)?;
        let (m, d) = (self.model.raw(), self.raw.as_ptr());
        let out = jacp.as_mut_ptr();
        // SAFETY: the site id and the buffer length (3 × nv) are checked above; the rotational
        // part is not requested (NULL is allowed); the call only reads positions and writes
        // `out`. It has no error path in 2.2.2, but it is handed the data, so it runs under the
        // guard like every such call.
        self.guarded(|| unsafe { sys::mj_jacSite(m, d, out, std::ptr::null_mut(), site as i32) })
    }

    /// Translational and rotational Jacobians of a site, each row-major `3 × nv` in world axes
    /// (`mj_jacSite` with both outputs). Needs the position stage of the current state.
    ///
    /// # Errors
    /// As [`Data::jac_site_into`] (either buffer of the wrong length).
    pub fn jac_site_full_into(
        &mut self,
        site: usize,
        jacp: &mut [f64],
        jacr: &mut [f64],
    ) -> Result<(), MjError> {
        self.check_poisoned()?;
        self.model.check_id(ObjKind::Site, site)?;
        self.check_jac(jacp)?;
        if jacr.len() != jacp.len() {
            return Err(MjError::LengthMismatch {
                what: "rotational Jacobian buffer (3 × nv, row-major)",
                expected: jacp.len(),
                got: jacr.len(),
            });
        }
        let (m, d) = (self.model.raw(), self.raw.as_ptr());
        let (outp, outr) = (jacp.as_mut_ptr(), jacr.as_mut_ptr());
        // SAFETY: the site id and both buffer lengths (3 × nv each, distinct slices) are
        // checked above; the call only reads positions and writes the two buffers. No error
        // path in 2.2.2, guarded as every call handed the data.
        self.guarded(|| unsafe { sys::mj_jacSite(m, d, outp, outr, site as i32) })
    }

    /// Translational Jacobian of a world point rigidly attached to `body`, row-major `3 × nv`
    /// (`mj_jac`). Needs the position stage of the current state.
    ///
    /// # Errors
    /// As [`Data::jac_site_into`].
    pub fn jac_point_into(
        &mut self,
        body: usize,
        point: [f64; 3],
        jacp: &mut [f64],
    ) -> Result<(), MjError> {
        self.check_poisoned()?;
        self.model.check_id(ObjKind::Body, body)?;
        self.check_jac(jacp)?;
        let (m, d) = (self.model.raw(), self.raw.as_ptr());
        let (out, p) = (jacp.as_mut_ptr(), point.as_ptr());
        // SAFETY: the body id and the buffer length (3 × nv) are checked above; `p` points at a
        // 3-vector on our stack that outlives the call; NULL for the rotational part is allowed.
        // No error path in 2.2.2, guarded as every call handed the data.
        self.guarded(|| unsafe { sys::mj_jac(m, d, out, std::ptr::null_mut(), p, body as i32) })
    }

    /// Adds the generalized force of a world-frame force and torque acting at world `point` on
    /// `body` into `qfrc_applied` (`mj_applyFT`). Needs the position stage of the current state.
    ///
    /// `mj_applyFT` takes 7·nv numbers from the data's MuJoCo stack (`<size nstack>`); if they
    /// do not fit, MuJoCo raises "Stack overflow", which is returned as [`MjError::Engine`] and
    /// poisons the data (`qfrc_applied` is left untouched: the overflow comes before the sum).
    ///
    /// # Errors
    /// [`MjError::IdOutOfRange`], [`MjError::Engine`] or [`MjError::Poisoned`].
    pub fn apply_ft(
        &mut self,
        body: usize,
        point: [f64; 3],
        force: [f64; 3],
        torque: [f64; 3],
    ) -> Result<(), MjError> {
        self.check_poisoned()?;
        self.model.check_id(ObjKind::Body, body)?;
        let (m, d) = (self.model.raw(), self.raw.as_ptr());
        let (f, t, p) = (force.as_ptr(), torque.as_ptr(), point.as_ptr());
        // SAFETY: `m` and `d` are valid and belong together; the body id is checked; `f`, `t`
        // and `p` point at 3-vectors on our stack that outlive the call; `qfrc_applied` is this
        // data's nv-vector, which `mj_applyFT` only adds into. Its stack allocation can raise
        // `mju_error` ("Stack overflow"), which unwinds to the guard.
        self.guarded(|| unsafe { sys::mj_applyFT(m, d, f, t, p, body as i32, (*d).qfrc_applied) })
    }

    /// Body accelerations `cacc` for the current `qacc` (`mj_rnePostConstraint`), the input of
    /// [`Data::object_acceleration`].
    ///
    /// # Errors
    /// As [`Data::step`].
    pub fn rne_post_constraint(&mut self) -> Result<(), MjError> {
        self.call(sys::mj_rnePostConstraint)
    }

    /// Acceleration of an object, `[angular(3), linear(3)]`, from `cacc`
    /// (`mj_objectAcceleration`; call [`Data::rne_post_constraint`] first). MuJoCo includes the
    /// gravity offset: the world's own acceleration is −gravity.
    ///
    /// # Errors
    /// As [`Data::object_velocity`].
    pub fn object_acceleration(
        &mut self,
        kind: ObjKind,
        id: usize,
        local: bool,
    ) -> Result<[f64; 6], MjError> {
        self.object_query(sys::mj_objectAcceleration, kind, id, local)
    }

    /// Computes the position-dependent quantities only (`mj_kinematics` then `mj_comPos`), e.g. to
    /// refresh `xpos`/`site_xpos` after `mj_step`, which leaves them describing the state before
    /// the step.
    ///
    /// # Errors
    /// As [`Data::step`].
    pub fn kinematics(&mut self) -> Result<(), MjError> {
        self.call(sys::mj_kinematics)?;
        self.call(sys::mj_comPos)
    }

    /// [`Data::kinematics`] and the bodies' velocities (`mj_comVel`, `cvel`), so that
    /// [`Data::object_velocity`] describes the current `qpos` and `qvel` (after `mj_step` they
    /// describe the last RK4 stage).
    ///
    /// # Errors
    /// As [`Data::step`].
    pub fn kinematics_and_velocities(&mut self) -> Result<(), MjError> {
        self.kinematics()?;
        self.call(sys::mj_comVel)
    }
}
