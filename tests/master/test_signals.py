"""SIGINT, SIGTERM and SIGHUP stop a run like Ctrl-C: at the next communication point, exit
128 + the signal, the rows so far in the partial file (every value finite, on the time grid),
no result file, no traceback, and the temporary folders (extracted FMUs) and worker processes
gone.  Also when the FMU never returns: isolated, its process is killed within 0.25 s; in the
master's own process the watcher ends the run 2 s after the signal, by the signal itself (C code
that sleeps in pause(), Python code that loops: tests/data/gptc_spin_plant.py).  A signal while the result is written
waits until the file is complete.  Two SIGTERMs at once (GNU timeout signals the process and
its group) are one stop, isolated or not.  A sweep stopped by SIGTERM or SIGHUP writes its table
and summary of the cases done.

Each run is a subprocess with a temporary folder of its own (TMPDIR), so that what it leaves
behind can be seen.
"""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import faulty_fmus
from processes import cpu_seconds, in_pause, processes_with, wait_for
from master import results
from runs import GPTC

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
TIMEOUT = 300  # s for a process to end on a loaded machine (it ends far sooner)


def scenario_file(folder: Path, stop=1000.0, plant=None, **plant_parameters) -> Path:
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    for comp in data["components"].values():
        comp["fmu"] = str(ROOT / "fmus" / Path(comp["fmu"]).name)
    if plant is not None:
        data["components"]["plant"]["fmu"] = str(plant)
        if Path(plant).name == "SpinPlant.fmu":  # none of the chain plant's parameters
            data["components"]["plant"]["parameters"] = {}
    data["components"]["plant"]["parameters"].update(plant_parameters)
    data["experiment"]["stop"] = stop
    path = folder / "s.json"
    path.write_text(json.dumps(data))
    return path


def wait_until_stepping(proc: subprocess.Popen, busy: float, idle: bool) -> None:
    """Until the run (the master and its worker processes) has used `busy` CPU seconds
    (start-up takes about 0.6 s in the master's process, about 0.4 s more per isolated worker;
    then the run is stepping, at about 6 steps per CPU ms), or, with idle,
    until the FMU sleeps in its endless pause()."""
    if idle:
        wait_for(lambda: in_pause(proc.pid), "the FMU to sleep in pause()", TIMEOUT,
                 process=proc)
    else:
        wait_for(lambda: cpu_seconds(proc.pid) >= busy, f"the run to use {busy:g} CPU seconds",
                 TIMEOUT, process=proc)


def run_and_signal(tmp_path, scenario, sig, *args, busy=1.5, idle=False, times=1):
    """Start run.py, wait until it is stepping (see wait_until_stepping), send sig (``times``
    times at once); returns (exit status, stderr, output path)."""
    private = tmp_path / "tmp"
    private.mkdir()
    out = tmp_path / "out.csv"
    env = {**os.environ, "TMPDIR": str(private)}
    proc = subprocess.Popen([sys.executable, str(ROOT / "master" / "run.py"), str(scenario),
                             "--output", str(out), *args], stderr=subprocess.PIPE, text=True,
                            env=env)
    try:
        wait_until_stepping(proc, busy, idle)
        for _ in range(times):
            proc.send_signal(sig)
        _, err = proc.communicate(timeout=TIMEOUT)
    finally:
        proc.kill()
    leftovers = sorted(p.name for p in private.iterdir())
    assert leftovers == [], leftovers  # extracted FMUs removed
    # a killed worker is reaped by its parent, which has ended
    wait_for(lambda: processes_with(str(private)) == [], "the run's processes to be gone", 30)
    return proc.returncode, err, out


def check_partial(out: Path, at_least: int):
    assert not out.exists()
    partial = results.read_csv(out.with_name("out.partial.csv"))
    assert partial.data.shape[0] >= at_least and np.isfinite(partial.data).all()
    assert np.allclose(np.diff(partial.data[:, 0]), 1e-3)
    return partial


@pytest.mark.parametrize("sig,isolate", [(signal.SIGTERM, []), (signal.SIGHUP, []),
                                         (signal.SIGTERM, ["--isolate"]),
                                         (signal.SIGHUP, ["--isolate", "plant"])])
def test_a_signal_stops_the_run_with_the_partial_rows(tmp_path, built_fmus, sig, isolate):
    code, err, out = run_and_signal(tmp_path, scenario_file(tmp_path), sig, *isolate,
                                    busy=3.0 if isolate else 1.5)
    name = signal.Signals(sig).name
    assert code == 128 + sig, err
    assert "Traceback" not in err and f"interrupted by {name} at t = " in err
    check_partial(out, 100)


