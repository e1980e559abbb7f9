"""The isolated mode (master/isolate): each FMU in a worker process of its own.

Properties checked:
- an isolated run computes exactly what the in-process run computes (bit for bit, Gauss-Seidel
  and Jacobi, every component or a chosen one);
- an FMU that crashes its process (NULL dereference, abort(), exit(0), a SIGKILL from outside),
  in fmi2DoStep or in another call, or that hangs past --step-timeout (sleeping or spinning),
  gives exit 1 and one error line naming the component, the FMI call, the time and what
  happened; the rows before the fault are in the partial file, equal to the same rows of a run
  without the fault; no result file; the other components are freed (fmi2FreeInstance traced,
  no fmi2Terminate) and no worker process is left behind (healthy ones are kept for the next
  run of the same FMU, and reused: a crashed one never);
- without --isolate the same FMUs end the master as docs/errors.md says (SIGSEGV, SIGABRT, exit
  status 0), nothing written;
- two builds of one Python FMU (the same module name, different code) are refused in one
  process with one line naming both FMUs and the module, and run side by side isolated, each
  with its own code; behind the master's back the FMU itself refuses to run the other's code;
- an FMU that forks a child (which holds the worker's pipes) and then crashes is named as a
  crash, not as a timeout, and the child is killed with the worker's process group (no process
  with the test's marker left); loading is not timed by --step-timeout; --isolate= with an
  empty name is a usage error;
- a crash or a hang in fmi2Terminate loses nothing: the result file is written before the FMUs
  are freed (in the master's process the crash then ends the master), and isolated the failure
  is one warning naming the component and the FMU, exit 0.

The faulty FMUs are the project's C plant compiled from a patched copy (tests/faulty_fmus.py).
"""

import json
import os
import re
import signal
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

import faulty_fmus
from processes import children, in_pause, processes_with, wait_for
from master import cosim, fmu_modules, results, run, scenario

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
FMU_LINE = re.compile(r"^\[(ERROR|FATAL|WARNING|DISCARD|FMI)\] [A-Za-z_][A-Za-z0-9_]* t=")
# Waits for processes on a loaded 2-core machine: generous, a passing run never waits this long.
PROCESS_TIMEOUT = 300


@pytest.fixture(scope="module")
def faulty():
    """The faulty plants, built once per session (faulty_fmus.shared): name -> FMU path."""
    cases = {"segv": ("segv", "fmi2DoStep"), "abort": ("abort", "fmi2DoStep"),
             "exit0": ("exit0", "fmi2DoStep"), "hang": ("hang", "fmi2DoStep"),
             "spin": ("spin", "fmi2DoStep"), "segv_init": ("segv", "fmi2ExitInitializationMode"),
             "segv_get": ("segv", "fmi2GetReal"), "abort_set": ("abort", "fmi2SetReal")}
    return {name: faulty_fmus.shared(fault, function, at=0.5, name=name)
            for name, (fault, function) in cases.items()}


def chain_scenario(tmp_path, plant_fmu, name="s.json", stop=1.0, step=0.01, **extra):
    """Sec. 4.1 case (a) with the C plant (or another plant FMU), 1 s at h = 0.01 s."""
    data = json.loads((SCENARIOS / "sec41_case_a_cplant.json").read_text())
    for comp in data["components"].values():
        comp["fmu"] = str(ROOT / "fmus" / Path(comp["fmu"]).name)
    data["components"]["plant"]["fmu"] = str(plant_fmu)
    data["experiment"] = {"start": 0.0, "stop": stop, "step": step}
    data.update(extra)
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return path


def run_main(capsys, *argv):
    """Exit status, the "error:" lines, every stderr line checked (error or FMU log lines)."""
    code = run.main([str(a) for a in argv])
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert "Traceback" not in captured.err + captured.out, captured.err
    assert all(ln.startswith("error: ") or FMU_LINE.match(ln) for ln in lines), lines
    return code, [ln for ln in lines if ln.startswith("error: ")]


