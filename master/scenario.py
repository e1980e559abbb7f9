"""Scenario files: loading, validation against the JSON Schema and against the FMUs.

A scenario (JSON) names the components and their FMUs (paths relative to the scenario file),
start values of parameters and inputs, connections ``["plant.x3", "observer.x_n"]`` (output ->
input), the experiment (start, stop, fixed communication step), the algorithm ("gauss-seidel",
the default, or "jacobi"), the Gauss-Seidel order (default: the order the components are listed
in) and the variables to record (default: every output).  See ``master/scenario.schema.json``.

Validation collects every problem as one line "field.path: message (value)", like fmpy's own
validation, and :class:`ScenarioError` carries them all.  Checked beyond the schema:

- the file is UTF-8 JSON without duplicate keys;
- each FMU is a zip archive with a readable modelDescription.xml, FMI 2.0, with a CoSimulation
  element and a binary for this platform (and used by one component only if it can be
  instantiated only once per process);
- start values name a parameter or input of the FMU and have its type (Real: a finite number;
  Integer: a 32-bit integer; Boolean; String), inside a declared min/max;
- connections go from a Real output to a Real input, one writer per input;
- ``order`` names every component exactly once, ``record`` names Real variables;
- timing parameters a block declares (master/timing.py) get the value the stepping and the
  connections imply, unless the scenario sets them (then a differing value is noted);
- the experiment is finite, stop > start, the step divides stop - start into a whole number of
  steps (to a relative 1e-9: the master never shortens or stretches the last step), is at least
  :data:`MIN_STEP_ULPS` times the spacing of doubles at the largest time, and the result array
  the master preallocates stays within :data:`MAX_RESULT_BYTES`.
"""

from __future__ import annotations

import functools
import json
import math
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, Iterator, List, Optional, Tuple
from xml.etree import ElementTree

import jsonschema
from fmpy import platform as FMI_PLATFORM
from fmpy import read_model_description, sharedLibraryExtension

from . import timing

SCHEMA_PATH = Path(__file__).with_name("scenario.schema.json")

#: The largest result array the master may preallocate: (steps + 1) x (1 + recorded) doubles.
MAX_RESULT_BYTES = 2 * 2**30
#: The step must be at least this many times the spacing of doubles at the largest |time|,
#: so that every communication time start + k h is exact to 1e-6 h.
MIN_STEP_ULPS = 1e6
INT32 = (-2**31, 2**31 - 1)


class ScenarioError(Exception):
    """The scenario is invalid; ``problems`` lists one line per problem."""

    def __init__(self, problems: List[str]):
        problems = [" | ".join(ln.strip() for ln in str(p).splitlines() if ln.strip())
                    for p in problems]
        super().__init__("\n".join(problems))
        self.problems = problems


@dataclass
class Component:
    name: str
    fmu: Path
    parameters: Dict[str, object]                 # start values the scenario sets
    model_description: object = None
    variables: Dict[str, object] = field(default_factory=dict)
    timing_rules: List[timing.Rule] = field(default_factory=list)
    derived: Dict[str, int] = field(default_factory=dict)  # timing parameters the master sets

    def start_values(self) -> Dict[str, object]:
        """Every start value the master sets: the derived timing parameters and the scenario's."""
        return {**self.derived, **self.parameters}

    def start(self, name: str) -> object:
        """The start value the master sets for the variable, else the FMU's."""
        return self.start_values().get(name, self.variables[name].start)


@dataclass
class Scenario:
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


def _short(value: object, limit: int = 80) -> str:
    """repr of a value, cut to about ``limit`` characters."""
    text = repr(value)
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
        keys = [k for k, _ in pairs]
        self.duplicates = sorted({k for k in keys if keys.count(k) > 1}) \
            if len(keys) != len(self) else []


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
    """The JSON value of a UTF-8 file without duplicate keys (scenario and sweep files); raises
    ScenarioError with lines starting "<what>: "."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ScenarioError([f"{what}: cannot read {path}: {exc.strerror}"]) from None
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
    duplicates = sorted(_duplicate_keys(data))
    if duplicates:
        raise ScenarioError(duplicates)
    return data


def load(path: str | Path) -> Scenario:
    """Read, validate and resolve a scenario file; raises ScenarioError."""
    path = Path(path)
    return from_dict(read_json(path), base=path.parent, path=path)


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
        elif kind == "uniqueItems":
            for j, item in enumerate(inst):
                if item in inst[:j]:
                    problems.append(f"{_join(path, j)}: {_short(item)} is listed twice (first "
                                    f"at {_join(path, inst.index(item))})")
        else:
            problems.append(f"{where}: {_short(err.message, 200)}")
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
            names = set(zf.namelist())
            with zf.open("modelDescription.xml") as f:  # the version first: fmpy reads
                _, root = next(ElementTree.iterparse(f, events=("start",)))  # 1.0 to 3.0
        version = root.get("fmiVersion")
        if version != "2.0":
            return f"{ref!r} is an FMI {version} FMU, the master runs FMI 2.0 only"
        md = read_model_description(str(fmu), validate=False)
        with zipfile.ZipFile(fmu) as zf, zf.open("modelDescription.xml") as f:
            comp.timing_rules = timing.read_rules(f)
    except Exception as exc:  # fmpy, zipfile and lxml raise several types for broken archives
        return f"cannot read the modelDescription.xml of {ref!r}: {type(exc).__name__}: {exc}"
    if md.coSimulation is None:
        return (f"{ref!r} has no CoSimulation element (model exchange only), the master runs "
                f"co-simulation FMUs")
    lib = f"binaries/{FMI_PLATFORM}/{md.coSimulation.modelIdentifier}{sharedLibraryExtension}"
    if lib not in names:
        have = sorted({n.split("/")[1] for n in names
                       if n.startswith("binaries/") and n.count("/") >= 2})
        return (f"{ref!r} has no binary for this platform: no {lib} (binaries for: "
                f"{', '.join(have) or 'none'})")
    comp.model_description = md
    comp.variables = {v.name: v for v in md.modelVariables}
    return None


def from_dict(data: dict, base: Path = Path("."), path: Optional[Path] = None) -> Scenario:
    problems = _schema_problems(data)
    if problems:
        raise ScenarioError(problems)

    components: Dict[str, Component] = {}
    users: Dict[Path, str] = {}
    for name, spec in data["components"].items():
        where = f"components.{name}.fmu"
        comp = Component(name, Path(spec["fmu"]), dict(spec.get("parameters", {})))
        components[name] = comp
        try:
            comp.fmu = (base / spec["fmu"]).resolve()
            problem = _read_fmu(comp, spec["fmu"])
        except (OSError, ValueError, RuntimeError) as exc:  # NUL bytes, too long, loops
            problem = f"invalid path {_short(spec['fmu'])}: {exc}"
        if problem:
            problems.append(f"{where}: {problem}")
            continue
        other = users.setdefault(comp.fmu, name)
        if other != name and comp.model_description.coSimulation \
                .canBeInstantiatedOnlyOncePerProcess:
            problems.append(f"{where}: {spec['fmu']!r} can be instantiated only once per "
                            f"process and component {other!r} uses it already")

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
    values, trouble = timing.derive(rules, order, connections, algorithm)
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
