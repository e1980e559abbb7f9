"""A Jacobi master with the step pattern of the caller (tests/gptc_fmi/test_step_patterns.py): any
sequence of communication step sizes, and steps tried then retried after fmi2SetFMUstate, as
third-party hosts do (OMSimulator's last step of a few ulp to land on the stop time, its
variable-step master, error-controlled masters that reject a step).

It drives the scenario's FMUs through master.instance.LocalInstance (the calls master.cosim
makes) but chooses every step itself; the result has master.cosim's layout (a Result with
"time" and "component.variable" columns, a row per communication point)."""

from __future__ import annotations

from typing import Dict, Iterable, Optional, Sequence

import numpy as np

from master import archive
from master.instance import LocalInstance
from master.results import Result


def run(sc, steps: Sequence[float], retries: Optional[Dict[int, float]] = None) -> Result:
    """The scenario ``sc`` (loaded for Jacobi) stepped with ``steps`` (s, in order, from
    sc.start); ``retries``: {step index: h_try} where every FMU first takes a step of h_try from
    the same point, is put back with fmi2SetFMUstate (its state taken before with
    fmi2GetFMUstate), and then takes the step of the pattern."""
    retries = retries or {}
    insts = {n: LocalInstance(c, archive.extracted(c.fmu), False)
             for n, c in sc.components.items()}
    fetch: Dict[str, list] = {n: [] for n in insts}
    for c1, v1, _, _ in sc.connections:
        if v1 not in fetch[c1]:
            fetch[c1].append(v1)
    for c, v in sc.record:
        if v not in fetch[c]:
            fetch[c].append(v)
    inputs: Dict[str, list] = {n: [] for n in insts}
    for _, _, c2, v2 in sc.connections:
        inputs[c2].append(v2)
    values: Dict[tuple, float] = {}

    def publish(name, out):
        values.update({(name, v): x for v, x in zip(fetch[name], out)})

    def inputs_of(name):
        return [values[(c1, v1)] for c1, v1, c2, _ in sc.connections if c2 == name]

    ok = False
    try:
        for name, inst in insts.items():
            inst.instantiate()
            inst.setup_experiment(sc.start, sc.stop)
            inst.set_start_values()
            inst.bind(inputs[name], fetch[name])
        for call in ("enter_initialization_mode", "exit_initialization_mode"):
            for inst in insts.values():
                getattr(inst, call)()
            for _ in insts:  # along chains of connections
                for name, inst in insts.items():
                    publish(name, inst.get_outputs())
                for name, inst in insts.items():
                    inst.set_inputs(inputs_of(name))
        rows = [[sc.start] + [values[k] for k in sc.record]]
        t = sc.start
        for k, h in enumerate(steps):
            given = {name: inputs_of(name) for name in insts}
            if k in retries:
                saved = {n: i.fmu.getFMUstate() for n, i in insts.items()}
                for name, inst in insts.items():
                    inst.begin_step(t, retries[k], given[name])
                for name, inst in insts.items():
                    inst.fmu.setFMUstate(saved[name])
                    inst.fmu.freeFMUstate(saved[name])
            for name, inst in insts.items():
                inst.begin_step(t, h, given[name])
            for name, inst in insts.items():
                publish(name, inst.end_step())
            t = t + h
            rows.append([t] + [values[key] for key in sc.record])
        ok = True
    finally:
        for inst in insts.values():
            inst.close(ok)
    return Result(["time"] + [f"{c}.{v}" for c, v in sc.record], np.array(rows))


def random_steps(h: float, stop: float, seed: int, low: float = 0.5,
                 high: float = 1.5) -> Iterable[float]:
    """Step sizes drawn uniformly from [low h, high h] up to ``stop`` (the last one shortened
    to land on it exactly as a sum)."""
    rng = np.random.default_rng(seed)
    t, out = 0.0, []
    while stop - t > 1e-12:
        step = min(float(rng.uniform(low * h, high * h)), stop - t)
        out.append(step)
        t += step
    return out
