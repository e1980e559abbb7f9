"""The guarantee report (gptc_studies/guarantee/): its sampling criteria against independent
derivations, the verdicts of the paper's runs and of the four runs outside the conditions, the
domain study condition, bad input, and run.py --guarantee."""

import json
import math

import numpy as np
import pytest

from gptc.laws import PTLaw
from master import run as run_mod
from gptc_studies.guarantee import APPLIES_MET, DOES_NOT_APPLY, criteria, domain
from gptc_studies.guarantee import cli as gcli
from gptc_studies.guarantee.paper_runs import run_variant

from runs import SCENARIOS

NO_STUDY = SCENARIOS / "no_such_domain_study.json"


# ------------------------------------------------------------------ criteria (no FMU)

def test_sampling_bound_matches_the_analytic_limits_for_n_1_and_2():
    """c_1 = 2 (forward Euler of e' = -w e: |1 - h w| < 1) and c_2 = 1 (Jury's test on the
    sampled double integrator with both poles at -w: 1 + trace + det = 4 - 4 h w > 0)."""
    assert criteria.zoh_chain_limit(1) == pytest.approx(2.0, abs=1e-8)
    assert criteria.zoh_chain_limit(2) == pytest.approx(1.0, abs=1e-8)


def _held_chain_growth(n: int, hw: float, steps: int = 400) -> float:
    """|x| after `steps` sample-and-hold steps of x^(n) = u, u = -K x(t_k) (poles at -1),
    integrated with a fine RK4 inside each step (not the exact discretisation)."""
    k = np.array([math.comb(n, i) for i in range(n, 0, -1)], dtype=float)
    x = np.zeros(n)
    x[0] = 1.0
    sub = 40
    dt = hw / sub
    for _ in range(steps):
        u = -float(k @ x)

        def f(y):
            return np.append(y[1:], u)
        for _ in range(sub):
            a = f(x)
            b = f(x + dt / 2 * a)
            c = f(x + dt / 2 * b)
            d = f(x + dt * c)
            x = x + dt / 6 * (a + 2 * b + 2 * c + d)
    return float(np.max(np.abs(x)))


def test_sampled_third_order_chain_decays_below_c3_and_grows_above():
    """The held-input chain of order 3 simulated by RK4 (independent of the eigenvalue test):
    stable at 0.95 c_3, unstable at 1.05 c_3, c_3 = 0.675."""
    c3 = criteria.zoh_chain_limit(3)
    assert 0.67 < c3 < 0.68
    assert _held_chain_growth(3, 0.95 * c3) < 1e-2
    assert _held_chain_growth(3, 1.05 * c3) > 1.0


def test_slope_of_the_regularised_law_at_zero_is_a_plus_b_eps_power_minus_alpha():
    """d/de [e (e^2 + eps^2)^(-alpha/2)] = eps^(-alpha) at e = 0, so u_pt'(0) = -(a + b
    eps^(-alpha)) (the c term's slope eps^alpha is included); unbounded for eps = 0."""
    law = PTLaw(0.38, 3.0, 1.0, 1.0, 1.0, N=3, eps=1e-6)
    expected = law.a + law.b * 1e-6 ** -0.38 + law.c * 1e-6 ** 0.38
    assert criteria.law_slope_at_zero(law) == pytest.approx(expected, rel=1e-9)
    assert math.isinf(criteria.law_slope_at_zero(PTLaw(0.38, 3.0, 1.0, 1.0, 1.0)))


@pytest.mark.parametrize("h", [1e-3, 1e-2])
def test_observer_floor_is_the_amplitude_forward_euler_ends_in(h):
    """e_(k+1) = e_k + h u_pt1(e_k) from e = 1 (Table 1 observer) ends in a 2-cycle whose
    amplitude is (h b1 / (2 - h a1))^(1/alpha1) to 5 %."""
    law = PTLaw(0.2, 1.0, 2.0, 1.0, 1.0)
    e = 1.0
    for _ in range(int(3.0 / h)):
        e = e + h * law(e)
    assert abs(e) == pytest.approx(criteria.observer_floor(law, h), rel=0.05)


# ------------------------------------------------------------------ verdicts (FMUs)

def _controllers(rep):
    return [c for c in rep.channels if c.kind == "controller"]


