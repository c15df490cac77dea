//! `cosim margin`: how far one parameter can move from its nominal value before a criterion
//! stops holding. For each parameter the search checks the nominal scenario, then walks outward
//! from the nominal value toward each end of the range in doubling steps (the first step is
//! 1/1024 of the distance to the end, the last lands on the end) until the criterion fails,
//! and bisects between the last value that holds and the first that fails. Whole-number
//! parameters (`delay`) and `control_period` (whole multiples of the physics step, by default
//! from one step to 0.1 s) are searched on their lattice; their bracket ends one step wide.
//!
//! Criteria: `steady-state` |x(end) − x0 − Gd⁻¹ f| ≤ T; `transient` max |x − x_imp| ≤ T over
//! the run; `stable` the run does not stop early (divergence, singularity, engine warning).
//! A diverged run, or one whose joints pass the sweep's joint-speed bound
//! ([`super::sweep::criteria::DEFAULT_JOINT_SPEED`]), fails every criterion. Each run is one sweep case ([`super::sweep::apply`]
//! then the sweep's case runner) without the analysis probes. A spatial scenario (a top-level
//! `task`) is searched the same way, its cases run by the spatial case runner
//! ([`super::sweep::spatial_case`]) with the parameters that apply to spatial arms.
//!
//! The bisection finds *a* boundary inside the bracket: if the criterion changes more than
//! once between two samples of the outward walk, the boundary found may not be the nearest.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use super::base::{StudyBase, Timing};
use super::sweep::criteria::DEFAULT_JOINT_SPEED;
use super::sweep::journal::CaseRow;
use super::sweep::{Domain, PARAMETERS};
use crate::scenario::{PlantCache, Scenario, ScenarioError};

/// Why a margin search cannot run or finish.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MarginError {
    /// An argument is wrong; the message names the flag and value.
    #[error("{0}")]
    Argument(String),
    /// The base scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A run could not be made at all (not a divergence: the scenario is invalid there).
    #[error("{param} = {value}: the run could not be made: {reason}")]
    Case {
        /// The parameter.
        param: String,
        /// Its value.
        value: f64,
        /// Why.
        reason: String,
    },
    /// The criterion cannot be measured on this scenario.
    #[error("{0}")]
    NotMeasurable(String),
}

/// What must hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Criterion {
    /// |steady-state error| ≤ T.
    SteadyState,
    /// max |x − x_imp| ≤ T.
    Transient,
    /// No divergence.
    Stable,
}

impl Criterion {
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Criterion::SteadyState => "steady-state",
            Criterion::Transient => "transient",
            Criterion::Stable => "stable",
        }
    }
}

pub use crate::study::parameters::DefaultRange;

/// The default search range of each parameter (see [`DefaultRange`]).
pub fn default_range(name: &str) -> Option<DefaultRange> {
    crate::study::parameters::find(name)?.range()
}

/// What to search.
#[derive(Debug, Clone)]
pub struct MarginRequest {
    /// Base scenario.
    pub scenario: PathBuf,
    /// Parameters, each with its range (`None`: [`default_range`]).
    pub params: Vec<(String, Option<(f64, f64)>)>,
    /// What must hold.
    pub criterion: Criterion,
    /// The bound of `steady-state` and `transient` (m); must be `None` for `stable`.
    pub tolerance: Option<f64>,
    /// Relative width of the final bracket, (fails_at − holds_at) / |boundary|.
    pub precision: f64,
    /// The control law, replacing the scenario's.
    pub controller: Option<String>,
    /// The simulated time of every run, replacing the scenario's (s).
    pub duration: Option<f64>,
    /// Worker threads (default: all cores); the searches of each parameter and side run in
    /// parallel, each one sequentially.
    pub threads: Option<usize>,
}

