"""SSP 1.0 packages: export a scenario as ``.ssp`` (``SystemStructure.ssd`` plus the FMUs under
``resources/``) and read an ``.ssp`` or ``.ssd`` back into a scenario for the master.

    gptc ssp export scenarios/sec41_case_a.json out/sec41_case_a.ssp
    python master/run.py out/sec41_case_a.ssp

The SSD carries the components (FMU sources, as percent-encoded URIs: ``Chain%20Plant.fmu``),
their start values as inline parameter sets (ssv:ParameterSet in ssd:ParameterBinding), the
connections and ``ssd:DefaultExperiment`` (start, stop).  Names are identifiers (the SSD is
named after the scenario file, its description goes into ``description``), as OMSimulator
requires.  What SSP 1.0 does not standardise for a fixed-step master goes into annotations that
other tools ignore:

- ``org.openmodelica`` on the system: OMSimulator's fixed-step master ``oms-ma`` (Jacobi) with
  the step, without which OMSimulator refuses the system;
- ``org.gptc.master`` on the default experiment: the step, the algorithm, the Gauss-Seidel
  order, the recorded variables, the isolated components, and which start values are derived
  timing parameters.

Export then import gives back the same scenario: everything the reader reads is written.  The
timing parameters (master/timing_rules.py) in the parameter sets are derived for a Jacobi
master, the stepping of OMSimulator, fmpy.ssp and most SSP tools (``--timing-for gauss-seidel``
writes the scenario's order instead); ``master/run.py`` drops the derived ones on reading and
derives them again for its own algorithm, so the package runs there as the scenario does.

Reading: SSP 1.0 and the SSP 2.0 that OMSimulator writes (with the SSP 1.0 namespaces); without
an ``org.gptc.master`` annotation the step comes from OMSimulator's fixed-step master and the
algorithm is Jacobi, as OMSimulator would run it.  What is read, as the standard defines it:

- parameter bindings of the components and of the system, inline or from an external parameter
  set (``source="resources/p.ssv"``, an SSV file, resolved against the SSD); ``prefix`` is
  prepended to every name of the set, and a system's names are ``component.variable`` (so
  ``prefix="plant."`` applies a component's set at the system level); later bindings take
  precedence over earlier ones, the system's over the components';
- a name that matches no variable is refused (the standard lets a tool ignore it: a misspelt
  parameter would go unnoticed).

Refused, each with a line naming the element, the attribute and the value: what the master
cannot run as written (nested ``ssd:System``s and components that reference another SSD or SSP,
signal dictionaries, connections to the system's own connectors or with a transformation,
parameter mappings, ``sourceBase="component"``, Enumeration and Binary values, Model Exchange),
two elements of one name, a missing or malformed attribute.  Nested systems are refused rather
than flattened: the scenario's components are named by identifiers and connect directly, so
flattening would need hierarchical names and the system connectors resolved through every
level.

A package is untrusted input: it is checked and extracted by master.archive (unpacked size,
member names, the SSD's size, a parameter set's size), and every ``source`` (of a component or
of a parameter set) must be a relative path inside the package (or, for an .ssd, inside its
folder): an absolute, ``file:`` or ``../`` source is refused unless the caller allows external
sources (``master/run.py --allow-external-sources``); a URI of another scheme (``http:``), with
a query or a fragment (a ``#`` in a file name is written ``%23``) is refused always.

Export: FMUs of the same file name from different folders (a GPTController.fmu and another
GPTController.fmu) go into the package under different names; the package is written
atomically (master.outputs) and never over the scenario or one of its FMUs.
"""

from __future__ import annotations

import os
import posixpath
import re
import sys
import urllib.parse
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Callable, Dict, List, Optional, Tuple

from master import archive, cli, outputs
from master.scenario import ScenarioError, _short, from_dict, read_json

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "gptc": "urn:gptc:master",
      "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"}
ANNOTATION = "org.gptc.master"
OMS_ANNOTATION = "org.openmodelica"
FMU_TYPE = "application/x-fmu-sharedlibrary"
PARAMETER_SET_TYPE = "application/x-ssp-parameter-set"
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


