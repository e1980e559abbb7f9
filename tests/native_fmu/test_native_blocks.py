"""The native FMUs (fmus/native/, issue 21) are drop-in replacements of the Python FMUs: the same
model variables, units and annotations, clean under fmpy validate, and the same results bit for
bit (max difference 0.0) block by block and in the Sec. 4.1 loops; the Python blocks' errors are
errors of theirs too."""

import math
import random
import subprocess

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

import runs
from fmu_slaves import instantiate
from native_fmu import catalog
from native_pairs import entered, pair, rebuilt_from_sources, side_by_side, variables_of

NATIVE = [b.name for b in catalog.BLOCKS]


@pytest.mark.parametrize("name", NATIVE)
def test_the_model_description_is_the_python_fmus_and_validates(built_fmus, name):
    """Names, value references, types, causality, variability, initial, start, units,
    descriptions, the unit definitions, the outputs and their dependencies="" are the Python
    FMU's; its own: the GUID, no execution tool; fmpy validate finds nothing."""
    python = read_model_description(str(built_fmus / f"{name}.fmu"))
    native = read_model_description(str(built_fmus / "native" / f"{name}.fmu"))
    assert variables_of(native) == variables_of(python)
    assert [u.name for u in native.unitDefinitions] == [u.name for u in python.unitDefinitions]
    assert [o.variable.name for o in native.outputs] == [o.variable.name for o in python.outputs]
    assert all(o.dependencies == [] for o in native.outputs)
    assert native.coSimulation.modelIdentifier == python.coSimulation.modelIdentifier
    assert native.guid != python.guid and not native.coSimulation.needsExecutionTool
    assert validate_fmu(str(built_fmus / "native" / f"{name}.fmu")) == []


def _pair(built_fmus, name, parameters):
    """The Python and the native FMU of ``name``, both initialised with ``parameters``."""
    return pair(built_fmus / f"{name}.fmu", built_fmus / "native" / f"{name}.fmu", parameters)


