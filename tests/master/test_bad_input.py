"""Bad input to the master: one clear line per problem naming the field path and the value, exit
status 2 for an invalid scenario (1 when an FMU rejects its parameters), no traceback and no result
file (an existing one is left untouched).

The scenarios are Sec. 4.1 case (a) with one thing broken; ``test_the_unbroken_scenario_is_valid``
checks that the base itself is accepted, so each failure below comes from the one mutation.
Fake FMUs (a zip with a hand-written modelDescription.xml) stand for FMUs of the wrong kind."""

import json
import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from master import run, scenario
from runs import GPTC

ROOT = Path(__file__).resolve().parents[2]
CASE_A = json.loads((ROOT / "scenarios" / "sec41_case_a.json").read_text())


def base_scenario():
    data = json.loads(json.dumps(CASE_A))
    for comp in data["components"].values():
        comp["fmu"] = str(ROOT / "fmus" / Path(comp["fmu"]).name)
    data["experiment"]["stop"] = 0.01  # runs that get through are short
    return data


def scenario_file(tmp_path, mutate):
    data = base_scenario()
    mutate(data)
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    return path


FMU_LINE = re.compile(r"^\[(ERROR|FATAL|WARNING|DISCARD)\] [A-Za-z_][A-Za-z0-9_]* t=")


def run_cli(capsys, path, out):
    """Exit status and the master's "error:" lines (the other lines on stderr may only be
    messages the FMUs logged, "[ERROR] controller t=0: ...")."""
    code = run.main([str(path), "--output", str(out)])
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err + captured.out
    lines = captured.err.strip().splitlines()
    assert all(ln.startswith("error: ") or FMU_LINE.match(ln) for ln in lines), lines
    return code, [ln for ln in lines if ln.startswith("error: ")]


def _set(path, value):
    def mutate(data):
        *keys, last = path
        node = data
        for k in keys:
            node = node[k]
        node[last] = value
    return mutate


def _del(path):
    def mutate(data):
        *keys, last = path
        node = data
        for k in keys:
            node = node[k]
        del node[last]
    return mutate


def _param(component, name, value):
    return _set(["components", component, "parameters", name], value)


def _connect(src, dst):
    return lambda d: d["connections"].append([src, dst])


def fake_fmu(folder: Path, name: str, fmi_version="2.0", interface="CoSimulation",
             variables=(("y", "output", "Real"), ("u", "input", "Real")), binary=True) -> str:
    """A zip holding a hand-written modelDescription.xml (and, if binary, a file where the
    shared library for this platform belongs: validation looks for it, nothing loads it)."""
    from fmpy import platform, sharedLibraryExtension

    start = {"input": ' start="0"'}
    discrete = ' variability="discrete"'
    svs = "".join(f'<ScalarVariable name="{n}" valueReference="{i}" causality="{c}"'
                  f'{"" if t == "Real" else discrete}>'
                  f'<{t}{start.get(c, "")}/></ScalarVariable>'
                  for i, (n, c, t) in enumerate(variables))
    outputs = "".join(f'<Unknown index="{i + 1}"/>' for i, (_, c, _) in enumerate(variables)
                      if c == "output")
    if fmi_version == "3.0":
        svs = "".join(f'<{t} name="{n}" valueReference="{i}" causality="{c}"/>'
                      for i, (n, c, t) in enumerate(variables))
        svs += f'<Float64 name="time" valueReference="{len(variables)}" causality="independent"/>'
        outputs = "".join(f'<Output valueReference="{i}"/>' for i, (_, c, _) in
                          enumerate(variables) if c == "output")
    if fmi_version == "1.0":
        xml = (f'<?xml version="1.0"?><fmiModelDescription fmiVersion="1.0" modelName="F" '
               f'modelIdentifier="{name}" guid="{{0}}" numberOfContinuousStates="0" '
               f'numberOfEventIndicators="0"><ModelVariables>{svs}</ModelVariables>'
               f'<Implementation><CoSimulation_StandAlone><Capabilities/>'
               f'</CoSimulation_StandAlone></Implementation></fmiModelDescription>')
    else:
        xml = (f'<?xml version="1.0"?><fmiModelDescription fmiVersion="{fmi_version}" '
               f'modelName="F" {"instantiationToken" if fmi_version == "3.0" else "guid"}="{{0}}">'
               f'<{interface} modelIdentifier="{name}"/>'
               f'<ModelVariables>{svs}</ModelVariables><ModelStructure>'
               f'{outputs if fmi_version == "3.0" else f"<Outputs>{outputs}</Outputs>"}'
               f'</ModelStructure></fmiModelDescription>')
    path = folder / f"{name}.fmu"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("modelDescription.xml", xml)
        if binary:
            zf.writestr(f"binaries/{platform}/{name}{sharedLibraryExtension}", "")
    return str(path)


