"""The Sec. 4.1 loop and the Sec. 4.2 aircraft of our Python FMUs in third-party FMI hosts,
the chain and the aircraft over their first 6 s (twice T = 3 s: the convergence and the settled
loop; our own master checks the full 10 s and 20 s, tests/gptc_studies/test_paper_claims.py and
tests/gptc/test_aircraft.py), the aircraft in every host but ecos-proxy (the chain runs there),
compared with our master and checked against the paper's claims.

Hosts (each run in a subprocess by ``gptc hosts``, which derives the blocks' timing
parameters for the host's stepping, master/timing_rules.py):

- an FMU container of fmu-manipulation-toolbox simulated by fmpy.  In sequential mode it steps
  the FMUs one after the other in the configured order with the outputs just computed, i.e.
  Gauss-Seidel like our master; its default (parallel) mode is Jacobi.
- fmpy's own multi-FMU runners: its container FMU (fmpy.container_fmu) steps every FMU, then
  updates all connections (Jacobi, in both of its modes); fmpy.ssp.simulation.simulate_ssp on
  our exported SSP is Jacobi too, with every connector starting at 0.0.
- libcosim (libcosimpy) and ecos (ecospy, in-process and with every FMU in its own proxyfmu
  process): fixed-step Jacobi only (every FMU reads the outputs of the previous communication
  point).

Every Jacobi host is compared with our master's ``"algorithm": "jacobi"`` run, the sequential
container with our Gauss-Seidel run.  Measured (h = 1 ms): both containers and fmpy's container
bit-identical; libcosim within 1.2e-11 (chain) / 5.3e-10 (aircraft, 7.7e-12 of a column's range)
(its communication points are integer nanoseconds / 1e9, one ulp off k h at some steps); ecos,
in-process and proxy, within 1.5e-11 / 6.7e-11 (it accumulates t += h); simulate_ssp feeds 0.0
to the first step (the controller's first step sees x = 0, so the runs part, and the claims
still hold for the chain; for the aircraft an attitude of 0 is 15 deg from the alpha command,
outside rho0 = 5 deg, and the run stops at t = 0).

The loops with every block native (scenarios/*_native.json: fmus/native/, fmus/CChainPlant.fmu)
give each host's results of the Python blocks bit for bit (the chain in three hosts in the
README's command, about 1 s of CPU each; the other hosts and the aircraft slow).

The aircraft's runs in the hosts (about 25 s of CPU) are marked slow: CI runs them (``pytest -m
slow``), the README's test command runs the chain in every host.
"""

import importlib.util
import json
import os
import shutil
import stat
import subprocess
import sys
import types
import zipfile
from pathlib import Path

import numpy as np
import pytest

from claims import aircraft_claims, chain_claims
from master import results
from runs import SCENARIOS, cosim_run
import shared

ROOT = Path(__file__).resolve().parents[2]
HOSTS = ["-m", "gptc_studies", "hosts"]
CASE = SCENARIOS / "sec41_case_a.json"
AIRCRAFT = SCENARIOS / "sec42_aircraft.json"

from gptc_studies.interop import hosts
from gptc_studies.interop import native_deps  # noqa: E402

PACKAGES = {"libcosim": "libcosimpy", "ecos": "ecospy", "container": "fmu_manipulation_toolbox",
            "fmpy-container": "fmpy.container_fmu", "fmpy-ssp": "fmpy.ssp"}
JACOBI_HOSTS = ["container-jacobi", "fmpy-container", "libcosim", "ecos", "ecos-proxy",
                "fmpy-ssp"]
# max |difference| from our master's run of the same stepping, all recorded columns, measured
# (chain, aircraft): see the module docstring
AGREEMENT = {"container": (0.0, 0.0), "container-jacobi": (0.0, 0.0),
             "fmpy-container": (0.0, 0.0), "libcosim": (1e-10, 5e-9), "ecos": (1e-10, 1e-9),
             "ecos-proxy": (1e-10, 1e-9)}
#: hosts that set no input in initialisation mode (fmu-manipulation-toolbox's containers): the
#: outputs a block computes from its inputs at fmi2ExitInitializationMode (a controller's delta1
#: and e1 of the first sample) are those of the start inputs in their row 0; every later row,
#: and every other output of row 0, is as in our master (which propagates the connections
#: before it leaves initialisation mode)
NO_INPUTS_AT_INIT = {"container", "container-jacobi"}
INIT_FROM_INPUTS = (".delta1", ".e1")


