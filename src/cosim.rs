//! The co-simulation loop: scenario → plant + controller → loop → log.
//!
//! Each control tick the controller reads the plant's joint angles and velocities and the
//! measured interaction force, computes joint torques from its own analytic model, and the
//! torques are held (zero-order hold) over `control_every` physics steps, during which the
//! harness applies the external force profiles (evaluated at each physics step). The stepping
//! loop allocates nothing and does no I/O: the log is reserved before the first step.
//!
//! A run that MuJoCo flags as unstable, a non-finite state, a controller that meets a
//! singularity, or an ideal impedance trajectory that leaves the workspace stops the run; the
//! rows logged up to that moment are kept and the summary says when and why.

use nalgebra::Vector2;
use serde::Serialize;

use crate::analytic::{PlanarChain, VecN};
use crate::control::controller::ImpedanceController;
use crate::control::observer::MomentumObserver;
use crate::control::task::tip_force_equivalent;
use crate::control::{ControlError, IdealImpedance, ImpedanceTarget};
use crate::log::TimeSeries;
use crate::plant::{AnalyticPlant, MujocoPlant, Plant};
use crate::scenario::{FilterForce, Measurement, Resolved, ResolvedForce};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// Which plant the loop drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum PlantKind {
    /// MuJoCo, the physics engine.
    Mujoco,
    /// The analytic model of the plant MJCF, integrated with RK4 at the physics step.
    Analytic,
}

/// Why a run could not start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// The controller rejected its configuration or the initial state.
    // The cause is part of the message (not `source()`), so `{:#}` does not print it twice.
    #[error("{}: controller: {error}", .path.display())]
    Controller {
        /// Scenario file.
        path: std::path::PathBuf,
        /// Why.
        error: ControlError,
    },
    /// Anything else (chain size, MuJoCo at the initial state).
    #[error("{0}")]
    Other(String),
}

/// Why and when a run stopped early.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Abort {
    /// Simulation time of the last good state (s).
    pub time: f64,
    /// What happened.
    pub reason: String,
    /// Joint angles at that time (rad).
    pub q: Vec<f64>,
    /// Joint velocities at that time (rad/s).
    pub qd: Vec<f64>,
}

/// A finished (or stopped) run: the log, the arm's poses for the stroboscopic picture, and
/// the abort record if it stopped early.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// One row per control tick.
    pub log: TimeSeries,
    /// (time, world points base → joints → tip), a dozen over the run.
    pub poses: Vec<(f64, Vec<[f64; 2]>)>,
    /// Set if the run stopped early.
    pub abort: Option<Abort>,
    /// Joints.
    pub n: usize,
}

/// Column names of the log for an n-joint arm (see the README for units).
pub fn columns(n: usize) -> Vec<String> {
    let r = n - 2;
    let mut c: Vec<String> = vec!["t".into()];
    c.extend((1..=n).map(|i| format!("q{i}")));
    c.extend((1..=n).map(|i| format!("qd{i}")));
    for s in [
        "x", "y", "xd", "yd", "ximp_x", "ximp_y", "e_x", "e_y", "w_x", "w_y", "z_x", "z_y", "xi_x",
        "xi_y",
    ] {
        c.push(s.into());
    }
    c.extend((1..=r).map(|i| format!("theta{i}")));
    c.push("taux_x".into());
    c.push("taux_y".into());
    c.extend((1..=n).map(|i| format!("taun{i}")));
    c.extend((1..=n).map(|i| format!("tau{i}")));
    c.extend((1..=n).map(|i| format!("tauapp{i}")));
    c.extend((1..=n).map(|i| format!("taue{i}")));
    c.extend((1..=n).map(|i| format!("tauem{i}")));
    for s in [
        "f_x", "f_y", "fo_x", "fo_y", "ffilt_x", "ffilt_y", "cond", "det_jm",
    ] {
        c.push(s.into());
    }
    c
}

