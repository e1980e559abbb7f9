"""What the guarantee report and the tuning aid look at in a scenario: its controller channels
(components running GPTController.fmu), their observers (PTObserver.fmu components whose d_hat
feeds a controller), the plant (the component whose outputs feed the controllers' x1) with its
actuators (servo deflections: an output X with an input X_c; body rates: outputs w<axis> in
rad/s) and the variables a run must record for the report."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Tuple

from master.scenario import Scenario

CONTROLLER_FMU = "GPTController.fmu"
OBSERVER_FMU = "PTObserver.fmu"
LAW = ("alpha", "T", "p", "q", "mu")
OBSERVER_LAW = ("alpha1", "T1", "p1", "q1", "mu1")
_RATE = re.compile(r"^w[a-z]$")


@dataclass
class Channel:
    """One controller component and what feeds it."""

    name: str                                # the component
    n: int                                   # the chain order
    params: Dict[str, float]                 # T, alpha, p, q, mu, eps, rho0, rhoT, unit_scale
    states: List[Tuple[str, str]]            # (component, variable) feeding x1..xn
    reference: List[object]                  # x1d, x1d_d1, ...: (component, variable) or a value
    observer: Optional[str] = None           # the observer whose d_hat it reads


@dataclass
class ObserverChannel:
    """One observer component."""

    name: str                                # the component
    params: Dict[str, float]                 # alpha1, T1, p1, q1, mu1, beta, e_hat0
    controller: Optional[str] = None         # the controller that reads its d_hat


@dataclass
class Actuators:
    """The plant's actuators: servos (deflection output -> its command input) and body rates."""

    plant: Optional[str]
    servos: List[str] = field(default_factory=list)     # outputs X with an input X_c
    rates: List[str] = field(default_factory=list)      # outputs w<axis>, rad/s
    tau: Optional[float] = None                         # servo time constant, if a parameter


def _fmu_name(comp) -> str:
    return Path(comp.fmu).name


def _start(comp, name) -> float:
    return float(comp.start(name))


def _source(sc: Scenario, comp: str, var: str) -> Optional[Tuple[str, str]]:
    for sc_, sv, dc, dv in sc.connections:
        if dc == comp and dv == var:
            return sc_, sv
    return None


def controllers(sc: Scenario) -> List[Channel]:
    """The controller channels of the scenario, in its order.  Parameters: sc, the Scenario."""
    out = []
    for name, comp in sc.components.items():
        if _fmu_name(comp) != CONTROLLER_FMU:
            continue
        n = int(comp.start("n"))
        params = {k: _start(comp, k) for k in LAW + ("eps", "rho0", "rhoT", "unit_scale")}
        states = [_source(sc, name, f"x{i}") for i in range(1, n + 1)]
        ref_names = ["x1d"] + [f"x1d_d{k}" for k in range(1, n + 1)]
        reference = [_source(sc, name, r) or _start(comp, r) for r in ref_names]
        obs = _source(sc, name, "d_hat")
        out.append(Channel(name, n, params, states, reference, obs[0] if obs else None))
    return out


def unfed(chans: List[Channel]) -> List[str]:
    """One line per controller input x_i that no component feeds (the report and the tuning
    aid read a channel's states from the component that feeds them).  Parameters: chans, the
    controller channels."""
    return [f"connections: {ch.name}.x{i} is not connected: the channel's states are read from "
            f"the component that feeds them" for ch in chans
            for i, state in enumerate(ch.states, start=1) if state is None]


def observers(sc: Scenario) -> List[ObserverChannel]:
    """The observer channels, each with the controller its d_hat feeds (if any).

    Parameters: sc, the Scenario."""
    fed = {}
    for src, sv, dst, dv in sc.connections:
        if sv == "d_hat" and dv == "d_hat":
            fed[src] = dst
    return [ObserverChannel(name, {k: _start(c, k) for k in OBSERVER_LAW + ("beta", "e_hat0")},
                            fed.get(name))
            for name, c in sc.components.items() if _fmu_name(c) == OBSERVER_FMU]


def plant_of(sc: Scenario, chans: List[Channel]) -> Optional[str]:
    """The component whose output feeds the first controller's x1.  Parameters: sc, the
    Scenario; chans, its controller channels."""
    for ch in chans:
        if ch.states and ch.states[0] is not None:
            return ch.states[0][0]
    return None


def actuators(sc: Scenario, plant: Optional[str]) -> Actuators:
    """Servos and body rates of the plant (none for the chain plant).  Parameters: sc, the
    Scenario; plant, the plant component (None: no actuators)."""
    if plant is None:
        return Actuators(None)
    var = sc.components[plant].variables
    outputs = [n for n, v in var.items() if v.causality == "output"]
    servos = [o for o in outputs if f"{o}_c" in var and var[f"{o}_c"].causality == "input"]
    rates = [o for o in outputs if _RATE.match(o) and var[o].unit == "rad/s"]
    tau = _start(sc.components[plant], "tau") if "tau" in var else None
    return Actuators(plant, servos, rates, tau)


def record_list(sc: Scenario, chans: List[Channel], obs: List[ObserverChannel],
                act: Actuators) -> List[str]:
    """Every variable the report needs recorded, in addition to what the scenario records.

    Parameters: sc, the Scenario; chans, obs, act: its channels, observers and actuators."""
    need = []
    for ch in chans:
        need += [f"{ch.name}.{v}" for v in ("delta1", "rho", "e1", "u", "u_cmd")]
        need += [f"{c}.{v}" for c, v in ch.states if c is not None]
        need += [f"{r[0]}.{r[1]}" for r in ch.reference if isinstance(r, tuple)]
    for o in obs:
        need += [f"{o.name}.{v}" for v in ("d_hat", "e_tilde")]
    if act.plant:
        need += [f"{act.plant}.{s}" for s in act.servos]
        need += [f"{act.plant}.{s}_c" for s in act.servos]
        need += [f"{act.plant}.{w}" for w in act.rates]
    have = [f"{c}.{v}" for c, v in sc.record]
    return have + [n for n in dict.fromkeys(need) if n not in have]
