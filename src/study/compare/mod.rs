//! `cosim compare`: the leaderboard of control laws on one scenario. For every law it finds
//! the margin of each parameter ([`super::margin`]) on the chosen criterion and on stability,
//! and the Monte-Carlo success rate over an envelope of mismatches (the sweep's draws and case
//! runner), then ranks the laws; [`report`] writes the table (CSV, JSON), the Markdown report
//! and the figure.
//!
//! How the leaderboard treats laws for which a run must be longer or a criterion is meaningless
//! (stated in every output, never hidden):
//! - **Duration.** Without `--duration`, for the `steady-state` criterion, each law's runs are
//!   lengthened (the scenario's duration doubled, at most [`MAX_DOUBLINGS`] times) until its
//!   nominal run's steady-state error is at most a tenth of the tolerance. What a run has not
//!   yet settled adds at most that much to every case's error (the triangle inequality), so a
//!   margin is off by at most ~10 % of the tolerance's worth of error. The duration used, and
//!   the trail that chose it, are in the table.
//! - **Criteria a law does not aim at.** `steady-state` and `transient` measure the tip against
//!   the target impedance (Gd⁻¹ f, x_imp). `pd-gravity` is a joint-space PD that does not
//!   implement it, so these criteria are reported as *not applicable* for it (with its nominal
//!   error for reference), its stability margins and stable fraction are still measured, and it
//!   ranks after every law the criterion applies to.

mod draws;
pub mod report;

use serde::Serialize;
use std::path::PathBuf;

use super::base::StudyBase;
use super::margin::{self, Criterion, MarginError, MarginRequest, Side, SideOutcome, Verdict};
use super::sweep::criteria::DEFAULT_JOINT_SPEED;
use super::sweep::montecarlo::Fraction;
use super::sweep::{DistSpec, Sampling};
use crate::scenario::{PlantCache, Scenario, ScenarioError};

/// Why a comparison cannot run or finish.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CompareError {
    /// An argument is wrong; the message names the flag and value.
    #[error("{0}")]
    Argument(String),
    /// The base scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A margin search failed. (`error` is shown, not chained as a source: a chain would
    /// print the same message twice.)
    #[error("{controller}: {error}")]
    Margin {
        /// The law whose search failed.
        controller: String,
        /// Why.
        error: MarginError,
    },
    /// Writing the outputs failed.
    #[error("{}: {message}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// The figure could not be drawn.
    #[error(transparent)]
    Figure(#[from] crate::io::figures::PlotError),
}

/// The parameters compared when `--params` is not given.
pub const DEFAULT_PARAMS: &[&str] = &[
    "payload",
    "mass_scale",
    "com_shift_x",
    "delay",
    "noise_q",
    "control_period",
    "friction",
];

/// The default number of Monte-Carlo cases per law.
pub const DEFAULT_SAMPLES: usize = 100;
/// The default relative width of a margin's bracket (coarser than `cosim margin`'s 1e-3: the
/// leaderboard ranks, it does not pin a boundary down).
pub const DEFAULT_PRECISION: f64 = 1e-2;
/// At most this many doublings of the duration (8× the scenario's).
pub const MAX_DOUBLINGS: usize = 3;

/// What to compare.
#[derive(Debug, Clone)]
pub struct CompareRequest {
    /// Base scenario.
    pub scenario: PathBuf,
    /// The laws, in the order given.
    pub controllers: Vec<String>,
    /// The parameters (those with a reference mismatch in [`crate::study::parameters`]).
    pub params: Vec<String>,
    /// The performance criterion (its margins and the Monte-Carlo success).
    pub criterion: Criterion,
    /// Its tolerance (m; default [`margin::DEFAULT_TOLERANCE`]); none for `stable`.
    pub tolerance: Option<f64>,
    /// Relative bracket width of every margin.
    pub precision: f64,
    /// Monte-Carlo cases per law.
    pub samples: usize,
    /// Seed of the draws (the same draws for every law).
    pub seed: u64,
    /// Distributions replacing the default envelope of some parameters.
    pub dists: Vec<DistSpec>,
    /// Simulated time of every run of every law (s), instead of the per-law rule.
    pub duration: Option<f64>,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
}

