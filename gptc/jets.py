"""Truncated Taylor series ("jets"): exact forward-mode derivatives of any order.

A jet of degree m is a list ``[c0, c1, ..., cm]`` of *normalised* Taylor coefficients of a
signal f around the current time t0,

    f(t0 + s) = c0 + c1 s + c2 s^2 + ... + cm s^m + O(s^(m+1)),   c_k = f^(k)(t0) / k!.

Every operation below propagates the coefficients exactly (standard recurrences of Taylor-mode
automatic differentiation, e.g. Griewank & Walther, "Evaluating Derivatives", ch. 13), so the
time derivatives of a composed expression are exact up to floating-point rounding, for any order,
at a cost quadratic in the degree.  The backstepping controller (eqs. 20-35) uses this to obtain
the *total* time derivatives d/dt x_id along the chain: x1's jet carries x2, x3, ... as its
derivatives, the reference's jet carries x1d', x1d'', ..., the envelope's jet carries rho', rho'',
...; composing the virtual laws on jets then yields exactly the sums of partial derivatives times
next derivatives that eqs. 23-34 write out.

All operands of a binary operation must have the same length; callers truncate with slicing.
The coefficients may also be sympy expressions (the elementary functions then dispatch to
sympy): :mod:`gptc.aircraft_symbolic` derives the feedback linearisation by evaluating the one
model implementation on symbols.
"""

from __future__ import annotations

import math
from typing import List, Sequence

Jet = List[float]


def _elementary(name: str):
    fn = getattr(math, name)

    def call(v):
        try:
            return fn(v)
        except TypeError:  # a symbolic coefficient
            import sympy

            return getattr(sympy, name)(v)

    call.__name__ = name
    return call


_sin, _cos, _tan, _exp = (_elementary(n) for n in ("sin", "cos", "tan", "exp"))


def const(value: float, degree: int) -> Jet:
    """Jet of degree ``degree`` of the constant signal ``value``."""
    return [float(value)] + [0.0] * degree


def from_derivatives(derivs: Sequence[float]) -> Jet:
    """Jet from plain derivatives ``derivs`` = [f, f', f'', ...] (divides the k-th by k!)."""
    return [d / math.factorial(k) for k, d in enumerate(derivs)]


def to_derivatives(jet: Sequence[float]) -> List[float]:
    """Plain derivatives [f, f', f'', ...] of a jet (multiplies the k-th coefficient by k!)."""
    return [c * math.factorial(k) for k, c in enumerate(jet)]


def deriv(a: Sequence[float]) -> Jet:
    """Jet of the time derivative f' of the jet ``a`` of f (one degree less)."""
    return [k * a[k] for k in range(1, len(a))]


def add(a: Sequence[float], b: Sequence[float]) -> Jet:
    """Sum a + b of two jets."""
    return [x + y for x, y in zip(a, b)]


def sub(a: Sequence[float], b: Sequence[float]) -> Jet:
    """Difference a - b of two jets."""
    return [x - y for x, y in zip(a, b)]


def scale(a: Sequence[float], k: float) -> Jet:
    """k a for a constant k."""
    return [k * x for x in a]


def shift(a: Sequence[float], k: float) -> Jet:
    """a + k for a constant k."""
    out = list(a)
    out[0] += k
    return out


def mul(a: Sequence[float], b: Sequence[float]) -> Jet:
    """Product a b (Cauchy product): c_k = sum_j a_j b_(k-j)."""
    return [sum(a[j] * b[k - j] for j in range(k + 1)) for k in range(len(a))]


def div(a: Sequence[float], b: Sequence[float]) -> Jet:
    """Quotient a / b: c_k = (a_k - sum_(j<k) c_j b_(k-j)) / b_0."""
    b0 = b[0]
    c: Jet = []
    for k in range(len(a)):
        c.append((a[k] - sum(c[j] * b[k - j] for j in range(k))) / b0)
    return c


def exp(a: Sequence[float]) -> Jet:
    """exp(a): k y_k = sum_(j=1..k) j a_j y_(k-j)."""
    y = [_exp(a[0])]
    for k in range(1, len(a)):
        y.append(sum(j * a[j] * y[k - j] for j in range(1, k + 1)) / k)
    return y


def power(a: Sequence[float], c: float) -> Jet:
    """a^c for a real exponent c and a_0 > 0:
    y_k = (1 / (k a_0)) sum_(j=1..k) (c j - k + j) a_j y_(k-j)."""
    a0 = a[0]
    y = [a0 ** c]
    for k in range(1, len(a)):
        y.append(sum((c * j - k + j) * a[j] * y[k - j] for j in range(1, k + 1)) / (k * a0))
    return y


def tan_sec2(a: Sequence[float]) -> tuple[Jet, Jet]:
    """(tan(a), sec^2(a)) together, from tan' = sec^2 = 1 + tan^2:
    k t_k = sum_(j=1..k) j a_j s_(k-j),   s = 1 + t^2."""
    t0 = _tan(a[0])
    t = [t0]
    s = [1.0 + t0 * t0]
    for k in range(1, len(a)):
        t.append(sum(j * a[j] * s[k - j] for j in range(1, k + 1)) / k)
        s.append(sum(t[j] * t[k - j] for j in range(k + 1)))
    return t, s


def sin_cos(a: Sequence[float]) -> tuple[Jet, Jet]:
    """(sin(a), cos(a)) together: k s_k = sum_j j a_j c_(k-j),  k c_k = -sum_j j a_j s_(k-j)."""
    s = [_sin(a[0])]
    c = [_cos(a[0])]
    for k in range(1, len(a)):
        s.append(sum(j * a[j] * c[k - j] for j in range(1, k + 1)) / k)
        c.append(-sum(j * a[j] * s[k - j] for j in range(1, k + 1)) / k)
    return s, c
