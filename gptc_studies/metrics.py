"""Tracking metrics of a run, per controller component (channel), from the controller's own
outputs delta1 (Delta1 = x1 - x1d in chain units) and rho (the envelope), recorded by the master.

Times are those of the result rows (the convention of every report, master/run.py's summary
included: the communication point at which the master read the value).  Row k + 1 holds what
the controller computed from the sample at t_k, so a time here is one step h after the sample
it describes.  Row 0 (the outputs after initialisation) is left out: there u is the control in
flight before the first law evaluation, not one the law computed.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Optional

import numpy as np

from master.results import Result


@dataclass
class TrackingMetrics:
    """The metrics of one controller component (module docstring): times in s, Delta1 in chain
    units; max_abs_u, max_abs_u_cmd: the peaks of |u| and |u_cmd|.

    Boundaries (rows 1.. only, at their own times t_k): "below b" is strict, |Delta1| < b (a
    row at b, or NaN, is not below); t_in_rhoT, t_below_1e3, t_below_1e6 are the time of the
    row after the last row not below (:func:`stays_below`: the first row's time, t_1 = start +
    h, if every row is below; None if the last row is not); envelope_left_at is the first row
    with |Delta1| >= rho (touching is leaving); "t >= T" includes the row at T
    (residual_after_T: NaN without such a row; tv_u_after_T: the sum of |u_(k+1) - u_k| over
    consecutive rows both at t >= T, 0 with fewer than two); iae is the trapezoidal integral
    from t_1 to the last row; reconvergence is :func:`stays_below` (1e-6) over the rows at t >=
    t0, minus t0."""

    t_in_rhoT: Optional[float]       # enters and stays inside rhoT from this time on
    t_below_1e3: Optional[float]     # |Delta1| < 1e-3 from this time on
    t_below_1e6: Optional[float]     # |Delta1| < 1e-6 from this time on
    envelope_left_at: Optional[float]  # first time |Delta1| >= rho(t), None if never
    residual_after_T: float          # max |Delta1| for t >= T
    max_abs_u: float
    max_abs_u_cmd: float
    tv_u_after_T: float              # total variation of u for t >= T (chattering)
    iae: float                       # integral of |Delta1| dt
    reconvergence: Optional[float] = None  # after a late perturbation at t0: time to stay < 1e-6

    def as_dict(self):
        """{metric: value}, in the order of the fields."""
        return asdict(self)


def stays_below(t: np.ndarray, value: np.ndarray, bound: float) -> Optional[float]:
    """The first of the times ``t`` from which |value| < bound until the end (None if not at
    the end)."""
    bad = np.nonzero(~(np.abs(value) < bound))[0]
    if bad.size == 0:
        return float(t[0])
    if bad[-1] == len(t) - 1:
        return None
    return float(t[bad[-1] + 1])


def tracking_metrics(result: Result, controller: str, T: float, rhoT: float,
                     t0: Optional[float] = None) -> TrackingMetrics:
    """Metrics of one controller component of the ``result``; T: its predefined time (s); rhoT:
    its envelope from T on; t0: time of a late perturbation (global scenarios)."""
    rows = slice(1, None)  # row 0: before the first law evaluation (module docstring)
    t = result.column("time")[rows]
    d = result.column(f"{controller}.delta1")[rows]
    rho = result.column(f"{controller}.rho")[rows]
    u = result.column(f"{controller}.u")[rows]
    u_cmd = result.column(f"{controller}.u_cmd")[rows]
    left = np.nonzero(np.abs(d) >= rho)[0]
    late = t >= T
    reconv = None
    if t0 is not None:
        after = t >= t0
        below = stays_below(t[after], d[after], 1e-6)
        reconv = None if below is None else below - t0
    return TrackingMetrics(
        t_in_rhoT=stays_below(t, d, rhoT), t_below_1e3=stays_below(t, d, 1e-3),
        t_below_1e6=stays_below(t, d, 1e-6),
        envelope_left_at=float(t[left[0]]) if left.size else None,
        residual_after_T=float(np.max(np.abs(d[late]))) if late.any() else float("nan"),
        max_abs_u=float(np.max(np.abs(u))), max_abs_u_cmd=float(np.max(np.abs(u_cmd))),
        tv_u_after_T=float(np.sum(np.abs(np.diff(u[late])))) if late.sum() > 1 else 0.0,
        iae=float(np.trapezoid(np.abs(d), t)), reconvergence=reconv)


def perturbation_time(data: dict) -> Optional[float]:
    """t0 of a late perturbation in the plant's parameters of the scenario dict ``data`` (a
    kick at kick_time, an unmatched pulse at du_pulse_start), if any."""
    p = data["components"].get("plant", {}).get("parameters", {})
    if any(v for k, v in p.items() if k.startswith("kick_") and k != "kick_time"):
        return float(p.get("kick_time", 0.0))
    if p.get("du_eq") and p.get("du_pulse_amp"):
        return float(p.get("du_pulse_start", 0.0))
    return None
