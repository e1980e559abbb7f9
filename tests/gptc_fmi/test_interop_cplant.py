"""The native C chain plant (cplant_fmu/) is a drop-in replacement for the Python ChainPlant:
same model variables, same numbers, valid, with honest FMU-state support and parameter checks.

The C FMU is built from source into a temporary folder once per session (gcc); measured: the
Sec. 4.1 case (a) co-simulation with it is bit-identical to the one with the Python plant, and so
is every output for random parameters, inputs and step sizes, n = 1..5 (asserted with == 0).
"""

import contextlib
import json
import math
import random
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from master import cosim, scenario
from native_pairs import rebuilt_from_sources
from runs import SCENARIOS, cosim_run

ROOT = Path(__file__).resolve().parents[2]
from cplant_fmu import build_cplant

OUTPUTS = ["x1", "x2", "x3", "x4", "x5", "d"]


@pytest.fixture(scope="session")
def cplant(tmp_path_factory):
    """CChainPlant.fmu built from the current C source."""
    return build_cplant.build(tmp_path_factory.mktemp("cplant"))


# -- the archive ----------------------------------------------------------------------------------

def _canonical(elem):
    return (elem.tag, sorted(elem.attrib.items()), [_canonical(c) for c in elem])


def _md(path):
    with zipfile.ZipFile(path) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


@pytest.mark.parametrize("part", ["ModelVariables", "UnitDefinitions", "DefaultExperiment",
                                  "ModelStructure", "LogCategories"])
def test_model_description_matches_the_python_plant(built_fmus, cplant, part):
    """Names, value references, causality, variability, initial, start values, units,
    descriptions, unit definitions, default experiment and dependencies="": all identical."""
    c, py = _md(cplant), _md(built_fmus / "ChainPlant.fmu")
    assert _canonical(c.find(part)) == _canonical(py.find(part))


def test_capabilities_are_declared_truthfully(cplant):
    cs = _md(cplant).find("CoSimulation")
    assert cs.get("modelIdentifier") == "CChainPlant"
    assert cs.get("needsExecutionTool") == "false"
    assert cs.get("canGetAndSetFMUstate") == "true" and cs.get("canSerializeFMUstate") == "true"
    assert cs.get("providesDirectionalDerivative") == "false"
    with zipfile.ZipFile(cplant) as z:  # linux64 only; win64: gptc build --win64
        assert set(z.namelist()) == {"modelDescription.xml", "binaries/linux64/CChainPlant.so",
                                     "sources/cchainplant.c", "sources/crc32.h"}


def test_fmpy_validate_finds_no_problem(cplant):
    assert validate_fmu(str(cplant)) == []
    proc = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(cplant)],
                          capture_output=True, text=True)
    assert proc.returncode == 0 and "No problems found" in proc.stdout, proc.stdout + proc.stderr


def test_only_the_fmi_functions_are_exported(cplant, tmp_path):
    with zipfile.ZipFile(cplant) as z:
        z.extract("binaries/linux64/CChainPlant.so", tmp_path)
    proc = subprocess.run(["nm", "-D", "--defined-only",
                           str(tmp_path / "binaries/linux64/CChainPlant.so")],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"nm (binutils) is not available: {proc.stderr.strip()}")
    symbols = {line.split()[-1] for line in proc.stdout.splitlines() if line.strip()}
    assert symbols and all(s.startswith("fmi2") for s in symbols), symbols
    assert {"fmi2DoStep", "fmi2GetFMUstate", "fmi2SerializeFMUstate"} <= symbols


