"""The sampled-data disturbance observer (Sec. 3.1): the discrete form of eq. 15 and
predefined-time convergence of e_tilde within T1."""

import math

import pytest

from gptc.laws import PTLaw, settling_time
from gptc.observer import PTObserver

TABLE1 = PTLaw(alpha=0.2, T=1.0, p=2.0, q=1.0, mu=1.0)


def simulate(d, e_hat0, h=1e-3, t_end=3.0, beta=1.0, u=lambda t: 0.0):
    """x_n' = u + d(t) integrated exactly (d given by its antiderivative D)."""
    D, d_avg = d
    obs = PTObserver(TABLE1, beta, e_hat0=e_hat0)
    xn, rows = 0.3, []
    obs.update(xn, 0.0, 0.0, h)
    for k in range(1, int(round(t_end / h)) + 1):
        t0, t1 = (k - 1) * h, k * h
        uk = u(t0)
        xn += h * uk + D(t1) - D(t0)
        d_hat = obs.update(xn, 0.0, uk, h)
        rows.append((t1, d_hat, d_avg(t0, t1), obs.e_tilde, d(t1) if callable(d) else None))
    return obs, rows


SIN = (lambda t: -math.cos(t), lambda a, b: (math.cos(a) - math.cos(b)) / (b - a))


def test_estimation_error_is_beta_e_tilde_for_the_step_average():
    """d_hat_k = dbar_k - beta e_tilde_k exactly (the discrete eq. 15), for any input u."""
    for beta in (0.5, 1.0, 4.0):
        _, rows = simulate(SIN, e_hat0=0.7, beta=beta, u=lambda t: 3 * math.sin(5 * t))
        for t, d_hat, d_avg, e_tilde, _ in rows:
            assert d_hat == pytest.approx(d_avg - beta * e_tilde, abs=1e-9)


def test_e_tilde_settles_within_T1_as_eq12_predicts():
    """The forward-Euler e_tilde of the sampled observer settles like the continuous eq. 12
    (closed form), with a first-order discretisation error (measured: 7-10 h)."""
    for e_hat0 in (0.01, 1.0, 50.0):
        for h in (1e-3, 1e-4):
            _, rows = simulate(SIN, e_hat0=e_hat0, h=h)
            settled = next(t for t, _, _, e, _ in rows if abs(e) < 1e-9)
            assert settled < TABLE1.T
            assert settled == pytest.approx(settling_time(TABLE1, e_hat0, 1e-9), abs=12 * h)


def test_time_varying_disturbance_is_tracked_after_T1():
    """After T1 the estimate differs from d = sin t at the sample only by the step-average lag
    (h/2 |d'| <= 5e-4 for h = 1 ms)."""
    _, rows = simulate(SIN, e_hat0=1.0)
    late = [abs(d_hat - math.sin(t)) for t, d_hat, *_ in rows if t >= TABLE1.T]
    assert max(late) < 0.5e-3 * 1.01
    assert max(abs(d_hat - avg) for t, d_hat, avg, *_ in rows if t >= TABLE1.T) < 1e-9


def test_bad_beta_is_named():
    with pytest.raises(ValueError, match="beta"):
        PTObserver(TABLE1, 0.0)
