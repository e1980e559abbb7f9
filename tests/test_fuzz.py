"""Property-based fuzzing of the master's command line with malformed and extreme scenarios.

Starting from Sec. 4.1 case (a) (shortened to a few milliseconds so that runs that get through
are fast), hypothesis applies one to four mutations: delete or add keys anywhere, replace any
value by one of the wrong type, put NaN / inf / huge / negative / tiny numbers in the experiment
and in parameters (including the paper's out-of-range values: alpha = 1.5, T = -1, rho0 < rhoT,
initial states outside the envelope), name unknown components and variables in connections,
record and order, point FMU paths at missing, non-zip and wrong-kind files, and corrupt the JSON
text itself.  Each scenario runs through ``master.run.main`` in this process.

Property: the exit status is 0, 1 or 2 and nothing escapes as a traceback; on 1 or 2 every line
on stderr is an "error: ..." line (or a warning an FMU logged, "[WARNING] component t=...") and
the output CSV does not exist; on 0 the CSV exists, its times increase and every value in it is
finite.

Derandomized (the same examples in every run).  One parameter is kept in a safe range: the plant's
``substeps`` costs linear time (2**31 - 1 is a valid value that would run for days), so values
between 100 and 2**31 are not generated.
"""

import copy
import json
import re
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from master import run

ROOT = Path(__file__).resolve().parent.parent
FMUS = ROOT / "fmus"
# A warning an FMU logged (the master shows them on stderr), e.g. the aircraft's servo limits.
# an FMU's message ("[WARNING] plant t=0.25: ...") or the master's own ("[WARNING] master: ...")
FMU_LOG_LINE = re.compile(r"\[(WARNING|DISCARD)\] ([A-Za-z_][A-Za-z0-9_]* t=|master: )")


def _base():
    data = json.loads((ROOT / "scenarios" / "sec41_case_a.json").read_text())
    for comp in data["components"].values():
        comp["fmu"] = str(FMUS / Path(comp["fmu"]).name)
    data["experiment"] = {"start": 0.0, "stop": 0.01, "step": 0.001}
    return data


BASE = _base()
VARIABLES = {name: read_model_description(spec["fmu"]).modelVariables
             for name, spec in BASE["components"].items()}
START_VALUES = {name: [v.name for v in vs if v.causality in ("parameter", "input")]
                for name, vs in VARIABLES.items()}
REFERENCES = [f"{c}.{v.name}" for c, vs in VARIABLES.items() for v in vs] + [
    "plant.x7", "plnt.x1", "plant.", ".x1", "plant", "", "plant.x1.x2", "controller.u u"]

# Values of every JSON type, and numbers at the edges of the double range.
EDGE_NUMBERS = [float("nan"), float("inf"), float("-inf"), 0, -0.0, -1, 1e308, -1e308, 5e-324,
                1e-300, 10**400, -10**400, 2**31 - 1, 2**31, -2**31 - 1, 2**63, 1e6, -1e6]
weird = st.one_of(
    st.none(), st.booleans(), st.sampled_from(EDGE_NUMBERS),
    st.integers(min_value=-2**40, max_value=2**40),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=6), st.sampled_from(["0.38", "plant.x1", "NaN", "1e3"]),
    st.lists(st.integers(-3, 3), max_size=3),
    st.dictionaries(st.sampled_from(["stop", "step", "fmu", "x"]), st.integers(-2, 2),
                    max_size=2),
)
# Per parameter, values the paper or the FMUs forbid, and borderline ones.
SPECIAL = {
    "alpha": [1.5, 1.0, 0.0, -0.1, 0.999999, 1e-9], "alpha1": [1.5, 1.0, 0.0, -0.2],
    "T": [-1.0, 0.0, 1e-9, 1e-300, 1e300], "T1": [-1.0, 0.0, 1e-9],
    "rho0": [0.05, 0.1, -5.0, 1e300], "rhoT": [6.0, 5.0, 0.0, -0.1, 1e-300],
    "x1_0": [6.0, 5.0, 4.999, -5.0, 1e6, -1e300], "x2_0": [1e6, -1e6, 1e300],
    "x3_0": [1e9, -1e9], "n": [0, 1, 2, 4, 5, 6, -3, 2**31 - 1, 2.0],
    "substeps": [-1, 0, 1, 2, 99, 2**31, 2.5], "b": [0.0, -100.0, 1e-300, 1e300],
    "beta": [0.0, -1.0, 1e300], "eps": [0.0, -1e-6, 1e-300, 1e3], "p": [0.0, -1.0],
    "q": [0.0, -1.0], "mu": [0.0, -1.0], "du_eq": [-1, 0, 1, 3, 4, 6],
    "kick_time": [0.0, 0.005, -1.0], "kick_x1": [0.05, 10.0, 1e300],
    "d_sin_amp": [1e308, -1e308, 1e6], "d_pulse_width": [-1.0, 1e300],
}
number = st.one_of(st.sampled_from(EDGE_NUMBERS),
                   st.floats(min_value=-1e6, max_value=1e6, allow_nan=False),
                   st.integers(min_value=-10, max_value=10))
