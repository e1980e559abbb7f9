"""Monte-Carlo and parameter sweeps of a scenario on Dask:

    python master/sweep.py SWEEP.json [--scheduler ADDRESS] [--workers N] [--out DIR]
                           [--worker-timeout S] [--step-timeout S] [--in-process]
    python master/sweep.py SWEEP.json --rerun-failed DIR/table.csv [--out DIR]

SWEEP.json names a base scenario (relative to the sweep file) and grids or distributions over
its parameters ("component.parameter": {"grid": [...]}, {"uniform": [lo, hi]},
{"normal": [mean, sd]}, {"choice": [...]}, or a plain value); see docs/sweep.md.  Every case is
one full co-simulation (master.cosim) in a Dask worker process: a LocalCluster with one
single-threaded worker process per core by default (FMUs hold the GIL, so a process per worker),
or the workers of an existing scheduler.  Writes DIR/table.csv (one row per case: parameters,
status, error, run time, the tracking metrics of master.metrics per controller channel; also
table.parquet when pyarrow is installed), DIR/summary.md / summary.json (success rate: ran,
envelope kept and settled by T) and DIR/settling.png (settling-time distribution).

Every case runs its FMUs isolated by default, each in a process of its own started for the case
(master/isolate): an FMU that crashes, calls exit() or hangs longer than --step-timeout fails
only its case, with one line naming the component, the call and the time, and the Dask worker
goes on.  --in-process runs the FMUs in the Dask worker process itself (no process start per
case; a crash then kills the worker, and that case is reported as such).

A failed case (invalid values, an FMU error, a divergence, a crashed FMU, a worker process that
died) is a row with status "failed" and its error; the sweep goes on.  ``--rerun-failed TABLE``
runs again the failed cases of TABLE and the cases missing from it (an interrupted sweep) and
writes the merged table.  Exit status: 0 every case ran, 1 some case failed (the table is
written all the same), 2 invalid sweep file, table or options (one line per problem naming the
field), 128 + the signal when stopped by SIGINT (Ctrl-C, 130), SIGTERM (143) or SIGHUP (129):
the table and the summary of the cases done are written first, and --rerun-failed runs the rest.
A progress bar (tqdm) shows on a terminal only.

Modules: master.sweep_spec (the sweep file and its cases), master.sweep_worker (one case in a
worker process, and why it is written as it is), master.sweep_table (table, re-run, summary,
plot); this module drives the cluster.  The scheduler allows no retry of a task whose worker
died and at most one case per worker thread is in flight, so a worker that dies in a case makes
that case (only) a failed row; the results are written before the cluster is closed.

``--worker-timeout S`` (default WORKER_TIMEOUT, 60 s) bounds every wait on the cluster: the
connection to a scheduler, the first worker of --scheduler to join, the closing of the cluster.
A wait ends as soon as what it waits for is there, so a large value costs nothing on a fast
machine; raise it on a loaded or slow one (the tests use 600 s).
"""

from __future__ import annotations

import logging
import math
import os
import shutil
import signal
import sys
import tempfile
import uuid
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Dict, List, Optional

if __package__ in (None, ""):  # run as a script: make the project importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from master import cli, progress  # noqa: E402
from master.errors import Interrupted  # noqa: E402
from master.sweep_spec import Sweep, SweepError, load_sweep, sweep_from_dict  # noqa: E402,F401
from master.sweep_table import (_partial_writer, load_rerun, read_table,  # noqa: E402,F401
                                write_outputs)
from master.sweep_worker import _one_line, _worker_check, run_case  # noqa: E402

WORKER_TIMEOUT = 60.0  # s, default of --worker-timeout: waits for the cluster (see above)


def preflight(client, sweep: Sweep, wait: float = WORKER_TIMEOUT) -> List[str]:
    """Problems of an existing cluster for this sweep (no worker, cannot import the project,
    FMU paths not visible), one line each naming the worker."""
    try:
        client.wait_for_workers(1, timeout=wait)
    except Exception:
        return [f"--scheduler: no worker joined the scheduler within {wait:g} s"]
    fmus = sorted({c["fmu"] for c in sweep.base["components"].values()})
    try:
        answers = client.run(_worker_check, fmus)
    except Exception as exc:
        return [f"--scheduler: the workers cannot run master.sweep (install this project in "
                f"their environment): {type(exc).__name__}: {_one_line(exc)}"]
    return [f"--scheduler: worker {w}: {p}" for w, ps in answers.items() for p in ps]


