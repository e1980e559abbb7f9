"""Faults during a run: the run stops with a message naming the component, the variable or call
and the simulation time; the rows computed before the fault are kept in <output>.partial.csv
(every value finite, equal to the same rows of an unfailed run); the result file is never
written or overwritten by a failed run; FMU log messages and the FMI call trace reach the
master's log with the component name and the time."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from master import cosim, results, run, scenario

ROOT = Path(__file__).resolve().parents[2]
KICK = json.loads((ROOT / "scenarios" / "global_pulse_chain_kick.json").read_text())


def write_scenario(tmp_path, data, name="s.json"):
    data = json.loads(json.dumps(data))
    for comp in data["components"].values():
        comp["fmu"] = str(ROOT / "fmus" / Path(comp["fmu"]).name)
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return path


def big_kick(stop=None):
    """The late state kick of the global scenario made ten times the envelope rho(t0) = rhoT:
    the controller's tan transform is singular at the first step after the kick."""
    data = json.loads(json.dumps(KICK))
    data["components"]["plant"]["parameters"]["kick_x1"] = 1.0
    data["experiment"]["stop"] = stop or 6.0
    return data


FMU_LINE = re.compile(r"^\[(ERROR|FATAL|WARNING|DISCARD|FMI)\] [A-Za-z_][A-Za-z0-9_]* t=")


def main(capsys, *argv):
    """Exit status and the master's own "error:" lines; every other line on stderr must be a
    message an FMU logged ("[ERROR] controller t=5.001: ...")."""
    code = run.main([str(a) for a in argv])
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert all(ln.startswith("error: ") or FMU_LINE.match(ln) for ln in lines), lines
    assert "Traceback" not in captured.err + captured.out
    return code, [ln for ln in lines if ln.startswith("error: ")]


def test_envelope_reached_keeps_partial_rows_and_leaves_the_result_alone(tmp_path, capsys,
                                                                          built_fmus):
    out = tmp_path / "out.csv"
    out.write_text("complete result of an earlier run\n")
    code, err = main(capsys, write_scenario(tmp_path, big_kick()), "--output", out)
    assert code == 1
    assert "component 'controller'" in err[0] and "fmi2DoStep" in err[0]
    assert "t = 5.001" in err[0] and "envelope" in err[0] and "(fmi2Error)" in err[0]
    assert out.read_text() == "complete result of an earlier run\n"
    partial = results.read_csv(tmp_path / "out.partial.csv")
    assert str(tmp_path / "out.partial.csv") in err[1]
    assert np.isfinite(partial.data).all()
    assert partial.data[-1, 0] == pytest.approx(5.001)  # the kick is visible, the fault is not
    assert abs(partial.column("plant.x1")[-1]) > 0.9
    # the rows before the fault are those of the same scenario run (successfully) to t = 5
    ref = cosim.simulate(scenario.load(write_scenario(tmp_path, big_kick(stop=5.0), "r.json")))
    assert partial.names == ref.names
    assert np.array_equal(partial.data[:-1], ref.data)


@pytest.mark.parametrize("fmu", ["ChainPlant.fmu", "CChainPlant.fmu"])
def test_infinite_output_stops_the_run_and_is_never_written(tmp_path, capsys, built_fmus, fmu):
    data = {"components": {"plant": {"fmu": fmu, "parameters": {
                "u": 0.0, "kick_time": 1.0, "kick_x2": 1.79e308, "kick_x3": 1e308}}},
            "connections": [], "experiment": {"start": 0.0, "stop": 3.0, "step": 0.01},
            "record": ["plant.x1", "plant.x2", "plant.x3"]}
    out = tmp_path / "out.csv"
    code, err = main(capsys, write_scenario(tmp_path, data), "--output", out)
    assert code == 1
    assert "component 'plant'" in err[0] and "inf" in err[0] and "t = 1.01" in err[0]
    assert "diverged" in err[0]
    assert not out.exists()
    partial = results.read_csv(tmp_path / "out.partial.csv")
    assert partial.data.shape[0] == 101 and partial.data[-1, 0] == pytest.approx(1.0)
    assert np.isfinite(partial.data).all()


def test_failure_in_initialisation_writes_nothing(tmp_path, capsys, built_fmus):
    data = json.loads(json.dumps(KICK))
    data["components"]["controller"]["parameters"]["alpha"] = 1.5
    out = tmp_path / "out.csv"
    code, err = main(capsys, write_scenario(tmp_path, data), "--output", out)
    assert code == 1 and len(err) == 1 and "alpha" in err[0]
    assert not out.exists() and not (tmp_path / "out.partial.csv").exists()


def test_success_removes_a_stale_partial_file(tmp_path, capsys, built_fmus):
    data = json.loads(json.dumps(KICK))
    data["experiment"]["stop"] = 0.1
    out, partial = tmp_path / "out.csv", tmp_path / "out.partial.csv"
    partial.write_text("rows of an earlier failed run\n")
    code, _ = main(capsys, write_scenario(tmp_path, data), "--output", out)
    assert code == 0 and out.exists() and not partial.exists()


