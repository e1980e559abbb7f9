"""Scenario files: loading, validation against the JSON Schema and against the FMUs.

A scenario (JSON) names the components and their FMUs (paths relative to the scenario file),
start values of parameters and inputs, connections ``["plant.x3", "observer.x_n"]`` (output ->
input), the experiment (start, stop, fixed communication step), the algorithm ("gauss-seidel",
the default, or "jacobi"), the Gauss-Seidel order (default: the order the components are listed
in) and the variables to record (default: every output).  See ``master/scenario.schema.json``.

Validation collects every problem as one line "field.path: message (value)", like fmpy's own
validation, and :class:`ScenarioError` carries them all.  Checked beyond the schema:

- the file is a regular file of at most :data:`MAX_JSON_BYTES` (a FIFO or a device is refused
  before it is opened), UTF-8 JSON without duplicate keys;
- each FMU is a zip archive that master.archive accepts (unpacked size, member names), with a
  modelDescription.xml within the XML size limit, FMI 2.0 or 3.0, with a CoSimulation element
  whose modelIdentifier is a C identifier (it names the shared library inside the FMU) and a binary
  for this platform (and used by one component only if it can be instantiated only once per
  process);
- the FMUs of the components that share the master's process (not isolated) bring no
  Python module of one name in two versions (master.fmu_modules);
- start values name a parameter or input of the FMU and have its type (Real: a finite number;
  Integer: a 32-bit integer; Boolean; String), inside a declared min/max;
- connections go from a Real (FMI 3.0: Float64) output to a Real input, one writer per input;
  FMI 3.0 arrays connect whole (of one size) or by element, ``x[1]`` (1-based), so an element
  meets an FMI 2.0 scalar; array start values are lists of the size the structural parameters
  give (or elements ``x_0[1]``), arrays are recorded element by element;
- ``order`` names every component exactly once, ``record`` names Real variables (checked in
  linear time: a record of 100 000 entries is no slower to refuse than one of ten);
- ``isolate`` (true, or a list of components) names components of the scenario;
- timing parameters a block declares (master/timing_rules.py) get the value the stepping and the
  connections imply, unless the scenario sets them (then a differing value is noted);
- the experiment is finite, stop > start, the step divides stop - start into a whole number of
  steps (to a relative 1e-9: the master never shortens or stretches the last step), is at least
  :data:`MIN_STEP_ULPS` times the spacing of doubles at the largest time, and the result array
  the master preallocates stays within :data:`MAX_RESULT_BYTES`.
"""

from __future__ import annotations

import collections
import functools
import json
import math
import re
import reprlib
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, Iterator, List, Optional, Tuple
from xml.etree import ElementTree

import jsonschema
from fmpy import platform as FMI_PLATFORM
from fmpy import platform_tuple as FMI3_PLATFORM
from fmpy import read_model_description, sharedLibraryExtension

from . import archive, fmu_modules, inputs, timing_rules
from .errors import ProblemsError

SCHEMA_PATH = Path(__file__).with_name("scenario.schema.json")

#: The largest result array the master may preallocate: (steps + 1) x (1 + recorded) doubles.
MAX_RESULT_BYTES = 2 * 2**30
#: The step must be at least this many times the spacing of doubles at the largest |time|,
#: so that every communication time start + k h is exact to 1e-6 h.
MIN_STEP_ULPS = 1e6
#: The largest scenario (or sweep) file read: larger ones are refused without reading them all.
MAX_JSON_BYTES = 16 * 2**20
#: At most this many problem lines are reported (then one line with how many more there are).
MAX_PROBLEMS = 100
_C_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
#: an element of an array variable: ``x[1]`` (1-based, as SSP and Modelica write it)
_ELEMENT = re.compile(r"(.+)\[([0-9]+)\]")
#: the largest array (elements) the master binds
MAX_ARRAY = 1_000_000
#: FMI 2.0 and FMI 3.0 types by what the master does with them: the kinds of
#: :func:`start_value_problem`; connections and the record take "Real" and "Float64"
KINDS = {"Real": "Real", "Float64": "Real", "Float32": "Real", "Integer": "Integer",
         "Enumeration": "Integer", "Boolean": "Boolean", "String": "String",
         **{t: "Integer" for t in ("Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32",
                                   "Int64", "UInt64")}}
#: the ranges of the integer types (FMI 2.0 Integer and Enumeration: 32 bits)
RANGES = {"Integer": (-2**31, 2**31 - 1), "Enumeration": (-2**31, 2**31 - 1),
          **{f"{u}Int{b}": ((0, 2**b - 1) if u else (-2**(b - 1), 2**(b - 1) - 1))
             for u in ("", "U") for b in (8, 16, 32, 64)}}
#: the types a connection joins: FMI 2.0 Real and FMI 3.0 Float64
FLOAT64 = ("Real", "Float64")