/// The default `--tolerance` (m), as `cosim sweep`'s.
pub const DEFAULT_TOLERANCE: f64 = 1e-3;
/// The default `--precision`.
pub const DEFAULT_PRECISION: f64 = 1e-3;
/// The finest `--precision` accepted: well above f64's 2.2e-16 relative spacing, so any
/// boundary away from 0 can be bracketed that closely by bisection.
pub const MIN_PRECISION: f64 = 1e-12;
/// Bisections allowed per side: from a bracket as wide as 1e15 around a boundary of 1e-3 down
/// to [`MIN_PRECISION`] takes log2(1e15 / 1e-15) ≈ 100; beyond that the boundary is at (or
/// indistinguishable from) 0, where no relative precision can be reached, and the search says so.
const MAX_BISECTIONS: usize = 200;
/// The outward walk's first step is the distance to the range end over this.
const FIRST_STEP_DIVISOR: f64 = 1024.0;

/// One run's verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// Whether the criterion holds.
    pub holds: bool,
    /// The measured quantity (m), for `steady-state` and `transient` when the run completed.
    pub value: Option<f64>,
    /// In words: the value against the tolerance, or why the run stopped.
    pub why: String,
}

/// How one side of the search ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum SideOutcome {
    /// The criterion holds at `holds_at` and fails at `fails_at`; the boundary is between.
    Boundary {
        /// The last value tried where it holds.
        holds_at: f64,
        /// The first value tried where it fails.
        fails_at: f64,
        /// The margin: the bracket's midpoint (a whole-number parameter: `holds_at`).
        estimate: f64,
        /// What happened at `fails_at`.
        fails_because: String,
    },
    /// The criterion held everywhere tried, up to and including the range end.
    HoldsToRangeEnd {
        /// The range end reached (not a boundary).
        reached: f64,
    },
}

/// One direction from the nominal value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Side {
    /// `up` (toward the range's upper end) or `down`.
    pub direction: &'static str,
    /// The range end of this side.
    pub end: f64,
    /// How it ended.
    pub outcome: SideOutcome,
    /// Runs made on this side.
    pub runs: usize,
}

/// The margin of one parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Margin {
    /// Parameter name.
    pub param: String,
    /// Its unit.
    pub unit: &'static str,
    /// Its value in the scenario.
    pub nominal: f64,
    /// The search range.
    pub range: [f64; 2],
    /// One per direction the range extends from the nominal value (none when the criterion
    /// fails at the nominal value).
    pub sides: Vec<Side>,
}

/// Everything a margin search found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarginReport {
    /// Scenario file.
    pub scenario: String,
    /// The law that ran.
    pub controller: String,
    /// Criterion.
    pub criterion: Criterion,
    /// Its tolerance (m), if it has one.
    pub tolerance: Option<f64>,
    /// Relative precision of the brackets.
    pub precision: f64,
    /// Simulated time of each run (s).
    pub duration: f64,
    /// The criterion at the nominal scenario.
    pub nominal: Verdict,
    /// One per parameter.
    pub margins: Vec<Margin>,
    /// Runs made in all (the nominal one included).
    pub runs: usize,
    /// Warnings about what the numbers mean (e.g. a run that had not settled).
    pub notes: Vec<String>,
}

/// Told how a search advances (from worker threads).
pub trait MarginProgress: Sync {
    /// One run finished: `param` at `value`, and whether the criterion held.
    fn run_done(&self, _param: &str, _value: f64, _holds: bool) {}
}

/// No progress report.
#[derive(Debug, Clone, Copy, Default)]
pub struct Quiet;

impl MarginProgress for Quiet {}

/// The value of a parameter in a scenario.
///
/// # Errors
/// A parameter that has no single value there (a non-scalar gain) or cannot be searched.
pub fn nominal(s: &Scenario, name: &str) -> Result<f64, MarginError> {
    let p = searchable(name)?;
    p.nominal(s).map_err(|why| nominal_error(name, &why))
}

