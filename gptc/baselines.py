"""The two controllers the paper compares against, reconstructed (their published laws are not
available here; every choice is stated).  Both have the interface of
:class:`gptc.backstepping.GPTController`: ``control(t, x, ref, F, d_hat) -> ControlResult``.

FAPTC (ref. [28], Li & Du 2024): prescribed-performance backstepping with the same C-infinity
performance function rho(t) (eq. 16) and the same tan error transform (eq. 19), whose guarantee is
that the error is INSIDE the envelope by T, not that it reaches zero.  Reconstruction: the
backstepping of eqs. 20-34 with every u_pt replaced by the linear law -k e_i
(:class:`gptc.laws.LinearLaw`); by default k = pi / (alpha T), the linear term of u_pt, so the
comparison isolates the predefined-time (fractional-power) terms.  The transformed errors then
decay exponentially: inside rho(t) by construction, small but non-zero after T.

NATCC (ref. [35], Pal, Kamal, Nagar, Bandyopadhyay & Fridman, Automatica 2020): arbitrary-time
convergence by a time-varying gain that grows without bound as t -> T, with a switch to another
law after T; no envelope.  Reconstruction, for z_i = x_i - x1d^(i-1):

    u1 = x1d^(n) - F1 - d_hat - sum_(i=1..n) C(n, i-1) (lam g(t))^(n-i+1) z_i
    g(t) = min(T / (T - t), g_max) for t < T,   g(t) = g_max for t >= T (the switch)

i.e. all closed-loop poles at -lam g(t): slow at first (g = 1), accelerating as 1/(T - t) towards T
(capped at g_max, since a sampled loop cannot follow an unbounded gain), then a fixed-gain law.
(Switching back to g = 1 after T was tried and rejected: the fast states left at T then make x1
overshoot by up to 9 with lam = 1.)
"""

from __future__ import annotations

import math
from typing import Sequence

from .backstepping import ControlResult, GPTController
from .laws import LinearLaw
from .performance import PerformanceFunction


def faptc(n: int, k: float, envelope: PerformanceFunction) -> GPTController:
    """FAPTC: the backstepping of Sec. 3.3 with the linear law -k e in place of u_pt.

    n: the chain order; k: the gain, 1/s; envelope: the performance function rho(t) (eq. 16)."""
    return GPTController(n, LinearLaw(k), envelope)


class NATCCController:
    """NATCC reconstruction (see the module docstring).

    n: the chain order; lam: the pole scale, 1/s; T: the time the gain's growth aims at, s;
    g_max: the cap of g(t), >= 1; envelope: rho(t), only reported (NATCC does not use it)."""

    def __init__(self, n: int, lam: float, T: float, g_max: float,
                 envelope: PerformanceFunction):
        if not (isinstance(n, int) and n >= 1):
            raise ValueError(f"parameter n (chain order) must be an integer >= 1, got {n!r}")
        for name, value in (("lam", lam), ("T", T), ("g_max", g_max)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise ValueError(f"parameter {name} must be a finite number > 0, got {value!r}")
        if g_max < 1.0:
            raise ValueError(f"parameter g_max must be >= 1, got {g_max!r}")
        self.n, self.lam, self.T, self.g_max = n, float(lam), float(T), float(g_max)
        self.envelope = envelope  # reported only: NATCC does not use it
        self.coeffs = [math.comb(n, i) for i in range(n)]  # C(n, i-1), i = 1..n

    def gain(self, t: float) -> float:
        """g(t) at the time t (s): min(T / (T - t), g_max) before T, g_max from T on."""
        if t >= self.T:
            return self.g_max
        return min(self.T / (self.T - t), self.g_max)

    def control(self, t: float, x: Sequence[float], ref: Sequence[float], F: float = 0.0,
                d_hat: float = 0.0) -> ControlResult:
        """u1 of the module docstring's law at time t from the chain states x = (x1..xn), the
        reference derivatives ref = (x1d, ..., x1d^(n)), the known dynamics F = F1 and the
        estimate d_hat (the interface of GPTController.control); errors are z1 / rho, z2..zn,
        no virtual laws."""
        n = self.n
        if len(x) != n or len(ref) != n + 1:
            raise ValueError(f"need {n} states and {n + 1} reference derivatives, "
                             f"got {len(x)} and {len(ref)}")
        lg = self.lam * self.gain(t)
        z = [xi - ri for xi, ri in zip(x, ref)]
        u = ref[n] - F - d_hat - sum(c * lg ** (n - i) * zi
                                     for i, (c, zi) in enumerate(zip(self.coeffs, z)))
        rho = self.envelope(t)
        # NATCC has no error transform: report Delta1 / rho (finite outside the envelope too)
        return ControlResult(u=u, delta1=z[0], rho=rho, errors=[z[0] / rho] + z[1:], virtual=[])