class ScenarioError(ProblemsError):
    """The scenario is invalid; ``problems`` lists one line per problem (each on one line, at
    most MAX_PROBLEMS of them and a line saying how many more)."""

    def __init__(self, problems: List[str]):
        problems = [" | ".join(ln.strip() for ln in str(p).splitlines() if ln.strip())
                    for p in problems]
        if len(problems) > MAX_PROBLEMS + 1:
            problems = problems[:MAX_PROBLEMS] + [
                f"... and {len(problems) - MAX_PROBLEMS} more problems"]
        super().__init__(problems)


@dataclass
class Component:
    """One component of a scenario: its ``name``, its ``fmu`` file, the ``parameters``, fmpy's
    ``model_description`` of the FMU with its ``variables`` by name, and the FMU's
    ``timing_rules`` (master.timing_rules) and ``input_rules`` (master.inputs)."""

    name: str
    fmu: Path
    parameters: Dict[str, object]                 # start values the scenario sets
    model_description: object = None
    variables: Dict[str, object] = field(default_factory=dict)
    timing_rules: List[timing_rules.Rule] = field(default_factory=list)
    input_rules: Dict[str, inputs.InputRule] = field(default_factory=dict)  # master.inputs
    derived: Dict[str, int] = field(default_factory=dict)  # timing parameters the master sets
    isolated: bool = False  # runs in a worker process of its own (master.isolate)

    def start_values(self) -> Dict[str, object]:
        """Every start value the master sets: the derived timing parameters and the scenario's."""
        return {**self.derived, **self.parameters}

    def start(self, name: str) -> object:
        """The start value the master sets for the variable ``name``, else the FMU's."""
        return self.start_values().get(name, self.variables[name].start)

    @property
    def fmi3(self) -> bool:
        """Whether the FMU is an FMI 3.0 one (master.instance3 runs it)."""
        return self.model_description.fmiVersion.startswith("3.")

    def size(self, v) -> int:
        """The number of elements of the model variable ``v`` (1: a scalar): the product of its
        dimensions, each a fixed size or a structural parameter's value (the scenario's, else
        the FMU's start); ValueError when a structural parameter has no integer value."""
        n = 1
        for d in v.dimensions:
            size = int(d.start) if d.start is not None else int(self.start(d.variable.name))
            if size < 0:
                raise ValueError(f"a negative size ({size})")
            n *= size
        return n

    def locate(self, name: str):
        """(model variable, 0-based element index or None) named by ``name``: a variable's
        name (an FMI 2.0 ``x[1]`` too), or an element ``x[i]`` (1-based) of an FMI 3.0 array
        ``x``; (None, None) when neither exists.  The index is not checked against the
        size."""
        v = self.variables.get(name)
        if v is not None:
            return v, None
        m = _ELEMENT.fullmatch(name)
        if m and m.group(1) in self.variables and self.variables[m.group(1)].dimensions:
            return self.variables[m.group(1)], int(m.group(2)) - 1
        return None, None

    def elements(self, v) -> List[str]:
        """The names the scenario uses for the values of ``v``: its name for a scalar,
        ``x[1]`` ... ``x[n]`` for an array."""
        return [f"{v.name}[{i}]" for i in range(1, self.size(v) + 1)] if v.dimensions \
            else [v.name]

    def start_list(self, v) -> list:
        """Every element's start value of the array or scalar ``v`` (a list of its size): the
        value the master sets, else the FMU's start (one value: for every element);
        ValueError when the FMU's start has another number of values."""
        value = self.start_values().get(v.name)
        if value is None:
            words = str(v.start if v.start is not None else 0).split()
            value = [_parse_start(v.type, w) for w in words]
        value = value if isinstance(value, list) else [value]
        n = self.size(v)
        if len(value) == 1 and n != 1:
            value = value * n
        if len(value) != n:
            raise ValueError(f"the FMU's start value of {v.name!r} has {len(value)} values, "
                             f"the array has {n}")
        return value


@dataclass
class Scenario:
    """A validated scenario (module docstring): its file ``path`` (None when built from a dict
    alone), the components and connections, the experiment (``start``, ``stop`` and ``step``
    in s, ``n_steps`` steps), the ``algorithm`` ("gauss-seidel" or "jacobi"), the
    (component, variable) pairs to ``record`` and the ``description``."""

    path: Optional[Path]
    components: Dict[str, Component]           # in Gauss-Seidel order
    connections: List[Tuple[str, str, str, str]]  # (src comp, src var, dst comp, dst var)
    start: float
    stop: float
    step: float
    n_steps: int
    algorithm: str
    record: List[Tuple[str, str]]
    description: str = ""
    notes: List[str] = field(default_factory=list)  # warnings the run should print

    @property
    def isolated(self) -> List[str]:
        """Names of the components that run in worker processes of their own."""
        return [n for n, c in self.components.items() if c.isolated]


def _parse_start(fmi_type: str, text: str) -> object:
    """One value of a start attribute of the type ``fmi_type`` (the ``text``)."""
    kind = KINDS.get(fmi_type)
    if kind == "Real":
        return float(text)
    if kind == "Integer":
        return int(text)
    if kind == "Boolean":
        return text in ("true", "1")
    return text


