"""The domain study of the global claim (gptc_studies.domain, ``gptc global --domain``) on a
small grid: its sampled runs against the co-simulation of the FMUs, its continuous-time
reference against the properties it must have (ideal observer, exact inversion, eq. 35), its
boundaries against hand-made rows, and the command line.  The full study is a command
(README, "Late perturbations"), not a test."""

import json
import subprocess

import numpy as np
import pytest

from master import cosim, scenario

from gptc_studies import global_study
from gptc_studies.domain import continuous, discrete, grid, study, tables
from runs import GPTC

H = 1e-3


# -- the sampled runs: the study's outcome equals what the co-simulation of the FMUs shows -----

def _cosim_outcome(plant, eps, kind, size):
    """The study's criterion applied to a co-simulation from t = 0 with the perturbation in the
    scenario: (outcome, reconvergence or failure time, peak)."""
    data = grid.scenario_data(plant, H, eps)
    data["components"]["plant"]["parameters"].update(kind.parameters(size))
    sc = scenario.from_dict(data, base=grid.SCENARIOS)
    controllers = grid.PLANTS[plant].controllers
    try:
        r = cosim.simulate(sc)
    except cosim.SimulationError as exc:
        return "envelope" if "EnvelopeViolation" in str(exc) else "failed", \
            exc.partial.data[-1, 0], None
    t = r.column("time")[1:] - H  # row k + 1 holds the controller's output for the sample t_k
    d = np.max([np.abs(r.column(f"{c}.delta1")[1:]) for c in controllers], axis=0)
    ratio = np.max([np.abs(r.column(f"{c}.delta1")[1:]) / r.column(f"{c}.rho")[1:]
                    for c in controllers], axis=0)
    late, pre = t >= grid.T0 - H / 2, (t >= grid.T) & (t < grid.T0 - 2.5 * H)
    thr = discrete.threshold(float(np.max(d[pre])))
    bad = np.nonzero(late & ~(d < thr))[0]
    t_r = t[bad[-1] + 1] - grid.T0
    return ("ok" if t_r <= grid.T else "late"), t_r, float(np.max(ratio[late]))


@pytest.mark.parametrize("plant, name, size, expected", [
    ("chain", "kick x2", 0.5, "ok"),
    ("chain", "unmatched pulse in x1'", 0.5, "ok"),
    ("chain", "kick x1", 0.09, "envelope"),      # the README's x1 kick to 0.9 rhoT at h = 1 ms
    ("aircraft", "kick alpha", 0.15 * grid.DEG, "ok"),
])
def test_a_sampled_run_equals_the_cosimulation(built_fmus, plant, name, size, expected):
    """From the saved prefix, the monolithic run gives the outcome, the reconvergence (or
    failure) time and the peak that the study's criterion gives on a co-simulation of the FMUs
    with the perturbation from t = 0 (timing "step", the plant FMU's)."""
    kind = grid.kind(plant, name)
    saved = discrete.prefix(plant, H, 1e-6)
    mine = discrete.perturbed(plant, H, 1e-6, kind, size, "step", saved)
    outcome, when, peak = _cosim_outcome(plant, 1e-6, kind, size)
    assert mine["outcome"] == outcome == expected
    if outcome == "ok":
        assert mine["reconvergence"] == pytest.approx(when, abs=1e-9)
        assert mine["peak"] == pytest.approx(peak, rel=1e-12)
    else:
        assert mine["t_fail"] == pytest.approx(when, abs=1e-9)  # the partial rows end at t_k


def test_a_kick_before_the_sample_is_seen_one_step_earlier():
    """kick_timing "sample": with the same kick, the first sample that sees it is t0, one step
    before the FMU timing's t0 + h; for an x1 kick (which the chain does not move in one step)
    the runs then differ only by about one step."""
    kind, saved = grid.kind("chain", "kick x1"), discrete.prefix("chain", H, 1e-3)
    a = discrete.perturbed("chain", H, 1e-3, kind, 0.05, "step", saved)
    b = discrete.perturbed("chain", H, 1e-3, kind, 0.05, "sample", saved)
    assert a["outcome"] == b["outcome"] == "ok"
    assert abs(a["reconvergence"] - b["reconvergence"]) <= 2 * H


# -- the continuous-time reference -----------------------------------------------------------