def _add_fake(tmp, fake_args, connections=()):
    """Add a component 'fake' (fake FMU) to the scenario, in the order, with connections."""
    def mutate(data):
        data["components"]["fake"] = {"fmu": fake_fmu(tmp, "Fake", **fake_args)}
        data["order"].append("fake")
        data["connections"].extend([list(c) for c in connections])
    return mutate


# (label, mutate(data) or mutate(data, tmp_path), words every reported line must contain...)
# Each case: the words of the line that reports it (field path first, then the offending value);
# "lines": the number of problems reported.
SCENARIO_ERRORS = [
    # unknown keys
    ("unknown top-level key", _set(["stepsize"], 0.1), ["stepsize:", "'stepsize'"]),
    ("unknown experiment key", _set(["experiment", "tolerance"], 1e-6),
     ["experiment.tolerance:", "'tolerance'"]),
    ("unknown component key", _set(["components", "plant", "params"], {}),
     ["components.plant.params:", "'params'"]),
    ("missing required key", _del(["experiment", "step"]), ["experiment.step:", "missing"]),
    ("no components key", _del(["components"]), ["components:", "missing"]),
    # wrong types
    ("stop is a string", _set(["experiment", "stop"], "10"), ["experiment.stop:", "'10'"]),
    ("components is a list", _set(["components"], ["plant"]), ["components:", "['plant']"]),
    ("connection is not a pair", lambda d: d["connections"].append(["plant.x1"]),
     ["connections.7:", "['plant.x1']"]),
    ("connection end without a dot", _connect("plant", "observer.F"),
     ["connections.7.0:", "'plant'"]),
    ("record entry is a number", lambda d: d["record"].append(3), ["record.10:", "3"]),
    ("unknown algorithm", _set(["algorithm"], "rk4"), ["algorithm:", "'rk4'"]),
    ("component name not an identifier", _set(["components", "2nd"], {"fmu": "x.fmu"}),
     ["components.2nd:", "'2nd'"]),
    # missing FMU
    ("missing FMU", _set(["components", "plant", "fmu"], "nowhere/ChainPlant.fmu"),
     ["components.plant.fmu:", "nowhere/ChainPlant.fmu"]),
    ("FMU path is a directory", lambda d, tmp: d["components"]["plant"].update(fmu=str(tmp)),
     ["components.plant.fmu:", "directory"]),
    ("FMU path with a NUL byte", _set(["components", "plant", "fmu"], "a\0b.fmu"),
     ["components.plant.fmu:", "'a\\x00b.fmu'"]),
    # FMUs of the wrong kind
    ("text file renamed .fmu",
     lambda d, tmp: (tmp / "text.fmu").write_text("not a zip")
     and d["components"]["plant"].update(fmu=str(tmp / "text.fmu")),
     ["components.plant.fmu:", "text.fmu", "zip"]),
    ("zip without modelDescription.xml",
     lambda d, tmp: zipfile.ZipFile(tmp / "empty.fmu", "w").close()
     or d["components"]["plant"].update(fmu=str(tmp / "empty.fmu")),
     ["components.plant.fmu:", "empty.fmu", "modelDescription.xml"]),
    ("FMI 1.0 FMU", lambda d, tmp: _add_fake(tmp, {"fmi_version": "1.0"})(d),
     ["components.fake.fmu:", "Fake.fmu", "FMI 1.0"]),
    ("FMI 3.0 FMU with its binary where FMI 2.0 has it",
     lambda d, tmp: _add_fake(tmp, {"fmi_version": "3.0",
                                    "variables": [("y", "output", "Float64")]})(d),
     ["components.fake.fmu:", "Fake.fmu", "binaries/x86_64-linux/Fake", "linux64"]),
    ("model-exchange-only FMU", lambda d, tmp: _add_fake(tmp, {"interface": "ModelExchange"})(d),
     ["components.fake.fmu:", "Fake.fmu", "CoSimulation"]),
    ("no binary for this platform", lambda d, tmp: _add_fake(tmp, {"binary": False})(d),
     ["components.fake.fmu:", "Fake.fmu", "binar"]),
    # order
    ("order names an unknown component", _set(["order"], ["observer", "controller", "plant",
                                                            "ghost"]),
     ["order.3:", "'ghost'"]),
    ("order misses a component", _set(["order"], ["observer", "plant"]),
     ["order:", "'controller'"]),
    ("order lists a component twice", _set(["order"], ["observer", "controller", "plant",
                                                        "plant"]),
     ["order.3:", "'plant'"]),
    # unknown components and variables
    ("connection from an unknown component", _connect("plnt.x1", "observer.F"),
     ["connections.7:", "'plnt'"]),
    ("connection from an unknown variable", _connect("plant.x7", "observer.F"),
     ["connections.7:", "'x7'"]),
    ("connection to an unknown variable", _connect("plant.x1", "observer.G"),
     ["connections.7:", "'G'"]),
    ("unknown recorded component", lambda d: d["record"].append("ctrl.u"),
     ["record.10:", "'ctrl'"]),
    ("unknown recorded variable", lambda d: d["record"].append("plant.y"), ["record.10:", "'y'"]),
    ("recorded twice", lambda d: d["record"].append("plant.x1"), ["record.10:", "'plant.x1'"]),
    ("unknown parameter", _param("plant", "gain", 1.0),
     ["components.plant.parameters.gain:", "'gain'"]),
    ("start value for an output", _param("plant", "x1", 1.0),
     ["components.plant.parameters.x1:", "'x1'", "output"]),
    # causality and type of connections
    ("input to input", _connect("plant.u", "observer.F"),
     ["connections.7:", "'plant.u'", "output"]),
    ("output to output", _connect("plant.x1", "controller.u"),
     ["connections.7:", "'controller.u'", "input"]),
    ("parameter as a source", _connect("controller.alpha", "observer.F"),
     ["connections.7:", "'controller.alpha'", "parameter"]),
    ("two writers", _connect("plant.x2", "observer.x_n"),
     ["connections.7:", "'observer.x_n'", "already"]),
    ("Integer output to a Real input",
     lambda d, tmp: _add_fake(tmp, {"variables": [("k", "output", "Integer")]},
                              [("fake.k", "observer.F")])(d),
     ["connections.7:", "'fake.k'", "Integer", "Real"]),
    ("Real output to an Integer input",
     lambda d, tmp: _add_fake(tmp, {"variables": [("j", "input", "Integer")]},
                              [("plant.x1", "fake.j")])(d),
     ["connections.7:", "'fake.j'", "Integer", "Real"]),
    ("Integer to Integer",
     lambda d, tmp: _add_fake(tmp, {"variables": [("k", "output", "Integer"),
                                                  ("j", "input", "Integer")]},
                              [("fake.k", "fake.j")])(d),
     ["connections.7:", "'fake.k'", "Real", "Integer"]),
    # experiment
    ("negative step", _set(["experiment", "step"], -0.1), ["experiment.step:", "-0.1"]),
    ("zero step", _set(["experiment", "step"], 0), ["experiment.step:", "0"]),
    ("stop before start", _set(["experiment", "stop"], -1.0), ["experiment.stop:", "-1.0"]),
    ("stop equal to start", _set(["experiment", "stop"], 0.0), ["experiment.stop:", "0.0"]),
    ("step not dividing the horizon", _set(["experiment", "step"], 0.003),
     ["experiment.step:", "0.003"]),
    ("NaN stop", _set(["experiment", "stop"], float("nan")), ["experiment.stop:", "nan"]),
    ("infinite start", _set(["experiment", "start"], float("-inf")),
     ["experiment.start:", "-inf"]),
    ("stop beyond double range", _set(["experiment", "stop"], 10**400),
     ["experiment.stop:", "1000000000"]),
    ("step below the time resolution", _set(["experiment", "step"], 1e-300),
     ["experiment.step:", "1e-300"]),
    ("result array too large", _set(["experiment", "step"], 1e-11),
     ["experiment:", "1e-11", "GiB"]),
    # parameter values of the wrong type
    ("Real for an Integer", _param("plant", "n", 3.5), ["components.plant.parameters.n:", "3.5"]),
    ("string for a Real", _param("controller", "alpha", "0.38"),
     ["components.controller.parameters.alpha:", "'0.38'"]),
    ("boolean for a Real", _param("controller", "alpha", True),
     ["components.controller.parameters.alpha:", "True"]),
    ("null for a Real", _param("controller", "alpha", None),
     ["components.controller.parameters.alpha:", "None"]),
    ("list for a Real", _param("controller", "alpha", [0.38]),
     ["components.controller.parameters.alpha:", "[0.38]"]),
    ("NaN for a Real", _param("plant", "x1_0", float("nan")),
     ["components.plant.parameters.x1_0:", "nan"]),
    ("Real beyond double range", _param("plant", "x1_0", -10**400),
     ["components.plant.parameters.x1_0:", "-1000000000"]),
    ("Integer beyond 32 bits", _param("plant", "substeps", 2**31),
     ["components.plant.parameters.substeps:", str(2**31)]),
]