_REPR = reprlib.Repr()
_REPR.maxstring, _REPR.maxother, _REPR.maxlong = 72, 72, 40
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 8
_REPR.maxlevel = 3


def _short(value: object, limit: int = 80) -> str:
    """repr of a value, cut to about ``limit`` characters (built without the whole repr of a
    huge value: a 100 MB list costs no more than a short one)."""
    text = _REPR.repr(value)
    return text if len(text) <= limit else f"{text[:limit - 4]} ..."


def _join(path, key=None) -> str:
    parts = [str(p) for p in path] + ([str(key)] if key is not None else [])
    return ".".join(parts) or "scenario"


def _an(word: str) -> str:
    return f"{'an' if word[:1] in 'aeiou' else 'a'} {word}"


class _Object(dict):
    """A JSON object that remembers the keys it had more than once."""

    def __init__(self, pairs):
        super().__init__(pairs)
        self.duplicates = sorted(k for k, n in collections.Counter(k for k, _ in pairs).items()
                                 if n > 1) if len(pairs) != len(self) else []


def _duplicate_keys(data) -> Iterator[str]:
    stack = [((), data)]
    while stack:
        path, node = stack.pop()
        if isinstance(node, dict):
            for key in getattr(node, "duplicates", ()):
                yield (f"{_join(path, key)}: duplicate key {key!r} (JSON keeps only the "
                       f"last value, {_short(node[key])})")
            stack.extend(((*path, k), v) for k, v in node.items())
        elif isinstance(node, list):
            stack.extend(((*path, i), v) for i, v in enumerate(node))


def read_json(path: Path, what: str = "scenario") -> object:
    """The JSON value of the UTF-8 file at ``path`` without duplicate keys (scenario and sweep
    files); raises ScenarioError with lines starting "<what>: ".  Only a regular file of at
    most :data:`MAX_JSON_BYTES` is read."""
    try:
        raw = archive.read_bounded(Path(path), MAX_JSON_BYTES)
    except OSError as exc:
        raise ScenarioError([f"{what}: cannot read {path}: {exc.strerror}"]) from None
    except ValueError as exc:
        raise ScenarioError([f"{what}: {exc}"]) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ScenarioError([f"{what}: {path} is not UTF-8 text (byte {raw[exc.start]:#04x} "
                             f"at offset {exc.start})"]) from None
    try:
        data = json.loads(text, object_pairs_hook=_Object)
    except json.JSONDecodeError as exc:
        raise ScenarioError([f"{what}: not valid JSON: {exc.msg} at line {exc.lineno} column "
                             f"{exc.colno}"]) from None
    except RecursionError:
        raise ScenarioError([f"{what}: JSON nested too deeply"]) from None
    except ValueError as exc:  # an integer literal of more than 4300 digits
        detail = "an integer literal of more than 4300 digits" if "digits" in str(exc) \
            else str(exc)
        raise ScenarioError([f"{what}: not valid JSON: {detail}"]) from None
    duplicates = sorted(_duplicate_keys(data))
    if duplicates:
        raise ScenarioError(duplicates)
    return data


def load(path: str | Path, isolate=None) -> Scenario:
    """Read, validate and resolve the scenario file at ``path``; raises ScenarioError.
    isolate: as for :func:`from_dict`."""
    path = Path(path)
    return from_dict(read_json(path), base=path.parent, path=path, isolate=isolate)


_TYPE_WORDS = {"object": "an object", "array": "a list", "string": "a string",
               "number": "a number", "integer": "an integer", "boolean": "true or false",
               "null": "null"}


def _types(names) -> str:
    names = [names] if isinstance(names, str) else list(names)
    if "number" in names and "integer" in names:
        names.remove("integer")
    words = [_TYPE_WORDS.get(n, n) for n in names]
    return words[0] if len(words) == 1 else f"{', '.join(words[:-1])} or {words[-1]}"


@functools.lru_cache(maxsize=1)
def _validator() -> jsonschema.Draft202012Validator:
    return jsonschema.Draft202012Validator(json.loads(SCHEMA_PATH.read_text()))


