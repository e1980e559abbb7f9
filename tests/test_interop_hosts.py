"""The Sec. 4.1 loop of our three Python FMUs in third-party FMI hosts, compared with our master.

Hosts (each run in a subprocess by ``interop/hosts.py``):

- an FMU container of fmu-manipulation-toolbox simulated by fmpy.  In sequential mode it steps
  the FMUs one after the other in the configured order with the outputs just computed, i.e.
  Gauss-Seidel observer, controller, plant like our master: compared over the full 10 s.
  Its default (parallel) mode is Jacobi.
- fmpy's own multi-FMU runners: its container FMU (fmpy.container_fmu) steps every FMU, then
  updates all connections (Jacobi, in both of its modes); fmpy.ssp.simulation.simulate_ssp on
  our exported SSP is Jacobi too, with every connector starting at 0.0.
- libcosim (libcosimpy) and ecos (ecospy, in-process and with every FMU in its own proxyfmu
  process): fixed-step Jacobi only (every FMU reads the outputs of the previous communication
  point).  As the README says, Jacobi stepping breaks this loop (the observer is fed a u that
  is not the one applied; the error reaches the envelope at t = 0.084 s), so these hosts are
  compared with our master's ``"algorithm": "jacobi"`` run over the 80 steps before that.

Measured (h = 1 ms): container sequential vs master Gauss-Seidel 10 s: bit-identical; container
parallel vs master Jacobi: bit-identical; ecos (both modes) vs master Jacobi: max 8.9e-16
(ecos accumulates t += h, one ulp off k h in some steps); libcosim vs master Jacobi: relative
2.8e-12 of each column's range (its communication points are integer nanoseconds / 1e9, one ulp
off k h, amplified by the unstable Jacobi loop); libcosim stops at the same step as the master.
fmpy's container vs master Jacobi: bit-identical (it passes t_k = k h), and it fails at the same
step; it copies the connections only in initialisation mode, where our plants report the state
their parameters give, so from x(0) = 0 too it is bit-identical.
simulate_ssp vs master Jacobi from x(0) = (2, 1, 0): the plant's first step is bit-identical,
then the runs part (its controller's first step is fed x = 0 by the zero-initialised
connectors; max difference 1.9 of a column's range); from x(0) = 0, where the zero connectors
are the true initial outputs: max 8.9e-16 (it accumulates t += h, like ecos); it fails one step
after the master.
"""

import importlib.util
import json
import os
import shutil
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from master import cosim, results
from runs import SCENARIOS, cosim_run

ROOT = Path(__file__).resolve().parent.parent
HOSTS = ROOT / "interop" / "hosts.py"
CASE = SCENARIOS / "sec41_case_a.json"
JACOBI_HORIZON = 0.08  # 80 steps; Jacobi stepping leaves the envelope at t = 0.084 s

sys.path.insert(0, str(ROOT / "interop"))
import hosts  # noqa: E402

PACKAGES = {"libcosim": "libcosimpy", "ecos": "ecospy", "container": "fmu_manipulation_toolbox",
            "fmpy-container": "fmpy.container_fmu", "fmpy-ssp": "fmpy.ssp"}


def _require(host):
    """These hosts are test dependencies (PyPI wheels for linux x86_64): a missing one fails."""
    if sys.platform != "linux" or os.uname().machine != "x86_64":
        pytest.skip("the hosts' wheels and our FMUs' binaries here are linux64 only")
    module = PACKAGES.get(host) or PACKAGES[host.split("-")[0]]
    if importlib.util.find_spec(module) is None:
        pytest.fail(f"{module} is not installed: pip install -e '.[test]'")


def _run_host(host, tmp_path, scenario=CASE, stop=None, env=None):
    _require(host)
    out = tmp_path / f"{host}.csv"
    cmd = [sys.executable, str(HOSTS), host, str(scenario), "--output", str(out)]
    if stop is not None:
        cmd += ["--stop", str(stop)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600,
                          env={**os.environ, **(env or {})})
    return proc, (results.read_csv(out) if proc.returncode == 0 else None)


def _ok(proc, result):
    assert proc.returncode == 0 and result is not None, proc.stdout + proc.stderr
    return result


