//! The spatial analytic plant (`sim::SpatialAnalyticPlant`) driven through the `Plant` trait
//! follows MuJoCo 2.2.2 for 2 s with each of MuJoCo's integrators, with and without 3-D loads
//! on a link, and refuses the planar forces it has no plane for.
//!
//! Measured numbers are printed (`cargo test --release --test spatial -- analytic_plant::
//! --nocapture`).

use cosim::mj::{Data, Integrator, Model};
use cosim::mjcf::{SpatialArm, analytic_scheme};
use cosim::model::spatial::SpatialChain;
use cosim::sim::{
    ForcePoint, Plant, PlantError, PointForce, SpatialAnalyticPlant, SpatialLoad, SpatialPoint,
};
use nalgebra::{SVector, Vector2, Vector3};

use crate::load;

/// A 3-D load at a link's centre of mass: MuJoCo takes it as that body's `xfrc_applied`.
struct LinkLoad {
    link: usize,
    force: Vector3<f64>,
    torque: Vector3<f64>,
}

/// 2 s open loop, the same excitation as `cosim verify --spatial` (gravity torque of the
/// current state plus a sinusoid per joint scaled by M's diagonal at q0), fed to MuJoCo through
/// `qfrc_applied` and to the analytic plant through `Plant::set_torque`. Returns the largest
/// |Δq| relative to max(|q|, 1).
fn open_loop<const N: usize>(
    file: &str,
    site: &str,
    integrator: Integrator,
    q0: [f64; N],
    link_load: Option<LinkLoad>,
) -> f64 {
    let (mut model, arm) = load(file, site);
    model.set_integrator(integrator);
    let chain = SpatialChain::<N>::new(&arm.params).expect("valid");
    let q0 = SVector::<f64, N>::from(q0);
    let qd0 = SVector::<f64, N>::from_fn(|l, _| 0.2 * (-1.0f64).powi(l as i32));
    let m0 = chain.mass_matrix(&q0).diagonal();
    let dt = model.timestep();
    let mut plant = SpatialAnalyticPlant::new(chain.clone(), &q0, &qd0, dt)
        .with_scheme(analytic_scheme(integrator));
    let mut d = Data::new(&model).expect("data");
    for l in 0..N {
        d.qpos_mut()[arm.qpos[l]] = q0[l];
        d.qvel_mut()[arm.dofs[l]] = qd0[l];
    }
    if let Some(w) = &link_load {
        let b = arm.link_bodies[w.link];
        d.xfrc_applied_mut()[b] = [
            w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z,
        ];
        let point = Vector3::from(arm.params.links[w.link].com);
        plant
            .set_loads(&[SpatialLoad {
                at: SpatialPoint::Link {
                    link: w.link,
                    point,
                },
                force: w.force,
                torque: w.torque,
            }])
            .expect("link on the arm");
    }
    let (mut max_abs, mut max_mag) = (0.0f64, 0.0f64);
    for k in 0..2000 {
        let t = k as f64 * dt;
        let g = chain.gravity_torque(&plant.q());
        let tau = SVector::<f64, N>::from_fn(|l, _| {
            g[l] + 0.5 * m0[l] * (2.0 * t * (1.0 + l as f64)).sin()
        });
        for l in 0..N {
            d.qfrc_applied_mut()[arm.dofs[l]] = tau[l];
        }
        d.step().expect("MuJoCo step");
        plant.set_torque(&tau);
        plant.step().expect("analytic step");
        assert!(
            arm.dofs.iter().all(|&v| d.qfrc_constraint()[v] == 0.0),
            "{file}: a joint limit engaged at t = {t} s"
        );
        for l in 0..N {
            let want = d.qpos()[arm.qpos[l]];
            max_abs = max_abs.max((plant.q()[l] - want).abs());
            max_mag = max_mag.max(want.abs());
        }
    }
    let rel = max_abs / max_mag.max(1.0);
    println!(
        "{file} through Plant, 2 s {}{}: max |Δq| {max_abs:.2e} rad (relative {rel:.2e})",
        integrator.label(),
        if link_load.is_some() {
            ", with a link load"
        } else {
            ""
        }
    );
    rel
}

/// Bound 1e-9 relative: `cosim verify`'s trajectory bound (src/study/spatial_verify.rs, where
/// the measured worst is 2.7e-11 on panda7); the plant takes the same arithmetic steps as
/// `model::spatial::step`, so through the trait it must agree as well. Measured here (the
/// `--nocapture` lines): max |Δq| 3.3e-12 (RK4), 6.6e-12 (Euler), 1.8e-11 rad (implicit) on
/// panda7; ≤ 2.7e-14 rad on spatial3 (≤ 5.4e-14 with the link load below).
#[test]
fn the_spatial_analytic_plant_follows_mujoco_for_every_integrator() {
    let ready = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    for i in [Integrator::Rk4, Integrator::Euler, Integrator::Implicit] {
        assert!(open_loop::<7>("models/panda7.xml", "flange", i, ready, None) < 1e-9);
        assert!(open_loop::<3>("models/spatial3.xml", "tip", i, [0.3, 0.4, -0.6], None) < 1e-9);
    }
}

