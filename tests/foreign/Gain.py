"""Gain: y = k*u, direct feedthrough; a foreign (pythonfmu) test FMU.

The output follows the input as soon as it is set (no DoStep needed), so a master that re-reads outputs after
setting inputs (Ecos) propagates a value through it within the same step, while a strict Jacobi master lags one
step per Gain.
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Gain(Fmi2Slave):
    author = "hydroarm tests"
    description = "y = k*u (direct feedthrough)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k = 1.0
        self.u = 0.0
        self.register_variable(Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("u", causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        self.register_variable(Real("y", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                                    getter=lambda: self.k * self.u))

    def do_step(self, current_time, step_size):
        return True
