//! The study commands of the CLI: `cosim sweep` (grids and Monte-Carlo), `cosim merge`,
//! `cosim margin` and `cosim compare`: their arguments, progress bars on stderr and printed summaries. The work is
//! in `crate::study`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;

use crate::study::compare::{self, CompareRequest};
use crate::study::margin::{self, Criterion, MarginRequest};
use crate::study::sweep::{self, DistSpec, Sampling, Shard, SweepOutcome, SweepRequest, Vary};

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
    /// A varied parameter: NAME=LO:HI:N (N evenly spaced values) or NAME=A,B,C (these, or
    /// NAME=V for one; controller=paper,jt-impedance compares laws); repeat for a grid; see
    /// `cosim sweep --list`.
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
    /// Output directory.
    #[arg(long, default_value = "out/sweep")]
    out: PathBuf,
    /// Skip the cases already finished in --out and run the rest.
    #[arg(long)]
    resume: bool,
    /// Run the scenario's analysis probes (its `analysis` section: realized impedance,
    /// null-space audit; about as long again as the case itself) in every case of a
    /// Monte-Carlo sweep too; a grid sweep runs them by default (their columns are in its
    /// table), a Monte-Carlo sweep does not (its summary and criteria read none of them).
    #[arg(long, conflicts_with = "no_probes")]
    probes: bool,
    /// Skip the scenario's analysis probes in a grid sweep too (their columns stay empty).
    #[arg(long)]
    no_probes: bool,
    /// Steady-state error tolerance of the report (m) [default: the scenario's
    /// criteria.steady_state, else 1e-3].
    #[arg(long, value_parser = super::finite)]
    tolerance: Option<f64>,
    /// Classification thresholds over the scenario's `criteria`, field by field, a JSON file:
    /// {"steady_state": m, "transient": m, "overshoot": fraction, "settle_time": s,
    /// "peak_torque": N m or "limit", "joint_speed": rad/s}, each optional.
    #[arg(long, value_name = "FILE.json")]
    criteria: Option<PathBuf>,
    /// The control law of every case, replacing the scenario's (docs/controllers.md); to
    /// compare laws, vary it instead: --vary controller=paper,jt-impedance.
    #[arg(long, value_parser = super::law_name)]
    controller: Option<String>,
    /// List the parameters that can be varied and exit.
    #[arg(long)]
    list: bool,
}

/// Runs `cosim sweep`.
pub fn sweep(a: SweepArgs) -> Result<ExitCode> {
    if a.list {
        outln!("{}", crate::study::parameters::help_text());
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
    if let Some(t) = a.tolerance
        && !(t.is_finite() && t > 0.0)
    {
        anyhow::bail!("--tolerance {t}: expected a finite error > 0 m");
    }
    let criteria = a
        .criteria
        .as_deref()
        .map(sweep::criteria::Criteria::from_file)
        .transpose()?;
    let req = SweepRequest {
        scenario: a.scenario,
        vary,
        sampling,
        criteria,
        threads: a.threads,
        shard,
        out: a.out,
        resume: a.resume,
        tolerance: a.tolerance,
        controller: a.controller,
        probes: match (a.probes, a.no_probes) {
            (true, _) => Some(true),
            (_, true) => Some(false),
            _ => None,
        },
    };
    let mut o = sweep::run_sweep_with(&req, &ProgressBar::new("cases"))?;
    let title = if req.sampling.is_some() {
        "Monte-Carlo sweep"
    } else {
        "sweep"
    };
    study_page(&req.out, title, &mut o.files)?;
    print_sweep(&o);
    Ok(ExitCode::SUCCESS)
}

/// A study that has run but whose files could not be written: `main` exits with code 3 for it
/// (not 2, which means nothing was simulated).
fn not_written(e: impl std::fmt::Display) -> sweep::SweepError {
    sweep::SweepError::NotWritten(Box::new(sweep::SweepError::Output(e.to_string())))
}

/// The command line as typed, from the raw argument bytes, quoted for a POSIX shell without
/// loss (`$'…'` escapes for bytes that are not UTF-8 and for bidi controls): what a study page
/// says reproduces it. Never panics, whatever the bytes.
pub(crate) fn invocation() -> String {
    crate::io::display::command_line(
        std::iter::once(std::ffi::OsString::from("cosim")).chain(std::env::args_os().skip(1)),
    )
}

/// Writes the study's `report.html` beside its `report.md` (a shard writes no report: its page
/// comes with the merge).
fn study_page(dir: &Path, title: &str, files: &mut Vec<PathBuf>) -> Result<()> {
    if files.iter().any(|f| f.ends_with("report.md")) {
        let page = crate::io::study_report::write_study_report(dir, title, &invocation(), files)
            .map_err(not_written)?;
        files.push(page);
    }
    Ok(())
}

/// Examples under `cosim margin --help`.
pub const MARGIN_EXAMPLES: &str = "Examples:
  cosim margin --param payload --criterion steady-state --tolerance 1e-3
  cosim margin --param payload --criterion steady-state --controller jt-impedance --duration 60
  cosim margin --param mass_scale --param delay --criterion stable
  cosim margin --param controller.kq --criterion stable      # a law's own parameter";

/// `--criterion`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CriterionArg {
    /// |x(end) − x0 − Gd⁻¹ f| ≤ tolerance.
    SteadyState,
    /// max |x − x_imp| over the run ≤ tolerance.
    Transient,
    /// The run does not diverge (stop early).
    Stable,
}

