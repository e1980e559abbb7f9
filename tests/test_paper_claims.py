"""The claims of Sec. 4.1 (Figs. 2-7, Remarks 3-6) as measured properties of the co-simulation,
for case (a) x(0) = (2, 1, 0), d = sin t and case (b) x(0) = (3, 2, 0), d = cos t."""

import numpy as np
import pytest

from gptc.performance import PerformanceFunction
from runs import cosim_run

ENV = PerformanceFunction(rho0=5.0, rhoT=0.1, T=3.0)
T1 = 1.0
CASES = ["sec41_case_a", "sec41_case_b"]


@pytest.fixture(scope="module", params=CASES)
def run(request, built_fmus):
    return cosim_run(request.param)


def test_error_stays_inside_the_envelope_at_every_step(run):
    t, x1 = run.column("time"), run.column("plant.x1")
    rho = np.array([ENV(ti) for ti in t])
    assert np.all(np.abs(x1) < rho)
    assert np.max(np.abs(x1) / rho) < 0.75  # measured 0.45 (a) and 0.74 (b)


def test_error_is_inside_rhoT_from_T_on(run):
    t, x1 = run.column("time"), run.column("plant.x1")
    assert np.all(np.abs(x1[t >= ENV.T]) < ENV.rhoT)


def test_error_converges_to_zero_not_only_into_the_envelope(run):
    """Remark 5: after T the error goes to (numerically) zero: measured max |x1| = 6.8e-11."""
    t = run.column("time")
    late = t >= ENV.T
    assert np.max(np.abs(run.column("plant.x1")[late])) < 1e-9
    assert np.max(np.abs(run.column("plant.x2")[late])) < 1e-7
    assert np.max(np.abs(run.column("plant.x3")[late])) < 1e-5


def test_observer_tracks_the_disturbance_after_T1(run):
    """From T1 on: |d - d_hat| < 1.6e-3 against the instantaneous d (the estimate is the average
    of d over the step before the previous communication point: a lag of 1.5 h |d'|), and
    < 1e-6 against that step average (trapezoid of the recorded d)."""
    t, d, d_hat = run.column("time"), run.column("plant.d"), run.column("observer.d_hat")
    late = t >= T1
    assert np.max(np.abs(d - d_hat)[late]) < 1.6e-3
    step_avg = np.empty_like(d)
    step_avg[2:] = (d[:-2] + d[1:-1]) / 2
    assert np.max(np.abs(step_avg - d_hat)[late]) < 1e-6
    early = (t > 0) & (t < 0.01)
    assert np.max(np.abs(d - d_hat)[early]) > 0.1  # it did start with an error (e_hat0 = 1)
