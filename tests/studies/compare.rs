//! The leaderboard (`cosim compare`): the paper law's payload margin in `cosim compare` is
//! `cosim margin`'s and the static theory's, the Monte-Carlo success count agrees with that
//! margin draw by draw, and the ranking and the table agree with each other.

use cosim::study::compare::{self, CompareRequest, Quiet};
use cosim::study::margin::{self, Criterion, MarginRequest, SideOutcome};
use cosim::study::sweep::DistSpec;

use crate::common::temp_path;
use crate::euler_paper;

#[test]
fn paper_payload_margin_matches_cosim_margin_the_theory_and_the_monte_carlo() {
    // paper.json with Euler (the static margin is the same to 1e-4 as with RK4, see
    // `euler_paper`).
    let dir = temp_path("compare", "leaderboard");
    let (p, s) = euler_paper(&dir);
    // 4 s: the sag has settled (the margin module: within 2e-5 of the theory from 4 s on).
    let duration = 4.0;
    let precision = 1e-2;
    let req = CompareRequest {
        scenario: p.clone(),
        controllers: vec!["pd-gravity".to_owned(), "paper".to_owned()],
        params: vec!["payload".into()],
        criterion: Criterion::SteadyState,
        tolerance: Some(1e-3),
        precision,
        samples: 12,
        seed: 7,
        // Wide enough that about half the draws pass the 0.738 kg margin.
        dists: vec!["payload=uniform:0:1.5".parse::<DistSpec>().unwrap()],
        duration: Some(duration),
        threads: Some(2),
    };
    let l = compare::compare(&req, &Quiet).unwrap();

    // The same search through `cosim margin`'s library gives the same bracket, bit for bit.
    let m = margin::find_margins(
        &MarginRequest {
            scenario: p,
            params: vec![("payload".into(), None)],
            criterion: Criterion::SteadyState,
            tolerance: Some(1e-3),
            precision,
            controller: Some("paper".to_owned()),
            duration: Some(duration),
            threads: Some(1),
        },
        &margin::Quiet,
    )
    .unwrap();
    let paper = l.entries.iter().find(|e| e.controller == "paper").unwrap();
    let lb_up = paper.margins[0].up.as_ref().unwrap();
    assert_eq!(lb_up, &m.margins[0].sides[0]);
    let SideOutcome::Boundary {
        holds_at,
        fails_at,
        estimate,
        ..
    } = lb_up.outcome
    else {
        panic!("{lb_up:?}")
    };
    // Theory: m = 1e-3 Kp_ctrl Υ / g (docs/equations.md §3.4). The bracket is 1 % wide
    // (precision 1e-2), so its midpoint is within 0.5 % of the boundary; the measured
    // boundary was within 2e-5 of the theory at 4 s, so 1 % holds with room.
    let kp = s.controller.params["kp_ctrl"].as_f64().unwrap();
    let upsilon = s.controller.target.factorise().unwrap().upsilon()[(1, 1)];
    let r = s.clone().resolve(&req.scenario, None).unwrap();
    let theory = 1e-3 * kp * upsilon / -r.model.gravity()[1];
    assert!(
        (estimate - theory).abs() < 0.01 * theory,
        "leaderboard {estimate} vs theory {theory}"
    );
    assert!((0.73..0.75).contains(&theory), "{theory}");

    // The Monte-Carlo success count: every draw below the bracket passes, every draw above
    // fails (the steady-state error grows monotonically with the payload), none lands inside
    // the 1 % bracket with this seed.
    let draws: Vec<f64> = l.sampling.cases().unwrap().iter().map(|c| c[0].1).collect();
    assert!(draws.iter().all(|d| *d <= holds_at || *d >= fails_at));
    let below = draws.iter().filter(|d| **d <= holds_at).count();
    assert!(
        (3..=9).contains(&below),
        "the draws do not straddle the margin: {draws:?}"
    );
    let success = paper.success.unwrap();
    assert_eq!((success.k, success.n), (below, 12));

    // pd-gravity: the criterion does not apply, it is stable everywhere drawn, it ranks last.
    let pd = l
        .entries
        .iter()
        .find(|e| e.controller == "pd-gravity")
        .unwrap();
    assert!(!pd.criterion_applies && pd.success.is_none());
    assert_eq!(pd.margins[0].status, "not-applicable");
    assert_eq!(pd.stable.unwrap().k, 12);
    // The ranking agrees with the table: ranks 1..n in order, applicable laws first, success
    // fractions non-increasing.
    assert_eq!(
        l.entries.iter().map(|e| e.rank).collect::<Vec<_>>(),
        vec![1, 2]
    );
    assert_eq!(l.entries[0].controller, "paper");
    assert_eq!(l.entries[1].controller, "pd-gravity");

    // The table: one row per law, parameter and margin kind, and the paper's row carries the
    // same bracket.
    let out = dir.join("out");
    // The folder is taken for the whole comparison (io::output::prepare: checked, locked,
    // claimed); an earlier comparison's page is removed (its report.md is about to change), and
    // no temporary file is left.
    let owns = compare::report::owns;
    let lock = cosim::io::output::prepare(&out, "compare", &owns, &[]).unwrap();
    cosim::io::files::write_atomically(&out.join("report.html"), b"earlier").unwrap();
    let files = compare::report::write(&l, &out, &lock).unwrap();
    assert_eq!(files.len(), 4);
    assert!(!out.join("report.html").exists());
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!names.iter().any(|n| n.contains("partial")), "{names:?}");
    drop(lock);
    // A directory another live process holds (pid 1 always exists) is refused, naming it.
    std::fs::write(out.join(".cosim.lock"), "sweep 1\n").unwrap();
    let e = cosim::io::output::prepare(&out, "compare", &owns, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("another cosim"), "{e}");
    let dir_name = out.display().to_string();
    assert_eq!(
        e.matches(dir_name.as_str()).count(),
        2,
        "the directory, then the lock file: {e}"
    );
    std::fs::remove_file(out.join(".cosim.lock")).unwrap();
    let mut rdr = csv::Reader::from_path(out.join("leaderboard.csv")).unwrap();
    let h = rdr.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 2 * 2);
    let row = rows
        .iter()
        .find(|r| &r[col("controller")] == "paper" && r[col("margin_of")].starts_with("steady"))
        .unwrap();
    assert_eq!(&row[col("rank")], "1");
    assert_eq!(&row[col("up")], "boundary");
    assert_eq!(row[col("up_holds_at")].parse::<f64>().unwrap(), holds_at);
    assert_eq!(row[col("up_fails_at")].parse::<f64>().unwrap(), fails_at);
    assert_eq!(row[col("success_cases")].parse::<usize>().unwrap(), below);
    let pd_row = rows
        .iter()
        .find(|r| {
            &r[col("controller")] == "pd-gravity" && r[col("margin_of")].starts_with("steady")
        })
        .unwrap();
    assert_eq!(&pd_row[col("status")], "not-applicable");
    assert_eq!(&pd_row[col("success")], "");
    let _ = std::fs::remove_dir_all(&dir);
}
