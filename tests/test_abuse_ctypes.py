"""FMU API abuse through the packaged shared libraries, with plain ctypes (no fmpy in between).

Every case asserts the returned status, the reason the FMU logged through a ctypes logger
callback, and that the instance is afterwards usable (directly or after fmi2Reset). The process
surviving the whole module is itself part of the evidence: a crash or abort would kill pytest.

The logger callback has only the five fixed parameters: ctypes cannot define a variadic function,
and the FMU passes fully formatted text (with '%' doubled) and no variadic arguments.
"""

import _ctypes
import ctypes
import os
import pathlib
import random
import threading
import xml.etree.ElementTree as ET
import zipfile

import pytest

from conftest import CONTROLLER, PLANT, _existing

OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4
MODEL_EXCHANGE, CO_SIMULATION = 0, 1
DO_STEP_STATUS, PENDING_STATUS, LAST_SUCCESSFUL_TIME, TERMINATED = 0, 1, 2, 3
ENV_MARKER = 0x5EED

c_vr_p = ctypes.POINTER(ctypes.c_uint)
LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)


class Callbacks(ctypes.Structure):
    _fields_ = [
        ("logger", LOGGER),
        ("allocateMemory", ctypes.c_void_p),
        ("freeMemory", ctypes.c_void_p),
        ("stepFinished", ctypes.c_void_p),
        ("componentEnvironment", ctypes.c_void_p),
    ]


P, I, S, D, VR = ctypes.c_void_p, ctypes.c_int, ctypes.c_size_t, ctypes.c_double, c_vr_p
SIGNATURES = {
    "fmi2GetTypesPlatform": (ctypes.c_char_p, []),
    "fmi2GetVersion": (ctypes.c_char_p, []),
    "fmi2SetDebugLogging": (I, [P, I, S, ctypes.POINTER(ctypes.c_char_p)]),
    "fmi2Instantiate": (P, [ctypes.c_char_p, I, ctypes.c_char_p, ctypes.c_char_p, ctypes.POINTER(Callbacks), I, I]),
    "fmi2FreeInstance": (None, [P]),
    "fmi2SetupExperiment": (I, [P, I, D, D, I, D]),
    "fmi2EnterInitializationMode": (I, [P]),
    "fmi2ExitInitializationMode": (I, [P]),
    "fmi2Terminate": (I, [P]),
    "fmi2Reset": (I, [P]),
    "fmi2GetReal": (I, [P, VR, S, ctypes.POINTER(D)]),
    "fmi2GetInteger": (I, [P, VR, S, ctypes.POINTER(I)]),
    "fmi2GetBoolean": (I, [P, VR, S, ctypes.POINTER(I)]),
    "fmi2GetString": (I, [P, VR, S, ctypes.POINTER(ctypes.c_char_p)]),
    "fmi2SetReal": (I, [P, VR, S, ctypes.POINTER(D)]),
    "fmi2SetInteger": (I, [P, VR, S, ctypes.POINTER(I)]),
    "fmi2SetBoolean": (I, [P, VR, S, ctypes.POINTER(I)]),
    "fmi2SetString": (I, [P, VR, S, ctypes.POINTER(ctypes.c_char_p)]),
    "fmi2GetFMUstate": (I, [P, ctypes.POINTER(P)]),
    "fmi2SetFMUstate": (I, [P, P]),
    "fmi2FreeFMUstate": (I, [P, ctypes.POINTER(P)]),
    "fmi2SerializedFMUstateSize": (I, [P, P, ctypes.POINTER(S)]),
    "fmi2SerializeFMUstate": (I, [P, P, ctypes.c_char_p, S]),
    "fmi2DeSerializeFMUstate": (I, [P, ctypes.c_char_p, S, ctypes.POINTER(P)]),
    "fmi2GetDirectionalDerivative": (I, [P, VR, S, VR, S, ctypes.POINTER(D), ctypes.POINTER(D)]),
    "fmi2SetRealInputDerivatives": (I, [P, VR, S, ctypes.POINTER(I), ctypes.POINTER(D)]),
    "fmi2GetRealOutputDerivatives": (I, [P, VR, S, ctypes.POINTER(I), ctypes.POINTER(D)]),
    "fmi2DoStep": (I, [P, D, D, I]),
    "fmi2CancelStep": (I, [P]),
    "fmi2GetStatus": (I, [P, I, ctypes.POINTER(I)]),
    "fmi2GetRealStatus": (I, [P, I, ctypes.POINTER(D)]),
    "fmi2GetIntegerStatus": (I, [P, I, ctypes.POINTER(I)]),
    "fmi2GetBooleanStatus": (I, [P, I, ctypes.POINTER(I)]),
    "fmi2GetStringStatus": (I, [P, I, ctypes.POINTER(ctypes.c_char_p)]),
}
assert len(SIGNATURES) == 34

