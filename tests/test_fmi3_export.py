"""Our FMUs as FMI 3.0 Co-Simulation FMUs (target/fmu/fmi3/*.fmu).

Each FMI 3.0 archive holds the very shared library of its FMI 2.0 archive (which exports both the fmi2*
and the fmi3* symbols) and an FMI 3.0 modelDescription.xml generated from the same variable table. So:
- fmpy validates both FMI 3.0 FMUs with no problem;
- the interface is the FMI 2.0 one, variable for variable (same names, causality, variability, start, unit,
  enumeration types), with each variable's FMI 3.0 value reference = its position in the table;
- under the same master the results equal the FMI 2.0 FMUs' bit for bit: fmpy's simulate_fmu alone, fmpy's
  FMU3Slave in the paper's Jacobi loop against FMU2Slave, FMU state save/restore and serialization;
- the fmi3* entry points refuse abuse with fmi3Error and a logged reason and never crash the process
  (plain ctypes below, no fmpy in between).
"""

import ctypes
import math
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import CONTROLLER, FMU_DIR, PLANT, ROOT, _existing
from cosim import extract_fmus, read_ssp, run_orchestrator
from fmpy_loop import Slave, jacobi

FMI3 = FMU_DIR / "fmi3"
PAIRS = {"HydraulicRobot": PLANT, "AdaptiveController": CONTROLLER}
OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4


def fmi3_fmu(name):
    return _existing(FMI3 / f"{name}.fmu")


@pytest.fixture(params=sorted(PAIRS))
def pair(request):
    """(FMI 2.0 archive, FMI 3.0 archive) of one model."""
    return _existing(PAIRS[request.param]), fmi3_fmu(request.param)


def test_fmpy_validate_accepts_both_fmi3_fmus(pair):
    _, fmu3 = pair
    assert validate_fmu(str(fmu3)) == []
    md = read_model_description(str(fmu3))
    assert md.fmiVersion == "3.0"
    assert md.coSimulation is not None and md.modelExchange is None


def test_the_fmi3_archive_ships_the_fmi2_binary(pair):
    fmu2, fmu3 = pair
    identifier = read_model_description(str(fmu2)).coSimulation.modelIdentifier
    with zipfile.ZipFile(fmu2) as z2, zipfile.ZipFile(fmu3) as z3:
        assert sorted(z3.namelist()) == sorted(
            ["modelDescription.xml", f"binaries/x86_64-linux/{identifier}.so", "documentation/index.html"])
        assert z3.read(f"binaries/x86_64-linux/{identifier}.so") == z2.read(f"binaries/linux64/{identifier}.so")


def test_same_interface_as_fmi2_with_positions_as_value_references(pair):
    fmu2, fmu3 = pair
    md2, md3 = read_model_description(str(fmu2)), read_model_description(str(fmu3))
    assert md3.guid == md2.guid  # instantiationToken = GUID: one binary, one identity
    assert md3.coSimulation.modelIdentifier == md2.coSimulation.modelIdentifier
    # fmpy keeps FMI 2.0's attribute spelling for the FMI 3.0 capabilities it reads.
    assert md3.coSimulation.canGetAndSetFMUstate and md3.coSimulation.canSerializeFMUstate
    assert not md3.coSimulation.hasEventMode and not md3.coSimulation.providesIntermediateUpdate
    fmi3_type = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "Enumeration": "Enumeration"}
    assert len(md3.modelVariables) == len(md2.modelVariables)
    for position, (v2, v3) in enumerate(zip(md2.modelVariables, md3.modelVariables)):
        assert v3.valueReference == position, v3.name
        assert (v3.name, v3.causality, v3.variability, v3.initial) == (
            v2.name, v2.causality, v2.variability, v2.initial)
        assert v3.type == fmi3_type[v2.type], v2.name
        assert v3.start == v2.start and v3.unit == v2.unit and v3.description == v2.description, v2.name
        if v2.type == "Enumeration":
            assert v3.declaredType.name == v2.declaredType.name
            assert [(i.name, i.value) for i in v3.declaredType.items] == [
                (i.name, i.value) for i in v2.declaredType.items]
    # The model structure names the same variables; FMI 3.0 by value reference.
    assert [u.variable.name for u in md3.outputs] == [u.variable.name for u in md2.outputs]
    assert [u.variable.name for u in md3.initialUnknowns] == [u.variable.name for u in md2.initialUnknowns]
    for u2, u3 in zip(md2.outputs, md3.outputs):
        deps2 = None if u2.dependencies is None else [d.name for d in u2.dependencies]
        deps3 = None if u3.dependencies is None else [d.name for d in u3.dependencies]
        assert deps3 == deps2, u2.variable.name
    assert md3.defaultExperiment.stepSize == md2.defaultExperiment.stepSize
    assert md3.defaultExperiment.stopTime == md2.defaultExperiment.stopTime