/// The value of `name` in a planar or spatial base scenario, as [`nominal`].
pub(crate) fn nominal_of(base: &StudyBase, name: &str) -> Result<f64, MarginError> {
    let p = searchable(name)?;
    if let StudyBase::Spatial(_) = base {
        p.applies_spatially()
            .map_err(|e| MarginError::Argument(format!("--param {name}: {e}")))?;
    }
    base.nominal(&p).map_err(|why| nominal_error(name, &why))
}

fn nominal_error(name: &str, why: &crate::invalid::Invalid) -> MarginError {
    MarginError::Argument(format!(
        "--param {name}: the scenario's {name}: {why} to search from"
    ))
}

/// The parameter `name` means, if a margin can be searched for it.
fn searchable(name: &str) -> Result<crate::study::parameters::Param, MarginError> {
    let searchable = || {
        let names: Vec<&str> = PARAMETERS
            .iter()
            .filter(|p| p.range.is_some() || p.name == "control_period")
            .map(|p| p.name)
            .collect();
        format!(
            "{}, controller.NAME for a law's numeric parameter",
            names.join(", ")
        )
    };
    let Some(p) = crate::study::parameters::find(name) else {
        return Err(MarginError::Argument(format!(
            "--param {name}: unknown parameter; a margin can be searched for: {}",
            searchable()
        )));
    };
    if p.range().is_none() && name != "control_period" {
        return Err(MarginError::Argument(format!(
            "--param {name}: not a continuous quantity with a nominal value; a margin can be searched for: {}",
            searchable()
        )));
    }
    Ok(p)
}

struct Search<'a> {
    base: &'a StudyBase,
    path: &'a Path,
    cache: &'a PlantCache,
    criterion: Criterion,
    tolerance: f64,
    precision: f64,
    progress: &'a dyn MarginProgress,
}

/// Whether `criterion` (with `tolerance`, m; ignored for `stable`) holds on one finished case:
/// a diverged case, or one past the joint-speed bound, fails every criterion.
///
/// # Errors
/// The case could not run, or the criterion cannot be measured on it (the message says why).
pub fn verdict(
    criterion: Criterion,
    tolerance: f64,
    row: &CaseRow,
) -> Result<Verdict, crate::invalid::Invalid> {
    match row.status.as_str() {
        "ok" => {}
        "diverged" => {
            return Ok(Verdict {
                holds: false,
                value: None,
                why: format!(
                    "diverged at t = {:.4} s: {}",
                    row.diverged_at.unwrap_or(f64::NAN),
                    row.cause.as_ref().map_or_else(
                        || row.reason.clone().unwrap_or_default(),
                        |c| format!("{}: {}", c.kind, c.detail)
                    )
                ),
            });
        }
        _ => {
            return Err(crate::invalid::Invalid(
                row.reason.clone().unwrap_or_default(),
            ));
        }
    }
    if let Some(v) = row.metrics.max_joint_speed
        && v > DEFAULT_JOINT_SPEED
    {
        return Ok(Verdict {
            holds: false,
            value: None,
            why: format!(
                "unstable: a joint reached {v:.3e} rad/s, above the bound {DEFAULT_JOINT_SPEED} rad/s"
            ),
        });
    }
    let (value, what) = match criterion {
        Criterion::Stable => {
            return Ok(Verdict {
                holds: true,
                value: None,
                why: "completed".to_string(),
            });
        }
        Criterion::SteadyState => (row.metrics.steady_state_error, "steady-state error"),
        Criterion::Transient => (row.metrics.max_e, "max |x − x_imp|"),
    };
    let v = value.ok_or_else(|| {
        crate::invalid::Invalid(format!(
            "no {what}: the criterion needs a tip force that settles to a constant"
        ))
    })?;
    let holds = v <= tolerance;
    Ok(Verdict {
        holds,
        value: Some(v),
        why: format!(
            "{what} {v:.4e} m {} {} m",
            if holds { "≤" } else { ">" },
            tolerance
        ),
    })
}