# Experiments: every combination that validates has at most 60 steps (or is refused for its
# size or its time resolution), so runs that get through stay short.
STARTS = [0.0, -0.01, 0.01, 0.04, 1e300, -1e300, float("nan"), 10**400, "0", None]
STOPS = [0.01, 0.02, 0.05, 0.0, -0.02, 1e300, float("inf"), float("nan"), 10**400, "0.01", True]
STEPS = [0.001, 0.003, 0.0007, 0.01, 1.0, 0.0, -0.001, 1e-11, 1e-13, 5e-324, float("nan"),
         float("inf"), 10**400, "0.001", None]


def _paths(node, prefix=()):
    """Every (container path, key or index) in the scenario."""
    items = node.items() if isinstance(node, dict) else enumerate(node) \
        if isinstance(node, list) else ()
    for key, value in items:
        yield prefix, key
        yield from _paths(value, (*prefix, key))


def _node(data, path):
    for key in path:
        data = data[key]
    return data


def _protected(path, key) -> bool:
    """Values generated only by the dedicated strategies (they bound the run time)."""
    full = (*path, key)
    return full[:1] == ("experiment",) and len(full) == 2 or full[-1:] == ("substeps",)


@st.composite
def scenarios(draw):
    data = copy.deepcopy(BASE)
    # A third of the examples change only parameters (most of them reach the FMUs), the others
    # mix every kind of mutation (most of them are refused by the validation).
    only_parameters = draw(st.integers(0, 2)) == 0
    for _ in range(draw(st.integers(1, 4))):
        kind = "parameter" if only_parameters else draw(st.sampled_from(
            ["delete", "add", "retype", "experiment", "parameter", "parameter", "connection",
             "record", "order", "algorithm", "fmu", "whole"]))
        if not isinstance(data, dict):
            break
        paths = list(_paths(data))
        if kind == "delete" and paths:
            path, key = draw(st.sampled_from(paths))
            del _node(data, path)[key]
        elif kind == "add":
            objects = [()] + [(*p, k) for p, k in paths if isinstance(_node(data, p)[k], dict)]
            path = draw(st.sampled_from(objects))
            name = draw(st.one_of(st.sampled_from(["stepsize", "tolerance", "fmu", "params",
                                                   "start", "n", "alpha"]), st.text(max_size=5)))
            _node(data, path)[name] = draw(weird)
        elif kind == "retype":
            choices = [(p, k) for p, k in paths if not _protected(p, k)]
            if choices:
                path, key = draw(st.sampled_from(choices))
                _node(data, path)[key] = draw(weird)
        elif kind == "experiment":
            exp = data.get("experiment")
            if isinstance(exp, dict):
                key = draw(st.sampled_from(["start", "stop", "step"]))
                exp[key] = draw(st.sampled_from({"start": STARTS, "stop": STOPS,
                                                 "step": STEPS}[key]))
        elif kind == "parameter":
            comps = data.get("components")
            if isinstance(comps, dict) and comps:
                name = draw(st.sampled_from(sorted(comps)))
                spec = comps[name]
                if isinstance(spec, dict):
                    params = spec.setdefault("parameters", {})
                    if isinstance(params, dict):
                        pname = draw(st.sampled_from(START_VALUES.get(name, ["x"]) + ["gain"]))
                        values = SPECIAL.get(pname, [])
                        if pname == "substeps":
                            strategy = st.sampled_from(SPECIAL["substeps"])
                        elif only_parameters:
                            strategy = st.one_of(st.sampled_from(values or [0.0]), number)
                        else:
                            strategy = st.one_of(st.sampled_from(values or [0.0]), number, weird)
                        params[pname] = draw(strategy)
        elif kind == "connection" and isinstance(data.get("connections"), list):
            conns = data["connections"]
            action = draw(st.sampled_from(["end", "append", "delete"]))
            ref = draw(st.sampled_from(REFERENCES))
            if action == "append" or not conns:
                conns.append([ref, draw(st.sampled_from(REFERENCES))])
            elif action == "delete":
                del conns[draw(st.integers(0, len(conns) - 1))]
            elif isinstance(conns[0], list) and len(conns[0]) == 2:
                conns[0][draw(st.integers(0, 1))] = ref
        elif kind == "record":
            action = draw(st.sampled_from(["append", "empty", "drop"]))
            if action == "drop":
                data.pop("record", None)
            elif action == "empty":
                data["record"] = []
            elif isinstance(data.get("record"), list):
                data["record"].append(draw(st.sampled_from(REFERENCES)))
        elif kind == "order":
            names = ["observer", "controller", "plant", "ghost"]
            data["order"] = draw(st.lists(st.sampled_from(names), max_size=5))
        elif kind == "algorithm":
            data["algorithm"] = draw(st.sampled_from(["jacobi", "gauss-seidel", "rk4", 3, None]))
        elif kind == "fmu":
            comps = data.get("components")
            if isinstance(comps, dict) and comps:
                spec = comps[draw(st.sampled_from(sorted(comps)))]
                if isinstance(spec, dict):
                    spec["fmu"] = draw(st.sampled_from(
                        ["missing.fmu", ".", "text.fmu", "empty.fmu"]
                        + [str(p) for p in sorted(FMUS.glob("*.fmu"))]))
        elif kind == "whole":
            data = draw(st.one_of(st.lists(st.integers(), max_size=3), st.integers(), st.none(),
                                  st.text(max_size=3)))
    text = json.dumps(data)
    corruption = draw(st.sampled_from(["none"] * 8 + ["truncate", "garbage"]))
    if corruption == "truncate":
        text = text[:draw(st.integers(0, len(text) - 1))]
    elif corruption == "garbage":
        i = draw(st.integers(0, len(text)))
        text = text[:i] + draw(st.sampled_from(["}", "{", ",", "\"", "\\", "\x00", "NaN"])) \
            + text[i:]
    return text


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz")
    (folder / "text.fmu").write_text("a text file renamed .fmu\n")
    import zipfile
    zipfile.ZipFile(folder / "empty.fmu", "w").close()
    return folder