def _outputs(md):
    return [v.name for v in md.modelVariables if v.causality == "output" and v.type in ("Real", "Float64")]


def test_simulate_fmu_gives_the_fmi2_results_bit_for_bit(pair):
    fmu2, fmu3 = pair
    md2 = read_model_description(str(fmu2))
    step = float(md2.defaultExperiment.stepSize)
    inputs = [v.name for v in md2.modelVariables if v.causality == "input" and v.type == "Real"][:2]
    t = np.arange(0, 1301) * step
    signal = np.zeros(len(t), dtype=[("time", np.float64)] + [(n, np.float64) for n in inputs])
    signal["time"] = t
    for k, n in enumerate(inputs):
        start = next(v.start for v in md2.modelVariables if v.name == n)
        signal[n] = float(start or 0.0) + (0.02 if "q" in n else 1.5) * np.sin((k + 1) * t)
    results = [simulate_fmu(str(f), fmi_type="CoSimulation", output_interval=step, input=signal,
                            output=_outputs(md2)) for f in (fmu2, fmu3)]
    assert results[0].dtype.names == results[1].dtype.names
    assert len(results[0]) == 1301
    for name in results[0].dtype.names:
        assert np.array_equal(results[0][name], results[1][name]), name
    moving = [n for n in results[0].dtype.names if n != "time" and np.ptp(results[0][n]) > 0]
    assert len(moving) >= 4, "the comparison must see outputs that change"


def _paper_loop(ssp, tmp_path):
    system = read_ssp(ssp)
    fmus = extract_fmus(ssp, tmp_path)
    names = []
    for instance, path in fmus.items():
        names += [(instance, n) for n in _outputs(read_model_description(str(path)))]
    slaves = {name: Slave(path, name) for name, path in fmus.items()}
    try:
        rows = jacobi(slaves, system.connections, names, 0.0, system.stop, system.step)
    finally:
        for s in slaves.values():
            s.close()
    return names, rows


def test_paper_loop_through_fmu3slave_equals_fmu2slave_bit_for_bit(tmp_path):
    names2, rows2 = _paper_loop(_existing(FMU_DIR / "paper.ssp"), tmp_path / "fmi2")
    names3, rows3 = _paper_loop(_existing(FMI3 / "paper.ssp"), tmp_path / "fmi3")
    assert names3 == names2 and len(names2) > 40
    assert rows2.shape == (1301, len(names2) + 1)
    assert np.array_equal(rows2, rows3)
    q1 = rows3[:, 1 + names3.index(("plant", "joint[1].q"))]
    assert q1.max() > math.radians(25.0)  # the loop really closes


def _fmu3_slave(fmu, name="s"):
    md = read_model_description(str(fmu))
    unzipped = extract(str(fmu))
    slave = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
    slave.instantiate()
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()
    return md, slave


def test_fmu_state_and_serialization_through_fmi3(tmp_path):
    md, slave = _fmu3_slave(fmi3_fmu("HydraulicRobot"))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outs = [vr[n] for n in _outputs(md)]
    slave.setFloat64([vr["valve[1].u"], vr["valve[2].u"]], [2.0, -1.0])
    h = 0.002
    for k in range(100):
        slave.doStep(k * h, h)
    state = slave.getFMUState()
    blob = slave.serializeFMUState(state)

    def run_on(n0):
        for k in range(n0, n0 + 100):
            slave.doStep(k * h, h)
        return slave.getFloat64(outs)

    first = run_on(100)
    slave.setFMUState(state)
    assert run_on(100) == first
    restored = slave.deserializeFMUState(blob)
    slave.setFMUState(restored)
    assert run_on(100) == first
    slave.freeFMUState(state)
    slave.freeFMUState(restored)
    slave.terminate()
    slave.freeInstance()


# ---------------------------------------------------------------- the fmi3* entry points through ctypes

LOG = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
VR = ctypes.POINTER(ctypes.c_uint32)


