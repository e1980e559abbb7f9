"""Bad input to the master: one clear line naming the field and the value, a non-zero exit,
no traceback and no result file (an existing one is left untouched)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from master import run

ROOT = Path(__file__).resolve().parent.parent
CASE_A = json.loads((ROOT / "scenarios" / "sec41_case_a.json").read_text())


def scenario_file(tmp_path, mutate):
    data = json.loads(json.dumps(CASE_A))
    for comp in data["components"].values():
        comp["fmu"] = str(ROOT / "fmus" / Path(comp["fmu"]).name)
    mutate(data)
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    return path


def run_cli(capsys, path, out):
    code = run.main([str(path), "--output", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    return code, err


def _set(path, value):
    def mutate(data):
        *keys, last = path
        node = data
        for k in keys:
            node = node[k]
        node[last] = value
    return mutate


SCENARIO_ERRORS = [
    ("unknown component", lambda d: d["connections"].append(["plnt.x1", "observer.F"]),
     ["connections.7", "'plnt'"]),
    ("unknown variable", lambda d: d["connections"].append(["plant.x7", "observer.F"]),
     ["connections.7", "'x7'"]),
    ("unknown parameter", _set(["components", "plant", "parameters", "gain"], 1.0),
     ["components.plant.parameters.gain", "'gain'"]),
    ("missing FMU", _set(["components", "plant", "fmu"], "nowhere/ChainPlant.fmu"),
     ["components.plant.fmu", "nowhere/ChainPlant.fmu"]),
    ("wrong type", _set(["components", "plant", "parameters", "n"], 3.5),
     ["components.plant.parameters.n", "3.5"]),
    ("string for a number", _set(["components", "controller", "parameters", "alpha"], "0.38"),
     ["components.controller.parameters.alpha", "'0.38'"]),
    ("input to input", lambda d: d["connections"].append(["plant.u", "observer.F"]),
     ["connections.7", "'plant.u'", "output"]),
    ("two writers", lambda d: d["connections"].append(["plant.x2", "observer.x_n"]),
     ["connections.7", "'observer.x_n'", "already"]),
    ("unknown key", _set(["stepsize"], 0.1), ["'stepsize'"]),
    ("negative step", _set(["experiment", "step"], -0.1), ["experiment.step", "-0.1"]),
    ("stop before start", _set(["experiment", "stop"], -1.0), ["experiment.stop", "-1.0"]),
    ("step not dividing", _set(["experiment", "step"], 0.003), ["experiment.step", "0.003"]),
    ("unknown recorded variable", lambda d: d["record"].append("plant.y"), ["record.10", "'y'"]),
]


@pytest.mark.parametrize("label,mutate,words", SCENARIO_ERRORS, ids=[s[0] for s in SCENARIO_ERRORS])
def test_invalid_scenario(tmp_path, capsys, built_fmus, label, mutate, words):
    out = tmp_path / "out.csv"
    code, err = run_cli(capsys, scenario_file(tmp_path, mutate), out)
    assert code == 2
    assert len(err) == 1, err
    for w in words:
        assert w in err[0], (w, err[0])
    assert not out.exists()


def test_malformed_json(tmp_path, capsys):
    path = tmp_path / "s.json"
    path.write_text('{"components": {')
    code, err = run_cli(capsys, path, tmp_path / "o.csv")
    assert code == 2 and len(err) == 1 and "not valid JSON" in err[0] and "line 1" in err[0]


@pytest.mark.parametrize("component,param,value,words", [
    ("controller", "alpha", 1.5, ["controller", "alpha", "1.5"]),
    ("controller", "rhoT", 6.0, ["controller", "rho0", "rhoT"]),
    ("observer", "beta", 0.0, ["observer", "beta"]),
    ("plant", "x1_0", 6.0, ["controller", "envelope", "t = 0"]),
])
def test_parameter_out_of_range_stops_the_run(tmp_path, capsys, built_fmus, component, param,
                                              value, words):
    out = tmp_path / "out.csv"
    out.write_text("previous result\n")
    path = scenario_file(tmp_path, _set(["components", component, "parameters", param], value))
    code, err = run_cli(capsys, path, out)
    assert code == 1
    assert len(err) == 1, err
    for w in words:
        assert w in err[0], (w, err[0])
    assert out.read_text() == "previous result\n"


def test_cli_exit_status_without_traceback(tmp_path, built_fmus):
    path = scenario_file(tmp_path, _set(["components", "plant", "fmu"], "missing.fmu"))
    proc = subprocess.run([sys.executable, str(ROOT / "master" / "run.py"), str(path),
                           "--output", str(tmp_path / "o.csv")], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "missing.fmu" in proc.stderr
    assert not (tmp_path / "o.csv").exists()
