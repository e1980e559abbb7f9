"""FMU FAPTCController (FMI 3.0): the block
:class:`gptc_fmi.chain_controller.FAPTCControllerBlock` on the pythonfmu3 adapter (a module name of
its own: pythonfmu and pythonfmu3 FMUs share one sys.modules)."""

from pythonfmu3 import Fmi3Slave

from gptc_fmi.chain_controller import FAPTCControllerBlock
from gptc_fmi.slave3 import GptcSlave3


# (Fmi3Slave named on the class line: pythonfmu3 finds the class by it)
class FAPTCController(FAPTCControllerBlock, GptcSlave3, Fmi3Slave):
    """The FAPTC baseline (ref. [28], reconstructed) as an FMI 3.0 co-simulation FMU."""