/// One margin of one law on one parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamMargin {
    /// Parameter.
    pub param: String,
    /// Its unit.
    pub unit: &'static str,
    /// Its nominal value.
    pub nominal: f64,
    /// The search range.
    pub range: [f64; 2],
    /// Its reference mismatch ([`crate::study::parameters::StudyParam::reference`]).
    pub reference: f64,
    /// `measured`, `fails-at-nominal` or `not-applicable`.
    pub status: &'static str,
    /// Why it fails at nominal or does not apply.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub why: Option<String>,
    /// Toward the lower range end (none when the nominal value is that end).
    pub down: Option<Side>,
    /// Toward the upper range end.
    pub up: Option<Side>,
}

impl ParamMargin {
    /// The smallest distance from nominal to a boundary in reference mismatches, with the
    /// side; `None` when no side has a boundary.
    pub fn nearest(&self) -> Option<(f64, &Side)> {
        [&self.down, &self.up]
            .into_iter()
            .flatten()
            .filter_map(|s| match &s.outcome {
                SideOutcome::Boundary { estimate, .. } => {
                    Some(((estimate - self.nominal).abs() / self.reference, s))
                }
                SideOutcome::HoldsToRangeEnd { .. } => None,
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }
}

/// One law's row of the leaderboard.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Entry {
    /// The law.
    pub controller: String,
    /// 1 = best.
    pub rank: usize,
    /// Simulated time of each of its runs (s).
    pub duration: f64,
    /// How the duration was chosen (each duration tried and the nominal error it gave).
    pub duration_rule: String,
    /// Whether the criterion applies to this law.
    pub criterion_applies: bool,
    /// The criterion at the nominal scenario (for a law it does not apply to: its value for
    /// reference).
    pub nominal: Verdict,
    /// Monte-Carlo cases meeting the criterion (none when it does not apply).
    pub success: Option<Fraction>,
    /// Monte-Carlo cases that did not diverge.
    pub stable: Option<Fraction>,
    /// Monte-Carlo cases that could not run (left out of the fractions).
    pub mc_errors: usize,
    /// The first Monte-Carlo failure (lowest case index): its draw and why.
    pub first_mc_failure: Option<String>,
    /// The criterion's margins, one per parameter.
    pub margins: Vec<ParamMargin>,
    /// The stability margins, one per parameter (empty when the criterion is `stable`).
    pub stable_margins: Vec<ParamMargin>,
    /// Where it fails the criterion first.
    pub fails_first: String,
    /// Where it goes unstable first.
    pub unstable_first: String,
    /// Runs made for this law.
    pub runs: usize,
    /// What the numbers mean beyond the columns.
    pub notes: Vec<String>,
}

/// The leaderboard.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Leaderboard {
    /// Scenario file.
    pub scenario: String,
    /// The criterion.
    pub criterion: Criterion,
    /// Its tolerance (m).
    pub tolerance: Option<f64>,
    /// Relative bracket width of the margins.
    pub precision: f64,
    /// The Monte-Carlo draws (the same for every law).
    pub sampling: Sampling,
    /// The parameters in the order given.
    pub params: Vec<String>,
    /// The laws, best first.
    pub entries: Vec<Entry>,
    /// How the ranking was made and whether the Monte-Carlo separates neighbours.
    pub ranking: Vec<String>,
    /// Runs made in all.
    pub runs: usize,
}

impl Leaderboard {
    /// The criterion in words, e.g. "steady-state ≤ 0.001 m".
    pub fn criterion_text(&self) -> String {
        criterion_text(self.criterion, self.tolerance)
    }
}

