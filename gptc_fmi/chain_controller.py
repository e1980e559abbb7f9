"""The blocks of the chain controllers (GPTController, FAPTCController, NATCCController) and the
interface they share: same parameters where they apply, same inputs and outputs, so a scenario
swaps one for another by changing the FMU path only (the FMUs: controller_fmu/gptc_*.py, FMI
2.0, and gptc_*3.py, FMI 3.0).

The chain inputs: x (FMI 2.0: x1..x5, FMI 3.0: an array of length n) and x1d_d, the derivatives
1..n of the reference x1d (FMI 2.0: x1d_d1..x1d_d5).

Timing: the control computed from the sample at t_k acts ``delay_steps`` communication steps
later (0 in the Gauss-Seidel order observer, controller, plant; 1 under a Jacobi master, the
default since most third-party hosts step Jacobi; 2 under Jacobi with the aircraft's
linearisation between controller and plant).  The law is then evaluated on the chain state
predicted for t_k + delay_steps h (:class:`gptc.timing.DelayCompensator`); ``delta1`` and ``rho``
report the sample itself.  The master derives the value from its stepping.

At exit initialisation mode the outputs that describe the sample at the start time are
computed from the parameters and the inputs set: rho = rho(t0), delta1 = x1 - x1d, e1 (the
law's transformed error of that sample, when it is defined); u and u_cmd report the control in
flight before the first law evaluation (their start values, which the delay compensation
assumes: what a Jacobi host applies over the first step).

Units: the inputs x_i, x1d and its derivatives are in the plant's unit of x1 over s^(i-1) (the
"plant units"); delta1, rho, rho0 and rhoT are in chain units (unit_scale times the plant's unit
of x1: deg for the aircraft), u, F and d_hat in chain units / s^n, u_cmd in plant units / s^n.
They depend on n and on what the block is connected to, so they declare no unit in
modelDescription.xml (FMI units are static); each description states it, and the paper's
layer derives them (gptc_studies/units.py).  e1 is dimensionless.
"""

import math

from gptc.backstepping import GPTController as GPTModel
from gptc.baselines import NATCCController as NATCCModel, faptc
from gptc.laws import PTLaw
from gptc.performance import PerformanceFunction
from gptc.timing import DelayCompensator

from .block import N_MAX, Block, Chain, Experiment


_INPUTS = ("x", "x1d", "x1d_d", "F", "d_hat")  # the inputs the law reads, checked finite


def chain_units(unit_scale: float, values):
    """Plant-unit inputs ``values`` (x_i, x1d and its derivatives) in chain units: times
    ``unit_scale`` (module docstring)."""
    return [unit_scale * v for v in values]


def plant_input(u: float, b: float, unit_scale: float) -> float:
    """u_cmd = u1 / (b unit_scale): the plant input of the chain input ``u`` = u1."""
    return u / (b * unit_scale)


