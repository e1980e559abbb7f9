"""FMU GPTController (FMI 3.0): the block
:class:`gptc_fmi.chain_controller.GPTControllerBlock` on the pythonfmu3 adapter (a module name of
its own: pythonfmu and pythonfmu3 FMUs share one sys.modules)."""

from pythonfmu3 import Fmi3Slave

from gptc_fmi.chain_controller import GPTControllerBlock
from gptc_fmi.slave3 import GptcSlave3


# (Fmi3Slave named on the class line: pythonfmu3 finds the class by it)
class GPTController(GPTControllerBlock, GptcSlave3, Fmi3Slave):
    """The global predefined-time backstepping controller as an FMI 3.0 co-simulation FMU."""
