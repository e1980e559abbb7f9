"""The guarantee's sampling criterion h w < c_n (gptc_studies/guarantee/criteria.py, derived in
its docstring and docs/guarantee.md) against its derivation computed independently, and the
report's verdict just either side of the threshold.

The judge: the chain x^(n) = u, u held over h and fed back with all n poles at -w (w = 1,
h = hw), discretised by the matrix exponential of the augmented system [[A, b], [0, 0]] hw
(scipy.linalg.expm, not the series of criteria._zoh_chain), stable iff the spectral radius of
A_d - b_d K is < 1; c_n is where that radius crosses 1 (brentq).  Then a report (nothing run:
analysis.report_of with no result) of Sec. 4.1 (a) (n = 3) and of the user's n = 2 scenario at
steps h that put h (a + b eps^-alpha) at 0.97 c_n and 1.03 c_n: "sampling near zero" met,
then violated."""

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import brentq

from gptc.laws import PTLaw
from gptc_studies.guarantee import analysis, criteria, runner

from runs import SCENARIOS

USER = Path(__file__).resolve().parents[1] / "data" / "guarantee_user_n2.json"
NO_STUDY = SCENARIOS / "no_such_domain_study.json"


def _radius(n: int, hw: float) -> float:
    A = np.diag(np.ones(n - 1), 1)
    b = np.zeros(n)
    b[-1] = 1.0
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A, b
    E = expm(M * hw)
    ad, bd = E[:n, :n], E[:n, n]
    k = np.poly(-np.ones(n))[1:][::-1]  # s^n + k_n s^(n-1) + ... + k_1 = (s + 1)^n
    return float(max(abs(np.linalg.eigvals(ad - np.outer(bd, k)))))


def _c(n: int) -> float:
    return brentq(lambda hw: _radius(n, hw) - 1.0, 0.05, 2.0 if n > 1 else 3.0, xtol=1e-12)


def test_the_sampling_bounds_are_the_derivations():
    """c_1 = 2, c_2 = 1 (analytic), c_3 = 0.675, c_4 = 0.511, c_5 = 0.412 (docs/guarantee.md,
    3 digits) from the matrix-exponential judge; criteria.zoh_chain_limit equal to it to 1e-8."""
    for n, documented in ((1, 2.0), (2, 1.0), (3, 0.675), (4, 0.511), (5, 0.412)):
        c = _c(n)
        assert c == pytest.approx(documented, abs=5e-4), n
        assert criteria.zoh_chain_limit(n) == pytest.approx(c, abs=1e-8), n


def _sampling_near_zero(path: Path, data: dict, h: float) -> analysis.Condition:
    data = copy.deepcopy(data)
    data["experiment"]["step"] = h
    data["experiment"]["stop"] = 100 * h
    base = path.parent
    prepared = runner.prepare(data, base, path)
    rep = analysis.report_of(path, data, prepared, None, domain_path=NO_STUDY)
    ctl = next(c for c in rep.channels if c.kind == "controller")
    return next(x for x in ctl.conditions if x.name == "sampling near zero")


@pytest.mark.parametrize("path", [SCENARIOS / "sec41_case_a.json", USER],
                         ids=["sec41_case_a_n3", "user_n2"])
def test_the_report_is_met_just_below_c_n_and_violated_just_above(built_fmus, path):
    data, _ = runner.load_data(path)
    P = data["components"]["controller"]["parameters"]
    n = int(P["n"])
    law = PTLaw(P["alpha"], P["T"], P["p"], P["q"], P["mu"], N=n, eps=P["eps"])
    w0 = criteria.law_slope_at_zero(law)
    c = _c(n)
    below = _sampling_near_zero(path, data, 0.97 * c / w0)
    above = _sampling_near_zero(path, data, 1.03 * c / w0)
    assert below.status == "met", below.short
    assert above.status == "violated", above.short
    assert f"needs < c_{n} = {c:.3f}" in above.short
    assert math.isclose(float(above.value.rsplit("= ", 1)[1]), 1.03 * c, rel_tol=1e-2)
