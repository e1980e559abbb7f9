"""Shared pythonfmu adapter support for the project's FMUs (no mathematics here).

Every FMU script subclasses :class:`gptc_fmi.slave.GptcSlave`, declares its variables with
units and descriptions, and delegates all computation to :mod:`gptc`.  This package and
:mod:`gptc` are bundled into each FMU's resources, so an FMU needs only a Python interpreter.
"""
