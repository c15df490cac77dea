//! The library's typed errors as Python exceptions: one base `cosim.Error` and a subclass per
//! kind of input that was wrong, each carrying the message the CLI prints (`error: {e:#}`: the
//! error and its sources, joined by ": ", naming the file, the field and the value).

use std::error::Error as StdError;

use cosim::cosim::SetupError;
use cosim::runner::RunError;
use cosim::scenario::ScenarioError as LibScenarioError;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    _cosim,
    Error,
    PyException,
    "Any error of cosim (the CLI's exit code 2 or 3)."
);
create_exception!(
    _cosim,
    ScenarioError,
    Error,
    "A scenario file or an override is invalid (names the file and the field)."
);
create_exception!(
    _cosim,
    ModelError,
    Error,
    "A plant or controller model could not be loaded or built."
);
create_exception!(
    _cosim,
    ControllerError,
    Error,
    "A control law is unknown, refused its parameters or the arm, or could not be registered."
);
create_exception!(
    _cosim,
    OutputError,
    Error,
    "An output directory could not be used or written."
);
create_exception!(
    _cosim,
    StudyError,
    Error,
    "A study's arguments are invalid or one of its runs failed."
);

/// Registers the exception classes on the module.
pub fn add(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("ControllerError", py.get_type::<ControllerError>())?;
    m.add("OutputError", py.get_type::<OutputError>())?;
    m.add("StudyError", py.get_type::<StudyError>())?;
    Ok(())
}

/// Which exception class an error becomes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `cosim.Error` itself.
    Other,
    /// `cosim.ScenarioError`.
    Scenario,
    /// `cosim.ModelError`.
    Model,
    /// `cosim.ControllerError`.
    Controller,
    /// `cosim.OutputError`.
    Output,
    /// `cosim.StudyError`.
    Study,
}

/// An error on its way to Python, built where the GIL is released (so it holds no Python
/// object).
#[derive(Debug)]
pub struct Failure {
    /// The class.
    pub kind: Kind,
    /// The CLI's message.
    pub message: String,
}

impl Failure {
    /// A failure of `kind` with `message`.
    pub fn new(kind: Kind, message: impl Into<String>) -> Self {
        Failure {
            kind,
            message: message.into(),
        }
    }

    /// `error` with its sources, as the CLI prints it.
    pub fn of(kind: Kind, error: &(dyn StdError + 'static)) -> Self {
        Failure::new(kind, chain(error))
    }
}

impl From<Failure> for PyErr {
    fn from(f: Failure) -> PyErr {
        let m = f.message;
        match f.kind {
            Kind::Other => Error::new_err(m),
            Kind::Scenario => ScenarioError::new_err(m),
            Kind::Model => ModelError::new_err(m),
            Kind::Controller => ControllerError::new_err(m),
            Kind::Output => OutputError::new_err(m),
            Kind::Study => StudyError::new_err(m),
        }
    }
}

/// The message of `error` and its sources, joined by ": " where a source's message is not
/// already part of its parent's (anyhow's `{:#}`, which the CLI prints).
pub fn chain(error: &(dyn StdError + 'static)) -> String {
    let mut text = error.to_string();
    let mut source = error.source();
    while let Some(s) = source {
        let m = s.to_string();
        if !text.contains(&m) {
            text = format!("{text}: {m}");
        }
        source = s.source();
    }
    text
}

/// The class of a scenario error: a plant model that cannot be loaded is a model error.
pub fn scenario_kind(e: &LibScenarioError) -> Kind {
    match e {
        LibScenarioError::Model { .. } => Kind::Model,
        _ => Kind::Scenario,
    }
}

/// The class of a run's setup error.
pub fn setup_kind(e: &SetupError) -> Kind {
    match e {
        SetupError::Plant { .. } => Kind::Model,
        SetupError::Controller { .. }
        | SetupError::Start { .. }
        | SetupError::UnknownLaw { .. }
        | SetupError::Law { .. }
        | SetupError::Joints { .. } => Kind::Controller,
        SetupError::Sink(_) => Kind::Output,
        _ => Kind::Other,
    }
}

/// `cosim run`'s errors.
impl From<RunError> for Failure {
    fn from(e: RunError) -> Self {
        let kind = match &e {
            RunError::Scenario(s) => scenario_kind(s),
            RunError::Setup(s) => setup_kind(s),
            RunError::Output(_) | RunError::Lock(_) | RunError::NotWritten(_) => Kind::Output,
            RunError::VariantsAndControllers { .. } => Kind::Scenario,
            _ => Kind::Other,
        };
        Failure::of(kind, &e)
    }
}

impl From<LibScenarioError> for Failure {
    fn from(e: LibScenarioError) -> Self {
        Failure::of(scenario_kind(&e), &e)
    }
}
