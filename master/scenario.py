"""Scenario files: loading, validation against the JSON Schema and against the FMUs.

A scenario (JSON) names the components and their FMUs (paths relative to the scenario file),
start values of parameters and inputs, connections ``["plant.x3", "observer.x_n"]`` (output ->
input), the experiment (start, stop, fixed communication step), the algorithm ("gauss-seidel",
the default, or "jacobi"), the Gauss-Seidel order (default: the order the components are listed
in) and the variables to record (default: every output).  See ``master/scenario.schema.json``.

Validation collects every problem as one line "field: message (value)", like fmpy's own
validation, and :class:`ScenarioError` carries them all.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import jsonschema
from fmpy import read_model_description

SCHEMA_PATH = Path(__file__).with_name("scenario.schema.json")


class ScenarioError(Exception):
    """The scenario is invalid; ``problems`` lists one line per problem."""

    def __init__(self, problems: List[str]):
        super().__init__("\n".join(problems))
        self.problems = problems


@dataclass
class Component:
    name: str
    fmu: Path
    parameters: Dict[str, object]
    model_description: object = None
    variables: Dict[str, object] = field(default_factory=dict)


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


def load(path: str | Path) -> Scenario:
    """Read, validate and resolve a scenario file; raises ScenarioError."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ScenarioError([f"scenario: cannot read {path}: {exc.strerror}"]) from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ScenarioError([f"scenario: {path} is not valid JSON: {exc.msg} at line "
                             f"{exc.lineno} column {exc.colno}"]) from None
    return from_dict(data, base=path.parent, path=path)


def _schema_problems(data: object) -> List[str]:
    schema = json.loads(SCHEMA_PATH.read_text())
    validator = jsonschema.Draft202012Validator(schema)
    problems = []
    for err in sorted(validator.iter_errors(data), key=lambda e: list(map(str, e.absolute_path))):
        where = ".".join(str(p) for p in err.absolute_path) or "scenario"
        if err.validator == "additionalProperties" and err.validator_value is False:
            extra = sorted(set(err.instance) - set(err.schema.get("properties", {})))
            problems.append(f"{where}: unknown key(s) {', '.join(map(repr, extra))}")
        else:
            problems.append(f"{where}: {err.message}")
    return problems


def from_dict(data: dict, base: Path = Path("."), path: Optional[Path] = None) -> Scenario:
    problems = _schema_problems(data)
    if problems:
        raise ScenarioError(problems)

    components: Dict[str, Component] = {}
    for name, spec in data["components"].items():
        fmu = (base / spec["fmu"]).resolve()
        comp = Component(name, fmu, dict(spec.get("parameters", {})))
        if not fmu.is_file():
            problems.append(f"components.{name}.fmu: FMU not found: {spec['fmu']!r} ({fmu})")
        else:
            try:
                comp.model_description = read_model_description(str(fmu), validate=False)
            except Exception as exc:  # fmpy raises several types for broken archives
                problems.append(f"components.{name}.fmu: cannot read {spec['fmu']!r}: {exc}")
            else:
                md = comp.model_description
                if md.coSimulation is None:
                    problems.append(f"components.{name}.fmu: {spec['fmu']!r} is not a "
                                    f"co-simulation FMU")
                if md.fmiVersion != "2.0":
                    problems.append(f"components.{name}.fmu: {spec['fmu']!r} is FMI "
                                    f"{md.fmiVersion}, the master runs FMI 2.0")
                comp.variables = {v.name: v for v in md.modelVariables}
        components[name] = comp

    for name, comp in components.items():
        if not comp.variables:
            continue
        for var, value in comp.parameters.items():
            where = f"components.{name}.parameters.{var}"
            v = comp.variables.get(var)
            if v is None:
                problems.append(f"{where}: {name} has no variable {var!r}")
            elif v.causality not in ("parameter", "input") or v.variability == "constant":
                problems.append(f"{where}: {var!r} is a {v.causality} {v.variability} "
                                f"variable, only parameters and inputs take start values")
            else:
                problem = _type_problem(v.type, value)
                if problem:
                    problems.append(f"{where}: {problem}, got {value!r}")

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
        writers[dst] = src
        connections.append(tuple(src.partition(".")[::2]) + tuple(dst.partition(".")[::2]))

    exp = data["experiment"]
    start, stop, step = float(exp.get("start", 0.0)), float(exp["stop"]), float(exp["step"])
    n_steps = 0
    if not all(math.isfinite(x) for x in (start, stop, step)):
        problems.append(f"experiment: start, stop and step must be finite, got {exp!r}")
    elif stop <= start:
        problems.append(f"experiment.stop: must exceed start ({start!r}), got {stop!r}")
    else:
        n_steps = round((stop - start) / step)
        if n_steps < 1 or abs(n_steps * step - (stop - start)) > 1e-9 * max(1.0, stop - start):
            problems.append(f"experiment.step: {step!r} does not divide the horizon "
                            f"{stop - start!r} into a whole number of steps")

    order = data.get("order", list(components))
    if sorted(order) != sorted(components):
        problems.append(f"order: must list every component exactly once "
                        f"({', '.join(components)}), got {order!r}")
        order = list(components)

    record = []
    for i, ref in enumerate(data.get("record", [])):
        comp_name, _, var = ref.partition(".")
        comp = components.get(comp_name)
        if comp is None:
            problems.append(f"record.{i}: unknown component {comp_name!r} in {ref!r}")
        elif comp.variables and var not in comp.variables:
            problems.append(f"record.{i}: {comp_name} has no variable {var!r}")
        elif comp.variables and comp.variables[var].type != "Real":
            problems.append(f"record.{i}: only Real variables are recorded, {ref!r} is "
                            f"{comp.variables[var].type}")
        else:
            record.append((comp_name, var))
    if problems:
        raise ScenarioError(problems)
    if "record" not in data:
        record = [(name, v.name) for name in order for v in components[name].variables.values()
                  if v.causality == "output" and v.type == "Real"]

    return Scenario(path=path, components={n: components[n] for n in order},
                    connections=connections, start=start, stop=stop, step=step,
                    n_steps=n_steps, algorithm=data.get("algorithm", "gauss-seidel"),
                    record=record, description=data.get("description", ""))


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
        problems.append(f"{where}: {comp_name} has no variable {var!r}")
        return None
    if v.causality != causality:
        problems.append(f"{where}: {ref!r} is an {v.causality}, connections go from an output "
                        f"to an input")
        return None
    return v


def _type_problem(fmi_type: str, value: object) -> Optional[str]:
    if fmi_type == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return "expected a number"
        if not math.isfinite(value):
            return "expected a finite number"
    elif fmi_type in ("Integer", "Enumeration"):
        if isinstance(value, bool) or not isinstance(value, int):
            return f"expected an integer ({fmi_type})"
    elif fmi_type == "Boolean":
        if not isinstance(value, bool):
            return "expected true or false"
    elif fmi_type == "String":
        if not isinstance(value, str):
            return "expected a string"
    return None