#: the SSP 1.0 type (ssc connector, ssv parameter) of each FMI 2.0 and FMI 3.0 type
SSP_TYPES = {**{t: "Real" for t in ("Real", "Float64", "Float32")},
             **{t: "Integer" for t in ("Integer", "Enumeration", "Int8", "UInt8", "Int16",
                                       "UInt16", "Int32", "UInt32", "Int64", "UInt64")},
             "Boolean": "Boolean", "String": "String"}


def _elements(params: Dict[str, object]) -> Dict[str, object]:
    """The start values with each list (an FMI 3.0 array's) as its elements ``x_0[1]`` ...
    (SSP 1.0 has no arrays; master.scenario merges the elements back)."""
    flat: Dict[str, object] = {}
    for var, value in params.items():
        if isinstance(value, list):
            flat.update({f"{var}[{i}]": item for i, item in enumerate(value, 1)})
        else:
            flat[var] = value
    return flat


def _ssp_type(types: Dict[str, str], var: str) -> Optional[str]:
    """The SSP type of the variable or array element ``var`` (``x[2]``: the type of ``x``) in
    ``types`` (name -> SSP type), None when unknown."""
    m = re.fullmatch(r"(.+)\[[0-9]+\]", var)
    return types.get(var) or (types.get(m.group(1)) if m else None)


def to_ssd(data: dict, sources: dict, name: str = "system",
           derived: Dict[str, Dict[str, object]] = {},
           connections: Optional[List[Tuple[str, str, str, str]]] = None) -> ET.Element:
    """The SystemStructureDescription of the scenario dict ``data``, named ``name`` (as an
    identifier); sources: component -> (FMU path in the package, FMU file); derived: component
    -> derived timing parameters to write too; connections: the resolved scenario's (source
    component, variable, destination component, variable), one per value (an FMI 3.0 array's
    elements each as a connector ``x[1]`` ...: SSP 1.0 has no arrays), default the
    ``data``'s."""
    from fmpy import read_model_description

    if connections is None:
        connections = [tuple(src.split(".", 1)) + tuple(dst.split(".", 1))
                       for src, dst in data["connections"]]
    attrs = {"version": "1.0", "name": identifier(name)}
    if data.get("description"):
        attrs["description"] = data["description"]
    root = ET.Element(_q("ssd:SystemStructureDescription"), attrs)
    system = ET.SubElement(root, _q("ssd:System"), {"name": "root"})
    elements = ET.SubElement(system, _q("ssd:Elements"))
    used = {}
    for c1, v1, c2, v2 in connections:
        used.setdefault(c1, {})[v1] = "output"
        used.setdefault(c2, {})[v2] = "input"
    for comp_name, comp in data["components"].items():
        md = read_model_description(str(sources[comp_name][1]), validate=False)
        types = {v.name: SSP_TYPES.get(v.type, v.type) for v in md.modelVariables}
        el = ET.SubElement(elements, _q("ssd:Component"),
                           {"name": comp_name, "type": FMU_TYPE,
                            "source": urllib.parse.quote(sources[comp_name][0], safe="/")})
        conns = ET.SubElement(el, _q("ssd:Connectors"))
        for var, kind in used.get(comp_name, {}).items():
            c = ET.SubElement(conns, _q("ssd:Connector"), {"name": var, "kind": kind})
            ET.SubElement(c, _q(f"ssc:{_ssp_type(types, var) or 'Real'}"))
        params = _elements({**derived.get(comp_name, {}), **comp.get("parameters", {})})
        if params:
            binding = ET.SubElement(ET.SubElement(el, _q("ssd:ParameterBindings")),
                                    _q("ssd:ParameterBinding"))
            values = ET.SubElement(binding, _q("ssd:ParameterValues"))
            pset = ET.SubElement(values, _q("ssv:ParameterSet"),
                                 {"version": "1.0", "name": comp_name})
            plist = ET.SubElement(pset, _q("ssv:Parameters"))
            for var, value in params.items():
                p = ET.SubElement(plist, _q("ssv:Parameter"), {"name": var})
                kind = _ssp_type(types, var) or _type_of(value)  # an enumeration's: Integer
                ET.SubElement(p, _q(f"ssv:{kind}"), {"value": _text(value)})
    element = ET.SubElement(system, _q("ssd:Connections"))
    for c1, v1, c2, v2 in connections:
        ET.SubElement(element, _q("ssd:Connection"),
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
    isolate = data.get("isolate", False)
    if isolate is True:
        ET.SubElement(master, _q("gptc:Isolate"), {"all": "true"})
    elif isolate:
        ET.SubElement(master, _q("gptc:Isolate")).text = " ".join(isolate)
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
                  derived={n: c.derived for n, c in sc.components.items() if c.derived},
                  connections=sc.connections)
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


