//! Faults during a run: MuJoCo's instability check, a singular Jacobian, a non-finite torque.
//! Each must stop the run with the time, the state and the reason, and everything logged up to
//! that moment must still be written, marked as aborted: `summary.json` says
//! `"status": "aborted"` with an `abort` object, and the CSV has exactly the rows up to the
//! abort, all finite, none after MuJoCo's reset. The real binary drives every run (in its own
//! temporary working directory, so a `MUJOCO_LOG.TXT` would be seen); the controller's own
//! refusal of a non-finite state is also checked at the library level.
//!
//! The times and messages below are what MuJoCo 2.2.2 and the controller produce for these
//! deterministic inputs (RK4 at 1 ms, one control tick per step); a change in any of them means
//! the fault is detected at a different moment or for a different reason.

use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::Instant;

use nalgebra::Vector2;
use serde_json::{Value, json};

use cosim::control::{ControlError, ControllerConfig, ImpedanceController};
use cosim::model::{ChainParams, PlanarChain, VecN};

use crate::common::{self, ROOT, read_json};

/// The shared case directory (`common::Case`: removed when the case passes, kept on failure),
/// with this corpus's scenario and the run that must stop.
struct Case(common::Case);

impl std::ops::Deref for Case {
    type Target = common::Case;
    fn deref(&self) -> &common::Case {
        &self.0
    }
}

impl Case {
    fn new(name: &str) -> Case {
        Case(common::Case::new(&format!("faults-{name}")))
    }

    /// scenarios/paper.json with an absolute model path and a 1 s duration, mutated by `f`.
    fn scenario(&self, name: &str, f: impl FnOnce(&mut Value)) -> String {
        self.0.scenario(name, |v| {
            v["duration"] = json!(1.0);
            // The stop times below were measured on the paper's sampled law (the default before
            // the consistent one). What these cases test is how a run stops, not the
            // discretisation, and under the consistent law the 1e9 gain trips the det Jm test
            // one tick before MuJoCo's BADQVEL, so the corpus keeps the law it was calibrated on.
            v["controller"]["discretisation"] = json!("sampled");
            f(v);
        })
    }

    /// `cosim ARGS` in the case directory, its raw output.
    fn cosim(&self, args: &[&str]) -> Output {
        common::cosim_in(&self.dir, args)
    }

    /// Runs `scenario` into `<case>/out` and reads what it wrote.
    fn run(&self, scenario: &str, extra: &[&str]) -> Aborted {
        let out = self.path("out");
        let mut args = vec!["run", "--scenario", scenario, "--out", &out];
        if !extra.contains(&"--figures") {
            args.push("--no-figures");
        }
        args.extend(extra.iter().filter(|a| **a != "--figures"));
        let o = self.cosim(&args);
        let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
        let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
        let ctx = format!("--- stderr:\n{stderr}\n--- stdout:\n{stdout}");
        // The README: exit 1 for a run that stopped early, its outputs still written.
        assert_eq!(o.status.code(), Some(1), "{ctx}");
        assert!(
            !stderr.contains("panicked") && !stdout.contains("panicked"),
            "{ctx}"
        );
        assert!(
            !self.dir.join("MUJOCO_LOG.TXT").exists(),
            "MuJoCo wrote MUJOCO_LOG.TXT"
        );
        let dir = PathBuf::from(out);
        let summary = read_json(dir.join("summary.json"));
        let csv = std::fs::read_to_string(dir.join("timeseries.csv")).expect("CSV written");
        let mut lines = csv.lines();
        let header: Vec<String> = lines
            .next()
            .expect("header")
            .split(',')
            .map(str::to_string)
            .collect();
        let rows: Vec<Vec<f64>> = lines
            .map(|l| {
                l.split(',')
                    .map(|v| v.parse::<f64>().expect("CSV holds numbers"))
                    .collect()
            })
            .collect();
        let a = &summary["abort"];
        assert_eq!(summary["status"], "aborted", "{summary:#}");
        let nums = |v: &Value| -> Vec<f64> {
            v.as_array()
                .expect("array")
                .iter()
                .map(|x| x.as_f64().expect("number"))
                .collect()
        };
        let aborted = Aborted {
            time: a["time"].as_f64().expect("abort.time"),
            reason: a["reason"].as_str().expect("abort.reason").to_string(),
            q: nums(&a["q"]),
            qd: nums(&a["qd"]),
            header,
            rows,
            summary,
            stdout,
            dir,
        };
        aborted.check_log();
        aborted
    }
}