/// Runs the scenario on the chosen plant.
///
/// # Errors
/// [`SetupError`] when the run cannot start; problems during the run end it with an
/// [`Abort`] instead.
pub fn run(resolved: &Resolved, plant: PlantKind) -> Result<RunOutput, SetupError> {
    let n = resolved.n();
    match n {
        3 => run_n::<3, 1>(resolved, plant),
        4 => run_n::<4, 2>(resolved, plant),
        5 => run_n::<5, 3>(resolved, plant),
        6 => run_n::<6, 4>(resolved, plant),
        _ => Err(SetupError::Other(format!(
            "{}: the arm has {n} joints; the controller needs a redundant arm with 3 to 6 joints",
            resolved.path.display()
        ))),
    }
}

fn run_n<const N: usize, const R: usize>(
    resolved: &Resolved,
    kind: PlantKind,
) -> Result<RunOutput, SetupError> {
    let other =
        |e: &dyn std::fmt::Display| SetupError::Other(format!("{}: {e}", resolved.path.display()));
    let q0 = VecN::<N>::from_column_slice(&resolved.q0);
    let qd0 = VecN::<N>::from_column_slice(&resolved.qd0);
    let plant_kin = PlanarChain::<N>::new(&resolved.plant_chain.params).map_err(|e| other(&e))?;
    let ctrl_chain = PlanarChain::<N>::new(&resolved.controller_params).map_err(|e| other(&e))?;
    let controller = ImpedanceController::<N, R>::new(
        ctrl_chain.clone(),
        resolved.scenario.controller.clone(),
        &q0,
        &qd0,
    )
    .map_err(|error| SetupError::Controller {
        path: resolved.path.clone(),
        error,
    })?;
    match kind {
        PlantKind::Mujoco => {
            let plant = MujocoPlant::<N>::new(&resolved.model, &resolved.plant_chain, &q0, &qd0)
                .map_err(|e| other(&e))?;
            Ok(drive(resolved, plant, controller, &plant_kin, &ctrl_chain))
        }
        PlantKind::Analytic => {
            let plant = AnalyticPlant::new(plant_kin.clone(), &q0, &qd0, resolved.physics_dt);
            Ok(drive(resolved, plant, controller, &plant_kin, &ctrl_chain))
        }
    }
}

/// Largest number of forces a scenario may apply (kept on the stack in the loop).
pub const MAX_FORCES: usize = 8;

fn force_values(forces: &[ResolvedForce], t: f64, out: &mut [Vector2<f64>; MAX_FORCES]) {
    for (o, f) in out.iter_mut().zip(forces) {
        *o = f.spec.profile.at(t);
    }
}

