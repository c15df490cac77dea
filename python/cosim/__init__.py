"""cosim from Python: run a scenario, write control laws in NumPy, run the CLI's studies.

    import cosim
    r = cosim.run("scenarios/paper.json")          # the paper's law against MuJoCo
    r.status, r.summary["metrics"]["rms_e"], r.series["x"]

A control law written in Python is any object with ``start(q, qd)`` and ``tick(s) -> tau``
(``s.t``, ``s.dt`` in s; ``s.q``, ``s.qd``, ``s.f``, ``s.tau_e`` as NumPy arrays, as the Rust
``Sensed``), optionally ``channels()`` (column names, or ``(name, unit)`` pairs) and ``record()``
(one number per channel) for its own log columns. Pass one to ``run(controller=law)``, or
``register(name, factory, ...)`` a factory ``factory(model, params) -> law`` to use it by name in
``run``, ``compare``, ``margin`` and ``sweep`` beside the shipped laws. ``controller_model``
gives the controller's own analytic model, the one the Rust laws are built from.

Units are SI throughout; paths inside a scenario are relative to the scenario file, other paths
to the current directory (as on the command line).
"""

from __future__ import annotations

import csv
import itertools
import json
import os
import re
import tempfile
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _cosim
from ._cosim import (
    ControllerError,
    ControllerModel,
    Error,
    IdealImpedance,
    ModelError,
    OutputError,
    ScenarioError,
    Sensed,
    StudyError,
)

__all__ = [
    "run",
    "Run",
    "controller_model",
    "ControllerModel",
    "IdealImpedance",
    "Sensed",
    "register",
    "controllers",
    "compare",
    "margin",
    "sweep",
    "verify",
    "inspect",
    "benchmark",
    "Error",
    "ScenarioError",
    "ModelError",
    "ControllerError",
    "OutputError",
    "StudyError",
    "MUJOCO_VERSION",
]

MUJOCO_VERSION: str = _cosim.MUJOCO_VERSION

PathLike = Union[str, "os.PathLike[str]"]


def _read_series(path: str) -> Dict[str, np.ndarray]:
    """timeseries.csv as a dict of float64 arrays (Python's float() reads the shortest
    round-trip text exactly)."""
    with open(path, newline="") as f:
        rows = csv.reader(f)
        header = next(rows)
        data = np.array([[float(v) for v in row] for row in rows], dtype=np.float64)
    data = data.reshape(-1, len(header))
    return {name: np.ascontiguousarray(data[:, i]) for i, name in enumerate(header)}


class Run:
    """One finished (or stopped) run.

    status   "completed" or "aborted" (then ``summary["abort"]`` says when and why)
    summary  the summary.json document as a dict
    series   timeseries.csv's columns as NumPy arrays, keyed by the column names
    out      the directory the standard outputs were written to (None when ``out`` was not
             given)
    label    the variant's label (None for a scenario without variants)
    """

    def __init__(self, label, summary, series, out):
        self.label: Optional[str] = label
        self.summary: Dict[str, Any] = summary
        self._series = series
        self.out: Optional[str] = out

    @property
    def status(self) -> str:
        return self.summary["status"]

    @property
    def series(self) -> Dict[str, np.ndarray]:
        if self._series is None:
            self._series = _read_series(os.path.join(self.out, "timeseries.csv"))
        return self._series

    @property
    def metrics(self) -> Dict[str, Any]:
        return self.summary["metrics"]

    def dataframe(self):
        """The series as a pandas DataFrame (pandas must be installed)."""
        import pandas as pd

        return pd.DataFrame(self.series)

    def __repr__(self) -> str:
        where = f", out={self.out!r}" if self.out else ""
        label = f" [{self.label}]" if self.label else ""
        return f"<cosim.Run{label} {self.status}: {self.summary['controller']['kind']}{where}>"


class Runs(list):
    """The runs of a scenario with variants, in scenario order; ``runs["label"]`` finds one."""

    def __getitem__(self, key):
        if isinstance(key, str):
            for r in self:
                if r.label == key:
                    return r
            raise KeyError(f"no variant labelled {key!r}; the labels are {[r.label for r in self]}")
        return list.__getitem__(self, key)


_law_names = itertools.count(1)


def _slug(text: str) -> str:
    s = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
    return s or "law"


def _law_object_name(law: Any) -> str:
    """A fresh registry name for a law object passed to ``run``: python-<class>-<n>."""
    known = {c["name"] for c in _cosim.controllers()}
    base = "python-" + _slug(type(law).__name__)
    while True:
        name = f"{base}-{next(_law_names)}"
        if name not in known:
            return name


