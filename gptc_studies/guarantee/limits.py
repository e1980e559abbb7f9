"""Actuator limits: from the scenario (the plant's ``delta_max`` and ``delta_rate_max``
parameters, when > 0) and from ``--limits NAME=VALUE[,NAME=VALUE...]``, which overrides them.

Names (which exist depends on the plant, see :mod:`gptc_studies.guarantee.channels`):

- ``delta`` (every servo) or a servo's name (``dx``, ``dy``, ``dz``): deflection limit; the
  commanded deflection must stay within it, so that the plant's saturation never acts.  Unit
  ``deg`` (default) or ``rad``.
- ``delta_rate`` or ``<servo>_rate`` (``dz_rate``): deflection rate limit, ``deg/s`` (default)
  or ``rad/s``; the servo rate is the recorded deflection's increment over a step / h.
- ``rate`` (every body rate) or a body rate's name (``wx``): peak body rate, ``deg/s`` or
  ``rad/s``.
- ``u`` (every controller) or ``u:<controller>`` (``u:ctl_bank``): peak |u| of the control
  (eq. 34) in chain units, no unit.

Values must be finite and > 0; a deflection limit at most 90 deg, a rate at most 1e5 deg/s.
Internally angles are in radians.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence

from master.errors import ProblemsError

from .channels import Actuators, Channel

DEG = math.pi / 180.0
MAX_DEFLECTION = 90.0 * DEG
MAX_RATE = 1e5 * DEG


class LimitsError(ProblemsError, ValueError):
    """Invalid limits; ``problems`` has one line per problem naming the field and the value."""


@dataclass(frozen=True)
class Limit:
    """One limit: its ``name`` (as in ``--limits``: delta, dz_rate, u:ctl_bank, ...); ``kind``
    deflection / deflection_rate / body_rate / control; ``variables`` the recorded columns it
    bounds (component.variable); ``value`` in rad, rad/s or chain units; ``source`` "scenario"
    or "--limits"."""

    name: str
    kind: str
    variables: tuple
    value: float
    source: str

    def display(self, value: Optional[float] = None) -> str:
        """The value (or another one of the same kind) with the unit people read (deg)."""
        v = self.value if value is None else value
        if self.kind == "deflection":
            return f"{v / DEG:.4g} deg"
        if self.kind in ("deflection_rate", "body_rate"):
            return f"{v / DEG:.4g} deg/s"
        return f"{v:.4g}"


_UNITS = {"deflection": {"": DEG, "deg": DEG, "rad": 1.0},
          "deflection_rate": {"": DEG, "deg/s": DEG, "rad/s": 1.0},
          "body_rate": {"": DEG, "deg/s": DEG, "rad/s": 1.0},
          "control": {"": 1.0}}
_RANGE = {"deflection": MAX_DEFLECTION, "deflection_rate": MAX_RATE, "body_rate": MAX_RATE,
          "control": math.inf}
_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?inf|nan)\s*(.*?)\s*$",
                     re.IGNORECASE)


def known_names(act: Actuators, chans: Sequence[Channel]) -> Dict[str, tuple]:
    """name -> (kind, recorded columns) for this scenario.  Parameters: act, the actuators;
    chans, the controller channels."""
    p = act.plant
    names: Dict[str, tuple] = {}
    if act.servos:
        names["delta"] = ("deflection", tuple(f"{p}.{s}_c" for s in act.servos))
        names["delta_rate"] = ("deflection_rate", tuple(f"{p}.{s}" for s in act.servos))
        for s in act.servos:
            names[s] = ("deflection", (f"{p}.{s}_c",))
            names[f"{s}_rate"] = ("deflection_rate", (f"{p}.{s}",))
    if act.rates:
        names["rate"] = ("body_rate", tuple(f"{p}.{w}" for w in act.rates))
        for w in act.rates:
            names[w] = ("body_rate", (f"{p}.{w}",))
    if chans:
        names["u"] = ("control", tuple(f"{c.name}.u" for c in chans))
        for c in chans:
            names[f"u:{c.name}"] = ("control", (f"{c.name}.u",))
    return names


def parse_limits(text: Optional[str], act: Actuators, chans: Sequence[Channel],
                 field: str = "--limits") -> List[Limit]:
    """Parse ``NAME=VALUE[UNIT],...``; raises LimitsError naming the field and the value.

    Parameters: text, the option's value (None or "" for none); act, chans, the scenario's
    actuators and controller channels (they decide which names exist); field, the name used
    in messages."""
    if not text or not text.strip():
        return []
    names = known_names(act, chans)
    problems, out, seen = [], [], set()
    for item in text.split(","):
        item = item.strip()
        if not item:
            problems.append(f"{field}: empty item in {text!r}")
            continue
        name, eq, value = item.partition("=")
        name = name.strip()
        if not eq:
            problems.append(f"{field}: {item!r} is not NAME=VALUE")
            continue
        if name not in names:
            problems.append(f"{field}: {item!r}: unknown channel {name!r} (known for this "
                            f"scenario: {', '.join(names) or 'none'})")
            continue
        if name in seen:
            problems.append(f"{field}: {item!r}: {name!r} given twice")
            continue
        seen.add(name)
        kind, columns = names[name]
        m = _NUMBER.match(value)
        if not m:
            problems.append(f"{field}: {item!r}: the value {value.strip()!r} is not a number "
                            f"(with an optional unit: {_unit_help(kind)})")
            continue
        number, unit = float(m.group(1)), m.group(2)
        if unit not in _UNITS[kind]:
            problems.append(f"{field}: {item!r}: unit {unit!r} not allowed for a {kind} limit "
                            f"({_unit_help(kind)})")
            continue
        si = number * _UNITS[kind][unit]
        if not (math.isfinite(si) and 0.0 < si <= _RANGE[kind]):
            upper = {"deflection": "90 deg", "deflection_rate": "1e5 deg/s",
                     "body_rate": "1e5 deg/s", "control": "inf (exclusive)"}[kind]
            problems.append(f"{field}: {item!r}: limit out of range: a {kind} limit must lie "
                            f"in (0, {upper}], got {number:g}{(' ' + unit) if unit else ''}")
            continue
        out.append(Limit(name, kind, columns, si, field))
    if problems:
        raise LimitsError(problems)
    return out


def _unit_help(kind: str) -> str:
    units = [u for u in _UNITS[kind] if u]
    return "no unit" if not units else " or ".join(units) + (
        " (default deg)" if kind == "deflection" else " (default deg/s)")


def scenario_limits(data: dict, act: Actuators) -> List[Limit]:
    """The limits a scenario sets: the plant's delta_max / delta_rate_max parameters, if > 0.

    Parameters: data, the scenario dictionary; act, its actuators."""
    if not act.plant or not act.servos:
        return []
    params = data["components"][act.plant].get("parameters", {})
    out = []
    p = act.plant
    dmax = float(params.get("delta_max", 0.0) or 0.0)
    if dmax > 0.0:
        out.append(Limit("delta", "deflection", tuple(f"{p}.{s}_c" for s in act.servos), dmax,
                         "scenario"))
    rmax = float(params.get("delta_rate_max", 0.0) or 0.0)
    if rmax > 0.0:
        out.append(Limit("delta_rate", "deflection_rate", tuple(f"{p}.{s}" for s in act.servos),
                         rmax, "scenario"))
    return out


#: the plant parameter that enforces a limit of every servo (the inverse of scenario_limits)
PLANT_PARAMETER = {"delta": "delta_max", "delta_rate": "delta_rate_max"}


def enforce_in_plant(data: dict, plant: Optional[str], limits: Sequence[Limit]) -> dict:
    """``data`` (a scenario dictionary, changed in place and returned) with the plant
    enforcing the limits it can: delta_max for a deflection limit, delta_rate_max for a rate
    limit.  plant: the plant's component name (None: nothing to do); limits: the limits."""
    if plant:
        p = data["components"][plant].setdefault("parameters", {})
        for lim in limits:
            if lim.name in PLANT_PARAMETER:
                p[PLANT_PARAMETER[lim.name]] = lim.value
    return data


def merge(scenario_side: List[Limit], given: List[Limit]) -> List[Limit]:
    """The scenario's limits overridden, name by name, by the given ones.

    Parameters: scenario_side, from :func:`scenario_limits`; given, from :func:`parse_limits`."""
    names = {lim.name for lim in given}
    return [lim for lim in scenario_side if lim.name not in names] + list(given)
