//! The open-loop trajectory of `verify`: MuJoCo and the analytic model driven by the same
//! torques and tip force from the same state, with an excitation sized from the model (its
//! inertia and its actuators' limits) rather than fixed numbers, so that a small arm is not
//! spun through thousands of radians and a limited motor is not clamped.

use nalgebra::Vector2;

use super::{Acc, VerifyError, set_state, write_torques};
use crate::mj::{Data, Model};
use crate::mjcf::MjcfChain;
use crate::model::{PlanarChain, Scheme, State, VecN, step};

/// The set joint acceleration the excitation aims at (rad/s²): each joint's torque amplitude is
/// this times M_ii at the start, so over a 2 s check at 1.3 k rad/s the arm swings about a
/// radian whatever its size (gravity adds its own motion).
const OPEN_LOOP_ACCEL: f64 = 2.0;

/// The tip force's torque on joint 1, as a fraction of joint 1's amplitude: large enough to
/// exercise Jᵀ f along the whole trajectory, small beside the drive.
const FORCE_SHARE: f64 = 0.1;

/// Direction of the open-loop tip force (plane coordinates).
const FORCE_DIRECTION: [f64; 2] = [3.0, -2.0];

/// The start of the open-loop trajectory (rad): alternating angles away from singularities.
fn start<const N: usize>() -> VecN<N> {
    VecN::<N>::from_fn(|i, _| 0.3 * (i as f64 + 1.0) * if i % 2 == 0 { 1.0 } else { -1.0 })
}

/// Torque amplitudes per joint and the tip force, sized from the model.
#[derive(Debug, Clone)]
pub(super) struct Excitation {
    amp: Vec<f64>,
    force: Vector2<f64>,
    /// How it was sized, for the report.
    pub note: String,
}

impl Excitation {
    /// Amplitude OPEN_LOOP_ACCEL · M_ii(q_start) per joint, capped at half the torque the
    /// joint's actuator lets through (MuJoCo's clamping, which the analytic model lacks, then
    /// never enters); the tip force's torque on joint 1 is FORCE_SHARE of its amplitude.
    pub(super) fn of<const N: usize>(analytic: &PlanarChain<N>, chain: &MjcfChain) -> Self {
        let m = analytic
            .dynamics(&start::<N>(), &VecN::<N>::zeros())
            .mass_matrix;
        let mut capped = Vec::new();
        let amp: Vec<f64> = (0..N)
            .map(|i| {
                let a = OPEN_LOOP_ACCEL * m[(i, i)];
                let cap = chain.actuators[i]
                    .as_ref()
                    .and_then(|act| act.torque_range())
                    .map_or(f64::INFINITY, |[lo, hi]| 0.5 * lo.abs().min(hi.abs()));
                if a > cap {
                    capped.push(format!("joint {} at {cap} N m", i + 1));
                    cap
                } else {
                    a
                }
            })
            .collect();
        let reach: f64 = chain
            .params
            .links
            .iter()
            .map(|l| Vector2::from(l.next).norm())
            .sum();
        let dir = Vector2::from(FORCE_DIRECTION).normalize();
        let force = dir * (FORCE_SHARE * amp[0] / reach);
        let mut note = format!(
            "torque amplitudes {OPEN_LOOP_ACCEL} rad/s² × M_ii: [{}] N m, tip force {:.3e} N",
            amp.iter()
                .map(|a| format!("{a:.3e}"))
                .collect::<Vec<_>>()
                .join(", "),
            force.norm()
        );
        if !capped.is_empty() {
            note += &format!(
                "; capped at half the actuators' range ({}) so MuJoCo's clamping does not enter",
                capped.join(", ")
            );
        }
        Excitation { amp, force, note }
    }

    fn torque<const N: usize>(&self, t: f64) -> VecN<N> {
        VecN::<N>::from_fn(|i, _| {
            let k = i as f64 + 1.0;
            self.amp[i] * (1.3 * k * t).sin()
        })
    }
}

/// Runs the open-loop trajectory on both sides; the q and tip-x gaps.
pub(super) fn open_loop<const N: usize>(
    model: &Model,
    chain: &MjcfChain,
    analytic: &PlanarChain<N>,
    ee_body: Option<usize>,
    duration: f64,
    scheme: Scheme,
    excitation: &Excitation,
) -> Result<(Acc, Acc), VerifyError> {
    let mut d = Data::new(model)?;
    let dt = model.timestep();
    let steps = (duration / dt).round() as usize;
    let q0 = start::<N>();
    let mut s = State {
        q: q0,
        qd: VecN::<N>::zeros(),
    };
    set_state(&mut d, chain, s.q.as_slice(), s.qd.as_slice());
    let f = excitation.force;
    let fw = chain.plane.to_world(f);
    let tip_body = model.site_bodyid()[chain.tip_site] as usize;
    let (mut acc_q, mut acc_x) = (Acc::default(), Acc::default());
    for k in 0..steps {
        let t = k as f64 * dt;
        let tau = excitation.torque::<N>(t);
        write_torques(&mut d, chain, tau.as_slice())?;
        let mut tau_extra = VecN::<N>::zeros();
        match ee_body {
            Some(b) => d.xfrc_applied_mut()[b] = [fw[0], fw[1], fw[2], 0.0, 0.0, 0.0],
            None => {
                // Without a marker body the force is applied as a generalized force frozen over
                // the step, so the analytic side must do the same to compare like with like.
                d.kinematics()?;
                d.qfrc_applied_mut().iter_mut().for_each(|v| *v = 0.0);
                let p = d.site_xpos()[chain.tip_site];
                d.apply_ft(tip_body, p, fw, [0.0; 3])?;
                tau_extra = analytic.jacobian(&s.q).transpose() * f;
            }
        }
        d.step()?;
        // With a tip body MuJoCo applies the force where each stage puts the tip; with
        // mj_applyFT the generalized force of q_k is held over the step.
        let tip = |q: &VecN<N>| analytic.jacobian(q).transpose() * f;
        let held = |_: &VecN<N>| tau_extra;
        let ext: &dyn Fn(&VecN<N>) -> VecN<N> = match ee_body {
            Some(_) => &tip,
            None => &held,
        };
        s = step(analytic, scheme, &s, dt, &tau, ext).ok_or_else(|| {
            VerifyError::Invalid(format!(
                "analytic {scheme:?} step failed at t = {t:.3} s (mass matrix not positive definite)"
            ))
        })?;
        let q_mj =
            VecN::<N>::from_fn(|l, _| d.qpos()[model.jnt_qposadr()[chain.joint_ids[l]] as usize]);
        acc_q.add(s.q.as_slice(), q_mj.as_slice());
        let x_mj = analytic.tip_position(&q_mj);
        acc_x.add(analytic.tip_position(&s.q).as_slice(), x_mj.as_slice());
    }
    Ok((acc_q, acc_x))
}
