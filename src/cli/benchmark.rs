//! `cosim benchmark run | check | merge`: the versioned robustness suite
//! ([`crate::study::benchmark`]) from the command line.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;

use crate::study::benchmark::{RunRequest, check, run, score::Leaderboard};
use crate::study::sweep::Shard;

/// Examples under `cosim benchmark --help`.
pub const BENCHMARK_EXAMPLES: &str = "Examples:
  cosim benchmark run benchmarks/v1                         # every shipped law and the oracle
  cosim benchmark run benchmarks/v1 --controllers my-law --out out/my-law
  cosim benchmark run benchmarks/v1 --shard 1/4 --out out/b1   # … 4/4, then merge
  cosim benchmark merge benchmarks/v1 out/b1 out/b2 out/b3 out/b4 --out out/bench
  cosim benchmark merge benchmarks/v1 benchmarks/v1/results out/my-law --out out/with-mine
  cosim benchmark check benchmarks/v1                       # recompute the committed results
  cosim benchmark check benchmarks/v1 --only planar3/plant/payload

A case succeeds when it meets its category's criteria (benchmarks/README.md); the overall score
is the unweighted mean of the category success fractions. `check` exits 1 on any difference.";

/// `cosim benchmark`'s subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum BenchmarkCommand {
    /// Run every law (and the oracle) on every case of a suite; write the leaderboard.
    Run {
        /// The suite: its folder (holding suite.json) or the file.
        suite: PathBuf,
        /// The rows, comma-separated: registered laws and `oracle` (default: the suite's laws
        /// and the oracle).
        #[arg(long, value_delimiter = ',')]
        controllers: Option<Vec<String>>,
        /// Output directory.
        #[arg(long, default_value = "out/benchmark")]
        out: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Run only slice K of N of the units (merge the slices afterwards).
        #[arg(long)]
        shard: Option<String>,
        /// Keep the units already in the folder's journal and run the rest.
        #[arg(long)]
        resume: bool,
        /// Only the units whose id contains one of these (comma-separated), e.g.
        /// `planar3/plant/payload`.
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
    },
    /// Recompute committed results and fail, naming each unit, on any difference.
    Check {
        /// The suite: its folder or the file.
        suite: PathBuf,
        /// The results folder (default: the suite's `results/`).
        #[arg(long)]
        results: Option<PathBuf>,
        /// Only the units whose id contains one of these (comma-separated).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Join result folders of one suite (shards, a user's law) into one leaderboard.
    Merge {
        /// The suite: its folder or the file.
        suite: PathBuf,
        /// Results folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "out/benchmark")]
        out: PathBuf,
    },
}

fn bar(unit: &str) -> indicatif::ProgressBar {
    let b = indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::stderr());
    b.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {unit}, ETA {{eta}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    b
}

fn print_table(l: &Leaderboard) {
    let mut head = format!("{:<4} {:<22} {:>8}", "rank", "row", "overall");
    for c in &l.categories {
        head.push_str(&format!(" {:>14}", c.id));
    }
    outln!("{head}");
    for e in &l.entries {
        let mut line = format!(
            "{:<4} {:<22} {:>7.1}%",
            e.rank,
            if e.realises_target {
                e.row.clone()
            } else {
                format!("{} (stab.)", e.row)
            },
            100.0 * e.overall
        );
        for s in &e.scores {
            line.push_str(&match s.success {
                Some(f) => format!(" {:>9.1}% /{:<3}", 100.0 * f.value, f.n),
                None => format!(" {:>14}", "—"),
            });
        }
        outln!("{line}");
    }
}

/// Runs a `cosim benchmark` subcommand.
pub fn benchmark(cmd: BenchmarkCommand, command: &str) -> Result<ExitCode> {
    match cmd {
        BenchmarkCommand::Run {
            suite,
            controllers,
            out,
            threads,
            shard,
            resume,
            only,
        } => {
            let shard = shard.map(|s| s.parse::<Shard>()).transpose()?;
            let req = RunRequest {
                suite,
                controllers,
                out,
                threads,
                shard,
                resume,
                only,
            };
            let started = std::time::Instant::now();
            let b = bar("units");
            let o = run::run(
                &req,
                &|n, total| {
                    b.set_length(total as u64);
                    b.set_position(n as u64);
                },
                command,
            );
            b.finish_and_clear();
            let o = o?;
            if let Some(l) = &o.leaderboard {
                print_table(l);
            }
            outln!(
                "{} units run{} in {:.1} s",
                o.ran,
                if o.resumed > 0 {
                    format!(", {} resumed from the journal", o.resumed)
                } else {
                    String::new()
                },
                started.elapsed().as_secs_f64()
            );
            for f in &o.files {
                outln!("  wrote {}", f.display());
            }
            Ok(ExitCode::SUCCESS)
        }
        BenchmarkCommand::Check {
            suite,
            results,
            only,
            threads,
        } => {
            let started = std::time::Instant::now();
            let b = bar("units");
            let o = check::check(&suite, results.as_deref(), &only, threads, &|n, total| {
                b.set_length(total as u64);
                b.set_position(n as u64);
            });
            b.finish_and_clear();
            let o = o?;
            let how = if o.exact {
                "bit for bit (the same MuJoCo library)".to_string()
            } else {
                format!(
                    "to {} relative (another MuJoCo library than the results')",
                    check::FOREIGN_RELATIVE
                )
            };
            for d in &o.differences {
                outln!("differs: {d}");
            }
            outln!(
                "{} units recomputed in {:.1} s, compared {how}: {}",
                o.compared,
                started.elapsed().as_secs_f64(),
                if o.differences.is_empty() {
                    "all agree".to_string()
                } else {
                    format!("{} differ", o.differences.len())
                }
            );
            Ok(if o.differences.is_empty() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
        BenchmarkCommand::Merge { suite, dirs, out } => {
            let (l, files) = check::merge(&suite, &dirs, &out, command)?;
            print_table(&l);
            for f in &files {
                outln!("  wrote {}", f.display());
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
