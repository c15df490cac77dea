//! The CLI's studies from Python: `compare`, `margin`, `sweep`, `verify`, `inspect`, taking
//! the CLI's options as keyword arguments (the same spellings: `"payload=0:2:9"`,
//! `"mass_scale=lognormal:0:0.1"`) and returning their JSON documents. Each runs with the GIL
//! released; Python laws in them take it per call ([`crate::law`]). With `out`, a study writes
//! the files its command writes (checked, locked and claimed as the CLI does).

use std::path::{Path, PathBuf};

use cosim::study::compare::{self as cmp, CompareRequest};
use cosim::study::margin::{self as mrg, Criterion, MarginRequest};
use cosim::study::sweep::{self as swp, DistSpec, Sampling, SweepRequest, Vary};
use cosim::study::verify::{self as vrf, VerifyOptions};
use pyo3::prelude::*;

use crate::errors::{Kind, scenario_kind};
use crate::{Failure, json_to_py};

fn criterion(name: &str) -> Result<Criterion, Failure> {
    match name {
        "steady-state" => Ok(Criterion::SteadyState),
        "transient" => Ok(Criterion::Transient),
        "stable" => Ok(Criterion::Stable),
        c => Err(Failure::new(
            Kind::Study,
            format!("criterion '{c}': expected 'steady-state', 'transient' or 'stable'"),
        )),
    }
}