impl Search<'_> {
    fn verdict(&self, row: &CaseRow) -> Result<Verdict, crate::invalid::Invalid> {
        verdict(self.criterion, self.tolerance, row)
    }

    fn run(&self, param: &str, value: f64) -> Result<(Verdict, CaseRow), MarginError> {
        let row = self.base.run_case(
            self.path,
            0,
            &[(param.to_string(), value)],
            self.cache,
            DEFAULT_JOINT_SPEED,
        );
        let v = self.verdict(&row).map_err(|reason| MarginError::Case {
            param: param.to_string(),
            value,
            reason: reason.0,
        })?;
        self.progress.run_done(param, value, v.holds);
        Ok((v, row))
    }

    /// Walks from `v0` (where the criterion holds) toward `end`, then bisects. With a
    /// `quantum` (1 for a whole number, the physics step for `control_period`) every value
    /// tried is a whole multiple of it and the bracket ends one quantum wide.
    fn side(
        &self,
        param: &str,
        v0: f64,
        end: f64,
        quantum: Option<f64>,
    ) -> Result<Side, MarginError> {
        let mut runs = 0;
        let whole = quantum.is_some();
        let q = quantum.unwrap_or(1.0);
        let round = |v: f64| if whole { (v / q).round() * q } else { v };
        let mut holds_at = v0;
        let mut fail: Option<(f64, String)> = None;
        let mut k = 0.0_f64;
        loop {
            let frac = (2f64.powf(k) / FIRST_STEP_DIVISOR).min(1.0);
            let v = if frac >= 1.0 {
                end
            } else {
                round(v0 + (end - v0) * frac)
            };
            k += 1.0;
            if v == holds_at {
                continue;
            }
            let (verdict, _) = self.run(param, v)?;
            runs += 1;
            if verdict.holds {
                holds_at = v;
                if v == end {
                    break;
                }
            } else {
                fail = Some((v, verdict.why));
                break;
            }
        }
        let direction = if end > v0 { "up" } else { "down" };
        let Some((mut fails_at, mut because)) = fail else {
            return Ok(Side {
                direction,
                end,
                outcome: SideOutcome::HoldsToRangeEnd { reached: end },
                runs,
            });
        };
        // The bracket narrows to `precision` relative to the boundary itself, never to the
        // range (a range of 1e15 must still give 17.44 to 1e-3, issue 21); it stops early only
        // when the midpoint is no longer a new number (adjacent floats).
        let mut done = false;
        for _ in 0..MAX_BISECTIONS {
            let width = (fails_at - holds_at).abs();
            done = if whole {
                width <= q * (1.0 + 1e-9)
            } else {
                width <= self.precision * holds_at.abs().max(fails_at.abs())
            };
            if done {
                break;
            }
            let mid = if whole {
                (((holds_at / q).round() + (fails_at / q).round()) / 2.0).floor() * q
            } else {
                0.5 * (holds_at + fails_at)
            };
            if mid == holds_at || mid == fails_at {
                done = true;
                break;
            }
            let (verdict, _) = self.run(param, mid)?;
            runs += 1;
            if verdict.holds {
                holds_at = mid;
            } else {
                fails_at = mid;
                because = verdict.why;
            }
        }
        if !done {
            return Err(MarginError::NotMeasurable(format!(
                "{param}: the bracket [{holds_at:e}, {fails_at:e}] did not narrow to --precision {} of the boundary in {MAX_BISECTIONS} bisections: the boundary is at or near 0, where a relative precision cannot be reached; give a --range whose end is not 0, or search the parameter shifted",
                self.precision
            )));
        }
        Ok(Side {
            direction,
            end,
            outcome: SideOutcome::Boundary {
                holds_at,
                fails_at,
                estimate: if whole {
                    holds_at
                } else {
                    0.5 * (holds_at + fails_at)
                },
                fails_because: because,
            },
            runs,
        })
    }
}

