"""The guarantee report of one run: for every controller and observer channel, what the theory
promises (Lemma 1 / Theorem 2) and what the run achieved, the conditions under which the promise
holds checked on the run, and a verdict.

Theory (per channel):

- controller (order n, law u_pt with N = n): V_n = sum e_i^2 / 2 obeys Lemma 1 (eqs. 35-38) once
  d_hat = d, so V_n reaches 0 by the closed-form time t_s(V_n(0)) (``gptc.laws.settling_time``
  from V0 = V_n at the first sample, e_i from ``gptc.backstepping``), below 2T/pi < T; the
  paper's predefined bound is T.  After a late perturbation at t0 the same holds from the
  largest V_n in the 0.2 s after t0: reconvergence within T of t0 (Remarks 5-6).
- observer (eq. 12, N = 1, eps = 0): e_tilde reaches 0 by t_s(e_tilde(0)) < 2 T1 / pi < T1.

Achieved: the time from which |Delta1| stays inside rhoT and below the stated tolerance ``tol``
(until a late perturbation, if any), the margin to the envelope min (1 - |Delta1| / rho) and when,
the peak |u|; for the observer the time from which beta |e_tilde| = |dbar - d_hat| (the discrete
eq. 15, dbar the step average of d) stays below tol, and the time it reaches its sampling-limited
error (:func:`gptc_studies.guarantee.criteria.observer_floor`).

Times are those of the result rows (the convention of master/run.py's summary: the
communication point at which the master read the value; a controller's output there was computed
from the sample one step h earlier).

Conditions (each met / violated / unknown / n/a, with its number and bound):

1. initial error inside the envelope: |Delta1(0)| / rho0 < 1 (Theorem 2's domain);
2. sampling near zero: h (a + b eps^(-alpha)) < c_n, 3. sampling near the envelope:
   h max k1 < c_n (see :mod:`gptc_studies.guarantee.criteria` for the derivation of c_n);
4. regularisation width: eps > 0 and the finite-time region |e1| > eps reaches the tolerance,
   2 rhoT eps / pi <= tol (below it the decay is exponential, eq. 35 still holds);
5. actuators within their limits (saturation never acts): the plant's limit warnings and every
   limit of the scenario or of ``--limits`` (the theory assumes unbounded inputs);
6. observer faster than the controller: T1 < T (the bound presumes d_hat = d);
7. a late perturbation inside the domain the global-claim study measured (docs/global_domain.json),
   judged only when the run is the loop the study measured (:mod:`gptc_studies.guarantee.studied`:
   the same components, parameters but the initial state, connections, h, eps, kick timing;
   t0 >= T, another t0 named with its distance); otherwise "outside the measured domain: not
   assessed" (unknown) with every difference ("controller.n = 2 vs 3").

Each condition's line (``Condition.short``, the tables' cells) names its quantity, the channel or
actuator column it is about, its unit and where the number comes from (a sample, a peak over the
run, a design value, the sampling criterion, the study), e.g. "plant.dx_c (command) 28.49 deg at
t = 0 s, the first sample beyond; peak plant.dx_c (command) 47.42 deg at t = 0.005 s; needs <= 20
deg (servo command limit delta, --limits)": the peak as the actuator table shows it.

Verdict per channel: "applies and is met" (no condition violated, outcome met); "applies and is
violated (a bug)" (no condition violated, outcome not met); "does not apply" (a condition
violated: named, earliest onset first, whatever the outcome); "not assessed (the run is too
short to judge)" (no condition violated, and the run ended, without a failure, before the time
its outcome is judged at: T, T1 for an observer, t0 + T after a late perturbation; the line
names that time and the run's end).  Unknown conditions are listed
with their lines, a domain condition that is met (a study's verdict carried over) too.  Every
verdict states the conditions it was established under (``ChannelReport.under``: the law and
envelope, the plant, the observer, h, tol).
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from gptc.backstepping import GPTController
from gptc.laws import PTLaw, settling_time
from gptc.observer import OBSERVER_LAW_NAMES, observer_law
from gptc.performance import PerformanceFunction
from gptc_studies.metrics import stays_below

from . import criteria, domain
from .channels import Actuators, Channel, ObserverChannel
from .limits import Limit, merge, parse_limits, scenario_limits
from .wording import chain_unit, limit_line, under_controller, under_observer

MET, VIOLATED, UNKNOWN, NA = "met", "violated", "unknown", "n/a"
APPLIES_MET = "applies and is met"
APPLIES_VIOLATED = "applies and is violated (a bug)"
DOES_NOT_APPLY = "does not apply"
NOT_ASSESSED = "not assessed (the run gave no samples)"
TOO_SHORT = "not assessed (the run is too short to judge)"
#: the verdicts that make ``gptc guarantee`` exit 1
UNSETTLED = (APPLIES_VIOLATED, NOT_ASSESSED, TOO_SHORT)
DEFAULT_TOL = 1e-6
DOMAIN = "late perturbation inside the measured domain"  # the condition a study decides
PERTURBATION_WINDOW = 0.2  # s after t0 in which the largest V_n is taken


@dataclass
class Condition:
    """One condition of the guarantee, checked on the run."""

    name: str                       # e.g. "sampling near zero"
    status: str                     # met / violated / unknown / n/a
    value: str                      # the run's number
    bound: str                      # what it must stay below (or the rule)
    detail: str = ""                # how the number came about
    onset: Optional[float] = None   # when it was first violated (s), if it was
    short: str = ""                 # the number against its bound, for tables


@dataclass
class ChannelReport:
    """Theory against the run for one controller or observer channel."""

    name: str                                   # the component
    kind: str                                   # "controller" or "observer"
    theory: Dict[str, Optional[float]]          # what the theory promises, by name (s, ...)
    achieved: Dict[str, Optional[float]]        # what the run achieved, by name
    conditions: List[Condition]                 # the conditions of the promise
    outcome_met: bool                           # the promise kept on the run
    outcome: str                                # the outcome in words
    verdict: str = ""                           # APPLIES_MET, ..., set by _verdict
    because: str = ""                           # the verdict's reasons
    sampled: bool = True                        # False: the run gave no sample of the channel
    under: str = ""                             # the conditions the verdict was established under
    too_short: bool = False                     # the run ended (no failure) before the judgement


@dataclass
class ActuatorRow:
    """One row of the actuator table: the variable ``name`` (a command, a deflection or its
    rate), its ``peak`` |value| (rad for the servos) and when (``at``, s), the ``limit`` on it
    (text and source) if any and whether the peak stays ``within`` it, and the peak as the table
    shows it (``display``)."""

    name: str
    peak: float
    at: Optional[float]
    limit: Optional[str] = None
    within: Optional[bool] = None
    display: str = ""


@dataclass
class GuaranteeReport:
    """The report of one run (module docstring): the ``scenario`` file, its ``description``,
    step ``h``, ``stop`` time and tolerance ``tol``; the run's ``failure`` message and
    ``failure_time`` (None: it ended well); the late ``perturbation`` (as a dict) and the
    ``domain_note`` (which domain study was read, or why none); the reports of the
    ``channels``, the ``actuators`` table and the FMUs' ``warnings``."""

    scenario: str
    description: str
    h: float
    stop: float
    tol: float
    failure: Optional[str]
    failure_time: Optional[float]
    reached: float                               # last time the run reached
    perturbation: Optional[dict]
    domain_note: str
    channels: List[ChannelReport] = field(default_factory=list)
    actuators: List[ActuatorRow] = field(default_factory=list)
    warnings: List[str] = field(default_factory=list)
    result: object = field(default=None, repr=False)   # the master.cosim.Result analysed

    def as_dict(self) -> dict:
        """The report as plain data (dataclasses.asdict), without the result."""
        d = asdict(self)
        d.pop("result", None)
        return d

    def channel(self, name: str) -> ChannelReport:
        """The report of the channel (component) ``name``; StopIteration if none."""
        return next(c for c in self.channels if c.name == name)


