//! What a benchmark writes into its folder, each file under a temporary name renamed when
//! complete, `benchmark-meta.json` first (it says which suite the journal belongs to) and the
//! leaderboard last:
//! - `benchmark-meta.json`: the suite's name, version and hashes, the rows, the slice, the
//!   provenance (cosim, the repository's commit, MuJoCo and its library's SHA-256);
//! - `journal.jsonl` / `shard-K-of-N.jsonl`: one unit per line as it finished (completion order);
//! - `results.jsonl`: every unit of the run in suite order (what `check` and `merge` read);
//! - `leaderboard.csv`, `leaderboard.json`, `leaderboard.md`, `benchmark.png` (categories ×
//!   rows), `report.html`: the table.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::score::{Leaderboard, leaderboard};
use super::suite::Suite;
use super::{BenchmarkError, ResultsMeta, UnitRow, io_err};
use crate::io::output::write_atomically;

/// Every file name a benchmark owns in its folder (with the journals `shard-K-of-N.jsonl`).
pub const BENCHMARK_FILES: [&str; 8] = [
    "benchmark-meta.json",
    "journal.jsonl",
    "results.jsonl",
    "leaderboard.csv",
    "leaderboard.json",
    "leaderboard.md",
    "benchmark.png",
    "report.html",
];

/// Whether `name` is a file a benchmark writes.
pub fn owns(name: &str) -> bool {
    BENCHMARK_FILES.contains(&name)
        || (name.starts_with("shard-") && name.ends_with(".jsonl"))
        || name == "report.md"
}

/// Writes `benchmark-meta.json`.
///
/// # Errors
/// The file cannot be written.
pub fn write_meta(out: &Path, meta: &ResultsMeta) -> Result<PathBuf, BenchmarkError> {
    let p = out.join("benchmark-meta.json");
    let json = serde_json::to_string_pretty(meta).map_err(|e| io_err(&p, e))?;
    write_atomically(&p, format!("{json}\n").as_bytes()).map_err(|e| io_err(&p, e))?;
    Ok(p)
}

/// Writes `results.jsonl` (the rows in the order given) and the leaderboard files; returns
/// the leaderboard and the files written.
///
/// # Errors
/// A file cannot be written.
pub fn write_results(
    out: &Path,
    suite: &Suite,
    meta: &ResultsMeta,
    rows: &[UnitRow],
    command: &str,
) -> Result<(Leaderboard, Vec<PathBuf>), BenchmarkError> {
    let mut files = Vec::new();
    let p = out.join("results.jsonl");
    let mut text = String::new();
    for r in rows {
        text.push_str(&serde_json::to_string(r).map_err(|e| io_err(&p, e))?);
        text.push('\n');
    }
    write_atomically(&p, text.as_bytes()).map_err(|e| io_err(&p, e))?;
    files.push(p);
    let l = leaderboard(suite, meta, rows);
    let p = out.join("leaderboard.csv");
    write_atomically(&p, csv(&l).as_bytes()).map_err(|e| io_err(&p, e))?;
    files.push(p);
    let p = out.join("leaderboard.json");
    let json = serde_json::to_string_pretty(&l).map_err(|e| io_err(&p, e))?;
    write_atomically(&p, format!("{json}\n").as_bytes()).map_err(|e| io_err(&p, e))?;
    files.push(p);
    let md = markdown(&l);
    let p = out.join("leaderboard.md");
    write_atomically(&p, md.as_bytes()).map_err(|e| io_err(&p, e))?;
    files.push(p);
    let png = out.join("benchmark.png");
    crate::io::output::draw_atomically(&png, |tmp| {
        crate::io::figures::benchmark_figure(&l, tmp)
            .map_err(|e| crate::io::output::OutputError::Plot(e.to_string()))
    })
    .map_err(|e| io_err(&png, e))?;
    files.push(png);
    // The study page renders `report.md`; the benchmark's Markdown is `leaderboard.md`, so the
    // page is made from a copy that is removed again.
    let rp = out.join("report.md");
    write_atomically(&rp, md.as_bytes()).map_err(|e| io_err(&rp, e))?;
    let page = crate::io::study_report::write_study_report(
        out,
        &format!("Benchmark {} v{}", l.meta.suite, l.meta.version),
        command,
        &files,
    );
    let _ = std::fs::remove_file(&rp);
    files.push(page?);
    Ok((l, files))
}

/// `leaderboard.csv`: one line per row, its overall score and per category the fraction and
/// its 95 % interval.
pub fn csv(l: &Leaderboard) -> String {
    let mut s = String::from("rank,row,law,realises_target,overall");
    for c in &l.categories {
        let _ = write!(s, ",{0},{0}_low,{0}_high,{0}_cases", c.id);
    }
    s.push('\n');
    for e in &l.entries {
        let _ = write!(
            s,
            "{},{},{},{},{}",
            e.rank, e.row, e.law, e.realises_target, e.overall
        );
        for c in &e.scores {
            match c.success {
                Some(f) => {
                    let _ = write!(s, ",{},{},{},{}", f.value, f.low, f.high, f.n);
                }
                None => s.push_str(",,,,0"),
            }
        }
        s.push('\n');
    }
    s
}

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