fn check_request(req: &MarginRequest) -> Result<f64, MarginError> {
    let arg = |m: String| Err(MarginError::Argument(m));
    if req.params.is_empty() {
        return arg("give at least one --param NAME".to_string());
    }
    for (i, (n, _)) in req.params.iter().enumerate() {
        if req.params[..i].iter().any(|(m, _)| m == n) {
            return arg(format!("--param {n} is given twice"));
        }
    }
    check_search(
        req.criterion,
        req.tolerance,
        req.precision,
        req.duration,
        req.threads,
    )
    .map_err(|e| MarginError::Argument(e.0))
}

/// The arguments every margin search takes (`cosim margin`, `cosim compare`): the bracket's
/// relative precision, the run length, the worker threads and the criterion's tolerance.
/// Returns the tolerance in force before the scenario is read (`--tolerance` or the default;
/// infinite for `stable`, see [`tolerance_for`]).
///
/// # Errors
/// The first bad argument, naming the flag and its value.
pub(crate) fn check_search(
    criterion: Criterion,
    tolerance: Option<f64>,
    precision: f64,
    duration: Option<f64>,
    threads: Option<usize>,
) -> Result<f64, crate::invalid::Invalid> {
    let arg = |m: String| Err(crate::invalid::Invalid(m));
    if !(precision.is_finite() && precision > 0.0 && precision < 1.0) {
        return arg(format!(
            "--precision {precision}: expected a relative bracket width between 0 and 1 (e.g. 1e-3)"
        ));
    }
    if precision < MIN_PRECISION {
        return arg(format!(
            "--precision {precision:e}: a bisection in double precision cannot bracket a boundary that closely (floats are 2.2e-16 apart, relative); expected {MIN_PRECISION:e} to 1"
        ));
    }
    if let Some(d) = duration
        && !(d.is_finite() && d > 0.0)
    {
        return arg(format!("--duration {d}: expected a finite time > 0 s"));
    }
    crate::study::check_threads(threads)?;
    match (criterion, tolerance) {
        (Criterion::Stable, Some(t)) => arg(format!(
            "--tolerance {t}: the criterion 'stable' has no tolerance (it asks only that the run does not diverge)"
        )),
        (Criterion::Stable, None) => Ok(f64::INFINITY),
        (_, t) => {
            let t = t.unwrap_or(DEFAULT_TOLERANCE);
            if t.is_finite() && t > 0.0 {
                Ok(t)
            } else {
                arg(format!("--tolerance {t}: expected a finite error > 0 m"))
            }
        }
    }
}

/// The tolerance in force: `--tolerance` when given (already checked, `checked`), else the
/// scenario's own bound for the criterion (`criteria.steady_state` or `criteria.transient`,
/// checked when the scenario resolved), else the default.
pub(crate) fn tolerance_for(
    criterion: Criterion,
    given: Option<f64>,
    checked: f64,
    criteria: &crate::scenario::criteria::Criteria,
) -> f64 {
    let own = match criterion {
        Criterion::SteadyState => criteria.steady_state,
        Criterion::Transient => criteria.transient,
        Criterion::Stable => None,
    };
    match (given, own) {
        (None, Some(t)) => t,
        _ => checked,
    }
}

/// The range of a parameter: checked against its domain and the nominal value.
fn range_of(name: &str, v0: f64, given: Option<(f64, f64)>) -> Result<(f64, f64), MarginError> {
    let domain = Domain::of(name).unwrap_or(Domain::Real);
    let (lo, hi) = match (given, default_range(name)) {
        (Some(r), _) => r,
        (None, Some(DefaultRange::Absolute(lo, hi))) => (lo.min(v0), hi.max(v0)),
        (None, Some(DefaultRange::Factor(k))) => (v0 / k, v0 * k),
        (None, None) => (v0, v0),
    };
    let bad = |why: String| {
        Err(MarginError::Argument(format!(
            "--range {lo}:{hi} for --param {name}: {why}"
        )))
    };
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return bad("expected finite LO < HI".to_string());
    }
    for v in [lo, hi] {
        if !domain.contains(v) {
            return bad(format!(
                "{v} is outside {name}'s domain ({})",
                domain.describe()
            ));
        }
    }
    if !(lo <= v0 && v0 <= hi) {
        return bad(format!(
            "the nominal value {v0} is outside it (the search starts there)"
        ));
    }
    Ok((lo, hi))
}