_FAIL_AT = re.compile(r"at t = ([-+0-9.eE]+)")


# --------------------------------------------------------------------------- analysis

def _fmt(v: Optional[float], unit: str = "") -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    return f"{v:.3g}{(' ' + unit) if unit else ''}"


def _column(result, name) -> Optional[np.ndarray]:
    return result.column(name) if result is not None and name in result.names else None


def _errors_at(ch: Channel, ctl: GPTController, result, row: int, t: float) -> Optional[list]:
    """e_1..e_n (eq. 20) of the channel at the result row (the plant's outputs there)."""
    scale = ch.params["unit_scale"]
    try:
        x = [scale * float(result.column(f"{c}.{v}")[row]) for c, v in ch.states]
        ref = [scale * float(result.column(f"{r[0]}.{r[1]}")[row]) if isinstance(r, tuple)
               else scale * float(r) for r in ch.reference]
        return list(ctl.control(t, x, ref).errors)
    except (ArithmeticError, ValueError, KeyError):
        return None


def _lemma1(law_params: Dict[str, float], v0: float) -> float:
    """t_s(V0) of Lemma 1 with equality (closed form, ``gptc.laws.settling_time``)."""
    law = PTLaw(*(law_params[k] for k in ("alpha", "T", "p", "q", "mu")))
    return settling_time(law, math.sqrt(2.0 * v0))


