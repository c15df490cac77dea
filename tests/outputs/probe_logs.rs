//! `cosim run --probe-logs`: the realized-impedance and null-space-audit probe runs written as
//! time series of their own, and the summary's numbers re-derived from them.

use crate::common;

fn column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

fn mean_over(t: &[f64], v: &[f64], from: f64, to: f64) -> f64 {
    let w: Vec<f64> = t
        .iter()
        .zip(v)
        .filter(|(t, _)| **t >= from && **t < to)
        .map(|(_, v)| *v)
        .collect();
    w.iter().sum::<f64>() / w.len() as f64
}

#[test]
fn probe_runs_are_written_and_give_the_summary_numbers() {
    let dir = std::env::temp_dir().join(format!("cosim-probe-logs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scenario = common::short_paper(&dir, "paper-short.json", 0.5, |_| {});
    let out = dir.join("out");
    let run = common::cosim_command(["run", "--no-figures", "--probe-logs", "--scenario"])
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    common::succeeded(&run);
    let summary = common::read_json(out.join("summary.json"));
    let ri = &summary["analysis"]["realized_impedance"];
    let csv = std::fs::read_to_string(out.join("probe-realized-impedance.csv")).unwrap();
    let t = column(&csv, "t");
    // 8 s at the 1 ms control period, and the final state.
    assert_eq!(t.len(), 8001);
    let f = ri["probe_force"].as_f64().unwrap();
    for (axis, name, (on, off)) in [(0, "x", (1.0, 3.5)), (1, "y", (4.5, 7.0))] {
        let x = column(&csv, name);
        let k = f / (mean_over(&t, &x, off - 0.3, off) - mean_over(&t, &x, on - 0.3, on));
        let reported = ri["stiffness"][axis].as_f64().unwrap();
        // The CSV holds every value to f64 round-trip precision, and the means run over the same
        // rows in the same order as the analysis: anything beyond 1e-9 is a different window.
        assert!(
            (k - reported).abs() < 1e-9 * reported,
            "{name}: {k} from the CSV, {reported} in the summary"
        );
    }
    let audit = std::fs::read_to_string(out.join("probe-null-space-audit.csv")).unwrap();
    assert_eq!(column(&audit, "t").len(), 5001);
    // Without the flag: no probe logs.
    let plain = dir.join("plain");
    let run = common::cosim_command(["run", "--no-figures", "--scenario"])
        .arg(&scenario)
        .arg("--out")
        .arg(&plain)
        .output()
        .unwrap();
    assert!(run.status.success());
    assert!(!plain.join("probe-realized-impedance.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