class Lib:
    """The plant's shared library from its FMI 3.0 archive, with a logger that keeps every message."""

    def __init__(self, tmp_path):
        fmu = fmi3_fmu("HydraulicRobot")
        self.md = read_model_description(str(fmu))
        with zipfile.ZipFile(fmu) as z:
            so = z.extract("binaries/x86_64-linux/HydraulicRobot.so", tmp_path)
        self.dll = ctypes.CDLL(so)
        self.messages = []
        self.log = LOG(lambda env, status, category, message: self.messages.append(
            (status, category.decode(), message.decode())))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        f = self.dll
        f.fmi3InstantiateCoSimulation.restype = ctypes.c_void_p
        f.fmi3InstantiateCoSimulation.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_bool,
                                                  ctypes.c_bool, ctypes.c_bool, ctypes.c_bool, VR, ctypes.c_size_t,
                                                  ctypes.c_void_p, LOG, ctypes.c_void_p]
        f.fmi3InstantiateModelExchange.restype = ctypes.c_void_p
        f.fmi3InstantiateModelExchange.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_bool,
                                                   ctypes.c_bool, ctypes.c_void_p, LOG]
        f.fmi3EnterInitializationMode.argtypes = [ctypes.c_void_p, ctypes.c_bool, ctypes.c_double, ctypes.c_double,
                                                  ctypes.c_bool, ctypes.c_double]
        f.fmi3DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_bool,
                                 ctypes.POINTER(ctypes.c_bool), ctypes.POINTER(ctypes.c_bool),
                                 ctypes.POINTER(ctypes.c_bool), ctypes.POINTER(ctypes.c_double)]
        f.fmi3FreeInstance.argtypes = [ctypes.c_void_p]
        f.fmi3FreeInstance.restype = None
        f.fmi3GetVersion.restype = ctypes.c_char_p

    def instantiate(self, token=None, event_mode=False, n_required=0, name=b"abuse"):
        token = self.md.guid.encode() if token is None else token
        return self.dll.fmi3InstantiateCoSimulation(name, token, None, False, True, event_mode, False, None,
                                                    n_required, None, self.log, None)

    def initialized(self):
        c = self.instantiate()
        assert c
        assert self.dll.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0) == OK
        assert self.dll.fmi3ExitInitializationMode(ctypes.c_void_p(c)) == OK
        return c

    def last(self):
        return self.messages[-1] if self.messages else None

    def step(self, c, t, h):
        flags = [ctypes.c_bool(True) for _ in range(3)]
        last = ctypes.c_double(-1.0)
        status = self.dll.fmi3DoStep(c, t, h, True, *(ctypes.byref(x) for x in flags), ctypes.byref(last))
        return status, [x.value for x in flags], last.value


@pytest.fixture
def lib(tmp_path):
    return Lib(tmp_path)


def vrs(*values):
    return (ctypes.c_uint32 * len(values))(*values)


def test_version_and_refused_instantiations(lib):
    assert lib.dll.fmi3GetVersion() == b"3.0"
    assert not lib.instantiate(token=b"{not-the-token}")
    assert lib.last()[0] == ERROR and "wrong instantiationToken" in lib.last()[2]
    assert not lib.instantiate(event_mode=True)
    assert "hasEventMode" in lib.last()[2]
    assert not lib.instantiate(n_required=1)
    assert "providesIntermediateUpdate" in lib.last()[2]
    assert not lib.instantiate(name=b"")
    assert "instanceName" in lib.last()[2]
    assert not lib.dll.fmi3InstantiateModelExchange(b"me", lib.md.guid.encode(), None, False, True, None, lib.log)
    assert "Co-Simulation only" in lib.last()[2]


def test_null_instance_is_an_error_for_every_function_that_takes_one(lib):
    null = ctypes.c_void_p(None)
    for name in ("fmi3ExitInitializationMode", "fmi3Terminate", "fmi3Reset", "fmi3EnterEventMode",
                 "fmi3EnterStepMode", "fmi3EnterConfigurationMode", "fmi3EvaluateDiscreteStates",
                 "fmi3EnterContinuousTimeMode"):
        assert getattr(lib.dll, name)(null) == ERROR, name
    assert lib.dll.fmi3GetFloat64(null, vrs(1), ctypes.c_size_t(1), (ctypes.c_double * 1)(),
                                  ctypes.c_size_t(1)) == ERROR
    lib.dll.fmi3FreeInstance(None)  # a no-op, not a crash