def _apply(mutate, tmp_path):
    return (lambda d: mutate(d, tmp_path)) if mutate.__code__.co_argcount == 2 else mutate


def test_the_unbroken_scenario_is_valid(tmp_path, built_fmus):
    sc = scenario.load(scenario_file(tmp_path, lambda d: None))
    assert sc.n_steps == 10 and list(sc.components) == ["observer", "controller", "plant"]


@pytest.mark.parametrize("label,mutate,words", SCENARIO_ERRORS, ids=[s[0] for s in SCENARIO_ERRORS])
def test_invalid_scenario(tmp_path, capsys, built_fmus, label, mutate, words):
    """Exit 2, exactly one line (one problem), naming the field path and the value."""
    out = tmp_path / "out.csv"
    code, err = run_cli(capsys, scenario_file(tmp_path, _apply(mutate, tmp_path)), out)
    assert code == 2, err
    assert len(err) == 1, err
    assert err[0].startswith(f"error: {tmp_path / 's.json'}: {words[0]}"), err[0]
    for w in words[1:]:
        assert w in err[0], (w, err[0])
    assert not out.exists()


def test_every_problem_is_reported(tmp_path, capsys, built_fmus):
    """Several independent problems: one line each, in one run."""
    def mutate(d):
        _param("plant", "gain", 1.0)(d)
        _connect("plant.x7", "observer.F")(d)
        d["record"].append("plant.y")
        _set(["experiment", "step"], 0.003)(d)
    out = tmp_path / "out.csv"
    code, err = run_cli(capsys, scenario_file(tmp_path, mutate), out)
    assert code == 2
    where = [line.split(": ")[2] for line in err]
    assert sorted(where) == sorted(["components.plant.parameters.gain", "connections.7",
                                    "record.10", "experiment.step"]), err
    assert not out.exists()