def _max_abs(a, b):
    assert a.names == b.names and a.data.shape == b.data.shape
    return np.max(np.abs(a.data[:, 1:] - b.data[:, 1:]))


def _max_rel(a, b):
    """Largest difference of a column relative to that column's largest magnitude."""
    scale = np.maximum(np.max(np.abs(b.data[:, 1:]), axis=0), 1e-300)
    return np.max(np.max(np.abs(a.data[:, 1:] - b.data[:, 1:]), axis=0) / scale)


@pytest.fixture(scope="module")
def master_jacobi(built_fmus):
    return cosim_run("sec41_case_a", algorithm="jacobi", stop=JACOBI_HORIZON)


@pytest.fixture(scope="module")
def master_gs_short(built_fmus):
    return cosim_run("sec41_case_a", stop=JACOBI_HORIZON)


# -- FMU container (fmu-manipulation-toolbox) + fmpy ----------------------------------------------

def test_sequential_container_is_gauss_seidel_bit_identical_over_10_s(built_fmus, tmp_path):
    proc, r = _run_host("container", tmp_path)
    r = _ok(proc, r)
    gs = cosim_run("sec41_case_a")
    assert _max_abs(r, gs) == 0.0
    assert np.max(np.abs(r.data[:, 0] - gs.data[:, 0])) < 1e-12  # fmpy's own time grid
    assert "Container use SEQUENTIAL mode" in proc.stdout + proc.stderr


def test_parallel_container_is_jacobi_bit_identical(built_fmus, tmp_path, master_jacobi,
                                                     master_gs_short):
    proc, r = _run_host("container-jacobi", tmp_path, stop=JACOBI_HORIZON)
    r = _ok(proc, r)
    assert _max_abs(r, master_jacobi) == 0.0
    assert _max_abs(r, master_gs_short) > 1.0  # and that is not Gauss-Seidel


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

def test_fmpy_container_is_jacobi_bit_identical(built_fmus, tmp_path, master_jacobi,
                                                 master_gs_short):
    """fmpy.container_fmu: every FMU steps, then every connection is copied (measured with its
    FMI-call log; also what its source does), at t_k = k h: bit-identical to our Jacobi run."""
    r = _ok(*_run_host("fmpy-container", tmp_path, stop=JACOBI_HORIZON))
    assert _max_abs(r, master_jacobi) == 0.0
    assert np.max(np.abs(r.data[:, 0] - master_jacobi.data[:, 0])) < 1e-12  # fmpy's grid
    assert _max_abs(r, master_gs_short) > 1.0  # and that is not Gauss-Seidel


def test_fmpy_container_fails_where_master_jacobi_fails(built_fmus, tmp_path):
    proc, _ = _run_host("fmpy-container", tmp_path, stop=0.2)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "container step from t = 0.084 failed" in proc.stderr, proc.stderr


def _zero_state(tmp_path):
    """Case (a) from x(0) = 0 (FMU paths absolute): the scenario file and its dict."""
    data = json.loads(CASE.read_text())
    for spec in data["components"].values():
        spec["fmu"] = str((SCENARIOS / spec["fmu"]).resolve())
    data["components"]["plant"]["parameters"].update(x1_0=0.0, x2_0=0.0)  # x3_0 is 0 already
    path = tmp_path / "zero_state.json"
    path.write_text(json.dumps(data))
    return path, data


def test_fmpy_container_reads_the_initial_outputs_in_initialisation_mode(built_fmus, tmp_path):
    """fmpy's container copies the connections once, in initialisation mode (before
    fmi2ExitInitializationMode), and not after it: our plants' outputs read there report the
    state their parameters give (x_i = x_i_0), so from x(0) = 0, away from the declared start
    values (2, 1, 0), it still agrees bit for bit with our Jacobi run from x(0) = 0 (before the
    FMUs computed their outputs in initialisation mode, its first u was -898, case (a)'s)."""
    from master import scenario

    path, data = _zero_state(tmp_path)
    stop = 0.05
    r = _ok(*_run_host("fmpy-container", tmp_path, scenario=path, stop=stop))
    data["experiment"]["stop"], data["algorithm"] = stop, "jacobi"
    ref = cosim.simulate(scenario.from_dict(data, base=tmp_path))
    u = r.names.index("controller.u")
    assert abs(ref.data[1, u]) < 1.0  # what a controller computes from x(0) = 0
    assert r.names == ref.names and r.data.shape == ref.data.shape
    assert np.array_equal(r.data[:, 1:], ref.data[:, 1:])


