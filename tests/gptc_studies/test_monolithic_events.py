"""Events in the monolithic reference (gptc_studies.monolithic) against the co-simulation of the plant
FMUs, bit for bit: state kicks, the chain's unmatched disturbance and matched pulses, the
aircraft's servo limits (with their warnings and a run they break), under Gauss-Seidel and
Jacobi; and the kick timing itself against the chain's exact solution (independent of both)."""

import logging
import math

import numpy as np
import pytest
from scipy.linalg import expm

from gptc.performance import EnvelopeViolation
from master import cosim
from gptc_studies import monolithic
from runs import load

ALGORITHMS = ["gauss-seidel", "jacobi"]
H = 1e-3


def _scenario(name, algorithm, stop, **plant):
    sc = load(name, algorithm=algorithm, stop=stop)
    sc.components["plant"].parameters.update(plant)
    return sc


def _equal(name, algorithm, stop, loop, **plant):
    co = cosim.simulate(_scenario(name, algorithm, stop, **plant))
    mono = loop(_scenario(name, algorithm, stop, **plant))
    assert co.names == mono.names
    assert np.max(np.abs(co.data - mono.data)) == 0.0
    return co


# -- the chain of Sec. 4.1 -------------------------------------------------------------------

CHAIN_EVENTS = {
    # kick_time off the grid: the rule "first t_k >= kick_time - h/2" picks t = 0.5
    "kicks": dict(kick_time=0.5004, kick_x1=0.03, kick_x2=-0.4, kick_x3=5.0),
    "kick on a grid point": dict(kick_time=0.7, kick_x2=0.2),
    "unmatched in x1'": dict(du_eq=1, du_const=0.05, du_sin_amp=0.2, du_sin_freq=3.0,
                             du_pulse_amp=0.5, du_pulse_start=0.4, du_pulse_width=0.1),
    "unmatched in x2'": dict(du_eq=2, du_pulse_amp=-2.0, du_pulse_start=0.3,
                             du_pulse_width=0.05),
    "matched pulse": dict(d_pulse_amp=20.0, d_pulse_start=0.45, d_pulse_width=0.1),
}


@pytest.mark.parametrize("algorithm", ALGORITHMS)
@pytest.mark.parametrize("event", list(CHAIN_EVENTS))
def test_chain_events_equal_the_cosimulation(built_fmus, event, algorithm):
    co = _equal("sec41_case_a", algorithm, 1.0, monolithic.run_chain_loop, **CHAIN_EVENTS[event])
    base = cosim.simulate(load("sec41_case_a", algorithm=algorithm, stop=1.0))
    assert not np.array_equal(co.data, base.data)  # the event did act


def _chain_rows(kick_timing, **plant):
    sc = _scenario("sec41_case_a", None, 0.6, **plant)
    return monolithic.run_chain_loop(sc, kick_timing=kick_timing)


@pytest.mark.parametrize("kick_time", [0.5, 0.5004, 0.49951])
def test_a_kick_acts_from_the_step_after_the_sample(kick_time):
    """FMU timing: with u_k computed from the unkicked sample, the kicked and unkicked runs first
    differ at t_(k+1) = 0.501, by exp(A h) kick (the chain is linear and both integrate the same
    u and d over the step), with A the chain's shift matrix; the sample at 0.5 is unchanged."""
    kick = np.array([0.03, -0.4, 5.0])
    base = _chain_rows("step")
    r = _chain_rows("step", kick_time=kick_time, kick_x1=kick[0], kick_x2=kick[1],
                    kick_x3=kick[2])
    t = r.column("time")
    cols = ["plant.x1", "plant.x2", "plant.x3"]
    diff = np.column_stack([r.column(c) - base.column(c) for c in cols])
    first = np.nonzero(np.any(diff != 0.0, axis=1))[0][0]
    assert t[first] == pytest.approx(0.501, abs=1e-12)
    A = np.diag([1.0, 1.0], 1)
    assert diff[first] == pytest.approx(expm(A * H) @ kick, rel=1e-9, abs=1e-12)


def test_a_kick_before_the_sample_is_seen_by_it():
    """kick_timing="sample" (no FMU counterpart): the state published at t = 0.5 is the unkicked
    one plus the kick exactly (up to the rounding of x + kick)."""
    kick = np.array([0.03, -0.4, 5.0])
    base = _chain_rows("sample")
    r = _chain_rows("sample", kick_time=0.5, kick_x1=kick[0], kick_x2=kick[1], kick_x3=kick[2])
    t = r.column("time")
    diff = np.column_stack([r.column(c) - base.column(c)
                            for c in ("plant.x1", "plant.x2", "plant.x3")])
    first = np.nonzero(np.any(diff != 0.0, axis=1))[0][0]
    assert t[first] == pytest.approx(0.5, abs=1e-12)
    assert diff[first] == pytest.approx(kick, rel=1e-12, abs=1e-15)


def test_kick_timing_is_checked():
    with pytest.raises(ValueError, match="kick_timing must be one of step, sample"):
        monolithic.ChainLoop(load("sec41_case_a", stop=0.01), kick_timing="between")


# -- the aircraft of Sec. 4.2 ----------------------------------------------------------------