/// The upper end of `control_period`'s default range (s).
pub const CONTROL_PERIOD_MAX: f64 = 0.1;

/// `control_period`: its nominal value (the resolved scenario's) and its range, whole
/// multiples of the physics step from one step to [`CONTROL_PERIOD_MAX`] unless given.
fn control_period_range(
    v0: f64,
    dt: f64,
    given: Option<(f64, f64)>,
) -> Result<(f64, (f64, f64)), MarginError> {
    let (lo, hi) = given.unwrap_or((dt, CONTROL_PERIOD_MAX.max(v0)));
    let multiple =
        |v: f64| v >= dt * (1.0 - 1e-9) && ((v / dt) - (v / dt).round()).abs() < 1e-9 * (v / dt);
    if !(lo.is_finite() && hi.is_finite() && lo < hi && multiple(lo) && multiple(hi)) {
        return Err(MarginError::Argument(format!(
            "--range {lo}:{hi} for --param control_period: expected LO < HI, both whole multiples of the physics step {dt} s"
        )));
    }
    if !(lo <= v0 && v0 <= hi) {
        return Err(MarginError::Argument(format!(
            "--range {lo}:{hi} for --param control_period: the nominal value {v0} s is outside it (the search starts there)"
        )));
    }
    Ok((v0, (lo, hi)))
}

/// At most this many doublings of the run length for a steady-state margin without
/// `--duration` (8× the scenario's).
pub const AUTO_DOUBLINGS: usize = 3;

/// Searches the margin of every parameter of `req`. For the steady-state criterion without
/// `req.duration`, the runs are lengthened first while the nominal run has not settled (see
/// [`AUTO_DOUBLINGS`]); the report's `duration` and `notes` say so.
///
/// # Errors
/// A bad argument or scenario (before anything runs), a run that cannot be made, or a
/// criterion that cannot be measured on this scenario.
pub fn find_margins(
    req: &MarginRequest,
    progress: &dyn MarginProgress,
) -> Result<MarginReport, MarginError> {
    let (mut base, tolerance) = margin_base(req)?;
    let timing = base.timing(&req.scenario)?;
    let physics_dt = timing.physics_dt;
    let plan = search_plan(req, &base, &timing)?;
    let cache = PlantCache::default();
    let Settled {
        row: nominal_row,
        extra_runs,
        mut notes,
    } = settle_nominal(req, &mut base, tolerance, &cache);
    let search = Search {
        base: &base,
        path: &req.scenario,
        cache: &cache,
        criterion: req.criterion,
        tolerance,
        precision: req.precision,
        progress,
    };
    let nominal = search
        .verdict(&nominal_row)
        .map_err(|e| MarginError::NotMeasurable(e.0))?;
    if req.criterion == Criterion::SteadyState
        && let Some(t) = nominal_row.metrics.settle_time
        && t > 0.5 * base.duration()
    {
        notes.push(format!(
            "the nominal run settles (2 % band) only at {t:.2} s of {} s: its final error may still hold a transient; lengthen --duration until the margin stops changing",
            base.duration()
        ));
    }
    let mut margins: Vec<Margin> = plan
        .iter()
        .map(|p| Margin {
            param: p.name.clone(),
            unit: p.unit,
            nominal: p.nominal,
            range: [p.lo, p.hi],
            sides: Vec::new(),
        })
        .collect();
    let mut runs = 1 + extra_runs;
    if nominal.holds {
        for (i, side) in search_sides(&search, &plan, physics_dt, req.threads)? {
            runs += side.runs;
            margins[i].sides.push(side);
        }
    }
    Ok(MarginReport {
        scenario: req.scenario.display().to_string(),
        controller: base.kind().to_owned(),
        criterion: req.criterion,
        tolerance: (req.criterion != Criterion::Stable).then_some(tolerance),
        precision: req.precision,
        duration: base.duration(),
        nominal,
        margins,
        runs,
        notes,
    })
}