@pytest.mark.parametrize("text,words", [
    ('{"components": {', ["not valid JSON", "line 1"]),
    ("[1, 2, 3]", ["scenario:", "object", "[1, 2, 3]"]),
    ("42", ["scenario:", "object", "42"]),
    ('"scenario"', ["scenario:", "object", "'scenario'"]),
    ("null", ["scenario:", "object", "None"]),
    ("[" * 100_000 + "]" * 100_000, ["scenario:", "nested"]),
    (b'{"description": "\xff"}', ["scenario:", "UTF-8", "0xff"]),
    ('{"experiment": {"stop": 1, "step": 0.5, "stop": 2}}', ["experiment.stop:", "duplicate"]),
], ids=["truncated", "array", "number", "string", "null", "deep", "not UTF-8", "duplicate key"])
def test_malformed_file(tmp_path, capsys, text, words):
    path = tmp_path / "s.json"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    out = tmp_path / "o.csv"
    code, err = run_cli(capsys, path, out)
    assert code == 2 and len(err) == 1, err
    for w in words:
        assert w in err[0], (w, err[0])
    assert not out.exists()


def test_step_must_divide_the_horizon_exactly(tmp_path, built_fmus):
    """The master never shortens or stretches the last step: a step that divides the horizon
    only up to rounding (0.1 s in 0.3 s) is accepted with that whole number of steps, one that
    leaves a remainder is refused."""
    def with_step(stop, step):
        return _set(["experiment"], {"start": 0.0, "stop": stop, "step": step})
    assert scenario.load(scenario_file(tmp_path, with_step(0.3, 0.1))).n_steps == 3
    assert scenario.load(scenario_file(tmp_path, with_step(0.01, 0.001))).n_steps == 10
    with pytest.raises(scenario.ScenarioError) as exc:
        scenario.load(scenario_file(tmp_path, with_step(0.01, 0.0015)))
    assert exc.value.problems[0].startswith("experiment.step:")


