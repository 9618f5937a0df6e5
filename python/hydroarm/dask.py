"""Parameter sweeps on a Dask cluster: :func:`sweep`.

The system travels to the workers once per sweep (the ``.ssp`` archive or ``.fmu`` it was
loaded from, or the FMUs of a System built in code) as the result of a task of its own, not
scattered: the scheduler keeps that task, so when a worker dies (an FMU crashed its process)
the system is recomputed where it is needed instead of being lost with every task that needs
it. Each worker process unpacks it once and keeps it for every chunk it runs. A chunk of
parameter sets runs through the same machinery as :func:`hydroarm.sweep` (the orchestrator's
sweep worker pool, inside the worker process, with the GIL released). The chunks' rows are
gathered into one table equal to the local sweep's, ``seconds`` aside. A run that fails is a
row with status ``failed``, as locally. The sets of a chunk whose worker died while running it
(``KilledWorker``) are run again after the other chunks, one set per task and one task at a
time, so that only the sets that kill their worker become ``failed`` rows. A chunk whose task
fails otherwise (the package is missing there) gives rows ``failed`` with the task's error, and
the other chunks still count.

On several machines (every machine with the same Python and ``pip install hydroarm``)::

    dask scheduler                              # on one machine: prints tcp://HOST:8786
    dask worker tcp://HOST:8786 --nworkers 1 --nthreads 4   # on every machine

    from distributed import Client
    table = hydroarm.dask.sweep(Client("tcp://HOST:8786"), "paper.ssp", sets, metrics=[...])
"""

from __future__ import annotations

import atexit
import hashlib
import math
import os
import shutil
import tempfile
import threading
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import System, _build_error, _check_table_type, _hydroarm, _jobs, _names, _sets, _sweep_rows, _system, _table

__all__ = ["sweep"]

Row = Tuple[int, str, List[float], float, str]


def _payload(system: System) -> Dict[str, Any]:
    """What a worker needs to rebuild ``system``: file bytes, names and start values."""
    values = system.start_values
    if system.path is not None:
        path = system.path
        if os.path.isdir(path) or not path.lower().endswith((".ssp", ".fmu")):
            raise _build_error(
                f"{path}: a Dask sweep ships the system as one file; give an .ssp archive or an .fmu"
            )
        with open(path, "rb") as f:
            data = f.read()
        files = {os.path.basename(path): data}
        recipe: Dict[str, Any] = {"kind": "file", "file": os.path.basename(path)}
    else:
        files = {}
        components = []
        names_of: Dict[str, str] = {}
        for name, source, decimation in system._components:
            real = os.path.realpath(source)
            if real not in names_of:
                stem = os.path.basename(source)
                # Another file of the same name gets a prefix that no file shipped has yet (a
                # prefix from the count alone could land on a later file's own name).
                unique, k = stem, 1
                while unique in files:
                    unique, k = f"{k}_{stem}", k + 1
                with open(source, "rb") as f:
                    files[unique] = f.read()
                names_of[real] = unique
            components.append((name, names_of[real], decimation))
        recipe = {
            "kind": "code",
            "name": system.name,
            "components": components,
            "connections": list(system._connections),
            "experiment": (system.start_time, system.stop_time, system.step_size, system.algorithm),
        }
    digest = hashlib.sha256()
    for name in sorted(files):
        digest.update(name.encode())
        digest.update(hashlib.sha256(files[name]).digest())
    digest.update(repr(sorted(recipe.items())).encode())
    digest.update(repr(sorted((k, repr(v)) for k, v in values.items())).encode())
    return {"digest": digest.hexdigest(), "files": files, "recipe": recipe, "values": values}


# On a worker: the systems unpacked so far, by payload digest (one unpacking per process).
_SYSTEMS: Dict[str, System] = {}
_LOCK = threading.Lock()


def _remove(path: str) -> None:
    shutil.rmtree(path, ignore_errors=True)


def _worker_system(payload: Dict[str, Any]) -> System:
    with _LOCK:
        system = _SYSTEMS.get(payload["digest"])
        if system is not None:
            return system
        directory = tempfile.mkdtemp(prefix="hydroarm-dask-")
        atexit.register(_remove, directory)
        for name, data in payload["files"].items():
            with open(os.path.join(directory, name), "wb") as f:
                f.write(data)
        recipe = payload["recipe"]
        if recipe["kind"] == "file":
            system = System.load(os.path.join(directory, recipe["file"]))
        else:
            start, stop, step, algorithm = recipe["experiment"]
            system = System(recipe["name"], start_time=start, stop_time=stop, step_size=step, algorithm=algorithm)
            for name, file, decimation in recipe["components"]:
                system.add_component(name, os.path.join(directory, file), decimation)
            for source, target in recipe["connections"]:
                system.connect(source, target)
        system.set(payload["values"])
        _SYSTEMS[payload["digest"]] = system
        return system


def _identity(payload: Dict[str, Any]) -> Dict[str, Any]:
    """The task whose result is the payload on the workers (recomputed if a worker dies)."""
    return payload


_DIED = "the worker process died while running this set (the FMU crashed the process)"


