"""One late perturbation of the sampled-data loop, run on the monolithic reference
(:mod:`gptc_studies.monolithic`, which equals the co-simulation of the FMUs bit for bit, events
included: tests/gptc_studies/test_monolithic_events.py).

The loop is run once without a perturbation up to two steps before t0 (:func:`prefix`), and its
state saved (``state()``, the analogue of fmi2GetFMUstate); every perturbation of that (plant, h,
eps) then starts from it in a loop whose plant has the perturbation (:func:`perturbed`), which
continues exactly as a run with the perturbation from t = 0 would (the state before t0 does not
depend on it; tested).  A run ends when the outcome is known:

- ``ok``: every channel's |Delta1| is below the threshold (:data:`gptc_studies.domain.grid.THRESHOLD`)
  from a sample t_r <= t0 + T on, for :data:`~gptc_studies.domain.grid.WINDOW` s; the reconvergence
  time is t_r - t0, with t_r the sample after the last one at or above the threshold, the
  convention of :func:`gptc_studies.metrics.tracking_metrics`;
- ``late``: not so at t0 + T + WINDOW (above the threshold after t0 + T, or below it for less than
  the window);
- ``envelope``: a controller raised EnvelopeViolation (|Delta1| >= rho at a sample: the tan of
  eq. 19 is singular there; the loop cannot go on);
- ``failed``: any other error (a non-finite state, a singular linearisation).

The time of a sample is t_k = start + k h, and Delta1 at t_k is the controller's output of the
step from t_k (what it computed from the sample).  The threshold is THRESHOLD or, where the
unperturbed loop's residual after T is not far below it (eps = 1e-2), ten times that residual.
"""

from __future__ import annotations

import math
from typing import Dict, Optional

from master import scenario

from gptc_studies import monolithic

from . import grid


def _loop_class(plant: str):
    return monolithic.ChainLoop if plant == "chain" else monolithic.AircraftLoop


def loop(plant: str, h: float, eps: float, params: Optional[dict] = None,
         kick_timing: str = "step", fmus: Optional[str] = None):
    """A fresh monolithic loop of the plant at (h, eps) with extra plant parameters.

    plant: "chain" or "aircraft"; h: step (s); eps: regularisation width; params: plant
    parameters to set (a perturbation); kick_timing: "step" or "sample"; fmus: the folder of the
    FMUs that give the defaults (:func:`gptc_studies.domain.grid.scenario_data`)."""
    data = grid.scenario_data(plant, h, eps, fmus=fmus)
    data["components"]["plant"]["parameters"].update(params or {})
    sc = scenario.from_dict(data, base=grid.SCENARIOS)
    return _loop_class(plant)(sc, kick_timing)


def save_step(h: float, t0: float = grid.T0) -> int:
    """The index of the step (of h seconds) at which the prefix is saved: two steps before t0."""
    return int(round(t0 / h)) - 2


def prefix(plant: str, h: float, eps: float, t0: float = grid.T0,
           fmus: Optional[str] = None) -> dict:
    """Run the unperturbed loop to two steps before t0 and return {"state": the saved state,
    "residual": max |Delta1| over the samples in [T, t0) of every channel, "u_cmd": max |u_cmd|
    over them}.

    plant: "chain" or "aircraft"; h: step (s); eps: regularisation width; t0: perturbation time;
    fmus: as for :func:`loop`."""
    lp = loop(plant, h, eps, fmus=fmus)
    controllers = grid.PLANTS[plant].controllers
    residual = u_cmd = 0.0
    for _ in range(save_step(h, t0)):
        t = lp.t
        lp.step()
        if t >= grid.T:
            residual = max(residual, max(abs(lp.out[(c, "delta1")]) for c in controllers))
            u_cmd = max(u_cmd, max(abs(lp.out[(c, "u_cmd")]) for c in controllers))
    return {"state": lp.state(), "residual": residual, "u_cmd": u_cmd}


def threshold(residual: float) -> float:
    """The reconvergence threshold for a loop whose unperturbed residual is ``residual``."""
    return max(grid.THRESHOLD, 10.0 * residual)


def perturbed(plant: str, h: float, eps: float, kind: grid.Kind, size: float, timing: str,
              saved: dict, t0: float = grid.T0, fmus: Optional[str] = None) -> Dict[str, object]:
    """The outcome of one perturbation (module docstring), continued from the prefix ``saved``.

    plant, h, eps: the loop; kind, size: the perturbation (size in the kind's unit); timing:
    "step" or "sample"; saved: :func:`prefix`'s result for (plant, h, eps, t0); t0: its time;
    fmus: as for :func:`loop`.
    Returns {"outcome", "reconvergence" (s after t0, or None), "t_fail" (s, or None),
    "peak" (max |Delta1| / rho after t0), "u_cmd" (max |u_cmd| after t0), "threshold",
    "last_above" (the last sample at or above the threshold, s after t0), "error" (message of
    a failure)}."""
    lp = loop(plant, h, eps, kind.parameters(size, t0), timing, fmus)
    lp.restore(saved["state"])
    controllers = grid.PLANTS[plant].controllers
    thr = threshold(saved["residual"])
    end = t0 + grid.T + grid.WINDOW
    peak = u_max = 0.0
    last_bad: Optional[float] = None
    row = {"outcome": "late", "reconvergence": None, "t_fail": None, "threshold": thr,
           "error": ""}
    t = lp.t
    try:
        while t < end - h / 2:
            t = lp.t
            lp.step()
            if t < t0 - h / 2:
                continue
            for c in controllers:
                d, rho = abs(lp.out[(c, "delta1")]), lp.out[(c, "rho")]
                peak = max(peak, d / rho)
                u_max = max(u_max, abs(lp.out[(c, "u_cmd")]))
                if not d < thr:
                    last_bad = t
            if last_bad is not None and last_bad - t0 > grid.T + h / 2:
                break  # above the threshold after t0 + T: late, whatever follows
            quiet_since = t0 if last_bad is None else last_bad + h
            if t + h - quiet_since >= grid.WINDOW - h / 2:
                if quiet_since - t0 <= grid.T + h / 2:
                    row.update(outcome="ok", reconvergence=max(0.0, quiet_since - t0))
                break
    except Exception as exc:  # the outcome of this perturbation, not a bug of the study
        name = type(exc).__name__
        row.update(outcome="envelope" if name == "EnvelopeViolation" else "failed", t_fail=t,
                   error=f"{name}: {exc}")
    row.update(peak=peak, u_cmd=u_max if math.isfinite(u_max) else float("inf"),
               last_above=None if last_bad is None else last_bad - t0)
    return row
