"""The sweep's driver: the Dask cluster (a local one or a scheduler's), the cases in flight, the
rows as they come back (see the package docstring, :mod:`gptc_studies.sweep`)."""


from __future__ import annotations

import logging
import os
import shutil
import signal
import sys
import tempfile
import uuid
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Dict, List, Optional

from master import progress
from master.errors import Interrupted

from .spec import Sweep
from .table import _partial_writer, load_rerun, write_outputs
from .worker import _one_line, _worker_check, run_case

WORKER_TIMEOUT = 60.0  # s, default of --worker-timeout: waits for the cluster (see above)


def cpu_bound() -> int:
    """The most worker processes a local cluster may have: the CPUs this process may run on
    (its affinity; os.cpu_count where that is unknown)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def preflight(client, base: dict, wait: float = WORKER_TIMEOUT) -> List[str]:
    """Problems of an existing cluster for runs of the scenario dictionary ``base`` (no worker,
    cannot import the project, FMU paths not visible), one line each naming the worker.

    client: a connected Dask client; base: the scenario dictionary whose FMUs the workers must
    see; wait: seconds to wait for a first worker."""
    try:
        client.wait_for_workers(1, timeout=wait)
    except Exception:
        return [f"--scheduler: no worker joined the scheduler within {wait:g} s"]
    fmus = sorted({c["fmu"] for c in base["components"].values()})
    try:
        answers = client.run(_worker_check, fmus)
    except Exception as exc:
        return [f"--scheduler: the workers cannot run gptc_studies.sweep (install this project in "
                f"their environment): {type(exc).__name__}: {_one_line(exc)}"]
    return [f"--scheduler: worker {w}: {p}" for w, ps in answers.items() for p in ps]


def connect(address: str, base: dict, wait: float = WORKER_TIMEOUT):
    """A client of the running Dask scheduler at ``address`` that passed :func:`preflight`:
    (client, []), or (None, the problems, one line each, at most 10).

    address: the scheduler's address (--scheduler); base: the scenario dictionary of the runs;
    wait: seconds for the connection and for a first worker."""
    try:
        from distributed import Client

        client = Client(address, timeout=f"{wait}s")
    except Exception as exc:
        return None, [f"--scheduler: cannot connect to {address}: {type(exc).__name__}: {exc}"]
    problems = preflight(client, base, wait)
    if problems:
        close_cluster(client, None, wait)
        return None, problems[:10]
    return client, []


def payload_of(sweep: Sweep, case: int, values: Dict[str, object], isolate: bool = True,
               step_timeout: Optional[float] = None) -> dict:
    """The task of one case (gptc_studies.sweep.worker.run_case).

    sweep: the sweep; case: its number; values: its parameter values; isolate: run its FMUs in
    processes of their own (default True); step_timeout: seconds per FMI call of an isolated
    FMU (default None: no limit)."""
    return {"case": case, "scenario": sweep.scenario_dict(values),
            "base": str(sweep.scenario_path.parent), "channels": list(sweep.channels),
            "settling": sweep.settling, "isolate": isolate, "step_timeout": step_timeout}


@contextmanager
def local_cluster(n_workers: int, timeout: float = WORKER_TIMEOUT):
    """A LocalCluster of ``n_workers`` single-threaded worker processes that allows no retry of
    a task whose worker died; its scratch folder (dask's local directory and temporary
    directory, the extracted FMUs) goes at the end: nothing is left in the temporary folder.  `timeout` (s) bounds the client's connection and the closing (the workers' start is not
    bounded: LocalCluster returns once every worker process has joined).  With at most one
    worker per CPU, each worker runs its tasks on a CPU of its own
    (gptc_studies.sweep.worker.worker_setup)."""
    import dask
    from distributed import Client, LocalCluster

    scratch = tempfile.mkdtemp(prefix="gptc_sweep_")
    cluster = client = None
    try:
        with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                              "distributed.worker.daemon": True,
                              "temporary-directory": scratch}):
            cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                   dashboard_address=":0", silence_logs=logging.ERROR,
                                   local_directory=scratch,
                                   env={"GPTC_SWEEP_TMP": scratch,
                                        "GPTC_SWEEP_WORKERS": str(n_workers)})
        client = Client(cluster, timeout=f"{timeout}s")
        yield client
    finally:
        close_cluster(client, cluster, timeout)
        shutil.rmtree(scratch, ignore_errors=True)


def close_cluster(client, cluster, timeout: float = WORKER_TIMEOUT) -> None:
    """Close a client and a cluster quietly (a warning at most): the results are written
    already, a worker dying at exit changes nothing.  client, cluster: either may be None;
    timeout: seconds per close."""
    for obj in (client, cluster):
        if obj is None:
            continue
        try:
            obj.close(timeout=timeout)
        except Exception as exc:  # pragma: no cover - depends on how a worker ended
            print(f"warning: closing the cluster: {type(exc).__name__}: {exc}", file=sys.stderr)


class Progress:
    """The sweep's progress: a tqdm bar on stderr (cases done, ok and failed, elapsed and
    remaining time), shown only on a terminal (master.progress); quiet otherwise.

    total: the number of cases; enabled: False for no bar at all (--no-progress)."""

    def __init__(self, total: int, enabled: bool = True):
        self.total = total
        self.ok = self.failed = 0
        self.bar = progress.bar(total, "sweep", unit="case") if enabled else None

    def start(self) -> None:
        """Restart the bar's clock at 0 of the total (when the first case is submitted)."""
        if self.bar is not None:
            self.bar.reset(total=self.total)

    def update(self, status: str) -> None:
        """One case done, with the row's ``status`` ("ok" or a failure)."""
        self.ok += status == "ok"
        self.failed += status != "ok"
        if self.bar is not None:
            self.bar.set_postfix(ok=self.ok, failed=self.failed, refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        """Close the bar."""
        if self.bar is not None:
            self.bar.close()


def execute(client, payloads: List[dict], task: Optional[Callable[[dict], dict]] = None,
            on_row: Optional[Callable[[dict], None]] = None,
            progress: Optional[Progress] = None) -> List[dict]:
    """Run the payloads on the cluster, at most one per worker thread in flight (so that a
    worker that dies is running exactly one case, the one blamed).  Returns one row per payload;
    a task that did not come back (worker died, cancelled, lost) is a failed row.

    client: a connected Dask client; payloads: from :func:`payload_of`; task: the function run
    per payload (default: gptc_studies.sweep.worker.run_case); on_row: called with each row as it
    comes back; progress: the :class:`Progress` to advance, or None."""
    from distributed import as_completed

    task = task or run_case
    token = uuid.uuid4().hex[:8]
    todo = list(payloads)[::-1]
    rows: List[dict] = []
    try:
        slots = max(1, sum(client.nthreads().values()))
    except Exception:
        slots = 1
    running: Dict[str, dict] = {}
    ac = as_completed()

    def finish(row):
        rows.append(row)
        if on_row is not None:
            on_row(row)
        if progress is not None:
            progress.update(row["status"])

    def submit_next():
        while todo and len(running) < slots:
            p = todo.pop()
            try:
                fut = client.submit(task, p, key=f"gptc-case-{p['case']}-{token}", pure=False)
            except Exception as exc:
                finish(_failed_row(p, f"not run: cannot submit: {type(exc).__name__}: {exc}"))
                continue
            running[fut.key] = p
            ac.add(fut)

    if progress is not None:
        progress.start()
    submit_next()
    for fut in ac:
        p = running.pop(fut.key)
        try:
            row = fut.result()
        except Exception as exc:
            name = type(exc).__name__
            if name == "KilledWorker":
                msg = (f"the worker process died while running this case ({name}: "
                       f"{_one_line(exc)})")
            else:
                msg = f"the task did not complete: {name}: {_one_line(exc)}"
            row = _failed_row(p, msg)
        finally:
            fut.release()
        finish(row)
        submit_next()
    return rows


def _failed_row(payload: dict, message: str) -> dict:
    return {"case": payload["case"], "status": "failed", "success": False, "error": message,
            "run_time_s": None, "worker": "", "pid": None}


def run_sweep(sweep: Sweep, out: Path, client=None, n_workers: Optional[int] = None,
              task: Optional[Callable[[dict], dict]] = None, rerun_table: Optional[Path] = None,
              progress: bool = True, worker_timeout: float = WORKER_TIMEOUT,
              isolate: bool = True, step_timeout: Optional[float] = None) -> List[dict]:
    """Run the sweep (or, with rerun_table, its failed and missing cases) and write the table,
    the summary and the plot into OUT; returns the rows.  An interruption (KeyboardInterrupt,
    or master.errors.Interrupted for SIGTERM / SIGHUP) writes them for the cases done and is
    raised again; outputs that cannot be written raise gptc_studies.sweep.table.UnwrittenError
    (the table in a fallback file, nothing half-written).

    sweep: the sweep; out: the output folder; client: a dask Client to use (default: a
    LocalCluster of n_workers processes, one per CPU by default (:func:`cpu_bound`), with
    worker_timeout); task:
    the function run per case (default: gptc_studies.sweep.worker.run_case); rerun_table: the table
    whose failed and missing cases to run; progress: show the bar; isolate: run each case's
    FMUs in processes of their own (default True); step_timeout: seconds per FMI call of an
    isolated FMU (default None: no limit)."""
    cases = sweep.cases()
    keep, todo, attempts = [], list(range(len(cases))), {}
    if rerun_table is not None:
        keep, todo, attempts = load_rerun(sweep, Path(rerun_table))
    out.mkdir(parents=True, exist_ok=True)
    payloads = [payload_of(sweep, c, cases[c], isolate, step_timeout) for c in todo]
    partial_path = out / "table.partial.csv"
    close, add = _partial_writer(sweep, partial_path)
    for r in keep:
        add(r)
    new_rows: List[dict] = []

    def on_row(row):
        row = {**row, **cases[row["case"]]}
        row["attempt"] = attempts.get(row["case"], 0) + 1
        new_rows.append(row)
        add(row)

    bar = Progress(len(payloads), enabled=progress)
    interrupted: Optional[KeyboardInterrupt] = None
    try:
        if payloads:
            if client is not None:
                execute(client, payloads, task, on_row, bar)
            else:
                with local_cluster(n_workers or cpu_bound(), worker_timeout) as own:
                    execute(own, payloads, task, on_row, bar)
    except KeyboardInterrupt as exc:
        interrupted = exc
    finally:
        bar.close()
        close()
    rows = keep + new_rows
    with _SIGNALS.deferred():  # a second signal must not cut the table short
        try:
            write_outputs(sweep, rows, out)
        finally:
            partial_path.unlink(missing_ok=True)
    if interrupted is not None:
        message = f"{len(rows)} of {len(cases)} cases in {out / 'table.csv'}"
        raise Interrupted(message, getattr(interrupted, "signum", signal.SIGINT))
    return sorted(rows, key=lambda r: r["case"])


class _Signals:
    """SIGTERM and SIGHUP raise Interrupted in the sweep's driver, as Ctrl-C raises
    KeyboardInterrupt (the driver runs no FMU code, so raising anywhere is safe); while the
    outputs are written every signal waits."""

    def __init__(self):
        self.waiting: List[int] = []
        self.defer = False

    def handler(self, signum, frame):
        if self.defer:
            self.waiting.append(signum)
            return
        self.defer = True  # one interruption; the next signals wait for the outputs
        raise Interrupted(f"stopped by {signal.Signals(signum).name}", signum)

    @contextmanager
    def installed(self):
        """The handlers, in the main thread (elsewhere nothing)."""
        import threading

        if threading.current_thread() is not threading.main_thread():
            yield
            return
        self.defer, self.waiting = False, []
        previous = {s: signal.signal(s, self.handler)
                    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
        try:
            yield
        finally:
            for s, h in previous.items():
                signal.signal(s, h)

    @contextmanager
    def deferred(self):
        was, self.defer = self.defer, True
        try:
            yield
        finally:
            self.defer = was


_SIGNALS = _Signals()