def _schema_problems(data: object) -> List[str]:
    validator = _validator()
    problems: List[str] = []
    for err in sorted(validator.iter_errors(data), key=lambda e: list(map(str, e.absolute_path))):
        path = list(err.absolute_path)
        where = _join(path)
        kind, inst, limit = err.validator, err.instance, err.validator_value
        if kind == "additionalProperties" and limit is False:
            allowed = list(err.schema.get("properties", {}))
            for key in sorted(set(inst) - set(allowed)):
                problems.append(f"{_join(path, key)}: unknown key {key!r} (allowed: "
                                f"{', '.join(allowed)})")
        elif kind == "required":
            for key in limit:
                line = f"{_join(path, key)}: missing (required)"
                if key not in inst and line not in problems:
                    problems.append(line)
        elif kind == "type":
            problems.append(f"{where}: expected {_types(limit)}, got {_short(inst)}")
        elif kind == "enum":
            problems.append(f"{where}: expected one of {', '.join(map(repr, limit))}, got "
                            f"{_short(inst)}")
        elif kind == "exclusiveMinimum":
            problems.append(f"{where}: must be greater than {limit}, got {_short(inst)}")
        elif kind in ("minProperties", "minLength"):
            problems.append(f"{where}: must not be empty, got {_short(inst)}")
        elif kind == "pattern" and "propertyNames" in err.schema_path:
            problems.append(f"{_join(path, inst)}: component name {_short(inst)} is not an "
                            f"identifier (letters, digits and _, not starting with a digit)")
        elif kind == "pattern":
            problems.append(f"{where}: expected \"component.variable\", got {_short(inst)}")
        elif kind in ("minItems", "maxItems") and path[:1] == ["connections"]:
            problems.append(f"{where}: expected a pair [output, input], got {_short(inst)}")
        else:
            problems.append(f"{where}: {_short(err.message, 200)}")
    if isinstance(data, dict):
        for key in ("order", "record"):
            if isinstance(data.get(key), list):
                problems += _listed_twice(data[key], key)
    return problems


def _listed_twice(items: list, where: str) -> List[str]:
    """One line per repeated string of the list (linear time)."""
    first: Dict[str, int] = {}
    problems = []
    for j, item in enumerate(items):
        if isinstance(item, str):
            if item in first:
                problems.append(f"{where}.{j}: {_short(item)} is listed twice (first at "
                                f"{where}.{first[item]})")
            else:
                first[item] = j
    return problems


def _read_fmu(comp: Component, ref: str) -> Optional[str]:
    """Read the FMU's modelDescription into comp; the problem with the FMU, if any."""
    fmu = comp.fmu
    if fmu.is_dir():
        return f"{ref!r} is a directory, not an FMU archive ({fmu})"
    if not fmu.is_file():
        return f"FMU not found: {ref!r} ({fmu})"
    try:
        if not zipfile.is_zipfile(fmu):
            return f"{ref!r} is not an FMU: not a zip archive ({fmu})"
        with zipfile.ZipFile(fmu) as zf:
            problem = archive.archive_problem(zf)
            if problem:
                return f"{ref!r} is refused: {problem}"
            names = set(zf.namelist())
            info = zf.getinfo("modelDescription.xml")
            if info.file_size > archive.LIMITS.xml:
                return (f"{ref!r} is refused: its modelDescription.xml is "
                        f"{archive.size_text(info.file_size)}, more than the limit of "
                        f"{archive.size_text(archive.LIMITS.xml)} (--max-xml-size raises it)")
            with zf.open(info) as f:  # the version first: fmpy reads 1.0 to 3.0
                _, root = next(ElementTree.iterparse(f, events=("start",)))
        version = root.get("fmiVersion")
        if version != "2.0" and not str(version).startswith("3."):
            return f"{ref!r} is an FMI {version} FMU, the master runs FMI 2.0 and 3.0"
        md = read_model_description(str(fmu), validate=False)
        with zipfile.ZipFile(fmu) as zf, zf.open("modelDescription.xml") as f:
            comp.timing_rules = timing_rules.read_rules(f)
        with zipfile.ZipFile(fmu) as zf, zf.open("modelDescription.xml") as f:
            comp.input_rules = inputs.read_rules(f)
    except Exception as exc:  # fmpy, zipfile and lxml raise several types for broken archives
        return f"cannot read the modelDescription.xml of {ref!r}: {type(exc).__name__}: {exc}"
    if md.coSimulation is None:
        return (f"{ref!r} has no CoSimulation element (model exchange only), the master runs "
                f"co-simulation FMUs")
    identifier = md.coSimulation.modelIdentifier or ""
    if not _C_IDENTIFIER.fullmatch(identifier):
        return (f"{ref!r} declares modelIdentifier {_short(identifier)}, which is not a C "
                f"identifier (FMI {version}): it names the shared library inside the FMU, "
                f"refused")
    platform = FMI_PLATFORM if version == "2.0" else FMI3_PLATFORM
    lib = f"binaries/{platform}/{md.coSimulation.modelIdentifier}{sharedLibraryExtension}"
    if lib not in names:
        have = sorted({n.split("/")[1] for n in names
                       if n.startswith("binaries/") and n.count("/") >= 2})
        return (f"{ref!r} has no binary for this platform: no {lib} (binaries for: "
                f"{', '.join(have) or 'none'})")
    comp.model_description = md
    comp.variables = {v.name: v for v in md.modelVariables}
    return None


