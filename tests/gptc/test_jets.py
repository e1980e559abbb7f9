"""Taylor-mode arithmetic against sympy series of the same expressions (independent)."""

import math

import pytest
import sympy as sp

from gptc import jets

t = sp.Symbol("t")
DEG = 6


def coeffs(expr, t0):
    """Normalised Taylor coefficients of expr(t) at t0, by sympy differentiation."""
    return [float(sp.diff(expr, t, k).subs(t, t0)) / math.factorial(k) for k in range(DEG + 1)]


F = sp.sin(t) + t ** 2 / 3 + 0.7
G = sp.exp(t / 2) + sp.cos(3 * t)


@pytest.mark.parametrize("name,op,expr", [
    ("mul", lambda f, g: jets.mul(f, g), F * G),
    ("div", lambda f, g: jets.div(f, g), F / G),
    ("exp", lambda f, g: jets.exp(f), sp.exp(F)),
    ("power", lambda f, g: jets.power(g, -0.62), G ** -0.62),
    ("tan", lambda f, g: jets.tan_sec2(jets.scale(f, 0.4))[0], sp.tan(0.4 * F)),
    ("sec2", lambda f, g: jets.tan_sec2(jets.scale(f, 0.4))[1], 1 / sp.cos(0.4 * F) ** 2),
    ("deriv", lambda f, g: jets.deriv(f) + [0.0], sp.diff(F, t)),
])
def test_jet_operations_match_sympy(name, op, expr):
    t0 = 0.3
    f, g = coeffs(F, t0), coeffs(G, t0)
    got = op(f, g)
    want = coeffs(expr, t0)
    n = DEG if name == "deriv" else DEG + 1
    assert got[:n] == pytest.approx(want[:n], rel=1e-11, abs=1e-11)


def test_derivative_conversion_round_trip():
    d = [1.5, -2.0, 3.25, 0.5]
    assert jets.to_derivatives(jets.from_derivatives(d)) == pytest.approx(d, rel=1e-15)
