//! Running one unit: a suite's scenarios read once ([`Bases`]), a case's scenario built for a
//! row (its parameter or pulses, its seed, its law, the oracle's mirror), the run judged on the
//! category's criteria, and a margin bisected from nominal toward the levels.

use std::path::PathBuf;

use super::suite::{self, Case, PULSE_FORCE, Pulses, Suite};
use super::{BenchmarkError, MARGIN_PRECISION, MarginResult, Row, Unit, UnitRow};
use crate::forces::ForceProfile;
use crate::invalid::Invalid;
use crate::scenario::{ForceSpec, PlantCache, Scenario};
use crate::study::margin::{self, Criterion};
use crate::study::parameters::DefaultRange;
use crate::study::sweep::criteria::DEFAULT_JOINT_SPEED;
use crate::study::sweep::journal::CaseRow;
use crate::study::sweep::{Domain, run_prepared};

/// The scenarios of a suite, read once, with their paths.
pub struct Bases {
    scenarios: Vec<(Scenario, PathBuf)>,
    cache: PlantCache,
}

impl std::fmt::Debug for Bases {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bases")
            .field("scenarios", &self.scenarios.len())
            .finish_non_exhaustive()
    }
}

impl Bases {
    /// Reads every scenario of `suite` (the probes of the analysis turned off: no criterion
    /// reads them).
    ///
    /// # Errors
    /// A scenario that does not read or resolve.
    pub fn load(suite: &Suite) -> Result<Bases, BenchmarkError> {
        let mut scenarios = Vec::new();
        for s in &suite.file.scenarios {
            let path = suite.dir().join(&s.file);
            let mut sc = Scenario::from_file(&path)?;
            crate::study::check_no_variants(&sc, &path, "benchmark")
                .map_err(|e| BenchmarkError::Argument(e.0))?;
            sc.analysis.realized_impedance = false;
            sc.analysis.null_space_audit = false;
            sc.clone().resolve(&path, None)?;
            scenarios.push((sc, path));
        }
        Ok(Bases {
            scenarios,
            cache: PlantCache::default(),
        })
    }
}

/// The scenario of `case` for `row`: its parameter (or pulses) applied, its seed, its law, the
/// oracle's mirror.
fn case_scenario(
    suite: &Suite,
    bases: &Bases,
    case: &Case,
    value: Option<f64>,
    row: &Row,
) -> Scenario {
    let mut s = bases.scenarios[case.scenario].0.clone();
    s.controller.kind = row.law.clone();
    s.noise.seed = case.seed;
    if let (Some((name, level)), Some(ci)) = (&case.param, case.category) {
        let v = value.unwrap_or(*level);
        let cat = &suite.file.categories[ci];
        match (name.as_str(), cat.pulses) {
            (PULSE_FORCE, Some(p)) => add_pulses(
                &mut s,
                &p,
                &suite.file.scenarios[case.scenario].links,
                v,
                case.seed,
            ),
            _ => {
                if let Some(p) = crate::study::parameters::find(name) {
                    p.apply(&mut s, v);
                }
            }
        }
    }
    if row.oracle {
        mirror_plant(&mut s);
    }
    s
}

/// The oracle: the controller's model is given every plant perturbation it can represent (dry
/// friction it cannot: the analytic model has none).
fn mirror_plant(s: &mut Scenario) {
    let mut p = s.plant_perturbation.clone();
    p.friction = 0.0;
    s.controller_perturbation = p;
}

/// Adds `p.count` pulses of peak `force` (N; trapezoids of `p.width` s with edges of a quarter
/// of it) on links, at times and in directions drawn with `seed` (ChaCha8).
fn add_pulses(s: &mut Scenario, p: &Pulses, links: &[String], force: f64, seed: u64) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    // Stream 2: the measurement noise uses stream 0 and the motors' noise stream 1 of the
    // same seed.
    rng.set_stream(2);
    for _ in 0..p.count {
        let link = &links[rng.random_range(0..links.len())];
        let start = p.from + rng.random::<f64>() * (p.to - p.width - p.from);
        let angle = rng.random::<f64>() * std::f64::consts::TAU;
        s.forces.push(ForceSpec {
            at: link.clone(),
            profile: ForceProfile::OnOff {
                value: [force * angle.cos(), force * angle.sin()],
                times: vec![start, start + p.width],
                rise: 0.25 * p.width,
            },
        });
    }
}

