"""Sweep files (``gptc sweep SWEEP.json``, see docs/sweep.md): a base scenario plus
grids or distributions over its parameters, validated (one line per problem naming the field)
and expanded into the parameter values of every case."""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional

from master import scenario as scenario_mod
from master.errors import ProblemsError

METRIC_VARS = ("delta1", "rho", "u", "u_cmd")       # controller outputs the metrics read
CHANNEL_PARAMS = ("T", "rhoT")                      # controller parameters the metrics need
SETTLING_CHOICES = ("t_below_1e6", "t_below_1e3", "t_in_rhoT")
DISTRIBUTIONS = ("grid", "uniform", "normal", "choice")
RANDOM = ("uniform", "normal", "choice")
TOP_KEYS = ("description", "scenario", "experiment", "parameters", "samples", "seed", "settling")
MAX_CASES = 100_000


class SweepError(ProblemsError):
    """The sweep file, the table or the options are invalid; ``problems``: one line per
    problem."""


@dataclass
class Sweep:
    """A validated sweep (docs/sweep.md): its file ``path`` (None when built from a dict alone),
    the base scenario's file ``scenario_path``, the ``samples`` random draws per grid point
    from ``seed``, the ``settling`` metric the summary and the plot use (a TrackingMetrics
    field) and the ``description``; ``digest`` and ``scenario_digest``: what the sweep's table
    records it belongs to (:func:`digest`: of the sweep file's content but its description, and
    of the base scenario file's content; the FMUs' contents are not in them, so that a rebuilt
    FMU can run the failed cases again)."""

    path: Optional[Path]
    scenario_path: Path
    base: dict                      # base scenario, FMU paths absolute, experiment merged
    parameters: Dict[str, object]   # "component.parameter" -> spec (dict) or fixed value
    channels: List[str]             # controller components the metrics are taken of
    samples: int = 1
    seed: int = 0
    settling: str = "t_below_1e6"
    description: str = ""
    digest: str = ""
    scenario_digest: str = ""
    _cases: Optional[List[Dict[str, object]]] = field(default=None, repr=False)

    @property
    def keys(self) -> List[str]:
        return list(self.parameters)

    def cases(self) -> List[Dict[str, object]]:
        """Parameter values of every case: the cartesian product of the grids (the last key
        varies fastest), each grid point with the same `samples` random draws (numpy
        default_rng(seed), drawn sample by sample in the order of the keys)."""
        if self._cases is None:
            self._cases = _expand(self)
        return self._cases

    def scenario_dict(self, values: Dict[str, object], minimal_record: bool = True) -> dict:
        """The scenario of one case: the base with the case's values set and the variables the
        metrics need recorded (only those with minimal_record)."""
        data = copy.deepcopy(self.base)
        for key, value in values.items():
            comp, _, var = key.partition(".")
            data["components"][comp].setdefault("parameters", {})[var] = value
        needed = [f"{ch}.{v}" for ch in self.channels for v in METRIC_VARS]
        if minimal_record:
            data["record"] = needed
        else:
            record = list(data.get("record", []))
            data["record"] = record + [r for r in needed if r not in record]
        return data


def _expand(sw: Sweep) -> List[Dict[str, object]]:
    import numpy as np

    grids = [(k, s["grid"]) for k, s in sw.parameters.items()
             if isinstance(s, dict) and "grid" in s]
    fixed = {k: s for k, s in sw.parameters.items() if not isinstance(s, dict)}
    random = [(k, s) for k, s in sw.parameters.items()
              if isinstance(s, dict) and any(d in s for d in RANDOM)]
    rng = np.random.default_rng(sw.seed)
    draws = []
    for _ in range(sw.samples if random else 1):
        draw = {}
        for key, spec in random:
            if "uniform" in spec:
                draw[key] = float(rng.uniform(*spec["uniform"]))
            elif "normal" in spec:
                draw[key] = float(rng.normal(*spec["normal"]))
            else:
                draw[key] = spec["choice"][int(rng.integers(len(spec["choice"])))]
        draws.append(draw)
    cases = []
    for point in itertools.product(*[values for _, values in grids]):
        grid_values = dict(zip([k for k, _ in grids], point))
        for draw in draws:
            merged = {**fixed, **grid_values, **draw}
            cases.append({k: merged[k] for k in sw.parameters})  # columns in file order
    return cases


