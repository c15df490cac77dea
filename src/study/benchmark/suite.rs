//! The suite file (`benchmarks/vN/suite.json`): what a benchmark version fixes, read and
//! checked, and its expansion into cases. A case is one scenario with one category's parameter
//! at one level (and, where the category draws, one draw); its id
//! `SCENARIO/CATEGORY/PARAM/LEVEL/DRAW` and its seed (from the suite's name, version and the
//! id alone, [`case_seed`]) never depend on the order cases run in, the thread count or the
//! shard.
//!
//! ```json
//! { "name": "cosim-robustness", "version": 1, "description": "…",
//!   "controllers": ["paper", "osc-impedance", "jt-impedance", "pd-gravity"],
//!   "criteria": { "steady_state": 1e-3, "transient": 5e-3 },
//!   "scenarios": [ { "id": "planar3", "file": "scenarios/planar3.json", "sha256": "…",
//!                    "links": ["link1", "link2", "link3"] } ],
//!   "files": [ { "path": "../../models/planar3.xml", "sha256": "…" } ],
//!   "categories": [
//!     { "id": "plant", "meaning": "…", "criteria": ["stable", "steady-state"],
//!       "params": [ { "name": "payload", "levels": [0.5, 1, 2, 4], "margin": true } ] },
//!     { "id": "disturbance", "meaning": "…", "criteria": ["stable", "steady-state"], "draws": 4,
//!       "pulses": { "count": 2, "width": 0.1, "from": 1.0, "to": 4.0 },
//!       "params": [ { "name": "pulse_force", "levels": [20, 40, 80] } ] } ] }
//! ```
//!
//! Paths are relative to the suite file. Every file a scenario reads (its model, a controller
//! model file) is listed under `files` with its SHA-256, so an edited model is refused: a
//! changed suite is a new version, never the same one with other numbers.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::BenchmarkError;
use crate::invalid::Invalid;
use crate::study::margin::Criterion;
use crate::study::sweep::Domain;

/// The name of the benchmark's own disturbance parameter (N): the peak of each seeded pulse.
pub const PULSE_FORCE: &str = "pulse_force";

/// A suite file, as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteFile {
    /// The suite's name (part of every seed).
    pub name: String,
    /// Its version (part of every seed; a changed suite is a new version).
    pub version: u32,
    /// What it measures.
    pub description: String,
    /// The shipped laws it ranks by default (the oracle row is added to them).
    pub controllers: Vec<String>,
    /// The thresholds.
    pub criteria: SuiteCriteria,
    /// The scenarios (arms).
    pub scenarios: Vec<SuiteScenario>,
    /// Every other file the scenarios read, with its hash.
    #[serde(default)]
    pub files: Vec<HashedFile>,
    /// The categories.
    pub categories: Vec<Category>,
}

/// The thresholds of the criteria.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteCriteria {
    /// |x(end) − x0 − Gd⁻¹ f| ≤ this (m).
    pub steady_state: f64,
    /// max |x − x_imp| ≤ this (m).
    pub transient: f64,
}

/// One scenario of the suite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteScenario {
    /// Its id in case ids.
    pub id: String,
    /// The scenario file, relative to the suite file.
    pub file: String,
    /// Its SHA-256.
    pub sha256: String,
    /// The bodies the disturbance pulses may push (at their centres of mass).
    #[serde(default)]
    pub links: Vec<String>,
}

/// A file with its hash.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HashedFile {
    /// Relative to the suite file.
    pub path: String,
    /// Its SHA-256.
    pub sha256: String,
}

/// One category: parameters varied one at a time, each over its levels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Category {
    /// Its id in case ids and tables.
    pub id: String,
    /// What it means physically.
    pub meaning: String,
    /// What a case must meet to count as a success (`stable`, `steady-state`, `transient`).
    pub criteria: Vec<String>,
    /// Cases per level, each with its own seed (noise, pulses); default 1.
    #[serde(default = "one")]
    pub draws: usize,
    /// The seeded pulses of a disturbance category (its parameter is [`PULSE_FORCE`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pulses: Option<Pulses>,
    /// The parameters, each varied alone from the scenario's nominal value.
    pub params: Vec<LevelParam>,
}

fn one() -> usize {
    1
}

/// A parameter and its levels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LevelParam {
    /// A study parameter (`cosim sweep --list`) or [`PULSE_FORCE`].
    pub name: String,
    /// Its levels.
    pub levels: Vec<f64>,
    /// Also search its continuous margin (from nominal toward the levels, to the end of its
    /// search range).
    #[serde(default)]
    pub margin: bool,
}

