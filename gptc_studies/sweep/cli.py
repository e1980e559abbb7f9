"""Monte-Carlo and parameter sweeps of a scenario on Dask:

    gptc sweep SWEEP.json [--scheduler ADDRESS] [--workers N] [--output-dir DIR]
                           [--worker-timeout S] [--step-timeout S] [--in-process]
    gptc sweep SWEEP.json --rerun-failed DIR/table.csv [--output-dir DIR]

SWEEP.json names a base scenario (relative to the sweep file) and grids or distributions over
its parameters ("component.parameter": {"grid": [...]}, {"uniform": [lo, hi]},
{"normal": [mean, sd]}, {"choice": [...]}, or a plain value); see docs/sweep.md.  Every case is
one full co-simulation (master.cosim) in a Dask worker process: a LocalCluster with one
single-threaded worker process per core by default (FMUs hold the GIL, so a process per worker),
or the workers of an existing scheduler; --workers is at most the number of CPUs this process may
run on (a larger number is a usage error: more workers only share the CPUs).  The cluster's
scratch files (Dask's and the extracted FMUs) live in a temporary folder of the sweep's own,
removed at the end.  Writes DIR/table.csv (one row per case: parameters,
status, error, run time, the tracking metrics of gptc_studies.metrics per controller channel; also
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
writes the merged table; every row of a table records the digests of the sweep file and of its
base scenario (columns sweep_sha256, scenario_sha256), and the table of another sweep is
refused, naming both.  Every output is written atomically: when one cannot be written (a full
disk) one error line says which (the table then goes to a fallback file, named), the summary is
printed all the same, nothing is left half-written, exit status 1.  Exit status: 0 every case ran, 1 some case failed (the table is
written all the same), 2 invalid sweep file, table or options (one line per problem naming the
field), 128 + the signal when stopped by SIGINT (Ctrl-C, 130), SIGTERM (143) or SIGHUP (129):
the table and the summary of the cases done are written first, and --rerun-failed runs the rest.
A progress bar (tqdm) shows on a terminal only.

The library is the package gptc_studies/sweep/: spec (the sweep file and its cases), worker (one case
in a worker process, and why it is written as it is), table (table, re-run, summary, plot),
driver (the cluster); this module is the command line.  The scheduler allows no retry of a task whose worker
died and at most one case per worker thread is in flight, so a worker that dies in a case makes
that case (only) a failed row; the results are written before the cluster is closed.

``--worker-timeout S`` (default WORKER_TIMEOUT, 60 s) bounds every wait on the cluster: the
connection to a scheduler, the first worker of --scheduler to join, the closing of the cluster.
A wait ends as soon as what it waits for is there, so a large value costs nothing on a fast
machine; raise it on a loaded or slow one (the tests use 600 s).
"""

from __future__ import annotations

import math
import os
import signal
import sys
import argparse
from pathlib import Path
from typing import Optional

from master import cli

from .driver import _SIGNALS, WORKER_TIMEOUT, close_cluster, connect, cpu_bound, run_sweep
from .spec import SweepError, load_sweep
from .table import UnwrittenError, summarize, summary_markdown


def cluster_options() -> argparse.ArgumentParser:
    """``--scheduler`` and ``--worker-timeout`` (commands that run cases on a Dask cluster)."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="address of a running Dask scheduler, e.g. tcp://10.0.0.5:8786 (its "
                        "workers must import this project and see the FMU paths; default: a "
                        "local cluster)")
    p.add_argument("--worker-timeout", type=float, default=WORKER_TIMEOUT, metavar="S",
                   help="seconds to wait for the cluster: the connection to the scheduler, its "
                        "first worker, the closing (default %(default)g; raise it on a loaded "
                        "machine)")
    return p


PARENTS = (cluster_options, cli.progress_options, cli.step_timeout_options)


def add_arguments(parser) -> None:
    """The command line's arguments (see the module docstring), added to ``parser``."""
    parser.add_argument("sweep", type=Path, help="sweep JSON file (see docs/sweep.md)")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes of the local cluster, at most one per CPU this "
                        f"process may run on (default: one per CPU, here {cpu_bound()})")
    parser.add_argument("--output-dir", type=Path, metavar="DIR",
                        help="output folder (default: out/sweep/<sweep stem> under the current "
                        "folder, or the folder of the --rerun-failed table)")
    parser.add_argument("--rerun-failed", type=Path, metavar="TABLE",
                        help="run the failed and missing cases of TABLE again and write the "
                        "merged table (default: run every case)")
    parser.add_argument("--in-process", action="store_true",
                        help="run each case's FMUs in the Dask worker process itself instead of "
                        "processes of their own (faster start; a crash kills the worker; "
                        "default: isolated)")


