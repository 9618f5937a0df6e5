"""The Python package `hydroarm` (python/, PyO3 + maturin), installed into the test venv by
`cargo xtask pytest` / `cargo xtask test` (which build the wheel first).

Every run is compared with the CLI on the same system: `hydroarm.simulate` must give the CSV of
`orchestrator run` bit for bit, a System built in code the SSP's run, `hydroarm.info` the text of
`orchestrator info`, an error the CLI's message (and exit code) as the right exception, and
`hydroarm.sweep` the summary of `orchestrator sweep`. Ctrl-C during a run must arrive as
KeyboardInterrupt within a second or two, and the GIL must be free while a run steps.
"""

import csv
import os
import pickle
import re
import signal
import subprocess
import sys
import threading
import time

import fmpy
import numpy as np
import pandas as pd
import pytest

import hydroarm
from conftest import ABORT, FMU_DIR, HANG

# More actions of the misbehaving FMU (orchestrator/tests/c_fmu/misbehave.c).
EXIT, CRASH = 2, 4

STOP = 0.5
TMP_ARCHIVE = re.compile(r"/tmp/hydroarm-(ssp|fmu)-[A-Za-z0-9]+")


def cli_csv(orchestrator, system, tmp_path, *args):
    out = tmp_path / "cli.csv"
    if out.exists():
        out.unlink()
    subprocess.run([str(orchestrator), "run", str(system), "-o", str(out), "-q", *args], check=True)
    return out


def read_csv(path):
    """{column: float64 array}, every number parsed back exactly (Python's float())."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: np.array([float(r[k]) for r in body]) for k, name in enumerate(header)}


def assert_same_as_csv(result, path):
    expected = read_csv(path)
    assert list(result.dtype.names) == list(expected), "columns differ from the CLI's CSV"
    for name, column in expected.items():
        got = result[name]
        assert got.shape == column.shape, name
        # Bit for bit (NaN equal to NaN).
        assert np.array_equal(got.view(np.uint64), column.view(np.uint64)), f"{name} differs from the CLI"


def test_simulate_ssp_equals_cli(orchestrator, paper_ssp, tmp_path):
    result = hydroarm.simulate(paper_ssp, stop_time=STOP)
    assert isinstance(result, np.ndarray) and result.dtype.names[0] == "time"
    assert len(result) == round(STOP / 0.002) + 1
    assert "plant.joint[1].q" in result.dtype.names
    assert_same_as_csv(result, cli_csv(orchestrator, paper_ssp, tmp_path, "--stop-time", str(STOP)))


def test_without_a_step_size_simulate_takes_fmpys_default_grid(victim_fmu, tmp_path):
    """An FMU whose DefaultExperiment has no stepSize: hydroarm.simulate and fmpy.simulate_fmu
    both take fmpy's automatic interval (2 ms for its 1 s) and give the same time grid and outputs."""
    import zipfile
    nostep = tmp_path / "nostep.fmu"
    with zipfile.ZipFile(victim_fmu) as source, zipfile.ZipFile(nostep, "w") as target:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                assert 'stepSize="0.001"' in text
                data = text.replace(' stepSize="0.001"', "").encode()
            target.writestr(item, data)
    ours = hydroarm.simulate(str(nostep))
    theirs = fmpy.simulate_fmu(str(nostep), fmi_type="CoSimulation")
    assert len(ours) == 501 == len(theirs)
    assert np.array_equal(ours["time"], theirs["time"])
    assert np.array_equal(ours["nostep.steps"], theirs["steps"])
    assert ours["nostep.steps"][-1] == 500


def test_simulate_options_equal_cli(orchestrator, paper_ssp, tmp_path):
    result = hydroarm.simulate(
        str(paper_ssp),
        stop_time=0.3,
        step_size=0.001,
        algorithm="jacobi",
        start_values={"plant.payload.m": 2.5, "controller.mu[2]": 30.0},
        output=["plant.joint[*].q", "controller.error[2]"],
        record_every=3,
    )
    path = cli_csv(
        orchestrator, paper_ssp, tmp_path,
        "--stop-time", "0.3", "--step", "0.001", "--algorithm", "jacobi",
        "--param", "plant.payload.m=2.5", "--param", "controller.mu[2]=30.0",
        "--record", "plant.joint[*].q", "--record", "controller.error[2]", "--record-every", "3",
    )
    assert_same_as_csv(result, path)


def test_simulate_single_fmu_equals_cli(orchestrator, plant_fmu, tmp_path):
    result = hydroarm.simulate(plant_fmu, stop_time=0.1, step_size=0.001)
    assert_same_as_csv(result, cli_csv(orchestrator, plant_fmu, tmp_path, "--stop-time", "0.1", "--step", "0.001"))


def paper_in_code(plant_fmu, controller_fmu):
    loaded = hydroarm.System.load(plant_fmu.parent / "paper.ssp")
    system = hydroarm.System("paper", step_size=0.002, stop_time=2.6, algorithm="gauss-seidel")
    system.add_component("controller", controller_fmu).add_component("plant", plant_fmu)
    for source, target in loaded.connections:
        system.connect(source, target)
    assert loaded.components == ["controller", "plant"]
    return system


def test_system_in_code_equals_ssp(paper_ssp, plant_fmu, controller_fmu):
    system = paper_in_code(plant_fmu, controller_fmu)
    assert system.connections == [
        ("plant.joint[1].q", "controller.joint[1].q"),
        ("plant.joint[2].q", "controller.joint[2].q"),
        ("controller.valve[1].u", "plant.valve[1].u"),
        ("controller.valve[2].u", "plant.valve[2].u"),
    ]
    from_code = system.simulate(stop_time=STOP)
    from_ssp = hydroarm.simulate(paper_ssp, stop_time=STOP)
    assert from_code.dtype == from_ssp.dtype
    assert from_code.tobytes() == from_ssp.tobytes()
    # Values set on the system equal start values given to the run.
    system.set("plant.payload.m", 5.0)
    a = system.simulate(stop_time=0.2)
    b = hydroarm.simulate(paper_ssp, stop_time=0.2, start_values={"plant.payload.m": 5.0})
    assert a.tobytes() == b.tobytes()
    assert a.tobytes() != hydroarm.simulate(paper_ssp, stop_time=0.2).tobytes()


@pytest.mark.parametrize("which", ["plant", "controller", "ssp"])
def test_info_equals_cli(orchestrator, plant_fmu, controller_fmu, paper_ssp, which):
    path = {"plant": plant_fmu, "controller": controller_fmu, "ssp": paper_ssp}[which]
    cli = subprocess.run([str(orchestrator), "info", str(path)], check=True, capture_output=True, text=True).stdout
    assert hydroarm.info(path) == cli