def worker_children():
    """Worker processes (master.isolate.worker) that are children of this process, besides the
    healthy idle ones kept for reuse (ended first)."""
    from master.isolate.proxy import close_idle_workers

    close_idle_workers()
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            cmdline = (entry / "cmdline").read_bytes()
        except (OSError, ValueError, IndexError):
            continue
        if ppid == os.getpid() and b"master.isolate.worker" in cmdline:
            found.append(int(entry.name))
    return found


@pytest.fixture(scope="module")
def reference(built_fmus, tmp_path_factory):
    """The run with the shipped C plant (no fault), in-process."""
    path = chain_scenario(tmp_path_factory.mktemp("ref"), built_fmus / "CChainPlant.fmu")
    return cosim.simulate(scenario.load(path))


# -- the same numbers ---------------------------------------------------------------------------

@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_isolated_run_is_bit_identical_to_the_in_process_run(built_fmus, algorithm):
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    data["experiment"]["stop"] = 1.0
    data["algorithm"] = algorithm
    ref = cosim.simulate(scenario.from_dict(data, base=SCENARIOS))
    for isolate in (True, ["plant"], ["observer", "controller"]):
        r = cosim.simulate(scenario.from_dict(data, base=SCENARIOS), isolate=isolate)
        assert r.names == ref.names
        assert np.array_equal(r.data, ref.data), isolate
    assert worker_children() == []


def test_the_scenario_field_isolates_and_names_components(built_fmus, tmp_path):
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    data["experiment"]["stop"] = 0.05
    data["isolate"] = ["plant"]
    assert scenario.from_dict(data, base=SCENARIOS).isolated == ["plant"]
    data["isolate"] = True
    assert scenario.from_dict(data, base=SCENARIOS).isolated == ["observer", "controller",
                                                                 "plant"]
    data["isolate"] = ["plnt"]
    with pytest.raises(scenario.ScenarioError) as info:
        scenario.from_dict(data, base=SCENARIOS)
    assert info.value.problems == ["isolate.0: unknown component 'plnt' (components: observer, "
                                   "controller, plant)"]


# -- crashes ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("fault,words", [
    ("segv", "the FMU crashed its worker process (SIGSEGV: Segmentation fault)"),
    ("abort", "the FMU crashed its worker process (SIGABRT: Aborted)"),
    ("exit0", "the FMU ended its worker process (exit status 0)"),
])
def test_a_crash_in_a_step_is_one_line_with_the_partial_rows(tmp_path, capsys, faulty, reference,
                                                             fault, words):
    out = tmp_path / "out.csv"
    code, err = run_main(capsys, chain_scenario(tmp_path, faulty[fault]), "--output", out,
                         "--isolate")
    assert code == 1
    assert err[0].endswith(f"component 'plant': fmi2DoStep at t = 0.5 failed: {words}"), err
    assert len(err) == 2 and "kept the 51 row(s) up to t = 0.5" in err[1]
    assert not out.exists()
    partial = results.read_csv(tmp_path / "out.partial.csv")
    assert partial.names == reference.names
    assert np.array_equal(partial.data, reference.data[:51])
    assert worker_children() == []


@pytest.mark.parametrize("fault,call,time_", [
    ("segv_init", "fmi2ExitInitializationMode", "0"),
    ("segv_get", "fmi2GetReal", "0"),
    ("abort_set", "fmi2SetReal", "0"),
])
def test_a_crash_in_another_call_names_that_call(tmp_path, capsys, faulty, fault, call, time_):
    """Before the first communication point: no partial file."""
    out = tmp_path / "out.csv"
    code, err = run_main(capsys, chain_scenario(tmp_path, faulty[fault]), "--output", out,
                         "--isolate", "plant")
    assert code == 1 and len(err) == 1, err
    assert f"component 'plant': {call} at t = {time_} failed: the FMU crashed its worker process" \
        in err[0]
    assert not out.exists() and not (tmp_path / "out.partial.csv").exists()
    assert worker_children() == []