def _require(host):
    """These hosts are test dependencies (PyPI wheels for linux x86_64): a missing one fails."""
    if sys.platform != "linux" or os.uname().machine != "x86_64":
        pytest.skip("the hosts' wheels and our FMUs' binaries here are linux64 only")
    module = PACKAGES.get(host) or PACKAGES[host.split("-")[0]]
    if importlib.util.find_spec(module) is None:
        pytest.fail(f"{module} is not installed: pip install -e '.[test]'")


#: the hosts of the aircraft: each one that can run it but ecos-proxy (8 proxy processes; the
#: chain runs there, the aircraft in ecos in-process, and our master runs isolated FMUs itself)
AIRCRAFT_HOSTS = ["container", *[h for h in JACOBI_HOSTS if h not in ("fmpy-ssp", "ecos-proxy")]]
#: the horizon of each scenario in the hosts
HOST_STOP = {"sec41_case_a": 6.0, "sec42_aircraft": 6.0, "sec41_case_a_native": 6.0,
             "sec42_aircraft_native": 6.0}
#: the hosts whose native chain run is in the README's test command (about 1 s of CPU each; the
#: other hosts' and the aircraft are slow)
NATIVE_QUICK = {"container", "libcosim", "fmpy-container"}


def _run_host(host, tmp_path, scenario=CASE, stop=None, env=None):
    _require(host)
    out = tmp_path / f"{host}.csv"
    cmd = [sys.executable, *HOSTS, host, str(scenario), "--output", str(out)]
    if stop is not None:
        cmd += ["--stop", str(stop)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900,
                          env={**os.environ, **(env or {})})
    return proc, (results.read_csv(out) if proc.returncode == 0 else None)


def _ok(proc, result):
    assert proc.returncode == 0 and result is not None, proc.stdout + proc.stderr
    return result


def _max_abs(a, b):
    assert a.names == b.names and a.data.shape == b.data.shape
    return np.max(np.abs(a.data[:, 1:] - b.data[:, 1:]))


def _head(ref, r):
    """The first rows of ref, as many as r has."""
    return results.Result(ref.names, ref.data[:r.data.shape[0]])


@pytest.fixture(scope="module")
def master_jacobi(built_fmus):
    return cosim_run("sec41_case_a", algorithm="jacobi")


@pytest.fixture(scope="module")
def host_runs(built_fmus):
    """Each host's run of a scenario over HOST_STOP, made once per session and shared by the
    test processes (tests/shared.py): {(host, name): (proc, result)} (proc: its returncode,
    stdout and stderr)."""
    cache = {}

    def make(host, name, folder):
        proc, _ = _run_host(host, folder, scenario=SCENARIOS / f"{name}.json",
                            stop=HOST_STOP[name])
        (folder / "proc.json").write_text(json.dumps(
            {"returncode": proc.returncode, "stdout": proc.stdout, "stderr": proc.stderr}))

    def run(host, name):
        if (host, name) not in cache:
            _require(host)
            folder = shared.folder(f"host_run:{host}:{name}:{HOST_STOP[name]}",
                                   lambda f: make(host, name, f))
            proc = types.SimpleNamespace(**json.loads((folder / "proc.json").read_text()))
            cache[(host, name)] = (proc, results.read_csv(folder / f"{host}.csv")
                                   if proc.returncode == 0 else None)
        return cache[(host, name)]
    return run


# -- every host over HOST_STOP: agreement with our master, the paper's claims -------------------

def _chain_host(host):
    """The chain's run in ``host``, slow (CI only) for the hosts whose run costs several
    seconds (ecos-proxy: a process per FMU; fmpy's SSP runner)."""
    return pytest.param(host, marks=pytest.mark.slow) if host in SLOW_HOSTS else host


#: the chain's hosts whose runs take 3-8 s here: CI runs them (pytest -m slow)
SLOW_HOSTS = ("ecos-proxy", "fmpy-ssp")


@pytest.mark.parametrize("host, name", [
    *[pytest.param(h, "sec41_case_a", marks=pytest.mark.slow if h in SLOW_HOSTS else ())
      for h in ["container", *JACOBI_HOSTS] if h != "fmpy-ssp"],
    *[pytest.param(h, "sec42_aircraft", marks=pytest.mark.slow) for h in AIRCRAFT_HOSTS]])
