"""FMU PTObserver: the predefined-time disturbance observer of Sec. 3.1 (eqs. 9-15).

A thin pythonfmu adapter over :class:`gptc.observer.PTObserver`.  At each step it reads the
sample x_n(t_k) and the F and u that were held over the elapsed step, and outputs d_hat_k
(held over the next step).
"""

from pythonfmu import DefaultExperiment

from gptc.laws import PTLaw
from gptc.observer import PTObserver as ObserverModel
from gptc_fmi.slave import GptcSlave


class PTObserver(GptcSlave):
    description = "Predefined-time nonsingular sliding-mode disturbance observer (Sec. 3.1, eqs. 9-15)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=2.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("alpha1", 0.2, "1", "exponent alpha1 of u_pt1, in (0, 1)")
        self.parameter("T1", 1.0, "s", "predefined time T1 of the observer")
        self.parameter("p1", 2.0, "1", "gain p1 of u_pt1 (> 0)")
        self.parameter("q1", 1.0, "1", "gain q1 of u_pt1 (> 0)")
        self.parameter("mu1", 1.0, "1", "gain mu1 of u_pt1 (> 0)")
        self.parameter("beta", 1.0, "1/s", "gain beta of the auxiliary system (eq. 9, > 0)")
        self.parameter("e_hat0", 1.0, "1/s2",
                       "initial e_hat (eq. 11): the first estimates are off by beta*e_hat0")
        self.parameter("unit_scale", 1.0, "1",
                       "chain units per plant unit of x_n (180/pi: x_n in rad/s2, chain in deg)")
        self.input("x_n", 0.0, "1/s2", "measured highest chain state x_n, in plant units")
        self.input("F", 0.0, "1/s3", "known dynamics F1 held over the elapsed step")
        self.input("u", 0.0, "1/s3", "chain input u1 held over the elapsed step")
        self.output("d_hat", 0.0, "1/s3", "disturbance estimate d_hat (eq. 10)")
        self.output("e_tilde", 0.0, "1/s2", "observer error e_tilde = e - e_hat (eq. 12)")
        self.model = None

    def initialize(self):
        law = PTLaw(self.alpha1, self.T1, self.p1, self.q1, self.mu1, N=1)
        if not self.unit_scale > 0.0:
            raise ValueError(f"parameter unit_scale must be > 0, got {self.unit_scale!r}")
        self.model = ObserverModel(law, self.beta, e_hat0=self.e_hat0)

    def internal_state(self):
        m = self.model
        return {k: getattr(m, k) for k in ("started", "xhat", "e", "e_tilde", "d_hat")}

    def restore_internal(self, state):
        for k, v in state.items():
            setattr(self.model, k, v)

    def step(self, current_time, step_size):
        self.finite_inputs("x_n", "F", "u")
        self.d_hat = self.model.update(self.unit_scale * self.x_n, self.F, self.u, step_size)
        self.e_tilde = self.model.e_tilde
