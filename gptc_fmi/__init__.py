"""The project's FMU blocks over :mod:`gptc` (no mathematics here).

Each block (chain_plant, aircraft_plant, pt_observer, chain_controller, feedback_linearization)
declares its variables once and delegates all computation to :mod:`gptc` on the
FMI-version-neutral layer :mod:`gptc_fmi.block`; the FMU scripts put it on an adapter:
:mod:`gptc_fmi.slave` (pythonfmu, FMI 2.0) or :mod:`gptc_fmi.slave3` (pythonfmu3, FMI 3.0).
This package and :mod:`gptc` are bundled into each FMU's resources, so an FMU needs only a
Python interpreter (and its pythonfmu, which the FMU brings).
"""

# (every neutral module at once, see gptc/__init__.py; an adapter is imported by its FMU's script:
# each FMU brings only its own pythonfmu)
from . import (aircraft_plant, block, chain_controller, chain_plant,  # noqa: F401
               feedback_linearization, pt_observer, vehicle)