/// Runs one case for one row and judges it on the category's criteria (the nominal case on
/// every criterion).
fn run_case_unit(
    suite: &Suite,
    bases: &Bases,
    case: &Case,
    value: Option<f64>,
    row: &Row,
) -> (UnitRow, CaseRow) {
    let s = case_scenario(suite, bases, case, value, row);
    let path = &bases.scenarios[case.scenario].1;
    let params: Vec<(String, f64)> = case
        .param
        .iter()
        .map(|(n, v)| (n.clone(), value.unwrap_or(*v)))
        .collect();
    let template = CaseRow {
        case: 0,
        params,
        status: "ok".into(),
        reason: None,
        diverged_at: None,
        metrics: Default::default(),
        cause: None,
    };
    let r = run_prepared(s, path, template, &bases.cache, DEFAULT_JOINT_SPEED);
    let criteria: &[Criterion] = match case.category {
        Some(ci) => &suite.criteria[ci],
        None => &[
            Criterion::Stable,
            Criterion::SteadyState,
            Criterion::Transient,
        ],
    };
    (judge(suite, case, row, criteria, &r), r)
}

fn judge(suite: &Suite, case: &Case, row: &Row, criteria: &[Criterion], r: &CaseRow) -> UnitRow {
    let mut u = UnitRow {
        unit: format!("case:{}", case.id),
        row: row.label.clone(),
        pass: None,
        status: Some(r.status.clone()),
        failed: Vec::new(),
        not_applicable: Vec::new(),
        steady_state_error: r.metrics.steady_state_error,
        max_e: r.metrics.max_e,
        diverged_at: r.diverged_at,
        why: None,
        margin: None,
    };
    let mut whys = Vec::new();
    for c in criteria {
        if !crate::study::compare::criterion_applies(&row.law, *c) {
            u.not_applicable.push(c.name().into());
            continue;
        }
        let tol = match c {
            Criterion::SteadyState => suite.file.criteria.steady_state,
            Criterion::Transient => suite.file.criteria.transient,
            Criterion::Stable => 0.0,
        };
        match margin::verdict(*c, tol, r) {
            Ok(v) if v.holds => {}
            Ok(v) => {
                u.failed.push(c.name().into());
                whys.push(v.why);
            }
            Err(e) => {
                u.why = Some(e.0);
                return u;
            }
        }
        // A diverged run fails every criterion for one reason: say it once.
        if r.status == "diverged" {
            break;
        }
    }
    u.pass = Some(u.failed.is_empty());
    if !whys.is_empty() {
        u.why = Some(whys.join("; "));
    }
    u
}

/// The end of a parameter's search range toward `toward` from `nominal`.
fn range_end(name: &str, nominal: f64, toward: f64) -> Option<f64> {
    let p = crate::study::parameters::find(name)?;
    let up = toward > nominal;
    Some(match p.range()? {
        DefaultRange::Absolute(lo, hi) => {
            if up {
                hi
            } else {
                lo
            }
        }
        DefaultRange::Factor(k) => {
            if up {
                nominal * k
            } else {
                nominal / k
            }
        }
    })
}