impl From<CriterionArg> for Criterion {
    fn from(c: CriterionArg) -> Self {
        match c {
            CriterionArg::SteadyState => Criterion::SteadyState,
            CriterionArg::Transient => Criterion::Transient,
            CriterionArg::Stable => Criterion::Stable,
        }
    }
}

/// `cosim margin`.
#[derive(Debug, clap::Args)]
pub struct MarginArgs {
    /// Base scenario JSON file.
    #[arg(long, default_value = "scenarios/paper.json")]
    scenario: PathBuf,
    /// A parameter to search along (see `cosim sweep --list`); repeat for one margin each.
    #[arg(long = "param", value_name = "NAME", required = true)]
    params: Vec<String>,
    /// The search range LO:HI: once for every --param, or once per --param in order.
    #[arg(long = "range", value_name = "LO:HI", allow_hyphen_values = true)]
    ranges: Vec<String>,
    /// What must hold.
    #[arg(long, value_enum)]
    criterion: CriterionArg,
    /// The bound of steady-state and transient (m; default: the scenario's
    /// criteria.steady_state or criteria.transient, else 1e-3); not for stable.
    #[arg(long, value_parser = super::finite)]
    tolerance: Option<f64>,
    /// Relative width of the final bracket, (fails − holds) / |boundary|.
    #[arg(long, default_value_t = margin::DEFAULT_PRECISION, value_parser = super::finite)]
    precision: f64,
    /// The control law, replacing the scenario's (docs/controllers.md).
    #[arg(long, value_parser = super::law_name)]
    controller: Option<String>,
    /// Simulated time of every run, replacing the scenario's (s). Without it, a steady-state
    /// margin doubles the scenario's duration (at most 3 times) until the nominal error is at
    /// most a tenth of the tolerance, so a slowly settling law (jt-impedance) is judged settled.
    #[arg(long, value_parser = super::finite)]
    duration: Option<f64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Print the report as one JSON object.
    #[arg(long)]
    json: bool,
    /// Also write margin.json, report.md and report.html into this directory.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

fn parse_range(s: &str) -> Result<(f64, f64)> {
    let bad = |why: &str| anyhow::anyhow!("--range '{s}': {why}; expected LO:HI, e.g. 0:2");
    let (lo, hi) = s.split_once(':').ok_or_else(|| bad("no ':'"))?;
    let num = |p: &str, what: &str| {
        p.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(&format!("{what} '{p}' is not a finite number")))
    };
    let (lo, hi) = (num(lo, "LO")?, num(hi, "HI")?);
    if lo >= hi {
        return Err(bad(&format!("LO = {lo} is not below HI = {hi}")));
    }
    Ok((lo, hi))
}

