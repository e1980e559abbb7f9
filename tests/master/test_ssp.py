"""SSP: scenario -> .ssp -> run gives the same results, and export -> import the same scenario
(every scenario file, isolation too); the exported SystemStructure.ssd validates against the SSP
schema, loads in a second tool (fmpy.ssp), names only identifiers, carries OMSimulator's
fixed-step master and percent-encoded sources; the timing parameters in it are derived for a
Jacobi master and derived again by run.py for its own algorithm; an SSD written by OMSimulator
(SSP 2.0) is read back.  External parameter sets (.ssv, at a component or at the system with a
prefix) give the inline sets' run bit for bit, with the standard's precedence; what the reader
cannot take as written (duplicate names, nested systems, sources outside the package, malformed
attributes and parameter sets) is refused in one line naming element, attribute and value."""

import json
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.ssp.ssd import read_ssd

from master import cosim, run, scenario, ssp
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


# -- export then import: the same scenario ------------------------------------------------------

def _summary(sc):
    """What a scenario runs: components in order with their FMU's bytes, start values (the
    scenario's and the derived ones) and isolation; connections, experiment, algorithm, record,
    description."""
    return ([(n, c.fmu.read_bytes(), c.parameters, c.derived, c.isolated)
             for n, c in sc.components.items()],
            sc.connections, (sc.start, sc.stop, sc.step, sc.n_steps), sc.algorithm, sc.record,
            sc.description)


SCENARIO_FILES = sorted(p.name for p in SCENARIOS.glob("*.json")
                        if "components" in json.loads(p.read_text()))


@pytest.mark.parametrize("name,isolate", [(n, None) for n in SCENARIO_FILES]
                         + [("sec41_case_a.json", ["plant"]), ("sec41_case_b.json", True)],
                         ids=SCENARIO_FILES + ["sec41_case_a.json-isolate-plant",
                                               "sec41_case_b.json-isolate-all"])
def test_export_then_import_gives_back_the_same_scenario(built_fmus, tmp_path, name, isolate):
    data = json.loads((SCENARIOS / name).read_text())
    for comp in data["components"].values():
        comp["fmu"] = str((SCENARIOS / comp["fmu"]).resolve())
    if isolate is not None:
        data["isolate"] = isolate
    (tmp_path / name).write_text(json.dumps(data))
    imported = run_load(ssp.export(tmp_path / name, tmp_path / "x.ssp"))
    assert _summary(imported) == _summary(scenario.load(tmp_path / name))
    assert imported.isolated == (list(data["components"]) if isolate is True else isolate or [])


def test_sources_are_percent_encoded_on_export_and_decoded_on_import(built_fmus, tmp_path):
    """File names with a space, '#', '%' and a non-ASCII letter: RFC 3986 URIs in the SSD,
    the files under their own names in the package."""
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    names = {"plant": "Chain Plant #1 100%.fmu", "controller": "Régler.fmu"}
    for comp_name, comp in data["components"].items():
        fmu = (SCENARIOS / comp["fmu"]).resolve()
        comp["fmu"] = str(tmp_path / names.get(comp_name, fmu.name))
        (tmp_path / names.get(comp_name, fmu.name)).write_bytes(fmu.read_bytes())
    (tmp_path / "odd.json").write_text(json.dumps(data))
    package = ssp.export(tmp_path / "odd.json", tmp_path / "odd.ssp")
    sources = {el.name: el.source for el in read_ssd(str(package)).system.elements}
    assert sources == {"observer": "resources/PTObserver.fmu",
                       "controller": "resources/R%C3%A9gler.fmu",
                       "plant": "resources/Chain%20Plant%20%231%20100%25.fmu"}
    with zipfile.ZipFile(package) as z:
        assert {"resources/Chain Plant #1 100%.fmu", "resources/Régler.fmu"} <= set(z.namelist())
    sc = run_load(package)
    assert sc.components["plant"].fmu.name == "Chain Plant #1 100%.fmu"
    assert sc.components["controller"].fmu.read_bytes() == \
        (built_fmus / "GPTController.fmu").read_bytes()


