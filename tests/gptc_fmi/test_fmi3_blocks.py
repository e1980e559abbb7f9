"""The FMI 3.0 FMUs (fmus/fmi3/, issue 22): each is valid and simulates with its defaults, has
the chain order n as a structural parameter sizing its chain arrays, the units and annotations of
its FMI 2.0 twin, and, stepped side by side with that twin (the same block on the other adapter,
gptc_fmi/slave3.py vs slave.py), gives every output bit for bit; errors and FMU state as
gptc_fmi/slave3.py describes."""

import math
import zipfile
from xml.etree import ElementTree

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from native_pairs import Fmi3Twin, entered, side_by_side

NAMES = ("ChainPlant", "PTObserver", "GPTController", "FAPTCController", "NATCCController",
         "AircraftPlant", "FeedbackLinearization")
CHAIN = ("ChainPlant", "GPTController", "FAPTCController", "NATCCController")
ERROR = 3  # fmi3Error
#: the chain arrays of the chain blocks (FMI 2.0: x1..x5, x1_0..x5_0, ...)
ARRAYS = {"ChainPlant": {"x_0", "kick_x", "x"}, "GPTController": {"x", "x1d_d"},
          "FAPTCController": {"x", "x1d_d"}, "NATCCController": {"x", "x1d_d"}}


def paths(built_fmus, name):
    """(FMI 2.0 FMU, FMI 3.0 FMU) of block ``name``."""
    return built_fmus / f"{name}.fmu", built_fmus / "fmi3" / f"{name}.fmu"


@pytest.mark.parametrize("name", NAMES)
def test_every_fmi3_fmu_validates_and_simulates_with_its_defaults(built_fmus, name):
    fmu = str(paths(built_fmus, name)[1])
    assert validate_fmu(fmu) == []
    result = simulate_fmu(fmu)
    assert len(result) > 100 and all(np.isfinite(v).all() for v in result[-1])


@pytest.mark.parametrize("name", NAMES)
def test_model_name_units_and_annotations_are_the_twins(built_fmus, name):
    """Same model name, its own instantiationToken, every Float64 scalar with the unit of its
    FMI 2.0 twin, each unit with its BaseUnit exponents, the annotations' content the same
    (a chain element named in them, x1, is its array, x)."""
    fmi2, fmi3 = paths(built_fmus, name)
    md2, md3 = read_model_description(str(fmi2)), read_model_description(str(fmi3))
    assert md3.fmiVersion == "3.0" and md3.modelName == md2.modelName
    assert md3.guid and md3.guid != md2.guid
    units2 = {v.name: v.unit for v in md2.modelVariables}
    scalars = [v for v in md3.modelVariables if not v.dimensions and v.type == "Float64"
               and v.causality != "independent"]
    assert scalars and all(v.unit == units2[v.name] for v in scalars)
    trees = [ElementTree.fromstring(zipfile.ZipFile(f).read("modelDescription.xml"))
             for f in (fmi2, fmi3)]
    base2, base3 = ({u.get("name"): u.find("BaseUnit").attrib
                     for u in t.find("UnitDefinitions")} for t in trees)
    assert base3 and base3 == {k: base2[k] for k in base3}
    assert set(base3) == {v.unit for v in md3.modelVariables if v.unit}
    tools = {t.get("name"): [c.attrib for c in t.iter() if c is not t]
             for t in trees[0].findall("VendorAnnotations/Tool")}
    notes = {a.get("type"): [c.attrib for c in a.iter() if c is not a]
             for a in trees[1].findall("Annotations/Annotation")}
    if name in CHAIN[1:]:  # the controllers: x1 -> x; the rules "used when n >= i" go
        tools["org.gptc.timing"][0]["sample"] = "x"
        tools["org.gptc.inputs"] = [{}, {"name": "x1d", "optional": "true"},
                                    {"name": "x1d_d", "optional": "true"},
                                    {"name": "F", "optional": "true"}]
    assert notes == tools and (notes or name in ("ChainPlant", "AircraftPlant",
                                                 "FeedbackLinearization"))


@pytest.mark.parametrize("name", CHAIN)
def test_n_is_a_structural_parameter_that_sizes_the_chain_arrays(built_fmus, name):
    md = read_model_description(str(paths(built_fmus, name)[1]))
    n = next(v for v in md.modelVariables if v.name == "n")
    assert (n.type, n.causality, n.variability, n.start) == \
        ("UInt64", "structuralParameter", "fixed", "3")
    arrays = {v.name: v for v in md.modelVariables if v.dimensions}
    assert set(arrays) == ARRAYS[name]
    for v in arrays.values():
        assert [d.valueReference for d in v.dimensions] == [n.valueReference]
        assert v.type == "Float64" and len(v.start.split()) == 3, v.name


