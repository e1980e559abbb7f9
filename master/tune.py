"""The tuning aid (beyond the paper): controller parameters for actuator limits.

    python master/tune.py SCENARIO --limits delta=20deg [--initial-errors CH=LO:HI,...]
                          [--sample diagonal|corners] [--mismatch 0,1] [--space NAME=LO:HI,...]
                          [--objective settling|effort] [--budget 40] [--batch 4] [--seed 0]
                          [--workers N | --scheduler ADDRESS] [--out-dir DIR]
                          [--write-scenario PATH]

Finds T, alpha, p, q, mu, rho0 (rhoT) and the observer's T1, alpha1 that minimise the settling
time (or the effort) subject to: the envelope never reached, the limits respected (the commands
within them: saturation never acts), settling before T and the guarantee's sampling criterion,
worst case over a sample of the initial-error range and the stated mismatch.  optuna's
constrained multi-objective TPE proposes candidates, their runs go to the Dask cluster of
master/sweep.py.  Writes DIR/trials.csv, trials.md, pareto.png, summary.json and the scenario
with the chosen parameters (DIR/tuned.json or --write-scenario), which master/run.py runs.
The library is the package master/tune/.
"""

import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the project importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

if __name__ == "__main__":
    from master.process import hard_exit
    from master.tune.cli import main

    hard_exit(main())