CASES = {"count": 0}


def count(n=1):
    CASES["count"] += n


# ------------------------------------------------------------------------------------------ loading


class Fmu:
    """An unpacked FMU: its library through ctypes, and what the matrix needs from its XML."""

    def __init__(self, fmu_path, tmp):
        with zipfile.ZipFile(fmu_path) as z:
            z.extractall(tmp)
        root = ET.parse(tmp / "modelDescription.xml").getroot()
        self.guid = root.get("guid")
        self.identifier = root.find("CoSimulation").get("modelIdentifier")
        self.so = tmp / "binaries" / "linux64" / f"{self.identifier}.so"
        self.resources = (tmp / "resources").as_uri()
        exp = root.find("DefaultExperiment")
        self.h = float(exp.get("stepSize"))
        self.stop = float(exp.get("stopTime"))
        self.vars = []
        for sv in root.find("ModelVariables"):
            ty = next(iter(sv))
            self.vars.append(dict(name=sv.get("name"), vr=int(sv.get("valueReference")), type=ty.tag,
                                  causality=sv.get("causality", "local"), variability=sv.get("variability", "continuous"),
                                  start=ty.get("start"), min=ty.get("min"), max=ty.get("max")))
        reals = [v for v in self.vars if v["type"] == "Real"]
        self.time_vr = next(v["vr"] for v in reals if v["causality"] == "independent")
        self.input = next(v for v in reals if v["causality"] == "input")
        self.output = next(v for v in reals if v["causality"] == "output")
        self.fixed = next(v for v in reals if v["causality"] == "parameter" and v["variability"] == "fixed"
                          and v["min"] is None and v["max"] is None)
        self.bounded = [v for v in reals if v["causality"] == "parameter" and (v["min"] or v["max"])]
        self.lib = ctypes.CDLL(str(self.so), mode=os.RTLD_LOCAL)
        for name, (res, args) in SIGNATURES.items():
            f = getattr(self.lib, name)
            f.restype, f.argtypes = res, args
            setattr(self, name[4:], f)


@pytest.fixture(scope="module", params=["plant", "controller"])
def fmu(request, tmp_path_factory):
    path = _existing(PLANT if request.param == "plant" else CONTROLLER)
    return Fmu(path, tmp_path_factory.mktemp(request.param))


# ------------------------------------------------------------------------------------------ instances


