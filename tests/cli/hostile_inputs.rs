//! The second corpus of hostile inputs, after `bad_inputs`: numbers too large for what the run can
//! hold, files that are not files, names that escape the output directory, and journals that
//! no longer describe the scenario they were made from. Every case runs the real `cosim`
//! binary in its own temporary directory and is judged by `Run::rejects` (tests/common/mod.rs): exit
//! code 2, the message naming the field or value and what was expected, no panic, no
//! `summary.json` or `timeseries.csv` anywhere. Everything is refused before a case would
//! simulate, so each takes milliseconds; the few that simulate use 0.05 s scenarios.

use crate::common::{Case, PLANAR3, Run, quick, sweep_ok};
use serde_json::json;

/// `cosim sweep --scenario <short paper scenario> --out <case>/out` plus `extra`.
fn sweep(c: &Case, extra: &[&str]) -> Run {
    let s = c.scenario("base.json", |_| {});
    let out = c.path("out");
    let mut args = vec!["sweep", "--scenario", &s, "--out", &out];
    args.extend_from_slice(extra);
    c.cosim(&args)
}

/// Makes a FIFO at `name` in the case directory (through mkfifo(1): tests keep no `unsafe`).
fn fifo(c: &Case, name: &str) -> String {
    let p = c.path(name);
    let ok = std::process::Command::new("mkfifo")
        .arg(&p)
        .status()
        .expect("mkfifo runs");
    assert!(ok.success(), "mkfifo {p}");
    p
}

// =============================================================================================
// Delay against the run's length (the scenario has 0.05 s = 50 control ticks of 1 ms).

#[test]
fn delay_as_long_as_the_run() {
    let c = Case::new("h_delay_run");
    let s = c.scenario("s.json", |v| v["delay_ticks"] = json!(50));
    c.run_scenario(&s).rejects(&[
        "delay_ticks: 50 ticks is not shorter than the run (50 control ticks)",
        "expected 0 to 49",
    ]);
}

#[test]
fn delay_u64_max() {
    let c = Case::new("h_delay_max");
    let s = c.scenario("s.json", |v| v["delay_ticks"] = json!(u64::MAX));
    c.run_scenario(&s)
        .rejects(&["delay_ticks: 18446744073709551615 ticks is not shorter than the run"]);
}

#[test]
fn delay_1e12() {
    let c = Case::new("h_delay_1e12");
    let s = c.scenario("s.json", |v| v["delay_ticks"] = json!(1_000_000_000_000u64));
    c.run_scenario(&s)
        .rejects(&["delay_ticks: 1000000000000 ticks is not shorter than the run"]);
}

#[test]
fn delay_1e7_on_a_short_run() {
    let c = Case::new("h_delay_1e7");
    let s = c.scenario("s.json", |v| v["delay_ticks"] = json!(10_000_000));
    c.run_scenario(&s)
        .rejects(&["delay_ticks: 10000000 ticks", "expected 0 to 49"]);
}

#[test]
fn sweep_delay_range_beyond_the_run() {
    let c = Case::new("h_sw_delay");
    sweep(&c, &["--vary", "delay=0:1e12:2"]).rejects(&[
        "--vary delay: 1000000000000 ticks is not shorter than the run (50 control ticks of 0.001 s)",
        "expected delays from 0 to 49",
    ]);
}

#[test]
fn sweep_delay_list_beyond_the_run() {
    let c = Case::new("h_sw_delay_list");
    sweep(&c, &["--vary", "delay=0,1,50"])
        .rejects(&["--vary delay: 50 ticks is not shorter than the run"]);
}

// =============================================================================================
// Grid and sample sizes, bounded before anything is allocated, with the memory they would take.

#[test]
fn sweep_grid_of_1e10_cases() {
    let c = Case::new("h_sw_grid");
    sweep(
        &c,
        &["--vary", "payload=0:1:100000", "--vary", "kq=1:2:100000"],
    )
    .rejects(&[
        "--vary: the grid has 1e10 cases (payload 100000 × kq 100000)",
        "at most 100000 are supported",
        "about 10 TB of memory",
    ]);
}