def test_a_worker_killed_from_outside_is_reported(tmp_path, faulty, reference):
    """SIGKILL to the plant's worker process (as the OOM killer would) while it hangs."""
    out = tmp_path / "out.csv"
    proc = subprocess.Popen([sys.executable, str(ROOT / "master" / "run.py"),
                             str(chain_scenario(tmp_path, faulty["hang"])), "--output", str(out),
                             "--isolate", "plant"], stderr=subprocess.PIPE, text=True)
    try:
        # the plant reaches t = 0.5 and hangs there, in pause(), in the worker process
        wait_for(lambda: in_pause(proc.pid), "the plant's worker to hang in pause()",
                 PROCESS_TIMEOUT, process=proc)
        workers = children(proc.pid)
        assert len(workers) == 1, workers
        os.kill(workers[0], signal.SIGKILL)
        _, err = proc.communicate(timeout=PROCESS_TIMEOUT)
    finally:
        proc.kill()
    assert proc.returncode == 1, err
    assert "component 'plant': fmi2DoStep at t = 0.5 failed: the FMU crashed its worker process " \
           "(SIGKILL: Killed)" in err
    partial = results.read_csv(tmp_path / "out.partial.csv")
    assert np.array_equal(partial.data, reference.data[:51])


# -- hangs --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("fault", ["hang", "spin"])
def test_a_call_past_the_step_timeout_is_stopped(tmp_path, capsys, faulty, reference, fault):
    """A plant that sleeps forever (pause) or spins: --step-timeout 2 kills its process."""
    out = tmp_path / "out.csv"
    code, err = run_main(capsys, chain_scenario(tmp_path, faulty[fault]), "--output", out,
                         "--isolate", "--step-timeout", "2")
    assert code == 1
    assert err[0].endswith("component 'plant': fmi2DoStep at t = 0.5 failed: no answer within "
                           "2 s (--step-timeout), its worker process was killed"), err
    partial = results.read_csv(tmp_path / "out.partial.csv")
    assert np.array_equal(partial.data, reference.data[:51])
    assert worker_children() == []


def test_step_timeout_needs_an_isolated_component(tmp_path, capsys, built_fmus):
    code, err = run_main(capsys, chain_scenario(tmp_path, built_fmus / "CChainPlant.fmu"),
                         "--output", tmp_path / "o.csv", "--step-timeout", "5")
    assert code == 2 and len(err) == 1 and "--step-timeout: applies to isolated" in err[0]
    code, err = run_main(capsys, chain_scenario(tmp_path, built_fmus / "CChainPlant.fmu"),
                         "--output", tmp_path / "o.csv", "--isolate", "--step-timeout", "-1")
    assert code == 2 and err == ["error: --step-timeout: expected a positive number of seconds, "
                                 "got -1"]
    assert not (tmp_path / "o.csv").exists()


# -- the other components ----------------------------------------------------------------------------

def test_after_a_crash_the_other_components_are_freed(tmp_path, capsys, faulty):
    log = tmp_path / "run.log"
    code, err = run_main(capsys, chain_scenario(tmp_path, faulty["segv"]), "--output",
                         tmp_path / "o.csv", "--isolate", "--fmi-logging", "--log", log)
    assert code == 1
    trace = [ln for ln in log.read_text().splitlines() if "[FMI]" in ln]
    crash = next(i for i, ln in enumerate(trace) if "[FMI] plant t=0.5: fmi2SetReal" in ln)
    after = trace[crash + 1:]
    for name in ("observer", "controller"):
        assert sum(f"[FMI] {name} " in ln and "fmi2FreeInstance" in ln for ln in after) == 1
    assert not any("[FMI] plant " in ln for ln in after)  # its process is dead: no call
    assert not any("fmi2Terminate" in ln for ln in after)
    assert worker_children() == []


# -- without isolation ------------------------------------------------------------------------------

@pytest.mark.parametrize("fault,returncode", [("segv", -signal.SIGSEGV),
                                              ("abort", -signal.SIGABRT), ("exit0", 0)])
