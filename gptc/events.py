"""Events of the plants beyond the paper, written once for the plant FMUs and the monolithic
reference: a state jump (a "kick", for the global claim of Remarks 5-6) and servo limits.

Kick.  x <- x + dx, once, at the start of the plant step from the first communication point
t_k >= kick_time - h/2, i.e. just *after* the sample at t_k: the control u_k was computed from
the unkicked x(t_k), and x(t_(k+1)) is the first sample that sees the jump.  A kick of zeros is
no event.  (:meth:`Kick.due` at t_k + h instead of t_k kicks just *before* the sample that ends
the step: the domain study's second timing; the plant FMUs use the first.)

Servo limits (aircraft, eq. 5 with a limited command).  The command delta_c held over a step is
limited, first in rate on the initial servo rate of the step (|delta_c - delta| <= rate tau:
conservative, the first-order servo is fastest at the start of the step), then in deflection
(|delta_c| <= delta_max); 0 turns a limit off.  The first time a limit changes the command of an
axis, :meth:`ServoLimits.apply` returns the warning the plant logs.
"""

from __future__ import annotations

from typing import List, Sequence, Tuple


class Kick:
    """A one-time state jump ``dx`` at ``time`` (module docstring); ``done`` after it acted."""

    def __init__(self, time: float, dx: Sequence[float]):
        self.time, self.dx = float(time), [float(v) for v in dx]
        self.done = not any(self.dx)

    def due(self, t: float, h: float) -> bool:
        """Whether the step from t (of length h) is the one to start with the jump."""
        return not self.done and t >= self.time - h / 2

    def apply(self, x: Sequence[float]) -> List[float]:
        """x + dx (the state after the jump); the kick is done."""
        self.done = True
        return [a + b for a, b in zip(x, self.dx)]


class ServoLimits:
    """Deflection and rate limits of the servos (module docstring).

    delta_max: |delta_c| limit, rad (0 = off); delta_rate_max: servo rate limit, rad/s (0 = off);
    tau: the servo time constant, s; axes: the axes' names, for the warnings."""

    def __init__(self, delta_max: float, delta_rate_max: float, tau: float,
                 axes: Sequence[str] = ("dx", "dy", "dz")):
        for name, value in (("delta_max", delta_max), ("delta_rate_max", delta_rate_max)):
            if not value >= 0.0:
                raise ValueError(f"parameter {name} must be >= 0 (0 = off), got {value!r}")
        self.delta_max, self.step_max = float(delta_max), float(delta_rate_max) * tau
        self.axes = tuple(axes)
        self.limited: set = set()  # the axes on which a limit has acted

    def apply(self, commands: Sequence[float], deflections: Sequence[float],
              t: float) -> Tuple[List[float], List[str]]:
        """(the commands applied over the step from t, the new warnings) for the commands and
        the deflections at t."""
        applied, warnings = [], []
        for axis, cmd, delta in zip(self.axes, commands, deflections):
            limited = cmd
            if self.step_max > 0.0:
                limited = delta + max(-self.step_max, min(self.step_max, limited - delta))
            if self.delta_max > 0.0:
                limited = max(-self.delta_max, min(self.delta_max, limited))
            if limited != cmd and axis not in self.limited:
                self.limited.add(axis)
                warnings.append(f"{axis}: servo limit active from t = {t:.6g} s "
                                f"(command {cmd:.6g} rad, applied {limited:.6g} rad)")
            applied.append(limited)
        return applied, warnings