# -- reading --------------------------------------------------------------------------------------

def _lexical(pattern: str, convert: Callable[[str], object]) -> Callable[[str], object]:
    """A conversion of the XML Schema type whose lexical space is ``pattern`` (whitespace
    collapsed); raises ValueError for anything else (Python's float and int take more: '1_0',
    'infinity')."""
    compiled = re.compile(pattern)

    def parse(text: str) -> object:
        if not compiled.fullmatch(text.strip()):
            raise ValueError(text)
        return convert(text.strip())
    return parse


#: An attribute's type in the SSP schemas -> (what the message expects, the conversion).
_KINDS = {
    "double": ("a number", _lexical(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?|[+-]?INF|NaN",
                                    float)),
    "int": ("an integer", _lexical(r"[+-]?\d{1,30}", int)),
    "boolean": ("true or false", _lexical(r"true|false|1|0", lambda s: s in ("true", "1"))),
    "string": ("a string", str),
}
#: The ssv value elements the master reads, with the kind of their value attribute.
_VALUE_KINDS = {"Real": "double", "Integer": "int", "Boolean": "boolean", "String": "string"}
_EXTERNAL = "--allow-external-sources allows it"


def _attribute(el: ET.Element, name: str, where: str, problems: List[str], kind: str = "string",
               required: bool = False, default=None):
    """The attribute ``name`` of the element ``el`` (described by ``where`` in messages)
    converted as ``kind`` (see _KINDS); ``default`` when it is absent and not required.  A
    missing required or an unconvertible attribute adds a problem naming both and returns
    None."""
    raw = el.get(name)
    if raw is None:
        if required:
            problems.append(f"{where}: attribute {name} is missing")
        return default
    expected, convert = _KINDS[kind]
    try:
        return convert(raw)
    except ValueError:
        problems.append(f"{where}: attribute {name}: expected {expected}, got {_short(raw)}")
        return None


def _local(el: ET.Element, ns: str) -> Optional[str]:
    """The element's name without its namespace if it lies in the namespace ``ns`` (a key of
    NS), else None."""
    prefix = f"{{{NS[ns]}}}"
    return el.tag[len(prefix):] if isinstance(el.tag, str) and el.tag.startswith(prefix) \
        else None


def source_path(source: Optional[str], allow_external: bool = False) -> Tuple[Optional[str],
                                                                               Optional[str]]:
    """(the file the ``source`` URI names, None), or (None, why it is refused): a URI reference
    (RFC 3986) relative to the SSD, percent-decoded (``Chain%20Plant.fmu``).  Refused: an
    absolute path, a ``file:`` URI or a ``..`` part unless ``allow_external``; a URI of another
    scheme, a query or fragment, NUL, undecodable escapes always."""
    if not source:
        return None, "attribute source is missing or empty"
    shown = _short(source, 120)
    if "\0" in source:
        return None, f"source {shown} contains a NUL character"
    outside = f"source {shown} lies outside the package (an absolute path or a URI; {_EXTERNAL})"
    parts = urllib.parse.urlsplit(source)
    scheme = parts.scheme.lower()
    if len(scheme) == 1 or source.startswith("\\"):  # C:\\x.fmu, \\\\server\\x.fmu
        return (source, None) if allow_external else (None, outside)
    if scheme not in ("", "file"):
        return None, (f"source {shown} is a URI of scheme {scheme!r}: the master reads files "
                      f"in the package only")
    if parts.query or parts.fragment or source.endswith(("#", "?")):
        return None, (f"source {shown} has a query or a fragment (a '#' or '?' in a file name "
                      f"is written %23 or %3F)")
    try:
        path = urllib.parse.unquote(parts.path, errors="strict")
    except UnicodeDecodeError:
        return None, f"source {shown} has percent-escapes that are not UTF-8"
    if "\0" in path:
        return None, f"source {shown} contains a NUL character (%00)"
    if scheme == "file" and parts.netloc not in ("", "localhost"):
        return None, f"source {shown} names a file on another host ({parts.netloc!r})"
    if not path:
        return None, f"source {shown} names no file"
    if not allow_external:
        if scheme or parts.netloc or path.startswith("/"):
            return None, outside
        if ".." in re.split(r"[/\\]", path):
            return None, (f"source {shown} points outside the package (a '..' part; "
                          f"{_EXTERNAL})")
    return path, None


