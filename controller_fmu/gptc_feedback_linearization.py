"""FMU FeedbackLinearization (FMI 2.0): the block
:class:`gptc_fmi.feedback_linearization.FeedbackLinearizationBlock` on the pythonfmu adapter."""

from gptc_fmi.feedback_linearization import FeedbackLinearizationBlock
from gptc_fmi.slave import GptcSlave


class FeedbackLinearization(FeedbackLinearizationBlock, GptcSlave):
    """The aircraft's feedback linearisation (eqs. 7-8) as an FMI 2.0 co-simulation FMU."""