def test_without_isolation_a_crash_ends_the_master_as_documented(tmp_path, faulty, fault,
                                                                 returncode):
    """docs/errors.md: in the master's own process such an FMU ends the master (killed by the
    signal, or exit status 0 for exit(0)) and nothing is written: use --isolate."""
    out = tmp_path / "out.csv"
    private = tmp_path / "tmp"  # what the dead master leaves (its extracted FMUs) stays here
    private.mkdir()
    proc = subprocess.run([sys.executable, str(ROOT / "master" / "run.py"),
                           str(chain_scenario(tmp_path, faulty[fault])), "--output", str(out)],
                          capture_output=True, text=True, timeout=PROCESS_TIMEOUT,
                          env={**os.environ, "TMPDIR": str(private)})
    assert proc.returncode == returncode, proc.stderr
    assert not out.exists() and not (tmp_path / "out.partial.csv").exists()


# -- two builds of one Python FMU -------------------------------------------------------------------

@pytest.fixture(scope="module")
def other_build(built_fmus, tmp_path_factory):
    """ChainPlant.fmu with its script changed (d reported + 1.0) and its build info updated,
    as a second build of the same FMU would be: the same module names, other code."""
    from gptc_fmi.slave import module_digest

    folder = tmp_path_factory.mktemp("other_build")

    def edit(data):
        old = b'    """The integrator chain of Sec. 4.1 as an FMI 2.0 co-simulation FMU."""\n'
        assert data.count(old) == 1
        data = data.replace(old, old + b"\n    def _publish(self, t):\n"
                                       b"        super()._publish(t)\n        self.d += 1.0\n")
        (folder / "gptc_chain_plant.py").write_bytes(data)
        return data

    other = faulty_fmus.rewritten(built_fmus / "ChainPlant.fmu", folder / "ChainPlant.fmu",
                                  "resources/gptc_chain_plant.py", edit)
    with zipfile.ZipFile(other) as z:
        info = json.loads(z.read("resources/gptc_build_info.json"))
    info["modules_sha256"]["gptc_chain_plant"] = module_digest(folder / "gptc_chain_plant.py")
    with zipfile.ZipFile(other, "a") as z:  # a second entry of the name: the last one is read
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            z.writestr("resources/gptc_build_info.json", json.dumps(info))
    return other


def two_plants(tmp_path, built_fmus, other, **extra):
    data = {"components": {"plant": {"fmu": str(built_fmus / "ChainPlant.fmu"),
                                     "parameters": {"u": 0.0}},  # an open loop, on purpose
                           "plant2": {"fmu": str(other), "parameters": {"u": 0.0}}},
            "connections": [], "experiment": {"start": 0.0, "stop": 0.05, "step": 0.01},
            "record": ["plant.d", "plant2.d", "plant.x1", "plant2.x1"], **extra}
    path = tmp_path / "two.json"
    path.write_text(json.dumps(data))
    return path


def test_two_builds_of_a_module_are_refused_in_one_process(tmp_path, capsys, built_fmus,
                                                           other_build):
    out = tmp_path / "o.csv"
    code, err = run_main(capsys, two_plants(tmp_path, built_fmus, other_build), "--output", out)
    assert code == 2 and len(err) == 1, err
    assert f"components.plant2.fmu: ChainPlant.fmu ({other_build}) brings Python module " \
           f"'gptc_chain_plant' in another version than component 'plant' " \
           f"({built_fmus / 'ChainPlant.fmu'})" in err[0]
    assert "--isolate" in err[0] and not out.exists()


@pytest.mark.parametrize("isolate", [["--isolate"], ["--isolate", "plant2"]])
def test_two_builds_run_side_by_side_isolated_each_with_its_own_code(tmp_path, capsys,
                                                                     built_fmus, other_build,
                                                                     isolate):
    out = tmp_path / "o.csv"
    code, err = run_main(capsys, two_plants(tmp_path, built_fmus, other_build), "--output", out,
                         *isolate)
    assert code == 0, err
    r = results.read_csv(out)
    assert np.array_equal(r.column("plant2.d"), r.column("plant.d") + 1.0)
    assert np.array_equal(r.column("plant2.x1"), r.column("plant.x1"))