def test_read_model_description_equals_fmpy(any_fmu):
    ours = hydroarm.read_model_description(any_fmu)
    theirs = fmpy.read_model_description(str(any_fmu))
    assert ours.fmiVersion == theirs.fmiVersion == "2.0"
    assert ours.guid == theirs.guid
    assert ours.modelName == theirs.modelName
    assert ours.coSimulation["modelIdentifier"] == theirs.coSimulation.modelIdentifier
    assert ours.defaultExperiment["stepSize"] == float(theirs.defaultExperiment.stepSize)
    assert [v.name for v in ours.modelVariables] == [v.name for v in theirs.modelVariables]
    for a, b in zip(ours.modelVariables, theirs.modelVariables):
        assert (a.valueReference, a.causality, a.variability, a.type) == (b.valueReference, b.causality, b.variability, b.type), a.name
        if a.type == "Real" and b.start is not None:
            assert a.start == float(b.start), a.name
        if b.unit is not None:
            assert a.unit == b.unit, a.name
    assert ours.variable(ours.modelVariables[0].name) is ours.modelVariables[0]


ERRORS = [
    # (start values or options, exception, exit code)
    ({"start_values": {"plant.nope": 1.0}}, hydroarm.BuildError, 2),
    ({"start_values": {"controller.mu[1]": -1.0}}, hydroarm.BuildError, 2),  # refused start value
    ({"step_size": 0.003}, hydroarm.BuildError, 2),  # not an integer number of steps
    ({"output": ["plant.nothing*"]}, hydroarm.BuildError, 2),
    ({"start_values": {"plant.valve.x_vmax": 1e300}}, hydroarm.StepError, 3),  # the plant's integrator fails
    ({"start_values": {"plant.valve.delta_reg": 0.0}}, hydroarm.StepError, 3),
]


def cli_args(options):
    args = []
    for name, value in options.get("start_values", {}).items():
        args += ["--param", f"{name}={hydroarm._hydroarm.number_text(value)}"]
    if "step_size" in options:
        args += ["--step", hydroarm._hydroarm.number_text(options["step_size"])]
    for pattern in options.get("output", []):
        args += ["--record", pattern]
    return args


def cli_error(orchestrator, path, args, tmp_path):
    run = subprocess.run(
        [str(orchestrator), "run", str(path), "-q", "-o", str(tmp_path / "e.csv"), *args],
        capture_output=True, text=True,
    )
    lines = [line for line in run.stderr.splitlines() if line.startswith("error: ")]
    assert run.returncode != 0 and lines, run.stderr
    return run.returncode, lines[0][len("error: "):]


@pytest.mark.parametrize("options,exception,code", ERRORS)
def test_errors_are_exceptions_with_the_cli_message(orchestrator, paper_ssp, tmp_path, options, exception, code):
    cli_code, cli_message = cli_error(orchestrator, paper_ssp, ["--stop-time", "0.1", *cli_args(options)], tmp_path)
    with pytest.raises(exception) as caught:
        hydroarm.simulate(paper_ssp, stop_time=0.1, **options)
    assert isinstance(caught.value, hydroarm.HydroarmError)
    assert caught.value.exit_code == cli_code == code
    assert TMP_ARCHIVE.sub("TMP", str(caught.value)) == TMP_ARCHIVE.sub("TMP", cli_message)


def test_fmu_errors(orchestrator, tmp_path):
    broken = tmp_path / "broken.fmu"
    broken.write_bytes(b"not a zip archive")
    code, message = cli_error(orchestrator, broken, [], tmp_path)
    for call in (hydroarm.simulate, hydroarm.read_model_description, hydroarm.info):
        with pytest.raises(hydroarm.FmuError) as caught:
            call(broken)
        assert str(caught.value) == message
        assert caught.value.exit_code == code == 2
    with pytest.raises(hydroarm.BuildError):
        hydroarm.simulate(tmp_path / "missing.ssp")
    # The same FMU error class however the FMU is reached: a component of a system built in
    # code (BuildError before), and a sweep.
    with pytest.raises(hydroarm.FmuError, match="component `b`") as caught:
        hydroarm.System("s", stop_time=0.1).add_component("b", broken).simulate()
    assert caught.value.exit_code == 2
    with pytest.raises(hydroarm.FmuError):
        hydroarm.sweep(broken, [{"broken.k": 1.0}])


def test_system_in_code_errors(plant_fmu, controller_fmu):
    system = paper_in_code(plant_fmu, controller_fmu).connect("plant.joint[1].q", "controller.nope")
    with pytest.raises(hydroarm.BuildError, match="nope"):
        system.simulate(stop_time=0.1)
    with pytest.raises(hydroarm.BuildError, match="unknown algorithm"):
        paper_in_code(plant_fmu, controller_fmu).simulate(stop_time=0.1, algorithm="newton")


# Simulated seconds: far longer than the test waits on any machine (500 s took as little as 0.5 s of
# stepping on an idle one, and the interrupt then arrived after the run).
LONG = 50000.0


def test_ctrl_c_interrupts_a_run(paper_ssp):
    sent = []

    def interrupt():
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(0.5, interrupt)
    started = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as caught:
            hydroarm.simulate(paper_ssp, stop_time=LONG, output=["plant.joint[1].q"])
    finally:
        # A run that ended before the timer must not leave a SIGINT for pytest itself.
        timer.cancel()
    arrived = time.perf_counter()
    timer.join()
    assert sent, "the timer never fired"
    assert arrived - sent[0] < 1.5, f"KeyboardInterrupt took {arrived - sent[0]:.2f} s"
    assert arrived - started < 3.0
    # The rows completed before the interrupt go with it: exactly a run stopped there. (They
    # were dropped: the interrupt carried nothing, though a StepError carried its rows.)
    partial = caught.value.result
    assert len(partial) > 100 and partial["time"][0] == 0.0
    again = hydroarm.simulate(paper_ssp, stop_time=float(partial["time"][-1]), output=["plant.joint[1].q"])
    assert np.array_equal(partial, again)
    # The master is usable afterwards.
    assert len(hydroarm.simulate(paper_ssp, stop_time=0.1)) == 51