def test_fmu_messages_and_fmi_trace_reach_the_log(tmp_path, capsys, built_fmus):
    log = tmp_path / "run.log"
    code, err = main(capsys, write_scenario(tmp_path, big_kick(stop=5.003)), "--output",
                     tmp_path / "o.csv", "--log", log, "--fmi-logging")
    assert code == 1
    text = log.read_text().splitlines()
    # the controller's own error message, with the component name and the simulation time
    assert any("[ERROR] controller t=5.001" in ln and "EnvelopeViolation" in ln for ln in text)
    # one traced fmi2DoStep per component and step up to the failure, each with its status
    steps = [ln for ln in text if "fmi2DoStep(" in ln]
    for name, n in (("observer", 5002), ("controller", 5002), ("plant", 5001)):
        assert sum(f"[FMI] {name} t=" in ln for ln in steps) == n, name
    assert sum("-> OK" in ln for ln in steps) == len(steps) - 1
    # the failed step returns fmi2Error (the FMU logged an Error; pythonfmu alone said Discard)
    assert any("[FMI] controller t=5.001" in ln and "-> ERROR" in ln for ln in steps)
    # no call after the failure but fmi2FreeInstance (never fmi2Terminate after an error)
    after = text[next(i for i, ln in enumerate(text) if "-> ERROR" in ln) + 1:]
    assert not any("fmi2Terminate" in ln for ln in after if "gptc.fmi" in ln)
    assert sum("fmi2FreeInstance" in ln for ln in after) == 3


def test_ssp_package_runs_from_the_command_line(tmp_path, capsys, built_fmus):
    from master import ssp

    path = ssp.export(ROOT / "scenarios" / "sec41_case_a.json", tmp_path / "a.ssp")
    code, _ = main(capsys, path, "--output", tmp_path / "ssp.csv")
    assert code == 0
    code, _ = main(capsys, ROOT / "scenarios" / "sec41_case_a.json", "--output",
                   tmp_path / "json.csv")
    assert code == 0
    a, b = results.read_csv(tmp_path / "ssp.csv"), results.read_csv(tmp_path / "json.csv")
    assert a.names == b.names and np.array_equal(a.data, b.data)


@pytest.mark.parametrize("content,words", [
    (b"not a zip", ["not an SSP package"]),
    (None, ["no SystemStructure.ssd"]),
])
def test_bad_ssp_package(tmp_path, capsys, content, words):
    import zipfile

    path = tmp_path / "bad.ssp"
    if content is None:
        with zipfile.ZipFile(path, "w") as z:
            z.writestr("resources/readme.txt", "no ssd here")
    else:
        path.write_bytes(content)
    code, err = main(capsys, path, "--output", tmp_path / "o.csv")
    assert code == 2 and len(err) == 1 and str(path) in err[0]
    assert all(w in err[0] for w in words)
    assert not (tmp_path / "o.csv").exists()


def test_ctrl_c_stops_between_steps_and_keeps_the_rows(tmp_path, built_fmus):
    """SIGINT while the FMUs' Python code runs: the master stops at the next communication
    point, exit 130, the rows so far in the partial file, no result file, no traceback."""
    import signal
    import subprocess
    import sys

    from processes import cpu_seconds, wait_for

    data = json.loads(json.dumps(KICK))
    data["experiment"]["stop"] = 1000.0  # far longer than the test waits
    path, out = write_scenario(tmp_path, data), tmp_path / "out.csv"
    proc = subprocess.Popen([sys.executable, str(ROOT / "master" / "run.py"), str(path),
                             "--output", str(out)], stderr=subprocess.PIPE, text=True)
    try:  # start-up takes about 1.5 CPU seconds; 100 steps take far less than the rest
        wait_for(lambda: cpu_seconds(proc.pid) >= 4.0, "the run to use 4 CPU seconds",
                 process=proc)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=300)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted by SIGINT at t = " in err
    assert not out.exists()
    partial = results.read_csv(tmp_path / "out.partial.csv")
    assert partial.data.shape[0] > 100 and np.isfinite(partial.data).all()
    assert np.allclose(np.diff(partial.data[:, 0]), 1e-3)


def _real_inputs():
    from fmpy import read_model_description

    return [(fmu.name, v.name) for fmu in sorted((ROOT / "fmus").glob("*.fmu"))
            for v in read_model_description(str(fmu)).modelVariables
            if v.causality == "input" and v.type == "Real"]


@pytest.mark.parametrize("fmu,name", _real_inputs())
def test_every_fmu_refuses_a_nan_input_naming_it(built_fmus, fmu, name):
    """A NaN input (which the master's validation would refuse: set here behind its back, as
    another host might) is refused with a message naming the input by fmi2SetReal itself
    (fmi2Error, so the master stops while setting the start values, before any step), in the
    Python blocks and the C plant alike.  The controllers run with n = 5 here, the order up to
    which they read the inputs of states and reference derivatives."""
    order = {"n": 5} if fmu.endswith("Controller.fmu") else {}
    sc = scenario.from_dict({"components": {"b": {"fmu": str(ROOT / "fmus" / fmu),
                                                  "parameters": order}},
                             "connections": [],
                             "experiment": {"start": 0.0, "stop": 0.003, "step": 0.001}})
    sc.components["b"].parameters[name] = float("nan")
    with pytest.raises(cosim.SimulationError) as info:
        cosim.simulate(sc)
    assert f"input {name} is not finite: nan" in str(info.value)
    assert "fmi2SetReal of the start values at t = 0 failed (fmi2Error)" in str(info.value)
    assert info.value.partial is None  # no communication point reached


