"""FMU NATCCController (FMI 2.0): the block
:class:`gptc_fmi.chain_controller.NATCCControllerBlock` on the pythonfmu adapter."""

from gptc_fmi.chain_controller import NATCCControllerBlock
from gptc_fmi.slave import GptcSlave


class NATCCController(NATCCControllerBlock, GptcSlave):
    """The NATCC baseline (ref. [35], reconstructed) as an FMI 2.0 co-simulation FMU."""