def test_host_agrees_with_our_master_of_the_same_stepping(host_runs, host, name):
    r = _ok(*host_runs(host, name))
    ref = _head(cosim_run(name, algorithm=hosts.HOST_ALGORITHM[host]), r)
    assert r.data[-1, 0] == pytest.approx(HOST_STOP[name])
    assert np.max(np.abs(r.data[:, 0] - ref.data[:, 0])) < 1e-9  # the same grid of times
    bound = AGREEMENT[host][name == "sec42_aircraft"]
    if host in NO_INPUTS_AT_INIT:
        first = [j for j, n in enumerate(r.names[1:], 1) if not n.endswith(INIT_FROM_INPUTS)]
        assert np.max(np.abs(r.data[0, first] - ref.data[0, first])) <= bound
        diff = _max_abs(*(results.Result(x.names, x.data[1:]) for x in (r, ref)))
    else:
        diff = _max_abs(r, ref)
    assert diff <= bound, diff
    if host != "container":  # and that is not our Gauss-Seidel run
        assert _max_abs(r, _head(cosim_run(name), r)) > 1e-6


@pytest.mark.parametrize("host", [_chain_host(h) for h in ["container", *JACOBI_HOSTS]])
def test_the_paper_claims_hold_in_every_host_chain(host_runs, host):
    """Inside rho at every step, inside rhoT from T, residual and observer error after T1 with
    the bounds of our own runs (tests/claims.py; measured in every Jacobi host: max |x1|/rho
    0.452, residual 7.6e-10, observer error 1.5e-3)."""
    r = _ok(*host_runs(host, "sec41_case_a"))
    chain_claims(r, hosts.HOST_ALGORITHM[host] or "gauss-seidel")


@pytest.mark.slow
@pytest.mark.parametrize("host", AIRCRAFT_HOSTS)
def test_the_paper_claims_hold_in_every_host_aircraft(host_runs, host):
    r = _ok(*host_runs(host, "sec42_aircraft"))
    aircraft_claims(r, hosts.HOST_ALGORITHM[host] or "gauss-seidel")


@pytest.mark.parametrize("host, name", [
    *[pytest.param(h, "sec41_case_a", marks=() if h in NATIVE_QUICK else pytest.mark.slow)
      for h in ["container", *JACOBI_HOSTS]],
    *[pytest.param(h, "sec42_aircraft", marks=pytest.mark.slow)
      for h in [*AIRCRAFT_HOSTS, "fmpy-ssp"]]])
def test_the_native_blocks_give_the_python_blocks_results_in_every_host(host_runs, host, name):
    """The scenario with every block native (fmus/native/, fmus/CChainPlant.fmu) runs in each
    host as it is and gives that host's run of the Python FMUs bit for bit (measured over the
    full 10 s and 20 s too, docs/interop.md); fmpy-ssp's start from connectors at 0.0 fails the
    native aircraft at t = 0 with the Python one's message."""
    python, native = host_runs(host, name), host_runs(host, f"{name}_native")
    if host == "fmpy-ssp" and name == "sec42_aircraft":
        assert python[0].returncode == native[0].returncode == 1
        said = [proc.stdout + proc.stderr for proc in (python[0], native[0])]
        assert "|Delta1| = 15 reached the envelope" in said[1] and said[1] == said[0]
        return
    r = _ok(*native)
    assert r.names == _ok(*python).names and np.array_equal(r.data, python[1].data)


def test_fmpy_ssp_cannot_start_the_aircraft(host_runs):
    """simulate_ssp starts every connector at 0.0: its controllers' first step sees an attitude
    of 0, 15 deg from the alpha command, outside rho0 = 5 deg: a clear error at t = 0."""
    proc, _ = host_runs("fmpy-ssp", "sec42_aircraft")
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "ctl_alpha's step from t = 0 failed" in proc.stderr, proc.stderr
    assert "|Delta1| = 15 reached the envelope" in proc.stdout + proc.stderr