class Inst:
    """One instance with a capturing logger."""

    def __init__(self, fmu, name=b"abuse"):
        self.fmu = fmu
        self.messages = []
        self.logger = LOGGER(self._log)  # kept alive as long as the instance
        self.callbacks = Callbacks(self.logger, None, None, None, ENV_MARKER)
        self.c = fmu.Instantiate(name, CO_SIMULATION, fmu.guid.encode(), fmu.resources.encode(),
                                 ctypes.byref(self.callbacks), 0, 0)
        assert self.c, f"instantiate failed: {self.messages}"
        self.t = 0.0

    def _log(self, env, name, status, category, message):
        self.messages.append((env, name, status, (category or b"").decode(), (message or b"").decode()))

    def take(self):
        m, self.messages = self.messages, []
        return m

    def expect(self, got, status, *why):
        assert got == status, f"status {got}, expected {status}; log {self.messages}"
        msgs = self.take()
        category = {DISCARD: "logStatusDiscard", ERROR: "logStatusError"}[status]
        assert any(s == status and c == category and all(w in m for w in why) and e == ENV_MARKER and n == b"abuse"
                   for e, n, s, c, m in msgs), f"no {category} message with {why}: {msgs}"
        count()

    def free(self):
        if self.c:
            self.fmu.FreeInstance(self.c)
            self.c = None

    # shorthands
    def setup(self, stop=None):
        stop = self.fmu.stop if stop is None else stop
        return self.fmu.SetupExperiment(self.c, 0, 0.0, 0.0, 1, stop)

    def init(self):
        assert self.setup() == OK
        assert self.fmu.EnterInitializationMode(self.c) == OK
        assert self.fmu.ExitInitializationMode(self.c) == OK
        self.t = 0.0

    def step(self, t=None, h=None):
        t = self.t if t is None else t
        h = self.fmu.h if h is None else h
        s = self.fmu.DoStep(self.c, t, h, 1)
        if s == OK:
            self.t = t + h
        return s

    def set_real(self, vr, x):
        return self.fmu.SetReal(self.c, (ctypes.c_uint * 1)(vr), 1, (ctypes.c_double * 1)(x))

    def get_real(self, vr):
        out = (ctypes.c_double * 1)()
        return self.fmu.GetReal(self.c, (ctypes.c_uint * 1)(vr), 1, out), out[0]

    def usable(self):
        assert self.fmu.Reset(self.c) == OK
        self.init()
        assert self.step() == OK
        s, y = self.get_real(self.fmu.output["vr"])
        assert s == OK and y == y
        self.take()

    def saved_state(self):
        s = ctypes.c_void_p()
        assert self.fmu.GetFMUstate(self.c, ctypes.byref(s)) == OK
        n = ctypes.c_size_t()
        assert self.fmu.SerializedFMUstateSize(self.c, s, ctypes.byref(n)) == OK
        buf = ctypes.create_string_buffer(n.value)
        assert self.fmu.SerializeFMUstate(self.c, s, buf, n.value) == OK
        return s, buf.raw


@pytest.fixture
def inst(fmu):
    i = Inst(fmu)
    yield i
    i.free()


# ------------------------------------------------------------------------------------------ tests


def test_platform_and_version(fmu):
    assert fmu.GetTypesPlatform() == b"default"
    assert fmu.GetVersion() == b"2.0"
    count(2)


def test_instantiate_rejects_bad_arguments_with_a_reason(fmu):
    other_guid = "{00000000-0000-0000-0000-000000000000}"
    cases = [
        ("NULL name", None, CO_SIMULATION, fmu.guid.encode(), "instanceName"),
        ("empty name", b"", CO_SIMULATION, fmu.guid.encode(), "instanceName"),
        ("blank name", b"  ", CO_SIMULATION, fmu.guid.encode(), "instanceName"),
        ("wrong GUID", b"x", CO_SIMULATION, other_guid.encode(), "wrong GUID"),
        ("NULL GUID", b"x", CO_SIMULATION, None, "fmuGUID is NULL"),
        ("ModelExchange", b"x", MODEL_EXCHANGE, fmu.guid.encode(), "Co-Simulation"),
        ("fmuType 5", b"x", 5, fmu.guid.encode(), "fmuType 5"),
    ]
    for what, name, ty, guid, why in cases:
        got = []
        logger = LOGGER(lambda e, n, s, c, m: got.append((e, s, m.decode())))
        cb = Callbacks(logger, None, None, None, ENV_MARKER)
        c = fmu.Instantiate(name, ty, guid, fmu.resources.encode(), ctypes.byref(cb), 0, 0)
        assert not c, what
        assert any(e == ENV_MARKER and s == ERROR and why in m for e, s, m in got), (what, got)
        count()
    assert not fmu.Instantiate(b"x", CO_SIMULATION, fmu.guid.encode(), None, None, 0, 0), "NULL callbacks"
    count()


