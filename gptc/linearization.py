"""Feedback linearisation of the aircraft (eqs. 7-8): per channel sigma_i''' = F_i + u_i + d_i with
u = B delta_c, from the nominal model.

F and B are the symbolic derivation of :mod:`gptc.aircraft_symbolic` (generated code).  The
controllers demand w_i = F_i + u_i, i.e. the value of sigma_i''' they want (eq. 34 with F moved
here: run them with their F input at 0); the linearisation applies

    delta_c = B(sigma)^-1 (w - F(sigma, omega, delta))

which is eq. 34 followed by u = B delta_c, with F and B evaluated at the same sample.  B(sigma) =
G(sigma) J^-1 Q diag(C_delta) / tau, and G has tan(beta) and 1/cos(beta) entries: the kinematics
are singular at |beta| = 90 deg, where this raises :class:`SingularLinearization` (limit
``max_abs_beta``, 85 deg by default) instead of returning huge deflections.
"""

from __future__ import annotations

import math
from typing import List, Sequence, Tuple

from .aircraft import AircraftParameters
from .aircraft_symbolic import load


class SingularLinearization(ArithmeticError):
    """B(sigma) is (nearly) singular: the attitude is too close to |beta| = 90 deg."""


class FeedbackLinearization:
    """The linearisation of the module docstring (eqs. 7-8) for the ``nominal`` vehicle;
    ``max_abs_beta``: the |beta| (rad) at which it raises :class:`SingularLinearization`."""

    def __init__(self, nominal: AircraftParameters, max_abs_beta: float = math.radians(85.0)):
        if not 0.0 < max_abs_beta < math.pi / 2:
            raise ValueError(f"parameter max_abs_beta must lie in (0, pi/2), got {max_abs_beta!r}")
        self.p = nominal
        self.max_abs_beta = max_abs_beta
        self._fb = load().f_and_b

    def f_and_b(self, x: Sequence[float]) -> Tuple[List[float], List[List[float]]]:
        """F (3) and B (3x3) at the state x = (sigma, omega, delta)."""
        if not abs(x[1]) < self.max_abs_beta:
            raise SingularLinearization(
                f"|beta| = {math.degrees(abs(x[1])):.3f} deg reached the limit "
                f"{math.degrees(self.max_abs_beta):.3f} deg: G(sigma) and B are singular at 90 deg")
        return self._fb(x, self.p)

    def delta_c(self, x: Sequence[float], w: Sequence[float]) -> Tuple[List[float], List[float]]:
        """(delta_c, F): the servo command that makes sigma''' = w (nominal, Md = 0).

        x: the state (alpha, beta, bank, wx, wy, wz, dx, dy, dz), rad and rad/s; w: the
        sigma''' each channel demands, rad/s^3."""
        F, B = self.f_and_b(x)
        return solve3(B, [wi - fi for wi, fi in zip(w, F)]), F


def solve3(A: Sequence[Sequence[float]], b: Sequence[float]) -> List[float]:
    """x with A x = b for a 3x3 A (Cramer's rule); SingularLinearization if A is singular to
    working precision (|det A| <= 1e-12 times the product of its row norms)."""
    det, bound = determinant3(A)
    if not abs(det) > bound:
        raise SingularLinearization(f"B is singular: det B = {det!r}")
    return cramer3(A, b, det)


def _cofactors(A: Sequence[Sequence[float]]) -> Tuple[float, float, float]:
    """The cofactors of A's first row."""
    (a, b_, c), (d, e, f), (g, h, i) = A
    return e * i - f * h, f * g - d * i, d * h - e * g


def determinant3(A: Sequence[Sequence[float]]) -> Tuple[float, float]:
    """(det A, 1e-12 times the product of A's row norms) of a 3x3 A: :func:`solve3` refuses A
    unless |det A| exceeds the second.  Pure arithmetic (traced into the native
    linearisation's C: :mod:`gptc.ccode`)."""
    (a, b_, c), _, _ = A
    co = _cofactors(A)
    det = a * co[0] + b_ * co[1] + c * co[2]
    scale = math.prod(math.sqrt(sum(v * v for v in row)) for row in A)
    return det, 1e-12 * scale


def cramer3(A: Sequence[Sequence[float]], b: Sequence[float], det: float) -> List[float]:
    """x with A x = b by Cramer's rule, det = det A (:func:`determinant3`): the adjugate of A
    times b, over det.  Pure arithmetic (traced into the native linearisation's C:
    :mod:`gptc.ccode`)."""
    (a, b_, c), (d, e, f), (g, h, i) = A
    co = _cofactors(A)
    inv = ((co[0], c * h - b_ * i, b_ * f - c * e),
           (co[1], a * i - c * g, c * d - a * f),
           (co[2], b_ * g - a * h, a * e - b_ * d))
    return [sum(inv[r][k] * b[k] for k in range(3)) / det for r in range(3)]
