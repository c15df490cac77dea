//! The robustness benchmark (`benchmarks/v1`): a subset of the committed results recomputed bit
//! for bit by `cosim benchmark check` (the CI subset), the oracle row against the paper's law,
//! the paper law's payload margin against its closed-form steady state, the same results from 1
//! and 2 threads, from merged shards and after an interrupted and resumed run, a user's law on a
//! merged leaderboard, and a suite that was edited refused.

use std::path::{Path, PathBuf};

use cosim::study::benchmark::check::merge;
use cosim::study::benchmark::run::run;
use cosim::study::benchmark::{RunRequest, UnitRow};
use cosim::study::sweep::Shard;
use serde_json::Value;

use crate::common::{self, read_json, root, temp_path};

fn suite() -> PathBuf {
    root().join("benchmarks/v1")
}

/// A fresh (removed, not created) scratch directory for `name`.
fn tmp(name: &str) -> PathBuf {
    let d = temp_path("benchmark", name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn committed() -> Vec<UnitRow> {
    let text = std::fs::read_to_string(suite().join("results/results.jsonl")).expect("results");
    text.lines()
        .map(|l| serde_json::from_str(l).expect("a unit row"))
        .collect()
}

fn leaderboard() -> Value {
    read_json(suite().join("results/leaderboard.json"))
}

/// The CI subset: one or more units of every category on both arms, including two margin
/// searches, recomputed and compared with the committed results (bit for bit on the machine
/// that made them: the same MuJoCo library). About 300 runs, under a minute on 2 cores.
const CI_SUBSET: &str = "planar3/nominal,planar4/nominal,planar3/plant/payload,planar4/plant/com_shift_x/4,planar3/sensing/noise_q/3,planar4/sensing/noise_f/4,planar3/actuation/torque_gain,planar4/actuation/torque_limit/,planar3/disturbance/pulse_force/3,planar4/disturbance/pulse_force/4,planar3/control_period/control_period/2";

#[test]
fn the_ci_subset_of_the_committed_results_is_recomputed_exactly() {
    let out = common::cosim_command(["benchmark", "check"])
        .arg(suite())
        .args(["--only", CI_SUBSET])
        .output()
        .expect("cosim runs");
    let stdout = common::succeeded(&out);
    assert!(stdout.contains("all agree"), "{stdout}");
    // The committed results were made with this machine's libmujoco (Debian's 2.2.2): then the
    // comparison is exact, not to a tolerance.
    assert!(stdout.contains("bit for bit"), "{stdout}");
}

fn category<'a>(entry: &'a Value, id: &str) -> &'a Value {
    entry["scores"]
        .as_array()
        .and_then(|s| s.iter().find(|c| c["category"] == id))
        .unwrap_or_else(|| panic!("no category {id}"))
}

fn entry<'a>(l: &'a Value, row: &str) -> &'a Value {
    l["entries"]
        .as_array()
        .and_then(|e| e.iter().find(|e| e["row"] == row))
        .unwrap_or_else(|| panic!("no row {row}"))
}

#[test]
fn the_oracle_scores_at_least_the_paper_law_and_equals_it_where_the_model_is_not_touched() {
    let l = leaderboard();
    let (oracle, paper) = (entry(&l, "oracle"), entry(&l, "paper"));
    for c in l["categories"].as_array().expect("categories") {
        let id = c["id"].as_str().expect("id");
        let o = category(oracle, id)["success"]["value"]
            .as_f64()
            .expect("oracle");
        let p = category(paper, id)["success"]["value"]
            .as_f64()
            .expect("paper");
        assert!(o >= p, "{id}: oracle {o} < paper {p}");
        if id != "plant" {
            // Sensing, actuation, disturbances and the control period leave the plant's model
            // as it is, so the oracle's model is the paper's: the same runs, the same verdicts.
            assert_eq!(o, p, "{id}: the oracle differs from the paper's law");
        }
    }
    // Unit by unit too: outside the plant category every oracle unit equals the paper's.
    let rows = committed();
    for u in rows
        .iter()
        .filter(|u| u.row == "oracle" && !u.unit.contains("/plant/"))
    {
        let p = rows
            .iter()
            .find(|p| p.row == "paper" && p.unit == u.unit)
            .expect("the paper's unit");
        let mut p = p.clone();
        p.row = "oracle".into();
        assert_eq!(&p, u, "{}", u.unit);
    }
}