def test_behind_the_masters_back_the_fmu_refuses_the_other_builds_code(tmp_path, built_fmus,
                                                                       other_build, monkeypatch):
    """The master's check switched off: the second build's instance finds its module imported
    from the first build's FMU, logs an Error naming both (gptc_fmi/block.py), and its
    fmi2Instantiate returns NULL (the front library: an Error while the slave is created)."""
    monkeypatch.setattr(fmu_modules, "clashes", lambda components, imported=None: [])
    monkeypatch.setattr(fmu_modules, "IMPORTED", {})
    sc = scenario.load(two_plants(tmp_path, built_fmus, other_build))
    with pytest.raises(cosim.SimulationError) as info:
        cosim.simulate(sc)
    msg = str(info.value)
    assert msg.startswith("component 'plant2': fmi2Instantiate failed (returned NULL): module "
                          "clash: instance 'plant2' of ChainPlant"), msg
    assert "brings Python module 'gptc_chain_plant' in another version than the one this " \
           "process imported first, from ChainPlant" in msg


def test_a_clash_with_a_module_this_process_imported_earlier(tmp_path, built_fmus, other_build,
                                                             monkeypatch):
    """Across runs in one process (a sweep worker, a script): the second run is refused before
    anything is loaded."""
    monkeypatch.setattr(fmu_modules, "IMPORTED", {})
    data = {"components": {"plant": {"fmu": str(built_fmus / "ChainPlant.fmu")}},
            "connections": [], "experiment": {"start": 0.0, "stop": 0.02, "step": 0.01}}
    cosim.simulate(scenario.from_dict(data))
    data["components"]["plant"]["fmu"] = str(other_build)
    with pytest.raises(cosim.SimulationError) as info:
        cosim.simulate(scenario.from_dict(data))
    assert "which this process imported first" in str(info.value)
    assert info.value.partial is None
    # isolated it runs
    r = cosim.simulate(scenario.from_dict(data), isolate=True)
    assert r.data.shape[0] == 3


def test_healthy_workers_are_reused_and_crashed_ones_are_not(tmp_path, faulty, built_fmus):
    """Two runs of one scenario in one process start the workers once; after a crash the plant's
    worker is gone and the next run starts a new one (and runs correctly)."""
    from master.isolate import proxy

    proxy.close_idle_workers()
    started = []
    original = proxy.ProxyInstance._adopt_idle

    def adopt(self):
        reused = original(self)
        started.append((self.name, reused))
        return reused
    good = scenario.load(chain_scenario(tmp_path, built_fmus / "CChainPlant.fmu", "g.json"))
    try:
        proxy.ProxyInstance._adopt_idle = adopt
        first = cosim.simulate(good, isolate=True)
        second = cosim.simulate(good, isolate=True)
        assert started == [(n, False) for n in good.components] + \
            [(n, True) for n in good.components]
        assert np.array_equal(first.data, second.data)
        with pytest.raises(cosim.SimulationError, match="SIGSEGV"):
            cosim.simulate(scenario.load(chain_scenario(tmp_path, faulty["segv"], "b.json")),
                           isolate=True)
        started.clear()  # the faulty plant again, up to t = 0.3 (before its fault)
        third = cosim.simulate(scenario.load(chain_scenario(tmp_path, faulty["segv"], "c.json",
                                                            stop=0.3)), isolate=True)
        assert dict(started) == {"observer": True, "controller": True, "plant": False}
        assert np.array_equal(first.data[:31], third.data)
    finally:
        proxy.ProxyInstance._adopt_idle = original
    assert worker_children() == []


# -- processes the FMU starts, the load, the clean-up -----------------------------------------------

@pytest.fixture(scope="module")
def misbehaving():
    """Plants that fork and crash in fmi2DoStep at t = 0.05, or crash / hang in fmi2Terminate."""
    cases = {"fork_segv": ("fork_segv", "fmi2DoStep"), "terminate_segv": ("segv", "fmi2Terminate"),
             "terminate_hang": ("hang", "fmi2Terminate")}
    return {name: faulty_fmus.shared(fault, function, at=0.05, name=name)
            for name, (fault, function) in cases.items()}


def marked(monkeypatch, tmp_path) -> str:
    """A marker in the environment of every process the test starts (processes_with)."""
    marker = f"GPTC_TEST_{os.getpid()}_{tmp_path.name}"
    monkeypatch.setenv("GPTC_TEST_MARKER", marker)
    return marker