def test_fmpy_ssp_feeds_zeros_to_the_first_step(built_fmus, tmp_path, master_jacobi):
    """simulate_ssp starts every connector at 0.0: from x(0) = (2, 1, 0) its controller's first
    step is fed x = 0 (u = 0 where our Jacobi run has u = -898), so the loop runs one control
    step late and the (unstable) Jacobi runs part; the plant's first step is the same in both."""
    r = _ok(*_run_host("fmpy-ssp", tmp_path, stop=JACOBI_HORIZON))
    jac = master_jacobi.data[1:]  # fmpy.ssp has no row at the start time
    assert r.names == master_jacobi.names and r.data.shape == jac.shape
    assert np.max(np.abs(r.data[:, 0] - jac[:, 0])) < 1e-12
    plant = [i for i, n in enumerate(r.names) if n.startswith("plant.")]
    assert np.array_equal(r.data[0, plant], jac[0, plant])
    u = r.names.index("controller.u")
    assert r.data[0, u] == 0.0 and jac[0, u] < -800.0
    scale = np.max(np.abs(jac[:, 1:]), axis=0)
    assert np.max(np.max(np.abs(r.data[:, 1:] - jac[:, 1:]), axis=0) / scale) > 0.5  # 1.9


def test_fmpy_ssp_matches_master_jacobi_from_the_zero_state(built_fmus, tmp_path):
    """From x(0) = 0 every connected output starts at 0, i.e. at simulate_ssp's connector value:
    then it is our Jacobi run but for its accumulated time (t += h, one ulp off k h at some
    steps), with the SSD's inline parameters passed as its parameter_set."""
    from master import scenario

    path, data = _zero_state(tmp_path)
    r = _ok(*_run_host("fmpy-ssp", tmp_path, scenario=path, stop=JACOBI_HORIZON))
    data["experiment"]["stop"] = JACOBI_HORIZON
    ref = {}
    for algorithm in ("jacobi", "gauss-seidel"):
        data["algorithm"] = algorithm
        ref[algorithm] = cosim.simulate(scenario.from_dict(data, base=tmp_path)).data[1:]
    assert ref["jacobi"].shape == r.data.shape
    assert np.max(np.abs(r.data[:, 1:] - ref["jacobi"][:, 1:])) < 1e-12  # measured 8.9e-16
    assert np.max(np.abs(r.data[:, 1:] - ref["gauss-seidel"][:, 1:])) > 1.0


def test_fmpy_ssp_fails_one_step_after_master_jacobi(built_fmus, tmp_path):
    proc, _ = _run_host("fmpy-ssp", tmp_path, stop=0.2)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "controller's step from t = 0.085 failed" in proc.stderr, proc.stderr


# -- libcosim and ecos: Jacobi --------------------------------------------------------------------

def test_libcosim_matches_master_jacobi(built_fmus, tmp_path, master_jacobi, master_gs_short):
    r = _ok(*_run_host("libcosim", tmp_path, stop=JACOBI_HORIZON))
    assert _max_rel(r, master_jacobi) < 1e-10  # measured 2.8e-12
    assert _max_abs(r, master_gs_short) > 1.0


def test_libcosim_fails_where_master_jacobi_fails(built_fmus, tmp_path):
    proc, _ = _run_host("libcosim", tmp_path, stop=0.2)
    assert proc.returncode == 1
    assert "libcosim step 85 (t = 0.084) failed" in proc.stderr, proc.stderr
    assert "EnvelopeViolation" in proc.stdout + proc.stderr
    with pytest.raises(cosim.SimulationError, match=r"controller.*t = 0\.084.*envelope"):
        cosim_run("sec41_case_a", algorithm="jacobi", stop=0.2)


