"""What each native block computes, traced from the Python functions its Python FMU runs.

Each ``*_functions`` returns the block's :class:`Traced` functions: a C name, the Python function
it is traced from (:func:`gptc.ccode.function`), its C arguments and the modules whose ``math``
that function calls.  :func:`header` prints them into the block's generated header, which the
block's C glue (``native_fmu/blocks/*.c``) includes: the glue holds the branches and the FMU's
bookkeeping, mirroring the Python method it names; every floating-point operation of a law is in
the generated functions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Callable, Dict, List, Sequence, Tuple

from gptc import _backstepping_generated, aircraft, aircraft_symbolic, backstepping_codegen
from gptc import ccode, chain, disturbance, jets, laws, linearization, observer, performance
from gptc import timing
from gptc_fmi import chain_controller


@dataclass(frozen=True)
class Traced:
    """One generated C function: ``name``, traced from ``fn`` called with ``args`` (see
    :func:`gptc.ccode.function`), ``doc`` above it, ``modules`` whose math it calls."""

    name: str
    fn: Callable
    args: Sequence[Tuple[str, object]]
    doc: str
    modules: Sequence = ()

    def c(self) -> Tuple[str, int]:
        """(its C text, its number of outputs)."""
        return ccode.function(self.name, self.fn, self.args, self.doc,
                              (jets, laws, *self.modules))


def _law(a, b, c, alpha, eps: float):
    """u_pt of :class:`gptc.laws.PTLaw` with the coefficients a, b, c computed once (the
    properties compute the same doubles on every call)."""
    ns = SimpleNamespace(a=a, b=b, c=c, alpha=alpha, eps=eps)
    return lambda e: laws.PTLaw.__call__(ns, e)


def _coefficients(N: int):
    """(a, b, c) of gptc.laws.PTLaw for N squared errors, from alpha, T, p, q, mu."""
    def coefficients(alpha, T, p, q, mu):
        ns = SimpleNamespace(alpha=alpha, T=T, p=p, q=q, mu=mu, N=N)
        return [getattr(laws.PTLaw, k).fget(ns) for k in ("a", "b", "c")]
    return coefficients


def SCALARS(*names: str) -> List[Tuple[str, None]]:
    """The C arguments ``names``, each a double."""
    return [(n, None) for n in names]


def observer_functions() -> List[Traced]:
    """The PTObserver's laws (gptc/observer.py, eps = 0, N = 1)."""
    return [
        Traced("obs_coefficients", lambda *p: _coefficients(1)(*p) + [observer.MIN_INTERVAL
                                                                       * p[1]],
               SCALARS("alpha1", "T1", "p1", "q1", "mu1"),
               "a, b, c of u_pt1 (gptc.laws.PTLaw, N = 1) and the shortest interval processed "
               "on its own, MIN_INTERVAL T1 (gptc.observer.PTObserver)"),
        Traced("obs_start", lambda x_n, e_hat0: observer.start(x_n, None, e_hat0),
               SCALARS("x_n", "e_hat0"),
               "xhat, e, d_hat, e_tilde at the first sample (gptc.observer.start, xhat0 None)"),
        Traced("obs_accumulate", observer.accumulate,
               SCALARS("pending_h", "pending_drive", "h", "F", "u"),
               "the pending interval and its integral of F + u (gptc.observer.accumulate)"),
        Traced("obs_close",
               lambda a, b, c, alpha1, beta, *rest: observer.close_interval(
                   _law(a, b, c, alpha1, 0.0), beta, *rest),
               SCALARS("a", "b", "c", "alpha1", "beta", "x_n", "xhat", "e", "e_tilde", "h",
                       "drive"),
               "e_k, xhat_k, e_tilde_k, d_hat_k of an interval (gptc.observer.close_interval, "
               "eqs. 9-12 sampled; u_pt1 without regularisation)"),
    ]


