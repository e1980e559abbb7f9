"""SSP 1.0 packages: export a scenario as ``.ssp`` (``SystemStructure.ssd`` plus the FMUs under
``resources/``) and read an ``.ssp`` or ``.ssd`` back into a scenario for the master.

    python master/ssp.py export scenarios/sec41_case_a.json out/sec41_case_a.ssp
    python master/run.py out/sec41_case_a.ssp

The SSD carries the components (FMU sources), their start values as inline parameter sets
(ssv:ParameterSet in ssd:ParameterBinding), the connections and ``ssd:DefaultExperiment``
(start, stop).  Names are identifiers (the SSD is named after the scenario file, its
description goes into ``description``), as OMSimulator requires.  What SSP 1.0 does not
standardise for a fixed-step master goes into annotations that other tools ignore:

- ``org.openmodelica`` on the system: OMSimulator's fixed-step master ``oms-ma`` (Jacobi) with
  the step, without which OMSimulator refuses the system;
- ``org.gptc.master`` on the default experiment: the step, the algorithm, the Gauss-Seidel
  order, the recorded variables, and which start values are derived timing parameters.

The timing parameters (master/timing.py) in the parameter sets are derived for a Jacobi master,
the stepping of OMSimulator, fmpy.ssp and most SSP tools (``--timing-for gauss-seidel`` writes
the scenario's order instead); ``master/run.py`` drops the derived ones on reading and derives
them again for its own algorithm, so the package runs there as the scenario does.

Reading: SSP 1.0 and the SSP 2.0 that OMSimulator writes (with the SSP 1.0 namespaces); without
an ``org.gptc.master`` annotation the step comes from OMSimulator's fixed-step master and the
algorithm is Jacobi, as OMSimulator would run it.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Dict, Tuple

if __package__ in (None, ""):  # run as a script: make the project importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from master.scenario import ScenarioError, from_dict, read_json  # noqa: E402

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "gptc": "urn:gptc:master",
      "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"}
ANNOTATION = "org.gptc.master"
OMS_ANNOTATION = "org.openmodelica"
for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)


def _q(tag: str) -> str:
    prefix, name = tag.split(":")
    return f"{{{NS[prefix]}}}{name}"


def _type_of(value) -> str:
    if isinstance(value, bool):
        return "Boolean"
    if isinstance(value, int):
        return "Integer"
    if isinstance(value, float):
        return "Real"
    return "String"


def _text(value) -> str:
    return str(value).lower() if isinstance(value, bool) else repr(value) \
        if isinstance(value, float) else str(value)


def identifier(text: str) -> str:
    """text as an identifier (letters, digits and _, not starting with a digit)."""
    name = re.sub(r"\W", "_", text, flags=re.ASCII) or "system"
    return f"_{name}" if name[0].isdigit() else name


def to_ssd(data: dict, sources: dict, name: str = "system",
           derived: Dict[str, Dict[str, object]] = {}) -> ET.Element:
    """The SystemStructureDescription of a scenario dict; sources: component -> (FMU path in
    the package, FMU file); derived: component -> derived timing parameters to write too."""
    from fmpy import read_model_description

    attrs = {"version": "1.0", "name": identifier(name)}
    if data.get("description"):
        attrs["description"] = data["description"]
    root = ET.Element(_q("ssd:SystemStructureDescription"), attrs)
    system = ET.SubElement(root, _q("ssd:System"), {"name": "root"})
    elements = ET.SubElement(system, _q("ssd:Elements"))
    used = {}
    for src, dst in data["connections"]:
        for ref, kind in ((src, "output"), (dst, "input")):
            comp, var = ref.split(".", 1)
            used.setdefault(comp, {})[var] = kind
    for comp_name, comp in data["components"].items():
        md = read_model_description(str(sources[comp_name][1]), validate=False)
        types = {v.name: v.type for v in md.modelVariables}
        el = ET.SubElement(elements, _q("ssd:Component"),
                           {"name": comp_name, "type": "application/x-fmu-sharedlibrary",
                            "source": sources[comp_name][0]})
        conns = ET.SubElement(el, _q("ssd:Connectors"))
        for var, kind in used.get(comp_name, {}).items():
            c = ET.SubElement(conns, _q("ssd:Connector"), {"name": var, "kind": kind})
            ET.SubElement(c, _q(f"ssc:{types.get(var, 'Real')}"))
        params = {**derived.get(comp_name, {}), **comp.get("parameters", {})}
        if params:
            binding = ET.SubElement(ET.SubElement(el, _q("ssd:ParameterBindings")),
                                    _q("ssd:ParameterBinding"))
            values = ET.SubElement(binding, _q("ssd:ParameterValues"))
            pset = ET.SubElement(values, _q("ssv:ParameterSet"),
                                 {"version": "1.0", "name": comp_name})
            plist = ET.SubElement(pset, _q("ssv:Parameters"))
            for var, value in params.items():
                p = ET.SubElement(plist, _q("ssv:Parameter"), {"name": var})
                ET.SubElement(p, _q(f"ssv:{types.get(var) or _type_of(value)}"),
                              {"value": _text(value)})
    connections = ET.SubElement(system, _q("ssd:Connections"))
    for src, dst in data["connections"]:
        (c1, v1), (c2, v2) = src.split(".", 1), dst.split(".", 1)
        ET.SubElement(connections, _q("ssd:Connection"),
                      {"startElement": c1, "startConnector": v1, "endElement": c2,
                       "endConnector": v2})
    exp = data["experiment"]
    oms = ET.SubElement(ET.SubElement(system, _q("ssd:Annotations")), _q("ssc:Annotation"),
                        {"type": OMS_ANNOTATION})
    info = ET.SubElement(ET.SubElement(oms, _q("oms:Annotations")),
                         _q("oms:SimulationInformation"))
    ET.SubElement(info, _q("oms:FixedStepMaster"), {"description": "oms-ma",
                                                    "stepSize": repr(float(exp["step"])),
                                                    "relativeTolerance": "0.0001"})
    de = ET.SubElement(root, _q("ssd:DefaultExperiment"),
                       {"startTime": repr(float(exp.get("start", 0.0))),
                        "stopTime": repr(float(exp["stop"]))})
    ann = ET.SubElement(ET.SubElement(de, _q("ssd:Annotations")), _q("ssc:Annotation"),
                        {"type": ANNOTATION})
    master = ET.SubElement(ann, _q("gptc:Master"), {"step": repr(float(exp["step"])),
                                                   "algorithm": data.get("algorithm",
                                                                         "gauss-seidel")})
    for key in ("order", "record"):
        if key in data:
            ET.SubElement(master, _q(f"gptc:{key.capitalize()}")).text = " ".join(data[key])
    if "description" in data:
        ET.SubElement(master, _q("gptc:Description")).text = data["description"]
    names = [f"{c}.{p}" for c, params in derived.items() for p in params]
    if names:
        ET.SubElement(master, _q("gptc:Derived")).text = " ".join(names)
    return root


def export(scenario_path: Path, ssp_path: Path, timing_for: str = "jacobi") -> Path:
    """Write the scenario as an SSP package (see the module docstring); raises ScenarioError for
    an invalid scenario or an output path that would overwrite one of its inputs."""
    scenario_path, ssp_path = Path(scenario_path), Path(ssp_path)
    data = read_json(scenario_path)
    base = scenario_path.parent
    sc = from_dict({**data, "algorithm": timing_for} if isinstance(data, dict) else data,
                   base=base, path=scenario_path)
    inputs = {scenario_path.resolve()} | {c.fmu for c in sc.components.values()}
    if ssp_path.resolve() in inputs:
        raise ScenarioError([f"output: {ssp_path} is an input of the export (the scenario or "
                             f"one of its FMUs)"])
    sources, files = {}, {}
    for name, comp in sc.components.items():
        arc = f"resources/{comp.fmu.name}"
        if files.get(arc, comp.fmu) != comp.fmu:  # another FMU of the same file name
            arc = f"resources/{comp.fmu.stem}_{name}{comp.fmu.suffix}"
        files[arc] = comp.fmu
        sources[name] = (arc, comp.fmu)
    root = to_ssd(data, sources, name=scenario_path.stem,
                  derived={n: c.derived for n, c in sc.components.items() if c.derived})
    ET.indent(root)
    ssp_path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{ssp_path.name}.", suffix=".tmp", dir=ssp_path.parent)
    try:
        with os.fdopen(fd, "wb") as f, zipfile.ZipFile(f, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("SystemStructure.ssd",
                       ET.tostring(root, encoding="UTF-8", xml_declaration=True))
            for arc, fmu in files.items():
                z.write(fmu, arc)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, ssp_path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return ssp_path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _value(el: ET.Element):
    kind, v = el.tag.split("}")[1], el.get("value")
    return {"Real": float, "Integer": int, "Boolean": lambda s: s == "true",
            "String": str}.get(kind, str)(v)


def from_ssd(root: ET.Element) -> dict:
    """A scenario dict (FMU paths as in the SSD's sources) from a SystemStructureDescription."""
    system = root.find("ssd:System", NS)
    data = {"components": {}, "connections": []}
    for el in system.findall("ssd:Elements/ssd:Component", NS):
        params = {p.get("name"): _value(p[0]) for p in el.findall(
            "ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/ssv:ParameterSet/"
            "ssv:Parameters/ssv:Parameter", NS)}
        data["components"][el.get("name")] = {"fmu": el.get("source"), "parameters": params}
    for c in system.findall("ssd:Connections/ssd:Connection", NS):
        data["connections"].append([f"{c.get('startElement')}.{c.get('startConnector')}",
                                    f"{c.get('endElement')}.{c.get('endConnector')}"])
    de = root.find("ssd:DefaultExperiment", NS)
    exp = {"start": float(de.get("startTime", 0.0)) if de is not None else 0.0}
    if de is not None and de.get("stopTime") is not None:
        exp["stop"] = float(de.get("stopTime"))
    master = root.find(f"ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation[@type="
                       f"'{ANNOTATION}']/gptc:Master", NS)
    oms = system.find(f"ssd:Annotations/ssc:Annotation[@type='{OMS_ANNOTATION}']/"
                      f"oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", NS)
    if master is not None:
        exp["step"] = float(master.get("step"))
        data["algorithm"] = master.get("algorithm", "gauss-seidel")
        for key in ("order", "record"):
            el = master.find(f"gptc:{key.capitalize()}", NS)
            if el is not None and el.text:
                data[key] = el.text.split()
        desc = master.find("gptc:Description", NS)
        if desc is not None:
            data["description"] = desc.text or ""
        derived = master.find("gptc:Derived", NS)
        for ref in (derived.text or "").split() if derived is not None else ():
            comp, _, param = ref.partition(".")  # derived again by the master
            data["components"].get(comp, {}).get("parameters", {}).pop(param, None)
    elif oms is not None and oms.get("stepSize") is not None:
        exp["step"] = float(oms.get("stepSize"))  # OMSimulator's fixed-step master: Jacobi
        data["algorithm"] = "jacobi"
    if "description" not in data and root.get("description"):
        data["description"] = root.get("description")
    data["experiment"] = exp
    return data


def load(path: Path) -> Tuple[dict, Path]:
    """(scenario dict, base folder of its FMU paths) from an .ssp (extracted to a temporary
    folder that lives as long as the process) or an .ssd next to its resources.  Raises
    ScenarioError (naming the file and the problem) for an unreadable package or SSD."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError([f"scenario: cannot read {path}: no such file"])
    if path.suffix == ".ssp":
        if not zipfile.is_zipfile(path):
            raise ScenarioError([f"scenario: {path} is not an SSP package (not a zip archive)"])
        folder = Path(tempfile.mkdtemp(prefix="gptc_ssp_"))
        import atexit
        import shutil

        atexit.register(shutil.rmtree, folder, True)
        with zipfile.ZipFile(path) as z:
            if "SystemStructure.ssd" not in z.namelist():
                raise ScenarioError([f"scenario: {path}: the package has no SystemStructure.ssd"])
            z.extractall(folder)
        ssd, base = folder / "SystemStructure.ssd", folder
    else:
        ssd, base = path, path.parent
    try:
        root = ET.parse(ssd).getroot()
    except ET.ParseError as exc:
        raise ScenarioError([f"scenario: {path}: SystemStructure.ssd is not valid XML: "
                             f"{exc}"]) from None
    if root.tag != _q("ssd:SystemStructureDescription") or root.find("ssd:System", NS) is None:
        raise ScenarioError([f"scenario: {path}: not an SSP 1.0 SystemStructureDescription "
                             f"with a System (root element {root.tag!r})"])
    try:
        return from_ssd(root), base
    except (TypeError, ValueError, IndexError) as exc:
        raise ScenarioError([f"scenario: {path}: unreadable SSD element: {exc}"]) from None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    ex = sub.add_parser("export", help="scenario.json -> system.ssp")
    ex.add_argument("scenario", type=Path, help="scenario JSON file")
    ex.add_argument("ssp", type=Path, help="the SSP package to write")
    ex.add_argument("--timing-for", choices=("jacobi", "gauss-seidel"), default="jacobi",
                    help="the stepping the timing parameters in the parameter sets are derived "
                         "for (default: jacobi, as OMSimulator and fmpy.ssp step)")
    args = parser.parse_args(argv)
    try:
        print(f"wrote {export(args.scenario, args.ssp, args.timing_for)}")
    except ScenarioError as exc:
        for line in exc.problems:
            print(f"error: {args.scenario}: {line}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