def _refused_everywhere(fmu, c):
    """Every function that takes an instance, given `c`, which is none: Error, no state made, and
    fmi2FreeInstance of it does nothing."""
    n = ctypes.c_uint(0)
    d, i, s = ctypes.c_double(), ctypes.c_int(), ctypes.c_void_p()
    calls = [
        lambda: fmu.SetDebugLogging(c, 1, 0, None),
        lambda: fmu.SetupExperiment(c, 0, 0, 0, 0, 0),
        lambda: fmu.EnterInitializationMode(c),
        lambda: fmu.ExitInitializationMode(c),
        lambda: fmu.Terminate(c),
        lambda: fmu.Reset(c),
        lambda: fmu.GetReal(c, ctypes.byref(n), 1, ctypes.byref(d)),
        lambda: fmu.SetReal(c, ctypes.byref(n), 1, ctypes.byref(d)),
        lambda: fmu.GetInteger(c, ctypes.byref(n), 1, ctypes.byref(i)),
        lambda: fmu.SetBoolean(c, ctypes.byref(n), 1, ctypes.byref(i)),
        lambda: fmu.GetFMUstate(c, ctypes.byref(s)),
        lambda: fmu.SetFMUstate(c, None),
        lambda: fmu.DeSerializeFMUstate(c, b"12345678", 8, ctypes.byref(s)),
        lambda: fmu.DoStep(c, 0.0, 0.1, 1),
        lambda: fmu.CancelStep(c),
        lambda: fmu.GetStatus(c, 0, ctypes.byref(i)),
        lambda: fmu.GetRealStatus(c, LAST_SUCCESSFUL_TIME, ctypes.byref(d)),
        lambda: fmu.GetBooleanStatus(c, TERMINATED, ctypes.byref(i)),
        lambda: fmu.GetDirectionalDerivative(c, None, 0, None, 0, None, None),
    ]
    for k, call in enumerate(calls):
        assert call() == ERROR, k
    fmu.FreeInstance(c)
    assert not s.value
    count(len(calls) + 1)


def test_null_component_everywhere(fmu):
    _refused_everywhere(fmu, None)


def test_a_freed_instance_and_other_memory_are_refused_everywhere(fmu):
    """A call after fmi2FreeInstance, a second fmi2FreeInstance (each segfaulted), and a pointer to
    memory that never was an instance: Error, nothing read or written through the pointer."""
    freed = Inst(fmu)
    freed.init()
    assert freed.step() == OK
    address = freed.c
    freed.free()
    _refused_everywhere(fmu, address)
    junk = ctypes.create_string_buffer(b"\xa5" * 256, 256)
    _refused_everywhere(fmu, ctypes.addressof(junk))
    assert junk.raw == b"\xa5" * 256
    # A new instance works (and is not mistaken for the freed one's pointer if it gets its address).
    fresh = Inst(fmu)
    fresh.usable()
    fresh.free()


# The FMI 2.0 standard's table (§4.2.4, co-simulation state machine) restricted to the states a synchronous FMU reaches.
STATES = ["instantiated", "initializationMode", "stepComplete", "terminated", "error"]
GETX = {"initializationMode", "stepComplete", "terminated", "error"}
SETX = {"instantiated", "initializationMode", "stepComplete"}
ALLOWED = {
    "SetupExperiment": {"instantiated"},
    "EnterInitializationMode": {"instantiated"},
    "ExitInitializationMode": {"initializationMode"},
    "Terminate": {"stepComplete"},
    "GetReal": GETX,
    "SetReal": SETX,
    "DoStep": {"stepComplete"},
    "CancelStep": set(),
    "GetStatus": {"stepComplete", "terminated"},
    "GetRealStatus": {"stepComplete", "terminated"},
    "GetBooleanStatus": {"stepComplete", "terminated"},
    "GetDirectionalDerivative": GETX,
    "SetRealInputDerivatives": SETX,
    "GetRealOutputDerivatives": {"stepComplete", "terminated", "error"},
    "GetFMUstate": set(STATES),
    "Reset": set(STATES),
    "SetDebugLogging": set(STATES),
}
ALLOWED_RESULT = {"GetStatus": DISCARD, "GetDirectionalDerivative": ERROR, "SetRealInputDerivatives": ERROR,
                  "GetRealOutputDerivatives": ERROR}


def _drive(i, state):
    if state in ("initializationMode",):
        assert i.setup() == OK and i.fmu.EnterInitializationMode(i.c) == OK
    elif state in ("stepComplete", "terminated"):
        i.init()
        assert i.step() == OK
        if state == "terminated":
            assert i.fmu.Terminate(i.c) == OK
    elif state == "error":
        assert i.fmu.ExitInitializationMode(i.c) == ERROR
    i.take()