@pytest.mark.parametrize("host", ["ecos", "ecos-proxy"])
def test_ecos_matches_master_jacobi(built_fmus, tmp_path, master_jacobi, master_gs_short, host):
    """ecos-proxy runs every FMU in a proxyfmu process: a non-Python host process, which needs
    libpython preloaded (hosts.py puts it in LD_PRELOAD)."""
    r = _ok(*_run_host(host, tmp_path, stop=JACOBI_HORIZON))
    assert _max_abs(r, master_jacobi) < 1e-12  # measured 8.9e-16
    assert _max_abs(r, master_gs_short) > 1.0


def test_ecos_proxy_needs_libpython(built_fmus, tmp_path):
    """Without the preload the proxyfmu processes cannot load a pythonfmu FMU."""
    proc, _ = _run_host("ecos-proxy", tmp_path, stop=0.01, env={"GPTC_HOST_NO_PRELOAD": "1"})
    assert proc.returncode != 0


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
    import ecospy

    exe = tmp_path_factory.mktemp("ecos_cli") / "ecos"
    shutil.copy2(Path(ecospy.__file__).parent / "binaries" / "ecos", exe)
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    return exe


def _ecos_simulate(exe, fmu, cwd, preload):
    env = hosts.host_env() if preload else {k: v for k, v in os.environ.items()
                                            if k != "LD_PRELOAD"}
    cwd.mkdir()
    proc = subprocess.run([str(exe), "simulate", "--path", str(fmu), "--stopTime", "1",
                           "--stepSize", "0.001", "--noParallel"], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)
    csv = cwd / f"{Path(fmu).stem}.csv"
    if proc.returncode != 0 or not csv.is_file():
        return proc, None
    with open(csv) as f:
        names = [n.strip() for n in f.readline().split(",")]
    data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
    return proc, {n.split("::")[-1].split("[")[0]: data[:, i] for i, n in enumerate(names)}


def test_python_fmu_in_the_ecos_command_line_with_libpython_preloaded(built_fmus, ecos_cli,
                                                                      tmp_path):
    proc, r = _ecos_simulate(ecos_cli, built_fmus / "ChainPlant.fmu", tmp_path / "run", True)
    assert r is not None, proc.stdout + proc.stderr
    t = r["time"]
    assert t[-1] == pytest.approx(0.999)
    assert np.max(np.abs(r["x1"] - (1 + t + t ** 2 / 2 + np.cos(t)))) < 2e-6  # CSV: 6 decimals


def test_python_fmu_in_the_ecos_command_line_without_libpython_fails(built_fmus, ecos_cli,
                                                                     tmp_path):
    proc, r = _ecos_simulate(ecos_cli, built_fmus / "ChainPlant.fmu", tmp_path / "run", False)
    assert r is None and proc.returncode != 0  # measured: a segmentation fault (-11)


def test_c_plant_in_the_ecos_command_line_needs_no_python(ecos_cli, tmp_path):
    sys.path.insert(0, str(ROOT / "cplant_fmu"))
    import build_cplant

    fmu = build_cplant.build(tmp_path / "fmu")
    proc, r = _ecos_simulate(ecos_cli, fmu, tmp_path / "run", False)
    assert r is not None, proc.stdout + proc.stderr
    t = r["time"]
    assert np.max(np.abs(r["x1"] - (1 + t + t ** 2 / 2 + np.cos(t)))) < 2e-6


def test_c_plant_with_the_python_blocks_in_ecos_proxy_processes(built_fmus, master_jacobi,
                                                                  tmp_path):
    """The native plant next to the Python observer and controller, each in its own process
    (measured: the same 8.9e-16 from master Jacobi as with the Python plant)."""
    sys.path.insert(0, str(ROOT / "cplant_fmu"))
    import build_cplant

    data = json.loads((SCENARIOS / "sec41_case_a_cplant.json").read_text())
    for spec in data["components"].values():
        spec["fmu"] = str((SCENARIOS / spec["fmu"]).resolve())
    data["components"]["plant"]["fmu"] = str(build_cplant.build(tmp_path / "fmu"))
    path = tmp_path / "cplant.json"
    path.write_text(json.dumps(data))
    r = _ok(*_run_host("ecos-proxy", tmp_path, scenario=path, stop=JACOBI_HORIZON))
    assert _max_abs(r, master_jacobi) < 1e-12
