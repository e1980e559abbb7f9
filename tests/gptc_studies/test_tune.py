"""The tuning aid (gptc_studies/tune/): worst case and Pareto front, bad input, a tiny tuning run on
the Dask cluster, and the tuned aircraft scenarios it wrote, which keep the envelope under their
servo limits."""

import csv
import json
import math

import numpy as np
import pytest

from gptc_studies.guarantee import APPLIES_MET, analyse
from gptc_studies.guarantee.limits import Limit
from gptc_studies.tune import cli as tcli
from gptc_studies.tune.objective import Evaluation, aggregate, choose, pareto

from runs import SCENARIOS

DEG = math.pi / 180.0
#: the native Sec. 4.1 loop (its results are the Python loop's bit for bit, tests/native_fmu/):
#: for the tests of the tuning's failure paths, at a quarter of the cost per step; the whole
#: tuning run above uses the Python blocks
NATIVE_CASE_A = SCENARIOS / "sec41_case_a_native.json"
LIMIT = Limit("delta", "deflection", ("plant.dx_c",), 20 * DEG, "--limits")
PARAMS = {"T": 3.0, "alpha": 0.2, "p": 1.0, "q": 1.0, "mu": 1.0, "rho0": 5.0, "rhoT": 0.3,
          "T1": 1.0, "alpha1": 0.2}


def _row(ratio=0.5, settle=1.0, peak=10 * DEG, status="ok", hit=False):
    return {"status": status, "envelope_hit": hit, "ratio_max": ratio, "settle": settle,
            "reached": 3.5, "effort": peak, "peak_deflection": peak * 0.6,
            "sampling_zero": 0.1, "sampling_envelope": 0.01, "limit:delta": peak,
            "steady:delta": 12 * DEG}


def test_worst_case_over_the_runs_decides_feasibility():
    """One run of the sample breaking a constraint makes the candidate infeasible, by the
    amount of that run; objectives are the worst over the runs."""
    good = aggregate(0, PARAMS, [_row(), _row(0.6, 1.2, 15 * DEG)], [LIMIT], 3.5)
    assert good.feasible
    assert good.settle == 1.2 and good.effort == pytest.approx(15 * DEG)
    assert good.constraints["envelope"] == pytest.approx(0.6 - 0.9)
    over = aggregate(1, PARAMS, [_row(), _row(peak=22 * DEG)], [LIMIT], 3.5)
    assert not over.feasible
    assert over.constraints["limit:delta"] == pytest.approx(0.1)
    hit = aggregate(2, PARAMS, [_row(), _row(status="failed", hit=True, settle=None)],
                    [LIMIT], 3.5)
    assert not hit.feasible and hit.constraints["envelope"] >= 1.0 and hit.settle == 3.5
    late = aggregate(3, PARAMS, [_row(settle=3.2)], [LIMIT], 3.5)
    assert not late.feasible and late.constraints["settle"] > 0
    assert choose([good, over, hit, late]) is good


def test_pareto_front_keeps_exactly_the_non_dominated_feasible_candidates():
    """On random feasible points, a point is on the front iff no other is <= in both and < in
    one (checked by brute force against the points themselves, not the function's order)."""
    rng = np.random.default_rng(1)
    evals = [Evaluation(i, PARAMS, float(s), float(e), None, {"c": -1.0})
             for i, (s, e) in enumerate(rng.uniform(0, 1, (40, 2)))]
    evals.append(Evaluation(99, PARAMS, 0.0, 0.0, None, {"c": 1.0}))  # infeasible, dominant
    front = {e.number for e in pareto(evals)}
    assert 99 not in front
    for e in evals[:-1]:
        dominated = any(o.settle <= e.settle and o.effort <= e.effort and
                        (o.settle, o.effort) != (e.settle, e.effort) for o in evals[:-1])
        assert (e.number in front) == (not dominated)


@pytest.mark.parametrize("options, words", [
    (["--limits", "dw=20deg"], ["--limits", "unknown channel 'dw'"]),
    (["--limits", "delta=0deg"], ["--limits", "'delta=0deg'", "limit out of range"]),
    (["--space", "alpha=1.5"], ["--space", "'alpha=1.5'", "alpha must lie in (0, 1)"]),
    (["--space", "Tx=1:2"], ["--space", "unknown parameter 'Tx'"]),
    (["--initial-errors", "ctl_x=-1:1"], ["--initial-errors", "unknown channel 'ctl_x'"]),
    (["--mismatch", "-1"], ["--mismatch", "'-1'", "[0, 3]"]),
    (["--budget", "0"], ["--budget", "got 0"]),
    (["--sample", "all"], ["--sample", "'all'"]),
])
def test_bad_options_are_named_with_their_value_and_exit_2(built_fmus, capsys, options, words):
    code = tcli.main([str(SCENARIOS / "sec42_aircraft.json"), "--no-progress", *options])
    err = capsys.readouterr().err
    assert code == 2
    for w in words:
        assert w in err, err