def test_the_same_fmu_for_two_components_is_allowed(tmp_path, built_fmus):
    def mutate(d):
        d["components"]["plant2"] = dict(d["components"]["plant"])
        d["order"].append("plant2")
    sc = scenario.load(scenario_file(tmp_path, mutate))
    assert sc.components["plant2"].fmu == sc.components["plant"].fmu


@pytest.mark.parametrize("component,param,value,words", [
    ("controller", "alpha", 1.5, ["controller", "alpha", "1.5"]),
    ("controller", "T", -1.0, ["controller", "T", "-1"]),
    ("controller", "rhoT", 6.0, ["controller", "rho0", "rhoT"]),
    ("observer", "beta", 0.0, ["observer", "beta"]),
    ("plant", "n", 7, ["plant", "n", "7"]),
])
def test_parameter_out_of_range_stops_the_run(tmp_path, capsys, built_fmus, component, param,
                                              value, words):
    out = tmp_path / "out.csv"
    out.write_text("previous result\n")
    path = scenario_file(tmp_path, _param(component, param, value))
    code, err = run_cli(capsys, path, out)
    assert code == 1
    assert len(err) == 1, err
    assert err[0].startswith("error:")
    for w in words:
        assert w in err[0], (w, err[0])
    assert out.read_text() == "previous result\n"


def test_initial_state_outside_the_envelope_stops_the_run(tmp_path, capsys, built_fmus):
    out = tmp_path / "out.csv"
    code, err = run_cli(capsys, scenario_file(tmp_path, _param("plant", "x1_0", 6.0)), out)
    assert code == 1
    assert err and all(line.startswith("error:") for line in err), err
    assert "controller" in err[0] and "envelope" in err[0] and "t = 0" in err[0]
    assert not out.exists()


def test_fmu_binary_that_does_not_load(tmp_path, capsys, built_fmus):
    """A valid modelDescription with a broken shared library passes validation (nothing is loaded
    then); the run must fail with exit 1 and a message naming the component."""
    out = tmp_path / "out.csv"
    mutate = _add_fake(tmp_path, {"variables": [("y", "output", "Real")]})
    code, err = run_cli(capsys, scenario_file(tmp_path, mutate), out)
    assert code == 1 and err and all(line.startswith("error:") for line in err), err
    assert "'fake'" in err[0]
    assert not out.exists()