def test_a_second_ctrl_c_escapes_a_hung_fmu_call(victim_fmu):
    """The first Ctrl-C asks the run to stop after its step, which a hung FMU call never ends; the
    second raises KeyboardInterrupt at once (as the CLI's second Ctrl-C exits)."""
    child = subprocess.Popen(
        [sys.executable, "-c", (
            "import sys, hydroarm\n"
            "print('running', flush=True)\n"
            "try:\n"
            f"    hydroarm.simulate(sys.argv[1], start_values={{'victim.action': {HANG}, 'victim.act_at': 3}})\n"
            "except KeyboardInterrupt:\n"
            "    print('interrupted', flush=True)\n"
        ), str(victim_fmu)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        assert child.stdout.readline() == "running\n"
        time.sleep(1.0)  # in the hung third step by now
        child.send_signal(signal.SIGINT)
        time.sleep(1.0)
        assert child.poll() is None, "the first Ctrl-C cannot end a hung step: the run must still wait"
        second = time.perf_counter()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=10)
        took = time.perf_counter() - second
    finally:
        child.kill()
        child.wait()
    assert out == "interrupted\n", (out, err)
    assert child.returncode == 0, err
    assert took < 3.0, f"the second Ctrl-C took {took:.2f} s to end the call"


def test_gil_is_released_while_a_run_steps(paper_ssp):
    done = threading.Event()
    result = {}

    def run():
        result["r"] = hydroarm.simulate(paper_ssp, stop_time=10.0)
        done.set()

    worker = threading.Thread(target=run)
    worker.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    assert len(result["r"]) == 5001
    # A run of a few hundred ms blocks nothing: the main thread keeps going (sleep(1 ms) loops).
    assert ticks > 10, ticks


def test_gil_is_released_while_a_large_model_description_is_read(tmp_path):
    """Reading an FMU of 200,000 variables takes a second or so; other threads run meanwhile
    (it held the GIL and froze the interpreter)."""
    import zipfile

    variables = "".join(
        f'<ScalarVariable name="p{k}" valueReference="{k}" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>'
        for k in range(200_000)
    )
    text = (
        '<?xml version="1.0" encoding="UTF-8"?><fmiModelDescription fmiVersion="2.0" modelName="big" '
        'guid="{big}"><CoSimulation modelIdentifier="big"/><ModelVariables>' + variables +
        "</ModelVariables><ModelStructure/></fmiModelDescription>"
    )
    fmu = tmp_path / "big.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", text)
    done = threading.Event()
    result = {}

    def read():
        result["md"] = hydroarm.read_model_description(fmu)
        done.set()

    worker = threading.Thread(target=read)
    started = time.perf_counter()
    worker.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    took = time.perf_counter() - started
    assert len(result["md"].modelVariables) == 200_000
    assert ticks > 10 and ticks > took * 100, (ticks, took)


SWEEP_AXES = {
    "plant.payload.m": [0.0, 5.0],
    # -1 is below the variable's min = 0: those runs fail and are rows with status `failed`.
    "controller.mu[2]": [16.91308817301156, 33.82617634602312, -1.0],
}
SWEEP_METRICS = [
    "max_abs(controller.error[2])",
    "rms(controller.error[1])",
    "integral(plant.joint[2].q)",
    "final(plant.joint[2].q)",
]
SWEEP_STOP = 0.2


def cli_sweep(orchestrator, paper_ssp, tmp_path):
    """The summary rows of `orchestrator sweep` over SWEEP_AXES, sorted by run, as text."""
    summary = tmp_path / "cli_summary.csv"
    command = [str(orchestrator), "sweep", str(paper_ssp), "--stop-time", str(SWEEP_STOP), "--jobs", "2", "--quiet"]
    for name, values in SWEEP_AXES.items():
        command += ["--grid", f"{name}={','.join(hydroarm._hydroarm.number_text(v) for v in values)}"]
    command += [a for m in SWEEP_METRICS for a in ("--metric", m)]
    command += ["--output", str(summary)]
    run = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert run.returncode == 3 and "2 of 6 runs failed" in run.stderr, run.stderr
    with open(summary, newline="") as f:
        return sorted(csv.DictReader(f), key=lambda r: int(r["run"]))


def bits(x):
    return np.float64(x).view(np.uint64)


def assert_table_equals_summary(frame, rows, compare_seconds=False):
    columns = ["run", *SWEEP_AXES, "status", *SWEEP_METRICS, "seconds", "error"]
    assert list(frame.columns) == columns
    assert len(frame) == len(rows)
    for k, row in enumerate(rows):
        got = frame.iloc[k]
        assert int(got["run"]) == int(row["run"]) == k
        for name in SWEEP_AXES:
            assert float(got[name]) == float(row[name]), (k, name)
        assert got["status"] == row["status"], k
        for metric in SWEEP_METRICS:
            assert bits(got[metric]) == bits(float(row[metric])), (k, metric, got[metric], row[metric])
        assert TMP_ARCHIVE.sub("TMP", got["error"]) == TMP_ARCHIVE.sub("TMP", row["error"]), k
        assert got["seconds"] > 0
    assert list(frame["status"]) == ["ok", "ok", "failed", "ok", "ok", "failed"]


@pytest.fixture(scope="module")
def local_sweep(paper_ssp):
    return hydroarm.sweep(paper_ssp, hydroarm.grid(SWEEP_AXES), metrics=SWEEP_METRICS, jobs=2, stop_time=SWEEP_STOP)


def test_sweep_equals_the_cli_summary(orchestrator, paper_ssp, tmp_path, local_sweep):
    assert isinstance(local_sweep, pd.DataFrame)
    rows = cli_sweep(orchestrator, paper_ssp, tmp_path)
    assert_table_equals_summary(local_sweep, rows)
    assert "controller.mu[2] = -1 refused" in local_sweep["error"][2]


def test_sweep_options_give_the_same_table(paper_ssp, plant_fmu, controller_fmu, local_sweep):
    same = ["run", *SWEEP_AXES, "status", *SWEEP_METRICS, "error"]
    one_job = hydroarm.sweep(paper_ssp, hydroarm.grid(SWEEP_AXES), SWEEP_METRICS, jobs=1, stop_time=SWEEP_STOP, reuse=False)
    pd.testing.assert_frame_equal(one_job[same], local_sweep[same])
    # From a System built in code, and from columns instead of a list of sets.
    columns = {name: [s[name] for s in hydroarm.grid(SWEEP_AXES)] for name in SWEEP_AXES}
    in_code = hydroarm.sweep(paper_in_code(plant_fmu, controller_fmu), columns, SWEEP_METRICS, stop_time=SWEEP_STOP)
    pd.testing.assert_frame_equal(in_code[same], local_sweep[same])
    table = hydroarm.sweep(paper_ssp, pd.DataFrame(hydroarm.grid(SWEEP_AXES)), SWEEP_METRICS, stop_time=SWEEP_STOP, output="arrow")
    assert table.column_names == list(local_sweep.columns)
    pd.testing.assert_frame_equal(table.to_pandas()[same], local_sweep[same])


