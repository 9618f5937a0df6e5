"""hydroarm: the hydroarm FMI 2.0 co-simulation master (Rust) inside Python.

In fmpy's spirit, but for systems of FMUs:

>>> import hydroarm
>>> result = hydroarm.simulate("target/fmu/paper.ssp", stop_time=1.0)
>>> result["time"], result["plant.joint[1].q"]

- :func:`simulate` runs an ``.fmu``, an ``.ssp``/``.ssd`` system or a :class:`System` built in
  code, and returns a NumPy structured array (``result['time']``, ``result['plant.q[1]']``).
- :class:`System` builds a system in code: ``add_component``, ``connect``, ``set``.
- :func:`info` and :func:`read_model_description` describe an FMU (or a system).
- :func:`sweep` runs many parameter sets in parallel (the machinery of ``orchestrator sweep``)
  and returns one row per run; :func:`hydroarm.dask.sweep` does the same on a Dask cluster.

The master is the Rust library itself (``hydroarm._hydroarm``), not the CLI: a run steps on a
Rust thread with the GIL released; Ctrl-C stops it after the current step, terminates the FMUs
and raises ``KeyboardInterrupt``; a second Ctrl-C while the run is still stuck (an FMU call that
hangs) raises at once and abandons the run's thread. Ctrl-C reaches only runs on the main thread.
Use multiprocessing with the ``spawn`` or ``forkserver`` start method: a child forked while a run
is in flight on another thread can deadlock. Errors are :class:`HydroarmError` subclasses carrying the
message the CLI prints and its exit code (``exit_code``).
"""

from __future__ import annotations

import itertools
import os
import sys
from dataclasses import dataclass, field
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _hydroarm
from ._hydroarm import BuildError, FmuError, HydroarmError, StepError


def _build_error(message: str) -> BuildError:
    """A :class:`BuildError` raised here, with the exit code the CLI gives bad input (2)."""
    error = BuildError(message)
    error.exit_code = 2
    return error

__version__ = _hydroarm.__version__

# What hosts a component this process runs elsewhere (``isolate=``): this interpreter, running
# the package's `_host.py` (isolated mode, which loads only the native module). `$HYDROARM_HOST`,
# naming an `orchestrator` executable, still wins.
if sys.executable:
    _hydroarm.set_default_host(sys.executable, ["-I", os.path.join(os.path.dirname(os.path.abspath(__file__)), "_host.py")])

__all__ = [
    "BuildError",
    "dask",
    "FmuError",
    "HydroarmError",
    "ModelDescription",
    "ScalarVariable",
    "StepError",
    "System",
    "grid",
    "info",
    "read_model_description",
    "simulate",
    "sweep",
]

PathLike = Union[str, "os.PathLike[str]"]


