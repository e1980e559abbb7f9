"""FMU FAPTCController (FMI 2.0): the block
:class:`gptc_fmi.chain_controller.FAPTCControllerBlock` on the pythonfmu adapter."""

from gptc_fmi.chain_controller import FAPTCControllerBlock
from gptc_fmi.slave import GptcSlave


class FAPTCController(FAPTCControllerBlock, GptcSlave):
    """The FAPTC baseline (ref. [28], reconstructed) as an FMI 2.0 co-simulation FMU."""
