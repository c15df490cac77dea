//! The leaderboard's Monte-Carlo: the draws (the default envelope of each compared parameter,
//! or its `--dist`) and the cases of one law run in parallel, each judged on the criterion and
//! on stability.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::{CompareError, CompareProgress, CompareRequest, draw_text, reference_of};
use crate::scenario::PlantCache;
use crate::study::base::StudyBase;
use crate::study::margin::{self, Criterion};
use crate::study::sweep::criteria::DEFAULT_JOINT_SPEED;
use crate::study::sweep::montecarlo::Fraction;
use crate::study::sweep::{Dist, DistSpec, Domain, Sampling};

/// The Monte-Carlo draws: the given distributions, the default envelope for the others.
pub(super) fn sampling(req: &CompareRequest, base: &StudyBase) -> Result<Sampling, CompareError> {
    let mut dists = Vec::new();
    for p in &req.params {
        if let Some(d) = req.dists.iter().find(|d| &d.name == p) {
            dists.push(d.clone());
            continue;
        }
        if p == "control_period" {
            continue;
        }
        let v0 = margin::nominal_of(base, p).map_err(|e| CompareError::Argument(e.to_string()))?;
        let r = reference_of(p).unwrap_or(1.0);
        let dist = match Domain::of(p) {
            Some(Domain::Whole) => Dist::UniformInt {
                lo: (v0 - r).max(0.0).round() as i64,
                hi: (v0 + r).round() as i64,
            },
            Some(Domain::NonNegative) => Dist::Uniform {
                lo: (v0 - r).max(0.0),
                hi: v0 + r,
            },
            Some(Domain::Positive) => Dist::Uniform {
                lo: (v0 - r).max(v0 / 2.0),
                hi: v0 + r,
            },
            _ => Dist::Uniform {
                lo: v0 - r,
                hi: v0 + r,
            },
        };
        dists.push(DistSpec {
            name: p.clone(),
            dist,
        });
    }
    Sampling::new(req.samples, req.seed, dists).map_err(|e| CompareError::Argument(e.0))
}

/// One law's Monte-Carlo result.
pub(super) struct Outcome {
    pub(super) success: Option<Fraction>,
    pub(super) stable: Option<Fraction>,
    pub(super) errors: usize,
    pub(super) first_failure: Option<String>,
    pub(super) runs: usize,
}

/// One case: whether the criterion held (none: the case could not run or the criterion could
/// not be measured), whether it stayed stable, and why it failed.
struct Case {
    criterion: Option<bool>,
    stable: Option<bool>,
    why: String,
}

#[allow(clippy::too_many_arguments)]
pub(super) fn run(
    law: &StudyBase,
    req: &CompareRequest,
    applies: bool,
    tolerance: f64,
    cases: &[Vec<(String, f64)>],
    pool: &rayon::ThreadPool,
    cache: &PlantCache,
    progress: &dyn CompareProgress,
) -> Outcome {
    let done = AtomicUsize::new(0);
    let verdicts: Vec<Case> = pool.install(|| {
        cases
            .par_iter()
            .enumerate()
            .map(|(i, c)| {
                let row = law.run_case(&req.scenario, i, c, cache, DEFAULT_JOINT_SPEED);
                done.fetch_add(1, Ordering::Relaxed);
                progress.run_done();
                let crit = margin::verdict(req.criterion, tolerance, &row).ok();
                let stab = margin::verdict(Criterion::Stable, tolerance, &row).ok();
                let why = crit
                    .as_ref()
                    .filter(|v| !v.holds)
                    .or(stab.as_ref().filter(|v| !v.holds))
                    .map_or_else(|| row.reason.clone().unwrap_or_default(), |v| v.why.clone());
                Case {
                    criterion: crit.map(|v| v.holds),
                    stable: stab.map(|v| v.holds),
                    why,
                }
            })
            .collect()
    });
    let ran: Vec<&Case> = verdicts.iter().filter(|v| v.stable.is_some()).collect();
    let count = |f: fn(&Case) -> bool| ran.iter().filter(|v| f(v)).count();
    Outcome {
        success: applies
            .then(|| Fraction::new(count(|v| v.criterion == Some(true)), ran.len()))
            .flatten(),
        stable: Fraction::new(count(|v| v.stable == Some(true)), ran.len()),
        errors: verdicts.len() - ran.len(),
        first_failure: verdicts
            .iter()
            .enumerate()
            .find(|(_, v)| (applies && v.criterion == Some(false)) || v.stable == Some(false))
            .map(|(i, v)| format!("case {i} ({}): {}", draw_text(&cases[i]), v.why)),
        runs: done.into_inner(),
    }
}
