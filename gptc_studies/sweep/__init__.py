"""Monte-Carlo and parameter sweeps of a scenario on Dask, the library (the command line is
``gptc sweep``, :mod:`.cli`, whose docstring says what a sweep does and writes).

Modules: :mod:`.spec` (the sweep file and its cases), :mod:`.worker` (one case in a worker
process, and why it is written as it is), :mod:`.table` (table, re-run, summary, plot),
:mod:`.driver` (the cluster), :mod:`.cli` (the command line).
"""

from .driver import (WORKER_TIMEOUT, Progress, close_cluster, connect, execute, local_cluster,
                     payload_of, preflight, run_sweep)
from .spec import Sweep, SweepError, load_sweep, sweep_from_dict
from .table import read_table
from .worker import run_case
from .cli import main

__all__ = ["WORKER_TIMEOUT", "Progress", "close_cluster", "connect", "execute", "local_cluster", "payload_of", "preflight",
           "run_sweep", "Sweep", "SweepError", "load_sweep", "sweep_from_dict", "read_table",
           "run_case", "main"]
