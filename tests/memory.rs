//! Memory does not grow with the length of a run: a streamed run (metrics, the bounded figure
//! copy, the CSV) of 2e6 ticks peaks under 200 MB resident, and within a few MB of a run a third
//! as long. Each run is measured in a fresh process (this test binary run again as a
//! child), because a process's peak resident size only ever grows. Hence a test binary of its
//! own: the child is started with this test's bare name and `--exact`, and its peak must be
//! that of this run alone.
//!
//! The same number for the command line, with the CSV written: `bash scripts/peak-memory.sh`.

use std::path::Path;
use std::process::Command;

use cosim::cosim::{PlantKind, run_into};
use cosim::io::report;
use cosim::mj::Integrator;
use cosim::record::metrics::MetricsSink;
use cosim::record::{CsvSink, MemorySink};
use cosim::runner::FIGURE_ROWS;
use cosim::scenario::Scenario;

const CHILD: &str = "COSIM_MEMORY_CHILD_TICKS";

/// Peak resident set of this process, kB (Linux).
fn peak_kb() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmHWM in /proc/self/status")
}

/// The child: the paper scenario with Euler for `ticks` control ticks, streamed as `cosim run`
/// streams it (CSV, metrics, figure copy); prints its peak resident size.
fn child(ticks: usize) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.json");
    let mut s = Scenario::from_file(&p).unwrap();
    s.integrator = Some(Integrator::Euler);
    s.duration = ticks as f64 * 1e-3;
    let r = s.resolve(&p, None).unwrap();
    assert_eq!(r.ticks, ticks);
    let dir = std::env::temp_dir().join(format!("cosim-memory-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut sinks = (
        CsvSink::new(&dir.join("timeseries.csv")),
        MetricsSink::new(report::metrics_spec(&r)),
        MemorySink::decimated(FIGURE_ROWS),
    );
    let out = run_into(&r, PlantKind::Mujoco, &mut sinks).unwrap();
    assert!(out.abort.is_none(), "{:?}", out.abort);
    assert_eq!(
        sinks.1.metrics().rows,
        ticks + 1,
        "every tick and the final state"
    );
    assert!(sinks.2.into_series().len() <= FIGURE_ROWS);
    std::fs::remove_dir_all(&dir).unwrap();
    println!("PEAK_KB={}", peak_kb());
}

fn peak_of(ticks: usize) -> u64 {
    let out = Command::new(std::env::current_exe().unwrap())
        .args([
            "streamed_runs_peak_at_the_same_bounded_memory",
            "--exact",
            "--nocapture",
        ])
        .env(CHILD, ticks.to_string())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "child failed: {text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    text.lines()
        .find_map(|l| l.strip_prefix("PEAK_KB="))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("no PEAK_KB in the child's output: {text}"))
}

#[test]
fn streamed_runs_peak_at_the_same_bounded_memory() {
    if let Ok(t) = std::env::var(CHILD) {
        child(t.parse().unwrap());
        return;
    }
    // Longer than the settle tracker's two exact ends (2 × 2^18 ticks), so both runs fill them.
    let short = peak_of(600_000);
    let long = peak_of(2_000_000);
    println!("peak resident: {short} kB for 6e5 ticks, {long} kB for 2e6 ticks");
    // The bar. Measured: 27.3 MB for either (the figure copy of 20 000 rows × 64 columns =
    // 10 MB, the settle tracker's two ends of 2^18 ticks = 12.6 MB, MuJoCo's model and data).
    assert!(long < 200_000, "{long} kB");
    // 3.3 times the ticks, the same memory: a whole log at 486 B per tick would add 680 MB.
    // What may differ is the settle tracker's middle (one 48-B box per 1024 ticks: 70 kB) and
    // allocator noise; 4 MB leaves room for the latter.
    assert!(long < short + 4_000, "{short} kB vs {long} kB");
}