def _violated(channel):
    return [x.name for x in channel.conditions if x.status == "violated"]


@pytest.mark.parametrize("stem", ["sec41_case_a", "sec41_case_b"])
def test_sec41_guarantee_applies_and_is_met(built_fmus, stem):
    """Sec. 4.1 (Table 1, h = 1 ms): every condition met, every channel 'applies and is met';
    the run settles below 1e-6 before the Lemma 1 time from V_n(0), itself below 2T/pi < T."""
    rep = run_variant(stem, domain_path=NO_STUDY)
    assert [c.verdict for c in rep.channels] == [APPLIES_MET] * 2
    ctl = rep.channel("controller")
    assert not _violated(ctl)
    assert ctl.achieved["t_tol"] < ctl.theory["lemma1"] < ctl.theory["2T/pi"] < ctl.theory["T"]
    obs = rep.channel("observer")
    assert obs.achieved["t_tol"] < obs.theory["lemma1"] < obs.theory["T"]


def test_sec42_guarantee_applies_and_is_met_for_all_six_channels(built_fmus):
    """The aircraft (Table 3): six channels, all 'applies and is met'; alpha and bank settle
    before their Lemma 1 times (beta starts on its command, V0 = 0: only the coupling moves it)."""
    rep = run_variant("sec42_aircraft", domain_path=NO_STUDY)
    assert len(rep.channels) == 6
    assert all(c.verdict == APPLIES_MET for c in rep.channels), [c.because for c in rep.channels]
    for name in ("ctl_alpha", "ctl_bank"):
        c = rep.channel(name)
        assert c.achieved["t_tol"] < c.theory["lemma1"] < c.theory["T"]


def test_h_10ms_violates_the_sampling_criterion_near_zero_and_the_run_shows_it(built_fmus):
    """h = 10 ms: h (a + b eps^-alpha) = 3.0 > c_3 = 0.675, so the guarantee does not apply;
    the run rings at the sampling-limited amplitude (max |x1| after T 2.2e-4, against 6.8e-11
    at 1 ms) and |x1| never stays below 1e-6 before T.  The observer's floor (1.1e-6) is above
    the tolerance too."""
    rep = run_variant("sec41_case_a", lambda d: d["experiment"].update(step=0.01),
                      domain_path=NO_STUDY)
    ctl = rep.channel("controller")
    assert ctl.verdict == DOES_NOT_APPLY
    assert _violated(ctl) == ["sampling near zero"]
    cond = next(x for x in ctl.conditions if x.name == "sampling near zero")
    assert cond.short.startswith("3.02")
    assert not ctl.outcome_met
    assert ctl.achieved["t_tol"] is None or ctl.achieved["t_tol"] > 3.0
    assert ctl.achieved["residual_after_T"] > 1e-5
    obs = rep.channel("observer")
    assert obs.verdict == DOES_NOT_APPLY
    assert _violated(obs) == ["observer sampling floor below tol"]


def test_servo_limit_that_breaks_the_envelope_is_the_condition_that_explains_it(built_fmus):
    """A 20 deg servo limit on the aircraft (Table 3 gains): the commands exceed it from t = 0,
    the bank error reaches the envelope at t = 0.631 s; every controller channel 'does not
    apply', the earliest violated condition being the actuators'."""
    rep = run_variant("sec42_aircraft", lambda d: (
        d["components"]["plant"]["parameters"].update(delta_max=math.radians(20.0)),
        d["experiment"].update(stop=2.0)), domain_path=NO_STUDY)
    assert rep.failure is not None and "EnvelopeViolation" in rep.failure
    assert rep.failure_time == pytest.approx(0.631)
    for c in _controllers(rep):
        assert c.verdict == DOES_NOT_APPLY
        assert c.because.startswith("actuators within their limits violated")
        cond = next(x for x in c.conditions if x.name == "actuators within their limits")
        assert cond.onset == 0.0
    assert not rep.channel("ctl_bank").outcome_met
    assert any(a.within is False for a in rep.actuators)


