"""The predefined-time law u_pt of eqs. 11/12 (observer), 22, 26, 31 and 34 (controller).

    u_pt(e) = - a e - b sig(e)^(1 - alpha) - c sig(e)^(1 + alpha),      sig(e)^k = |e|^k sign(e)

    a = pi / (alpha T)
    b = pi p / (alpha mu T sqrt(p q)) * (1/2)^(1 - alpha/2)
    c = pi q mu N^(alpha/2) / (alpha T sqrt(p q)) * (1/2)^(1 + alpha/2)

With V = e^2 / 2 and e' = u_pt(e) this gives exactly the right-hand side of Lemma 1 with
(eta, Tc, m, n) = (alpha, T, p, q):  V' = -(pi / (alpha T mu sqrt(pq))) (2 mu sqrt(pq) V
+ p V^(1 - alpha/2) + mu^2 q N^(alpha/2) V^(1 + alpha/2)).  N is the number of squared errors the
Lyapunov function sums (the chain order n in the controller, 1 in the observer); N^(alpha/2)
compensates Lemma 2 in eqs. 36-38.  For N = 1 the settling time from e(0) is known in closed form,
see :func:`settling_time`.

Regularisation (not in the paper).  The controller needs the time derivatives of u_pt(e_i)
(eqs. 26-34 differentiate the virtual laws), and d/de sig(e)^(1-alpha) = (1-alpha)|e|^(-alpha) is
unbounded at e = 0.  With ``eps > 0`` the law uses the smooth C-infinity replacement

    sig_eps(e)^k = e (e^2 + eps^2)^((k - 1) / 2),

which equals sig(e)^k up to a relative error (k-1)/2 (eps/e)^2 for |e| >> eps and is linear, with
slope eps^(k-1), for |e| << eps.  Every derivative is then bounded (|d/de sig_eps^(1-alpha)| <=
eps^(-alpha)) and exact, so the backstepping remains an exact design for the regularised law: the
Lyapunov identity V' = sum e_i u_pt(e_i) still holds, e u_pt(e) < 0 for e != 0, and the settling
bound of Lemma 1 holds down to |e| ~ eps, below which every error decays exponentially with rate at
least a + b eps^(-alpha) (i.e. far faster than the linear term alone).  ``eps = 0`` is the paper's
law (used by the observer, which never differentiates it).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Tuple

from . import jets

#: The names u_pt's parameters have in messages (a block may call them otherwise: the observer's
#: are alpha1, T1, p1, q1, mu1).
LAW_PARAMETERS = ("alpha", "T", "p", "q", "mu")


@dataclass(frozen=True)
class PTLaw:
    """Coefficients of u_pt for parameters (alpha, T, p, q, mu), N squared errors and the
    regularisation width eps (eps = 0: the paper's law).  ``names``: what messages call the
    five parameters (the block's variable names).

    Besides the range of each parameter (:func:`check_law_parameters`), the coefficients a, b, c
    they give must be finite and at most :func:`coefficient_limit` (N): a block multiplies them
    with each other (the controller differentiates u_pt up to order N, so a^(N+1) appears; the
    observer applies it step after step), so a tiny alpha, T or q that passes the range checks
    (alpha = 1e-300: a = 3e300) would otherwise give inf and NaN at the first steps."""

    alpha: float
    T: float
    p: float
    q: float
    mu: float
    N: int = 1
    eps: float = 0.0
    names: Tuple[str, str, str, str, str] = LAW_PARAMETERS

    def __post_init__(self) -> None:
        values = (self.alpha, self.T, self.p, self.q, self.mu)
        check_law_parameters(**dict(zip(self.names, values)))
        if not (isinstance(self.N, int) and self.N >= 1):
            raise ValueError(f"N must be an integer >= 1, got {self.N!r}")
        if not (math.isfinite(self.eps) and self.eps >= 0.0):
            raise ValueError(f"eps must be finite and >= 0, got {self.eps!r}")
        self._check_coefficients(values)

    def _check_coefficients(self, values) -> None:
        limit = coefficient_limit(self.N)
        named = dict(zip(LAW_PARAMETERS, zip(self.names, values)))
        for coef, formula, depends in (
                ("a", "pi / (alpha T)", ("alpha", "T")),
                ("b", "pi p / (alpha mu T sqrt(p q)) (1/2)^(1 - alpha/2)",
                 ("alpha", "T", "p", "q", "mu")),
                ("c", "pi q mu N^(alpha/2) / (alpha T sqrt(p q)) (1/2)^(1 + alpha/2)",
                 ("alpha", "T", "p", "q", "mu"))):
            try:
                value = getattr(self, coef)
            except (OverflowError, ZeroDivisionError):
                value = math.inf
            if math.isfinite(value) and abs(value) <= limit:
                continue
            # name the parameter farthest from 1 (in orders of magnitude) among those it uses
            culprit = max(depends, key=lambda k: abs(math.log10(named[k][1])))
            name, bad = named[culprit]
            given = ", ".join(f"{n} = {v!r}" for n, v in (named[k] for k in depends))
            raise ValueError(
                f"parameter {name} = {bad!r} is out of range: it makes the coefficient {coef} = "
                f"{formula} of u_pt {value:.3g} ({given}), more than the {limit:.3g} the blocks "
                f"can multiply (the largest double to the power 1/(N + 1), N = {self.N})")

    @property
    def a(self) -> float:
        return math.pi / (self.alpha * self.T)

    @property
    def b(self) -> float:
        return (math.pi * self.p / (self.alpha * self.mu * self.T * math.sqrt(self.p * self.q))
                * 0.5 ** (1.0 - self.alpha / 2.0))

    @property
    def c(self) -> float:
        return (math.pi * self.q * self.mu * self.N ** (self.alpha / 2.0)
                / (self.alpha * self.T * math.sqrt(self.p * self.q))
                * 0.5 ** (1.0 + self.alpha / 2.0))

    def __call__(self, e: float) -> float:
        """u_pt(e) for a scalar e (regularised when eps > 0)."""
        return -self.a * e - self.b * sig(e, 1.0 - self.alpha, self.eps) \
            - self.c * sig(e, 1.0 + self.alpha, self.eps)

    def jet(self, e: jets.Jet) -> jets.Jet:
        """u_pt applied to a jet of e: the exact time derivatives of u_pt(e(t)); needs eps > 0
        unless e_0 != 0."""
        return pt_jet(e, self.a, self.b, self.c, self.alpha, self.eps)


def pt_jet(e: jets.Jet, a, b, c, alpha, eps) -> jets.Jet:
    """-a e - b sig_eps(e)^(1-alpha) - c sig_eps(e)^(1+alpha) on a jet (coefficients may be
    symbols: the code generator traces it); eps: the regularisation width (0: the paper's law,
    which needs e_0 != 0)."""
    lo = sig_jet(e, 1 - alpha, eps)
    hi = sig_jet(e, 1 + alpha, eps)
    return [-a * x - b * y - c * z for x, y, z in zip(e, lo, hi)]


def sig(e: float, k: float, eps: float = 0.0) -> float:
    """sig(e)^k = |e|^k sign(e); with eps > 0 the smooth e (e^2 + eps^2)^((k-1)/2)."""
    if eps > 0.0:
        return e * (e * e + eps * eps) ** ((k - 1.0) / 2.0)
    return math.copysign(abs(e) ** k, e)


def sig_jet(e: jets.Jet, k: float, eps: float) -> jets.Jet:
    """Jet of sig_eps(e)^k = e (e^2 + eps^2)^((k-1)/2) (exact derivatives of any order)."""
    g = jets.shift(jets.mul(e, e), eps * eps)
    if g[0] == 0:
        raise ZeroDivisionError("sig(e)^k has no derivatives at e = 0 without regularisation")
    return jets.mul(e, jets.power(g, (k - 1) / 2))


def coefficient_limit(N: int) -> float:
    """The largest coefficient a, b or c of a law summing N errors: its (N + 1)-th power stays a
    finite double (1.3e154 for N = 1, 1.2e77 for N = 3, 2.4e51 for N = 5)."""
    return sys.float_info.max ** (1.0 / (N + 1))


def check_law_parameters(**params: float) -> None:
    """Raise ValueError naming the first parameter outside its range: alpha in (0, 1); T, p, q,
    mu (and their observer counterparts) > 0 and finite.  params: the values by the names the
    messages use (a name starting with "alpha" is an exponent)."""
    for name, value in params.items():
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"parameter {name} must be a finite number, got {value!r}")
        if name.startswith("alpha"):
            if not 0.0 < value < 1.0:
                raise ValueError(f"parameter {name} must lie in (0, 1), got {value!r}")
        elif value <= 0.0:
            raise ValueError(f"parameter {name} must be > 0, got {value!r}")


def settling_time(law: PTLaw, e0: float, e_end: float = 0.0) -> float:
    """Closed-form time for e' = u_pt(e) (N = 1, eps = 0) to go from |e0| to |e_end| <= |e0|;
    law: the u_pt.

    With z = V^(alpha/2), V = e^2/2, Lemma 1 with equality becomes z' = -(alpha/2) K (sqrt(p) +
    mu sqrt(q) z)^2, K = pi / (alpha T mu sqrt(pq)); so w = sqrt(p) + mu sqrt(q) z obeys
    1/w(t) = 1/w(0) + t pi / (2 T sqrt(p)), and t_s(e0 -> 0) = (2T/pi)(1 - sqrt(p)/w(0)) < 2T/pi.
    """
    if law.N != 1 or law.eps != 0.0:
        raise ValueError("the closed form holds for N = 1 and eps = 0 only")

    def w(e: float) -> float:
        return math.sqrt(law.p) + law.mu * math.sqrt(law.q) * (e * e / 2.0) ** (law.alpha / 2.0)

    return (1.0 / w(e_end) - 1.0 / w(e0)) * 2.0 * law.T * math.sqrt(law.p) / math.pi


@dataclass(frozen=True)
class LinearLaw:
    """The linear law u(e) = -k e: exponential, not predefined-time, convergence.  Used by the
    FAPTC baseline (:mod:`gptc.baselines`) in place of u_pt inside the same backstepping."""

    k: float

    def __post_init__(self) -> None:
        if not (isinstance(self.k, (int, float)) and math.isfinite(self.k) and self.k > 0.0):
            raise ValueError(f"parameter k must be a finite number > 0, got {self.k!r}")

    def __call__(self, e: float) -> float:
        return -self.k * e

    def jet(self, e: jets.Jet) -> jets.Jet:
        """-k e applied to a jet of e (its exact time derivatives)."""
        return jets.scale(e, -self.k)
