"""The monolithic references: the same core code (gptc) in one Python loop, no FMI, with the
sampling semantics of the master (see :mod:`master.cosim`), Gauss-Seidel or Jacobi.

Sec. 4.1 chain, Gauss-Seidel order observer, controller, plant:

    d_hat_k = observer.update(x_n(t_k), F, u_(k-1), h)
    u_k     = controller.control(t_k, x(t_k), x1d derivatives, F, d_hat_k)
    x(t_(k+1)) = plant.step(t_k, h, u_k / b)

Jacobi: every block reads the outputs of t_k, so the controller uses d_hat_(k-1) and the plant
integrates u_cmd_(k-1); the observer pairs the increment of x_n with the u it read u_delay steps
earlier, and the controller evaluates its law on the state predicted delay_steps steps ahead
(:mod:`gptc.timing`, with the values the scenario's timing gives, 0 for Gauss-Seidel).

Sec. 4.2 aircraft (Gauss-Seidel order observers, controllers, linearisation, plant): the same
per channel, then delta_c = B^-1 (w - F) and the plant step with delta_c held; under Jacobi the
linearisation reads the controllers' previous w and the plant its previous delta_c.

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
from gptc.observer import OBSERVER_LAW_NAMES, PTObserver
from gptc.performance import PerformanceFunction
from gptc.timing import DelayCompensator, InputDelay

from .cosim import Result
from .scenario import Scenario

CHAIN_LOOP = {("observer", "d_hat", "controller", "d_hat"), ("controller", "u", "observer", "u"),
              ("controller", "u_cmd", "plant", "u")}


def _values(sc: Scenario, name: str) -> Dict[str, object]:
    comp = sc.components[name]
    values = {v.name: v.start for v in comp.variables.values() if v.start is not None}
    values = {k: (int(v) if comp.variables[k].type == "Integer" else float(v))
              for k, v in values.items()}
    values.update(comp.start_values())
    return values


def _observer(v) -> PTObserver:
    return PTObserver(PTLaw(v["alpha1"], v["T1"], v["p1"], v["q1"], v["mu1"], N=1,
                            names=OBSERVER_LAW_NAMES), v["beta"],
                      e_hat0=v["e_hat0"])


def _controller(v) -> GPTController:
    n = v["n"]
    return GPTController(n, PTLaw(v["alpha"], v["T"], v["p"], v["q"], v["mu"], N=n, eps=v["eps"]),
                         PerformanceFunction(v["rho0"], v["rhoT"], v["T"]))


def _reference(v):
    return [v["x1d"]] + [v[f"x1d_d{k}"] for k in range(1, v["n"] + 1)]


def _check(sc: Scenario, expected, order) -> bool:
    """Whether the scenario steps Jacobi; ValueError unless it is the loop covered here."""
    if set(sc.connections) != expected or (sc.algorithm == "gauss-seidel"
                                           and list(sc.components) != order):
        raise ValueError("the scenario is not the loop this monolithic reference covers "
                         f"(connections, Gauss-Seidel order {', '.join(order)}, or Jacobi)")
    return sc.algorithm == "jacobi"


class _Controller:
    """A chain controller with its delay compensation and unit scaling, as the FMU adapter
    (gptc_fmi.chain_controller) wires them."""

    def __init__(self, v):
        self.law, self.ref, self.k, self.b, self.F = _controller(v), _reference(v), \
            v["unit_scale"], v["b"], v["F"]
        self.n, self.delay = v["n"], DelayCompensator(v["delay_steps"], initial=v["u"])

    def __call__(self, t, states, d_hat, h):
        x, ref = [self.k * s for s in states[:self.n]], [self.k * r for r in self.ref]
        m = self.delay.m
        x_acts, ref_acts = self.delay.predict(x, ref, self.F, d_hat, h)
        r = self.law.control(t + m * h, x_acts, ref_acts, self.F, d_hat)
        self.delay.push(r.u)
        delta1, rho = (x[0] - ref[0], self.law.envelope(t)) if m else (r.delta1, r.rho)
        return {"u": r.u, "u_cmd": r.u / (self.b * self.k), "delta1": delta1, "rho": rho,
                "e1": r.errors[0]}


class _Observer:
    """The observer with its input delay and unit scaling, as the FMU adapter wires them."""

    def __init__(self, v):
        self.model, self.acted, self.k, self.F = _observer(v), InputDelay(v["u_delay"]), \
            v["unit_scale"], v["F"]

    def __call__(self, x_n, u, h):
        F, u = self.acted((self.F, u))
        d_hat = self.model.update(self.k * x_n, F, u, h)
        return {"d_hat": d_hat, "e_tilde": self.model.e_tilde}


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
    jacobi = _check(sc, expected, ["observer", "controller", "plant"])
    P, Ob, C = (_values(sc, c) for c in ("plant", "observer", "controller"))

    if P["du_eq"] or any(P[f"kick_x{i}"] for i in range(1, 6)):
        raise ValueError("the monolithic reference has no unmatched disturbance or state kick")
    dist = Disturbance(**{k[2:]: P[k] for k in P if k.startswith("d_")})
    plant = ChainPlant(n, P["b"], [P[f"x{i}_0"] for i in range(1, n + 1)], dist, P["substeps"])
    observer, controller = _Observer(Ob), _Controller(C)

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
        d_hat_before, u_cmd_before = out[("observer", "d_hat")], out[("controller", "u_cmd")]
        out.update({("observer", key): v for key, v in
                    observer(plant.x[n - 1], out[("controller", "u")], h).items()})
        d_hat = d_hat_before if jacobi else out[("observer", "d_hat")]
        out.update({("controller", key): v for key, v in
                    controller(t, plant.x, d_hat, h).items()})
        plant.step(t, h, u_cmd_before if jacobi else out[("controller", "u_cmd")])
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
    jacobi = _check(sc, expected, [f"obs_{ch}" for ch in CHANNELS]
                    + [f"ctl_{ch}" for ch in CHANNELS] + ["fl", "plant"])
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
    observers = {ch: _Observer(Ob[ch]) for ch in CHANNELS}
    controllers = {ch: _Controller(C[ch]) for ch in CHANNELS}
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
        before = dict(out)  # the outputs at t_k (what every block reads under Jacobi)
        for ch in CHANNELS:
            out.update({(f"obs_{ch}", key): v for key, v in observers[ch](
                out[("plant", f"{ch}_d2")], out[(f"ctl_{ch}", "u")], h).items()})
            d_hat = (before if jacobi else out)[(f"obs_{ch}", "d_hat")]
            states = [out[("plant", s)] for s in (ch, f"{ch}_d1", f"{ch}_d2")]
            out.update({(f"ctl_{ch}", key): v
                        for key, v in controllers[ch](t, states, d_hat, h).items()})
        w = [(before if jacobi else out)[(f"ctl_{ch}", "u_cmd")] for ch in CHANNELS]
        measured = [out[("plant", s)] for s in _STATE]
        dc, F = fl.delta_c(measured, w)
        applied = [before[("fl", f"{s}_c")] for s in ("dx", "dy", "dz")] if jacobi else dc
        for s, v in zip(("dx", "dy", "dz"), dc):
            out[("fl", f"{s}_c")] = v
        for ch, v in zip(CHANNELS, F):
            out[("fl", f"F_{ch}")] = v
        x = aircraft.step(t, h, x, applied, P["substeps"])
        plant_outputs(t + h)
        data[k + 1] = [t + h] + _record(sc, out)
    return Result(["time"] + [f"{c}.{v}" for c, v in sc.record], data)