/// What an aborted run wrote.
#[derive(Debug)]
struct Aborted {
    time: f64,
    reason: String,
    q: Vec<f64>,
    qd: Vec<f64>,
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
    summary: Value,
    stdout: String,
    dir: PathBuf,
}

impl Aborted {
    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }

    fn q_of(&self, row: &[f64]) -> Vec<f64> {
        let i = self.col("q1");
        row[i..i + 3].to_vec()
    }

    fn qd_of(&self, row: &[f64]) -> Vec<f64> {
        let i = self.col("qd1");
        row[i..i + 3].to_vec()
    }

    /// The invariants of every aborted run: the abort record is complete and finite, the rows
    /// are consecutive 1 ms ticks from 0 that end at (or one tick before) the abort, every value
    /// is finite, no row comes from a MuJoCo reset (time back at 0, q back at qpos0 = 0), the
    /// summary counts the same rows, and stdout says where it stopped.
    fn check_log(&self) {
        assert!(self.time.is_finite() && self.time >= 0.0, "{self:?}");
        assert!(!self.reason.is_empty());
        assert_eq!((self.q.len(), self.qd.len()), (3, 3));
        assert!(self.q.iter().chain(&self.qd).all(|v| v.is_finite()));
        assert!(!self.rows.is_empty(), "no rows before the abort");
        let t = self.col("t");
        for (k, r) in self.rows.iter().enumerate() {
            assert_eq!(r.len(), self.header.len(), "row {k} width");
            assert!(r.iter().all(|v| v.is_finite()), "row {k} not finite: {r:?}");
            // The loop computes t = k · dtc, exactly what is logged.
            assert_eq!(r[t], k as f64 * 0.001, "row {k} is not tick {k}");
            assert_ne!(
                self.q_of(r),
                vec![0.0; 3],
                "row {k} is MuJoCo's reset state"
            );
        }
        let last = self.rows.last().unwrap()[t];
        // The last logged tick is the abort time (a plant step failed after the tick was
        // logged) or the tick before (the controller refused the tick, nothing was logged).
        // 1e-9 s: both are k · 0.001 computed the same way, apart from one ZOH sub-step sum.
        assert!(
            (last - self.time).abs() < 1e-9 || (last + 0.001 - self.time).abs() < 1e-9,
            "last row t = {last}, abort at {}",
            self.time
        );
        assert_eq!(
            self.summary["metrics"]["rows"].as_u64(),
            Some(self.rows.len() as u64)
        );
        assert!(
            self.stdout
                .contains(&format!("STOPPED at t = {:.4} s", self.time)),
            "{}",
            self.stdout
        );
    }
}

/// The same f64s, one from the CSV, one from summary.json: both are written shortest
/// round-trip and read back exactly (`str::parse`, and serde_json with the crate's
/// `float_roundtrip` feature), so they must be bit-identical.
fn assert_same(csv: &[f64], json: &[f64]) {
    assert_eq!(csv, json);
}

/// The abort time is k · 0.001 for the tick k where it stopped: equal to the decimal literal up
/// to the rounding of that product (1e-12 s is a few hundred ulps at 1 s).
fn assert_time(a: &Aborted, t: f64) {
    assert!(
        (a.time - t).abs() < 1e-12,
        "stopped at {} s, not {t} s: {a:?}",
        a.time
    );
}

// ---------------------------------------------------------------------------------------------
// (a) MuJoCo's instability check.

