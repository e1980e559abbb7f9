"""The worker side of a sweep: one case (a full co-simulation) in a Dask worker process.

Why run_case looks the way it does:
- the task functions live here, in an importable module: functions of ``__main__`` would be
  pickled by value and lose the per-process state (extracted FMUs, loaded libraries);
- master.cosim extracts each FMU once per process and keeps its library loaded (pythonfmu 0.7
  crashes the next garbage collection after an unload), so a worker reuses both across cases;
- pythonfmu inserts each instance's resources folder at the front of sys.path and never takes it
  out: run_case restores sys.path after every case;
- a process keeps the first module of a given name, so a worker that has imported the Python
  modules of one build of an FMU would run a different build with the old code: run_case
  fingerprints the modules in each FMU's resources and fails the case with a clear error instead;
- Dask workers are daemon processes and cannot start children: the run happens in the worker;
- a process that ran several co-simulations can abort in C++ static destructors at exit: worker
  processes end with os._exit after the atexit handlers that remove the extracted FMUs.
"""

from __future__ import annotations

import atexit
import hashlib
import logging
import os
import socket
import sys
import tempfile
import time
import zipfile
from pathlib import Path
from typing import Dict, List, Tuple

from master import scenario as scenario_mod

_WORKER_STATE: Dict[str, object] = {"guard": False}
_FMU_MODULES: Dict[tuple, Dict[str, str]] = {}        # (path, mtime, size) -> {module: digest}
_MODULES_SEEN: Dict[str, Tuple[str, str]] = {}        # module -> (digest, FMU it came from)


def _in_dask_worker() -> bool:
    try:
        from distributed import get_worker

        get_worker()
        return True
    except Exception:
        return False


def _worker_setup() -> None:
    """Once per worker process: quiet the master's warnings (they reach the error messages),
    move extraction into the sweep's scratch folder, and end the process with os._exit after
    the atexit handlers registered later (the removal of the extracted FMUs), skipping the C++
    static destructors of the FMU libraries that can abort a process at exit."""
    if _WORKER_STATE["guard"]:
        return
    _WORKER_STATE["guard"] = True
    logging.getLogger("gptc.master").setLevel(logging.ERROR)
    if not _in_dask_worker():
        return  # called in-process (tests, debugging): leave the process alone
    scratch = os.environ.get("GPTC_SWEEP_TMP")
    if scratch and os.path.isdir(scratch):
        tempfile.tempdir = scratch  # the driver removes it, even after a worker was killed

    def _end():
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(0)

    atexit.register(_end)  # atexit is LIFO: runs after master.cosim's cleanup


def _fmu_module_digests(fmu: Path) -> Dict[str, str]:
    """Top-level Python modules / packages in the FMU's resources, each with a digest of its
    files (names and CRCs from the archive directory; nothing is decompressed)."""
    st = fmu.stat()
    key = (str(fmu), st.st_mtime_ns, st.st_size)
    if key not in _FMU_MODULES:
        groups: Dict[str, List[str]] = {}
        with zipfile.ZipFile(fmu) as z:
            for info in z.infolist():
                parts = info.filename.split("/")
                if len(parts) < 2 or parts[0] != "resources" or info.is_dir() \
                        or "__pycache__" in parts:
                    continue
                if len(parts) == 2:
                    if not parts[1].endswith(".py"):
                        continue
                    name = parts[1][:-3]
                else:
                    name = parts[1]
                groups.setdefault(name, []).append(f"{info.filename}:{info.CRC:08x}")
        _FMU_MODULES[key] = {n: hashlib.sha1("\n".join(sorted(v)).encode()).hexdigest()[:16]
                             for n, v in groups.items()}
    return _FMU_MODULES[key]


def _check_modules(sc) -> None:
    """Fail (ValueError) if a Python module that an FMU of the case brings has another version
    than the one this process imported (or will import first, from another FMU of the case):
    a process keeps the first module of a name, so the FMU would run with the other's code."""
    seen = dict(_MODULES_SEEN)
    for comp in sc.components.values():
        for name, digest in _fmu_module_digests(comp.fmu).items():
            first = seen.setdefault(name, (digest, str(comp.fmu)))
            if first[0] != digest:
                raise ValueError(
                    f"component {comp.name!r}: {comp.fmu.name} brings Python module {name!r} in "
                    f"another version than {first[1]}, which this worker process imports "
                    f"first (a process keeps the first module of a name): rebuild the FMUs "
                    f"from one source tree, or restart the workers (client.restart()) after a "
                    f"rebuild")
    _MODULES_SEEN.update(seen)


def _one_line(text: str) -> str:
    return " | ".join(ln.strip() for ln in str(text).splitlines() if ln.strip())


def run_case(payload: dict) -> dict:
    """Run one case (a full co-simulation) and return its row of metrics; never raises.

    payload: {"case": id, "scenario": scenario dict (absolute FMU paths), "base": folder,
    "channels": [...], "settling": metric name}."""
    _worker_setup()
    from master import compare, cosim
    from master.metrics import tracking_metrics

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
        sc = scenario_mod.from_dict(data, base=Path(payload["base"]))
        _check_modules(sc)
        try:
            result = cosim.simulate(sc)
            row["status"] = "ok"
        except cosim.SimulationError as exc:
            row["error"] = _one_line(exc)  # no metrics of a run cut short
        if result is not None:
            t0 = compare.perturbation_time(data)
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
        sys.path[:] = saved_path  # pythonfmu prepends every instance's resources folder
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