def none_left(marker: str) -> None:
    """No process of the test is left once the idle workers are ended (the killed ones are gone
    as soon as the kernel has delivered the SIGKILL: a bounded wait)."""
    from master.isolate.proxy import close_idle_workers

    close_idle_workers()
    wait_for(lambda: processes_with(marker) == [], "the test's processes to be gone", 30)


def test_a_crash_after_a_fork_is_a_crash_and_leaves_no_process(tmp_path, capsys, misbehaving,
                                                                reference, monkeypatch):
    """The child holds the reply pipe open: the worker's death is seen by its pid, well within
    --step-timeout 5 (a wait for the pipe's end would be reported as a timeout)."""
    marker = marked(monkeypatch, tmp_path)
    out = tmp_path / "out.csv"
    code, err = run_main(capsys, chain_scenario(tmp_path, misbehaving["fork_segv"], stop=0.1),
                         "--output", out, "--isolate", "--step-timeout", "5")
    assert code == 1
    assert err[0].endswith("component 'plant': fmi2DoStep at t = 0.05 failed: the FMU crashed "
                           "its worker process (SIGSEGV: Segmentation fault)"), err
    assert np.array_equal(results.read_csv(tmp_path / "out.partial.csv").data,
                          reference.data[:6])
    none_left(marker)


def test_loading_is_not_timed_by_the_step_timeout(tmp_path, capsys, built_fmus):
    """Starting a worker and loading the FMU (a Python start and fmpy's import: 0.3 s of CPU)
    takes longer than the 0.1 s each of the C plant's calls may take."""
    out = tmp_path / "out.csv"
    code, err = run_main(capsys, chain_scenario(tmp_path, built_fmus / "CChainPlant.fmu",
                                                stop=0.05), "--output", out,
                         "--isolate", "plant", "--step-timeout", "0.1")
    assert code == 0 and err == [] and results.read_csv(out).data.shape[0] == 6


@pytest.mark.parametrize("value", ["", "plant,", " , "])
def test_an_empty_component_name_for_isolate_is_a_usage_error(tmp_path, capsys, built_fmus,
                                                             value):
    out = tmp_path / "out.csv"
    code, err = run_main(capsys, chain_scenario(tmp_path, built_fmus / "CChainPlant.fmu"),
                         "--output", out, f"--isolate={value}")
    assert code == 2 and err == [f"error: --isolate: expected all or comma-separated component "
                                 f"names, got {value!r}"]
    assert not out.exists()


def test_a_crash_in_terminate_in_the_masters_process_keeps_the_result(tmp_path, misbehaving,
                                                                      reference):
    out = tmp_path / "out.csv"
    proc = subprocess.run([sys.executable, str(ROOT / "master" / "run.py"),
                           str(chain_scenario(tmp_path, misbehaving["terminate_segv"], stop=0.1)),
                           "--output", str(out)], capture_output=True, text=True,
                          timeout=PROCESS_TIMEOUT)
    assert proc.returncode == -signal.SIGSEGV, proc.stderr
    assert proc.stdout.startswith(f"wrote {out} (11 rows, ")
    assert np.array_equal(results.read_csv(out).data, reference.data[:11])


@pytest.mark.parametrize("fault,how", [
    ("terminate_segv", "the FMU crashed its worker process (SIGSEGV: Segmentation fault)"),
    ("terminate_hang", "no answer within 0.5 s (--step-timeout), its worker process was killed"),
])
def test_a_crash_or_hang_in_terminate_isolated_is_a_warning(tmp_path, capsys, misbehaving,
                                                            reference, monkeypatch, fault, how):
    marker = marked(monkeypatch, tmp_path)
    out = tmp_path / "out.csv"
    code = run.main([str(chain_scenario(tmp_path, misbehaving[fault], stop=0.1)), "--output",
                     str(out), "--isolate", "--step-timeout", "0.5"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 0
    assert err == [f"[WARNING] plant t=0.1: fmi2Terminate of {fault}.fmu failed after the run: "
                   f"{how}"]
    assert np.array_equal(results.read_csv(out).data, reference.data[:11])
    none_left(marker)
