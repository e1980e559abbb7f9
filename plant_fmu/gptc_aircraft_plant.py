"""FMU AircraftPlant (FMI 2.0): the block
:class:`gptc_fmi.aircraft_plant.AircraftPlantBlock` on the pythonfmu adapter."""

from gptc_fmi.aircraft_plant import AircraftPlantBlock
from gptc_fmi.slave import GptcSlave


class AircraftPlant(AircraftPlantBlock, GptcSlave):
    """The aircraft's attitude dynamics with servos (Sec. 2.2) as an FMI 2.0 co-simulation FMU."""