#: Reads a file an SSD references (its path from source_path) and returns its bytes; raises
#: ValueError, OSError or archive.ArchiveError with the reason.
Reader = Callable[[str], bytes]


def _parameter_set(pset: ET.Element, where: str, problems: List[str]) -> Dict[str, object]:
    """name -> value of the ssv:ParameterSet element ``pset`` (described by ``where``)."""
    if pset.tag != _q("ssv:ParameterSet"):
        problems.append(f"{where}: expected an ssv:ParameterSet, got the element "
                        f"{_short(pset.tag)}")
        return {}
    plist = pset.find("ssv:Parameters", NS)
    if plist is None:
        problems.append(f"{where}: the ParameterSet has no Parameters element")
        return {}
    values: Dict[str, object] = {}
    for k, p in enumerate(plist.findall("ssv:Parameter", NS)):
        name = p.get("name")
        if not name:
            problems.append(f"{where}: Parameter {k + 1}: attribute name is missing or empty")
            continue
        pw = f"{where}: Parameter {_short(name)}"
        typed = [c for c in p if _local(c, "ssv") != "Annotations"]
        kinds = [_local(c, "ssv") for c in typed]
        if len(typed) != 1:
            problems.append(f"{pw}: expected one value element (Real, Integer, Boolean or "
                            f"String), got {len(typed)}")
        elif kinds[0] not in _VALUE_KINDS:
            problems.append(f"{pw}: a {_short(kinds[0] or typed[0].tag)} value is not "
                            f"supported (Real, Integer, Boolean or String)")
        elif name in values:
            problems.append(f"{pw}: given twice in the set")
        else:
            value = _attribute(typed[0], "value", f"{pw}.{kinds[0]}", problems,
                               _VALUE_KINDS[kinds[0]], required=True)
            if value is not None:
                values[name] = value
    return values


def _binding(binding: ET.Element, where: str, read: Reader, allow_external: bool,
             problems: List[str]) -> Dict[str, object]:
    """name (the prefix prepended) -> value of one ssd:ParameterBinding, inline or from the
    SSV file of its source."""
    kind = binding.get("type", PARAMETER_SET_TYPE)
    if kind != PARAMETER_SET_TYPE:
        problems.append(f"{where}: attribute type: {_short(kind)} is not supported (only "
                        f"{PARAMETER_SET_TYPE}, SSV parameter sets)")
        return {}
    if binding.find("ssd:ParameterMapping", NS) is not None:
        problems.append(f"{where}: a ParameterMapping is not supported (the names of the "
                        f"parameter set must be the variables' names)")
        return {}
    inline = binding.find("ssd:ParameterValues", NS)
    if binding.get("source") is None:
        sets = [] if inline is None else list(inline)
        if len(sets) != 1:
            problems.append(f"{where}: expected a source or one inline ParameterValues/"
                            f"ssv:ParameterSet, got {len(sets)} inline elements")
            return {}
        values = _parameter_set(sets[0], where, problems)
    else:
        base = binding.get("sourceBase", "SSD")
        if base != "SSD":
            problems.append(f"{where}: attribute sourceBase: {_short(base)} is not supported "
                            f"(only 'SSD': parameter sets inside a component are not read)")
            return {}
        if inline is not None:
            problems.append(f"{where}: has both a source and inline ParameterValues (the "
                            f"standard allows one of them)")
            return {}
        path, problem = source_path(binding.get("source"), allow_external)
        if problem:
            problems.append(f"{where}: {problem}")
            return {}
        try:
            text = read(path)
        except (ValueError, OSError, archive.ArchiveError) as exc:
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
            problems.append(f"{where}: source {_short(binding.get('source'))}: {reason}")
            return {}
        try:
            root = ET.fromstring(text)
        except ET.ParseError as exc:
            problems.append(f"{where}: source {_short(binding.get('source'))} is not valid "
                            f"XML: {exc}")
            return {}
        values = _parameter_set(root, f"{where} ({path[:120]})", problems)
    prefix = binding.get("prefix", "")
    return {prefix + name: value for name, value in values.items()}


