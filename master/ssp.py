"""SSP 1.0 packages: export a scenario as ``.ssp`` (``SystemStructure.ssd`` plus the FMUs under
``resources/``) and read an ``.ssp`` or ``.ssd`` back into a scenario for the master.

    gptc ssp export scenarios/sec41_case_a.json out/sec41_case_a.ssp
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

The timing parameters (master/timing_rules.py) in the parameter sets are derived for a Jacobi master,
the stepping of OMSimulator, fmpy.ssp and most SSP tools (``--timing-for gauss-seidel`` writes
the scenario's order instead); ``master/run.py`` drops the derived ones on reading and derives
them again for its own algorithm, so the package runs there as the scenario does.

Reading: SSP 1.0 and the SSP 2.0 that OMSimulator writes (with the SSP 1.0 namespaces); without
an ``org.gptc.master`` annotation the step comes from OMSimulator's fixed-step master and the
algorithm is Jacobi, as OMSimulator would run it.  A package is untrusted input: it is checked
and extracted by master.archive (unpacked size, member names, the SSD's size), and every
component's ``source`` must be a relative path inside the package (or, for an .ssd, inside its
folder): an absolute, ``file:`` or ``../`` source is refused unless the caller allows external
sources (``master/run.py --allow-external-sources``).

Export: FMUs of the same file name from different folders (a GPTController.fmu and another
GPTController.fmu) go into the package under different names; the package is written
atomically (master.outputs) and never over the scenario or one of its FMUs.
"""

from __future__ import annotations

import re
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Dict, Tuple