def _window(t, lo, hi):
    return (t >= lo) & (t < hi)


def _actuator_rows(result, act: Actuators, h: float, chans: Sequence[Channel]
                   ) -> List[ActuatorRow]:
    rows: List[ActuatorRow] = []
    if result is None:
        return rows
    t = result.column("time")
    deg = 180.0 / math.pi

    def peak(values, times):
        if values.size == 0:
            return 0.0, None
        k = int(np.argmax(np.abs(values)))
        return float(abs(values[k])), float(times[k])

    for ch in chans:
        u = _column(result, f"{ch.name}.u")
        if u is not None:
            p, at = peak(u, t)
            rows.append(ActuatorRow(f"{ch.name}.u", p, at, display=f"{p:.4g}"))
    if act.plant:
        for s in act.servos:
            c = _column(result, f"{act.plant}.{s}_c")
            d = _column(result, f"{act.plant}.{s}")
            if c is not None:
                p, at = peak(c, t)
                rows.append(ActuatorRow(f"{act.plant}.{s}_c (command)", p, at,
                                        display=f"{p * deg:.4g} deg"))
            if d is not None:
                p, at = peak(d, t)
                rows.append(ActuatorRow(f"{act.plant}.{s}", p, at, display=f"{p * deg:.4g} deg"))
                if d.size > 1:
                    p, at = peak(np.diff(d) / h, t[1:])
                    rows.append(ActuatorRow(f"{act.plant}.{s} rate", p, at,
                                            display=f"{p * deg:.4g} deg/s"))
        for w in act.rates:
            d = _column(result, f"{act.plant}.{w}")
            if d is not None:
                p, at = peak(d, t)
                rows.append(ActuatorRow(f"{act.plant}.{w}", p, at, display=f"{p * deg:.4g} deg/s"))
    return rows


def limit_series(kind: str, v: np.ndarray, t: np.ndarray, h: float):
    """(|values|, times) of a limited column ``v`` of a limit of ``kind``, on the run's times
    ``t`` and step h, each at the time of its result row (master/run.py's convention): a servo
    rate from the differences of the deflections (at the row ending the step), anything else
    (commands, controls, body rates, deflections) at every row."""
    if kind == "deflection_rate":
        return np.abs(np.diff(v)) / h, t[1:]
    return np.abs(v), t


def limit_peaks(result, limits: List[Limit], h: float) -> List[dict]:
    """For each limit: the run's peak over its columns, when and in which column
    (``peak_column``), and whether it stays within (else the first time beyond it, the value
    then and its column, ``first_column``, the earliest column first on a tie; ``beyond``, every
    column that goes beyond it).

    Parameters: result, the run; limits, the limits; h, the communication step."""
    out = []
    if result is None:
        return out
    t = result.column("time")
    for lim in limits:
        best, at, first, at_first, col_peak, col_first = 0.0, None, None, None, None, None
        beyond = []
        for col in lim.variables:
            v = _column(result, col)
            if v is None or v.size < 2:
                continue
            vals, times = limit_series(lim.kind, v, t, h)
            k = int(np.argmax(vals))
            if vals[k] > best:
                best, at, col_peak = float(vals[k]), float(times[k]), col
            over = np.nonzero(vals > lim.value * (1 + 1e-12))[0]
            if over.size:
                beyond.append(col)
            if over.size and (first is None or times[over[0]] < first):
                first, at_first, col_first = float(times[over[0]]), float(vals[over[0]]), col
        out.append({"limit": lim, "peak": best, "at": at, "peak_column": col_peak,
                    "within": first is None, "first_exceeded": first, "at_first": at_first,
                    "first_column": col_first, "beyond": beyond})
    return out


def checked_inputs(data: dict, prepared, limits_text: Optional[str], tol: float) -> List[Limit]:
    """The actuator limits of the report (the scenario's and ``--limits``), ``tol`` checked:
    what :func:`report_of` refuses, found before anything is run.

    Parameters: data, the scenario dict; prepared, as for :func:`report_of`; limits_text, a
    ``--limits`` value; tol, the settling tolerance.  Raises LimitsError, ValueError (tol)."""
    if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol > 0.0):
        raise ValueError(f"--tol must be a finite number > 0, got {tol!r}")
    _sc, chans, _obs, act = prepared
    return merge(scenario_limits(data, act), parse_limits(limits_text, act, chans))