def test_late_kick_that_fails_gets_the_sampling_condition_near_the_envelope(built_fmus):
    """x1 kicked by 0.09 (0.9 rhoT) at t0 = 5 s: h k1 crosses c_3 within a few steps after the
    kick (before the error reaches the envelope at 5.043 s): 'does not apply' by the sampling
    criterion near the envelope; the same kick by 0.05 reconverges within T (applies, met)."""
    rep = run_variant("global_pulse_chain_kick", lambda d: d["components"]["plant"][
        "parameters"].update(kick_x1=0.09), domain_path=NO_STUDY)
    ctl = rep.channel("controller")
    assert ctl.verdict == DOES_NOT_APPLY
    assert "sampling near the envelope" in _violated(ctl)
    cond = next(x for x in ctl.conditions if x.name == "sampling near the envelope")
    assert 5.0 < cond.onset < rep.failure_time < 5.1
    dom = next(x for x in ctl.conditions if x.name.startswith("late perturbation"))
    assert dom.status == "unknown" and "no domain study available" in dom.detail
    ok = run_variant("global_pulse_chain_kick", domain_path=NO_STUDY).channel("controller")
    assert ok.verdict == APPLIES_MET and ok.achieved["reconvergence"] < 3.0


def test_the_domain_study_if_present_classifies_the_known_failing_kick(built_fmus):
    """With docs/global_domain.json (written by the domain study), the kick of 0.09 is beyond
    its measured boundary for the chain at h = 1 ms, eps = 1e-6, and the 0.05 kick inside; a
    skip says the study is not there yet."""
    if not domain.DEFAULT_PATH.is_file():
        pytest.skip("docs/global_domain.json not written yet (the domain study)")
    entries, note = domain.load()
    assert entries is not None, note
    bad = domain.check(entries, note, "chain", domain.Perturbation("kick x1", 0.09, 5.0),
                       1e-3, 1e-6)
    good = domain.check(entries, note, "chain", domain.Perturbation("kick x1", 0.01, 5.0),
                        1e-3, 1e-6)
    assert bad[0] == "violated", bad[1]
    assert good[0] == "met", good[1]


def test_domain_study_matching_and_its_absence(tmp_path):
    """The boundaries classify a size: <= largest reconverged -> met, >= smallest failed ->
    violated, between -> unknown; another h is 'not studied'; no file -> 'no domain study'."""
    path = tmp_path / "global_domain.json"
    path.write_text(json.dumps({"entries": [
        {"plant": "chain", "perturbation": "kick x1", "h": 1e-3, "eps": 1e-6, "timing": "step",
         "t0": 5.0, "largest_reconverged": 0.05, "smallest_not_reconverged": 0.07},
        {"plant": "chain", "perturbation": "kick x1", "h": 1e-3, "eps": 1e-6,
         "timing": "sample", "t0": 5.0, "largest_reconverged": 0.01,
         "smallest_not_reconverged": 0.03}]}))
    entries, note = domain.load(path)
    pert = domain.Perturbation
    assert domain.check(entries, note, "chain", pert("kick x1", 0.05, 5.0), 1e-3, 1e-6)[0] == "met"
    assert domain.check(entries, note, "chain", pert("kick x1", 0.09, 5.0), 1e-3,
                        1e-6)[0] == "violated"
    assert domain.check(entries, note, "chain", pert("kick x1", 0.06, 5.0), 1e-3,
                        1e-6)[0] == "unknown"
    status, text, _ = domain.check(entries, note, "chain", pert("kick x1", 0.05, 5.0), 1e-2, 1e-6)
    assert status == "unknown" and "not studied" in text
    status, text, _ = domain.check(*domain.load(tmp_path / "none.json"), "chain",
                                   pert("kick x1", 0.05, 5.0), 1e-3, 1e-6)
    assert status == "unknown" and text.startswith("no domain study available")
    assert domain.perturbation_of({"kick_time": 5.0, "kick_x1": 0.09}, "chain") == \
        pert("kick x1", 0.09, 5.0)


# ------------------------------------------------------------------ command lines

@pytest.mark.parametrize("limits, words", [
    ("dw=20deg", ["--limits", "'dw=20deg'", "unknown channel 'dw'"]),
    ("delta=-5deg", ["--limits", "'delta=-5deg'", "limit out of range", "-5 deg"]),
    ("delta=95deg", ["--limits", "'delta=95deg'", "limit out of range", "90 deg"]),
    ("delta", ["--limits", "'delta' is not NAME=VALUE"]),
    ("u=5deg", ["--limits", "'u=5deg'", "unit 'deg' not allowed"]),
    ("dz=abc", ["--limits", "'dz=abc'", "'abc' is not a number"]),
])
def test_bad_limits_are_named_with_their_value_and_exit_2(built_fmus, capsys, limits, words):
    """Each malformed --limits item: exit 2, one line naming the option, the item and why."""
    code = gcli.main([str(SCENARIOS / "sec42_aircraft.json"), "--limits", limits])
    err = capsys.readouterr().err
    assert code == 2
    for w in words:
        assert w in err, err