def test_jacobi_hosts_fail_cleanly_without_the_delay_compensation(built_fmus, tmp_path):
    """With delay_steps = u_delay = 0 set in the scenario (the Gauss-Seidel values) a Jacobi
    host loses the loop where our master does (step 85, t = 0.084 s) and says so."""
    data = json.loads(CASE.read_text())
    for spec in data["components"].values():
        spec["fmu"] = str((SCENARIOS / spec["fmu"]).resolve())
    data["components"]["controller"]["parameters"]["delay_steps"] = 0
    data["components"]["observer"]["parameters"]["u_delay"] = 0
    path = tmp_path / "uncompensated.json"
    path.write_text(json.dumps(data))
    proc, _ = _run_host("libcosim", tmp_path, scenario=path, stop=0.2)
    assert proc.returncode == 1
    assert "libcosim step 85 (t = 0.084) failed" in proc.stderr, proc.stderr
    assert "EnvelopeViolation" in proc.stdout + proc.stderr
    proc, _ = _run_host("fmpy-container", tmp_path, scenario=path, stop=0.2)
    assert proc.returncode == 1 and "container step from t = 0.084 failed" in proc.stderr


# -- FMU container (fmu-manipulation-toolbox) -------------------------------------------------

def test_container_modes_are_what_they_say(host_runs):
    for host, mode in (("container", "SEQUENTIAL"), ("container-jacobi", "PARALLEL")):
        proc = host_runs(host, "sec41_case_a")[0]
        assert f"Container use {mode} mode" in proc.stdout + proc.stderr, host


def test_container_reports_the_loop_of_links_whatever_the_dependencies(built_fmus, tmp_path):
    """fmucontainer orders the initialisation by the graph of links and ignores the
    ModelStructure: it warns about the loop with dependencies="" as without."""
    _require("container")
    sc = hosts.load(CASE, stop=0.01)
    _, log = hosts.build_container(sc, tmp_path / "ours")
    assert "Loop of links through the embedded FMU 'observer_fmu.fmu'" in log, log
    for comp in sc.components.values():
        comp.fmu = _strip_dependencies(comp.fmu, tmp_path / "nodep")
    _, log = hosts.build_container(sc, tmp_path / "stripped")
    assert "Loop of links through the embedded FMU 'observer_fmu.fmu'" in log, log


# -- fmpy's own multi-FMU runners: its container FMU and fmpy.ssp (both Jacobi) --------------------

#: case (a) from x(0) = 0 (x3_0 is 0 already)
ZERO_STATE = (("plant", "x1_0", 0.0), ("plant", "x2_0", 0.0))


def _zero_state(tmp_path):
    """Case (a) from x(0) = 0 (FMU paths absolute): the scenario file."""
    data = json.loads(CASE.read_text())
    for spec in data["components"].values():
        spec["fmu"] = str((SCENARIOS / spec["fmu"]).resolve())
    for component, parameter, value in ZERO_STATE:
        data["components"][component]["parameters"][parameter] = value
    path = tmp_path / "zero_state.json"
    path.write_text(json.dumps(data))
    return path


@pytest.mark.slow  # (6 s: CI runs it)
def test_fmpy_container_reads_the_initial_outputs_in_initialisation_mode(built_fmus, tmp_path):
    """fmpy's container copies the connections once, in initialisation mode (before
    fmi2ExitInitializationMode), and not after it: our plants' outputs read there report the
    state their parameters give (x_i = x_i_0), so from x(0) = 0, away from the declared start
    values (2, 1, 0), it still agrees bit for bit with our Jacobi run from x(0) = 0."""
    r = _ok(*_run_host("fmpy-container", tmp_path, scenario=_zero_state(tmp_path)))
    ref = cosim_run("sec41_case_a", algorithm="jacobi", parameters=ZERO_STATE)
    assert r.names == ref.names and r.data.shape == ref.data.shape
    assert np.array_equal(r.data[:, 1:], ref.data[:, 1:])


def test_fmpy_ssp_feeds_zeros_to_the_first_step(host_runs, master_jacobi):
    """simulate_ssp starts every connector at 0.0: from x(0) = (2, 1, 0) its controller's first
    step is fed x = 0, so its first control differs from our Jacobi run's and the runs part
    (the claims hold all the same, above); the plant's first step is the same in both."""
    r = _ok(*host_runs("fmpy-ssp", "sec41_case_a"))
    jac = master_jacobi.data[1:]  # fmpy.ssp has no row at the start time
    n = min(len(jac), r.data.shape[0])
    assert r.names == master_jacobi.names
    assert np.max(np.abs(r.data[:n, 0] - jac[:n, 0])) < 1e-9
    plant = [i for i, name in enumerate(r.names) if name.startswith("plant.")]
    assert np.array_equal(r.data[0, plant], jac[0, plant])
    u = r.names.index("controller.u")
    assert r.data[1, u] != jac[1, u]
    assert np.max(np.abs(r.data[:n, 1:] - jac[:n, 1:])) > 1e-3