fn drive<const N: usize, const R: usize, P: Plant<N>>(
    resolved: &Resolved,
    mut plant: P,
    mut controller: ImpedanceController<N, R>,
    plant_kin: &PlanarChain<N>,
    ctrl_chain: &PlanarChain<N>,
) -> RunOutput {
    let forces = &resolved.forces[..resolved.forces.len().min(MAX_FORCES)];
    let dt = resolved.physics_dt;
    let dtc = resolved.control_dt();
    let every = resolved.control_every;
    let ticks = resolved.ticks;
    let filter = resolved.scenario.filter_force;
    let cols = columns(N);
    let width = cols.len();
    let mut log = TimeSeries::with_capacity(cols, ticks);
    let mut row = vec![0.0; width];
    let n_poses = 13usize;
    let pose_every = ticks.div_ceil(n_poses - 1).max(1);
    let mut poses: Vec<(f64, Vec<[f64; 2]>)> = Vec::with_capacity(n_poses + 1);

    let params = &resolved.plant_chain.params;
    let base = Vector2::from(params.base);
    let reach: f64 = params
        .links
        .iter()
        .map(|l| Vector2::from(l.next).norm())
        .sum();
    let longest = params
        .links
        .iter()
        .map(|l| Vector2::from(l.next).norm())
        .fold(0.0, f64::max);
    let inner = (2.0 * longest - reach).max(0.0);

    let gd_inv = resolved
        .scenario
        .controller
        .target
        .gd
        .try_inverse()
        .unwrap_or_else(nalgebra::Matrix2::zeros);
    let q0 = plant.q();
    let k0 = plant_kin.kinematics(&q0, &plant.qd());
    let mut ideal = IdealImpedance::new(
        controller.factorisation(),
        Vector2::from(resolved.scenario.controller.x0),
        k0.x,
        k0.xd,
    );
    let mut fvals = [Vector2::zeros(); MAX_FORCES];
    let mut abort = None;

    // Knobs. The delay line and the noise source are built here, before the first step.
    let sc = &resolved.scenario;
    let delay = sc.delay_ticks;
    let mut delay_line: Vec<VecN<N>> = vec![VecN::<N>::zeros(); delay + 1];
    // No limit is an infinite one: one code path, and no branch on an unset value.
    let limit: VecN<N> = resolved
        .torque_limit
        .as_ref()
        .map_or(VecN::<N>::repeat(f64::INFINITY), |l| {
            VecN::<N>::from_column_slice(l)
        });
    let mut rng = ChaCha8Rng::seed_from_u64(sc.noise.seed);
    let noisy = !sc.noise.is_none();
    let mut observer = match sc.measurement {
        Measurement::Observer { gain } => {
            match MomentumObserver::new(ctrl_chain.clone(), gain, &q0, &plant.qd()) {
                Ok(o) => Some(o),
                Err(e) => {
                    return RunOutput {
                        log,
                        poses,
                        abort: Some(Abort {
                            time: 0.0,
                            reason: format!("observer: {e}"),
                            q: q0.as_slice().to_vec(),
                            qd: plant.qd().as_slice().to_vec(),
                        }),
                        n: N,
                    };
                }
            }
        }
        _ => None,
    };
    let mut tau_applied = VecN::<N>::zeros();
    // First-order low-pass of the sensor reading, exact for a reading held over the tick.
    let lp_alpha = match sc.measurement {
        Measurement::Sensor {
            cutoff: Some(c), ..
        } => 1.0 - (-2.0 * std::f64::consts::PI * c * dtc).exp(),
        _ => 1.0,
    };
    let mut f_lp: Option<Vector2<f64>> = None;
    let stop = |t: f64, reason: String, q: &VecN<N>, qd: &VecN<N>| Abort {
        time: t,
        reason,
        q: q.as_slice().to_vec(),
        qd: qd.as_slice().to_vec(),
    };

    'ticks: for k in 0..ticks {
        let t = k as f64 * dtc;
        let q = plant.q();
        let qd = plant.qd();
        if !(q.iter().all(|v| v.is_finite()) && qd.iter().all(|v| v.is_finite())) {
            abort = Some(stop(t, "non-finite joint state".to_string(), &q, &qd));
            break;
        }
        let kin = plant_kin.kinematics(&q, &qd);
        force_values(forces, t, &mut fvals);
        let mut f_tip = Vector2::zeros();
        let mut f_other = Vector2::zeros();
        let mut tau_e = VecN::<N>::zeros();
        for (f, v) in forces.iter().zip(&fvals) {
            let (link, p) = f.link_point;
            // The tip's Jacobian is already at hand; other points need their own.
            let jp = if f.at_tip {
                kin.jacobian
            } else {
                plant_kin.point_jacobian(link, Vector2::from(p), &q)
            };
            // (7) puts τe on the load side: a force f on the robot is τe = −Jᵀ f.
            tau_e -= jp.transpose() * v;
            if f.at_tip {
                f_tip += v;
            } else {
                f_other += v;
            }
        }
        // What the controller sees: the state with noise, and the force from the chosen source.
        let (mut q_m, mut qd_m) = (q, qd);
        let mut n_f = Vector2::zeros();
        if noisy {
            for i in 0..N {
                q_m[i] += sc.noise.q * rng.sample::<f64, _>(StandardNormal);
                qd_m[i] += sc.noise.qd * rng.sample::<f64, _>(StandardNormal);
            }
            n_f = Vector2::new(
                sc.noise.force * rng.sample::<f64, _>(StandardNormal),
                sc.noise.force * rng.sample::<f64, _>(StandardNormal),
            );
        }
        let (f_tip_m, tau_e_m) = match (&sc.measurement, resolved.sensor) {
            (Measurement::Sensor { .. }, Some(sensor)) => match plant.tip_force_sensor(sensor) {
                Ok(f) => {
                    let raw = f + n_f;
                    let f = match f_lp {
                        Some(prev) => prev + (raw - prev) * lp_alpha,
                        None => raw,
                    };
                    f_lp = Some(f);
                    (f, -(kin.jacobian.transpose() * f))
                }
                Err(e) => {
                    abort = Some(stop(t, format!("force sensor: {e}"), &q, &qd));
                    break;
                }
            },
            (Measurement::Observer { .. }, _) => {
                let obs = observer.as_mut().expect("built above for this measurement");
                let r = match obs.update(&q_m, &qd_m, &tau_applied, dtc) {
                    Ok(r) => r,
                    Err(e) => {
                        abort = Some(stop(t, format!("observer: {e}"), &q, &qd));
                        break;
                    }
                };
                let f = match obs.tip_force_estimate(&q_m) {
                    Ok(f) => f,
                    Err(e) => {
                        abort = Some(stop(t, format!("observer: {e}"), &q, &qd));
                        break;
                    }
                };
                (f, -r)
            }
            _ => (f_tip + n_f, tau_e - kin.jacobian.transpose() * n_f),
        };
        let f_filter = match filter {
            FilterForce::Tip => f_tip_m,
            // The paper's fe: −J#ᵀ τe with the controller's own model.
            FilterForce::All => match tip_force_equivalent(ctrl_chain, &q_m, &(-tau_e_m)) {
                Ok(f) => f,
                Err(_) => {
                    abort = Some(stop(
                        t,
                        "controller model: J M⁻¹ Jᵀ is singular".to_string(),
                        &q,
                        &qd,
                    ));
                    break;
                }
            },
        };
        let out = match controller.tick(&q_m, &qd_m, &f_filter, &tau_e_m, dtc) {
            Ok(o) => o,
            Err(e) => {
                // A target beyond reach drags the arm into its workspace boundary, where the
                // controller meets a singularity first: name the cause, keep the detail.
                let eq = Vector2::from(resolved.scenario.controller.x0) + gd_inv * f_filter;
                let req = (eq - base).norm();
                let reason = if req > reach {
                    format!(
                        "the impedance target left the workspace: its equilibrium x0 + Gd⁻¹ f = [{}, {}] m is {} m from the base, beyond the arm's reach of {reach:.3} m; the ideal trajectory x_imp was {rimp:.3} m from the base when the controller stopped: {e}",
                        metres(eq.x),
                        metres(eq.y),
                        metres(req),
                        rimp = (ideal.x - base).norm()
                    )
                } else {
                    format!("controller: {e}")
                };
                abort = Some(stop(t, reason, &q, &qd));
                break;
            }
        };
        let rimp = (ideal.x - base).norm();
        if rimp > reach || rimp < inner {
            abort = Some(stop(
                t,
                format!(
                    "the ideal impedance trajectory left the workspace: x_imp = [{:.3}, {:.3}] m is {rimp:.3} m from the base, the arm reaches [{inner:.3}, {reach:.3}] m (the target x0 + Gd⁻¹ f is beyond reach)",
                    ideal.x.x, ideal.x.y
                ),
                &q,
                &qd,
            ));
            break;
        }
        // Actuation: delayed by `delay` ticks (the first torque is held until then), saturated.
        let mut applied = out.tau;
        if delay > 0 {
            if k == 0 {
                delay_line.iter_mut().for_each(|d| *d = out.tau);
            }
            delay_line[k % (delay + 1)] = out.tau;
            applied = delay_line[(k + 1) % (delay + 1)];
        }
        for i in 0..N {
            applied[i] = applied[i].clamp(-limit[i], limit[i]);
        }
        plant.set_torque(&applied);
        tau_applied = applied;

        let mut c = 0;
        let mut put = |v: f64| {
            row[c] = v;
            c += 1;
        };
        put(t);
        q.iter().for_each(|v| put(*v));
        qd.iter().for_each(|v| put(*v));
        for v in [
            kin.x.x,
            kin.x.y,
            kin.xd.x,
            kin.xd.y,
            ideal.x.x,
            ideal.x.y,
            kin.x.x - ideal.x.x,
            kin.x.y - ideal.x.y,
            0.0,
            0.0,
            out.z.x,
            out.z.y,
            out.xi.x,
            out.xi.y,
        ] {
            put(v);
        }
        out.theta_tilde.iter().for_each(|v| put(*v));
        put(out.tau_x.x);
        put(out.tau_x.y);
        out.tau_n.iter().for_each(|v| put(*v));
        out.tau.iter().for_each(|v| put(*v));
        applied.iter().for_each(|v| put(*v));
        tau_e.iter().for_each(|v| put(*v));
        tau_e_m.iter().for_each(|v| put(*v));
        for v in [
            f_tip.x,
            f_tip.y,
            f_other.x,
            f_other.y,
            f_filter.x,
            f_filter.y,
            out.condition,
            out.det_jm,
        ] {
            put(v);
        }
        log.push(&row);
        if k % pose_every == 0 {
            poses.push((t, pose_points(plant_kin, &q)));
        }

        for s in 0..every {
            let ts = t + s as f64 * dt;
            if s > 0 {
                force_values(forces, ts, &mut fvals);
            }
            if let Err(e) = plant
                .set_forces(forces, &fvals[..forces.len()])
                .and_then(|_| plant.step())
            {
                abort = Some(stop(ts, format!("plant: {e}"), &q, &qd));
                break 'ticks;
            }
            let f_ideal = match filter {
                FilterForce::Tip => forces
                    .iter()
                    .zip(&fvals)
                    .filter(|(f, _)| f.at_tip)
                    .map(|(_, v)| *v)
                    .sum(),
                FilterForce::All => f_filter,
            };
            if let Err(e) = ideal.step(&f_ideal, dt) {
                abort = Some(stop(ts, format!("ideal impedance: {e}"), &q, &qd));
                break 'ticks;
            }
        }
    }
    let q = plant.q();
    if abort.is_none() && q.iter().all(|v| v.is_finite()) {
        poses.push((ticks as f64 * dtc, pose_points(plant_kin, &q)));
    }
    fill_impedance_error(
        &mut log,
        &resolved.scenario.controller.target,
        Vector2::from(resolved.scenario.controller.x0),
        dtc,
    );
    RunOutput {
        log,
        poses,
        abort,
        n: N,
    }
}

