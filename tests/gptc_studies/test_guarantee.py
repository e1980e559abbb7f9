"""The guarantee report (gptc_studies/guarantee/): its sampling criteria against independent
derivations, the verdicts of the paper's runs and of the four runs outside the conditions, the
domain study condition and the rule that decides whether a run is the loop the study measured,
the condition lines (each names its quantity, channel or column, unit and source), issue 25's
scenario and its stored report, bad input, and gptc run --guarantee."""

import copy
import functools
import json
import math
from pathlib import Path

import numpy as np
import pytest

from gptc.laws import PTLaw
from gptc_studies import run as run_mod
from master import scenario
from gptc_studies.guarantee import APPLIES_MET, DOES_NOT_APPLY, analyse, criteria, domain, markdown
from gptc_studies.guarantee import cli as gcli
from gptc_studies.guarantee.paper_runs import run_variant

from runs import SCENARIOS

NO_STUDY = SCENARIOS / "no_such_domain_study.json"
DATA = Path(__file__).resolve().parents[1] / "data"
USER = DATA / "guarantee_user_n2.json"         # issue 25: a user's n = 2, T = 2 s scenario
USER_REPORT = DATA / "guarantee_user_n2.md"    # its report: gptc guarantee USER
DOMAIN = "late perturbation inside the measured domain"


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
    assert cond.short.startswith("h (a + b eps^-alpha) = 0.01 s x 302 1/s = 3.02 (controller")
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
def test_bad_limits_are_named_with_their_value_and_exit_2(built_fmus, capsys, monkeypatch,
                                                        limits, words):
    """Each malformed --limits item: exit 2, one line naming the option, the item and why,
    found before anything is simulated."""
    from gptc_studies.guarantee import runner

    def no_run(sc):
        raise AssertionError("simulated before the --limits were checked")

    monkeypatch.setattr(runner, "simulate", no_run)
    code = gcli.main([str(SCENARIOS / "sec42_aircraft.json"), "--limits", limits])
    err = capsys.readouterr().err
    assert code == 2
    for w in words:
        assert w in err, err


def test_bad_tol_exits_2(built_fmus, capsys):
    assert gcli.main([str(SCENARIOS / "sec41_case_a.json"), "--tol", "-1"]) == 2
    assert "--tol" in capsys.readouterr().err


def test_run_py_guarantee_writes_the_report_next_to_the_result(built_fmus, tmp_path, capsys):
    """gptc run --guarantee: after the run, the report (a second run records what it needs)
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
    # a command, like every value, at the time of its result row (master/run.py's summary
    # convention), although computed from the sample one step earlier
    ("deflection", [0.0, 0.1, 0.5, 0.0], 0.02, 0.5),
    # a servo rate: the difference over the step ending at t_(k+1)
    ("deflection_rate", [0.0, 0.0, 0.004, 0.004], 0.02, 0.4),
])
def test_limit_peaks_agree_with_a_direct_reading_of_each_kind(kind, column, first, value):
    """limit_peaks against the samples read by hand (h = 10 ms, limit 0.3): the peak, when it
    is first exceeded and by what, in which column, and ``within`` false exactly when the peak
    is beyond."""
    from gptc_studies.guarantee.analysis import limit_peaks
    from gptc_studies.guarantee.limits import Limit
    from master.results import Result

    t = np.array([0.0, 0.01, 0.02, 0.03])
    result = Result(["time", "plant.q"], np.column_stack([t, column]))
    (p,) = limit_peaks(result, [Limit("q", kind, ("plant.q",), 0.3, "--limits")], 0.01)
    assert p["peak"] == pytest.approx(value) and p["within"] is False
    assert p["first_exceeded"] == pytest.approx(first) and p["at_first"] == pytest.approx(value)
    assert p["first_column"] == p["peak_column"] == "plant.q" and p["beyond"] == ["plant.q"]


# ------------------------------------------------------------------ same conditions as the study

def _condition(channel, name):
    return next(x for x in channel.conditions if x.name == name)


def _write_study(tmp_path, entries):
    path = tmp_path / "study.json"
    path.write_text(json.dumps({"entries": entries}))
    return path


def _entry(kind, largest, smallest, timing="step", **more):
    return {"plant": "chain", "perturbation": kind, "h": 1e-3, "eps": 1e-6, "timing": timing,
            "t0": 5.0, "largest_ok": largest, "smallest_failed": smallest, **more}


@functools.lru_cache(maxsize=None)
def _user_report():
    """Issue 25's scenario, run once, reported against docs/global_domain.json."""
    return analyse(USER)