def _controller_name(controller: Any) -> Optional[str]:
    if controller is None or isinstance(controller, str):
        return controller
    if not (hasattr(controller, "start") and hasattr(controller, "tick")):
        raise ControllerError(
            f"controller: {controller!r}: expected a registered name or an object with "
            "start(q, qd) and tick(s) -> tau"
        )
    name = _law_object_name(controller)
    _cosim.register(
        name,
        lambda model, params: controller,
        summary=f"Python law object {type(controller).__qualname__}",
    )
    return name


def run(
    scenario: PathLike = "scenarios/paper.json",
    *,
    model: Optional[PathLike] = None,
    controller: Any = None,
    plant: str = "mujoco",
    out: Optional[PathLike] = None,
    overrides: Optional[Mapping[str, Any]] = None,
    controller_model: Optional[str] = None,
    figures: bool = True,
    animation: bool = True,
    strict: bool = False,
    tip_site: Optional[str] = None,
) -> Union[Run, Runs]:
    """Runs a scenario, as ``cosim run`` does.

    scenario          the scenario JSON file
    model             a plant MJCF replacing the scenario's ``plant.model``
    controller        a registered law's name, or a Python law object (registered for this
                      process under ``python-<class>-<n>``, the name the summary shows)
    plant             "mujoco" or "analytic"
    out               write every standard output there (report.html, timeseries.csv,
                      summary.json, figures, animation) as ``cosim run --out``; without it
                      nothing is written and the run is kept in memory
    overrides         scenario fields to replace, by dotted path: ``{"controller.kp_ctrl": 200,
                      "duration": 2, "forces.0.profile.value": [5, 0]}``; checked as the file is
    controller_model  "from-mjcf", "table1" or a parameter file, replacing the scenario's
    figures, animation, strict, tip_site   as ``--no-figures``, ``--no-animation``,
                      ``--strict``, ``--tip-site``

    Returns a ``Run``, or ``Runs`` (one per variant) for a scenario with variants. A run that
    stops early is not an exception: its status is "aborted". Bad input raises a subclass of
    ``cosim.Error`` with the CLI's message.
    """
    name = _controller_name(controller)
    got = _cosim.run(
        os.fspath(scenario),
        model=None if model is None else os.fspath(model),
        controller_model=controller_model,
        controller=name,
        plant=plant,
        out=None if out is None else os.fspath(out),
        overrides=None if overrides is None else list(overrides.items()),
        figures=figures,
        animation=animation,
        strict=strict,
        tip_site=tip_site,
    )
    runs = []
    for label, summary, columns, data, directory in got:
        series = None
        if data is not None:
            series = {c: np.ascontiguousarray(data[:, i]) for i, c in enumerate(columns)}
        runs.append(
            Run(label, json.loads(summary), series, None if directory is None else os.fspath(directory))
        )
    if len(runs) == 1 and runs[0].label is None:
        return runs[0]
    return Runs(runs)


def controller_model(
    scenario: PathLike = "scenarios/paper.json",
    *,
    model: Optional[PathLike] = None,
    controller_model: Optional[str] = None,
) -> ControllerModel:
    """The controller's own analytic model of a scenario (its ``controller_model``), the one
    ``cosim run`` builds the law from: ``mass_matrix(q)``, ``bias(q, qd)`` (C q̇ + g),
    ``gravity(q)``, ``coriolis(q, qd)``, ``damping()``, ``tip(q)``, ``tip_velocity(q, qd)``,
    ``jacobian(q)``, ``jdot_qd(q, qd)``, ``dynamics(q, qd)`` (all of them in one call),
    ``task_space(q, qd)`` (Λ, J#, Nᵀ, ...) and ``inverse_dynamics(q, qd, qdd)``."""
    return _cosim.controller_model(
        os.fspath(scenario),
        model=None if model is None else os.fspath(model),
        controller_model=controller_model,
    )


def register(
    name: str,
    factory: Callable[[ControllerModel, Dict[str, Any]], Any],
    *,
    summary: Optional[str] = None,
    params: Sequence[Mapping[str, Any]] = (),
    realises_target: bool = True,
    needs: Optional[Tuple[int, str]] = None,
) -> str:
    """Registers a Python law under ``name`` (lower-case letters, digits and '-') for every run
    and study of this process, beside the shipped laws.

    factory(model, params) -> law   called once per run (once per case of a study) with the
        case's controller model (with the case's mismatch applied where the study perturbs
        the controller's side) and the scenario's ``controller`` section as a dict
        (``kind``, ``target``, ``x0``, ``posture`` and the laws' own fields); returns a fresh
        law object
    summary          one line: what the law is
    params           the parameters it reads from the ``controller`` section, as dicts
        ``{"name": "kp", "unit": "1/s²", "default": 400, "meaning": "...",
        "kind": "number"|"gain"|"other", "size": "joints"|"task"|"null-space"}``; a study
        varies a numeric one as ``controller.NAME``
    realises_target  whether it realises the target impedance (else only the stability
        criterion applies to it)
    needs            (fewest joints, why), e.g. ``(3, "a redundant arm")``

    Returns the name.
    """
    _cosim.register(
        name,
        factory,
        summary=summary,
        params=[dict(p) for p in params],
        realises_target=realises_target,
        needs=needs,
    )
    return name