def _inputs(name, n):
    """The block's inputs of step k: {FMI 2.0 name: value}, varying with k."""
    if name == "ChainPlant":
        return lambda k: {"u": 0.02 * math.sin(0.3 * k)}
    if name == "PTObserver":
        return lambda k: {"x_n": 0.1 * math.cos(0.2 * k), "F": 0.01 * k, "u": -0.03 * k}
    if name == "AircraftPlant":
        return lambda k: {"dx_c": 0.01 * math.sin(k), "dy_c": -0.02, "dz_c": 0.001 * k}
    if name == "FeedbackLinearization":
        return lambda k: {"alpha": 0.2 + 1e-3 * k, "beta": 0.01, "bank": 0.5, "wx": 0.1,
                          "wy": -0.05, "wz": 0.02, "dx": 0.0, "dy": 0.01, "dz": -0.01,
                          "w_alpha": 0.3, "w_beta": -0.1 * k, "w_bank": 1.0}
    return lambda k: {**{f"x{i}": 0.05 / i + 1e-3 * k * (-1) ** i for i in range(1, n + 1)},
                      "x1d": 0.01 * math.sin(0.1 * k),
                      **{f"x1d_d{i}": 1e-3 * i * math.cos(0.1 * k) for i in range(1, n + 1)},
                      "F": 0.002 * k, "d_hat": -0.01}


#: parameters set on both twins (FMI 2.0 names): the chain arrays' elements among them
_PARAMETERS = {"ChainPlant": lambda n: {"x1_0": 0.4, f"x{n}_0": -0.3, "kick_time": 0.01,
                                        f"kick_x{n}": 0.2, "b": 50.0},
               "PTObserver": lambda n: {"e_hat0": 0.5},
               "AircraftPlant": lambda n: {"alpha_0": 0.3, "substeps": 3},
               "FeedbackLinearization": lambda n: {"qbar": 40000.0}}
_STEPS = [1e-3] * 20 + [2.5e-3] * 6 + [1e-3 / 3] * 4


def _twins(built_fmus, name, n, parameters):
    """[(md, vrs, FMU2Slave), (md2, vrs, Fmi3Twin)] of block ``name``, initialised with
    ``parameters`` (FMI 2.0 names) and chain order ``n`` (None: no n)."""
    fmi2, fmi3 = paths(built_fmus, name)
    md, vrs, fmu2 = entered(fmi2, f"fmi2_{name}", {**parameters, **({"n": n} if n else {})})
    fmu2.exitInitializationMode()
    twin = Fmi3Twin(fmi3, md, f"fmi3_{name}", n)
    twin.set(parameters)
    twin.fmu.enterInitializationMode(startTime=0.0)
    twin.fmu.exitInitializationMode()
    return [(md, vrs, fmu2), (md, vrs, twin)]


def _case(name, n):
    """(parameters, the FMI 2.0 output names compared: a chain output's first n elements)."""
    parameters = {**_PARAMETERS.get(name, lambda n: {"T": 2.0, "rhoT": 0.2})(n)}
    return parameters, lambda md: {v.name for v in md.modelVariables if v.causality == "output"
                                   and not (name == "ChainPlant" and v.name[1:].isdigit()
                                            and int(v.name[1:]) > n)}


@pytest.mark.parametrize("name,n", [(b, n) for b in CHAIN for n in range(1, 6)]
                         + [(b, None) for b in NAMES if b not in CHAIN])
def test_fmi3_equals_its_fmi2_twin_bit_for_bit(built_fmus, name, n):
    """Every output after initialisation and after every step (variable step sizes) the same
    double as the FMI 2.0 twin's, the run moving the outputs."""
    parameters, compared = _case(name, n)
    fmus = _twins(built_fmus, name, n, parameters)
    worst, changed = side_by_side(fmus, _inputs(name, n or 3), _STEPS,
                                  outputs=compared(fmus[0][0]))
    print(f"{name} n={n}: max |FMI 3.0 - FMI 2.0| = {worst!r} ({changed} outputs changed)")
    assert worst == 0.0 and changed > 0


def test_a_bad_parameter_is_an_error_at_exit_initialization_naming_it(built_fmus):
    """b = 0: fmi3ExitInitializationMode returns fmi3Error, the one Error logged names b (as the
    FMI 2.0 FMU's fmi2ExitInitializationMode); fmi3Reset brings the instance back."""
    messages = []
    twin = Fmi3Twin(paths(built_fmus, "GPTController")[1],
                    read_model_description(str(paths(built_fmus, "GPTController")[0])),
                    "bad_b", messages=messages)
    twin.set({"b": 0.0})
    twin.fmu.enterInitializationMode()
    with pytest.raises(FMICallException) as info:
        twin.fmu.exitInitializationMode()
    assert info.value.status == ERROR
    assert [m for m in messages if m[0] == ERROR] == [
        (ERROR, "ValueError: parameter b must be non-zero")], messages
    twin.fmu.reset()
    twin.fmu.enterInitializationMode()
    twin.fmu.exitInitializationMode()
    twin.doStep(0.0, 1e-3)
    twin.freeInstance()