def from_dict(data: dict, base: Path = Path("."), path: Optional[Path] = None,
              isolate=None) -> Scenario:
    """Validate a scenario (the JSON value of a scenario file) and resolve it; raises
    ScenarioError with every problem.

    data: the scenario; base: the folder its FMU paths are relative to; path: the file it was
    read from (for messages); isolate: components to run in worker processes of their own in
    addition to the scenario's ``isolate`` (True: all, an iterable: those names)."""
    problems = _schema_problems(data)
    if problems:
        raise ScenarioError(problems)

    components: Dict[str, Component] = {}
    isolated = _isolated(data, isolate, problems)
    users: Dict[Path, str] = {}
    for name, spec in data["components"].items():
        where = f"components.{name}.fmu"
        comp = Component(name, Path(spec["fmu"]), dict(spec.get("parameters", {})))
        components[name] = comp
        comp.isolated = name in isolated
        try:
            comp.fmu = (base / spec["fmu"]).resolve()
            problem = _read_fmu(comp, spec["fmu"])
        except (OSError, ValueError, RuntimeError) as exc:  # NUL bytes, too long, loops
            problem = f"invalid path {_short(spec['fmu'])}: {exc}"
        if problem:
            problems.append(f"{where}: {problem}")
            continue
        if comp.isolated:
            continue  # a process of its own
        other = users.setdefault(comp.fmu, name)
        if other != name and comp.model_description.coSimulation \
                .canBeInstantiatedOnlyOncePerProcess:
            problems.append(f"{where}: {spec['fmu']!r} can be instantiated only once per "
                            f"process and component {other!r} uses it already (run it "
                            f"isolated: --isolate)")
    shared = [c for c in components.values() if c.variables and not c.isolated]
    for name, problem in fmu_modules.clashes(shared, imported={}):
        problems.append(f"components.{name}.fmu: {problem}")

    for name, comp in components.items():
        if comp.variables:  # (an FMU that could not be read is already reported)
            _check_parameters(comp, problems)

    connections = []
    aliases = []  # element connections under the arrays' names too (timing and input rules)
    writers: Dict[str, str] = {}
    for i, (src, dst) in enumerate(data["connections"]):
        where = f"connections.{i}"
        ends = [_resolve(components, ref, causality, where, problems)
                for ref, causality in ((src, "output"), (dst, "input"))]
        if all(e is not None for e in ends) and not {ends[0][0].type, ends[1][0].type} <= \
                set(FLOAT64):  # FMI 2.0 Real and FMI 3.0 Float64 connect
            types = (ends[0][0].type, ends[1][0].type)
            problems.append(f"{where}: type mismatch {src!r} ({types[0]}) -> {dst!r} "
                            f"({types[1]})" if types[0] != types[1] else
                            f"{where}: only Real (Float64) connections are supported, {src!r} "
                            f"is {types[0]}")
            ends = [None, None]
        pairs = _pairs(components, src, dst, ends, where, problems) \
            if all(e is not None for e in ends) else \
            [(src.partition(".")[2], dst.partition(".")[2])]
        c1, c2 = src.partition(".")[0], dst.partition(".")[0]
        for v1, v2 in pairs:
            target = f"{c2}.{v2}"
            if target in writers:
                problems.append(f"{where}: input {target!r} already written by "
                                f"{writers[target]!r}")
            writers.setdefault(target, f"{c1}.{v1}")
            connections.append((c1, v1, c2, v2))
            if all(e is not None for e in ends) and \
                    (ends[0][0].name, ends[1][0].name) != (v1, v2):
                aliases.append((c1, ends[0][0].name, c2, ends[1][0].name))

    start, stop, step, n_steps = _experiment(data["experiment"], problems)

    order = data.get("order")
    if order is None:
        order = list(components)
    else:
        n_before = len(problems)
        for i, name in enumerate(order):
            if name not in components:
                problems.append(f"order.{i}: unknown component {name!r} (components: "
                                f"{', '.join(components)})")
        for name in components:
            if name not in order:
                problems.append(f"order: component {name!r} is missing (the order lists every "
                                f"component exactly once)")
        if len(problems) > n_before:
            order = list(components)

    record = []
    columns: Dict[Tuple[str, str], int] = {}
    for i, ref in enumerate(data.get("record", [])):
        comp_name, _, var = ref.partition(".")
        comp = components.get(comp_name)
        if comp is None:
            problems.append(f"record.{i}: unknown component {comp_name!r} in {ref!r}")
            continue
        if not comp.variables:
            record.append((comp_name, var))
            continue
        v, index = comp.locate(var)
        problem = _element_problem(comp, var, v, index)
        if problem:
            problems.append(f"record.{i}: {problem}")
        elif v.type not in FLOAT64:
            problems.append(f"record.{i}: only Real (Float64) variables are recorded, {ref!r} is "
                            f"{v.type}")
        else:
            for element in ([var] if index is not None else _elements(comp, v)):
                first = columns.setdefault((comp_name, element), i)
                if first != i:
                    problems.append(f"record.{i}: {ref!r} records {comp_name}.{element} again "
                                    f"(record.{first} has it)")
                else:
                    record.append((comp_name, element))
    if "record" not in data:
        record = [(name, e) for name in order for v in components[name].variables.values()
                  if v.causality == "output" and v.type in FLOAT64
                  for e in _elements(components[name], v)]

    algorithm = data.get("algorithm", "gauss-seidel")
    notes = [] if problems else _timing(components, order, connections + aliases, algorithm,
                                        problems)
    if not problems:
        problems += _partly_fed(components, connections)
    if not problems:
        notes += inputs.unset({n: components[n] for n in order},
                              connections + _whole_arrays(components, connections))

    size = (n_steps + 1) * (1 + len(record)) * 8
    if n_steps and size > MAX_RESULT_BYTES:
        problems.append(f"experiment: {n_steps} steps (stop - start = {stop - start!r}, step "
                        f"{step!r}) of {len(record)} recorded variables need a result array of "
                        f"{size / 2**30:.3g} GiB, more than the limit of "
                        f"{MAX_RESULT_BYTES / 2**30:g} GiB (record fewer variables, shorten "
                        f"the run or take a larger step)")
    if problems:
        raise ScenarioError(problems)

    return Scenario(path=path, components={n: components[n] for n in order},
                    connections=connections, start=start, stop=stop, step=step,
                    n_steps=n_steps, algorithm=algorithm, record=record,
                    description=data.get("description", ""), notes=notes)