def _call(i, name):
    f, c, u1 = i.fmu, i.c, (ctypes.c_uint * 1)
    d, n = ctypes.c_double(), ctypes.c_int()
    return {
        "SetupExperiment": lambda: i.setup(),
        "EnterInitializationMode": lambda: f.EnterInitializationMode(c),
        "ExitInitializationMode": lambda: f.ExitInitializationMode(c),
        "Terminate": lambda: f.Terminate(c),
        "GetReal": lambda: i.get_real(f.output["vr"])[0],
        "SetReal": lambda: i.set_real(f.input["vr"], 0.1),
        "DoStep": lambda: i.step(),
        "CancelStep": lambda: f.CancelStep(c),
        "GetStatus": lambda: f.GetStatus(c, DO_STEP_STATUS, ctypes.byref(n)),
        "GetRealStatus": lambda: f.GetRealStatus(c, LAST_SUCCESSFUL_TIME, ctypes.byref(d)),
        "GetBooleanStatus": lambda: f.GetBooleanStatus(c, TERMINATED, ctypes.byref(n)),
        "GetDirectionalDerivative": lambda: f.GetDirectionalDerivative(c, u1(1), 1, u1(1), 1, ctypes.byref(d),
                                                                         ctypes.byref(d)),
        "SetRealInputDerivatives": lambda: f.SetRealInputDerivatives(c, u1(1), 1, (ctypes.c_int * 1)(1),
                                                                       ctypes.byref(d)),
        "GetRealOutputDerivatives": lambda: f.GetRealOutputDerivatives(c, u1(1), 1, (ctypes.c_int * 1)(1),
                                                                         ctypes.byref(d)),
        "GetFMUstate": lambda: _get_and_free_state(i),
        "Reset": lambda: f.Reset(c),
        "SetDebugLogging": lambda: f.SetDebugLogging(c, 1, 0, None),
    }[name]()


def _get_and_free_state(i):
    s = ctypes.c_void_p()
    st = i.fmu.GetFMUstate(i.c, ctypes.byref(s))
    if st == OK:
        assert i.fmu.FreeFMUstate(i.c, ctypes.byref(s)) == OK and not s.value
    return st


def test_every_function_in_every_state(fmu):
    illegal = legal = 0
    for state in STATES:
        for name, allowed in ALLOWED.items():
            i = Inst(fmu)
            try:
                _drive(i, state)
                got = _call(i, name)
                if state in allowed:
                    want = ALLOWED_RESULT.get(name, OK)
                    if want == OK:
                        assert got == OK, (name, state, i.messages)
                        count()
                    else:
                        i.expect(got, want, "not")
                    legal += 1
                else:
                    i.expect(got, ERROR, f"illegal call in state {state}")
                    illegal += 1
                i.usable()
            finally:
                i.free()
    print(f"{fmu.identifier}: {legal} allowed and {illegal} illegal calls")
    assert illegal >= 40


