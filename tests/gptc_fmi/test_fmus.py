"""The built FMUs: current with their sources, valid, fully described, and meaningful when
simulated alone with their defaults (`fmpy simulate fmus/<X>.fmu`)."""

import math
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

ROOT = Path(__file__).resolve().parents[2]

from gptc_studies import build

NAMES = [b.name for b in build.BLOCKS]


def test_fmus_are_built_from_current_sources():
    assert build.stale_fmus() == {}


def test_staleness_is_detected(tmp_path, built_fmus):
    """A source change the FMU does not contain is reported."""
    block = build.BLOCKS[0]
    fmu = built_fmus / f"{block.name}.fmu"
    copy = tmp_path / fmu.name
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(copy, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == build.BUILD_INFO:
                data = data.replace(b'"sources_sha256": "', b'"sources_sha256": "0')
            dst.writestr(item, data)
    assert "stale" in build.stale_fmus(tmp_path)[block.name]


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_validate_finds_no_problem(built_fmus, name):
    assert validate_fmu(str(built_fmus / f"{name}.fmu")) == []


def _md(path):
    with zipfile.ZipFile(path) as z:
        return ET.fromstring(z.read("modelDescription.xml")), z.read("resources/slavemodule.txt")


@pytest.mark.parametrize("name", NAMES)
def test_model_description_is_complete(built_fmus, name):
    root, _ = _md(built_fmus / f"{name}.fmu")
    units = {u.get("name") for u in root.iter("Unit")}
    assert root.find("DefaultExperiment").get("stepSize")
    outputs = set()
    for i, sv in enumerate(root.iter("ScalarVariable"), start=1):
        assert sv.get("description"), sv.get("name")
        real = sv.find("Real")
        if real is not None and real.get("unit") is not None:
            assert real.get("unit") in units, sv.get("name")
        elif real is not None:  # a unit that depends on the parameters: the text states it
            assert "unit" in sv.get("description"), sv.get("name")
        if sv.get("causality") == "output":
            outputs.add(str(i))
            assert sv.get("initial") == "exact" and sv[0].get("start") is not None
    unknowns = root.findall("ModelStructure/Outputs/Unknown")
    assert {u.get("index") for u in unknowns} == outputs
    assert all(u.get("dependencies") == "" for u in unknowns)


def test_script_module_names_are_unique_and_prefixed(built_fmus):
    modules = [_md(built_fmus / f"{n}.fmu")[1].decode() for n in NAMES]
    assert len(set(modules)) == len(modules)
    assert all(m.startswith("gptc_") for m in modules)


def test_plant_default_run_is_the_open_loop_response(built_fmus):
    """u = 0, x(0) = (2, 1, 0), d = sin t:  x3 = 1 - cos t, x2 = 1 + t - sin t,
    x1 = 1 + t + t^2/2 + cos t."""
    r = simulate_fmu(str(built_fmus / "ChainPlant.fmu"))
    t = r["time"]
    assert t[-1] == pytest.approx(10.0)
    assert np.max(np.abs(r["x3"] - (1 - np.cos(t)))) < 1e-9
    assert np.max(np.abs(r["x2"] - (1 + t - np.sin(t)))) < 1e-9
    assert np.max(np.abs(r["x1"] - (1 + t + t ** 2 / 2 + np.cos(t)))) < 1e-9
    assert np.max(np.abs(r["d"] - np.sin(t))) < 1e-12


def test_observer_default_run_converges_within_T1(built_fmus):
    """Constant x_n, no input: d = 0; the initial error beta*e_hat0 = 1 vanishes before T1 = 1."""
    r = simulate_fmu(str(built_fmus / "PTObserver.fmu"))
    early = r["d_hat"][(r["time"] > 0.0) & (r["time"] < 0.01)]
    assert np.max(np.abs(early)) > 0.5
    assert np.max(np.abs(r["d_hat"][r["time"] >= 1.0])) < 1e-9


def test_controller_default_run_follows_the_envelope(built_fmus):
    """Constant input x1 = 0.05 without a computation delay: rho(0) = 5, rho(t >= T) = 0.1,
    then e1 = tan(pi/4) = 1.  With the default delay_steps = 1 the law acts on the state
    predicted one step ahead with the control in flight (not 0.05: the input stays constant
    whatever u), while delta1 and rho still report the sample."""
    r = simulate_fmu(str(built_fmus / "GPTController.fmu"), start_values={"delay_steps": 0})
    late = r["time"] > 3.0 + 1e-3
    assert r["rho"][1] == pytest.approx(5.0)
    assert np.all(r["rho"][late] == 0.1)
    assert np.allclose(r["e1"][late], 1.0, rtol=1e-14)
    assert np.all(np.diff(r["rho"][1:]) <= 0)
    d = simulate_fmu(str(built_fmus / "GPTController.fmu"))
    assert np.array_equal(d["rho"], r["rho"]) and np.all(d["delta1"][1:] == 0.05)
    assert np.all(np.abs(d["e1"][late] - 1.0) > 1e-6)


def test_fmpy_simulate_command_runs(built_fmus, tmp_path):
    out = tmp_path / "plant.csv"
    proc = subprocess.run([sys.executable, "-m", "fmpy", "simulate",
                           str(built_fmus / "ChainPlant.fmu"), "--output-file", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    last = out.read_text().splitlines()[-1].split(",")
    assert float(last[0]) == 10.0 and math.isclose(float(last[1]), 61 + math.cos(10),
                                                   rel_tol=1e-9)


def test_aircraft_plant_default_run_is_the_open_loop_response(built_fmus):
    """Zero commands and rates at alpha = 16.42 deg: only the pitch moment acts at t = 0, so
    alpha'' = wz' = qbar S L (Cmz_alpha alpha + Cmz0) / Jzz and beta'' = 0 (Table 2 values)."""
    r = simulate_fmu(str(built_fmus / "AircraftPlant.fmu"))
    alpha0 = math.radians(16.42)
    Q = 1.0e4 * 2.0 * 6.0
    expected = Q * (0.045 * alpha0 + 0.036) / 8000.0
    assert r["alpha_d2"][0] == pytest.approx(expected, rel=1e-4)
    assert r["time"][-1] == pytest.approx(2.0)
    assert r["alpha"][-1] > r["alpha"][0] + 0.5  # the trim moment pitches it up, unopposed


@pytest.mark.parametrize("name", NAMES + ["CChainPlant"])
def test_fmutool_check_is_clean(built_fmus, name):
    """fmu-manipulation-toolbox's conformity and semantic checks."""
    fmutool = Path(sys.executable).with_name("fmutool")
    proc = subprocess.run([str(fmutool), "-input", str(built_fmus / f"{name}.fmu"), "-check"],
                          capture_output=True, text=True, timeout=120)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    assert "seems to be compliant with FMI-2.0" in out and "No semantic error" in out, out
    assert "ERROR" not in out and "WARNING" not in out, out


@pytest.mark.parametrize("fmu", ["GPTController", "FAPTCController", "NATCCController"])
def test_controllers_read_the_reference_derivatives_their_description_names(built_fmus, fmu):
    """Each input x1d_dk says "used when n >= m": u at the first step changes with x1d_dk
    exactly when n >= m (and with the state xi exactly when n >= i)."""
    import re

    from fmpy import read_model_description

    from master import cosim, scenario

    path = built_fmus / f"{fmu}.fmu"
    used_from = {v.name: int(re.search(r"used when n >= (\d)", v.description).group(1))
                 for v in read_model_description(str(path)).modelVariables
                 if re.fullmatch(r"x\d|x1d_d\d", v.name)}

    def u(n, extra):
        sc = scenario.from_dict({"components": {"c": {"fmu": str(path),
                                                      "parameters": {"n": n, **extra}}},
                                 "connections": [], "record": ["c.u"],
                                 "experiment": {"start": 0.0, "stop": 0.001, "step": 0.001}})
        return cosim.simulate(sc).data[-1, 1]

    for n in (1, 2, 3):
        base = u(n, {})
        for name, m in used_from.items():
            assert (u(n, {name: 0.01}) != base) == (n >= m), (n, name, m)


@pytest.mark.parametrize("fmu,values,expected", [
    ("ChainPlant", {"x1_0": 0.7, "x2_0": -0.2, "d_const": 0.3},
     {"x1": 0.7, "x2": -0.2, "d": 0.3 + math.sin(0.5)}),
    ("CChainPlant", {"x1_0": 0.7, "x2_0": -0.2, "d_const": 0.3},
     {"x1": 0.7, "x2": -0.2, "d": 0.3 + math.sin(0.5)}),
    ("AircraftPlant", {"alpha_0": 0.1, "bank_0": -0.3}, {"alpha": 0.1, "bank": -0.3}),
])
def test_plant_outputs_in_initialisation_mode_follow_the_parameters(built_fmus, tmp_path, fmu,
                                                                    values, expected):
    """FMI 2.0 lets a host read outputs in initialisation mode (fmpy's container FMU copies its
    connections only there): a plant reports the state its parameters give, also after a
    parameter is changed in initialisation mode, and the same after leaving it."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    path = built_fmus / f"{fmu}.fmu"
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path), str(tmp_path / "x")),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="p")
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.5)
        slave.setReal([vr[k] for k in values], list(values.values()))
        slave.enterInitializationMode()
        outputs = list(expected)
        assert slave.getReal([vr[k] for k in outputs]) == pytest.approx(
            [expected[k] for k in outputs], abs=1e-15)
        first = next(iter(values))
        slave.setReal([vr[first]], [0.25])
        changed = {**expected, outputs[0]: 0.25}
        assert slave.getReal([vr[k] for k in outputs]) == pytest.approx(
            [changed[k] for k in outputs], abs=1e-15)
        slave.exitInitializationMode()
        assert slave.getReal([vr[k] for k in outputs]) == pytest.approx(
            [changed[k] for k in outputs], abs=1e-15)
        slave.terminate()
    finally:
        slave.freeInstance()


def test_every_fmu_runs_again_after_fmpy_removed_the_first_ones_folder(built_fmus):
    """fmpy.simulate_fmu extracts an FMU, runs it and deletes the folder; the pythonfmu FMUs of
    one process share one sys.modules, so every later FMU runs on the first one's copy of gptc
    (found broken: FeedbackLinearization after AircraftPlant failed with FileNotFoundError,
    because gptc read its sources and imported modules lazily from the deleted folder).  In a
    fresh interpreter that has not imported gptc itself, as a user's script would be; fmpy
    unloads each FMU's library after its run, which the front library survives."""
    script = f"""
import sys
from fmpy import simulate_fmu
for _ in range(2):
    for name in {["AircraftPlant", "FeedbackLinearization", "GPTController", "PTObserver",
                  "ChainPlant", "FAPTCController", "NATCCController"]!r}:
        r = simulate_fmu({str(built_fmus)!r} + "/" + name + ".fmu", stop_time=0.01)
        print(name, len(r))
assert "gptc" in sys.modules and {str(ROOT)!r} not in sys.modules["gptc"].__file__
"""
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300, cwd="/")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.split().count("11") == 14, proc.stdout
