"""SSP 1.0 packages: export a scenario as ``.ssp`` (``SystemStructure.ssd`` plus the FMUs under
``resources/``) and read an ``.ssp`` or ``.ssd`` back into a scenario for the master.

    python master/ssp.py export scenarios/sec41_case_a.json out/sec41_case_a.ssp
    python master/run.py out/sec41_case_a.ssp

The SSD carries the components (FMU sources), their start values as inline parameter sets
(ssv:ParameterSet in ssd:ParameterBinding), the connections and ``ssd:DefaultExperiment``
(start, stop).  What SSP 1.0 does not standardise for a fixed-step master -- the communication
step, the algorithm, the Gauss-Seidel order and the recorded variables -- goes into an
annotation of type ``org.gptc.master`` on the default experiment; another tool ignores it.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Tuple

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "gptc": "urn:gptc:master"}
ANNOTATION = "org.gptc.master"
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


def to_ssd(data: dict, sources: dict) -> ET.Element:
    """The SystemStructureDescription of a scenario dict; sources: component -> FMU path in the
    package."""
    from fmpy import read_model_description

    root = ET.Element(_q("ssd:SystemStructureDescription"),
                      {"version": "1.0", "name": data.get("description", "scenario")[:80] or "s"})
    system = ET.SubElement(root, _q("ssd:System"), {"name": "root"})
    elements = ET.SubElement(system, _q("ssd:Elements"))
    used = {}
    for src, dst in data["connections"]:
        for ref, kind in ((src, "output"), (dst, "input")):
            comp, var = ref.split(".", 1)
            used.setdefault(comp, {})[var] = kind
    for name, comp in data["components"].items():
        md = read_model_description(str(sources[name][1]), validate=False)
        types = {v.name: v.type for v in md.modelVariables}
        el = ET.SubElement(elements, _q("ssd:Component"),
                           {"name": name, "type": "application/x-fmu-sharedlibrary",
                            "source": sources[name][0]})
        conns = ET.SubElement(el, _q("ssd:Connectors"))
        for var, kind in used.get(name, {}).items():
            c = ET.SubElement(conns, _q("ssd:Connector"), {"name": var, "kind": kind})
            ET.SubElement(c, _q(f"ssc:{types.get(var, 'Real')}"))
        params = comp.get("parameters", {})
        if params:
            binding = ET.SubElement(ET.SubElement(el, _q("ssd:ParameterBindings")),
                                    _q("ssd:ParameterBinding"))
            values = ET.SubElement(binding, _q("ssd:ParameterValues"))
            pset = ET.SubElement(values, _q("ssv:ParameterSet"), {"version": "1.0", "name": name})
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
    return root


def export(scenario_path: Path, ssp_path: Path) -> Path:
    data = json.loads(Path(scenario_path).read_text())
    base = Path(scenario_path).parent
    sources, files = {}, {}
    for name, comp in data["components"].items():
        fmu = (base / comp["fmu"]).resolve()
        arc = f"resources/{fmu.name}"
        files[arc] = fmu
        sources[name] = (arc, fmu)
    root = to_ssd(data, sources)
    ET.indent(root)
    ssp_path = Path(ssp_path)
    ssp_path.parent.mkdir(parents=True, exist_ok=True)
    tmp = ssp_path.with_suffix(".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd",
                   ET.tostring(root, encoding="UTF-8", xml_declaration=True))
        for arc, fmu in files.items():
            z.write(fmu, arc)
    tmp.replace(ssp_path)
    return ssp_path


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
    data["experiment"] = exp
    return data


def load(path: Path) -> Tuple[dict, Path]:
    """(scenario dict, base folder of its FMU paths) from an .ssp (extracted to a temporary
    folder that lives as long as the process) or an .ssd next to its resources.  Raises
    ScenarioError (naming the file and the problem) for an unreadable package or SSD."""
    from .scenario import ScenarioError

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
    ex.add_argument("scenario", type=Path)
    ex.add_argument("ssp", type=Path)
    args = parser.parse_args(argv)
    print(f"wrote {export(args.scenario, args.ssp)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