@pytest.mark.slow  # (5 s: CI runs it)
def test_fmpy_ssp_matches_master_jacobi_from_the_zero_state(built_fmus, tmp_path):
    """From x(0) = 0 every connected output starts at 0, i.e. at simulate_ssp's connector value:
    then it is our Jacobi run but for its accumulated time (t += h, one ulp off k h at some
    steps), with the SSD's inline parameters passed as its parameter_set."""
    r = _ok(*_run_host("fmpy-ssp", tmp_path, scenario=_zero_state(tmp_path)))
    ref = {algorithm: cosim_run("sec41_case_a", algorithm=algorithm,
                                parameters=ZERO_STATE).data[1:]
           for algorithm in ("jacobi", "gauss-seidel")}
    n = min(len(ref["jacobi"]), r.data.shape[0])
    assert n >= 9999
    assert np.max(np.abs(r.data[:n, 1:] - ref["jacobi"][:n, 1:])) < 1e-9
    assert np.max(np.abs(r.data[:n, 1:] - ref["gauss-seidel"][:n, 1:])) > 1e-6


# -- ecos --------------------------------------------------------------------------------------

def test_ecos_proxy_needs_no_libpython_preload(built_fmus, tmp_path, master_jacobi):
    """The proxyfmu processes (not Python) load our FMUs as they are: no LD_PRELOAD, no
    PYTHONPATH (an empty value is none).  Before the front library they could not: ecos
    reported "Unable to create/bind proxyfmu process!"."""
    proc, r = _run_host("ecos-proxy", tmp_path, stop=0.01,
                        env={"LD_PRELOAD": "", "PYTHONPATH": ""})
    r = _ok(proc, r)
    assert r.data.shape[0] == 11
    assert _max_abs(r, _head(master_jacobi, r)) < 1e-12


# -- algebraic loops ------------------------------------------------------------------------------

def _strip_dependencies(fmu, folder):
    """A copy of the FMU whose outputs have no dependencies attribute (i.e. depend on every
    input, for a host that reads it)."""
    folder.mkdir(exist_ok=True)
    out = folder / fmu.name
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                assert b' dependencies=""' in data
                data = data.replace(b' dependencies=""', b"")
            dst.writestr(item, data)
    return out


def _scenario_with(sc, path):
    data = json.loads(CASE.read_text())
    for name, comp in sc.components.items():
        data["components"][name]["fmu"] = str(comp.fmu)
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize("host", ["libcosim", "ecos"])
def test_no_algebraic_loop_is_reported_with_or_without_dependencies(built_fmus, tmp_path, host):
    """Measured with debug logging: neither host reads the ModelStructure dependencies for loop
    detection; the loop runs the same (bit-identical) with dependencies="" and without."""
    sc = hosts.load(CASE, stop=0.01)
    ours = _scenario_with(sc, tmp_path / "ours.json")
    for comp in sc.components.values():
        comp.fmu = _strip_dependencies(comp.fmu, tmp_path / "nodep")
    stripped = _scenario_with(sc, tmp_path / "stripped.json")
    runs = {}
    for label, path in (("ours", ours), ("stripped", stripped)):
        (tmp_path / label).mkdir()
        proc, r = _run_host(host, tmp_path / label, scenario=path, stop=0.01,
                            env={"GPTC_HOST_DEBUG": "1"})
        runs[label] = _ok(proc, r)
        log = (proc.stdout + proc.stderr).replace(str(tmp_path), "<tmp>").lower()
        assert "debug" in log  # debug logging was on
        assert "algebraic" not in log and "loop" not in log, log
    assert _max_abs(runs["ours"], runs["stripped"]) == 0.0


# -- a non-Python host process: the ecos command line ----------------------------------------------

