"""Sampled-data timing (gptc.timing, master.timing_rules): the prediction over a computation delay and
the observer's input delay against independent computations, the steps the master derives for
every stepping of the Sec. 4.1 and 4.2 loops (counted by hand here), and the closed loop under
Jacobi and under every Gauss-Seidel order."""

import itertools
import json
import zipfile

import numpy as np
import pytest
from scipy.linalg import expm

from gptc.chain import ChainPlant
from gptc.disturbance import Disturbance
from gptc.timing import DelayCompensator, InputDelay, chain_step, shift_reference
from master import cosim, scenario
from runs import SCENARIOS, cosim_run, load, mono_run


# -- gptc.timing ---------------------------------------------------------------------------------

@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_chain_step_is_the_exact_solution(n):
    """Against the matrix exponential of the augmented system [x; w]' = [[A, e_n], [0, 0]] [x; w]."""
    rng = np.random.default_rng(n)
    A = np.zeros((n + 1, n + 1))
    for i in range(n):
        A[i, i + 1] = 1.0  # x_i' = x_(i+1); x_n' = w (column n); w' = 0
    for h in (1e-3, 0.05, 0.7):
        x, w = rng.uniform(-3, 3, n), rng.uniform(-50, 50)
        exact = expm(A * h) @ np.append(x, w)
        assert chain_step(list(x), w, h) == pytest.approx(exact[:n], rel=1e-12, abs=1e-12)


def test_reference_shift_is_exact_for_polynomials():
    coeffs = [0.3, -1.2, 0.5, 2.0]  # x1d(t) = sum c_j t^j, degree 3 = n
    poly = np.polynomial.Polynomial(coeffs)
    derivs = lambda t: [poly.deriv(j)(t) if j else poly(t) for j in range(4)]
    assert shift_reference(derivs(0.4), 0.25) == pytest.approx(derivs(0.65), rel=1e-13)
    assert shift_reference([1.0, 0.0, 0.0], 0.1) == [1.0, 0.0, 0.0]


def test_prediction_equals_the_plant_with_the_controls_in_flight():
    """The chain plant (RK4, exact for a constant d) driven by the m controls in flight ends where
    DelayCompensator predicts, from the state it started from."""
    h, b, d = 1e-3, 100.0, 0.7
    for m in (1, 2, 3):
        comp = DelayCompensator(m, initial=0.0)
        for u in (12.0, -40.0, 5.5)[:m]:
            comp.push(u)
        x0 = [2.0, 1.0, -0.5]
        plant = ChainPlant(3, b, x0, Disturbance(const=d, sin_amp=0.0), substeps=10)
        for k, u in enumerate(comp.in_flight):
            plant.step(k * h, h, u / b)
        x_pred, ref = comp.predict(x0, [0.0, 0.0, 0.0, 0.0], 0.0, d, h)
        assert x_pred == pytest.approx(plant.x, rel=1e-12, abs=1e-12)
        assert ref == [0.0, 0.0, 0.0, 0.0]


def test_no_delay_is_the_identity():
    comp, line = DelayCompensator(0), InputDelay(0)
    x, ref = [1.0, 2.0], [0.5, 0.1, 0.0]
    assert comp.predict(x, ref, 3.0, 4.0, 1e-3) == (x, ref)
    assert [line(v) for v in (1.0, 2.0, 3.0)] == [1.0, 2.0, 3.0]


def test_input_delay_returns_the_value_read_m_steps_earlier():
    line = InputDelay(2)
    assert [line(v) for v in (1.0, 2.0, 3.0, 4.0, 5.0)] == [1.0, 1.0, 1.0, 2.0, 3.0]
    saved = line.state()
    other = InputDelay(2)
    other.restore(json.loads(json.dumps(saved)))
    assert [other(v) for v in (6.0, 7.0)] == [4.0, 5.0]


@pytest.mark.parametrize("bad", [-1, 1.5, True, 101, "1"])
def test_delays_are_small_non_negative_integers(bad):
    with pytest.raises(ValueError, match="delay_steps must be an integer in 0..100"):
        DelayCompensator(bad)


# -- master.timing_rules: the steps derived from the stepping, counted by hand ------------------------

def _derived(sc):
    return {(c.name, p): v for c in sc.components.values() for p, v in c.derived.items()}


# Sec. 4.1 loop.  A connection A -> B has lag 0 if A steps before B (Gauss-Seidel), else 1;
# every connection has lag 1 under Jacobi.  Controller: delay = lag(controller -> plant) +
# lag(plant -> controller) - 1.  Observer: lag(plant -> observer) + lag(controller -> plant)
# - lag(controller -> observer).
CHAIN_EXPECTED = {
    ("observer", "controller", "plant"): (0, 0),
    ("observer", "plant", "controller"): (0, 1),
    ("controller", "observer", "plant"): (0, 1),
    ("controller", "plant", "observer"): (0, 0),
    ("plant", "observer", "controller"): (0, 0),
    ("plant", "controller", "observer"): (0, 1),
    "jacobi": (1, 1),
}


