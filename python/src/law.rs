//! Control laws written in Python as registry entries: `cosim.register(name, factory, ...)`
//! adds a [`Law`] whose factory calls `factory(model, params)` under the GIL and wraps the
//! object it returns in [`PyLaw`], a [`Controller`] like any Rust law. The loop runs with the
//! GIL released; each `start`/`tick` takes it for the Python call, so a study's worker threads
//! run their Python laws one at a time (serialised on the GIL) and their Rust work in parallel.
//! Registry names, summaries, parameters and channels are `&'static` in the library: a Python
//! registration leaks its few strings for the life of the process, and each distinct channel
//! is interned once.

use std::collections::HashMap;
use std::sync::{LazyLock, Mutex};

use cosim::control::laws::{
    BoxedLaw, GainSize, Law, LawContext, LawError, LawFactory, LawParam, ParamKind, boxed,
};
use cosim::control::{Controller, Sensed as LibSensed};
use cosim::model::VecN;
use cosim::record::{Channel, Recorder};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::Kind;
use crate::model::{ControllerModel, IntoAny, array1};
use crate::{Failure, json_to_py};

/// A Python exception as a law's error: the traceback, formatted as Python prints it.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct PyLawError(String);

/// The exception's traceback as Python prints it (the last line is `Type: message`).
pub fn traceback(py: Python<'_>, e: &PyErr) -> String {
    let formatted = py
        .import("traceback")
        .and_then(|tb| {
            tb.call_method1(
                "format_exception",
                (e.get_type(py), e.value(py), e.traceback(py)),
            )
        })
        .and_then(|lines| lines.extract::<Vec<String>>());
    match formatted {
        Ok(lines) => lines.concat().trim_end().to_owned(),
        Err(_) => e.to_string(),
    }
}

fn law_error(py: Python<'_>, what: &str, e: &PyErr) -> PyLawError {
    PyLawError(format!("Python law {what} raised: {}", traceback(py, e)))
}

/// Channels interned by key: the recorder takes `&'static Channel`.
static CHANNELS: LazyLock<Mutex<HashMap<(String, String), &'static Channel>>> =
    LazyLock::new(|| Mutex::new(HashMap::new()));

fn leak(s: &str) -> &'static str {
    Box::leak(s.to_owned().into_boxed_str())
}

fn channel(key: &str, unit: &str) -> &'static Channel {
    let mut map = CHANNELS.lock().unwrap_or_else(|e| e.into_inner());
    map.entry((key.to_owned(), unit.to_owned()))
        .or_insert_with(|| {
            Box::leak(Box::new(Channel::scalar(
                leak(key),
                leak(unit),
                "a Python law's own channel (its record())",
            )))
        })
}

/// A Python object with `start(q, qd)` and `tick(s) -> tau` as a law for an N-joint arm; its
/// optional `channels()` (names, or `(name, unit)` pairs) and `record()` (one number per
/// channel, after start and after each tick) add columns to the log.
#[derive(Debug)]
pub struct PyLaw<const N: usize> {
    obj: Py<PyAny>,
    /// `obj.tick`, looked up once per run at `start` (a method lookup and a bound-method object
    /// per tick were a sixth of the bridge's cost).
    tick: Option<Py<PyAny>>,
    channels: Vec<&'static Channel>,
    values: Vec<f64>,
    sensed: crate::arrays::SensedCache,
}

impl<const N: usize> PyLaw<N> {
    /// Checks the object and reads its channels.
    fn new(py: Python<'_>, obj: Py<PyAny>) -> Result<Self, String> {
        let o = obj.bind(py);
        for m in ["start", "tick"] {
            if !o.hasattr(m).unwrap_or(false) {
                return Err(format!(
                    "the law object {} has no {m}() method; a Python law has start(q, qd) and tick(s) -> tau",
                    type_name(o)
                ));
            }
        }
        let mut channels = Vec::new();
        if o.hasattr("channels").unwrap_or(false) {
            if !o.hasattr("record").unwrap_or(false) {
                return Err(format!(
                    "{} has channels() but no record(): record() returns one number per channel",
                    type_name(o)
                ));
            }
            let list = o
                .call_method0("channels")
                .map_err(|e| format!("channels() raised: {}", traceback(py, &e)))?;
            for item in list
                .try_iter()
                .map_err(|_| "channels(): expected a list of names".to_owned())?
            {
                let item = item.map_err(|e| e.to_string())?;
                let (key, unit): (String, String) = match item.extract::<String>() {
                    Ok(k) => (k, String::new()),
                    Err(_) => item.extract().map_err(|_| {
                        format!("channels(): {item}: expected a name or a (name, unit) pair")
                    })?,
                };
                let ok = !key.is_empty()
                    && key
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
                if !ok {
                    return Err(format!(
                        "channels(): '{key}': expected a column name of letters, digits, '_' and '-'"
                    ));
                }
                channels.push(channel(&key, &unit));
            }
        }
        let values = vec![f64::NAN; channels.len()];
        Ok(PyLaw {
            obj,
            tick: None,
            channels,
            values,
            sensed: crate::arrays::SensedCache::default(),
        })
    }

