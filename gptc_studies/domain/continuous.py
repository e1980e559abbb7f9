"""The continuous-time reference of the domain study: the limit h -> 0 of the sampled loop.

The same gptc objects as the monolithic reference builds from the scenario (the plant's
right-hand side, the controllers' laws) are evaluated continuously and integrated by scipy's
adaptive solver (``solve_ivp``, Radau, rtol 1e-10, atol 1e-13), with an **ideal observer**,
d_hat = d:

- chain: x' = f(t, x, b u_cmd) of :class:`gptc.chain.ChainPlant` (matched d and unmatched d_u
  included), u_cmd = u / b with u the law of eq. 34 at (t, x) and d_hat = d(t); a matched pulse
  is then cancelled exactly, an unmatched one is not (it is outside the paper's class: it enters
  e1' and breaks eq. 35);
- aircraft: the ideal observer with the linearisation makes sigma_i''' equal the demand u_i of
  each channel's law (F = 0, d_hat = 0 in the law, as the blocks run it): with sigma''' = A(t, x)
  + B(x) delta_c (affine in delta_c; A from the true model's Taylor series at delta_c = 0, which
  includes Md(t), B of the true vehicle from the symbolic derivation), delta_c = B^-1 (u - A).

There is no sampling, hence no kick timing: a kick is a jump of the state at t0 (integration
restarted there), and the integration also restarts at the pulse edges.  The outcome is judged
as for the sampled loop (:mod:`gptc_studies.domain.discrete`), on the solver's accepted steps and the
crossings of the threshold (located by the solver's event detection): ``ok`` when below the
threshold from t_r <= t0 + T on for the window, ``late`` otherwise, ``envelope`` when the error
reached rho (a terminal event: the tan of eq. 19 is singular there), ``failed`` on a solver
failure.
"""

from __future__ import annotations

import math
from typing import Callable, List, Optional

from gptc.linearization import FeedbackLinearization, solve3

from . import discrete, grid

RTOL, ATOL = 1e-10, 1e-13
METHOD = "DOP853"
#: |Delta1| >= (1 - ENVELOPE_MARGIN) rho counts as reaching the envelope (the solver cannot
#: resolve the barrier closer: its step size falls below the spacing of the doubles there)
ENVELOPE_MARGIN = 1e-6


class _Outside(ArithmeticError):
    """The state reached the envelope inside the right-hand side (a trial stage)."""


class Model:
    """The closed loop of a plant in continuous time, from a monolithic loop of the scenario.

    plant: "chain" or "aircraft"; eps: regularisation width; params: the plant's perturbation
    parameters (see :meth:`gptc_studies.domain.grid.Kind.parameters`); fmus: as for
    :func:`gptc_studies.domain.discrete.loop`."""

    def __init__(self, plant: str, eps: float, params: Optional[dict] = None,
                 fmus: Optional[str] = None):
        self.plant = plant
        self.loop = discrete.loop(plant, grid.STEPS[0], eps, params, fmus=fmus)
        if plant == "chain":
            self.controllers = [self.loop.controller]
            self.x0 = list(self.loop.plant.x)
        else:
            self.controllers = [self.loop.controllers[ch] for ch in ("alpha", "beta", "bank")]
            self.x0 = list(self.loop.x)
            self.true_fl = FeedbackLinearization(self.loop.aircraft.p, self.loop.fl.max_abs_beta)
            for c in self.controllers:
                if c.b != 1.0:
                    raise ValueError("the aircraft's controllers must have b = 1")

    def errors(self, t: float, x) -> List[float]:
        """Delta1 / rho of every channel at (t, x) (chain units)."""
        if self.plant == "chain":
            sig = [x[0]]
        else:
            sig = list(x[:3])
        return [(c.k * s - c.ref[0]) / c.law.envelope(t) for c, s in zip(self.controllers, sig)]

    def _law(self, c, t, states, d_hat):
        x, ref = [c.k * s for s in states[:c.n]], c.ref  # (the reference is in chain units)
        if not abs(x[0] - ref[0]) < c.law.envelope(t):
            raise _Outside(t)
        return c.law.control(t, x, ref, c.F, d_hat).u

    def rhs(self, t: float, x) -> List[float]:
        """dx/dt of the closed loop at (t, x)."""
        if self.plant == "chain":
            c, plant = self.controllers[0], self.loop.plant
            u = self._law(c, t, list(x), c.k * plant.d(t))
            return plant._f(t, list(x), plant.b * (u / (c.b * c.k)))
        ac = self.loop.aircraft
        X = ac.angle_jets(t, list(x), [0.0, 0.0, 0.0])
        demand = [self._law(c, t, [X[i][0], X[i][1], 2.0 * X[i][2]], 0.0) / c.k
                  for i, c in enumerate(self.controllers)]
        _, B = self.true_fl.f_and_b(list(x))
        dc = solve3(B, [w - 6.0 * X[i][3] for i, w in enumerate(demand)])
        return [d[0] for d in ac.rhs(t, [[v] for v in x], dc)]

    def kick(self, x):
        """The state ``x`` after the kick of the loop's perturbation parameters (its
        :class:`gptc.events.Kick`; unchanged without one)."""
        return [a + b for a, b in zip(x, self.loop.kick.dx)]


