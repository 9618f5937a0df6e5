"""SignalSource: two sampled sinusoids, a foreign (pythonfmu) test FMU.

y_i(t) = offset_i + amplitude_i * sin(2*pi*frequency_i * t_k), with t_k = start + k*Ts and
k = round((t - start)/Ts) for the communication point t. The value is a function of the sample index k only, so
a master that accumulates time in floating point (t += h) sees exactly the same values as one that computes
t0 + n*h, and a test can rebuild the signal bit for bit with `value()` on the grid start + k*Ts.
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

CHANNELS = (1, 2)


def value(offset: float, amplitude: float, frequency: float, t_k: float) -> float:
    """The output at the sample time t_k (shared by the FMU and by the tests that rebuild the signal)."""
    return offset + amplitude * math.sin(2.0 * math.pi * frequency * t_k)


class SignalSource(Fmi2Slave):
    author = "hydroarm tests"
    description = "Two sampled sinusoids y1, y2 (piecewise constant between samples Ts)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.Ts = 0.002
        self.start = 0.0
        self.k = 0
        for i in CHANNELS:
            setattr(self, f"offset{i}", 0.0)
            setattr(self, f"amplitude{i}", 1.0)
            setattr(self, f"frequency{i}", float(i))
            setattr(self, f"y{i}", 0.0)
        self.register_variable(Real("Ts", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        for i in CHANNELS:
            for name in ("offset", "amplitude", "frequency"):
                self.register_variable(Real(f"{name}{i}", causality=Fmi2Causality.parameter,
                                            variability=Fmi2Variability.fixed))
        for i in CHANNELS:
            self.register_variable(Real(f"y{i}", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete))

    def _publish(self):
        t_k = self.start + self.k * self.Ts
        for i in CHANNELS:
            setattr(self, f"y{i}", value(getattr(self, f"offset{i}"), getattr(self, f"amplitude{i}"),
                                         getattr(self, f"frequency{i}"), t_k))

    def setup_experiment(self, start_time, stop_time, tolerance):
        self.start = start_time

    def enter_initialization_mode(self):
        self.k = 0
        self._publish()

    def exit_initialization_mode(self):
        self.k = 0
        self._publish()

    def do_step(self, current_time, step_size):
        self.k = round((current_time + step_size - self.start) / self.Ts)
        self._publish()
        return True