def _run_chunk(
    payload: Dict[str, Any],
    indices: List[int],
    names: List[str],
    sets: List[Dict[str, Any]],
    metrics: List[str],
    options: Dict[str, Any],
) -> List[Row]:
    """One task: the sets ``indices`` on this worker, rows in the indices' order."""
    system = _worker_system(payload)
    _, rows = _sweep_rows(system, names, sets, metrics, indices=indices, **options)
    return rows


def sweep(
    client: Any,
    system: Any,
    parameter_sets: Any,
    metrics: Sequence[str] = (),
    *,
    chunk_size: Optional[int] = None,
    jobs_per_task: int = 1,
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
    """:func:`hydroarm.sweep` on the workers of ``client`` (a ``distributed.Client``).

    ``system``: a :class:`hydroarm.System` or a path to an ``.ssp`` / ``.fmu``.
    ``chunk_size``: parameter sets per task (default: about four tasks per worker thread, so the
    cluster stays busy to the end). ``jobs_per_task``: the sweep threads a task uses (default 1:
    Dask's worker threads are the parallelism). The other arguments are those of
    :func:`hydroarm.sweep`; the result has its columns and its rows in the sets' order.
    """
    _check_table_type(output)
    system = _system(system)
    names, sets = _sets(parameter_sets)
    labels = _hydroarm.metric_labels(_names("metrics", metrics) or [])
    options = {
        "jobs": _jobs(jobs_per_task, "jobs_per_task"),
        "reuse": reuse,
        "start_time": start_time,
        "stop_time": stop_time,
        "step_size": step_size,
        "algorithm": algorithm,
        "tolerance": tolerance,
        # Hosts on the workers: a crashing FMU then fails its row, not the worker.
        "isolate": isolate,
        "remote": remote,
        "call_timeout": call_timeout,
        "token": token,
    }
    if not sets:
        return _table(names, sets, labels, [], output)
    if not (callable(getattr(client, "submit", None)) and callable(getattr(client, "nthreads", None))):
        raise _build_error(f"client {client!r}: expected a distributed.Client")
    if chunk_size is None:
        threads = max(1, sum(client.nthreads().values()))
        chunk_size = max(1, math.ceil(len(sets) / (4 * threads)))
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise _build_error(f"chunk_size {chunk_size!r}: must be a whole number of at least 1")
    chunk_size = int(chunk_size)
    # As hydroarm.sweep does before it runs anything: a misspelt parameter or metric would fail
    # every run, so it is the sweep's BuildError here, not a table of failed rows.
    _sweep_rows(system, names, sets[:1], metrics, check_only=True, **options)
    from distributed import KilledWorker, as_completed, wait

    # A task, not client.scatter: scattered data that dies with a worker cannot be recovered,
    # and every task depending on it is cancelled; a task's result is recomputed.
    shipped = client.submit(_identity, _payload(system), pure=False)
    metric_texts = _names("metrics", metrics) or []

    def submit(chunk: List[int]) -> Any:
        # retries=0: a task that raises is not run again (a failed run is a row, not an
        # exception); a task whose worker dies is retried by the scheduler up to its
        # `distributed.scheduler.allowed-failures`, then fails with KilledWorker.
        return client.submit(
            _run_chunk, shipped, chunk, names, [sets[i] for i in chunk], metric_texts, options,
            pure=False, retries=0,
        )

    def failed(chunk: List[int], message: str) -> List[Row]:
        return [(i, "failed", [math.nan] * len(labels), 0.0, message) for i in chunk]

    # The tasks not yet gathered, with their sets.
    open_chunks: Dict[Any, List[int]] = {}
    for k in range(0, len(sets), chunk_size):
        chunk = list(range(k, min(k + chunk_size, len(sets))))
        open_chunks[submit(chunk)] = chunk
    rows: List[Row] = []
    # The sets of the chunks that died with their workers. Dask counts a worker's death against
    # every task assigned to that worker, queued ones too, so an innocent chunk may fail with
    # KilledWorker beside the one that crashed: which set kills its worker is known only when
    # each runs alone, one at a time, after every chunk.
    suspects: List[int] = []

    def gather(future: Any, chunk: List[int]) -> Optional[BaseException]:
        try:
            rows.extend(future.result())
        except KilledWorker as error:
            return error
        except Exception as error:  # the task failed as a whole: its runs are failed rows
            rows.extend(failed(chunk, f"the Dask task failed: {type(error).__name__}: {error}"))
        finally:
            # Gathered: released at once, so that a worker dying later (another set crashing
            # it) does not make the scheduler run this chunk again.
            future.release()
        return None

    try:
        for future in as_completed(list(open_chunks)):
            chunk = open_chunks.pop(future)
            if gather(future, chunk) is not None:
                suspects.extend(chunk)
        for i in sorted(suspects):
            single = submit([i])
            open_chunks[single] = [i]
            wait([single])
            if gather(single, open_chunks.pop(single)) is not None:
                rows.extend(failed([i], _DIED))
    finally:
        client.cancel(list(open_chunks) + [shipped])
    rows.sort(key=lambda r: r[0])
    return _table(names, sets, labels, rows, output)
