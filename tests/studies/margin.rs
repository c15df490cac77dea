//! Margins (`cosim margin`): the payload margin of the paper's law and of jt-impedance
//! against the static theory, and the searches that have no boundary to find.

use std::path::{Path, PathBuf};

use cosim::scenario::Scenario;
use cosim::study::margin::{self, Criterion, MarginRequest, Quiet, SideOutcome};

use crate::common::{self, cosim_ok, read_json, root, temp_path};
use crate::euler_paper;

/// 1e-3 m of sag under an unmeasured payload: m g / k = 1e-3 with k the law's stiffness to
/// unmeasured forces (docs/controllers.md), g from the plant model.
fn theory(s: &Scenario, path: &Path, stiffness: f64) -> f64 {
    let r = s.clone().resolve(path, None).unwrap();
    let g = -r.model.gravity()[1];
    assert!(g > 9.0, "gravity along -y: {g}");
    1e-3 * stiffness / g
}

fn request(path: PathBuf, range: (f64, f64), duration: f64, precision: f64) -> MarginRequest {
    MarginRequest {
        scenario: path,
        params: vec![("payload".to_string(), Some(range))],
        criterion: Criterion::SteadyState,
        tolerance: Some(1e-3),
        precision,
        controller: None,
        duration: Some(duration),
        threads: Some(1),
    }
}

fn boundary(r: &margin::MarginReport) -> (f64, f64, f64) {
    match &r.margins[0].sides[..] {
        [side] => match side.outcome {
            SideOutcome::Boundary {
                holds_at,
                fails_at,
                estimate,
                ..
            } => (holds_at, fails_at, estimate),
            ref o => panic!("{o:?}"),
        },
        s => panic!("{s:?}"),
    }
}

#[test]
fn payload_margin_of_the_paper_law_is_its_inner_stiffness_times_the_tolerance() {
    let (p, s) = euler_paper(&temp_path("margin", "paper"));
    let c = &s.controller;
    let kp = c.params["kp_ctrl"].as_f64().unwrap();
    // Unmeasured forces see Kp_ctrl Υ (docs/equations.md §3.4); Υ the larger root per axis.
    let upsilon = c.target.factorise().unwrap().upsilon()[(1, 1)];
    let m = theory(&s, &p, kp * upsilon);
    // 4 s: the sag has settled (the margin found with 2 s is 0.19 % high, with 4, 6 and 12 s
    // within 2e-5 of the theory).
    let r = margin::find_margins(&request(p, (0.0, 2.0), 4.0, 1e-3), &Quiet).unwrap();
    assert!(r.nominal.holds);
    let (lo, hi, est) = boundary(&r);
    println!(
        "paper: margin {est} kg in [{lo}, {hi}], theory {m} kg, {} runs",
        r.runs
    );
    assert!(lo < hi && (hi - lo) <= 1e-3 * hi);
    // 1e-3: half the bracket (precision 1e-3 → ≤ 5e-4 relative) plus the 2e-5 left of the
    // transient at 4 s. (1 % is required.)
    assert!((est - m).abs() / m < 1e-3, "{est} vs {m}");
}

#[test]
fn payload_margin_of_jt_impedance_is_gd_times_the_tolerance() {
    let (p, s) = euler_paper(&temp_path("margin", "jt"));
    let gd = s.controller.target.gd[(1, 1)];
    let m = theory(&s, &p, gd);
    // jt-impedance keeps the arm's inertia (ζ ≈ 0.07): its ringing decays as e^{−0.2 t}, and the
    // scenario's 12 s leave 1.6 mm, more than the tolerance. At 60 s the nominal error is
    // 1.7e-6 m (0.17 % of the tolerance); 40 s leave 1.2e-4 m (12 %), 50 s 1.7e-5 m.
    let mut req = request(p, (0.0, 1.0), 60.0, 2e-3);
    req.controller = Some("jt-impedance".to_owned());
    let r = margin::find_margins(&req, &Quiet).unwrap();
    assert!(r.nominal.holds, "{:?}", r.nominal);
    assert!(r.notes.is_empty(), "{:?}", r.notes);
    let (lo, hi, est) = boundary(&r);
    println!(
        "jt-impedance: margin {est} kg in [{lo}, {hi}], theory {m} kg, {} runs",
        r.runs
    );
    // 1 %: half the bracket (≤ 1e-3 relative) plus the 0.17 % of ringing left at 60 s, with
    // room to spare. (2 % is required.)
    assert!((est - m).abs() / m < 1e-2, "{est} vs {m}");
}

