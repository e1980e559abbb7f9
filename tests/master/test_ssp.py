"""SSP: scenario -> .ssp -> run gives the same results; the exported SystemStructure.ssd
validates against the SSP schema, loads in a second tool (fmpy.ssp), names only identifiers and
carries OMSimulator's fixed-step master; the timing parameters in it are derived for a Jacobi
master and derived again by run.py for its own algorithm; an SSD written by OMSimulator (SSP
2.0) is read back."""

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.ssp.ssd import read_ssd

from master import cosim, scenario, ssp
from master.run import load as run_load
from runs import SCENARIOS, cosim_run

ROOT = Path(__file__).resolve().parents[2]
OMS = Path(__file__).resolve().parents[1] / "data" / "omsimulator"
IDENT = r"^[A-Za-z_][A-Za-z0-9_]*$"


def _ssd(path):
    with zipfile.ZipFile(path) as z:
        return z.read("SystemStructure.ssd").decode()


def test_ssp_round_trip_gives_the_same_results(built_fmus, tmp_path):
    path = ssp.export(SCENARIOS / "sec41_case_a.json", tmp_path / "a.ssp")
    r = cosim.simulate(run_load(path))
    ref = cosim_run("sec41_case_a")
    assert r.names == ref.names
    assert np.array_equal(r.data, ref.data)


def test_jacobi_round_trip_gives_the_same_results(built_fmus, tmp_path):
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    data["algorithm"] = "jacobi"
    for comp in data["components"].values():
        comp["fmu"] = str((SCENARIOS / comp["fmu"]).resolve())
    (tmp_path / "j.json").write_text(json.dumps(data))
    r = cosim.simulate(run_load(ssp.export(tmp_path / "j.json", tmp_path / "j.ssp")))
    assert np.array_equal(r.data, cosim_run("sec41_case_a", algorithm="jacobi").data)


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


def test_exported_names_are_identifiers_with_the_fixed_step_annotation(built_fmus, tmp_path):
    """What OMSimulator needs to import it: identifiers as names (the description, which has
    spaces and commas, goes into description) and its fixed-step master with the step."""
    import re
    import xml.etree.ElementTree as ET

    path = ssp.export(SCENARIOS / "sec41_case_a.json", tmp_path / "a.ssp")
    root = ET.fromstring(_ssd(path))
    assert root.get("name") == "sec41_case_a"
    assert root.get("description").startswith("Sec. 4.1 case (a)")
    named = [el for el in root.iter() if el.get("name") is not None
             and el.tag.split("}")[1] in ("SystemStructureDescription", "System", "Component",
                                          "Connector")]
    assert len(named) > 10 and all(re.match(IDENT, el.get("name")) for el in named)
    master = root.find("ssd:System/ssd:Annotations/ssc:Annotation[@type='org.openmodelica']/"
                       "oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", ssp.NS)
    assert master.get("description") == "oms-ma" and float(master.get("stepSize")) == 0.001
    assert 'xmlns:oms="https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/' \
           'schema/oms.xsd"' in _ssd(path)


def test_parameter_sets_carry_the_jacobi_timing_for_other_tools(built_fmus, tmp_path):
    path = ssp.export(SCENARIOS / "sec41_case_a.json", tmp_path / "a.ssp")
    ssd = read_ssd(str(path))
    values = {(e.name, p.name): p.value for e in ssd.system.elements
              for p in e.parameterBindings[0].parameterValues[0].parameters}
    assert int(values[("controller", "delay_steps")]) == 1
    assert int(values[("observer", "u_delay")]) == 1
    sc = run_load(path)  # our master re-derives them for the scenario's Gauss-Seidel order
    assert sc.algorithm == "gauss-seidel"
    assert sc.components["controller"].start("delay_steps") == 0
    assert "delay_steps" not in sc.components["controller"].parameters
    gs = ssp.export(SCENARIOS / "sec41_case_a.json", tmp_path / "gs.ssp",
                    timing_for="gauss-seidel")
    values = {(e.name, p.name): p.value for e in read_ssd(str(gs)).system.elements
              for p in e.parameterBindings[0].parameterValues[0].parameters}
    assert int(values[("controller", "delay_steps")]) == 0


