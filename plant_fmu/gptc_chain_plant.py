"""FMU ChainPlant: the integrator chain of Sec. 4.1, x1' = x2, ..., x_n' = b u + d(t).

A thin pythonfmu adapter over :class:`gptc.chain.ChainPlant` and :class:`gptc.disturbance.Disturbance`.
The input u is held over each communication step and integrated with fixed-step RK4.
Outputs x1..x5 (x_i for i > n stay 0) and d(t) at the communication point; at
fmi2ExitInitializationMode x_i = x_i_0 and d(t0).

Units: x1 is dimensionless, x_i in 1/s^(i-1) (declared).  u, d and the disturbance's amplitudes
are in 1/s^n and the unmatched disturbance d_u of equation i in 1/s^i: they depend on the
parameters n and du_eq, so they declare no unit (FMI 2.0 units are static; README, Modelling
choices).
"""

from pythonfmu import DefaultExperiment

from gptc.chain import ChainPlant as ChainModel
from gptc.disturbance import Disturbance
from gptc.events import Kick
from gptc_fmi.slave import GptcSlave, chain_unit

N_MAX = 5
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


class ChainPlant(GptcSlave):
    description = "Integrator chain x1' = x2, ..., x_n' = b*u + d(t) of Sec. 4.1 (RK4 inside each step)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.int_parameter("n", 3, f"chain order (1..{N_MAX})")
        self.parameter("b", 100.0, "1", "input gain b in x_n' = b*u + d")
        self.int_parameter("substeps", 10, "RK4 sub-steps per communication step")
        x0 = (2.0, 1.0, 0.0, 0.0, 0.0)
        for i in range(1, N_MAX + 1):
            self.parameter(f"x{i}_0", x0[i - 1], chain_unit(i), f"initial value of x{i}")
        for name, start, unit, text in _DISTURBANCE:
            self.parameter(f"d_{name}", start, unit, f"disturbance: {text}"
                           + ("; unit 1/s^n" if unit is None else ""))
        self.int_parameter("du_eq", 0, "equation i of the unmatched disturbance x_i' = x_(i+1) + "
                                       "d_u (0 = off)")
        for name, start, unit, text in _UNMATCHED:
            self.parameter(f"du_{name}", start, unit, f"unmatched disturbance: {text}"
                           + ("; unit 1/s^du_eq" if unit is None else ""))
        self.parameter("kick_time", 0.0, "s", "time of the state jump x <- x + kick (if any)")
        for i in range(1, N_MAX + 1):
            self.parameter(f"kick_x{i}", 0.0, chain_unit(i), f"jump of x{i} at kick_time")
        self.input("u", 0.0, None, "plant input u (x_n' = b*u + d), held over the step; "
                                   "unit 1/s^n")
        for i in range(1, N_MAX + 1):
            self.output(f"x{i}", x0[i - 1], chain_unit(i),
                        f"chain state x{i} = d^{i - 1}x1/dt^{i - 1} (0 when i > n)")
        self.output("d", 0.0, None, "disturbance d(t) acting on x_n' (truth); unit 1/s^n")
        self.model = None

    def initialize(self):
        if not 1 <= self.n <= N_MAX:
            raise ValueError(f"parameter n must lie in 1..{N_MAX}, got {self.n}")
        dist = Disturbance(**{name: getattr(self, f"d_{name}") for name, *_ in _DISTURBANCE})
        x0 = [getattr(self, f"x{i}_0") for i in range(1, self.n + 1)]
        unmatched = Disturbance(**{name: getattr(self, f"du_{name}") for name, *_ in _UNMATCHED})
        self.model = ChainModel(self.n, self.b, x0, dist, self.substeps, self.du_eq, unmatched)
        self.kick = Kick(self.kick_time,
                         [getattr(self, f"kick_x{i}") for i in range(1, self.n + 1)])
        self._publish(self.t0)

    def step(self, current_time, step_size):
        self.finite_inputs("u")
        if self.kick.due(current_time, step_size):  # (gptc.events: just after the sample)
            self.model.x = self.kick.apply(self.model.x)
        self.model.step(current_time, step_size, self.u)
        self._publish(current_time + step_size)

    def internal_state(self):
        return {"x": list(self.model.x), "kicked": self.kick.done}

    def restore_internal(self, state):
        if len(state["x"]) != self.n:
            raise ValueError(f"a chain state of {len(state['x'])} values, n is {self.n}")
        self.model.x = list(state["x"])
        self.kick.done = state["kicked"]

    def _publish(self, t):
        for i, value in enumerate(self.model.x, start=1):
            setattr(self, f"x{i}", value)
        self.d = self.model.d(t)