def test_continuous_ideal_observer_cancels_a_matched_pulse():
    """d_hat = d: the closed chain's right-hand side does not see a matched pulse at all."""
    kind = grid.kind("chain", "matched pulse")
    with_pulse = continuous.Model("chain", 1e-6, kind.parameters(1e4))
    without = continuous.Model("chain", 1e-6)
    for t in (grid.T0 + 0.01, grid.T0 + 0.05):
        x = [1e-3, -2e-3, 0.05]
        assert with_pulse.rhs(t, x) == pytest.approx(without.rhs(t, x), rel=1e-12, abs=1e-12)
        assert with_pulse.loop.plant.d(t) - without.loop.plant.d(t) == 1e4


def test_continuous_aircraft_gets_the_third_derivative_its_laws_demand():
    """Exact inversion with the true vehicle (ideal observer): the sigma''' the true model's
    Taylor series gives under the computed delta_c is each channel's demand."""
    model = continuous.Model("aircraft", 1e-6)
    ac = model.loop.aircraft
    x = list(model.x0)
    x[0] += 0.002
    x[5] += 0.01
    t = 0.3  # rho(0.3) = 3.7 deg: the initial error (1.5 deg) is inside
    X = ac.taylor(t, x, [0.0] * 3, 3)
    demand = [model._law(c, t, [X[i][0], X[i][1], 2 * X[i][2]], 0.0) / c.k
              for i, c in enumerate(model.controllers)]
    dx = model.rhs(t, x)
    dc = [x[6 + i] + ac.p.tau * dx[6 + i] for i in range(3)]  # delta' = (delta_c - delta) / tau
    achieved = [6 * j[3] for j in ac.taylor(t, x, dc, 3)[:3]]
    assert achieved == pytest.approx(demand, rel=1e-8, abs=1e-9)


def test_continuous_chain_lyapunov_function_decreases_after_a_kick():
    """Eq. 35 in the continuous loop: V = sum e_i^2 / 2 of the controller's errors never grows
    along the solver's accepted steps after an x2 kick (V' = sum e_i u_pt(e_i) <= 0)."""
    from scipy.integrate import solve_ivp

    model = continuous.Model("chain", 1e-3)
    law, ref = model.controllers[0].law, [0.0] * 4
    x0 = [0.0, 0.5, 0.0]
    sol = solve_ivp(model.rhs, (grid.T0, grid.T0 + 2.0), x0, method=continuous.METHOD,
                    rtol=continuous.RTOL, atol=continuous.ATOL)
    V = np.array([0.5 * sum(e * e for e in law.control(t, list(y), ref).errors)
                  for t, y in zip(sol.t, sol.y.T)])
    assert V[0] > 1.0 and V[-1] < 1e-6 * V[0]
    assert np.all(np.diff(V) <= 1e-9 * V[:-1])


def test_continuous_run_reconverges_from_the_kick_that_breaks_the_sampled_loop():
    """x1 kick to 0.9 rhoT (h = 1 ms: the envelope at 5.043 s): in continuous time it
    reconverges within T, with a peak of the kick itself."""
    kind = grid.kind("chain", "kick x1")
    saved = continuous.prefix("chain", 1e-6)
    r = continuous.perturbed("chain", 1e-6, kind, 0.09, saved)
    assert r["outcome"] == "ok" and 0.5 < r["reconvergence"] < grid.T
    assert r["peak"] == pytest.approx(0.9, abs=0.01)


# -- boundaries and the table ----------------------------------------------------------------

def _rows(outcomes, name="kick x2", h=1e-3, eps=1e-6, timing="step"):
    k = grid.kind("chain", name)
    return [{"task": "run", "plant": "chain", "kind": name, "size": s, "h": h, "eps": eps,
             "timing": timing, "outcome": o, "reconvergence": 1.0 if o == "ok" else None}
            for s, o in zip(k.sizes, outcomes)]


@pytest.mark.parametrize("outcomes, largest_ok, smallest_failed, domain, monotone, cell", [
    (["ok"] * 6, 4.0, None, 4.0, True, "all (<= 4)"),
    (["ok", "ok", "ok", "envelope", "envelope", "late"], 0.5, 1.0, 0.5, True, "<= 0.5; 1 env."),
    (["ok", "ok", "ok", "envelope", "ok", "envelope"], 2.0, 1.0, 0.5, False,
     "<= 0.5; 1 env. (ok again at 2)"),
    (["late"] + ["envelope"] * 5, None, 0.1, None, True, "none; 0.1 late"),
])
def test_boundaries(outcomes, largest_ok, smallest_failed, domain, monotone, cell):
    (e,) = tables.boundaries(_rows(outcomes))
    assert (e["largest_ok"], e["smallest_failed"], e["domain"], e["monotone"]) == \
        (largest_ok, smallest_failed, domain, monotone)
    assert cell in tables.markdown_table([e], "chain")


