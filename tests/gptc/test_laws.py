"""The predefined-time law u_pt (eqs. 11/12, 22-34): Lemma 1 identity, settling within T from
1e-3 ... 1e3, the closed-form settling time, and the regularisation."""

import math
import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gptc.laws import PTLaw, settling_time, sig, sig_jet

TABLE1_CONTROLLER = dict(alpha=0.38, T=3.0, p=1.0, q=1.0, mu=1.0)
TABLE1_OBSERVER = dict(alpha=0.2, T=1.0, p=2.0, q=1.0, mu=1.0)


@pytest.mark.parametrize("params", [TABLE1_CONTROLLER, TABLE1_OBSERVER])
@pytest.mark.parametrize("N", [1, 3])
def test_lyapunov_derivative_is_lemma1_bound(params, N):
    """e u_pt(e) equals the Lemma 1 right-hand side written independently from the paper."""
    law = PTLaw(N=N, **params)
    a, T, p, q, mu = (params[k] for k in ("alpha", "T", "p", "q", "mu"))
    for e in (-7.0, -0.3, 1e-4, 0.9, 25.0):
        V = e * e / 2
        lemma1 = -(math.pi / (a * T * mu * math.sqrt(p * q))) * (
            p * V ** (1 - a / 2) + mu ** 2 * q * N ** (a / 2) * V ** (1 + a / 2)
            + 2 * mu * math.sqrt(p * q) * V)
        assert e * law(e) == pytest.approx(lemma1, rel=1e-12)


def _settle(law, e0, threshold):
    """Time for e' = u_pt(e) to reach |e| <= threshold, by an adaptive integrator."""
    event = lambda t, y: abs(y[0]) - threshold  # noqa: E731
    event.terminal = True
    sol = solve_ivp(lambda t, y: [law(y[0])], (0.0, 10 * law.T), [e0], events=event,
                    rtol=1e-11, atol=1e-14, method="LSODA")
    assert sol.t_events[0].size == 1, "never settled"
    return sol.t_events[0][0]


@pytest.mark.parametrize("params", [TABLE1_CONTROLLER, TABLE1_OBSERVER])
@pytest.mark.parametrize("e0", [1e-3, 1e-1, 1.0, 10.0, 1e2, 1e3, -1e3])
def test_settles_within_T_and_matches_closed_form(params, e0):
    law = PTLaw(**params)
    threshold = 1e-9
    t_num = _settle(law, e0, threshold)
    assert t_num < law.T
    assert t_num == pytest.approx(settling_time(law, abs(e0), threshold), rel=1e-5, abs=1e-7)


def test_settling_time_bound_is_uniform_in_e0():
    """t_s -> 2T/pi as e0 -> infinity: the bound does not depend on the initial value."""
    law = PTLaw(**TABLE1_CONTROLLER)
    times = [settling_time(law, e0) for e0 in np.logspace(-3, 12, 16)]
    assert all(np.diff(times) > 0) and max(times) < 2 * law.T / math.pi


def test_settles_within_T_with_N_errors():
    law = PTLaw(N=5, **TABLE1_CONTROLLER)
    for e0 in (1e-3, 1.0, 1e3):
        assert _settle(law, e0, 1e-9) < law.T


def test_regularised_sig_converges_to_sig():
    for e in (-2.0, -1e-3, 0.5, 30.0):
        for k in (0.62, 1.38):
            exact = sig(e, k)
            assert sig(e, k, eps=1e-8) == pytest.approx(exact, rel=1e-10)
            rel = abs(sig(e, k, eps=1e-2 * abs(e)) / exact - 1)
            assert rel == pytest.approx(abs(k - 1) / 2 * 1e-4, rel=1e-2)


def test_regularised_derivatives_are_bounded_and_match_finite_differences():
    eps, k = 1e-6, 0.62
    slope0 = sig_jet([0.0, 1.0], k, eps)[1]  # d/de at e = 0 along e(t) = t
    assert slope0 == pytest.approx(eps ** (k - 1), rel=1e-12)
    for e0 in (-0.4, 3e-6, 2.0):
        jet = sig_jet([e0, 1.0, 0.0], k, eps)
        h = 1e-4 * max(abs(e0), 1e-6)
        fd1 = (sig(e0 + h, k, eps) - sig(e0 - h, k, eps)) / (2 * h)
        fd2 = (sig(e0 + h, k, eps) - 2 * sig(e0, k, eps) + sig(e0 - h, k, eps)) / h ** 2
        assert jet[1] == pytest.approx(fd1, rel=1e-6)
        assert 2 * jet[2] == pytest.approx(fd2, rel=1e-4)


@pytest.mark.parametrize("bad", [dict(alpha=1.0), dict(alpha=0.0), dict(T=0.0), dict(p=-1.0),
                                 dict(q=0.0), dict(mu=float("nan"))])
def test_parameters_out_of_range_are_named(bad):
    params = dict(TABLE1_CONTROLLER, **bad)
    with pytest.raises(ValueError, match=list(bad)[0]):
        PTLaw(**params)


@pytest.mark.parametrize("bad, coefficient", [
    (dict(alpha=1e-300), "a"), (dict(T=1e-300), "a"), (dict(q=5e-324), "b"), (dict(mu=1e-200), "b"),
    (dict(alpha=1e-310), "a")])
@pytest.mark.parametrize("N", [1, 3, 5])
def test_coefficients_beyond_what_the_blocks_can_multiply_are_refused(bad, coefficient, N):
    """Each parameter is in range, but a coefficient of u_pt would overflow once multiplied
    (a^(N+1) in the controller's derivatives): refused, naming the most extreme parameter."""
    name, value = next(iter(bad.items()))
    with pytest.raises(ValueError, match=re.escape(f"parameter {name} = {value!r} is out of range: "
                                                   f"it makes the coefficient {coefficient} = ")):
        PTLaw(N=N, **dict(TABLE1_CONTROLLER, **bad))


def test_coefficient_limit_keeps_the_paper_gains_and_names_the_block_parameters():
    from gptc.laws import coefficient_limit

    assert coefficient_limit(1) ** 2 <= 1.8e308 and coefficient_limit(5) ** 6 <= 1.8e308
    PTLaw(N=5, **dict(TABLE1_CONTROLLER, alpha=1e-3, T=1e-3))  # a = 1e6 / pi: fine
    names = ("alpha1", "T1", "p1", "q1", "mu1")
    with pytest.raises(ValueError, match=r"parameter alpha1 = 1e-300 is out of range"):
        PTLaw(**dict(TABLE1_OBSERVER, alpha=1e-300), names=names)
    with pytest.raises(ValueError, match=r"parameter T1 must be > 0"):
        PTLaw(**dict(TABLE1_OBSERVER, T=0.0), names=names)
