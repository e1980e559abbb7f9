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
  modelDescription.xml within the XML size limit, FMI 2.0, with a CoSimulation element whose
  modelIdentifier is a C identifier (it names the shared library inside the FMU) and a binary
  for this platform (and used by one component only if it can be instantiated only once per
  process);
- the FMUs of the components that share the master's process (not isolated) bring no
  Python module of one name in two versions (master.fmu_modules);
- start values name a parameter or input of the FMU and have its type (Real: a finite number;
  Integer: a 32-bit integer; Boolean; String), inside a declared min/max;
- connections go from a Real output to a Real input, one writer per input;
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
from fmpy import read_model_description, sharedLibraryExtension

from . import archive, fmu_modules, inputs, timing_rules
from .errors import ProblemsError

SCHEMA_PATH = Path(__file__).with_name("scenario.schema.json")

#: The largest result array the master may preallocate: (steps + 1) x (1 + recorded) doubles.
MAX_RESULT_BYTES = 2 * 2**30
#: The step must be at least this many times the spacing of doubles at the largest |time|,
#: so that every communication time start + k h is exact to 1e-6 h.
MIN_STEP_ULPS = 1e6
INT32 = (-2**31, 2**31 - 1)
#: The largest scenario (or sweep) file read: larger ones are refused without reading them all.
MAX_JSON_BYTES = 16 * 2**20
#: At most this many problem lines are reported (then one line with how many more there are).
MAX_PROBLEMS = 100
_C_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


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
        if version != "2.0":
            return f"{ref!r} is an FMI {version} FMU, the master runs FMI 2.0 only"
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
                f"identifier (FMI 2.0): it names the shared library inside the FMU, refused")
    lib = f"binaries/{FMI_PLATFORM}/{md.coSimulation.modelIdentifier}{sharedLibraryExtension}"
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
        if not comp.variables:  # the FMU itself is already reported
            continue
        for var, value in comp.parameters.items():
            where = f"components.{name}.parameters.{var}"
            v = comp.variables.get(var)
            if v is None:
                problems.append(f"{where}: {name} ({comp.fmu.name}) has no variable {var!r}")
            elif v.causality not in ("parameter", "input") or v.variability == "constant":
                problems.append(f"{where}: {var!r} is {_an(v.causality)} {v.variability} "
                                f"variable, only parameters and inputs take start values")
            else:
                problem = start_value_problem(v, value)
                if problem:
                    problems.append(f"{where}: {problem}, got {_short(value)}")

    connections = []
    writers: Dict[str, str] = {}
    for i, (src, dst) in enumerate(data["connections"]):
        where = f"connections.{i}"
        ends = [_resolve(components, ref, causality, where, problems)
                for ref, causality in ((src, "output"), (dst, "input"))]
        if all(e is not None for e in ends):
            if ends[0].type != ends[1].type:
                problems.append(f"{where}: type mismatch {src!r} ({ends[0].type}) -> {dst!r} "
                                f"({ends[1].type})")
            elif ends[0].type != "Real":
                problems.append(f"{where}: only Real connections are supported, "
                                f"{src!r} is {ends[0].type}")
        if dst in writers:
            problems.append(f"{where}: input {dst!r} already written by {writers[dst]!r}")
        writers.setdefault(dst, src)
        connections.append(tuple(src.partition(".")[::2]) + tuple(dst.partition(".")[::2]))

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
    for i, ref in enumerate(data.get("record", [])):
        comp_name, _, var = ref.partition(".")
        comp = components.get(comp_name)
        if comp is None:
            problems.append(f"record.{i}: unknown component {comp_name!r} in {ref!r}")
        elif comp.variables and var not in comp.variables:
            problems.append(f"record.{i}: {comp_name} ({comp.fmu.name}) has no variable {var!r}")
        elif comp.variables and comp.variables[var].type != "Real":
            problems.append(f"record.{i}: only Real variables are recorded, {ref!r} is "
                            f"{comp.variables[var].type}")
        else:
            record.append((comp_name, var))
    if "record" not in data:
        record = [(name, v.name) for name in order for v in components[name].variables.values()
                  if v.causality == "output" and v.type == "Real"]

    algorithm = data.get("algorithm", "gauss-seidel")
    notes = [] if problems else _timing(components, order, connections, algorithm, problems)
    if not problems:
        notes += inputs.unset({n: components[n] for n in order}, connections)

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
            if v is None or v.type != "Integer" or v.causality != "parameter":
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
    """The model variable named by "component.variable" if it exists with this causality."""
    comp_name, _, var = ref.partition(".")
    comp = components.get(comp_name)
    if comp is None:
        problems.append(f"{where}: unknown component {comp_name!r} in {ref!r}")
        return None
    if not comp.variables:  # the FMU itself is already reported
        return None
    v = comp.variables.get(var)
    if v is None:
        problems.append(f"{where}: {comp_name} ({comp.fmu.name}) has no variable {var!r}")
        return None
    if v.causality != causality:
        problems.append(f"{where}: {ref!r} is {_an(v.causality)}, connections go from an output "
                        f"to an input")
        return None
    return v


def start_value_problem(v, value: object) -> Optional[str]:
    """What is wrong with value as a start value of the model variable v, if anything."""
    fmi_type = v.type
    if fmi_type == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not math.isfinite(_as_float(value)):
            return "expected a finite number"
    elif fmi_type in ("Integer", "Enumeration"):
        if isinstance(value, bool) or not isinstance(value, int):
            return f"expected an integer ({fmi_type})"
        if not INT32[0] <= value <= INT32[1]:
            return f"expected a 32-bit integer ({INT32[0]}..{INT32[1]})"
    elif fmi_type == "Boolean":
        if not isinstance(value, bool):
            return "expected true or false"
    elif fmi_type == "String":
        if not isinstance(value, str):
            return "expected a string"
        if "\0" in value:
            return "a string with a NUL character"
    if fmi_type in ("Real", "Integer"):
        low, high = getattr(v, "min", None), getattr(v, "max", None)
        if low is not None and value < float(low):
            return f"below the minimum {low} the FMU declares"
        if high is not None and value > float(high):
            return f"above the maximum {high} the FMU declares"
    return None