# -- external parameter sets (SSV) --------------------------------------------------------------

@pytest.fixture(scope="module")
def short_package(built_fmus, tmp_path_factory):
    """The members of our export of Sec. 4.1 (a), stopped at 0.01 s."""
    folder = tmp_path_factory.mktemp("short")
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    for comp in data["components"].values():
        comp["fmu"] = str((SCENARIOS / comp["fmu"]).resolve())
    data["experiment"] = {"start": 0.0, "stop": 0.01, "step": 0.001}
    (folder / "short.json").write_text(json.dumps(data))
    with zipfile.ZipFile(ssp.export(folder / "short.json", folder / "short.ssp")) as z:
        return {n: z.read(n) for n in z.namelist()}


def _package(path, members, edit=None, extra=()):
    """The package ``members`` with the SSD changed by edit(root) and then the members
    ``extra`` (pairs, or a dict the edit fills) added."""
    root = ET.fromstring(members["SystemStructure.ssd"])
    if edit:
        edit(root)
    with zipfile.ZipFile(path, "w") as z:
        for name, content in {**members, "SystemStructure.ssd": ET.tostring(root),
                              **dict(extra)}.items():
            z.writestr(name, content)
    return path


def _component(root, name):
    return root.find(f"ssd:System/ssd:Elements/ssd:Component[@name='{name}']", ssp.NS)


def _externalise(root, name, source, prefix=None, at_system=False):
    """Move the component's inline parameter set to ``source``; its bytes (an SSV file)."""
    comp = _component(root, name)
    bindings = comp.find("ssd:ParameterBindings", ssp.NS)
    binding = bindings.find("ssd:ParameterBinding", ssp.NS)
    values = binding.find("ssd:ParameterValues", ssp.NS)
    binding.remove(values)
    binding.set("source", source)
    if prefix is not None:
        binding.set("prefix", prefix)
    if at_system:
        comp.remove(bindings)
        system = root.find("ssd:System", ssp.NS)
        system.insert(list(system).index(system.find("ssd:Elements", ssp.NS)) + 1, bindings)
    return ET.tostring(values[0], encoding="UTF-8", xml_declaration=True)


def test_an_ssv_parameterised_package_runs_as_the_inline_one(short_package, tmp_path):
    """The plant's set in resources/plant.ssv bound at the plant, the controller's in
    resources/ctl.ssv bound at the system with prefix "controller.": the same start values as
    the scenario file's, and the same results bit for bit."""
    sets = {}

    def edit(root):
        sets["resources/plant.ssv"] = _externalise(root, "plant", "resources/plant.ssv")
        sets["resources/ctl.ssv"] = _externalise(root, "controller", "resources/ctl.ssv",
                                                 prefix="controller.", at_system=True)
    external = run_load(_package(tmp_path / "ssv.ssp", short_package, edit, sets.items()))
    inline = run_load(_package(tmp_path / "inline.ssp", short_package))
    given = json.loads((SCENARIOS / "sec41_case_a.json").read_text())["components"]
    for name, comp in external.components.items():
        assert comp.parameters == given[name].get("parameters", {})
        assert comp.start_values() == inline.components[name].start_values()
    a, b = cosim.simulate(external), cosim.simulate(inline)
    assert a.names == b.names and a.data.shape[0] == 11
    assert np.array_equal(a.data, b.data)


def _minimal_ssd(bindings, components=("plant",)):
    """A minimal SSD: the components (no FMU read) and the system's parameter bindings."""
    q = ssp._q
    root = ET.Element(q("ssd:SystemStructureDescription"), {"version": "1.0", "name": "s"})
    system = ET.SubElement(root, q("ssd:System"), {"name": "root"})
    elements = ET.SubElement(system, q("ssd:Elements"))
    for name in components:
        ET.SubElement(elements, q("ssd:Component"), {"name": name, "source": f"{name}.fmu"})
    for where, binding in bindings:
        parent = system if where == "system" else elements.find(f"*[@name='{where}']")
        holder = parent.find("ssd:ParameterBindings", ssp.NS)
        if holder is None:
            holder = ET.Element(q("ssd:ParameterBindings"))
            parent.insert(0 if where == "system" else len(parent), holder)
        holder.append(ET.fromstring(binding))
    return root


