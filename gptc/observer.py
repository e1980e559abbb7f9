"""The predefined-time nonsingular sliding-mode disturbance observer of Sec. 3.1 (eqs. 9-15),
in sampled-data form.

Continuous time, for x_n' = F1 + u1 + d:

    xhat_n' = F1 + u1 + beta e,          e = x_n - xhat_n                          (9)
    d_hat   = e' + beta e_hat                                                      (10)
    e_hat'  = e' - u_pt1(e_tilde),       e_tilde = e - e_hat                       (11)
    =>  e_tilde' = u_pt1(e_tilde)  (12),   d - d_hat = beta e_tilde  (15)

Sampled at t_k = t_(k-1) + h with F1 + u1 held over [t_(k-1), t_k] (the values the block reads
at its step are the ones that were applied over the elapsed interval):

    xhat_k = xhat_(k-1) + h (F1 + u1 + beta e_k)     (backward Euler: solved for e_k below)
    e_k = (x_n,k - xhat_(k-1) - h (F1 + u1)) / (1 + h beta)
    e_tilde_k = e_tilde_(k-1) + h u_pt1(e_tilde_(k-1))   (eq. 12, forward Euler, whatever d is)
    e_hat_k = e_k - e_tilde_k                          (the e' term of eq. 11 integrated exactly)
    d_hat_k = (e_k - e_(k-1)) / h + beta e_hat_k       (eq. 10, e' by backward difference)

Substituting, d_hat_k = dbar_k - beta e_tilde_k, where dbar_k is the average of d over
[t_(k-1), t_k]: the discrete estimation error obeys eq. 15 exactly for the step-averaged
disturbance.  Against the instantaneous d(t_k) an O(h) lag remains (about h |d'| / 2).  The first
sample only initialises the memory (d_hat_0 = 0: no difference quotient yet).  u_pt1 uses N = 1
and no regularisation (it is never differentiated).

The sample intervals h may differ from step to step (a host's variable steps, a last step that
lands on the stop time): each update uses the length of the interval it closes, and h (F1 + u1)
generalises to the integral of F1 + u1 over it.  An interval shorter than
``MIN_INTERVAL * T1`` (a step of a few ulp) carries no information above rounding for the
difference quotient: it is not processed on its own but joins the next one (d_hat is held, the
integral of F1 + u1 accumulates).  For intervals of any length above that, the arithmetic is the
formula above, bit for bit.
"""

from __future__ import annotations

import math
from typing import Optional, Tuple

from .laws import PTLaw


#: the shortest sample interval processed on its own, as a fraction of T1 (module docstring)
MIN_INTERVAL = 1e-9

#: the observer's names of u_pt1's parameters (alpha1, T1, p1, q1, mu1), for messages
OBSERVER_LAW_NAMES = ("alpha1", "T1", "p1", "q1", "mu1")


def observer_law(alpha1: float, T1: float, p1: float, q1: float, mu1: float) -> PTLaw:
    """u_pt1 of eq. 11 (one error, N = 1) for the observer's parameters alpha1, T1, p1, q1,
    mu1, its errors naming them so."""
    return PTLaw(alpha1, T1, p1, q1, mu1, N=1, names=OBSERVER_LAW_NAMES)


