"""Shared pythonfmu adapter support for the project's FMUs (no mathematics here).

Every FMU script subclasses :class:`gptc_fmi.slave.GptcSlave`, declares its variables with
units and descriptions, and delegates all computation to :mod:`gptc`.  This package and
:mod:`gptc` are bundled into each FMU's resources, so an FMU needs only a Python interpreter.
"""

from . import chain_controller, slave, vehicle  # noqa: F401  (all at once: see gptc/__init__.py)