def _integrate(model: Model, t_span, x, thr: float, on_step: Callable):
    """Integrate over t_span from x; on_step(t, |Delta1| / rho max, |Delta1| max) for every
    accepted step; returns (state at the end, crossing times of the threshold, failure or None)."""
    from scipy.integrate import solve_ivp

    def rhs(t, y):
        try:
            return model.rhs(t, y)
        except _Outside:
            return [math.nan] * len(y)  # rejected by the step-size control

    def near_envelope(t, y):
        return 1.0 - ENVELOPE_MARGIN - max(abs(e) for e in model.errors(t, y))
    near_envelope.terminal = True

    def crossing(t, y):
        return max(abs(e) * c.law.envelope(t) for e, c in zip(model.errors(t, y),
                                                               model.controllers)) - thr

    sol = solve_ivp(rhs, t_span, x, method=METHOD, rtol=RTOL, atol=ATOL,
                    events=(near_envelope, crossing))
    for t, y in zip(sol.t, sol.y.T):
        e = model.errors(t, y)
        on_step(t, max(abs(v) for v in e),
                max(abs(v) * c.law.envelope(t) for v, c in zip(e, model.controllers)))
    if sol.status == 1 and len(sol.t_events[0]):
        return sol.y[:, -1], list(sol.t_events[1]), ("envelope", float(sol.t_events[0][0]))
    if sol.status < 0:
        ratio = max(abs(e) for e in model.errors(sol.t[-1], sol.y[:, -1]))
        if ratio > 1.0 - 1e3 * ENVELOPE_MARGIN:  # the step size collapsed at the barrier
            return sol.y[:, -1], list(sol.t_events[1]), ("envelope", float(sol.t[-1]))
        return sol.y[:, -1], list(sol.t_events[1]), ("failed", sol.message)
    return sol.y[:, -1], list(sol.t_events[1]), None


def prefix(plant: str, eps: float, t0: float = grid.T0, fmus: Optional[str] = None) -> dict:
    """The unperturbed continuous loop from the scenario's initial state to t0: {"state",
    "residual" (max |Delta1| over the accepted steps in [T, t0]), "u_cmd": None}.

    plant: "chain" or "aircraft"; eps: regularisation width; t0: perturbation time (s); fmus: as
    for :func:`gptc_studies.domain.discrete.loop`."""
    model = Model(plant, eps, fmus=fmus)
    late = [0.0]

    def on_step(t, ratio, delta):
        if t >= grid.T:
            late[0] = max(late[0], delta)

    x, _, failure = _integrate(model, (0.0, t0), model.x0, grid.THRESHOLD, on_step)
    if failure:
        raise RuntimeError(f"the unperturbed continuous {plant} loop failed: {failure}")
    return {"state": [float(v) for v in x], "residual": late[0], "u_cmd": None}


def perturbed(plant: str, eps: float, kind: grid.Kind, size: float, saved: dict,
              t0: float = grid.T0, fmus: Optional[str] = None) -> dict:
    """The outcome of one perturbation in continuous time (keys as
    :func:`gptc_studies.domain.discrete.perturbed`; ``u_cmd`` is None).

    plant, eps: the loop; kind, size: the perturbation; saved: :func:`prefix`'s result; t0: its
    time (s); fmus: as for :func:`gptc_studies.domain.discrete.loop`."""
    params = kind.parameters(size, t0)
    model = Model(plant, eps, params, fmus)
    thr = discrete.threshold(saved["residual"])
    end = t0 + grid.T + grid.WINDOW
    edges = sorted({t0, end} | ({t0 + grid.PULSE_WIDTH} if not kind.timed else set()))
    x = model.kick(saved["state"])
    peak, crossings, failure = [0.0], [], None

    def on_step(t, ratio, delta):
        peak[0] = max(peak[0], ratio)

    above = model.errors(t0, x)
    above = max(abs(e) * c.law.envelope(t0) for e, c in zip(above, model.controllers)) >= thr
    for a, b in zip(edges[:-1], edges[1:]):
        x, found, failure = _integrate(model, (a, b), x, thr, on_step)
        crossings += found
        if failure:
            break
    row = {"outcome": "late", "reconvergence": None, "t_fail": None, "threshold": thr,
           "error": "", "peak": peak[0], "u_cmd": None}
    # the state is above the threshold after an odd number of crossings from "above at t0"
    last = max(crossings) if crossings else (t0 if above else None)
    below_at_end = (len(crossings) % 2 == 1) == above
    row["last_above"] = None if last is None else last - t0
    if failure:
        row.update(outcome=failure[0], t_fail=failure[1] if failure[0] == "envelope" else None,
                   error=str(failure[1]) if failure[0] == "failed" else "")
    elif below_at_end and (last is None or last - t0 <= grid.T):
        row.update(outcome="ok", reconvergence=0.0 if last is None else last - t0)
    return row