def test_a_scenario_outside_the_studied_loop_gets_no_met_for_its_domain_claim(built_fmus,
                                                                              tmp_path):
    """Issue 25: n = 2, T = 2 s, T1 = 0.5 s, rho0 = 4, rhoT = 0.05, d = 0.5 + 2 sin 3t and a
    matched pulse of 5 at t0 = 4 s, against a study whose chain matched-pulse entry at the same
    h and eps reconverged up to 1e5.  That study was made on Sec. 4.1's n = 3, T = 3 s loop: the
    domain claim is not 'met' but 'unknown', its line says "outside the measured domain: not
    assessed" and names the differing conditions; the verdict rests on the run alone and its
    line says the claim was not checked and why."""
    study = _write_study(tmp_path, [_entry("matched pulse", 1e5, None)])
    rep = analyse(USER, domain_path=study, result=_user_report().result)
    ctl = rep.channel("controller")
    dom = _condition(ctl, DOMAIN)
    assert dom.status == "unknown"
    assert "outside the measured domain: not assessed" in dom.short
    assert "controller.n = 2 vs 3" in dom.short and "controller.T = 2 vs 3 s" in dom.short
    for diff in ("controller.rho0 = 4 vs 5", "controller.rhoT = 0.05 vs 0.1",
                 "observer.T1 = 0.5 vs 1 s", "plant.d_const = 0.5 1/s2 vs 0 1/s3",
                 "plant.d_sin_freq = 3 vs 1 rad/s"):
        assert diff in dom.detail, dom.detail
    assert ctl.verdict == APPLIES_MET and ctl.achieved["reconvergence"] < 2.0
    assert f"not checked: {DOMAIN} (" in ctl.because and "not assessed" in ctl.because


def test_the_users_report_is_the_stored_one_in_its_conditions_and_verdicts(built_fmus):
    """The report of issue 25's scenario now, against tests/data/guarantee_user_n2.md (written
    by ``gptc guarantee tests/data/guarantee_user_n2.json``): the same condition
    rows, verdict row and verdict lines (the numbers are rounded to 3-4 digits)."""
    def kept(text):
        return [ln for ln in text.splitlines()
                if ln.startswith(("| condition:", "| **verdict**", "- "))]
    stored = kept(USER_REPORT.read_text())
    assert len(stored) >= 10
    assert kept(markdown(_user_report())) == stored


@pytest.mark.parametrize("which", ["stored", "now"])
def test_the_users_report_does_not_carry_the_study_over_and_says_why(built_fmus, which):
    """What issue 25's report states (the stored tests/data/guarantee_user_n2.md, and the one
    produced now): the domain row says "outside the measured domain: not assessed" for the
    controller, naming n = 2 vs 3 and T = 2 vs 3 s, and no cell of it is "met"; each verdict
    line gives the conditions it was established under (n = 2, T = 2 s, rho0, rhoT, h, tol; the
    observer's T1 = 0.5 s)."""
    text = USER_REPORT.read_text() if which == "stored" else markdown(_user_report())
    row = next(ln for ln in text.splitlines() if ln.startswith(f"| condition: {DOMAIN}"))
    cells = [c.strip() for c in row.split(" | ")[1:]]
    assert cells[0].startswith("unknown: matched pulse of 5 1/s2 (plant.d_pulse_amp) at t0 = 4 s:"
                               " outside the measured domain: not assessed")
    assert "controller.n = 2 vs 3" in cells[0] and "controller.T = 2 vs 3 s" in cells[0]
    assert not any(c.startswith("met") for c in cells)
    verdicts = {ln.split(" (", 1)[0][2:]: ln for ln in text.splitlines() if ln.startswith("- ")}
    for words in ("chain order n = 2, T = 2 s", "rho0 = 4 -> rhoT = 0.05", "h = 0.001 s",
                  "tol = 1e-06", "): applies and is met: "):
        assert words in verdicts["controller"]
    assert "T1 = 0.5 s" in verdicts["observer"] and "h = 0.001 s" in verdicts["observer"]


def _kick_scenario(edit=None):
    """Sec. 4.1 (a) with x1 kicked by 0.05 at t0 = 5 s (scenarios/global_pulse_chain_kick.json),
    after ``edit`` of its dict: (Scenario, its perturbation)."""
    data = copy.deepcopy(json.loads((SCENARIOS / "global_pulse_chain_kick.json").read_text()))
    if edit:
        edit(data)
    sc = scenario.from_dict(data, base=SCENARIOS)
    return sc, domain.perturbation_of(data["components"]["plant"]["parameters"], "chain")


def _set(comp, **values):
    def edit(d):
        d["components"][comp]["parameters"].update(values)
    return edit


def _experiment(**values):
    def edit(d):
        d["experiment"].update(values)
    return edit