def controller_functions(n: int) -> List[Traced]:
    """The GPTController's laws for chain order n (1 .. gptc.backstepping_codegen.N_MAX): the
    code the Python block runs for that n."""
    control = _backstepping_generated.FUNCTIONS[n]
    return [
        Traced(f"gpt_coefficients_n{n}", _coefficients(n), SCALARS("alpha", "T", "p", "q", "mu"),
               f"a, b, c of u_pt (gptc.laws.PTLaw, N = {n})"),
        Traced(f"envelope_n{n}", lambda rho0, rhoT, T, t: performance.smooth_jet(
                   rho0, rhoT, T, t, n), SCALARS("rho0", "rhoT", "T", "t"),
               f"mu(t) and the jet of rho of degree {n} for 0 <= t < T (eqs. 16-17, "
               f"gptc.performance.smooth_jet)", (performance,)),
        Traced(f"control_n{n}", control,
               [("x", n), ("r", n + 1), ("rho", n + 1)] + SCALARS(
                   "F", "d_hat", "a", "b", "c", "alpha", "eps"),
               f"u1, e1..e{n}, x2d..x{n}d (eqs. 18-34: gptc/_backstepping_generated.py "
               f"control_n{n})", (_backstepping_generated,)),
        Traced(f"chain_step_n{n}", lambda x, F, u, d_hat, h: timing.chain_step(
                   x, F + u + d_hat, h), [("x", n)] + SCALARS("F", "u", "d_hat", "h"),
               "the chain state after h with F + u + d_hat held (gptc.timing.chain_step, as "
               "gptc.timing.DelayCompensator.predict calls it)", (timing,)),
        Traced(f"shift_reference_n{n}", timing.shift_reference, [("ref", n + 1), ("tau", None)],
               "the reference derivatives at t + tau (gptc.timing.shift_reference)", (timing,)),
        Traced(f"chain_units_n{n}", chain_controller.chain_units,
               [("unit_scale", None), ("values", 2 * n + 1)],
               "x1..xn, x1d..x1d^(n) in chain units (gptc_fmi.chain_controller.chain_units)"),
    ]


def controller_common() -> List[Traced]:
    """What the GPTController computes whatever n."""
    return [
        Traced("plant_input", chain_controller.plant_input, SCALARS("u", "b", "unit_scale"),
               "u_cmd = u1 / (b unit_scale) (gptc_fmi.chain_controller.plant_input)"),
        Traced("acts_at", lambda t, m, h: t + m * h, SCALARS("t", "m", "h"),
               "t + m h: when the control of the sample at t acts "
               "(gptc.timing.DelayCompensator.control)"),
        Traced("delay_span", lambda m, h: m * h, SCALARS("m", "h"),
               "m h: the span the reference is shifted by (gptc.timing.DelayCompensator.predict)"),
        Traced("envelope_value", lambda rho0, rhoT, T, t: performance.smooth_jet(
                   rho0, rhoT, T, t, 0), SCALARS("rho0", "rhoT", "T", "t"),
               "mu(t) and rho(t) for 0 <= t < T (eq. 16, gptc.performance.smooth_jet, degree 0: "
               "what PerformanceFunction.__call__ computes)", (performance,)),
    ]


def _vehicle(p):
    """The vehicle of the C argument p[17] (gptc.aircraft_symbolic.PARAMS order), as the
    generated aircraft code reads it (attributes p.S, p.L, ...)."""
    return SimpleNamespace(**dict(zip(aircraft_symbolic.PARAMS, p)))


def _rows(B):
    """The 3x3 matrix of the C argument B[9] (row by row)."""
    return [B[0:3], B[3:6], B[6:9]]


#: the vehicle's parameters as one C argument (gptc.aircraft_symbolic.PARAMS order)
VEHICLE = ("p", len(aircraft_symbolic.PARAMS))

