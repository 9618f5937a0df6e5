"""The split plant's FMUs (HydraulicDrive, Arm) and VoltageSource in fmpy: validation, their declared
interfaces, the source's exact voltages, and fmpy's own SSP master on split.ssp against this orchestrator
(Jacobi at 0.1 ms, the fixed-step run, and the coupling loop the system declares).
"""

import csv
import subprocess

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.ssp.simulation import simulate_ssp
from fmpy.validation import validate_fmu

from conftest import FMU_DIR, ORCHESTRATOR, _existing

SPLIT = ("HydraulicDrive", "Arm", "VoltageSource")


@pytest.fixture(scope="module", params=SPLIT)
def split_fmu(request):
    return _existing(FMU_DIR / f"{request.param}.fmu")


def test_fmpy_validates_the_split_fmus(split_fmu):
    problems = validate_fmu(str(split_fmu))
    assert problems == [], "\n".join(problems)


def test_fmpy_validates_the_fmi3_voltage_source():
    # The source has no inputs to interpolate, so it ships as FMI 3.0 too (same binary).
    problems = validate_fmu(str(_existing(FMU_DIR / "fmi3" / "VoltageSource.fmu")))
    assert problems == [], "\n".join(problems)
    res = simulate_fmu(str(FMU_DIR / "fmi3" / "VoltageSource.fmu"), stop_time=0.5, step_size=0.01,
                       output_interval=0.01, output=["valve[1].u"])
    assert np.max(np.abs(res["valve[1].u"] - 2.0 * np.sin(2 * np.pi * res["time"]))) < 1e-12


def test_declared_interfaces():
    drive = read_model_description(str(_existing(FMU_DIR / "HydraulicDrive.fmu")), validate=True)
    arm = read_model_description(str(_existing(FMU_DIR / "Arm.fmu")), validate=True)
    for md in (drive, arm):
        assert md.coSimulation.canInterpolateInputs
        assert md.coSimulation.canGetAndSetFMUstate
    # The drive's torque depends directly on its own joint angle only; nothing else feeds through.
    for unknown in drive.outputs:
        name = unknown.variable.name
        deps = [d.name for d in unknown.dependencies]
        if name.endswith(".tau"):
            assert deps == [name.replace(".tau", ".q")], (name, deps)
        else:
            assert deps == [], (name, deps)
    assert all(u.dependencies == [] for u in arm.outputs)


def test_voltage_source_in_fmpy_gives_the_open_loop_sines():
    res = simulate_fmu(str(_existing(FMU_DIR / "VoltageSource.fmu")), stop_time=1.0, step_size=0.013,
                       output_interval=0.013, output=["valve[1].u", "valve[2].u"])
    t = res["time"]
    assert np.max(np.abs(res["valve[1].u"] - 2.0 * np.sin(2 * np.pi * t))) < 1e-12
    assert np.max(np.abs(res["valve[2].u"] + 1.5 * np.sin(3 * np.pi * t))) < 1e-12


def _orchestrator(tmp_path, *args):
    out = tmp_path / "run.csv"
    proc = subprocess.run([str(ORCHESTRATOR), "run", str(_existing(FMU_DIR / "split.ssp")), "-q",
                           "--stop-time", "0.2", "--record", "arm.joint[*].q", "-o", str(out), *args],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    with out.open() as f:
        rows = list(csv.DictReader(f))
    return {round(float(r["time"]) / 1e-4): (float(r["arm.joint[1].q"]), float(r["arm.joint[2].q"])) for r in rows}


def test_fmpy_runs_split_ssp_like_the_orchestrator(tmp_path, report):
    fmpy = simulate_ssp(str(_existing(FMU_DIR / "split.ssp")), stop_time=0.2, step_size=1e-4)
    ticks = np.rint(fmpy["time"] / 1e-4).astype(int)
    fixed = _orchestrator(tmp_path, "--no-coupling")
    coupled = _orchestrator(tmp_path)
    # Both masters hold the inputs over 0.1 ms steps, but fmpy's SSP master orders and initializes the
    # components its own way (its first row already differs by 1e-7 rad; measured 1.7e-4 rad after 0.2 s).
    # An FMU that misbehaved in fmpy (the arm without its torque falls by degrees) would be far off.
    assert all(np.all(np.isfinite(fmpy[f"arm.joint[{j}].q"])) for j in (1, 2))
    worst = max(abs(fmpy[f"arm.joint[{j}].q"][i] - fixed[k][j - 1]) for i, k in enumerate(ticks)
                for j in (1, 2) if k in fixed)
    report("fmpy simulate_ssp", "split.ssp 0.2 s, max |q - q_orchestrator| (rad)", worst, 1e-3)
    assert worst < 1e-3
    # The declared coupling loop takes far fewer steps and lands on the same trajectory.
    assert len(coupled) < len(fixed) / 5
    worst = max(abs(coupled[k][j] - fixed[k][j]) for k in coupled for j in (0, 1) if k in fixed)
    report("orchestrator coupling loop", "split.ssp 0.2 s, max |q - q_fixed 0.1 ms| (rad)", worst, 1e-4)
    assert worst < 1e-4