def _isolated(data: dict, isolate, problems: List[str]) -> set:
    """Names of the components to isolate: the scenario's ``isolate`` and the caller's."""
    names = set()
    for source, value in (("isolate", data.get("isolate", False)), ("--isolate", isolate)):
        if value is True:
            names |= set(data["components"])
        elif isinstance(value, (list, tuple, set, frozenset)):
            for i, name in enumerate(value):
                if name in data["components"]:
                    names.add(name)
                else:
                    where = f"isolate.{i}" if source == "isolate" else "--isolate"
                    problems.append(f"{where}: unknown component {_short(name)} (components: "
                                    f"{', '.join(data['components'])})")
    return names


def _timing(components: Dict[str, Component], order: List[str], connections, algorithm: str,
            problems: List[str]) -> List[str]:
    """Set each component's derived timing parameters; the notes where the scenario's own value
    differs from the derived one."""
    rules = {}
    for name, comp in components.items():
        for rule in comp.timing_rules:
            v = comp.variables.get(rule.parameter)
            if v is None or KINDS.get(v.type) != "Integer" or v.dimensions or \
                    v.causality not in ("parameter", "structuralParameter"):
                problems.append(f"components.{name}.fmu: its timing rule names "
                                f"{rule.parameter!r}, not an Integer parameter of the FMU")
            else:
                rules.setdefault(name, []).append(rule)
    values, trouble = timing_rules.derive(rules, order, connections, algorithm)
    problems.extend(f"order: {line}" for line in trouble)
    notes = []
    for (name, param), value in values.items():
        comp = components[name]
        given = comp.parameters.get(param)
        if given is None:
            comp.derived[param] = value
        elif given != value:
            notes.append(f"components.{name}.parameters.{param} = {given} is kept, but the "
                         f"{algorithm} stepping of these connections implies {value}")
    return notes


def _as_float(value: object) -> float:
    try:
        return float(value)
    except OverflowError:  # a JSON integer beyond the range of doubles
        return math.inf if value > 0 else -math.inf


def _experiment(exp: dict, problems: List[str]) -> Tuple[float, float, float, int]:
    """start, stop, step and the number of steps (0 if a problem was found)."""
    values = {}
    for key in ("start", "stop", "step"):
        raw = exp.get(key, 0.0)
        values[key] = _as_float(raw)
        if not math.isfinite(values[key]):
            problems.append(f"experiment.{key}: expected a finite number, got {_short(raw)}")
    start, stop, step = values["start"], values["stop"], values["step"]
    if not all(math.isfinite(x) for x in values.values()):
        return start, stop, step, 0
    horizon = stop - start
    largest = max(abs(start), abs(stop))
    if stop <= start:
        problems.append(f"experiment.stop: must exceed start ({start!r}), got {stop!r}")
    elif not math.isfinite(horizon):
        problems.append(f"experiment: stop - start overflows ({stop!r} - {start!r})")
    elif step < MIN_STEP_ULPS * math.ulp(largest):
        problems.append(f"experiment.step: {step!r} is too small for times up to {largest!r}: "
                        f"doubles there are {math.ulp(largest)!r} apart and the step must be at "
                        f"least {MIN_STEP_ULPS:g} times that")
    else:
        n_steps = round(horizon / step)
        if n_steps < 1 or abs(n_steps * step - horizon) > 1e-9 * max(1.0, horizon):
            problems.append(f"experiment.step: {step!r} does not divide the horizon "
                            f"stop - start = {horizon!r} into a whole number of steps")
        else:
            return start, stop, step, n_steps
    return start, stop, step, 0


