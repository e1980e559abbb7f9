"""FMU GPTController (FMI 2.0): the block
:class:`gptc_fmi.chain_controller.GPTControllerBlock` on the pythonfmu adapter."""

from gptc_fmi.chain_controller import GPTControllerBlock
from gptc_fmi.slave import GptcSlave


class GPTController(GPTControllerBlock, GptcSlave):
    """The global predefined-time backstepping controller as an FMI 2.0 co-simulation FMU."""
