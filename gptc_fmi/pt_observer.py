"""Block PTObserver: the predefined-time disturbance observer of Sec. 3.1 (eqs. 9-15).

A thin adapter over :class:`gptc.observer.PTObserver` (the FMUs:
observer_fmu/gptc_pt_observer.py, FMI 2.0, and gptc_pt_observer3.py, FMI 3.0).  At each step it
reads the sample x_n(t_k) and F, u, and outputs d_hat_k (held over the next step).  The F and u it pairs
with the elapsed step are the ones read ``u_delay`` steps earlier (:class:`gptc.timing.InputDelay`):
0 when they reach it in the step they acted over (the Gauss-Seidel order observer, controller,
plant), 1 under a Jacobi master (the default: most third-party hosts step Jacobi), more with
blocks between the controller and the plant.  The master derives it from its stepping.

The elapsed interval a step processes is [t_(k-1), t_k], whose length is the step size of the
previous fmi2DoStep (not the one of this call, which is the interval the new estimate is held
over): so any step pattern a host uses is right, a last step of a few ulp to land on the stop
time included (gptc.observer: an interval that short joins the next one).

At fmi2ExitInitializationMode the outputs are those of the first sample, from the parameters:
d_hat = 0 and e_tilde = -e_hat0 (gptc.observer.PTObserver.first_sample: e = 0 there).

Units: x_n is in the plant's unit of the chain's highest state ([x1]/s^(n-1)), e_hat0 and
e_tilde in chain units (unit_scale times that), F, u and d_hat in chain units / s^n: they depend
on the chain and the plant the observer is connected to, so they declare no unit (FMI units
are static; the paper's layer derives them from the source of x_n, gptc_studies/units.py).
"""

import math


from gptc.observer import OBSERVER_LAW_NAMES, PTObserver as ObserverModel, observer_law
from gptc.timing import InputDelay

from .block import Block, Experiment


class PTObserverBlock(Block):
    """The observer's variables and steps (module docstring); keyword arguments: the adapter's."""

    timing = ({"kind": "input", "parameter": "u_delay", "input": "u", "sample": "x_n"},)
    description = "Predefined-time nonsingular sliding-mode disturbance observer (Sec. 3.1, eqs. 9-15)"
    default_experiment = Experiment(start_time=0.0, stop_time=2.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("alpha1", 0.2, "1", "exponent alpha1 of u_pt1, in (0, 1)")
        self.parameter("T1", 1.0, "s", "predefined time T1 of the observer")
        self.parameter("p1", 2.0, "1", "gain p1 of u_pt1 (> 0)")
        self.parameter("q1", 1.0, "1", "gain q1 of u_pt1 (> 0)")
        self.parameter("mu1", 1.0, "1", "gain mu1 of u_pt1 (> 0)")
        self.parameter("beta", 1.0, "1/s", "gain beta of the auxiliary system (eq. 9, > 0)")
        self.parameter("e_hat0", 1.0, None,
                       "initial e_hat (eq. 11): the first estimates are off by beta*e_hat0; "
                       "chain units [x_n]")
        self.parameter("unit_scale", 1.0, "1",
                       "chain units per plant unit of x_n (180/pi: x_n in rad/s2, chain in deg)")
        self.int_parameter("u_delay", 1,
                           "steps between reading F, u and the step they act over (0: Gauss-"
                           "Seidel order observer, controller, plant; 1: Jacobi master)")
        self.input("x_n", 0.0, None, "measured highest chain state x_n, in plant units")
        self.input("F", 0.0, None, "known dynamics F1 (acting u_delay steps after it is read); "
                                   "chain units [x_n]/s (default 0: none)", optional=True)
        self.input("u", 0.0, None, "chain input u1 (acting u_delay steps after it is read); "
                                   "chain units [x_n]/s")
        self.output("d_hat", 0.0, None, "disturbance estimate d_hat (eq. 10); chain units "
                                        "[x_n]/s")
        self.output("e_tilde", 0.0, None, "observer error e_tilde = e - e_hat (eq. 12); chain "
                                          "units [x_n]")
        self.model = None

    def initialize(self):
        law = observer_law(*(getattr(self, k) for k in OBSERVER_LAW_NAMES))
        if not self.unit_scale > 0.0:
            raise ValueError(f"parameter unit_scale must be > 0, got {self.unit_scale!r}")
        self.model = ObserverModel(law, self.beta, e_hat0=self.e_hat0)
        self.acted = InputDelay(self.u_delay)
        self.elapsed = None  # the length of the interval the next step closes (module docstring)
        if math.isfinite(self.x_n):  # the first sample's (module docstring)
            self.d_hat, self.e_tilde = self.model.first_sample(self.unit_scale * self.x_n)

    def internal_state(self):
        return {"model": self.model.state(), "acted": self.acted.state(), "elapsed": self.elapsed}

    def restore_internal(self, state):
        self.model.restore(state["model"])
        self.acted.restore(state["acted"])
        self.elapsed = state["elapsed"]

    def step(self, current_time, step_size):
        self.finite_inputs("x_n", "F", "u")
        F, u = self.acted((self.F, self.u))
        h = step_size if self.elapsed is None else self.elapsed  # (unused at the first sample)
        self.d_hat = self.model.update(self.unit_scale * self.x_n, F, u, h)
        self.e_tilde = self.model.e_tilde
        self.elapsed = step_size
