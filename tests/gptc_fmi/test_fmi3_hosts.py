"""The FMI 3.0 FMUs (fmus/fmi3/) in third-party hosts (issue 22, item 4), without LD_PRELOAD.

- fmpy's command line: ``python -m fmpy validate`` finds no problem in any of them, and
  ``python -m fmpy simulate`` writes what fmpy's simulate_fmu computes in this process (to the
  printed digits);
- fmusim, the Reference FMUs' simulator (``fmusim`` on PATH; docs/interop.md builds it from
  modelica/Reference-FMUs v0.0.39, its last release with fmusim): every FMI 3.0 FMU with its
  defaults gives fmpy's results to fmusim's 16 printed digits (relative 1e-15; measured 5.6e-16
  for the FMI 2.0 FMUs, whose runs this test also compares); the C FMI 3.0 test FMU
  (tests/fmi3_fmus.py: a structural n, arrays) integrates exactly in it;
- OMSimulator 3.0 (``OMSimulator`` on PATH): the Sec. 4.1 loop with the FMI 3.0 observer (its
  variables all scalars) and the FMI 2.0 controller and plant gives our master's Jacobi run
  (1e-9, the bound of the FMI 2.0 loop in tests/gptc_studies/test_interop_omsimulator.py); an
  FMI 3.0 array it transfers as one value (fmi3SetFloat64(vr, 1, &value, 1) in its
  ComponentFMU3CS.cpp), which the FMU refuses: the FMI 3.0 chain loop (arrays of n) cannot run
  there, shown with the C test FMU.

A host that is not on PATH skips its tests with the reason.  Where an FMU's binary is
pythonfmu3's own, which needs a libpython already in the host process (``ldd -r`` lists
undefined ``_Py*`` symbols; the FMI 3.0 front library replaces it), a C host cannot load it:
that run is an expected failure naming the host's message.
"""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np
import pytest
from fmpy import simulate_fmu

import fmi3_fmus
from gptc_studies.build import BLOCKS
from gptc_studies.interop import hosts
from master import cosim, scenario

ROOT = Path(__file__).resolve().parents[2]
FMI3 = ROOT / "fmus" / "fmi3"
NAMES = [b.name for b in BLOCKS]
RTOL = 1e-15  # fmusim prints 16 significant digits (%.16g): measured 5.6e-16


def fmusim() -> Optional[str]:
    """The fmusim executable on PATH, or None."""
    return shutil.which("fmusim")


needs_fmusim = pytest.mark.skipif(fmusim() is None, reason="fmusim (the Reference FMUs' "
                                  "simulator) is not on PATH (docs/interop.md builds it)")
needs_oms = pytest.mark.skipif(hosts.omsimulator() is None, reason="OMSimulator is not on PATH "
                               "(see ../shared/tools/build_omsimulator.sh)")


def needs_libpython(fmu: Path, tmp_path: Path) -> List[str]:
    """The undefined ``_Py*``/``Py*`` symbols of the FMU's Linux binaries (``ldd -r``): non-empty
    when the binary needs a libpython in the host process (pythonfmu3's)."""
    missing = []
    with zipfile.ZipFile(fmu) as z:
        for name in z.namelist():
            if name.startswith("binaries/") and name.endswith(".so") and "linux" in name:
                lib = tmp_path / Path(name).name
                lib.write_bytes(z.read(name))
                out = subprocess.run(["ldd", "-r", str(lib)], capture_output=True, text=True)
                missing += [ln.split()[2] for ln in (out.stdout + out.stderr).splitlines()
                            if ln.startswith("undefined symbol: ") and "Py" in ln.split()[2]]
    return missing


def expect_loadable(fmu: Path, tmp_path: Path, said: str) -> None:
    """An expected failure when the host (which ``said`` what it said) could not load the FMU
    because its binary is pythonfmu3's."""
    missing = needs_libpython(fmu, tmp_path)
    if missing:
        pytest.xfail(f"{fmu.name}: its binary needs a libpython in the host process (undefined "
                     f"{missing[0]} and {len(missing) - 1} more; the FMI 3.0 front library is "
                     f"not in it): {said.strip()[-300:]}")


