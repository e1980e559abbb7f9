"""The sampling criteria of the guarantee report (derived here, not in the paper).

The guarantee of Theorem 2 is a continuous-time one.  The blocks run it as a sampled-data loop: the
control computed from the sample x(t_k) is held over [t_k, t_k + h] while the chain of n
integrators integrates it (zero-order hold).  A continuous closed loop survives that when every
closed-loop rate |s| it reaches stays small against 1/h.  The bound used here:

**Sampling bound c_n.**  Hold the input of the chain x^(n) = u over each step and feed back the
sampled state with the continuous design that puts every closed-loop pole at -w (the n-fold pole,
the worst case of a given modulus for a chain: no pole is faster than w).  The ZOH
discretisation of the chain is exact (A_d = sum h^k A^k / k!, B_d = [h^n/n!, ..., h]); the
sampled loop A_d - B_d K is stable if and only if h w < c_n, with

    c_1 = 2,  c_2 = 1,  c_3 = 0.675,  c_4 = 0.511,  c_5 = 0.412  (:func:`zoh_chain_limit`)

(c_1 = 2 is the forward-Euler limit of e' = -w e; c_2 = 1 follows from Jury's test on the 2x2 loop;
the others are computed).  Above c_n the sampled loop cannot follow the continuous one near that
operating point: it rings (a limit cycle where the law's slope, not its average, sets the
amplitude) or, next to the envelope, jumps across the barrier the continuous loop never reaches.

**The fastest rates the law reaches.**  Linearising the error system of eqs. 20-34 (e1' =
u_pt(e1) + k1 e2, e2' = u_pt(e2) - k1 e1 + e3, ..., e_n' = u_pt(e_n) - e_(n-1) + d - d_hat) gives
a matrix with the law's slopes -u_pt'(e_i) on the diagonal and the skew couplings +-k1 (the cross
terms that cancel in eq. 35) off it, so its poles have modulus about max(u_pt'(e_i), k1):

- near zero, the regularised law's steepest slope (:func:`law_slope_at_zero`), a + b eps^(-alpha)
  (d/de sig_eps(e)^(1-alpha) = eps^(-alpha) at e = 0; unbounded for eps = 0): a design value,
  reached as the errors converge, whatever the run did before;
- near the envelope, the gain of the tan transform (eq. 21) k1 = pi sec^2(pi Delta1 / (2 rho)) /
  (2 rho) at the run's samples (:func:`transform_gain`): it grows without bound as |Delta1| -> rho.

The criterion for a controller channel of order n is h w < c_n for both rates.  Measured on
Sec. 4.1 (a) (a = 2.76, b eps^(-alpha) = 299 1/s, c_3 = 0.675): h = 1 ms (h w = 0.30) and 2 ms
(0.60) keep the residual after T at 7e-11 / 2e-10; h = 5 ms (1.51) leaves 4.4e-6 and a chattering
u; h = 10 ms (3.0) leaves 2.2e-4.  A kick of x1 to 0.9 rhoT after T puts h k1 at 0.64 at once and
above c_3 within a few steps: the error then reaches the envelope; a kick to 0.5 rhoT gives
h k1 = 0.03 and reconverges.

**The observer** (eq. 12 in forward Euler, n = 1): its e_tilde recursion is stable where
h |u_pt1'(e)| < c_1 = 2 on the range it crosses, h (a1 + c1 (1 + alpha1) |e_tilde(0)|^alpha1) < 2
(:func:`observer_slope`); near zero the unregularised sig^(1-alpha1) term ends it in a 2-cycle of
amplitude (h b1 / (2 - h a1))^(1/alpha1) (:func:`observer_floor`; Table 1: 7.6e-12 at h = 1 ms,
1.1e-6 at 10 ms): the observer's sampling-limited error, which must lie below the tolerance.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from gptc.laws import PTLaw


def _zoh_chain(n: int, h: float):
    """Exact zero-order-hold discretisation (A_d, B_d) of the chain x^(n) = u with step h."""
    ad = np.zeros((n, n))
    for i in range(n):
        for j in range(i, n):
            ad[i, j] = h ** (j - i) / math.factorial(j - i)
    bd = np.array([h ** (n - i) / math.factorial(n - i) for i in range(n)])
    return ad, bd


def sampled_spectral_radius(n: int, hw: float) -> float:
    """Spectral radius of the ZOH-sampled chain of order n under the state feedback that puts
    the n continuous closed-loop poles at -w, as a function of h w (w = 1, h = hw).

    Parameters: n, chain order >= 1; hw, step times pole modulus (> 0)."""
    if not (isinstance(n, int) and n >= 1):
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    if not hw > 0.0:
        raise ValueError(f"hw must be > 0, got {hw!r}")
    # u = -sum_i K_i x_i with s^n + K_n s^(n-1) + ... + K_1 = (s + 1)^n
    k = np.array([math.comb(n, i) for i in range(n, 0, -1)], dtype=float)
    ad, bd = _zoh_chain(n, hw)
    return float(max(abs(np.linalg.eigvals(ad - np.outer(bd, k)))))


@functools.lru_cache(maxsize=None)
def zoh_chain_limit(n: int) -> float:
    """c_n: the largest h w for which the ZOH-sampled chain of order n with every closed-loop
    pole at -w is stable (bisection on :func:`sampled_spectral_radius` to 1e-10).

    Parameters: n, chain order >= 1."""
    lo, hi = 1e-6, 4.0
    if sampled_spectral_radius(n, hi) < 1.0:  # pragma: no cover - not for n >= 1
        raise ValueError(f"no sampling limit below h w = {hi} for n = {n}")
    while hi - lo > 1e-10:
        mid = 0.5 * (lo + hi)
        if sampled_spectral_radius(n, mid) < 1.0:
            lo = mid
        else:
            hi = mid
    return lo


def law_slope(law: PTLaw, e: float) -> float:
    """|d u_pt / de| at e, from the law's own jet (gptc.laws: the regularised law when eps > 0).
    math.inf where the law has no derivative (e = 0 with eps = 0).

    Parameters: law, the u_pt of the channel; e, the error."""
    try:
        return abs(law.jet([float(e), 1.0])[1])
    except ZeroDivisionError:
        return math.inf


def law_slope_at_zero(law: PTLaw) -> float:
    """The steepest slope of the regularised law, at e = 0: a + b eps^(-alpha) (inf if eps = 0).

    Parameters: law, the u_pt of the channel."""
    return law_slope(law, 0.0)


def transform_gain(delta1, rho):
    """k1 = pi sec^2(pi Delta1 / (2 rho)) / (2 rho), the gain of the tan transform (eq. 21), for
    arrays (or scalars) of Delta1 and rho (chain units; |Delta1| < rho).

    Parameters: delta1, tracking error Delta1; rho, envelope at the same samples."""
    delta1, rho = np.asarray(delta1, dtype=float), np.asarray(rho, dtype=float)
    return math.pi / (2.0 * rho * np.cos(math.pi * delta1 / (2.0 * rho)) ** 2)


def observer_slope(law: PTLaw, e_tilde0: float) -> float:
    """The observer law's largest slope on the range it crosses, leaving out the singular
    sig^(1-alpha1) term near zero (see :func:`observer_floor`): a1 + c1 (1 + alpha1) |e0|^alpha1.

    Parameters: law, u_pt1 (N = 1, eps = 0); e_tilde0, the initial observer error."""
    return law.a + law.c * (1.0 + law.alpha) * abs(e_tilde0) ** law.alpha


def observer_floor(law: PTLaw, h: float) -> float:
    """Amplitude of the 2-cycle e -> -e that forward Euler of e' = u_pt1(e) ends in near zero,
    2 e = h (a1 e + b1 e^(1-alpha1)) (the c1 term is negligible there):
    e = (h b1 / (2 - h a1))^(1/alpha1): the observer's sampling-limited error e_tilde (inf when
    h a1 >= 2: no 2-cycle, the recursion diverges).

    Parameters: law, u_pt1; h, the communication step (s)."""
    if h * law.a >= 2.0:
        return math.inf
    return (h * law.b / (2.0 - h * law.a)) ** (1.0 / law.alpha)