def report_of(path: Path, data: dict, prepared, result, failure: Optional[str] = None,
              warnings: Sequence[str] = (), limits_text: Optional[str] = None,
              tol: float = DEFAULT_TOL, domain_path: Path = domain.DEFAULT_PATH
              ) -> GuaranteeReport:
    """The report of a run that has been made (module docstring): an analysis of its Result,
    running nothing (gptc_studies.guarantee.runner runs the scenario and calls this).

    Parameters: path, the scenario file (named in the report); data, the scenario dict;
    prepared, (scenario with the report's variables recorded, controller channels, observers,
    actuators) from :func:`gptc_studies.guarantee.runner.prepare`; result, the run's Result
    (or the partial Result of a failed run, or None if it reached no sample); failure, the
    run's failure message (None: it ended well); warnings, the FMUs' warning lines of the run;
    limits_text, a ``--limits`` value (see :mod:`gptc_studies.guarantee.limits`), added to the
    scenario's own limits; tol, the settling tolerance on |Delta1| (chain units) and on beta
    |e_tilde|; domain_path, the global-claim domain study.
    Raises LimitsError (invalid limits), ValueError (tol)."""
    limits = checked_inputs(data, prepared, limits_text, tol)
    path = Path(path)
    sc, chans, obs, act = prepared
    warnings = list(warnings)
    h = sc.step
    reached = float(result.column("time")[-1]) if result is not None else sc.start
    m = _FAIL_AT.search(failure or "")
    failure_time = float(m.group(1)) if m else (reached if failure else None)
    plant = act.plant
    plant_params = data["components"].get(plant, {}).get("parameters", {}) if plant else {}
    plant_kind = "aircraft" if act.servos else "chain"
    pert = domain.perturbation_of(plant_params, plant_kind)
    entries, note = domain.load(domain_path)
    rep = GuaranteeReport(str(path), sc.description, h, sc.stop, tol, failure, failure_time,
                          reached, asdict(pert) if pert else None, note, warnings=warnings,
                          result=result)
    rep.actuators = _actuator_rows(result, act, h, chans)
    peaks = limit_peaks(result, limits, h)
    for row in rep.actuators:
        for p in peaks:
            if row.name.split(" ")[0] in p["limit"].variables and (
                    (p["limit"].kind == "deflection_rate") == row.name.endswith(" rate")):
                row.limit = p["limit"].display() + f" ({p['limit'].source})"
                row.within = p["within"]
    shared = _shared_conditions(rep, peaks, warnings, pert, entries, note, plant_kind, chans,
                                sc, plant)
    obs_by_name = {o.name: o for o in obs}
    for ch in chans:
        rep.channels.append(_controller(ch, rep, result, sc, shared, pert,
                                        obs_by_name.get(ch.observer)))
        rep.channels[-1].under = under_controller(ch, sc, plant, obs_by_name.get(ch.observer),
                                                  h, tol)
    for o in obs:
        rep.channels.append(_observer(o, rep, result, sc))
        rep.channels[-1].under = under_observer(o, h, tol)
    for c in rep.channels:
        _verdict(c)
    return rep


def _shared_conditions(rep, peaks, warnings, pert, entries, note, plant_kind, chans, sc, plant):
    """Conditions common to every channel: actuators, late perturbation domain."""
    out = []
    active = [w for w in warnings if "limit active" in w]
    exceeded = [p for p in peaks if not p["within"]]
    if not peaks and not active:
        out.append(Condition("actuators within their limits", NA, "no limit set", "-",
                             "the scenario and --limits set no actuator limit"))
    else:
        onset = min([p["first_exceeded"] for p in exceeded] + [_warning_time(w) for w in active
                                                               if _warning_time(w) is not None]
                    or [None], key=lambda v: math.inf if v is None else v)
        ordered = sorted(exceeded, key=lambda p: p["first_exceeded"])
        acted = [f"{plant} {w.split(': ', 1)[-1]} (the plant's warning)" for w in active]
        bound = ", ".join(f"{p['limit'].name} <= {p['limit'].display()}" for p in peaks) or \
            "the plant's limits"
        bad = bool(exceeded or active)
        lines = [limit_line(p) for p in (ordered if bad else peaks)] + acted
        if bad:
            short = lines[0] + (f" (and {len(lines) - 1} more: see the JSON)"
                                if len(lines) > 1 else "")
        else:
            short = "; ".join(lines)
        out.append(Condition("actuators within their limits", VIOLATED if bad else MET,
                             "; ".join(lines), bound,
                             "saturation acts: the loop is no longer the one Theorem 2 is about"
                             if bad else "", onset, short))
    if pert is None:
        out.append(Condition(DOMAIN, NA,
                             "no late perturbation", "-"))
    else:
        eps = chans[0].params["eps"] if chans else 0.0
        T = max((c.params["T"] for c in chans), default=0.0)
        a = domain.assess(entries, note, sc, plant, plant_kind, pert, eps, T)
        out.append(Condition(DOMAIN, a.status,
                             f"{pert.kind} of {pert.size:g} at t0 = {pert.t0:g} s",
                             "study boundaries", a.detail,
                             pert.t0 if a.status == VIOLATED else None, a.short))
    return out


