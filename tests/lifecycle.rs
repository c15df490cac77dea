//! Memory safety of the MuJoCo wrapper's ownership: models and data created and dropped many
//! times without growth in resident memory, every drop order the borrow checker allows, and the
//! error paths (an engine error unwinding out of a C call, MuJoCo's instability reset) dropping
//! cleanly. That a `Data` cannot outlive its `Model` is a compile-time property, checked by the
//! `compile_fail` doc-tests in `src/mj/mod.rs`.
//!
//! RSS is process-wide and the test harness runs tests on parallel threads, so every test here
//! takes [`LOCK`]: nothing else allocates while a measurement is running. For the same reason
//! this file is a test binary of its own: a test of another file in the same process would
//! allocate beside a measurement without taking the lock.

mod common;

use std::sync::Mutex;
use std::time::Instant;

use cosim::mj::{Data, MjError, Model, ObjKind};

use common::PLANAR3;

static LOCK: Mutex<()> = Mutex::new(());

/// A small two-link planar chain, compiled from memory.
const SMALL: &str = r#"<mujoco model="small">
  <size nstack="2000"/>
  <option timestep="0.001" gravity="0 -9.81 0"><flag contact="disable"/></option>
  <worldbody>
    <body name="a">
      <joint name="j1" type="hinge" axis="0 0 1"/>
      <inertial pos="0.5 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
      <body name="b" pos="1 0 0">
        <joint name="j2" type="hinge" axis="0 0 1"/>
        <inertial pos="0.5 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
        <site name="tip" pos="1 0 0"/>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="j1"/><motor joint="j2"/></actuator>
</mujoco>"#;

// SAFETY: glibc's `int malloc_trim(size_t pad)` has no preconditions: it only returns free heap
// memory to the kernel, so calling it is safe at any time.
unsafe extern "C" {
    safe fn malloc_trim(pad: usize) -> std::ffi::c_int;
}

/// Resident set size of this process, bytes (`VmRSS` in /proc/self/status), after returning the
/// allocator's free memory to the kernel: memory an earlier test freed but glibc kept resident
/// would otherwise absorb a leak without any growth.
fn rss() -> u64 {
    malloc_trim(0);
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    let line = status
        .lines()
        .find(|l| l.starts_with("VmRSS:"))
        .expect("VmRSS line");
    let kb: u64 = line
        .split_whitespace()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .expect("VmRSS value");
    kb * 1024
}

/// Runs `cycle` `warmup` times (so the allocator's pools and MuJoCo's one-time state exist),
/// then `n` times, and returns the RSS growth over the `n` cycles.
fn growth(warmup: usize, n: usize, mut cycle: impl FnMut()) -> i64 {
    for _ in 0..warmup {
        cycle();
    }
    let before = rss();
    for _ in 0..n {
        cycle();
    }
    rss() as i64 - before as i64
}

/// Growth allowed over a whole loop: 4 MiB. Measured with `std::mem::forget` on this machine
/// (see [`rss_measurement_sees_a_leak_of_one_small_model_per_cycle`]): a leaked 2-link model
/// adds ~11 KiB of RSS and a leaked data ~3 MiB, so leaking either once per cycle over the loops
/// below (2 000 to 10 000 cycles) grows RSS by 22 MiB or more. The slack covers allocator
/// bookkeeping and page-granular noise, which does not scale with the cycle count.
const SLACK: i64 = 4 << 20;

#[test]
fn rss_measurement_sees_a_leak_of_one_small_model_per_cycle() {
    let _g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    // Deliberately leaks 1 000 small models (~11 MiB) to show the measurement would notice:
    // the smallest leak the loops below are meant to catch.
    let g = growth(10, 1_000, || {
        std::mem::forget(Model::from_xml_str(SMALL).expect("small model"));
    });
    println!("1 000 leaked models: RSS growth {} KiB", g / 1024);
    assert!(g > SLACK, "a leak of 1 000 models went unseen: {g} bytes");
}

#[test]
fn ten_thousand_models_and_data_do_not_grow_memory() {
    let _g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let t0 = Instant::now();
    let g = growth(200, 10_000, || {
        let m = Model::from_xml_str(SMALL).expect("small model");
        let mut d = Data::new(&m).expect("data");
        d.step().expect("step");
        drop(d);
        drop(m);
    });
    println!(
        "10 000 Model::from_xml_str + Data::new + step + drops: {:.2} s, RSS growth {} KiB",
        t0.elapsed().as_secs_f64(),
        g / 1024
    );
    assert!(
        g < SLACK,
        "RSS grew by {g} bytes over 10 000 model+data cycles"
    );
}