def test_cli_exit_status_without_traceback(tmp_path, built_fmus):
    path = scenario_file(tmp_path, _set(["components", "plant", "fmu"], "missing.fmu"))
    proc = subprocess.run([sys.executable, str(ROOT / "master" / "run.py"), str(path),
                           "--output", str(tmp_path / "o.csv")], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "missing.fmu" in proc.stderr
    assert not (tmp_path / "o.csv").exists()


# -- validation that could hang or eat memory ------------------------------------------------------
# Hang guards, not speed measurements: a quadratic check of 100 000 entries or a read that waits
# for a FIFO writer would run for hours; these finish in seconds.  Run in a subprocess with a
# generous timeout, so that a regression fails instead of blocking the suite.
HANG_GUARD = 300


def cli(tmp_path, *args):
    proc = subprocess.run([sys.executable, str(ROOT / "master" / "run.py"), *map(str, args),
                           "--output", str(tmp_path / "o.csv")], capture_output=True, text=True,
                          timeout=HANG_GUARD)
    assert "Traceback" not in proc.stderr, proc.stderr
    return proc.returncode, proc.stderr.strip().splitlines()


@pytest.mark.parametrize("kind,words", [("fifo", "is a FIFO, not a regular file"),
                                        ("device", "/dev/zero is a device, not a regular file"),
                                        ("directory", "is a directory, not a file"),
                                        ("too large", "is larger than 16 MiB")])
def test_a_scenario_that_is_not_a_small_regular_file_is_refused_unread(tmp_path, kind, words):
    path = tmp_path / "s.json"
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "device":
        path = Path("/dev/zero")
    elif kind == "directory":
        path.mkdir()
    else:
        path.write_text('{"description": "' + "x" * (17 * 2**20) + '"}')
    code, err = cli(tmp_path, path)
    assert code == 2 and len(err) == 1, err
    assert words in err[0], err[0]
    assert not (tmp_path / "o.csv").exists()


def test_a_record_of_100000_repeated_entries_is_refused_in_linear_time(tmp_path):
    data = base_scenario()
    data["record"] = ["plant.x1"] * 100_000
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    code, err = cli(tmp_path, path)
    assert code == 2
    assert err[0].endswith("record.1: 'plant.x1' is listed twice (first at record.0)")
    assert len(err) == scenario.MAX_PROBLEMS + 1  # the rest is counted, not printed
    assert err[-1].endswith(f"... and {99_999 - scenario.MAX_PROBLEMS} more problems")


def test_a_large_array_under_an_unknown_key_is_one_line(tmp_path):
    data = base_scenario()
    data["junk"] = list(range(1_500_000))  # about 12 MB of JSON
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    code, err = cli(tmp_path, path)
    assert code == 2 and len(err) == 1, err
    assert "junk: unknown key 'junk'" in err[0] and len(err[0]) < 400


@pytest.mark.parametrize("where", ["experiment.stop", "components.plant.parameters.x1_0"])
def test_an_integer_literal_of_5000_digits_is_one_line(tmp_path, where):
    text = json.dumps(base_scenario())
    text = text.replace('"stop": 0.01', '"stop": ' + "7" * 5000) if where.startswith("exp") \
        else text.replace('"x1_0": 2.0', '"x1_0": ' + "7" * 5000)
    path = tmp_path / "s.json"
    path.write_text(text)
    code, err = cli(tmp_path, path)
    assert code == 2 and len(err) == 1, err
    assert "scenario: not valid JSON: an integer literal of more than 4300 digits" in err[0]


def test_a_huge_description_does_not_stall_the_plot(tmp_path, built_fmus):
    data = base_scenario()
    data["description"] = "d" * 2_000_000
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    code, err = cli(tmp_path, path, "--plot", tmp_path / "p.png")
    assert code == 0, err
    assert (tmp_path / "p.png").stat().st_size > 1000


@pytest.mark.parametrize("script,args,words", [
    ("compare", ["MISSING"], "scenario: cannot read"),
    ("compare", ["MALFORMED"], "scenario: not valid JSON"),
    ("compare", ["ARRAY"], "scenario: expected an object"),
    ("ssp", ["export", "MISSING", "OUT"], "scenario: cannot read"),
    ("ssp", ["export", "MALFORMED", "OUT"], "scenario: not valid JSON"),
    ("ssp", ["export", "ARRAY", "OUT"], "scenario: expected an object"),
])
def test_compare_and_export_on_a_bad_scenario_are_one_line(tmp_path, script, args, words):
    (tmp_path / "bad.json").write_text('{"components": ')
    (tmp_path / "array.json").write_text("[1, 2]")
    names = {"MISSING": tmp_path / "none.json", "MALFORMED": tmp_path / "bad.json",
             "ARRAY": tmp_path / "array.json", "OUT": tmp_path / "x.ssp"}
    proc = subprocess.run([*GPTC, script,
                           *[str(names.get(a, a)) for a in args]],
                          capture_output=True, text=True, timeout=HANG_GUARD)
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(err) == 1, proc.stderr
    assert err[0].startswith("error: ") and words in err[0]
    assert not (tmp_path / "x.ssp").exists()