def test_an_empty_sweep_has_the_same_schema(paper_ssp, local_sweep):
    # No sets: no rows, but the columns and their types of any other sweep of the same axes.
    empty = hydroarm.sweep(paper_ssp, pd.DataFrame({name: pd.Series([], dtype="float64") for name in SWEEP_AXES}), SWEEP_METRICS, stop_time=SWEEP_STOP)
    assert len(empty) == 0
    assert list(empty.columns) == list(local_sweep.columns)
    assert dict(empty.dtypes) == dict(local_sweep.dtypes)
    table = hydroarm.sweep(paper_ssp, [], SWEEP_METRICS, stop_time=SWEEP_STOP, output="arrow")
    full = hydroarm.sweep(paper_ssp, hydroarm.grid(SWEEP_AXES)[:1], SWEEP_METRICS, stop_time=SWEEP_STOP, output="arrow")
    assert table.num_rows == 0
    for name in ["run", "status", *SWEEP_METRICS, "seconds", "error"]:
        assert table.schema.field(name).type == full.schema.field(name).type, name


def test_sweep_errors(paper_ssp):
    with pytest.raises(hydroarm.BuildError, match="nope"):
        hydroarm.sweep(paper_ssp, [{"plant.payload.m": 1.0}], metrics=["nope(plant.joint[1].q)"])
    with pytest.raises(hydroarm.BuildError, match="same parameters"):
        hydroarm.sweep(paper_ssp, [{"plant.payload.m": 1.0}, {"controller.mu[2]": 1.0}])


@pytest.mark.parametrize("jobs", [-1, 0, 1.5, True, "2"])
def test_sweep_jobs_must_be_none_or_a_positive_whole_number(paper_ssp, jobs):
    with pytest.raises(hydroarm.BuildError, match="must be None .* or a whole number of at least 1") as raised:
        hydroarm.sweep(paper_ssp, [{"plant.payload.m": 1.0}], jobs=jobs, stop_time=0.02)
    assert raised.value.exit_code == 2


def test_sweep_jobs_beyond_the_sets_are_as_many_as_the_sets(paper_ssp):
    # More threads than sets start no more than one per set: 2**64 (more than a usize) too.
    sets = [{"plant.payload.m": 1.0}, {"plant.payload.m": 2.0}]
    same = ["run", "plant.payload.m", "status", "final(plant.joint[1].q)", "error"]
    one = hydroarm.sweep(paper_ssp, sets, ["final(plant.joint[1].q)"], jobs=1, stop_time=0.02)
    for jobs in (3, 2**64, np.int64(2)):
        table = hydroarm.sweep(paper_ssp, sets, ["final(plant.joint[1].q)"], jobs=jobs, stop_time=0.02)
        pd.testing.assert_frame_equal(table[same], one[same])


def test_errors_pickle_as_the_package_classes(paper_ssp):
    """multiprocessing and Dask send a worker's exception back pickled: it must arrive as the same
    class, with its message and exit code."""
    with pytest.raises(hydroarm.BuildError) as raised:
        hydroarm.simulate(paper_ssp, start_values={"plant.payload.mass": 1.0})
    errors = [raised.value, hydroarm.FmuError("f"), hydroarm.StepError("s"), hydroarm.HydroarmError("h")]
    errors[1].exit_code, errors[2].exit_code = 2, 3
    for error in errors:
        assert type(error).__module__ == "hydroarm", type(error)
        back = pickle.loads(pickle.dumps(error))
        assert type(back) is type(error)
        assert str(back) == str(error)
        assert getattr(back, "exit_code", None) == getattr(error, "exit_code", None)
    assert isinstance(pickle.loads(pickle.dumps(raised.value)), hydroarm.HydroarmError)
    assert raised.value.exit_code == 2 and "payload.mass" in str(raised.value)


def test_ctrl_c_interrupts_a_sweep(paper_ssp):
    sent = []

    def interrupt():
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(0.5, interrupt)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            hydroarm.sweep(paper_ssp, [{"plant.payload.m": float(m)} for m in range(6)], ["final(plant.joint[1].q)"], jobs=2, stop_time=LONG)
    finally:
        timer.cancel()
    arrived = time.perf_counter()
    timer.join()
    assert sent and arrived - sent[0] < 1.5, f"KeyboardInterrupt took {arrived - sent[0]:.2f} s"


def test_ctrl_c_during_a_sweep_keeps_the_finished_runs(paper_ssp):
    # Many short runs, interrupted part-way: the finished ones come with the KeyboardInterrupt
    # as `error.result` (they were dropped, while the CLI keeps them for --resume).
    sets = [{"plant.payload.m": float(k % 8)} for k in range(3000)]
    metric = "final(plant.joint[1].q)"
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as caught:
            hydroarm.sweep(paper_ssp, sets, [metric], jobs=2, stop_time=0.5)
    finally:
        timer.cancel()
    timer.join()
    partial = caught.value.result
    assert 0 < len(partial) < len(sets), len(partial)
    assert set(partial["status"]) == {"ok"}
    assert partial["run"].is_unique
    # Each row is its set's: the same metric as the set run alone.
    for _, row in partial.head(3).iterrows():
        alone = hydroarm.sweep(paper_ssp, [sets[int(row["run"])]], [metric], stop_time=0.5)
        assert row["plant.payload.m"] == sets[int(row["run"])]["plant.payload.m"]
        assert row[metric] == alone[metric][0]


@pytest.fixture(scope="module")
def dask_client():
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def test_dask_sweep_equals_the_local_sweep(dask_client, paper_ssp, local_sweep):
    import hydroarm.dask

    assert len(dask_client.nthreads()) == 2
    # One set per task, so both worker processes run some.
    table = hydroarm.dask.sweep(dask_client, paper_ssp, hydroarm.grid(SWEEP_AXES), metrics=SWEEP_METRICS, stop_time=SWEEP_STOP, chunk_size=1)
    same = ["run", *SWEEP_AXES, "status", *SWEEP_METRICS, "error"]
    assert list(table.columns) == list(local_sweep.columns)
    pd.testing.assert_frame_equal(table[same], local_sweep[same])
    for metric in SWEEP_METRICS:  # bit for bit, NaN of the failed runs included
        assert (table[metric].to_numpy().view(np.uint64) == local_sweep[metric].to_numpy().view(np.uint64)).all()
    assert list(table["status"]) == ["ok", "ok", "failed", "ok", "ok", "failed"]
    assert (table["seconds"] > 0).all()
    # Both workers ran and unpacked the system once each.
    unpacked = dask_client.run(lambda: len(hydroarm.dask._SYSTEMS))
    assert sorted(unpacked.values()) == [1, 1], unpacked