class PTObserver:
    """Sampled-data observer state; call :meth:`update` once per sample.

    law: u_pt1 (N = 1, used without regularisation); beta: the gain of eq. 9, 1/s; e_hat0:
    e_hat at the first sample; xhat0: xhat_n at the first sample (None: the sample itself)."""

    def __init__(self, law: PTLaw, beta: float, e_hat0: float = 0.0,
                 xhat0: Optional[float] = None):
        if not (isinstance(beta, (int, float)) and math.isfinite(beta) and beta > 0.0):
            raise ValueError(f"parameter beta must be a finite number > 0, got {beta!r}")
        if not math.isfinite(e_hat0):
            raise ValueError(f"parameter e_hat0 must be finite, got {e_hat0!r}")
        if law.N != 1:
            raise ValueError("the observer law sums one error: N must be 1")
        self.law, self.beta, self.e_hat0, self.xhat0 = law, float(beta), float(e_hat0), xhat0
        self.min_interval = MIN_INTERVAL * law.T
        self.started = False
        self.xhat = self.e = self.e_tilde = self.d_hat = 0.0
        self.pending_h = self.pending_drive = 0.0  # a too short interval, not processed yet

    #: what :meth:`state` saves
    STATE = ("started", "xhat", "e", "e_tilde", "d_hat", "pending_h", "pending_drive")

    def update(self, x_n: float, F: float, u: float, h: float) -> float:
        """Process the sample x_n(t_k); F and u are the values held over the elapsed interval
        [t_(k-1), t_k] of length h (ignored at the first sample).  Returns d_hat_k."""
        if not self.started:
            self.started = True
            self.xhat, self.e, self.d_hat, self.e_tilde = start(x_n, self.xhat0, self.e_hat0)
            return self.d_hat
        self.pending_h, self.pending_drive = accumulate(self.pending_h, self.pending_drive,
                                                        h, F, u)
        if self.pending_h < self.min_interval:
            return self.d_hat  # joins the next interval (module docstring)
        h, drive = self.pending_h, self.pending_drive
        self.pending_h = self.pending_drive = 0.0
        self.e, self.xhat, self.e_tilde, self.d_hat = close_interval(
            self.law, self.beta, x_n, self.xhat, self.e, self.e_tilde, h, drive)
        return self.d_hat

    def first_sample(self, x_n: float) -> Tuple[float, float]:
        """(d_hat, e_tilde) at the first sample x_n (what :meth:`update` sets there), without
        updating: e = x_n - xhat_n(t0) (0 when xhat0 is None), e_tilde = e - e_hat0, d_hat = 0
        (no increment seen yet)."""
        return start(x_n, self.xhat0, self.e_hat0)[2:]

    def state(self) -> dict:
        """The observer's memory (for the FMU state)."""
        return {k: getattr(self, k) for k in self.STATE}

    def restore(self, state: dict) -> None:
        """Set the memory to ``state`` (what :meth:`state` returned)."""
        if set(state) != set(self.STATE):
            raise ValueError(f"observer state: entries {sorted(state)}, expected "
                             f"{sorted(self.STATE)}")
        for k in self.STATE:
            setattr(self, k, state[k])

    @property
    def e_hat(self) -> float:
        return self.e - self.e_tilde


def start(x_n: float, xhat0: Optional[float], e_hat0: float) \
        -> Tuple[float, float, float, float]:
    """The memory at the first sample x_n: (xhat, e, d_hat, e_tilde) with xhat = xhat0 (None:
    x_n), e = x_n - xhat, d_hat = 0 (no increment seen yet), e_tilde = e - e_hat0.  Pure
    arithmetic (traced into the native observer's C: :mod:`gptc.ccode`)."""
    xhat = x_n if xhat0 is None else float(xhat0)
    return xhat, x_n - xhat, 0.0, (x_n - xhat) - e_hat0


def accumulate(pending_h: float, pending_drive: float, h: float, F: float, u: float) \
        -> Tuple[float, float]:
    """The interval not processed yet (length ``pending_h``, integral of F1 + u1 over it
    ``pending_drive``) grown by a sample interval of length h with F + u held: (its length, its
    integral).  Pure arithmetic (the native observer's C is
    traced from it: :mod:`gptc.ccode`)."""
    return pending_h + h, pending_drive + h * (F + u)


def close_interval(law, beta: float, x_n: float, xhat: float, e: float, e_tilde: float,
                   h: float, drive: float) -> Tuple[float, float, float, float]:
    """The update of the module docstring for the interval of length h, drive the integral of
    F1 + u1 over it: (e_k, xhat_k, e_tilde_k, d_hat_k) from x_n(t_k) and the memory xhat, e,
    e_tilde of t_(k-1).  law: u_pt1 (a callable); beta: the gain of eq. 9.  Pure arithmetic (traced into the native
    observer's C: :mod:`gptc.ccode`)."""
    e_k = (x_n - xhat - drive) / (1.0 + h * beta)
    e_tilde_k = e_tilde + h * law(e_tilde)
    return e_k, x_n - e_k, e_tilde_k, (e_k - e) / h + beta * (e_k - e_tilde_k)