def controllers() -> List[Dict[str, Any]]:
    """Every registered law (shipped, Rust-registered and Python), with its parameters."""
    return _cosim.controllers()


def _study_law(controller: Any) -> Optional[str]:
    """A study builds a fresh law per case (cases run in parallel): it takes registered names,
    not law objects, whose state the cases would share."""
    if controller is None or isinstance(controller, str):
        return controller
    raise ControllerError(
        f"controller: {controller!r}: a study builds one law per case; register a factory "
        "with cosim.register(name, factory) and pass its name"
    )


def _command(what: str, args: Dict[str, Any]) -> str:
    shown = ", ".join(f"{k}={v!r}" for k, v in args.items() if v is not None)
    return f"python: cosim.{what}({shown})"


class Study(dict):
    """A study's JSON document (as the CLI's ``--json`` prints it) with the files written."""

    files: List[str]

    def __init__(self, doc, files):
        super().__init__(doc)
        self.files = [os.fspath(f) for f in files]


def compare(
    scenario: PathLike = "scenarios/paper.json",
    *,
    controllers: Optional[Sequence[str]] = None,
    params: Optional[Sequence[str]] = None,
    criterion: str = "steady-state",
    tolerance: Optional[float] = None,
    precision: Optional[float] = None,
    samples: Optional[int] = None,
    seed: int = 1,
    dist: Sequence[str] = (),
    duration: Optional[float] = None,
    threads: Optional[int] = None,
    out: Optional[PathLike] = None,
) -> Study:
    """``cosim compare``: the leaderboard of ``controllers`` (registered names, Python and
    Rust laws mixed; default: every registered law) as a dict, writing the comparison's files
    when ``out`` is given. ``dist`` takes the CLI's ``NAME=KIND:A:B`` strings."""
    kw = {}
    if precision is not None:
        kw["precision"] = precision
    if samples is not None:
        kw["samples"] = samples
    doc, files = _cosim.compare(
        os.fspath(scenario),
        controllers=None if controllers is None else [_study_law(c) for c in controllers],
        params=None if params is None else list(params),
        criterion=criterion,
        tolerance=tolerance,
        seed=seed,
        dist=list(dist),
        duration=duration,
        threads=threads,
        out=None if out is None else os.fspath(out),
        command=_command("compare", dict(scenario=os.fspath(scenario), controllers=controllers, params=params, criterion=criterion, samples=samples, out=out)),
        **kw,
    )
    return Study(doc, files)


def benchmark(
    suite: PathLike = "benchmarks/v1",
    *,
    controllers: Optional[Sequence[str]] = None,
    out: PathLike = "out/benchmark",
    threads: Optional[int] = None,
    shard: Optional[str] = None,
    resume: bool = False,
    only: Sequence[str] = (),
) -> Study:
    """``cosim benchmark run``: the versioned robustness suite (benchmarks/README.md) for
    ``controllers`` (registered names, Python and Rust laws mixed, and ``"oracle"``; default:
    the suite's laws and the oracle), or for the units whose id contains one of ``only``,
    written into ``out`` (the journal, results.jsonl and the leaderboard files, which
    ``cosim benchmark merge`` joins with the committed results). Returns the leaderboard as a
    dict (empty for a shard, ``"K/N"``: its merge makes the table)."""
    doc, files = _cosim.benchmark(
        os.fspath(suite),
        out=os.fspath(out),
        controllers=None if controllers is None else [_study_law(c) for c in controllers],
        threads=threads,
        shard=shard,
        resume=resume,
        only=list(only),
        command=_command("benchmark", dict(suite=os.fspath(suite), controllers=controllers, out=os.fspath(out), only=list(only) or None)),
    )
    return Study(doc or {}, files)


def margin(
    scenario: PathLike = "scenarios/paper.json",
    *,
    param: Union[str, Sequence[str], Mapping[str, Optional[Tuple[float, float]]]],
    criterion: str = "steady-state",
    tolerance: Optional[float] = None,
    precision: Optional[float] = None,
    controller: Optional[str] = None,
    duration: Optional[float] = None,
    threads: Optional[int] = None,
    out: Optional[PathLike] = None,
) -> Study:
    """``cosim margin``: where a criterion stops holding along each parameter. ``param`` is a
    name, a list of names, or a dict name -> (lo, hi) range (None: the default range)."""
    if isinstance(param, str):
        params = [(param, None)]
    elif isinstance(param, Mapping):
        params = [(k, None if v is None else (float(v[0]), float(v[1]))) for k, v in param.items()]
    else:
        params = [(p, None) for p in param]
    kw = {} if precision is None else {"precision": precision}
    doc, files = _cosim.margin(
        os.fspath(scenario),
        params=params,
        criterion=criterion,
        tolerance=tolerance,
        controller=_study_law(controller),
        duration=duration,
        threads=threads,
        out=None if out is None else os.fspath(out),
        command=_command("margin", dict(scenario=os.fspath(scenario), param=param, criterion=criterion, controller=controller, out=out)),
        **kw,
    )
    return Study(doc, files)