def test_the_declared_c_code_platform_builds_from_the_sources_alone(cplant, tmp_path):
    """fmpy info lists "c-code" (the FMU carries its sources): fmpy's own build
    (fmpy.build.build_platform_binary, CMake) of the FMU without its binary gives an FMU whose
    run equals the shipped binary's bit for bit."""
    rebuilt = rebuilt_from_sources(cplant, tmp_path)
    if rebuilt is None:
        pytest.skip("cmake is not installed (pip install cmake): fmpy builds c-code FMUs with it")
    shipped, built = (simulate_fmu(str(f), stop_time=0.2, output_interval=1e-3)
                      for f in (cplant, rebuilt))
    assert shipped.dtype.names == built.dtype.names and len(shipped) == 201
    assert all(np.array_equal(shipped[n], built[n]) for n in shipped.dtype.names)


def test_the_c_plant_builds_into_any_folder(tmp_path):
    """build_cplant.build (what ``gptc build`` calls for it) writes CChainPlant.fmu into the
    folder it is given, an FMU fmpy reads as a co-simulation FMU."""
    from fmpy import read_model_description

    md = read_model_description(str(build_cplant.build(tmp_path / "elsewhere")))
    assert md.modelName == "CChainPlant" and md.coSimulation is not None


# -- in the master --------------------------------------------------------------------------------

def test_scenario_differs_from_case_a_only_in_the_plant_fmu():
    a = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    c = json.loads((SCENARIOS / "sec41_case_a_cplant.json").read_text())
    assert c["components"]["plant"].pop("fmu") == "../fmus/CChainPlant.fmu"
    assert a["components"]["plant"].pop("fmu") == "../fmus/ChainPlant.fmu"
    assert a == c


def _cplant_scenario(fmu):
    data = json.loads((SCENARIOS / "sec41_case_a_cplant.json").read_text())
    data["components"]["plant"]["fmu"] = str(fmu)  # the freshly built one
    return scenario.from_dict(data, base=SCENARIOS)


def test_cosimulation_with_the_c_plant_equals_the_python_plant(built_fmus, cplant):
    """Sec. 4.1 case (a), 10 s, every recorded column bit-identical (the README's claim)."""
    py = cosim_run("sec41_case_a")
    c = cosim.simulate(_cplant_scenario(cplant))
    assert c.names == py.names
    for j, name in enumerate(py.names):
        assert np.max(np.abs(c.data[:, j] - py.data[:, j])) == 0.0, name


def test_open_loop_response(cplant):
    """Alone with its defaults (u = 0, x(0) = (2, 1, 0), d = sin t): x1 = 1 + t + t^2/2 + cos t."""
    r = simulate_fmu(str(cplant))
    t = r["time"]
    assert t[-1] == pytest.approx(10.0)
    assert np.max(np.abs(r["x1"] - (1 + t + t ** 2 / 2 + np.cos(t)))) < 1e-9
    assert np.max(np.abs(r["x3"] - (1 - np.cos(t)))) < 1e-9
    assert np.max(np.abs(r["d"] - np.sin(t))) < 1e-15


# -- driving both plants directly -----------------------------------------------------------------

@contextlib.contextmanager
def _instance(path, name, parameters):
    """An instantiated FMU (start values set) whose log messages land in inst.messages; only
    fmi2FreeInstance at the end (the library stays loaded, as in the master)."""
    md = read_model_description(str(path), validate=False)
    comp = scenario.Component(name, Path(path), dict(parameters), md,
                              {v.name: v for v in md.modelVariables})
    inst = cosim._Instance(comp, cosim._extracted(Path(path)))
    inst.time = 0.0
    try:
        inst.instantiate()
        inst.fmu.setupExperiment(startTime=0.0)
        inst.set_start_values()
        yield inst
    finally:
        if inst.instantiated:
            inst.fmu.fmi2FreeInstance(inst.fmu.component)
        cosim._LOG_TARGETS.pop(name.encode(), None)


def _vrs(inst, names):
    return [inst.comp.variables[n].valueReference for n in names]


