"""The disturbance signal d(t) of the chain plant: a sum of configurable terms.

    d(t) = const + A_s sin(w_s t + phi_s) + A_c cos(w_c t + phi_c) + A_p [t_p <= t < t_p + w_p]

Each term is switched off by a zero amplitude.  Sec. 4.1 uses d = sin t (case a) and d = cos t
(case b).  The pulse is a rectangle; for an exact integral put its edges on communication points
(RK4 inside a step does not resolve a discontinuity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Disturbance:
    """d(t) of the module docstring; called with t (s) it returns d(t).

    const: the constant term; sin_amp, sin_freq (rad/s), sin_phase (rad): A_s, w_s, phi_s;
    cos_amp, cos_freq (rad/s), cos_phase (rad): A_c, w_c, phi_c; pulse_amp, pulse_start (s),
    pulse_width (s): A_p, t_p, w_p.  Amplitudes in the unit of d (a moment of the aircraft:
    N m)."""

    const: float = 0.0
    sin_amp: float = 0.0
    sin_freq: float = 1.0
    sin_phase: float = 0.0
    cos_amp: float = 0.0
    cos_freq: float = 1.0
    cos_phase: float = 0.0
    pulse_amp: float = 0.0
    pulse_start: float = 0.0
    pulse_width: float = 0.0

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"disturbance parameter d_{name} must be a finite number, "
                                 f"got {value!r}")
        if self.pulse_width < 0.0:
            raise ValueError(f"disturbance parameter d_pulse_width must be >= 0, "
                             f"got {self.pulse_width!r}")

    def jet(self, t: float, degree: int) -> list:
        """Normalised Taylor coefficients of d at t (the pulse contributes to the value only),
        up to the given ``degree``."""
        out = [self(t)] + [0.0] * degree
        for k in range(1, degree + 1):
            if self.sin_amp:  # d^k/dt^k sin(w t + p) = w^k sin(w t + p + k pi/2)
                out[k] = harmonic(out[k], "sin", self.sin_amp, self.sin_freq, self.sin_phase, t, k)
            if self.cos_amp:
                out[k] = harmonic(out[k], "cos", self.cos_amp, self.cos_freq, self.cos_phase, t, k)
        return out

    def __call__(self, t: float) -> float:
        d = self.const
        if self.sin_amp:
            d = harmonic(d, "sin", self.sin_amp, self.sin_freq, self.sin_phase, t, 0)
        if self.cos_amp:
            d = harmonic(d, "cos", self.cos_amp, self.cos_freq, self.cos_phase, t, 0)
        if self.pulse_amp and self.pulse_start <= t < self.pulse_start + self.pulse_width:
            d += self.pulse_amp
        return d


def harmonic(d: float, wave: str, amp: float, freq: float, phase: float, t: float,
             k: int) -> float:
    """d plus the normalised Taylor coefficient of degree k at t (k = 0: the value) of the term
    amp wave(freq t + phase) of the module docstring, wave "sin" or "cos": amp freq^k
    wave(freq t + phase + k pi/2) / k! (what :meth:`Disturbance.__call__` and
    :meth:`Disturbance.jet` add).  Pure arithmetic (traced into the native plant's C:
    :mod:`gptc.ccode`)."""
    fn = getattr(math, wave)
    if k == 0:
        return d + amp * fn(freq * t + phase)
    return d + amp * freq ** k * fn(freq * t + phase + k * math.pi / 2) / math.factorial(k)
