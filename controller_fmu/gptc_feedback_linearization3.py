"""FMU FeedbackLinearization (FMI 3.0): the block
:class:`gptc_fmi.feedback_linearization.FeedbackLinearizationBlock` on the pythonfmu3 adapter (a module name of
its own: pythonfmu and pythonfmu3 FMUs share one sys.modules)."""

from pythonfmu3 import Fmi3Slave

from gptc_fmi.feedback_linearization import FeedbackLinearizationBlock
from gptc_fmi.slave3 import GptcSlave3


# (Fmi3Slave named on the class line: pythonfmu3 finds the class by it)
class FeedbackLinearization(FeedbackLinearizationBlock, GptcSlave3, Fmi3Slave):
    """The aircraft's feedback linearisation (eqs. 7-8) as an FMI 3.0 co-simulation FMU."""