def test_bad_arguments(fmu, inst):
    f, c = fmu, inst.c
    u1, d1 = (ctypes.c_uint * 1), (ctypes.c_double * 1)
    inp, out, fixed = fmu.input["vr"], fmu.output["vr"], fmu.fixed["vr"]
    cases = [
        ("GetReal NULL vr", lambda: f.GetReal(c, None, 1, d1()), ERROR, ["is NULL"]),
        ("GetReal NULL value", lambda: f.GetReal(c, u1(out), 1, None), ERROR, ["is NULL"]),
        ("SetReal NULL vr", lambda: f.SetReal(c, None, 1, d1(0)), ERROR, ["is NULL"]),
        ("SetReal NULL value", lambda: f.SetReal(c, u1(inp), 1, None), ERROR, ["is NULL"]),
        ("GetInteger NULL", lambda: f.GetInteger(c, None, 2, None), ERROR, ["is NULL"]),
        ("SetBoolean NULL", lambda: f.SetBoolean(c, None, 3, None), ERROR, ["is NULL"]),
        ("GetString NULL", lambda: f.GetString(c, None, 1, None), ERROR, ["is NULL"]),
        ("unknown vr", lambda: inst.get_real(99999)[0], ERROR, ["unknown value reference 99999"]),
        ("unknown vr set", lambda: inst.set_real(99999, 1.0), ERROR, ["unknown value reference 99999"]),
        ("set an output", lambda: inst.set_real(out, 1.0), ERROR, ["cannot be set"]),
        ("set time", lambda: inst.set_real(fmu.time_vr, 1.0), ERROR, ["cannot be set"]),
        ("set a fixed parameter after init", lambda: inst.set_real(fixed, 1.0), ERROR, ["cannot be set", "fixed"]),
        ("NaN input", lambda: inst.set_real(inp, float("nan")), ERROR, ["not finite"]),
        ("inf input", lambda: inst.set_real(inp, float("inf")), ERROR, ["not finite"]),
        ("-inf input", lambda: inst.set_real(inp, float("-inf")), ERROR, ["not finite"]),
        ("h = 0", lambda: inst.step(h=0.0), ERROR, ["communicationStepSize"]),
        ("h < 0", lambda: inst.step(h=-fmu.h), ERROR, ["communicationStepSize"]),
        ("h = NaN", lambda: inst.step(h=float("nan")), ERROR, ["communicationStepSize NaN"]),
        ("h = inf", lambda: inst.step(h=float("inf")), ERROR, ["communicationStepSize inf"]),
        ("wrong communication point", lambda: inst.step(t=inst.t + 1.0), ERROR, ["does not match"]),
        ("NaN communication point", lambda: inst.step(t=float("nan")), ERROR, ["does not match"]),
        ("past the stop time", lambda: inst.step(h=fmu.stop), ERROR, ["stop time"]),
        ("unknown log category", lambda: f.SetDebugLogging(c, 1, 1, (ctypes.c_char_p * 1)(b"nope")), ERROR,
         ["unknown log category"]),
        ("NULL category list", lambda: f.SetDebugLogging(c, 1, 2, None), ERROR, ["is NULL"]),
        # A count far beyond the array: refused before the array is read (it aborted the host in
        # the allocator, 32 GB for the names).
        ("2^31 categories", lambda: f.SetDebugLogging(c, 1, 2**31, (ctypes.c_char_p * 1)(b"logAll")), ERROR,
         ["nCategories = 2147483648: more than 4096 categories"]),
        ("GetRealStatus NULL", lambda: f.GetRealStatus(c, LAST_SUCCESSFUL_TIME, None), ERROR, ["NULL"]),
        ("status kind 42", lambda: f.GetRealStatus(c, 42, ctypes.byref(ctypes.c_double())), DISCARD,
         ["invalid status kind"]),
    ]
    for what, call, status, why in cases:
        inst.init()
        assert inst.step() == OK
        inst.take()
        got = call()
        inst.expect(got, status, *why)
        if status == ERROR:
            assert f.Reset(c) == OK, what
        else:
            assert f.Reset(c) == OK
    # A rejected NaN input is not applied: the last good value stays (readable in error state).
    inst.init()
    assert inst.set_real(inp, 0.25) == OK
    assert inst.set_real(inp, float("nan")) == ERROR
    assert inst.get_real(inp) == (OK, 0.25)
    inst.usable()
    count()


def test_parameters_outside_min_max_are_discarded_and_not_applied(fmu, inst):
    assert fmu.bounded, "expected parameters with min/max"
    for v in fmu.bounded:
        x = float(v["min"]) - 1.0 - abs(float(v["min"])) if v["min"] else float(v["max"]) + 1.0 + abs(float(v["max"]))
        assert fmu.Reset(inst.c) == OK
        inst.take()
        inst.expect(inst.set_real(v["vr"], x), DISCARD, "outside", "not applied")
        inst.init()
        s, back = inst.get_real(v["vr"])
        assert s == OK and back == float(v["start"]), (v["name"], back)
        assert inst.step() == OK