def test_an_exception_in_a_step_is_fmi3error_with_its_message(built_fmus):
    """|beta| beyond max_abs_beta: FeedbackLinearization's step raises; fmi3DoStep returns
    fmi3Error and the message is logged as an Error."""
    messages = []
    fmi2, fmi3 = paths(built_fmus, "FeedbackLinearization")
    twin = Fmi3Twin(fmi3, read_model_description(str(fmi2)), "singular", messages=messages)
    twin.fmu.enterInitializationMode()
    twin.fmu.exitInitializationMode()
    twin.set({"beta": 1.55})
    with pytest.raises(FMICallException) as info:
        twin.doStep(0.0, 1e-3)
    assert info.value.status == ERROR
    assert [s for s, _ in messages] == [ERROR] and "beta" in messages[0][1], messages
    twin.freeInstance()


def test_a_non_finite_input_is_refused_at_set(built_fmus):
    """inf to x[2], NaN to d_hat: fmi3SetFloat64 returns fmi3Error with an Error naming the
    input, which keeps its value (as fmi2SetReal of the FMI 2.0 FMU); n outside 1..5 likewise
    refused."""
    messages = []
    fmi2, fmi3 = paths(built_fmus, "GPTController")
    twin = Fmi3Twin(fmi3, read_model_description(str(fmi2)), "nan_in", messages=messages)
    x = twin.vars["x"].valueReference
    twin.fmu.enterInitializationMode()
    twin.fmu.exitInitializationMode()
    for vr, values, words in ((x, [0.1, math.inf, 0.0], "input x[2] is not finite: inf: refused"),
                              (twin.vars["d_hat"].valueReference, [math.nan],
                               "input d_hat is not finite: nan: refused")):
        with pytest.raises(FMICallException) as info:
            twin.fmu.setFloat64([vr], values)
        assert info.value.status == ERROR and messages[-1][1].startswith(words), messages
        assert twin.fmu.getFloat64([x], nValues=3) == [0.05, 0.0, 0.0]
        twin.fmu.reset()
        twin.fmu.enterInitializationMode()
        twin.fmu.exitInitializationMode()
    twin.freeInstance()
    plant = Fmi3Twin(paths(built_fmus, "ChainPlant")[1],
                     read_model_description(str(paths(built_fmus, "ChainPlant")[0])), "n6",
                     messages=messages)
    plant.fmu.enterConfigurationMode()
    with pytest.raises(FMICallException) as info:
        plant.fmu.setUInt64([plant.vars["n"].valueReference], [6])
    assert info.value.status == ERROR
    assert messages[-1] == (ERROR, "structural parameter n must lie in 1..5, got 6: refused, "
                                   "n stays 3")
    plant.fmu.reset()
    assert plant.fmu.getUInt64([plant.vars["n"].valueReference]) == [3]
    plant.freeInstance()


@pytest.mark.parametrize("name,n", [("ChainPlant", 4), ("GPTController", 2),
                                    ("PTObserver", None), ("AircraftPlant", None)])
def test_an_fmu_state_round_trip_continues_bit_for_bit(built_fmus, name, n):
    """The state after 10 steps, serialised and restored after 10 more, continues as those 10
    did (the internal state goes along: a kick done, controls in flight, the observer's
    memory)."""
    parameters, compared = _case(name, n)
    (md, vrs, fmu2), (_, _, twin) = _twins(built_fmus, name, n, parameters)
    fmu2.terminate()
    fmu2.freeInstance()
    inputs, outs = _inputs(name, n or 3), sorted(compared(md))

    def run(k0):
        rows = []
        for k in range(k0, k0 + 10):
            twin.set(inputs(k))
            twin.doStep(k * 1e-3, 1e-3)
            rows.append(twin.getReal([vrs[o].valueReference for o in outs]))
        return rows

    run(0)
    state = twin.fmu.getFMUState()
    data = twin.fmu.serializeFMUState(state)
    twin.fmu.freeFMUState(state)
    first = run(10)
    run(20)
    restored = twin.fmu.deserializeFMUState(data)
    twin.fmu.setFMUState(restored)
    assert run(10) == first and first[0] != first[-1]
    twin.fmu.freeFMUState(restored)
    twin.freeInstance()