#: the vehicle parameters' count and value references in that order (native_fmu/blocks/vehicle.h)
VEHICLE_DEFINES = {"N_VEHICLE": len(aircraft_symbolic.PARAMS),
                   "VEHICLE_VRS": "{" + ", ".join(f"VR_{n}" for n in aircraft_symbolic.PARAMS)
                                  + "}"}


def vehicle_functions() -> List[Traced]:
    """The vehicle checks both aircraft blocks make (gptc.aircraft.AircraftParameters)."""
    return [Traced("inertia_determinant", aircraft.inertia_determinant,
                   SCALARS("Jxx", "Jxy", "Jyy"),
                   "Jxx Jyy - Jxy^2 (gptc.aircraft.inertia_determinant: "
                   "AircraftParameters requires > 0)")]


def aircraft_functions() -> List[Traced]:
    """The AircraftPlant's arithmetic (plant_fmu/gptc_aircraft_plant.py over gptc.aircraft,
    gptc.disturbance and gptc.events)."""
    code = aircraft_symbolic.load()
    moments = [
        Traced(f"md_{wave}_k{k}",
               lambda d, amp, freq, phase, t, wave=wave, k=k: disturbance.harmonic(
                   d, wave, amp, freq, phase, t, k),
               SCALARS("d", "amp", "freq", "phase", "t"),
               f"d plus the degree-{k} Taylor coefficient of amp {wave}(freq t + phase) "
               f"(gptc.disturbance.harmonic, wave {wave!r}, k = {k}: Disturbance."
               f"{'__call__' if k == 0 else 'jet'})", (disturbance,))
        for k in range(code.JET_DEGREE) for wave in ("sin", "cos")]
    return vehicle_functions() + moments + [
        Traced("md_pulse_end", lambda start, width: start + width,
               SCALARS("pulse_start", "pulse_width"),
               "the end of the pulse window pulse_start + pulse_width "
               "(gptc.disturbance.Disturbance.__call__)"),
        Traced("md_add_pulse", lambda d, amp: d + amp, SCALARS("d", "pulse_amp"),
               "d + pulse_amp inside the pulse window (gptc.disturbance.Disturbance.__call__)"),
        Traced("kick_threshold", lambda time, h: time - h / 2, SCALARS("kick_time", "h"),
               "kick_time - h/2: the step from t kicks when t >= it (gptc.events.Kick.due)"),
        Traced("kick_apply", lambda x, dx: [a + b for a, b in zip(x, dx)],
               [("x", 9), ("dx", 9)], "x + dx (gptc.events.Kick.apply)"),
        Traced("servo_step_max", lambda rate, tau: rate * tau,
               SCALARS("delta_rate_max", "tau"),
               "the largest command step delta_rate_max tau (gptc.events.ServoLimits)"),
        Traced("servo_offset", lambda cmd, delta: cmd - delta, SCALARS("cmd", "delta"),
               "the command relative to the deflection, cmd - delta, before its rate limit "
               "(gptc.events.ServoLimits.apply)"),
        Traced("servo_rate_limited", lambda delta, offset: delta + offset,
               SCALARS("delta", "offset"),
               "delta + the limited offset: the rate-limited command "
               "(gptc.events.ServoLimits.apply)"),
        Traced("substep_times", aircraft.substep_times, SCALARS("t", "h", "substeps", "k"),
               "dt, t_k, t_k + dt/2, t_k + dt of RK4 sub-step k (gptc.aircraft.substep_times)"),
        Traced("rk4_substep",
               lambda p, dt, x, dc, m1, m2, m4: aircraft.rk4_substep(
                   code.vector_field, _vehicle(p), dt, x, dc, m1, m2, m4),
               [VEHICLE, ("dt", None), ("x", 9), ("dc", 3), ("md_start", 3), ("md_mid", 3),
                ("md_end", 3)],
               "the state after one RK4 sub-step of eqs. 3-5 (gptc.aircraft.rk4_substep on "
               "gptc/_aircraft_generated.py vector_field)", (code,)),
        Traced("step_end", lambda t, h: t + h, SCALARS("t", "h"),
               "t + h: the communication point a step reaches (the adapter's step publishes "
               "there)"),
        Traced("angle_outputs",
               lambda x, dc, mdj, p: aircraft.angle_derivatives(code.angle_jets(
                   x, dc, _rows(mdj), _vehicle(p))),
               [("x", 9), ("dc", 3), ("mdj", 9), VEHICLE],
               "the angles and their first three derivatives, alpha then beta then bank "
               "(gptc.aircraft.angle_derivatives of gptc/_aircraft_generated.py angle_jets: "
               "the plant's _publish); mdj: each moment's jet of degree 2", (code,)),
    ]