DEG = math.pi / 180.0
AIRCRAFT_EVENTS = {
    "kicks": dict(kick_time=0.3, kick_alpha=0.1 * DEG, kick_beta=-0.05 * DEG,
                  kick_bank=0.2 * DEG, kick_wx=1.0 * DEG, kick_wy=-0.5 * DEG, kick_wz=2.0 * DEG),
    "moment pulse": dict(Mdz_pulse_amp=3000.0, Mdz_pulse_start=0.25, Mdz_pulse_width=0.05),
    "deflection limit": dict(delta_max=25.0 * DEG),
    "rate limit": dict(delta_rate_max=300.0 * DEG),
    "both limits": dict(delta_max=28.0 * DEG, delta_rate_max=400.0 * DEG),
}


def _plant_warnings(records):
    """The plant's warning messages as the master logged them ("[WARNING] plant t=...: msg")."""
    out = []
    for rec in records:
        text = rec.getMessage()
        if text.startswith("[WARNING] plant t="):
            out.append(text.split(": ", 1)[1])
    return out


@pytest.mark.parametrize("algorithm", ALGORITHMS)
@pytest.mark.parametrize("event", list(AIRCRAFT_EVENTS))
def test_aircraft_events_equal_the_cosimulation(built_fmus, caplog, event, algorithm):
    params = AIRCRAFT_EVENTS[event]
    with caplog.at_level(logging.WARNING, logger="gptc.master"):
        co = cosim.simulate(_scenario("sec42_aircraft", algorithm, 0.5, **params))
    warnings = []
    mono = monolithic.run_aircraft_loop(_scenario("sec42_aircraft", algorithm, 0.5, **params),
                                        warnings=warnings)
    assert co.names == mono.names
    assert np.max(np.abs(co.data - mono.data)) == 0.0
    assert warnings == _plant_warnings(caplog.records)
    if "limit" in event:
        assert warnings and all("servo limit active" in w for w in warnings)
        limit = params.get("delta_max")
        if limit:
            for s in ("dx", "dy", "dz"):
                assert np.max(np.abs(mono.column(f"plant.{s}"))) <= limit + 1e-15
    else:
        assert warnings == []


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_a_limit_that_breaks_the_envelope_fails_both_at_the_same_step(built_fmus, algorithm):
    """delta_max = 20 deg: the bank error reaches the envelope (Gauss-Seidel: t = 0.631 s, the
    README's figure); the reference raises the core's EnvelopeViolation with the same rows
    before it as the master's partial result, and the same warnings."""
    params = dict(delta_max=20.0 * DEG)
    with pytest.raises(cosim.SimulationError) as co:
        cosim.simulate(_scenario("sec42_aircraft", algorithm, 1.0, **params))
    warnings = []
    with pytest.raises(EnvelopeViolation) as mono:
        monolithic.run_aircraft_loop(_scenario("sec42_aircraft", algorithm, 1.0, **params),
                                     warnings=warnings)
    a, b = co.value.partial, mono.value.partial
    assert a.names == b.names and a.data.shape == b.data.shape
    assert np.max(np.abs(a.data - b.data)) == 0.0
    if algorithm == "gauss-seidel":
        assert f"t = {a.data[-1, 0]:.6g}" == "t = 0.631"
    assert "envelope" in str(co.value) and str(mono.value) in str(co.value)
    for w in warnings:
        assert f"plant: {w}" in str(co.value)


SAVE_CASES = {
    "sec41_case_a": (monolithic.ChainLoop, dict(kick_time=0.35, kick_x2=0.3, du_eq=1,
                                                du_pulse_amp=0.5, du_pulse_start=0.37,
                                                du_pulse_width=0.02, d_pulse_amp=5.0,
                                                d_pulse_start=0.4, d_pulse_width=0.01),
                     "controller"),
    "sec42_aircraft": (monolithic.AircraftLoop, dict(kick_time=0.35, kick_alpha=0.1 * DEG,
                                                     Mdx_pulse_amp=500.0, Mdx_pulse_start=0.36,
                                                     Mdx_pulse_width=0.02), "ctl_alpha"),
}


@pytest.mark.parametrize("kick_timing", ["step", "sample"])
@pytest.mark.parametrize("name", list(SAVE_CASES))
def test_saved_state_continues_as_an_uninterrupted_run(name, kick_timing):
    """state() / restore(): a loop saved at t = 0.3 s without events and restored into a loop
    whose plant has a kick at 0.35 s (and pulses after it) continues exactly as a run with those
    events from the start; a state of another loop (other controller parameters), or one past
    the restoring loop's kick, is refused."""
    Loop, events, controller = SAVE_CASES[name]
    full = Loop(_scenario(name, None, 0.5, **events), kick_timing).run()
    first = Loop(_scenario(name, None, 0.5), kick_timing)
    first.run(300)
    later = Loop(_scenario(name, None, 0.5, **events), kick_timing)
    later.restore(first.state())
    rest = later.run()
    assert np.max(np.abs(rest.data - full.data[300:])) == 0.0
    other = load(name, stop=0.5)
    other.components[controller].parameters["eps"] = 1e-3
    with pytest.raises(ValueError, match="another loop"):
        Loop(other, kick_timing).restore(first.state())
    with pytest.raises(ValueError, match="past this loop's kick"):
        Loop(_scenario(name, None, 0.5, **{**events, "kick_time": 0.2}),
             kick_timing).restore(first.state())
