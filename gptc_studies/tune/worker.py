"""One run of a candidate in a Dask worker (the task :func:`evaluate`): the co-simulation and
the numbers the tuning aid needs from it.  Like ``gptc_studies.sweep.worker.run_case`` it lives in an
importable module, sets the worker process up once (``gptc_studies.sweep.worker.worker_setup``),
restores sys.path after the run and never raises (a failure is a row with status "failed").
The FMUs run in the worker process (no isolation: every run uses the same FMU builds)."""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path
from typing import Dict

import numpy as np


def evaluate(payload: dict) -> dict:
    """Run one (candidate, case) and return its row.

    payload: {"case": id, "trial": trial number, "scenario": dict with absolute FMU paths,
    "base": folder, "limits": [gptc_studies.guarantee.limits.Limit], "tol": settling tolerance}.
    Row: status, error, failure_time, envelope_hit, ratio_max (max |Delta1|/rho over the
    channels), settle (max over channels of the time |Delta1| stays below tol, None if not),
    T, peaks of every limit (``limit:<name>``, SI) and their steady part after T
    (``steady:<name>``), effort (peak deflection command, or peak |u| without servos),
    peak_deflection, sampling_zero / sampling_envelope (h w / c_n), run_time_s."""
    from gptc_studies.sweep.worker import worker_setup

    worker_setup()
    import logging

    logging.getLogger("gptc.master").setLevel(logging.CRITICAL)  # failures are rows
    t_start = time.perf_counter()
    row: Dict[str, object] = {"case": payload["case"], "trial": payload.get("trial"),
                              "status": "failed", "error": "", "pid": os.getpid()}
    saved = list(sys.path)
    try:
        _run(payload, row)
    except Exception as exc:  # never let anything escape into the worker
        row["status"] = "failed"
        row["error"] = (row.get("error") or "") + f"{type(exc).__name__}: {exc}"
    finally:
        sys.path[:] = saved
    row["run_time_s"] = time.perf_counter() - t_start
    return row


def _run(payload: dict, row: dict) -> None:
    from gptc.laws import PTLaw
    from gptc_studies.guarantee import criteria
    from master import cosim
    from gptc_studies.guarantee.analysis import limit_peaks
    from gptc_studies.guarantee.runner import prepare
    from gptc_studies.metrics import stays_below

    sc, chans, _obs, act = prepare(payload["scenario"], Path(payload["base"]))
    try:
        result, failure = cosim.simulate(sc), None
    except cosim.SimulationError as exc:
        result, failure = exc.partial, str(exc)
    row["status"] = "ok" if failure is None else "failed"
    row["error"] = " | ".join(ln.strip() for ln in (failure or "").splitlines())[:400]
    if result is None or result.data.shape[0] < 3:
        return
    h = sc.step
    t = result.column("time")
    row["reached"] = float(t[-1])
    row["failure_time"] = float(t[-1]) if failure else None
    row["envelope_hit"] = bool(failure and "EnvelopeViolation" in failure)
    tol = payload["tol"]
    ratio, settle, s_zero, s_env = 0.0, 0.0, 0.0, 0.0
    T = max(ch.params["T"] for ch in chans)
    for ch in chans:
        d = result.column(f"{ch.name}.delta1")[1:]
        rho = result.column(f"{ch.name}.rho")[1:]
        tt = t[1:]
        ratio = max(ratio, float(np.max(np.abs(d) / rho)))
        s = stays_below(tt, d, tol) if not failure else None
        settle = None if (s is None or settle is None) else max(settle, s)
        cn = criteria.zoh_chain_limit(ch.n)
        P = ch.params
        law = PTLaw(P["alpha"], P["T"], P["p"], P["q"], P["mu"], N=ch.n, eps=P["eps"])
        s_zero = max(s_zero, h * criteria.law_slope_at_zero(law) / cn)
        inside = np.abs(d) < rho
        if inside.any():
            s_env = max(s_env, h * float(np.max(criteria.transform_gain(d[inside],
                                                                        rho[inside]))) / cn)
    row.update(ratio_max=1.0 if row["envelope_hit"] else ratio, settle=settle, T=T,
               sampling_zero=s_zero, sampling_envelope=s_env)
    limits = payload["limits"]
    if failure:  # the commands blow up as the error nears the envelope: peaks before that
        from master.results import Result

        ok = np.ones(result.data.shape[0], dtype=bool)
        for ch in chans:
            r = np.abs(result.column(f"{ch.name}.delta1")) / result.column(f"{ch.name}.rho")
            ok &= r < 0.9
        bad = np.nonzero(~ok[1:])[0]
        keep = max(3, int(bad[0]) + 1) if bad.size else result.data.shape[0]
        result = Result(result.names, result.data[:keep])
        t = result.column("time")
    for p in limit_peaks(result, limits, h):
        lim = p["limit"]
        row[f"limit:{lim.name}"] = p["peak"]
        late = t >= T
        steady = 0.0
        for col in lim.variables:
            v = result.column(col)
            if lim.kind == "deflection_rate":
                vals = np.abs(np.diff(v)) / h
                mask = late[1:]
            else:
                vals, mask = np.abs(v), late
            if mask.any() and not failure:
                steady = max(steady, float(np.max(vals[mask])))
        row[f"steady:{lim.name}"] = steady if not failure else None
    if act.servos and result.data.shape[0] > 1:
        cmds = [np.abs(result.column(f"{act.plant}.{s}_c")[1:]) for s in act.servos]
        defl = [np.abs(result.column(f"{act.plant}.{s}")) for s in act.servos]
        row["effort"] = float(max(np.max(c) for c in cmds))
        row["peak_deflection"] = float(max(np.max(x) for x in defl))
    else:
        row["effort"] = float(max(np.max(np.abs(result.column(f"{ch.name}.u")[1:]))
                                  for ch in chans))
        row["peak_deflection"] = None
    if failure:
        row["effort"] = row["effort"] if math.isfinite(row["effort"]) else 1e300
