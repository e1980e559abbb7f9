"""FMU NATCCController (FMI 3.0): the block
:class:`gptc_fmi.chain_controller.NATCCControllerBlock` on the pythonfmu3 adapter (a module name of
its own: pythonfmu and pythonfmu3 FMUs share one sys.modules)."""

from pythonfmu3 import Fmi3Slave

from gptc_fmi.chain_controller import NATCCControllerBlock
from gptc_fmi.slave3 import GptcSlave3


# (Fmi3Slave named on the class line: pythonfmu3 finds the class by it)
class NATCCController(NATCCControllerBlock, GptcSlave3, Fmi3Slave):
    """The NATCC baseline (ref. [35], reconstructed) as an FMI 3.0 co-simulation FMU."""