#[test]
fn sweep_one_parameter_with_1e9_values() {
    let c = Case::new("h_sw_payload_n");
    sweep(&c, &["--vary", "payload=0:2:1000000000"]).rejects(&[
        "N = 1000000000 values: at most 100000 cases are supported",
        "about 1 TB of memory",
    ]);
}

#[test]
fn sweep_seed_grid_with_1e9_values_is_refused_before_it_is_listed() {
    // Whole-value parameters are checked value by value: the count must be refused first, or
    // the check itself allocates 8 GB.
    let c = Case::new("h_sw_seed_n");
    sweep(&c, &["--vary", "seed=0:1e9:1000000000"])
        .rejects(&["N = 1000000000 values: at most 100000 cases"]);
}

#[test]
fn sweep_samples_with_their_memory() {
    let c = Case::new("h_mc_big");
    sweep(
        &c,
        &["--samples", "100000000", "--dist", "payload=uniform:0:1"],
    )
    .rejects(&[
        "--samples 100000000: expected a number of cases from 1 to 100000",
        "about 102 GB of memory",
    ]);
}

// =============================================================================================
// Seeds and tick counts must be exact integers (an f64 holds whole numbers exactly up to 2^53).

#[test]
fn sweep_seed_range_beyond_2_pow_53() {
    let c = Case::new("h_sw_seed");
    sweep(&c, &["--vary", "seed=1e20:2e20:2"]).rejects(&[
        "seed must take whole values >= 0 and at most 2^53 = 9007199254740992 (exact integers)",
        "100000000000000000000 is not",
    ]);
}

#[test]
fn sweep_seed_list_with_u64_max() {
    let c = Case::new("h_sw_seed_max");
    sweep(&c, &["--vary", "seed=1,18446744073709551615"])
        .rejects(&["seed must take whole values >= 0 and at most 2^53"]);
}

#[test]
fn sweep_delay_list_beyond_2_pow_53() {
    let c = Case::new("h_sw_delay_exact");
    sweep(&c, &["--vary", "delay=0,1e17"])
        .rejects(&["delay must take whole values >= 0 and at most 2^53"]);
}

#[test]
fn scenario_seed_not_an_integer() {
    let c = Case::new("h_seed_float");
    let s = c.scenario("s.json", |v| {
        v["noise"] = json!({"q": 1e-4, "seed": 1e20});
    });
    c.run_scenario(&s).rejects(&["noise.seed", "expected u64"]);
}

// =============================================================================================
// Threads: at least 1, at most 8 per core.

#[test]
fn sweep_threads_u64_max() {
    let c = Case::new("h_thr_max");
    sweep(
        &c,
        &[
            "--vary",
            "payload=0:1:2",
            "--threads",
            "18446744073709551615",
        ],
    )
    .rejects(&[
        "--threads 18446744073709551615: expected 1 to",
        "worker threads (8 per core",
    ]);
}

#[test]
fn sweep_threads_10000() {
    let c = Case::new("h_thr_10000");
    sweep(&c, &["--vary", "payload=0:1:2", "--threads", "10000"])
        .rejects(&["--threads 10000: expected 1 to"]);
}

#[test]
fn margin_threads_10000() {
    let c = Case::new("h_thr_margin");
    let s = c.scenario("s.json", |_| {});
    c.cosim(&[
        "margin",
        "--scenario",
        &s,
        "--param",
        "payload",
        "--criterion",
        "stable",
        "--threads",
        "10000",
    ])
    .rejects(&["--threads 10000: expected 1 to"]);
}

#[test]
fn compare_threads_10000() {
    let c = Case::new("h_thr_compare");
    let s = c.scenario("s.json", |_| {});
    let out = c.path("out");
    c.cosim(&[
        "compare",
        "--scenario",
        &s,
        "--out",
        &out,
        "--threads",
        "10000",
    ])
    .rejects(&["--threads 10000: expected 1 to"]);
}