def _bindings(el: ET.Element, where: str, read: Reader, allow_external: bool,
              problems: List[str]) -> Dict[str, object]:
    """name -> value of the element's ssd:ParameterBindings, the later ones taking
    precedence."""
    values: Dict[str, object] = {}
    for j, binding in enumerate(el.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS)):
        values.update(_binding(binding, f"{where}.ParameterBindings.ParameterBinding {j + 1}",
                               read, allow_external, problems))
    return values


def _no_file(path: str) -> bytes:
    raise ValueError(f"{path} cannot be read here")


def from_ssd(root: ET.Element, allow_external: bool = False, read: Reader = _no_file) -> dict:
    """A scenario dict (FMU paths as in the SSD's sources, decoded) from the
    SystemStructureDescription element ``root``; raises ScenarioError with a line per problem
    (see the module docstring).  allow_external: see :func:`source_path`; read: reads the
    external parameter sets."""
    system = root.find("ssd:System", NS)
    data: dict = {"components": {}, "connections": []}
    problems: List[str] = []
    first: Dict[str, str] = {}  # element name -> the element that has it
    for i, el in enumerate(system.findall("ssd:Elements/*", NS)):
        kind = _local(el, "ssd") or _short(el.tag)
        name, source = el.get("name"), el.get("source")
        where = f"System.Elements.{kind} {i + 1}"
        if not name:
            problems.append(f"{where}: has no name")
            continue
        described = f"{where}" + (f" (source {_short(source)})" if source else "")
        if name in first:
            problems.append(f"{described}: the name {name!r} is already that of {first[name]} "
                            f"(the elements of a system have different names)")
            continue
        first[name] = described
        described = f"{where} {name!r}"
        if kind in ("System", "SignalDictionaryReference"):
            problems.append(f"{where} {name!r}: a nested system is not supported (the master "
                            f"runs one flat system of FMU components; move its components into "
                            f"the top-level system)" if kind == "System" else
                            f"{where} {name!r}: signal dictionaries are not supported")
            continue
        if kind != "Component":
            problems.append(f"{where}: unknown element {kind} in Elements")
            continue
        ctype = el.get("type", FMU_TYPE)
        if ctype != FMU_TYPE:
            nested = ctype in ("application/x-ssp-definition", "application/x-ssp-package")
            problems.append(f"{described}: attribute type: {_short(ctype)} is not supported "
                            + ("(a component referencing another SSD or SSP is a nested "
                               "system; the master runs one flat system of FMUs)" if nested
                               else f"(the master runs FMUs, {FMU_TYPE})"))
            continue
        if el.get("implementation", "any") == "ModelExchange":
            problems.append(f"{described}: attribute implementation: 'ModelExchange' is not "
                            f"supported (the master runs co-simulation FMUs)")
            continue
        path, problem = source_path(source, allow_external)
        if problem:
            problems.append(f"components.{name}.fmu: {problem}")
            continue
        params = _bindings(el, f"System.Elements.Component {name!r}", read, allow_external,
                           problems)
        data["components"][name] = {"fmu": path, "parameters": params}
    for ref, value in _bindings(system, "System", read, allow_external, problems).items():
        comp, dot, var = ref.partition(".")
        if not (dot and var) or comp not in first:
            problems.append(f"System.ParameterBindings: parameter {_short(ref)} names no "
                            f"component.variable of the system (a prefix such as 'plant.' "
                            f"applies a component's parameter set at the system level)")
        elif comp in data["components"]:  # a system's binding takes precedence
            data["components"][comp]["parameters"][var] = value
    for k, c in enumerate(system.findall("ssd:Connections/ssd:Connection", NS)):
        where = f"System.Connections.Connection {k + 1}"
        ends = [(_attribute(c, f"{side}Element", where, problems, required=True),
                 _attribute(c, f"{side}Connector", where, problems, required=True))
                for side in ("start", "end")]
        other = [_local(e, "ssd") or _local(e, "ssc") or e.tag for e in c
                 if _local(e, "ssd") not in ("ConnectionGeometry", "Annotations")]
        if other:
            problems.append(f"{where}: a {_short(other[0])} is not supported (the master passes "
                            f"values unchanged)")
        elif all(e and v for e, v in ends):
            data["connections"].append([f"{e}.{v}" for e, v in ends])
    exp: dict = {"start": 0.0}
    de = root.find("ssd:DefaultExperiment", NS)
    if de is not None:
        exp["start"] = _attribute(de, "startTime", "DefaultExperiment", problems, "double",
                                  default=0.0)
        stop = _attribute(de, "stopTime", "DefaultExperiment", problems, "double")
        if stop is not None:
            exp["stop"] = stop
    master = root.find(f"ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation[@type="
                       f"'{ANNOTATION}']/gptc:Master", NS)
    oms = system.find(f"ssd:Annotations/ssc:Annotation[@type='{OMS_ANNOTATION}']/"
                      f"oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", NS)
    if master is not None:
        where = f"DefaultExperiment.Annotations.Annotation {ANNOTATION!r}.Master"
        exp["step"] = _attribute(master, "step", where, problems, "double", required=True)
        data["algorithm"] = master.get("algorithm", "gauss-seidel")
        for key in ("order", "record"):
            el = master.find(f"gptc:{key.capitalize()}", NS)
            if el is not None and el.text:
                data[key] = el.text.split()
        isolate = master.find("gptc:Isolate", NS)
        if isolate is not None:
            every = _attribute(isolate, "all", f"{where}.Isolate", problems, "boolean")
            data["isolate"] = True if every else (isolate.text or "").split()
        desc = master.find("gptc:Description", NS)
        if desc is not None:
            data["description"] = desc.text or ""
        derived = master.find("gptc:Derived", NS)
        for ref in (derived.text or "").split() if derived is not None else ():
            comp, _, param = ref.partition(".")  # derived again by the master
            data["components"].get(comp, {}).get("parameters", {}).pop(param, None)
    elif oms is not None and oms.get("stepSize") is not None:
        exp["step"] = _attribute(oms, "stepSize", f"System.Annotations.Annotation "
                                 f"{OMS_ANNOTATION!r}.FixedStepMaster", problems, "double")
        data["algorithm"] = "jacobi"  # OMSimulator's fixed-step master
    if problems:
        raise ScenarioError(problems)
    if "description" not in data and root.get("description"):
        data["description"] = root.get("description")
    data["experiment"] = exp
    return data


