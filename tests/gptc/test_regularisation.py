"""The effect of the regularisation eps of sig(e)^k (gptc.laws) on the Sec. 4.1 loop: with the
default eps = 1e-6 the residual after T is ~7e-11; with eps = 1e-10 (practically the raw law)
the |e|^(-alpha) terms of the derivatives make u spike and the residual grows by > 3 orders."""

import json

import numpy as np
import pytest

from master import scenario

from gptc_studies import monolithic
from runs import SCENARIOS


def residual(case, eps):
    data = json.loads((SCENARIOS / f"{case}.json").read_text())
    data["components"]["controller"]["parameters"]["eps"] = eps
    r = monolithic.run_chain_loop(scenario.from_dict(data, base=SCENARIOS))
    late = r.column("time") >= 3.0
    return (np.max(np.abs(r.column("plant.x1")[late])),
            np.max(np.abs(r.column("controller.u")[late])))


@pytest.mark.parametrize("case", ["sec41_case_a", "sec41_case_b"])
def test_regularisation_keeps_the_residual_small(built_fmus, case):
    x1_reg, u_reg = residual(case, 1e-6)
    x1_raw, u_raw = residual(case, 1e-10)
    assert x1_reg < 1e-9                  # measured 6.8e-11 in both cases
    assert x1_raw > 1e3 * x1_reg          # measured 4.3e-5 (a), 2.6e-4 (b)
    assert u_reg < 1.01                   # |u| = |d_hat| <= 1 once converged
    assert u_raw > 10 * u_reg             # measured 58 (a), 184 (b)