/// Runs `cosim margin`.
pub fn margin(a: MarginArgs) -> Result<ExitCode> {
    let ranges = a
        .ranges
        .iter()
        .map(|r| parse_range(r))
        .collect::<Result<Vec<_>>>()?;
    let params: Vec<(String, Option<(f64, f64)>)> = match ranges.len() {
        0 => a.params.iter().map(|p| (p.clone(), None)).collect(),
        1 => a
            .params
            .iter()
            .map(|p| (p.clone(), Some(ranges[0])))
            .collect(),
        n if n == a.params.len() => a
            .params
            .iter()
            .zip(&ranges)
            .map(|(p, r)| (p.clone(), Some(*r)))
            .collect(),
        n => anyhow::bail!(
            "--range is given {n} times for {} --param: give it once (for all) or once per --param",
            a.params.len()
        ),
    };
    // --out is checked, locked and claimed before the first run, and held to the end.
    let lock = a
        .out
        .as_deref()
        .map(|out| {
            crate::io::output::prepare(
                out,
                "margin",
                &crate::study::margin_report::owns,
                &[&a.scenario],
            )
        })
        .transpose()?;
    let req = MarginRequest {
        scenario: a.scenario,
        params,
        criterion: a.criterion.into(),
        tolerance: a.tolerance,
        precision: a.precision,
        controller: a.controller,
        duration: a.duration,
        threads: a.threads,
    };
    let bar = Spinner::new();
    let r = margin::find_margins(&req, &bar);
    bar.0.finish_and_clear();
    let r = r?;
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        for l in crate::study::margin_report::lines(&r) {
            outln!("{l}");
        }
    }
    if let (Some(out), Some(lock)) = (&a.out, &lock) {
        let mut files = crate::study::margin_report::write(&r, out, lock).map_err(not_written)?;
        study_page(out, "margin search", &mut files)?;
        for f in files {
            if !a.json {
                outln!("  wrote {}", f.display());
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The margin search's spinner on stderr (indicatif).
struct Spinner(indicatif::ProgressBar);

impl Spinner {
    fn new() -> Self {
        let b = indicatif::ProgressBar::new_spinner();
        b.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} {spinner} {pos} runs; last: {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
        );
        Spinner(b)
    }
}

impl margin::MarginProgress for Spinner {
    fn run_done(&self, param: &str, value: f64, holds: bool) {
        self.0.inc(1);
        self.0.set_message(format!(
            "{param} = {value:.6} {}",
            if holds { "holds" } else { "fails" }
        ));
    }
}

/// Runs `cosim merge`.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<ExitCode> {
    let mut o = sweep::merge(dirs, out)?;
    study_page(out, "merged sweep", &mut o.files)?;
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

/// Examples under `cosim compare --help`.
pub const COMPARE_EXAMPLES: &str = "Examples:
  cosim compare                                   # every registered law on scenarios/paper.json
  cosim compare --controllers paper,osc-impedance --params payload,delay --samples 50
  cosim compare --criterion transient --tolerance 2e-3 --out out/compare-transient

The Monte-Carlo draws each parameter uniformly on nominal ± its reference mismatch (below), cut
to its domain; --dist NAME=KIND:A:B replaces one. Without --duration, each law's runs are
lengthened (doubled, at most 3 times) until its nominal steady-state error is at most a tenth of
the tolerance. A law that does not realise the target impedance (pd-gravity) is compared on
stability only and ranks last.";

/// `cosim compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Base scenario JSON file.
    #[arg(long, default_value = "scenarios/paper.json")]
    scenario: PathBuf,
    /// The laws to compare, comma-separated (default: every registered law).
    #[arg(long, value_delimiter = ',')]
    controllers: Option<Vec<String>>,
    /// The parameters, comma-separated (see --help for the list).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "payload,mass_scale,com_shift_x,delay,noise_q,control_period,friction"
    )]
    params: Vec<String>,
    /// The performance criterion of the margins and of the Monte-Carlo success.
    #[arg(long, value_enum, default_value = "steady-state")]
    criterion: CriterionArg,
    /// Its bound (m; default: the scenario's criteria.steady_state or criteria.transient,
    /// else 1e-3); not for stable.
    #[arg(long, value_parser = super::finite)]
    tolerance: Option<f64>,
    /// Relative width of each margin's final bracket.
    #[arg(long, default_value_t = compare::DEFAULT_PRECISION, value_parser = super::finite)]
    precision: f64,
    /// Monte-Carlo cases per law (the same draws for every law).
    #[arg(long, default_value_t = compare::DEFAULT_SAMPLES)]
    samples: usize,
    /// Seed of the Monte-Carlo draws.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Replace the envelope of one compared parameter, NAME=KIND:A:B (as `cosim sweep`).
    #[arg(long = "dist", value_name = "NAME=KIND:A:B")]
    dist: Vec<String>,
    /// Simulated time of every run of every law (s), instead of the per-law rule.
    #[arg(long, value_parser = super::finite)]
    duration: Option<f64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Output directory.
    #[arg(long, default_value = "out/compare")]
    out: PathBuf,
}

/// Runs `cosim compare`.
pub fn compare(a: CompareArgs) -> Result<ExitCode> {
    let controllers: Vec<String> = match a.controllers {
        None => crate::control::laws::names()
            .into_iter()
            .map(str::to_owned)
            .collect(),
        Some(list) => list
            .iter()
            .map(|s| s.trim().to_owned())
            .filter(|s| !s.is_empty())
            .collect(),
    };
    let params: Vec<String> = a
        .params
        .iter()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect();
    let dists = a
        .dist
        .iter()
        .map(|d| d.parse::<DistSpec>())
        .collect::<std::result::Result<Vec<_>, _>>()?;
    // --out is checked, locked and claimed before the first run, and held to the end.
    let lock =
        crate::io::output::prepare(&a.out, "compare", &compare::report::owns, &[&a.scenario])?;
    let req = CompareRequest {
        scenario: a.scenario,
        controllers,
        params,
        criterion: a.criterion.into(),
        tolerance: a.tolerance,
        precision: a.precision,
        samples: a.samples,
        seed: a.seed,
        dists,
        duration: a.duration,
        threads: a.threads,
    };
    let bar = Stages::new();
    let l = compare::compare(&req, &bar);
    bar.0.finish_and_clear();
    let l = l?;
    let mut files = compare::report::write(&l, &a.out, &lock).map_err(not_written)?;
    study_page(&a.out, "controller leaderboard", &mut files)?;
    for line in compare::report::lines(&l) {
        outln!("{line}");
    }
    for f in files {
        outln!("  wrote {}", f.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// The comparison's spinner on stderr: the stage and the runs made.
struct Stages(indicatif::ProgressBar);

impl Stages {
    fn new() -> Self {
        let b = indicatif::ProgressBar::new_spinner();
        b.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} {spinner} {pos} runs; {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
        );
        Stages(b)
    }
}

impl compare::CompareProgress for Stages {
    fn stage(&self, controller: &str, what: &str) {
        self.0.set_message(format!("{controller}: {what}"));
    }
    fn run_done(&self) {
        self.0.inc(1);
    }
}
