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


def test_controller_state_restore_continues_identically(controller_fmu):
    names = ["valve[1].u", "valve[2].u", "est[1].b0", "est[2].a1"]
    s = Slave(controller_fmu, "c")
    s.setup(0.0, 2.6)

    def drive(t0, n):
        rows = []
        for k in range(n):
            t = t0 + k * H
            s.set("joint[1].q", np.deg2rad(-15.0) + 0.01 * np.sin(5 * t))
            s.set("joint[2].q", np.deg2rad(70.0) - 0.01 * np.cos(3 * t))
            s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
            rows.append(s.get(names))
        return np.array(rows)

    drive(0.0, 400)
    state = s.fmu.getFMUstate()
    first = drive(0.8, 300)
    s.fmu.setFMUstate(state)
    again = drive(0.8, 300)
    s.fmu.freeFMUstate(state)
    assert np.array_equal(first, again)
    s.close()