/// A 3-D force and moment at the centre of mass of link 1 of spatial3 (a body nothing is
/// welded to, so its COM is the link's): the analytic plant's `Jᵀ w` at every stage against
/// MuJoCo's `xfrc_applied`, same 1e-9 bound. Without the load the two diverge by far more
/// (0.71 rad in 0.5 s, checked below), so the bound does test the load path.
#[test]
fn a_load_on_a_link_moves_the_plant_as_it_moves_mujoco() {
    let load = || LinkLoad {
        link: 1,
        force: Vector3::new(3.0, -2.0, 4.0),
        torque: Vector3::new(0.3, 0.2, -0.4),
    };
    for i in [Integrator::Rk4, Integrator::Euler, Integrator::Implicit] {
        let with = open_loop::<3>(
            "models/spatial3.xml",
            "tip",
            i,
            [0.3, 0.4, -0.6],
            Some(load()),
        );
        assert!(with < 1e-9, "{with}");
    }
    // Loaded against unloaded: measured 0.71 rad apart after 0.5 s.
    let (_model, arm) = load_pair();
    let chain = SpatialChain::<3>::new(&arm.params).expect("valid");
    let q0 = SVector::<f64, 3>::new(0.3, 0.4, -0.6);
    let mut loaded = SpatialAnalyticPlant::new(chain.clone(), &q0, &SVector::zeros(), 1e-3);
    let mut free = SpatialAnalyticPlant::new(chain, &q0, &SVector::zeros(), 1e-3);
    let w = load();
    loaded
        .set_loads(&[SpatialLoad {
            at: SpatialPoint::Link {
                link: 1,
                point: Vector3::from(arm.params.links[1].com),
            },
            force: w.force,
            torque: w.torque,
        }])
        .expect("link 1");
    for _ in 0..500 {
        loaded.step().expect("step");
        free.step().expect("step");
    }
    let gap = (loaded.q() - free.q()).amax();
    println!("spatial3: the link load moves q by {gap:.2e} rad in 0.5 s");
    assert!(gap > 1e-4, "{gap}");
}

fn load_pair() -> (Model, SpatialArm) {
    load("models/spatial3.xml", "tip")
}

#[test]
fn planar_forces_and_unknown_links_are_refused_by_name() {
    let (_model, arm) = load_pair();
    let chain = SpatialChain::<3>::new(&arm.params).expect("valid");
    let z = SVector::<f64, 3>::zeros();
    let mut p = SpatialAnalyticPlant::new(chain, &z, &z, 1e-3);
    p.set_forces(&[]).expect("no force is fine");
    let e = p
        .set_forces(&[PointForce {
            at: ForcePoint::Tip,
            force: Vector2::new(1.0, 0.0),
        }])
        .expect_err("planar force");
    assert!(matches!(e, PlantError::NotPlanar { .. }), "{e}");
    assert!(e.to_string().contains("spatial arm"), "{e}");
    assert!(matches!(
        p.tip_force_sensor(),
        Err(PlantError::NotPlanar { at: None })
    ));
    let e = p
        .set_loads(&[SpatialLoad {
            at: SpatialPoint::Link {
                link: 3,
                point: Vector3::zeros(),
            },
            force: Vector3::x(),
            torque: Vector3::zeros(),
        }])
        .expect_err("link 3 of 3");
    assert_eq!(
        e.to_string(),
        "a load acts on link 3 but the arm has links 0 to 2"
    );
}

/// A law written once against `model::JointModel` (`pd-gravity`: τ = g + Kp (q_d − q) − Kd q̇)
/// runs on the 7-DOF spatial chain through the `Controller` and `Plant` traits: with the exact
/// model it settles at q_d. Gains scaled by M's diagonal at q_d (Kp = 400 M_ii, Kd = 40 M_ii:
/// ω ≈ 20 rad/s, ζ ≈ 1 per joint; uniform gains of 20 N m s/rad make the 5 g m² wrist's
/// held-torque loop unstable at 1 ms, Kd dt / M_77 = 4 > 2). Bound 1e-8 rad after 5 s: the 0.1
/// rad start offset decays like e^{−ω t}, far below it (measured: the `--nocapture` line); a
/// model whose g were off by 1 % of the ~18 N m at joint 4 would leave ~0.18 / (400 M_44) ≈ 6e-4 rad.
#[test]
fn pd_gravity_written_once_holds_the_7_dof_arm_at_its_posture() {
    use cosim::control::{Controller, PdGravity, Sensed};
    let (_model, arm) = load("models/panda7.xml", "flange");
    let chain = SpatialChain::<7>::new(&arm.params).expect("valid");
    let q_d = SVector::<f64, 7>::from([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]);
    let q0 = q_d + SVector::<f64, 7>::from_element(0.1);
    let m = nalgebra::SMatrix::<f64, 7, 7>::from_diagonal(&chain.mass_matrix(&q_d).diagonal());
    let mut law = PdGravity::new(chain.clone(), q_d, m * 400.0, m * 40.0).expect("finite");
    let mut plant = SpatialAnalyticPlant::new(chain, &q0, &SVector::zeros(), 1e-3);
    law.start(&plant.q(), &plant.qd()).expect("start");
    for k in 0..5000 {
        let sensed = Sensed {
            t: k as f64 * 1e-3,
            dt: 1e-3,
            q: plant.q(),
            qd: plant.qd(),
            f: Vector2::zeros(),
            tau_e: SVector::zeros(),
        };
        let tau = law.tick(&sensed).expect("tick");
        plant.set_torque(&tau);
        plant.step().expect("step");
    }
    let err = (plant.q() - q_d).amax();
    println!("pd-gravity on panda7 (analytic plant): |q − q_d| = {err:.1e} rad after 5 s");
    assert!(err < 1e-8, "{err}");
}