fn criterion_text(c: Criterion, tol: Option<f64>) -> String {
    match tol {
        Some(t) => format!("{} ≤ {t} m", c.name()),
        None => c.name().to_string(),
    }
}

/// Told how the comparison advances (from worker threads).
pub trait CompareProgress: Sync {
    /// A new stage begins (`controller`: what it does).
    fn stage(&self, _controller: &str, _what: &str) {}
    /// One run finished.
    fn run_done(&self) {}
}

/// No progress report.
#[derive(Debug, Clone, Copy, Default)]
pub struct Quiet;

impl CompareProgress for Quiet {}

struct Forward<'a>(&'a dyn CompareProgress);

impl margin::MarginProgress for Forward<'_> {
    fn run_done(&self, _param: &str, _value: f64, _holds: bool) {
        self.0.run_done();
    }
}

/// Whether `criterion` means anything for the law `kind` (see the module docs): the impedance
/// criteria only for a law that realises the target impedance ([`crate::control::Law`]).
pub fn criterion_applies(kind: &str, criterion: Criterion) -> bool {
    criterion == Criterion::Stable
        || crate::control::laws::find(kind).is_ok_and(|l| l.realises_target)
}

fn reference_of(name: &str) -> Option<f64> {
    crate::study::parameters::find(name)?.reference()
}

fn check(req: &CompareRequest) -> Result<f64, CompareError> {
    let arg = |m: String| Err(CompareError::Argument(m));
    if req.controllers.is_empty() {
        return arg(format!(
            "--controllers: the list is empty; expected one or more of {}",
            crate::control::laws::names().join(", ")
        ));
    }
    if req.params.is_empty() {
        return arg(format!(
            "--params: the list is empty; expected one or more of {}",
            names()
        ));
    }
    for (i, k) in req.controllers.iter().enumerate() {
        if let Err(e) = crate::control::laws::find(k) {
            return arg(format!("--controllers: {e}"));
        }
        if req.controllers[..i].contains(k) {
            return arg(format!("--controllers: {k} is given twice"));
        }
    }
    for (i, p) in req.params.iter().enumerate() {
        if reference_of(p).is_none() {
            return arg(format!(
                "--params: unknown or not comparable parameter '{p}'; expected one or more of {}",
                names()
            ));
        }
        if req.params[..i].contains(p) {
            return arg(format!("--params: {p} is given twice"));
        }
    }
    for d in &req.dists {
        if !req.params.contains(&d.name) {
            return arg(format!(
                "--dist {}: not among --params ({}); a distribution replaces the envelope of a compared parameter",
                d.name,
                req.params.join(",")
            ));
        }
    }
    if req.samples == 0 || req.samples > super::sweep::sample::MAX_SAMPLES {
        return arg(format!(
            "--samples {}: expected 1 to {} Monte-Carlo cases per law",
            req.samples,
            super::sweep::sample::MAX_SAMPLES
        ));
    }
    margin::check_search(
        req.criterion,
        req.tolerance,
        req.precision,
        req.duration,
        req.threads,
    )
    .map_err(|e| CompareError::Argument(e.0))
}

