"""The tuning loop: optuna proposes candidates in batches, every run of a batch goes to the Dask
cluster of :mod:`gptc_studies.sweep` (its ``local_cluster`` and ``execute``), the worst case of each
candidate's runs goes back to optuna.

Why optuna (5.x, ``TPESampler(multivariate=True)`` with ``Trial.set_constraint``): the problem
has two objectives (settling time, effort) whose trade-off is the answer (the Pareto front), hard
constraints that only a run can evaluate (envelope, limits, settling before T), nine mixed
log/linear dimensions and a budget of tens of runs, each seconds long.  optuna's constrained
multi-objective TPE handles all of that natively, and its ask/tell interface lets the batch of
a round run in parallel on the cluster with the candidates told back in a fixed order (with
``constant_liar`` for the trials still running), so a seed gives the same candidates on 1 or 2
workers.  scipy.optimize offers no multi-objective method and its constrained global method
(differential_evolution) needs a population of ~10x the dimension per generation.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional

from master.errors import MasterError
from gptc_studies.guarantee.limits import Limit, enforce_in_plant

from . import space as space_mod
from .cases import Case, case_data, horizon
from .objective import Evaluation, aggregate


@dataclass
class Setup:
    """Everything fixed during a tuning run."""

    data: dict                      # the scenario dict, FMU paths absolute
    base: Path                      # the folder of the scenario's FMU paths
    path: Path                      # the scenario file
    controllers: List[str]          # the controller components
    observers: List[str]            # the observer components
    chans: list                     # gptc_studies.guarantee.channels.Channel of each controller
    plant: Optional[str]            # the plant component with the actuators, if any
    limits: List[Limit]             # the actuator limits (scenario and --limits)
    cases: List[Case]               # the runs of every candidate
    nominal: Dict[str, tuple]       # plant parameter -> (nominal, true), for the mismatch
    space: Dict[str, space_mod.Dim]  # the search space
    tol: float = 1e-6               # settling tolerance on |Delta1|, chain units
    objective: str = "settling"     # the objective the choice minimises, or "effort"
    after: float = 0.5              # s simulated after T
    margin: float = 0.1             # keep max |Delta1|/rho <= 1 - margin

    def candidate_data(self, values: Dict[str, float]) -> dict:
        """The scenario dict of a candidate: its parameters, the plant enforcing the limits
        it can (delta_max for a limit on every servo, delta_rate_max likewise).

        Parameters: values, the candidate."""
        data = space_mod.apply(copy.deepcopy(self.data), self.controllers, self.observers,
                               values)
        return enforce_in_plant(data, self.plant, self.limits)

    def payloads(self, trial: int, values: Dict[str, float], first_case: int) -> List[dict]:
        """One payload per case of a candidate.  Parameters: trial, its number; values, the
        candidate; first_case, the id of its first case (the others follow)."""
        data = self.candidate_data(values)
        exp = data["experiment"]
        start, h = float(exp.get("start", 0.0)), float(exp["step"])
        exp["stop"] = round(horizon(values["T"], h, start, self.after), 12)
        out = []
        for i, case in enumerate(self.cases):
            d = case_data(data, self.chans, case, self.nominal, self.plant) if self.plant \
                else data
            out.append({"case": first_case + i, "trial": trial, "scenario": d,
                        "base": str(self.base), "limits": list(self.limits), "tol": self.tol})
        return out


class RunsFailed(MasterError):
    """No run could start (the workers cannot import or load what the runs need)."""


@dataclass
class Outcome:
    """What a tuning run gives: the ``evaluations`` of the candidates, the number of ``runs``,
    the wall time ``wall_s`` (s), the number of ``workers``, the ``rounds`` (batches of
    candidates) and ``notes`` (remarks on the run)."""

    evaluations: List[Evaluation]
    runs: int
    wall_s: float
    workers: int
    rounds: int = 0
    notes: List[str] = field(default_factory=list)


def run(setup: Setup, budget: int, batch: int, seed: int, client=None,
        n_workers: Optional[int] = None, progress: bool = True,
        worker_timeout: float = 60.0, start_values: Optional[Dict[str, float]] = None
        ) -> Outcome:
    """Evaluate ``budget`` candidates, ``batch`` at a time, on ``client`` or on a LocalCluster
    of ``n_workers`` processes (gptc_studies.sweep.local_cluster).

    Parameters: setup; budget, number of candidates; batch, candidates per round (keep it fixed
    to compare worker counts: the candidates then do not depend on them); seed, optuna's seed;
    client, an existing dask client; n_workers, local cluster size; progress, a tqdm bar on
    stderr (shown on a terminal only); worker_timeout, s for the cluster waits; start_values, a first candidate (the
    scenario's own parameters)."""
    import optuna

    from gptc_studies.sweep import execute, local_cluster

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=seed, multivariate=True,
                                         n_startup_trials=max(4, budget // 4))
    study = optuna.create_study(directions=["minimize", "minimize"], sampler=sampler)
    if start_values:
        study.enqueue_trial(space_mod.clip_to(setup.space, start_values))
    evals: List[Evaluation] = []
    bar = None
    if progress:  # (on a terminal only, as every bar: master.progress)
        from master import progress as progress_mod

        bar = progress_mod.bar(budget * len(setup.cases), "tuning", leave=True)
    t0 = time.perf_counter()
    rounds = 0
    next_case = 0

    def go(c):
        nonlocal rounds, next_case
        while len(evals) < budget:
            trials = [study.ask() for _ in range(min(batch, budget - len(evals)))]
            values = [space_mod.suggest(tr, setup.space) for tr in trials]
            payloads = []
            for tr, v in zip(trials, values):
                payloads += setup.payloads(tr.number, v, next_case)
                next_case += len(setup.cases)

            def on_row(row):
                if bar is not None:
                    bar.update(1)

            rows = execute(c, payloads, task=_task(), on_row=on_row)
            if rounds == 0 and rows and all("reached" not in r for r in rows):
                raise RunsFailed(f"every run of the first round failed before its simulation "
                                 f"started: {rows[0].get('error') or 'no result'}")
            by_case = {r["case"]: r for r in rows}
            for tr, v in zip(trials, values):
                mine = [by_case.get(p["case"], {"status": "failed", "error": "no result"})
                        for p in payloads if p["trial"] == tr.number]
                T = v["T"]
                ev = aggregate(tr.number, v, mine, setup.limits, T + setup.after, setup.margin)
                for k in sorted(ev.constraints):  # <= 0 feasible (optuna's constrained TPE)
                    tr.set_constraint(k, ev.constraints[k])
                study.tell(tr, [min(ev.settle, 1e12), min(ev.effort, 1e12)])
                evals.append(ev)
            rounds += 1
            if bar is not None:
                feas = [e for e in evals if e.feasible]
                bar.set_postfix_str(f"feasible {len(feas)}/{len(evals)}" + (
                    f", best settling {min(e.settle for e in feas):.3f} s" if feas else ""))

    try:
        if client is not None:
            workers = len(client.nthreads())
            go(client)
        else:
            import os

            workers = n_workers or os.cpu_count() or 1
            with local_cluster(workers, worker_timeout) as own:
                go(own)
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    return Outcome(evals, sum(e.runs for e in evals), wall, workers, rounds)


def _task():
    from .worker import evaluate

    return evaluate
