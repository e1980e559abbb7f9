"""Whether a run is the closed loop the domain study measured: the rule behind "outside the
measured domain: not assessed" (:func:`gptc_studies.guarantee.domain.assess`).

The study (``gptc global --domain``, :mod:`gptc_studies.domain.grid`) perturbed
one loop per plant: Sec. 4.1 (a) (``scenarios/sec41_case_a.json``, chain) or Sec. 4.2
(``scenarios/sec42_aircraft.json``, aircraft), at the step h and width eps of each entry, with
the perturbation of :meth:`gptc_studies.domain.grid.Kind.parameters`.  :func:`study_scenario` builds
that loop (with the run's perturbation size and time put in, so that only what the study did
not vary can differ); :func:`differences` compares it with the run.  The rule:

- **equal** (numbers to a relative :data:`SAME` = 1e-9, integers and names exactly): the
  components, matched by FMU file in the Gauss-Seidel order (how many of each, which FMU: a C
  plant is another plant); every parameter of every component with the FMUs' defaults filled
  in: the controllers' (chain order n, alpha, T, p, q, mu, eps, rho0, rhoT, b, unit_scale, the
  reference x1d), the observers' (alpha1, T1, p1, q1, mu1, beta), the plant's (b, RK4
  sub-steps, the disturbance d(t), the servo limits delta_max / delta_rate_max, the
  perturbation's sign, width and the other kicks); the algorithm, the order, the connections,
  the start time.  A difference here changes the loop whose boundary was measured, by an amount
  nothing in the study bounds, so any one makes the domain claim "not assessed";
- **ignored**: the initial state (parameters named ``*_0`` and ``e_hat0``) -- the study
  perturbs the loop after its first convergence (t0 >= T), when the state has forgotten x(0) to
  within the tolerance, which the run's own outcome checks; the stop time and the recorded
  variables (no part of the loop);
- **within a tolerance, named with its distance**: the perturbation time t0 (any t0 >= T;
  :func:`gptc_studies.guarantee.domain.assess`).  h and eps are not interpolated: they must equal an
  entry's (:func:`gptc_studies.guarantee.domain.check`).
"""

from __future__ import annotations

import math
from collections import defaultdict
from typing import Dict, List, Tuple

from master import scenario
from master.scenario import Scenario

from gptc_studies import units
from gptc_studies.domain import grid

SAME = 1e-9  # relative: two numbers are the same condition
#: components listed first in the differences (the laws), then the rest in Gauss-Seidel order
_FIRST = ("GPTController.fmu", "PTObserver.fmu")


def initial_state(name: str) -> bool:
    """True for a parameter that is an initial state (ignored by the rule): ``*_0``, ``e_hat0``.

    Parameters: name, the parameter's name."""
    return name.endswith("_0") or name == "e_hat0"


def study_scenario(plant_kind: str, h: float, eps: float, kind: str, size: float,
                   t0: float) -> Scenario:
    """The loop the study ran for an entry: :func:`gptc_studies.domain.grid.scenario_data` of the
    plant at (h, eps) with the perturbation ``kind`` of ``size`` at ``t0`` (the run's, so that
    they cannot differ).  Raises KeyError for a kind the study does not have.

    Parameters: plant_kind, "chain" or "aircraft"; h, eps, the entry's step (s) and width;
    kind, size, t0: the perturbation (study name, plant unit, s)."""
    data = grid.scenario_data(plant_kind, h, eps)
    data["components"]["plant"]["parameters"].update(grid.kind(plant_kind, kind).parameters(
        size, t0))
    return scenario.from_dict(data, base=grid.SCENARIOS)


def study_file(plant_kind: str) -> str:
    """The scenario file the study's loop of the plant ``plant_kind`` ("chain" or "aircraft")
    starts from (scenarios/...)."""
    return f"scenarios/{grid.PLANTS[plant_kind].scenario}"