    fn pull_record(&mut self, py: Python<'_>) -> Result<(), PyLawError> {
        if self.channels.is_empty() {
            return Ok(());
        }
        let r = self
            .obj
            .call_method0(py, intern!(py, "record"))
            .map_err(|e| law_error(py, "record()", &e))?;
        let v: Vec<f64> = r.extract(py).map_err(|_| {
            PyLawError(format!(
                "record(): expected {} numbers (one per channel), got {}",
                self.channels.len(),
                r.bind(py)
            ))
        })?;
        if v.len() != self.channels.len() {
            return Err(PyLawError(format!(
                "record(): expected {} numbers (one per channel), got {}",
                self.channels.len(),
                v.len()
            )));
        }
        self.values = v;
        Ok(())
    }
}

fn type_name(o: &Bound<'_, PyAny>) -> String {
    o.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".into())
}

/// The torque a law returned, checked: N numbers.
fn torque<const N: usize>(py: Python<'_>, tau: &Bound<'_, PyAny>) -> Result<VecN<N>, PyLawError> {
    let fail = || {
        PyLawError(format!(
            "Python law tick() returned {tau}: expected {N} joint torques (N m) for the {N}-joint arm"
        ))
    };
    if let Ok(a) = tau.cast::<PyArray1<f64>>() {
        // Element by element: a copy without rust-numpy's borrow tracking (which cost about as
        // much as the rest of the bridge).
        if a.len() != N {
            return Err(fail());
        }
        let mut out = VecN::<N>::zeros();
        for (i, o) in out.iter_mut().enumerate() {
            *o = a.get_owned([i]).ok_or_else(fail)?;
        }
        return Ok(out);
    }
    let _ = py;
    let v: Vec<f64> = tau.extract().map_err(|_| fail())?;
    if v.len() != N {
        return Err(fail());
    }
    Ok(VecN::<N>::from_column_slice(&v))
}

impl<const N: usize> Controller<N> for PyLaw<N> {
    type Error = PyLawError;

    fn start(&mut self, q: &VecN<N>, qd: &VecN<N>) -> Result<(), PyLawError> {
        Python::attach(|py| {
            self.obj
                .call_method1(py, intern!(py, "start"), (array1(py, q), array1(py, qd)))
                .map_err(|e| law_error(py, "start()", &e))?;
            let tick = self
                .obj
                .getattr(py, intern!(py, "tick"))
                .map_err(|e| law_error(py, "tick lookup", &e))?;
            self.tick = Some(tick);
            self.pull_record(py)
        })
    }

    fn tick(&mut self, s: &LibSensed<N>) -> Result<VecN<N>, PyLawError> {
        Python::attach(|py| {
            // The per-tick cost is printed by examples/python/benchmark.py.
            let sensed = self
                .sensed
                .next(
                    py,
                    s.t,
                    s.dt,
                    [
                        s.q.as_slice(),
                        s.qd.as_slice(),
                        s.f.as_slice(),
                        s.tau_e.as_slice(),
                    ],
                )
                .map_err(|e| law_error(py, "building s", &e))?;
            let tau = match &self.tick {
                Some(tick) => tick.call1(py, (sensed,)),
                None => self.obj.call_method1(py, intern!(py, "tick"), (sensed,)),
            }
            .map_err(|e| law_error(py, "tick()", &e))?;
            let tau = torque::<N>(py, tau.bind(py))?;
            self.pull_record(py)?;
            Ok(tau)
        })
    }

    fn record<W: Recorder>(&self, recorder: &mut W) {
        for (c, v) in self.channels.iter().zip(&self.values) {
            recorder.record(c, std::slice::from_ref(v));
        }
    }
}

/// A registered Python factory: `factory(model, params)` returns a fresh law object.
#[derive(Debug)]
struct PyFactory {
    factory: Py<PyAny>,
}