@pytest.fixture(scope="module")
def ecos_cli(tmp_path_factory):
    """An executable copy of the ecos command-line program that ecospy ships (its wheel installs
    it without the execute bit)."""
    _require("ecos")
    ecospy = native_deps.import_ecospy()  # libtbb.so.12 from the tbb wheel first

    exe = tmp_path_factory.mktemp("ecos_cli") / "ecos"
    shutil.copy2(Path(ecospy.__file__).parent / "binaries" / "ecos", exe)
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    return exe


def _ecos_simulate(exe, fmu, cwd, extra_env=None, options=()):
    """``ecos simulate`` of one FMU over 1 s, with neither LD_PRELOAD nor PYTHONPATH."""
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH")}
    env.update(extra_env or {})
    env = native_deps.native_env(env)  # the ecos executable needs libtbb.so.12
    cwd.mkdir()
    proc = subprocess.run([str(exe), "simulate", "--path", str(fmu), "--stopTime", "1",
                           "--stepSize", "0.001", "--noParallel", *options], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)
    csv = cwd / f"{Path(fmu).stem}.csv"
    if proc.returncode != 0 or not csv.is_file():
        return proc, None
    with open(csv) as f:
        names = [n.strip() for n in f.readline().split(",")]
    data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
    return proc, {n.split("::")[-1].split("[")[0]: data[:, i] for i, n in enumerate(names)}


def test_python_fmu_in_the_ecos_command_line_without_preload(built_fmus, ecos_cli, tmp_path):
    """The ecos executable (C++, not Python) loads the Python FMU as it is: its front library
    loads libpython (before it, this was a segmentation fault without LD_PRELOAD)."""
    proc, r = _ecos_simulate(ecos_cli, built_fmus / "ChainPlant.fmu", tmp_path / "run")
    assert r is not None, proc.stdout + proc.stderr
    t = r["time"]
    assert t[-1] == pytest.approx(0.999)
    assert np.max(np.abs(r["x1"] - (1 + t + t ** 2 / 2 + np.cos(t)))) < 2e-6  # CSV: 6 decimals


def test_python_fmu_in_the_ecos_command_line_says_when_libpython_is_missing(built_fmus, ecos_cli,
                                                                           tmp_path):
    """With the libpython it loads made missing (GPTC_LIBPYTHON), fmi2Instantiate returns NULL
    after one message naming what it tried, which ecos shows in its debug log.  (ecos 0.7.2
    itself carries on: it exits 0 and writes a CSV of zeros; measured.)"""
    proc, _ = _ecos_simulate(ecos_cli, built_fmus / "ChainPlant.fmu", tmp_path / "run",
                             {"GPTC_LIBPYTHON": str(tmp_path / "no" / "libpython3.so")},
                             ("--logLevel", "debug"))
    assert proc.returncode >= 0  # no crash
    lines = [ln for ln in (proc.stdout + proc.stderr).splitlines() if "cannot load libpython" in ln]
    assert len(lines) == 1 and str(tmp_path / "no" / "libpython3.so") in lines[0], proc.stdout


def test_c_plant_in_the_ecos_command_line_needs_no_python(ecos_cli, tmp_path):
    from cplant_fmu import build_cplant

    fmu = build_cplant.build(tmp_path / "fmu")
    proc, r = _ecos_simulate(ecos_cli, fmu, tmp_path / "run")
    assert r is not None, proc.stdout + proc.stderr
    t = r["time"]
    assert np.max(np.abs(r["x1"] - (1 + t + t ** 2 / 2 + np.cos(t)))) < 2e-6


def test_c_plant_with_the_python_blocks_in_ecos_proxy_processes(built_fmus, master_jacobi,
                                                                  tmp_path):
    """The native plant next to the Python observer and controller, each in its own process
    (measured: 8.0e-12 from master Jacobi over 80 steps, ecos' t += h, as with the Python
    plant)."""
    from cplant_fmu import build_cplant

    data = json.loads((SCENARIOS / "sec41_case_a_cplant.json").read_text())
    for spec in data["components"].values():
        spec["fmu"] = str((SCENARIOS / spec["fmu"]).resolve())
    data["components"]["plant"]["fmu"] = str(build_cplant.build(tmp_path / "fmu"))
    path = tmp_path / "cplant.json"
    path.write_text(json.dumps(data))
    r = _ok(*_run_host("ecos-proxy", tmp_path, scenario=path, stop=0.08))
    assert _max_abs(r, _head(master_jacobi, r)) < AGREEMENT["ecos-proxy"][0]