#[test]
fn ten_thousand_data_on_one_model_do_not_grow_memory() {
    let _g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    // planar3: nstack = 20000, so each data is ~160 KB; a leak would add ~1.6 GB.
    let m = Model::from_xml(PLANAR3).expect("planar3");
    let t0 = Instant::now();
    let g = growth(200, 10_000, || {
        let mut d = Data::new(&m).expect("data");
        d.forward().expect("forward");
    });
    println!(
        "10 000 planar3 Data::new + forward + drop: {:.2} s, RSS growth {} KiB",
        t0.elapsed().as_secs_f64(),
        g / 1024
    );
    assert!(g < SLACK, "RSS grew by {g} bytes over 10 000 data cycles");
}

#[test]
fn models_loaded_from_file_do_not_grow_memory() {
    let _g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let t0 = Instant::now();
    let g = growth(100, 2_000, || {
        let m = Model::from_xml(PLANAR3).expect("planar3");
        let _d = Data::new(&m).expect("data");
    });
    println!(
        "2 000 planar3 loads from file: {:.2} s, RSS growth {} KiB",
        t0.elapsed().as_secs_f64(),
        g / 1024
    );
    assert!(g < SLACK, "RSS grew by {g} bytes over 2 000 file loads");
}

#[test]
fn failed_loads_do_not_grow_memory() {
    let _g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    // The error path frees the VFS and whatever the compiler allocated before giving up.
    let bad = SMALL.replace("diaginertia=\"0.1 0.1 0.1\"", "diaginertia=\"1 1 50\"");
    let g = growth(100, 2_000, || {
        let e = Model::from_xml_str(&bad).expect_err("A + B < C");
        assert!(matches!(e, MjError::Load { .. }));
    });
    assert!(g < SLACK, "RSS grew by {g} bytes over 2 000 failed loads");
}

#[test]
fn engine_errors_and_instability_resets_drop_cleanly() {
    let _g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let m = Model::from_xml_str(SMALL).expect("small model");
    let g = growth(100, 2_000, || {
        let mut d = Data::new(&m).expect("data");
        // mju_error unwinds out of mj_objectVelocity (a joint is not a valid kind there).
        let e = d
            .object_velocity(ObjKind::Joint, 0, false)
            .expect_err("engine error");
        assert!(matches!(e, MjError::Engine(_)), "{e:?}");
        assert_eq!(d.forward(), Err(MjError::Poisoned));
        d.reset();
        // A NaN velocity: MuJoCo warns (BADQVEL) and resets the data itself.
        d.qvel_mut()[0] = f64::NAN;
        assert!(matches!(d.step(), Err(MjError::Warning { .. })));
        d.step().expect("steps again after MuJoCo's reset");
    });
    assert!(g < SLACK, "RSS grew by {g} bytes over 2 000 error cycles");
}

#[test]
fn every_drop_order_the_borrow_checker_allows_is_sound() {
    let _g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    for _ in 0..100 {
        let m = Model::from_xml_str(SMALL).expect("small model");
        // Several data on one model, dropped in creation order, reverse order and interleaved.
        let d1 = Data::new(&m).expect("d1");
        let d2 = Data::new(&m).expect("d2");
        let d3 = Data::new(&m).expect("d3");
        drop(d2);
        drop(d1);
        let d4 = Data::new(&m).expect("d4");
        drop(d3);
        drop(d4);
        // Data moved into a container and dropped with it, then the model moved and dropped.
        let v: Vec<Data<'_>> = (0..3).map(|_| Data::new(&m).expect("data")).collect();
        drop(v);
        let moved = m;
        let d5 = Data::new(&moved).expect("d5");
        assert_eq!(d5.time(), 0.0);
        drop(d5);
        drop(moved);
    }
    // Data sent to other threads, borrowing one model shared between them (scoped threads end
    // before the model is dropped).
    let m = Model::from_xml_str(SMALL).expect("small model");
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                for _ in 0..100 {
                    let mut d = Data::new(&m).expect("data");
                    d.step().expect("step");
                }
            });
        }
    });
}