def test_dask_sweep_of_a_system_built_in_code(dask_client, plant_fmu, controller_fmu, local_sweep):
    import hydroarm.dask

    system = paper_in_code(plant_fmu, controller_fmu)
    table = hydroarm.dask.sweep(dask_client, system, hydroarm.grid(SWEEP_AXES), SWEEP_METRICS, stop_time=SWEEP_STOP, output="arrow")
    same = ["run", *SWEEP_AXES, "status", *SWEEP_METRICS, "error"]
    pd.testing.assert_frame_equal(table.to_pandas()[same], local_sweep[same])


def test_dask_sweep_records_a_failed_task(dask_client, paper_ssp, monkeypatch):
    import hydroarm.dask

    sets = [{"plant.payload.m": 1.0}, {"plant.payload.m": 2.0}, {"plant.payload.m": -1.0}]
    table = hydroarm.dask.sweep(dask_client, paper_ssp, sets, ["final(plant.joint[1].q)"], stop_time=0.1)
    assert list(table["status"]) == ["ok", "ok", "failed"]  # a failed run is a row
    # A task that fails as a whole (here: the worker cannot unpack the system) gives failed rows,
    # not an exception.
    real = hydroarm.dask._payload

    def broken(system):
        payload = real(system)
        payload["files"] = {}
        payload["digest"] = "broken"
        return payload

    monkeypatch.setattr(hydroarm.dask, "_payload", broken)
    table = hydroarm.dask.sweep(dask_client, paper_ssp, sets, ["final(plant.joint[1].q)"], stop_time=0.1, chunk_size=2)
    assert list(table["run"]) == [0, 1, 2]
    assert list(table["status"]) == ["failed"] * 3
    assert table["error"][0].startswith("the Dask task failed: BuildError: "), table["error"][0]
    assert table["final(plant.joint[1].q)"].isna().all()
    with pytest.raises(hydroarm.BuildError, match="nope"):
        hydroarm.dask.sweep(dask_client, paper_ssp, sets, ["nope(plant.joint[1].q)"])


def test_dask_sweep_checks_names_before_it_runs(dask_client, paper_ssp):
    import hydroarm.dask

    # As hydroarm.sweep: one BuildError (exit code 2) with the same message, no table of failed rows.
    sets = [{"plant.payload.mass": 1.0}, {"plant.payload.mass": 2.0}]
    with pytest.raises(hydroarm.BuildError) as local:
        hydroarm.sweep(paper_ssp, sets, stop_time=0.02)
    with pytest.raises(hydroarm.BuildError) as remote:
        hydroarm.dask.sweep(dask_client, paper_ssp, sets, stop_time=0.02)
    assert remote.value.exit_code == 2
    assert TMP_ARCHIVE.sub("TMP", str(remote.value)) == TMP_ARCHIVE.sub("TMP", str(local.value))
    assert "payload.mass" in str(remote.value)
    with pytest.raises(hydroarm.BuildError, match="jobs_per_task 0"):
        hydroarm.dask.sweep(dask_client, paper_ssp, [{"plant.payload.m": 1.0}], jobs_per_task=0)


def test_dask_payload_ships_each_component_its_own_file(tmp_path):
    """Three FMUs of one file name from three directories, one of them named like the prefix a
    clash got from the count of files shipped (2_a.fmu): each component is shipped the bytes of its own file."""
    import hydroarm.dask

    sources = {"x": FMU_DIR / "HydraulicRobot.fmu", "y": FMU_DIR / "AdaptiveController.fmu", "z": FMU_DIR / "VoltageSource.fmu"}
    paths = {"x": tmp_path / "A" / "a.fmu", "y": tmp_path / "B" / "2_a.fmu", "z": tmp_path / "C" / "a.fmu"}
    system = hydroarm.System("clash", stop_time=0.01, step_size=0.002)
    for name, path in paths.items():
        path.parent.mkdir()
        path.write_bytes(sources[name].read_bytes())
        system.add_component(name, path)
    payload = hydroarm.dask._payload(system)
    shipped = {name: payload["files"][file] for name, file, _ in payload["recipe"]["components"]}
    assert len(payload["files"]) == 3
    for name, path in paths.items():
        assert shipped[name] == path.read_bytes(), name


def test_dask_sweep_fails_only_the_set_that_crashes_its_worker(dask_client, victim_fmu):
    """Set 3 aborts its worker process at step 3. Its chunk dies with its worker and is run again
    one set per task: exactly that set is a failed row, every other is the local sweep's row."""
    import hydroarm.dask

    sets = [{"victim.action": ABORT if k == 3 else 0, "victim.act_at": k + 1} for k in range(8)]
    metrics = ["final(victim.steps)", "final(victim.y)"]
    table = hydroarm.dask.sweep(dask_client, victim_fmu, sets, metrics, stop_time=0.01, chunk_size=4)
    assert list(table["run"]) == list(range(8))
    assert list(table["status"]) == ["ok", "ok", "ok", "failed", "ok", "ok", "ok", "ok"], table
    assert table["error"][3] == "the worker process died while running this set (the FMU crashed the process)"
    assert table.loc[3, metrics].isna().all()
    # Not run here: the set that aborts would abort the test process.
    others = [s for k, s in enumerate(sets) if k != 3]
    local = hydroarm.sweep(victim_fmu, others, metrics, stop_time=0.01)
    compared = ["victim.action", "victim.act_at", "status", *metrics, "error"]
    pd.testing.assert_frame_equal(table.drop(index=3)[compared].reset_index(drop=True), local[compared])
    assert list(local["final(victim.steps)"]) == [10.0] * 7
    # The cluster has its two workers again (their nannies restarted the ones that died).
    dask_client.wait_for_workers(2, timeout=60)


def assert_identical(got, expected):
    assert got.dtype == expected.dtype
    for name in expected.dtype.names:
        assert np.array_equal(got[name].view(np.uint64), expected[name].view(np.uint64)), name