@pytest.mark.parametrize("isolate", [[], ["--isolate"]])
def test_two_sigterms_at_once_are_one_stop(tmp_path, built_fmus, isolate):
    """One message, at a communication point, exit 143: the run stopped itself and freed its
    FMUs (the watcher's way out, which does not, ends the process by the signal: -15)."""
    code, err, out = run_and_signal(tmp_path, scenario_file(tmp_path), signal.SIGTERM, *isolate,
                                    busy=3.0 if isolate else 1.5, times=2)
    assert code == 143, err
    lines = err.strip().splitlines()
    assert len(lines) == 2 and "interrupted by SIGTERM at t = " in lines[0], lines
    assert "kept the " in lines[1]
    check_partial(out, 100)


def test_an_isolated_fmu_that_never_returns_is_stopped_at_once(tmp_path, built_fmus):
    plant = faulty_fmus.shared("hang", at=0.5)
    code, err, out = run_and_signal(tmp_path, scenario_file(tmp_path, stop=1.0, plant=plant),
                                    signal.SIGINT, "--isolate", busy=1.0, idle=True)
    assert code == 130, err
    assert "interrupted by SIGINT at t = 0.5 (component 'plant' was in fmi2DoStep: its worker " \
           "process was stopped)" in err
    assert check_partial(out, 501).data.shape[0] == 501


@pytest.mark.parametrize("case", ["C pause()", "Python loop"])
def test_an_fmu_in_the_masters_process_that_never_returns_is_left_behind(tmp_path, built_fmus,
                                                                         case):
    """The watcher writes the rows so far and ends the process by the signal, without freeing
    the FMUs (a shell's exit status 143)."""
    if case == "C pause()":
        plant = faulty_fmus.shared("hang", at=0.5)
        idle = True
    else:  # a Python block's endless loop
        plant = faulty_fmus.shared_spin()
        idle = False
    path, rows = scenario_file(tmp_path, stop=1.0, plant=plant), 501
    code, err, out = run_and_signal(tmp_path, path, signal.SIGTERM, idle=idle)
    assert code == -signal.SIGTERM, err
    assert "an FMU call in the master's process did not return within 2 s, so the master stops " \
           "without freeing the FMUs" in err
    assert check_partial(out, rows).data.shape[0] == rows


def test_a_signal_while_the_result_is_written_waits_for_the_file(tmp_path, capsys, built_fmus,
                                                                  monkeypatch):
    """SIGINT and SIGTERM arriving inside the CSV writer: the file is complete, then 128 + the
    first signal."""
    from master import outputs, run

    original = results.csv_writer

    def writer(result):
        write = original(result)

        def interrupted(f):
            os.kill(os.getpid(), signal.SIGTERM)
            os.kill(os.getpid(), signal.SIGINT)
            write(f)
        return interrupted
    monkeypatch.setattr(results, "csv_writer", writer)
    out = tmp_path / "out.csv"
    code = run.main([str(scenario_file(tmp_path, stop=0.2)), "--output", str(out)])
    err = capsys.readouterr().err
    assert code == 143, err
    assert "stopped by SIGTERM after the run had ended (the files above are complete)" in err
    r = results.read_csv(out)
    assert r.data.shape[0] == 201 and r.data[-1, 0] == pytest.approx(0.2)
    assert not list(tmp_path.glob(".out.csv.*"))  # no temporary file left
    del outputs


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_a_stopped_sweep_writes_the_table_of_the_cases_done(tmp_path, built_fmus, sig):
    # the native loop (the Python loop's results bit for bit, tests/native_fmu/): the stop of a
    # sweep is what is judged, and its cases cost a quarter
    sweep = {"scenario": str(SCENARIOS / "sec41_case_a_native.json"), "experiment": {"stop": 2.0},
             "parameters": {"plant.x1_0": {"grid": [0.1 * k for k in range(1, 41)]}}}
    path = tmp_path / "sweep.json"
    path.write_text(json.dumps(sweep))
    out = tmp_path / "out"
    private = tmp_path / "tmp"
    private.mkdir()
    proc = subprocess.Popen([*GPTC, "sweep", str(path),
                             "--workers", "1", "--output-dir", str(out), "--worker-timeout", "600"],
                            stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                            env={**os.environ, "TMPDIR": str(private)})
    try:
        partial = out / "table.partial.csv"
        wait_for(lambda: partial.exists() and len(partial.read_text().splitlines()) >= 3,
                 "two cases of the sweep to be done", TIMEOUT, poll=0.5, process=proc)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=TIMEOUT)
    finally:
        proc.kill()
    assert proc.returncode == 128 + sig, err
    assert f"interrupted by {signal.Signals(sig).name}" in err and "--rerun-failed" in err
    from gptc_studies import sweep as sweep_mod

    rows = sweep_mod.read_table(out / "table.csv")
    assert 2 <= len(rows) < 40 and all(r["status"] == "ok" for r in rows)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cases"] == 40 and summary["missing"] == 40 - len(rows)
    assert not partial.exists()
    assert not [p for p in private.iterdir() if p.name.startswith("gptc_")]