def load(path: Path, allow_external: bool = False) -> Tuple[dict, Path]:
    """(scenario dict, base folder of its FMU paths) from the file ``path``: an .ssp (extracted
    to a temporary folder that lives as long as the process) or an .ssd next to its resources.
    Raises ScenarioError (naming the file and the problem) for an unreadable, oversized or
    unsafe package, SSD or parameter set.  allow_external: accept sources outside the
    package."""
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
                root = _parse(archive.read_member(z, "SystemStructure.ssd"), path)
                data = from_ssd(root, allow_external, _reader(path.parent, z))  # unextracted
            folder = Path(archive.extract(path, prefix="gptc_ssp_"))
            import atexit
            import shutil

            atexit.register(shutil.rmtree, folder, True)
            base = folder
        else:
            root = _parse(archive.read_bounded(path, archive.LIMITS.xml), path)
            data, base = from_ssd(root, allow_external, _reader(path.parent)), path.parent
    except (archive.ArchiveError, ValueError) as exc:  # the message names the file
        raise ScenarioError([f"scenario: {exc}"]) from None
    except (OSError, zipfile.BadZipFile) as exc:
        raise ScenarioError([f"scenario: cannot read {path}: "
                             f"{getattr(exc, 'strerror', None) or exc}"]) from None
    return data, base


def _reader(folder: Path, package: Optional[zipfile.ZipFile] = None) -> Reader:
    """A Reader of the files an SSD in ``folder`` references: members of the open
    ``package``, or files under the folder (absolute paths as they are)."""
    def read(path: str) -> bytes:
        if package is not None and not os.path.isabs(path):
            name = posixpath.normpath(path)
            if name not in package.NameToInfo:
                raise ValueError(f"the package has no file {_short(name)}")
            return archive.read_member(package, name)
        return archive.read_bounded(folder / path, archive.LIMITS.xml)
    return read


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