fn num(x: f64) -> String {
    crate::study::compare::report::num(x)
}

/// A margin in words: `planar3: holds to 0.7324, fails at 0.7385`.
fn margin_text(scenario: &str, m: &super::MarginResult) -> String {
    use crate::io::markdown::text;
    match m.status.as_str() {
        "measured" => format!(
            "{}: holds to {}, fails at {}",
            text(scenario),
            m.holds.map_or("—".into(), num),
            m.fails.map_or("—".into(), num)
        ),
        "beyond-range" => format!("{}: holds to the range end {}", text(scenario), num(m.end)),
        other => format!("{}: {}", text(scenario), text(other)),
    }
}

/// One row's section: its nominal cases, and per parameter the last level passed and the
/// margins.
fn entry_md(s: &mut String, e: &super::score::Entry) {
    use crate::io::markdown::text;
    let _ = writeln!(s, "### {}. {}\n", e.rank, text(&e.row));
    let nominal: Vec<String> = e
        .nominal
        .iter()
        .map(|(k, v)| {
            let verdict = match v {
                Some(true) => "passes",
                Some(false) => "fails",
                None => "could not run",
            };
            format!("{} {verdict}", text(k))
        })
        .collect();
    let _ = writeln!(s, "Nominal: {}.\n", nominal.join(", "));
    let _ = writeln!(
        s,
        "| category | parameter | last level passed | margins |\n|---|---|---|---|"
    );
    for c in &e.scores {
        for (p, best) in &c.levels_passed {
            let margins: Vec<String> = c
                .margins
                .iter()
                .filter(|(k, _)| k.split('/').nth(1) == Some(p.as_str()))
                .map(|(k, m)| margin_text(k.split('/').next().unwrap_or(""), m))
                .collect();
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} |",
                text(&c.category),
                text(p),
                best.map_or("none".into(), num),
                if margins.is_empty() {
                    "—".into()
                } else {
                    margins.join("; ")
                }
            );
        }
    }
    s.push('\n');
}

/// `leaderboard.md`.
pub fn markdown(l: &Leaderboard) -> String {
    use crate::io::markdown::text;
    let m = &l.meta;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Benchmark {} v{}\n\nSuite SHA-256 `{}`; cosim {}{}; MuJoCo {}{}.\n\nA case succeeds when it meets its category's criteria: steady-state error ≤ {} m, max |x − x_imp| ≤ {} m, stable (no divergence, joints below {} rad/s). The overall score is {}. Laws that do not realise the target impedance are judged on stability alone and ranked after those that do. The **oracle** is the paper's law whose model is the plant's true one (every plant perturbation mirrored onto its model, except dry friction, which the analytic model cannot hold).\n",
        text(&m.suite),
        m.version,
        m.suite_sha256,
        m.provenance.cosim_version,
        m.provenance
            .commit
            .as_ref()
            .map_or(String::new(), |c| format!(" (commit `{}`)", text(c))),
        text(&m.provenance.mujoco_version),
        m.provenance
            .mujoco_library_sha256
            .as_ref()
            .map_or(String::new(), |h| format!(", library SHA-256 `{h}`")),
        num(l.steady_state_tolerance),
        num(l.transient_tolerance),
        crate::study::sweep::criteria::DEFAULT_JOINT_SPEED,
        l.overall_rule,
    );
    let _ = write!(s, "| rank | row | overall |");
    for c in &l.categories {
        let _ = write!(s, " {} |", text(&c.id));
    }
    let _ = write!(s, "\n|---|---|---|");
    for _ in &l.categories {
        s.push_str("---|");
    }
    s.push('\n');
    for e in &l.entries {
        let _ = write!(
            s,
            "| {} | {}{} | **{}** |",
            e.rank,
            text(&e.row),
            if e.realises_target {
                ""
            } else {
                " (stability only)"
            },
            pct(e.overall)
        );
        for c in &e.scores {
            match c.success {
                Some(f) => {
                    let _ = write!(
                        s,
                        " {} [{}, {}] of {} |",
                        pct(f.value),
                        pct(f.low),
                        pct(f.high),
                        f.n
                    );
                }
                None => s.push_str(" — |"),
            }
        }
        s.push('\n');
    }
    let _ = writeln!(
        s,
        "\nSuccess fraction, its 95 % Wilson interval and the cases counted.\n\n## Categories\n"
    );
    for c in &l.categories {
        let _ = writeln!(
            s,
            "- **{}** ({} cases per row; criteria {}): {}",
            text(&c.id),
            c.cases,
            text(&c.criteria.join(", ")),
            text(&c.meaning)
        );
    }
    let _ = writeln!(
        s,
        "\n## Levels passed and margins\n\nPer parameter, the last level (from mild to severe) up to which every case passes, and, where the category searches one, the margin on each scenario: the last value that holds and the first that fails (relative bracket {}).\n",
        super::MARGIN_PRECISION
    );
    for e in &l.entries {
        entry_md(&mut s, e);
    }
    if !l.errors.is_empty() {
        let _ = writeln!(s, "## Units that could not run (not counted)\n");
        for e in &l.errors {
            let _ = writeln!(s, "- {}", text(e));
        }
    }
    s
}
