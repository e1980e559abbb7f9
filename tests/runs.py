"""Shared, cached co-simulation runs of the scenarios (each takes a few seconds)."""

import functools
import json
import sys
from pathlib import Path

from master import cosim, scenario

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
#: the gptc command, run as a subprocess with this interpreter (as the console script does)
GPTC = [sys.executable, "-m", "gptc_studies"]


@functools.lru_cache(maxsize=None)
def cosim_run(name: str, **overrides):
    return cosim.simulate(load(name, **overrides))


def load(name: str, algorithm: str = None, record: tuple = None, stop: float = None,
         step: float = None) -> scenario.Scenario:
    data = json.loads((SCENARIOS / f"{name}.json").read_text())
    if stop:
        data["experiment"]["stop"] = stop
    if step:
        data["experiment"]["step"] = step
    if algorithm:
        data["algorithm"] = algorithm
    if record:
        data["record"] = list(record)
    return scenario.from_dict(data, base=SCENARIOS)