/// The scenario every run of the search starts from (the request's controller and duration,
/// the analysis probes off: no criterion reads them), checked, with the criterion's tolerance.
fn margin_base(req: &MarginRequest) -> Result<(StudyBase, f64), MarginError> {
    let checked = check_request(req)?;
    let mut base = match StudyBase::from_file(&req.scenario)? {
        StudyBase::Planar(s) => {
            let (s, tolerance) = planar_margin_base(req, *s, checked)?;
            return Ok((StudyBase::Planar(Box::new(s)), tolerance));
        }
        spatial => spatial,
    };
    // A spatial scenario has no variants, criteria or probes: the tolerance is the flag's
    // or the default.
    if let Some(k) = &req.controller {
        base.set_kind(k);
    }
    for (name, _) in &req.params {
        super::sweep::params::check_law_reads("--param", name, &[base.kind().to_owned()])
            .map_err(|e| MarginError::Argument(e.0))?;
    }
    if let Some(d) = req.duration {
        base.set_duration(d);
    }
    Ok((base, checked))
}

/// [`margin_base`] for a planar scenario `base`, with the tolerance `tolerance` checked.
fn planar_margin_base(
    req: &MarginRequest,
    mut base: Scenario,
    tolerance: f64,
) -> Result<(Scenario, f64), MarginError> {
    crate::study::check_no_variants(&base, &req.scenario, "margin search")
        .map_err(|e| MarginError::Argument(e.0))?;
    base.criteria.check().map_err(|e| {
        MarginError::Argument(format!("{}: criteria: {}", req.scenario.display(), e.0))
    })?;
    let tolerance = tolerance_for(req.criterion, req.tolerance, tolerance, &base.criteria);
    if let Some(k) = &req.controller {
        base.controller.kind = k.clone();
    }
    for (name, _) in &req.params {
        super::sweep::params::check_law_reads(
            "--param",
            name,
            std::slice::from_ref(&base.controller.kind),
        )
        .map_err(|e| MarginError::Argument(e.0))?;
    }
    if let Some(d) = req.duration {
        base.duration = d;
    }
    base.analysis.realized_impedance = false;
    base.analysis.null_space_audit = false;
    Ok((base, tolerance))
}

/// One parameter's search: its name and unit, nominal value and range.
struct Planned {
    name: String,
    unit: &'static str,
    nominal: f64,
    lo: f64,
    hi: f64,
}

/// Each parameter's nominal value and range (given or default); a delay's range ends before
/// the run does.
fn search_plan(
    req: &MarginRequest,
    base: &StudyBase,
    resolved: &Timing,
) -> Result<Vec<Planned>, MarginError> {
    let mut plan = Vec::new();
    for (name, given) in &req.params {
        let (v0, (lo, hi)) = if name == "control_period" {
            control_period_range(resolved.control_dt, resolved.physics_dt, *given)?
        } else {
            let v0 = nominal_of(base, name)?;
            let (lo, hi) = range_of(name, v0, *given)?;
            // A delay must be shorter than the run (the scenario refuses longer ones): the
            // default range ends one tick before the run's end, a given one must.
            let last = resolved.ticks.saturating_sub(1) as f64;
            match (name.as_str(), given) {
                ("delay", None) if hi > last && last > lo => (v0, (lo, last)),
                ("delay", Some(_)) if hi > last => {
                    return Err(MarginError::Argument(format!(
                        "--range {lo}:{hi} for --param delay: {hi} ticks is not shorter than the run ({} control ticks); expected HI <= {last}",
                        resolved.ticks
                    )));
                }
                _ => (v0, (lo, hi)),
            }
        };
        let unit = crate::study::parameters::find(name).map_or("", |p| p.unit());
        plan.push(Planned {
            name: name.clone(),
            unit,
            nominal: v0,
            lo,
            hi,
        });
    }
    Ok(plan)
}

