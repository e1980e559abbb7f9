"""FMU NATCCController: the NATCC baseline (ref. [35]) as reconstructed in :mod:`gptc.baselines`:
chain feedback with the time-varying gain g(t) = min(T/(T - t), g_max), fixed after T; no
envelope (rho is reported for comparison only; the output e1 is Delta1 / rho, as NATCC has no
error transform).  Same interface as GPTController."""

from pythonfmu import DefaultExperiment

from gptc.baselines import NATCCController as NATCCModel
from gptc_fmi.chain_controller import ChainControllerSlave


class NATCCController(ChainControllerSlave):
    description = "NATCC baseline (ref. [35], reconstructed): arbitrary-time convergence by a 1/(T - t) gain"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=5.0, step_size=1e-3)

    def declare_gains(self):
        self.parameter("lam", 1.0, "1/s", "pole -lam of the chain feedback at t = 0")
        self.parameter("g_max", 50.0, "1", "cap of the time-varying gain T/(T - t), held after T")

    def build(self, envelope):
        return NATCCModel(self.n, self.lam, self.T, self.g_max, envelope)
