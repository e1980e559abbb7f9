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

Events, with the semantics of the plant FMUs, whose rules are the same objects of
:mod:`gptc.events` (Kick, ServoLimits), t_k = start + k h:

- **State kick** (``kick_x1..kick_x5``; aircraft ``kick_alpha, kick_beta, kick_bank, kick_wx,
  kick_wy, kick_wz``), once, at ``kick_time``: the state jumps x <- x + kick at the start of the
  plant step from the first t_k >= kick_time - h/2, i.e. just *after* the sample at t_k.  The
  controller's u_k was computed from the unkicked x(t_k); the first sample that sees the kick
  is x(t_(k+1)), after one step of open-loop evolution from the kicked state.  (Chain: only
  kick_x1..kick_xn act; no kick if they are all 0.)  ``kick_timing="sample"`` (an extension of
  this reference with no FMU counterpart, used by :mod:`gptc_studies.domain`) applies the jump at the
  end of the step that ends at the first t_(k+1) >= kick_time - h/2 instead, just *before* that
  sample, which then sees it.
- **Unmatched disturbance** (chain, ``du_eq`` = i > 0): x_i' = x_(i+1) + d_u(t) with d_u = const
  + sin term + rectangular pulse (``du_*``), evaluated at the RK4 stage times like the matched
  d(t) (:class:`gptc.chain.ChainPlant`); the observer sees only x_n.
- **Disturbance pulses** (chain ``d_pulse_*``, in x_n'; aircraft ``Md{x,y,z}_pulse_*``, in the
  external moments): one more term of d(t) / Md(t) (:class:`gptc.disturbance.Disturbance`),
  active for pulse_start <= t < pulse_start + width, evaluated at the RK4 stage times.
- **Servo limits** (aircraft, ``delta_rate_max``, ``delta_max``, 0 = off): at each step the
  command held over the step is limited, first in rate on the initial servo rate of the step
  (|delta_c - delta| <= delta_rate_max tau), then in deflection (|delta_c| <= delta_max); the
  limited value is what acts and what the plant's third-derivative outputs use.  The first time
  a limit changes the command of an axis, the warning the plant FMU logs is appended to
  :attr:`AircraftLoop.warnings` with the same text.

tests/gptc_studies/test_monolithic_events.py asserts that the reference and the co-simulation agree bit for
bit with every event.  Failures: the exception of the core code (e.g. :class:`gptc.performance.EnvelopeViolation`,
:class:`gptc.linearization.SingularLinearization`) propagates, with ``partial`` set to the rows
before the failing step, as the master's SimulationError has them; a non-finite plant output
raises FloatingPointError.