class ChainControllerBlock(Block):
    """Subclasses declare their own gains in ``declare_gains`` and build ``self.model`` (an object
    with ``control(t, x, ref, F, d_hat) -> gptc.backstepping.ControlResult``) in ``build``;
    keyword arguments: the adapter's."""

    default_experiment = Experiment(start_time=0.0, stop_time=5.0, step_size=1e-3)

    timing = ({"kind": "computation", "parameter": "delay_steps", "sample": "x1",
               "output": "u_cmd"},)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.structural("n", 3, f"chain order (1..{N_MAX})")
        self.parameter("T", 3.0, "s", "predefined time T (of the law and of rho)")
        self.declare_gains()
        self.parameter("rho0", 5.0, None, "envelope rho(0) (eq. 16), > rhoT; chain units")
        self.parameter("rhoT", 0.1, None, "envelope rho(t >= T) (eq. 16), > 0; chain units")
        self.parameter("b", 100.0, "1", "plant input gain: u_cmd = u / (b * unit_scale)")
        self.parameter("unit_scale", 1.0, "1",
                       "chain units per plant unit (180/pi: plant in rad, chain in deg); "
                       "x_i and x1d inputs are in plant units")
        self.int_parameter("delay_steps", 1,
                           "steps between the sample and the step over which u acts (0: Gauss-"
                           "Seidel order observer, controller, plant; 1: Jacobi master)")
        self.chain(Chain("input", "x{i}", [0.05] + [0.0] * (N_MAX - 1), lambda i: None,
                         lambda i: f"chain state x{i} (used when n >= {i}); plant units "
                                   f"[x1]/s^{i - 1}",
                         "chain state x_i, i = 1..n; plant units [x1]/s^(i-1)",
                         used_from=lambda i: ("n", i) if i > 1 else None))
        self.input("x1d", 0.0, None, "reference x1d; plant units [x1] (default 0: regulation)",
                   optional=True)
        self.chain(Chain("input", "x1d_d{i}", [0.0] * N_MAX, lambda k: None,
                         lambda k: f"reference derivative d^{k}x1d/dt^{k} (used when n >= {k}); "
                                   f"plant units [x1]/s^{k} (default 0: a constant reference)",
                         "reference derivatives d^k x1d/dt^k, k = 1..n; plant units [x1]/s^k "
                         "(default 0: a constant reference)",
                         used_from=lambda k: ("n", k), optional=True))
        self.input("F", 0.0, None, "known dynamics F1 (x_n' = F1 + u1 + d); chain units/s^n "
                                   "(default 0: none)", optional=True)
        self.input("d_hat", 0.0, None, "disturbance estimate d_hat; chain units/s^n")
        self.output("u", 0.0, None, "control u1 (chain input); chain units/s^n")
        self.output("u_cmd", 0.0, None,
                    "plant input u1 / (b * unit_scale); plant units [x1]/s^n")
        self.output("delta1", 0.0, None,
                    "tracking error Delta1 = x1 - x1d (eq. 18); chain units")
        self.output("rho", 5.0, None, "envelope rho(t) at the sample time (eq. 16); chain units")
        self.output("e1", 0.0, "1", "transformed error e1 = tan(pi Delta1 / (2 rho)) (eq. 19)")
        self.model = None

    def declare_gains(self) -> None:
        """Register the controller's own gain parameters (subclasses; called after n and T)."""
        raise NotImplementedError

    def build(self, envelope: PerformanceFunction):
        """The controller model (subclasses) for the performance function ``envelope`` (rho(t)
        of eq. 16, from T, rho0 and rhoT), built at fmi2ExitInitializationMode."""
        raise NotImplementedError

    def initialize(self):
        """Check n, b and unit_scale, build the law (:meth:`build`) and its delay compensation
        and report the sample at the start time."""
        if not 1 <= self.n <= N_MAX:
            raise ValueError(f"parameter n must lie in 1..{N_MAX}, got {self.n}")
        if self.b == 0.0:
            raise ValueError("parameter b must be non-zero")
        if not self.unit_scale > 0.0:
            raise ValueError(f"parameter unit_scale must be > 0, got {self.unit_scale!r}")
        self.model = self.build(PerformanceFunction(self.rho0, self.rhoT, self.T))
        self.compensator = DelayCompensator(self.delay_steps, initial=self.u)
        self._initial_sample()

    def _samples(self):
        """(x, ref): the chain state and the reference with its derivatives, in chain units."""
        k = self.unit_scale
        return (chain_units(k, self.first_n("x")),
                chain_units(k, [self.x1d] + self.first_n("x1d_d")))

    def _initial_sample(self) -> None:
        """The outputs of the sample at the start time (module docstring): rho(t0), delta1 and,
        when the law is defined there (the error inside the envelope, finite inputs), e1."""
        self.rho = self.model.envelope(self.t0)
        try:
            self.finite_inputs(*_INPUTS)
        except ValueError:  # reported by the first step
            return
        for name, value in DelayCompensator.first_sample(
                self.model, self.t0, *self._samples(), self.F, self.d_hat).items():
            setattr(self, name, value)

    def internal_state(self):
        """The controls in flight (the delay compensation's)."""
        return {"in_flight": self.compensator.state()}

    def restore_internal(self, state):
        """Restore the controls in flight of ``state`` (:meth:`internal_state`)."""
        self.compensator.restore(state["in_flight"])

    def step(self, current_time, step_size):
        """The law at ``current_time`` (s): the inputs in chain units (times unit_scale), the
        state predicted over delay_steps steps of ``step_size`` (s), then u, u_cmd, delta1,
        rho and e1 (delta1 and rho of the sample)."""
        self.finite_inputs(*_INPUTS)
        x, ref = self._samples()
        result = self.compensator.control(self.model, current_time, x, ref, self.F,
                                          self.d_hat, step_size)
        self.u = result.u
        self.u_cmd = plant_input(result.u, self.b, self.unit_scale)
        self.delta1, self.rho, self.e1 = result.delta1, result.rho, result.errors[0]