from master import archive, cli, outputs
from master.scenario import ScenarioError, from_dict, read_json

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
    """The SystemStructureDescription of the scenario dict ``data``, named ``name`` (as an
    identifier); sources: component -> (FMU path in the package, FMU file); derived: component
    -> derived timing parameters to write too."""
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
    """Write the scenario file ``scenario_path`` as the SSP package ``ssp_path`` (see the
    module docstring), with the timing parameters derived for the stepping ``timing_for``;
    raises ScenarioError for an invalid scenario or an output path that would overwrite one of
    its inputs."""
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
    by_fmu = {}
    for name, comp in sc.components.items():
        arc = by_fmu.get(comp.fmu)
        if arc is None:  # a new FMU: its own name in the package, unless another one has it
            arc, n = f"resources/{comp.fmu.name}", 1
            while arc in files:
                arc = f"resources/{comp.fmu.stem}_{name}{'_' + str(n) if n > 1 else ''}" \
                      f"{comp.fmu.suffix}"
                n += 1
            by_fmu[comp.fmu] = arc
            files[arc] = comp.fmu
        sources[name] = (arc, comp.fmu)
    problems = outputs.problems({"output": ssp_path}, [("the scenario", scenario_path)] + [
        (f"the FMU of component {n!r}", c.fmu) for n, c in sc.components.items()])
    if problems:
        raise ScenarioError(problems)
    root = to_ssd(data, sources, name=scenario_path.stem,
                  derived={n: c.derived for n, c in sc.components.items() if c.derived})
    ET.indent(root)

    def write(f):
        with zipfile.ZipFile(f, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("SystemStructure.ssd",
                       ET.tostring(root, encoding="UTF-8", xml_declaration=True))
            for arc, fmu in files.items():
                z.write(fmu, arc)
    try:
        outputs.atomic_write(ssp_path, write, binary=True)
    except OSError as exc:
        raise ScenarioError([f"output: cannot write {ssp_path}: {exc.strerror or exc}"]) \
            from None
    return ssp_path


def _value(el: ET.Element):
    kind, v = el.tag.split("}")[1], el.get("value")
    return {"Real": float, "Integer": int, "Boolean": lambda s: s == "true",
            "String": str}.get(kind, str)(v)


def source_problem(source: str, allow_external: bool = False) -> "str | None":
    """Why a component's ``source`` is refused: it must be a relative path inside the package
    (no absolute path, URI scheme, ``..`` part or NUL) unless ``allow_external``."""
    if not source:
        return "has no source"
    if "\0" in source:
        return f"source {source[:80]!r} contains a NUL character"
    if allow_external:
        return None
    if re.match(r"^[A-Za-z][A-Za-z0-9+.-]*:", source) or source.startswith(("/", "\\")):
        return (f"source {source[:120]!r} lies outside the package (an absolute path or a URI; "
                f"--allow-external-sources allows it)")
    if ".." in re.split(r"[/\\]", source):
        return (f"source {source[:120]!r} points outside the package (a '..' part; "
                f"--allow-external-sources allows it)")
    return None


def from_ssd(root: ET.Element, allow_external: bool = False) -> dict:
    """A scenario dict (FMU paths as in the SSD's sources) from the SystemStructureDescription
    element ``root``; raises ScenarioError for a component without a name or with a refused
    source (see :func:`source_problem`, ``allow_external``)."""
    system = root.find("ssd:System", NS)
    data = {"components": {}, "connections": []}
    problems = []
    for i, el in enumerate(system.findall("ssd:Elements/ssd:Component", NS)):
        name = el.get("name")
        if not name:
            problems.append(f"System.Elements.Component {i + 1}: has no name")
            continue
        problem = source_problem(el.get("source") or "", allow_external)
        if problem:
            problems.append(f"components.{name}.fmu: {problem}")
            continue
        params = {p.get("name"): _value(p[0]) for p in el.findall(
            "ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/ssv:ParameterSet/"
            "ssv:Parameters/ssv:Parameter", NS) if len(p)}
        data["components"][name] = {"fmu": el.get("source"), "parameters": params}
    if problems:
        raise ScenarioError(problems)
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


def load(path: Path, allow_external: bool = False) -> Tuple[dict, Path]:
    """(scenario dict, base folder of its FMU paths) from the file ``path``: an .ssp (extracted
    to a temporary folder that lives as long as the process) or an .ssd next to its resources.
    Raises ScenarioError (naming the file and the problem) for an unreadable, oversized or
    unsafe package or SSD.  allow_external: accept component sources outside the package."""
    path = Path(path)
    problem = archive.regular_file_problem(path)
    if problem:
        raise ScenarioError([f"scenario: {problem}"])
    try:
        if path.suffix == ".ssp":
            if not zipfile.is_zipfile(path):
                raise ScenarioError([f"scenario: {path} is not an SSP package (not a zip "
                                     f"archive)"])
            with zipfile.ZipFile(path) as z:
                if "SystemStructure.ssd" not in z.namelist():
                    raise ScenarioError([f"scenario: {path}: the package has no "
                                         f"SystemStructure.ssd"])
                text = archive.read_member(z, "SystemStructure.ssd")
            root = _parse(text, path)
            data = _from_ssd_checked(root, path, allow_external)  # before extracting
            folder = Path(archive.extract(path, prefix="gptc_ssp_"))
            import atexit
            import shutil

            atexit.register(shutil.rmtree, folder, True)
            base = folder
        else:
            text = archive.read_bounded(path, archive.LIMITS.xml)
            root = _parse(text, path)
            data, base = _from_ssd_checked(root, path, allow_external), path.parent
    except (archive.ArchiveError, ValueError) as exc:  # the message names the file
        raise ScenarioError([f"scenario: {exc}"]) from None
    except (OSError, zipfile.BadZipFile) as exc:
        raise ScenarioError([f"scenario: cannot read {path}: "
                             f"{getattr(exc, 'strerror', None) or exc}"]) from None
    return data, base


def _parse(text: bytes, path: Path) -> ET.Element:
    """The SSD's root element, checked to be a SystemStructureDescription with a System."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ScenarioError([f"scenario: {path}: SystemStructure.ssd is not valid XML: "
                             f"{exc}"]) from None
    if root.tag != _q("ssd:SystemStructureDescription") or root.find("ssd:System", NS) is None:
        raise ScenarioError([f"scenario: {path}: not an SSP 1.0 SystemStructureDescription "
                             f"with a System (root element {root.tag[:80]!r})"])
    return root


def _from_ssd_checked(root: ET.Element, path: Path, allow_external: bool) -> dict:
    try:
        return from_ssd(root, allow_external)
    except (TypeError, ValueError, IndexError, AttributeError) as exc:
        raise ScenarioError([f"scenario: {path}: unreadable SSD element: {exc}"]) from None


def add_arguments(parser) -> None:
    """The command line's arguments (see the module docstring), added to ``parser``."""
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND",
                                help="export (the only command; export --help for its options)")
    ex = sub.add_parser("export", help="write a scenario JSON file as an SSP 1.0 package",
                        description="Write SCENARIO as the SSP 1.0 package SSP: "
                                    "SystemStructure.ssd plus the scenario's FMUs under "
                                    "resources/.  Run it with python master/run.py SSP.")
    ex.add_argument("scenario", type=Path, help="scenario JSON file")
    ex.add_argument("ssp", type=Path, help="the SSP package to write (.ssp)")
    ex.add_argument("--timing-for", choices=("jacobi", "gauss-seidel"), default="jacobi",
                    help="the stepping the timing parameters in the parameter sets are derived "
                         "for (default: jacobi, as OMSimulator and fmpy.ssp step; gauss-seidel: "
                         "in the scenario's order)")


def execute(args) -> int:
    """Command line: see the module docstring.  args: the parsed arguments."""
    try:
        print(f"wrote {export(args.scenario, args.ssp, args.timing_for)}")
    except ScenarioError as exc:
        for line in exc.problems:
            print(f"error: {args.scenario}: {line}", file=sys.stderr)
        return 2
    return 0


def main(argv=None) -> int:
    """Command line: see the module docstring.  argv: the arguments (default:
    sys.argv[1:]).  Returns the exit status."""
    return cli.command_main(sys.modules[__name__], argv)