@pytest.mark.parametrize("edit, status, words", [
    (None, "met", ["inside the measured domain", "scenarios/sec41_case_a.json",
                   "t0 = 5 s, timing step"]),
    # ignored: the initial state (the study perturbs the settled loop), the stop time
    (_set("plant", x1_0=3.0, x2_0=-1.0), "met", ["inside the measured domain"]),
    (_set("observer", e_hat0=0.0), "met", ["inside the measured domain"]),
    (_experiment(stop=20.0), "met", ["inside the measured domain"]),
    # tolerated, named with the distance: t0 >= T
    (_set("plant", kick_time=4.0), "met", ["extrapolated from the study's t0 = 5 s to 4 s "
                                           "(distance 1 s; t0 >= T = 3 s in both)"]),
    (_set("plant", kick_time=2.0), "unknown", ["not assessed", "t0 = 2 s < T = 3 s"]),
    # equal, else not assessed
    (_set("controller", T=2.0), "unknown", ["not assessed", "controller.T = 2 vs 3 s"]),
    (_set("controller", rho0=4.0), "unknown", ["controller.rho0 = 4 vs 5"]),
    (_set("controller", alpha=0.5), "unknown", ["controller.alpha = 0.5 vs 0.38"]),
    (_set("observer", T1=0.5), "unknown", ["observer.T1 = 0.5 vs 1 s"]),
    (_set("plant", substeps=20), "unknown", ["plant.substeps = 20 vs 10"]),
    (_set("plant", d_sin_amp=2.0), "unknown", ["plant.d_sin_amp = 2 vs 1 1/s3"]),
    (_set("plant", kick_x1=-0.05), "unknown", ["plant.kick_x1 = -0.05 vs 0.05"]),
    (lambda d: d.update(algorithm="jacobi"), "unknown", ["algorithm jacobi vs gauss-seidel"]),
    (_experiment(step=1e-4), "unknown", ["not assessed", "h = 0.0001 s, eps = 1e-06 not studied"]),
])
def test_the_domain_claim_is_judged_only_on_the_loop_the_study_measured(built_fmus, tmp_path,
                                                                        edit, status, words):
    """The rule of gptc_studies/guarantee/studied.py on Sec. 4.1 (a) kicked by 0.05 at t0 = 5 s, with
    a study entry for it (reconverged up to 0.08): the same loop is judged ("met"); a changed
    initial state or stop time is ignored; another t0 >= T is judged and named with its
    distance, one before T is not assessed; any other changed parameter, the algorithm or h
    makes it "not assessed", naming the difference."""
    entries, note = domain.load(_write_study(tmp_path, [_entry("kick x1", 0.08, 0.09)]))
    sc, pert = _kick_scenario(edit)
    a = domain.assess(entries, note, sc, "plant", "chain", pert, 1e-6, 3.0)
    assert a.status == status, a.detail
    for w in words:
        assert w in a.short, a.short
    assert ("not assessed" in a.short) == (status == "unknown")


@pytest.mark.parametrize("size, status", [(0.4, "met"), (0.7, "unknown"), (1.5, "unknown"),
                                          (5.0, "violated")])
def test_a_size_between_a_failure_and_a_larger_success_is_not_met(size, status):
    """An entry whose outcomes alternate (0.5 reconverged, 1.0 did not, 2.0 did, 4.0 did not):
    'met' only up to the domain below every failure (0.5), 'violated' only above every size
    that reconverged, 'unknown' between."""
    entry = _entry("kick x2", 2.0, 1.0, domain=0.5)
    pert = domain.Perturbation("kick x2", size, 5.0)
    assert domain.check([entry], "study", "chain", pert, 1e-3, 1e-6)[0] == status


def test_kicks_studied_at_another_timing_only_are_not_assessed():
    """A co-simulation kicks at the start of the plant step ("step"); an entry measured with the
    other timing ("sample") only does not decide it."""
    status, text, entry = domain.check([_entry("kick x1", 0.08, 0.09, timing="sample")], "study",
                                       "chain", domain.Perturbation("kick x1", 0.05, 5.0), 1e-3,
                                       1e-6)
    assert status == "unknown" and entry is None and "timing 'step'" in text


# ------------------------------------------------------------------ condition lines