# -- FMU errors said as they are -------------------------------------------------------------------
# The C plant compiled with a fault (tests/faulty_fmus.py): a status returned without a message,
# a logged error, a NULL from fmi2Instantiate, a GUID that does not match.

@pytest.fixture(scope="module")
def faulty_plants():
    """Built once per session (faulty_fmus.shared)."""
    import faulty_fmus

    faults = ("discard", "error", "fatal", "logged_error")
    plants = {f: faulty_fmus.shared(f, "fmi2DoStep", at=0.5, name=f) for f in faults}
    plants["null"] = faulty_fmus.shared("null", "fmi2Instantiate", name="null")
    plants["guid"] = faulty_fmus.shared("guid", name="guid")
    return plants


def cplant_scenario(tmp_path, plant, name="c.json"):
    data = json.loads((ROOT / "scenarios" / "sec41_case_a_cplant.json").read_text())
    for comp in data["components"].values():
        comp["fmu"] = str(ROOT / "fmus" / Path(comp["fmu"]).name)
    data["components"]["plant"]["fmu"] = str(plant)
    data["experiment"] = {"start": 0.0, "stop": 1.0, "step": 0.01}
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize("isolate", [[], ["--isolate"]])
@pytest.mark.parametrize("fault,status", [("discard", "fmi2Discard"), ("error", "fmi2Error"),
                                          ("fatal", "fmi2Fatal")])
def test_a_status_without_a_message_is_named_and_not_confused_with_an_old_message(
        tmp_path, capsys, faulty_plants, fault, status, isolate):
    """The plant logged "fmi2Instantiate: CChainPlant (guid ...)" long before: the error must
    not repeat it, but name the status and say that the FMU said nothing."""
    out = tmp_path / "out.csv"
    code, err = main(capsys, cplant_scenario(tmp_path, faulty_plants[fault]), "--output", out,
                     *isolate)
    assert code == 1
    assert err[0].endswith(f"component 'plant': fmi2DoStep at t = 0.5 failed ({status}): the "
                           f"FMU logged no message"), err
    assert "kept the 51 row(s) up to t = 0.5" in err[1]


def test_an_error_the_fmu_logs_is_printed_and_quoted(tmp_path, capsys, faulty_plants):
    code = run.main([str(cplant_scenario(tmp_path, faulty_plants["logged_error"])), "--output",
                     str(tmp_path / "out.csv")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    assert err[0] == "[ERROR] plant t=0.5: InjectedFault: the test plant refuses this call"
    assert err[1].endswith("component 'plant': fmi2DoStep at t = 0.5 failed (fmi2Error): "
                           "InjectedFault: the test plant refuses this call")


@pytest.mark.parametrize("isolate", [[], ["--isolate"]])
def test_after_fmi2_fatal_no_call_is_made_to_the_instance(tmp_path, capsys, faulty_plants,
                                                         isolate):
    log = tmp_path / "run.log"
    code, _ = main(capsys, cplant_scenario(tmp_path, faulty_plants["fatal"]), "--output",
                   tmp_path / "o.csv", "--fmi-logging", "--log", log, *isolate)
    assert code == 1
    trace = [ln for ln in log.read_text().splitlines() if "[FMI]" in ln]
    fatal = next(i for i, ln in enumerate(trace) if "-> FATAL" in ln)
    assert "[FMI] plant t=0.5: fmi2DoStep(" in trace[fatal]
    after = trace[fatal + 1:]
    assert not any("[FMI] plant " in ln for ln in after), after  # not even fmi2FreeInstance
    assert sum("fmi2FreeInstance" in ln for ln in after) == 2  # the observer and the controller


@pytest.mark.parametrize("isolate", [[], ["--isolate"]])
@pytest.mark.parametrize("fault,words", [
    ("guid", "fmi2Instantiate failed (returned NULL): fmi2Instantiate: wrong GUID "
             "{00000000-0000-0000-0000-000000000000}, expected "
             "{f853f844-aad1-4c7d-8882-356d5f3c7c7d}"),
    ("null", "fmi2Instantiate failed (returned NULL): the FMU logged no message"),
])
def test_an_instantiation_failure_is_one_line(tmp_path, capsys, faulty_plants, fault, words,
                                              isolate):
    out = tmp_path / "out.csv"
    code, err = main(capsys, cplant_scenario(tmp_path, faulty_plants[fault]), "--output", out,
                     *isolate)
    assert code == 1 and len(err) == 1, err
    assert err[0].endswith(f"component 'plant': {words}"), err
    assert not out.exists() and not (tmp_path / "out.partial.csv").exists()
