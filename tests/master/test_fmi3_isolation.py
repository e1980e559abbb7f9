"""Isolated FMI 3.0 components (master/isolate with master.instance3's calls).

Properties checked:
- an isolated FMI 3.0 component computes exactly what it computes in the master's process (bit
  for bit, Gauss-Seidel and Jacobi): the Python FMI 3.0 loop (scenarios/sec41_case_a_fmi3.json,
  shortened), and the mixed loop of Integrator3 (tests/fmi3_fmus.py, C) with the FMI 2.0 C plant,
  every component or a chosen one, with --fmi-logging too;
- the worker makes the calls master.instance3 makes (n in configuration mode, then
  fmi3Terminate and fmi3FreeInstance), and is reused for the next run of the same FMU;
- an fmi3Error or fmi3Fatal of a step, and a step that sets terminateSimulation, give the
  message of the in-process run; no fmi3Terminate follows, after fmi3Fatal no call;
- a crash (abort()) in fmi3DoStep and a hang past --step-timeout are one error line naming the
  component, fmi3DoStep and the time, the rows before are in the partial file (equal to the run
  without the fault), no worker process is left.
"""

import json
from pathlib import Path

import numpy as np
import pytest

import fmi3_fmus
from master import cosim, results, scenario
from master.errors import SimulationError
from test_isolation import run_main, worker_children

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"


@pytest.fixture(scope="module")
def fmus():
    """(Integrator3.fmu, CChainPlant.fmu), built once per session."""
    return fmi3_fmus.mixed_fmus()


def _same(data, base=Path("."), **isolation):
    """The in-process result of the scenario dict ``data`` and the isolated one (``isolation``:
    simulate's keywords)."""
    ref = cosim.simulate(scenario.from_dict(data, base=base))
    got = cosim.simulate(scenario.from_dict(data, base=base), **isolation)
    assert got.names == ref.names
    return ref, got


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_the_python_fmi3_loop_isolated_is_bit_identical(built_fmus, algorithm):
    data = json.loads((SCENARIOS / "sec41_case_a_fmi3.json").read_text())
    data["experiment"]["stop"] = 0.2
    data["algorithm"] = algorithm
    ref, got = _same(data, SCENARIOS, isolate=True)
    assert ref.data.shape == (201, 11) and np.array_equal(got.data, ref.data)
    assert worker_children() == []


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_the_mixed_loop_isolated_is_bit_identical(fmus, algorithm):
    data = fmi3_fmus.mixed_loop(fmus, algorithm)
    for isolate in (True, ["a"], ["b", "plant"]):
        ref, got = _same(data, isolate=isolate)
        assert np.array_equal(got.data, ref.data), isolate
    _, traced = _same(data, isolate=["a"], fmi_logging=True)  # fmpy's wrappers in the worker
    assert np.array_equal(traced.data, ref.data)
    assert worker_children() == []


def _calls(path: Path, name: str):
    return [ln.split()[1] for ln in path.read_text().split("\n") if ln.startswith(f"{name} ")]


def test_the_worker_makes_the_calls_of_the_master_process_and_is_reused(fmus, tmp_path,
                                                                        monkeypatch):
    trace = tmp_path / "calls.txt"
    monkeypatch.setenv("INTEGRATOR3_TRACE", str(trace))
    data = fmi3_fmus.mixed_loop(fmus)
    cosim.simulate(scenario.from_dict(data))
    in_process = _calls(trace, "a")
    trace.unlink()
    cosim.simulate(scenario.from_dict(data), isolate=["a"])
    assert _calls(trace, "a") == in_process
    assert in_process[:5] == ["fmi3InstantiateCoSimulation", "fmi3EnterConfigurationMode",
                              "fmi3SetUInt64", "fmi3ExitConfigurationMode",
                              "fmi3EnterInitializationMode"]
    assert in_process[-2:] == ["fmi3Terminate", "fmi3FreeInstance"]
    from master import archive
    from master.isolate import proxy

    idle = proxy._IDLE[(archive.extracted(fmus[0]), False)]
    assert len(idle) == 1  # the healthy worker, kept for the next run of Integrator3
    pid = idle[0][0].pid
    r = cosim.simulate(scenario.from_dict(data), isolate=["a"])
    assert [w[0].pid for w in idle] == [pid]  # that worker ran it
    assert np.array_equal(r.data, cosim.simulate(scenario.from_dict(data)).data)
    assert worker_children() == []


@pytest.mark.parametrize("status,name", [(3, "fmi3Error"), (4, "fmi3Fatal")])
def test_an_error_of_a_step_isolated_is_reported_as_in_process(fmus, tmp_path, monkeypatch,
                                                               status, name):
    trace = tmp_path / "calls.txt"
    monkeypatch.setenv("INTEGRATOR3_TRACE", str(trace))
    data = fmi3_fmus.mixed_loop(fmus)
    data["components"]["b"]["parameters"].update(fail_at=0.25, fail_status=status)
    messages = []
    for isolate in (None, ["b"]):
        with pytest.raises(SimulationError) as info:
            cosim.simulate(scenario.from_dict(data), isolate=isolate)
        messages.append(str(info.value))
        assert info.value.partial.data.shape[0] == 4
    assert messages[0] == messages[1]
    assert messages[1].startswith(f"component 'b': fmi3DoStep at t = 0.3 failed ({name}): "
                                  f"Integrator3: InjectedFault: refusing the step at t = 0.3")
    b_calls = _calls(trace, "b")
    assert "fmi3Terminate" not in b_calls
    assert b_calls[-1] == ("fmi3DoStep" if status == 4 else "fmi3FreeInstance")
    assert worker_children() == []


def test_terminate_simulation_isolated_gives_the_fmus_words(fmus):
    data = fmi3_fmus.mixed_loop(fmus, "jacobi")
    data["components"]["a"]["parameters"]["stop_at"] = 1.0
    with pytest.raises(SimulationError, match=r"^component 'a': fmi3DoStep at t = 1 set "
                                              r"terminateSimulation \(fmi3OK\): Integrator3: "
                                              r"the end is reached"):
        cosim.simulate(scenario.from_dict(data), isolate=True)
    assert worker_children() == []


@pytest.mark.parametrize("fault,args,how", [
    (6, [], "the FMU crashed its worker process (SIGABRT: Aborted)"),
    (9, ["--step-timeout", "2"], "no answer within 2 s (--step-timeout), its worker process "
                                 "was killed"),
])
def test_a_crash_or_a_hang_in_fmi3_do_step_is_one_line_with_the_partial_rows(
        fmus, tmp_path, capsys, fault, args, how):
    data = fmi3_fmus.mixed_loop(fmus)
    reference = cosim.simulate(scenario.from_dict(data))
    data["components"]["b"]["parameters"].update(fail_at=0.95, fail_status=fault)
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    out = tmp_path / "out.csv"
    code, err = run_main(capsys, path, "--output", out, "--isolate", *args)
    assert code == 1
    assert err[0] == f"error: {path}: component 'b': fmi3DoStep at t = 1 failed: {how}", err
    assert len(err) == 2 and "kept the 11 row(s) up to t = 1" in err[1]
    assert not out.exists()
    partial = results.read_csv(tmp_path / "out.partial.csv")
    assert partial.names == reference.names
    assert np.array_equal(partial.data, reference.data[:11])  # t = 0 .. 1 (plant, a stepped)
    assert worker_children() == []
