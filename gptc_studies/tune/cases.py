"""The runs behind one candidate: the initial-error sample and the stated parameter mismatch.

Initial errors.  Each controller channel has a range [lo, hi] of Delta1(0) in chain units
(``--initial-errors ctl_alpha=-2:2,ctl_bank=-4:4``; default: +-|Delta1(0)| of the scenario, so a
channel starting on its command has range [0, 0]).  A run gets its initial error by moving the
channel's constant command x1d (x1d = x1(0) - Delta1(0) / unit_scale): the plant keeps its
initial state, so a trimmed start stays trimmed.  The sample is the worst case over
``diagonal`` (default: every channel at hi, then every channel at lo: 2 runs) or ``corners``
(every corner of the box: 2^k runs for k channels with a non-empty range).

Mismatch.  The scenario states it: its true plant's parameters against the nominal values the
other blocks use (Sec. 4.2: +20 % inertia, +30 % aerodynamic moments, -30 % control
effectiveness).  ``--mismatch 1`` (default) runs that plant; ``--mismatch 0,1,1.5`` also runs
nominal + s (true - nominal) for each s (0 = the nominal vehicle), for every plant parameter
that a block of the scenario also has with another value (the initial deflections stay as the
scenario sets them).
"""

from __future__ import annotations

import copy
import itertools
import math
import re
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

from master.errors import ProblemsError
from gptc_studies.guarantee.channels import Channel


class CasesError(ProblemsError, ValueError):
    """Invalid --initial-errors / --mismatch / --sample; ``problems`` name field and value."""


@dataclass(frozen=True)
class Case:
    """One run of a candidate: the initial errors (per channel) and the mismatch scale."""

    errors: Tuple[Tuple[str, float], ...]
    mismatch: float

    def label(self) -> str:
        """The case in words (the initial errors, the mismatch scale), for the report."""
        errs = ", ".join(f"{c} {e:+.3g}" for c, e in self.errors)
        return f"Delta1(0): {errs or 'as the scenario'}; mismatch x{self.mismatch:g}"


def initial_error(ch: Channel, data: dict) -> float:
    """Delta1(0) of a channel in the scenario (chain units), from the plant's initial-state
    parameter and the command.  Parameters: ch, the channel; data, the scenario dict."""
    comp, var = ch.states[0]
    x0 = _param(data, comp, f"{var}_0")
    ref = ch.reference[0]
    if isinstance(ref, tuple):
        raise CasesError([f"--initial-errors: {ch.name}.x1d is connected ({ref[0]}.{ref[1]}): "
                          "the initial error cannot be set through a constant command"])
    return ch.params["unit_scale"] * (x0 - float(ref))


def _param(data: dict, comp: str, name: str) -> float:
    p = data["components"][comp].get("parameters", {})
    if name not in p:
        raise CasesError([f"--initial-errors: the plant {comp!r} sets no {name!r}: the initial "
                          "state is needed to set the initial error"])
    return float(p[name])


_RANGE = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*=\s*([^:]+?)\s*:\s*(.+?)\s*$")


def parse_ranges(text: Optional[str], chans: Sequence[Channel], data: dict
                 ) -> Dict[str, Tuple[float, float]]:
    """Per channel (lo, hi) of Delta1(0) (chain units); default +-|Delta1(0)| of the scenario.

    Parameters: text, the --initial-errors value; chans, the controller channels; data, the
    scenario dict."""
    ranges = {}
    for ch in chans:
        e0 = abs(initial_error(ch, data))
        ranges[ch.name] = (-e0, e0)
    if not text:
        return ranges
    problems = []
    for item in text.split(","):
        m = _RANGE.match(item)
        if not m:
            problems.append(f"--initial-errors: {item.strip()!r} is not CHANNEL=LO:HI")
            continue
        name = m.group(1)
        if name not in ranges:
            problems.append(f"--initial-errors: {item.strip()!r}: unknown channel {name!r} "
                            f"(controllers: {', '.join(ranges)})")
            continue
        try:
            lo, hi = float(m.group(2)), float(m.group(3))
        except ValueError:
            problems.append(f"--initial-errors: {item.strip()!r}: not a number")
            continue
        if not (math.isfinite(lo) and math.isfinite(hi)) or hi < lo:
            problems.append(f"--initial-errors: {item.strip()!r}: need finite LO <= HI")
            continue
        ranges[name] = (lo, hi)
    if problems:
        raise CasesError(problems)
    return ranges