def _resolve(components: Dict[str, Component], ref: str, causality: str, where: str,
             problems: List[str]):
    """(model variable, 0-based element index or None) named by "component.variable" (or
    "component.array[i]") if it exists with this ``causality``, else None and the problem
    added to ``problems`` (described by ``where``)."""
    comp_name, _, var = ref.partition(".")
    comp = components.get(comp_name)
    if comp is None:
        problems.append(f"{where}: unknown component {comp_name!r} in {ref!r}")
        return None
    if not comp.variables:  # the FMU itself is already reported
        return None
    v, index = comp.locate(var)
    problem = _element_problem(comp, var, v, index)
    if problem:
        problems.append(f"{where}: {problem}")
        return None
    if v.causality != causality:
        problems.append(f"{where}: {ref!r} is {_an(v.causality)}, connections go from an output "
                        f"to an input")
        return None
    return v, index


def _element_problem(comp: Component, var: str, v, index: Optional[int]) -> Optional[str]:
    """What is wrong with the name ``var`` of ``comp`` that :meth:`Component.locate` resolved
    to the variable ``v`` and the element ``index``, if anything: no such variable, an index
    of a scalar, an index out of range, a multi-dimensional array."""
    what = f"{comp.name} ({comp.fmu.name})"
    if v is None:
        m = _ELEMENT.fullmatch(var)
        if m and m.group(1) in comp.variables:
            return (f"{what}: {m.group(1)!r} is a scalar, not an array: {var!r} names no "
                    f"element")
        return f"{what} has no variable {var!r}"
    if len(v.dimensions) > 1:
        return (f"{what}: {v.name!r} has {len(v.dimensions)} dimensions, the master connects, "
                f"sets and records one-dimensional arrays only")
    if index is not None:
        n = _size(comp, v)
        if n is not None and not 0 <= index < n:
            return (f"{what}: index {index + 1} of {var!r} is out of range: {v.name!r} has {n} "
                    f"elements ({v.name}[1] .. {v.name}[{n}], 1-based)" if n else
                    f"{what}: index {index + 1} of {var!r} is out of range: {v.name!r} has no "
                    f"elements")
    return None


def _size(comp: Component, v) -> Optional[int]:
    """The size of ``v``, None when a structural parameter's value is invalid (reported)."""
    try:
        return comp.size(v)
    except (TypeError, ValueError):
        return None


def _elements(comp: Component, v) -> List[str]:
    """:meth:`Component.elements`, none when the size is invalid (reported)."""
    return comp.elements(v) if _size(comp, v) is not None else []


def _size_text(comp: Component, v) -> str:
    """"3 elements", with the structural parameters that size it ("for n = 3")."""
    n = _size(comp, v)
    params = [f"{d.variable.name} = {comp.start(d.variable.name)}" for d in v.dimensions
              if d.start is None and d.variable is not None]
    return f"{n} element{'s' * (n != 1)}" + (f" (for {', '.join(params)})" if params else "")


def _pairs(components: Dict[str, Component], src: str, dst: str, ends, where: str,
           problems: List[str]) -> List[Tuple[str, str]]:
    """The (source, destination) names of the values the connection ``src`` -> ``dst``
    (resolved to ``ends``, see :func:`_resolve`) carries: one pair for scalars and elements,
    one per element between two arrays of one size; a problem (added to ``problems``, named
    by ``where``) for an array connected whole to a scalar or an array of another size."""
    (c1, v1), (c2, v2) = src.split(".", 1), dst.split(".", 1)
    (var1, i1), (var2, i2) = ends
    whole1, whole2 = var1.dimensions and i1 is None, var2.dimensions and i2 is None
    comp1, comp2 = components[c1], components[c2]
    if not whole1 and not whole2:
        return [(v1, v2)]
    if whole1 and whole2:
        n1, n2 = _size(comp1, var1), _size(comp2, var2)
        if n1 is None or n2 is None:
            return []
        if n1 != n2:
            problems.append(f"{where}: size mismatch: {src!r} has {_size_text(comp1, var1)}, "
                            f"{dst!r} {_size_text(comp2, var2)}")
            return []
        return list(zip(comp1.elements(var1), comp2.elements(var2)))
    array, scalar = (src, dst) if whole1 else (dst, src)
    problems.append(f"{where}: {array!r} is an array and {scalar!r} a scalar: connect one "
                    f"element, {array}[1] ... (1-based), or two arrays of one size")
    return []


def _fed(components: Dict[str, Component], connections) -> Dict[Tuple[str, str], set]:
    """(component, input array) -> the indices of its elements that connections feed."""
    fed: Dict[Tuple[str, str], set] = {}
    for _, _, c2, v2 in connections:
        v, index = components[c2].locate(v2)
        if index is not None:
            fed.setdefault((c2, v.name), set()).add(index)
    return fed


def _partly_fed(components: Dict[str, Component], connections) -> List[str]:
    """A problem for every FMI 3.0 input array that connections feed in part when the start
    values of the other elements are not known (the FMU's start has another size and the
    scenario gives none): FMI 3.0 sets an array whole."""
    problems = []
    for (c2, name), indices in _fed(components, connections).items():
        comp = components[c2]
        v = comp.variables[name]
        if len(indices) == comp.size(v):
            continue
        try:
            comp.start_list(v)
        except ValueError as exc:
            problems.append(f"components.{c2}.parameters.{name}: connections feed only some "
                            f"elements of {name!r} and {exc} (FMI 3.0 sets an array whole): "
                            f"give its start values as a list of {comp.size(v)} values")
    return problems