fn study(e: &(dyn std::error::Error + 'static)) -> Failure {
    Failure::of(Kind::Study, e)
}

fn to_json<T: serde::Serialize>(v: &T) -> Result<String, Failure> {
    serde_json::to_string(v).map_err(|e| Failure::new(Kind::Other, e.to_string()))
}

fn dists(list: &[String]) -> Result<Vec<DistSpec>, Failure> {
    list.iter()
        .map(|d| d.parse::<DistSpec>().map_err(|e| study(&e)))
        .collect()
}

/// Writes a study's report.html beside its report.md, as the CLI does.
fn study_page(
    dir: &Path,
    title: &str,
    command: &str,
    files: &mut Vec<PathBuf>,
) -> Result<(), Failure> {
    if files.iter().any(|f| f.ends_with("report.md")) {
        let page = cosim::io::study_report::write_study_report(dir, title, command, files)
            .map_err(|e| Failure::of(Kind::Output, &e))?;
        files.push(page);
    }
    Ok(())
}

fn output(e: &(dyn std::error::Error + 'static)) -> Failure {
    Failure::of(Kind::Output, e)
}

/// `cosim compare`: the leaderboard (JSON document as a dict) and the files written.
#[pyfunction]
#[pyo3(signature = (scenario, *, controllers=None, params=None, criterion="steady-state", tolerance=None, precision=cmp::DEFAULT_PRECISION, samples=cmp::DEFAULT_SAMPLES, seed=1, dist=Vec::new(), duration=None, threads=None, out=None, command=String::new()))]
#[allow(clippy::too_many_arguments)]
pub fn compare(
    py: Python<'_>,
    scenario: PathBuf,
    controllers: Option<Vec<String>>,
    params: Option<Vec<String>>,
    criterion: &str,
    tolerance: Option<f64>,
    precision: f64,
    samples: usize,
    seed: u64,
    dist: Vec<String>,
    duration: Option<f64>,
    threads: Option<usize>,
    out: Option<PathBuf>,
    command: String,
) -> PyResult<(Py<PyAny>, Vec<PathBuf>)> {
    let criterion = self::criterion(criterion)?;
    let (text, files) = py.detach(|| -> Result<(String, Vec<PathBuf>), Failure> {
        let lock = out
            .as_deref()
            .map(|o| cosim::io::output::prepare(o, "compare", &cmp::report::owns, &[&scenario]))
            .transpose()
            .map_err(|e| output(&e))?;
        let req = CompareRequest {
            scenario: scenario.clone(),
            controllers: controllers.unwrap_or_else(|| {
                cosim::control::laws::names()
                    .into_iter()
                    .map(str::to_owned)
                    .collect()
            }),
            params: params.unwrap_or_else(|| {
                cmp::DEFAULT_PARAMS
                    .iter()
                    .map(|s| (*s).to_owned())
                    .collect()
            }),
            criterion,
            tolerance,
            precision,
            samples,
            seed,
            dists: dists(&dist)?,
            duration,
            threads,
        };
        let l = cmp::compare(&req, &cmp::Quiet).map_err(|e| match &e {
            cmp::CompareError::Scenario(s) => Failure::of(scenario_kind(s), &e),
            _ => study(&e),
        })?;
        let mut files = Vec::new();
        if let (Some(o), Some(lock)) = (&out, &lock) {
            files = cmp::report::write(&l, o, lock).map_err(|e| output(&e))?;
            study_page(o, "controller leaderboard", &command, &mut files)?;
        }
        Ok((to_json(&l)?, files))
    })?;
    Ok((json_to_py(py, &text)?, files))
}

/// `cosim margin`: the margin report (JSON document as a dict) and the files written. `params`
/// is a list of names, or of (name, (lo, hi)) pairs for explicit ranges.
#[pyfunction]
#[pyo3(signature = (scenario, *, params, criterion="steady-state", tolerance=None, precision=mrg::DEFAULT_PRECISION, controller=None, duration=None, threads=None, out=None, command=String::new()))]
#[allow(clippy::too_many_arguments)]
pub fn margin(
    py: Python<'_>,
    scenario: PathBuf,
    params: Vec<(String, Option<(f64, f64)>)>,
    criterion: &str,
    tolerance: Option<f64>,
    precision: f64,
    controller: Option<String>,
    duration: Option<f64>,
    threads: Option<usize>,
    out: Option<PathBuf>,
    command: String,
) -> PyResult<(Py<PyAny>, Vec<PathBuf>)> {
    let criterion = self::criterion(criterion)?;
    let (text, files) = py.detach(|| -> Result<(String, Vec<PathBuf>), Failure> {
        let lock = out
            .as_deref()
            .map(|o| {
                cosim::io::output::prepare(
                    o,
                    "margin",
                    &cosim::study::margin_report::owns,
                    &[&scenario],
                )
            })
            .transpose()
            .map_err(|e| output(&e))?;
        let req = MarginRequest {
            scenario: scenario.clone(),
            params,
            criterion,
            tolerance,
            precision,
            controller,
            duration,
            threads,
        };
        let r = mrg::find_margins(&req, &mrg::Quiet).map_err(|e| match &e {
            mrg::MarginError::Scenario(s) => Failure::of(scenario_kind(s), &e),
            _ => study(&e),
        })?;
        let mut files = Vec::new();
        if let (Some(o), Some(lock)) = (&out, &lock) {
            files = cosim::study::margin_report::write(&r, o, lock).map_err(|e| output(&e))?;
            study_page(o, "margin search", &command, &mut files)?;
        }
        Ok((to_json(&r)?, files))
    })?;
    Ok((json_to_py(py, &text)?, files))
}

/// `cosim sweep` (a grid with `vary`, or Monte-Carlo with `samples` and `dist`) into `out`:
/// (rows as a list of dicts, the Monte-Carlo summary or None, the files written).
#[pyfunction]
#[pyo3(signature = (scenario, *, out, vary=Vec::new(), samples=None, seed=1, dist=Vec::new(), controller=None, tolerance=None, criteria=None, threads=None, resume=false, probes=None, command=String::new()))]
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    py: Python<'_>,
    scenario: PathBuf,
    out: PathBuf,
    vary: Vec<String>,
    samples: Option<usize>,
    seed: u64,
    dist: Vec<String>,
    controller: Option<String>,
    tolerance: Option<f64>,
    criteria: Option<PathBuf>,
    threads: Option<usize>,
    resume: bool,
    probes: Option<bool>,
    command: String,
) -> PyResult<(Py<PyAny>, Py<PyAny>, Vec<PathBuf>)> {
    let (rows, summary, files) =
        py.detach(|| -> Result<(String, String, Vec<PathBuf>), Failure> {
            let vary = vary
                .iter()
                .map(|v| v.parse::<Vary>().map_err(|e| study(&e)))
                .collect::<Result<Vec<_>, _>>()?;
            let dists = dists(&dist)?;
            if !vary.is_empty() && (!dists.is_empty() || samples.is_some()) {
                return Err(Failure::new(
                    Kind::Study,
                    "vary cannot be combined with samples/dist: a grid sweep varies, a Monte-Carlo sweep draws",
                ));
            }
            let sampling = match samples {
                Some(n) => Some(Sampling::new(n, seed, dists).map_err(|e| study(&e))?),
                None if !dists.is_empty() => {
                    return Err(Failure::new(
                        Kind::Study,
                        "dist needs samples=N (how many cases to draw)",
                    ));
                }
                None => None,
            };
            let criteria = criteria
                .as_deref()
                .map(swp::criteria::Criteria::from_file)
                .transpose()
                .map_err(|e| study(&e))?;
            let req = SweepRequest {
                scenario,
                vary,
                sampling,
                criteria,
                threads,
                shard: None,
                out: out.clone(),
                resume,
                tolerance,
                controller,
                probes,
            };
            let mut o = swp::run_sweep_with(&req, &swp::Quiet).map_err(|e| match &e {
                swp::SweepError::Scenario(s) => Failure::of(scenario_kind(s), &e),
                swp::SweepError::NotWritten(_) | swp::SweepError::Output(_) => output(&e),
                _ => study(&e),
            })?;
            let title = if req.sampling.is_some() {
                "Monte-Carlo sweep"
            } else {
                "sweep"
            };
            study_page(&out, title, &command, &mut o.files)?;
            Ok((to_json(&o.rows)?, to_json(&o.summary)?, o.files))
        })?;
    Ok((json_to_py(py, &rows)?, json_to_py(py, &summary)?, files))
}

/// `cosim verify`: the analytic model read from an MJCF chain against MuJoCo (the report as
/// a dict; its verdicts say whether everything agreed).
#[pyfunction]
#[pyo3(signature = (model="models/planar3.xml".into(), *, states=100, seed=1, tip_site="tip".to_owned(), controller_model=None))]
pub fn verify(
    py: Python<'_>,
    model: PathBuf,
    states: usize,
    seed: u64,
    tip_site: String,
    controller_model: Option<PathBuf>,
) -> PyResult<Py<PyAny>> {
    let text = py.detach(|| -> Result<String, Failure> {
        let controller_params = match controller_model {
            Some(p) => Some((
                p.display().to_string(),
                cosim::model::ChainParams::from_json_file(&p).map_err(|e| {
                    Failure::new(
                        Kind::Model,
                        format!("controller_model: {}", crate::errors::chain(&e)),
                    )
                })?,
            )),
            None => None,
        };
        let opts = VerifyOptions {
            states,
            seed,
            tip_site,
            controller_params,
            ..VerifyOptions::default()
        };
        let r = vrf::verify(&model, &opts).map_err(|e| Failure::of(Kind::Model, &e))?;
        to_json(&r)
    })?;
    json_to_py(py, &text)
}

/// `cosim inspect`: every verified quantity at one state, from MuJoCo and the analytic model.
#[pyfunction]
#[pyo3(signature = (model="models/planar3.xml".into(), *, q, qd, force=[10.0, -5.0], tip_site="tip".to_owned()))]
pub fn inspect(
    py: Python<'_>,
    model: PathBuf,
    q: Vec<f64>,
    qd: Vec<f64>,
    force: [f64; 2],
    tip_site: String,
) -> PyResult<Py<PyAny>> {
    let text = py.detach(|| -> Result<String, Failure> {
        let r = vrf::inspect(&model, &tip_site, &q, &qd, force)
            .map_err(|e| Failure::of(Kind::Model, &e))?;
        to_json(&r)
    })?;
    json_to_py(py, &text)
}

/// `cosim benchmark run`: the suite's rows (registered names, Python and Rust laws mixed; the
/// oracle as `"oracle"`) on every unit, or on those whose id contains one of `only`, into
/// `out`; the leaderboard's JSON document (none for a shard) and the files written.
#[pyfunction]
#[pyo3(signature = (suite, *, out, controllers=None, threads=None, shard=None, resume=false, only=Vec::new(), command=String::new()))]
#[allow(clippy::too_many_arguments)]
pub fn benchmark(
    py: Python<'_>,
    suite: PathBuf,
    out: PathBuf,
    controllers: Option<Vec<String>>,
    threads: Option<usize>,
    shard: Option<String>,
    resume: bool,
    only: Vec<String>,
    command: String,
) -> PyResult<(Option<Py<PyAny>>, Vec<PathBuf>)> {
    use cosim::study::benchmark::{BenchmarkError, RunRequest, run};
    let (text, files) = py.detach(|| -> Result<(Option<String>, Vec<PathBuf>), Failure> {
        let shard = shard
            .map(|s| s.parse::<swp::Shard>().map_err(|e| study(&e)))
            .transpose()?;
        let req = RunRequest {
            suite,
            controllers,
            out,
            threads,
            shard,
            resume,
            only,
        };
        let o = run::run(&req, &|_, _| {}, &command).map_err(|e| match &e {
            BenchmarkError::Scenario(s) => Failure::of(scenario_kind(s), &e),
            BenchmarkError::Output(_) | BenchmarkError::Io { .. } => output(&e),
            _ => study(&e),
        })?;
        let text = o.leaderboard.as_ref().map(to_json).transpose()?;
        Ok((text, o.files))
    })?;
    let doc = text.map(|t| json_to_py(py, &t)).transpose()?;
    Ok((doc, files))
}