def execute(args) -> int:
    """Command line: see the module docstring.  args: the parsed arguments.
    Returns the exit status."""

    def fail(problems, code=2):
        for line in problems:
            print(f"error: {args.sweep}: {line}", file=sys.stderr)
        return code

    if args.workers is not None and args.workers < 1:
        return fail([f"--workers: expected a positive integer, got {args.workers}"])
    if args.workers is not None and args.workers > cpu_bound():
        return fail([f"--workers: at most {cpu_bound()} (the CPUs this process may run on; "
                     f"more workers only share them), got {args.workers}"])
    if args.workers is not None and args.scheduler:
        return fail(["--workers: applies to the local cluster, not with --scheduler"])
    for option, seconds in (("--worker-timeout", args.worker_timeout),
                            ("--step-timeout", args.step_timeout)):
        if seconds is not None and not (seconds > 0 and math.isfinite(seconds)):
            return fail([f"{option}: expected a positive number of seconds, got {seconds:g}"])
    if args.step_timeout is not None and args.in_process:
        return fail(["--step-timeout: applies to isolated FMUs, not with --in-process (a call "
                     "in the worker's own process cannot be stopped)"])
    try:
        sw = load_sweep(args.sweep)
    except SweepError as exc:
        return fail(exc.problems)
    out = args.output_dir or (args.rerun_failed.parent if args.rerun_failed else
                       Path("out") / "sweep" / args.sweep.stem)
    problem = _out_problem(out)
    if problem:
        return fail([problem])
    client = None
    if args.scheduler:
        client, problems = connect(args.scheduler, sw.base, args.worker_timeout)
        if problems:
            return fail(problems, code=1)
    try:
        with _SIGNALS.installed():
            rows = run_sweep(sw, out, client=client, n_workers=args.workers,
                             rerun_table=args.rerun_failed, progress=not args.no_progress,
                             worker_timeout=args.worker_timeout, isolate=not args.in_process,
                             step_timeout=args.step_timeout)
    except SweepError as exc:
        return fail(exc.problems)
    except UnwrittenError as exc:
        print(summary_markdown(summarize(sw, exc.rows)), end="")
        return fail([str(exc)], code=1)
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        print(f"interrupted by {signal.Signals(signum).name}: {exc}; run the rest with "
              f"--rerun-failed", file=sys.stderr)
        return 128 + signum
    finally:
        if client is not None:
            close_cluster(client, None, args.worker_timeout)
    print(summary_markdown(summarize(sw, rows)), end="")
    print(f"wrote {out / 'table.csv'}, {out / 'summary.md'}, {out / 'summary.json'}, "
          f"{out / 'settling.png'}" + (f", {out / 'table.parquet'}"
                                      if (out / "table.parquet").exists() else ""))
    return 0 if all(r["status"] == "ok" for r in rows) else 1


def main(argv=None) -> int:
    """Command line: see the module docstring.  argv: the arguments (default:
    sys.argv[1:]).  Returns the exit status."""
    return cli.command_main(sys.modules[__name__], argv)


def _out_problem(out: Path) -> Optional[str]:
    """Why the output folder cannot be used (it is a file, or cannot be created)."""
    if out.exists() and not out.is_dir():
        return f"--output-dir: {out} is a file, not a folder"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return f"--output-dir: cannot create {out}: {exc.strerror or exc}"
    if not os.access(out, os.W_OK | os.X_OK):
        return f"--output-dir: cannot write into {out}"
    return None