/// A length for a message: fixed-point normally, scientific when absurdly large (a 1e307 N
/// force would otherwise print 300 digits).
fn metres(v: f64) -> String {
    if v.abs() < 1e6 {
        format!("{v:.3}")
    } else {
        format!("{v:.3e}")
    }
}

fn pose_points<const N: usize>(chain: &PlanarChain<N>, q: &VecN<N>) -> Vec<[f64; 2]> {
    let mut pts: Vec<[f64; 2]> = chain
        .joint_positions(q)
        .iter()
        .map(|p| [p.x, p.y])
        .collect();
    let tip = chain.tip_position(q);
    pts.push([tip.x, tip.y]);
    pts
}

/// w = Md γ̈ + Cd γ̇ + Gd γ − f (13), with γ̈ from the difference of the logged tip velocity
/// between consecutive ticks (forward, backward at the last row) and f the force that drives
/// the ξ-filter. Done after the run so the loop does no extra work.
fn fill_impedance_error(
    log: &mut TimeSeries,
    target: &ImpedanceTarget,
    x0: Vector2<f64>,
    dtc: f64,
) {
    let (md, cd, gd) = (target.md, target.cd, target.gd);
    let idx = |name: &str| log.index(name).expect("column exists");
    let (ix, ixd, iw, iff) = (idx("x"), idx("xd"), idx("w_x"), idx("ffilt_x"));
    let rows = log.len();
    let mut w_all = Vec::with_capacity(rows);
    for k in 0..rows {
        let r = log.row(k);
        let xd = Vector2::new(r[ixd], r[ixd + 1]);
        let xdd = if rows < 2 {
            Vector2::zeros()
        } else if k + 1 < rows {
            let n = log.row(k + 1);
            (Vector2::new(n[ixd], n[ixd + 1]) - xd) / dtc
        } else {
            let p = log.row(k - 1);
            (xd - Vector2::new(p[ixd], p[ixd + 1])) / dtc
        };
        let gamma = Vector2::new(r[ix], r[ix + 1]) - x0;
        let f = Vector2::new(r[iff], r[iff + 1]);
        w_all.push(md * xdd + cd * xd + gd * gamma - f);
    }
    log.set_column_pair(iw, &w_all);
}
