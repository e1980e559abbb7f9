"""Where the worker processes run: on the master's CPU.

Under Gauss-Seidel stepping exactly one process works at a time: the master hands a step to a
worker and waits, the worker answers and waits.  Every hand-over between processes on two
CPUs costs a cross-CPU wake-up and moves the frames' cache lines; on one CPU it is a plain
context switch.  Measured on the project's 2-core machine with other jobs running
(benchmarks/bench_isolation.py, Sec. 4.1, side by side): 60-70 us of master overhead per
isolated FMU and macro-step across CPUs, 32-35 us on one; under Jacobi (the workers could step
at the same time) 68-76 us across CPUs, 27 us on one: these blocks' steps take 8-65 us, too
little for parallel stepping to pay for the hand-overs.  So for the run of a scenario with
isolated components, :func:`one_cpu` pins the master (only for the run; its affinity is
restored after) and its workers to the CPU the master is on.  Runs outside the main thread
are not pinned by the run itself: a sweep's cases in Dask workers run side by side and must not
share one CPU.  A local cluster of at most as many workers as CPUs gives each worker a CPU of
its own instead (:func:`local_worker_cpus`, applied to the thread that runs the tasks by
gptc_studies.sweep.worker.worker_setup), so that a case's hand-overs stay on one CPU there too
(benchmarks/bench_sweep.py: 200 isolated runs on 1 worker 103 s unpinned, 2 workers 35 s).
"""

from __future__ import annotations

import os
import threading
from contextlib import contextmanager
from typing import Iterator, Optional, Set


def _current_cpu() -> Optional[int]:
    """The CPU this process runs on (field 39 of /proc/self/stat), None if unknown."""
    try:
        fields = open("/proc/self/stat").read().rsplit(")", 1)[1].split()
        return int(fields[36])
    except (OSError, ValueError, IndexError):
        return None


@contextmanager
def one_cpu(enabled: bool) -> Iterator[Optional[Set[int]]]:
    """Pin this process to the CPU it is on for the block (when enabled, in the main thread,
    and allowed); yields that CPU set (for :func:`pin`), or None."""
    if not enabled or threading.current_thread() is not threading.main_thread() \
            or not hasattr(os, "sched_setaffinity"):
        yield None
        return
    try:
        before = os.sched_getaffinity(0)
        cpu = _current_cpu()
        if cpu is None or cpu not in before or len(before) < 2:
            yield None
            return
        os.sched_setaffinity(0, {cpu})
    except OSError:  # a cpuset that forbids it: leave the placement to the scheduler
        yield None
        return
    try:
        yield {cpu}
    finally:
        try:
            os.sched_setaffinity(0, before)
        except OSError:  # pragma: no cover
            pass


def local_worker_cpus(index: object, n_workers: int, allowed: Set[int]) -> Optional[Set[int]]:
    """The CPU of worker ``index`` (its name, 0 .. n_workers - 1 in a LocalCluster) among the
    ``allowed`` CPUs, as a set; None (no pinning) when there are more workers than CPUs or the
    index is not such a number."""
    cpus = sorted(allowed)
    if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < n_workers \
            or n_workers > len(cpus):
        return None
    return {cpus[index]}


def pin(pid: int, cpus: Optional[Set[int]]) -> None:
    """Put the worker process ``pid`` on the CPUs ``cpus`` (None: anywhere the master may
    run)."""
    try:
        os.sched_setaffinity(pid, cpus if cpus is not None else os.sched_getaffinity(0))
    except (OSError, AttributeError):
        pass