@settings(max_examples=3000, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                 HealthCheck.data_too_large])
@given(text=scenarios())
def test_malformed_scenarios_fail_cleanly(text, workdir, capsys, built_fmus):
    path = workdir / "fuzz.json"
    out = workdir / "fuzz.csv"
    path.write_text(text)
    out.unlink(missing_ok=True)
    capsys.readouterr()
    code = run.main([str(path), "--output", str(out)])
    captured = capsys.readouterr()
    event(f"exit status {code}")
    if code == 1:  # which kind of run-time failure (the FMU's exception, or the master's check)
        first = captured.err.splitlines()[0] if captured.err else ""
        event("exit 1: " + ("non-finite output" if "diverged" in first else
                            first.split("failed: ")[-1].split(":")[0][:40]))
    assert code in (0, 1, 2), (code, captured.err)
    assert "Traceback" not in captured.err + captured.out, captured.err
    if code:
        lines = captured.err.splitlines()
        assert lines, "a failure must say why"
        assert all(line.startswith("error:") or FMU_LOG_LINE.match(line) for line in lines), \
            captured.err
        assert not out.exists()
    else:
        assert out.exists()
        table = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2)
        assert table.shape[0] >= 2 and np.isfinite(table).all()
        assert (np.diff(table[:, 0]) > 0).all()