def read_csv(path: Path) -> Dict[str, np.ndarray]:
    """fmusim's or fmpy's output CSV: the columns by name, each rows x values (an FMI 3.0
    array's elements are one cell, separated by spaces)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names = rows[0]
    return {name: np.array([[float(v) for v in row[i].split()] for row in rows[1:]])
            for i, name in enumerate(names)}


def run_fmusim(fmu: Path, tmp_path: Path, *args: str) -> Tuple[subprocess.CompletedProcess,
                                                               Path]:
    out = tmp_path / f"{fmu.stem}_fmusim.csv"
    proc = subprocess.run([fmusim(), "--interface-type", "cs", *args, "--output-file", str(out),
                           str(fmu)], capture_output=True, text=True, timeout=600)
    return proc, out


def check_fmusim_equals_fmpy(fmu: Path, tmp_path: Path) -> None:
    """fmusim with the FMU's defaults, against fmpy's simulate_fmu on fmusim's time grid."""
    proc, out = run_fmusim(fmu, tmp_path)
    if proc.returncode != 0:
        expect_loadable(fmu, tmp_path, proc.stdout + proc.stderr)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    got = read_csv(out)
    t = got["time"][:, 0]
    ref = simulate_fmu(str(fmu), fmi_type="CoSimulation", output_interval=t[1] - t[0],
                       stop_time=t[-1], output=[n for n in got if n != "time"])
    assert len(ref) == len(t) and len(t) > 100
    for name, values in got.items():
        np.testing.assert_allclose(values, np.asarray(ref[name]).reshape(len(t), -1),
                                   rtol=RTOL, atol=0, err_msg=f"{fmu.name}: {name}")


