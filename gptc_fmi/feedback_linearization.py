"""Block FeedbackLinearization: sigma''' = F + B delta_c + d (eq. 7) from the NOMINAL model.

A thin adapter over :class:`gptc.linearization.FeedbackLinearization` (the FMUs:
controller_fmu/gptc_feedback_linearization.py, FMI 2.0, and gptc_feedback_linearization3.py,
FMI 3.0; F and B derived symbolically at build time).  Inputs: the measured state (sigma, omega, delta) and, per channel,
the demanded w_i = F_i + u_i (the controllers' u_cmd, with their F inputs at 0: eq. 34 with F
moved here).  Outputs: delta_c = B^-1 (w - F) and, for diagnosis, F.  Stepped after the
controllers and before the plant.
"""

import math


from gptc.linearization import FeedbackLinearization as LinearizationModel

from .block import Block, Experiment
from .vehicle import declare_vehicle, vehicle_of

ANGLES = ("alpha", "beta", "bank")
STATE = (("alpha", "rad"), ("beta", "rad"), ("bank", "rad"), ("wx", "rad/s"), ("wy", "rad/s"),
         ("wz", "rad/s"), ("dx", "rad"), ("dy", "rad"), ("dz", "rad"))


class FeedbackLinearizationBlock(Block):
    """The linearisation's variables and steps (module docstring); keyword arguments: the
    adapter's."""

    description = "Feedback linearisation of the aircraft: delta_c = B^-1 (w - F), eqs. 7-8 (nominal model)"
    default_experiment = Experiment(start_time=0.0, stop_time=1.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        declare_vehicle(self, "nominal")
        self.parameter("max_abs_beta", math.radians(85.0), "rad",
                       "|beta| beyond which B is treated as singular (error)")
        for name, unit in STATE:
            self.input(name, 0.0, unit, f"measured {name}")
        for name in ANGLES:
            self.input(f"w_{name}", 0.0, "rad/s3", f"demanded d^3 {name}/dt^3 = F + u ({name} channel)")
        for name in ("dx", "dy", "dz"):
            self.output(f"{name}_c", 0.0, "rad", f"servo command {name}_c")
        for name in ANGLES:
            self.output(f"F_{name}", 0.0, "rad/s3", f"F of the {name} channel (eq. 7, nominal)")
        self.model = None

    def initialize(self):
        self.model = LinearizationModel(vehicle_of(self), self.max_abs_beta)

    def step(self, current_time, step_size):
        names = [n for n, _ in STATE] + [f"w_{a}" for a in ANGLES]
        self.finite_inputs(*names)
        x = [getattr(self, n) for n, _ in STATE]
        dc, F = self.model.delta_c(x, [getattr(self, f"w_{a}") for a in ANGLES])
        self.dx_c, self.dy_c, self.dz_c = dc
        self.F_alpha, self.F_beta, self.F_bank = F