def _drive(inst, us, hs):
    """Initialise, then step with u_k over h_k; the outputs after init and after every step."""
    inst.fmu.enterInitializationMode()
    inst.fmu.exitInitializationMode()
    out, (vr_u,) = _vrs(inst, OUTPUTS), _vrs(inst, ["u"])
    rows, t = [inst.fmu.getReal(out)], 0.0
    for u, h in zip(us, hs):
        inst.fmu.setReal([vr_u], [u])
        inst.fmu.doStep(t, h)
        t += h
        rows.append(inst.fmu.getReal(out))
    return np.array(rows)


def _random_case(rng, n):
    p = {"n": n, "b": rng.choice([-1, 1]) * rng.uniform(0.5, 200.0),
         "substeps": rng.randint(1, 12),
         "d_const": rng.uniform(-1, 1), "d_sin_amp": rng.uniform(-2, 2),
         "d_sin_freq": rng.uniform(0, 20), "d_sin_phase": rng.uniform(-3, 3),
         "d_cos_amp": rng.uniform(-2, 2), "d_cos_freq": rng.uniform(0, 20),
         "d_cos_phase": rng.uniform(-3, 3), "d_pulse_amp": rng.uniform(-5, 5),
         "d_pulse_start": rng.uniform(0, 0.3), "d_pulse_width": rng.uniform(0, 0.3)}
    p.update({"du_eq": 0 if n == 1 else n - 1 if n % 2 else 1, "du_const": rng.uniform(-1, 1),
              "du_sin_amp": rng.uniform(-2, 2), "du_sin_freq": rng.uniform(0, 20),
              "du_pulse_amp": rng.uniform(-5, 5), "du_pulse_start": rng.uniform(0, 0.3),
              "du_pulse_width": rng.uniform(0, 0.3), "kick_time": rng.uniform(0, 0.3)})
    for i in range(1, n + 1):
        p[f"x{i}_0"] = rng.uniform(-3, 3)
        p[f"kick_x{i}"] = rng.choice([0.0, rng.uniform(-1, 1)])
    steps = 300
    return p, [rng.gauss(0, 1) for _ in range(steps)], [rng.uniform(1e-4, 2e-3) for _ in range(steps)]


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_random_parameters_inputs_and_steps_agree_with_the_python_plant(built_fmus, cplant, n):
    """Every output after init and after each of 300 steps of random length, with random
    matched and unmatched disturbances and state jumps: bit-identical (both plants evaluate
    the same operations in the same order, with the same libm; a compiler that contracted
    a*b + c into an FMA would break this, and the claim with it)."""
    p, us, hs = _random_case(random.Random(1000 + n), n)
    with _instance(built_fmus / "ChainPlant.fmu", f"py_plant_{n}", p) as inst:
        py = _drive(inst, us, hs)
    with _instance(cplant, f"c_plant_{n}", p) as inst:
        c = _drive(inst, us, hs)
    assert np.max(np.abs(c - py)) == 0.0


# -- errors ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("param, value, words", [
    ("n", 0, "parameter n must lie in 1..5, got 0"),
    ("n", 6, "parameter n must lie in 1..5, got 6"),
    ("b", 0.0, "parameter b must be a finite non-zero number"),
    ("b", math.inf, "parameter b must be a finite non-zero number"),
    ("b", math.nan, "parameter b must be a finite non-zero number"),
    ("substeps", 0, "parameter substeps must be an integer in 1..10000, got 0"),
    ("d_pulse_width", -1.0, "d_pulse_width must be >= 0"),
    ("d_sin_freq", math.inf, "d_sin_freq must be a finite number"),
    ("x2_0", math.nan, "parameter x2_0 must be finite"),
    ("du_eq", 3, "parameter du_eq must be 0 (off) or an equation 1..2, got 3"),
    ("du_eq", -1, "parameter du_eq must be 0 (off) or an equation 1..2, got -1"),
    ("du_pulse_width", -1.0, "du_pulse_width must be >= 0"),
    ("du_const", math.inf, "du_const must be a finite number"),
    ("kick_time", math.nan, "parameter kick_time must be finite"),
    ("kick_x3", math.inf, "parameter kick_x3 must be finite"),
])
def test_invalid_parameter_is_an_error_naming_it(cplant, param, value, words):
    with _instance(cplant, f"c_bad_{param}", {param: value}) as inst:
        inst.fmu.enterInitializationMode()
        with pytest.raises(FMICallException) as exc:
            inst.fmu.exitInitializationMode()
        assert exc.value.status == 3  # fmi2Error; afterwards only fmi2FreeInstance
        assert any(words in m for m in inst.messages), inst.messages


