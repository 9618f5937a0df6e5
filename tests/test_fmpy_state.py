"""Several instances in one process, and FMU state get/set/serialize, driven by fmpy's FMU2Slave."""

import numpy as np

from fmpy_loop import Slave

H = 0.002


def _drive_plant(slave, t0, n, out):
    """Steps the plant with a known open-loop input; returns joint angles after every step."""
    rows = []
    for k in range(n):
        t = t0 + k * H
        slave.set("valve[1].u", 2.0 * np.sin(2 * np.pi * t))
        slave.set("valve[2].u", -1.5 * np.sin(3 * np.pi * t))
        slave.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        rows.append(slave.get(out))
    return np.array(rows)


def test_two_plant_instances_interleaved_equal_single_runs(plant_fmu):
    out = ["joint[1].q", "joint[2].q", "cylinder[1].p"]
    single = Slave(plant_fmu, "single")
    single.setup(0.0, 1.0)
    ref = _drive_plant(single, 0.0, 250, out)
    single.close()

    a, b = Slave(plant_fmu, "a"), Slave(plant_fmu, "b")
    a.setup(0.0, 1.0)
    b.setup(0.0, 1.0, {"payload.m": 5.0})
    rows = []
    for k in range(250):
        t = k * H
        for s, sign in ((a, 1.0), (b, -1.0)):
            s.set("valve[1].u", sign * 2.0 * np.sin(2 * np.pi * t))
            s.set("valve[2].u", sign * -1.5 * np.sin(3 * np.pi * t))
            s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        rows.append(a.get(out))
    a.close()
    b.close()
    assert np.array_equal(np.array(rows), ref), "instance a was disturbed by instance b"


def test_fmu_state_restore_and_serialization_continue_identically(plant_fmu):
    out = ["joint[1].q", "joint[2].q", "cylinder[1].p", "valve[1].xv"]
    s = Slave(plant_fmu, "s")
    s.setup(0.0, 2.0)
    _drive_plant(s, 0.0, 250, out)  # to t = 0.5
    state = s.fmu.getFMUstate()
    first = _drive_plant(s, 0.5, 250, out)
    s.fmu.setFMUstate(state)
    again = _drive_plant(s, 0.5, 250, out)
    assert np.array_equal(first, again)

    blob = s.fmu.serializeFMUstate(state)
    s.fmu.freeFMUstate(state)
    other = Slave(plant_fmu, "other")
    other.setup(0.0, 2.0)
    restored = other.fmu.deSerializeFMUstate(blob)
    other.fmu.setFMUstate(restored)
    third = _drive_plant(other, 0.5, 250, out)
    other.fmu.freeFMUstate(restored)
    assert np.array_equal(first, third)
    s.close()
    other.close()


CONTROLLER_OUT = ["valve[1].u", "valve[2].u", "est[1].b0", "est[2].a1", "est[1].d1", "aff[1].down", "error[2]"]


def _drive_controller(slave, t0, n, sign=1.0):
    """Steps the controller with a measured angle that wobbles around the reference start; returns outputs."""
    rows = []
    for k in range(n):
        t = t0 + k * H
        slave.set("joint[1].q", np.deg2rad(-15.0) + sign * 0.01 * np.sin(5 * t))
        slave.set("joint[2].q", np.deg2rad(70.0) - sign * 0.01 * np.cos(3 * t))
        slave.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        rows.append(slave.get(CONTROLLER_OUT))
    return np.array(rows)


def test_two_controller_instances_interleaved_equal_single_runs(controller_fmu):
    single = Slave(controller_fmu, "single")
    single.setup(0.0, 2.6)
    ref = _drive_controller(single, 0.0, 1300)
    single.close()

    # b runs another scheme on other measurements; it must not disturb a (no shared state in the library).
    a, b = Slave(controller_fmu, "a"), Slave(controller_fmu, "b")
    a.setup(0.0, 2.6)
    b.setup(0.0, 2.6, {"scheme": 1, "lambda": 0.99})
    rows = []
    for k in range(1300):
        rows.append(_drive_controller(a, k * H, 1)[0])
        other = _drive_controller(b, k * H, 1, sign=-1.0)[0]
    a.close()
    b.close()
    rows = np.array(rows)
    assert not np.array_equal(other, rows[-1]), "b should have computed something else"
    assert np.array_equal(rows, ref), "instance a was disturbed by instance b"


def test_controller_state_restore_and_serialization_continue_identically(controller_fmu):
    s = Slave(controller_fmu, "c")
    s.setup(0.0, 2.6)
    _drive_controller(s, 0.0, 400)  # to t = 0.8: the estimators have moved
    state = s.fmu.getFMUstate()
    first = _drive_controller(s, 0.8, 300)
    s.fmu.setFMUstate(state)
    again = _drive_controller(s, 0.8, 300)
    assert np.array_equal(first, again)

    blob = s.fmu.serializeFMUstate(state)
    s.fmu.freeFMUstate(state)
    other = Slave(controller_fmu, "other")
    other.setup(0.0, 2.6)
    restored = other.fmu.deSerializeFMUstate(blob)
    other.fmu.setFMUstate(restored)
    other.fmu.freeFMUstate(restored)
    third = _drive_controller(other, 0.8, 300)
    assert np.array_equal(first, third)
    s.close()
    other.close()