def same(a, b) -> bool:
    """True when two condition values are the same by the rule: numbers to a relative
    :data:`SAME`, anything else (names, None) as text.  Parameters: a, b, the two values."""
    try:
        x, y = float(a), float(b)
    except (TypeError, ValueError):
        return str(a) == str(b)
    if math.isnan(x) or math.isnan(y):
        return math.isnan(x) and math.isnan(y)
    return x == y or abs(x - y) <= SAME * max(abs(x), abs(y))


def _show(v) -> str:
    try:
        x = float(v)
    except (TypeError, ValueError):
        return str(v)
    return f"{x:g}"


def _pairs(run: Scenario, study: Scenario) -> Tuple[Dict[str, str], List[str]]:
    """(run component -> study component, problems): paired by FMU file, in order."""
    by_fmu: Dict[str, List[str]] = defaultdict(list)
    for name, comp in study.components.items():
        by_fmu[comp.fmu.name].append(name)
    mine: Dict[str, List[str]] = defaultdict(list)
    for name, comp in run.components.items():
        mine[comp.fmu.name].append(name)
    pairs, problems = {}, []
    for fmu in list(by_fmu) + [f for f in mine if f not in by_fmu]:
        a, b = mine.get(fmu, []), by_fmu.get(fmu, [])
        if len(a) != len(b):
            problems.append(f"{len(a)} vs {len(b)} {fmu} component(s)")
        pairs.update(zip(a, b))
    return pairs, problems


def _unit(sc: Scenario, comp: str, var: str) -> str:
    unit = units.unit_of(sc, comp, var)
    return f" {unit}" if unit else ""


def _parameters(run: Scenario, study: Scenario, pairs: Dict[str, str]) -> List[str]:
    out = []
    order = sorted(pairs, key=lambda n: (_FIRST.index(run.components[n].fmu.name)
                                         if run.components[n].fmu.name in _FIRST
                                         else len(_FIRST)))
    for name in order:
        mine, theirs = run.components[name], study.components[pairs[name]]
        for var, v in theirs.variables.items():
            if v.causality != "parameter" or initial_state(var) or var not in mine.variables:
                continue
            a, b = mine.start(var), theirs.start(var)
            if not same(a, b):
                ua, ub = _unit(run, name, var), _unit(study, pairs[name], var)
                out.append(f"{name}.{var} = {_show(a)} vs {_show(b)}{ua}" if ua == ub else
                           f"{name}.{var} = {_show(a)}{ua} vs {_show(b)}{ub}")
    return out


def _structure(run: Scenario, study: Scenario, pairs: Dict[str, str]) -> List[str]:
    out = []
    if run.algorithm != study.algorithm:
        out.append(f"algorithm {run.algorithm} vs {study.algorithm}")
    back = {v: k for k, v in pairs.items()}
    order = [back.get(n, n) for n in study.components]
    mine_order = [n for n in run.components if n in pairs]
    if run.algorithm == study.algorithm == "gauss-seidel" and mine_order != order:
        out.append(f"order {', '.join(mine_order)} vs {', '.join(order)}")
    theirs = {(back.get(a, a), av, back.get(b, b), bv) for a, av, b, bv in study.connections}
    mine = set(run.connections)
    out += [f"no connection {a}.{av} -> {b}.{bv} (the study's)"
            for a, av, b, bv in sorted(theirs - mine)]
    out += [f"connection {a}.{av} -> {b}.{bv} (not in the study)"
            for a, av, b, bv in sorted(mine - theirs)]
    if not same(run.start, study.start):
        out.append(f"start = {run.start:g} vs {study.start:g} s")
    return out


def differences(run: Scenario, study: Scenario) -> List[str]:
    """What makes the run another loop than the study's (the rule of the module docstring):
    one line per difference, "<component>.<parameter> = <run's> vs <study's> <unit>", the laws'
    parameters first, then the plant's and the other components', then the structure; [] when
    the run is the study's loop.

    Parameters: run, the run's scenario; study, :func:`study_scenario`."""
    pairs, problems = _pairs(run, study)
    return problems + _parameters(run, study, pairs) + _structure(run, study, pairs)