def _warning_time(line: str) -> Optional[float]:
    m = re.search(r"from t = ([-+0-9.eE]+)", line)
    return float(m.group(1)) if m else None


def _controller(ch: Channel, rep: GuaranteeReport, result, sc, shared, pert,
                obs: Optional[ObserverChannel]) -> ChannelReport:
    P = ch.params
    h, tol = rep.h, rep.tol
    law = PTLaw(P["alpha"], P["T"], P["p"], P["q"], P["mu"], N=ch.n, eps=P["eps"])
    env = PerformanceFunction(P["rho0"], P["rhoT"], P["T"])
    ctl = GPTController(ch.n, law, env)
    T, rhoT = P["T"], P["rhoT"]
    cn = criteria.zoh_chain_limit(ch.n)
    theory: Dict[str, Optional[float]] = {"T": T, "2T/pi": 2 * T / math.pi, "lemma1": None}
    achieved: Dict[str, Optional[float]] = {}
    conds: List[Condition] = []
    t0_run = sc.start
    cu = chain_unit(ch, sc)
    x1_name = ".".join(ch.states[0]) if ch.states and ch.states[0] else "x1"
    e0 = _errors_at(ch, ctl, result, 0, t0_run) if result is not None else None
    d = _column(result, f"{ch.name}.delta1")
    rows_ok = d is not None and d.size > 1
    if rows_ok:
        t = result.column("time")[1:]
        d = d[1:]
        rho = result.column(f"{ch.name}.rho")[1:]
        u = result.column(f"{ch.name}.u")[1:]
    # 1. initial error
    delta0 = float(d[0]) if rows_ok else None
    if delta0 is None and e0 is None:
        conds.append(Condition("initial error inside rho0", UNKNOWN, "-", "< 1", "no sample",
                               short=f"|Delta1(0)|/rho0 ({ch.name}): no sample, needs < 1"))
    else:
        scale = P["unit_scale"]
        if delta0 is None:
            x1 = scale * float(result.column(f"{ch.states[0][0]}.{ch.states[0][1]}")[0])
            r0 = ch.reference[0]
            ref0 = scale * (float(result.column(f"{r0[0]}.{r0[1]}")[0]) if isinstance(r0, tuple)
                            else float(r0))
            delta0 = x1 - ref0
        ratio = abs(delta0) / P["rho0"]
        conds.append(Condition("initial error inside rho0", MET if ratio < 1 else VIOLATED,
                               f"|Delta1(0)|/rho0 = {ratio:.3g}", "< 1",
                               f"Delta1(0) = {delta0:.4g}{cu}, rho0 = {P['rho0']:g}{cu}",
                               None if ratio < 1 else t0_run,
                               f"|Delta1(0)|/rho0 = {abs(delta0):.4g}{cu} / {P['rho0']:g}{cu} = "
                               f"{ratio:.3g} ({ch.name}: x1 = {x1_name} at the first sample), "
                               "needs < 1 (Theorem 2's domain)"))
    if e0 is not None:
        v0 = 0.5 * sum(e * e for e in e0)
        theory["V0"] = v0
        theory["lemma1"] = _lemma1(P, v0)
    # 2, 3. sampling
    w0 = criteria.law_slope_at_zero(law)
    conds.append(Condition("sampling near zero", MET if h * w0 < cn else VIOLATED,
                           f"h (a + b eps^-alpha) = {_fmt(h * w0)}", f"< c_{ch.n} = {cn:.3f}",
                           f"slope of the regularised law at 0: {_fmt(w0)} 1/s, h = {h:g} s",
                           None if h * w0 < cn else t0_run,
                           f"h (a + b eps^-alpha) = {h:g} s x {_fmt(w0, '1/s')} = "
                           f"{_fmt(h * w0)} ({ch.name}: the law's slope at e = 0, a design "
                           f"value), needs < c_{ch.n} = {cn:.3f} (sampling criterion)"))
    if rows_ok:
        inside = np.abs(d) < rho
        k1 = np.full(d.shape, np.inf)
        k1[inside] = criteria.transform_gain(d[inside], rho[inside])
        k = int(np.argmax(k1))
        over = np.nonzero(h * k1 >= cn)[0]
        conds.append(Condition(
            "sampling near the envelope", MET if over.size == 0 else VIOLATED,
            f"h max k1 = {_fmt(h * float(k1[k]))} at t = {t[k]:.4g} s "
            f"(|Delta1|/rho = {abs(d[k]) / rho[k]:.3g})", f"< c_{ch.n} = {cn:.3f}",
            "k1 = pi sec^2(pi Delta1/(2 rho))/(2 rho), eq. 21" + (
                f"; first beyond at t = {t[over[0]]:.4g} s (|Delta1|/rho = "
                f"{abs(d[over[0]]) / rho[over[0]]:.3g})" if over.size else ""),
            float(t[over[0]]) if over.size else None,
            f"peak h k1 = {_fmt(h * float(k1[k]))} at t = {t[k]:.4g} s ({ch.name}: the gain of "
            f"the tan transform, eq. 21, at |Delta1|/rho = {abs(d[k]) / rho[k]:.3g}), needs < "
            f"c_{ch.n} = {cn:.3f} (sampling criterion)"
            + (f" (from t = {t[over[0]]:.4g} s)" if over.size else "")))
    else:
        conds.append(Condition("sampling near the envelope", UNKNOWN, "-", f"< c_{ch.n}",
                               "no sample recorded", short=f"peak h k1 ({ch.name}): no sample "
                               f"recorded, needs < c_{ch.n} = {cn:.3f} (sampling criterion)"))
    # 4. regularisation width
    floor = 2 * rhoT * P["eps"] / math.pi
    if P["eps"] <= 0.0:
        conds.append(Condition("regularisation width", VIOLATED, "eps = 0", "eps > 0",
                               "the derivatives of sig(e)^(1-alpha) in eqs. 26-34 are unbounded "
                               "at e = 0", t0_run,
                               f"eps = 0 ({ch.name}: the law is not regularised), needs eps > 0"))
    else:
        conds.append(Condition("regularisation width", MET if floor <= tol else VIOLATED,
                               f"2 rhoT eps / pi = {floor:.3g}", f"<= tol = {tol:g}",
                               f"eps = {P['eps']:g}: below |Delta1| ~ {floor:.3g} the law is "
                               "linear (exponential decay)", None if floor <= tol else t0_run,
                               f"2 rhoT eps / pi = {floor:.3g}{cu} ({ch.name}: the width of the "
                               f"law's linear region, a design value), needs <= tol = "
                               f"{tol:g}{cu}"))
    # 5, 7 shared; 6. observer speed
    if obs is not None:
        T1 = obs.params["T1"]
        conds.append(Condition("observer faster than the controller", MET if T1 < T else
                               VIOLATED, f"T1 = {T1:g} s", f"< T = {T:g} s",
                               f"observer {obs.name}", None if T1 < T else t0_run,
                               f"T1 = {T1:g} s ({obs.name}) vs T = {T:g} s ({ch.name}), "
                               "needs T1 < T"))
    else:
        conds.append(Condition("observer faster than the controller", NA, "no observer", "-"))
    conds += copy.deepcopy(shared)
    # achieved
    outcome, met = [], True
    if rows_ok:
        end = pert.t0 if pert is not None else math.inf
        first = t < end
        tt, dd = t[first], d[first]
        in_rhoT = stays_below(tt, dd, rhoT) if tt.size else None
        t_tol = stays_below(tt, dd, tol) if tt.size else None
        ran_to_end = rep.failure is None or (rep.failure_time or 0.0) >= end
        if not ran_to_end:
            in_rhoT = t_tol = None
        kicked = pert is not None and pert.t0 > 0.0  # judged at t0 + T, else at T
        judged_at = pert.t0 + T if kicked else T
        short = _ends_before(rep, judged_at)
        achieved["t_in_rhoT"], achieved["t_tol"] = in_rhoT, t_tol
        ratio = np.abs(d) / rho
        k = int(np.argmax(ratio))
        achieved["margin"] = float(1.0 - ratio[k])
        achieved["margin_at"] = float(t[k])
        ku = int(np.argmax(np.abs(u)))
        achieved["peak_u"], achieved["peak_u_at"] = float(abs(u[ku])), float(t[ku])
        late = t >= T
        if late.any():
            achieved["residual_after_T"] = float(np.max(np.abs(d[late & first]))) if (
                late & first).any() else None
        envelope_hit = rep.failure is not None and "EnvelopeViolation" in rep.failure and \
            ch.name in rep.failure.split(":")[0]
        if envelope_hit:
            achieved["margin"], achieved["margin_at"] = 0.0, rep.failure_time
            outcome.append(f"the error reached the envelope at t = {rep.failure_time:.4g} s")
            met = False
        elif rep.failure is not None and (rep.failure_time or 0.0) < end:
            outcome.append(f"the run stopped at t = {rep.failure_time:.4g} s "
                           f"({rep.failure.split(': ', 1)[-1][:120]})")
            met = False
        if short:
            met = False
            outcome.append(_too_short(rep, judged_at, f"t0 + T = {pert.t0:g} + {T:g} s"
                                      if kicked else "T"))
        elif ran_to_end:
            if t_tol is None or t_tol > T:
                met = False
                outcome.append(f"|Delta1| not below {tol:g} for good by T = {T:g} s" + (
                    f" (only from {t_tol:.4g} s)" if t_tol is not None else ""))
            if (t_tol is not None and t_tol <= T) and (in_rhoT is None or in_rhoT > T):
                met = False
                outcome.append("not inside rhoT from T on")
        if pert is not None and not short and (rep.failure is None or
                                               rep.failure_time > pert.t0):
            after = t >= pert.t0
            below = stays_below(t[after], d[after], tol) if after.any() else None
            envelope_after = envelope_hit and rep.failure_time >= pert.t0
            rec = None if (below is None or envelope_after or rep.failure is not None) \
                else below - pert.t0
            achieved["reconvergence"] = rec
            win = np.nonzero(_window(result.column("time"), pert.t0, pert.t0
                                     + PERTURBATION_WINDOW))[0]
            vmax, tv = None, None
            for row in win:
                es = _errors_at(ch, ctl, result, int(row), float(result.column("time")[row]))
                if es is not None:
                    v = 0.5 * sum(e * e for e in es)
                    if vmax is None or v > vmax:
                        vmax, tv = v, float(result.column("time")[row])
            if vmax is not None:
                theory["V_after_t0"] = vmax
                theory["lemma1_after_t0"] = (tv - pert.t0) + _lemma1(P, vmax)
            if rec is None or rec > T:
                met = False
                outcome.append(f"no reconvergence below {tol:g} within T = {T:g} s of t0 = "
                               f"{pert.t0:g} s" + (f" (took {rec:.3g} s)" if rec else ""))
    else:
        return ChannelReport(ch.name, "controller", theory, achieved, conds, False,
                             "no sample recorded: " + (rep.failure or "empty result"),
                             sampled=False)
    if met:
        outcome.append(f"below {tol:g} from {achieved['t_tol']:.4g} s <= T = {T:g} s"
                       + (f", reconverged {achieved['reconvergence']:.3g} s after t0"
                          if achieved.get("reconvergence") is not None else ""))
    return ChannelReport(ch.name, "controller", theory, achieved, conds, met, "; ".join(outcome),
                         too_short=short)