/// Seeded force pulses on random links: `count` pulses, each a trapezoid of `width` s (edges of a
/// quarter of it, the `on_off` force profile), starting
/// uniformly in [`from`, `to` − `width`] s, in a uniformly random direction of the plane, on a
/// link drawn uniformly from the scenario's `links`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pulses {
    /// Pulses per case.
    pub count: usize,
    /// Duration of each (s).
    pub width: f64,
    /// Earliest start (s).
    pub from: f64,
    /// Latest end (s).
    pub to: f64,
}

/// A suite read and checked: the file, where it is, and its hash.
#[derive(Debug, Clone)]
pub struct Suite {
    /// The file's contents.
    pub file: SuiteFile,
    /// The suite file's path.
    pub path: PathBuf,
    /// SHA-256 of the suite file.
    pub sha256: String,
    /// Each criterion of each category, parsed.
    pub criteria: Vec<Vec<Criterion>>,
}

/// One case.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// `SCENARIO/CATEGORY/PARAM/LEVEL/DRAW` (or `SCENARIO/nominal`).
    pub id: String,
    /// Index into the suite's scenarios.
    pub scenario: usize,
    /// Index into its categories (`None`: the nominal case).
    pub category: Option<usize>,
    /// The parameter and its value.
    pub param: Option<(String, f64)>,
    /// Its seed.
    pub seed: u64,
}

/// The seed of a case: the first 8 bytes of SHA-256("NAME vVERSION ID"), little-endian.
pub fn case_seed(name: &str, version: u32, id: &str) -> u64 {
    let h = Sha256::digest(format!("{name} v{version} {id}").as_bytes());
    let mut b = [0u8; 8];
    b.copy_from_slice(&h[..8]);
    u64::from_le_bytes(b)
}

/// SHA-256 of a file, in hex.
fn file_hash(path: &Path) -> Result<String, BenchmarkError> {
    let bytes = std::fs::read(path).map_err(|e| BenchmarkError::Suite {
        path: path.to_path_buf(),
        message: format!("cannot be read: {e}"),
    })?;
    Ok(format!("{:x}", Sha256::digest(&bytes)))
}

impl Suite {
    /// Reads `path` (a suite file, or a directory holding `suite.json`) and checks it: every
    /// field, every parameter name and level, and every listed file's hash.
    ///
    /// # Errors
    /// [`BenchmarkError::Suite`] naming the file and the field or file that is wrong.
    pub fn load(path: &Path) -> Result<Suite, BenchmarkError> {
        let path = if path.is_dir() {
            path.join("suite.json")
        } else {
            path.to_path_buf()
        };
        let err = |message: String| BenchmarkError::Suite {
            path: path.clone(),
            message,
        };
        let text = crate::io::input::read_text(&path).map_err(|e| err(e.to_string()))?;
        let de = &mut serde_json::Deserializer::from_str(&text);
        let file: SuiteFile = serde_path_to_error::deserialize(de)
            .map_err(|e| err(format!("{} at {}", e.inner(), e.path())))?;
        let sha256 = format!("{:x}", Sha256::digest(text.as_bytes()));
        let dir = path.parent().unwrap_or(Path::new("."));
        for (i, s) in file.scenarios.iter().enumerate() {
            check_hash(
                &dir.join(&s.file),
                &s.sha256,
                &format!("scenarios[{i}].sha256"),
            )
            .map_err(|e| err(e.0))?;
        }
        for (i, f) in file.files.iter().enumerate() {
            check_hash(&dir.join(&f.path), &f.sha256, &format!("files[{i}].sha256"))
                .map_err(|e| err(e.0))?;
        }
        let criteria = check_categories(&file).map_err(|e| err(e.0))?;
        let c = file.criteria;
        let tolerance = |v: f64| v > 0.0 && v.is_finite();
        if !(tolerance(c.steady_state) && tolerance(c.transient)) {
            return Err(err(
                "criteria: expected steady_state and transient as finite tolerances > 0 (m)".into(),
            ));
        }
        for (i, c) in file.controllers.iter().enumerate() {
            crate::control::laws::find(c).map_err(|e| err(format!("controllers[{i}]: {e}")))?;
        }
        Ok(Suite {
            file,
            path,
            sha256,
            criteria,
        })
    }