def parse_mismatch(text: Optional[str]) -> List[float]:
    """Mismatch scales from ``--mismatch S1,S2,...`` (default [1.0]); each finite, in [0, 3].

    Parameters: text, the option's value."""
    if not text:
        return [1.0]
    out, problems = [], []
    for item in text.split(","):
        try:
            s = float(item)
        except ValueError:
            problems.append(f"--mismatch: {item.strip()!r} is not a number")
            continue
        if not (math.isfinite(s) and 0.0 <= s <= 3.0):
            problems.append(f"--mismatch: {item.strip()!r}: a scale must lie in [0, 3]")
            continue
        out.append(s)
    if problems:
        raise CasesError(problems)
    return sorted(set(out))


def sample(ranges: Dict[str, Tuple[float, float]], mismatch: Sequence[float],
           how: str = "diagonal") -> List[Case]:
    """The runs of every candidate.  Parameters: ranges, per channel (lo, hi); mismatch, the
    scales; how, "diagonal" or "corners"."""
    if how not in ("diagonal", "corners"):
        raise CasesError([f"--sample: expected 'diagonal' or 'corners', got {how!r}"])
    free = [c for c, (lo, hi) in ranges.items() if hi > lo]
    if not free:
        points = [tuple((c, lo) for c, (lo, _) in ranges.items())]
    elif how == "diagonal":
        points = [tuple((c, ranges[c][1] if c in free else ranges[c][0]) for c in ranges),
                  tuple((c, ranges[c][0]) for c in ranges)]
    else:
        points = []
        for corner in itertools.product((1, 0), repeat=len(free)):
            pick = dict(zip(free, corner))
            points.append(tuple((c, ranges[c][pick[c]] if c in pick else ranges[c][0])
                                for c in ranges))
    return [Case(p, s) for s in mismatch for p in points]


def nominal_of(data: dict, plant: str) -> Dict[str, Tuple[float, float]]:
    """Plant parameter -> (nominal, true): the parameters another block sets differently.

    Parameters: data, the scenario dict; plant, the plant component."""
    comps = data["components"]
    true = comps[plant].get("parameters", {})
    out = {}
    for name, value in true.items():
        if isinstance(value, bool) or not isinstance(value, float):
            continue
        for other, comp in comps.items():
            if other == plant:
                continue
            nominal = comp.get("parameters", {}).get(name)
            if isinstance(nominal, float) and nominal != value:
                out[name] = (nominal, value)
                break
    return out


def nominal_defaults(data: dict, plant: str, sc) -> Dict[str, Tuple[float, float]]:
    """As :func:`nominal_of`, also against the FMU start values of the blocks that do not set
    the parameter (the linearisation's nominal vehicle is its defaults).

    Parameters: data, the scenario dict; plant, the plant component; sc, the Scenario."""
    out = nominal_of(data, plant)
    true = data["components"][plant].get("parameters", {})
    for name, value in true.items():
        if name in out or isinstance(value, bool) or not isinstance(value, float):
            continue
        for other, comp in sc.components.items():
            if other == plant or name not in comp.variables:
                continue
            if comp.variables[name].causality != "parameter":
                continue
            nominal = float(comp.start(name))
            if nominal != value:
                out[name] = (nominal, value)
                break
    return out


def case_data(data: dict, chans: Sequence[Channel], case: Case,
              nominal: Dict[str, Tuple[float, float]], plant: str) -> dict:
    """The scenario dict of one run (a copy).  Parameters: data, the candidate's scenario;
    chans, its controller channels; case; nominal, from :func:`nominal_defaults`; plant."""
    out = copy.deepcopy(data)
    errors = dict(case.errors)
    for ch in chans:
        if ch.name not in errors:
            continue
        comp, var = ch.states[0]
        x0 = _param(out, comp, f"{var}_0")
        out["components"][ch.name].setdefault("parameters", {})["x1d"] = \
            x0 - errors[ch.name] / ch.params["unit_scale"]
    if case.mismatch != 1.0:
        p = out["components"][plant]["parameters"]
        for name, (nom, true) in nominal.items():
            p[name] = nom + case.mismatch * (true - nom)
    return out


def horizon(T: float, h: float, start: float = 0.0, after: float = 0.5) -> float:
    """stop = start + a whole number of steps >= T + after (s).  Parameters: T; h; start;
    after, how long the run goes on past T (settling 'for good' is checked there)."""
    return start + math.ceil((T + after) / h - 1e-9) * h