#[test]
fn mujoco_instability_stops_the_run_with_its_warning() {
    let c = Case::new("badctrl");
    let s = c.scenario("huge_gain.json", |v| {
        v["controller"]["kp_ctrl"] = json!(1e9)
    });
    let a = c.run(&s, &[]);
    // The torque grows ~3e4-fold per tick and passes MuJoCo's 1e10 bound on ctrl at 3 ms
    // (1.06e10 N m). With the former 1e-6 kg marker bodies the loop started from a slightly
    // different error and this run failed one tick later on qvel (BADQVEL, which
    // tests/plant/mj_wrapper.rs and tests/lifecycle.rs cover); either is MuJoCo's instability check.
    assert_time(&a, 0.003);
    assert!(
        a.reason.starts_with(
            "plant: MuJoCo warning at t = 0.0030 s (BADCTRL): Nan, Inf or huge value in CTRL"
        ) && a.reason.contains("The simulation is unstable"),
        "{}",
        a.reason
    );
    // Ticks 0..=3 ms were logged; the step from the last one failed, and the abort state is the
    // state of that last row.
    assert_eq!(a.rows.len(), 4);
    let last = a.rows.last().unwrap();
    assert_same(&a.q_of(last), &a.q);
    assert_same(&a.qd_of(last), &a.qd);
}

#[test]
fn instability_after_a_huge_push_keeps_every_row_before_it_unchanged() {
    let c = Case::new("badqacc");
    // Identical scenarios but for a 1e307 N push on the elbow from t = 0.1 s on; before it, both
    // runs must log bit-identical rows.
    let push = |value: f64| {
        move |v: &mut Value| {
            v["forces"] = json!([{"at": "elbow", "profile": {"kind": "on_off", "value": [value, value], "times": [0.1]}}]);
        }
    };
    let s = c.scenario("push.json", push(1e307));
    let a = c.run(&s, &[]);
    assert_time(&a, 0.1);
    assert!(
        a.reason.starts_with(
            "plant: MuJoCo warning at t = 0.1000 s (BADQACC): Nan, Inf or huge value in QACC"
        ),
        "{}",
        a.reason
    );
    assert_eq!(a.rows.len(), 101, "ticks 0..=100 ms");

    let r = Case::new("badqacc_reference");
    let s = r.scenario("push.json", push(1.0));
    let out = r.path("out");
    let o = r.cosim(&["run", "--scenario", &s, "--out", &out, "--no-figures"]);
    assert_eq!(o.status.code(), Some(0));
    let reference = std::fs::read_to_string(Path::new(&out).join("timeseries.csv")).unwrap();
    let aborted = std::fs::read_to_string(a.dir.join("timeseries.csv")).unwrap();
    let (ref_lines, ab_lines): (Vec<&str>, Vec<&str>) =
        (reference.lines().collect(), aborted.lines().collect());
    // Header + the 100 rows before the push: the same bytes.
    assert_eq!(ab_lines[..101], ref_lines[..101]);
    // The row at 0.1 s has the same state (the push had not acted yet) and the push logged.
    let row = &a.rows[100];
    let reference_row: Vec<f64> = ref_lines[101]
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(a.q_of(row), a.q_of(&reference_row));
    assert_eq!(a.qd_of(row), a.qd_of(&reference_row));
    assert_eq!(row[a.col("fo_x")], 1e307);
    assert_same(&a.q, &a.q_of(row));
}

#[test]
fn analytic_plant_blow_up_stops_the_run_too() {
    let c = Case::new("analytic");
    let s = c.scenario("huge_gain.json", |v| {
        v["controller"]["kp_ctrl"] = json!(1e9)
    });
    let a = c.run(&s, &["--plant", "analytic"]);
    assert_time(&a, 0.005);
    assert_eq!(
        a.reason,
        "plant: analytic plant: the mass matrix is not positive definite (non-finite state)"
    );
    assert_eq!(a.rows.len(), 6);
    assert_eq!(a.summary["reproduce"]["plant"], "analytic");
}

// ---------------------------------------------------------------------------------------------
// (b) Singular Jacobian.

/// x0 on the ray through the start point, 3.55 m from the base (the reach is 3.6 m): the arm
/// stretches towards the boundary, where J M⁻¹ Jᵀ and Jm degenerate.
fn towards_the_boundary(v: &mut Value) {
    let k = 3.55 / (0.4f64.hypot(2.0));
    v["controller"]["x0"] = json!([0.4 * k, 2.0 * k]);
    v["forces"] = json!([]);
}

