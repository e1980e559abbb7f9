"""FMU PTObserver (FMI 2.0): the block
:class:`gptc_fmi.pt_observer.PTObserverBlock` on the pythonfmu adapter."""

from gptc_fmi.pt_observer import PTObserverBlock
from gptc_fmi.slave import GptcSlave


class PTObserver(PTObserverBlock, GptcSlave):
    """The predefined-time disturbance observer of Sec. 3.1 as an FMI 2.0 co-simulation FMU."""