#[test]
fn the_paper_laws_payload_margin_is_its_closed_form_steady_state() {
    // docs/equations.md §3.4: an unmodelled payload m sags the tip by m g / (Kp_ctrl Υ), so the
    // 1 mm steady-state tolerance holds up to m = 1e-3 Kp_ctrl Υ / g. Υ is the larger root of
    // υ² − kd υ + kp = 0 with kd = Cd/Md = 100 1/s and kp = Gd/Md = 2000 1/s² (scenario
    // planar3.json), Kp_ctrl = 100, g = 9.81 (models/planar3.xml).
    let upsilon = (100.0 + (100.0f64 * 100.0 - 4.0 * 2000.0).sqrt()) / 2.0;
    let theory = 1e-3 * 100.0 * upsilon / 9.81;
    let rows = committed();
    let m = rows
        .iter()
        .find(|u| u.unit == "margin:planar3/plant/payload" && u.row == "paper")
        .and_then(|u| u.margin.clone())
        .expect("the paper's payload margin");
    assert_eq!(m.status, "measured");
    let (holds, fails) = (m.holds.expect("holds"), m.fails.expect("fails"));
    // The bracket is 1 % wide (MARGIN_PRECISION); the closed form must lie inside it. The
    // margin is 0.7376 kg; the run settles to 1e-11 m at nominal (the nominal unit), so the
    // transient left does not move the boundary by a measurable amount.
    assert!(
        holds <= theory && theory <= fails,
        "theory {theory} kg outside [{holds}, {fails}]"
    );
}

