"""Shared, cached co-simulation runs of the scenarios (each takes a few seconds): computed once
per test session, by whichever test process (pytest-xdist worker) asks first, and read by the
others from the session's shared folder (tests/shared.py), bit for bit (float64 in .npy)."""

import functools
import json
import sys
from pathlib import Path

import numpy as np

import shared
from master import cosim, results, scenario

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
#: the gptc command, run as a subprocess with this interpreter (as the console script does)
GPTC = [sys.executable, "-m", "gptc_studies"]


def _shared_result(key: str, compute) -> results.Result:
    """compute() (a Result) once per session, shared by the test processes, bit for bit."""
    def make(folder: Path) -> None:
        r = compute()
        np.save(folder / "data.npy", r.data)
        (folder / "names.json").write_text(json.dumps(r.names))

    folder = shared.folder(key, make)
    return results.Result(json.loads((folder / "names.json").read_text()),
                          np.load(folder / "data.npy"))


def _key(kind: str, name: str, overrides: dict) -> str:
    """The run's key: its scenario as run (the file with the overrides applied), so that two
    ways of asking for the same run (algorithm="gauss-seidel" or the file's own) share it."""
    return f"{kind}:{name}:" + json.dumps(_data(name, **overrides), sort_keys=True)


@functools.lru_cache(maxsize=None)
def cosim_run(name: str, **overrides) -> results.Result:
    """cosim.simulate of the scenario with the overrides (see load), once per session."""
    return _shared_result(_key("cosim_run", name, overrides),
                          lambda: cosim.simulate(load(name, **overrides)))


@functools.lru_cache(maxsize=None)
def mono_run(name: str, **overrides) -> results.Result:
    """The monolithic reference (gptc_studies.monolithic, no FMI) of the scenario with the
    overrides (see load): the aircraft loop for sec42_aircraft, else the chain loop; once per
    session."""
    from gptc_studies import monolithic

    loop = monolithic.run_aircraft_loop if name == "sec42_aircraft" else monolithic.run_chain_loop
    return _shared_result(_key("mono_run", name, overrides),
                          lambda: loop(load(name, **overrides)))


def load(name: str, **overrides) -> scenario.Scenario:
    """The scenario file ``name`` with the overrides (algorithm, record, stop, step, parameters:
    ((component, parameter, value), ...), fmus: ((component, FMU path), ...))."""
    return scenario.from_dict(_data(name, **overrides), base=SCENARIOS)


def _data(name: str, algorithm: str = None, record: tuple = None, stop: float = None,
          step: float = None, parameters: tuple = (), fmus: tuple = ()) -> dict:
    data = json.loads((SCENARIOS / f"{name}.json").read_text())
    for component, fmu in fmus:
        data["components"][component]["fmu"] = fmu
    for component, parameter, value in parameters:
        data["components"][component]["parameters"][parameter] = value
    if stop:
        data["experiment"]["stop"] = stop
    if step:
        data["experiment"]["step"] = step
    if algorithm:
        data["algorithm"] = algorithm
    if record:
        data["record"] = list(record)
    return data