def _steps(rng, n, pattern):
    if pattern == "fixed":
        return [1e-3] * n
    steps = [rng.choice([1e-3, 2e-3, 5e-4, rng.uniform(1e-4, 3e-3)]) for _ in range(n)]
    steps[n // 2] = 4e-16  # a last step of a few ulp (OMSimulator's), mid-run
    return steps


@pytest.mark.parametrize("u_delay", [0, 1, 3])
@pytest.mark.parametrize("pattern", ["fixed", "variable"])
def test_the_observer_alone_equals_the_python_observer(built_fmus, u_delay, pattern):
    rng = random.Random(u_delay)
    pair = _pair(built_fmus, "PTObserver", {"u_delay": u_delay, "unit_scale": 180 / math.pi,
                                            "alpha1": 0.3, "e_hat0": 0.5})
    worst, changed = side_by_side(
        pair, lambda k: {"x_n": math.sin(0.01 * k), "F": 0.1 * math.cos(0.03 * k),
                         "u": rng.uniform(-2, 2)}, _steps(rng, 600, pattern))
    assert worst == 0.0 and changed == 2


@pytest.mark.parametrize("n", [1, 2, 3, 4])
@pytest.mark.parametrize("delay_steps", [0, 1, 2])
def test_the_controller_alone_equals_the_python_controller(built_fmus, n, delay_steps):
    """Over 3.5 s (past T = 3: the envelope's constant branch), with a reference and its
    derivatives, a unit scale and variable steps."""
    rng = random.Random(10 * n + delay_steps)
    pair = _pair(built_fmus, "GPTController", {
        "n": n, "delay_steps": delay_steps, "unit_scale": 2.0, "rho0": 2.0, "T": 3.0,
        "alpha": 0.4})

    def inputs(k):
        t = 1e-3 * k
        values = {f"x{i}": 0.3 * math.cos(0.7 * t + i) / (i + 1) for i in range(2, 5)}
        values.update({"x1": 0.2 * math.sin(t) + 0.04 * math.cos(3 * t),  # |Delta1| < rhoT / 2
                       "x1d": 0.2 * math.sin(t), "x1d_d1": 0.2 * math.cos(t),
                       "x1d_d2": -0.2 * math.sin(t), "F": 0.1 * t, "d_hat": rng.uniform(-1, 1)})
        return values

    worst, changed = side_by_side(pair, inputs, _steps(rng, 3500, "variable")[:3500])
    assert worst == 0.0 and changed >= 4


SWAPS = {"observer": ("observer",), "controller": ("controller",),
         "all three": ("observer", "controller", "plant")}


@pytest.mark.parametrize("scenario, algorithm", [("sec41_case_a", "gauss-seidel"),
                                                 ("sec41_case_b", "gauss-seidel"),
                                                 ("sec41_case_a", "jacobi")])
@pytest.mark.parametrize("swap", list(SWAPS))
def test_the_sec41_loop_with_native_blocks_equals_the_python_loop(scenario, algorithm, swap,
                                                                  built_fmus):
    """Swapped one at a time and all together (the plant: the C chain plant), over 4 s (past
    T = 3), the results equal the all-Python loop's bit for bit."""
    python = runs.cosim_run(scenario, stop=4.0, algorithm=algorithm)
    fmus = {"observer": "../fmus/native/PTObserver.fmu",
            "controller": "../fmus/native/GPTController.fmu", "plant": "../fmus/CChainPlant.fmu"}
    native = runs.cosim_run(scenario, stop=4.0, algorithm=algorithm,
                            fmus=tuple((c, fmus[c]) for c in SWAPS[swap]))
    assert native.names == python.names and native.data.shape == python.data.shape
    assert np.max(np.abs(native.data - python.data)) == 0.0


@pytest.mark.parametrize("parameters, words", [
    ({"n": 5}, "parameter n must lie in 1..4"), ({"alpha": 1.5}, "parameter alpha must lie in"),
    ({"rho0": 0.05}, "parameter rho0 must exceed rhoT"), ({"eps": 0.0}, "parameter eps"),
    ({"delay_steps": 101}, "parameter delay_steps"), ({"b": 0.0}, "parameter b")])
def test_a_bad_controller_parameter_is_an_error_naming_it(built_fmus, parameters, words):
    messages = []
    _, _, fmu = entered(built_fmus / "native" / "GPTController.fmu", "bad", parameters, messages)
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    assert any(words in m for m in messages), messages
    fmu.freeInstance()


def test_leaving_the_envelope_is_an_error_at_the_step(built_fmus):
    """|Delta1| >= rho: the Python block raises EnvelopeViolation at the step, the native one
    says the same."""
    for path in (built_fmus / "GPTController.fmu", built_fmus / "native" / "GPTController.fmu"):
        messages = []
        md, fmu = instantiate(path, "envelope", messages)
        x1 = next(v.valueReference for v in md.modelVariables if v.name == "x1")
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.setReal([x1], [6.0])  # rho(t0 + h) = 4.9951 (delay_steps = 1)
        with pytest.raises(FMICallException):
            fmu.doStep(0.0, 1e-3)
        fmu.freeInstance()
    # (the Python FMU's front library logs "%s" with the message as an argument, which a
    # ctypes logger cannot read: the native message is checked)
    assert any("EnvelopeViolation: tracking error |Delta1| = 6 reached the envelope rho = 4.9951"
               in m for m in messages), messages


def test_every_native_fmu_runs_in_a_c_host_without_python(native_host, built_fmus, tmp_path):
    """All native FMUs at once, two rounds (instantiate, set up, initialise, 1000 steps of 1 ms,
    terminate, free) in native_fmu/native_host.c, with no Python on PATH or in the environment:
    every call OK, nothing logged as an error."""
    from fmpy import extract

    specs = []
    for name in NATIVE:
        fmu = built_fmus / "native" / f"{name}.fmu"
        md = read_model_description(str(fmu))
        specs.append(f"{extract(str(fmu), str(tmp_path / name))}:"
                     f"{md.coSimulation.modelIdentifier}:{md.guid}")
    proc = subprocess.run([str(native_host), "-r", "2", "-s", "1000", *specs], capture_output=True,
                          text=True, timeout=60, env={"PATH": "/nonexistent"})
    assert proc.returncode == 0 and proc.stdout.splitlines()[-1] == "ok", proc.stdout + proc.stderr
    assert "[ERROR]" not in proc.stderr and "[FATAL]" not in proc.stderr, proc.stderr


@pytest.mark.parametrize("name", NATIVE)
def test_the_declared_c_code_platform_builds_from_the_sources_alone(built_fmus, name, tmp_path):
    """fmpy info lists "c-code": fmpy's own build of the FMU without its binary (CMake, Release:
    -O3, flags the project does not choose) runs its default experiment to the shipped
    binary's outputs bit for bit (the generated headers pin the arithmetic: gptc.ccode)."""
    shipped = built_fmus / "native" / f"{name}.fmu"
    rebuilt = rebuilt_from_sources(shipped, tmp_path)
    if rebuilt is None:
        pytest.skip("cmake is not installed (pip install cmake): fmpy builds c-code FMUs with it")
    runs_ = [simulate_fmu(str(f), stop_time=0.5, output_interval=1e-3) for f in (shipped, rebuilt)]
    assert runs_[0].dtype.names == runs_[1].dtype.names and len(runs_[0]) == 501
    assert all(np.array_equal(runs_[0][n], runs_[1][n]) for n in runs_[0].dtype.names)
