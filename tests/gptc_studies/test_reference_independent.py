"""The monolithic reference is independent of what it checks: it imports nothing of the FMI path
(fmpy, pythonfmu, the FMU adapters gptc_fmi, the master's master.cosim), read from its import
graph and confirmed by running it with those modules made unimportable; and the closed loop it
and the FMUs share satisfies the Lyapunov identity of eq. 35 with the envelope of eq. 16 and its
derivative computed here (finite differences), not taken from the code under test."""

import ast
import json
import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from claims import envelope
from gptc.backstepping import GPTController
from gptc.laws import PTLaw
from gptc.performance import PerformanceFunction
from master import cosim
from runs import ROOT, load

FMI_PATH = ("fmpy", "pythonfmu", "gptc_fmi", "master.cosim")


def _module_file(name):
    path = ROOT / Path(*name.split("."))
    if (path / "__init__.py").is_file():
        return path / "__init__.py"
    return path.with_suffix(".py") if path.with_suffix(".py").is_file() else None


def _imports(name):
    """Every module a project module imports (any depth of its body, relative imports resolved),
    except under ``if TYPE_CHECKING:``."""
    file = _module_file(name)
    with warnings.catch_warnings():  # a docstring's invalid escape is not our concern here
        warnings.simplefilter("ignore")
        tree = ast.parse(file.read_text())
    package = name if file.name == "__init__.py" else name.rpartition(".")[0]
    found = set()

    def visit(node):
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            return
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([base] if base else []))
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names)  # submodules, if they are
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return {m for m in found if m}


def import_closure(start):
    """The modules reachable from ``start`` through the project's own modules."""
    seen, todo = set(), [start]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        if name.split(".")[0] in ("master", "gptc", "gptc_fmi", "gptc_studies") and \
                _module_file(name):
            todo.extend(_imports(name))
    return seen


def _on_fmi_path(name):
    return any(name == m or name.startswith(m + ".") for m in FMI_PATH)


def test_the_reference_imports_nothing_of_the_fmi_path():
    closure = import_closure("gptc_studies.monolithic")
    assert {"gptc.backstepping", "gptc.observer", "gptc.chain", "gptc.aircraft"} <= closure
    assert sorted(m for m in closure if _on_fmi_path(m)) == []


def test_the_closure_finds_what_the_master_imports():
    """The check can fail: the master's own closure contains fmpy."""
    assert "fmpy" in import_closure("master.cosim")
    assert "master.cosim" in import_closure("master.run")  # (from master import ..., cosim)


_CHILD = r'''
import importlib.abc, json, sys
import numpy as np
sys.path.insert(0, {root!r})
from master import scenario      # reading a scenario reads the FMUs' modelDescription (fmpy)

def load(name, stop):
    path = {root!r} + "/scenarios/" + name + ".json"
    data = json.load(open(path))
    data["experiment"]["stop"] = stop
    data["components"]["plant"]["parameters"].update({events!r}[name])
    return scenario.from_dict(data, base=scenario.Path(path).parent)

scs = {{name: load(name, stop) for name, stop in {stops!r}.items()}}
BLOCKED = {blocked!r}

def blocked(name):
    return any(name == m or name.startswith(m + ".") for m in BLOCKED)

class Refuse(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if blocked(name):
            raise ImportError("blocked: " + name)
        return None

for name in [m for m in sys.modules if blocked(m)]:
    del sys.modules[name]
import master
master.__dict__.pop("cosim", None)
sys.meta_path.insert(0, Refuse())
from gptc_studies import monolithic
np.save({out!r} + "/chain.npy", monolithic.run_chain_loop(scs["sec41_case_a"]).data)
np.save({out!r} + "/aircraft.npy", monolithic.run_aircraft_loop(scs["sec42_aircraft"]).data)
print(json.dumps(sorted(m for m in sys.modules if blocked(m))))
'''

EVENTS = {"sec41_case_a": {"kick_time": 0.2, "kick_x2": 0.3},
          "sec42_aircraft": {"delta_max": 0.5}}
STOPS = {"sec41_case_a": 0.5, "sec42_aircraft": 0.2}


def test_the_reference_runs_with_the_fmi_path_unimportable(built_fmus, tmp_path):
    """In a child process where importing fmpy, pythonfmu, gptc_fmi or master.cosim raises
    ImportError (and none of them is loaded), both references run, and their rows equal the
    co-simulation's here, bit for bit."""
    code = _CHILD.format(root=str(ROOT), events=EVENTS, stops=STOPS, blocked=FMI_PATH,
                         out=str(tmp_path))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert json.loads(proc.stdout.strip().splitlines()[-1]) == []
    for name, stem in (("sec41_case_a", "chain"), ("sec42_aircraft", "aircraft")):
        sc = load(name, stop=STOPS[name])
        sc.components["plant"].parameters.update(EVENTS[name])
        co = cosim.simulate(sc)
        assert np.max(np.abs(np.load(tmp_path / f"{stem}.npy") - co.data)) == 0.0


# -- eq. 35 with the envelope written here ---------------------------------------------------

RHO0, RHOT, T, ALPHA = 5.0, 0.1, 3.0, 0.38  # Table 1


def _closed_loop_lyapunov_rate(t, x, h=1e-5):
    """(dV/dt by central differences along the closed chain, sum e_i u_pt(e_i)) at (t, x), for
    the pure chain x1' = x2, x2' = x3, x3' = u (d = d_hat = 0), V = sum e_i^2 / 2, e1 from eq. 19
    with the envelope of eq. 16 written in tests/claims.py, e2, e3 from the controller."""
    law = PTLaw(ALPHA, T, 1.0, 1.0, 1.0, N=3, eps=1e-6)
    ctl = GPTController(3, law, PerformanceFunction(RHO0, RHOT, T))
    ref = [0.0] * 4

    def errors(tau, state):
        r = ctl.control(tau, list(state), ref)
        e1 = math.tan(math.pi * state[0] / (2.0 * float(envelope(tau))))
        return np.array([e1] + list(r.errors[1:])), r.u

    def flow(tau, state):
        return np.array([state[1], state[2], errors(tau, state)[1]])

    def rk4(tau, state, dt):
        k1 = flow(tau, state)
        k2 = flow(tau + dt / 2, state + dt / 2 * k1)
        k3 = flow(tau + dt / 2, state + dt / 2 * k2)
        k4 = flow(tau + dt, state + dt * k3)
        return state + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    x = np.array(x, dtype=float)
    V = [0.5 * np.sum(errors(t + s, rk4(t, x, s))[0] ** 2) for s in (-h, h)]
    e = errors(t, x)[0]
    return (V[1] - V[0]) / (2 * h), float(np.sum(e * np.array([law(v) for v in e])))


@pytest.mark.parametrize("t, x", [(0.4, [1.2, -0.8, 0.5]), (1.1, [0.3, 0.4, -1.0]),
                                  (2.0, [-0.05, 0.02, 0.3])])
def test_lyapunov_identity_with_the_envelope_of_eq16(t, x):
    """V_n' = sum e_i u_pt(e_i) (eq. 35) along the closed loop, at times t < T where rho' != 0:
    the derivative of e1 = tan(pi x1 / (2 rho)) taken here by finite differences of eq. 16 only
    matches the controller's design if the controller's rho' and rho'' are eq. 16's."""
    dV, identity = _closed_loop_lyapunov_rate(t, x)
    assert identity < 0
    assert dV == pytest.approx(identity, rel=1e-5)