def test_fmus_of_the_same_file_name_stay_apart(built_fmus, tmp_path):
    """GPT and FAPTC controllers, both named GPTController.fmu in two folders."""
    other = tmp_path / "faptc"
    other.mkdir()
    (other / "GPTController.fmu").write_bytes((built_fmus / "FAPTCController.fmu").read_bytes())
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    for comp in data["components"].values():
        comp["fmu"] = str((SCENARIOS / comp["fmu"]).resolve())
    extra = dict(data["components"]["controller"], fmu=str(other / "GPTController.fmu"),
                 parameters={})
    data["components"]["controller2"] = extra
    data["connections"].append(["plant.x1", "controller2.x1"])
    data["order"].append("controller2")
    (tmp_path / "two.json").write_text(json.dumps(data))
    path = ssp.export(tmp_path / "two.json", tmp_path / "two.ssp")
    with zipfile.ZipFile(path) as z:
        fmus = {n: z.read(n) for n in z.namelist() if n.endswith(".fmu")}
    sources = {el.name: el.source for el in read_ssd(str(path)).system.elements}
    assert fmus[sources["controller"]] == (built_fmus / "GPTController.fmu").read_bytes()
    assert fmus[sources["controller2"]] == (built_fmus / "FAPTCController.fmu").read_bytes()


@pytest.mark.parametrize("target", ["scenario", "fmu"])
def test_export_never_overwrites_its_inputs(built_fmus, tmp_path, target):
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    fmu = tmp_path / "ChainPlant.fmu"
    fmu.write_bytes((built_fmus / "ChainPlant.fmu").read_bytes())
    for comp in data["components"].values():
        comp["fmu"] = str((SCENARIOS / comp["fmu"]).resolve())
    data["components"]["plant"]["fmu"] = str(fmu)
    path = tmp_path / "x.json"
    path.write_text(json.dumps(data))
    out = path if target == "scenario" else fmu
    before = out.read_bytes()
    assert ssp.main(["export", str(path), str(out)]) == 2
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ChainPlant.fmu", "x.json"]


def test_plain_ssd_next_to_its_resources(built_fmus, tmp_path):
    path = ssp.export(SCENARIOS / "sec41_case_b.json", tmp_path / "b.ssp")
    with zipfile.ZipFile(path) as z:
        z.extractall(tmp_path / "b")
    data, base = ssp.load(tmp_path / "b" / "SystemStructure.ssd")
    sc = scenario.from_dict(data, base=base)
    assert sc.n_steps == 10000 and sc.algorithm == "gauss-seidel"
    assert list(sc.components) == ["observer", "controller", "plant"]
    assert sc.components["plant"].parameters["d_cos_amp"] == 1.0


def _omsimulator_package(built_fmus, tmp_path):
    """OMSimulator's SSD (tests/data/omsimulator) with the project's FMUs under its names."""
    path = tmp_path / "sec41.ssp"
    with zipfile.ZipFile(path, "w") as z:
        z.write(OMS / "SystemStructure.ssd", "SystemStructure.ssd")
        z.write(OMS / "signalFilter.xml", "resources/signalFilter.xml")
        for arc, fmu in (("0001_observer", "PTObserver"), ("0002_controller", "GPTController"),
                         ("0003_plant", "ChainPlant")):
            z.write(built_fmus / f"{fmu}.fmu", f"resources/{arc}.fmu")
    return path


def test_an_ssd_written_by_omsimulator_is_read_back(built_fmus, tmp_path):
    """SSP 2.0 as OMSimulator writes it: the components, the one connection, the experiment,
    and the step and the (Jacobi) algorithm of its fixed-step master."""
    sc = run_load(_omsimulator_package(built_fmus, tmp_path))
    assert list(sc.components) == ["plant", "observer", "controller"]  # as in the SSD
    assert {c.fmu.name for c in sc.components.values()} == \
        {"0001_observer.fmu", "0002_controller.fmu", "0003_plant.fmu"}
    assert sc.connections == [("plant", "x1", "controller", "x1")]
    assert (sc.start, sc.stop, sc.step, sc.algorithm) == (0.0, 10.0, 0.001, "jacobi")


def test_the_omsimulator_system_runs_as_the_same_scenario_in_json(built_fmus, tmp_path):
    """Only x1 is connected, so the loop is open and the controller's envelope breaks; the
    package and the JSON scenario of the same system fail at the same step with the same rows."""
    package = _omsimulator_package(built_fmus, tmp_path)
    with pytest.raises(cosim.SimulationError, match="envelope") as from_ssp:
        cosim.simulate(run_load(package))
    data = {"components": {"plant": {"fmu": str(built_fmus / "ChainPlant.fmu")},
                           "observer": {"fmu": str(built_fmus / "PTObserver.fmu")},
                           "controller": {"fmu": str(built_fmus / "GPTController.fmu")}},
            "connections": [["plant.x1", "controller.x1"]],
            "experiment": {"start": 0.0, "stop": 10.0, "step": 0.001}, "algorithm": "jacobi"}
    with pytest.raises(cosim.SimulationError, match="envelope") as from_json:
        cosim.simulate(scenario.from_dict(data))
    a, b = from_ssp.value.partial, from_json.value.partial
    assert a.names == b.names and a.data.shape[0] > 100
    assert np.array_equal(a.data, b.data)
