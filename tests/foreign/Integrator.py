"""Integrator: x' = k*u by explicit Euler over each communication step; a foreign (pythonfmu) test FMU.

The output x changes only in DoStep (no direct feedthrough), like the plant's states.
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Integrator(Fmi2Slave):
    author = "hydroarm tests"
    description = "x' = k*u, explicit Euler per communication step"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k = 1.0
        self.x0 = 0.0
        self.u = 0.0
        self.x = 0.0
        self.register_variable(Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("x0", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("u", causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        self.register_variable(Real("x", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))

    def exit_initialization_mode(self):
        self.x = self.x0

    def do_step(self, current_time, step_size):
        self.x += step_size * self.k * self.u
        return True
