"""The paper's comparison (Sec. 4, Remarks 3-6) as measured properties: the proposed controller
against the FAPTC and NATCC baselines (gptc.baselines), on Sec. 4.1 cases (a) and (b), the
aircraft, late perturbations ("global" claim) and a sweep over T.  Claims that do not hold in this
implementation are expected failures carrying the measured figure (README, "Comparison")."""

import json

import pytest

from gptc.performance import EnvelopeViolation
from master import cosim, scenario
from gptc_studies import monolithic
from gptc_studies.compare import VARIANTS, variant
from gptc_studies.metrics import perturbation_time
from gptc_studies.metrics import stays_below, tracking_metrics
from runs import SCENARIOS

GPT, FAPTC, NATCC = VARIANTS


def run_variant(name, label, stop=None, **plant):
    data = json.loads((SCENARIOS / f"{name}.json").read_text())
    if stop:
        data["experiment"]["stop"] = stop
    data["components"]["plant"]["parameters"].update(plant)
    vdata, _ = variant(data, VARIANTS[label], SCENARIOS)
    return data, cosim.simulate(scenario.from_dict(vdata, base=SCENARIOS))


@pytest.fixture(scope="module", params=["sec41_case_a", "sec41_case_b"])
def chain_metrics(request, built_fmus):
    out = {}
    for label in VARIANTS:
        data, r = run_variant(request.param, label)
        out[label] = tracking_metrics(r, "controller", 3.0, 0.1)
    return out


def test_proposed_and_faptc_stay_inside_the_envelope(chain_metrics):
    assert chain_metrics[GPT].envelope_left_at is None
    assert chain_metrics[FAPTC].envelope_left_at is None


def test_natcc_leaves_the_envelope(chain_metrics):
    """Allowed by the paper (Fig. 2) and measured: at t = 0.588 s (a) and 0.308 s (b)."""
    assert chain_metrics[NATCC].envelope_left_at is not None


def test_proposed_residual_is_far_below_faptcs(chain_metrics):
    """Measured residual max |Delta1| over [T, 10 s]: 6.8e-11 against 1.1e-4 (a) and 1.5e-4 (b),
    a ratio of 1.7e6 and 2.2e6."""
    ratio = chain_metrics[FAPTC].residual_after_T / chain_metrics[GPT].residual_after_T
    assert ratio > 1e5


def test_proposed_converges_faster_than_both(chain_metrics):
    """Time to stay below 1e-3: 1.30 s against 2.20 (FAPTC) and 3.09 (NATCC) in case (a)."""
    t = {k: m.t_below_1e3 for k, m in chain_metrics.items()}
    assert t[GPT] < t[FAPTC] and t[GPT] < t[NATCC] and t[GPT] < 3.0


def test_natcc_chatters_near_T(chain_metrics):
    """Total variation of u after T: 346 (NATCC) against 4.7 (proposed) in case (a)."""
    assert chain_metrics[NATCC].tv_u_after_T > 20 * chain_metrics[GPT].tv_u_after_T


def test_aircraft_proposed_and_faptc_inside_envelope_and_residual_ratio(built_fmus):
    """6 s of the Sec. 4.2 scenario: both keep every channel inside rho(t); the proposed
    residual over [T, 6 s] is smaller in every channel (see the README table for the ratios)."""
    metrics = {}
    for label in (GPT, FAPTC):
        _, r = run_variant("sec42_aircraft", label, stop=6.0)
        metrics[label] = {ch: tracking_metrics(r, f"ctl_{ch}", 3.0, 0.3)
                          for ch in ("alpha", "beta", "bank")}
    for ch in ("alpha", "beta", "bank"):
        assert metrics[GPT][ch].envelope_left_at is None
        assert metrics[FAPTC][ch].envelope_left_at is None
        assert metrics[GPT][ch].residual_after_T < metrics[FAPTC][ch].residual_after_T / 10


@pytest.mark.parametrize("name", ["global_pulse_chain_kick", "global_pulse_chain_unmatched"])
def test_proposed_reconverges_within_T_after_a_late_perturbation(built_fmus, name):
    """Kick x1 += 0.05 at t0 = 5 s: back below 1e-6 after 1.24 s; unmatched pulse 0.5 in x1'
    over [5, 5.1] s: after 1.30 s (T = 3 s), at h = 1 ms, eps = 1e-6 (both inside the domain the
    study measured at every h and eps).  FAPTC does not get below 1e-6 in the 5 s left."""
    data = json.loads((SCENARIOS / f"{name}.json").read_text())
    t0 = perturbation_time(data)
    assert t0 == 5.0
    out = {}
    for label in (GPT, FAPTC):
        _, r = run_variant(name, label)
        out[label] = tracking_metrics(r, "controller", 3.0, 0.1, t0)
    assert out[GPT].reconvergence is not None and out[GPT].reconvergence < 3.0
    assert out[GPT].envelope_left_at is None
    assert out[FAPTC].reconvergence is None