def test_state_machine_is_enforced_with_a_reason(lib):
    c = lib.instantiate()
    status, _, _ = lib.step(c, 0.0, 0.002)
    assert status == ERROR
    assert "fmi3DoStep: illegal call in state instantiated" in lib.last()[2]
    assert lib.dll.fmi3Reset(ctypes.c_void_p(c)) == OK  # from error back to instantiated
    assert lib.dll.fmi3EnterInitializationMode(c, False, 0.0, 1.0, True, 0.5) == ERROR
    assert "stopTime 0.5 must be finite and not before startTime 1" in lib.last()[2]
    lib.dll.fmi3FreeInstance(c)


def test_values_by_fmi3_type_with_reasons(lib):
    c = lib.initialized()
    out = (ctypes.c_double * 2)()
    q = [lib.vr["joint[1].q"], lib.vr["joint[2].q"]]
    assert lib.dll.fmi3GetFloat64(ctypes.c_void_p(c), vrs(*q), ctypes.c_size_t(2), out, ctypes.c_size_t(2)) == OK
    assert out[0] == pytest.approx(math.radians(-15.0)) and out[1] == pytest.approx(math.radians(70.0))
    # Each numeric type of FMI 3.0 the plant has no variable of: the reason names the variable asked for.
    for name, ctype in (("fmi3GetFloat32", ctypes.c_float), ("fmi3GetInt8", ctypes.c_int8),
                        ("fmi3GetUInt64", ctypes.c_uint64), ("fmi3GetInt32", ctypes.c_int32)):
        buf = (ctype * 1)()
        assert getattr(lib.dll, name)(ctypes.c_void_p(c), vrs(q[0]), ctypes.c_size_t(1), buf,
                                      ctypes.c_size_t(1)) == ERROR, name
        assert "joint[1].q (Float64)" in lib.last()[2], lib.last()
        assert lib.dll.fmi3Reset(ctypes.c_void_p(c)) == OK
        c2 = c
        assert lib.dll.fmi3EnterInitializationMode(c2, False, 0.0, 0.0, False, 0.0) == OK
        assert lib.dll.fmi3ExitInitializationMode(ctypes.c_void_p(c2)) == OK
    # Arrays do not exist: nValues must equal nValueReferences.
    assert lib.dll.fmi3GetFloat64(ctypes.c_void_p(c), vrs(*q), ctypes.c_size_t(2), out, ctypes.c_size_t(1)) == ERROR
    assert "every variable of HydraulicRobot is a scalar" in lib.last()[2]
    # A count of 2^31 with a first reference that names nothing: refused at that reference, before
    # a buffer of the call's size is taken (it aborted the host in the allocator, 8 GB).
    huge = ctypes.c_size_t(2**31)
    assert lib.dll.fmi3GetFloat64(ctypes.c_void_p(c), vrs(999999, *q), huge, out, huge) == ERROR
    assert "unknown value reference 999999" in lib.last()[2], lib.last()
    assert lib.dll.fmi3Reset(ctypes.c_void_p(c)) == OK
    assert lib.dll.fmi3EnterInitializationMode(ctypes.c_void_p(c), False, 0.0, 0.0, False, 0.0) == OK
    assert lib.dll.fmi3SetFloat64(ctypes.c_void_p(c), vrs(999999, *q), huge, out, huge) == ERROR
    assert "unknown value reference 999999" in lib.last()[2], lib.last()
    lib.dll.fmi3FreeInstance(c)


def test_enumeration_is_int64_and_refuses_a_non_item(lib):
    c = lib.instantiate()
    solver = next(v for v in lib.md.modelVariables if v.type == "Enumeration")
    n_items = len(solver.declaredType.items)
    value = (ctypes.c_int64 * 1)(2 ** 40)
    assert lib.dll.fmi3SetInt64(ctypes.c_void_p(c), vrs(solver.valueReference), ctypes.c_size_t(1), value,
                                ctypes.c_size_t(1)) == ERROR
    assert "not an item" in lib.last()[2]
    assert lib.dll.fmi3Reset(ctypes.c_void_p(c)) == OK
    value[0] = n_items
    assert lib.dll.fmi3SetInt64(ctypes.c_void_p(c), vrs(solver.valueReference), ctypes.c_size_t(1), value,
                                ctypes.c_size_t(1)) == OK
    assert lib.dll.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0) == OK
    back = (ctypes.c_int64 * 1)()
    assert lib.dll.fmi3GetInt64(ctypes.c_void_p(c), vrs(solver.valueReference), ctypes.c_size_t(1), back,
                                ctypes.c_size_t(1)) == OK
    assert back[0] == n_items
    lib.dll.fmi3FreeInstance(c)