def _set(*pairs):
    """An SSV ParameterSet of Real parameters."""
    items = "".join(f'<ssv:Parameter name="{n}"><ssv:Real value="{v}"/></ssv:Parameter>'
                    for n, v in pairs)
    return (f'<ssv:ParameterSet xmlns:ssv="{ssp.NS["ssv"]}" version="1.0" name="p">'
            f'<ssv:Parameters>{items}</ssv:Parameters></ssv:ParameterSet>')


def _inline(*pairs, **attrs):
    extra = "".join(f' {k}="{v}"' for k, v in attrs.items())
    return (f'<ssd:ParameterBinding xmlns:ssd="{ssp.NS["ssd"]}"{extra}><ssd:ParameterValues>'
            f'{_set(*pairs)}</ssd:ParameterValues></ssd:ParameterBinding>')


def test_later_bindings_and_the_systems_take_precedence():
    """SSP 1.0, ParameterBinding: a later binding over an earlier one at the same level, the
    system's over the component's; the prefix is prepended to the set's names."""
    files = {"a.ssv": _set(("c", 8.0)).encode()}
    root = _minimal_ssd([("plant", _inline(("a", 1.0), ("b", 1.0), ("c", 1.0))),
                 ("plant", _inline(("b", 2.0), ("c", 2.0))),
                 ("system", f'<ssd:ParameterBinding xmlns:ssd="{ssp.NS["ssd"]}" '
                            f'source="a.ssv" prefix="plant."/>')])
    data = ssp.from_ssd(root, read=lambda path: files[path])
    assert data["components"]["plant"]["parameters"] == {"a": 1.0, "b": 2.0, "c": 8.0}


# -- refused, one line each ------------------------------------------------------------------

def _nested(root):
    system = root.find("ssd:System/ssd:Elements", ssp.NS)
    ET.SubElement(system, ssp._q("ssd:System"), {"name": "sub"})


def _duplicate(root):
    import copy

    plant = _component(root, "plant")
    twin = copy.deepcopy(plant)
    twin.set("source", "resources/Other.fmu")
    root.find("ssd:System/ssd:Elements", ssp.NS).append(twin)


def _set_attribute(path, key, value):
    def edit(root):
        el = root.find(path, ssp.NS)
        if value is None:
            el.attrib.pop(key)
        else:
            el.set(key, value)
    return edit


def _plant_ssv(source, content=None, prefix=None):
    """The plant's set moved to ``source`` (the SSV's bytes, or ``content``, in the package at
    resources/p.ssv)."""
    extra = {}

    def edit(root):
        text = _externalise(root, "plant", source, prefix=prefix)
        extra["resources/p.ssv"] = text if content is None else content
    return edit, extra