def test_continuous_rows_have_no_timing_and_h_zero():
    (e,) = tables.boundaries(_rows(["ok"] * 6, h=grid.CONTINUOUS, timing="none"))
    assert e["h"] == 0.0 and e["continuous"] and e["timing"] == "none"


def test_a_task_reports_its_failure_as_a_row():
    row = study.task({"case": 1, "task": "run", "plant": "chain", "h": H, "eps": 1e-6,
                      "kind": "no such kind", "size": 1.0, "timing": "step", "saved": {}})
    assert row["status"] == "failed" and "KeyError" in row["error"]


# -- a small study, its files and the command line -------------------------------------------

@pytest.fixture(scope="module")
def small_study(built_fmus, tmp_path_factory):
    out = tmp_path_factory.mktemp("domain")
    rows, _, failed = study.run_study(out, workers=0, plants=("chain",),
                                      steps=(1e-3, grid.CONTINUOUS), epsilons=(1e-3,),
                                      kinds=["kick x1"], sizes={"kick x1": (0.05, 0.095)})
    _, paths, not_written = study.write_report(rows, out)
    assert failed == not_written == []
    return out, rows, paths


def test_small_study_writes_rows_table_json_and_heatmap(small_study):
    out, rows, paths = small_study
    assert [r["status"] for r in rows] == ["ok"] * len(rows)
    assert len([r for r in rows if r["task"] == "run"]) == 2 * 2 + 2  # two timings + continuous
    data = json.loads(paths["json"].read_text())
    assert {(e["h"], e["timing"]) for e in data["entries"]} == \
        {(1e-3, "step"), (1e-3, "sample"), (0.0, "none")}
    for e in data["entries"]:
        assert e["plant"] == "chain" and e["perturbation"] == "kick x1" and e["t0"] == grid.T0
    assert paths["heatmap"].stat().st_size > 10_000
    table = paths["table"].read_text()
    assert "| kick x1 (" in table
    # the trade-off row of h = 1 ms, eps = 1e-3 counts the rows: two sizes, both timings
    ok = sum(r["outcome"] == "ok" for r in rows if r["task"] == "run" and r["h"] == 1e-3)
    assert "| 1e-3 | 0.001 |" in table and f" {ok}/4 | 0/0 |" in table


def test_the_guarantee_report_reads_the_json(small_study):
    """The boundaries file is in the form gptc_studies.guarantee.domain reads: a kick x1 of 0.05 at
    h = 1 ms, eps = 1e-3 is inside the measured domain."""
    from gptc_studies.guarantee import domain as gd

    entries, note = gd.load(small_study[2]["json"])
    status, text, entry = gd.check(entries, note, "chain", gd.Perturbation("kick x1", 0.05, 5.0),
                                   1e-3, 1e-3)
    assert status == "met", text


def test_report_only_from_saved_rows(small_study, tmp_path):
    out = small_study[0]
    proc = subprocess.run([*GPTC, "global", "--domain",
                           "--report-only", str(out / "rows.json"), "--output-dir", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "| perturbation (sizes) | timing | eps |" in proc.stdout
    assert (tmp_path / "global_domain.json").is_file()


def test_help_shows_the_docstring_and_every_default():
    proc = subprocess.run([*GPTC, "global", "--help"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0
    assert "Domain (--domain)." in proc.stdout and "Exit status:" in proc.stdout
    options = proc.stdout.split("options:")[1]
    for opt in ("--t0", "--output-dir", "--domain", "--workers", "--report-only", "--docs"):
        assert opt in options
    assert options.count("(default") == 6


def test_comparison_prints_one_table():
    rows = [{"perturbation": "kick x1", "size": 0.01, "controller": "GPT (proposed)",
             "reconvergence": "0.900", "within_T": "yes", "note": "peak 0.01"},
            {"perturbation": "kick x1", "size": 0.09, "controller": "FAPTC",
             "reconvergence": "", "within_T": "no", "note": "envelope"}]
    text = global_study.markdown(rows)
    lines = text.splitlines()
    assert lines[0].startswith("| perturbation | size | controller |")
    assert len(lines) == 4 and "| - |" in lines[3]
    assert not any(line.startswith("{") for line in lines)
