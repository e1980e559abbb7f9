"""FMU GPTController: the global predefined-time backstepping controller (Sec. 3.2-3.3).

A thin pythonfmu adapter over :class:`gptc.backstepping.GPTController`.  At each step it reads
the states x1..xn, the reference x1d and its derivatives (unconnected inputs keep their start
values: a constant reference), F1 and d_hat, and outputs u1 of eq. 34 and the plant input
u_cmd = u1 / (b unit_scale), held over the step.
"""

from pythonfmu import DefaultExperiment

from gptc.backstepping import GPTController as ControllerModel
from gptc.laws import PTLaw
from gptc_fmi.chain_controller import ChainControllerSlave


class GPTController(ChainControllerSlave):
    description = "Global predefined-time backstepping controller with C-infinity envelope (Sec. 3.2-3.3)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=5.0, step_size=1e-3)

    def declare_gains(self):
        self.parameter("alpha", 0.38, "1", "exponent alpha of u_pt, in (0, 1)")
        self.parameter("p", 1.0, "1", "gain p of u_pt (> 0)")
        self.parameter("q", 1.0, "1", "gain q of u_pt (> 0)")
        self.parameter("mu", 1.0, "1", "gain mu of u_pt (> 0)")
        self.parameter("eps", 1e-6, "1",
                       "regularisation width of sig(e)^k in the derivatives (0 < eps)")

    def build(self, envelope):
        if not self.eps > 0.0:
            raise ValueError(f"parameter eps must be > 0, got {self.eps!r}")
        law = PTLaw(self.alpha, self.T, self.p, self.q, self.mu, N=self.n, eps=self.eps)
        return ControllerModel(self.n, law, envelope)