def _whole_arrays(components: Dict[str, Component], connections) -> list:
    """(source, "", component, array) for every input array of which connections feed every
    element (for master.inputs.unset, which names inputs by variable)."""
    return [("", "", c2, name) for (c2, name), indices in _fed(components, connections).items()
            if len(indices) == components[c2].size(components[c2].variables[name])]


def _check_parameters(comp: Component, problems: List[str]) -> None:
    """Check the scenario's start values of ``comp`` against its FMU (each problem added to
    ``problems``): a scalar for a scalar, a list of the array's size for an array (the sizes
    from the structural parameters, checked first); an element ``x[i]`` of an FMI 3.0 array
    is merged into the array's list (the other elements from the start values)."""
    scalars, arrays, elements = {}, {}, {}
    for var, value in comp.parameters.items():
        where = f"components.{comp.name}.parameters.{var}"
        v, index = comp.locate(var)
        problem = _element_problem(comp, var, v, index)
        if problem:
            problems.append(f"{where}: {problem}")
        elif v.causality not in ("parameter", "input", "structuralParameter") or \
                v.variability == "constant":
            problems.append(f"{where}: {var!r} is {_an(v.causality)} {v.variability} "
                            f"variable, only parameters and inputs take start values")
        elif index is not None:
            elements.setdefault(v.name, {})[index] = (where, var, value)
        elif v.dimensions:
            arrays[var] = (where, v, value)
        else:
            scalars[var] = (where, v, value)
    for var, (where, v, value) in scalars.items():
        problem = f"{var!r} is a scalar: expected one value" if isinstance(value, list) \
            else start_value_problem(v, value)
        if problem:
            problems.append(f"{where}: {problem}, got {_short(value)}")
    for var, (where, v, value) in arrays.items():
        n = _size(comp, v)
        if n is None:
            continue  # its structural parameter is reported
        if not isinstance(value, list):
            problems.append(f"{where}: {var!r} is an array of {_size_text(comp, v)}: expected "
                            f"a list of {n} values, got {_short(value)}")
        elif len(value) != n:
            problems.append(f"{where}: expected {n} values (the size of {var!r}: "
                            f"{_size_text(comp, v)}), got {len(value)} values")
        elif n > MAX_ARRAY:
            problems.append(f"{where}: {var!r} has {n} elements, more than the {MAX_ARRAY} the "
                            f"master binds")
        for j, item in enumerate(value if isinstance(value, list) else []):
            problem = start_value_problem(v, item)
            if problem:
                problems.append(f"{where}.{j}: {problem}, got {_short(item)}")
    for name, given in elements.items():
        v = comp.variables[name]
        first = given[min(given)][0]
        if name in comp.parameters:
            problems.append(f"{first}: {name!r} is given whole too (components.{comp.name}"
                            f".parameters.{name})")
            continue
        bad = [f"{where}: {problem}, got {_short(value)}" for where, _, value in given.values()
               for problem in [start_value_problem(v, value)] if problem]
        n = _size(comp, v)
        if bad or n is None:
            problems.extend(bad)
            continue
        try:
            values = [None] * n if len(given) == n else comp.start_list(v)
        except ValueError as exc:
            problems.append(f"{first}: {exc}: give every element of {name!r} or the whole list")
            continue
        for index, (_, key, value) in given.items():
            values[index] = value
            del comp.parameters[key]
        comp.parameters[name] = values


def start_value_problem(v, value: object) -> Optional[str]:
    """What is wrong with value as a start value of the model variable v (one element of an
    array), if anything."""
    fmi_type = v.type
    kind = KINDS.get(fmi_type)
    if kind == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not math.isfinite(_as_float(value)):
            return "expected a finite number"
    elif kind == "Integer":
        if isinstance(value, bool) or not isinstance(value, int):
            return f"expected an integer ({fmi_type})"
        low, high = RANGES[fmi_type]
        if not low <= value <= high:
            bits = "a 32-bit integer" if fmi_type in ("Integer", "Enumeration") else \
                f"an integer of {fmi_type}"
            return f"expected {bits} ({low}..{high})"
    elif kind == "Boolean":
        if not isinstance(value, bool):
            return "expected true or false"
    elif kind == "String":
        if not isinstance(value, str):
            return "expected a string"
        if "\0" in value:
            return "a string with a NUL character"
    else:
        return f"{fmi_type} start values are not supported"
    if kind in ("Real", "Integer") and fmi_type != "Enumeration":
        low, high = getattr(v, "min", None), getattr(v, "max", None)
        if low is not None and value < float(low):
            return f"below the minimum {low} the FMU declares"
        if high is not None and value > float(high):
            return f"above the maximum {high} the FMU declares"
    return None
