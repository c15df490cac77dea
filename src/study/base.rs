//! The scenario a study varies: a planar [`Scenario`] or a spatial [`SpatialScenario`] (a file
//! with a top-level `task`, docs/spatial.md), and what a margin search or a sweep asks of it:
//! its law and run length, a parameter's nominal value, the timing it resolves to, and one case
//! run into a [`CaseRow`] (the planar case runner, [`super::sweep::run_case`], unchanged; the
//! spatial one, [`super::sweep::spatial_case`]).

use std::path::Path;

use super::parameters::Param;
use super::sweep::journal::CaseRow;
use crate::invalid::Invalid;
use crate::scenario::spatial::{SpatialScenario, is_spatial_file};
use crate::scenario::{PlantCache, Scenario, ScenarioError};

/// A study's base scenario.
#[derive(Debug, Clone)]
pub(crate) enum StudyBase {
    /// A planar arm (m = 2).
    Planar(Box<Scenario>),
    /// A spatial arm (m = 3 or 6).
    Spatial(Box<SpatialScenario>),
}

/// The timing a base scenario resolves to.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Timing {
    /// Physics step (s).
    pub physics_dt: f64,
    /// Control period (s).
    pub control_dt: f64,
    /// Control ticks of the run.
    pub ticks: usize,
}

impl StudyBase {
    /// Reads `path` as a spatial scenario when it has a top-level `task`, else as a planar one.
    ///
    /// # Errors
    /// The file cannot be read or parsed (naming it and the field).
    pub(crate) fn from_file(path: &Path) -> Result<StudyBase, ScenarioError> {
        Ok(if is_spatial_file(path)? {
            StudyBase::Spatial(Box::new(SpatialScenario::from_file(path)?))
        } else {
            StudyBase::Planar(Box::new(Scenario::from_file(path)?))
        })
    }

    /// The law's registered name.
    pub(crate) fn kind(&self) -> &str {
        match self {
            StudyBase::Planar(s) => &s.controller.kind,
            StudyBase::Spatial(s) => &s.controller.kind,
        }
    }

    /// Replaces the law.
    pub(crate) fn set_kind(&mut self, kind: &str) {
        match self {
            StudyBase::Planar(s) => s.controller.kind = kind.to_owned(),
            StudyBase::Spatial(s) => s.controller.kind = kind.to_owned(),
        }
    }

    /// Simulated time of a run (s).
    pub(crate) fn duration(&self) -> f64 {
        match self {
            StudyBase::Planar(s) => s.duration,
            StudyBase::Spatial(s) => s.duration,
        }
    }

    /// Replaces the run length (s).
    pub(crate) fn set_duration(&mut self, d: f64) {
        match self {
            StudyBase::Planar(s) => s.duration = d,
            StudyBase::Spatial(s) => s.duration = d,
        }
    }

    /// Actuation delay (control ticks).
    pub(crate) fn delay_ticks(&self) -> usize {
        match self {
            StudyBase::Planar(s) => s.delay_ticks,
            StudyBase::Spatial(s) => s.delay_ticks,
        }
    }

    /// The value of `p` in the scenario.
    ///
    /// # Errors
    /// It has none there (or does not apply to spatial arms), and why.
    pub(crate) fn nominal(&self, p: &Param) -> Result<f64, Invalid> {
        match self {
            StudyBase::Planar(s) => p.nominal(s),
            StudyBase::Spatial(s) => p.nominal_spatial(s),
        }
    }

    /// The physics step, control period and ticks the scenario resolves to.
    ///
    /// # Errors
    /// The scenario does not resolve (naming the file and the field).
    pub(crate) fn timing(&self, path: &Path) -> Result<Timing, ScenarioError> {
        Ok(match self {
            StudyBase::Planar(s) => {
                let r = s.as_ref().clone().resolve(path, None)?;
                Timing {
                    physics_dt: r.physics_dt,
                    control_dt: r.control_dt(),
                    ticks: r.ticks,
                }
            }
            StudyBase::Spatial(s) => {
                let r = s.as_ref().clone().resolve(path, None)?;
                Timing {
                    physics_dt: r.physics_dt,
                    control_dt: r.control_dt(),
                    ticks: r.ticks,
                }
            }
        })
    }

    /// Runs case `case` with `params` applied (`cache`: the planar plant models shared by the
    /// study; a spatial case loads its own).
    pub(crate) fn run_case(
        &self,
        path: &Path,
        case: usize,
        params: &[(String, f64)],
        cache: &PlantCache,
        speed_bound: f64,
    ) -> CaseRow {
        match self {
            StudyBase::Planar(s) => {
                super::sweep::run_case(s, path, case, params, cache, speed_bound)
            }
            StudyBase::Spatial(s) => {
                super::sweep::spatial_case::run_spatial_case(s, path, case, params, speed_bound)
            }
        }
    }
}