impl<const N: usize> LawFactory<N> for PyFactory
where
    cosim::model::PlanarChain<N>: IntoAny,
{
    fn build(&self, ctx: &LawContext<'_, N>) -> Result<BoxedLaw<N>, LawError> {
        let other = |m: String| LawError::Other(Box::new(PyLawError(m)));
        let section = serde_json::to_string(ctx.section).map_err(|e| other(e.to_string()))?;
        Python::attach(|py| {
            let params = json_to_py(py, &section).map_err(|e| other(traceback(py, &e)))?;
            let model = ControllerModel::new(ctx.model.clone().into_any());
            let obj = self.factory.call1(py, (model, params)).map_err(|e| {
                other(format!(
                    "the factory of '{}' raised: {}",
                    ctx.law.name,
                    traceback(py, &e)
                ))
            })?;
            let law = PyLaw::<N>::new(py, obj)
                .map_err(|m| other(format!("the factory of '{}': {m}", ctx.law.name)))?;
            Ok(boxed(law))
        })
    }
}

fn param(d: &Bound<'_, PyAny>) -> PyResult<LawParam> {
    let d = d
        .cast::<PyDict>()
        .map_err(|_| PyValueError::new_err(format!("params: {d}: expected a dict")))?;
    let get = |k: &str| -> PyResult<Option<Bound<'_, PyAny>>> { d.get_item(k) };
    let name: String = get("name")?
        .ok_or_else(|| PyValueError::new_err("params: every parameter needs a 'name'"))?
        .extract()?;
    let text = |k: &str| -> PyResult<&'static str> {
        Ok(match get(k)? {
            Some(v) => leak(&v.extract::<String>()?),
            None => "",
        })
    };
    let kind = match get("kind")?
        .map(|k| k.extract::<String>())
        .transpose()?
        .as_deref()
    {
        None | Some("number") => ParamKind::Number,
        Some("gain") => ParamKind::Gain,
        Some("other") => ParamKind::Other,
        Some(k) => {
            return Err(PyValueError::new_err(format!(
                "params: {name}: kind '{k}': expected 'number', 'gain' or 'other'"
            )));
        }
    };
    let size = match get("size")?
        .map(|k| k.extract::<String>())
        .transpose()?
        .as_deref()
    {
        None | Some("joints") => GainSize::Joints,
        Some("task") => GainSize::Task,
        Some("null-space") => GainSize::NullSpace,
        Some(s) => {
            return Err(PyValueError::new_err(format!(
                "params: {name}: size '{s}': expected 'joints', 'task' or 'null-space'"
            )));
        }
    };
    let default: Option<f64> = get("default")?.map(|v| v.extract()).transpose()?;
    if kind == ParamKind::Number && default.is_none() {
        return Err(PyValueError::new_err(format!(
            "params: {name}: a number parameter needs a 'default'"
        )));
    }
    Ok(LawParam {
        name: leak(&name),
        unit: text("unit")?,
        meaning: text("meaning")?,
        default,
        kind,
        size,
    })
}

/// Registers a Python law factory under `name` for every run and study of this process.
#[pyfunction]
#[pyo3(signature = (name, factory, *, summary=None, params=None, realises_target=true, needs=None))]
pub fn register(
    py: Python<'_>,
    name: String,
    factory: Py<PyAny>,
    summary: Option<String>,
    params: Option<Vec<Bound<'_, PyAny>>>,
    realises_target: bool,
    needs: Option<(usize, String)>,
) -> PyResult<()> {
    if !factory.bind(py).is_callable() {
        return Err(PyValueError::new_err(
            "factory: expected a callable factory(model, params) -> law",
        ));
    }
    let params = params
        .unwrap_or_default()
        .iter()
        .map(param)
        .collect::<PyResult<Vec<_>>>()?;
    if cosim::control::laws::find(&name).is_ok() {
        return Err(Failure::new(
            Kind::Controller,
            format!("a controller named '{name}' is already registered"),
        )
        .into());
    }
    let summary = summary.unwrap_or_else(|| "a control law written in Python".to_owned());
    let mut law = Law::new(leak(&name), leak(&summary), PyFactory { factory }).with_params(&params);
    if !realises_target {
        law = law.not_an_impedance_law();
    }
    if let Some((n, why)) = needs {
        law = law.needs(n, leak(&why));
    }
    cosim::control::register(law).map_err(|e| Failure::of(Kind::Controller, &e).into())
}

/// Every registered law: a list of dicts with `name`, `summary`, `params`, `realises_target`.
#[pyfunction]
pub fn controllers(py: Python<'_>) -> PyResult<Py<PyAny>> {
    let list: Vec<serde_json::Value> = cosim::control::laws::all()
        .iter()
        .map(|l| {
            serde_json::json!({
                "name": l.name,
                "summary": l.summary,
                "realises_target": l.realises_target,
                "params": l.params.iter().map(|p| serde_json::json!({
                    "name": p.name, "unit": p.unit, "meaning": p.meaning, "default": p.default,
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    json_to_py(py, &serde_json::Value::Array(list).to_string())
}