#: per condition: what its line must say (beyond the channel's name): quantity, unit, source
CHAIN_LINES = {
    "initial error inside rho0": ["|Delta1(0)|/rho0 = 2 / 4 = 0.5", "x1 = plant.x1",
                                  "the first sample"],
    "sampling near zero": ["h (a + b eps^-alpha) = 0.001 s x 453 1/s", "design value",
                           "c_2 = 1.000 (sampling criterion)"],
    "sampling near the envelope": ["peak h k1 = ", " at t = ", "c_2 = 1.000 (sampling criterion)"],
    "regularisation width": ["2 rhoT eps / pi = 3.18e-08", "design value", "tol = 1e-06"],
    "observer faster than the controller": ["T1 = 0.5 s (observer)", "T = 2 s (controller)"],
    "actuators within their limits": ["controller.u 139.9 at t = 0.001 s, the first sample beyond",
                                      "(control limit u, --limits)"],
    DOMAIN: ["matched pulse of 5 1/s2 (plant.d_pulse_amp) at t0 = 4 s"],
    "sampling (observer)": ["e_tilde(0) = ", "c_1 = 2 (sampling criterion)"],
    "observer sampling floor below tol": ["beta (h b1/(2 - h a1))^(1/alpha1) = ", "tol = 1e-06"],
}


def test_each_kind_of_condition_line_names_its_quantity_channel_unit_and_source(built_fmus):
    """Issue 25's chain with a limit |u| <= 100 (its peak is 140): every kind of condition line
    names the channel it is about (its column) and says what its number is (the quantity, the
    unit, a sample / a peak / a design value / the criterion it is held against)."""
    rep = analyse(USER, "u=100", result=_user_report().result)
    seen = set()
    for c in rep.channels:
        for x in c.conditions:
            if x.status == "n/a":
                continue
            seen.add(x.name)
            assert c.name in x.short, (x.name, x.short)
            for w in CHAIN_LINES[x.name]:
                assert w in x.short, (x.name, x.short)
    assert seen == set(CHAIN_LINES)


def test_aircraft_condition_lines_name_the_axis_and_match_the_tables(built_fmus):
    """Sec. 4.2 with a 20 deg servo limit (--limits, 1 s): the actuator line names the command
    first beyond the limit (plant.dx_c, 28.49 deg in the row of t = 0.001 s, computed from the
    first sample) and the peak as the actuator table shows it (row, value, time: 47.42 deg at
    0.006 s); each channel's initial-error line
    names its axis (plant.alpha, .beta, .bank) in deg, the regularisation width in deg.  The
    line names every command beyond the limit: the rows the table marks "no"."""
    rep = run_variant("sec42_aircraft", _experiment(stop=1.0), limits_text="delta=20deg",
                      domain_path=NO_STUDY)
    peak = max((a for a in rep.actuators if a.name.endswith("(command)")), key=lambda a: a.peak)
    assert peak.name == "plant.dx_c (command)" and peak.display == "47.42 deg"
    for c, axis in zip([c for c in rep.channels if c.kind == "controller"],
                       ("alpha", "beta", "bank")):
        act = _condition(c, "actuators within their limits")
        assert act.status == "violated"
        assert act.short.startswith("plant.dx_c (command) 28.49 deg at t = 0.001 s, the first sample "
                                    "beyond")
        assert f"peak {peak.name} {peak.display} at t = {peak.at:.4g} s" in act.short
        assert "needs <= 20 deg (servo command limit delta, --limits)" in act.short
        named = {peak.name} | set(act.short.split("also beyond: ")[1].split("; ")[0].split(", "))
        assert named == {a.name for a in rep.actuators if a.within is False}
        init = _condition(c, "initial error inside rho0").short
        assert f"({c.name}: x1 = plant.{axis} at the first sample)" in init
        assert " deg / 5 deg = " in init
        assert "1.91e-07 deg" in _condition(c, "regularisation width").short


def test_the_analysis_runs_nothing_and_gives_the_report_of_a_result_it_is_given(built_fmus):
    """gptc_studies.guarantee.analysis imports no co-simulation (master.cosim) and builds the
    report from a Result it is handed: the report of a run made here, outside it, equals the
    one the runner makes by running the scenario itself, verdict for verdict."""
    import ast
    import inspect

    from gptc_studies.guarantee import analysis, report_of, runner

    tree = ast.parse(inspect.getsource(analysis))
    names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names} | {
        f"{n.module}.{a.name}" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)
        for a in n.names if n.module}
    assert not any("cosim" in n for n in names), names
    path = SCENARIOS / "sec41_case_a.json"
    data, base = runner.load_data(path)
    prepared = runner.prepare(data, base, path)
    result, failure, warnings = runner.simulate(prepared[0])
    given = report_of(path, data, prepared, result, failure, warnings, domain_path=NO_STUDY)
    ran = analyse(path, domain_path=NO_STUDY)
    assert [(c.name, c.verdict) for c in given.channels] == \
        [(c.name, c.verdict) for c in ran.channels]
    assert given.channel("controller").achieved == ran.channel("controller").achieved