def test_isolated_and_remote_runs_equal_the_in_process_run(orchestrator, paper_ssp, tmp_path):
    """isolate= runs components in host processes of their own (this interpreter running the
    package's _host.py, no orchestrator executable needed), remote= on a `python -m hydroarm
    serve` listener on loopback, which the CLI's --remote reaches too: the same rows bit for bit."""
    base = hydroarm.simulate(paper_ssp, stop_time=STOP)
    assert "HYDROARM_HOST" not in os.environ, "the package's own host must be what is tested"
    for options in ({"isolate": "all"}, {"isolate": ["plant"]}, {"isolate": "controller", "call_timeout": 60}):
        assert_identical(hydroarm.simulate(paper_ssp, stop_time=STOP, **options), base)
    serve = subprocess.Popen(
        [sys.executable, "-m", "hydroarm", "serve", "--listen", "127.0.0.1:0", "--connections", "2"],
        stderr=subprocess.PIPE, text=True,
    )
    try:
        line = serve.stderr.readline()
        port = re.search(r"serve: listening on 127\.0\.0\.1:(\d+)", line)
        assert port, line
        address = f"127.0.0.1:{port.group(1)}"
        assert_identical(hydroarm.simulate(paper_ssp, stop_time=STOP, remote={"plant": address}), base)
        # The CLI's master against the package's listener: one protocol.
        assert_same_as_csv(base, cli_csv(orchestrator, paper_ssp, tmp_path, "--stop-time", str(STOP), "--remote", f"plant={address}"))
        assert serve.wait(timeout=60) == 0, serve.stderr.read()
    finally:
        serve.kill()
        serve.wait()


@pytest.mark.parametrize("action, how", [(CRASH, "killed by signal 11 (SIGSEGV)"), (ABORT, "killed by signal 6 (SIGABRT)"), (EXIT, "exited with status 0")])
def test_an_isolated_fmu_that_dies_raises_step_error_with_the_completed_rows(victim_fmu, action, how):
    """The victim dies in its 5th step. Isolated, that ends its host only: the run raises StepError
    (exit code 3) naming the instance, the time and how the host ended, with the rows completed
    before as error.result, and this interpreter goes on."""
    with pytest.raises(hydroarm.StepError) as caught:
        hydroarm.simulate(victim_fmu, stop_time=0.01, start_values={"victim.action": action, "victim.act_at": 5}, isolate="all")
    error = caught.value
    assert error.exit_code == 3
    assert str(error).startswith("t = 0.004: fmi2DoStep of instance `victim` failed in its host: its host process"), str(error)
    assert how in str(error)
    # The rows of t = 0 .. 0.004, as a run that stops there gives them.
    assert_identical(error.result, hydroarm.simulate(victim_fmu, stop_time=0.004))
    assert list(error.result["victim.steps"]) == [0, 1, 2, 3, 4]
    assert len(hydroarm.simulate(victim_fmu, stop_time=0.01)) == 11


def test_an_fmu_error_in_process_also_carries_the_completed_rows(victim_fmu):
    with pytest.raises(hydroarm.StepError, match="returned fmi2Error") as caught:
        hydroarm.simulate(victim_fmu, stop_time=0.01, start_values={"victim.action": 1, "victim.act_at": 5})
    assert_identical(caught.value.result, hydroarm.simulate(victim_fmu, stop_time=0.004))
    with pytest.raises(hydroarm.BuildError) as before:
        hydroarm.simulate(victim_fmu, start_values={"victim.nosuch": 1})
    assert not hasattr(before.value, "result"), "nothing ran: no rows"


def test_call_timeout_ends_a_hung_isolated_fmu(victim_fmu):
    started = time.perf_counter()
    with pytest.raises(hydroarm.StepError) as caught:
        hydroarm.simulate(victim_fmu, stop_time=0.01, start_values={"victim.action": HANG, "victim.act_at": 3}, isolate="victim", call_timeout=0.5)
    took = time.perf_counter() - started
    message = str(caught.value)
    assert message.startswith("t = 0.002: fmi2DoStep of instance `victim` failed in its host"), message
    assert "did not return within 0.5 s (call timeout)" in message
    assert took < 10, f"{took:.1f} s"
    assert list(caught.value.result["time"]) == [0.0, 0.001, 0.002]


def test_sweep_with_isolation_fails_only_the_run_whose_fmu_crashes(victim_fmu):
    sets = [{"victim.action": CRASH if k == 2 else 0, "victim.act_at": k + 1} for k in range(5)]
    metrics = ["final(victim.steps)"]
    table = hydroarm.sweep(victim_fmu, sets, metrics, stop_time=0.01, isolate="all", jobs=2)
    assert list(table["status"]) == ["ok", "ok", "failed", "ok", "ok"], table
    assert "instance `victim` failed in its host" in table["error"][2] and "SIGSEGV" in table["error"][2]
    others = [s for k, s in enumerate(sets) if k != 2]
    local = hydroarm.sweep(victim_fmu, others, metrics, stop_time=0.01)
    assert list(table.drop(index=2)["final(victim.steps)"]) == list(local["final(victim.steps)"]) == [10.0] * 4
    with pytest.raises(hydroarm.BuildError, match="no component `plant` to place"):
        hydroarm.sweep(victim_fmu, sets, metrics, isolate="plant")


@pytest.mark.parametrize("options, message", [
    ({"isolate": "nosuch"}, "`nosuch` names no component of the system"),
    ({"isolate": 5}, "isolate 5: expected None, 'all', a component name or a list of names"),
    ({"isolate": [""]}, "an empty component name to isolate"),
    ({"remote": ["plant"]}, "remote ['plant']: expected a mapping"),
    ({"remote": {"plant": "nohost"}}, "component `plant`: remote address `nohost`: expected HOST:PORT"),
    ({"isolate": "plant", "remote": {"plant": "127.0.0.1:1"}}, "component `plant` is both isolated and remote: choose one"),
    ({"isolate": "all", "call_timeout": -1}, "call_timeout -1: must be a positive number of seconds"),
    ({"isolate": "all", "call_timeout": True}, "call_timeout True: expected None or a number of seconds"),
    ({"remote": {"plant": "127.0.0.1:9"}, "token": 5}, "token: expected None, a str or bytes, not int"),
])
def test_bad_placement_options_are_build_errors(paper_ssp, options, message):
    with pytest.raises(hydroarm.BuildError) as caught:
        hydroarm.simulate(paper_ssp, stop_time=0.01, **options)
    assert message in str(caught.value)
    assert caught.value.exit_code == 2


def test_a_token_is_read_as_a_token_file_is():
    """`token=open(path).read()` ends in a newline, which the listener's token file reading drops:
    the first line, trimmed, as for --token-file."""
    assert hydroarm._hosting(None, None, None, "s3cret\nrest\n")["token"] == b"s3cret"
    assert hydroarm._hosting(None, None, None, b"  s3cret  ")["token"] == b"s3cret"
    with pytest.raises(hydroarm.BuildError, match="not UTF-8"):
        hydroarm._hosting(None, None, None, b"\xff")


