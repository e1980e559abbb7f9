"""FMU GPTController: the global predefined-time backstepping controller (Sec. 3.2-3.3).

A thin pythonfmu adapter over :class:`gptc.backstepping.GPTController`.  At each step it reads
the states x1..xn, the reference x1d and its derivatives (unconnected inputs keep their start
values: a constant reference), F1 and d_hat, and outputs u1 of eq. 34 and the plant input
u_cmd = u1 / b, held over the step.
"""

from pythonfmu import DefaultExperiment

from gptc.backstepping import GPTController as ControllerModel
from gptc.laws import PTLaw
from gptc.performance import PerformanceFunction
from gptc_fmi.slave import GptcSlave, chain_unit

N_MAX = 5


class GPTController(GptcSlave):
    description = "Global predefined-time backstepping controller with C-infinity envelope (Sec. 3.2-3.3)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=5.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.int_parameter("n", 3, f"chain order (1..{N_MAX})")
        self.parameter("alpha", 0.38, "1", "exponent alpha of u_pt, in (0, 1)")
        self.parameter("T", 3.0, "s", "predefined time T (of u_pt and of rho)")
        self.parameter("p", 1.0, "1", "gain p of u_pt (> 0)")
        self.parameter("q", 1.0, "1", "gain q of u_pt (> 0)")
        self.parameter("mu", 1.0, "1", "gain mu of u_pt (> 0)")
        self.parameter("rho0", 5.0, "1", "envelope rho(0) (eq. 16), > rhoT")
        self.parameter("rhoT", 0.1, "1", "envelope rho(t >= T) (eq. 16), > 0")
        self.parameter("b", 100.0, "1", "plant input gain: u_cmd = u / (b * unit_scale)")
        self.parameter("unit_scale", 1.0, "1",
                       "chain units per plant unit (180/pi: plant in rad, chain in deg); "
                       "x_i and x1d inputs are in plant units")
        self.parameter("eps", 1e-6, "1",
                       "regularisation width of sig(e)^k in the derivatives (0 < eps)")
        for i in range(1, N_MAX + 1):
            self.input(f"x{i}", 0.05 if i == 1 else 0.0, chain_unit(i),
                       f"chain state x{i} (used when n >= {i})")
        self.input("x1d", 0.0, "1", "reference x1d")
        for k in range(1, N_MAX + 1):
            self.input(f"x1d_d{k}", 0.0, chain_unit(k + 1),
                       f"reference derivative d^{k}x1d/dt^{k} (used when n >= {max(k - 1, 1)})")
        self.input("F", 0.0, "1/s3", "known dynamics F1 (x_n' = F1 + u1 + d)")
        self.input("d_hat", 0.0, "1/s3", "disturbance estimate d_hat")
        self.output("u", 0.0, "1/s3", "control u1 of eq. 34 (chain input)")
        self.output("u_cmd", 0.0, "1/s3", "plant input u1 / (b * unit_scale), in plant units")
        self.output("delta1", 0.0, "1", "tracking error Delta1 = x1 - x1d (eq. 18), chain units")
        self.output("rho", 5.0, "1", "envelope rho(t) at the sample time (eq. 16)")
        self.output("e1", 0.0, "1", "transformed error e1 = tan(pi Delta1 / (2 rho)) (eq. 19)")
        self.model = None

    def initialize(self):
        if not 1 <= self.n <= N_MAX:
            raise ValueError(f"parameter n must lie in 1..{N_MAX}, got {self.n}")
        if not self.eps > 0.0:
            raise ValueError(f"parameter eps must be > 0, got {self.eps!r}")
        if self.b == 0.0:
            raise ValueError("parameter b must be non-zero")
        if not self.unit_scale > 0.0:
            raise ValueError(f"parameter unit_scale must be > 0, got {self.unit_scale!r}")
        law = PTLaw(self.alpha, self.T, self.p, self.q, self.mu, N=self.n, eps=self.eps)
        self.model = ControllerModel(self.n, law, PerformanceFunction(self.rho0, self.rhoT, self.T))

    def step(self, current_time, step_size):
        n = self.n
        xs = [f"x{i}" for i in range(1, n + 1)]
        refs = ["x1d"] + [f"x1d_d{k}" for k in range(1, n + 1)]
        self.finite_inputs(*xs, *refs, "F", "d_hat")
        k = self.unit_scale
        result = self.model.control(current_time, [k * getattr(self, v) for v in xs],
                                    [k * getattr(self, v) for v in refs], self.F, self.d_hat)
        self.u = result.u
        self.u_cmd = result.u / (self.b * k)
        self.delta1, self.rho, self.e1 = result.delta1, result.rho, result.errors[0]
