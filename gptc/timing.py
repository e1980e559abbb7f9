"""Sampled-data timing of the chain blocks under any co-simulation master (not in the paper).

The paper's laws are continuous-time; in a sampled loop two delays appear, and how many steps
each one is depends on the master's stepping (Gauss-Seidel order, or Jacobi, where every
connection adds one communication step):

- **Computation delay** (controllers).  The control computed from the sample x(t_k) acts on the
  plant only from t_(k+m) on, m >= 0 (m = 0 in the Gauss-Seidel order observer, controller,
  plant; m = 1 under Jacobi, where the plant reads the controller's output one step later;
  m = 2 under Jacobi with one block in between, e.g. the aircraft's feedback linearisation).
  A digital controller compensates it by prediction: from x(t_k), the m controls already in
  flight (its own last m outputs, which act over [t_k, t_(k+m)]), the known dynamics F1 and the
  estimate d_hat, the chain model gives x(t_(k+m)), and the law is evaluated there, at
  t_k + m h (:class:`DelayCompensator`).
- **Input delay** (observer).  The observer must pair the increment of x_n over
  [t_(k-1), t_k] with the F1 + u1 that acted over that step; it reads u through a connection,
  and the value it reads at t_k is the one that acted over the elapsed step only in the
  Gauss-Seidel order (under Jacobi it is the one that will act next).  :class:`InputDelay`
  returns the value read m steps earlier.

For m = 0 both are the identity (the same floating-point values), so the Gauss-Seidel loop is
unchanged.  Step sizes may vary from step to step (a host's variable steps, a short last step):
the first control in flight acts over the step being taken, whose length the host gives with
it, so for m = 1 (Jacobi) the prediction is exact for any step pattern; the later ones (m >= 2)
act over steps the host has not chosen yet, and are taken to be of the same length (exact for
fixed steps).  The chain model (Sec. 4.1, eq. 20's plant) is

    x_i' = x_(i+1) (i < n),   x_n' = w = F1 + u1 + d,

and with w held over a step of length h its exact solution is the Taylor polynomial

    x_i(t + h) = sum_(j=i..n) x_j h^(j-i) / (j-i)!  +  w h^(n-i+1) / (n-i+1)!      (chain_step)

(exact whatever n: the chain is a pure integrator chain).  The reference x1d, given with its
derivatives (x1d, x1d', ..., x1d^(n)), is shifted by its Taylor polynomial (exact for polynomial
references of degree <= n, in particular for the constant commands of the paper).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace
from typing import List, Sequence, Tuple


def check_delay(name: str, m: object, limit: int = 100) -> int:
    """The delay m as an int, or ValueError naming the parameter ``name`` (an integer in
    0..limit)."""
    if isinstance(m, bool) or not isinstance(m, int) or not 0 <= m <= limit:
        raise ValueError(f"parameter {name} must be an integer in 0..{limit} (communication "
                         f"steps), got {m!r}")
    return m


def chain_step(x: Sequence[float], w: float, h: float) -> List[float]:
    """The chain state after h with x_n' = w held (the exact Taylor polynomial above); x: the
    state (x1, ..., xn) at the start."""
    n = len(x)
    out = []
    for i in range(n):
        acc, power = 0.0, 1.0
        for j in range(i, n):
            acc += x[j] * power / math.factorial(j - i)
            power *= h
        out.append(acc + w * power / math.factorial(n - i))
    return out


def shift_reference(ref: Sequence[float], tau: float) -> List[float]:
    """(r, r', ..., r^(n)) at t + tau from its value ``ref`` at t: r^(j)(t + tau) = sum_l
    r^(j+l) tau^l / l!, truncated at the highest derivative given."""
    n = len(ref)
    return [sum(ref[j + l] * tau ** l / math.factorial(l) for l in range(n - j))
            for j in range(n)]


class DelayCompensator:
    """Prediction over a computation delay of ``m`` communication steps (module docstring).

    ``in_flight`` holds the last m controls (oldest first): the ones acting over
    [t_k, t_(k+1)], ..., [t_(k+m-1), t_(k+m)].  Before the first step they are ``initial``, the
    control the block reports before it has computed one (its output start value)."""

    def __init__(self, m: int, initial: float = 0.0):
        self.m = check_delay("delay_steps", m)
        self.in_flight: List[float] = [float(initial)] * self.m

    def predict(self, x: Sequence[float], ref: Sequence[float], F: float, d_hat: float,
                h: float) -> Tuple[Sequence[float], Sequence[float]]:
        """(x(t_k + m h), reference at t_k + m h) from the sample at t_k, in chain units, with
        w = F + u + d_hat held over each step of the controls in flight.  m = 0: (x, ref)."""
        if not self.m:
            return x, ref
        for u in self.in_flight:
            x = chain_step(x, F + u + d_hat, h)
        return x, shift_reference(ref, self.m * h)

    def push(self, u: float) -> None:
        """The control u just computed (it acts after those in flight)."""
        if self.m:
            self.in_flight = self.in_flight[1:] + [float(u)]

    def control(self, law, t: float, x: Sequence[float], ref: Sequence[float], F: float,
                d_hat: float, h: float):
        """The control of ``law`` (a chain controller: ``control(t, x, ref, F, d_hat)`` and
        ``envelope``, e.g. :class:`gptc.backstepping.GPTController`) from the sample x, ref at
        t, evaluated at t + m h on the prediction (:meth:`predict`; F, d_hat, h as there) and
        pushed in flight.  Returns the law's result with delta1 and rho of the sample
        (x1 - x1d and rho(t), what the block reports; for m = 0 the law's own)."""
        x_acts, ref_acts = self.predict(x, ref, F, d_hat, h)
        result = law.control(t + self.m * h, x_acts, ref_acts, F, d_hat)
        self.push(result.u)
        if self.m:
            result = replace(result, delta1=x[0] - ref[0], rho=law.envelope(t))
        return result

    @staticmethod
    def first_sample(law, t: float, x: Sequence[float], ref: Sequence[float], F: float,
                     d_hat: float) -> dict:
        """What a block reports for the sample at its start time t before any step (the FMU at
        fmi2ExitInitializationMode): rho(t), delta1 = x1 - x1d and, when ``law`` is defined
        there (inside the envelope), e1 of the law on the sample; no control is pushed.  law, x,
        ref, F, d_hat: as in :meth:`control`."""
        out = {"rho": law.envelope(t), "delta1": x[0] - ref[0]}
        try:
            out["e1"] = law.control(t, x, ref, F, d_hat).errors[0]
        except (ArithmeticError, ValueError):  # (reported by the first step)
            pass
        return out

    def state(self) -> List[float]:
        """The controls in flight, oldest first (for the FMU state)."""
        return list(self.in_flight)

    def restore(self, values: Sequence[float]) -> None:
        """Set the controls in flight to ``values`` (what :meth:`state` returned: m of them)."""
        if len(values) != self.m:
            raise ValueError(f"{len(values)} controls in flight, delay_steps is {self.m}")
        self.in_flight = list(values)


class InputDelay:
    """A delay line of ``m`` samples: each call takes the value read at this step and returns
    the one read m steps earlier (before m values have been read: the first one read).  m = 0
    returns its argument."""

    def __init__(self, m: int):
        self.m = check_delay("u_delay", m)
        self.line: deque = deque(maxlen=self.m + 1)

    def __call__(self, value):
        if not self.m:
            return value
        if not self.line:
            self.line.extend([value] * self.m)
        self.line.append(value)
        return self.line[0]

    def state(self) -> list:
        """The values in the delay line, oldest first (for the FMU state)."""
        return list(self.line)

    def restore(self, values: Sequence) -> None:
        """Refill the delay line with ``values`` (what :meth:`state` returned: none, or m + 1 of
        them; lists, which tuples become in JSON, become tuples again)."""
        if len(values) not in (0, self.m + 1) or (not self.m and values):
            raise ValueError(f"a delay line of {len(values)} values, u_delay is {self.m}")
        self.line = deque((tuple(v) if isinstance(v, list) else v for v in values),
                          maxlen=self.m + 1)
