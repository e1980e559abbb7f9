"""FMU ChainPlant (FMI 2.0): the block
:class:`gptc_fmi.chain_plant.ChainPlantBlock` on the pythonfmu adapter."""

from gptc_fmi.chain_plant import ChainPlantBlock
from gptc_fmi.slave import GptcSlave


class ChainPlant(ChainPlantBlock, GptcSlave):
    """The integrator chain of Sec. 4.1 as an FMI 2.0 co-simulation FMU."""
