"""The worker side of a sweep: one case (a full co-simulation) in a Dask worker process.

Why run_case looks the way it does:
- the task functions live here, in an importable module: functions of ``__main__`` would be
  pickled by value and lose the per-process state (extracted FMUs, loaded libraries);
- by default every FMU of a case runs isolated, in a process of its own started for the case
  (master.isolate; plain subprocesses, which a daemonic Dask worker may start, unlike
  multiprocessing children): an FMU that crashes, calls exit() or hangs past the case's
  ``step_timeout`` fails its case with one line naming the component, the call and the time,
  and the Dask worker goes on with the next case;
- with ``isolate`` false (``sweep.py --in-process``) the FMUs run in the worker process itself:
  master.cosim extracts each FMU once per process and keeps its library loaded, so a worker
  reuses both across cases;
  a process keeps the first module of a given name, so master.cosim refuses a case whose FMU
  brings another version of a module this worker imported (master.fmu_modules); and a crash of
  an FMU kills the worker (the case is then reported by the driver);
- the FMUs' front library inserts an FMU's resources folder at the front of sys.path (as
  pythonfmu does) and never takes it out: run_case restores sys.path after every case.
"""

from __future__ import annotations

import logging
import os
import socket
import sys
import tempfile
import time
from pathlib import Path
from typing import Dict, List

from master import scenario as scenario_mod

_WORKER_STATE: Dict[str, object] = {"guard": False}


def _in_dask_worker() -> bool:
    try:
        from distributed import get_worker

        get_worker()
        return True
    except Exception:
        return False


def worker_setup() -> None:
    """Before every task in a worker process.  In a worker of :func:`gptc_studies.sweep.local_cluster`
    with at most one worker per CPU: pin the thread that runs the task (and so the FMU
    processes it starts) to the worker's own CPU (master.isolate.placement).  Once per
    process: quiet the master's warnings (they reach the error messages) and move extraction
    into the sweep's scratch folder."""
    if _WORKER_STATE["guard"]:
        _pin_task_thread()
        return
    _WORKER_STATE["guard"] = True
    logging.getLogger("gptc.master").setLevel(logging.ERROR)
    if not _in_dask_worker():
        return  # called in-process (tests, debugging): leave the process alone
    if hasattr(os, "sched_getaffinity"):
        _WORKER_STATE["allowed"] = os.sched_getaffinity(0)
    _pin_task_thread()
    scratch = os.environ.get("GPTC_SWEEP_TMP")
    if scratch and os.path.isdir(scratch):
        tempfile.tempdir = scratch  # the driver removes it, even after a worker was killed


def _pin_task_thread() -> None:
    """Pin the calling thread to this local-cluster worker's CPU (see :func:`worker_setup`);
    nothing on a cluster of another kind, with more workers than CPUs, or where not allowed."""
    allowed, n = _WORKER_STATE.get("allowed"), os.environ.get("GPTC_SWEEP_WORKERS", "")
    if not allowed or not n.isdigit():
        return
    from distributed import get_worker

    from master.isolate.placement import local_worker_cpus

    cpus = local_worker_cpus(get_worker().name, int(n), allowed)
    if cpus is not None:
        try:
            os.sched_setaffinity(0, cpus)  # Linux: the calling thread
        except OSError:  # a cpuset that forbids it: leave the placement to the scheduler
            pass


def _one_line(text: str) -> str:
    return " | ".join(ln.strip() for ln in str(text).splitlines() if ln.strip())


def run_case(payload: dict) -> dict:
    """Run one case (a full co-simulation) and return its row of metrics; never raises.

    payload: {"case": id, "scenario": scenario dict (absolute FMU paths), "base": folder,
    "channels": [...], "settling": metric name, "isolate": run every FMU in a process of its
    own (default true), "step_timeout": seconds per FMI call of an isolated FMU (default
    none)}."""
    worker_setup()
    from master import cosim
    from gptc_studies.metrics import perturbation_time, tracking_metrics

    t_start = time.perf_counter()
    row: Dict[str, object] = {"case": payload["case"], "status": "failed", "error": "",
                              "worker": "", "pid": os.getpid()}
    try:
        from distributed import get_worker

        row["worker"] = get_worker().address
    except Exception:
        row["worker"] = f"local:{socket.gethostname()}"
    saved_path = list(sys.path)
    result = None
    sc = None
    try:
        data = payload["scenario"]
        isolate = bool(payload.get("isolate", True))
        sc = scenario_mod.from_dict(data, base=Path(payload["base"]), isolate=isolate or None)
        try:
            result = cosim.simulate(sc, step_timeout=payload.get("step_timeout"))
            row["status"] = "ok"
        except (cosim.SimulationError, cosim.Interrupted) as exc:
            row["error"] = _one_line(exc)  # no metrics of a run cut short
        if result is not None:
            t0 = perturbation_time(data)
            for ch in payload["channels"]:
                comp = sc.components[ch]
                T, rhoT = float(comp.start("T")), float(comp.start("rhoT"))
                m = tracking_metrics(result, ch, T, rhoT, t0).as_dict()
                settle = m[payload["settling"]]
                row.update({f"{ch}:T": T, f"{ch}:rhoT": rhoT, f"{ch}:settling_time": settle,
                            f"{ch}:envelope_kept": m["envelope_left_at"] is None,
                            f"{ch}:converged_by_T": settle is not None and settle <= T})
                row.update({f"{ch}:{k}": v for k, v in m.items()})
    except scenario_mod.ScenarioError as exc:
        row["status"], row["error"] = "failed", "invalid scenario: " + "; ".join(exc.problems)
    except Exception as exc:  # never let anything escape into the worker
        row["status"] = "failed"
        earlier = f"{row['error']} | then " if row["error"] else ""
        row["error"] = earlier + _one_line(f"{type(exc).__name__}: {exc}")
    finally:
        sys.path[:] = saved_path  # the front library prepends every FMU's resources folder
    row["success"] = row["status"] == "ok" and all(
        row.get(f"{ch}:envelope_kept") and row.get(f"{ch}:converged_by_T")
        for ch in payload["channels"])
    row["run_time_s"] = time.perf_counter() - t_start
    return row


def _worker_check(fmus: List[str]) -> List[str]:
    """Run on every worker of an existing cluster before the sweep (that it runs at all shows
    the worker imports this module): the problems that would make every case fail."""
    problems = [f"FMU not found on this worker: {f}" for f in fmus if not os.path.isfile(f)]
    try:
        import fmpy  # noqa: F401
    except ImportError as exc:
        problems.append(f"cannot import fmpy: {exc}")
    return problems