def _observer(o: ObserverChannel, rep: GuaranteeReport, result, sc) -> ChannelReport:
    P = o.params
    h, tol = rep.h, rep.tol
    law = observer_law(*(P[k] for k in OBSERVER_LAW_NAMES))
    T1 = P["T1"]
    theory: Dict[str, Optional[float]] = {"T": T1, "2T/pi": 2 * T1 / math.pi, "lemma1": None}
    achieved: Dict[str, Optional[float]] = {}
    conds: List[Condition] = []
    et = _column(result, f"{o.name}.e_tilde")
    floor = criteria.observer_floor(law, h)
    theory["floor"] = floor
    met, outcome = True, []
    if et is None or et.size < 2:
        conds.append(Condition("sampling (observer)", UNKNOWN, "-", "< c_1 = 2", "no sample",
                               short=f"h (a1 + c1 (1 + alpha1) |e_tilde(0)|^alpha1) ({o.name}): "
                               "no sample, needs < c_1 = 2 (sampling criterion)"))
        return ChannelReport(o.name, "observer", theory, achieved, conds, False,
                             "no sample recorded: " + (rep.failure or "empty result"),
                             sampled=False)
    t = result.column("time")[1:]
    et = et[1:]
    e0 = float(et[0])
    theory["lemma1"] = settling_time(law, e0) if e0 != 0.0 else 0.0
    slope = criteria.observer_slope(law, e0)
    conds.append(Condition("sampling (observer)", MET if h * slope < 2.0 else VIOLATED,
                           f"h (a1 + c1 (1 + alpha1) |e_tilde(0)|^alpha1) = {h * slope:.3g}",
                           "< c_1 = 2", f"e_tilde(0) = {e0:.4g}; near zero a 2-cycle of "
                           f"amplitude (h b1/2)^(1/alpha1) = {floor:.3g}",
                           None if h * slope < 2.0 else float(t[0]),
                           f"h (a1 + c1 (1 + alpha1) |e_tilde(0)|^alpha1) = {h * slope:.3g} "
                           f"({o.name}: the law's largest slope from e_tilde(0) = {e0:.4g}), "
                           "needs < c_1 = 2 (sampling criterion)"))
    fl_bad = P["beta"] * floor > tol
    conds.append(Condition("observer sampling floor below tol", VIOLATED if fl_bad else MET,
                           f"beta (h b1/(2 - h a1))^(1/alpha1) = {P['beta'] * floor:.3g}",
                           f"<= tol = {tol:g}", "the 2-cycle forward Euler of eq. 12 ends in",
                           float(t[0]) if fl_bad else None,
                           f"beta (h b1/(2 - h a1))^(1/alpha1) = {P['beta'] * floor:.3g} "
                           f"({o.name}: the amplitude of beta e_tilde's 2-cycle, a design "
                           f"value), needs <= tol = {tol:g}"))
    err = P["beta"] * np.abs(et)
    short = _ends_before(rep, T1)
    if short:
        return ChannelReport(o.name, "observer", theory, achieved, conds, False,
                             _too_short(rep, T1, "T1"), too_short=True)
    t_tol = stays_below(t, err, tol)
    t_floor = stays_below(t, np.abs(et), 2.0 * floor) if floor > 0 else None
    achieved["t_tol"], achieved["t_floor"] = t_tol, t_floor
    achieved["max_after_T1"] = float(np.max(err[t >= T1])) if (t >= T1).any() else None
    if t_tol is None or t_tol > T1:
        met = False
        outcome.append(f"beta |e_tilde| not below {tol:g} for good by T1 = {T1:g} s" +
                       (f" (from {t_tol:.4g} s)" if t_tol is not None else ""))
    else:
        outcome.append(f"beta |e_tilde| below {tol:g} from {t_tol:.4g} s <= T1 = {T1:g} s")
    if rep.failure is not None:  # e_tilde does not depend on the plant: valid up to the stop
        outcome.append(f"(run stopped at t = {rep.failure_time:.4g} s)")
    return ChannelReport(o.name, "observer", theory, achieved, conds, met, "; ".join(outcome))


