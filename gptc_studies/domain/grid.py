"""The grid of the domain study: plants, kinds of late perturbation and their sizes, steps h,
regularisation widths eps, kick timings, and the scenario of one (plant, h, eps).

Each perturbation acts once, at t0 = :data:`T0` = 5 s (> T = 3 s, the scenarios' choice: the
error has settled, rho = rhoT), on the Sec. 4.1 chain (case a, Table 1) or the Sec. 4.2
aircraft (scenarios/sec42_aircraft.json, Table 3):

- state kicks x <- x + kick (the plant FMUs' ``kick_*``), with two timings: ``"step"``, the
  FMU's (at the start of the plant step from t0, just after the sample at t0: the controller
  acts one step on the unkicked sample), and ``"sample"`` (just before the sample at t0, which
  sees the kick; see :mod:`gptc_studies.monolithic`);
- an unmatched pulse d_u in x1' = x2 + d_u (chain ``du_eq = 1``), 0.1 s long, which the
  observer (it sees x3 only) cannot cancel;
- a matched pulse in x3' (chain ``d_pulse_*``), 0.1 s long, which the observer estimates (and
  an ideal one cancels);
- aircraft: a pitch moment pulse (``Mdz_pulse_*``), 0.1 s long.  Md enters omega', hence
  sigma'' = x3 itself: each edge of the pulse is a jump of x3 by about +-Mdz / Jzz (the
  observer sees the smooth part of Md' only), so the pulse is a pair of opposite x3 kicks 0.1 s
  apart, which no observer cancels.

The sizes of each kind grow geometrically (roughly) from one that every setting tolerates to
one that breaks the sampled loop somewhere; x1 (alpha) kicks stay below rhoT, where the claim
("errors arising later inside the envelope") applies.  The aircraft's plant FMU can kick sigma
and omega but not the servo deflections, and has no unmatched input: its kinds are an alpha kick
(x1 of the alpha channel), a pitch-rate kick (wz: alpha' = wz at beta = 0, x2) and the moment
pulse (x3 jumps).

Step and integration: h in :data:`STEPS`; the plant's RK4 sub-step is kept at or below the
scenarios' (0.1 ms chain, 0.5 ms aircraft): substeps = max(1, round(h / sub-step)), i.e. the
scenario's value at h = 1 ms and 1 below.
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Tuple

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"

T0 = 5.0                        # s, time of the perturbation
T = 3.0                         # s, the predefined time of every controller of both plants
WINDOW = 0.5                    # s: reconverged = below the threshold for this long, by t0 + T
THRESHOLD = 1e-6                # |Delta1| (chain units; aircraft: deg) counted as reconverged
PULSE_WIDTH = 0.1               # s
STEPS = (1e-3, 1e-4, 1e-5)
EPSILONS = (1e-6, 1e-4, 1e-3, 1e-2)
TIMINGS = ("step", "sample")
CONTINUOUS = "continuous"       # the h of the continuous-time reference
DEG = math.pi / 180.0


@dataclass(frozen=True)
class Plant:
    """A plant of the study: its ``name``, ``scenario`` file, ``controllers`` (components), RK4
    ``substep`` (s) and envelope ``rhoT``."""

    name: str
    scenario: str
    controllers: Tuple[str, ...]
    substep: float
    rhoT: float                 # chain units (aircraft: deg)


PLANTS = {
    "chain": Plant("chain", "sec41_case_a.json", ("controller",), 1e-4, 0.1),
    "aircraft": Plant("aircraft", "sec42_aircraft.json", ("ctl_alpha", "ctl_beta", "ctl_bank"),
                      5e-4, 0.3),
}


@dataclass(frozen=True)
class Kind:
    """A kind of late perturbation: plant, name (as docs/global_domain.json names it), the plant
    parameter its size sets, the sizes (in that parameter's unit), the unit, how the table shows
    a size (``shown``: factor, unit), whether the kick timing applies (``timed``), and the fixed
    parameters."""

    plant: str
    name: str
    parameter: str
    sizes: Tuple[float, ...]
    unit: str
    shown: Tuple[float, str]
    timed: bool
    fixed: Tuple[Tuple[str, float], ...] = ()

    def parameters(self, size: float, t0: float = T0) -> Dict[str, float]:
        """The plant parameters of this perturbation with the given size at t0.

        size: in the unit of the kind; t0: the time of the perturbation (s)."""
        params = dict(self.fixed)
        params[self.parameter] = size
        if self.parameter.startswith("kick_"):
            params["kick_time"] = t0
        else:
            params[self.parameter.replace("_amp", "_start")] = t0
            params[self.parameter.replace("_amp", "_width")] = PULSE_WIDTH
        return params

    def show(self, size: float) -> str:
        """A size as the table shows it (e.g. 0.15 deg)."""
        factor, unit = self.shown
        return f"{size / factor:.3g}" + (f" {unit}" if unit else "")


KINDS: List[Kind] = [
    Kind("chain", "kick x1", "kick_x1", (0.02, 0.05, 0.07, 0.08, 0.09, 0.095), "1", (1.0, ""),
         True),
    Kind("chain", "kick x2", "kick_x2", (0.1, 0.25, 0.5, 1.0, 2.0, 4.0), "1/s", (1.0, ""), True),
    Kind("chain", "kick x3", "kick_x3", (10.0, 50.0, 200.0, 1e3, 3e3, 1e4), "1/s2", (1.0, ""),
         True),
    Kind("chain", "unmatched pulse in x1'", "du_pulse_amp", (0.25, 0.5, 0.75, 1.0, 1.5, 2.0),
         "1/s", (1.0, ""), False, (("du_eq", 1),)),
    Kind("chain", "matched pulse", "d_pulse_amp", (100.0, 1e3, 3e3, 1e4, 3e4, 1e5), "1/s3",
         (1.0, ""), False),
    Kind("aircraft", "kick alpha", "kick_alpha",
         tuple(a * DEG for a in (0.03, 0.15, 0.21, 0.27, 0.285)), "rad", (DEG, "deg"), True),
    Kind("aircraft", "kick wz", "kick_wz",
         tuple(a * DEG for a in (0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0)), "rad/s", (DEG, "deg/s"),
         True),
    Kind("aircraft", "moment pulse Mdz", "Mdz_pulse_amp", (1e4, 3e4, 1e5, 3e5, 1e6), "N.m",
         (1.0, "N m"), False),
]


def kind(plant: str, name: str) -> Kind:
    """The kind of that plant with that name (KeyError if none)."""
    for k in KINDS:
        if k.plant == plant and k.name == name:
            return k
    raise KeyError(f"no perturbation kind {name!r} for the {plant}")


def timings(k: Kind) -> Tuple[str, ...]:
    """The kick timings the kind ``k`` is run with ("step" only for the pulses: they start on
    t0)."""
    return TIMINGS if k.timed else ("step",)


def substeps(plant: Plant, h: float) -> int:
    """RK4 sub-steps of the ``plant`` per communication step h (s): the sub-step at most the
    scenario's."""
    return max(1, int(round(h / plant.substep)))


def scenario_data(plant: str, h: float, eps: float, stop: float = T0 + T + WINDOW,
                  fmus: Optional[str] = None) -> dict:
    """The scenario (a JSON value, FMU paths absolute) of the unperturbed loop of ``plant`` with
    step h (s) and regularisation width eps in every controller, run to ``stop`` (s), recording
    the controllers' delta1, rho and u_cmd only.

    fmus: the folder of the FMUs whose modelDescription gives the defaults (default: the
    scenario's, fmus/; the study uses a copy, so that a rebuild during a long run cannot mix
    two builds)."""
    p = PLANTS[plant]
    data = copy.deepcopy(json.loads((SCENARIOS / p.scenario).read_text()))
    for comp in data["components"].values():
        path = (SCENARIOS / comp["fmu"]).resolve()
        comp["fmu"] = str(Path(fmus) / path.name if fmus else path)
    data["experiment"].update(step=h, stop=stop)
    for c in p.controllers:
        data["components"][c]["parameters"]["eps"] = eps
    data["components"]["plant"]["parameters"]["substeps"] = substeps(p, h)
    data["record"] = [f"{c}.{v}" for c in p.controllers for v in ("delta1", "rho", "u_cmd")]
    return data
