"""fmi2GetFMUstate / fmi2SetFMUstate / serialisation cover ALL internal state of every block
(integrator state, observer memory, kick and limit flags): save mid-run, continue, restore,
re-run: bit-identical outputs; the same through fmi2SerializeFMUstate / DeSerialize; and
fmi2Reset returns an instance to its initial state."""

import math
import xml.etree.ElementTree as ET
import zipfile

import pytest

from fmu_slaves import instantiate

from boundary_fuzz import NAMES  # every FMU of the project
H, SPLIT, END = 1e-3, 150, 300


def _init(fmu):
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()


def _inputs(md):
    return [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]


def _run(fmu, md, k0, k1):
    """Steps k0..k1-1 with inputs that are deterministic functions of k; the outputs after each."""
    ins = _inputs(md)
    start = {v.valueReference: float(v.start) for v in ins}
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    rows = []
    for k in range(k0, k1):
        fmu.setReal([v.valueReference for v in ins],
                    [start[v.valueReference] + 0.01 * math.sin(0.01 * k + i)
                     for i, v in enumerate(ins)])
        fmu.doStep(k * H, H)
        rows.append(fmu.getReal(outs))
    return rows


@pytest.mark.parametrize("name", NAMES)
def test_capability_flags_are_declared(built_fmus, name):
    with zipfile.ZipFile(built_fmus / f"{name}.fmu") as z:
        cs = ET.fromstring(z.read("modelDescription.xml")).find("CoSimulation")
    assert cs.get("canGetAndSetFMUstate") == "true"
    assert cs.get("canSerializeFMUstate") == "true"


@pytest.mark.parametrize("name", NAMES)
def test_state_restore_is_bit_identical(built_fmus, name):
    md, fmu = instantiate(built_fmus / f"{name}.fmu", f"state_{name}")
    _init(fmu)
    first = _run(fmu, md, 0, SPLIT)
    state = fmu.getFMUstate()
    blob = fmu.serializeFMUstate(state)
    a = _run(fmu, md, SPLIT, END)
    fmu.setFMUstate(state)
    b = _run(fmu, md, SPLIT, END)
    fmu.setFMUstate(fmu.deSerializeFMUstate(blob))
    c = _run(fmu, md, SPLIT, END)
    assert a == b == c
    assert a != first[: END - SPLIT]  # the outputs do evolve: the test can fail
    fmu.freeFMUstate(state)
    fmu.reset()
    _init(fmu)
    assert _run(fmu, md, 0, SPLIT) == first
    fmu.terminate()
    fmu.fmi2FreeInstance(fmu.component)
