//! `examples/custom_controller.rs`, a controller written outside the crate against the public
//! API (joint-space PD with gravity compensation from the analytic model), run as a user runs
//! it: it must exit 0 on the paper scenario, write the standard outputs with its own channels,
//! and settle where its closed loop says.

use std::path::PathBuf;
use std::process::Command;

use nalgebra::Vector2;

use cosim::fixtures::{SECTION_IV_Q0, table1};
use cosim::model::VecN;

/// `cargo test` builds the examples next to the test binaries' `deps/` directory.
fn example_binary() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().and_then(|d| d.parent()).unwrap();
    dir.join("examples").join("custom_controller")
}

#[test]
fn the_custom_controller_example_runs_and_settles_where_its_closed_loop_says() {
    let out = std::env::temp_dir().join(format!("cosim-example-{}", std::process::id()));
    let status = Command::new(example_binary()).arg(&out).output().unwrap();
    assert!(
        status.status.success(),
        "{}{}",
        String::from_utf8_lossy(&status.stdout),
        String::from_utf8_lossy(&status.stderr)
    );
    for f in [
        "timeseries.csv",
        "summary.json",
        "errors.png",
        "torques.png",
        "poses.png",
        "response.png",
    ] {
        let len = std::fs::metadata(out.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 0, "{f} is missing or empty");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "completed");
    // The paper's diagnostics are not this controller's: the summary says so.
    assert!(summary["metrics"]["max_condition"].is_null());
    assert_eq!(
        summary["metrics"]["rows"], 12001,
        "12 s at 1 ms and the final state"
    );

    let mut csv = csv::Reader::from_path(out.join("timeseries.csv")).unwrap();
    let header = csv.headers().unwrap().clone();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("{name}"))
    };
    assert!(
        col("pd_err3") > col("ffilt_y"),
        "the controller's channels follow the loop's"
    );
    assert!(header.iter().all(|h| h != "det_jm"));
    let last = csv.records().last().unwrap().unwrap();
    let q = VecN::<3>::from_fn(|i, _| last[col(&format!("q{}", i + 1))].parse().unwrap());

    // Equilibrium of the PD loop with exact gravity compensation: Kp (q* − q) = τe = −Jᵀ(q) f,
    // f the final tip force, Kp = 2000 N m/rad as in the example. The plant is Table I exactly
    // (its marker bodies have zero mass), so what is left is the settle: measured residual
    // 1.4e-6 N m. With Kd = 1500 the slowest mode decays as e^{-t / 0.75 s}: e^-16 after the
    // 12 s run.
    let j = table1().kinematics(&q, &VecN::zeros()).jacobian;
    let q_star = VecN::<3>::from(SECTION_IV_Q0);
    // The scenario's q0 is the IK of x0, which the fixture's Section IV start rounds to 1e-6 rad.
    let q0 = VecN::<3>::from_fn(|i, _| summary["reproduce"]["q0"][i].as_f64().unwrap());
    assert!((q0 - q_star).norm() < 1e-5);
    let residual = (q0 - q) * 2000.0 + j.transpose() * Vector2::new(20.0, 10.0);
    println!("equilibrium residual {:.3e} N m", residual.norm());
    assert!(residual.norm() < 1e-4, "{residual}");
    std::fs::remove_dir_all(&out).unwrap();
}
