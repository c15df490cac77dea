//! The hot loop allocates nothing per step: heap allocations are counted by a global allocator
//! around whole runs of different lengths (their counts must be equal: every allocation is
//! set-up) and around many calls of the per-tick functions (their count must be zero).
//!
//! Only allocations through Rust's global allocator are seen. MuJoCo's `mj_step` works in the
//! `mjData` stack it reserved in `mj_makeData` and calls no allocator while stepping.
//!
//! A test binary of its own: the counting `#[global_allocator]` would be every test's allocator
//! in a shared binary, and `cosim bench` and the README name it (`cargo test --release --test
//! alloc`).
#![allow(unsafe_code)]

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::PathBuf;

use nalgebra::Vector2;

use cosim::control::{ControllerConfig, IdealImpedance};
use cosim::cosim::{PlantKind, run};
use cosim::fixtures::{
    PLANAR4_Q0 as Q4, SECTION_IV_Q0 as Q3, planar4_params as four_link_params,
    section_iv_controller as micro_controller,
};
use cosim::model::{ChainParams, PlanarChain, VecN};
use cosim::scenario::Resolved;

thread_local! {
    /// Allocations made by this thread. Per thread, so that tests running in parallel do not
    /// count each other; `const` with a `Drop`-free type, so touching it never allocates.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

/// Counts every allocation (alloc, alloc_zeroed, realloc) and forwards to the system allocator.
struct Counting;

fn count() {
    // `try_with`: during thread teardown the slot may be gone; such allocations are not ours.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every method forwards its arguments unchanged to `System`, which implements
// `GlobalAlloc` correctly, so each contract the caller upholds is passed on intact; the only
// addition is a thread-local counter, which neither allocates nor unwinds.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: forwarded unchanged; the caller upholds `alloc`'s contract.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: forwarded unchanged; the caller upholds `alloc_zeroed`'s contract.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System` through this wrapper, with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: `ptr` came from `System` through this wrapper, with this layout; the caller
        // upholds `realloc`'s contract for `new_size`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations this thread makes while running `f`, and its result.
fn allocations<T>(f: impl FnOnce() -> T) -> (usize, T) {
    let before = ALLOCATIONS.with(Cell::get);
    let r = f();
    (ALLOCATIONS.with(Cell::get) - before, r)
}

/// The paper scenario as shipped (analysis probes included), `duration` s, resolved.
fn paper(duration: f64) -> Resolved {
    let (mut s, path) = common::paper_json();
    s.duration = duration;
    s.resolve(&path, None).expect("paper scenario resolves")
}

/// Allocations of one complete run (set-up, loop, post-pass, dropping the output).
fn run_allocations(r: &Resolved, plant: PlantKind) -> usize {
    let (n, out) = allocations(|| {
        let out = run(r, plant).expect("run starts");
        let summary = (out.log.len(), out.abort.clone());
        drop(out);
        summary
    });
    assert_eq!(
        out,
        (r.ticks + 1, None),
        "the run completes every tick and logs the final state"
    );
    n
}

#[test]
fn a_run_allocates_the_same_for_1200_and_3600_steps() {
    // The snapshots of the arm (more for the longer run) sit in buffers reserved once, so
    // their number does not change the count.
    let short = paper(1.2);
    let long = paper(3.6);
    assert_eq!((short.ticks, long.ticks), (1200, 3600));
    for plant in [PlantKind::Mujoco, PlantKind::Analytic] {
        let a = run_allocations(&short, plant);
        let b = run_allocations(&long, plant);
        assert_eq!(
            a, b,
            "{plant:?}: {a} allocations for 1200 steps but {b} for 3600: something in the loop allocates per step"
        );
        println!("{plant:?}: {a} allocations per run, independent of its length");
    }
}

#[test]
fn per_tick_functions_allocate_nothing() {
    const CALLS: usize = 10_000;
    let p3 = ChainParams::table1();
    let p4 = four_link_params();
    let c3 = PlanarChain::<3>::new(&p3).expect("Table I");
    let c4 = PlanarChain::<4>::new(&p4).expect("4 links");
    let (q3, q4) = (VecN::<3>::from(Q3), VecN::<4>::from(Q4));
    let mut k3 = micro_controller::<3, 1>(&p3, &q3).expect("regular start");
    let mut k4 = micro_controller::<4, 2>(&p4, &q4).expect("regular start");
    let factors = ControllerConfig::section_iv(Vector2::new(0.4, 2.0))
        .target
        .factorise()
        .expect("Section IV target");
    let mut ideal = IdealImpedance::at_rest(&factors, Vector2::new(0.4, 2.0));
    let f = Vector2::new(20.0, 10.0);
    let (n, sum) = allocations(|| {
        let mut sum = 0.0;
        for i in 0..CALLS {
            let mut q = q3;
            q[0] += (i % 64) as f64 * 1e-5;
            let qd = VecN::<3>::from([0.1, -0.2, 0.3]);
            sum += c3.dynamics(&q, &qd).mass_matrix[(0, 0)];
            sum += c3.kinematics(&q, &qd).x.x;
            sum += c3.point_jacobian(1, Vector2::new(0.3, 0.0), &q)[(0, 0)];
            let out = k3
                .tick(&q, &VecN::zeros(), &f, &VecN::zeros(), 1e-3)
                .expect("regular state");
            sum += out.tau[0];
            let mut q = q4;
            q[0] += (i % 64) as f64 * 1e-5;
            sum += c4.dynamics(&q, &VecN::zeros()).coriolis[(1, 2)];
            let out = k4
                .tick(&q, &VecN::zeros(), &f, &VecN::zeros(), 1e-3)
                .expect("regular state");
            sum += out.tau[0];
            ideal.step(&f, 1e-3).expect("finite force");
            sum += ideal.x.x;
        }
        sum
    });
    assert!(sum.is_finite());
    assert_eq!(
        n, 0,
        "{n} allocations in {CALLS} ticks of the analytic model and the controller"
    );
}

#[test]
fn spatial_chain_evaluation_allocates_nothing() {
    const CALLS: usize = 10_000;
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/panda7.xml");
    let model = cosim::mj::Model::from_xml(&path).expect("panda7 loads");
    let arm = cosim::mjcf::spatial_from_mjcf(&model, "panda7.xml", "flange", None)
        .expect("panda7 is a serial chain");
    let chain = cosim::model::spatial::SpatialChain::<7>::new(&arm.params).expect("valid");
    let q0 = VecN::<7>::from([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]);
    let qd = VecN::<7>::from([0.1, -0.2, 0.3, -0.1, 0.2, -0.3, 0.4]);
    let tau = VecN::<7>::from([1.0, 2.0, 3.0, 1.0, 0.5, 0.2, 0.1]);
    let local = nalgebra::Vector3::new(0.01, 0.02, 0.03);
    let (n, sum) = allocations(|| {
        let mut sum = 0.0;
        for i in 0..CALLS {
            let mut q = q0;
            q[0] += (i % 64) as f64 * 1e-5;
            let d = chain.dynamics(&q, &qd);
            sum += d.mass_matrix[(0, 0)] + d.coriolis[(1, 2)] + d.jacobian_dot_qd[0];
            sum += chain.inverse_dynamics(&q, &qd, &tau)[3];
            sum += chain.forward_dynamics(&q, &qd, &tau).expect("SPD")[6];
            sum += chain
                .point_jacobian_dot_qd(3, &local, &q, &qd)
                .expect("link")[1];
            let s = cosim::model::State { q, qd };
            let s = cosim::model::spatial::step(&chain, cosim::model::Scheme::Rk4, &s, 1e-3, &tau)
                .expect("SPD");
            sum += s.q[2];
        }
        sum
    });
    assert!(sum.is_finite());
    assert_eq!(
        n, 0,
        "{n} allocations in {CALLS} evaluations of the spatial chain"
    );
}

#[test]
fn the_spatial_analytic_plant_steps_without_allocating() {
    use cosim::sim::{Plant, SpatialAnalyticPlant, SpatialLoad, SpatialPoint};
    const STEPS: usize = 5_000;
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/panda7.xml");
    let model = cosim::mj::Model::from_xml(&path).expect("panda7 loads");
    let arm = cosim::mjcf::spatial_from_mjcf(&model, "panda7.xml", "flange", None)
        .expect("panda7 is a serial chain");
    let chain = cosim::model::spatial::SpatialChain::<7>::new(&arm.params).expect("valid");
    let q0 = VecN::<7>::from([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]);
    let loads = [
        SpatialLoad {
            at: SpatialPoint::Tip,
            force: nalgebra::Vector3::new(1.0, -2.0, 3.0),
            torque: nalgebra::Vector3::new(0.1, 0.0, -0.1),
        },
        SpatialLoad {
            at: SpatialPoint::Link {
                link: 3,
                point: nalgebra::Vector3::new(0.0, 0.05, 0.0),
            },
            force: nalgebra::Vector3::new(0.0, 5.0, 0.0),
            torque: nalgebra::Vector3::zeros(),
        },
    ];
    for scheme in [
        cosim::model::Scheme::Rk4,
        cosim::model::Scheme::SemiImplicitEuler,
        cosim::model::Scheme::ImplicitVelocity,
    ] {
        let mut plant =
            SpatialAnalyticPlant::new(chain.clone(), &q0, &VecN::zeros(), 1e-3).with_scheme(scheme);
        let (n, q) = allocations(|| {
            for i in 0..STEPS {
                plant.set_loads(&loads[..1 + i % 2]).expect("links exist");
                plant.set_torque(&chain.gravity_torque(&plant.q()));
                plant.step().expect("step");
            }
            plant.q()
        });
        assert!(q.iter().all(|v| v.is_finite()));
        assert_eq!(
            n, 0,
            "{n} allocations in {STEPS} steps of the spatial plant ({scheme:?})"
        );
    }
}

/// The m-dimensional laws on the spatial chain (the paper's with a 3-D position task and with
/// the 6-D pose task, osc-impedance, jt-impedance, computed-torque) tick without allocating.
#[test]
fn the_m_dimensional_laws_tick_without_allocating() {
    use cosim::control::{
        ComputedTorque, Controller, ImpedanceController, ImpedanceTarget, JtImpedance,
        OscImpedance, PaperSettings, Sensed, SpatialPositionLaw7, TaskLawSettings,
    };
    use cosim::model::{ArmModel, PoseTask};
    const CALLS: usize = 2_000;
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/panda7.xml");
    let model = cosim::mj::Model::from_xml(&path).expect("panda7 loads");
    let arm = cosim::mjcf::spatial_from_mjcf(&model, "panda7.xml", "flange", None)
        .expect("panda7 is a serial chain");
    let chain = cosim::model::spatial::SpatialChain::<7>::new(&arm.params).expect("valid");
    let q0 = VecN::<7>::from([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]);
    let qd = VecN::<7>::from([0.1, -0.2, 0.3, -0.1, 0.2, -0.3, 0.4]);
    let x3 = ArmModel::<7, 3>::task_position(&chain, &q0);
    let pose = PoseTask::at(chain.clone(), &q0);
    let x6 = pose.task_position(&q0);
    let mut p3: SpatialPositionLaw7 = ImpedanceController::with_settings(
        chain.clone(),
        PaperSettings::section_iv(x3, 1.0),
        &q0,
        &VecN::zeros(),
    )
    .expect("regular start");
    let mut p6: ImpedanceController<7, 1, 6, PoseTask<7>> = ImpedanceController::with_settings(
        pose.clone(),
        PaperSettings::section_iv(x6, 1.0),
        &q0,
        &VecN::zeros(),
    )
    .expect("regular start");
    let s3 = TaskLawSettings::new(ImpedanceTarget::uniform(0.5, 60.0, 400.0), x3, q0);
    let s6 = TaskLawSettings::new(ImpedanceTarget::uniform(0.5, 60.0, 400.0), x6, q0);
    let mut osc = OscImpedance::new(chain.clone(), &s3).expect("valid");
    let mut jt = JtImpedance::new(pose.clone(), &s6).expect("valid");
    let mut ct = ComputedTorque::new(chain.clone(), &s3, 400.0, 40.0).expect("valid");
    let (n, sum) = allocations(|| {
        let mut sum = 0.0;
        for i in 0..CALLS {
            let mut q = q0;
            q[0] += (i % 64) as f64 * 1e-5;
            let f3 = nalgebra::Vector3::new(1.0, -2.0, 3.0);
            let s = Sensed {
                t: 0.0,
                dt: 1e-3,
                q,
                qd,
                f: f3,
                tau_e: VecN::zeros(),
            };
            sum += Controller::tick(&mut p3, &s).expect("tick")[0];
            sum += osc.tick(&s).expect("tick")[1];
            sum += ct.tick(&s).expect("tick")[2];
            let s6 = Sensed {
                f: nalgebra::SVector::<f64, 6>::new(1.0, -2.0, 3.0, 0.1, 0.0, -0.1),
                t: s.t,
                dt: s.dt,
                q,
                qd,
                tau_e: s.tau_e,
            };
            sum += Controller::tick(&mut p6, &s6).expect("tick")[3];
            sum += jt.tick(&s6).expect("tick")[4];
        }
        sum
    });
    assert!(sum.is_finite());
    assert_eq!(
        n, 0,
        "{n} allocations in {CALLS} ticks of the m-dimensional laws"
    );
}

#[test]
fn the_spatial_mujoco_plant_and_its_sensing_step_without_allocating() {
    use cosim::sim::{
        Plant, SpatialLoad, SpatialMujocoPlant, SpatialNoise, SpatialPlant, SpatialPoint,
        SpatialSensing, SpatialTruth, WrenchSource,
    };
    const STEPS: usize = 2_000;
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/panda7.xml");
    let pm = cosim::mjcf::load_spatial_plant(&path, "flange", None).expect("panda7 loads");
    let arm = cosim::mjcf::spatial_from_mjcf(&pm.model, "panda7.xml", "flange", None)
        .expect("panda7 is a serial chain");
    let chain = cosim::model::spatial::SpatialChain::<7>::new(&arm.params).expect("valid");
    let q0 = VecN::<7>::from([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]);
    // A tip wrench (the tip body's row) and a force off link 3's centre of mass (a transferred
    // moment, refreshed from MuJoCo's kinematics and velocities before every step).
    let loads = [
        SpatialLoad {
            at: SpatialPoint::Tip,
            force: nalgebra::Vector3::new(1.0, -2.0, 3.0),
            torque: nalgebra::Vector3::new(0.1, 0.0, -0.1),
        },
        SpatialLoad {
            at: SpatialPoint::Link {
                link: 3,
                point: nalgebra::Vector3::new(0.0, 0.05, 0.0),
            },
            force: nalgebra::Vector3::new(0.0, 5.0, 0.0),
            torque: nalgebra::Vector3::zeros(),
        },
    ];
    let mut plant =
        SpatialMujocoPlant::<7>::new(&pm.model, &arm, &q0, &VecN::zeros()).expect("plant");
    let noise = SpatialNoise {
        seed: 3,
        q: 1e-4,
        qd: 1e-3,
        force: 0.1,
        torque: 0.01,
    };
    let mut sensing = SpatialSensing::new(noise, WrenchSource::sensor(Some(50.0), 1e-3));
    let (n, q) = allocations(|| {
        for i in 0..STEPS {
            let q = plant.q();
            let truth = SpatialTruth {
                q,
                qd: plant.qd(),
                jacobian: chain.tip_jacobian(&q),
                tip_wrench: nalgebra::Vector6::zeros(),
                tau_e: VecN::zeros(),
            };
            let m = sensing
                .sense(1e-3, &truth, &mut plant, &VecN::zeros())
                .expect("sensor");
            assert!(m.wrench.iter().all(|v| v.is_finite()));
            plant.set_loads(&loads[..1 + i % 2]).expect("links exist");
            plant.set_torque(&chain.gravity_torque(&q));
            plant.step().expect("step");
        }
        plant.q()
    });
    assert!(q.iter().all(|v| v.is_finite()));
    assert_eq!(
        n, 0,
        "{n} allocations in {STEPS} ticks of the MuJoCo spatial plant and spatial sensing"
    );
}

/// The spatial loop (`sim::simulate_spatial`) with the paper's law on panda7 (m = 3) and with
/// osc-impedance on the pose task (m = 6), on MuJoCo with the 6-axis sensor and a link load:
/// a whole run allocates the same for 1200 and 3600 ticks (set-up only; the snapshots, more
/// for the longer run, sit in buffers reserved once).
#[test]
fn a_spatial_loop_run_allocates_the_same_for_1200_and_3600_ticks() {
    use cosim::control::{
        ImpedanceController, ImpedanceTarget, OscImpedance, PaperSettings, SpatialPositionLaw7,
        TaskLawSettings,
    };
    use cosim::forces::Envelope;
    use cosim::model::{ArmModel, PoseTask};
    use cosim::record::{Layout, RecordSink, SinkError};
    use cosim::sim::{
        Actuation, SpatialAppliedLoad, SpatialLoopSetup, SpatialMujocoPlant, SpatialNoise,
        SpatialPoint, SpatialReference, SpatialSensing, SpatialStages, WrenchSource,
        simulate_spatial,
    };
    use nalgebra::Vector3;

    /// Counts rows, keeps nothing.
    struct Rows(usize);
    impl RecordSink for Rows {
        fn begin(&mut self, _: &Layout, _: usize) -> Result<(), SinkError> {
            Ok(())
        }
        fn row(&mut self, _: &[f64]) -> Result<(), SinkError> {
            self.0 += 1;
            Ok(())
        }
        fn end(&mut self) -> Result<(), SinkError> {
            Ok(())
        }
    }

    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/panda7.xml");
    let pm = cosim::mjcf::load_spatial_plant(&path, "flange", None).expect("panda7 loads");
    let arm = cosim::mjcf::spatial_from_mjcf(&pm.model, "panda7.xml", "flange", None)
        .expect("panda7 is a serial chain");
    let chain = cosim::model::spatial::SpatialChain::<7>::new(&arm.params).expect("valid");
    let q0 = VecN::<7>::from([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]);
    let loads = [
        SpatialAppliedLoad {
            at: SpatialPoint::Tip,
            force: Vector3::new(5.0, -3.0, 4.0),
            torque: Vector3::new(0.1, 0.0, -0.1),
            profile: Envelope::Constant { rise: 0.1 },
        },
        SpatialAppliedLoad {
            at: SpatialPoint::Link {
                link: 3,
                point: Vector3::zeros(),
            },
            force: Vector3::new(0.0, 5.0, 0.0),
            torque: Vector3::zeros(),
            profile: Envelope::OnOff {
                times: vec![0.3, 0.9],
                rise: 0.05,
            },
        },
    ];
    let target = ImpedanceTarget::<3>::uniform(0.5, 60.0, 400.0);
    let x3 = ArmModel::<7, 3>::task_position(&chain, &q0);
    let stages = |ticks: usize| SpatialStages {
        sensing: SpatialSensing::new(
            SpatialNoise {
                seed: 1,
                q: 1e-5,
                qd: 1e-4,
                force: 0.01,
                torque: 0.001,
            },
            WrenchSource::sensor(Some(100.0), 1e-3),
        ),
        actuation: Actuation::new(1, ticks, Some(&[87.0; 7])),
    };
    let run3 = |ticks: usize| {
        let snapshots: Vec<f64> = (0..ticks / 100).map(|i| i as f64 * 0.1).collect();
        allocations(|| {
            let mut plant =
                SpatialMujocoPlant::<7>::new(&pm.model, &arm, &q0, &VecN::zeros()).expect("plant");
            let mut law: SpatialPositionLaw7 = ImpedanceController::with_settings(
                chain.clone(),
                PaperSettings::section_iv(x3, 1.0),
                &q0,
                &VecN::zeros(),
            )
            .expect("regular start");
            let reference = SpatialReference {
                target,
                factors: target.factorise().expect("valid"),
                x0: x3,
            };
            let setup = SpatialLoopSetup {
                physics_dt: 1e-3,
                control_every: 1,
                ticks,
                loads: &loads,
                geometry: &chain,
                snapshots: &snapshots,
            };
            let mut sink = Rows(0);
            let out = simulate_spatial(
                &setup,
                &reference,
                &mut plant,
                &mut law,
                &mut stages(ticks),
                &mut sink,
            )
            .expect("runs");
            (sink.0, out.abort, out.poses.times.len())
        })
    };
    let (a, (rows_a, abort_a, poses_a)) = run3(1200);
    let (b, (rows_b, abort_b, poses_b)) = run3(3600);
    assert_eq!((rows_a, rows_b), (1201, 3601));
    assert_eq!((abort_a, abort_b), (None, None));
    assert!(poses_b > poses_a, "{poses_a} {poses_b}");
    assert_eq!(
        a, b,
        "spatial loop, m = 3: {a} allocations for 1200 ticks but {b} for 3600"
    );
    println!("spatial loop (paper, m = 3, MuJoCo): {a} allocations per run");

    let pose = PoseTask::at(chain.clone(), &q0);
    let x6 = pose.task_position(&q0);
    let target6 = ImpedanceTarget::<6>::from_diagonals(
        [0.5, 0.5, 0.5, 0.02, 0.02, 0.02],
        [60.0, 60.0, 60.0, 2.4, 2.4, 2.4],
        [400.0, 400.0, 400.0, 16.0, 16.0, 16.0],
    );
    let run6 = |ticks: usize| {
        allocations(|| {
            let mut plant =
                SpatialMujocoPlant::<7>::new(&pm.model, &arm, &q0, &VecN::zeros()).expect("plant");
            let mut law = OscImpedance::new(pose.clone(), &TaskLawSettings::new(target6, x6, q0))
                .expect("ok");
            let reference = SpatialReference {
                target: target6,
                factors: target6.factorise().expect("valid"),
                x0: x6,
            };
            let setup = SpatialLoopSetup {
                physics_dt: 1e-3,
                control_every: 2,
                ticks,
                loads: &loads,
                geometry: &pose,
                snapshots: &[0.0, 0.5],
            };
            let mut sink = Rows(0);
            let out = simulate_spatial(
                &setup,
                &reference,
                &mut plant,
                &mut law,
                &mut stages(ticks),
                &mut sink,
            )
            .expect("runs");
            (sink.0, out.abort)
        })
    };
    let (a, ra) = run6(600);
    let (b, rb) = run6(1800);
    assert_eq!((ra, rb), ((601, None), (1801, None)));
    assert_eq!(
        a, b,
        "spatial loop, m = 6: {a} allocations for 600 ticks but {b} for 1800"
    );
}