def test_dask_sweep_with_isolation_keeps_its_workers(dask_client, victim_fmu):
    """Isolated on the workers, the set that aborts ends only its host: a failed row with the
    host's story, and no worker dies."""
    import hydroarm.dask

    sets = [{"victim.action": ABORT if k == 3 else 0, "victim.act_at": k + 1} for k in range(6)]
    metrics = ["final(victim.steps)"]
    table = hydroarm.dask.sweep(dask_client, victim_fmu, sets, metrics, stop_time=0.01, chunk_size=3, isolate="all")
    assert list(table["status"]) == ["ok", "ok", "ok", "failed", "ok", "ok"], table
    assert "killed by signal 6 (SIGABRT)" in table["error"][3]
    local = hydroarm.sweep(victim_fmu, sets, metrics, stop_time=0.01, isolate="all")
    compared = ["victim.action", "victim.act_at", "status", *metrics]
    pd.testing.assert_frame_equal(table[compared], local[compared])


def test_the_readme_tutorial_runs(tmp_path, paper_ssp, monkeypatch):
    """Every ```python block of python/README.md, in order, in one namespace (```py blocks, which
    need a real cluster, are shown but not run); the plots are written."""
    import matplotlib

    readme = (hydroarm_root() / "python" / "README.md").read_text()
    blocks = re.findall(r"^```python\n(.*?)^```$", readme, flags=re.S | re.M)
    assert len(blocks) >= 6
    (tmp_path / "target").symlink_to(hydroarm_root() / "target")
    monkeypatch.chdir(tmp_path)
    namespace = {}
    for block in blocks:
        exec(compile(block, "python/README.md", "exec"), namespace)
    assert matplotlib.get_backend().lower() == "agg"
    for plot in ("paper_loop.png", "payload_mu2.png"):
        assert (tmp_path / plot).stat().st_size > 10_000, plot
    assert list(namespace["table"]["status"]) == ["ok"] * 12


def hydroarm_root():
    import pathlib

    return pathlib.Path(__file__).resolve().parent.parent


def test_the_package_is_the_native_master_with_its_type_hints():
    import pathlib

    native = pathlib.Path(hydroarm._hydroarm.__file__)
    assert native.name.endswith(".abi3.so"), native  # one wheel for every CPython >= 3.9
    package = pathlib.Path(hydroarm.__file__).parent
    for name in ("__init__.pyi", "dask.pyi", "py.typed"):
        assert (package / name).is_file(), name
    # Installed from this checkout's build, not an older one.
    assert package != hydroarm_root() / "python" / "hydroarm"
    assert hydroarm.__version__ == "0.1.0"


def test_fmi3_fmus_and_systems_through_the_package(paper_ssp):
    """The package opens FMI 3.0 FMUs as the CLI does: the FMI 3.0 paper system gives the FMI 2.0 results bit
    for bit, and an FMI 3.0 description reads as the same interface with FMI 3.0 value references."""
    fmi3 = paper_ssp.parent / "fmi3"
    a = hydroarm.simulate(paper_ssp, stop_time=STOP)
    b = hydroarm.simulate(fmi3 / "paper.ssp", stop_time=STOP)
    assert a.dtype.names == b.dtype.names and len(a) == len(b)
    for name in a.dtype.names:
        assert np.array_equal(a[name].view(np.uint64), b[name].view(np.uint64)), name
    md2 = hydroarm.read_model_description(paper_ssp.parent / "HydraulicRobot.fmu")
    md3 = hydroarm.read_model_description(fmi3 / "HydraulicRobot.fmu")
    assert (md2.fmiVersion, md3.fmiVersion) == ("2.0", "3.0")
    assert md3.guid == md2.guid
    assert [v.name for v in md3.modelVariables] == [v.name for v in md2.modelVariables]
    for position, (v2, v3) in enumerate(zip(md2.modelVariables, md3.modelVariables)):
        assert v3.valueReference == position, v3.name
        assert (v3.causality, v3.variability, v3.type, v3.start, v3.unit) == (
            v2.causality, v2.variability, v2.type, v2.start, v2.unit), v3.name
    assert "3.0" in hydroarm.info(fmi3 / "HydraulicRobot.fmu")


def test_a_declared_coupling_loop_is_used_as_by_the_cli(orchestrator, paper_ssp, tmp_path):
    """split.ssp declares the coupling loop (step control): simulate and sweep use it, as `run` does."""
    split = paper_ssp.parent / "split.ssp"
    stop = 0.2
    result = hydroarm.simulate(split, stop_time=stop)
    cli = cli_csv(orchestrator, split, tmp_path, "--stop-time", str(stop))
    assert_same_as_csv(result, cli)
    # The error-controlled step: far fewer rows than the 0.1 ms base step would write.
    assert len(result) < stop / 1e-4 / 4
    fixed = read_csv(cli_csv(orchestrator, split, tmp_path, "--stop-time", str(stop), "--no-coupling"))
    assert len(fixed["time"]) == round(stop / 1e-4) + 1
    final = "max_abs(arm.joint[1].q)"
    table = hydroarm.sweep(split, [{"drive.valve.u_max": 10.0}], metrics=[final], stop_time=stop)
    assert list(table["status"]) == ["ok"]
    assert table[final][0] == np.max(np.abs(result["arm.joint[1].q"]))


def test_one_output_pattern_may_be_given_as_a_string(paper_ssp):
    """`output="plant.joint[*].q"` is one pattern (it was taken character by character)."""
    result = hydroarm.simulate(paper_ssp, stop_time=0.01, output="plant.joint[*].q")
    assert list(result.dtype.names) == ["time", "plant.joint[1].q", "plant.joint[2].q"]


