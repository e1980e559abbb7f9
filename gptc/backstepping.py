"""The global predefined-time backstepping controller of Sec. 3.3 (eqs. 20-35), any chain order.

Chain:  x1' = x2, ..., x_(n-1)' = x_n,  x_n' = F1 + u1 + d.   Errors (eq. 20):

    Delta1 = x1 - x1d,   e1 = tan(pi Delta1 / (2 rho))                               (18-19)
    k1 = pi sec^2(.) / (2 rho),  k2 = pi Delta1 rho' sec^2(.) / (2 rho^2),   e1' = k1 (x2 - x1d') - k2   (21)
    x2d = (u_pt(e1) + k2) / k1 + x1d'                                                (22)
    x3d = u_pt(e2) - k1 e1 + d/dt x2d,                e_i = x_i - x_id               (26)
    x_(i+1)d = u_pt(e_i) - e_(i-1) + d/dt x_id,       3 <= i <= n-1                  (31)
    u1 = u_pt(e_n) - e_(n-1) - F1 - d_hat + d/dt x_nd   (cross term k1 e1 when n = 2)   (34)
    n = 1:  u1 = (u_pt(e1) + k2) / k1 + x1d' - F1 - d_hat

d/dt x_id is the total derivative along the chain (eqs. 23, 27-30, 32-33: partials with respect to
x_j, x1d^(j), rho^(j) times x_(j+1), x1d^(j+1), rho^(j+1)).  It is computed exactly by evaluating the
laws on jets (:mod:`gptc.jets`): x1 carries the jet (x1, x2, ..., x_n), the reference
(x1d, ..., x1d^(n)) and the envelope (rho, ..., rho^(n)); x_id is then a jet of degree n - i + 1
whose first coefficient is d/dt x_id.  Nothing is re-derived at run time, and the cost grows
polynomially with n (a symbolic expansion of the laws grows ~5x per order).  For speed, the same
jet arithmetic traced once on symbols is compiled into straight-line code
(:mod:`gptc.backstepping_codegen`, at build time, n <= 5); the jet path remains the reference.

With V_n = sum e_i^2 / 2 the design gives V_n' = sum e_i u_pt(e_i) (eq. 35) when d_hat = d, and
the Lemma 1 bound (eqs. 36-38): every e_i, hence Delta1, reaches 0 before T.  u_pt uses N = n and
the regularisation eps of :mod:`gptc.laws`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Sequence

from . import jets
from .laws import PTLaw
from .performance import PerformanceFunction, check_envelope, tan_transform_jet


@dataclass(frozen=True)
class ControlResult:
    """u1 of eq. 34 and the intermediate quantities (all at the current time)."""

    u: float             # u1 (eq. 34)
    delta1: float        # x1 - x1d
    rho: float           # envelope rho(t)
    errors: List[float]  # e1 (transformed, eq. 19), e2, ..., en (eq. 20)
    virtual: List[float]  # x2d, ..., xnd


class GPTController:
    """Global predefined-time controller for a chain of order n >= 1 (Sec. 3.3)."""

    def __init__(self, n: int, law: PTLaw, envelope: PerformanceFunction):
        """``law`` is u_pt (a :class:`PTLaw` with N = n); any object with ``__call__`` and
        ``jet`` works (the FAPTC baseline passes :class:`gptc.laws.LinearLaw`).  ``envelope``:
        the performance function rho(t) of eqs. 16-17."""
        if not (isinstance(n, int) and n >= 1):
            raise ValueError(f"parameter n (chain order) must be an integer >= 1, got {n!r}")
        if isinstance(law, PTLaw) and law.N != n:
            raise ValueError(f"the law must sum N = n = {n} errors (eq. 36), got N = {law.N}")
        self.n = n
        self.law = law
        self.envelope = envelope
        self._compiled = None
        if isinstance(law, PTLaw):  # straight-line code generated from control_jets, if built
            from .backstepping_codegen import compiled

            self._compiled = compiled(n)

    def control(self, t: float, x: Sequence[float], ref: Sequence[float], F: float = 0.0,
                d_hat: float = 0.0) -> ControlResult:
        """u1 at time t from the chain states x = (x1..xn), the reference derivatives
        ref = (x1d, x1d', ..., x1d^(n)), the known dynamics F = F1 and the estimate d_hat."""
        n = self.n
        if len(x) != n or len(ref) != n + 1:
            raise ValueError(f"need {n} states and {n + 1} reference derivatives, "
                             f"got {len(x)} and {len(ref)}")
        rho = self.envelope.jet(t, n)                   # degree n
        check_envelope(x[0] - ref[0], rho[0])
        if self._compiled is not None:
            law = self.law
            u, errors, virtual = self._compiled(x, ref, rho, F, d_hat, law.a, law.b, law.c,
                                                law.alpha, law.eps)
        else:
            u, errors, virtual = control_jets(n, x, ref, rho, F, d_hat, self.law.jet)
        return ControlResult(u=u, delta1=x[0] - ref[0], rho=rho[0], errors=errors,
                             virtual=virtual)


def control_jets(n: int, x: Sequence, ref: Sequence, rho: Sequence, F, d_hat, U):
    """Eqs. 18-34 on jets: (u1, [e1..en], [x2d..xnd]) from the states, the reference
    derivatives, the envelope's jet rho (degree n) and the law's jet function U.  Pure
    arithmetic (it also runs on sympy symbols: :mod:`gptc.backstepping_codegen` traces it).

    n: the chain order; x: the states (x1..xn); ref: the reference derivatives
    (x1d, ..., x1d^(n)); F: the known dynamics F1; d_hat: the disturbance estimate."""
    x1 = jets.from_derivatives(x)                   # degree n-1
    r = jets.from_derivatives(ref)                  # degree n
    rho_n, rho_dot = list(rho[:n]), jets.deriv(rho)  # degree n-1
    delta1 = jets.sub(x1, r[:n])
    e1, sec2 = tan_transform_jet(delta1, rho_n)     # eq. 19
    k1 = jets.scale(jets.div(sec2, rho_n), math.pi / 2.0)
    k2 = jets.scale(jets.div(jets.mul(jets.mul(delta1, rho_dot), sec2),
                             jets.mul(rho_n, rho_n)), math.pi / 2.0)
    xd = jets.add(jets.div(jets.add(U(e1), k2), k1), jets.deriv(r))  # x2d, degree n-1
    errors, virtual = [e1[0]], []
    cross = jets.mul(k1, e1)
    for i in range(2, n + 1):                     # e_i has degree n - i
        m = n - i + 1
        e_i = jets.sub(jets.from_derivatives(x[i - 1:]), xd[:m])
        virtual.append(xd[0])
        errors.append(e_i[0])
        xd = jets.add(jets.sub(U(e_i), cross[:m]), jets.deriv(xd))  # x_(i+1)d; at i = n: u1 + F + d_hat
        cross = e_i
    return xd[0] - F - d_hat, errors, virtual