def test_bad_tol_exits_2(built_fmus, capsys):
    assert gcli.main([str(SCENARIOS / "sec41_case_a.json"), "--tol", "-1"]) == 2
    assert "--tol" in capsys.readouterr().err


def test_run_py_guarantee_writes_the_report_next_to_the_result(built_fmus, tmp_path, capsys):
    """run.py --guarantee: after the run, the report (a second run records what it needs)
    printed and written as <output stem>.guarantee.md/.json/.png."""
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    for comp in data["components"].values():
        comp["fmu"] = str((SCENARIOS / comp["fmu"]).resolve())
    data["experiment"]["stop"] = 4.0
    path = tmp_path / "a.json"
    path.write_text(json.dumps(data))
    out = tmp_path / "a.csv"
    assert run_mod.main([str(path), "--output", str(out), "--guarantee"]) == 0
    printed = capsys.readouterr().out
    assert "guarantee report" in printed and "applies and is met" in printed
    report = json.loads((tmp_path / "a.guarantee.json").read_text())
    assert [c["verdict"] for c in report["channels"]] == [APPLIES_MET] * 2
    assert (tmp_path / "a.guarantee.png").stat().st_size > 0
    assert "applies and is met" in (tmp_path / "a.guarantee.md").read_text()


def test_run_py_guarantee_checks_the_report_files_before_the_run(built_fmus, tmp_path, capsys):
    """The report's files are outputs like the others: a folder where <stem>.guarantee.md would
    go, or the scenario itself under that name, stops the run before it starts (exit 2,
    nothing written)."""
    data = json.loads((SCENARIOS / "sec41_case_a.json").read_text())
    for comp in data["components"].values():
        comp["fmu"] = str((SCENARIOS / comp["fmu"]).resolve())
    (tmp_path / "a.guarantee.md").mkdir()
    path = tmp_path / "a.guarantee.json"  # the scenario has the report's JSON name
    path.write_text(json.dumps(data))
    before = path.read_bytes()
    assert run_mod.main([str(path), "--output", str(tmp_path / "a.csv"), "--guarantee"]) == 2
    err = capsys.readouterr().err
    assert "--guarantee (md)" in err and "--guarantee (json)" in err, err
    assert path.read_bytes() == before and not (tmp_path / "a.csv").exists()


@pytest.mark.parametrize("kind, column, first, value", [
    # a body rate is a sample at t: the peak at t = 0 is beyond the limit, so not within
    ("body_rate", [0.5, 0.1, 0.05, 0.0], 0.0, 0.5),
    # a command is computed at t_k and held over [t_k, t_(k+1)]: row k + 1 at t_k; row 0 is
    # its start value
    ("deflection", [0.9, 0.1, 0.5, 0.0], 0.01, 0.5),
    # a servo rate: the difference over the step ending at t_(k+1)
    ("deflection_rate", [0.0, 0.0, 0.004, 0.004], 0.02, 0.4),
])
def test_limit_peaks_agree_with_a_direct_reading_of_each_kind(kind, column, first, value):
    """limit_peaks against the samples read by hand (h = 10 ms, limit 0.3): the peak, when it
    is first exceeded and by what, and ``within`` false exactly when the peak is beyond."""
    from gptc_studies.guarantee.analysis import limit_peaks
    from gptc_studies.guarantee.limits import Limit
    from master.results import Result

    t = np.array([0.0, 0.01, 0.02, 0.03])
    result = Result(["time", "plant.q"], np.column_stack([t, column]))
    (p,) = limit_peaks(result, [Limit("q", kind, ("plant.q",), 0.3, "--limits")], 0.01)
    assert p["peak"] == pytest.approx(value) and p["within"] is False
    assert p["first_exceeded"] == pytest.approx(first) and p["at_first"] == pytest.approx(value)