@pytest.mark.xfail(strict=True, raises=cosim.SimulationError, reason=(
    "measured: a kick of x1 by 0.09 (0.9 rhoT) at t0 = 5 s drives |Delta1| to the envelope at "
    "t = 5.043 s (0.203 > rho = 0.1): near the boundary the tan-transform gain k1 is ~60x its "
    "value at zero and the loop sampled at h = 1 ms overshoots, whatever eps (domain study, "
    "README 'Late perturbations'); at h = 0.1 ms it reconverges (next test)"))
def test_proposed_reconverges_after_a_kick_near_the_envelope(built_fmus):
    _, r = run_variant("global_pulse_chain_kick", GPT, kick_x1=0.09)
    assert tracking_metrics(r, "controller", 3.0, 0.1, 5.0).reconvergence < 3.0


def test_the_kick_near_the_envelope_reconverges_with_a_smaller_step(built_fmus):
    """The same kick (x1 to 0.9 rhoT at t0 = 5 s) with h = 0.1 ms (plant RK4 sub-step 0.1 ms as
    at 1 ms): back below 1e-6 within T (measured 1.54 s), inside the envelope throughout; the
    monolithic reference, which equals the co-simulation bit for bit with kicks
    (tests/gptc_studies/test_monolithic_events.py)."""
    data = json.loads((SCENARIOS / "global_pulse_chain_kick.json").read_text())
    data["components"]["plant"]["parameters"].update(kick_x1=0.09, substeps=1)
    data["experiment"].update(step=1e-4, stop=8.5)
    data["record"] = [f"controller.{v}" for v in ("delta1", "rho", "u", "u_cmd")]
    r = monolithic.run_chain_loop(scenario.from_dict(data, base=SCENARIOS))
    m = tracking_metrics(r, "controller", 3.0, 0.1, 5.0)
    assert m.envelope_left_at is None
    assert m.reconvergence is not None and m.reconvergence < 3.0


def _settling(T, x1, x2):
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    data["components"]["controller"]["parameters"]["T"] = T
    data["components"]["plant"]["parameters"].update(x1_0=x1, x2_0=x2)
    data["experiment"]["stop"] = T + 0.5
    r = monolithic.run_chain_loop(scenario.from_dict(data, base=SCENARIOS))
    return stays_below(r.column("time"), r.column("plant.x1"), 1e-6)


@pytest.mark.parametrize("T,x1,x2", [(1.0, 4.0, 2.0), (1.0, -4.0, -2.0), (2.0, 4.0, -2.0),
                                     (3.0, -2.0, 2.0)])
def test_settling_time_stays_below_T(built_fmus, T, x1, x2):
    t = _settling(T, x1, x2)
    assert t is not None and t < T


@pytest.mark.xfail(strict=True, raises=EnvelopeViolation, reason=(
    "measured (gptc sensitivity): with T = 5 s and x(0) = (2, 2, 0) the error reaches the "
    "envelope: the slower law (gains ~ 1/T) lets x1 run outward at 2/s faster than the sampled "
    "barrier reacts; the other 11 initial conditions settle by 3.23 s < T"))
def test_settling_time_stays_below_T_for_T5_from_2_2(built_fmus):
    assert _settling(5.0, 2.0, 2.0) < 5.0


def test_aircraft_proposed_reconverges_within_T_after_a_late_kick(built_fmus):
    """global_pulse_aircraft: alpha += 0.15 deg and wz += 1 deg/s at t0 = 8 s; alpha is back below
    1e-6 deg after 0.95 s (T = 3 s) and no channel leaves its envelope."""
    data = json.loads((SCENARIOS / "global_pulse_aircraft.json").read_text())
    r = cosim.simulate(scenario.from_dict(data, base=SCENARIOS))
    t0 = perturbation_time(data)
    for ch in ("alpha", "beta", "bank"):
        m = tracking_metrics(r, f"ctl_{ch}", 3.0, 0.3, t0)
        assert m.envelope_left_at is None
        assert m.reconvergence is not None and m.reconvergence < 3.0, ch
