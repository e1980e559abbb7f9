"""What the guarantee report's lines say beyond the numbers: the unit of a channel's chain, the
actuator condition's line (the column, its value and time, the peak as the actuator table shows
it, the limit and its source) and the conditions a verdict is established under."""

from __future__ import annotations

import math
from typing import Optional

from .channels import Channel, ObserverChannel

#: what a limit of each kind bounds, as condition lines name it
_LIMITED = {"deflection": "servo command", "deflection_rate": "servo rate",
            "body_rate": "body rate", "control": "control"}


def row_name(kind: str, column: str) -> str:
    """The actuator table's row name of a limited ``column`` (component.variable) of a limit of
    ``kind`` (deflection: the command row; deflection_rate: the rate row)."""
    return {"deflection": f"{column} (command)", "deflection_rate": f"{column} rate"}.get(
        kind, column)


def limit_line(p: dict) -> str:
    """One limit's condition line: the column first beyond it and the value then, the peak as
    the actuator table shows it (its row, value, time), the other columns beyond it, the limit
    and its source.

    Parameters: p, one item of :func:`gptc_studies.guarantee.analysis.limit_peaks`."""
    lim = p["limit"]
    need = f"needs <= {lim.display()} ({_LIMITED[lim.kind]} limit {lim.name}, {lim.source})"
    peak = (f"peak {row_name(lim.kind, p['peak_column'])} {lim.display(p['peak'])} at t = "
            f"{p['at']:.4g} s" if p["peak_column"] else "no sample")
    if p["within"]:
        return f"{peak}, {need}"
    others = [row_name(lim.kind, c) for c in p["beyond"] if c != p["first_column"]]
    return (f"{row_name(lim.kind, p['first_column'])} {lim.display(p['at_first'])} at t = "
            f"{p['first_exceeded']:.4g} s, the first sample beyond; {peak}"
            + (f"; also beyond: {', '.join(others)}" if others else "") + f"; {need}")


def chain_unit(ch: Channel, sc) -> str:
    """The unit of the channel's chain (Delta1, rho, tol), with a leading space ("" for a
    dimensionless chain): the unit of the plant output feeding x1 scaled by ``unit_scale``
    ("deg" for rad x 180/pi).  Parameters: ch, the channel; sc, its scenario."""
    scale = ch.params["unit_scale"]
    src = ch.states[0] if ch.states else None
    var = sc.components[src[0]].variables.get(src[1]) if src else None
    unit = None if var is None else var.unit
    if unit == "rad" and abs(scale - 180.0 / math.pi) <= 1e-9 * scale:
        return " deg"
    if scale == 1.0:
        return "" if unit in (None, "", "1") else f" {unit}"
    return f" ({scale:g} x {unit or '1'})"


def under_controller(ch: Channel, sc, plant: Optional[str], obs: Optional[ObserverChannel],
                     h: float, tol: float) -> str:
    """The conditions a controller's verdict is established under (the verdict line's
    parenthesis): its law and envelope, the plant, the observer, h and tol.

    Parameters: ch, the channel; sc, its scenario; plant, the plant component (None: none);
    obs, its observer (None: none); h, the step (s); tol, the settling tolerance."""
    P, cu = ch.params, chain_unit(ch, sc)
    fmu = f"{plant} ({sc.components[plant].fmu.name})" if plant else "none"
    return (f"chain order n = {ch.n}, T = {P['T']:g} s, (alpha, p, q, mu) = ({P['alpha']:g}, "
            f"{P['p']:g}, {P['q']:g}, {P['mu']:g}), rho0 = {P['rho0']:g}{cu} -> rhoT = "
            f"{P['rhoT']:g}{cu}, eps = {P['eps']:g}; plant {fmu}"
            + (f"; observer {obs.name} (T1 = {obs.params['T1']:g} s)" if obs else "; no observer")
            + f"; h = {h:g} s, tol = {tol:g}{cu}")


def under_observer(o: ObserverChannel, h: float, tol: float) -> str:
    """The conditions an observer's verdict is established under: its law, the controller it
    feeds, h and tol.  Parameters: o, the observer channel; h, the step (s); tol, the
    tolerance on beta |e_tilde|."""
    P = o.params
    return (f"T1 = {P['T1']:g} s, (alpha1, p1, q1, mu1) = ({P['alpha1']:g}, {P['p1']:g}, "
            f"{P['q1']:g}, {P['mu1']:g}), beta = {P['beta']:g}"
            + (f", feeding {o.controller}" if o.controller else "")
            + f"; h = {h:g} s, tol = {tol:g}")
