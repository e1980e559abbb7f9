"""The tuning aid's search space: the controller parameters T, alpha, p, q, mu, rho0, rhoT and
the observer's T1, alpha1, one set shared by every controller channel (and one by every
observer), as Table 3 does.  Defaults below; ``--space NAME=LO:HI`` changes a range,
``--space NAME=VALUE`` fixes a parameter (rhoT is fixed to the scenario's value by default: it is
the accuracy the user asks for, not a knob to loosen).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Dict, Optional, Sequence

from master.errors import ProblemsError

CONTROLLER = ("T", "alpha", "p", "q", "mu", "rho0", "rhoT")
OBSERVER = ("T1", "alpha1")
NAMES = CONTROLLER + OBSERVER


class SpaceError(ProblemsError, ValueError):
    """Invalid --space; ``problems`` names the field and the value."""


@dataclass(frozen=True)
class Dim:
    """One parameter (``name``): fixed (lo == hi) or a range, on a log scale or with a step."""

    name: str
    lo: float
    hi: float
    log: bool = False
    step: Optional[float] = None

    @property
    def fixed(self) -> bool:
        return self.lo == self.hi

    def describe(self) -> str:
        """The dimension in words: "T = 3" or "T in [1, 5] (log)"."""
        if self.fixed:
            return f"{self.name} = {self.lo:g}"
        return f"{self.name} in [{self.lo:g}, {self.hi:g}]" + (" (log)" if self.log else "")


def _in_range(name: str, value: float) -> Optional[str]:
    if not math.isfinite(value):
        return "must be finite"
    if name.startswith("alpha"):
        return None if 0.0 < value < 1.0 else "must lie in (0, 1)"
    return None if value > 0.0 else "must be > 0"


def default_space(base: Dict[str, float], max_e0: float) -> Dict[str, Dim]:
    """The default ranges around a scenario whose first controller and observer have the values
    ``base`` (T, alpha, ..., T1, alpha1), for initial errors up to ``max_e0`` (chain units).

    Parameters: base, the scenario's parameter values; max_e0, the largest |Delta1(0)| of the
    initial-error sample (rho0 must exceed it)."""
    rho0_lo = max(0.5 * base["rho0"], base["rhoT"] * 1.5, math.ceil(11 * max_e0) / 10)
    return {
        "T": Dim("T", 1.5, 6.0, step=0.05),
        "alpha": Dim("alpha", 0.1, 0.9, step=0.01),
        "p": Dim("p", 0.1, 10.0, log=True),
        "q": Dim("q", 0.1, 10.0, log=True),
        "mu": Dim("mu", 0.1, 10.0, log=True),
        "rho0": Dim("rho0", rho0_lo, max(4 * base["rho0"], 2 * rho0_lo), step=0.1),
        "rhoT": Dim("rhoT", base["rhoT"], base["rhoT"]),
        "T1": Dim("T1", 0.3, 1.5, step=0.05),
        "alpha1": Dim("alpha1", 0.1, 0.9, step=0.01),
    }


_ITEM = re.compile(r"^\s*([A-Za-z0-9_]+)\s*=\s*([^:]+?)\s*(?::\s*(.+?)\s*)?$")


def parse_space(text: Optional[str], space: Dict[str, Dim]) -> Dict[str, Dim]:
    """Apply ``NAME=LO:HI`` / ``NAME=VALUE`` items (comma-separated) to the space.

    Parameters: text, the --space value (None: no change); space, the default space."""
    if not text:
        return dict(space)
    out, problems = dict(space), []
    for item in text.split(","):
        m = _ITEM.match(item)
        if not m:
            problems.append(f"--space: {item.strip()!r} is not NAME=LO:HI or NAME=VALUE")
            continue
        name, lo_text, hi_text = m.group(1), m.group(2), m.group(3)
        if name not in NAMES:
            problems.append(f"--space: {item.strip()!r}: unknown parameter {name!r} (known: "
                            f"{', '.join(NAMES)})")
            continue
        try:
            lo = float(lo_text)
            hi = float(hi_text) if hi_text is not None else lo
        except ValueError:
            problems.append(f"--space: {item.strip()!r}: not a number")
            continue
        bad = _in_range(name, lo) or _in_range(name, hi)
        if bad:
            problems.append(f"--space: {item.strip()!r}: {name} {bad}")
            continue
        if hi < lo:
            problems.append(f"--space: {item.strip()!r}: the range is empty (LO > HI)")
            continue
        old = space[name]
        step = old.step if old.step and (hi - lo) >= old.step else None
        out[name] = Dim(name, lo, hi, log=old.log and lo > 0, step=step)
    if "rho0" in out and "rhoT" in out and out["rho0"].lo <= out["rhoT"].hi:
        problems.append(f"--space: rho0 must exceed rhoT: rho0 from {out['rho0'].lo:g}, rhoT up "
                        f"to {out['rhoT'].hi:g}")
    if problems:
        raise SpaceError(problems)
    return out


def suggest(trial, space: Dict[str, Dim]) -> Dict[str, float]:
    """The candidate an optuna trial proposes (fixed parameters as they are).

    Parameters: trial, an optuna trial; space, the search space."""
    out = {}
    for name, d in space.items():
        if d.fixed:
            out[name] = d.lo
        elif d.log:
            out[name] = trial.suggest_float(name, d.lo, d.hi, log=True)
        elif d.step:
            hi = round(d.lo + math.floor((d.hi - d.lo) / d.step + 1e-9) * d.step, 10)
            out[name] = round(trial.suggest_float(name, d.lo, hi, step=d.step), 10)
        else:
            out[name] = trial.suggest_float(name, d.lo, d.hi)
    return out


def clip_to(space: Dict[str, Dim], values: Dict[str, float]) -> Dict[str, float]:
    """values restricted to the free dimensions and clipped into their ranges (the scenario's
    own parameters as the first candidate).  Parameters: space; values."""
    out = {}
    for name, d in space.items():
        if d.fixed:
            continue
        v = min(max(values[name], d.lo), d.hi)
        if d.step:
            v = round(d.lo + round((v - d.lo) / d.step) * d.step, 10)
            v = min(v, d.lo + math.floor((d.hi - d.lo) / d.step + 1e-9) * d.step)
        out[name] = v
    return out


def apply(data: dict, controllers: Sequence[str], observers: Sequence[str],
          values: Dict[str, float]) -> dict:
    """Set the candidate's values on every controller and observer component of the scenario
    dict (in place; returned).  Parameters: data; controllers, observers: component names;
    values: the candidate."""
    for name in controllers:
        p = data["components"][name].setdefault("parameters", {})
        for k in CONTROLLER:
            if k in values:
                p[k] = float(values[k])
    for name in observers:
        p = data["components"][name].setdefault("parameters", {})
        for k in OBSERVER:
            if k in values:
                p[k] = float(values[k])
    return data
