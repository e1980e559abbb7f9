"""fmi2Reset and the FMU state across an event, at the FMU boundary (fmpy's FMU2Slave):

- fmi2Reset returns every FMU (the Python blocks and the C plant) to the state of a fresh
  instance: after non-default parameters (every non-zero Real parameter times 1.05, which keeps
  each in its range) and inputs, 20 steps and fmi2Reset, the instance initialised with nothing
  set gives, step by step, the same values of every Real and Integer variable as a new instance
  (FMI 2.0: after fmi2Reset "all variables have their default values");
- a state saved before a plant's kick (the aircraft's with a servo rate limit acting) and
  restored after it replays the kick: the outputs after the restore equal those of the first
  pass through the event, and differ from a pass without the kick (the test can fail)."""

import math

import pytest

from fmu_slaves import instantiate

from boundary_fuzz import NAMES  # every FMU of the project
H = 1e-3


def _start(fmu, params=None):
    """fmi2SetupExperiment, the parameters {valueReference: value} set, initialisation."""
    fmu.setupExperiment(startTime=0.0)
    if params:
        fmu.setReal(list(params), list(params.values()))
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()


def _variables(md, causality=None):
    """(Real, Integer) value references of the variables (of that causality if given)."""
    chosen = [v for v in md.modelVariables if causality in (None, v.causality)]
    return ([v.valueReference for v in chosen if v.type == "Real"],
            [v.valueReference for v in chosen if v.type == "Integer"])


def _steps(fmu, md, k0, k1, inputs=None, causality=None):
    """Steps k0..k1-1 with the Real inputs at ``inputs`` {vr: value} (default: their starts,
    plus 1e-3 sin(k)); the Real and Integer values (of ``causality``) after each step."""
    ins = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    reals, ints = _variables(md, causality)
    rows = []
    for k in range(k0, k1):
        values = inputs or {v.valueReference: float(v.start) + 1e-3 * math.sin(k + i)
                            for i, v in enumerate(ins)}
        fmu.setReal(list(values), list(values.values()))
        fmu.doStep(k * H, H)
        rows.append((fmu.getReal(reals), fmu.getInteger(ints)))
    return rows


def _close(fmu):
    fmu.terminate()
    fmu.freeInstance()


@pytest.mark.parametrize("name", NAMES)
def test_reset_returns_to_a_fresh_instance(built_fmus, name):
    path = built_fmus / f"{name}.fmu"
    md, used = instantiate(path, f"reset_{name}")
    changed = {v.valueReference: 1.05 * float(v.start) for v in md.modelVariables
               if v.causality == "parameter" and v.type == "Real" and v.start is not None
               and float(v.start) != 0.0 and math.isfinite(float(v.start))}
    assert changed
    ins = {v.valueReference: float(v.start) + 0.3 for v in md.modelVariables
           if v.causality == "input" and v.type == "Real"}
    _start(used, changed)
    altered = _steps(used, md, 0, 20, ins)
    used.reset()
    _start(used)
    after_reset = _steps(used, md, 0, 20)
    _close(used)
    md, fresh = instantiate(path, f"fresh_{name}")
    _start(fresh)
    expected = _steps(fresh, md, 0, 20)
    _close(fresh)
    assert after_reset == expected
    assert altered != expected  # the parameters and inputs did change the values


def _by_name(md, values):
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return {vr[k]: v for k, v in values.items()}


EVENTS = {  # FMU: (parameters, inputs) with an event at t = 0.1 s (step 100)
    "ChainPlant": ({"kick_time": 0.1, "kick_x1": 0.5, "kick_x2": -0.2}, {}),
    "CChainPlant": ({"kick_time": 0.1, "kick_x1": 0.5, "kick_x2": -0.2}, {}),
    # kick of alpha and wz at 0.1 s; a 0.2 rad/s rate limit on the 0.05 rad commands
    "AircraftPlant": ({"kick_time": 0.1, "kick_alpha": 0.05, "kick_wz": 0.1,
                       "delta_rate_max": 0.2}, {"dx_c": 0.05, "dy_c": -0.05, "dz_c": 0.02}),
}


@pytest.mark.parametrize("name", sorted(EVENTS))
def test_a_state_saved_before_an_event_replays_it_after_a_restore(built_fmus, name):
    """Save at step 50 (t = 0.05 s), run through the kick at 0.1 s to step 150, restore,
    run again (also through a serialised copy): identical; without the kick: different."""
    params, inputs = EVENTS[name]
    path = built_fmus / f"{name}.fmu"
    md, fmu = instantiate(path, f"event_{name}")
    _start(fmu, _by_name(md, params))
    ins = _by_name(md, inputs) or None
    _steps(fmu, md, 0, 50, ins)
    state = fmu.getFMUstate()
    blob = fmu.serializeFMUstate(state)
    first = _steps(fmu, md, 50, 150, ins, "output")
    fmu.setFMUstate(state)
    again = _steps(fmu, md, 50, 150, ins, "output")
    fmu.setFMUstate(fmu.deSerializeFMUstate(blob))
    third = _steps(fmu, md, 50, 150, ins, "output")
    fmu.freeFMUstate(state)
    _close(fmu)
    assert again == first
    assert third == first
    quiet = {k: v for k, v in params.items() if not k.startswith("kick_")}
    md, plain = instantiate(path, f"plain_{name}")
    _start(plain, _by_name(md, quiet))
    no_kick = _steps(plain, md, 0, 150, ins, "output")[50:]
    _close(plain)
    assert no_kick[:49] == first[:49] and no_kick[-1] != first[-1]  # the kick is the event