def payload_of(sweep: Sweep, case: int, values: Dict[str, object], isolate: bool = True,
               step_timeout: Optional[float] = None) -> dict:
    """The task of one case (master.sweep_worker.run_case).

    sweep: the sweep; case: its number; values: its parameter values; isolate: run its FMUs in
    processes of their own (default True); step_timeout: seconds per FMI call of an isolated
    FMU (default None: no limit)."""
    return {"case": case, "scenario": sweep.scenario_dict(values),
            "base": str(sweep.scenario_path.parent), "channels": list(sweep.channels),
            "settling": sweep.settling, "isolate": isolate, "step_timeout": step_timeout}


@contextmanager
def local_cluster(n_workers: int, timeout: float = WORKER_TIMEOUT):
    """A LocalCluster of n single-threaded worker processes that allows no retry of a task
    whose worker died; its scratch folder (dask's and the extracted FMUs) goes at the end.
    `timeout` (s) bounds the client's connection and the closing (the workers' start is not
    bounded: LocalCluster returns once every worker process has joined)."""
    import dask
    from distributed import Client, LocalCluster

    scratch = tempfile.mkdtemp(prefix="gptc_sweep_")
    cluster = client = None
    try:
        with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                              "distributed.worker.daemon": True}):
            cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                   dashboard_address=":0", silence_logs=logging.ERROR,
                                   local_directory=scratch, env={"GPTC_SWEEP_TMP": scratch})
        client = Client(cluster, timeout=f"{timeout}s")
        yield client
    finally:
        _close(client, cluster, timeout)
        shutil.rmtree(scratch, ignore_errors=True)