/// Bisects the boundary of the category's criteria from the nominal value toward the levels.
fn run_margin_unit(
    suite: &Suite,
    bases: &Bases,
    (scenario, category, param): (usize, usize, usize),
    row: &Row,
) -> UnitRow {
    let cat = &suite.file.categories[category];
    let lp = &cat.params[param];
    let id = format!(
        "{}/{}/{}",
        suite.file.scenarios[scenario].id, cat.id, lp.name
    );
    let base = &bases.scenarios[scenario].0;
    let mut out = UnitRow {
        unit: format!("margin:{id}"),
        row: row.label.clone(),
        pass: None,
        status: None,
        failed: Vec::new(),
        not_applicable: Vec::new(),
        steady_state_error: None,
        max_e: None,
        diverged_at: None,
        why: None,
        margin: None,
    };
    let Some(p) = crate::study::parameters::find(&lp.name) else {
        out.why = Some(format!("{}: not a study parameter", lp.name));
        return out;
    };
    let nominal = match p.nominal(base) {
        Ok(v) => v,
        Err(e) => {
            out.why = Some(format!("{}: {}", lp.name, e.0));
            return out;
        }
    };
    let far = lp.levels.iter().copied().fold(nominal, |a, v| {
        if (v - nominal).abs() > (a - nominal).abs() {
            v
        } else {
            a
        }
    });
    let Some(end) = range_end(&lp.name, nominal, far) else {
        out.why = Some(format!("{}: no search range", lp.name));
        return out;
    };
    let whole = p.domain() == Domain::Whole;
    let case = Case {
        id: format!("{id}/margin"),
        scenario,
        category: Some(category),
        param: Some((lp.name.clone(), nominal)),
        seed: suite::case_seed(
            &suite.file.name,
            suite.file.version,
            &format!("{id}/margin"),
        ),
    };
    let mut runs = 0;
    let mut holds = |v: f64| -> Result<bool, Invalid> {
        runs += 1;
        let (u, _) = run_case_unit(suite, bases, &case, Some(v), row);
        u.pass.ok_or_else(|| Invalid(u.why.unwrap_or_default()))
    };
    let (mut result, outcome) = bisect(&mut holds, nominal, end, whole);
    if let Err(e) = outcome {
        result.status = "error".into();
        out.why = Some(e.0);
    }
    result.runs = runs;
    out.margin = Some(result);
    out
}

/// The boundary of `holds` between `nominal` and `end`: the status, the last value that holds
/// and the first that fails, to [`MARGIN_PRECISION`] relative (to 1 for whole numbers); `Err`
/// when a run could not be made (the status is then left as far as it got).
fn bisect(
    holds: &mut dyn FnMut(f64) -> Result<bool, Invalid>,
    nominal: f64,
    end: f64,
    whole: bool,
) -> (MarginResult, Result<(), Invalid>) {
    let mut result = MarginResult {
        status: "measured".into(),
        nominal,
        end,
        holds: None,
        fails: None,
        runs: 0,
    };
    let outcome = (|| -> Result<(), Invalid> {
        if !holds(nominal)? {
            result.status = "fails-at-nominal".into();
            result.fails = Some(nominal);
            return Ok(());
        }
        if holds(end)? {
            result.status = "beyond-range".into();
            result.holds = Some(end);
            return Ok(());
        }
        let (mut a, mut b) = (nominal, end);
        // At most 200 halvings: a bracket of 1e-2 relative is reached in ~20 from any range.
        for _ in 0..200 {
            let done = if whole {
                (b - a).abs() <= 1.0
            } else {
                (b - a).abs() <= MARGIN_PRECISION * a.abs().max(b.abs())
            };
            if done {
                break;
            }
            let mut m = 0.5 * (a + b);
            if whole {
                m = m.round();
                if m == a || m == b {
                    break;
                }
            }
            if holds(m)? {
                a = m;
            } else {
                b = m;
            }
        }
        result.holds = Some(a);
        result.fails = Some(b);
        Ok(())
    })();
    (result, outcome)
}

/// Runs one unit for one row.
pub(super) fn run_unit(suite: &Suite, bases: &Bases, unit: &Unit, row: &Row) -> UnitRow {
    match unit {
        Unit::Case(c) => run_case_unit(suite, bases, c, None, row).0,
        Unit::Margin {
            scenario,
            category,
            param,
            ..
        } => run_margin_unit(suite, bases, (*scenario, *category, *param), row),
    }
}
