"""The predefined-time guarantee report (beyond the paper): for every controller and observer
channel of a run, what Lemma 1 / Theorem 2 promise against what the run achieved, the conditions
under which the promise holds checked on the run, and a verdict.

Modules: :mod:`.criteria` (the sampling criteria and their derivation), :mod:`.channels` (what a
scenario's channels and actuators are), :mod:`.limits` (actuator limits: scenario and
``--limits``), :mod:`.domain` (the global-claim domain study), :mod:`.studied` (whether a run is
the loop that study measured), :mod:`.analysis` (the report of a Result: runs nothing),
:mod:`.runner` (runs a scenario for its report), :mod:`.wording` (units, the actuator line, the
conditions of a verdict), :mod:`.render` (Markdown, JSON, figure), :mod:`.paper_runs` (the
tables of docs/guarantee.md), :mod:`.cli` (``gptc guarantee``, ``gptc run --guarantee``).
"""

from .analysis import (APPLIES_MET, APPLIES_VIOLATED, DOES_NOT_APPLY, NOT_ASSESSED, ChannelReport,
                       Condition, GuaranteeReport, report_of)
from .render import figure, markdown, to_json
from .runner import analyse

__all__ = ["analyse", "report_of", "markdown", "to_json", "figure", "GuaranteeReport",
           "ChannelReport", "Condition", "APPLIES_MET", "APPLIES_VIOLATED", "DOES_NOT_APPLY", "NOT_ASSESSED"]
