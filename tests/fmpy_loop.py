"""A strict Jacobi co-simulation loop over FMU2Slave instances (fmpy's low-level API), used as the
independent reference our orchestrator is compared with. No direct feedthrough is assumed: at every
communication point all outputs are read, then all inputs set, then every FMU steps once."""

import shutil
import tempfile

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


class Slave:
    """One FMU instance with name -> value reference resolution done once."""

    def __init__(self, fmu_path, instance_name):
        self.md = read_model_description(str(fmu_path))
        self.dir = extract(str(fmu_path), unzipdir=tempfile.mkdtemp(prefix="fmpy-loop-"))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=instance_name)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.fmu.instantiate()

    def setup(self, start, stop, parameters=None):
        self.fmu.setupExperiment(startTime=start, stopTime=stop)
        for name, value in (parameters or {}).items():
            self.set(name, value)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, name, value):
        t = self.types[name]
        if t == "Real":
            self.fmu.setReal([self.vr[name]], [float(value)])
        elif t in ("Integer", "Enumeration"):
            self.fmu.setInteger([self.vr[name]], [int(value)])
        else:
            self.fmu.setBoolean([self.vr[name]], [bool(value)])

    def get(self, names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def jacobi(slaves, connections, record, start, stop, step):
    """slaves: {name: Slave}; connections: [((src, out), (dst, in))]; record: [(inst, var)].
    Returns an array with a time column and one column per recorded variable, one row per
    communication point including the start."""
    n = int(round((stop - start) / step))
    rows = []
    for k in range(n + 1):
        t = start + k * step
        rows.append([t] + [slaves[i].get([v])[0] for i, v in record])
        if k == n:
            break
        values = [slaves[s].get([o])[0] for (s, o), _ in connections]
        for ((_, _), (d, i)), x in zip(connections, values):
            slaves[d].set(i, x)
        for s in slaves.values():
            s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
    return np.array(rows)