// =============================================================================================
// Time steps: > 0, and few enough steps that verify's trajectory ends.

#[test]
fn verify_timestep_zero() {
    let c = Case::new("h_ver_ts0");
    let m = c.planar3_with("m.xml", r#"timestep="0.001""#, r#"timestep="0""#);
    c.cosim(&["verify", "--model", &m]).rejects(&[
        "m.xml: timestep 0 s: expected a finite time step > 0 s",
        "<option timestep>",
    ]);
}

#[test]
fn verify_timestep_1e_12() {
    let c = Case::new("h_ver_ts12");
    let m = c.planar3_with("m.xml", r#"timestep="0.001""#, r#"timestep="1e-12""#);
    c.cosim(&["verify", "--model", &m])
        .rejects(&["timestep 0.000000000001 s", "at most 1e7 steps"]);
}

#[test]
fn verify_states_1e12() {
    let c = Case::new("h_ver_states");
    let m = PLANAR3.to_string();
    c.cosim(&["verify", "--model", &m, "--states", "1000000000000"])
        .rejects(&["--states 1000000000000: expected at most 1000000 random states"]);
}

#[test]
fn run_model_timestep_zero() {
    let c = Case::new("h_run_ts0");
    let m = c.planar3_with("m.xml", r#"timestep="0.001""#, r#"timestep="0""#);
    let s = c.scenario("s.json", |v| {
        v["plant"]["model"] = json!(m);
        v.as_object_mut().expect("object").remove("physics_dt");
        v.as_object_mut().expect("object").remove("control_period");
    });
    c.run_scenario(&s).rejects(&[
        "physics_dt: 0 (the model's timestep): expected a finite time step > 0 s",
        "m.xml",
    ]);
}

#[test]
fn run_physics_step_1e_12() {
    let c = Case::new("h_run_dt12");
    let s = c.scenario("s.json", |v| {
        v["physics_dt"] = json!(1e-12);
        v["control_period"] = json!(1e-12);
    });
    c.run_scenario(&s)
        .rejects(&["duration", "control ticks", "at most 50000000"]);
}

// =============================================================================================
// Files that are not regular files are refused before they are opened (a FIFO would block).

#[test]
fn scenario_is_a_fifo() {
    let c = Case::new("h_fifo_sc");
    let f = fifo(&c, "s.json");
    c.run_scenario(&f)
        .rejects(&["cannot read scenario", "not a regular file (it is a FIFO)"]);
}

#[test]
fn scenario_is_a_device() {
    let c = Case::new("h_dev_sc");
    c.run_scenario("/dev/zero").rejects(&[
        "cannot read scenario /dev/zero",
        "not a regular file (it is a device)",
    ]);
}

#[test]
fn sweep_scenario_is_a_fifo() {
    let c = Case::new("h_fifo_sw");
    let f = fifo(&c, "s.json");
    let out = c.path("out");
    c.cosim(&[
        "sweep",
        "--scenario",
        &f,
        "--out",
        &out,
        "--vary",
        "payload=0:1:2",
    ])
    .rejects(&["not a regular file (it is a FIFO)"]);
}

#[test]
fn controller_model_is_a_fifo() {
    let c = Case::new("h_fifo_cm");
    let f = fifo(&c, "p.json");
    let s = c.scenario("s.json", |_| {});
    let out = c.path("out");
    c.cosim(&[
        "run",
        "--scenario",
        &s,
        "--controller-model",
        &f,
        "--out",
        &out,
        "--no-figures",
    ])
    .rejects(&["p.json", "not a regular file (it is a FIFO)"]);
}

#[test]
fn verify_controller_model_is_a_device() {
    let c = Case::new("h_dev_cm");
    let m = PLANAR3.to_string();
    c.cosim(&["verify", "--model", &m, "--controller-model", "/dev/zero"])
        .rejects(&["/dev/zero", "not a regular file (it is a device)"]);
}

#[test]
fn criteria_file_is_a_fifo() {
    let c = Case::new("h_fifo_cr");
    let f = fifo(&c, "c.json");
    sweep(&c, &["--vary", "payload=0:1:2", "--criteria", &f])
        .rejects(&["--criteria", "not a regular file (it is a FIFO)"]);
}

#[test]
fn mjcf_is_a_fifo() {
    let c = Case::new("h_fifo_mj");
    let f = fifo(&c, "m.xml");
    c.cosim(&["verify", "--model", &f])
        .rejects(&["m.xml", "not a regular file (a directory, FIFO or device)"]);
}

#[test]
fn mjcf_is_a_device() {
    let c = Case::new("h_dev_mj");
    let s = c.scenario("s.json", |v| v["plant"]["model"] = json!("/dev/zero"));
    c.run_scenario(&s)
        .rejects(&["/dev/zero", "not a regular file"]);
}

#[test]
fn mjcf_unreadable() {
    use std::os::unix::fs::PermissionsExt;
    let c = Case::new("h_mj_perm");
    let m = c.planar3_with("m.xml", "planar", "planar");
    std::fs::set_permissions(&m, std::fs::Permissions::from_mode(0o000)).expect("chmod");
    if std::fs::read(&m).is_ok() {
        // root reads a file whatever its mode: there is nothing to refuse.
        eprintln!("mjcf_unreadable: skipped, this user can read a mode-000 file (root)");
        return;
    }
    c.cosim(&["verify", "--model", &m]).rejects(&[
        "m.xml",
        "cannot read the file",
        "ermission denied",
    ]);
}

#[test]
fn scenario_with_a_byte_order_mark() {
    let c = Case::new("h_bom");
    let s = c.scenario("s.json", |_| {});
    let text = std::fs::read_to_string(&s).expect("read");
    std::fs::write(&s, format!("\u{feff}{text}")).expect("write");
    c.run_scenario(&s)
        .rejects(&["s.json", "starts with a UTF-8 byte-order mark (EF BB BF)"]);
}

#[test]
fn controller_model_with_a_byte_order_mark() {
    let c = Case::new("h_bom_cm");
    let p = c.params("p.json", |_| {});
    let text = std::fs::read_to_string(&p).expect("read");
    std::fs::write(&p, format!("\u{feff}{text}")).expect("write");
    let m = PLANAR3.to_string();
    c.cosim(&["verify", "--model", &m, "--controller-model", &p])
        .rejects(&["p.json", "byte-order mark"]);
}

// =============================================================================================
// NaN and infinity on the command line.

#[test]
fn inspect_force_nan() {
    let c = Case::new("h_insp_fnan");
    let m = PLANAR3.to_string();
    c.cosim(&[
        "inspect",
        "--model",
        &m,
        "--q",
        "0.1,0.2,0.3",
        "--qd",
        "0,0,0",
        "--force",
        "nan,1",
    ])
    .rejects(&["'--force <FORCE>'", "NaN is not a finite number"]);
}

#[test]
fn inspect_speed_infinite() {
    let c = Case::new("h_insp_inf");
    let m = PLANAR3.to_string();
    c.cosim(&["inspect", "--model", &m, "--q", "0,0,0", "--qd", "0,inf,0"])
        .rejects(&["'--qd <QD>'", "inf is not a finite number"]);
}

#[test]
fn inspect_angles_that_overflow() {
    let c = Case::new("h_insp_1e308");
    let m = PLANAR3.to_string();
    let big = "1e308,1e308,1e308";
    c.cosim(&["inspect", "--model", &m, "--q", big, "--qd", big])
        .rejects(&["is not finite at q =", "too large for double precision"]);
}

#[test]
fn sweep_tolerance_infinite() {
    let c = Case::new("h_sw_tol");
    sweep(&c, &["--vary", "payload=0:1:2", "--tolerance", "inf"])
        .rejects(&["'--tolerance <TOLERANCE>'", "inf is not a finite number"]);
}

#[test]
fn margin_precision_nan() {
    let c = Case::new("h_mg_prec");
    let s = c.scenario("s.json", |_| {});
    c.cosim(&[
        "margin",
        "--scenario",
        &s,
        "--param",
        "payload",
        "--criterion",
        "stable",
        "--precision",
        "NaN",
    ])
    .rejects(&["'--precision <PRECISION>'", "NaN is not a finite number"]);
}

#[test]
fn compare_duration_infinite() {
    let c = Case::new("h_cmp_dur");
    let s = c.scenario("s.json", |_| {});
    c.cosim(&["compare", "--scenario", &s, "--duration=-inf"])
        .rejects(&["'--duration <DURATION>'", "-inf is not a finite number"]);
}

// =============================================================================================
// Names that would leave the output directory.

#[test]
fn variant_labelled_dot_dot() {
    let c = Case::new("h_var_dotdot");
    let s = c.scenario("s.json", |v| {
        let f = v["forces"].clone();
        v["variants"] = json!([{"label": "..", "forces": f}]);
    });
    c.run_scenario(&s).rejects(&[
        "variants[0].label",
        "'..': labels must be non-empty and distinct, and name a sub-directory of --out (not '.' or '..')",
    ]);
}

#[test]
fn variant_labelled_dot() {
    let c = Case::new("h_var_dot");
    let s = c.scenario("s.json", |v| {
        let f = v["forces"].clone();
        v["variants"] = json!([{"label": "a", "forces": f}, {"label": ".", "forces": f}]);
    });
    c.run_scenario(&s)
        .rejects(&["variants[1].label", "'.': labels must be"]);
}

#[test]
fn sweep_of_a_scenario_with_variants() {
    let c = Case::new("h_sw_variants");
    let s = c.scenario("s.json", |v| {
        let f = v["forces"].clone();
        v["variants"] = json!([{"label": "a", "forces": f}, {"label": "b", "forces": f}]);
    });
    let out = c.path("out");
    c.cosim(&[
        "sweep",
        "--scenario",
        &s,
        "--out",
        &out,
        "--vary",
        "payload=0:1:2",
    ])
    .rejects(&["s.json: the scenario has 2 variants", "remove `variants`"]);
}

/// A scenario file named `...json` (stem `..`) under the default `--out` runs into
/// `out/run`, not into the working directory.
#[test]
fn scenario_named_dot_dot_json_stays_under_out() {
    let c = Case::new("h_dots_name");
    let s = c.scenario("...json", |_| {});
    let r = c.cosim(&["run", "--scenario", &s, "--no-figures"]);
    assert_eq!(
        r.output.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&r.output.stderr)
    );
    assert!(c.dir.join("out/run/summary.json").is_file());
    assert!(!c.dir.join("summary.json").exists());
    assert!(!c.dir.join("out/summary.json").exists());
}

// =============================================================================================
// Journals checked by content: `--resume` and `merge` refuse cases computed from another
// scenario, model, grid or draws, naming what differs. The sweeps are 2-3 cases of 0.05 s
// without the analysis runs (well under a second each, `common::quick`).

#[test]
fn resume_after_the_scenario_was_edited() {
    let c = Case::new("h_res_edit");
    let s = c.scenario("s.json", quick);
    let out = c.path("out");
    sweep_ok(&c, &s, &out, &["--vary", "payload=0:1:2"]);
    c.scenario("s.json", |v| {
        quick(v);
        v["controller"]["kq"] = json!(101);
    });
    c.cosim(&[
        "sweep", "--scenario", &s, "--out", &out, "--vary", "payload=0:1:2", "--resume",
    ])
    .rejects(&[
        "--resume:",
        "sweep-meta.json describes another sweep than this one: the scenario's content differs (SHA-256",
        "use a fresh --out",
    ]);
}

#[test]
fn resume_after_the_model_was_edited() {
    let c = Case::new("h_res_model");
    let m = c.planar3_with("m.xml", "planar", "planar");
    let s = c.scenario("s.json", |v| {
        quick(v);
        v["plant"]["model"] = json!(m);
    });
    let out = c.path("out");
    sweep_ok(&c, &s, &out, &["--vary", "payload=0:1:2"]);
    // Same path, other content: one more comment line.
    let text = std::fs::read_to_string(&m).expect("model");
    std::fs::write(&m, format!("{text}\n<!-- edited -->\n")).expect("edit");
    c.cosim(&[
        "sweep",
        "--scenario",
        &s,
        "--out",
        &out,
        "--vary",
        "payload=0:1:2",
        "--resume",
    ])
    .rejects(&["model file", "m.xml differs (SHA-256"]);
}

#[test]
fn resume_with_another_grid() {
    let c = Case::new("h_res_grid");
    let s = c.scenario("s.json", quick);
    let out = c.path("out");
    sweep_ok(&c, &s, &out, &["--vary", "payload=0:1:2"]);
    c.cosim(&[
        "sweep",
        "--scenario",
        &s,
        "--out",
        &out,
        "--vary",
        "payload=0:2:2",
        "--resume",
    ])
    .rejects(&["the grid differs (payload=0:1:2 vs payload=0:2:2)"]);
}

#[test]
fn resume_a_journal_without_its_meta() {
    let c = Case::new("h_res_nometa");
    let s = c.scenario("s.json", quick);
    let out = c.path("out");
    sweep_ok(&c, &s, &out, &["--vary", "payload=0:1:2"]);
    std::fs::remove_file(c.dir.join("out/sweep-meta.json")).expect("rm meta");
    c.cosim(&[
        "sweep",
        "--scenario",
        &s,
        "--out",
        &out,
        "--vary",
        "payload=0:1:2",
        "--resume",
    ])
    .rejects(&[
        "cases.jsonl holds finished cases but no sweep-meta.json says what they were computed from",
    ]);
}

#[test]
fn resume_a_journal_without_content_hashes() {
    let c = Case::new("h_res_old");
    let s = c.scenario("s.json", quick);
    let out = c.path("out");
    sweep_ok(&c, &s, &out, &["--vary", "payload=0:1:2"]);
    let mp = c.dir.join("out/sweep-meta.json");
    let mut meta = crate::common::read_json(&mp);
    meta.as_object_mut().expect("object").remove("content");
    std::fs::write(&mp, meta.to_string()).expect("write meta");
    c.cosim(&[
        "sweep",
        "--scenario",
        &s,
        "--out",
        &out,
        "--vary",
        "payload=0:1:2",
        "--resume",
    ])
    .rejects(&["a journal without content hashes (written by an older cosim)"]);
}

#[test]
fn merge_shards_run_across_a_scenario_edit() {
    let c = Case::new("h_merge_edit");
    let s = c.scenario("s.json", quick);
    let (a, b) = (c.path("a"), c.path("b"));
    sweep_ok(&c, &s, &a, &["--vary", "payload=0:1:2", "--shard", "1/2"]);
    c.scenario("s.json", |v| {
        quick(v);
        v["controller"]["kv"] = json!(300);
    });
    sweep_ok(&c, &s, &b, &["--vary", "payload=0:1:2", "--shard", "2/2"]);
    let out = c.path("merged");
    c.cosim(&["merge", &a, &b, "--out", &out]).rejects(&[
        "merge:",
        "belongs to another sweep than",
        "the scenario's content differs",
    ]);
}

#[test]
fn merge_into_one_of_its_inputs() {
    let c = Case::new("h_merge_self");
    let s = c.scenario("s.json", quick);
    let (a, b) = (c.path("a"), c.path("b"));
    sweep_ok(&c, &s, &a, &["--vary", "payload=0:1:2", "--shard", "1/2"]);
    sweep_ok(&c, &s, &b, &["--vary", "payload=0:1:2", "--shard", "2/2"]);
    let before = std::fs::read(c.dir.join("a/sweep-meta.json")).expect("meta");
    // The same directory spelled differently.
    let out = format!("{}/./a/", c.dir.display());
    c.cosim(&["merge", &a, &b, "--out", &out]).rejects(&[
        "it is one of the directories being merged",
        "give a new directory",
    ]);
    assert_eq!(
        std::fs::read(c.dir.join("a/sweep-meta.json")).expect("meta"),
        before,
        "the shard was changed"
    );
}

#[test]
fn sweep_into_a_directory_another_sweep_holds() {
    let c = Case::new("h_lock_sweep");
    std::fs::create_dir_all(c.dir.join("out")).expect("out");
    // This test process is alive and is not the cosim child: its pid holds the lock.
    let me = std::process::id();
    std::fs::write(c.dir.join("out/.cosim.lock"), format!("sweep {me}\n")).expect("lock");
    sweep(&c, &["--vary", "payload=0:1:2"]).rejects(&[
        &format!("another cosim sweep (pid {me}) is writing to this directory"),
        ".cosim.lock",
        "use another --out",
    ]);
    assert!(
        c.dir.join("out/.cosim.lock").exists(),
        "the other's lock was removed"
    );
}

#[test]
fn run_into_a_directory_another_sweep_holds() {
    let c = Case::new("h_lock_run");
    std::fs::create_dir_all(c.dir.join("out")).expect("out");
    let me = std::process::id();
    std::fs::write(c.dir.join("out/.cosim.lock"), format!("sweep {me}\n")).expect("lock");
    let s = c.scenario("s.json", quick);
    c.run_scenario(&s)
        .rejects(&[&format!("another cosim sweep (pid {me}) is writing")]);
}

// =============================================================================================
// Smaller: numbers printed in full, a force faster than the physics can sample.

#[test]
fn damping_factor_1e300_is_printed_short() {
    let c = Case::new("h_lambda_big");
    let s = c.scenario("s.json", |v| {
        v["controller"]["singularity"] = json!({"policy": "damp", "lambda": 1e300});
    });
    let r = c.run_scenario(&s);
    let stderr = String::from_utf8_lossy(&r.output.stderr).into_owned();
    assert!(!stderr.contains(&"0".repeat(40)), "301 digits: {stderr}");
    r.rejects(&[
        "singularity.lambda",
        "1e300: expected a finite damping factor > 0",
    ]);
}

#[test]
fn sinusoid_of_1e9_hz_would_alias() {
    let c = Case::new("h_sin_alias");
    let s = c.scenario("s.json", |v| {
        v["forces"] = json!([{"at": "tip", "profile": {
            "kind": "sinusoid", "amplitude": [5, 0], "frequency": 1e9}}]);
    });
    c.run_scenario(&s).rejects(&[
        "forces[0].profile.frequency",
        "1000000000 Hz: expected a frequency below 500 Hz, half the physics rate (dt = 0.001 s)",
        "aliases",
    ]);
}

#[test]
fn sinusoid_at_exactly_half_the_physics_rate() {
    let c = Case::new("h_sin_nyq");
    let s = c.scenario("s.json", |v| {
        v["forces"] = json!([{"at": "tip", "profile": {
            "kind": "sinusoid", "amplitude": [5, 0], "frequency": 500}}]);
    });
    c.run_scenario(&s)
        .rejects(&["500 Hz: expected a frequency below 500 Hz"]);
}

#[test]
fn margin_delay_range_beyond_the_run() {
    let c = Case::new("h_mg_delay");
    let s = c.scenario("s.json", |_| {});
    c.cosim(&[
        "margin",
        "--scenario",
        &s,
        "--param",
        "delay",
        "--range",
        "0:100",
        "--criterion",
        "stable",
    ])
    .rejects(&[
        "--range 0:100 for --param delay: 100 ticks is not shorter than the run (50 control ticks)",
        "expected HI <= 49",
    ]);
}