def _close(client, cluster, timeout: float = WORKER_TIMEOUT) -> None:
    """Close quietly: the results are written already, a worker dying at exit changes nothing."""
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
        if self.bar is not None:
            self.bar.reset(total=self.total)

    def update(self, status: str) -> None:
        self.ok += status == "ok"
        self.failed += status != "ok"
        if self.bar is not None:
            self.bar.set_postfix(ok=self.ok, failed=self.failed, refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def execute(client, payloads: List[dict], task: Optional[Callable[[dict], dict]] = None,
            on_row: Optional[Callable[[dict], None]] = None,
            progress: Optional[Progress] = None) -> List[dict]:
    """Run the payloads on the cluster, at most one per worker thread in flight (so that a
    worker that dies is running exactly one case, the one blamed).  Returns one row per payload;
    a task that did not come back (worker died, cancelled, lost) is a failed row."""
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
    raised again.

    sweep: the sweep; out: the output folder; client: a dask Client to use (default: a
    LocalCluster of n_workers processes, one per core by default, with worker_timeout); task:
    the function run per case (default: master.sweep_worker.run_case); rerun_table: the table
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
    f, add = _partial_writer(sweep, partial_path)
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
                with local_cluster(n_workers or os.cpu_count() or 1, worker_timeout) as own:
                    execute(own, payloads, task, on_row, bar)
    except KeyboardInterrupt as exc:
        interrupted = exc
    finally:
        bar.close()
        f.close()
    rows = keep + new_rows
    with _SIGNALS.deferred():  # a second signal must not cut the table short
        write_outputs(sweep, rows, out)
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


# --------------------------------------------------------------------------- CLI

def main(argv=None) -> int:
    """Command line: see the module docstring.  argv: the arguments (default: sys.argv[1:]).
    Returns the exit status."""
    parser = cli.parser(__doc__)
    parser.add_argument("sweep", type=Path, help="sweep JSON file (see docs/sweep.md)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="address of a running Dask scheduler, e.g. tcp://10.0.0.5:8786 "
                        "(its workers must import this project and see the FMU paths; default: "
                        "a local cluster)")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes of the local cluster (default: one per core, "
                        f"here {os.cpu_count() or 1})")
    parser.add_argument("--out", type=Path, metavar="DIR",
                        help="output folder (default: out/sweep/<sweep stem> under the current "
                        "folder, or the folder of the --rerun-failed table)")
    parser.add_argument("--rerun-failed", type=Path, metavar="TABLE",
                        help="run the failed and missing cases of TABLE again and write the "
                        "merged table (default: run every case)")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar even on a terminal (default: a bar on a terminal, "
                        "nothing otherwise)")
    parser.add_argument("--worker-timeout", type=float, default=WORKER_TIMEOUT, metavar="S",
                        help="seconds to wait for the cluster: the connection to the scheduler, "
                        "its first worker, the closing (default %(default)g; raise it on a "
                        "loaded machine)")
    parser.add_argument("--step-timeout", type=float, metavar="S",
                        help="seconds any one FMI call of a case may take before its FMU's "
                        "process is killed and the case fails (default: no limit)")
    parser.add_argument("--in-process", action="store_true",
                        help="run each case's FMUs in the Dask worker process itself instead of "
                        "processes of their own (faster start; a crash kills the worker; "
                        "default: isolated)")
    args = parser.parse_args(argv)

    def fail(problems, code=2):
        for line in problems:
            print(f"error: {args.sweep}: {line}", file=sys.stderr)
        return code

    if args.workers is not None and args.workers < 1:
        return fail([f"--workers: expected a positive integer, got {args.workers}"])
    if args.workers is not None and args.scheduler:
        return fail(["--workers: applies to the local cluster, not with --scheduler"])
    if not (args.worker_timeout > 0 and math.isfinite(args.worker_timeout)):
        return fail([f"--worker-timeout: expected a positive number of seconds, got "
                     f"{args.worker_timeout:g}"])
    if args.step_timeout is not None and not (args.step_timeout > 0 and
                                              math.isfinite(args.step_timeout)):
        return fail([f"--step-timeout: expected a positive number of seconds, got "
                     f"{args.step_timeout:g}"])
    if args.step_timeout is not None and args.in_process:
        return fail(["--step-timeout: applies to isolated FMUs, not with --in-process (a call "
                     "in the worker's own process cannot be stopped)"])
    try:
        sw = load_sweep(args.sweep)
    except SweepError as exc:
        return fail(exc.problems)
    out = args.out or (args.rerun_failed.parent if args.rerun_failed else
                       Path("out") / "sweep" / args.sweep.stem)
    problem = _out_problem(out)
    if problem:
        return fail([problem])
    client = None
    if args.scheduler:
        try:
            from distributed import Client

            client = Client(args.scheduler, timeout=f"{args.worker_timeout}s")
        except Exception as exc:
            return fail([f"--scheduler: cannot connect to {args.scheduler}: "
                         f"{type(exc).__name__}: {exc}"], code=1)
    if client is not None:
        problems = preflight(client, sw, wait=args.worker_timeout)
        if problems:
            _close(client, None, args.worker_timeout)
            return fail(problems[:10], code=1)
    try:
        with _SIGNALS.installed():
            rows = run_sweep(sw, out, client=client, n_workers=args.workers,
                             rerun_table=args.rerun_failed, progress=not args.no_progress,
                             worker_timeout=args.worker_timeout, isolate=not args.in_process,
                             step_timeout=args.step_timeout)
    except SweepError as exc:
        return fail(exc.problems)
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        print(f"interrupted by {signal.Signals(signum).name}: {exc}; run the rest with "
              f"--rerun-failed", file=sys.stderr)
        return 128 + signum
    finally:
        if client is not None:
            _close(client, None, args.worker_timeout)
    print((out / "summary.md").read_text(), end="")
    print(f"wrote {out / 'table.csv'}, {out / 'summary.md'}, {out / 'summary.json'}, "
          f"{out / 'settling.png'}" + (f", {out / 'table.parquet'}"
                                      if (out / "table.parquet").exists() else ""))
    return 0 if all(r["status"] == "ok" for r in rows) else 1


def _out_problem(out: Path) -> Optional[str]:
    """Why the output folder cannot be used (it is a file, or cannot be created)."""
    if out.exists() and not out.is_dir():
        return f"--out: {out} is a file, not a folder"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return f"--out: cannot create {out}: {exc.strerror or exc}"
    if not os.access(out, os.W_OK | os.X_OK):
        return f"--out: cannot write into {out}"
    return None


if __name__ == "__main__":
    from master.process import hard_exit
    from master.sweep import main as _main  # the importable module's functions, not __main__'s

    hard_exit(_main())

