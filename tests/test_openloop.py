"""The packaged plant in fmpy reproduces the reference open-loop response (data/reference/openloop_check.csv).

The reference applies u1 = 2 sin(2 pi t), u2 = -1.5 sin(3 pi t) continuously; an FMU sees its input
held over each communication step (zero-order hold), which lags the input by h/2 on average. The
resulting state error is first order in h, so the test checks what that implies rather than a loose
tolerance: the error halves when h halves, and the Richardson extrapolation 2 y(h/2) - y(h), which
cancels the first-order term, agrees with the reference far better than either run.
"""

import csv

import numpy as np

from conftest import ROOT
from fmpy_loop import Slave

OUTPUTS = ["joint[1].q", "joint[2].q", "joint[1].dq", "joint[2].dq",
           "cylinder[1].p", "cylinder[2].p", "valve[1].xv", "valve[2].xv"]
CSV_COLUMNS = ["q1", "q2", "dq1", "dq2", "PL1", "PL2", "xv1", "xv2"]


def _reference():
    with open(ROOT / "data" / "reference" / "openloop_check.csv") as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t"]) for r in rows])
    x = np.array([[float(r[c]) for c in CSV_COLUMNS] for r in rows])
    return t, x


def _run(plant_fmu, h, t_samples):
    s = Slave(plant_fmu, f"openloop-{h}")
    s.setup(0.0, float(t_samples[-1]))
    every = int(round((t_samples[1] - t_samples[0]) / h))
    n = int(round(t_samples[-1] / h))
    out = [s.get(OUTPUTS)]
    for k in range(n):
        t = k * h
        s.set("valve[1].u", 2.0 * np.sin(2 * np.pi * t))
        s.set("valve[2].u", -1.5 * np.sin(3 * np.pi * t))
        s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        if (k + 1) % every == 0:
            out.append(s.get(OUTPUTS))
    s.close()
    return np.array(out)


def test_open_loop_matches_the_reference_to_first_order_in_h(plant_fmu):
    t, ref = _reference()
    scale = np.max(np.abs(ref), axis=0)
    coarse = _run(plant_fmu, 2e-4, t)
    fine = _run(plant_fmu, 1e-4, t)
    assert coarse.shape == ref.shape
    # Start equilibrium exactly as the reference's.
    assert np.allclose(fine[0], ref[0], rtol=1e-11, atol=0)

    e_coarse = np.max(np.abs(coarse - ref), axis=0) / scale
    e_fine = np.max(np.abs(fine - ref), axis=0) / scale
    extrapolated = np.max(np.abs(2 * fine - coarse - ref), axis=0) / scale
    print("open loop, relative max error per output (h = 2e-4, 1e-4, Richardson):")
    for name, a, b, c in zip(OUTPUTS, e_coarse, e_fine, extrapolated):
        print(f"  {name:14s} {a:.2e} {b:.2e} {c:.2e}")
    # The hold error is small at 0.1 ms (a few 1e-3 of each signal's range at most) ...
    assert np.all(e_fine < 5e-3), e_fine
    # ... first order in h ...
    ratio = e_coarse / e_fine
    assert np.all((ratio > 1.6) & (ratio < 2.5)), ratio
    # ... and removing the first-order term leaves a much smaller residual.
    assert np.all(extrapolated < 0.01 * e_fine), extrapolated / e_fine