BINDING = "System.Elements.Component 'plant'.ParameterBindings.ParameterBinding 1"
MASTER = "DefaultExperiment.Annotations.Annotation 'org.gptc.master'.Master"
PLANT = "ssd:System/ssd:Elements/ssd:Component[@name='plant']"
REFUSED = [
    ("duplicate", _duplicate, {},
     "System.Elements.Component 4 (source 'resources/Other.fmu'): the name 'plant' is already "
     "that of System.Elements.Component 3 (source 'resources/ChainPlant.fmu') (the elements of "
     "a system have different names)"),
    ("nested", _nested, {},
     "System.Elements.System 4 'sub': a nested system is not supported (the master runs one "
     "flat system of FMU components; move its components into the top-level system)"),
    ("ssp component", _set_attribute(PLANT, "type", "application/x-ssp-package"), {},
     "System.Elements.Component 3 'plant': attribute type: 'application/x-ssp-package' is not "
     "supported (a component referencing another SSD or SSP is a nested system; the master "
     "runs one flat system of FMUs)"),
    ("fragment", _set_attribute(PLANT, "source", "resources/Chain#Plant.fmu"), {},
     "components.plant.fmu: source 'resources/Chain#Plant.fmu' has a query or a fragment (a "
     "'#' or '?' in a file name is written %23 or %3F)"),
    ("no step", _set_attribute(f"ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation/"
                               f"gptc:Master", "step", None), {},
     f"{MASTER}: attribute step is missing"),
    ("stop", _set_attribute("ssd:DefaultExperiment", "stopTime", "ten"), {},
     "DefaultExperiment: attribute stopTime: expected a number, got 'ten'"),
    ("connector", _set_attribute("ssd:System/ssd:Connections/ssd:Connection", "endConnector",
                                 None), {},
     "System.Connections.Connection 1: attribute endConnector is missing"),
    ("value", _set_attribute(f"{PLANT}/ssd:ParameterBindings/ssd:ParameterBinding/"
                             f"ssd:ParameterValues/ssv:ParameterSet/ssv:Parameters/"
                             f"ssv:Parameter[@name='n']/ssv:Integer", "value", "3.5"), {},
     f"{BINDING}: Parameter 'n'.Integer: attribute value: expected an integer, got '3.5'"),
    ("ssv up", *_plant_ssv("../p.ssv"),
     f"{BINDING}: source '../p.ssv' points outside the package (a '..' part; "
     f"--allow-external-sources allows it)"),
    ("ssv absolute", *_plant_ssv("/tmp/p.ssv"),
     f"{BINDING}: source '/tmp/p.ssv' lies outside the package (an absolute path or a URI; "
     f"--allow-external-sources allows it)"),
    ("ssv http", *_plant_ssv("https://example.org/p.ssv"),
     f"{BINDING}: source 'https://example.org/p.ssv' is a URI of scheme 'https': the master "
     f"reads files in the package only"),
    ("ssv missing", *_plant_ssv("resources/q.ssv"),
     f"{BINDING}: source 'resources/q.ssv': the package has no file 'resources/q.ssv'"),
    ("ssv not xml", *_plant_ssv("resources/p.ssv", b"<ssv:ParameterSet"),
     f"{BINDING}: source 'resources/p.ssv' is not valid XML: unclosed token: line 1, column 0"),
    ("ssv value", *_plant_ssv("resources/p.ssv", _set(("x1_0", "two")).encode()),
     f"{BINDING} (resources/p.ssv): Parameter 'x1_0'.Real: attribute value: expected a "
     f"number, got 'two'"),
    ("ssv root", *_plant_ssv("resources/p.ssv", b"<ParameterSet/>"),
     f"{BINDING} (resources/p.ssv): expected an ssv:ParameterSet, got the element "
     f"'ParameterSet'"),
]


@pytest.mark.parametrize("edit,extra,message", [c[1:] for c in REFUSED],
                         ids=[c[0] for c in REFUSED])
def test_what_is_not_read_as_written_is_refused_in_one_line(short_package, tmp_path, capsys,
                                                            edit, extra, message):
    package = _package(tmp_path / "x.ssp", short_package, edit, extra)
    code = run.main([str(package), "--output", str(tmp_path / "x.csv")])
    err = capsys.readouterr().err
    assert "Traceback" not in err and not (tmp_path / "x.csv").exists()
    assert (code, err.splitlines()) == (2, [f"error: {package}: {message}"])


def test_a_prefix_on_a_components_binding_names_its_variables_otherwise(short_package,
                                                                        tmp_path, capsys):
    """prefix="plant." on the plant's own binding makes "plant.x1_0" of "x1_0" (the standard's
    rule): no variable of the plant, refused where the standard would ignore it."""
    edit, extra = _plant_ssv("resources/p.ssv", prefix="plant.")
    package = _package(tmp_path / "x.ssp", short_package, edit, extra)
    assert run.main([str(package), "--output", str(tmp_path / "x.csv")]) == 2
    err = capsys.readouterr().err.splitlines()
    given = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    assert err == [f"error: {package}: components.plant.parameters.plant.{p}: plant "
                   f"(ChainPlant.fmu) has no variable 'plant.{p}'"
                   for p in given["components"]["plant"]["parameters"]]