#[test]
fn ill_conditioned_task_jacobian_stops_the_run() {
    let c = Case::new("cond");
    let s = c.scenario("stretch.json", |v| {
        towards_the_boundary(v);
        v["controller"]["singularity"] = json!({"policy": "stop", "max_condition": 10});
    });
    let a = c.run(&s, &[]);
    assert_time(&a, 0.106);
    assert!(
        a.reason.starts_with("controller: singular configuration at q = [1.36518, 0.313046, -0.877472] rad: cond(J M⁻¹ Jᵀ) = 10.08 exceeds singularity.max_condition = 10"),
        "{}",
        a.reason
    );
    // The reason's q is the abort state to 6 significant digits.
    for (got, shown) in a.q.iter().zip([1.36518, 0.313046, -0.877472]) {
        assert!(
            (got - shown).abs() <= 5e-6 * shown.abs(),
            "{got} vs {shown}"
        );
    }
    // The refused tick is not logged: 106 rows, the last one still below the limit and the
    // condition number rising into it.
    assert_eq!(a.rows.len(), 106);
    let cond: Vec<f64> = a.rows.iter().map(|r| r[a.col("cond")]).collect();
    let last = *cond.last().unwrap();
    assert!(last < 10.0 && last > 9.5, "{last}");
    assert!(cond.windows(2).rev().take(20).all(|w| w[1] > w[0]));
}

#[test]
fn degenerate_null_space_basis_stops_the_run() {
    let c = Case::new("detjm");
    let s = c.scenario("stretch.json", towards_the_boundary);
    let a = c.run(&s, &[]);
    assert_time(&a, 0.114);
    assert!(
        a.reason
            .starts_with("controller: degenerate null-space basis crossed at q = ")
            && a.reason
                .contains("det Jm changed sign from 0.003394 to -0.001347 m²"),
        "{}",
        a.reason
    );
    assert_eq!(a.rows.len(), 114);
    let det = a.rows.last().unwrap()[a.col("det_jm")];
    // The last logged det Jm is the "from" value of the message (4 significant digits).
    assert!((det - 0.003394).abs() < 5e-7, "{det}");
}

#[test]
fn paper_literal_stops_when_the_target_leaves_the_workspace() {
    let c = Case::new("literal");
    let a = c.run(&format!("{ROOT}/scenarios/paper-literal.json"), &[]);
    assert_time(&a, 0.876);
    assert!(
        a.reason.starts_with("the impedance target left the workspace: its equilibrium x0 + Gd⁻¹ f = [200.400, 102.000] m")
            && a.reason.contains("det Jm changed sign"),
        "{}",
        a.reason
    );
    assert_eq!(a.rows.len(), 876);
}

// ---------------------------------------------------------------------------------------------
// (c) Non-finite torque: through the public inputs, a finite but absurd force whose torque
// overflows; at the library level, a NaN state.

#[test]
fn overflowing_joint_torque_stops_the_run() {
    let c = Case::new("tau_inf");
    // 1e307 N at the tip from 0.1 s: τ̂e = −Jᵀ f is still finite (|J| < 3.6 m), the task force
    // J#ᵀ τ̂e + Mx ẍr overflows.
    let s = c.scenario("push.json", |v| {
        v["forces"] = json!([{"at": "tip", "profile": {"kind": "on_off", "value": [1e307, 1e307], "times": [0.1]}}]);
    });
    let a = c.run(&s, &[]);
    assert_time(&a, 0.1);
    assert!(
        a.reason
            .ends_with("non-finite joint torque τ at q = [1.02215, 1.60927, -2.63142] rad"),
        "{}",
        a.reason
    );
    assert_eq!(
        a.rows.len(),
        100,
        "ticks 0..99 ms; the refused tick is not logged"
    );
    assert!(a.rows.iter().all(|r| r[a.col("f_x")] == 0.0));
}

#[test]
fn overflowing_external_torque_stops_the_run() {
    let c = Case::new("taue_inf");
    let s = c.scenario("push.json", |v| {
        v["forces"] = json!([{"at": "elbow", "profile": {"kind": "on_off", "value": [1.7e308, 1.7e308], "times": [0.1]}}]);
    });
    let a = c.run(&s, &[]);
    assert_time(&a, 0.1);
    assert_eq!(
        a.reason,
        "controller: non-finite input τ̂e at q = [1.02215, 1.60927, -2.63142] rad"
    );
    assert_eq!(a.rows.len(), 100);
}