def linearization_functions() -> List[Traced]:
    """The FeedbackLinearization's arithmetic (controller_fmu/gptc_feedback_linearization.py
    over gptc.linearization)."""
    code = aircraft_symbolic.load()
    return vehicle_functions() + [
        Traced("f_and_b", lambda x, p: code.f_and_b(x, _vehicle(p)), [("x", 9), VEHICLE],
               "F (3) and B (3x3, row by row) of sigma''' = F + B delta_c (eq. 7: "
               "gptc/_aircraft_generated.py f_and_b)", (code,)),
        Traced("determinant3", lambda B: linearization.determinant3(_rows(B)), [("B", 9)],
               "det B and 1e-12 times the product of B's row norms "
               "(gptc.linearization.determinant3: solve3's singularity test)", (linearization,)),
        Traced("servo_commands",
               lambda B, w, F, det: linearization.cramer3(
                   _rows(B), [wi - fi for wi, fi in zip(w, F)], det),
               [("B", 9), ("w", 3), ("F", 3), ("det", None)],
               "delta_c = B^-1 (w - F) (eq. 8: gptc.linearization.FeedbackLinearization."
               "delta_c, gptc.linearization.cramer3)", (linearization,)),
    ]


def header(guard: str, functions: Sequence[Traced], doc: str,
           defines: Dict[str, object] = {}) -> str:
    """The C header of ``functions`` (see :func:`gptc.ccode.header`: ``guard``, ``doc`` and
    ``defines`` as there)."""
    return ccode.header(guard, [f.c()[0] for f in functions], doc, defines)


def controller_header() -> str:
    """native_fmu's generated header of the GPTController, n = 1 .. N_MAX."""
    fns = controller_common() + [f for n in range(1, backstepping_codegen.N_MAX + 1)
                                 for f in controller_functions(n)]
    return header("GPTC_CONTROLLER_GENERATED_H", fns,
                  "Generated by native_fmu/traced.py from gptc (do not edit): the "
                  "GPTController's laws", {"GPT_N_MAX": backstepping_codegen.N_MAX,
                                           "MU_UNDERFLOW": performance._MU_UNDERFLOW})


def observer_header() -> str:
    """native_fmu's generated header of the PTObserver."""
    return header("GPTC_OBSERVER_GENERATED_H", observer_functions(),
                  "Generated by native_fmu/traced.py from gptc (do not edit): the PTObserver's "
                  "laws")


def aircraft_header() -> str:
    """native_fmu's generated header of the AircraftPlant."""
    return header("GPTC_AIRCRAFT_GENERATED_H", aircraft_functions(),
                  "Generated by native_fmu/traced.py from gptc (do not edit): the "
                  "AircraftPlant's arithmetic", {"SUBSTEPS_MAX": chain.SUBSTEPS_MAX,
                                                **VEHICLE_DEFINES})


def linearization_header() -> str:
    """native_fmu's generated header of the FeedbackLinearization."""
    return header("GPTC_LINEARIZATION_GENERATED_H", linearization_functions(),
                  "Generated by native_fmu/traced.py from gptc (do not edit): the "
                  "FeedbackLinearization's arithmetic", {"HALF_PI": math.pi / 2,
                                                        "RAD_TO_DEG": math.degrees(1.0),
                                                        **VEHICLE_DEFINES})
