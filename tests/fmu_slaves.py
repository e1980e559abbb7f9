"""An FMU instantiated through fmpy's FMU2Slave (or FMU3Slave), for the tests that make FMI calls
one by one (tests/gptc_fmi/test_fmu_state.py, test_fmu_reset_and_events.py, test_fmi3_blocks.py,
tests/native_fmu/)."""

from fmpy import read_model_description
from fmpy.fmi2 import (FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE, free)
from fmpy.fmi3 import FMU3Slave

from master import cosim


def logging_callbacks(messages):
    """fmi2CallbackFunctions whose logger appends each message (decoded) to ``messages``."""
    def logger(env, name, status, category, message):
        messages.append(message.decode())

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    return callbacks


def instantiate(path, name, messages=None):
    """(model description, instantiated FMU2Slave named ``name``) of the FMU at ``path``,
    extracted once per process (master.cosim's cache); ``messages``: a list the FMU's log
    messages are appended to (None: fmpy's default logger)."""
    md = read_model_description(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=cosim._extracted(path), instanceName=name,
                    modelIdentifier=md.coSimulation.modelIdentifier)
    if messages is None:
        fmu.instantiate()
    else:
        fmu._keep = logging_callbacks(messages)  # (they live as long as the instance)
        fmu.instantiate(callbacks=fmu._keep)
    return md, fmu


def instantiate3(path, name, messages=None):
    """(model description, instantiated FMU3Slave named ``name``) of the FMI 3.0 FMU at
    ``path``, extracted once per process (master.cosim's cache); ``messages``: a list the FMU's
    log messages are appended to as (status, message) (None: fmpy's default logger)."""
    md = read_model_description(str(path))
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=cosim._extracted(path), instanceName=name,
                    modelIdentifier=md.coSimulation.modelIdentifier)
    def log(env, status, category, message):
        messages.append((status, message.decode()))

    fmu.instantiate(logMessage=None if messages is None else log)  # (fmpy keeps the callback)
    return md, fmu
