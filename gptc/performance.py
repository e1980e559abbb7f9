"""The C-infinity performance function (eqs. 16-17) and the tan error transform (eqs. 18-19).

    rho(t) = (rho0 - rhoT) exp(-mu(t)) + rhoT,   mu(t) = T t / (T - t),   0 <= t < T
    rho(t) = rhoT,                                                           t >= T      (16)

mu^(k)(t) = T^2 k! / (T - t)^(k+1) for k >= 1, so the normalised Taylor coefficients of mu are
mu_0 = T t / (T - t) and mu_k = T^2 / (T - t)^(k+1).  rho^(k) = (rho0 - rhoT) exp(-mu) P_k with P_k
the complete Bell polynomial of (-mu', ..., -mu^(k)) (eq. 17, Faa di Bruno); here it is obtained
by the exponential recurrence of Taylor-mode differentiation (:func:`gptc.jets.exp`), which computes
the same polynomial.  Every derivative tends to 0 as t -> T- (exp(-mu) beats any power of
1/(T - t)), and is 0 for t > T, so rho is C-infinity at t = T.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import jets

# exp(-745) underflows to 0.0: beyond this mu(t) the envelope equals rhoT to double precision.
_MU_UNDERFLOW = 745.0


@dataclass(frozen=True)
class PerformanceFunction:
    """rho(t) of eq. 16 with rho(0) = rho0 > rhoT = rho(T) > 0 and predefined time T > 0."""

    rho0: float
    rhoT: float
    T: float

    def __post_init__(self) -> None:
        for name in ("rho0", "rhoT", "T"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0.0:
                raise ValueError(f"parameter {name} must be a finite number > 0, got {value!r}")
        if self.rho0 <= self.rhoT:
            raise ValueError(f"parameter rho0 must exceed rhoT, got rho0={self.rho0!r}, "
                             f"rhoT={self.rhoT!r}")

    def jet(self, t: float, degree: int) -> jets.Jet:
        """Normalised Taylor coefficients [rho, rho', rho''/2!, ...] of rho at time t, up to
        the given ``degree``."""
        if t >= self.T or t < 0.0:
            # t < 0: the envelope is only defined from the start of the run; hold rho0.
            value = self.rhoT if t >= self.T else self.rho0
            return jets.const(value, degree)
        mu0, out = smooth_jet(self.rho0, self.rhoT, self.T, t, degree)
        if mu0 > _MU_UNDERFLOW:
            return jets.const(self.rhoT, degree)
        return out

    def derivatives(self, t: float, order: int) -> list[float]:
        """[rho(t), rho'(t), ..., rho^(order)(t)] (eq. 17)."""
        return jets.to_derivatives(self.jet(t, order))

    def __call__(self, t: float) -> float:
        return self.jet(t, 0)[0]


def smooth_jet(rho0: float, rhoT: float, T: float, t: float, degree: int):
    """(mu(t), the jet of rho of degree ``degree`` at t) for 0 <= t < T by eqs. 16-17 (module
    docstring; rho0, rhoT, T as in :class:`PerformanceFunction`), whatever mu(t): :meth:`PerformanceFunction.jet` uses rhoT instead beyond mu = 745, where exp(-mu)
    underflows.  Pure arithmetic (traced into the native controller's C: :mod:`gptc.ccode`)."""
    tau = T - t
    mu0 = T * t / tau
    minus_mu = [-mu0] + [-T * T / tau ** (k + 1) for k in range(1, degree + 1)]
    out = jets.scale(jets.exp(minus_mu), rho0 - rhoT)
    out[0] += rhoT
    return mu0, out


class EnvelopeViolation(ArithmeticError):
    """The tracking error reached the envelope: |Delta1| >= rho, where tan in eq. 19 is singular."""


def check_envelope(delta1: float, rho: float) -> None:
    """Raise EnvelopeViolation when |Delta1| >= rho (the tan of eq. 19 is singular there);
    delta1: Delta1 = x1 - x1d; rho: the envelope's value."""
    if not abs(delta1) < rho:
        raise EnvelopeViolation(f"tracking error |Delta1| = {abs(delta1):.6g} reached the "
                                f"envelope rho = {rho:.6g}")


def tan_transform_jet(delta1: jets.Jet, rho: jets.Jet) -> tuple[jets.Jet, jets.Jet]:
    """e1 = tan(pi Delta1 / (2 rho)) (eq. 19) on jets, with sec^2 of the same angle; delta1
    and rho: the jets of Delta1 = x1 - x1d and of the envelope.

    Returns (e1, s) where s = sec^2(pi Delta1 / (2 rho)) = 1 + e1^2, the factor of k1 and k2 in
    eq. 21.  Defined for |Delta1| < rho (e1 -> +-infinity at the envelope, Remark 4): callers
    check with :func:`check_envelope` first.  Pure arithmetic (it also runs on symbols).
    """
    return jets.tan_sec2(jets.scale(jets.div(delta1, rho), math.pi / 2.0))


def tan_transform(delta1: float, rho: float) -> float:
    """e1 = tan(pi Delta1 / (2 rho)) (eq. 19), defined for |Delta1| < rho; delta1: Delta1 =
    x1 - x1d."""
    check_envelope(delta1, rho)
    return tan_transform_jet([delta1], [rho])[0][0]