/// The parameters the leaderboard can compare on: those with a *reference mismatch*
/// ([`crate::study::parameters::StudyParam::reference`]), the unit in which margins are ranked
/// ("margin / reference") and the half-width of the default Monte-Carlo envelope (uniform on
/// nominal ± reference, cut to the parameter's domain). `control_period` is searched but not
/// drawn (a period must be a whole multiple of the physics step).
fn names() -> String {
    crate::study::parameters::PARAMETERS
        .iter()
        .filter(|p| p.reference.is_some())
        .map(|p| p.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Compares the laws of `req`.
///
/// # Errors
/// A bad argument or scenario (before anything runs), or a margin search that cannot finish.
pub fn compare(
    req: &CompareRequest,
    progress: &dyn CompareProgress,
) -> Result<Leaderboard, CompareError> {
    let checked = check(req)?;
    let (base, tolerance) = match StudyBase::from_file(&req.scenario)? {
        StudyBase::Planar(s) => {
            let (s, tolerance) = planar_base(req, *s, checked)?;
            (StudyBase::Planar(Box::new(s)), tolerance)
        }
        // A spatial scenario has no variants, criteria or probes.
        spatial => (spatial, checked),
    };
    // The scenario must resolve before anything runs (a bad one is an error, not a case).
    let timing = base.timing(&req.scenario)?;
    let cache = PlantCache::default();
    check_laws_start(req, &base, &timing, &cache)?;
    let sampling = draws::sampling(req, &base)?;
    let cases = sampling.cases().map_err(|e| CompareError::Argument(e.0))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(req.threads.unwrap_or(0))
        .build()
        .map_err(|e| CompareError::Argument(format!("cannot start the worker threads: {e}")))?;
    let mut entries = Vec::new();
    for kind in &req.controllers {
        entries.push(one_law(
            req, &base, kind, tolerance, &cases, &pool, &cache, progress,
        )?);
    }
    let ranking = rank(&mut entries);
    let runs = entries.iter().map(|e| e.runs).sum();
    Ok(Leaderboard {
        scenario: req.scenario.display().to_string(),
        criterion: req.criterion,
        tolerance: (req.criterion != Criterion::Stable).then_some(tolerance),
        precision: req.precision,
        sampling,
        params: req.params.clone(),
        entries,
        ranking,
        runs,
    })
}

/// A planar base scenario checked (no variants, valid criteria), its probes off, with the
/// criterion's tolerance (`checked`: the flag's or the default).
fn planar_base(
    req: &CompareRequest,
    mut base: Scenario,
    checked: f64,
) -> Result<(Scenario, f64), CompareError> {
    crate::study::check_no_variants(&base, &req.scenario, "comparison")
        .map_err(|e| CompareError::Argument(e.0))?;
    base.criteria.check().map_err(|e| {
        CompareError::Argument(format!("{}: criteria: {}", req.scenario.display(), e.0))
    })?;
    let tolerance = margin::tolerance_for(req.criterion, req.tolerance, checked, &base.criteria);
    base.analysis.realized_impedance = false;
    base.analysis.null_space_audit = false;
    Ok((base, tolerance))
}

/// Every law must be able to start on the scenario before any margin runs: a law that cannot
/// (pd-gravity with no posture at x0, a gain of the wrong shape) is refused up front, naming
/// it, instead of after the other laws' searches (issue 21: 5 s of work, then nothing). Each
/// law runs for the delay plus two control ticks, the shortest run the scenario allows.
fn check_laws_start(
    req: &CompareRequest,
    base: &StudyBase,
    timing: &super::base::Timing,
    cache: &PlantCache,
) -> Result<(), CompareError> {
    for kind in &req.controllers {
        let mut law = base.clone();
        law.set_kind(kind);
        law.set_duration(timing.control_dt * (base.delay_ticks() as f64 + 2.0));
        let row = law.run_case(&req.scenario, 0, &[], cache, DEFAULT_JOINT_SPEED);
        if row.status == "error" {
            return Err(CompareError::Argument(format!(
                "{}: {}",
                kind,
                row.reason.unwrap_or_default()
            )));
        }
    }
    Ok(())
}

fn run_verdict(
    base: &StudyBase,
    req: &CompareRequest,
    cache: &PlantCache,
    criterion: Criterion,
    tolerance: f64,
    progress: &dyn CompareProgress,
) -> Result<Verdict, CompareError> {
    let row = base.run_case(&req.scenario, 0, &[], cache, DEFAULT_JOINT_SPEED);
    progress.run_done();
    margin::verdict(criterion, tolerance, &row).map_err(|m| CompareError::Margin {
        controller: base.kind().to_owned(),
        error: MarginError::NotMeasurable(m.0),
    })
}

#[allow(clippy::too_many_arguments)]
fn one_law(
    req: &CompareRequest,
    base: &StudyBase,
    kind: &str,
    tolerance: f64,
    cases: &[Vec<(String, f64)>],
    pool: &rayon::ThreadPool,
    cache: &PlantCache,
    progress: &dyn CompareProgress,
) -> Result<Entry, CompareError> {
    let name = kind.to_owned();
    let mut law = base.clone();
    law.set_kind(&name);
    let applies = criterion_applies(kind, req.criterion);
    let Nominal {
        verdict: nominal,
        rule: duration_rule,
        mut runs,
        mut notes,
    } = choose_duration(req, &mut law, applies, tolerance, cache, progress)?;
    let found = law_margins(req, &law, applies, tolerance, progress)?;
    runs += found.runs;
    notes.extend(found.notes);
    let (margins, stable_margins) = (found.margins, found.stable_margins);
    progress.stage(&name, &format!("Monte-Carlo, {} cases", cases.len()));
    let mc = draws::run(&law, req, applies, tolerance, cases, pool, cache, progress);
    runs += mc.runs;
    let (success, stable, mc_errors, first_mc_failure) =
        (mc.success, mc.stable, mc.errors, mc.first_failure);
    let fails_first = first_failure(&margins, applies, &nominal, req.criterion, tolerance);
    let unstable_first = if req.criterion == Criterion::Stable {
        fails_first.clone()
    } else {
        first_failure(
            &stable_margins,
            true,
            &Verdict {
                holds: true,
                value: None,
                why: String::new(),
            },
            Criterion::Stable,
            tolerance,
        )
    };
    Ok(Entry {
        controller: name,
        rank: 0,
        duration: law.duration(),
        duration_rule,
        criterion_applies: applies,
        nominal,
        success,
        stable,
        mc_errors,
        first_mc_failure,
        margins,
        stable_margins,
        fails_first,
        unstable_first,
        runs,
        notes,
    })
}

/// A law's nominal run at the duration chosen for it, and how it was chosen.
struct Nominal {
    verdict: Verdict,
    /// How the duration was chosen (the report's `duration_rule`).
    rule: String,
    runs: usize,
    notes: Vec<String>,
}

/// The duration (module docs): `--duration`, or for a steady-state criterion that applies the
/// scenario's doubled until the nominal error is at most a tenth of the tolerance (at most
/// [`MAX_DOUBLINGS`] times), else the scenario's; `law.duration` is set to it.
fn choose_duration(
    req: &CompareRequest,
    law: &mut StudyBase,
    applies: bool,
    tolerance: f64,
    cache: &PlantCache,
    progress: &dyn CompareProgress,
) -> Result<Nominal, CompareError> {
    let name = law.kind().to_owned();
    let mut runs = 0;
    let mut notes = Vec::new();
    progress.stage(&name, "choosing the duration");
    let mut trail = Vec::new();
    if let Some(d) = req.duration {
        law.set_duration(d);
    }
    let mut nominal = run_verdict(law, req, cache, req.criterion, tolerance, progress)?;
    runs += 1;
    let rule = if let Some(d) = req.duration {
        format!("--duration {d} s")
    } else if req.criterion == Criterion::SteadyState && applies {
        let settled = |v: &Verdict| v.holds && v.value.is_some_and(|e| e <= tolerance / 10.0);
        let mut doublings = 0;
        trail.push(format!("{} s: {}", law.duration(), nominal.why));
        while !settled(&nominal) && doublings < MAX_DOUBLINGS {
            law.set_duration(law.duration() * 2.0);
            doublings += 1;
            nominal = run_verdict(law, req, cache, req.criterion, tolerance, progress)?;
            runs += 1;
            trail.push(format!("{} s: {}", law.duration(), nominal.why));
        }
        if !settled(&nominal) {
            notes.push(format!(
                "the nominal steady-state error is still above a tenth of the tolerance after {MAX_DOUBLINGS} doublings of the duration ({}): its margins may hold an unsettled transient",
                nominal.why
            ));
        }
        if doublings == 0 {
            format!(
                "the scenario's duration: the nominal steady-state error is already ≤ tolerance/10 ({})",
                trail.join("; ")
            )
        } else {
            format!(
                "the scenario's duration doubled {doublings}× until the nominal steady-state error ≤ tolerance/10 ({})",
                trail.join("; ")
            )
        }
    } else {
        format!("the scenario's {} s", law.duration())
    };
    if !applies {
        notes.push(format!(
            "{name} is a joint-space PD with gravity compensation: it does not implement the target impedance Gd, Cd, Md, so '{}' is not applicable (for reference its nominal {}); it is compared on stability only and ranks after the laws the criterion applies to",
            req.criterion.name(),
            nominal.why
        ));
    }
    Ok(Nominal {
        verdict: nominal,
        rule,
        runs,
        notes,
    })
}

/// A law's margins on the criterion (when it applies) and on stability, with the runs and notes
/// of their searches.
struct LawMargins {
    margins: Vec<ParamMargin>,
    stable_margins: Vec<ParamMargin>,
    runs: usize,
    notes: Vec<String>,
}

/// Searches every parameter's margin for the law of `law` at its chosen duration: on the
/// criterion when it applies, and on stability (a law the criterion does not apply to gets
/// its stability margins' rows marked not applicable in the criterion's place).
fn law_margins(
    req: &CompareRequest,
    law: &StudyBase,
    applies: bool,
    tolerance: f64,
    progress: &dyn CompareProgress,
) -> Result<LawMargins, CompareError> {
    let name = law.kind().to_owned();
    let forward = Forward(progress);
    let search = |criterion: Criterion| -> Result<margin::MarginReport, CompareError> {
        let mreq = MarginRequest {
            scenario: req.scenario.clone(),
            params: req.params.iter().map(|p| (p.clone(), None)).collect(),
            criterion,
            tolerance: (criterion != Criterion::Stable).then_some(tolerance),
            precision: req.precision,
            controller: Some(name.clone()),
            duration: Some(law.duration()),
            threads: req.threads,
        };
        margin::find_margins(&mreq, &forward).map_err(|error| CompareError::Margin {
            controller: name.clone(),
            error,
        })
    };
    let mut out = LawMargins {
        margins: Vec::new(),
        stable_margins: Vec::new(),
        runs: 0,
        notes: Vec::new(),
    };
    if applies {
        progress.stage(&name, &format!("margins on {}", req.criterion.name()));
        let r = search(req.criterion)?;
        out.runs += r.runs;
        out.notes.extend(r.notes.iter().cloned());
        out.margins = to_margins(&r);
    }
    if req.criterion != Criterion::Stable {
        progress.stage(&name, "margins on stable");
        let r = search(Criterion::Stable)?;
        out.runs += r.runs;
        out.stable_margins = to_margins(&r);
        if !applies {
            out.margins = out
                .stable_margins
                .iter()
                .map(|m| ParamMargin {
                    status: "not-applicable",
                    why: Some(format!(
                        "{name} does not implement the target impedance the criterion measures against"
                    )),
                    down: None,
                    up: None,
                    ..m.clone()
                })
                .collect();
        }
    }
    Ok(out)
}

/// The leaderboard's rows of one margin search.
fn to_margins(r: &margin::MarginReport) -> Vec<ParamMargin> {
    r.margins
        .iter()
        .map(|m| {
            let side = |dir: &str| m.sides.iter().find(|s| s.direction == dir).cloned();
            ParamMargin {
                param: m.param.clone(),
                unit: m.unit,
                nominal: m.nominal,
                range: m.range,
                reference: reference_of(&m.param).unwrap_or(1.0),
                status: if r.nominal.holds {
                    "measured"
                } else {
                    "fails-at-nominal"
                },
                why: (!r.nominal.holds).then(|| r.nominal.why.clone()),
                down: side("down"),
                up: side("up"),
            }
        })
        .collect()
}

fn draw_text(c: &[(String, f64)]) -> String {
    c.iter()
        .map(|(n, v)| format!("{n} = {}", report::num(*v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// "where it fails first": the boundary nearest the nominal value in reference mismatches.
fn first_failure(
    margins: &[ParamMargin],
    applies: bool,
    nominal: &Verdict,
    criterion: Criterion,
    tolerance: f64,
) -> String {
    let what = criterion_text(
        criterion,
        (criterion != Criterion::Stable).then_some(tolerance),
    );
    if !applies {
        return format!("{what}: not applicable");
    }
    if margins.iter().any(|m| m.status == "fails-at-nominal") {
        return format!("{what}: fails at nominal ({})", nominal.why);
    }
    let nearest = margins
        .iter()
        .filter_map(|m| m.nearest().map(|(r, s)| (r, s, m)))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    match nearest {
        None => format!("{what}: holds to every range end searched"),
        Some((ratio, side, m)) => {
            let SideOutcome::Boundary {
                estimate,
                fails_because,
                ..
            } = &side.outcome
            else {
                return String::new();
            };
            let u = if m.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", m.unit)
            };
            format!(
                "{what}: {} {} at {}{u} ({:.3} × its reference mismatch {} from nominal {}): {}",
                m.param,
                side.direction,
                report::num(*estimate),
                ratio,
                report::num(m.reference),
                report::num(m.nominal),
                fails_because
            )
        }
    }
}

/// Ranks the entries in place (the rule is the first line returned) and returns the
/// ranking's explanation.
fn rank(entries: &mut [Entry]) -> Vec<String> {
    let key = |e: &Entry| {
        let nearest = e
            .margins
            .iter()
            .filter_map(|m| m.nearest().map(|n| n.0))
            .fold(f64::INFINITY, f64::min);
        (
            e.criterion_applies,
            e.success.map_or(-1.0, |f| f.value),
            e.stable.map_or(-1.0, |f| f.value),
            nearest,
        )
    };
    entries.sort_by(|a, b| {
        let (ka, kb) = (key(a), key(b));
        kb.0.cmp(&ka.0)
            .then(kb.1.total_cmp(&ka.1))
            .then(kb.2.total_cmp(&ka.2))
            .then(kb.3.total_cmp(&ka.3))
    });
    for (i, e) in entries.iter_mut().enumerate() {
        e.rank = i + 1;
    }
    let mut v = vec![
        "Rank by: (1) whether the criterion applies to the law; (2) the Monte-Carlo success fraction; (3) the Monte-Carlo stable fraction; (4) the distance from nominal to the nearest criterion boundary in reference mismatches (larger first).".to_string(),
    ];
    for w in entries.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let (ka, kb) = (key(a), key(b));
        let by = if ka.0 != kb.0 {
            "the criterion does not apply to the second".to_string()
        } else if ka.1 != kb.1 {
            match (a.success, b.success) {
                (Some(fa), Some(fb)) if fa.low <= fb.high => format!(
                    "success {:.3} vs {:.3}, but their 95 % intervals overlap ([{:.3}, {:.3}] and [{:.3}, {:.3}]): more --samples would be needed to separate them",
                    fa.value, fb.value, fa.low, fa.high, fb.low, fb.high
                ),
                _ => "the success fraction, with disjoint 95 % intervals".to_string(),
            }
        } else if ka.2 != kb.2 {
            "the stable fraction (equal success)".to_string()
        } else if ka.3 != kb.3 {
            format!(
                "equal fractions; the nearest boundary, {} vs {} reference mismatches",
                report::num(ka.3),
                report::num(kb.3)
            )
        } else {
            "a tie (kept in the order given)".to_string()
        };
        v.push(format!("{} before {}: {by}.", a.controller, b.controller));
    }
    v
}

/// The unit of a parameter.
pub fn unit(name: &str) -> &'static str {
    crate::study::parameters::find(name).map_or("", |p| p.unit())
}
