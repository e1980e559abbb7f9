"""FMU AircraftPlant (FMI 3.0): the block
:class:`gptc_fmi.aircraft_plant.AircraftPlantBlock` on the pythonfmu3 adapter (a module name of
its own: pythonfmu and pythonfmu3 FMUs share one sys.modules)."""

from pythonfmu3 import Fmi3Slave

from gptc_fmi.aircraft_plant import AircraftPlantBlock
from gptc_fmi.slave3 import GptcSlave3


# (Fmi3Slave named on the class line: pythonfmu3 finds the class by it)
class AircraftPlant(AircraftPlantBlock, GptcSlave3, Fmi3Slave):
    """The aircraft's attitude dynamics with servos (Sec. 2.2) as an FMI 3.0 co-simulation FMU."""