class GPTControllerBlock(ChainControllerBlock):
    """The global predefined-time backstepping controller (Sec. 3.2-3.3) over
    :class:`gptc.backstepping.GPTController`: u1 of eq. 34; keyword arguments: the adapter's."""

    description = "Global predefined-time backstepping controller with C-infinity envelope (Sec. 3.2-3.3)"

    def declare_gains(self):
        """alpha, p, q, mu of u_pt and the regularisation width eps."""
        self.parameter("alpha", 0.38, "1", "exponent alpha of u_pt, in (0, 1)")
        self.parameter("p", 1.0, "1", "gain p of u_pt (> 0)")
        self.parameter("q", 1.0, "1", "gain q of u_pt (> 0)")
        self.parameter("mu", 1.0, "1", "gain mu of u_pt (> 0)")
        self.parameter("eps", 1e-6, "1",
                       "regularisation width of sig(e)^k in the derivatives (0 < eps)")

    def build(self, envelope):
        """The GPTController of the gains for the ``envelope``."""
        if not self.eps > 0.0:
            raise ValueError(f"parameter eps must be > 0, got {self.eps!r}")
        law = PTLaw(self.alpha, self.T, self.p, self.q, self.mu, N=self.n, eps=self.eps)
        return GPTModel(self.n, law, envelope)


class FAPTCControllerBlock(ChainControllerBlock):
    """The FAPTC baseline (ref. [28]) as reconstructed in :mod:`gptc.baselines`: the
    prescribed-performance backstepping of Sec. 3.3 with the linear law -k e_i in place of u_pt;
    keyword arguments: the adapter's."""

    description = "FAPTC baseline (ref. [28], reconstructed): prescribed-performance backstepping, linear laws"

    def declare_gains(self):
        """The gain k of the linear laws."""
        self.parameter("k", math.pi / (0.38 * 3.0), "1/s",
                       "gain k of the linear virtual laws -k e_i (default pi/(alpha T), "
                       "Table 1: the linear term of u_pt)")

    def build(self, envelope):
        """The FAPTC controller of gain k for the ``envelope``."""
        return faptc(self.n, self.k, envelope)


class NATCCControllerBlock(ChainControllerBlock):
    """The NATCC baseline (ref. [35]) as reconstructed in :mod:`gptc.baselines`: chain feedback
    with the time-varying gain g(t) = min(T/(T - t), g_max), fixed after T; no envelope (rho is
    reported for comparison only; the output e1 is Delta1 / rho, as NATCC has no error
    transform); keyword arguments: the adapter's."""

    description = "NATCC baseline (ref. [35], reconstructed): arbitrary-time convergence by a 1/(T - t) gain"

    def declare_gains(self):
        """The pole lam at t = 0 and the gain cap g_max."""
        self.parameter("lam", 1.0, "1/s", "pole -lam of the chain feedback at t = 0")
        self.parameter("g_max", 50.0, "1", "cap of the time-varying gain T/(T - t), held after T")

    def build(self, envelope):
        """The NATCC controller for the ``envelope`` (reported only)."""
        return NATCCModel(self.n, self.lam, self.T, self.g_max, envelope)