def test_invalid_parameter_stops_the_master(built_fmus, cplant):
    data = json.loads((SCENARIOS / "sec41_case_a_cplant.json").read_text())
    data["components"]["plant"]["fmu"] = str(cplant)
    data["components"]["plant"]["parameters"]["n"] = 7
    with pytest.raises(cosim.SimulationError,
                       match=r"'plant': fmi2ExitInitializationMode .*parameter n must lie in "
                             r"1\.\.5, got 7"):
        cosim.simulate(scenario.from_dict(data, base=SCENARIOS))


def test_non_finite_input_is_an_error(cplant):
    with _instance(cplant, "c_nan_u", {}) as inst:
        with pytest.raises(FMICallException):
            _drive(inst, [0.1, math.nan], [1e-3, 1e-3])
        assert any("input u is not finite" in m for m in inst.messages), inst.messages


def test_outputs_and_fixed_parameters_cannot_be_set_while_stepping(cplant):
    """FMI 2.0 (section 4.2.4): a fixed parameter, and an output's start value
    (initial="exact"), may be set only before fmi2ExitInitializationMode."""
    for name in ("b", "x1"):
        with _instance(cplant, f"c_set_{name}", {}) as inst:
            inst.fmu.setReal(_vrs(inst, [name]), [1.0])  # before initialisation: allowed
            _drive(inst, [0.0], [1e-3])
            with pytest.raises(FMICallException):
                inst.fmu.setReal(_vrs(inst, [name]), [1.0])
            what = "parameter b" if name == "b" else "output x1"
            assert any(f"{what} (value reference" in m and "cannot be set after "
                       "fmi2ExitInitializationMode" in m for m in inst.messages), inst.messages


# -- FMU state ------------------------------------------------------------------------------------

def _steps(inst, k0, k1, h=1e-3):
    (vr_u,), out = _vrs(inst, ["u"]), _vrs(inst, OUTPUTS)
    rows = []
    for k in range(k0, k1):
        inst.fmu.setReal([vr_u], [0.01 * math.sin(k)])
        inst.fmu.doStep(k * h, h)
        rows.append(inst.fmu.getReal(out))
    return np.array(rows)


def test_fmu_state_get_set_and_serialise(cplant):
    p = {"d_cos_amp": 0.5, "d_pulse_amp": 2.0, "d_pulse_start": 0.35, "d_pulse_width": 0.05}
    with _instance(cplant, "c_state", p) as inst:
        inst.fmu.enterInitializationMode()
        inst.fmu.exitInitializationMode()
        _steps(inst, 0, 300)
        state = inst.fmu.getFMUstate()
        after = _steps(inst, 300, 500)
        inst.fmu.setFMUstate(state)
        again = _steps(inst, 300, 500)
        assert np.array_equal(after, again)
        blob = inst.fmu.serializeFMUstate(state)
        inst.fmu.freeFMUstate(state)
        with pytest.raises(FMICallException):  # not a state of this FMU
            inst.fmu.deSerializeFMUstate(b"XXXX" + blob[4:])
    with _instance(cplant, "c_state_2", {}) as other:  # restored in a fresh instance
        restored = other.fmu.deSerializeFMUstate(blob)
        other.fmu.setFMUstate(restored)
        other.fmu.freeFMUstate(restored)
        assert np.array_equal(_steps(other, 300, 500), after)