#[test]
fn without_a_duration_a_steady_state_margin_waits_for_the_law_to_settle() {
    // The documented command, `cosim margin --param payload --criterion steady-state
    // --tolerance 1e-3 --controller jt-impedance`, on the scenario's own 12 s: the nominal run
    // is 1.6 mm off (still ringing), so the runs are doubled until the nominal error is at
    // most a tenth of the tolerance: 24 s leave 2.6 mm (the ringing is not monotonic), 48 s
    // 6.4e-5 m (6 % of the tolerance).
    let (p, s) = euler_paper(&temp_path("margin", "auto"));
    let m = theory(&s, &p, s.controller.target.gd[(1, 1)]);
    let mut req = request(p, (0.0, 1.0), 12.0, 2e-3);
    req.duration = None;
    req.controller = Some("jt-impedance".to_owned());
    let r = margin::find_margins(&req, &Quiet).unwrap();
    println!("{:?}", r.notes);
    assert_eq!(r.duration, 48.0);
    assert!(
        r.notes[0].starts_with("runs lengthened to 48 s"),
        "{:?}",
        r.notes
    );
    assert!(r.nominal.holds, "{:?}", r.nominal);
    let (_, _, est) = boundary(&r);
    // 2 % (the required bound): the bracket (≤ 2e-3) plus the 6 % of the tolerance the ringing
    // still leaves at 48 s, which moves the boundary by at most ~0.6 % of it (measured
    // 0.020307 kg against 0.020387, −0.4 %).
    assert!((est - m).abs() / m < 2e-2, "{est} vs {m}");
}

#[test]
fn a_criterion_failing_at_nominal_or_holding_to_the_range_end_says_so() {
    let (p, _) = euler_paper(&temp_path("margin", "ends"));
    // jt-impedance on the scenario's own 12 s: still ringing, 1.6 mm off at zero payload.
    let mut req = request(p.clone(), (0.0, 1.0), 12.0, 1e-3);
    req.controller = Some("jt-impedance".to_owned());
    let r = margin::find_margins(&req, &Quiet).unwrap();
    assert!(!r.nominal.holds);
    assert!(r.nominal.why.contains("> 0.001 m"), "{}", r.nominal.why);
    assert!(r.margins[0].sides.is_empty());
    assert_eq!(r.runs, 1);
    assert!(r.notes[0].contains("lengthen --duration"), "{:?}", r.notes);
    // The paper's law sags 0.68 mm under 0.5 kg: within 1 mm all the way to the range end.
    let r = margin::find_margins(&request(p.clone(), (0.0, 0.5), 1.0, 1e-3), &Quiet).unwrap();
    match &r.margins[0].sides[..] {
        [side] => assert_eq!(side.outcome, SideOutcome::HoldsToRangeEnd { reached: 0.5 }),
        s => panic!("{s:?}"),
    }
    // Bad arguments name the flag and the value.
    let mut bad = request(p.clone(), (-1.0, 1.0), 1.0, 1e-3);
    let e = margin::find_margins(&bad, &Quiet).unwrap_err().to_string();
    assert!(
        e.contains("--range -1:1 for --param payload") && e.contains(">= 0"),
        "{e}"
    );
    bad = request(p.clone(), (0.5, 1.0), 1.0, 1e-3);
    let e = margin::find_margins(&bad, &Quiet).unwrap_err().to_string();
    assert!(e.contains("nominal value 0 is outside"), "{e}");
    bad = request(p.clone(), (0.0, 1.0), 1.0, 1e-3);
    bad.criterion = Criterion::Stable;
    let e = margin::find_margins(&bad, &Quiet).unwrap_err().to_string();
    assert!(
        e.contains("--tolerance 0.001") && e.contains("'stable' has no tolerance"),
        "{e}"
    );
    bad = request(p.clone(), (0.0, 1.0), 1.0, 0.0);
    let e = margin::find_margins(&bad, &Quiet).unwrap_err().to_string();
    assert!(e.contains("--precision 0"), "{e}");
    bad = request(p, (0.0, 1.0), 1.0, 1e-3);
    bad.params = vec![("controller".to_string(), None)];
    let e = margin::find_margins(&bad, &Quiet).unwrap_err().to_string();
    assert!(
        e.contains("--param controller") && e.contains("payload"),
        "{e}"
    );
}

