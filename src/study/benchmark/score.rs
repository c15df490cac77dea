//! The leaderboard of a benchmark: per row and category the success fraction over the
//! category's cases (every scenario, parameter, level and draw) with its 95 % Wilson interval,
//! the margins the category searches, and an overall score.
//!
//! **The overall score is the unweighted mean of the category fractions** (of the categories with
//! cases: an `--only` run leaves some empty; each category counts
//! the same whatever its number of cases, as the RealAIGym robustness leaderboard averages its
//! categories); the per-category fractions are printed beside it so nobody has to trust the
//! combination. Rows are ranked by it, laws that do not realise the target impedance (for which
//! the steady-state and transient criteria are not applicable, so they are judged on stability
//! alone) after every law that does, ties by label.

use std::collections::BTreeMap;

use serde::Serialize;

use super::suite::Suite;
use super::{MarginResult, ResultsMeta, Row, UnitRow};
use crate::study::sweep::montecarlo::Fraction;

/// The leaderboard.
#[derive(Debug, Clone, Serialize)]
pub struct Leaderboard {
    /// The results' description (suite, hashes, rows, provenance).
    pub meta: ResultsMeta,
    /// How the overall score is made.
    pub overall_rule: &'static str,
    /// The criteria's thresholds (m).
    pub steady_state_tolerance: f64,
    /// See `steady_state_tolerance`.
    pub transient_tolerance: f64,
    /// The categories, in the suite's order.
    pub categories: Vec<CategoryInfo>,
    /// The rows, ranked.
    pub entries: Vec<Entry>,
    /// Units that could not run (not counted), by row and unit.
    pub errors: Vec<String>,
}

/// A category as the table shows it.
#[derive(Debug, Clone, Serialize)]
pub struct CategoryInfo {
    /// Id.
    pub id: String,
    /// What it means.
    pub meaning: String,
    /// Its criteria.
    pub criteria: Vec<String>,
    /// Cases per row.
    pub cases: usize,
}

/// One row of the table.
#[derive(Debug, Clone, Serialize)]
pub struct Entry {
    /// Rank (1 = most robust).
    pub rank: usize,
    /// Label.
    pub row: String,
    /// The law it runs.
    pub law: String,
    /// Whether it is the oracle.
    pub oracle: bool,
    /// Whether the law realises the target impedance (else only stability is judged).
    pub realises_target: bool,
    /// The overall score (mean of the category fractions).
    pub overall: f64,
    /// Whether each scenario's nominal case passes every criterion.
    pub nominal: BTreeMap<String, Option<bool>>,
    /// Per category, in the suite's order.
    pub scores: Vec<CategoryScore>,
}

/// One row's result in one category.
#[derive(Debug, Clone, Serialize)]
pub struct CategoryScore {
    /// The category.
    pub category: String,
    /// Cases that met the criteria, of those that ran.
    pub success: Option<Fraction>,
    /// Cases that could not run.
    pub errors: usize,
    /// Per parameter: the largest level that passes on every scenario and draw, counted from
    /// nominal (`None`: the first level fails).
    pub levels_passed: BTreeMap<String, Option<f64>>,
    /// The margins searched, by `SCENARIO/PARAM`.
    pub margins: BTreeMap<String, MarginResult>,
}

/// Builds the leaderboard from every unit row of `meta.rows` (`results` may hold more).
pub fn leaderboard(suite: &Suite, meta: &ResultsMeta, results: &[UnitRow]) -> Leaderboard {
    let by_key: BTreeMap<(&str, &str), &UnitRow> = results
        .iter()
        .map(|r| ((r.unit.as_str(), r.row.as_str()), r))
        .collect();
    let cases = suite.cases();
    let mut errors = Vec::new();
    let mut entries: Vec<Entry> = meta
        .rows
        .iter()
        .map(|row| entry(suite, row, &cases, &by_key, &mut errors))
        .collect();
    entries.sort_by(|a, b| {
        b.realises_target
            .cmp(&a.realises_target)
            .then(b.overall.total_cmp(&a.overall))
            .then(a.row.cmp(&b.row))
    });
    for (i, e) in entries.iter_mut().enumerate() {
        e.rank = i + 1;
    }
    let categories = suite
        .file
        .categories
        .iter()
        .enumerate()
        .map(|(ci, c)| CategoryInfo {
            id: c.id.clone(),
            meaning: c.meaning.clone(),
            criteria: c.criteria.clone(),
            cases: cases.iter().filter(|k| k.category == Some(ci)).count(),
        })
        .collect();
    Leaderboard {
        meta: meta.clone(),
        overall_rule: "the unweighted mean of the category success fractions",
        steady_state_tolerance: suite.file.criteria.steady_state,
        transient_tolerance: suite.file.criteria.transient,
        categories,
        entries,
        errors,
    }
}