def _ends_before(rep: GuaranteeReport, judged_at: float) -> bool:
    """Whether the run ended without a failure before ``judged_at`` (s): too short to judge."""
    return rep.failure is None and rep.reached < judged_at - 1e-9 * max(1.0, abs(judged_at))


def _too_short(rep: GuaranteeReport, judged_at: float, name: str) -> str:
    """The outcome of a run too short to judge: its end against the time ``name`` it needs."""
    what = name if name.startswith("t0") else f"{name} = {judged_at:g} s"
    return (f"the run ends at t = {rep.reached:.4g} s, before {what} (experiment.stop >= "
            f"{judged_at:g} s is needed to judge it)")


def _verdict(c: ChannelReport) -> None:
    bad = sorted((x for x in c.conditions if x.status == VIOLATED),
                 key=lambda x: math.inf if x.onset is None else x.onset)
    unknown = [f"{x.name} ({x.short or x.detail})" for x in c.conditions if x.status == UNKNOWN]
    relies = "".join(f"; {x.name}: {x.short}" for x in c.conditions
                     if x.name == DOMAIN and x.status == MET)  # a study's verdict carried over
    if not c.sampled:  # nothing to judge: the run failed before its first sample
        c.verdict, c.because = NOT_ASSESSED, c.outcome
    elif bad:
        c.verdict = DOES_NOT_APPLY
        c.because = "; ".join(f"{x.name} violated ({x.short or x.value}" + (
            f", from t = {x.onset:.4g} s" if x.onset is not None and
            f"t = {x.onset:.4g} s" not in (x.short or "") else "") + ")" for x in bad)
        c.because += "; outcome " + ("met anyway" if c.outcome_met else "not met: " + c.outcome)
    elif c.too_short:
        c.verdict = TOO_SHORT
        c.because = c.outcome + relies
    elif c.outcome_met:
        c.verdict = APPLIES_MET
        c.because = c.outcome + relies + (f"; not checked: {', '.join(unknown)}"
                                          if unknown else "")
    else:
        c.verdict = APPLIES_VIOLATED
        c.because = c.outcome + relies + (f"; unless: {', '.join(unknown)}" if unknown else "")