fn section_iv_controller() -> (ImpedanceController<3, 1>, VecN<3>) {
    let chain = PlanarChain::<3>::new(&ChainParams::table1()).unwrap();
    let q0 = VecN::<3>::from([1.022148, 1.609267, -2.631415]);
    let cfg = ControllerConfig::section_iv(Vector2::new(0.4, 2.0));
    let c = ImpedanceController::<3, 1>::new(chain, cfg, &q0, &VecN::zeros()).unwrap();
    (c, q0)
}

#[test]
fn controller_refuses_non_finite_inputs_without_advancing() {
    let (mut ctrl, q0) = section_iv_controller();
    let (mut fresh, _) = section_iv_controller();
    let zero = VecN::<3>::zeros();
    let f = Vector2::new(20.0, 10.0);
    let xi = ctrl.xi();
    let mut q_nan = q0;
    q_nan[1] = f64::NAN;
    let mut qd_inf = zero;
    qd_inf[2] = f64::INFINITY;
    let mut tau_nan = zero;
    tau_nan[0] = f64::NAN;
    let cases: [(VecN<3>, VecN<3>, Vector2<f64>, VecN<3>, &str); 4] = [
        (q_nan, zero, f, zero, "input q"),
        (q0, qd_inf, f, zero, "input q̇"),
        (
            q0,
            zero,
            Vector2::new(f64::NAN, 0.0),
            zero,
            "input f_filter",
        ),
        (q0, zero, f, tau_nan, "input τ̂e"),
    ];
    for (q, qd, ff, te, what) in cases {
        match ctrl.tick(&q, &qd, &ff, &te, 1e-3) {
            Err(e @ ControlError::NonFinite { .. }) => {
                let msg = e.to_string();
                assert!(
                    msg.starts_with(&format!("non-finite {what} at q = ")),
                    "{msg}"
                );
            }
            other => panic!("{what}: expected NonFinite, got {other:?}"),
        }
        // "On error nothing is advanced".
        assert_eq!(ctrl.xi(), xi, "{what}");
    }
    assert!(matches!(
        ctrl.tick(&q0, &zero, &f, &zero, f64::NAN),
        Err(ControlError::InvalidPeriod { .. })
    ));
    // After the refusals the controller computes exactly what a fresh one does.
    let a = ctrl.tick(&q0, &zero, &f, &zero, 1e-3).unwrap();
    let b = fresh.tick(&q0, &zero, &f, &zero, 1e-3).unwrap();
    assert_eq!(a.tau, b.tau);
    assert!(a.tau.iter().all(|t| t.is_finite()));
}

// ---------------------------------------------------------------------------------------------
// An output directory that cannot be written is found before any simulation starts.

#[test]
fn unwritable_output_directory_fails_before_simulating() {
    let c = Case::new("unwritable");
    let file = c.path("afile");
    std::fs::write(&file, "a regular file\n").unwrap();
    // 1000 s of simulated time: simulating it takes ~24 s on this 2-core machine (300 s took
    // 7.2 s, measured), so finishing within 3 s proves nothing was simulated.
    let s = c.scenario("long.json", |v| v["duration"] = json!(1000.0));
    let out = format!("{file}/out");
    let t0 = Instant::now();
    let o = c.cosim(&["run", "--scenario", &s, "--out", &out, "--no-figures"]);
    let elapsed = t0.elapsed().as_secs_f64();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("cannot write {out}")) && stderr.contains("Not a directory"),
        "{stderr}"
    );
    assert!(elapsed < 3.0, "took {elapsed} s: it simulated first");
    assert!(
        o.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let entries: Vec<_> = std::fs::read_dir(&c.dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(entries.len(), 2, "only the inputs: {entries:?}");
}

#[test]
fn aborted_run_still_draws_its_figures() {
    let c = Case::new("figures");
    let s = c.scenario("huge_gain.json", |v| {
        v["controller"]["kp_ctrl"] = json!(1e9)
    });
    let a = c.run(&s, &["--figures"]);
    for f in ["errors.png", "torques.png", "poses.png", "response.png"] {
        let len = std::fs::metadata(a.dir.join(f))
            .unwrap_or_else(|e| panic!("{f}: {e}"))
            .len();
        assert!(len > 1000, "{f} is {len} bytes");
    }
}