    /// The directory the suite's paths are relative to.
    pub fn dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("."))
    }

    /// Every case, in the suite's order: per scenario its nominal case, then each category,
    /// parameter, level and draw.
    pub fn cases(&self) -> Vec<Case> {
        let f = &self.file;
        let mut out = Vec::new();
        for (si, s) in f.scenarios.iter().enumerate() {
            let id = format!("{}/nominal", s.id);
            out.push(Case {
                seed: case_seed(&f.name, f.version, &id),
                id,
                scenario: si,
                category: None,
                param: None,
            });
            for (ci, c) in f.categories.iter().enumerate() {
                for p in &c.params {
                    for (li, v) in p.levels.iter().enumerate() {
                        for d in 0..c.draws {
                            let id = format!("{}/{}/{}/{li}/{d}", s.id, c.id, p.name);
                            out.push(Case {
                                seed: case_seed(&f.name, f.version, &id),
                                id,
                                scenario: si,
                                category: Some(ci),
                                param: Some((p.name.clone(), *v)),
                            });
                        }
                    }
                }
            }
        }
        out
    }
}

fn check_hash(path: &Path, want: &str, field: &str) -> Result<(), Invalid> {
    let got = file_hash(path).map_err(|e| Invalid(e.to_string()))?;
    if got != want {
        return Err(Invalid(format!(
            "{field}: {} has SHA-256 {got}, the suite records {want}: the file changed since \
             this suite version was fixed; a changed suite is a new version (copy the folder to \
             the next version and record the new hashes)",
            path.display()
        )));
    }
    Ok(())
}

fn check_categories(f: &SuiteFile) -> Result<Vec<Vec<Criterion>>, Invalid> {
    let mut all = Vec::new();
    let mut ids = std::collections::BTreeSet::new();
    for (ci, c) in f.categories.iter().enumerate() {
        let at = format!("categories[{ci}] ({})", c.id);
        if !ids.insert(c.id.as_str()) || c.id.contains('/') || c.id == "nominal" {
            return Err(Invalid(format!(
                "{at}: id must be unique, not \"nominal\" and without '/'"
            )));
        }
        let mut crit = Vec::new();
        for (i, name) in c.criteria.iter().enumerate() {
            crit.push(match name.as_str() {
                "stable" => Criterion::Stable,
                "steady-state" => Criterion::SteadyState,
                "transient" => Criterion::Transient,
                other => {
                    return Err(Invalid(format!(
                        "{at}.criteria[{i}]: '{other}'; expected stable, steady-state or transient"
                    )));
                }
            });
        }
        if crit.is_empty() {
            return Err(Invalid(format!(
                "{at}.criteria: expected at least one criterion"
            )));
        }
        if c.draws == 0 {
            return Err(Invalid(format!("{at}.draws: expected at least 1")));
        }
        if let Some(p) = &c.pulses {
            let ok = p.count > 0
                && p.width > 0.0
                && p.from >= 0.0
                && p.to - p.width >= p.from
                && p.to.is_finite();
            if !ok {
                return Err(Invalid(format!(
                    "{at}.pulses: expected count >= 1, width > 0 s and 0 <= from <= to - width"
                )));
            }
            if let Some(s) = f.scenarios.iter().find(|s| s.links.is_empty()) {
                return Err(Invalid(format!(
                    "{at}.pulses: scenario '{}' names no links to push",
                    s.id
                )));
            }
        }
        for (pi, p) in c.params.iter().enumerate() {
            let at = format!("{at}.params[{pi}] ({})", p.name);
            if p.name == PULSE_FORCE {
                if c.pulses.is_none() {
                    return Err(Invalid(format!(
                        "{at}: {PULSE_FORCE} needs the category's pulses"
                    )));
                }
                if p.margin {
                    return Err(Invalid(format!(
                        "{at}.margin: a seeded pulse has no margin search"
                    )));
                }
            } else {
                let sp = crate::study::parameters::find(&p.name).ok_or_else(|| {
                    Invalid(format!(
                        "{at}: not a study parameter (`cosim sweep --list` lists them)"
                    ))
                })?;
                if matches!(p.name.as_str(), "controller" | "seed") {
                    return Err(Invalid(format!(
                        "{at}: the benchmark sets the law and the seed of every case itself"
                    )));
                }
                let domain = sp.domain();
                for (li, v) in p.levels.iter().enumerate() {
                    // control_period is not drawn at random but takes levels on a grid.
                    let ok = match domain {
                        Domain::NotSampled(_) => v.is_finite() && *v > 0.0,
                        d => d.contains(*v),
                    };
                    if !ok {
                        return Err(Invalid(format!(
                            "{at}.levels[{li}]: {v}; expected {}",
                            domain.describe()
                        )));
                    }
                }
                if p.margin && (sp.range().is_none() || matches!(domain, Domain::NotSampled(_))) {
                    return Err(Invalid(format!(
                        "{at}.margin: {} has no search range; list its levels only",
                        p.name
                    )));
                }
            }
            if p.levels.is_empty() || p.levels.iter().any(|v| !v.is_finite()) {
                return Err(Invalid(format!("{at}.levels: expected finite numbers")));
            }
        }
        all.push(crit);
    }
    Ok(all)
}