fn entry(
    suite: &Suite,
    row: &Row,
    cases: &[super::suite::Case],
    by_key: &BTreeMap<(&str, &str), &UnitRow>,
    errors: &mut Vec<String>,
) -> Entry {
    let get = |key: &str| by_key.get(&(key, row.label.as_str())).copied();
    let mut nominal = BTreeMap::new();
    for c in cases.iter().filter(|c| c.category.is_none()) {
        let sid = &suite.file.scenarios[c.scenario].id;
        nominal.insert(
            sid.clone(),
            get(&format!("case:{}", c.id)).and_then(|u| u.pass),
        );
    }
    let scores: Vec<CategoryScore> = (0..suite.file.categories.len())
        .map(|ci| category_score(suite, ci, cases, &get, &row.label, errors))
        .collect();
    // A category without cases (an `--only` run) is left out of the mean, not counted as 0.
    let fractions: Vec<f64> = scores
        .iter()
        .filter_map(|s| s.success.map(|f| f.value))
        .collect();
    let overall = if fractions.is_empty() {
        0.0
    } else {
        fractions.iter().sum::<f64>() / fractions.len() as f64
    };
    let realises_target = crate::control::laws::find(&row.law).is_ok_and(|l| l.realises_target);
    Entry {
        rank: 0,
        row: row.label.clone(),
        law: row.law.clone(),
        oracle: row.oracle,
        realises_target,
        overall,
        nominal,
        scores,
    }
}

/// One row's score in category `ci`: its success fraction, the last level passed per
/// parameter and its margins; cases that could not run are counted apart and listed in
/// `errors`.
fn category_score<'a>(
    suite: &Suite,
    ci: usize,
    cases: &[super::suite::Case],
    get: &dyn Fn(&str) -> Option<&'a UnitRow>,
    label: &str,
    errors: &mut Vec<String>,
) -> CategoryScore {
    let cat = &suite.file.categories[ci];
    let (mut k, mut n, mut errs) = (0, 0, 0);
    let mut levels_passed = BTreeMap::new();
    for p in &cat.params {
        // Levels sorted by their distance from the first level's side: the suite lists
        // them from mild to severe.
        let mut best: Option<f64> = None;
        let mut broken = false;
        for (li, v) in p.levels.iter().enumerate() {
            let mut all = true;
            for c in cases.iter().filter(|c| {
                c.category == Some(ci)
                    && c.param.as_ref().is_some_and(|(name, _)| name == &p.name)
                    && c.id.split('/').nth(3) == Some(li.to_string().as_str())
            }) {
                match get(&format!("case:{}", c.id)) {
                    Some(u) => match u.pass {
                        Some(pass) => {
                            n += 1;
                            k += usize::from(pass);
                            all &= pass;
                        }
                        None => {
                            errs += 1;
                            all = false;
                            errors.push(format!(
                                "{} {}: {}",
                                label,
                                c.id,
                                u.why.clone().unwrap_or_default()
                            ));
                        }
                    },
                    None => all = false,
                }
            }
            if all && !broken {
                best = Some(*v);
            } else {
                broken = true;
            }
        }
        levels_passed.insert(p.name.clone(), best);
    }
    let mut margins = BTreeMap::new();
    for s in &suite.file.scenarios {
        for p in cat.params.iter().filter(|p| p.margin) {
            let key = format!("margin:{}/{}/{}", s.id, cat.id, p.name);
            if let Some(m) = get(&key).and_then(|u| u.margin.clone()) {
                margins.insert(format!("{}/{}", s.id, p.name), m);
            }
        }
    }
    CategoryScore {
        category: cat.id.clone(),
        success: Fraction::new(k, n),
        errors: errs,
        levels_passed,
        margins,
    }
}