def _text(value: Any) -> str:
    """A start value as the text the master parses by the variable's type."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        # The shortest text that reads back to the same double, written as the orchestrator
        # writes numbers (`2.5`, `-1`; an exponent only outside 1e-5..1e16, `1e308`, where
        # positional text runs to hundreds of digits), so messages name the value alike.
        return _hydroarm.number_text(float(value))
    if isinstance(value, str):
        return value
    raise TypeError(f"start value {value!r}: expected a number, a bool or a string")


class System:
    """A system of FMUs: loaded from a file (:meth:`load`) or built in code.

    Built in code, the way the Rust ``SystemBuilder`` does it::

        system = (hydroarm.System("loop", step_size=1e-3, stop_time=2.0, algorithm="gauss-seidel")
                  .add_component("controller", "AdaptiveController.fmu")
                  .add_component("plant", "HydraulicRobot.fmu")
                  .connect("controller.u[1]", "plant.u[1]")
                  .set("plant.payload.m", 2.5))

    Every name is resolved when a run builds the system, with the same checks and messages as
    the CLI (unknown names get suggestions; a wrong connection is a :class:`BuildError`).
    """

    def __init__(
        self,
        name: str = "system",
        *,
        start_time: Optional[float] = None,
        stop_time: Optional[float] = None,
        step_size: Optional[float] = None,
        algorithm: Optional[str] = None,
    ) -> None:
        self.name = name
        self.start_time = start_time
        self.stop_time = stop_time
        self.step_size = step_size
        self.algorithm = algorithm
        self._components: List[Tuple[str, str, int]] = []
        self._connections: List[Tuple[str, str]] = []
        self._values: Dict[str, Any] = {}
        self._path: Optional[str] = None
        self._native: Optional[Any] = None

    @classmethod
    def load(cls, path: PathLike) -> "System":
        """Reads an ``.ssp``, an ``.ssd``, an unpacked SSP directory, or an ``.fmu`` (one
        component named after the file, as the CLI names it). An ``.ssp`` is unpacked once and
        stays unpacked while the object lives."""
        native = _hydroarm.load(os.fspath(path))
        system = cls(native.name)
        system._path = os.fspath(path)
        system._native = native
        start, stop, step, algorithm = native.experiment
        system.start_time, system.stop_time, system.step_size = start, stop, step
        system.algorithm = algorithm
        return system

    @property
    def path(self) -> Optional[str]:
        """The file the system was loaded from (None when built in code)."""
        return self._path

    @property
    def components(self) -> List[str]:
        """Component names, in declaration order."""
        if self._native is not None:
            return list(self._native.components)
        return [name for name, _, _ in self._components]

    @property
    def sources(self) -> List[str]:
        """The FMU file of each component."""
        if self._native is not None:
            return [os.fspath(p) for p in self._native.sources]
        return [path for _, path, _ in self._components]

    @property
    def connections(self) -> List[Tuple[str, str]]:
        """Connections ``(from, to)``, ``instance.variable`` each."""
        if self._native is not None:
            return list(self._native.connections)
        return list(self._connections)

    @property
    def start_values(self) -> Dict[str, Any]:
        """The values given with :meth:`set` (the file's own parameters are not listed)."""
        return dict(self._values)

    def add_component(self, name: str, fmu: PathLike, decimation: int = 1) -> "System":
        """Adds an instance ``name`` of ``fmu``; with ``decimation`` d it steps every d base
        steps with a step of d*h. Returns the system, so calls chain."""
        if self._native is not None:
            raise _build_error(f"system `{self.name}` was loaded from {self._path}: add components in a System built in code")
        if not isinstance(name, str) or not name:
            raise _build_error(f"component name {name!r}: must be a non-empty string")
        if isinstance(decimation, bool) or not isinstance(decimation, int) or not 1 <= decimation < 2**32:
            raise _build_error(f"component `{name}`: decimation {decimation!r} must be a whole number from 1 to 2^32 - 1")
        self._components.append((name, os.fspath(fmu), int(decimation)))
        return self

    def connect(self, from_: str, to: str) -> "System":
        """Connects output ``from_`` to input ``to`` (both ``instance.variable``)."""
        if self._native is not None:
            raise _build_error(f"system `{self.name}` was loaded from {self._path}: connect in a System built in code")
        self._connections.append((from_, to))
        return self

    def set(self, reference: Union[str, Mapping[str, Any]], value: Any = None) -> "System":
        """Sets start values: ``set('plant.payload.m', 2.5)`` or ``set({'a.x': 1, 'b.y': 2})``.
        Values override the file's parameters; they are applied before initialization."""
        if isinstance(reference, Mapping):
            for name, v in reference.items():
                self._values[name] = v
        else:
            self._values[reference] = value
        return self

    def _compiled(self) -> Any:
        if self._native is not None:
            return self._native
        return _hydroarm.compose(
            self.name,
            [(name, path) for name, path, _ in self._components],
            list(self._connections),
            start_time=self.start_time,
            stop_time=self.stop_time,
            step_size=self.step_size,
            algorithm=self.algorithm,
            decimations=[d for _, _, d in self._components],
        )

    def _base(self) -> List[Tuple[str, str]]:
        return [(name, _text(v)) for name, v in self._values.items()]

    def simulate(self, **options: Any) -> np.ndarray:
        """:func:`simulate` of this system."""
        return simulate(self, **options)

    def __repr__(self) -> str:
        origin = f" from {self._path}" if self._path else ""
        return f"<hydroarm.System {self.name!r}{origin}: {len(self.components)} components, {len(self.connections)} connections>"


def _system(system_or_fmu: Union[System, PathLike]) -> System:
    if isinstance(system_or_fmu, System):
        return system_or_fmu
    return System.load(system_or_fmu)


def _structured(columns: Sequence[str], times: bytes, values: bytes, texts: Sequence[Any] = ()) -> np.ndarray:
    t = np.frombuffer(times, dtype="<f8")
    data = np.frombuffer(values, dtype="<f8").reshape(len(t), len(columns))
    names = ["time", *columns]
    if len(set(names)) != len(names):
        raise _build_error("a recorded variable is named `time`; record it under another name")
    text = {k: series for k, series in texts}
    result = np.empty(len(t), dtype=[("time", "<f8")] + [(name, object if k in text else "<f8") for k, name in enumerate(columns)])
    result["time"] = t
    for k, name in enumerate(columns):
        result[name] = text[k] if k in text else data[:, k]
    return result


def _names(what: str, names: Any) -> Optional[List[str]]:
    """``output`` or ``metrics``: None, one string (a single name, not its characters), or a
    sequence of strings."""
    if names is None:
        return None
    if isinstance(names, (str, os.PathLike)):
        return [os.fspath(names)]
    try:
        items = list(names)
    except TypeError:
        items = [None]
    if not all(isinstance(n, (str, os.PathLike)) for n in items) or isinstance(names, (bytes, bytearray)):
        raise _build_error(f"{what} {names!r}: expected a name or a list of names (str)")
    return [os.fspath(n) for n in items]


def _number(what: str, value: Any) -> Optional[float]:
    """A time, step or tolerance: None or a real number (a float the master can hold)."""
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise _build_error(f"{what} {value!r}: expected a number")
    try:
        return float(value)
    except OverflowError:
        raise _build_error(f"{what} {value!r}: too large for a double") from None


def _timing(system: "System", start_time: Any, stop_time: Any, step_size: Any, algorithm: Any, tolerance: Any) -> Dict[str, Any]:
    """The run's timing: each argument, else the system's attribute (a loaded system's
    attributes start as its file's experiment, and changing them counts, as for a system built
    in code)."""
    pick = lambda given, own: own if given is None else given  # noqa: E731
    algorithm = pick(algorithm, system.algorithm)
    if algorithm is not None and not isinstance(algorithm, str):
        raise _build_error(f"algorithm {algorithm!r}: expected 'jacobi' or 'gauss-seidel'")
    return {
        "start_time": _number("start_time", pick(start_time, system.start_time)),
        "stop_time": _number("stop_time", pick(stop_time, system.stop_time)),
        "step_size": _number("step_size", pick(step_size, system.step_size)),
        "algorithm": algorithm,
        "tolerance": _number("tolerance", tolerance),
    }


def _hosting(isolate: Any, remote: Any, call_timeout: Any, token: Any) -> Dict[str, Any]:
    """The placement options checked, as the native side takes them."""
    if isolate is None:
        names: List[str] = []
    elif isinstance(isolate, str):
        names = [isolate]
    else:
        try:
            names = list(isolate)
        except TypeError:
            names = [None]  # type: ignore[list-item]
        if not all(isinstance(n, str) for n in names):
            raise _build_error(f"isolate {isolate!r}: expected None, 'all', a component name or a list of names")
    if remote is None:
        pairs: List[Tuple[str, str]] = []
    elif isinstance(remote, Mapping) and all(isinstance(k, str) and isinstance(v, str) for k, v in remote.items()):
        pairs = list(remote.items())
    else:
        raise _build_error(f"remote {remote!r}: expected a mapping {{component: 'HOST:PORT'}}")
    if call_timeout is not None:
        if isinstance(call_timeout, (bool, np.bool_)) or not isinstance(call_timeout, (int, float, np.integer, np.floating)):
            raise _build_error(f"call_timeout {call_timeout!r}: expected None or a number of seconds")
        call_timeout = float(call_timeout)
    if isinstance(token, bytes):
        try:
            token = token.decode()
        except UnicodeDecodeError:
            raise _build_error("token: bytes that are not UTF-8 text") from None
    if isinstance(token, str):
        # As a token file is read: its first line, trimmed (`open(path).read()` ends in "\n").
        token = (token.splitlines() or [""])[0].strip().encode()
    elif token is not None:
        raise _build_error(f"token: expected None, a str or bytes, not {type(token).__name__}")
    return {"isolate": names, "remote": pairs, "call_timeout": call_timeout, "token": token}


def simulate(
    system_or_fmu: Union[System, PathLike],
    stop_time: Optional[float] = None,
    step_size: Optional[float] = None,
    algorithm: Optional[str] = None,
    start_values: Mapping[str, Any] = {},
    output: Optional[Sequence[str]] = None,
    *,
    start_time: Optional[float] = None,
    record_every: int = 1,
    tolerance: Optional[float] = None,
    isolate: Union[None, str, Sequence[str]] = None,
    remote: Optional[Mapping[str, str]] = None,
    call_timeout: Optional[float] = None,
    token: Union[None, str, bytes] = None,
) -> np.ndarray:
    """Runs a system or a single FMU and returns its recorded series.

    ``system_or_fmu``: a :class:`System`, or a path to an ``.fmu``, ``.ssp``, ``.ssd`` or
    unpacked SSP directory. ``stop_time``, ``step_size`` and ``algorithm`` (``"jacobi"`` or
    ``"gauss-seidel"``) default to the system's experiment (then stop 1, a step of
    fmpy's automatic interval, ``orchestrator::default_step``, Jacobi).
    ``start_values`` maps ``instance.variable`` to a value (applied after the system's own).
    ``output``: ``instance.variable`` names or ``*`` patterns to record (default every output of
    every component); ``record_every`` keeps every n-th communication point (and the last).

    ``isolate``: components to run in host processes of their own (a name, a list of names, or
    ``"all"``): a crash, ``exit()`` or hang of such an FMU ends only its host, and the run
    raises :class:`StepError` naming the component and how its host ended, instead of taking
    the interpreter down. ``remote`` maps components to ``"HOST:PORT"`` of a listener started on
    that machine with ``python -m hydroarm serve`` or ``orchestrator serve`` (``token``, else
    ``$HYDROARM_TOKEN``, is the token it requires). ``call_timeout`` (seconds) bounds every FMU
    call of a hosted component: its host is killed and the run raises :class:`StepError`
    (components in this process are not timed: their calls cannot be cancelled). Results are
    bit-identical wherever the components run.

    Returns a NumPy structured array with a field ``time`` and one field per recorded variable,
    ``float64`` (integers and booleans converted) or, for a String variable, ``object`` holding
    Python ``str``, one row per recorded point: the same values as ``orchestrator run`` writes to
    CSV.

    Raises :class:`BuildError`, :class:`FmuError` or :class:`StepError`; ``KeyboardInterrupt``
    on Ctrl-C, after the FMUs were terminated, or at once on a second Ctrl-C while the run is
    still stuck in an FMU call (its thread and FMUs are then abandoned until the process ends).
    An error or interrupt raised once the run has started stepping carries the rows completed
    before it as ``error.result`` (the array this function would have returned, shorter), as
    ``orchestrator run`` keeps them on disk.
    """
    system = _system(system_or_fmu)
    if not isinstance(start_values, Mapping):
        raise _build_error(f"start_values {start_values!r}: expected a mapping {{'instance.variable': value}}")
    values = system._base() + [(name, _text(v)) for name, v in start_values.items()]
    if (isinstance(record_every, (bool, np.bool_)) or not isinstance(record_every, (int, np.integer))
            or not 1 <= record_every < 2**64):
        raise _build_error(f"record_every {record_every!r}: must be a whole number from 1 to 2^64 - 1")
    output = _names("output", output)
    timing = _timing(system, start_time, stop_time, step_size, algorithm, tolerance)
    try:
        columns, times, data, texts = _hydroarm.simulate(
            system._compiled(),
            values,
            output=output,
            record_every=int(record_every),
            **timing,
            **_hosting(isolate, remote, call_timeout, token),
        )
    except (HydroarmError, KeyboardInterrupt) as error:
        partial = getattr(error, "_partial", None)
        if partial is not None:
            del error._partial
            error.result = _structured(*partial)
        raise
    return _structured(columns, times, data, texts)


def info(path: PathLike) -> str:
    """The description ``orchestrator info PATH`` prints (model info, capabilities, default
    experiment, variables; or a system's components, connections and parameters)."""
    return _hydroarm.info(os.fspath(path))


@dataclass
class ScalarVariable:
    """One variable of a modelDescription.xml (fmpy's attribute names)."""

    name: str
    valueReference: int
    causality: str
    variability: str
    type: str
    description: Optional[str] = None
    start: Any = None
    min: Any = None
    max: Any = None
    unit: Optional[str] = None
    declaredType: Optional[str] = None


@dataclass
class ModelDescription:
    """An FMU's modelDescription.xml, checked as the master checks it before loading."""

    fmiVersion: str
    modelName: str
    guid: str
    description: Optional[str] = None
    author: Optional[str] = None
    version: Optional[str] = None
    generationTool: Optional[str] = None
    generationDateAndTime: Optional[str] = None
    variableNamingConvention: Optional[str] = None
    coSimulation: Optional[Dict[str, Any]] = None
    modelExchange: Optional[str] = None
    defaultExperiment: Optional[Dict[str, Optional[float]]] = None
    modelVariables: List[ScalarVariable] = field(default_factory=list)

    def variable(self, name: str) -> ScalarVariable:
        """The variable called ``name`` (KeyError if there is none)."""
        for v in self.modelVariables:
            if v.name == name:
                return v
        raise KeyError(name)


def read_model_description(path: PathLike) -> ModelDescription:
    """Reads and checks the modelDescription.xml of an ``.fmu`` (raises :class:`FmuError`
    with the CLI's message if the FMU is unreadable or its description has errors)."""
    d = _hydroarm.model_description(os.fspath(path))
    variables = [ScalarVariable(**v) for v in d.pop("modelVariables")]
    return ModelDescription(modelVariables=variables, **d)


def grid(axes: Mapping[str, Iterable[Any]]) -> List[Dict[str, Any]]:
    """Every combination of the axes' values, the last axis varying fastest (the order of
    ``orchestrator sweep --grid``)."""
    names = list(axes)
    return [dict(zip(names, combo)) for combo in itertools.product(*(list(axes[n]) for n in names))]


def _unique_columns(declared: List[str]) -> None:
    """A DataFrame's columns, each once: ``to_dict`` keeps only the last of two alike."""
    twice = next((n for n in declared if declared.count(n) > 1), None)
    if twice is not None:
        raise _build_error(f"parameter_sets: the column `{twice}` appears twice")


def _sets(parameter_sets: Any) -> Tuple[List[str], List[Dict[str, Any]]]:
    """Parameter sets as a list of dicts with the same keys, from a list of dicts, a mapping of
    columns, or a pandas DataFrame."""
    # A DataFrame or a mapping of columns names its parameters even when it has no rows.
    declared: Optional[List[str]] = None
    if hasattr(parameter_sets, "to_dict") and hasattr(parameter_sets, "columns"):
        declared = [str(c) for c in parameter_sets.columns]
        _unique_columns(declared)
        sets = parameter_sets.to_dict("records")
    elif isinstance(parameter_sets, Mapping):
        declared = list(parameter_sets)
        columns = [list(parameter_sets[n]) for n in declared]
        if len({len(c) for c in columns}) > 1:
            raise _build_error("parameter_sets: every column must have the same number of values")
        sets = [dict(zip(declared, row)) for row in zip(*columns)]
    else:
        if isinstance(parameter_sets, (str, bytes)) or not hasattr(parameter_sets, "__iter__"):
            raise _build_error(f"parameter_sets {parameter_sets!r}: expected a list of dicts, a mapping of columns or a DataFrame")
        sets = []
        for k, s in enumerate(parameter_sets):
            if not isinstance(s, Mapping):
                raise _build_error(f"parameter set {k} {s!r}: expected a mapping {{'instance.variable': value}}")
            sets.append(dict(s))
    names = list(sets[0]) if sets else (declared or [])
    for k, s in enumerate(sets):
        if list(s) != names:
            raise _build_error(
                f"parameter set {k} has the parameters {list(s)}, but set 0 has {names}: every set must name the same parameters in the same order"
            )
    return names, sets


_TABLE_TYPES = ("pandas", "arrow", "records")


def _check_table_type(output: Any) -> None:
    """Before a sweep runs: a bad ``output`` found after it would lose every row."""
    if output not in _TABLE_TYPES:
        raise _build_error(f"output `{output}`: expected one of {', '.join(_TABLE_TYPES)}")


def _table(
    names: List[str],
    sets: List[Dict[str, Any]],
    labels: List[str],
    rows: List[Tuple[int, str, List[float], float, str]],
    output: str,
) -> Any:
    _check_table_type(output)
    columns: Dict[str, list] = {"run": [r[0] for r in rows]}
    for name in names:
        columns[name] = [sets[r[0]][name] for r in rows]
    columns["status"] = [r[1] for r in rows]
    for k, label in enumerate(labels):
        columns[label] = [r[2][k] for r in rows]
    columns["seconds"] = [r[3] for r in rows]
    columns["error"] = [r[4] for r in rows]
    if output == "records":
        return [dict(zip(columns, values)) for values in zip(*columns.values())]
    # The columns' types are fixed, not inferred from the values, so that a sweep with no rows
    # (no sets, or every set already done) has the same schema as any other.
    if output == "arrow":
        import pyarrow

        def arrow_type(name: str) -> Any:
            if name == "run":
                return pyarrow.int64()
            if name in ("status", "error"):
                return pyarrow.string()
            if name in labels or name == "seconds" or not columns[name]:
                return pyarrow.float64()
            try:
                return pyarrow.array(columns[name]).type
            except (pyarrow.ArrowInvalid, pyarrow.ArrowTypeError, TypeError):
                # Values of no one Arrow type (1.0 and "2"): the texts the runs were given, so
                # that the rows of a finished sweep are not lost to the table's construction.
                columns[name] = [_text(v) for v in columns[name]]
                return pyarrow.string()

        schema = pyarrow.schema([(name, arrow_type(name)) for name in columns])
        return pyarrow.table(columns, schema=schema)
    import pandas

    frame = pandas.DataFrame(columns)
    frame["run"] = frame["run"].astype("int64")
    for label in [*labels, "seconds"]:
        frame[label] = frame[label].astype("float64")
    for name in names:
        if not columns[name]:
            frame[name] = frame[name].astype("float64")
    if not rows:
        text = pandas.Series(["text"]).dtype
        for name in ("status", "error"):
            frame[name] = frame[name].astype(text)
    return frame


def _jobs(jobs: Any, what: str = "jobs") -> Optional[int]:
    """``jobs`` checked: None (every core) or a whole number of at least 1."""
    if jobs is None:
        return None
    if isinstance(jobs, (bool, np.bool_)) or not isinstance(jobs, (int, np.integer)) or jobs < 1:
        raise _build_error(f"{what} {jobs!r}: must be None (one worker thread per core) or a whole number of at least 1")
    return int(jobs)


def _sweep_rows(
    system: System,
    names: List[str],
    sets: List[Dict[str, Any]],
    metrics: Sequence[str],
    *,
    indices: Optional[List[int]] = None,
    jobs: Optional[int] = None,
    reuse: bool = True,
    start_time: Optional[float] = None,
    stop_time: Optional[float] = None,
    step_size: Optional[float] = None,
    algorithm: Optional[str] = None,
    tolerance: Optional[float] = None,
    check_only: bool = False,
    isolate: Union[None, str, Sequence[str]] = None,
    remote: Optional[Mapping[str, str]] = None,
    call_timeout: Optional[float] = None,
    token: Union[None, str, bytes] = None,
) -> Tuple[List[str], List[Tuple[int, str, List[float], float, str]]]:
    jobs = _jobs(jobs)
    texts = [[(n, _text(s[n])) for n in names] for s in sets]
    timing = _timing(system, start_time, stop_time, step_size, algorithm, tolerance)
    return _hydroarm.sweep(
        system._compiled(),
        system._base(),
        texts,
        _names("metrics", metrics) or [],
        # The pool never starts more threads than there are sets, so a larger number (2**64,
        # which the native side's usize cannot hold) means the same.
        jobs=0 if jobs is None else min(jobs, max(1, len(sets))),
        reuse=reuse,
        **timing,
        indices=indices,
        check_only=check_only,
        **_hosting(isolate, remote, call_timeout, token),
    )


def sweep(
    system: Union[System, PathLike],
    parameter_sets: Any,
    metrics: Sequence[str] = (),
    jobs: Optional[int] = None,
    *,
    stop_time: Optional[float] = None,
    step_size: Optional[float] = None,
    algorithm: Optional[str] = None,
    start_time: Optional[float] = None,
    tolerance: Optional[float] = None,
    reuse: bool = True,
    output: str = "pandas",
    isolate: Union[None, str, Sequence[str]] = None,
    remote: Optional[Mapping[str, str]] = None,
    call_timeout: Optional[float] = None,
    token: Union[None, str, bytes] = None,
) -> Any:
    """Runs ``system`` once per parameter set, in parallel, and returns one row per run.

    ``parameter_sets``: a list of dicts ``{'instance.variable': value}`` (all with the same keys;
    :func:`grid` makes a product), a mapping of columns, or a pandas DataFrame. ``metrics``:
    reductions of a variable over the run, ``max_abs(controller.error[1])``, ``rms(x)``,
    ``final(x)`` etc. (as ``orchestrator sweep --metric``). ``jobs``: worker threads, None
    (the default: one per core) or a whole number of at least 1 (anything else is a
    :class:`BuildError`). ``reuse``: run a worker's next set on its last instances after ``fmi2Reset``.
    ``isolate``, ``remote``, ``call_timeout`` and ``token`` place components as for
    :func:`simulate`, in every run: an FMU that crashes or hangs there fails its run (a
    ``failed`` row), not the sweep.

    Returns (``output='pandas'``) a DataFrame with the columns of ``orchestrator sweep``'s
    summary: ``run``, one per parameter, ``status`` (``ok``, ``terminated``, ``failed``), one
    per metric (NaN for a failed run), ``seconds`` and ``error``; rows in the sets' order. A
    failing run is a row, not an exception. ``output='arrow'`` gives a pyarrow Table,
    ``'records'`` a list of dicts. A sweep with no sets has the same columns and types, its
    parameter columns float64.

    Ctrl-C starts no further run and stops the ones under way after their current step, then
    raises ``KeyboardInterrupt`` carrying the rows of the runs that finished before it as
    ``error.result`` (the table this function would have returned, without the other sets'
    rows), as ``orchestrator sweep`` keeps them in its summary for ``--resume``.
    """
    _check_table_type(output)
    system = _system(system)
    names, sets = _sets(parameter_sets)
    try:
        labels, rows = _sweep_rows(
            system,
            names,
            sets,
            metrics,
            jobs=jobs,
            reuse=reuse,
            start_time=start_time,
            stop_time=stop_time,
            step_size=step_size,
            algorithm=algorithm,
            tolerance=tolerance,
            isolate=isolate,
            remote=remote,
            call_timeout=call_timeout,
            token=token,
        )
    except KeyboardInterrupt as error:
        partial = getattr(error, "_partial", None)
        if partial is not None:
            del error._partial
            error.result = _table(names, sets, partial[0], partial[1], output)
        raise
    return _table(names, sets, labels, rows, output)


def __getattr__(name: str) -> Any:
    # `hydroarm.dask` without an explicit import; it needs no Dask until a sweep is run.
    if name == "dask":
        import importlib

        return importlib.import_module(".dask", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