class Sweep:
    """A finished sweep: ``rows`` (one dict per case, as cases.csv), ``summary`` (the
    Monte-Carlo summary, or None for a grid), ``files`` and ``out``."""

    def __init__(self, rows, summary, files, out):
        self.rows: List[Dict[str, Any]] = rows
        self.summary: Optional[Dict[str, Any]] = summary
        self.files: List[str] = [os.fspath(f) for f in files]
        self.out: str = out

    def table(self) -> Dict[str, np.ndarray]:
        """The rows' numeric fields (nested ones joined with '.') as NumPy arrays."""
        flat = [_flatten(r) for r in self.rows]
        keys = sorted({k for r in flat for k in r})
        table = {}
        for k in keys:
            values = [r.get(k) for r in flat]
            if all(v is None or isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
                table[k] = np.array([np.nan if v is None else v for v in values], dtype=np.float64)
        return table

    def dataframe(self):
        """The rows as a pandas DataFrame (pandas must be installed)."""
        import pandas as pd

        return pd.DataFrame([_flatten(r) for r in self.rows])

    def __repr__(self) -> str:
        return f"<cosim.Sweep {len(self.rows)} cases in {self.out!r}>"


def _flatten(d: Mapping[str, Any], prefix: str = "") -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def sweep(
    scenario: PathLike = "scenarios/paper.json",
    *,
    vary: Sequence[str] = (),
    samples: Optional[int] = None,
    seed: int = 1,
    dist: Sequence[str] = (),
    controller: Optional[str] = None,
    tolerance: Optional[float] = None,
    criteria: Optional[PathLike] = None,
    threads: Optional[int] = None,
    resume: bool = False,
    probes: Optional[bool] = None,
    out: Optional[PathLike] = None,
) -> Sweep:
    """``cosim sweep``: a grid (``vary=["payload=0:2:9", "controller=paper,my-law"]``) or a
    Monte-Carlo sample (``samples=200, dist=["mass_scale=lognormal:0:0.1"]``), written into
    ``out`` (a fresh temporary directory when not given) as the CLI writes it. ``probes``: run
    the scenario's analysis probes in every case (default: in a grid, yes; in a Monte-Carlo
    sample, no, as ``cosim sweep --probes`` / ``--no-probes``)."""
    if out is None:
        out = tempfile.mkdtemp(prefix="cosim-sweep-")
    rows, summary, files = _cosim.sweep(
        os.fspath(scenario),
        out=os.fspath(out),
        vary=list(vary),
        samples=samples,
        seed=seed,
        dist=list(dist),
        controller=_study_law(controller),
        tolerance=tolerance,
        criteria=None if criteria is None else os.fspath(criteria),
        threads=threads,
        resume=resume,
        probes=probes,
        command=_command("sweep", dict(scenario=os.fspath(scenario), vary=list(vary) or None, samples=samples, dist=list(dist) or None, controller=controller, out=os.fspath(out))),
    )
    return Sweep(rows, summary, files, os.fspath(out))


def verify(
    model: PathLike = "models/planar3.xml",
    *,
    states: int = 100,
    seed: int = 1,
    tip_site: str = "tip",
    controller_model: Optional[PathLike] = None,
) -> Dict[str, Any]:
    """``cosim verify --json``: the analytic model read from an MJCF chain against MuJoCo on
    random states and an open-loop trajectory, as a dict."""
    return _cosim.verify(
        os.fspath(model),
        states=states,
        seed=seed,
        tip_site=tip_site,
        controller_model=None if controller_model is None else os.fspath(controller_model),
    )


def inspect(
    model: PathLike = "models/planar3.xml",
    *,
    q: Sequence[float],
    qd: Sequence[float],
    force: Sequence[float] = (10.0, -5.0),
    tip_site: str = "tip",
) -> Dict[str, Any]:
    """``cosim inspect --json``: every verified quantity at one state, MuJoCo against the
    analytic model, as a dict."""
    if len(force) != 2:
        raise ValueError(f"force: expected 2 values (fx, fy in N), got {len(force)}")
    return _cosim.inspect(
        os.fspath(model),
        q=[float(v) for v in q],
        qd=[float(v) for v in qd],
        force=[float(force[0]), float(force[1])],
        tip_site=tip_site,
    )