def test_tiny_tuning_run_on_the_cluster_writes_table_plot_and_a_runnable_scenario(
        built_fmus, tmp_path, capsys):
    """Sec. 4.1 (a) with |u| <= 2000, 3 candidates (the scenario's own first) x 2 initial
    errors on a 1-worker LocalCluster: every run is accounted for; the scenario's own gains are
    feasible here (peak |u| 898, settling 1.45 s < T), so a feasible candidate is chosen that
    settles no later than they do; the written scenario loads and carries its parameters.
    With progress asked for but stderr not a terminal (captured), no bar is drawn into it."""
    out = tmp_path / "tune"
    target = tmp_path / "sc" / "tuned.json"
    code = tcli.main([str(SCENARIOS / "sec41_case_a.json"), "--limits", "u=2000",
                      "--space", "T=2:3", "--budget", "3", "--batch", "3", "--workers", "1",
                      "--after", "0.3", "--output-dir", str(out),
                      "--write-scenario", str(target), "--worker-timeout", "600"])
    captured = capsys.readouterr()
    printed = captured.out
    assert code == 0, printed
    assert "\r" not in captured.err and "tuning:" not in captured.err, captured.err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["candidates"] == 3 and summary["runs"] == 6
    with open(out / "trials.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 3
    own = next(r for r in rows if r["trial"] == "0")
    assert own["feasible"] == "True"  # the scenario's parameters, under |u| <= 2000
    assert float(own["T"]) == 3.0 and float(own["alpha"]) == 0.38
    chosen = summary["chosen"]
    assert chosen["settle_s"] <= float(own["settle_s"])
    assert (out / "pareto.png").stat().st_size > 0
    written = json.loads(target.read_text())
    ctl = written["components"]["controller"]["parameters"]
    for k, v in chosen["params"].items():
        comp = "observer" if k in ("T1", "alpha1") else "controller"
        assert written["components"][comp]["parameters"][k] == pytest.approx(v), k
    assert ctl["T"] <= 3.0
    from master import scenario

    scenario.load(target)  # FMU paths relative to the written file resolve


TUNED = [("tuned_aircraft_dz20.json", 20.0), ("tuned_aircraft_dz15.json", 15.0)]
TUNED_STOP = 6.0


@pytest.mark.parametrize("name, limit_deg", [t for t in TUNED
                                              if (SCENARIOS / t[0]).is_file()])
def test_tuned_aircraft_scenario_keeps_the_envelope_under_its_servo_limit(built_fmus, name,
                                                                          limit_deg):
    """The scenario gptc tune wrote for a servo limit (the plant enforcing it), over its first
    TUNED_STOP = 6 s (twice T: the transient, where the commands peak, and the settled loop):
    the run completes (the envelope is never reached), the commands stay within the limit
    (saturation never acts), and the guarantee report says 'applies and is met' for every
    channel, where Table 3's gains reach the envelope at 0.631 s (20 deg) / 1.109 s (15 deg)."""
    data = json.loads((SCENARIOS / name).read_text())
    assert data["components"]["plant"]["parameters"]["delta_max"] == pytest.approx(
        limit_deg * DEG)
    data["experiment"]["stop"] = TUNED_STOP
    rep = analyse(SCENARIOS / name, data=data, base=SCENARIOS)
    assert rep.failure is None, rep.failure
    assert rep.reached == pytest.approx(TUNED_STOP)
    assert all(c.verdict == APPLIES_MET for c in rep.channels), [c.because for c in rep.channels]
    cmds = [a for a in rep.actuators if a.name.endswith("(command)")]
    assert len(cmds) == 3 and all(a.peak <= limit_deg * DEG for a in cmds)
    for c in rep.channels:
        if c.kind == "controller":
            assert c.achieved["margin"] > 0.05


def test_impossible_limit_is_reported_with_the_constraint_and_by_how_much(
        built_fmus, tmp_path, capsys):
    """|u| <= 1 on Sec. 4.1 (a) (its first control needs ~900): no candidate is feasible; exit 1,
    the closest candidate's violated constraints in physical units, no scenario written."""
    out = tmp_path / "tune"
    code = tcli.main([str(NATIVE_CASE_A), "--limits", "u=1",
                      "--space", "T=2:3", "--budget", "2", "--batch", "2", "--workers", "1",
                      "--after", "0.3", "--no-progress", "--output-dir", str(out),
                      "--worker-timeout", "600"])
    printed = capsys.readouterr().out
    assert code == 1
    assert "no candidate met every constraint" in printed
    assert "u peak" in printed and "> 1 (+" in printed
    assert not (out / "tuned.json").exists()
    assert json.loads((out / "summary.json").read_text())["chosen"] is None


def test_an_unreachable_scheduler_is_named_and_exits_1(built_fmus, tmp_path, capsys):
    """No scheduler listens on port 1: one line naming --scheduler and the address, exit 1,
    no output folder (the check runs before any candidate)."""
    out = tmp_path / "tune"
    code = tcli.main([str(NATIVE_CASE_A), "--limits", "u=2000", "--no-progress",
                      "--scheduler", "tcp://127.0.0.1:1", "--worker-timeout", "2",
                      "--output-dir", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    assert len(err) == 1 and "--scheduler: cannot connect to tcp://127.0.0.1:1" in err[0], err
    assert not out.exists()
