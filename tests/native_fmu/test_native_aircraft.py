"""The native AircraftPlant and FeedbackLinearization (native_fmu/blocks/aircraft_plant.c,
feedback_linearization.c, in fmus/native/) are drop-in replacements of the Python FMUs: the
same outputs bit for bit (max difference 0.0) block by block and in the Sec. 4.2 loop, the
Python blocks' errors as errors, and FMU states that continue bit for bit (their model
descriptions: test_native_blocks.py, for every native block)."""

import math
import random
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

import runs
from native_fmu import catalog
from native_pairs import entered, pair, side_by_side

STEPS = [1e-3] * 500  # 0.5 s


@pytest.fixture(scope="module")
def native(built_fmus):
    """{name: path} of every native FMU (fmus/native/, built from the current sources)."""
    return {b.name: built_fmus / "native" / f"{b.name}.fmu" for b in catalog.BLOCKS}


EVENTS = {"Mdx_sin_amp": 2000.0, "Mdx_sin_freq": 3.0, "Mdx_const": -150.0,
          "Mdy_cos_amp": 1500.0, "Mdy_cos_phase": 0.3, "Mdz_const": 300.0,
          "Mdz_pulse_amp": 5e3, "Mdz_pulse_start": 0.1, "Mdz_pulse_width": 0.2,
          "delta_max": 0.1, "delta_rate_max": 2.0,
          "kick_time": 0.2, "kick_alpha": 0.05, "kick_bank": -0.02, "kick_wz": 0.1}


@pytest.mark.parametrize("substeps", [1, 2, 3])
@pytest.mark.parametrize("events", [False, True])
def test_the_plant_alone_equals_the_python_plant(native, built_fmus, substeps, events):
    """0.5 s at h = 1 ms with servo commands that move every state; with events: moments of
    every kind (constant, sine, cosine, a pulse), both servo limits (acting: each axis's warning
    logged once, the step returning fmi2Warning) and a kick at 0.2 s."""
    rng = random.Random(substeps)
    messages = []
    fmus = pair(built_fmus / "AircraftPlant.fmu", native["AircraftPlant"],
                {"substeps": substeps, **(EVENTS if events else {})}, messages)
    worst, changed = side_by_side(fmus, lambda k: {
        "dx_c": 0.3 * math.sin(0.01 * k), "dy_c": rng.uniform(-0.2, 0.2),
        "dz_c": -0.1 + 0.05 * math.cos(0.02 * k)}, STEPS)
    assert worst == 0.0 and changed >= 18
    limited = sorted(m for m in messages if "servo limit active" in m)
    # (the Python FMU's messages reach a ctypes logger as "%s": the native ones are read)
    assert [m.split(":")[0] for m in limited] == (["dx", "dy", "dz"] if events else [])


def test_the_linearisation_alone_equals_the_python_linearisation(native, built_fmus):
    """500 random states (|beta| up to 80 deg), demands and step sizes, off-nominal vehicle."""
    rng = random.Random(42)
    fmus = pair(built_fmus / "FeedbackLinearization.fmu", native["FeedbackLinearization"],
                {"Jxx": 11000.0, "Cmy_delta": 0.3, "qbar": 2e4})
    names = ["alpha", "beta", "bank", "wx", "wy", "wz", "dx", "dy", "dz"]

    def inputs(k):
        values = {n: rng.uniform(-1.0, 1.0) for n in names}
        values["beta"] = rng.uniform(-1.39, 1.39)
        values.update({f"w_{a}": rng.uniform(-50, 50) for a in ("alpha", "beta", "bank")})
        return values

    steps = [rng.choice([1e-3, 5e-4, rng.uniform(1e-4, 3e-3)]) for _ in range(500)]
    worst, changed = side_by_side(fmus, inputs, steps)
    assert worst == 0.0 and changed == 6


SEC42_RECORD = tuple(runs._data("sec42_aircraft")["record"]) + ("plant.Mdx", "plant.Mdy",
                                                                 "plant.Mdz")


ALL_EIGHT = tuple(runs._data("sec42_aircraft")["components"])


@pytest.mark.parametrize("swap", [("plant",), ("fl",), ("plant", "fl"), ALL_EIGHT])
def test_the_sec42_loop_with_native_blocks_equals_the_python_loop(native, swap):
    """The Sec. 4.2 aircraft loop over 1 s with the native plant and/or linearisation, or every
    block native (three observers, three controllers, the linearisation, the plant): every
    recorded output (plant, linearisation, controllers, observers) equals the all-Python run's
    bit for bit."""
    python = runs.cosim_run("sec42_aircraft", stop=1.0, record=SEC42_RECORD)
    fmus = runs._data("sec42_aircraft")["components"]
    path = {c: native[Path(fmus[c]["fmu"]).stem] for c in swap}
    ours = runs.cosim_run("sec42_aircraft", stop=1.0, record=SEC42_RECORD,
                          fmus=tuple((c, str(path[c])) for c in swap))
    assert ours.names == python.names and ours.data.shape == python.data.shape
    assert np.max(np.abs(ours.data - python.data)) == 0.0


