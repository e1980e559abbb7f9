"""From the runs of a candidate to what the optimiser sees: the worst case over the runs, the
two objectives and the constraints (each <= 0 when met, so that optuna's constrained samplers
can use them; the amounts are relative, the report gives them in physical units).

Objectives (both minimised): the settling time (max over channels and runs of the time from
which |Delta1| stays below tol; the run's horizon when it does not) and the effort (peak
deflection command over the servos and runs, or peak |u| without servos).

Constraints:

- ``envelope``: max |Delta1| / rho - (1 - margin) over the runs (``--margin``, default 0.1:
  a candidate must keep 10 % of the envelope free; a run that reached the envelope, or stopped,
  counts 1 + the fraction of the horizon it did not reach);
- ``settle``: settling time / T - 1 (settling before the candidate's own T);
- ``limit:<name>``: peak / limit - 1 for every actuator limit;
- ``sampling``: max(h w) / c_n - 1 of the guarantee's sampling criteria (gptc_studies.guarantee);
- ``observer``: T1 / T - 1 (the observer converges first).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

from gptc_studies.guarantee.limits import Limit


@dataclass
class Evaluation:
    """One candidate: its parameters, worst-case numbers, objectives and constraints."""

    number: int                          # the optuna trial number
    params: Dict[str, float]             # the candidate's parameter values
    settle: float                        # objective: the worst settling time, s
    effort: float                        # objective: the worst peak command (module docstring)
    peak_deflection: Optional[float]     # the worst peak |deflection|, rad (None: no servos)
    constraints: Dict[str, float]
    worst: Dict[str, Optional[float]] = field(default_factory=dict)
    failures: List[str] = field(default_factory=list)  # the failed runs' errors
    runs: int = 0                        # the runs aggregated
    run_time_s: float = 0.0              # their run time in the workers, s

    @property
    def feasible(self) -> bool:
        return all(v <= 0.0 for v in self.constraints.values())

    @property
    def violation(self) -> float:
        return sum(max(0.0, v) for v in self.constraints.values())


def aggregate(number: int, params: Dict[str, float], rows: Sequence[dict],
              limits: Sequence[Limit], horizon: float, margin: float = 0.1) -> Evaluation:
    """The worst case over a candidate's runs.

    Parameters: number, the trial number; params, the candidate; rows, its runs
    (:func:`gptc_studies.tune.worker.evaluate`); limits, the actuator limits; horizon, the runs'
    length after start (s); margin, the envelope constraint is max |Delta1|/rho <= 1 - margin."""
    T = params["T"]
    env, settle, effort, defl, s_zero, s_env = -math.inf, 0.0, 0.0, None, 0.0, 0.0
    failures = []
    peaks = {lim.name: 0.0 for lim in limits}
    steady: Dict[str, Optional[float]] = {lim.name: 0.0 for lim in limits}
    for r in rows:
        ok = r.get("status") == "ok"
        if not ok:
            failures.append(r.get("error") or "failed")
        reached = r.get("reached")
        if r.get("envelope_hit") or not ok:
            frac = 0.0 if reached is None else min(1.0, reached / horizon)
            env = max(env, 1.0 + (1.0 - frac))
        else:
            env = max(env, float(r.get("ratio_max", 2.0)) - (1.0 - margin))
        s = r.get("settle")
        settle = max(settle, horizon if s is None else float(s))
        e = r.get("effort")
        effort = max(effort, math.inf if e is None else float(e))
        if r.get("peak_deflection") is not None:
            defl = max(defl or 0.0, float(r["peak_deflection"]))
        s_zero = max(s_zero, float(r.get("sampling_zero") or 0.0))
        s_env = max(s_env, float(r.get("sampling_envelope") or 0.0))
        for lim in limits:
            v = r.get(f"limit:{lim.name}")
            peaks[lim.name] = max(peaks[lim.name], math.inf if v is None else float(v))
            st = r.get(f"steady:{lim.name}")
            steady[lim.name] = None if (st is None or steady[lim.name] is None) else \
                max(steady[lim.name], float(st))
    if not rows:
        env, settle, effort = 2.0, horizon, math.inf
    cons = {"envelope": env, "settle": settle / T - 1.0}
    for lim in limits:
        cons[f"limit:{lim.name}"] = peaks[lim.name] / lim.value - 1.0
    cons["sampling"] = max(s_zero, s_env) - 1.0
    if "T1" in params:
        cons["observer"] = params["T1"] / T - 1.0
    worst = {"ratio_max": env + 1.0 - margin if env < margin else None,
             "sampling_zero": s_zero,
             "sampling_envelope": s_env}
    worst.update({f"peak:{k}": v for k, v in peaks.items()})
    worst.update({f"steady:{k}": v for k, v in steady.items()})
    return Evaluation(number, dict(params), settle, effort, defl,
                      {k: (v if math.isfinite(v) else 1e12) for k, v in cons.items()},
                      worst, failures, len(rows),
                      sum(float(r.get("run_time_s") or 0.0) for r in rows))


def pareto(evals: Sequence[Evaluation]) -> List[Evaluation]:
    """The feasible candidates no other feasible one beats in both settling time and effort,
    by settling time.  Parameters: evals, the candidates."""
    feas = [e for e in evals if e.feasible]
    return sorted([e for e in feas if not any(
        (o.settle <= e.settle and o.effort <= e.effort) and (o.settle < e.settle or
                                                               o.effort < e.effort)
        for o in feas)], key=lambda e: e.settle)


def choose(evals: Sequence[Evaluation], objective: str = "settling") -> Optional[Evaluation]:
    """The feasible candidate with the smallest settling time (or effort); None if none.

    Parameters: evals; objective, "settling" or "effort"."""
    feas = [e for e in evals if e.feasible]
    if not feas:
        return None
    key = (lambda e: (e.settle, e.effort)) if objective == "settling" else \
        (lambda e: (e.effort, e.settle))
    return min(feas, key=key)