@pytest.mark.parametrize("order", list(CHAIN_EXPECTED))
def test_chain_delays_follow_the_stepping(built_fmus, order):
    if order == "jacobi":
        sc = load("sec41_case_a", algorithm="jacobi")
    else:
        sc = _load_ordered("sec41_case_a", order)
    delay, u_delay = CHAIN_EXPECTED[order]
    assert _derived(sc) == {("controller", "delay_steps"): delay, ("observer", "u_delay"): u_delay}
    assert sc.notes == []


def test_aircraft_delays_under_jacobi_count_the_linearisation(built_fmus):
    gs, jac = load("sec42_aircraft"), load("sec42_aircraft", algorithm="jacobi")
    for ch in ("alpha", "beta", "bank"):
        assert gs.components[f"ctl_{ch}"].derived == {"delay_steps": 0}
        assert gs.components[f"obs_{ch}"].derived == {"u_delay": 0}
        assert jac.components[f"ctl_{ch}"].derived == {"delay_steps": 2}
        assert jac.components[f"obs_{ch}"].derived == {"u_delay": 2}


def test_a_value_the_scenario_sets_is_kept_with_a_note(built_fmus):
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    data["algorithm"] = "jacobi"
    data["components"]["controller"]["parameters"]["delay_steps"] = 0
    sc = scenario.from_dict(data, base=SCENARIOS)
    assert sc.components["controller"].start("delay_steps") == 0
    assert sc.components["controller"].derived == {}
    assert sc.notes == ["components.controller.parameters.delay_steps = 0 is kept, but the "
                        "jacobi stepping of these connections implies 1"]
    assert sc.components["observer"].derived == {"u_delay": 1}


def test_blocks_declare_their_timing_parameters(built_fmus):
    for name, rule in (("GPTController", 'kind="computation" parameter="delay_steps" '
                                          'sample="x1" output="u_cmd"'),
                       ("FAPTCController", 'parameter="delay_steps"'),
                       ("NATCCController", 'parameter="delay_steps"'),
                       ("PTObserver", 'kind="input" parameter="u_delay" input="u" sample="x_n"')):
        with zipfile.ZipFile(built_fmus / f"{name}.fmu") as z:
            xml = z.read("modelDescription.xml").decode()
        assert '<Tool name="org.gptc.timing">' in xml and rule in xml, name


def test_a_malformed_timing_rule_is_a_scenario_error(built_fmus, tmp_path):
    bad = tmp_path / "GPTController.fmu"
    with zipfile.ZipFile(built_fmus / "GPTController.fmu") as src, \
            zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'sample="x1" ', b"")
            dst.writestr(item, data)
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    for comp in data["components"].values():
        comp["fmu"] = str((SCENARIOS / comp["fmu"]).resolve())
    data["components"]["controller"]["fmu"] = str(bad)
    with pytest.raises(scenario.ScenarioError, match="components.controller.fmu: cannot read "
                       "the modelDescription.xml .*malformed org.gptc.timing rule"):
        scenario.from_dict(data, base=tmp_path)


# -- the closed loop whatever the stepping ----------------------------------------------------

def _load_ordered(name, order):
    data = json.loads((SCENARIOS / f"{name}.json").read_text())
    data["order"] = list(order)
    return scenario.from_dict(data, base=SCENARIOS)


@pytest.mark.parametrize("order", [o for o in itertools.permutations(
    ["observer", "controller", "plant"]) if o != ("observer", "controller", "plant")])
def test_every_gauss_seidel_order_keeps_the_loop(built_fmus, order):
    """With the derived delays any order converges as the paper's loop does (measured: residual
    6.8e-11 or 2.1e-10 after T; observer error 1.5e-3 or 5.0e-4 after T1: an order with the
    plant before the observer gives it the fresher sample)."""
    r = cosim.simulate(_load_ordered("sec41_case_a", order))
    t = r.column("time")
    assert np.max(np.abs(r.column("plant.x1")[t >= 3.0])) < 1e-9
    assert np.max(np.abs(r.column("plant.d") - r.column("observer.d_hat"))[t >= 1.0]) < 1.6e-3


@pytest.mark.parametrize("case", ["sec41_case_a", "sec42_aircraft"])
def test_jacobi_cosimulation_equals_its_monolithic_reference(built_fmus, case):
    co, mono = cosim_run(case, algorithm="jacobi"), mono_run(case, algorithm="jacobi")
    assert co.names == mono.names
    assert np.max(np.abs(co.data - mono.data)) == 0.0