def test_bad_serialized_states(fmu, inst):
    inst.init()
    assert inst.step() == OK
    state, good = inst.saved_state()
    assert fmu.FreeFMUstate(inst.c, ctypes.byref(state)) == OK
    rng = random.Random(7)
    flipped = bytearray(good)
    flipped[len(good) // 2] ^= 1
    other = PLANT if fmu.identifier != "HydraulicRobot" else CONTROLLER
    with zipfile.ZipFile(other) as z:
        foreign_guid = ET.fromstring(z.read("modelDescription.xml")).get("guid").encode()
    # The envelope with the other FMU's GUID in place of ours (same length: both are UUIDs).
    foreign = good.replace(fmu.guid.encode(), foreign_guid)
    cases = [
        ("empty", b"", "truncated"),
        ("truncated by one", good[:-1], "truncated"),
        ("half", good[: len(good) // 2], "truncated"),
        ("trailing byte", good + b"\0", "trailing"),
        ("bit flip", bytes(flipped), "checksum"),
        ("random", bytes(rng.randrange(256) for _ in range(len(good))), "bad magic"),
        ("random after magic", b"HYDROARM" + bytes(rng.randrange(256) for _ in range(200)), "version"),
        ("another FMU", foreign, "another FMU"),
    ]
    for what, buf, why in cases:
        inst.take()
        s = ctypes.c_void_p()
        got = fmu.DeSerializeFMUstate(inst.c, buf, len(buf), ctypes.byref(s))
        inst.expect(got, ERROR, why, "invalid FMU state")
        assert not s.value, what
        inst.usable()
        assert inst.step() == OK
    # The good buffer still works after all that.
    s = ctypes.c_void_p()
    assert fmu.DeSerializeFMUstate(inst.c, good, len(good), ctypes.byref(s)) == OK
    assert fmu.SetFMUstate(inst.c, s) == OK
    assert fmu.FreeFMUstate(inst.c, ctypes.byref(s)) == OK
    count()


def _run(fmu, name, u, n=200):
    i = Inst(fmu, name)
    try:
        i.init()
        ys = []
        for k in range(n):
            assert i.set_real(fmu.input["vr"], u * (k % 7) / 7.0) == OK
            assert i.step() == OK
            ys.append(i.get_real(fmu.output["vr"])[1])
        return ys
    finally:
        i.free()


def test_two_threads_match_sequential_runs(fmu):
    # ctypes releases the GIL around foreign calls, so the two instances really step at once.
    seq = [_run(fmu, b"s1", 0.5), _run(fmu, b"s2", -0.8)]
    res = [None, None]

    def work(k, u):
        res[k] = _run(fmu, b"t%d" % k, u)

    threads = [threading.Thread(target=work, args=(k, u)) for k, u in enumerate([0.5, -0.8])]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert res == seq, "threaded results differ from sequential ones"
    count()


def _threads():
    return len(os.listdir("/proc/self/task"))


def test_nothing_of_ours_survives_free_and_unload(fmu, tmp_path):
    """After fmi2FreeInstance no thread or callback of the FMU remains, and the .so can be unloaded."""
    # A private copy of the library, so that unloading it does not disturb the module fixture.
    so = tmp_path / "copy.so"
    so.write_bytes(fmu.so.read_bytes())
    before = _threads()
    lib = ctypes.CDLL(str(so), mode=os.RTLD_LOCAL)
    for name, (res, args) in SIGNATURES.items():
        getattr(lib, name).restype, getattr(lib, name).argtypes = res, args
    calls = []
    logger = LOGGER(lambda *a: calls.append(a))
    cb = Callbacks(logger, None, None, None, ENV_MARKER)
    for _ in range(20):
        c = lib.fmi2Instantiate(b"u", CO_SIMULATION, fmu.guid.encode(), fmu.resources.encode(), ctypes.byref(cb), 0, 1)
        assert c
        assert lib.fmi2SetupExperiment(c, 0, 0, 0, 1, fmu.stop) == OK
        assert lib.fmi2EnterInitializationMode(c) == OK
        assert lib.fmi2ExitInitializationMode(c) == OK
        for k in range(10):
            assert lib.fmi2DoStep(c, k * fmu.h, fmu.h, 1) == OK
        assert lib.fmi2DoStep(c, 0.0, fmu.h, 1) == ERROR  # logs through the callback
        lib.fmi2FreeInstance(c)
    assert calls, "the logger was never called"
    assert _threads() <= before, "the FMU left threads behind"
    n = len(calls)
    handle = lib._handle
    del lib
    _ctypes.dlclose(handle)  # what fmpy does in FMU2Slave.freeInstance
    maps = pathlib.Path("/proc/self/maps").read_text()
    assert str(so) not in maps, "the .so is still mapped after dlclose (a leftover thread-local or thread?)"
    assert len(calls) == n, "a callback arrived after FreeInstance"
    assert _threads() <= before
    count()


@pytest.fixture(scope="module", autouse=True)
def _report_case_count():
    yield
    print(f"\nctypes abuse cases: {CASES['count']}")
