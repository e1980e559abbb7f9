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

Derandomized (the same examples in every run).  The budgets are tests/fuzz_budget.py's: a
developer's for the README's test command (150 scenarios, 150 SSP packages, 200 sweep files, 250
command lines) and the CI's (3000, 600, 800, 500; ``GPTC_FUZZ=ci``, set by .ci/run).  One parameter is kept in a fast range: the plant's
``substeps`` costs linear time (up to 10000 are valid, 1000 times the default's work per step), so
values between 100 and 2**31 are not generated.

The same property is checked for three more inputs:

- SSP packages (our export of the same scenario with two parameter sets moved to .ssv files,
  one bound at the system with a prefix; the SystemStructure.ssd and the .ssv files mutated:
  elements deleted, a component twice or inside a nested system, attributes replaced by wrong,
  unsafe or extreme values, sources (of FMUs and parameter sets) pointing outside the package
  or at other schemes, badly percent-encoded, the XML truncated or corrupted; the zip itself
  changed: members added with unsafe names, the SSD or an .ssv removed, the package truncated)
  through ``master.run.main`` (and at least one runs, one is refused);
- sweep files (the test sweep mutated as the scenarios are) through ``gptc_studies.sweep.main``, with
  the cluster replaced by a stub once the sweep validated (property: exit 0 or 2, one
  "error: SWEEP: ..." line per problem, nothing written on 2);
- command-line paths (--output, --log, --plot among empty, ".", folders, /proc, /dev/null, a
  file used as a folder, over-long names, names with a NUL, the scenario, an FMU, one path for
  two options): exit 0, 1 or 2, no traceback, the scenario and its FMUs byte for byte as they
  were, nothing written on exit 2, the result where asked on exit 0.
"""

import copy
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from hypothesis import HealthCheck, event, given, settings

from fuzz_budget import budget
from hypothesis import strategies as st

from master import run

ROOT = Path(__file__).resolve().parents[2]
FMUS = ROOT / "fmus"
# A message an FMU logged with status Warning or worse (the master shows them on stderr), e.g.
# the aircraft's servo limits or a block's own error: "[WARNING] plant t=0.25: ...",
# "[ERROR] controller t=0: ...", or the master's own warning ("[WARNING] master: ...")
SCENARIO_EXAMPLES = budget("scenarios")
FMU_LOG_LINE = re.compile(r"\[(WARNING|DISCARD|ERROR|FATAL)\] ([A-Za-z_][A-Za-z0-9_]* t=|"
                          r"master: )")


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


def _corrupted(draw, text, garbage, intact):
    """``text`` (str or bytes) as drawn: intact (weight ``intact``), truncated (weight 1) or
    with one of the ``garbage`` pieces inserted somewhere (weight 1)."""
    corruption = draw(st.sampled_from(["none"] * intact + ["truncate", "garbage"]))
    if corruption == "truncate":
        return text[:draw(st.integers(0, len(text) - 1))]
    if corruption == "garbage":
        i = draw(st.integers(0, len(text)))
        return text[:i] + draw(st.sampled_from(garbage)) + text[i:]
    return text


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
    return _corrupted(draw, json.dumps(data), ["}", "{", ",", "\"", "\\", "\x00", "NaN"], 8)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz")
    (folder / "text.fmu").write_text("a text file renamed .fmu\n")
    import zipfile
    zipfile.ZipFile(folder / "empty.fmu", "w").close()
    return folder


@settings(max_examples=SCENARIO_EXAMPLES, deadline=None, derandomize=True, database=None,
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



# -- SSP packages ------------------------------------------------------------------------------

import collections  # noqa: E402
import hashlib  # noqa: E402
import zipfile  # noqa: E402
import xml.etree.ElementTree as ET  # noqa: E402

from master import ssp as ssp_mod  # noqa: E402

SSD_VALUES = ["", "0", "-1", "nan", "inf", "1e400", "abc", "resources/ChainPlant.fmu",
              "/etc/passwd", "../ChainPlant.fmu", "file:///tmp/x.fmu", "resources/../../x.fmu",
              "resources/missing.fmu", "plant", "plant.x1", "x" * 300, "\u00e9", "1" * 5000,
              "gauss-seidel", "jacobi", "rk4", "0.001", "0.0007", "true",
              # sources as URIs and parameter-set attributes
              "resources/plant.ssv", "resources/ctl.ssv", "resources/Chain%50lant.fmu",
              "resources/plant.ssv#x", "https://example.org/p.ssv", "resources/%2e%2e/x.ssv",
              "resources/%ff.ssv", "resources/%00.fmu", "controller.", "plant.", "component",
              "application/x-ssp-package", "ModelExchange"]
MEMBER_NAMES = ["../evil.txt", "/abs.txt", "resources/" + "n" * 300, "a\\b.txt",
                "resources/x", "resources/x/y", "SystemStructure.ssd", "resources/ok.txt",
                "resources/plant.ssv"]
#: The base package's external parameter sets: the plant's bound at the plant, the
#: controller's at the system with the prefix "controller." (master.ssp reads both).
SSV_MEMBERS = ("resources/plant.ssv", "resources/ctl.ssv")


@pytest.fixture(scope="module")
def ssp_base(tmp_path_factory, built_fmus):
    folder = tmp_path_factory.mktemp("ssp_base")
    data = _base()
    path = folder / "base.json"
    path.write_text(json.dumps(data))
    package = ssp_mod.export(path, folder / "base.ssp")
    with zipfile.ZipFile(package) as z:
        members = {n: z.read(n) for n in z.namelist()}
    root = ET.fromstring(members["SystemStructure.ssd"])
    system = root.find("ssd:System", ssp_mod.NS)
    for comp, member, prefix in (("plant", SSV_MEMBERS[0], None),
                                 ("controller", SSV_MEMBERS[1], "controller.")):
        el = system.find(f"ssd:Elements/ssd:Component[@name='{comp}']", ssp_mod.NS)
        bindings = el.find("ssd:ParameterBindings", ssp_mod.NS)
        binding = bindings.find("ssd:ParameterBinding", ssp_mod.NS)
        values = binding.find("ssd:ParameterValues", ssp_mod.NS)
        binding.remove(values)
        binding.set("source", member)
        members[member] = ET.tostring(values[0])
        if prefix:
            binding.set("prefix", prefix)
            el.remove(bindings)
            system.insert(1, bindings)
    members["SystemStructure.ssd"] = ET.tostring(root)
    return members


@st.composite
def ssp_packages(draw, members):
    members = dict(members)
    docs = {name: ET.fromstring(members[name]) for name in ("SystemStructure.ssd",
                                                            *SSV_MEMBERS)}
    elements = [el for doc in docs.values() for el in doc.iter()]
    components = [el for el in elements if el.tag == ssp_mod._q("ssd:Component")]
    system = docs["SystemStructure.ssd"].find("ssd:System/ssd:Elements", ssp_mod.NS)
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["attribute", "attribute", "delete", "text", "member",
                                     "drop ssd", "twin", "nest"]))
        el = draw(st.sampled_from(elements))
        if kind == "attribute" and el.attrib:
            key = draw(st.sampled_from(sorted(el.attrib)))
            el.set(key, draw(st.sampled_from(SSD_VALUES)))
        elif kind == "delete":
            parents = [p for p in elements if el in list(p)]
            if parents:
                parents[0].remove(el)
        elif kind == "text":
            el.text = draw(st.sampled_from(SSD_VALUES))
        elif kind == "member":
            members[draw(st.sampled_from(MEMBER_NAMES))] = b"content"
        elif kind == "drop ssd":
            members.pop(draw(st.sampled_from(sorted(docs))), None)
        elif kind in ("twin", "nest") and system is not None:  # a second of one name; a subsystem
            twin = copy.deepcopy(draw(st.sampled_from(components)))
            if kind == "nest":
                sub = ET.Element(ssp_mod._q("ssd:System"), {"name": "sub"})
                ET.SubElement(sub, ssp_mod._q("ssd:Elements")).append(twin)
                twin = sub
            system.append(twin)
    for name, doc in docs.items():
        if name in members:
            members[name] = _corrupted(draw, ET.tostring(doc), [b"<", b"&", b"\x00", b"]]>"],
                                       6 if name == "SystemStructure.ssd" else 30)
    truncate_zip = draw(st.sampled_from([False] * 9 + [True]))
    return members, truncate_zip


def _write_package(path, members, truncate):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # duplicate member names are part of the game
        with zipfile.ZipFile(path, "w") as z:
            for name, data in members.items():
                z.writestr(name, data)
    if truncate:
        data = path.read_bytes()
        path.write_bytes(data[:len(data) // 2])


def _check_cli_result(code, captured, out):
    assert code in (0, 1, 2), (code, captured.err)
    assert "Traceback" not in captured.err + captured.out, captured.err
    lines = captured.err.splitlines()
    if code:
        assert lines, "a failure must say why"
        assert all(ln.startswith("error:") or FMU_LOG_LINE.match(ln) for ln in lines), \
            captured.err
        assert not out.exists()
    else:
        table = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2)
        assert table.shape[0] >= 2 and np.isfinite(table).all()



def test_malformed_ssp_packages_fail_cleanly(ssp_base, workdir, capsys, built_fmus):
    @settings(max_examples=budget("ssp"), deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                     HealthCheck.data_too_large])
    @given(case=ssp_packages(ssp_base))
    def check(case):
        members, truncate = case
        path = workdir / "fuzz.ssp"
        out = workdir / "fuzz_ssp.csv"
        _write_package(path, members, truncate)
        out.unlink(missing_ok=True)
        capsys.readouterr()
        code = run.main([str(path), "--output", str(out)])
        captured = capsys.readouterr()
        event(f"ssp: exit status {code}")
        codes[code] += 1
        _check_cli_result(code, captured, out)
    codes = collections.Counter()
    check()
    # the mutations reach both ends: packages that run, packages that are refused
    assert codes[0] > 0 and codes[2] > 0, codes


# -- sweep files ------------------------------------------------------------------------------

from gptc_studies import sweep as sweep_mod  # noqa: E402
from gptc_studies.sweep import cli as sweep_cli  # noqa: E402

SWEEP_BASE = {"description": "fuzz", "scenario": str(ROOT / "scenarios" / "sec41_case_a.json"),
              "experiment": {"stop": 0.01},
              "parameters": {"plant.x1_0": {"grid": [1.0, 2.0]},
                             "plant.d_sin_amp": {"uniform": [0.5, 1.5]},
                             "controller.p": {"choice": [0.5, 1.0]}},
              "samples": 2, "seed": 3, "settling": "t_below_1e6"}
SWEEP_KEYS = ["scenario", "experiment", "parameters", "samples", "seed", "settling",
              "description", "sample", "grid"]
SPECS = [{"grid": []}, {"grid": [1]}, {"grid": ["a"]}, {"uniform": [1, 0]},
         {"uniform": [-1e308, 1e308]}, {"normal": [0, 0]}, {"normal": [0, 1e308]},
         {"choice": []}, {"grid": [1], "uniform": [0, 1]}, {"poisson": 3}, 1.0, "x", None,
         {"uniform": [0, 1]}, {"normal": [0, 1]}, {"grid": [2**31]}, {"choice": [True, 1]}]
PARAM_NAMES = ["plant.x1_0", "plant.n", "plant.x9", "ctrl.T", "plant", ".x", "plant.x1",
               "controller.T", "observer.T1", "plant.substeps"]


@st.composite
def sweep_files(draw):
    data = copy.deepcopy(SWEEP_BASE)
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["key", "param", "delete", "whole", "experiment"]))
        if kind == "key":
            data[draw(st.sampled_from(SWEEP_KEYS))] = draw(weird)
        elif kind == "param" and isinstance(data.get("parameters"), dict):
            data["parameters"][draw(st.sampled_from(PARAM_NAMES))] = draw(
                st.sampled_from(SPECS))
        elif kind == "delete" and data:
            data.pop(draw(st.sampled_from(sorted(data))), None)
        elif kind == "experiment":
            data["experiment"] = {draw(st.sampled_from(["start", "stop", "step", "x"])):
                                  draw(st.sampled_from(STOPS + STEPS))}
        elif kind == "whole":
            data = draw(st.one_of(st.lists(st.integers(), max_size=2), st.none(),
                                  st.text(max_size=3)))
            break
    text = json.dumps(data)
    if draw(st.sampled_from([False] * 9 + [True])):
        text = text[:draw(st.integers(0, len(text)))]
    return text


def test_malformed_sweep_files_fail_cleanly(workdir, capsys, built_fmus, monkeypatch):
    ran = []

    def stub(sw, out, **kwargs):  # instead of a cluster: the cases of a valid sweep
        ran.append(len(sw.cases()))
        (out / "summary.md").write_text("stub\n")
        return []
    monkeypatch.setattr(sweep_cli, "run_sweep", stub)  # the name main() calls

    @settings(max_examples=budget("sweeps"), deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
    @given(text=sweep_files())
    def check(text):
        path = workdir / "fuzz_sweep.json"
        out = workdir / "fuzz_sweep_out"
        path.write_text(text)
        shutil.rmtree(out, ignore_errors=True)
        capsys.readouterr()
        code = sweep_mod.main([str(path), "--output-dir", str(out), "--no-progress"])
        captured = capsys.readouterr()
        event(f"sweep: exit status {code}")
        assert code in (0, 2), captured.err
        assert "Traceback" not in captured.err + captured.out
        if code == 2:
            lines = captured.err.strip().splitlines()
            assert lines and all(ln.startswith(f"error: {path}: ") for ln in lines), lines
            assert not out.exists()
    check()
    assert ran  # some sweeps were valid


# -- command-line paths -------------------------------------------------------------------------

PATH_CHOICES = ["", ".", "DIR", "DIR/", "new/deep/out.csv", "/proc/x.csv", "/dev/null",
                "FILE/x.csv", "x" * 252 + ".csv", "y" * 240 + ".csv", "SCENARIO", "FMU", "a\x00b",
                "out.csv", "out.partial.csv", "p.png", "p.txt", "log.txt", "DIR/o.csv",
                "rel.csv"]


@st.composite
def command_lines(draw):
    args = []
    for option in ("--output", "--log", "--plot"):
        if draw(st.booleans()):
            args += [option, draw(st.sampled_from(PATH_CHOICES))]
    return args


def test_command_line_paths_fail_cleanly(tmp_path, capsys, built_fmus, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    (work / "DIR").mkdir()
    (work / "FILE").write_text("a file\n")
    fmu = work / "PTObserver.fmu"
    shutil.copy(FMUS / "PTObserver.fmu", fmu)
    data = _base()
    data["components"]["observer"]["fmu"] = str(fmu)
    scen = work / "scenario.json"
    scen.write_text(json.dumps(data))
    monkeypatch.chdir(work)
    inputs = {p: hashlib.sha256(p.read_bytes()).hexdigest() for p in (scen, fmu)}
    keep = {"DIR", "FILE", "PTObserver.fmu", "scenario.json"}

    @settings(max_examples=budget("paths"), deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
    @given(args=command_lines())
    def check(args):
        for p in work.iterdir():  # back to the start
            if p.name not in keep:
                shutil.rmtree(p) if p.is_dir() else p.unlink()
        for p in (work / "DIR").iterdir():
            shutil.rmtree(p) if p.is_dir() else p.unlink()
        args = [{"SCENARIO": str(scen), "FMU": str(fmu)}.get(a, a) for a in args]
        before = sorted(str(p) for p in work.rglob("*"))
        capsys.readouterr()
        code = run.main([str(scen), *args])
        captured = capsys.readouterr()
        event(f"paths: exit status {code}")
        assert code in (0, 1, 2), captured.err
        assert "Traceback" not in captured.err + captured.out, captured.err
        assert {p: hashlib.sha256(p.read_bytes()).hexdigest() for p in inputs} == inputs
        if code == 2:
            assert all(ln.startswith("error:") for ln in captured.err.splitlines()), captured.err
            assert sorted(str(p) for p in work.rglob("*")) == before  # nothing written
        if code == 0:
            out = args[args.index("--output") + 1] if "--output" in args else "out/scenario.csv"
            table = np.loadtxt(work / out, delimiter=",", skiprows=1, ndmin=2)
            assert table.shape[0] >= 2 and np.isfinite(table).all()
    check()