/// The nominal run, lengthened if need be, with the runs and notes that took.
struct Settled {
    row: CaseRow,
    extra_runs: usize,
    notes: Vec<String>,
}

/// Runs the nominal scenario. A steady-state margin needs a settled run: without --duration, a
/// law that is still moving at the end of the scenario (jt-impedance rings for ~12 s at the
/// paper's gains) gets its run length doubled (in `base`) until the nominal error is at most a
/// tenth of the tolerance, so the transient left changes a margin by little; the lengths
/// tried are noted.
fn settle_nominal(
    req: &MarginRequest,
    base: &mut StudyBase,
    tolerance: f64,
    cache: &PlantCache,
) -> Settled {
    let mut row = base.run_case(&req.scenario, 0, &[], cache, DEFAULT_JOINT_SPEED);
    let mut notes = Vec::new();
    let mut extra_runs = 0;
    if req.criterion == Criterion::SteadyState && req.duration.is_none() {
        let error = |row: &CaseRow| {
            (row.status == "ok")
                .then_some(row.metrics.steady_state_error)
                .flatten()
        };
        let mut trail = Vec::new();
        while let Some(e) = error(&row)
            && e > 0.1 * tolerance
            && extra_runs < AUTO_DOUBLINGS
        {
            trail.push(format!("{} s: {e:.3e} m", base.duration()));
            base.set_duration(base.duration() * 2.0);
            extra_runs += 1;
            row = base.run_case(&req.scenario, 0, &[], cache, DEFAULT_JOINT_SPEED);
        }
        if extra_runs > 0 {
            let last = error(&row).map_or("did not complete".to_string(), |e| format!("{e:.3e} m"));
            trail.push(format!("{} s: {last}", base.duration()));
            notes.push(format!(
                "runs lengthened to {} s (nominal steady-state error by run length: {}) so that it is at most a tenth of the tolerance, or {AUTO_DOUBLINGS} doublings; --duration sets the length",
                base.duration(),
                trail.join(", ")
            ));
        }
    }
    Settled {
        row,
        extra_runs,
        notes,
    }
}

/// Searches both sides of every parameter (toward each end of its range other than the
/// nominal value) on `threads` worker threads; each side with its parameter's index.
fn search_sides(
    search: &Search<'_>,
    plan: &[Planned],
    physics_dt: f64,
    threads: Option<usize>,
) -> Result<Vec<(usize, Side)>, MarginError> {
    let jobs: Vec<(usize, f64)> = plan
        .iter()
        .enumerate()
        .flat_map(|(i, p)| {
            [(i, p.hi), (i, p.lo)]
                .into_iter()
                .filter(move |(_, end)| *end != p.nominal)
        })
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| MarginError::Argument(format!("cannot start the worker threads: {e}")))?;
    let sides: Vec<Result<(usize, Side), MarginError>> = pool.install(|| {
        jobs.par_iter()
            .map(|(i, end)| {
                let p = &plan[*i];
                let quantum = if p.name == "control_period" {
                    Some(physics_dt)
                } else {
                    (Domain::of(&p.name) == Some(Domain::Whole)).then_some(1.0)
                };
                search
                    .side(&p.name, p.nominal, *end, quantum)
                    .map(|s| (*i, s))
            })
            .collect()
    });
    sides.into_iter().collect()
}
