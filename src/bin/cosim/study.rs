//! The study commands of the CLI: `cosim sweep` (grids and Monte-Carlo), `cosim merge` and
//! `cosim margin`: their arguments, progress bars on stderr and printed summaries. The work is
//! in `cosim::study`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;

use cosim::study::sweep::{self, DistSpec, Sampling, Shard, SweepOutcome, SweepRequest, Vary};

use crate::ControllerArg;

/// Examples under `cosim sweep --help`.
pub const SWEEP_EXAMPLES: &str = "Examples:
  cosim sweep --vary payload=0:2:9 --vary friction=0:2:5 --out out/sweep-payload-friction
  cosim sweep --samples 200 --seed 1 --dist mass_scale=lognormal:0:0.1 \\
      --dist com_shift_x=normal:0:0.02 --dist delay=uniform-int:0:3 --out out/mc

Distributions (--dist NAME=KIND:A:B): uniform:LO:HI (LO <= x < HI), uniform-int:LO:HI (the
whole numbers LO..=HI), normal:MU:SIGMA, lognormal:MU:SIGMA (MU and SIGMA of ln x: median
exp(MU)). A distribution whose support leaves the parameter's domain is refused (e.g. normal for
mass_scale, which must be > 0): draws are never clamped. Case i is drawn from its own ChaCha8
stream (seed, i), so threads, --shard and --resume never change a draw.";

/// `cosim sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// Base scenario JSON file.
    #[arg(long, default_value = "scenarios/paper.json")]
    scenario: PathBuf,
    /// A varied parameter: NAME=LO:HI:N (N evenly spaced values) or NAME=A,B,C (these;
    /// controller=paper,jt-impedance compares laws); repeat for a grid; see `cosim sweep --list`.
    #[arg(long = "vary", value_name = "NAME=LO:HI:N|NAME=A,B,C")]
    vary: Vec<String>,
    /// Monte-Carlo: draw this many cases (1 to 100000) instead of a grid; needs --dist.
    #[arg(long, value_name = "N")]
    samples: Option<usize>,
    /// Seed of the Monte-Carlo draws.
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// A sampled parameter, NAME=uniform:LO:HI | uniform-int:LO:HI | normal:MU:SIGMA |
    /// lognormal:MU:SIGMA (of ln x); repeat for several; not with --vary.
    #[arg(long = "dist", value_name = "NAME=KIND:A:B")]
    dist: Vec<String>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Run only the K-th of N interleaved slices of the cases, K/N.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Output directory (default: out/sweep).
    #[arg(long, default_value = "out/sweep")]
    out: PathBuf,
    /// Skip the cases already finished in --out and run the rest.
    #[arg(long)]
    resume: bool,
    /// Steady-state error tolerance of the report (m).
    #[arg(long, default_value_t = 1e-3)]
    tolerance: f64,
    /// The control law of every case, replacing the scenario's (docs/controllers.md); to
    /// compare laws, vary it instead: --vary controller=paper,jt-impedance.
    #[arg(long, value_enum)]
    controller: Option<ControllerArg>,
    /// List the parameters that can be varied and exit.
    #[arg(long)]
    list: bool,
}

/// Runs `cosim sweep`.
pub fn sweep(a: SweepArgs) -> Result<ExitCode> {
    if a.list {
        for (n, u, d) in sweep::PARAMETERS {
            outln!("{n:<20} {u:<10} {d}");
        }
        return Ok(ExitCode::SUCCESS);
    }
    let vary = a
        .vary
        .iter()
        .map(|v| v.parse::<Vary>())
        .collect::<std::result::Result<Vec<_>, _>>()?;
    let dists = a
        .dist
        .iter()
        .map(|d| d.parse::<DistSpec>())
        .collect::<std::result::Result<Vec<_>, _>>()?;
    if !vary.is_empty() && (!dists.is_empty() || a.samples.is_some()) {
        anyhow::bail!(
            "--vary cannot be combined with --samples/--dist: a grid sweep varies, a Monte-Carlo sweep draws; fix the other parameters in the scenario"
        );
    }
    let sampling = match a.samples {
        Some(n) => Some(Sampling::new(n, a.seed, dists)?),
        None if !dists.is_empty() => {
            anyhow::bail!("--dist needs --samples N (how many cases to draw)")
        }
        None => None,
    };
    let shard = a.shard.map(|s| s.parse::<Shard>()).transpose()?;
    if !(a.tolerance.is_finite() && a.tolerance > 0.0) {
        anyhow::bail!("--tolerance {}: expected a finite error > 0 m", a.tolerance);
    }
    let req = SweepRequest {
        scenario: a.scenario,
        vary,
        sampling,
        threads: a.threads,
        shard,
        out: a.out,
        resume: a.resume,
        tolerance: a.tolerance,
        controller: a.controller.map(Into::into),
    };
    let o = sweep::run_sweep_with(&req, &ProgressBar::new("cases"))?;
    print_sweep(&o);
    Ok(ExitCode::SUCCESS)
}

/// Runs `cosim merge`.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<ExitCode> {
    let o = sweep::merge(dirs, out)?;
    print_sweep(&o);
    Ok(ExitCode::SUCCESS)
}

fn print_sweep(o: &SweepOutcome) {
    let count = |st: &str| o.rows.iter().filter(|r| r.status == st).count();
    outln!(
        "{} cases: {} ok, {} diverged, {} could not run{}",
        o.rows.len(),
        count("ok"),
        count("diverged"),
        count("error"),
        if o.resumed > 0 {
            format!(" ({} resumed from an earlier run)", o.resumed)
        } else {
            String::new()
        }
    );
    if let Some(s) = &o.summary {
        for l in s.lines() {
            outln!("  {l}");
        }
    }
    for f in &o.files {
        outln!("  wrote {}", f.display());
    }
}

/// A progress bar on stderr (indicatif), counting `unit`.
struct ProgressBar(indicatif::ProgressBar);

impl ProgressBar {
    fn new(unit: &str) -> Self {
        let b = indicatif::ProgressBar::hidden();
        b.set_style(
            indicatif::ProgressStyle::with_template(&format!(
                "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {unit}, ETA {{eta}}"
            ))
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        ProgressBar(b)
    }
}

impl sweep::Progress for ProgressBar {
    fn start(&self, cases: usize) {
        self.0.set_length(cases as u64);
        self.0
            .set_draw_target(indicatif::ProgressDrawTarget::stderr());
    }
    fn case_done(&self) {
        self.0.inc(1);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}