def digest(value) -> str:
    """The SHA-256 (hex) of a JSON value in canonical form (sorted keys, no spaces)."""
    text = json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate the sweep file at ``path``; raises SweepError (one line per problem)."""
    path = Path(path)
    try:
        data = scenario_mod.read_json(path, "sweep")
    except scenario_mod.ScenarioError as exc:
        raise SweepError(exc.problems) from None
    return sweep_from_dict(data, base=path.parent, path=path)


def _is_number(x) -> bool:
    """A finite int or float (not a bool; an int beyond the range of doubles is not)."""
    if not isinstance(x, (int, float)) or isinstance(x, bool):
        return False
    try:
        return math.isfinite(x)
    except OverflowError:
        return False


def sweep_from_dict(data: object, base: Path = Path("."), path: Optional[Path] = None) -> Sweep:
    """Validate a sweep (``data``: the JSON value of a sweep file) and resolve it; ``base``: the
    folder its scenario file is relative to; ``path``: the sweep file, if any.  Raises
    SweepError (one line per problem)."""
    if not isinstance(data, dict):
        raise SweepError([f"sweep: expected a JSON object, got {type(data).__name__}"])
    sweep_digest = digest({k: v for k, v in data.items() if k != "description"})
    problems: List[str] = []
    extra = [k for k in data if k not in TOP_KEYS]
    if extra:
        problems.append(f"sweep: unknown key(s) {', '.join(map(repr, extra))} (allowed: "
                        f"{', '.join(TOP_KEYS)})")
    description = data.get("description", "")
    if not isinstance(description, str):
        problems.append(f"description: expected a string, got {description!r}")

    # the base scenario
    sc = None
    ref = data.get("scenario")
    if ref is None:
        problems.append("scenario: missing (the base scenario file, relative to the sweep file)")
    elif not isinstance(ref, str):
        problems.append(f"scenario: expected a file name, got {ref!r}")
    else:
        scenario_path = (base / ref).resolve()
        try:
            sc = scenario_mod.load(scenario_path)
        except scenario_mod.ScenarioError as exc:
            problems += [f"scenario: {ref}: {p}" for p in exc.problems]
    experiment = data.get("experiment", {})
    if not isinstance(experiment, dict):
        problems.append(f"experiment: expected an object like {{\"stop\": 4.0}}, got "
                        f"{experiment!r}")
        experiment = {}
    for k, v in experiment.items():
        if k not in ("start", "stop", "step"):
            problems.append(f"experiment.{k}: unknown key (allowed: start, stop, step)")
        elif not _is_number(v):
            problems.append(f"experiment.{k}: expected a finite number, got {v!r}")

    # the parameters
    params = data.get("parameters")
    n_random = 0
    grid_sizes: List[int] = []
    if params is None:
        problems.append("parameters: missing (\"component.parameter\": {\"grid\": [...]} ...)")
        params = {}
    elif not isinstance(params, dict) or not params:
        problems.append(f"parameters: expected a non-empty object of \"component.parameter\": "
                        f"spec, got {params!r}")
        params = {}
    for key, spec in params.items():
        where = f"parameters.{key}"
        var = None
        comp_name, dot, var_name = key.partition(".")
        if not dot or not comp_name or not var_name:
            problems.append(f"{where}: expected \"component.parameter\"")
        elif sc is not None:
            comp = sc.components.get(comp_name)
            if comp is None:
                problems.append(f"{where}: the scenario has no component {comp_name!r} "
                                f"(components: {', '.join(sc.components)})")
            else:
                var = comp.variables.get(var_name)
                if var is None:
                    problems.append(f"{where}: {comp_name} ({comp.fmu.name}) has no variable "
                                    f"{var_name!r}")
                elif var.causality not in ("parameter", "input") or var.variability == "constant":
                    problems.append(f"{where}: {var_name!r} has causality {var.causality!r} "
                                    f"(variability {var.variability!r}), only parameters and "
                                    f"inputs take start values")
                    var = None

        def check(values, label, var=var, where=where, var_name=var_name):
            for i, value in enumerate(values if var is not None else []):
                problem = scenario_mod.start_value_problem(var, value)
                if problem:
                    problems.append(f"{where}{label}: {problem} for {var_name!r} "
                                    f"({var.type}), got {value!r}"
                                    + (f" (item {i})" if label else ""))
                    return

        if not isinstance(spec, dict):
            check([spec], "")
            continue
        kinds = [k for k in spec if k in DISTRIBUTIONS]
        unknown = [k for k in spec if k not in DISTRIBUTIONS]
        if unknown or len(kinds) != 1:
            n_random += any(k in spec for k in RANDOM)  # no cascade into "samples"
            problems.append(f"{where}: expected exactly one of {', '.join(DISTRIBUTIONS)} "
                            f"(or a plain value), got {sorted(spec)!r}")
            continue
        kind = kinds[0]
        value = spec[kind]
        if kind in ("grid", "choice"):
            if not isinstance(value, list) or not value:
                problems.append(f"{where}.{kind}: expected a non-empty list of values, got "
                                f"{value!r}")
                continue
            check(value, f".{kind}")
            if kind == "grid":
                grid_sizes.append(len(value))
            else:
                n_random += 1
        else:
            n_random += 1
            ok = isinstance(value, list) and len(value) == 2 and all(map(_is_number, value))
            if kind == "uniform" and not (ok and value[0] < value[1]):
                problems.append(f"{where}.uniform: expected [low, high] with low < high, got "
                                f"{value!r}")
            elif kind == "uniform" and not math.isfinite(float(value[1]) - float(value[0])):
                problems.append(f"{where}.uniform: high - low overflows the range of doubles, "
                                f"got {value!r}")
            elif kind == "normal" and not (ok and value[1] > 0):
                problems.append(f"{where}.normal: expected [mean, sd] with sd > 0, got "
                                f"{value!r}")
            elif kind == "normal" and not math.isfinite(abs(float(value[0])) +
                                                        40 * float(value[1])):
                problems.append(f"{where}.normal: draws would overflow the range of doubles "
                                f"(|mean| + 40 sd), got {value!r}")
            elif var is not None and var.type != "Real":
                problems.append(f"{where}.{kind}: draws real numbers, {var_name!r} is "
                                f"{var.type} (use a grid or a choice)")

    samples = data.get("samples")
    if n_random and samples is None:
        problems.append("samples: missing: the number of random draws (parameters use "
                        "uniform, normal or choice)")
    elif samples is not None:
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            problems.append(f"samples: expected a positive integer, got {samples!r}")
        elif not n_random:
            problems.append(f"samples: given ({samples}) but no parameter is random (uniform, "
                            f"normal or choice); grids give the cases by themselves")
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        problems.append(f"seed: expected a non-negative integer, got {seed!r}")
    settling = data.get("settling", "t_below_1e6")
    if settling not in SETTLING_CHOICES:
        problems.append(f"settling: expected one of {', '.join(SETTLING_CHOICES)}, got "
                        f"{settling!r}")
    n_cases = math.prod(grid_sizes) * (samples if n_random and isinstance(samples, int) else 1)
    if n_cases > MAX_CASES:
        problems.append(f"parameters: {n_cases} cases, more than {MAX_CASES}")

    channels: List[str] = []
    if sc is not None:
        channels = [name for name, c in sc.components.items()
                    if all(c.variables.get(v) is not None and c.variables[v].causality == "output"
                           for v in METRIC_VARS)
                    and all(p in c.variables for p in CHANNEL_PARAMS)]
        if not channels:
            problems.append(f"scenario: {ref}: no controller component (outputs "
                            f"{', '.join(METRIC_VARS)}, parameters T, rhoT) to take metrics of")
    if problems:
        raise SweepError(problems)

    raw = scenario_mod.read_json(Path(sc.path))
    scenario_digest = digest(raw)
    for name, comp in raw["components"].items():
        comp["fmu"] = str(sc.components[name].fmu)  # absolute: workers may run elsewhere
    raw.setdefault("experiment", {}).update(experiment)
    sweep = Sweep(path=path, scenario_path=Path(sc.path), base=raw, parameters=dict(params),
                  channels=channels, samples=samples if n_random else 1, seed=seed,
                  settling=settling, description=description,
                  digest=sweep_digest,
                  scenario_digest=scenario_digest)
    # the first case must make a valid scenario (experiment overrides, types)
    try:
        scenario_mod.from_dict(sweep.scenario_dict(sweep.cases()[0]),
                               base=sweep.scenario_path.parent, path=sweep.scenario_path)
    except scenario_mod.ScenarioError as exc:
        raise SweepError([f"case 0 (scenario {ref} with the sweep's values): {p}"
                          for p in exc.problems]) from None
    return sweep

