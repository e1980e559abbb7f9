"""The sweep summary's settling-time statistics (gptc_studies/sweep/table.py summarize) on a
known sample, values by hand: the settling times 0, 1, ..., 100 s in shuffled order, among runs
that did not settle and runs that failed (left out): min 0, median 50, p90 90, max 100 (the
same under every usual percentile definition: with 101 ordered values the 90 % point is the
91st value, 90, exactly)."""

import random
from types import SimpleNamespace

from gptc_studies.sweep.table import summarize


def test_min_median_p90_max_of_a_known_sample():
    times = list(range(101))
    random.Random(3).shuffle(times)
    rows = [{"case": i, "status": "ok", "success": True, "c:settling_time": float(v),
             "c:T": 3.0, "c:envelope_kept": True, "c:converged_by_T": True, "run_time_s": 1.0}
            for i, v in enumerate(times)]
    rows += [{"case": 101, "status": "ok", "success": False, "c:settling_time": None,
              "c:T": 3.0, "c:envelope_kept": False, "c:converged_by_T": False,
              "run_time_s": 1.0},
             {"case": 102, "status": "failed", "error": "diverged", "run_time_s": 1.0}]
    sweep = SimpleNamespace(cases=lambda: range(103), channels=["c"], description="known",
                            path=None, scenario_path="s.json", settling="t_below_1e6",
                            samples=0, seed=0)
    s = summarize(sweep, rows)["settling"]["c"]
    assert (s["min"], s["median"], s["p90"], s["max"]) == (0.0, 50.0, 90.0, 100.0)
    assert (s["settled"], s["not_settled"], s["envelope_left"]) == (101, 1, 1)


def test_p90_of_ten_values_interpolates_between_the_ninth_and_tenth():
    """1..10 s: p90 by linear interpolation between order statistics (docs/sweep.md)
    is 9 + 0.1 x (10 - 9) = 9.1; the 80th percentile would be 8.2."""
    rows = [{"case": i, "status": "ok", "success": True, "c:settling_time": float(i + 1),
             "c:T": 3.0, "c:envelope_kept": True, "c:converged_by_T": True} for i in range(10)]
    sweep = SimpleNamespace(cases=lambda: range(10), channels=["c"], description="", path=None,
                            scenario_path="s.json", settling="t_below_1e6", samples=0, seed=0)
    s = summarize(sweep, rows)["settling"]["c"]
    assert abs(s["p90"] - 9.1) < 1e-12 and s["median"] == 5.5
