"""SSP 1.0: scenario -> .ssp -> run gives the same results; the exported SystemStructure.ssd
validates against the SSP schema and loads in a second tool (fmpy.ssp)."""

import zipfile

import numpy as np
from fmpy.ssp.ssd import read_ssd

from master import cosim, scenario, ssp
from runs import SCENARIOS, cosim_run


def test_ssp_round_trip_gives_the_same_results(built_fmus, tmp_path):
    path = ssp.export(SCENARIOS / "sec41_case_a.json", tmp_path / "a.ssp")
    data, base = ssp.load(path)
    r = cosim.simulate(scenario.from_dict(data, base=base))
    ref = cosim_run("sec41_case_a")
    assert r.names == ref.names
    assert np.array_equal(r.data, ref.data)


def test_exported_ssd_validates_and_loads_in_fmpy(built_fmus, tmp_path):
    path = ssp.export(SCENARIOS / "sec41_case_a.json", tmp_path / "a.ssp")
    ssd = read_ssd(str(path), validate=True)  # fmpy checks it against the SSP 1.0 XSD
    assert [e.name for e in ssd.system.elements] == ["observer", "controller", "plant"]
    pairs = {(c.startElement, c.startConnector, c.endElement, c.endConnector)
             for c in ssd.system.connections}
    assert ("controller", "u_cmd", "plant", "u") in pairs and len(pairs) == 7
    plant = next(e for e in ssd.system.elements if e.name == "plant")
    values = {p.name: p.value for p in plant.parameterBindings[0].parameterValues[0].parameters}
    assert float(values["x1_0"]) == 2.0 and int(values["n"]) == 3


def test_plain_ssd_next_to_its_resources(built_fmus, tmp_path):
    path = ssp.export(SCENARIOS / "sec41_case_b.json", tmp_path / "b.ssp")
    with zipfile.ZipFile(path) as z:
        z.extractall(tmp_path / "b")
    data, base = ssp.load(tmp_path / "b" / "SystemStructure.ssd")
    sc = scenario.from_dict(data, base=base)
    assert sc.n_steps == 10000 and sc.algorithm == "gauss-seidel"
    assert list(sc.components) == ["observer", "controller", "plant"]
    assert sc.components["plant"].parameters["d_cos_amp"] == 1.0
