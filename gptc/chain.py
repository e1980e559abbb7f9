"""The integrator-chain plant of Sec. 4.1:  x1' = x2, ..., x_(n-1)' = x_n,  x_n' = b u + d(t).

Optionally an unmatched disturbance d_u(t) enters one upper equation, x_i' = x_(i+1) + d_u(t)
(1 <= i < n) (beyond the paper, with the state jumps of :mod:`gptc.events`: they test the
"global" claim of Remarks 5-6 with perturbations the observer cannot cancel).

The input u is held constant over a communication step (zero-order hold) and the state is
advanced with classical fixed-step RK4 using ``substeps`` sub-steps; d(t) is evaluated at the
RK4 stage times.  For a chain with u held and d polynomial of degree <= 0 RK4 is exact; for
d = sin t the local error is O((h/substeps)^5).
"""

from __future__ import annotations

import math
from typing import List, Sequence

from .disturbance import Disturbance

#: the most RK4 sub-steps per communication step a plant takes (the plants refuse more: a step
#: would take long enough to look like a hang to its host)
SUBSTEPS_MAX = 10000


def check_substeps(substeps: object) -> int:
    """``substeps`` as given, or ValueError naming the parameter (an integer in
    1..SUBSTEPS_MAX)."""
    if isinstance(substeps, bool) or not (isinstance(substeps, int)
                                          and 1 <= substeps <= SUBSTEPS_MAX):
        raise ValueError(f"parameter substeps must be an integer in 1..{SUBSTEPS_MAX}, got "
                         f"{substeps!r}")
    return substeps


class ChainPlant:
    """State and RK4 stepping of the order-n chain.

    n: the order; b: the input gain; x0: the initial state (x1, ..., xn); disturbance: d(t), the
    matched disturbance; substeps: RK4 sub-steps per communication step; unmatched_eq: the
    equation i (1 <= i < n) the unmatched disturbance enters, 0 for none; unmatched: d_u(t)."""

    def __init__(self, n: int, b: float, x0: Sequence[float], disturbance: Disturbance,
                 substeps: int = 10, unmatched_eq: int = 0,
                 unmatched: Disturbance = Disturbance()):
        if not (isinstance(n, int) and n >= 1):
            raise ValueError(f"parameter n (chain order) must be an integer >= 1, got {n!r}")
        if not (isinstance(b, (int, float)) and math.isfinite(b) and b != 0.0):
            raise ValueError(f"parameter b must be a finite non-zero number, got {b!r}")
        check_substeps(substeps)
        if len(x0) != n:
            raise ValueError(f"need {n} initial states, got {len(x0)}")
        for i, v in enumerate(x0, start=1):
            if not math.isfinite(v):
                raise ValueError(f"parameter x{i}_0 must be finite, got {v!r}")
        if not (isinstance(unmatched_eq, int) and 0 <= unmatched_eq < n):
            raise ValueError(f"parameter du_eq must be 0 (off) or an equation 1..{n - 1}, "
                             f"got {unmatched_eq!r}")
        self.n, self.b, self.substeps, self.d = n, float(b), substeps, disturbance
        self.unmatched_eq, self.du = unmatched_eq, unmatched
        self.x: List[float] = [float(v) for v in x0]

    def _f(self, t: float, x: Sequence[float], bu: float) -> List[float]:
        dx = list(x[1:]) + [bu + self.d(t)]
        if self.unmatched_eq:
            dx[self.unmatched_eq - 1] += self.du(t)
        return dx

    def step(self, t: float, h: float, u: float) -> List[float]:
        """Advance the state from t to t + h with u held; returns the new state."""
        bu = self.b * u
        dt = h / self.substeps
        x = self.x
        for k in range(self.substeps):
            tk = t + k * dt
            k1 = self._f(tk, x, bu)
            k2 = self._f(tk + dt / 2, [xi + dt / 2 * ki for xi, ki in zip(x, k1)], bu)
            k3 = self._f(tk + dt / 2, [xi + dt / 2 * ki for xi, ki in zip(x, k2)], bu)
            k4 = self._f(tk + dt, [xi + dt * ki for xi, ki in zip(x, k3)], bu)
            x = [xi + dt / 6 * (a + 2 * b2 + 2 * c + d)
                 for xi, a, b2, c, d in zip(x, k1, k2, k3, k4)]
        self.x = x
        return x