@pytest.mark.parametrize(
    "call",
    [
        lambda p: hydroarm.sweep(p, [{"plant.payload.m": 1}, {"controller.mu[1]": 2}], stop_time=0.02),
        lambda p: hydroarm.sweep(p, [{"plant.payload.m": 1}], stop_time=0.02, output="bogus"),
        lambda p: hydroarm.System("x").add_component("a", p, decimation=-1),
        lambda p: hydroarm.System("x").add_component("", p),
        lambda p: hydroarm.simulate(p, stop_time=0.02, record_every=0),
        lambda p: hydroarm.sweep(p, [{"plant.nope": 1.0}, {"plant.nope": 2.0}], stop_time=0.02),
        lambda p: hydroarm.sweep(p, [{"plant.payload.m": 1.0}], metrics=["max(plant.nope)"], stop_time=0.02),
        # Wrong types give the same kind of error as wrong values, never an AttributeError,
        # OverflowError or a ValueError from dict().
        lambda p: hydroarm.simulate(p, stop_time=0.02, start_values=None),
        lambda p: hydroarm.simulate(p, stop_time=0.02, start_values=[("plant.payload.m", 1.0)]),
        lambda p: hydroarm.simulate(p, stop_time=0.02, record_every=2**70),
        lambda p: hydroarm.simulate(p, stop_time=2**1100),
        lambda p: hydroarm.simulate(p, stop_time="1"),
        lambda p: hydroarm.simulate(p, stop_time=0.02, output=b"plant.*"),
        lambda p: hydroarm.sweep(p, "abc", stop_time=0.02),
        lambda p: hydroarm.sweep(p, np.array([1.0, 2.0]), stop_time=0.02),
        lambda p: hydroarm.sweep(p, pd.DataFrame([[1.0, 2.0]], columns=["plant.payload.m", "plant.payload.m"]), stop_time=0.02),
        lambda p: hydroarm.simulate(hydroarm.System.load(p), algorithm=3),
        lambda p: hydroarm.sweep(p, [{"plant.payload.m": 1.0}, {"plant.payload.m": "abc"}], stop_time=0.02),
    ],
    ids=["sets-differ", "output-kind", "decimation", "empty-name", "record-every", "sweep-name", "metric-name",
         "start-values-none", "start-values-list", "record-every-huge", "stop-time-huge", "stop-time-text",
         "output-bytes", "sets-text", "sets-array", "sets-duplicate-column", "algorithm-type", "sweep-value"],
)
def test_bad_arguments_are_build_errors_with_exit_code_2(paper_ssp, call):
    with pytest.raises(hydroarm.BuildError) as raised:
        call(paper_ssp)
    assert raised.value.exit_code == 2


def test_numpy_numbers_single_metric_strings_and_a_loaded_systems_attributes_count(paper_ssp):
    """A loaded System's stop_time, step_size and algorithm are honoured as a System built in
    code's are (they were ignored); numpy integers are whole numbers; one metric string is one
    metric, as one output string is one pattern."""
    system = hydroarm.System.load(paper_ssp)
    assert system.stop_time == 2.6
    system.stop_time, system.step_size = 0.1, 0.004
    result = system.simulate(record_every=np.int64(5))
    assert result["time"][-1] == pytest.approx(0.1) and len(result) == 6
    system.algorithm = "no-such-algorithm"
    with pytest.raises(hydroarm.BuildError, match="unknown algorithm `no-such-algorithm`"):
        system.simulate()
    table = hydroarm.sweep(paper_ssp, [{"plant.payload.m": 1.0}], "final(plant.joint[1].q)", stop_time=0.02)
    assert list(table.columns).count("final(plant.joint[1].q)") == 1


def test_arrow_output_of_mixed_parameter_values_keeps_every_row(paper_ssp):
    """Values of no one Arrow type (1.0 and "2") became an ArrowInvalid after every run had run;
    they are the texts the runs were given."""
    table = hydroarm.sweep(paper_ssp, [{"plant.payload.m": 1.0}, {"plant.payload.m": "2"}], ["final(plant.joint[1].q)"],
                           stop_time=0.02, output="arrow")
    assert table.column("plant.payload.m").to_pylist() == ["1", "2"]
    assert table.column("status").to_pylist() == ["ok", "ok"]


def test_a_component_name_with_a_dot_connects_as_it_is_set(paper_ssp):
    """`arm.plant` connects, is set and recorded as `plant` is (connect split at the first dot)."""
    base = hydroarm.System.load(paper_ssp)  # kept: its unpacked archive holds the FMUs
    fmu = dict(zip(base.components, base.sources))

    def built(prefix):
        system = hydroarm.System("s", stop_time=0.1, step_size=0.002)
        for name in base.components:
            system.add_component(prefix + name, fmu[name])
        for a, b in base.connections:
            system.connect(prefix + a, prefix + b)
        return system.set(prefix + "plant.payload.m", 2.0)

    plain = built("").simulate(output=["plant.joint[1].q"])
    dotted = built("arm.").simulate(output=["arm.plant.joint[1].q"])
    assert np.array_equal(dotted["arm.plant.joint[1].q"], plain["plant.joint[1].q"])
    assert len(plain) == 51


def test_dask_sweep_arguments_are_build_errors(dask_client, paper_ssp, tmp_path):
    import zipfile

    import hydroarm.dask

    for options, message in [({"chunk_size": 0}, "chunk_size 0: must be a whole number"),
                             ({"chunk_size": 1.5}, "chunk_size 1.5: must be a whole number"),
                             ({"chunk_size": "2"}, "chunk_size '2': must be a whole number")]:
        with pytest.raises(hydroarm.BuildError, match=re.escape(message)) as raised:
            hydroarm.dask.sweep(dask_client, paper_ssp, [{"plant.payload.m": 1.0}], stop_time=0.02, **options)
        assert raised.value.exit_code == 2
    with pytest.raises(hydroarm.BuildError, match="expected a distributed.Client") as raised:
        hydroarm.dask.sweep(None, paper_ssp, [{"plant.payload.m": 1.0}], stop_time=0.02)
    assert raised.value.exit_code == 2
    with zipfile.ZipFile(paper_ssp) as archive:
        archive.extractall(tmp_path / "unpacked")
    with pytest.raises(hydroarm.BuildError, match="a Dask sweep ships the system as one file") as raised:
        hydroarm.dask.sweep(dask_client, tmp_path / "unpacked", [{"plant.payload.m": 1.0}], stop_time=0.02)
    assert raised.value.exit_code == 2


def test_a_run_whose_results_cannot_fit_in_memory_is_refused_before_it_starts():
    """2^50 steps of 2^-10 s (under the clock's 2^53) filled the memory row by row until the
    allocator aborted the interpreter; the rows are known before the run, so it is refused then."""
    started = time.perf_counter()
    with pytest.raises(hydroarm.BuildError) as raised:
        hydroarm.simulate(FMU_DIR / "VoltageSource.fmu", stop_time=2.0**40, step_size=2.0**-10)
    assert "would keep 1125899906842626 rows of" in str(raised.value), str(raised.value)
    assert "this machine has available: record every n-th point" in str(raised.value)
    assert time.perf_counter() - started < 10
    # Recording every 2^40-th point fits.
    assert len(hydroarm.simulate(FMU_DIR / "VoltageSource.fmu", stop_time=2.0**-3, step_size=2.0**-10, record_every=2**40)) == 2