def test_unsupported_capabilities_are_refused_with_a_reason(lib):
    for name, reason in (("fmi3EnterEventMode", "event mode"), ("fmi3EnterConfigurationMode", "configuration mode"),
                         ("fmi3EnterContinuousTimeMode", "Model Exchange"), ("fmi3EnterStepMode", "event mode")):
        c = lib.initialized()
        assert getattr(lib.dll, name)(ctypes.c_void_p(c)) == ERROR, name
        assert name in lib.last()[2] and reason in lib.last()[2], lib.last()
        lib.dll.fmi3FreeInstance(c)


def test_do_step_reports_through_its_out_parameters(lib):
    c = lib.initialized()
    status, (event, terminate, early), last = lib.step(c, 0.0, 0.002)
    assert status == OK and (event, terminate, early) == (False, False, False) and last == 0.002
    status, _, _ = lib.step(c, 0.5, 0.002)  # not the FMU's time
    assert status == ERROR and "does not match the FMU time" in lib.last()[2]
    lib.dll.fmi3FreeInstance(c)


def test_foreign_fmu_state_pointers_are_errors(lib):
    c = lib.initialized()
    bogus = ctypes.c_void_p(0xDEADBEEF)
    assert lib.dll.fmi3SetFMUState(ctypes.c_void_p(c), bogus) == ERROR
    assert "not a state of this FMU instance" in lib.last()[2]
    assert lib.dll.fmi3Reset(ctypes.c_void_p(c)) == OK
    garbage = (ctypes.c_uint8 * 16)(*range(16))
    state = ctypes.c_void_p()
    assert lib.dll.fmi3DeserializeFMUState(ctypes.c_void_p(c), garbage, ctypes.c_size_t(16),
                                           ctypes.byref(state)) == ERROR
    assert lib.last()[0] == ERROR
    lib.dll.fmi3FreeInstance(c)


# ---------------------------------------------------------------- our FMI 3.0 FMUs in our orchestrator

def _mixed_paper_ssp(path):
    """systems/paper.ssd over the FMI 3.0 plant and the FMI 2.0 controller: one system, both versions."""
    with zipfile.ZipFile(path, "w") as z:
        z.write(ROOT / "systems" / "paper.ssd", "SystemStructure.ssd")
        z.write(fmi3_fmu("HydraulicRobot"), "resources/HydraulicRobot.fmu")
        z.write(_existing(CONTROLLER), "resources/AdaptiveController.fmu")
    return path


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_orchestrator_runs_the_fmi3_and_the_mixed_paper_system_bit_for_bit(orchestrator, tmp_path, algorithm):
    ref = run_orchestrator(orchestrator, _existing(FMU_DIR / "paper.ssp"), tmp_path / "fmi2.csv",
                           "--algorithm", algorithm)
    assert len(ref.time) == 1301 and len(ref.values) > 40
    mixed = _mixed_paper_ssp(tmp_path / "mixed.ssp")
    systems = {"fmi3": (_existing(FMI3 / "paper.ssp"), []), "mixed": (mixed, []),
               "mixed, each FMU in a host process": (mixed, ["--isolate", "all"])}
    for label, (ssp, extra) in systems.items():
        got = run_orchestrator(orchestrator, ssp, tmp_path / f"{len(extra)}{ssp.name}.csv", "--algorithm", algorithm,
                               *extra)
        assert np.array_equal(got.time, ref.time), label
        assert sorted(got.values) == sorted(ref.values), label
        for name, column in ref.values.items():
            assert np.array_equal(got.values[name], column), f"{label}: {name}"


def test_orchestrator_on_fmi3_equals_fmpy_fmu3slave_loop(orchestrator, tmp_path):
    names, rows = _paper_loop(_existing(FMI3 / "paper.ssp"), tmp_path / "fmpy")
    ours = run_orchestrator(orchestrator, FMI3 / "paper.ssp", tmp_path / "ours.csv", "--algorithm", "jacobi")
    assert np.array_equal(ours.time, rows[:, 0])
    for j, (instance, variable) in enumerate(names):
        assert np.array_equal(ours.values[f"{instance}.{variable}"], rows[:, j + 1]), (instance, variable)


def test_orchestrator_info_shows_fmi3(orchestrator):
    out = subprocess.run([str(orchestrator), "info", str(fmi3_fmu("AdaptiveController"))], check=True,
                         capture_output=True, text=True).stdout
    assert "3.0" in out
    for name in ("joint[1].q", "valve[1].u", "feedforward"):
        assert name in out, name