# -- fmpy's command line -------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_fmpy_validate_and_simulate_on_the_command_line(built_fmus, tmp_path, name):
    fmu = FMI3 / f"{name}.fmu"
    fmpy = [sys.executable, "-m", "fmpy"]
    proc = subprocess.run([*fmpy, "validate", str(fmu)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0 and "No problems found" in proc.stdout, proc.stdout + proc.stderr
    out = tmp_path / "out.csv"
    proc = subprocess.run([*fmpy, "simulate", str(fmu), "--output-file", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    got = read_csv(out)
    ref = simulate_fmu(str(fmu))
    assert len(got["time"]) == len(ref) > 100
    for name, values in got.items():  # (an array's elements in one cell: up to 16 digits)
        np.testing.assert_allclose(values, np.asarray(ref[name]).reshape(len(ref), -1),
                                   rtol=RTOL, atol=0, err_msg=f"{fmu.name}: {name}")


# -- fmusim --------------------------------------------------------------------------------------

@needs_fmusim
@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_fmusim_runs_every_fmi3_fmu_as_fmpy_does(built_fmus, tmp_path, name):
    check_fmusim_equals_fmpy(FMI3 / f"{name}.fmu", tmp_path)


@needs_fmusim
def test_fmusim_runs_the_c_fmi3_test_fmu_with_n_and_arrays(tmp_path):
    """Integrator3: n = 2 set by fmusim (in configuration mode), x = x_0 + k u t exactly."""
    proc, out = run_fmusim(fmi3_fmus.integrator3(), tmp_path, "--start-value", "n", "2",
                           "--start-value", "k", "0.5", "--start-value", "u", "1 -2",
                           "--start-value", "x_0", "3 4")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    got = read_csv(out)
    t = got["time"][:, 0]
    assert t[-1] == 1.0 and got["x"].shape == (len(t), 2)
    np.testing.assert_allclose(got["x"], np.array([3.0, 4.0]) + 0.5 * np.array([1.0, -2.0])
                               * t[:, None], rtol=RTOL, atol=1e-15)


@needs_fmusim
@pytest.mark.slow
@pytest.mark.parametrize("folder", ["fmus", "fmus/native"])
def test_fmusim_runs_the_fmi2_fmus_as_fmpy_does(built_fmus, tmp_path, folder):
    for fmu in sorted((ROOT / folder).glob("*.fmu")):
        check_fmusim_equals_fmpy(fmu, tmp_path)


# -- OMSimulator ---------------------------------------------------------------------------------

def _observer_loop(name: str = "observer") -> scenario.Scenario:
    """Sec. 4.1 case (a) under Jacobi with the FMI 3.0 observer (named ``name``) and the FMI
    2.0 controller and plant."""
    data = json.loads((ROOT / "scenarios" / "sec41_case_a.json").read_text())
    data["components"] = {name if n == "observer" else n: spec
                          for n, spec in data["components"].items()}
    data["components"][name]["fmu"] = "../fmus/fmi3/PTObserver.fmu"
    data["connections"] = [[c.replace("observer.", f"{name}.") for c in pair]
                           for pair in data["connections"]]
    data["record"] = [r.replace("observer.", f"{name}.") for r in data["record"]]
    data.pop("order", None)
    data["algorithm"] = "jacobi"
    return scenario.from_dict(data, base=ROOT / "scenarios")


@needs_oms
@pytest.mark.slow
def test_omsimulator_runs_the_loop_with_the_fmi3_observer_as_our_jacobi_master(built_fmus,
                                                                              tmp_path):
    """Measured 5.0e-10 (controller.u, about 1e3 in the transient), 5e-11 elsewhere, over 10 s;
    the last row differs (OMSimulator's last step of about 1e-13 s, as for FMI 2.0).  With
    pythonfmu3's binary it runs only because OMSimulator instantiates the FMI 2.0 Python FMUs
    first, whose front library puts a libpython in its process (see
    test_omsimulator_needs_the_libpython_of_an_fmi2_fmu_instantiated_before)."""
    sc = _observer_loop()
    try:
        r = hosts.run_omsimulator(sc)
    except RuntimeError as exc:
        expect_loadable(FMI3 / "PTObserver.fmu", tmp_path, str(exc))
        raise
    ref = cosim.simulate(sc)
    assert r.names == ref.names and r.data.shape == ref.data.shape == (10001, 11)
    assert np.max(np.abs(r.data[:, 0] - ref.data[:, 0])) < 1e-9
    diff = np.abs(r.data[:-1, 1:] - ref.data[:-1, 1:])
    assert diff.max() < 1e-9, dict(zip(r.names[1:], diff.max(axis=0)))


@needs_oms
def test_omsimulator_needs_the_libpython_of_an_fmi2_fmu_instantiated_before(built_fmus,
                                                                           tmp_path):
    """OMSimulator 3.0 instantiates the elements in reverse order of their names: the FMI 3.0
    observer named ``zobs`` comes before the FMI 2.0 plant, and pythonfmu3's binary does not
    load (``undefined symbol: _Py_NoneStruct``); named ``aobs`` it comes after and loads.  With
    the FMI 3.0 front library both run."""
    fmu = FMI3 / "PTObserver.fmu"
    ran = {}
    for name in ("zobs", "aobs"):
        sc = _observer_loop(name)
        sc = scenario.from_dict({**hosts.scenario_dict(sc), "experiment": {
            "start": 0.0, "stop": 0.01, "step": 0.001}, "record": [f"{name}.d_hat"]})
        try:
            ran[name] = hosts.run_omsimulator(sc).data.shape == (11, 2)
        except RuntimeError as exc:
            ran[name] = str(exc)
    assert ran["aobs"] is True, ran
    assert ran["zobs"] is True if not needs_libpython(fmu, tmp_path) else \
        "wrong model state" in ran["zobs"], ran


@needs_oms
def test_omsimulator_transfers_an_fmi3_array_as_one_value(tmp_path):
    """Two Integrator3 (n = 3, the default: no structural parameter set), a.x -> b.u: its
    fmi3GetFloat64 of x asks for one value of three, which the FMU refuses.  So the FMI 3.0
    chain loop (scenarios/sec41_case_a_fmi3.json: the state an array of n) cannot run there."""
    fmu = fmi3_fmus.integrator3()
    sc = scenario.from_dict({"components": {"a": {"fmu": str(fmu), "parameters": {"k": 2.0}},
                                            "b": {"fmu": str(fmu)}},
                             "connections": [["a.x", "b.u"]], "algorithm": "jacobi",
                             "experiment": {"start": 0.0, "stop": 1.0, "step": 0.1}})
    with pytest.raises(RuntimeError) as info:
        hosts.run_omsimulator(sc)
    assert "fmi3GetFloat64: nValues too small" in str(info.value) or \
        "Unknown signal" in str(info.value), str(info.value)