Row 0 holds the initial outputs, row k + 1 the outputs after the step to t_(k+1), exactly as the
master records them.  Parameter values come from the scenario, defaults from the FMUs'
modelDescription start values, so the reference and the co-simulation cannot disagree on a
default.  The scenario object is the one :mod:`master.scenario` reads; this module imports
nothing of the FMI path (no fmpy, no master.cosim: tests/gptc_studies/test_reference_independent.py).  Used
by the tests and benchmarks to isolate what the co-simulation itself adds, and by
:mod:`gptc_studies.domain` (``state`` / ``restore`` continue a loop from a saved state, like
fmi2GetFMUstate / fmi2SetFMUstate).
"""

from __future__ import annotations

import copy
import math
from dataclasses import fields
from typing import TYPE_CHECKING, Dict, List, Optional

import numpy as np

from gptc.aircraft import Aircraft, AircraftParameters
from gptc.backstepping import GPTController
from gptc.chain import ChainPlant
from gptc.disturbance import Disturbance
from gptc.events import Kick, ServoLimits
from gptc.laws import PTLaw
from gptc.linearization import FeedbackLinearization
from gptc.observer import OBSERVER_LAW_NAMES, PTObserver, observer_law
from gptc.performance import PerformanceFunction
from gptc.timing import DelayCompensator, InputDelay

from master.results import Result

if TYPE_CHECKING:  # only for annotations: importing master.scenario would import fmpy
    from master.scenario import Scenario

CHAIN_LOOP = {("observer", "d_hat", "controller", "d_hat"), ("controller", "u", "observer", "u"),
              ("controller", "u_cmd", "plant", "u")}
KICK_TIMINGS = ("step", "sample")
#: the parameters of the chain plant FMU's unmatched disturbance d_u (du_<name>)
UNMATCHED_TERMS = ("const", "sin_amp", "sin_freq", "pulse_amp", "pulse_start", "pulse_width")


def _values(sc: "Scenario", name: str) -> Dict[str, object]:
    comp = sc.components[name]
    values = {v.name: v.start for v in comp.variables.values() if v.start is not None}
    values = {k: (int(v) if comp.variables[k].type == "Integer" else float(v))
              for k, v in values.items()}
    values.update(comp.start_values())
    return values


def _observer(v) -> PTObserver:
    return PTObserver(observer_law(*(v[k] for k in OBSERVER_LAW_NAMES)), v["beta"],
                      e_hat0=v["e_hat0"])


def _controller(v) -> GPTController:
    n = v["n"]
    return GPTController(n, PTLaw(v["alpha"], v["T"], v["p"], v["q"], v["mu"], N=n, eps=v["eps"]),
                         PerformanceFunction(v["rho0"], v["rhoT"], v["T"]))


def _reference(v):
    return [v["x1d"]] + [v[f"x1d_d{k}"] for k in range(1, v["n"] + 1)]


def _check(sc: "Scenario", expected, order) -> bool:
    """Whether the scenario steps Jacobi; ValueError unless it is the loop covered here."""
    if set(sc.connections) != expected or (sc.algorithm == "gauss-seidel"
                                           and list(sc.components) != order):
        raise ValueError("the scenario is not the loop this monolithic reference covers "
                         f"(connections, Gauss-Seidel order {', '.join(order)}, or Jacobi)")
    return sc.algorithm == "jacobi"


def is_event_parameter(name: str) -> bool:
    """Whether the plant parameter ``name`` only configures an event (kick, unmatched
    disturbance, matched pulse): the parameters in which a loop may differ from the one whose
    state it restores."""
    return name.startswith(("kick_", "du_", "d_pulse_")) or \
        (name.startswith("Md") and "_pulse_" in name)


class _Controller:
    """A chain controller with its delay compensation and unit scaling, as the FMU adapter
    (gptc_fmi.chain_controller) wires them."""

    def __init__(self, v):
        self.law, self.k, self.b, self.F = _controller(v), v["unit_scale"], v["b"], v["F"]
        self.ref = [self.k * r for r in _reference(v)]  # chain units, as the FMU scales them
        self.n, self.delay = v["n"], DelayCompensator(v["delay_steps"], initial=v["u"])

    def __call__(self, t, states, d_hat, h):
        x = [self.k * s for s in states[:self.n]]
        r = self.delay.control(self.law, t, x, self.ref, self.F, d_hat, h)
        return {"u": r.u, "u_cmd": r.u / (self.b * self.k), "delta1": r.delta1, "rho": r.rho,
                "e1": r.errors[0]}

    def first_sample(self, t, states, d_hat):
        """The outputs the FMU reports for the sample at the start time t (the plant's
        ``states`` there, ``d_hat`` the observer's first output), before any step."""
        x = [self.k * s for s in states[:self.n]]
        return DelayCompensator.first_sample(self.law, t, x, self.ref, self.F, d_hat)

    def state(self):
        return self.delay.state()

    def restore(self, state):
        self.delay.restore(state)


_OBSERVER_STATE = ("started", "xhat", "e", "e_tilde", "d_hat")


class _Observer:
    """The observer with its input delay and unit scaling, as the FMU adapter wires them."""

    def __init__(self, v):
        self.model, self.acted, self.k, self.F = _observer(v), InputDelay(v["u_delay"]), \
            v["unit_scale"], v["F"]

    def __call__(self, x_n, u, h):
        F, u = self.acted((self.F, u))
        d_hat = self.model.update(self.k * x_n, F, u, h)
        return {"d_hat": d_hat, "e_tilde": self.model.e_tilde}

    def first_sample(self, x_n):
        """The outputs the FMU reports for the first sample x_n (plant units), before any
        step."""
        d_hat, e_tilde = self.model.first_sample(self.k * x_n)
        return {"d_hat": d_hat, "e_tilde": e_tilde}

    def state(self):
        return {**{k: getattr(self.model, k) for k in _OBSERVER_STATE},
                "acted": self.acted.state()}

    def restore(self, state):
        for k in _OBSERVER_STATE:
            setattr(self.model, k, state[k])
        self.acted.restore(state["acted"])


class _Loop:
    """What the chain and aircraft loops share: time, recording, saved states."""

    kind = ""

    def __init__(self, sc: "Scenario", kick_timing: str):
        if kick_timing not in KICK_TIMINGS:
            raise ValueError(f"kick_timing must be one of {', '.join(KICK_TIMINGS)}, "
                             f"got {kick_timing!r}")
        self.sc, self.kick_timing = sc, kick_timing
        self.start, self.h, self.k = sc.start, sc.step, 0
        self.t_out = sc.start  # the time of the outputs in ``out``: t_k + h after a step, as the
        self.out: Dict[tuple, float] = {}  # master computes it (not start + (k+1) h)
        self.fixed = {name: {p: v for p, v in _values(sc, name).items()
                             if not (name == "plant" and is_event_parameter(p))}
                      for name in sc.components}

    @property
    def t(self) -> float:
        """The current communication point t_k = start + k h."""
        return self.start + self.k * self.h

    def step(self) -> None:  # pragma: no cover - defined by the subclasses
        raise NotImplementedError

    def record(self, names) -> List[float]:
        """The current values of the (component, variable) pairs ``names``."""
        missing = [f"{c}.{v}" for c, v in names if (c, v) not in self.out]
        if missing:
            raise ValueError(f"the monolithic reference does not compute {', '.join(missing)}")
        return [self.out[key] for key in names]

    def run(self, n_steps: Optional[int] = None) -> Result:
        """Step to the scenario's stop (or ``n_steps`` steps) and return the recorded rows
        (row 0: the outputs now)."""
        sc = self.sc
        n = sc.n_steps - self.k if n_steps is None else n_steps
        names = ["time"] + [f"{c}.{v}" for c, v in sc.record]
        data = np.empty((n + 1, len(names)))
        data[0] = [self.t_out] + self.record(sc.record)
        for i in range(n):
            try:
                self.step()
            except Exception as exc:
                exc.partial = Result(names, data[:i + 1].copy())
                raise
            data[i + 1] = [self.t_out] + self.record(sc.record)
        return Result(names, data)

    def state(self) -> dict:
        """The dynamic state of every block (plain data, picklable): restore it into a loop of
        the same scenario, or of one that differs only in the plant's event parameters."""
        return copy.deepcopy({"kind": self.kind, "k": self.k, "h": self.h, "start": self.start,
                              "fixed": self.fixed, "out": list(self.out.items()),
                              "t_out": self.t_out,
                              "blocks": self._state()})

    def restore(self, state: dict) -> None:
        """Continue from a :meth:`state` (the parameters that are not plant event parameters,
        the step and the start must be those of the loop that saved it)."""
        mine = {"kind": self.kind, "h": self.h, "start": self.start, "fixed": self.fixed}
        if any(state[key] != value for key, value in mine.items()):
            raise ValueError("the saved state is of another loop (only the plant's event "
                             "parameters kick_*, du_*, d_pulse_*, Md*_pulse_* may differ)")
        state = copy.deepcopy(state)
        self.k, self.t_out = state["k"], state["t_out"]
        self.out = dict(state["out"])
        self._restore(state["blocks"])
        last = self.t_out if self.kick_timing == "sample" else self.t - self.h
        if self.k and self.kick.due(last, self.h):
            raise ValueError(f"the saved state (t = {self.t_out:.6g}) is past this loop's kick "
                             f"at kick_time = {self.P['kick_time']:.6g}")

    def _state(self) -> dict:  # pragma: no cover - defined by the subclasses
        raise NotImplementedError

    def _restore(self, blocks: dict) -> None:  # pragma: no cover
        raise NotImplementedError


class ChainLoop(_Loop):
    """The Sec. 4.1 loop (plant, observer, controller) of a scenario, one macro-step per
    :meth:`step`; ``out`` holds every block's outputs at the current communication point.

    sc: the scenario (master.scenario.Scenario) of that loop, Gauss-Seidel in the order observer,
    controller, plant, or Jacobi; kick_timing: "step" (the FMU's) or "sample" (module
    docstring)."""

    kind = "chain"

    def __init__(self, sc: "Scenario", kick_timing: str = "step"):
        super().__init__(sc, kick_timing)
        n = _values(sc, "plant")["n"]
        expected = CHAIN_LOOP | {("plant", f"x{i}", "controller", f"x{i}")
                                 for i in range(1, n + 1)} | {("plant", f"x{n}", "observer", "x_n")}
        self.jacobi = _check(sc, expected, ["observer", "controller", "plant"])
        P, Ob, C = (_values(sc, c) for c in ("plant", "observer", "controller"))
        if not 1 <= n <= 5:
            raise ValueError(f"parameter n must lie in 1..5, got {n}")
        self.n, self.P = n, P
        self.dist = Disturbance(**{k[2:]: P[k] for k in P if k.startswith("d_")})
        unmatched = Disturbance(**{name: P[f"du_{name}"] for name in UNMATCHED_TERMS})
        self.plant = ChainPlant(n, P["b"], [P[f"x{i}_0"] for i in range(1, n + 1)], self.dist,
                                P["substeps"], P["du_eq"], unmatched)
        self.kick = Kick(P["kick_time"], [P[f"kick_x{i}"] for i in range(1, n + 1)])
        self.observer, self.controller = _Observer(Ob), _Controller(C)
        self.out = {("observer", k): Ob[k] for k in ("d_hat", "e_tilde")}
        self.out.update({("controller", k): C[k] for k in ("u", "u_cmd", "delta1", "rho", "e1")})
        self._plant_outputs(self.t)
        self._first_sample()

    def _first_sample(self):
        """The observer's and the controller's outputs at the start (the FMUs' at
        fmi2ExitInitializationMode), from the plant's there."""
        out = self.out
        out.update({("observer", k): v for k, v in
                    self.observer.first_sample(out[("plant", f"x{self.n}")]).items()})
        out.update({("controller", k): v for k, v in self.controller.first_sample(
            self.t, [out[("plant", f"x{i}")] for i in range(1, self.n + 1)],
            out[("observer", "d_hat")]).items()})

    def _plant_outputs(self, t):
        out, x = self.out, self.plant.x
        for i in range(1, 6):
            value = x[i - 1] if i <= self.n else 0.0
            if not math.isfinite(value):
                raise FloatingPointError(f"plant variable 'x{i}' is {value!r} at t = {t:.6g}: "
                                         f"the simulation diverged")
            out[("plant", f"x{i}")] = value
        out[("plant", "d")] = self.dist(t)

    def step(self) -> None:
        """One macro-step from t_k to t_(k+1)."""
        out, h, n, t = self.out, self.h, self.n, self.t
        d_hat_before, u_cmd_before = out[("observer", "d_hat")], out[("controller", "u_cmd")]
        out.update({("observer", key): v for key, v in
                    self.observer(self.plant.x[n - 1], out[("controller", "u")], h).items()})
        d_hat = d_hat_before if self.jacobi else out[("observer", "d_hat")]
        out.update({("controller", key): v for key, v in
                    self.controller(t, self.plant.x, d_hat, h).items()})
        if self.kick_timing == "step" and self.kick.due(t, h):  # just after the sample at t_k
            self.plant.x = self.kick.apply(self.plant.x)
        self.plant.step(t, h, u_cmd_before if self.jacobi else out[("controller", "u_cmd")])
        if self.kick_timing == "sample" and self.kick.due(t + h, h):  # just before t_(k+1)'s
            self.plant.x = self.kick.apply(self.plant.x)
        self.k, self.t_out = self.k + 1, t + h
        self._plant_outputs(self.t_out)

    def _state(self):
        return {"x": list(self.plant.x), "kick_done": self.kick.done and any(self.kick.dx),
                "observer": self.observer.state(), "controller": self.controller.state()}

    def _restore(self, blocks):
        self.plant.x = list(blocks["x"])
        self.kick.done = blocks["kick_done"] or not any(self.kick.dx)
        self.observer.restore(blocks["observer"])
        self.controller.restore(blocks["controller"])


def run_chain_loop(sc: "Scenario", kick_timing: str = "step") -> Result:
    """Run the plant/observer/controller loop of the scenario ``sc`` without FMI; kick_timing:
    "step" or "sample" (see :class:`ChainLoop`)."""
    return ChainLoop(sc, kick_timing).run()


CHANNELS = ("alpha", "beta", "bank")
_STATE = ("alpha", "beta", "bank", "wx", "wy", "wz", "dx", "dy", "dz")
SERVOS = ("dx", "dy", "dz")
#: the aircraft plant's kickable states, in the order of its state vector
AIRCRAFT_KICKS = ("alpha", "beta", "bank", "wx", "wy", "wz")


class AircraftLoop(_Loop):
    """The three-channel Sec. 4.2 loop (observers, controllers, linearisation, plant) of a
    scenario, one macro-step per :meth:`step`; ``warnings``: the plant's servo-limit warnings.

    sc: the scenario of that loop (Gauss-Seidel in the order obs_*, ctl_*, fl, plant, or Jacobi);
    kick_timing: "step" (the FMU's) or "sample" (module docstring)."""

    kind = "aircraft"

    def __init__(self, sc: "Scenario", kick_timing: str = "step"):
        super().__init__(sc, kick_timing)
        expected = {("plant", s, "fl", s) for s in _STATE} \
            | {("fl", f"{s}_c", "plant", f"{s}_c") for s in SERVOS}
        for ch in CHANNELS:
            o, c = f"obs_{ch}", f"ctl_{ch}"
            expected |= {("plant", ch, c, "x1"), ("plant", f"{ch}_d1", c, "x2"),
                         ("plant", f"{ch}_d2", c, "x3"), ("plant", f"{ch}_d2", o, "x_n"),
                         (c, "u", o, "u"), (o, "d_hat", c, "d_hat"), (c, "u_cmd", "fl", f"w_{ch}")}
        self.jacobi = _check(sc, expected, [f"obs_{ch}" for ch in CHANNELS]
                             + [f"ctl_{ch}" for ch in CHANNELS] + ["fl", "plant"])
        P, FL = _values(sc, "plant"), _values(sc, "fl")
        Ob = {ch: _values(sc, f"obs_{ch}") for ch in CHANNELS}
        C = {ch: _values(sc, f"ctl_{ch}") for ch in CHANNELS}
        if not P["substeps"] >= 1:
            raise ValueError(f"parameter substeps must be >= 1, got {P['substeps']}")
        vehicle = [f.name for f in fields(AircraftParameters)]
        self.P = P
        self.aircraft = Aircraft(AircraftParameters(**{k: P[k] for k in vehicle}),
                                 [Disturbance(**{k[4:]: P[k] for k in P
                                                 if k.startswith(f"Md{a}_")}) for a in "xyz"])
        self.fl = FeedbackLinearization(AircraftParameters(**{k: FL[k] for k in vehicle}),
                                        FL["max_abs_beta"])
        self.observers = {ch: _Observer(Ob[ch]) for ch in CHANNELS}
        self.controllers = {ch: _Controller(C[ch]) for ch in CHANNELS}
        self.x = [P[f"{s}_0"] for s in _STATE]
        self.kick = Kick(P["kick_time"], [P[f"kick_{s}"] for s in AIRCRAFT_KICKS] + [0.0] * 3)
        self.limits = ServoLimits(P["delta_max"], P["delta_rate_max"], self.aircraft.p.tau,
                                  SERVOS)
        self.applied = [0.0, 0.0, 0.0]
        self.warnings: List[str] = []
        # the third derivatives are the costliest outputs and feed nothing back: only if recorded
        self.degree = 3 if any(c == "plant" and v.endswith("_d3") for c, v in sc.record) else 2
        out = self.out
        for ch in CHANNELS:
            out[(f"obs_{ch}", "d_hat")] = Ob[ch]["d_hat"]
            out.update({(f"ctl_{ch}", k): C[ch][k] for k in ("u", "u_cmd", "delta1", "rho", "e1")})
            out[("fl", f"F_{ch}")] = FL[f"F_{ch}"]
        out.update({("fl", f"{s}_c"): FL[f"{s}_c"] for s in SERVOS})
        self._plant_outputs(self.t)
        for ch in CHANNELS:  # the FMUs' outputs at fmi2ExitInitializationMode
            states = [out[("plant", ch)], out[("plant", f"{ch}_d1")], out[("plant", f"{ch}_d2")]]
            obs = self.observers[ch].first_sample(states[2])
            out[(f"obs_{ch}", "d_hat")] = obs["d_hat"]
            if (f"obs_{ch}", "e_tilde") in out:
                out[(f"obs_{ch}", "e_tilde")] = obs["e_tilde"]
            out.update({(f"ctl_{ch}", k): v for k, v in self.controllers[ch].first_sample(
                self.t, states, obs["d_hat"]).items()})

    def _plant_outputs(self, t):
        out, x = self.out, self.x
        for i, v in enumerate(x):
            if not math.isfinite(v):
                raise FloatingPointError(f"plant variable {_STATE[i]!r} is {v!r} at t = {t:.6g}: "
                                         f"the simulation diverged")
        X = self.aircraft.angle_jets(t, x, self.applied)
        for i, ch in enumerate(CHANNELS):
            out[("plant", ch)] = X[i][0]
            for k, factor in ((1, 1.0), (2, 2.0), (3, 6.0))[:self.degree]:
                out[("plant", f"{ch}_d{k}")] = factor * X[i][k]
        for i, s in enumerate(_STATE[3:], start=3):
            out[("plant", s)] = x[i]
        for a, m in zip("xyz", self.aircraft.md):
            out[("plant", f"Md{a}")] = m(t)

    def step(self) -> None:
        """One macro-step from t_k to t_(k+1)."""
        out, h, t = self.out, self.h, self.t
        # what the blocks read: under Jacobi the outputs at t_k, else the latest (out itself)
        before = dict(out) if self.jacobi else out
        for ch in CHANNELS:
            out.update({(f"obs_{ch}", key): v for key, v in self.observers[ch](
                out[("plant", f"{ch}_d2")], out[(f"ctl_{ch}", "u")], h).items()})
            d_hat = before[(f"obs_{ch}", "d_hat")]
            states = [out[("plant", s)] for s in (ch, f"{ch}_d1", f"{ch}_d2")]
            out.update({(f"ctl_{ch}", key): v
                        for key, v in self.controllers[ch](t, states, d_hat, h).items()})
        w = [before[(f"ctl_{ch}", "u_cmd")] for ch in CHANNELS]
        measured = [out[("plant", s)] for s in _STATE]
        dc, F = self.fl.delta_c(measured, w)
        command = [before[("fl", f"{s}_c")] for s in SERVOS] if self.jacobi else dc
        for s, v in zip(SERVOS, dc):
            out[("fl", f"{s}_c")] = v
        for ch, v in zip(CHANNELS, F):
            out[("fl", f"F_{ch}")] = v
        if self.kick_timing == "step" and self.kick.due(t, h):  # just after the sample at t_k
            self.x = self.kick.apply(self.x)
        self.applied, warnings = self.limits.apply(command, self.x[6:], t)
        self.warnings += warnings
        self.x = self.aircraft.step(t, h, self.x, self.applied, self.P["substeps"])
        if self.kick_timing == "sample" and self.kick.due(t + h, h):  # just before t_(k+1)'s
            self.x = self.kick.apply(self.x)
        self.k, self.t_out = self.k + 1, t + h
        self._plant_outputs(self.t_out)

    def _state(self):
        return {"x": list(self.x), "applied": list(self.applied),
                "kick_done": self.kick.done and any(self.kick.dx),
                "limited": sorted(self.limits.limited), "warnings": list(self.warnings),
                "observers": {ch: o.state() for ch, o in self.observers.items()},
                "controllers": {ch: c.state() for ch, c in self.controllers.items()}}

    def _restore(self, blocks):
        self.x, self.applied = list(blocks["x"]), list(blocks["applied"])
        self.kick.done = blocks["kick_done"] or not any(self.kick.dx)
        self.limits.limited, self.warnings = set(blocks["limited"]), list(blocks["warnings"])
        for ch in CHANNELS:
            self.observers[ch].restore(blocks["observers"][ch])
            self.controllers[ch].restore(blocks["controllers"][ch])


def run_aircraft_loop(sc: "Scenario", kick_timing: str = "step",
                      warnings: Optional[list] = None) -> Result:
    """Run the three-channel aircraft loop of the scenario ``sc`` without FMI; kick_timing:
    "step" or "sample" (see :class:`AircraftLoop`); ``warnings``: a list that receives the
    plant's servo-limit warnings (also when the run fails)."""
    loop = AircraftLoop(sc, kick_timing)
    try:
        return loop.run()
    finally:
        if warnings is not None:
            warnings.extend(loop.warnings)
