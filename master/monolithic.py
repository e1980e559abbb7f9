"""The monolithic reference of the Sec. 4.1 loop: the same core code (gptc) in one Python loop,
no FMI, with the sampling semantics of the Gauss-Seidel master in the order observer,
controller, plant (see :mod:`master.cosim`):

    d_hat_k = observer.update(x_n(t_k), F, u_(k-1), h)
    u_k     = controller.control(t_k, x(t_k), x1d derivatives, F, d_hat_k)
    x(t_(k+1)) = plant.step(t_k, h, u_k / b)

Row 0 holds the initial outputs, row k + 1 the outputs after the step to t_(k+1), exactly as the
master records them.  Parameter values come from the scenario, defaults from the FMUs'
modelDescription start values, so the reference and the co-simulation cannot disagree on a
default.  Used by the tests and benchmarks to isolate what the co-simulation itself adds.
"""

from __future__ import annotations

from typing import Dict

import numpy as np

from gptc.backstepping import GPTController
from gptc.chain import ChainPlant
from gptc.disturbance import Disturbance
from gptc.laws import PTLaw
from gptc.observer import PTObserver
from gptc.performance import PerformanceFunction

from .cosim import Result
from .scenario import Scenario

CHAIN_LOOP = {("observer", "d_hat", "controller", "d_hat"), ("controller", "u", "observer", "u"),
              ("controller", "u_cmd", "plant", "u")}


def _values(sc: Scenario, name: str) -> Dict[str, object]:
    comp = sc.components[name]
    values = {v.name: v.start for v in comp.variables.values() if v.start is not None}
    values = {k: (int(v) if comp.variables[k].type == "Integer" else float(v))
              for k, v in values.items()}
    values.update(comp.parameters)
    return values


def run_chain_loop(sc: Scenario) -> Result:
    """Run the plant/observer/controller loop of the scenario without FMI."""
    n = _values(sc, "plant")["n"]
    expected = CHAIN_LOOP | {("plant", f"x{i}", "controller", f"x{i}") for i in range(1, n + 1)} \
        | {("plant", f"x{n}", "observer", "x_n")}
    if set(sc.connections) != expected or sc.algorithm != "gauss-seidel" \
            or list(sc.components) != ["observer", "controller", "plant"]:
        raise ValueError("the monolithic reference covers the Sec. 4.1 loop in Gauss-Seidel "
                         "order observer, controller, plant only")
    P, Ob, C = (_values(sc, c) for c in ("plant", "observer", "controller"))

    dist = Disturbance(**{k[2:]: P[k] for k in P if k.startswith("d_")})
    plant = ChainPlant(n, P["b"], [P[f"x{i}_0"] for i in range(1, n + 1)], dist, P["substeps"])
    observer = PTObserver(PTLaw(Ob["alpha1"], Ob["T1"], Ob["p1"], Ob["q1"], Ob["mu1"], N=1),
                          Ob["beta"], e_hat0=Ob["e_hat0"])
    nc = C["n"]
    controller = GPTController(nc, PTLaw(C["alpha"], C["T"], C["p"], C["q"], C["mu"], N=nc,
                                         eps=C["eps"]),
                               PerformanceFunction(C["rho0"], C["rhoT"], C["T"]))
    ref = [C["x1d"]] + [C[f"x1d_d{k}"] for k in range(1, nc + 1)]

    out = {("observer", k): Ob[k] for k in ("d_hat", "e_tilde")}
    out.update({("controller", k): C[k] for k in ("u", "u_cmd", "delta1", "rho", "e1")})

    def plant_outputs(t):
        for i in range(1, 6):
            out[("plant", f"x{i}")] = plant.x[i - 1] if i <= n else 0.0
        out[("plant", "d")] = dist(t)

    missing = [f"{c}.{v}" for c, v in sc.record if (c, v) not in out
               and not (c == "plant" and v in {f"x{i}" for i in range(1, 6)} | {"d"})]
    if missing:
        raise ValueError(f"the monolithic reference does not compute {', '.join(missing)}")

    h = sc.step
    data = np.empty((sc.n_steps + 1, 1 + len(sc.record)))
    plant_outputs(sc.start)
    data[0] = [sc.start] + [out[key] for key in sc.record]
    for k in range(sc.n_steps):
        t = sc.start + k * h
        out[("observer", "d_hat")] = observer.update(plant.x[n - 1], Ob["F"],
                                                     out[("controller", "u")], h)
        out[("observer", "e_tilde")] = observer.e_tilde
        r = controller.control(t, plant.x[:nc], ref, C["F"], out[("observer", "d_hat")])
        out.update({("controller", "u"): r.u, ("controller", "u_cmd"): r.u / C["b"],
                    ("controller", "delta1"): r.delta1, ("controller", "rho"): r.rho,
                    ("controller", "e1"): r.errors[0]})
        plant.step(t, h, out[("controller", "u_cmd")])
        plant_outputs(t + h)
        data[k + 1] = [t + h] + [out[key] for key in sc.record]
    return Result(["time"] + [f"{c}.{v}" for c, v in sc.record], data)
