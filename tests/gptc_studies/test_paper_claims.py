"""The claims of Sec. 4.1 (Figs. 2-7, Remarks 3-6) as measured properties of the co-simulation,
for case (a) x(0) = (2, 1, 0), d = sin t and case (b) x(0) = (3, 2, 0), d = cos t, under the
Gauss-Seidel master and under Jacobi (with the delays the master derives, tests/gptc/test_timing.py).

The envelope and the observer's settling bound are written from the paper's equations (eq. 16;
Lemma 1) in tests/claims.py, not taken from the code under test."""

import numpy as np
import pytest

from claims import (ALPHA1, CHAIN_RESIDUAL, E_HAT0, MU1, P1, Q1, RHOT, T, T1, envelope,
                    lemma1_settling_time)
from runs import cosim_run

H = 1e-3
CASES = ["sec41_case_a", "sec41_case_b"]
ALGORITHMS = ["gauss-seidel", "jacobi"]


@pytest.fixture(scope="module", params=[(c, a) for c in CASES for a in ALGORITHMS],
                ids=lambda p: f"{p[0]}-{p[1]}")
def run(request, built_fmus):
    case, algorithm = request.param
    return algorithm, cosim_run(case, algorithm=algorithm)


def test_the_envelope_written_here_is_the_one_the_controller_reports(run):
    _, r = run
    assert np.max(np.abs(r.column("controller.rho") - envelope(r.column("time") - H))[1:]) \
        < 1e-12  # row k + 1 holds the rho the controller used at its sample t_k


def test_error_stays_inside_the_envelope_at_every_step(run):
    _, r = run
    t, x1 = r.column("time"), r.column("plant.x1")
    rho = envelope(t)
    assert np.all(np.abs(x1) < rho)
    assert np.max(np.abs(x1) / rho) < 0.75  # measured 0.45 (a) and 0.74 (b), both algorithms


def test_error_is_inside_rhoT_from_T_on(run):
    _, r = run
    t, x1 = r.column("time"), r.column("plant.x1")
    assert np.all(np.abs(x1[t >= T]) < RHOT)


def test_error_settles_before_T_and_converges_to_zero(run):
    """Theorem 2 / Remark 5: the error reaches zero (numerically) before T, not only the
    envelope: |x1| < 1e-6 for good from 1.45-1.47 s (measured), and after T max |x1| is the
    sampling residual."""
    algorithm, r = run
    t, x1 = r.column("time"), r.column("plant.x1")
    settled = t[np.nonzero(np.abs(x1) >= 1e-6)[0][-1] + 1]
    assert settled < T
    late = t >= T
    assert np.max(np.abs(x1[late])) < CHAIN_RESIDUAL[algorithm]
    assert np.max(np.abs(r.column("plant.x2")[late])) < 1e-7
    assert np.max(np.abs(r.column("plant.x3")[late])) < 1e-5


def test_observer_error_settles_within_its_lemma1_time(run):
    """e_tilde' = u_pt1(e_tilde) (eq. 12) from e_tilde(0) = -e_hat0 settles by the closed-form
    time of Lemma 1 (0.253 s < T1 = 1 s); the sampled (forward-Euler) error is below 1e-6 from
    0.223 s (measured), and it did start large."""
    _, r = run
    t, e = r.column("time"), r.column("observer.e_tilde")
    ts = lemma1_settling_time(-E_HAT0, ALPHA1, T1, P1, Q1, MU1)
    assert 0.25 < ts < T1
    assert np.max(np.abs(e[t >= ts + 10 * H])) < 1e-6
    assert np.max(np.abs(e[(t > H) & (t < ts / 2)])) > 1e-2


def test_observer_tracks_the_disturbance_after_T1(run):
    """From T1 on: |d - d_hat| < 1.6e-3 against the instantaneous d (the estimate is the average
    of d over the step before the previous communication point: a lag of 1.5 h |d'|), and
    < 1e-6 against that step average (trapezoid of the recorded d)."""
    _, r = run
    t, d, d_hat = r.column("time"), r.column("plant.d"), r.column("observer.d_hat")
    late = t >= T1
    assert np.max(np.abs(d - d_hat)[late]) < 1.6e-3
    step_avg = np.empty_like(d)
    step_avg[2:] = (d[:-2] + d[1:-1]) / 2
    assert np.max(np.abs(step_avg - d_hat)[late]) < 1e-6
    early = (t > 0) & (t < 0.01)
    assert np.max(np.abs(d - d_hat)[early]) > 0.1  # it did start with an error (e_hat0 = 1)
