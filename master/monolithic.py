"""The monolithic references: the same core code (gptc) in one Python loop, no FMI, with the
sampling semantics of the Gauss-Seidel master (see :mod:`master.cosim`).

Sec. 4.1 chain (order observer, controller, plant):

    d_hat_k = observer.update(x_n(t_k), F, u_(k-1), h)
    u_k     = controller.control(t_k, x(t_k), x1d derivatives, F, d_hat_k)
    x(t_(k+1)) = plant.step(t_k, h, u_k / b)

Sec. 4.2 aircraft (order observers, controllers, linearisation, plant): the same per channel, then
delta_c = B^-1 (w - F) and the plant step with delta_c held.

Row 0 holds the initial outputs, row k + 1 the outputs after the step to t_(k+1), exactly as the
master records them.  Parameter values come from the scenario, defaults from the FMUs'
modelDescription start values, so the reference and the co-simulation cannot disagree on a
default.  Used by the tests and benchmarks to isolate what the co-simulation itself adds.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Dict

import numpy as np

from gptc.aircraft import Aircraft, AircraftParameters
from gptc.backstepping import GPTController
from gptc.chain import ChainPlant
from gptc.disturbance import Disturbance
from gptc.laws import PTLaw
from gptc.linearization import FeedbackLinearization
from gptc.observer import PTObserver
from gptc.performance import PerformanceFunction

from .cosim import Result
from .scenario import Scenario

CHAIN_LOOP = {("observer", "d_hat", "controller", "d_hat"), ("controller", "u", "observer", "u"),
              ("controller", "u_cmd", "plant", "u")}


def _values(sc: Scenario, name: str) -> Dict[str, object]:
    comp = sc.components[name]
    values = {v.name: v.start for v in comp.variables.values() if v.start is not None}
    values = {k: (int(v) if comp.variables[k].type == "Integer" else float(v))
              for k, v in values.items()}
    values.update(comp.parameters)
    return values


def _observer(v) -> PTObserver:
    return PTObserver(PTLaw(v["alpha1"], v["T1"], v["p1"], v["q1"], v["mu1"], N=1), v["beta"],
                      e_hat0=v["e_hat0"])


def _controller(v) -> GPTController:
    n = v["n"]
    return GPTController(n, PTLaw(v["alpha"], v["T"], v["p"], v["q"], v["mu"], N=n, eps=v["eps"]),
                         PerformanceFunction(v["rho0"], v["rhoT"], v["T"]))


def _reference(v):
    return [v["x1d"]] + [v[f"x1d_d{k}"] for k in range(1, v["n"] + 1)]


def _check(sc: Scenario, expected, order) -> None:
    if set(sc.connections) != expected or sc.algorithm != "gauss-seidel" \
            or list(sc.components) != order:
        raise ValueError("the scenario is not the loop this monolithic reference covers "
                         f"(connections, Gauss-Seidel order {', '.join(order)})")


def _record(sc: Scenario, out) -> list:
    missing = [f"{c}.{v}" for c, v in sc.record if (c, v) not in out]
    if missing:
        raise ValueError(f"the monolithic reference does not compute {', '.join(missing)}")
    return [out[key] for key in sc.record]


def run_chain_loop(sc: Scenario) -> Result:
    """Run the plant/observer/controller loop of the scenario without FMI."""
    n = _values(sc, "plant")["n"]
    expected = CHAIN_LOOP | {("plant", f"x{i}", "controller", f"x{i}") for i in range(1, n + 1)} \
        | {("plant", f"x{n}", "observer", "x_n")}
    _check(sc, expected, ["observer", "controller", "plant"])
    P, Ob, C = (_values(sc, c) for c in ("plant", "observer", "controller"))

    if P["du_eq"] or any(P[f"kick_x{i}"] for i in range(1, 6)):
        raise ValueError("the monolithic reference has no unmatched disturbance or state kick")
    dist = Disturbance(**{k[2:]: P[k] for k in P if k.startswith("d_")})
    plant = ChainPlant(n, P["b"], [P[f"x{i}_0"] for i in range(1, n + 1)], dist, P["substeps"])
    observer, controller, ref = _observer(Ob), _controller(C), _reference(C)
    nc = C["n"]

    out = {("observer", k): Ob[k] for k in ("d_hat", "e_tilde")}
    out.update({("controller", k): C[k] for k in ("u", "u_cmd", "delta1", "rho", "e1")})

    def plant_outputs(t):
        for i in range(1, 6):
            out[("plant", f"x{i}")] = plant.x[i - 1] if i <= n else 0.0
        out[("plant", "d")] = dist(t)

    h = sc.step
    data = np.empty((sc.n_steps + 1, 1 + len(sc.record)))
    plant_outputs(sc.start)
    data[0] = [sc.start] + _record(sc, out)
    for k in range(sc.n_steps):
        t = sc.start + k * h
        out[("observer", "d_hat")] = observer.update(Ob["unit_scale"] * plant.x[n - 1], Ob["F"],
                                                     out[("controller", "u")], h)
        out[("observer", "e_tilde")] = observer.e_tilde
        kc = C["unit_scale"]
        r = controller.control(t, [kc * v for v in plant.x[:nc]], [kc * v for v in ref], C["F"],
                               out[("observer", "d_hat")])
        out.update({("controller", "u"): r.u, ("controller", "u_cmd"): r.u / (C["b"] * kc),
                    ("controller", "delta1"): r.delta1, ("controller", "rho"): r.rho,
                    ("controller", "e1"): r.errors[0]})
        plant.step(t, h, out[("controller", "u_cmd")])
        plant_outputs(t + h)
        data[k + 1] = [t + h] + _record(sc, out)
    return Result(["time"] + [f"{c}.{v}" for c, v in sc.record], data)


CHANNELS = ("alpha", "beta", "bank")
_STATE = ("alpha", "beta", "bank", "wx", "wy", "wz", "dx", "dy", "dz")


def run_aircraft_loop(sc: Scenario) -> Result:
    """Run the three-channel aircraft loop of the scenario without FMI."""
    expected = {("plant", s, "fl", s) for s in _STATE} \
        | {("fl", f"{s}_c", "plant", f"{s}_c") for s in ("dx", "dy", "dz")}
    for ch in CHANNELS:
        o, c = f"obs_{ch}", f"ctl_{ch}"
        expected |= {("plant", ch, c, "x1"), ("plant", f"{ch}_d1", c, "x2"),
                     ("plant", f"{ch}_d2", c, "x3"), ("plant", f"{ch}_d2", o, "x_n"),
                     (c, "u", o, "u"), (o, "d_hat", c, "d_hat"), (c, "u_cmd", "fl", f"w_{ch}")}
    _check(sc, expected, [f"obs_{ch}" for ch in CHANNELS] + [f"ctl_{ch}" for ch in CHANNELS]
           + ["fl", "plant"])
    P, FL = _values(sc, "plant"), _values(sc, "fl")
    Ob = {ch: _values(sc, f"obs_{ch}") for ch in CHANNELS}
    C = {ch: _values(sc, f"ctl_{ch}") for ch in CHANNELS}
    vehicle = [f.name for f in fields(AircraftParameters)]
    aircraft = Aircraft(AircraftParameters(**{k: P[k] for k in vehicle}),
                        [Disturbance(**{k[4:]: P[k] for k in P if k.startswith(f"Md{a}_")})
                         for a in "xyz"])
    fl = FeedbackLinearization(AircraftParameters(**{k: FL[k] for k in vehicle}),
                               FL["max_abs_beta"])
    if P["delta_max"] or P["delta_rate_max"] or any(P[k] for k in P if k.startswith("kick_")
                                                     and k != "kick_time"):
        raise ValueError("the monolithic reference has no servo limits or state kicks")
    observers = {ch: _observer(Ob[ch]) for ch in CHANNELS}
    controllers = {ch: _controller(C[ch]) for ch in CHANNELS}
    refs = {ch: _reference(C[ch]) for ch in CHANNELS}
    x = [P[f"{s}_0"] for s in _STATE]
    applied = [0.0, 0.0, 0.0]

    out = {}
    for ch in CHANNELS:
        out[(f"obs_{ch}", "d_hat")] = Ob[ch]["d_hat"]
        out.update({(f"ctl_{ch}", k): C[ch][k] for k in ("u", "u_cmd", "delta1", "rho", "e1")})
        out[("fl", f"F_{ch}")] = FL[f"F_{ch}"]
    out.update({("fl", f"{s}_c"): FL[f"{s}_c"] for s in ("dx", "dy", "dz")})

    def plant_outputs(t):
        X = aircraft.taylor(t, x, applied, 3)
        for i, ch in enumerate(CHANNELS):
            out[("plant", ch)] = X[i][0]
            for k, factor in ((1, 1.0), (2, 2.0), (3, 6.0)):
                out[("plant", f"{ch}_d{k}")] = factor * X[i][k]
        for i, s in enumerate(_STATE[3:], start=3):
            out[("plant", s)] = x[i]
        for a, m in zip("xyz", aircraft.md):
            out[("plant", f"Md{a}")] = m(t)

    h = sc.step
    data = np.empty((sc.n_steps + 1, 1 + len(sc.record)))
    plant_outputs(sc.start)
    data[0] = [sc.start] + _record(sc, out)
    for k in range(sc.n_steps):
        t = sc.start + k * h
        w = []
        for ch in CHANNELS:
            ko, kc = Ob[ch]["unit_scale"], C[ch]["unit_scale"]
            d_hat = observers[ch].update(ko * out[("plant", f"{ch}_d2")], Ob[ch]["F"],
                                         out[(f"ctl_{ch}", "u")], h)
            out[(f"obs_{ch}", "d_hat")] = d_hat
            states = [kc * out[("plant", s)] for s in (ch, f"{ch}_d1", f"{ch}_d2")]
            r = controllers[ch].control(t, states, [kc * v for v in refs[ch]], C[ch]["F"], d_hat)
            u_cmd = r.u / (C[ch]["b"] * kc)
            out.update({(f"ctl_{ch}", "u"): r.u, (f"ctl_{ch}", "u_cmd"): u_cmd,
                        (f"ctl_{ch}", "delta1"): r.delta1, (f"ctl_{ch}", "rho"): r.rho,
                        (f"ctl_{ch}", "e1"): r.errors[0]})
            w.append(u_cmd)
        measured = [out[("plant", s)] for s in _STATE]
        dc, F = fl.delta_c(measured, w)
        for s, v in zip(("dx", "dy", "dz"), dc):
            out[("fl", f"{s}_c")] = v
        for ch, v in zip(CHANNELS, F):
            out[("fl", f"F_{ch}")] = v
        applied = dc
        x = aircraft.step(t, h, x, applied, P["substeps"])
        plant_outputs(t + h)
        data[k + 1] = [t + h] + _record(sc, out)
    return Result(["time"] + [f"{c}.{v}" for c, v in sc.record], data)