fn request(out: &Path, only: &str) -> RunRequest {
    RunRequest {
        suite: suite(),
        controllers: Some(vec!["paper".into(), "oracle".into()]),
        out: out.to_path_buf(),
        threads: Some(2),
        shard: None,
        resume: false,
        only: only.split(',').map(str::to_owned).collect(),
    }
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn threads_shards_and_a_resume_give_the_same_results_byte_for_byte() {
    // A margin search and 10 cases per row: small enough to run five times.
    let only = "planar3/actuation/delay";
    let quiet = |_: usize, _: usize| {};
    let two = tmp("two");
    run(&request(&two, only), &quiet, "test").expect("2 threads");
    let one = tmp("one");
    let mut r = request(&one, only);
    r.threads = Some(1);
    run(&r, &quiet, "test").expect("1 thread");
    let files = [
        "results.jsonl",
        "leaderboard.csv",
        "leaderboard.json",
        "leaderboard.md",
    ];
    for f in files {
        assert_eq!(read(&one, f), read(&two, f), "{f}: 1 vs 2 threads");
    }
    // Four shards, merged.
    let mut shards = Vec::new();
    for k in 1..=4 {
        let d = tmp(&format!("shard{k}"));
        let mut r = request(&d, only);
        r.shard = Some(Shard { k, n: 4 });
        let o = run(&r, &quiet, "test").expect("shard");
        assert!(o.leaderboard.is_none(), "a shard writes no leaderboard");
        shards.push(d);
    }
    let merged = tmp("merged");
    merge(&suite(), &shards, &merged, "test").expect("merge");
    for f in files {
        assert_eq!(
            read(&merged, f),
            read(&two, f),
            "{f}: merged shards vs one run"
        );
    }
    // Interrupted: the journal keeps half its units and a torn line; --resume runs the rest.
    let journal = read(&two, "journal.jsonl");
    let lines: Vec<&str> = journal.lines().collect();
    let kept = lines[..lines.len() / 2].join("\n") + "\n" + &lines[lines.len() / 2][..10];
    std::fs::write(two.join("journal.jsonl"), kept).expect("truncate");
    let before = read(&two, "results.jsonl");
    let mut r = request(&two, only);
    r.resume = true;
    let o = run(&r, &quiet, "test").expect("resume");
    assert_eq!(o.resumed, lines.len() / 2);
    assert_eq!(o.ran, lines.len() - lines.len() / 2);
    assert_eq!(
        read(&two, "results.jsonl"),
        before,
        "results after a resume"
    );
    for d in [one, two, merged].into_iter().chain(shards) {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn a_users_law_joins_a_merged_leaderboard_and_an_edited_suite_is_refused() {
    crate::registered();
    let only = "planar3/plant/payload/";
    let quiet = |_: usize, _: usize| {};
    let theirs = tmp("user");
    let mut r = request(&theirs, only);
    r.controllers = Some(vec!["computed-torque".into()]);
    run(&r, &quiet, "test").expect("the user's law");
    let ours = tmp("ours");
    run(&request(&ours, only), &quiet, "test").expect("shipped rows");
    let merged = tmp("user-merged");
    let (l, _) = merge(&suite(), &[ours.clone(), theirs.clone()], &merged, "test").expect("merge");
    let labels: Vec<&str> = l.entries.iter().map(|e| e.row.as_str()).collect();
    assert_eq!(labels.len(), 3, "{labels:?}");
    assert!(labels.contains(&"computed-torque"), "{labels:?}");

    // The same suite with one level edited: its results are refused by the original suite.
    let copy = suite_copy("edited");
    let text = read(&copy, "suite.json").replacen("0.25, 0.5, 1, 2, 4", "0.25, 0.5, 1, 2, 5", 1);
    assert!(
        text.contains("0.25, 0.5, 1, 2, 5"),
        "the level list to edit"
    );
    std::fs::write(copy.join("suite.json"), text).expect("edit");
    let edited_out = tmp("edited-out");
    run(
        &RunRequest {
            suite: copy.clone(),
            ..request(&edited_out, only)
        },
        &quiet,
        "test",
    )
    .expect("the edited suite runs");
    let err = merge(
        &suite(),
        &[ours.clone(), edited_out.clone()],
        &tmp("m2"),
        "test",
    )
    .expect_err("an edited suite's results");
    let msg = err.to_string();
    assert!(
        msg.contains("the suite was edited") && msg.contains("benchmark-meta.json"),
        "{msg}"
    );
    // A scenario edited under the suite: refused on load, naming the field, the file and what
    // to do.
    let t = read(&copy, "scenarios/planar3.json").replacen("\"kq\": 100", "\"kq\": 101", 1);
    std::fs::write(copy.join("scenarios/planar3.json"), t).expect("edit scenario");
    let err = cosim::study::benchmark::suite::Suite::load(&copy).expect_err("edited scenario");
    let msg = err.to_string();
    assert!(
        msg.contains("scenarios[0].sha256")
            && msg.contains("planar3.json")
            && msg.contains("new version"),
        "{msg}"
    );
    for d in [theirs, ours, merged, edited_out, copy.join("../..")] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// A copy of the suite folder (without its results) at `TMP/NAME/benchmarks/v1`, beside a link
/// `TMP/NAME/models` to the repository's models, so its relative paths resolve as the
/// original's do.
fn suite_copy(name: &str) -> PathBuf {
    let root = tmp(name);
    std::fs::create_dir_all(root.join("benchmarks")).expect("mkdir");
    std::os::unix::fs::symlink(common::root().join("models"), root.join("models")).expect("link");
    let to = root.join("benchmarks/v1");
    copy_dir(&suite(), &to);
    to
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("mkdir");
    for e in std::fs::read_dir(from).expect("read_dir").flatten() {
        let p = e.path();
        let name = e.file_name();
        if p.is_dir() {
            if name != "results" {
                copy_dir(&p, &to.join(&name));
            }
        } else {
            std::fs::copy(&p, to.join(&name)).expect("copy");
        }
    }
}

#[test]
fn the_command_line_refuses_an_unknown_row_and_an_empty_subset_with_exit_2() {
    let out_dir = tmp("cli");
    let cosim = |args: &[&str]| common::cosim(args);
    let s = suite().display().to_string();
    let o = out_dir.display().to_string();
    let r = cosim(&[
        "benchmark",
        "run",
        &s,
        "--controllers",
        "paper,nope",
        "--out",
        &o,
    ]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--controllers") && err.contains("nope") && err.contains("osc-impedance"),
        "{err}"
    );
    let r = cosim(&["benchmark", "run", &s, "--only", "planar9/", "--out", &o]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--only planar9/: no unit of the suite matches"),
        "{err}"
    );
    let r = cosim(&["benchmark", "check", &s, "--results", &o]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("benchmark-meta.json"), "{err}");
    let _ = std::fs::remove_dir_all(out_dir);
}

#[test]
fn bad_suites_are_refused_naming_the_field() {
    let d = suite_copy("bad");
    let base = read(&d, "suite.json");
    let cases: &[(&str, &str, &str)] = &[
        (
            "\"name\": \"payload\"",
            "\"name\": \"payloads\"",
            "params[0] (payloads): not a study parameter",
        ),
        (
            "\"stable\"",
            "\"stabel\"",
            "criteria[0]: 'stabel'; expected stable, steady-state or transient",
        ),
        ("\"draws\": 3", "\"draws\": 0", "draws: expected at least 1"),
        ("\"version\": 1", "\"version\": \"one\"", "at version"),
        (
            "\"levels\": [0.25,",
            "\"levels\": [-0.25,",
            "levels[0]: -0.25; expected >= 0",
        ),
    ];
    for (from, to, want) in cases {
        assert!(base.contains(from), "suite.json has no {from:?}");
        std::fs::write(d.join("suite.json"), base.replacen(from, to, 1)).expect("write");
        let err = cosim::study::benchmark::suite::Suite::load(&d).expect_err(from);
        let msg = err.to_string();
        assert!(
            msg.contains("suite.json") && msg.contains(want),
            "{from} -> {to}: {msg}"
        );
    }
    let _ = std::fs::remove_dir_all(d.join("../.."));
}
