"""An FMU instantiated through fmpy's FMU2Slave, for the tests that make FMI calls one by one
(tests/gptc_fmi/test_fmu_state.py, test_fmu_reset_and_events.py)."""

from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

from master import cosim


def instantiate(path, name):
    """(model description, instantiated FMU2Slave named ``name``) of the FMU at ``path``,
    extracted once per process (master.cosim's cache)."""
    md = read_model_description(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=cosim._extracted(path), instanceName=name,
                    modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    return md, fmu
