"""The aerospace aircraft attitude model with first-order servos (Sec. 2.2, eqs. 3-6, Table 2).

    sigma' = G(sigma) omega                                   (3), rows of G from Appendix A
    J omega' = -omega x (J omega) + Mc + Md                   (3)
    Mc = Q [Cmx_alpha alpha + Cmx_delta dx + Cmx0,
            Cmy_beta  beta  + Cmy_delta dy + Cmy0,
            Cmz_alpha alpha + Cmz_delta dz + Cmz0],  Q = qbar S L     (4)
    delta' = (delta_c - delta) / tau                          (5)

sigma = (alpha, beta, bank), omega = (wx, wy, wz) in the body axes of Appendix A (x forward/roll,
y up/yaw, z starboard/pitch), J = [[Jxx, -Jxy, 0], [-Jxy, Jyy, 0], [0, 0, Jzz]].  The G rows are
Appendix A's:

    alpha' = -cos(alpha) tan(beta) wx + sin(alpha) tan(beta) wy + wz
    beta'  =  sin(alpha) wx + cos(alpha) wy
    bank'  =  cos(alpha) cos(beta) wx - sin(alpha) cos(beta) wy + sin(beta) wz

(the exact wind-axis bank row is sec(beta)(cos(alpha) wx - sin(alpha) wy); both agree at beta = 0).
The paper prints Mc without a scale; Q = qbar S L is implied (qbar a parameter).

The right-hand side is written once, on jets (:mod:`gptc.jets`): with degree-0 jets it is the
vector field integrated by RK4; with higher degrees the Taylor-series method gives the exact time
derivatives sigma', sigma'', sigma''' of the true model (the plant's truth outputs, independent of
the symbolic feedback linearisation in :mod:`gptc.linearization`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import List, Sequence

from . import jets
from .disturbance import Disturbance


@dataclass(frozen=True)
class AircraftParameters:
    """Table 2 vehicle; qbar and tau are not in the paper (modelling choices).

    Jxx, Jxy, Jyy, Jzz: the inertia J of eq. 3, kg m^2; Cmx_alpha, Cmy_beta, Cmz_alpha (1/rad),
    Cmx0, Cmy0, Cmz0 (1) and Cmx_delta, Cmy_delta, Cmz_delta (1/rad): the moment coefficients
    of eq. 4."""

    S: float = 2.0          # reference area, m^2
    L: float = 6.0          # reference length, m
    Jxx: float = 10000.0    # kg m^2
    Jxy: float = 3000.0
    Jyy: float = 13000.0
    Jzz: float = 8000.0
    Cmx_alpha: float = 0.0033
    Cmy_beta: float = 0.036
    Cmz_alpha: float = 0.045
    Cmx0: float = 0.004
    Cmy0: float = 0.0032
    Cmz0: float = 0.036
    Cmx_delta: float = 0.4
    Cmy_delta: float = 0.41
    Cmz_delta: float = 0.45
    qbar: float = 1.0e4     # dynamic pressure, Pa
    tau: float = 0.05       # servo time constant, s

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"parameter {f.name} must be a finite number, got {value!r}")
        for name in ("S", "L", "Jxx", "Jyy", "Jzz", "qbar", "tau"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"parameter {name} must be > 0, got {getattr(self, name)!r}")
        det = inertia_determinant(self.Jxx, self.Jxy, self.Jyy)
        if det <= 0.0:
            raise ValueError(f"inertia not positive definite: Jxx*Jyy - Jxy^2 = {det!r} <= 0")
        for name in ("Cmx_delta", "Cmy_delta", "Cmz_delta"):
            if getattr(self, name) == 0.0:
                raise ValueError(f"parameter {name} must be non-zero (no control authority)")

    @property
    def Q(self) -> float:
        return self.qbar * self.S * self.L

    def scaled(self, inertia: float = 1.0, aero: float = 1.0, control: float = 1.0):
        """A perturbed vehicle: J times ``inertia``, the aerodynamic-moment coefficients
        (Cm*_alpha, Cmy_beta, Cm*0) times ``aero`` and the control effectiveness (Cm*_delta)
        times ``control``."""
        return replace(self, Jxx=self.Jxx * inertia, Jxy=self.Jxy * inertia,
                       Jyy=self.Jyy * inertia, Jzz=self.Jzz * inertia,
                       Cmx_alpha=self.Cmx_alpha * aero, Cmy_beta=self.Cmy_beta * aero,
                       Cmz_alpha=self.Cmz_alpha * aero, Cmx0=self.Cmx0 * aero,
                       Cmy0=self.Cmy0 * aero, Cmz0=self.Cmz0 * aero,
                       Cmx_delta=self.Cmx_delta * control, Cmy_delta=self.Cmy_delta * control,
                       Cmz_delta=self.Cmz_delta * control)


def inertia_determinant(Jxx: float, Jxy: float, Jyy: float) -> float:
    """Jxx Jyy - Jxy^2: the determinant of the upper 2x2 block of J (eq. 3), > 0 for a positive
    definite inertia.  Pure arithmetic (traced into the native blocks' C: :mod:`gptc.ccode`)."""
    return Jxx * Jyy - Jxy ** 2


class Aircraft:
    """True-vehicle dynamics: state (sigma, omega, delta), input delta_c, moment Md(t).

    params: the vehicle; moments: the disturbance moments (Mdx, Mdy, Mdz) of eq. 3, N m."""

    def __init__(self, params: AircraftParameters, moments: Sequence[Disturbance]):
        if len(moments) != 3:
            raise ValueError("need three moment disturbances (Mdx, Mdy, Mdz)")
        self.p = params
        self.md = list(moments)
        self._generated = None
        det = inertia_determinant(params.Jxx, params.Jxy, params.Jyy)
        # J^-1 of [[Jxx, -Jxy, 0], [-Jxy, Jyy, 0], [0, 0, Jzz]]
        self.Jinv = ((params.Jyy / det, params.Jxy / det, 0.0),
                     (params.Jxy / det, params.Jxx / det, 0.0),
                     (0.0, 0.0, 1.0 / params.Jzz))

    def rhs(self, t: float, x: List[jets.Jet], delta_c: Sequence[float]) -> List[jets.Jet]:
        """d/dt of the nine state jets (alpha, beta, bank, wx, wy, wz, dx, dy, dz), eqs. 3-5.

        t: the time, s; x: the state jets (alpha, beta, bank, wx, wy, wz, dx, dy, dz), rad and
        rad/s; delta_c: the servo commands (dx, dy, dz), rad, constant."""
        p = self.p
        m = len(x[0]) - 1
        al, be, _, wx, wy, wz, dx, dy, dz = x
        sa, ca = jets.sin_cos(al)
        sb, cb = jets.sin_cos(be)
        tb = jets.div(sb, cb)
        mul, add, sub = jets.mul, jets.add, jets.sub
        al_d = add(sub(mul(mul(sa, tb), wy), mul(mul(ca, tb), wx)), wz)
        be_d = add(mul(sa, wx), mul(ca, wy))
        bank_d = add(sub(mul(mul(ca, cb), wx), mul(mul(sa, cb), wy)), mul(sb, wz))
        # J omega
        hx = sub(jets.scale(wx, p.Jxx), jets.scale(wy, p.Jxy))
        hy = sub(jets.scale(wy, p.Jyy), jets.scale(wx, p.Jxy))
        hz = jets.scale(wz, p.Jzz)
        Q = p.Q
        mc = (jets.shift(add(jets.scale(al, Q * p.Cmx_alpha), jets.scale(dx, Q * p.Cmx_delta)),
                         Q * p.Cmx0),
              jets.shift(add(jets.scale(be, Q * p.Cmy_beta), jets.scale(dy, Q * p.Cmy_delta)),
                         Q * p.Cmy0),
              jets.shift(add(jets.scale(al, Q * p.Cmz_alpha), jets.scale(dz, Q * p.Cmz_delta)),
                         Q * p.Cmz0))
        md = [d.jet(t, m) for d in self.md]
        # torque = -omega x (J omega) + Mc + Md
        torque = (add(add(sub(mul(wz, hy), mul(wy, hz)), mc[0]), md[0]),
                  add(add(sub(mul(wx, hz), mul(wz, hx)), mc[1]), md[1]),
                  add(add(sub(mul(wy, hx), mul(wx, hy)), mc[2]), md[2]))
        w_d = [add(add(jets.scale(torque[0], row[0]), jets.scale(torque[1], row[1])),
                   jets.scale(torque[2], row[2])) for row in self.Jinv]
        d_d = [jets.scale(jets.shift(jets.scale(d, -1.0), c), 1.0 / p.tau)
               for d, c in zip((dx, dy, dz), delta_c)]
        return [al_d, be_d, bank_d] + w_d + d_d

    def _code(self):
        """The code generated from :meth:`rhs` and :meth:`taylor` (:mod:`gptc.aircraft_symbolic`),
        loaded once per model."""
        if self._generated is None:
            from .aircraft_symbolic import load

            self._generated = load()
        return self._generated

    def taylor(self, t: float, x: Sequence[float], delta_c: Sequence[float],
               degree: int) -> List[jets.Jet]:
        """Jets of degree `degree` of the nine states at t (Taylor-series method).

        x: the state at t (alpha, beta, bank, wx, wy, wz, dx, dy, dz), rad and rad/s; delta_c:
        the servo commands (dx, dy, dz), rad, held."""
        X = [[v] for v in x]
        for m in range(degree):
            F = self.rhs(t, X, delta_c)
            for Xi, Fi in zip(X, F):
                Xi.append(Fi[m] / (m + 1))
        return X

    def angle_jets(self, t: float, x: Sequence[float],
                   delta_c: Sequence[float]) -> List[jets.Jet]:
        """Jets of degree 3 of (alpha, beta, bank) at t: the first three of :meth:`taylor` (t, x,
        delta_c, 3), from the code generated from it (:mod:`gptc.aircraft_symbolic`; the same
        equations, ~5x faster, equal to rounding).

        x: the state at t (alpha, beta, bank, wx, wy, wz, dx, dy, dz), rad and rad/s; delta_c:
        the servo commands (dx, dy, dz), rad, held."""
        code = self._code()
        return code.angle_jets(x, delta_c, [m.jet(t, code.JET_DEGREE - 1) for m in self.md],
                               self.p)

    def step(self, t: float, h: float, x: Sequence[float], delta_c: Sequence[float],
             substeps: int) -> List[float]:
        """RK4 over [t, t + h] with delta_c held, on the vector field generated from
        :meth:`rhs` (:mod:`gptc.aircraft_symbolic`; the same equations, ~8x faster): the state
        at t + h.

        t, h: s; x: the state at t (alpha, beta, bank, wx, wy, wz, dx, dy, dz), rad and rad/s;
        delta_c: the servo commands (dx, dy, dz), rad; substeps: RK4 steps in h (each a
        :func:`rk4_substep` at :func:`substep_times`)."""
        field = self._code().vector_field
        x = list(x)
        for k in range(substeps):
            dt, *times = substep_times(t, h, substeps, k)
            x = rk4_substep(field, self.p, dt, x, delta_c,
                            *([m(tk) for m in self.md] for tk in times))
        return x


def substep_times(t: float, h: float, substeps: int, k: int) -> List[float]:
    """[dt, t_k, t_k + dt/2, t_k + dt] of RK4 sub-step k of :meth:`Aircraft.step` over
    [t, t + h] (dt = h / substeps, t_k = t + k dt): the sub-step's length and the times at which
    its stages evaluate the moments.  Pure arithmetic (traced into the native plant's C:
    :mod:`gptc.ccode`)."""
    dt = h / substeps
    tk = t + k * dt
    return [dt, tk, tk + dt / 2, tk + dt]


def rk4_substep(field, p, dt: float, x: Sequence[float], delta_c: Sequence[float],
                md_start: Sequence[float], md_mid: Sequence[float],
                md_end: Sequence[float]) -> List[float]:
    """The classical RK4 step of length dt of :meth:`Aircraft.step` from the state x with the
    servo commands delta_c held: ``field(x, delta_c, md, p)`` (the generated vector field of
    eqs. 3-5, vehicle p) evaluated with the moments md_start at t_k, md_mid at t_k + dt/2
    (stages 2 and 3) and md_end at t_k + dt (:func:`substep_times`).  Pure arithmetic (traced
    into the native plant's C: :mod:`gptc.ccode`)."""
    k1 = field(x, delta_c, md_start, p)
    k2 = field([a + dt / 2 * b for a, b in zip(x, k1)], delta_c, md_mid, p)
    k3 = field([a + dt / 2 * b for a, b in zip(x, k2)], delta_c, md_mid, p)
    k4 = field([a + dt * b for a, b in zip(x, k3)], delta_c, md_end, p)
    return [a + dt / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
            for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]


def angle_derivatives(angle_jets: Sequence[jets.Jet]) -> List[List[float]]:
    """[sigma_i, sigma_i', sigma_i'', sigma_i'''] of each angle from its normalised Taylor
    coefficients c0..c3 (:meth:`Aircraft.angle_jets`): c_k times k! = 1, 1, 2, 6 (what the
    AircraftPlant FMU publishes).  Pure arithmetic (traced into the native plant's C:
    :mod:`gptc.ccode`)."""
    return [[jet[0]] + [factor * jet[k] for k, factor in ((1, 1.0), (2, 2.0), (3, 6.0))]
            for jet in angle_jets]