#[test]
fn margin_out_writes_the_report_its_json_and_a_page() {
    let out = std::env::temp_dir().join(format!("cosim-margin-out-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let run = common::cosim_command([
        "margin",
        "--param",
        "payload",
        "--criterion",
        "steady-state",
    ])
    .args(["--tolerance", "1e-3", "--scenario"])
    .arg(root().join("scenarios/paper.json"))
    .arg("--out")
    .arg(&out)
    .output()
    .unwrap();
    common::succeeded(&run);
    let json = read_json(out.join("margin.json"));
    let b = &json["margins"][0]["sides"][0]["outcome"];
    let estimate = b["estimate"].as_f64().unwrap_or_else(|| panic!("{b}"));
    // The documented number (docs/equations.md §3.4): 1e-3 Kp_ctrl Υ / g = 0.738 kg, to 1 %.
    assert!((estimate - 0.738).abs() < 0.01 * 0.738, "{estimate}");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    let printed = String::from_utf8_lossy(&run.stdout);
    let line = printed
        .lines()
        .find(|l| l.contains("margin 0.7"))
        .unwrap()
        .trim();
    // The page holds it HTML-escaped.
    let escaped = line
        .replace('&', "&amp;")
        .replace('>', "&gt;")
        .replace('<', "&lt;");
    assert!(md.contains(line) && page.contains(&escaped), "{line}");
    let _ = std::fs::remove_dir_all(&out);
}

/// The `(value, status)` of every case of `cosim sweep --vary force_scale=LO:HI:N` on `s`.
fn scan(s: &str, dir: &Path, lo: f64, hi: f64, n: usize) -> Vec<(f64, bool)> {
    let out = dir.join(format!("scan-{lo}-{hi}"));
    let vary = format!("force_scale={lo}:{hi}:{n}");
    let out_s = out.display().to_string();
    cosim_ok([
        "sweep",
        "--scenario",
        s,
        "--vary",
        &vary,
        "--out",
        &out_s,
        "--threads",
        "2",
    ]);
    let json = read_json(out.join("sweep.json"));
    json["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let v = r["params"][0][1].as_f64().unwrap();
            (v, r["status"] == "ok")
        })
        .collect()
}

/// Where a scan turns from holding to failing: (last value that holds, first that fails),
/// asserting it turns exactly once.
fn transition(rows: &[(f64, bool)]) -> (f64, f64) {
    let k = rows
        .iter()
        .position(|(_, ok)| !ok)
        .expect("a value that fails");
    assert!(k > 0, "the first value already fails: {rows:?}");
    assert!(
        rows[k..].iter().all(|(_, ok)| !ok),
        "the criterion changes more than once: {rows:?}"
    );
    (rows[k - 1].0, rows[k].0)
}

#[test]
fn margin_over_a_range_of_1e15_brackets_to_the_precision_of_the_boundary() {
    // The case that was reported: a stability margin of force_scale over --range 0:1e15 reported "holds
    // at 1, fails at 910" where the boundary is 17.44, because the bisection stopped at a width
    // of 1e-12 of the range (1000). The bracket must be within --precision of the boundary,
    // which a sweep finds independently: integers 1..100, then 201 values across the failing
    // unit (steps of 5e-3, 2.9e-4 relative: finer than the precision).
    let dir = std::env::temp_dir().join(format!("cosim-margin-1e15-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut s = read_json(root().join("scenarios/paper.json"));
    s["duration"] = serde_json::json!(2.0);
    s["analysis"] = serde_json::json!({"realized_impedance": false, "null_space_audit": false});
    s["plant"]["model"] = serde_json::json!(root().join("models/planar3.xml"));
    let sp = dir.join("scan.json");
    std::fs::write(&sp, s.to_string()).unwrap();
    let sp = sp.display().to_string();
    let precision = 1e-3;
    let printed = cosim_ok([
        "margin",
        "--scenario",
        &sp,
        "--param",
        "force_scale",
        "--range",
        "0:1e15",
        "--criterion",
        "stable",
        "--precision",
        "1e-3",
        "--threads",
        "1",
        "--json",
    ]);
    let json: serde_json::Value = serde_json::from_str(&printed).unwrap();
    let up = json["margins"][0]["sides"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["direction"] == "up")
        .unwrap()["outcome"]
        .clone();
    let (h, f, est) = (
        up["holds_at"].as_f64().unwrap_or_else(|| panic!("{up}")),
        up["fails_at"].as_f64().unwrap(),
        up["estimate"].as_f64().unwrap(),
    );
    let (_, coarse_fail) = transition(&scan(&sp, &dir, 1.0, 100.0, 100));
    let (b_h, b_f) = transition(&scan(&sp, &dir, coarse_fail - 1.0, coarse_fail, 201));
    let b = 0.5 * (b_h + b_f);
    println!("margin bracket [{h}, {f}] (estimate {est}); scan: holds at {b_h}, fails at {b_f}");
    // The bracket is as narrow as asked, relative to the boundary ...
    assert!(f - h <= precision * f, "[{h}, {f}]");
    // ... and holds the boundary the scan found (to the scan's own step).
    assert!(h <= b_f && f >= b_h, "[{h}, {f}] vs scan [{b_h}, {b_f}]");
    assert!((est - b).abs() <= precision * b, "{est} vs {b}");
    let _ = std::fs::remove_dir_all(&dir);
}