def _initialise(path, parameters, messages):
    """({name: variable}, FMU2Slave) of the FMU at ``path`` in initialisation mode."""
    _, vrs, fmu = entered(path, "errors", parameters, messages)
    return vrs, fmu


@pytest.mark.parametrize("name, parameters, words", [
    ("AircraftPlant", {"substeps": 0}, "parameter substeps must be an integer in 1..10000, got 0"),
    ("AircraftPlant", {"delta_max": -0.1}, "parameter delta_max must be >= 0"),
    ("AircraftPlant", {"Mdy_pulse_width": -1.0}, "parameter Mdy_pulse_width must be >= 0"),
    ("AircraftPlant", {"Jxy": 2e4}, "inertia not positive definite"),
    ("AircraftPlant", {"tau": 0.0}, "parameter tau must be > 0"),
    ("FeedbackLinearization", {"max_abs_beta": 2.0}, "parameter max_abs_beta must lie in"),
    ("FeedbackLinearization", {"Cmz_delta": 0.0}, "parameter Cmz_delta must be non-zero")])
def test_a_bad_parameter_is_an_error_naming_it(native, name, parameters, words):
    """fmi2ExitInitializationMode returns fmi2Error with a message naming the parameter."""
    messages = []
    _, fmu = _initialise(native[name], parameters, messages)
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    assert any(words in m for m in messages), messages
    fmu.freeInstance()


def test_beta_beyond_the_limit_is_an_error_at_the_step(native):
    """|beta| >= max_abs_beta: SingularLinearization at fmi2DoStep, naming the limit."""
    messages = []
    vrs, fmu = _initialise(native["FeedbackLinearization"], {"max_abs_beta": 1.0}, messages)
    fmu.exitInitializationMode()
    fmu.setReal([vrs["beta"].valueReference], [1.0])
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, 1e-3)
    assert any("|beta| = 57.296 deg reached the limit 57.296 deg" in m for m in messages), \
        messages
    fmu.freeInstance()


@pytest.mark.parametrize("name, variable", [("AircraftPlant", "dy_c"),
                                            ("FeedbackLinearization", "w_bank")])
def test_a_nan_input_is_refused_at_set_real(native, name, variable):
    messages = []
    vrs, fmu = _initialise(native[name], {}, messages)
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        fmu.setReal([vrs[variable].valueReference], [math.nan])
    assert any(variable in m for m in messages), messages
    fmu.freeInstance()


def test_an_fmu_state_continues_bit_for_bit(native, built_fmus):
    """At 0.15 s (the kick at 0.2 s and the deflection limit from about 0.22 s still to come):
    get the state, serialise and deserialise it, run on 0.3 s; set the state back and run the
    same 0.3 s again: the same outputs and the same warnings, bit for bit, and the outputs of
    the Python plant run straight through."""
    rng = random.Random(3)
    commands = [{"dx_c": rng.uniform(-0.05, 0.05), "dy_c": 0.25 * math.sin(0.005 * k),
                 "dz_c": 0.1} for k in range(450)]
    messages = []
    fmus = pair(built_fmus / "AircraftPlant.fmu", native["AircraftPlant"],
                {**EVENTS, "substeps": 3, "delta_max": 0.22, "delta_rate_max": 0.0}, messages)
    worst, _ = side_by_side(fmus, lambda k: commands[k - 1], [1e-3] * 150, free=False)
    assert worst == 0.0 and not any("servo limit" in m for m in messages)
    (_, _, python), (md, vrs, fmu) = fmus
    state = fmu.deSerializeFMUstate(fmu.serializeFMUstate(fmu.getFMUstate()))
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]

    def run(slave):
        rows, t = [], 0.15
        for k in range(150, 450):
            slave.setReal([vrs[n].valueReference for n in commands[k]],
                          list(commands[k].values()))
            slave.doStep(t, 1e-3)
            t += 1e-3
            rows.append(slave.getReal(outs))
        return np.array(rows)

    before = len(messages)
    first = run(fmu)
    middle = len(messages)
    fmu.setFMUstate(state)
    again = run(fmu)
    assert np.array_equal(first, again) and np.max(np.abs(first - run(python))) == 0.0
    assert [m.split(":")[0] for m in messages[before:middle]] == ["dy"]
    assert messages[middle:middle + 1] == messages[before:middle]
    for _, _, slave in fmus:
        slave.terminate()
        slave.freeInstance()
