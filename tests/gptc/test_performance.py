"""The performance function rho(t) (eqs. 16-17) and the tan transform (eq. 19)."""

import math

import pytest
import sympy as sp

from gptc.performance import EnvelopeViolation, PerformanceFunction, tan_transform

ENV = PerformanceFunction(rho0=5.0, rhoT=0.1, T=3.0)
t = sp.Symbol("t")
RHO = (5 - sp.Rational(1, 10)) * sp.exp(-3 * t / (3 - t)) + sp.Rational(1, 10)


def test_end_values():
    assert ENV(0.0) == 5.0
    assert ENV(3.0) == 0.1
    assert ENV(100.0) == 0.1


@pytest.mark.parametrize("t0", [0.0, 0.4, 1.5, 2.5, 2.9])
def test_derivatives_equal_symbolic_differentiation(t0):
    got = ENV.derivatives(t0, 6)
    want = [float(sp.diff(RHO, t, k).subs(t, t0)) for k in range(7)]
    assert got == pytest.approx(want, rel=1e-10, abs=1e-12)


@pytest.mark.parametrize("t0", [0.3, 1.7])
def test_derivatives_equal_bell_polynomial_form_of_eq17(t0):
    """rho^(n) = (rho0 - rhoT) exp(-mu) sum_k B_(n,k)(-mu', ..., -mu^(n-k+1)),
    mu^(k) = T^2 k! / (T - t)^(k+1): the paper's own formula, with sympy's Bell polynomials."""
    T = 3.0
    mu = [T * t0 / (T - t0)] + [T ** 2 * math.factorial(k) / (T - t0) ** (k + 1)
                                for k in range(1, 8)]
    for n in range(1, 7):
        args = [-mu[j] for j in range(1, n + 1)]
        P = sum(float(sp.bell(n, k, args[: n - k + 1])) for k in range(1, n + 1))
        assert ENV.derivatives(t0, n)[n] == pytest.approx(4.9 * math.exp(-mu[0]) * P, rel=1e-10)


def test_derivatives_are_continuous_at_T():
    """Every derivative tends to 0 from the left and is 0 on the right: C-infinity at T."""
    left = [ENV.derivatives(3.0 - dt, 5) for dt in (1e-1, 3e-2, 1e-2)]
    for k in range(1, 6):
        assert abs(left[-1][k]) < 1e-30
        assert abs(left[-1][k]) < abs(left[0][k])
    assert ENV.derivatives(3.0 + 1e-9, 5)[1:] == [0.0] * 5


def test_first_derivative_matches_finite_difference():
    h = 1e-6
    for t0 in (0.2, 1.0, 2.0, 2.8):
        fd = (ENV(t0 + h) - ENV(t0 - h)) / (2 * h)
        assert ENV.derivatives(t0, 1)[1] == pytest.approx(fd, rel=1e-6)


def test_monotone_between_rho0_and_rhoT():
    """Strictly decreasing while exp(-mu) is resolvable in double precision, never increasing."""
    values = [ENV(0.01 * k) for k in range(301)]
    assert all(a >= b for a, b in zip(values, values[1:]))
    assert all(a > b for a, b in zip(values[:250], values[1:251]))
    assert all(0.1 <= v <= 5.0 for v in values)


def test_tan_transform():
    assert tan_transform(0.0, 2.0) == 0.0
    assert tan_transform(1.0, 2.0) == pytest.approx(1.0)
    assert tan_transform(-1.999999, 2.0) < -1e5
    with pytest.raises(EnvelopeViolation, match="envelope"):
        tan_transform(2.0, 2.0)


@pytest.mark.parametrize("kw,name", [(dict(rho0=0.1, rhoT=0.1, T=1.0), "rho0"),
                                     (dict(rho0=1.0, rhoT=0.0, T=1.0), "rhoT"),
                                     (dict(rho0=1.0, rhoT=0.1, T=-1.0), "T")])
def test_bad_parameters_are_named(kw, name):
    with pytest.raises(ValueError, match=name):
        PerformanceFunction(**kw)
