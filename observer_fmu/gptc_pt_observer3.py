"""FMU PTObserver (FMI 3.0): the block
:class:`gptc_fmi.pt_observer.PTObserverBlock` on the pythonfmu3 adapter (a module name of
its own: pythonfmu and pythonfmu3 FMUs share one sys.modules)."""

from pythonfmu3 import Fmi3Slave

from gptc_fmi.pt_observer import PTObserverBlock
from gptc_fmi.slave3 import GptcSlave3


# (Fmi3Slave named on the class line: pythonfmu3 finds the class by it)
class PTObserver(PTObserverBlock, GptcSlave3, Fmi3Slave):
    """The predefined-time disturbance observer of Sec. 3.1 as an FMI 3.0 co-simulation FMU."""
