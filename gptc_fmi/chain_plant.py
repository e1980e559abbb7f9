"""Block ChainPlant: the integrator chain of Sec. 4.1, x1' = x2, ..., x_n' = b u + d(t).

A thin adapter over :class:`gptc.chain.ChainPlant` and :class:`gptc.disturbance.Disturbance`
(the FMUs: plant_fmu/gptc_chain_plant.py, FMI 2.0, and gptc_chain_plant3.py, FMI 3.0).
The input u is held over each communication step and integrated with fixed-step RK4.
Output x (FMI 2.0: x1..x5, x_i for i > n stay at their start values; FMI 3.0: an array of
length n) and d(t) at the communication point; at exit initialisation mode x_i = x_i_0 and
d(t0).

Units: x1 is dimensionless, x_i in 1/s^(i-1) (declared in FMI 2.0, where each x_i is a variable
of its own; the FMI 3.0 array's elements differ in unit, so it declares none).  u, d and the
disturbance's amplitudes are in 1/s^n and the unmatched disturbance d_u of equation i in 1/s^i:
they depend on the parameters n and du_eq, so they declare no unit (FMI units are static;
README, Modelling choices).
"""

from gptc.chain import ChainPlant as ChainModel
from gptc.disturbance import Disturbance
from gptc.events import Kick

from .block import N_MAX, Block, Chain, Experiment, chain_unit

_DISTURBANCE = (
    # name, start, unit, description
    ("const", 0.0, None, "constant term of d"),
    ("sin_amp", 1.0, None, "amplitude A_s of A_s sin(w_s t + phi_s)"),
    ("sin_freq", 1.0, "rad/s", "angular frequency w_s of the sine term"),
    ("sin_phase", 0.0, "rad", "phase phi_s of the sine term"),
    ("cos_amp", 0.0, None, "amplitude A_c of A_c cos(w_c t + phi_c)"),
    ("cos_freq", 1.0, "rad/s", "angular frequency w_c of the cosine term"),
    ("cos_phase", 0.0, "rad", "phase phi_c of the cosine term"),
    ("pulse_amp", 0.0, None, "height of the rectangular pulse"),
    ("pulse_start", 0.0, "s", "start time of the rectangular pulse"),
    ("pulse_width", 0.0, "s", "duration of the rectangular pulse"),
)

_UNMATCHED = (
    ("const", 0.0, None, "constant term of d_u"),
    ("sin_amp", 0.0, None, "amplitude of a sine term of d_u"),
    ("sin_freq", 1.0, "rad/s", "angular frequency of the sine term of d_u"),
    ("pulse_amp", 0.0, None, "height of a rectangular pulse of d_u"),
    ("pulse_start", 0.0, "s", "start time of the pulse of d_u"),
    ("pulse_width", 0.0, "s", "duration of the pulse of d_u"),
)

_UNITS_TEXT = "x_i in 1/s^(i-1)"


class ChainPlantBlock(Block):
    """The chain plant's variables and steps (module docstring); keyword arguments: the
    adapter's."""

    description = "Integrator chain x1' = x2, ..., x_n' = b*u + d(t) of Sec. 4.1 (RK4 inside each step)"
    default_experiment = Experiment(start_time=0.0, stop_time=10.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.structural("n", 3, f"chain order (1..{N_MAX})")
        self.parameter("b", 100.0, "1", "input gain b in x_n' = b*u + d")
        self.int_parameter("substeps", 10, "RK4 sub-steps per communication step")
        self.chain(Chain("parameter", "x{i}_0", (2.0, 1.0, 0.0, 0.0, 0.0), chain_unit,
                         lambda i: f"initial value of x{i}",
                         f"initial values of x1..xn ({_UNITS_TEXT})"))
        for name, start, unit, text in _DISTURBANCE:
            self.parameter(f"d_{name}", start, unit, f"disturbance: {text}"
                           + ("; unit 1/s^n" if unit is None else ""))
        self.int_parameter("du_eq", 0, "equation i of the unmatched disturbance x_i' = x_(i+1) + "
                                       "d_u (0 = off)")
        for name, start, unit, text in _UNMATCHED:
            self.parameter(f"du_{name}", start, unit, f"unmatched disturbance: {text}"
                           + ("; unit 1/s^du_eq" if unit is None else ""))
        self.parameter("kick_time", 0.0, "s", "time of the state jump x <- x + kick (if any)")
        self.chain(Chain("parameter", "kick_x{i}", [0.0] * N_MAX, chain_unit,
                         lambda i: f"jump of x{i} at kick_time",
                         f"jumps of x1..xn at kick_time ({_UNITS_TEXT})"))
        self.input("u", 0.0, None, "plant input u (x_n' = b*u + d), held over the step; "
                                   "unit 1/s^n")
        self.chain(Chain("output", "x{i}", self.x_0, chain_unit,
                         lambda i: f"chain state x{i} = d^{i - 1}x1/dt^{i - 1} (0 when i > n)",
                         f"chain state x_i = d^(i-1)x1/dt^(i-1), i = 1..n ({_UNITS_TEXT})"))
        self.output("d", 0.0, None, "disturbance d(t) acting on x_n' (truth); unit 1/s^n")
        self.model = None

    def initialize(self):
        """Build the chain and its disturbances from the parameters; x = x_0, d(t0)."""
        if not 1 <= self.n <= N_MAX:
            raise ValueError(f"parameter n must lie in 1..{N_MAX}, got {self.n}")
        dist = Disturbance(**{name: getattr(self, f"d_{name}") for name, *_ in _DISTURBANCE})
        unmatched = Disturbance(**{name: getattr(self, f"du_{name}") for name, *_ in _UNMATCHED})
        self.model = ChainModel(self.n, self.b, self.first_n("x_0"), dist, self.substeps,
                                self.du_eq, unmatched)
        self.kick = Kick(self.kick_time, self.first_n("kick_x"))
        self._publish(self.t0)

    def step(self, current_time, step_size):
        """The kick when due, then RK4 from ``current_time`` over ``step_size`` with u held."""
        self.finite_inputs("u")
        if self.kick.due(current_time, step_size):  # (gptc.events: just after the sample)
            self.model.x = self.kick.apply(self.model.x)
        self.model.step(current_time, step_size, self.u)
        self._publish(current_time + step_size)

    def internal_state(self):
        """The chain state and whether the kick was applied."""
        return {"x": list(self.model.x), "kicked": self.kick.done}

    def restore_internal(self, state):
        """Restore the chain state and the kick's ``state`` (:meth:`internal_state`)."""
        if len(state["x"]) != self.n:
            raise ValueError(f"a chain state of {len(state['x'])} values, n is {self.n}")
        self.model.x = list(state["x"])
        self.kick.done = state["kicked"]

    def _publish(self, t):
        self.x[:self.n] = self.model.x
        self.d = self.model.d(t)
