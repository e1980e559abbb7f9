"""FMU FAPTCController: the FAPTC baseline (ref. [28]) as reconstructed in :mod:`gptc.baselines`:
the prescribed-performance backstepping of Sec. 3.3 with the linear law -k e_i in place of u_pt.
Same interface as GPTController."""

import math

from pythonfmu import DefaultExperiment

from gptc.baselines import faptc
from gptc_fmi.chain_controller import ChainControllerSlave


class FAPTCController(ChainControllerSlave):
    description = "FAPTC baseline (ref. [28], reconstructed): prescribed-performance backstepping, linear laws"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=5.0, step_size=1e-3)

    def declare_gains(self):
        self.parameter("k", math.pi / (0.38 * 3.0), "1/s",
                       "gain k of the linear virtual laws -k e_i (default pi/(alpha T), "
                       "Table 1: the linear term of u_pt)")

    def build(self, envelope):
        return faptc(self.n, self.k, envelope)
